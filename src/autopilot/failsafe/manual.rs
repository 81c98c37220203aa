//! Manual-control-loss failsafe (PX4's RC loss, `NAV_RCL_ACT`): in a manual mode
//! (MANUAL/STABILIZED, ALTCTL, POSCTL), flying, sticks (MANUAL_CONTROL or
//! RC_CHANNELS_OVERRIDE) older than `COM_RC_LOSS_T` [s] → "Manual control lost" and the
//! action: 1 hold, 2 return (default), 3 land, 5 terminate; 0 (disabled) still leaves the
//! manual mode for hold, as PX4's commander does when the failsafe is disabled. Sticks
//! coming back → "Manual control regained after N.Ns"; the failsafe mode stays until the
//! pilot switches mode. PX4 also watches RC in auto modes (`COM_RCL_EXCEPT`); here only a
//! manual mode needs the sticks.

use super::{from_link_loss_act, FailsafeAction};
use crate::autopilot::vehicle::{severity, Autopilot};

/// When the sticks were declared lost [µs sim time].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ManualMonitor {
    lost_at_us: Option<u64>,
}

impl ManualMonitor {
    /// Declare the sticks lost at `now_us`; false if they already were.
    pub fn lose(&mut self, now_us: u64) -> bool {
        if self.lost_at_us.is_some() {
            return false;
        }
        self.lost_at_us = Some(now_us);
        true
    }

    /// Sticks arrived at `now_us`: [s] they had been lost, if they were.
    pub fn regain(&mut self, now_us: u64) -> Option<f64> {
        self.lost_at_us
            .take()
            .map(|t| now_us.saturating_sub(t) as f64 * 1e-6)
    }
}

impl Autopilot {
    /// Called by the flight-task choice when a manual mode has no fresh sticks in the air:
    /// take the `NAV_RCL_ACT` action (the mode changes, so this runs once per loss).
    pub(crate) fn manual_control_lost(&mut self) {
        let now = self.now_us();
        self.fs_mut().manual.lose(now);
        let action = from_link_loss_act(self.fs().params.rcl_act).unwrap_or(FailsafeAction::Hold);
        self.failsafe(action, severity::CRITICAL, "Manual control lost");
    }

    /// Sticks arrived at `now_us`.
    pub(crate) fn on_manual_input(&mut self, now_us: u64) {
        if let Some(after_s) = self.fs_mut().manual.regain(now_us) {
            self.text(
                severity::INFO,
                format!("Manual control regained after {after_s:.1}s"),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lost_once_and_regained_with_the_gap() {
        let mut m = ManualMonitor::default();
        assert_eq!(m.regain(1), None);
        assert!(m.lose(2_000_000));
        assert!(!m.lose(2_500_000));
        assert_eq!(m.regain(3_250_000), Some(1.25));
        assert_eq!(m.regain(4_000_000), None);
    }
}
