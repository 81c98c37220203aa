//! Mission item semantics (which params each command needs, what "not set" means) and the
//! checks run when a mission is loaded from a file or uploaded over MAVLink.

use super::cmd::{self, ItemKind};
use super::delay::{NavDelay, TimeOfDay};
use super::item::{ItemError, ItemErrorKind, MissionFrame, MissionItem};

impl MissionItem {
    /// Param `n` (1..=7; 5 = latitude, 6 = longitude, 7 = altitude), `None` when not set
    /// (absent or NaN). Infinite values are returned as they are (validation refuses them).
    pub fn param(&self, n: u8) -> Option<f64> {
        let v = match n {
            1..=4 => self.params[usize::from(n - 1)],
            5 => self.lat_deg,
            6 => self.lon_deg,
            7 => self.alt_m,
            _ => None,
        };
        v.filter(|x| !x.is_nan())
    }

    /// The MAVLink name of the command ("NAV_WAYPOINT"), or "MAV_CMD n" when unknown.
    pub fn command_name(&self) -> String {
        cmd::name(self.command).map_or_else(|| format!("MAV_CMD {}", self.command), str::to_string)
    }

    /// The horizontal target [deg, deg] when this item flies to a place: set for waypoints
    /// and loiters; for NAV_TAKEOFF / NAV_LAND only when set and not 0/0 (as Mission Planner
    /// and MAVProxy write "in place"); `None` for every other command and in the MISSION frame.
    pub fn target_lat_lon_deg(&self) -> Option<(f64, f64)> {
        if !cmd::has_position(self.command) || self.frame == MissionFrame::Mission {
            return None;
        }
        let (lat, lon) = (self.param(5)?, self.param(6)?);
        let optional = matches!(self.command, cmd::NAV_TAKEOFF | cmd::NAV_LAND);
        if optional && lat == 0.0 && lon == 0.0 {
            return None;
        }
        Some((lat, lon))
    }

    /// [m AMSL] the item's altitude given home's altitude [m AMSL]; `None` when not set or
    /// in the MISSION frame.
    pub fn alt_amsl_m(&self, home_alt_amsl_m: f64) -> Option<f64> {
        let z = self.param(7)?;
        match self.frame {
            MissionFrame::Global => Some(z),
            MissionFrame::GlobalRelativeAlt => Some(z + home_alt_amsl_m),
            MissionFrame::Mission => None,
        }
    }
}

impl MissionItem {
    /// What this NAV_DELAY waits for: param 1 ≥ 0 seconds, or param 1 = -1 and a UTC time
    /// of day — param 2 hour 0..23, param 3 minute 0..59 (each -1 or not set = any),
    /// param 4 second 0..59 (required). Whole numbers only. The error names the param.
    pub fn nav_delay(&self) -> Result<NavDelay, ItemError> {
        let d = required(self, 1)?;
        if d >= 0.0 {
            return Ok(NavDelay::For { delay_s: d });
        }
        if d != -1.0 {
            return Err(invalid(
                1,
                format!("NAV_DELAY delay {d} s: must be >= 0, or -1 for a time of day"),
            ));
        }
        let field =
            |n: u8, what: &str, max: u8, may_ignore: bool| -> Result<Option<u8>, ItemError> {
                let ignore = if may_ignore {
                    format!(" (-1 = any {what})")
                } else {
                    String::new()
                };
                match self.param(n) {
                    None | Some(-1.0) if may_ignore => Ok(None),
                    None => Err(invalid(
                        n,
                        format!("NAV_DELAY by time of day needs the {what} in param{n} (not set)"),
                    )),
                    Some(v) if v.fract() != 0.0 || !(0.0..=f64::from(max)).contains(&v) => Err(
                        invalid(n, format!("NAV_DELAY {what} {v} outside 0..{max}{ignore}")),
                    ),
                    Some(v) => Ok(Some(v as u8)),
                }
            };
        let hour = field(2, "hour", 23, true)?;
        let minute = field(3, "minute", 59, true)?;
        let second = field(4, "second", 59, false)?.unwrap_or(0);
        Ok(NavDelay::Until(TimeOfDay {
            hour,
            minute,
            second,
        }))
    }
}

fn invalid(n: u8, reason: String) -> ItemError {
    ItemError {
        kind: ItemErrorKind::InvalidParam(n),
        reason,
    }
}

fn param_label(n: u8) -> String {
    match n {
        5 => "latitude".into(),
        6 => "longitude".into(),
        7 => "altitude".into(),
        _ => format!("param{n}"),
    }
}

fn required(it: &MissionItem, n: u8) -> Result<f64, ItemError> {
    it.param(n).ok_or_else(|| {
        invalid(
            n,
            format!("{} needs {} (not set)", it.command_name(), param_label(n)),
        )
    })
}

fn non_negative(it: &MissionItem, n: u8, what: &str) -> Result<(), ItemError> {
    match it.param(n) {
        Some(v) if v < 0.0 => Err(invalid(n, format!("{what} {v} is negative"))),
        _ => Ok(()),
    }
}

/// Check one item on its own: known command, accepted frame, every param finite where set,
/// latitude/longitude in range, the params the command needs present.
pub fn validate_item(it: &MissionItem) -> Result<(), ItemError> {
    let Some(kind) = cmd::kind(it.command) else {
        return Err(ItemError {
            kind: ItemErrorKind::UnsupportedCommand,
            reason: format!("unsupported command {}", it.command),
        });
    };
    for n in 1..=7u8 {
        if let Some(v) = it.param(n) {
            if !v.is_finite() {
                return Err(invalid(n, format!("{} {v} is not finite", param_label(n))));
            }
        }
    }
    if let Some(lat) = it.param(5) {
        if !(-90.0..=90.0).contains(&lat) {
            return Err(invalid(5, format!("latitude {lat} outside -90..90")));
        }
    }
    if let Some(lon) = it.param(6) {
        if !(-180.0..=180.0).contains(&lon) {
            return Err(invalid(6, format!("longitude {lon} outside -180..180")));
        }
    }
    let global = it.frame != MissionFrame::Mission;
    let needs_global = || -> Result<(), ItemError> {
        if global {
            Ok(())
        } else {
            Err(ItemError {
                kind: ItemErrorKind::UnsupportedFrame,
                reason: format!("{} needs a global frame, not MISSION", it.command_name()),
            })
        }
    };
    match it.command {
        cmd::NAV_WAYPOINT | cmd::NAV_LOITER_UNLIM | cmd::NAV_LOITER_TIME => {
            needs_global()?;
            for n in 5..=7 {
                required(it, n)?;
            }
            if it.command == cmd::NAV_LOITER_TIME {
                required(it, 1)?;
                non_negative(it, 1, "loiter time")?;
            } else if it.command == cmd::NAV_WAYPOINT {
                non_negative(it, 1, "hold time")?;
                non_negative(it, 2, "acceptance radius")?;
            }
        }
        cmd::NAV_TAKEOFF => needs_global()?,
        cmd::NAV_LAND | cmd::NAV_RETURN_TO_LAUNCH => {}
        cmd::NAV_DELAY => {
            it.nav_delay()?;
        }
        cmd::CONDITION_DELAY => {
            required(it, 1)?;
            non_negative(it, 1, "delay")?;
        }
        cmd::DO_JUMP => {
            let target = required(it, 1)?;
            if target < 0.0 || target.fract() != 0.0 || target > f64::from(u16::MAX) {
                return Err(invalid(
                    1,
                    format!("DO_JUMP target {target} is not an item number"),
                ));
            }
            let repeat = it.param(2).unwrap_or(0.0);
            if repeat < -1.0 || repeat.fract() != 0.0 || repeat > f64::from(u16::MAX) {
                return Err(invalid(
                    2,
                    format!("DO_JUMP repeat count {repeat} is not -1 or a count"),
                ));
            }
        }
        cmd::DO_CHANGE_SPEED => {
            let kind = it.param(1).unwrap_or(1.0);
            if !matches!(kind, 0.0 | 1.0 | 2.0 | 3.0) {
                return Err(invalid(
                    1,
                    format!("DO_CHANGE_SPEED speed type {kind} is not 0 (airspeed), 1 (ground speed), 2 (climb) or 3 (descent)"),
                ));
            }
            let v = required(it, 2)?;
            if v < 0.0 && v != -1.0 && v != -2.0 {
                return Err(invalid(
                    2,
                    format!("DO_CHANGE_SPEED speed {v} m/s: must be >= 0, -1 (no change) or -2 (default)"),
                ));
            }
        }
        cmd::DO_SET_HOME => {
            if it.param(1) != Some(1.0) {
                needs_global()?;
                for n in 5..=7 {
                    required(it, n)?;
                }
            }
        }
        cmd::DO_SET_CAM_TRIGG_DIST => non_negative(it, 1, "trigger distance")?,
        _ => debug_assert!(kind != ItemKind::Nav),
    }
    Ok(())
}

/// Check a whole mission: every item, then the references between items (DO_JUMP targets
/// must be another item of the mission). The error carries the 0-based item index.
pub fn validate_mission(items: &[MissionItem]) -> Result<(), (u16, ItemError)> {
    if items.len() > usize::from(u16::MAX) {
        let e = ItemError {
            kind: ItemErrorKind::InvalidSequence,
            reason: format!("{} items: at most {} fit MAVLink", items.len(), u16::MAX),
        };
        return Err((u16::MAX, e));
    }
    for (i, it) in items.iter().enumerate() {
        let seq = i as u16;
        validate_item(it).map_err(|e| (seq, e))?;
        if it.command == cmd::DO_JUMP {
            let target = it.param(1).unwrap_or(0.0) as usize;
            if target >= items.len() || target == i {
                let reason = if target == i {
                    format!("DO_JUMP at {i} targets itself")
                } else {
                    format!(
                        "DO_JUMP target {target} is outside the mission ({} items)",
                        items.len()
                    )
                };
                return Err((
                    seq,
                    ItemError {
                        kind: ItemErrorKind::InvalidSequence,
                        reason,
                    },
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(command: u16, frame: MissionFrame, p: [Option<f64>; 7]) -> MissionItem {
        MissionItem {
            command,
            frame,
            params: [p[0], p[1], p[2], p[3]],
            lat_deg: p[4],
            lon_deg: p[5],
            alt_m: p[6],
            autocontinue: true,
        }
    }

    #[test]
    fn waypoint_checks() {
        let ok = MissionItem::waypoint(44.3, 20.4, 30.0);
        assert_eq!(validate_item(&ok), Ok(()));
        let mut bad = ok.clone();
        bad.lat_deg = Some(95.0);
        let e = validate_item(&bad).unwrap_err();
        assert_eq!(e.kind, ItemErrorKind::InvalidParam(5));
        assert_eq!(e.reason, "latitude 95 outside -90..90");
        bad = ok.clone();
        bad.lon_deg = Some(-180.5);
        assert_eq!(
            validate_item(&bad).unwrap_err().kind,
            ItemErrorKind::InvalidParam(6)
        );
        bad = ok.clone();
        bad.alt_m = Some(f64::INFINITY);
        assert_eq!(
            validate_item(&bad).unwrap_err().kind,
            ItemErrorKind::InvalidParam(7)
        );
        bad = ok.clone();
        bad.alt_m = Some(f64::NAN); // NaN = not set, but a waypoint needs an altitude
        let e = validate_item(&bad).unwrap_err();
        assert_eq!(e.kind, ItemErrorKind::InvalidParam(7));
        assert_eq!(e.reason, "NAV_WAYPOINT needs altitude (not set)");
        bad = ok.clone();
        bad.params[0] = Some(-1.0);
        assert_eq!(
            validate_item(&bad).unwrap_err().kind,
            ItemErrorKind::InvalidParam(1)
        );
        bad = ok.clone();
        bad.params[3] = Some(f64::NAN); // yaw not set: fine
        assert_eq!(validate_item(&bad), Ok(()));
        bad.frame = MissionFrame::Mission;
        assert_eq!(
            validate_item(&bad).unwrap_err().kind,
            ItemErrorKind::UnsupportedFrame
        );
    }

    #[test]
    fn every_accepted_command_validates_with_typical_params() {
        use MissionFrame::*;
        let n = None;
        let s = Some;
        let pos = |c, p1| {
            item(
                c,
                GlobalRelativeAlt,
                [p1, n, n, n, s(44.3), s(20.4), s(20.0)],
            )
        };
        let nopos = |c, p1, p2| item(c, Mission, [p1, p2, n, n, n, n, n]);
        let good = [
            pos(cmd::NAV_WAYPOINT, s(0.0)),
            pos(cmd::NAV_LOITER_UNLIM, n),
            pos(cmd::NAV_LOITER_TIME, s(10.0)),
            nopos(cmd::NAV_RETURN_TO_LAUNCH, n, n),
            nopos(cmd::NAV_LAND, n, n),
            pos(cmd::NAV_LAND, n),
            pos(cmd::NAV_TAKEOFF, n),
            nopos(cmd::NAV_DELAY, s(3.0), n),
            nopos(cmd::CONDITION_DELAY, s(3.0), n),
            nopos(cmd::DO_JUMP, s(0.0), s(2.0)),
            nopos(cmd::DO_CHANGE_SPEED, s(1.0), s(5.0)),
            nopos(cmd::DO_CHANGE_SPEED, s(2.0), s(1.5)),
            nopos(cmd::DO_CHANGE_SPEED, s(3.0), s(-2.0)),
            nopos(cmd::DO_CHANGE_SPEED, n, s(-1.0)),
            nopos(cmd::DO_SET_HOME, s(1.0), n),
            pos(cmd::DO_SET_HOME, s(0.0)),
            nopos(cmd::DO_MOUNT_CONTROL, s(-45.0), n),
            nopos(cmd::DO_SET_CAM_TRIGG_DIST, s(25.0), n),
            nopos(cmd::DO_GIMBAL_MANAGER_PITCHYAW, s(-90.0), s(0.0)),
            nopos(cmd::DO_GIMBAL_MANAGER_CONFIGURE, s(-2.0), s(-2.0)),
            nopos(cmd::IMAGE_START_CAPTURE, s(0.0), s(2.0)),
            nopos(cmd::IMAGE_STOP_CAPTURE, s(0.0), n),
            nopos(cmd::VIDEO_START_CAPTURE, s(0.0), n),
            nopos(cmd::VIDEO_STOP_CAPTURE, s(0.0), n),
        ];
        for it in &good {
            assert_eq!(validate_item(it), Ok(()), "{}", it.command_name());
        }
        let bad = [
            (
                nopos(cmd::NAV_LOITER_TIME, n, n),
                ItemErrorKind::UnsupportedFrame,
            ),
            (pos(cmd::NAV_LOITER_TIME, n), ItemErrorKind::InvalidParam(1)),
            (
                nopos(cmd::NAV_DELAY, s(-3.0), n),
                ItemErrorKind::InvalidParam(1),
            ),
            (
                nopos(cmd::DO_CHANGE_SPEED, s(4.0), s(5.0)),
                ItemErrorKind::InvalidParam(1),
            ),
            (
                nopos(cmd::DO_CHANGE_SPEED, s(2.0), s(-3.0)),
                ItemErrorKind::InvalidParam(2),
            ),
            (
                nopos(cmd::CONDITION_DELAY, n, n),
                ItemErrorKind::InvalidParam(1),
            ),
            (
                nopos(cmd::DO_JUMP, s(1.5), n),
                ItemErrorKind::InvalidParam(1),
            ),
            (
                nopos(cmd::DO_JUMP, s(1.0), s(-3.0)),
                ItemErrorKind::InvalidParam(2),
            ),
            (
                nopos(cmd::DO_CHANGE_SPEED, s(1.0), n),
                ItemErrorKind::InvalidParam(2),
            ),
            (
                nopos(cmd::DO_SET_HOME, s(0.0), n),
                ItemErrorKind::UnsupportedFrame,
            ),
            (
                nopos(cmd::DO_SET_CAM_TRIGG_DIST, s(-1.0), n),
                ItemErrorKind::InvalidParam(1),
            ),
            (nopos(31000, n, n), ItemErrorKind::UnsupportedCommand),
        ];
        for (it, kind) in &bad {
            assert_eq!(
                validate_item(it).map_err(|e| e.kind),
                Err(*kind),
                "{}",
                it.command_name()
            );
        }
        let e = validate_item(&nopos(31000, n, n)).unwrap_err();
        assert_eq!(e.reason, "unsupported command 31000");
    }

    #[test]
    fn takeoff_and_land_positions_are_optional_and_zero_means_in_place() {
        let n = None;
        let s = Some;
        let mut t = item(
            cmd::NAV_TAKEOFF,
            MissionFrame::GlobalRelativeAlt,
            [n, n, n, n, s(0.0), s(0.0), s(10.0)],
        );
        assert_eq!(t.target_lat_lon_deg(), None);
        assert_eq!(t.alt_amsl_m(100.0), Some(110.0));
        t.frame = MissionFrame::Global;
        assert_eq!(t.alt_amsl_m(100.0), Some(10.0));
        let w = MissionItem::waypoint(0.0, 0.0, 5.0);
        assert_eq!(w.target_lat_lon_deg(), Some((0.0, 0.0)));
    }

    #[test]
    fn jump_targets_must_be_in_the_mission() {
        let wp = MissionItem::waypoint(44.3, 20.4, 30.0);
        let jump = |t: f64| {
            item(
                cmd::DO_JUMP,
                MissionFrame::Mission,
                [Some(t), Some(1.0), None, None, None, None, None],
            )
        };
        assert_eq!(validate_mission(&[wp.clone(), jump(0.0)]), Ok(()));
        let (seq, e) = validate_mission(&[wp.clone(), jump(5.0)]).unwrap_err();
        assert_eq!((seq, e.kind), (1, ItemErrorKind::InvalidSequence));
        assert_eq!(
            e.reason,
            "DO_JUMP target 5 is outside the mission (2 items)"
        );
        let (seq, e) = validate_mission(&[wp, jump(1.0)]).unwrap_err();
        assert_eq!((seq, e.kind), (1, ItemErrorKind::InvalidSequence));
    }

    fn nav_delay(p: [f64; 4]) -> MissionItem {
        item(
            cmd::NAV_DELAY,
            MissionFrame::Mission,
            [
                Some(p[0]),
                Some(p[1]),
                Some(p[2]),
                Some(p[3]),
                None,
                None,
                None,
            ],
        )
    }

    #[test]
    fn nav_delay_by_time_of_day_is_accepted_in_range() {
        use crate::autopilot::mission::delay::{NavDelay, TimeOfDay};
        let tod = |hour, minute, second| {
            NavDelay::Until(TimeOfDay {
                hour,
                minute,
                second,
            })
        };
        assert_eq!(
            nav_delay([-1.0, 23.0, 59.0, 59.0]).nav_delay(),
            Ok(tod(Some(23), Some(59), 59))
        );
        assert_eq!(
            nav_delay([-1.0, -1.0, 30.0, 0.0]).nav_delay(),
            Ok(tod(None, Some(30), 0))
        );
        assert_eq!(
            nav_delay([-1.0, -1.0, -1.0, 0.0]).nav_delay(),
            Ok(tod(None, None, 0))
        );
        // Hour and minute not set (NaN) = ignored, as -1.
        let mut it = nav_delay([-1.0, 0.0, 0.0, 12.0]);
        it.params[1] = None;
        it.params[2] = None;
        assert_eq!(it.nav_delay(), Ok(tod(None, None, 12)));
        assert_eq!(
            nav_delay([2.5, 0.0, 0.0, 0.0]).nav_delay(),
            Ok(NavDelay::For { delay_s: 2.5 })
        );
    }

    #[test]
    fn nav_delay_by_time_of_day_out_of_range_is_refused_with_item_number() {
        let wp = MissionItem::waypoint(44.3, 20.4, 30.0);
        let cases = [
            (
                [-1.0, 24.0, 0.0, 0.0],
                2,
                "NAV_DELAY hour 24 outside 0..23 (-1 = any hour)",
            ),
            (
                [-1.0, 12.5, 0.0, 0.0],
                2,
                "NAV_DELAY hour 12.5 outside 0..23 (-1 = any hour)",
            ),
            (
                [-1.0, -2.0, 0.0, 0.0],
                2,
                "NAV_DELAY hour -2 outside 0..23 (-1 = any hour)",
            ),
            (
                [-1.0, 3.0, 60.0, 0.0],
                3,
                "NAV_DELAY minute 60 outside 0..59 (-1 = any minute)",
            ),
            (
                [-1.0, 3.0, 7.0, 60.0],
                4,
                "NAV_DELAY second 60 outside 0..59",
            ),
            (
                [-1.0, 3.0, 7.0, -1.0],
                4,
                "NAV_DELAY second -1 outside 0..59",
            ),
            (
                [-1.5, 3.0, 7.0, 0.0],
                1,
                "NAV_DELAY delay -1.5 s: must be >= 0, or -1 for a time of day",
            ),
        ];
        for (p, n, reason) in cases {
            let (seq, e) = validate_mission(&[wp.clone(), wp.clone(), nav_delay(p)]).unwrap_err();
            assert_eq!((seq, e.kind), (2, ItemErrorKind::InvalidParam(n)), "{p:?}");
            assert_eq!(e.reason, reason);
        }
        let mut it = nav_delay([-1.0, 3.0, 7.0, 0.0]);
        it.params[3] = None;
        let e = validate_item(&it).unwrap_err();
        assert_eq!(e.kind, ItemErrorKind::InvalidParam(4));
        assert_eq!(
            e.reason,
            "NAV_DELAY by time of day needs the second in param4 (not set)"
        );
    }
}
