//! PX4's failsafe action delay, `COM_FAIL_ACT_T` [s]: before a return or a land, the
//! vehicle holds position for that long so the pilot can react ("Failsafe activated:
//! entering Hold for N seconds"); a mode change by the user in that time cancels the
//! action (user takeover), a worse action (land after return) replaces it without
//! restarting the clock, termination never waits. PX4's default is 5 s; here it is 0 (the
//! action at once, as before this parameter existed) — set 5 for PX4's behaviour.

use super::FailsafeAction;
use crate::autopilot::status::{FlightMode, LandedState};
use crate::autopilot::vehicle::{severity, Autopilot};

/// A return or land waiting for the end of the hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Pending {
    pub action: FailsafeAction,
    /// [µs sim time] when the hold ends.
    pub due_us: u64,
    pub reason: String,
}

fn verb(a: FailsafeAction) -> &'static str {
    if a == FailsafeAction::Return {
        "returning to launch"
    } else {
        "landing"
    }
}

impl Autopilot {
    /// Hold first, if `action` may wait (COM_FAIL_ACT_T > 0, a return or a land): true
    /// when deferred (the caller does not act now).
    pub(crate) fn defer_failsafe(&mut self, action: FailsafeAction, sev: u8, reason: &str) -> bool {
        let delay_us = self.fs().params.fail_act_us;
        if delay_us == 0 || !matches!(action, FailsafeAction::Return | FailsafeAction::Land) {
            if action == FailsafeAction::Terminate {
                self.fs_mut().pending = None;
            }
            return false;
        }
        let now = self.now_us();
        if let Some(p) = self.fs_mut().pending.as_mut() {
            if action == FailsafeAction::Land {
                p.action = FailsafeAction::Land; // worse than a return
            }
            p.reason = reason.to_string();
            let (a, left_s) = (p.action, p.due_us.saturating_sub(now) as f64 * 1e-6);
            self.text(sev, format!("{reason}: {} in {left_s:.0} s", verb(a)));
            return true;
        }
        self.fs_mut().pending = Some(Pending {
            action,
            due_us: now + delay_us,
            reason: reason.to_string(),
        });
        let delay_s = delay_us as f64 * 1e-6;
        self.text(
            sev,
            format!(
                "{reason}: holding position, {} in {delay_s:.0} s",
                verb(action)
            ),
        );
        self.force_mode(FlightMode::Hold);
        self.fs_mut().active = true;
        true
    }

    /// The end of the hold: carry out the waiting action (on the failsafe tick).
    pub(crate) fn pending_failsafe(&mut self) {
        let Some(due_us) = self.fs().pending.as_ref().map(|p| p.due_us) else {
            return;
        };
        if !self.armed() || self.landed() == LandedState::OnGround {
            self.fs_mut().pending = None;
            return;
        }
        if self.now_us() < due_us {
            return;
        }
        let Some(p) = self.fs_mut().pending.take() else {
            return;
        };
        self.text(
            severity::CRITICAL,
            format!("{}: {}", p.reason, verb(p.action)),
        );
        self.force_mode(if p.action == FailsafeAction::Return {
            FlightMode::ReturnToLaunch
        } else {
            FlightMode::Land
        });
    }
}
