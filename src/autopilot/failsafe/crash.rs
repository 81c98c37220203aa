//! Crash detection from what the IMU feels: touchdown stops the airframe within one
//! sample, so the accelerometer sees one large spike whose integral over the sample is
//! the velocity lost. A vertical speed lost above the airframe's landing-gear rating
//! (`crash_speed_m_s`), or a touchdown tilted beyond `crash_tilt_deg`, is a crash: motors
//! stopped, disarmed, HEARTBEAT system_status CRITICAL. The autopilot knows these two
//! limits from its airframe configuration, as it knows the geometry; it never reads the
//! world's ground contact.

use crate::autopilot::vehicle::Autopilot;
use crate::{Vec3, GRAVITY_M_S2};

/// [m/s²] specific force beyond which a sample is examined as a possible impact (5 g;
/// flight never comes close, a 0.25 m/s touchdown already gives ~25 g at 1 kHz).
pub const IMPACT_SPECIFIC_FORCE_M_S2: f64 = 5.0 * GRAVITY_M_S2;

/// [m/s] vertical speed lost below which a touchdown is not an impact at all (tilt test).
const MIN_IMPACT_M_S: f64 = 0.05;

impl Autopilot {
    /// One IMU sample `accel_frd_m_s2` over `dt_s` [s]: the caller has already found its
    /// magnitude above [`IMPACT_SPECIFIC_FORCE_M_S2`].
    #[cold]
    pub(crate) fn impact_check(&mut self, accel_frd_m_s2: &Vec3, dt_s: f64) {
        let att = self.estimate().att;
        let a_ned = att * accel_frd_m_s2 + Vec3::new(0.0, 0.0, GRAVITY_M_S2);
        // Upward deceleration of a downward motion: the vertical speed lost.
        let impact_m_s = -a_ned.z * dt_s;
        let body_down = att * Vec3::z();
        let tilt = body_down.z.clamp(-1.0, 1.0).acos();
        let (speed_limit, tilt_limit) = self.monitors.crash_limits;
        if impact_m_s > speed_limit || (impact_m_s > MIN_IMPACT_M_S && tilt > tilt_limit) {
            self.notify_crash(impact_m_s);
        }
    }
}
