//! The flight behaviours the navigator and commander ask the controller for.

use crate::{Quat, Vec3};

/// One flight behaviour. Positions are local NED about home [m]; yaw 0 = north [rad].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlightTask {
    /// Disarmed (or landed and spooled down): every motor command 0.
    Idle,
    /// Hold a position (and a yaw, or keep the current heading when `None`).
    Hold {
        pos_ned_m: Vec3,
        yaw_rad: Option<f64>,
    },
    /// Fly the straight line `from → to` at up to `cruise_m_s` along it, tracking the line
    /// (cross-track error is corrected, not just the end point approached), arriving at
    /// `to` with speed `end_m_s` (0 = stop there; > 0 for a corner the navigator will cut
    /// into the next leg). The speed profile respects the acceleration limits.
    Line {
        from_ned_m: Vec3,
        to_ned_m: Vec3,
        cruise_m_s: f64,
        end_m_s: f64,
        yaw_rad: Option<f64>,
    },
    /// Climb vertically from the ground to `alt_ned_z_m` (a NED z, negative above home)
    /// above the horizontal point `xy_ned_m`.
    Takeoff {
        xy_ned_m: [f64; 2],
        alt_ned_z_m: f64,
        yaw_rad: Option<f64>,
    },
    /// Descend and land at `xy_ned_m` (or in place when `None`) at ≤ `descent_m_s`.
    Land {
        xy_ned_m: Option<[f64; 2]>,
        descent_m_s: f64,
        yaw_rad: Option<f64>,
    },
    /// Offboard trajectory: any of position, velocity, acceleration, yaw, yaw rate.
    Trajectory {
        pos_ned_m: Option<Vec3>,
        vel_ned_m_s: Option<Vec3>,
        accel_ned_m_s2: Option<Vec3>,
        yaw_rad: Option<f64>,
        yaw_rate_rad_s: Option<f64>,
    },
    /// Offboard attitude (or body rates) + collective thrust 0..1.
    Attitude {
        att: Option<Quat>,
        rate_frd_rad_s: Option<Vec3>,
        thrust: f64,
    },
    /// Pilot sticks: `roll`, `pitch`, `yaw` −1..1, `throttle` 0..1, interpreted per
    /// [`StickMode`]. Signs: roll + = right, pitch + = stick forward (nose down, fly
    /// forward), yaw + = clockwise from above; throttle ½ = hover / hold altitude.
    Manual {
        roll: f64,
        pitch: f64,
        yaw: f64,
        throttle: f64,
        mode: StickMode,
    },
}

/// How pilot sticks are interpreted (PX4 MANUAL/STABILIZED, ALTCTL, POSCTL).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StickMode {
    /// Roll/pitch sticks = attitude, yaw stick = yaw rate, throttle = collective thrust.
    Stabilized,
    /// As stabilized, but throttle commands climb rate (centre = hold altitude).
    Altitude,
    /// Roll/pitch sticks = horizontal velocity, centred = hold position; throttle = climb rate.
    Position,
}
