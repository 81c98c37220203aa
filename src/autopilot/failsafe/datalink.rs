//! Datalink-loss failsafe (PX4 semantics): no HEARTBEAT from a ground station
//! (MAV_TYPE_GCS, on any link) for `COM_DL_LOSS_T` seconds → "Connection to ground station
//! lost" and, while flying, the `NAV_DLL_ACT` action (0 disabled — the default —, 1 hold,
//! 2 return, 3 land, 5 terminate). Nothing is reported before the first GCS heartbeat
//! (PX4 counts a link as lost only once it has been seen). Not acted on in AUTO.LAND (PX4
//! ignores datalink loss while landing) or on the ground. When heartbeats come back: "GCS
//! connection regained"; the action taken stays in force until the user changes mode
//! (PX4's clear condition "on mode change or disarm").
//! Every time here is simulated time [µs].

use super::{from_link_loss_act, FailsafeAction};
use crate::autopilot::status::{FlightMode, LandedState};
use crate::autopilot::vehicle::{severity, Autopilot};

/// What the GCS heartbeats tell, decided from the times alone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DatalinkMonitor {
    /// [µs] last GCS heartbeat; `None` = never heard one.
    last_heartbeat_us: Option<u64>,
    /// [µs] when the link was declared lost (while it is lost).
    lost_at_us: Option<u64>,
    /// The action for this loss has been taken (or reported on the ground).
    handled: bool,
}

/// A change of the link's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LinkChange {
    Lost,
    /// Regained after [s] lost.
    Regained {
        after_s: f64,
    },
}

impl DatalinkMonitor {
    /// A GCS heartbeat arrived at `now_us`.
    pub fn heartbeat(&mut self, now_us: u64) -> Option<LinkChange> {
        self.last_heartbeat_us = Some(now_us);
        let lost_at = self.lost_at_us.take()?;
        self.handled = false;
        Some(LinkChange::Regained {
            after_s: now_us.saturating_sub(lost_at) as f64 * 1e-6,
        })
    }

    /// Has the link just timed out (no heartbeat for longer than `timeout_us`)?
    pub fn check(&mut self, now_us: u64, timeout_us: u64) -> Option<LinkChange> {
        let last = self.last_heartbeat_us?;
        if self.lost_at_us.is_none() && now_us.saturating_sub(last) > timeout_us {
            self.lost_at_us = Some(now_us);
            return Some(LinkChange::Lost);
        }
        None
    }

    /// Lost now?
    pub fn lost(&self) -> bool {
        self.lost_at_us.is_some()
    }
}

impl Autopilot {
    /// A GCS heartbeat (from the link) at `now_us` [µs sim time].
    pub(crate) fn on_gcs_heartbeat(&mut self, now_us: u64) {
        if let Some(LinkChange::Regained { after_s }) = self.fs_mut().datalink.heartbeat(now_us) {
            self.text(
                severity::INFO,
                format!("GCS connection regained after {after_s:.1}s"),
            );
        }
    }

    /// The datalink check (on the failsafe tick).
    pub(crate) fn datalink_failsafe(&mut self) {
        let (timeout_us, act) = {
            let p = &self.fs().params;
            (p.dl_loss_us, p.dll_act)
        };
        let now = self.now_us();
        let change = self.fs_mut().datalink.check(now, timeout_us);
        let m = self.fs().datalink;
        if !m.lost() || m.handled {
            return;
        }
        let action = from_link_loss_act(act);
        let flying = self.armed() && self.landed() != LandedState::OnGround;
        let acts = action.is_some() && flying && self.mode() != FlightMode::Land;
        if acts {
            self.fs_mut().datalink.handled = true;
            self.failsafe(
                action.unwrap_or(FailsafeAction::Warn),
                severity::CRITICAL,
                "Connection to ground station lost",
            );
        } else if change == Some(LinkChange::Lost) {
            // Reported once; the action may still follow if the vehicle takes off lost.
            self.text(
                severity::CRITICAL,
                "Connection to ground station lost".into(),
            );
            if action.is_none() {
                self.fs_mut().datalink.handled = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silent_from_boot_is_never_lost() {
        let mut m = DatalinkMonitor::default();
        assert_eq!(m.check(100_000_000, 10_000_000), None);
        assert!(!m.lost());
    }

    #[test]
    fn lost_once_after_the_timeout_then_regained() {
        let mut m = DatalinkMonitor::default();
        assert_eq!(m.heartbeat(1_000_000), None);
        assert_eq!(
            m.check(11_000_000, 10_000_000),
            None,
            "exactly at the timeout"
        );
        assert_eq!(m.check(11_000_001, 10_000_000), Some(LinkChange::Lost));
        assert_eq!(m.check(20_000_000, 10_000_000), None, "reported once");
        assert!(m.lost());
        assert_eq!(
            m.heartbeat(13_500_001),
            Some(LinkChange::Regained { after_s: 2.5 })
        );
        assert!(!m.lost());
        assert_eq!(m.heartbeat(14_000_000), None);
    }
}
