//! PX4's failure detector, attitude part: roll beyond `FD_FAIL_R` for `FD_FAIL_R_TTRI`
//! or pitch beyond `FD_FAIL_P` for `FD_FAIL_P_TTRI` (from the estimated attitude) is a
//! critical failure. PX4's reaction (commander failsafe): within `COM_LKDOWN_TKO` of
//! take-off, disarm (lockdown); later, flight termination unless the circuit breaker
//! `CBRK_FLIGHTTERM` is engaged (121212, PX4's default), in which case only report. The
//! report is latched until disarm.

use super::FailsafeAction;
use crate::autopilot::params::{ParamDef, ParamKind};
use crate::autopilot::status::LandedState;
use crate::autopilot::vehicle::{severity, Autopilot};

/// Circuit-breaker value that disables flight termination (PX4's CBRK_FLIGHTTERM key).
pub const CBRK_FLIGHTTERM_KEY: f64 = 121_212.0;

/// Failure-detector parameters (PX4 names and defaults).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "FD_FAIL_R",
        kind: ParamKind::Int,
        default: 60.0,
        min: 60.0,
        max: 180.0,
        unit: "deg",
        description: "Roll angle beyond which the failure detector triggers",
    },
    ParamDef {
        name: "FD_FAIL_P",
        kind: ParamKind::Int,
        default: 60.0,
        min: 60.0,
        max: 180.0,
        unit: "deg",
        description: "Pitch angle beyond which the failure detector triggers",
    },
    ParamDef {
        name: "FD_FAIL_R_TTRI",
        kind: ParamKind::Float,
        default: 0.3,
        min: 0.02,
        max: 5.0,
        unit: "s",
        description: "Time the roll must exceed FD_FAIL_R to trigger",
    },
    ParamDef {
        name: "FD_FAIL_P_TTRI",
        kind: ParamKind::Float,
        default: 0.3,
        min: 0.02,
        max: 5.0,
        unit: "s",
        description: "Time the pitch must exceed FD_FAIL_P to trigger",
    },
    ParamDef {
        name: "CBRK_FLIGHTTERM",
        kind: ParamKind::Int,
        default: CBRK_FLIGHTTERM_KEY,
        min: 0.0,
        max: CBRK_FLIGHTTERM_KEY,
        unit: "",
        description: "Circuit breaker for flight termination (121212 = termination disabled)",
    },
    ParamDef {
        name: "COM_LKDOWN_TKO",
        kind: ParamKind::Float,
        default: 3.0,
        min: -1.0,
        max: 5.0,
        unit: "s",
        description: "Time after take-off in which a failure-detector trigger disarms (lockdown)",
    },
];

/// State of the attitude failure detector.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AttitudeMonitor {
    roll_since_us: Option<u64>,
    pitch_since_us: Option<u64>,
    /// [µs] when the vehicle left the ground (this flight).
    takeoff_us: Option<u64>,
    triggered: bool,
}

impl Autopilot {
    /// Check the attitude (50 Hz).
    pub(crate) fn failure_detector(&mut self) {
        let mut m = self.monitors.attitude;
        let now = self.now_us();
        if !self.armed() {
            self.monitors.attitude = AttitudeMonitor::default();
            return;
        }
        if self.landed() != LandedState::OnGround {
            m.takeoff_us.get_or_insert(now);
        }
        let (roll, pitch, _) = self.estimate().att.euler_angles();
        let (roll_d, pitch_d) = (roll.to_degrees(), pitch.to_degrees());
        let over = |since: &mut Option<u64>, angle: f64, limit: f64, ttri: f64| {
            if angle.abs() > limit {
                let t0 = *since.get_or_insert(now);
                now.saturating_sub(t0) as f64 * 1e-6 >= ttri
            } else {
                *since = None;
                false
            }
        };
        // The values cached when the parameter store last changed (no name look-ups at 50 Hz).
        let fp = self.fs().params;
        let r = over(
            &mut m.roll_since_us,
            roll_d,
            fp.fd_fail_r_deg,
            fp.fd_fail_r_ttri_s,
        );
        let p = over(
            &mut m.pitch_since_us,
            pitch_d,
            fp.fd_fail_p_deg,
            fp.fd_fail_p_ttri_s,
        );
        let trigger = (r || p) && !m.triggered && m.takeoff_us.is_some();
        if trigger {
            m.triggered = true;
        }
        self.monitors.attitude = m;
        if !trigger {
            return;
        }
        let reason = format!(
            "Failure detector: attitude failure (roll {roll_d:.0} deg, pitch {pitch_d:.0} deg)"
        );
        let since_takeoff_s = m
            .takeoff_us
            .map_or(0.0, |t| now.saturating_sub(t) as f64 * 1e-6);
        let lockdown = fp.lockdown_tko_s;
        let action = if lockdown >= 0.0 && since_takeoff_s < lockdown {
            FailsafeAction::Disarm
        } else if fp.cbrk_flightterm != CBRK_FLIGHTTERM_KEY {
            FailsafeAction::Terminate
        } else {
            FailsafeAction::Warn
        };
        self.failsafe(action, severity::EMERGENCY, &reason);
    }
}
