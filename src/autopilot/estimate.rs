//! The autopilot's view of its own state.

use crate::{Quat, Vec3};

/// What the controller and navigator know about the vehicle. Today this is ground truth
/// passed through simulated sensor noise; a real estimator can replace its producer
/// without touching its consumers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateEstimate {
    /// [µs] simulated time of the estimate.
    pub time_us: u64,
    /// [m] position in local NED about home (origin = home).
    pub pos_ned_m: Vec3,
    /// [m/s] velocity, world NED.
    pub vel_ned_m_s: Vec3,
    /// [m/s²] acceleration (kinematic, not specific force), world NED.
    pub accel_ned_m_s2: Vec3,
    /// Attitude: rotates body FRD vectors into world NED.
    pub att: Quat,
    /// [rad/s] body angular rate, body FRD.
    pub rate_frd_rad_s: Vec3,
    /// True while the GPS has a 3D fix (global position valid).
    pub gps_fix: bool,
}

impl Default for StateEstimate {
    fn default() -> Self {
        Self {
            time_us: 0,
            pos_ned_m: Vec3::zeros(),
            vel_ned_m_s: Vec3::zeros(),
            accel_ned_m_s2: Vec3::zeros(),
            att: Quat::identity(),
            rate_frd_rad_s: Vec3::zeros(),
            gps_fix: false,
        }
    }
}

impl StateEstimate {
    /// [rad] yaw (heading) from the attitude, −π..π, 0 = north, positive clockwise from above.
    pub fn yaw_rad(&self) -> f64 {
        self.att.euler_angles().2
    }
}
