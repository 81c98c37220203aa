//! ArduCopter flight-mode numbers (HEARTBEAT `custom_mode`, DO_SET_MODE param 2, SET_MODE
//! `custom_mode`) and how each maps onto this vehicle's [`FlightMode`]s.
//!
//! Numbers and names are ArduCopter's `Mode::Number` (ArduCopter/mode.h, 4.x), the
//! same table pymavlink's `mode_mapping_acm` and MAVProxy use. A mode that has no
//! counterpart here is listed with `None` and refused by name.

use crate::autopilot::status::FlightMode;

/// ArduCopter mode numbers used in code.
pub const STABILIZE: u32 = 0;
pub const ALT_HOLD: u32 = 2;
pub const AUTO: u32 = 3;
pub const GUIDED: u32 = 4;
pub const LOITER: u32 = 5;
pub const RTL: u32 = 6;
pub const LAND: u32 = 9;
pub const POSHOLD: u32 = 16;
pub const BRAKE: u32 = 17;
pub const SMART_RTL: u32 = 21;
/// Reported only (orbit and follow target are entered by command, not selectable here).
pub const CIRCLE: u32 = 7;
pub const FOLLOW: u32 = 23;

/// (number, name, the flight mode that serves it).
///
/// - GUIDED and BRAKE hold position (GUIDED then takes targets: take-off, positions,
///   velocities); LOITER and POSHOLD fly on the sticks with a centred-stick hold.
/// - SMART_RTL returns along the straight line home (no breadcrumb trail), as RTL.
/// - STABILIZE is our self-levelling manual mode; ACRO (rates only), CIRCLE and the
///   rest have no counterpart and are refused.
pub const MODES: &[(u32, &str, Option<FlightMode>)] = &[
    (0, "STABILIZE", Some(FlightMode::Manual)),
    (1, "ACRO", None),
    (2, "ALT_HOLD", Some(FlightMode::Altitude)),
    (3, "AUTO", Some(FlightMode::Mission)),
    (4, "GUIDED", Some(FlightMode::Hold)),
    (5, "LOITER", Some(FlightMode::Position)),
    (6, "RTL", Some(FlightMode::ReturnToLaunch)),
    (7, "CIRCLE", None),
    (9, "LAND", Some(FlightMode::Land)),
    (11, "DRIFT", None),
    (13, "SPORT", None),
    (14, "FLIP", None),
    (15, "AUTOTUNE", None),
    (16, "POSHOLD", Some(FlightMode::Position)),
    (17, "BRAKE", Some(FlightMode::Hold)),
    (18, "THROW", None),
    (19, "AVOID_ADSB", None),
    (20, "GUIDED_NOGPS", None),
    (21, "SMART_RTL", Some(FlightMode::ReturnToLaunch)),
    (22, "FLOWHOLD", None),
    (23, "FOLLOW", None),
    (24, "ZIGZAG", None),
    (25, "SYSTEMID", None),
    (26, "AUTOROTATE", None),
    (27, "AUTO_RTL", None),
    (28, "TURTLE", None),
];

/// Name of mode `num` ("MODE 42" for a number ArduCopter does not have).
pub fn name(num: u32) -> String {
    MODES
        .iter()
        .find(|m| m.0 == num)
        .map_or_else(|| format!("MODE {num}"), |m| m.1.to_string())
}

/// What selecting mode `num` means here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// Served by this flight mode.
    Served(FlightMode),
    /// An ArduCopter mode this vehicle cannot fly.
    NotServed,
    /// Not an ArduCopter mode number.
    Unknown,
}

pub fn lookup(num: u32) -> Lookup {
    match MODES.iter().find(|m| m.0 == num) {
        Some((_, _, Some(f))) => Lookup::Served(*f),
        Some(_) => Lookup::NotServed,
        None => Lookup::Unknown,
    }
}

/// The flight modes during which a selected ArduCopter mode is still the one reported:
/// the autopilot moves between these on its own while ArduCopter stays in the mode
/// (GUIDED's take-off climbs then holds; AUTO holds after the last item; RTL lands).
fn family(num: u32) -> &'static [FlightMode] {
    use FlightMode::*;
    match num {
        GUIDED => &[Hold, Takeoff, Offboard],
        AUTO => &[Mission, Takeoff, Hold],
        LOITER | POSHOLD => &[Position, Hold],
        BRAKE => &[Hold],
        RTL | SMART_RTL => &[ReturnToLaunch, Land],
        STABILIZE => &[Manual],
        ALT_HOLD => &[Altitude],
        LAND => &[Land],
        _ => &[],
    }
}

/// The ArduCopter number for a flight mode entered without a mode selection (a failsafe,
/// a command such as NAV_RETURN_TO_LAUNCH, the end of a take-off).
pub fn default_number(mode: FlightMode) -> u32 {
    match mode {
        FlightMode::Manual => STABILIZE,
        FlightMode::Altitude => ALT_HOLD,
        FlightMode::Position | FlightMode::Hold => LOITER,
        FlightMode::Takeoff | FlightMode::Offboard => GUIDED,
        FlightMode::Mission => AUTO,
        FlightMode::ReturnToLaunch => RTL,
        FlightMode::Land => LAND,
        // PX4's orbit and follow target, entered by DO_ORBIT / FOLLOW_TARGET: the nearest
        // ArduCopter modes by what they fly.
        FlightMode::Orbit => CIRCLE,
        FlightMode::FollowTarget => FOLLOW,
    }
}

/// The reported mode: the selected ArduCopter mode while the flight mode stays in its
/// family, or while the vehicle holds disarmed (ArduCopter stays in RTL or LAND after
/// the landing and disarm; our autopilot switches to hold), else the default number of the flight mode
/// (and the selection is forgotten).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ModeReport {
    selected: Option<u32>,
}

impl ModeReport {
    /// Remember that the client selected `num` (accepted by the autopilot).
    pub fn select(&mut self, num: u32) {
        self.selected = Some(num);
    }

    /// The ArduCopter number to report for flight mode `mode`.
    pub fn number(&mut self, mode: FlightMode, armed: bool) -> u32 {
        match self.selected {
            Some(n) if family(n).contains(&mode) || (!armed && mode == FlightMode::Hold) => n,
            _ => {
                self.selected = None;
                default_number(mode)
            }
        }
    }
}

/// ArduCopter's "mode allows arming" (Mode::allows_arming): the pilot modes and GUIDED;
/// not AUTO (AUTO_OPTIONS default 0), RTL, LAND, BRAKE, SMART_RTL.
pub fn allows_arming(num: u32) -> bool {
    matches!(num, STABILIZE | ALT_HOLD | GUIDED | LOITER | POSHOLD)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_match_arducopter_and_pymavlink() {
        let want = [
            ("STABILIZE", 0),
            ("ACRO", 1),
            ("ALT_HOLD", 2),
            ("AUTO", 3),
            ("GUIDED", 4),
            ("LOITER", 5),
            ("RTL", 6),
            ("CIRCLE", 7),
            ("LAND", 9),
            ("POSHOLD", 16),
            ("BRAKE", 17),
            ("SMART_RTL", 21),
        ];
        for (n, num) in want {
            assert_eq!(name(num), n);
        }
        assert_eq!(lookup(4), Lookup::Served(FlightMode::Hold));
        assert_eq!(lookup(1), Lookup::NotServed);
        assert_eq!(lookup(8), Lookup::Unknown);
        assert_eq!(name(8), "MODE 8");
    }

    #[test]
    fn a_selection_is_reported_while_its_family_lasts() {
        let mut r = ModeReport::default();
        assert_eq!(
            r.number(FlightMode::Hold, true),
            LOITER,
            "no selection: default"
        );
        r.select(GUIDED);
        assert_eq!(r.number(FlightMode::Hold, true), GUIDED);
        assert_eq!(
            r.number(FlightMode::Takeoff, true),
            GUIDED,
            "take-off in GUIDED"
        );
        assert_eq!(
            r.number(FlightMode::Hold, true),
            GUIDED,
            "then holds, still GUIDED"
        );
        assert_eq!(
            r.number(FlightMode::ReturnToLaunch, true),
            RTL,
            "a failsafe RTL"
        );
        assert_eq!(
            r.number(FlightMode::Hold, true),
            LOITER,
            "the selection is gone"
        );
        r.select(SMART_RTL);
        assert_eq!(r.number(FlightMode::ReturnToLaunch, true), SMART_RTL);
        assert_eq!(
            r.number(FlightMode::Land, true),
            SMART_RTL,
            "lands at the end"
        );
        assert_eq!(
            r.number(FlightMode::Hold, false),
            SMART_RTL,
            "stays, disarmed"
        );
        r.select(STABILIZE);
        assert_eq!(r.number(FlightMode::Manual, true), STABILIZE);
        assert_eq!(r.number(FlightMode::Hold, true), LOITER);
    }

    #[test]
    fn arming_modes() {
        for n in [STABILIZE, ALT_HOLD, GUIDED, LOITER, POSHOLD] {
            assert!(allows_arming(n), "{n}");
        }
        for n in [AUTO, RTL, LAND, BRAKE, SMART_RTL] {
            assert!(!allows_arming(n), "{n}");
        }
    }
}
