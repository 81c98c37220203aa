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
pub mod datalink;
pub mod delay;
pub mod failure_detector;
pub mod geofence;
pub mod manual;
#[cfg(test)]
mod monitor_tests;
pub mod position;

use crate::autopilot::command::CommandResult;
use crate::autopilot::control::{FlightTask, StickMode};
use crate::autopilot::navigator::NavMode;
use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use crate::autopilot::status::{FlightMode, LandedState};
use crate::autopilot::vehicle::{severity, Autopilot};

/// Failsafe parameters (PX4 names, defaults and values).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "NAV_DLL_ACT",
        kind: ParamKind::Int,
        default: 0.0,
        min: 0.0,
        max: 5.0,
        unit: "",
        description: "Datalink loss action: 0 disabled, 1 hold, 2 return, 3 land, 5 terminate",
    },
    ParamDef {
        name: "COM_DL_LOSS_T",
        kind: ParamKind::Int,
        default: 10.0,
        min: 5.0,
        max: 300.0,
        unit: "s",
        description: "No GCS heartbeat for this long: datalink lost (NAV_DLL_ACT)",
    },
    ParamDef {
        name: "NAV_RCL_ACT",
        kind: ParamKind::Int,
        default: 2.0,
        min: 0.0,
        max: 5.0,
        unit: "",
        description: "Manual control loss action (after COM_RC_LOSS_T): 0 disabled (hold), 1 hold, 2 return, 3 land, 5 terminate",
    },
    ParamDef {
        name: "COM_FAIL_ACT_T",
        kind: ParamKind::Float,
        default: 0.0,
        min: 0.0,
        max: 25.0,
        unit: "s",
        description: "Hold this long before a failsafe return or land (user can take over by changing mode); PX4's default is 5, 0 here = at once",
    },
];

/// How often the failsafe monitors run [µs sim time] (50 Hz, the navigator's grid).
const CHECK_PERIOD_US: u64 = 20_000;

/// The failsafe parameters, re-read when the store changes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FailsafeParams {
    /// NAV_DLL_ACT.
    pub dll_act: i64,
    /// [µs] COM_DL_LOSS_T.
    pub dl_loss_us: u64,
    /// NAV_RCL_ACT.
    pub rcl_act: i64,
    /// [µs] COM_FAIL_ACT_T.
    pub fail_act_us: u64,
    /// [µs] COM_POS_FS_DELAY.
    pub pos_fs_delay_us: u64,
    /// [deg] FD_FAIL_R, FD_FAIL_P; [s] FD_FAIL_R_TTRI, FD_FAIL_P_TTRI.
    pub fd_fail_r_deg: f64,
    pub fd_fail_r_ttri_s: f64,
    pub fd_fail_p_deg: f64,
    pub fd_fail_p_ttri_s: f64,
    /// [s] COM_LKDOWN_TKO.
    pub lockdown_tko_s: f64,
    /// CBRK_FLIGHTTERM.
    pub cbrk_flightterm: f64,
}

impl FailsafeParams {
    /// Read from `p`.
    pub fn from_store(p: &ParamStore) -> Self {
        Self {
            dll_act: p.get("NAV_DLL_ACT") as i64,
            dl_loss_us: (p.get("COM_DL_LOSS_T").max(0.0) * 1e6) as u64,
            rcl_act: p.get("NAV_RCL_ACT") as i64,
            fail_act_us: (p.get("COM_FAIL_ACT_T").max(0.0) * 1e6).round() as u64,
            pos_fs_delay_us: (p.get("COM_POS_FS_DELAY").max(0.0) * 1e6) as u64,
            fd_fail_r_deg: p.get("FD_FAIL_R"),
            fd_fail_r_ttri_s: p.get("FD_FAIL_R_TTRI"),
            fd_fail_p_deg: p.get("FD_FAIL_P"),
            fd_fail_p_ttri_s: p.get("FD_FAIL_P_TTRI"),
            lockdown_tko_s: p.get("COM_LKDOWN_TKO"),
            cbrk_flightterm: p.get("CBRK_FLIGHTTERM"),
        }
    }
}

/// The monitors' state, one per autopilot.
#[derive(Clone, Debug, PartialEq)]
pub struct FailsafeState {
    pub params: FailsafeParams,
    pub datalink: datalink::DatalinkMonitor,
    pub manual: manual::ManualMonitor,
    /// A failsafe action (hold, return, land, terminate) is in force: PX4's
    /// `vehicle_status.failsafe`, HEARTBEAT system_status CRITICAL. Cleared when the user
    /// changes mode or the vehicle disarms.
    pub active: bool,
    /// A return or land waiting for COM_FAIL_ACT_T to pass.
    pub pending: Option<delay::Pending>,
    next_check_us: u64,
}

impl FailsafeState {
    /// With the parameters of `p`.
    pub fn new(p: &ParamStore) -> Self {
        Self {
            params: FailsafeParams::from_store(p),
            datalink: Default::default(),
            manual: Default::default(),
            active: false,
            pending: None,
            next_check_us: 0,
        }
    }

    /// The user changed mode: a failsafe in force or waiting is over (PX4's clear
    /// condition "on mode change").
    pub fn user_took_over(&mut self) {
        self.active = false;
        self.pending = None;
    }

    /// Is the 50 Hz check due at `now_us`? (Advances the schedule when it is.)
    fn due(&mut self, now_us: u64) -> bool {
        if now_us < self.next_check_us {
            return false;
        }
        self.next_check_us = now_us + CHECK_PERIOD_US;
        true
    }
}

/// NAV_DLL_ACT / NAV_RCL_ACT value → action (PX4's `fromNavDllOrRclActParam`); `None` =
/// disabled (0, and the unused 4).
pub fn from_link_loss_act(v: i64) -> Option<FailsafeAction> {
    match v {
        1 => Some(FailsafeAction::Hold),
        2 => Some(FailsafeAction::Return),
        3 => Some(FailsafeAction::Land),
        5 => Some(FailsafeAction::Terminate),
        _ => None,
    }
}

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

/// Throttle stick of the descent in ALTCTL terms: 0.25 → about 0.67 m/s down with
/// PX4's default MPC_Z_VEL_MAX_DN (close to MPC_LAND_SPEED).
const DESCEND_THROTTLE: f64 = 0.25;

/// State of the failure monitors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Monitors {
    pub(crate) position: position::PositionMonitor,
    pub(crate) attitude: failure_detector::AttitudeMonitor,
    /// Descending without position (until touchdown, a mode change or disarm).
    pub(crate) descend: bool,
    /// The power monitor: reporting, or lost after it reported (battery health).
    pub(crate) power: battery::PowerMonitor,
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
    /// Run every polling monitor (battery, datalink, geofence, position loss, attitude
    /// failure) when their one 50 Hz tick is due.
    pub(crate) fn failsafe_checks(&mut self) {
        let now = self.now_us();
        if !self.fs_mut().due(now) {
            return;
        }
        if !self.armed() {
            self.fs_mut().active = false;
        }
        self.pending_failsafe();
        self.battery_failsafe();
        self.datalink_failsafe();
        self.geofence_failsafe();
        self.position_failsafe();
        self.failure_detector();
    }

    /// Carry out a failsafe `action` for `reason`: the reason goes out as a STATUSTEXT of
    /// `sev` (with the action appended), then the mode changes without the commander's
    /// request checks. A vehicle on the ground only reports (PX4 does not take off or
    /// terminate a landed vehicle); a vehicle already landing is not sent back up by a
    /// weaker action. With `COM_FAIL_ACT_T` > 0 a return or land holds first
    /// ([`delay`](super::failsafe::delay)).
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
        if act && self.defer_failsafe(action, sev, reason) {
            return;
        }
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
        self.fs_mut().active = true;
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

    /// MAV_CMD_DO_FLIGHTTERMINATION (PX4 accepts it in any state, armed or not, with no
    /// circuit breaker for the command): param1 > 0.5 terminates; a lower value cannot
    /// undo a latched termination (DENIED with the reason) and is otherwise a no-op.
    pub(crate) fn termination_command(&mut self, on: bool) -> CommandResult {
        if on {
            self.terminate();
            CommandResult::Accepted
        } else if self.terminated() {
            CommandResult::Denied("Flight termination is latched until reboot".into())
        } else {
            CommandResult::Accepted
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
