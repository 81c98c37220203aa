//! The commander: arming, flight modes and the vehicle's state machine
//! (disarmed → armed → takeoff → mission / hold / goto / offboard / manual → return →
//! land → landed → disarm), on the simulated clock.
//!
//! Decisions here are pure functions of the commander's own state and the request, so they
//! can be tested without a plant.

use crate::autopilot::command::CommandResult;
use crate::autopilot::params::{ParamDef, ParamKind};
use crate::autopilot::status::{FlightMode, LandedState};

/// Commander parameters (PX4 names).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "COM_DISARM_PRFLT",
        kind: ParamKind::Float,
        default: 10.0,
        min: -1.0,
        max: 20.0,
        unit: "s",
        description:
            "Auto-disarm if armed on the ground and not taken off within this time (-1 = off)",
    },
    ParamDef {
        name: "COM_DISARM_LAND",
        kind: ParamKind::Float,
        default: 2.0,
        min: -1.0,
        max: 20.0,
        unit: "s",
        description: "Auto-disarm this long after landing (-1 = off)",
    },
    ParamDef {
        name: "COM_OF_LOSS_T",
        kind: ParamKind::Float,
        default: 0.5,
        min: 0.0,
        max: 60.0,
        unit: "s",
        description: "Offboard setpoints older than this are lost: the vehicle holds position",
    },
    ParamDef {
        name: "COM_RC_LOSS_T",
        kind: ParamKind::Float,
        default: 0.5,
        min: 0.0,
        max: 35.0,
        unit: "s",
        description: "Manual input older than this is lost: the vehicle holds position",
    },
    ParamDef {
        name: "COM_ARM_WO_GPS",
        kind: ParamKind::Int,
        default: 0.0,
        min: 0.0,
        max: 1.0,
        unit: "",
        description: "Allow arming without a GPS fix (1) or not (0)",
    },
    ParamDef {
        name: "BAT_LOW_THR",
        kind: ParamKind::Float,
        default: 0.15,
        min: 0.12,
        max: 0.5,
        unit: "",
        description: "Low battery: remaining charge (0..1) below which a warning is sent",
    },
    ParamDef {
        name: "BAT_CRIT_THR",
        kind: ParamKind::Float,
        default: 0.07,
        min: 0.05,
        max: 0.25,
        unit: "",
        description: "Critical battery: remaining charge (0..1) that triggers COM_LOW_BAT_ACT",
    },
    ParamDef {
        name: "BAT_EMERGEN_THR",
        kind: ParamKind::Float,
        default: 0.05,
        min: 0.03,
        max: 0.1,
        unit: "",
        description: "Emergency battery: remaining charge (0..1) below which the vehicle lands",
    },
    ParamDef {
        name: "COM_LOW_BAT_ACT",
        kind: ParamKind::Int,
        default: 3.0,
        min: 0.0,
        max: 3.0,
        unit: "",
        description:
            "Battery failsafe: 0 warning, 2 land, 3 return at critical then land at emergency (1 = return at both, PX4's legacy value)",
    },
];

/// The commander's parameters, read from the store once per change (the hot per-tick
/// checks must not look names up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommanderParams {
    /// [s] COM_DISARM_PRFLT (< 0 = off).
    pub disarm_preflight_s: f64,
    /// [s] COM_DISARM_LAND (< 0 = off).
    pub disarm_land_s: f64,
    /// [µs] COM_OF_LOSS_T.
    pub offboard_loss_us: u64,
    /// [µs] COM_RC_LOSS_T.
    pub manual_loss_us: u64,
    /// COM_ARM_WO_GPS.
    pub arm_without_gps: bool,
    /// BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR (remaining charge 0..1).
    pub bat_low: f64,
    pub bat_critical: f64,
    pub bat_emergency: f64,
    /// COM_LOW_BAT_ACT.
    pub low_bat_action: i64,
}

impl CommanderParams {
    /// Read from `p`.
    pub fn from_store(p: &crate::autopilot::params::ParamStore) -> Self {
        let us = |name: &str| (p.get(name).max(0.0) * 1e6) as u64;
        Self {
            disarm_preflight_s: p.get("COM_DISARM_PRFLT"),
            disarm_land_s: p.get("COM_DISARM_LAND"),
            offboard_loss_us: us("COM_OF_LOSS_T"),
            manual_loss_us: us("COM_RC_LOSS_T"),
            arm_without_gps: p.get("COM_ARM_WO_GPS") != 0.0,
            bat_low: p.get("BAT_LOW_THR"),
            bat_critical: p.get("BAT_CRIT_THR"),
            bat_emergency: p.get("BAT_EMERGEN_THR"),
            low_bat_action: p.get("COM_LOW_BAT_ACT") as i64,
        }
    }
}

/// Battery state as the failsafe sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum BatteryLevel {
    Ok,
    Low,
    Critical,
    Emergency,
}

/// Classify the remaining charge (0..1) against BAT_LOW_THR / BAT_CRIT_THR / BAT_EMERGEN_THR.
pub fn battery_level(remaining: f64, low: f64, critical: f64, emergency: f64) -> BatteryLevel {
    if remaining < emergency {
        BatteryLevel::Emergency
    } else if remaining < critical {
        BatteryLevel::Critical
    } else if remaining < low {
        BatteryLevel::Low
    } else {
        BatteryLevel::Ok
    }
}

/// The commander's view of the vehicle when it decides on a request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CommanderState {
    pub armed: bool,
    pub mode: FlightMode,
    pub landed: LandedState,
    pub gps_fix: bool,
    pub home_set: bool,
    pub crashed: bool,
    pub mission_count: u16,
    /// Fresh offboard setpoint available.
    pub offboard_fresh: bool,
    /// Latest manual throttle, if sticks are streaming.
    pub manual_throttle: Option<f64>,
    /// COM_ARM_WO_GPS.
    pub arm_without_gps: bool,
}

impl CommanderState {
    /// True while the vehicle is on the ground (or was never airborne).
    pub fn on_ground(&self) -> bool {
        self.landed == LandedState::OnGround
    }
}

/// May the vehicle arm now? `force` skips the pre-arm checks (not the crash check).
pub fn check_arm(s: &CommanderState, force: bool) -> CommandResult {
    if s.armed {
        return CommandResult::Accepted;
    }
    if s.crashed {
        return CommandResult::Denied("Arming denied: vehicle crashed".into());
    }
    if force {
        return CommandResult::Accepted;
    }
    if !s.gps_fix && !s.arm_without_gps {
        return CommandResult::TemporarilyRejected("Arming denied: no GPS fix yet".into());
    }
    if !s.home_set {
        return CommandResult::TemporarilyRejected("Arming denied: home position not set".into());
    }
    if matches!(
        s.mode,
        FlightMode::Manual | FlightMode::Altitude | FlightMode::Position
    ) {
        if let Some(t) = s.manual_throttle {
            let limit = if s.mode == FlightMode::Manual {
                0.1
            } else {
                0.6
            };
            if t > limit {
                return CommandResult::Denied(format!(
                    "Arming denied: throttle {:.0}% above {:.0}%",
                    t * 100.0,
                    limit * 100.0
                ));
            }
        }
    }
    if s.mode == FlightMode::Offboard && !s.offboard_fresh {
        return CommandResult::Denied("Arming denied: no offboard setpoint".into());
    }
    if matches!(s.mode, FlightMode::ReturnToLaunch | FlightMode::Land) {
        return CommandResult::Denied(format!("Arming denied: not possible in {:?} mode", s.mode));
    }
    CommandResult::Accepted
}

/// May the vehicle disarm now? In the air only with `force` (kill).
pub fn check_disarm(s: &CommanderState, force: bool) -> CommandResult {
    if !s.armed || force || s.on_ground() {
        CommandResult::Accepted
    } else {
        CommandResult::Denied("Disarming denied: vehicle in air (use force to kill motors)".into())
    }
}

/// May the vehicle switch to `mode` now?
pub fn check_mode(s: &CommanderState, mode: FlightMode) -> CommandResult {
    match mode {
        FlightMode::Mission if s.mission_count == 0 => {
            CommandResult::Denied("Mission rejected: no mission uploaded".into())
        }
        FlightMode::ReturnToLaunch if !s.home_set => {
            CommandResult::Denied("RTL rejected: home position not set".into())
        }
        FlightMode::Offboard if !s.offboard_fresh => {
            CommandResult::Denied("Offboard rejected: no recent offboard setpoint".into())
        }
        FlightMode::FollowTarget if !s.armed || s.on_ground() => {
            CommandResult::Denied("Follow target rejected: vehicle not flying".into())
        }
        FlightMode::Takeoff if !s.armed => {
            CommandResult::Denied("Takeoff rejected: vehicle not armed".into())
        }
        FlightMode::Takeoff
        | FlightMode::Land
        | FlightMode::ReturnToLaunch
        | FlightMode::Mission
        | FlightMode::Hold
        | FlightMode::Position
        | FlightMode::Altitude
            if !s.gps_fix && mode != FlightMode::Altitude =>
        {
            CommandResult::TemporarilyRejected(format!("{mode:?} rejected: no GPS fix"))
        }
        _ => CommandResult::Accepted,
    }
}

/// May the vehicle take off now?
pub fn check_takeoff(s: &CommanderState, alt_above_home_m: f64) -> CommandResult {
    if !s.armed {
        return CommandResult::Denied("Takeoff denied: vehicle not armed".into());
    }
    if !s.home_set {
        return CommandResult::TemporarilyRejected("Takeoff denied: home position not set".into());
    }
    if !(alt_above_home_m.is_finite() && alt_above_home_m >= 1.0) {
        return CommandResult::Denied(format!(
            "Takeoff denied: altitude {alt_above_home_m:.1} m above home is below 1 m"
        ));
    }
    if alt_above_home_m > 10_000.0 {
        return CommandResult::Denied(format!(
            "Takeoff denied: altitude {alt_above_home_m:.0} m above home is too high"
        ));
    }
    CommandResult::Accepted
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ready() -> CommanderState {
        CommanderState {
            armed: false,
            mode: FlightMode::Hold,
            landed: LandedState::OnGround,
            gps_fix: true,
            home_set: true,
            crashed: false,
            mission_count: 0,
            offboard_fresh: false,
            manual_throttle: None,
            arm_without_gps: false,
        }
    }

    #[test]
    fn arming_checks() {
        assert_eq!(check_arm(&ready(), false), CommandResult::Accepted);
        let no_gps = CommanderState {
            gps_fix: false,
            ..ready()
        };
        assert!(matches!(
            check_arm(&no_gps, false),
            CommandResult::TemporarilyRejected(_)
        ));
        assert_eq!(check_arm(&no_gps, true), CommandResult::Accepted);
        let crashed = CommanderState {
            crashed: true,
            ..ready()
        };
        assert!(matches!(
            check_arm(&crashed, true),
            CommandResult::Denied(_)
        ));
        let throttle_up = CommanderState {
            mode: FlightMode::Manual,
            manual_throttle: Some(0.5),
            ..ready()
        };
        assert!(matches!(
            check_arm(&throttle_up, false),
            CommandResult::Denied(_)
        ));
    }

    #[test]
    fn disarm_in_air_needs_force() {
        let flying = CommanderState {
            armed: true,
            landed: LandedState::InAir,
            ..ready()
        };
        assert!(matches!(
            check_disarm(&flying, false),
            CommandResult::Denied(_)
        ));
        assert_eq!(check_disarm(&flying, true), CommandResult::Accepted);
        let landed = CommanderState {
            armed: true,
            ..ready()
        };
        assert_eq!(check_disarm(&landed, false), CommandResult::Accepted);
    }

    #[test]
    fn mode_checks() {
        assert!(matches!(
            check_mode(&ready(), FlightMode::Mission),
            CommandResult::Denied(_)
        ));
        let with_mission = CommanderState {
            mission_count: 3,
            ..ready()
        };
        assert_eq!(
            check_mode(&with_mission, FlightMode::Mission),
            CommandResult::Accepted
        );
        assert!(matches!(
            check_mode(&ready(), FlightMode::Offboard),
            CommandResult::Denied(_)
        ));
        assert!(matches!(
            check_mode(&ready(), FlightMode::Takeoff),
            CommandResult::Denied(_)
        ));
    }

    #[test]
    fn battery_levels() {
        assert_eq!(battery_level(0.5, 0.15, 0.07, 0.05), BatteryLevel::Ok);
        assert_eq!(battery_level(0.10, 0.15, 0.07, 0.05), BatteryLevel::Low);
        assert_eq!(
            battery_level(0.06, 0.15, 0.07, 0.05),
            BatteryLevel::Critical
        );
        assert_eq!(
            battery_level(0.01, 0.15, 0.07, 0.05),
            BatteryLevel::Emergency
        );
        assert!(BatteryLevel::Critical > BatteryLevel::Low);
    }

    #[test]
    fn takeoff_checks() {
        assert!(matches!(
            check_takeoff(&ready(), 10.0),
            CommandResult::Denied(_)
        ));
        let armed = CommanderState {
            armed: true,
            ..ready()
        };
        assert_eq!(check_takeoff(&armed, 10.0), CommandResult::Accepted);
        assert!(matches!(
            check_takeoff(&armed, 0.2),
            CommandResult::Denied(_)
        ));
        assert!(matches!(
            check_takeoff(&armed, f64::NAN),
            CommandResult::Denied(_)
        ));
    }
}
