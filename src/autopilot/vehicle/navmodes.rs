//! The autopilot's side of orbit and follow target: DO_ORBIT's checks and the orbit
//! report for telemetry (the flying is the navigator's, `navigator/orbit.rs`).

use super::{severity, Autopilot};
use crate::autopilot::command::CommandResult;
use crate::autopilot::navigator::orbit::{self, OrbitLimits, OrbitRequest};
use crate::autopilot::navigator::NavMode;
use crate::autopilot::status::{FlightMode, LandedState, OrbitReport};

impl Autopilot {
    /// MAV_CMD_DO_ORBIT: only in the air; the request resolved against the orbit flown now
    /// (`orbit::resolve`), then POSCTL.ORBIT.
    pub(super) fn orbit_command(&mut self, req: &OrbitRequest) -> CommandResult {
        if !self.armed || self.landed == LandedState::OnGround {
            return CommandResult::Denied("Orbit denied: vehicle not flying".into());
        }
        if !self.estimator.estimate().gps_fix || self.home.is_none() {
            return CommandResult::TemporarilyRejected("Orbit rejected: no position fix".into());
        }
        let est = self.estimator.estimate();
        let here = self.frame.to_geo(&est.pos_ned_m);
        let yaw = est.att.euler_angles().2;
        let current = if self.mode == FlightMode::Orbit {
            self.navigator.orbit().copied()
        } else {
            None
        };
        let lim = OrbitLimits::from_params(&self.params);
        match orbit::resolve(req, current.as_ref(), &here, yaw, &lim) {
            Ok((spec, note)) => {
                if let Some(n) = note {
                    self.text(severity::WARNING, n);
                }
                self.nav_set_mode(NavMode::Orbit(spec));
                self.mode = FlightMode::Orbit;
                CommandResult::Accepted
            }
            Err(why) => CommandResult::Denied(why),
        }
    }

    /// The orbit flown now, for ORBIT_EXECUTION_STATUS.
    pub(super) fn orbit_report(&self) -> Option<OrbitReport> {
        if self.mode != FlightMode::Orbit {
            return None;
        }
        self.navigator.orbit().map(|o| OrbitReport {
            radius_m: o.signed_radius_m(),
            center: o.center,
        })
    }
}
