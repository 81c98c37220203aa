//! Position-loss failsafe (PX4 commander): when the global position estimate becomes
//! invalid (no GPS fix accepted for the estimator's timeout — it dead-reckons meanwhile)
//! in a mode that needs a position (mission, hold, return, take-off, land, position),
//! wait `COM_POS_FS_DELAY`, then descend without position control (PX4's "Descend":
//! level, at about the landing speed, shown as AUTO.LAND) until touchdown. The vehicle
//! keeps descending if the position comes back; a ground station may then switch mode.

use super::FailsafeAction;
use crate::autopilot::params::{ParamDef, ParamKind};
use crate::autopilot::status::{FlightMode, LandedState};
use crate::autopilot::vehicle::{severity, Autopilot};

/// Parameters of the position-loss failsafe.
pub const PARAMS: &[ParamDef] = &[ParamDef {
    name: "COM_POS_FS_DELAY",
    kind: ParamKind::Int,
    default: 1.0,
    min: 1.0,
    max: 100.0,
    unit: "s",
    description: "Delay between loss of the global position and the position-loss failsafe",
}];

/// State of the position monitor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PositionMonitor {
    /// [µs] when the global position became invalid (after having been valid).
    lost_since_us: Option<u64>,
    /// The failsafe has acted for this loss.
    acted: bool,
    /// The global position has been valid at least once.
    had_position: bool,
}

/// Modes that need a global position.
fn needs_position(mode: FlightMode) -> bool {
    matches!(
        mode,
        FlightMode::Mission
            | FlightMode::Hold
            | FlightMode::ReturnToLaunch
            | FlightMode::Takeoff
            | FlightMode::Land
            | FlightMode::Position
    )
}

impl Autopilot {
    /// Watch the global position (50 Hz).
    pub(crate) fn position_failsafe(&mut self) {
        let valid = self.estimate().gps_fix;
        let now = self.now_us();
        let mut m = self.monitors.position;
        if valid {
            if m.lost_since_us.is_some() {
                self.text(severity::INFO, "GPS regained: global position valid".into());
            }
            m = PositionMonitor {
                had_position: true,
                ..Default::default()
            };
        } else if m.had_position {
            if m.lost_since_us.is_none() {
                m.lost_since_us = Some(now);
                self.text(
                    severity::WARNING,
                    "GPS lost: global position invalid, dead reckoning".into(),
                );
            }
            let delay_us = self.fs().params.pos_fs_delay_us;
            let lost_for = now.saturating_sub(m.lost_since_us.unwrap_or(now));
            let flying = self.armed() && self.landed() != LandedState::OnGround;
            if !m.acted && flying && needs_position(self.mode()) && lost_for >= delay_us {
                m.acted = true;
                self.monitors.position = m;
                self.failsafe(
                    FailsafeAction::Descend,
                    severity::CRITICAL,
                    "Failsafe: no global position",
                );
                return;
            }
        }
        self.monitors.position = m;
    }
}
