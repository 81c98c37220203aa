//! A mission's planned length and duration, as `quadsitl mission check` prints them.
//!
//! The estimate flies the mission on paper: straight legs at the cruise speed (10 m/s,
//! PX4's `MPC_XY_CRUISE` default, or DO_CHANGE_SPEED), climbs at 3 m/s and descents at
//! 1.5 m/s (`MPC_Z_V_AUTO_UP/DN`, or DO_CHANGE_SPEED types 2/3, which can only lower them:
//! the defaults are also the limits `MPC_Z_VEL_MAX_UP/DN`), take-off climbs at 1.5 m/s
//! (`MPC_TKO_SPEED`), the final descent at 0.7 m/s (`MPC_LAND_SPEED`), each leg taking the
//! longer of its horizontal and vertical times; plus hold, loiter and NAV_DELAY times. A
//! CONDITION_DELAY adds nothing (it holds back DO items, not the vehicle), and a NAV_DELAY
//! until a UTC time of day counts 0 s (its wait depends on when the mission is flown;
//! [`Summary::waits_for_utc`] says there is one). RTL climbs to the altitude of PX4's
//! cone rule with the defaults (60 m, `RTL_RETURN_ALT`, farther than 10 m from home;
//! the 45° cone within), flies home and lands. DO_JUMPs are unrolled with their
//! repeat counts. Ground level is taken as home's altitude.

use super::cmd;
use super::delay::NavDelay;
use super::item::MissionItem;
use super::sequence::{repeats_forever, Jump, JumpCounters};
use crate::autopilot::command::GeoPoint;
use crate::geo::LocalFrame;
use crate::Vec3;

/// [m/s] default horizontal cruise speed.
pub const CRUISE_M_S: f64 = 10.0;
const UP_M_S: f64 = 3.0;
const DOWN_M_S: f64 = 1.5;
const TAKEOFF_M_S: f64 = 1.5;
const LAND_M_S: f64 = 0.7;
const TAKEOFF_ALT_M: f64 = 2.5;
const RTL_ALT_M: f64 = 60.0;

/// Planned distance and duration of a mission.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// [m] total 3-D path length from home through every leg (jumps unrolled).
    pub distance_m: f64,
    /// [s] estimated flight time.
    pub time_s: f64,
    /// True when the mission never ends on its own (LOITER_UNLIM, DO_JUMP repeat -1);
    /// distance and time then cover one pass up to that point.
    pub unbounded: bool,
    /// True when the mission ends on the ground (LAND or RTL).
    pub lands: bool,
    /// True when a NAV_DELAY waits for a UTC time of day (counted as 0 s in `time_s`).
    pub waits_for_utc: bool,
}

struct Paper {
    pos: Vec3,
    cruise_m_s: f64,
    /// [m/s] climb speed of legs.
    up_m_s: f64,
    /// [m/s] descent speed of legs.
    down_m_s: f64,
    s: Summary,
}

impl Paper {
    /// A leg to `to`, climbing at `up_m_s` (legs: `self.up_m_s`; take-off: its own).
    fn leg(&mut self, to: Vec3, up_m_s: f64) {
        let d = to - self.pos;
        let h = d.xy().norm();
        let tv = if d.z < 0.0 {
            -d.z / up_m_s
        } else {
            d.z / self.down_m_s
        };
        self.s.distance_m += d.norm();
        self.s.time_s += (h / self.cruise_m_s).max(tv);
        self.pos = to;
    }

    /// DO_CHANGE_SPEED: type 0/1 cruise, 2 climb, 3 descent; -2 back to the default.
    fn change_speed(&mut self, it: &MissionItem) {
        let kind = it.param(1).unwrap_or(1.0);
        let (speed, default, max) = if kind == 2.0 {
            (&mut self.up_m_s, UP_M_S, UP_M_S)
        } else if kind == 3.0 {
            (&mut self.down_m_s, DOWN_M_S, DOWN_M_S)
        } else {
            (&mut self.cruise_m_s, CRUISE_M_S, f64::INFINITY)
        };
        match it.param(2) {
            Some(v) if v > 0.0 => *speed = v.clamp(0.1, max),
            Some(-2.0) => *speed = default,
            _ => {}
        }
    }

    fn land(&mut self) {
        let ground = Vec3::new(self.pos.x, self.pos.y, 0.0);
        let dz = (ground.z - self.pos.z).max(0.0);
        self.s.distance_m += dz;
        self.s.time_s += dz / LAND_M_S;
        self.pos = ground;
        self.s.lands = true;
    }
}

/// Distance and time of `items` flown from `home` (when `None`, from the ground below the
/// first item with a position, altitudes relative to that ground).
pub fn summarize(home: Option<GeoPoint>, items: &[MissionItem]) -> Summary {
    let origin = home.unwrap_or_else(|| {
        let (lat_deg, lon_deg) = items
            .iter()
            .find_map(MissionItem::target_lat_lon_deg)
            .unwrap_or((0.0, 0.0));
        GeoPoint {
            lat_deg,
            lon_deg,
            alt_amsl_m: 0.0,
        }
    });
    let frame = LocalFrame::new(origin);
    let ned_of = |it: &MissionItem, z_default: f64| -> Option<Vec3> {
        let (lat, lon) = it.target_lat_lon_deg()?;
        let alt = it
            .alt_amsl_m(origin.alt_amsl_m)
            .unwrap_or(origin.alt_amsl_m - z_default);
        Some(frame.to_ned(&GeoPoint {
            lat_deg: lat,
            lon_deg: lon,
            alt_amsl_m: alt,
        }))
    };
    let mut p = Paper {
        pos: Vec3::zeros(),
        cruise_m_s: CRUISE_M_S,
        up_m_s: UP_M_S,
        down_m_s: DOWN_M_S,
        s: Summary {
            distance_m: 0.0,
            time_s: 0.0,
            unbounded: false,
            lands: false,
            waits_for_utc: false,
        },
    };
    let mut jumps = JumpCounters::new(items.len());
    let mut i = 0;
    let mut steps = 0usize;
    while i < items.len() && steps < 1_000_000 {
        steps += 1;
        let it = &items[i];
        let hold = it.param(1).unwrap_or(0.0).max(0.0);
        match it.command {
            cmd::NAV_WAYPOINT | cmd::NAV_LOITER_TIME | cmd::NAV_LOITER_UNLIM => {
                if let Some(t) = ned_of(it, p.pos.z) {
                    p.leg(t, p.up_m_s);
                }
                p.s.time_s += hold;
                if it.command == cmd::NAV_LOITER_UNLIM {
                    p.s.unbounded = true;
                    break;
                }
            }
            cmd::NAV_TAKEOFF => {
                let alt_amsl = it
                    .alt_amsl_m(origin.alt_amsl_m)
                    .unwrap_or(origin.alt_amsl_m + TAKEOFF_ALT_M);
                let z = origin.alt_amsl_m - alt_amsl;
                if z < p.pos.z {
                    p.leg(Vec3::new(p.pos.x, p.pos.y, z), TAKEOFF_M_S);
                }
                if let Some(t) = ned_of(it, p.pos.z) {
                    p.leg(Vec3::new(t.x, t.y, p.pos.z), p.up_m_s);
                }
            }
            cmd::NAV_LAND => {
                if let Some(t) = ned_of(it, p.pos.z) {
                    p.leg(Vec3::new(t.x, t.y, p.pos.z), p.up_m_s);
                }
                p.land();
                break;
            }
            cmd::NAV_RETURN_TO_LAUNCH => {
                // PX4's cone rule with the default parameters (`navigator::rtl_cone`).
                let rule = crate::autopilot::navigator::rtl_cone::ConeRule {
                    return_alt_m: RTL_ALT_M,
                    cone_half_angle_deg: 45.0,
                    min_dist_m: 10.0,
                    acc_rad_m: 2.0,
                };
                let z = -rule.return_height_m(p.pos.xy().norm(), -p.pos.z);
                p.leg(Vec3::new(p.pos.x, p.pos.y, z), p.up_m_s);
                p.leg(Vec3::new(0.0, 0.0, z), p.up_m_s);
                p.land();
                break;
            }
            cmd::NAV_DELAY => match it.nav_delay() {
                Ok(NavDelay::For { delay_s }) => p.s.time_s += delay_s.max(0.0),
                Ok(NavDelay::Until(_)) => p.s.waits_for_utc = true,
                Err(_) => {}
            },
            cmd::DO_CHANGE_SPEED => p.change_speed(it),
            cmd::DO_JUMP => {
                if repeats_forever(items, i) {
                    p.s.unbounded = true;
                } else if let Jump::To(t) = jumps.reach(items, i) {
                    i = t;
                    continue;
                }
            }
            _ => {}
        }
        i += 1;
    }
    p.s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::mission::MissionFrame;

    #[test]
    fn square_with_takeoff_and_rtl() {
        let home = GeoPoint {
            lat_deg: 45.0,
            lon_deg: 10.0,
            alt_amsl_m: 100.0,
        };
        let f = LocalFrame::new(home);
        let at = |n: f64, e: f64| {
            let g = f.to_geo(&Vec3::new(n, e, 0.0));
            MissionItem::waypoint(g.lat_deg, g.lon_deg, 20.0)
        };
        let takeoff = MissionItem {
            command: cmd::NAV_TAKEOFF,
            frame: MissionFrame::GlobalRelativeAlt,
            params: [None; 4],
            lat_deg: None,
            lon_deg: None,
            alt_m: Some(20.0),
            autocontinue: true,
        };
        let rtl = MissionItem {
            command: cmd::NAV_RETURN_TO_LAUNCH,
            frame: MissionFrame::Mission,
            alt_m: None,
            ..takeoff.clone()
        };
        let items = vec![takeoff, at(100.0, 0.0), at(100.0, 100.0), rtl];
        let s = summarize(Some(home), &items);
        // 20 up, 100 + 100 at 20 m, RTL: 40 up to 60 m, sqrt(2)·100 home, 60 down.
        let d = 20.0 + 200.0 + 40.0 + 100.0 * 2f64.sqrt() + 60.0;
        assert!((s.distance_m - d).abs() < 0.01, "{s:?}");
        let t = 20.0 / 1.5 + 20.0 + 40.0 / 3.0 + 10.0 * 2f64.sqrt() + 60.0 / 0.7;
        // The 100 m leg from take-off is also diagonal with no climb: 100/10 s each.
        assert!((s.time_s - t).abs() < 0.01, "{} vs {t}", s.time_s);
        assert!(s.lands && !s.unbounded);
    }

    fn no_pos(command: u16, p: [f64; 4]) -> MissionItem {
        MissionItem {
            command,
            frame: MissionFrame::Mission,
            params: p.map(Some),
            lat_deg: None,
            lon_deg: None,
            alt_m: None,
            autocontinue: true,
        }
    }

    #[test]
    fn delays_and_vertical_speed_changes() {
        let home = GeoPoint {
            lat_deg: 45.0,
            lon_deg: 10.0,
            alt_amsl_m: 100.0,
        };
        // 40 m straight up from home, then land: 40/3 + 40/0.7 s.
        let up = MissionItem::waypoint(45.0, 10.0, 40.0);
        let land = no_pos(cmd::NAV_LAND, [0.0; 4]);
        let base = summarize(Some(home), &[up.clone(), land.clone()]).time_s;
        assert!((base - (40.0 / 3.0 + 40.0 / 0.7)).abs() < 0.01, "{base}");
        let with = |extra: Vec<MissionItem>| {
            let mut items = extra;
            items.extend([up.clone(), land.clone()]);
            summarize(Some(home), &items)
        };
        // CONDITION_DELAY holds back DO items, not the vehicle: no time.
        let s = with(vec![no_pos(cmd::CONDITION_DELAY, [30.0, 0.0, 0.0, 0.0])]);
        assert!((s.time_s - base).abs() < 1e-9);
        // NAV_DELAY 30 s holds; by time of day it counts 0 s and is flagged.
        let s = with(vec![no_pos(cmd::NAV_DELAY, [30.0, 0.0, 0.0, 0.0])]);
        assert!((s.time_s - base - 30.0).abs() < 1e-9 && !s.waits_for_utc);
        let s = with(vec![no_pos(cmd::NAV_DELAY, [-1.0, -1.0, 30.0, 0.0])]);
        assert!((s.time_s - base).abs() < 1e-9 && s.waits_for_utc);
        // Climb at 1 m/s: 40 s instead of 13.3 s; 10 m/s is clamped to the 3 m/s limit.
        let s = with(vec![no_pos(cmd::DO_CHANGE_SPEED, [2.0, 1.0, -1.0, 0.0])]);
        assert!(
            (s.time_s - (40.0 + 40.0 / 0.7)).abs() < 0.01,
            "{}",
            s.time_s
        );
        let s = with(vec![no_pos(cmd::DO_CHANGE_SPEED, [2.0, 10.0, -1.0, 0.0])]);
        assert!((s.time_s - base).abs() < 1e-9);
    }
}
