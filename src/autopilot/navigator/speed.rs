//! The speeds legs are flown at, and DO_CHANGE_SPEED, which overrides them.
//!
//! MAV_CMD_DO_CHANGE_SPEED param 1 is a SPEED_TYPE: 0 airspeed and 1 ground speed set the
//! horizontal cruise speed (no wind estimate here: both are flown as ground speed), 2 the
//! climb speed and 3 the descent speed of auto legs (PX4's `MPC_Z_V_AUTO_UP` /
//! `MPC_Z_V_AUTO_DN`, ArduPilot copter's `WPNAV_SPEED_UP` / `_DN` — ArduCopter's
//! `ModeAuto::do_change_speed` switches on the same four types). Param 2 is the speed
//! [m/s]: -1 = no change, -2 = back to the parameter's value; 0 changes nothing either.
//! A speed beyond the vehicle's limit (`MPC_XY_VEL_MAX`, `MPC_Z_VEL_MAX_UP`,
//! `MPC_Z_VEL_MAX_DN`) or under 0.1 m/s is clamped, with a STATUSTEXT saying so.
//!
//! An override applies at once, to the leg being flown too, and lasts until the mission
//! is replaced or restarted from its first item. The climb and descent speeds apply to
//! every leg the navigator hands over as a `FlightTask::Line` (mission legs, vertical
//! climbs in the air, RTL's descent to `RTL_DESCEND_ALT`), not to the take-off from the
//! ground (`MPC_TKO_SPEED`) or the final descent of a landing (`MPC_LAND_SPEED`), which
//! have their own parameters.

use super::{AfterFly, Navigator, Step};
use crate::autopilot::mission::MissionItem;

/// MAV_SEVERITY_INFO.
const INFO: u8 = 6;
/// MAV_SEVERITY_WARNING.
const WARNING: u8 = 4;
/// [m/s] the slowest speed an override may set.
const MIN_M_S: f64 = 0.1;

/// Which speed a DO_CHANGE_SPEED sets (MAVLink SPEED_TYPE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SpeedKind {
    Cruise,
    Climb,
    Descent,
}

impl SpeedKind {
    fn name(self) -> &'static str {
        match self {
            SpeedKind::Cruise => "cruise",
            SpeedKind::Climb => "climb",
            SpeedKind::Descent => "descent",
        }
    }
}

impl Navigator {
    /// [m/s] horizontal cruise speed: DO_CHANGE_SPEED's, else `MPC_XY_CRUISE`.
    pub(super) fn cruise(&self) -> f64 {
        self.cruise_override_m_s.unwrap_or(self.cfg.cruise_m_s)
    }

    /// [m/s] climb speed of legs: DO_CHANGE_SPEED's, else `MPC_Z_V_AUTO_UP`.
    pub(super) fn up_speed(&self) -> f64 {
        self.up_override_m_s.unwrap_or(self.cfg.up_m_s)
    }

    /// [m/s] descent speed of legs: DO_CHANGE_SPEED's, else `MPC_Z_V_AUTO_DN`.
    pub(super) fn down_speed(&self) -> f64 {
        self.down_override_m_s.unwrap_or(self.cfg.down_m_s)
    }

    /// Forget every DO_CHANGE_SPEED (a new mission, or the mission restarted).
    pub(super) fn clear_speed_overrides(&mut self) {
        self.cruise_override_m_s = None;
        self.up_override_m_s = None;
        self.down_override_m_s = None;
    }

    /// Override the cruise speed [m/s] (DO_CHANGE_SPEED as a command); `None` = back to
    /// `MPC_XY_CRUISE`. Applies to the leg being flown from the next update on.
    pub fn set_cruise_speed(&mut self, speed_m_s: Option<f64>) {
        self.cruise_override_m_s = speed_m_s;
        self.cruise_to_leg();
    }

    /// DO_CHANGE_SPEED as a command (COMMAND_LONG/INT), in any mode: `speed_type` as the
    /// mission item's param 1, `speed_m_s` > 0 sets, 0 changes nothing, `None` = back to
    /// the default. The same semantics and clamps as the mission item (module doc).
    pub fn change_speed_now(
        &mut self,
        speed_type: u8,
        speed_m_s: Option<f64>,
    ) -> Result<(), String> {
        if speed_type > 3 {
            return Err(format!("DO_CHANGE_SPEED: speed type {speed_type} unknown"));
        }
        self.apply_speed_change(f64::from(speed_type), Some(speed_m_s.unwrap_or(-2.0)));
        Ok(())
    }

    /// Carry out a DO_CHANGE_SPEED mission item (see the module doc).
    pub(super) fn change_speed(&mut self, it: &MissionItem) {
        self.apply_speed_change(it.param(1).unwrap_or(1.0), it.param(2));
    }

    /// DO_CHANGE_SPEED with param 1 `speed_type` and param 2 `speed` (see the module doc).
    fn apply_speed_change(&mut self, speed_type: f64, speed: Option<f64>) {
        let kind = match speed_type {
            0.0 | 1.0 => SpeedKind::Cruise,
            2.0 => SpeedKind::Climb,
            3.0 => SpeedKind::Descent,
            k => {
                self.text(
                    WARNING,
                    format!("DO_CHANGE_SPEED: speed type {k} unknown, ignored"),
                );
                return;
            }
        };
        let (default_m_s, max_m_s, max_name) = match kind {
            SpeedKind::Cruise => (self.cfg.cruise_m_s, self.cfg.xy_max_m_s, "MPC_XY_VEL_MAX"),
            SpeedKind::Climb => (self.cfg.up_m_s, self.cfg.up_max_m_s, "MPC_Z_VEL_MAX_UP"),
            SpeedKind::Descent => (self.cfg.down_m_s, self.cfg.down_max_m_s, "MPC_Z_VEL_MAX_DN"),
        };
        let what = kind.name();
        let set = match speed {
            Some(v) if v > 0.0 => {
                let s = v.clamp(MIN_M_S, max_m_s);
                if s != v {
                    // The value first: STATUSTEXT keeps 50 bytes.
                    let limit = if v > max_m_s { max_name } else { "minimum" };
                    self.text(
                        WARNING,
                        format!("DO_CHANGE_SPEED: {what} {v} m/s clamped to {s} m/s ({limit})"),
                    );
                } else {
                    self.text(INFO, format!("DO_CHANGE_SPEED: {what} {s} m/s"));
                }
                Some(s)
            }
            Some(-2.0) => {
                self.text(
                    INFO,
                    format!("DO_CHANGE_SPEED: {what} back to default {default_m_s} m/s"),
                );
                None
            }
            // -1 (and 0): no change.
            _ => return,
        };
        match kind {
            SpeedKind::Cruise => {
                self.cruise_override_m_s = set;
                self.cruise_to_leg();
            }
            // Read at every tick by the leg being flown (`leg_speed_m_s`).
            SpeedKind::Climb => self.up_override_m_s = set,
            SpeedKind::Descent => self.down_override_m_s = set,
        }
    }

    /// A leg being flown at the cruise speed (mission legs, the approach of a landing,
    /// RTL's return) takes the current cruise speed; its end speed is kept at or below
    /// it. A reposition at its own speed and RTL's descent keep theirs.
    fn cruise_to_leg(&mut self) {
        let cruise = self.cruise();
        if let Step::Fly {
            cruise_m_s,
            end_m_s,
            then: AfterFly::Item { .. } | AfterFly::Land | AfterFly::RtlHome,
            ..
        } = &mut self.step
        {
            *cruise_m_s = cruise;
            *end_m_s = end_m_s.min(cruise);
        }
    }
}
