//! Failsafes: what the autopilot does on its own when something it relies on is lost —
//! the battery, the ground station, the pilot's sticks, its position, the fence.
//!
//! Each monitor lives in its own file and decides *whether* to act; they all act through
//! one place, [`Autopilot::failsafe`], with PX4's actions (`COM_LOW_BAT_ACT`,
//! `NAV_DLL_ACT`, `NAV_RCL_ACT`, `GF_ACTION`, …): a STATUSTEXT with the reason, then the
//! mode change a ground station sees in HEARTBEAT. Monitors read only what the autopilot
//! itself can know (its estimate, its power monitor, the link's heartbeats) — never the
//! simulated world's state.

pub mod battery;
pub mod crash;
pub mod failure_detector;
#[cfg(test)]
mod monitor_tests;
pub mod position;

use crate::autopilot::control::{FlightTask, StickMode};
use crate::autopilot::navigator::NavMode;
use crate::autopilot::status::{FlightMode, LandedState};
use crate::autopilot::vehicle::{severity, Autopilot};

/// A failsafe's reaction, PX4's vocabulary (commander's `failsafe` actions).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailsafeAction {
    /// Report only (STATUSTEXT), no mode change.
    Warn,
    /// Hold position (AUTO.LOITER).
    Hold,
    /// Return to launch (AUTO.RTL); land in place when there is no home.
    Return,
    /// Land in place (AUTO.LAND).
    Land,
    /// Flight termination: motors off at once, latched until reboot (PX4's "Terminate").
    Terminate,
    /// Descend level at about the landing speed without position control (PX4's
    /// "Descend", for a lost position); HEARTBEAT shows AUTO.LAND as PX4's does.
    Descend,
    /// Disarm at once, even in the air (PX4's "Disarm", e.g. lockdown after take-off).
    Disarm,
}

/// [µs] period of the failure monitors (position loss, attitude failure): 50 Hz.
const MONITOR_PERIOD_US: u64 = 20_000;
/// Throttle stick of the descent in ALTCTL terms: 0.25 → about 0.67 m/s down with
/// PX4's default MPC_Z_VEL_MAX_DN (close to MPC_LAND_SPEED).
const DESCEND_THROTTLE: f64 = 0.25;

/// State of the failure monitors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Monitors {
    next_us: u64,
    pub(crate) position: position::PositionMonitor,
    pub(crate) attitude: failure_detector::AttitudeMonitor,
    /// Descending without position (until touchdown, a mode change or disarm).
    pub(crate) descend: bool,
    /// ([m/s] touchdown speed, [rad] touchdown tilt) the airframe survives.
    pub(crate) crash_limits: (f64, f64),
}

impl Monitors {
    /// Monitors for `airframe` (its crash limits).
    pub fn for_airframe(airframe: &crate::world::Airframe) -> Self {
        Self {
            crash_limits: (
                airframe.ground.crash_speed_m_s,
                airframe.ground.crash_tilt_rad,
            ),
            ..Default::default()
        }
    }
}

impl Autopilot {
    /// Carry out a failsafe `action` for `reason`: the reason goes out as a STATUSTEXT of
    /// `sev` (with the action appended), then the mode changes without the commander's
    /// request checks. A vehicle on the ground only reports (PX4 does not take off or
    /// terminate a landed vehicle); a vehicle already landing is not sent back up by a
    /// weaker action.
    pub(crate) fn failsafe(&mut self, action: FailsafeAction, sev: u8, reason: &str) {
        let flying = self.armed() && self.landed() != LandedState::OnGround;
        let action = match action {
            FailsafeAction::Return if self.home().is_none() => FailsafeAction::Land,
            a => a,
        };
        let landing = self.mode() == FlightMode::Land && !self.monitors.descend;
        let act = flying
            && match action {
                FailsafeAction::Warn => false,
                FailsafeAction::Hold | FailsafeAction::Return => !landing,
                FailsafeAction::Land => !landing,
                FailsafeAction::Terminate | FailsafeAction::Disarm => true,
                FailsafeAction::Descend => !self.monitors.descend,
            };
        let text = match (act, action) {
            (false, _) | (_, FailsafeAction::Warn) => reason.to_string(),
            (true, FailsafeAction::Hold) => format!("{reason}: holding position"),
            (true, FailsafeAction::Return) => format!("{reason}: returning to launch"),
            (true, FailsafeAction::Land) => format!("{reason}: landing"),
            (true, FailsafeAction::Terminate) => format!("{reason}: flight termination"),
            (true, FailsafeAction::Descend) => format!("{reason}: descending"),
            (true, FailsafeAction::Disarm) => format!("{reason}: disarming"),
        };
        self.text(sev, text);
        if !act {
            return;
        }
        match action {
            FailsafeAction::Warn => {}
            FailsafeAction::Hold => self.force_mode(FlightMode::Hold),
            FailsafeAction::Return => self.force_mode(FlightMode::ReturnToLaunch),
            FailsafeAction::Land => self.force_mode(FlightMode::Land),
            FailsafeAction::Terminate => self.terminate(),
            FailsafeAction::Disarm => self.disarm("failsafe"),
            FailsafeAction::Descend => {
                self.force_mode(FlightMode::Land);
                self.monitors.descend = true;
            }
        }
    }

    /// Run the failure monitors when due (50 Hz; one comparison per step otherwise).
    #[inline]
    pub(crate) fn failure_monitors(&mut self) {
        if self.now() < self.monitors.next_us {
            return;
        }
        self.monitors.next_us = self.now() + MONITOR_PERIOD_US;
        self.position_failsafe();
        self.failure_detector();
    }

    /// The descent task while descending without position, else `None`.
    pub(crate) fn descend_task(&self) -> Option<FlightTask> {
        self.monitors.descend.then_some(FlightTask::Manual {
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            throttle: DESCEND_THROTTLE,
            mode: StickMode::Altitude,
        })
    }

    /// Enter a failsafe mode without the commander's request checks.
    pub(crate) fn force_mode(&mut self, mode: FlightMode) {
        if mode == FlightMode::Land {
            self.nav_set_mode(NavMode::Land { at: None });
            self.set_mode_unchecked(FlightMode::Land);
        } else {
            self.enter_mode(mode);
        }
    }

    /// Flight termination (PX4): motor outputs to zero at once and latched until the
    /// autopilot restarts; HEARTBEAT system_status FLIGHT_TERMINATION. The vehicle falls
    /// as physics says.
    pub(crate) fn terminate(&mut self) {
        if !self.terminated() {
            self.set_terminated();
            self.text(severity::EMERGENCY, "Flight termination active".into());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::command::GeoPoint;
    use crate::world::Airframe;

    fn autopilot() -> Autopilot {
        let home = GeoPoint {
            lat_deg: 45.0,
            lon_deg: 15.0,
            alt_amsl_m: 100.0,
        };
        Autopilot::new(&Airframe::x650(), home)
    }

    #[test]
    fn on_the_ground_a_failsafe_only_reports() {
        let mut ap = autopilot();
        ap.failsafe(FailsafeAction::Land, severity::CRITICAL, "Test");
        assert_eq!(ap.mode(), FlightMode::Hold);
        ap.failsafe(FailsafeAction::Terminate, severity::CRITICAL, "Test");
        assert!(!ap.terminated(), "a landed vehicle is not terminated");
        let texts: Vec<_> = crate::autopilot::api::VehicleApi::take_events(&mut ap);
        assert_eq!(texts.len(), 2);
    }
}
