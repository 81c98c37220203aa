//! PX4 flight-mode encoding: HEARTBEAT `custom_mode` = `(main << 16) | (sub << 24)` and
//! the `base_mode` flags PX4 sets per mode; DO_SET_MODE's (main, sub) back to a mode.

use crate::autopilot::status::FlightMode;
use mavlink::dialects::common::MavModeFlag;

/// PX4 main modes.
pub const MAIN_MANUAL: u8 = 1;
pub const MAIN_ALTCTL: u8 = 2;
pub const MAIN_POSCTL: u8 = 3;
pub const MAIN_AUTO: u8 = 4;
pub const MAIN_ACRO: u8 = 5;
pub const MAIN_OFFBOARD: u8 = 6;
pub const MAIN_STABILIZED: u8 = 7;
/// PX4 AUTO sub modes.
pub const SUB_AUTO_READY: u8 = 1;
pub const SUB_AUTO_TAKEOFF: u8 = 2;
pub const SUB_AUTO_LOITER: u8 = 3;
pub const SUB_AUTO_MISSION: u8 = 4;
pub const SUB_AUTO_RTL: u8 = 5;
pub const SUB_AUTO_LAND: u8 = 6;
pub const SUB_AUTO_FOLLOW_TARGET: u8 = 8;
/// PX4 POSCTL sub modes.
pub const SUB_POSCTL_ORBIT: u8 = 1;

/// (main, sub) of a flight mode.
pub fn px4_mode(mode: FlightMode) -> (u8, u8) {
    match mode {
        FlightMode::Manual => (MAIN_MANUAL, 0),
        FlightMode::Altitude => (MAIN_ALTCTL, 0),
        FlightMode::Position => (MAIN_POSCTL, 0),
        FlightMode::Takeoff => (MAIN_AUTO, SUB_AUTO_TAKEOFF),
        FlightMode::Hold => (MAIN_AUTO, SUB_AUTO_LOITER),
        FlightMode::Mission => (MAIN_AUTO, SUB_AUTO_MISSION),
        FlightMode::ReturnToLaunch => (MAIN_AUTO, SUB_AUTO_RTL),
        FlightMode::Land => (MAIN_AUTO, SUB_AUTO_LAND),
        FlightMode::Offboard => (MAIN_OFFBOARD, 0),
        FlightMode::Orbit => (MAIN_POSCTL, SUB_POSCTL_ORBIT),
        FlightMode::FollowTarget => (MAIN_AUTO, SUB_AUTO_FOLLOW_TARGET),
    }
}

/// HEARTBEAT custom_mode of a flight mode.
pub fn custom_mode(mode: FlightMode) -> u32 {
    let (main, sub) = px4_mode(mode);
    (u32::from(main) << 16) | (u32::from(sub) << 24)
}

/// HEARTBEAT base_mode: custom mode always enabled, armed bit, and the mode class flags.
pub fn base_mode(mode: FlightMode, armed: bool) -> MavModeFlag {
    let mut f = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if armed {
        f |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    f |= match mode {
        FlightMode::Manual | FlightMode::Altitude => {
            MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
        }
        FlightMode::Position | FlightMode::Orbit => {
            MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED
        }
        FlightMode::Takeoff
        | FlightMode::Hold
        | FlightMode::Mission
        | FlightMode::ReturnToLaunch
        | FlightMode::Land
        | FlightMode::FollowTarget => {
            MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED
                | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
        }
        FlightMode::Offboard => {
            MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
        }
    };
    f
}

/// The flight mode for a PX4 (main, sub) pair, `None` when this vehicle has no such mode.
/// STABILIZED maps onto MANUAL (our manual mode is self-levelling); AUTO.READY onto hold.
pub fn from_px4(main: u8, sub: u8) -> Option<FlightMode> {
    match (main, sub) {
        (MAIN_MANUAL, _) | (MAIN_STABILIZED, _) => Some(FlightMode::Manual),
        (MAIN_ALTCTL, _) => Some(FlightMode::Altitude),
        (MAIN_POSCTL, 0) => Some(FlightMode::Position),
        (MAIN_AUTO, SUB_AUTO_READY) | (MAIN_AUTO, SUB_AUTO_LOITER) => Some(FlightMode::Hold),
        (MAIN_AUTO, SUB_AUTO_TAKEOFF) => Some(FlightMode::Takeoff),
        (MAIN_AUTO, SUB_AUTO_MISSION) => Some(FlightMode::Mission),
        (MAIN_AUTO, SUB_AUTO_RTL) => Some(FlightMode::ReturnToLaunch),
        (MAIN_AUTO, SUB_AUTO_LAND) => Some(FlightMode::Land),
        (MAIN_AUTO, SUB_AUTO_FOLLOW_TARGET) => Some(FlightMode::FollowTarget),
        // An orbit needs DO_ORBIT's parameters: not a mode to switch into by DO_SET_MODE.
        (MAIN_OFFBOARD, _) => Some(FlightMode::Offboard),
        (MAIN_ACRO, _) => None, // no rate-only mode
        _ => None,
    }
}

/// Decode a HEARTBEAT-style custom_mode into (main, sub).
pub fn split_custom_mode(custom_mode: u32) -> (u8, u8) {
    (
        ((custom_mode >> 16) & 0xFF) as u8,
        ((custom_mode >> 24) & 0xFF) as u8,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn px4_encoding_round_trips_for_every_mode() {
        use FlightMode::*;
        let expect = [
            (Manual, 0x0001_0000u32),
            (Altitude, 0x0002_0000),
            (Position, 0x0003_0000),
            (Takeoff, 0x0204_0000),
            (Hold, 0x0304_0000),
            (Mission, 0x0404_0000),
            (ReturnToLaunch, 0x0504_0000),
            (Land, 0x0604_0000),
            (Offboard, 0x0006_0000),
            (FollowTarget, 0x0804_0000),
        ];
        for (m, cm) in expect {
            assert_eq!(custom_mode(m), cm, "{m:?}");
            let (main, sub) = split_custom_mode(cm);
            assert_eq!(from_px4(main, sub), Some(m));
        }
        // Orbit is reported (POSCTL main, ORBIT sub) but entered only by DO_ORBIT.
        assert_eq!(custom_mode(Orbit), 0x0103_0000);
        assert_eq!(from_px4(MAIN_POSCTL, SUB_POSCTL_ORBIT), None);
        assert_eq!(from_px4(MAIN_ACRO, 0), None);
        assert_eq!(from_px4(MAIN_AUTO, 9), None);
    }

    #[test]
    fn base_mode_tells_armed_and_class() {
        let b = base_mode(FlightMode::Mission, true).bits();
        assert_eq!(b, 1 | 128 | 4 | 8 | 16);
        let b = base_mode(FlightMode::Manual, false).bits();
        assert_eq!(b, 1 | 64 | 16);
    }
}
