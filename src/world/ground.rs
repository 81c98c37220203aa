//! Ground contact state.

/// Where the vehicle is with respect to the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GroundContact {
    /// In the air.
    Airborne,
    /// Resting on the ground (landed).
    OnGround,
    /// Hit the ground too hard (vertical speed above the airframe's `crash_speed_m_s`, or
    /// tilted beyond `crash_tilt_deg`): motors off, the vehicle stays where it is.
    Crashed {
        /// [m/s] vertical speed at impact (positive down).
        impact_m_s: f64,
    },
}

impl GroundContact {
    /// True on the ground (landed or crashed).
    pub fn on_ground(&self) -> bool {
        !matches!(self, GroundContact::Airborne)
    }
}
