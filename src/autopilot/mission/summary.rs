//! A mission's planned length and duration, as `quadsitl mission check` prints them.
//!
//! The estimate flies the mission on paper: straight legs at the cruise speed (10 m/s,
//! PX4's `MPC_XY_CRUISE` default, or DO_CHANGE_SPEED), climbs at 3 m/s and descents at
//! 1.5 m/s (`MPC_Z_V_AUTO_UP/DN`), take-off climbs at 1.5 m/s (`MPC_TKO_SPEED`), the final
//! descent at 0.7 m/s (`MPC_LAND_SPEED`), each leg taking the longer of its horizontal and
//! vertical times; plus hold, loiter and delay times. RTL climbs to 60 m above home
//! (`RTL_RETURN_ALT` default), flies home and lands. DO_JUMPs are unrolled with their
//! repeat counts. Ground level is taken as home's altitude.

use super::cmd;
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
}

struct Paper {
    pos: Vec3,
    cruise_m_s: f64,
    s: Summary,
}

impl Paper {
    fn leg(&mut self, to: Vec3, up_m_s: f64) {
        let d = to - self.pos;
        let h = d.xy().norm();
        let tv = if d.z < 0.0 {
            -d.z / up_m_s
        } else {
            d.z / DOWN_M_S
        };
        self.s.distance_m += d.norm();
        self.s.time_s += (h / self.cruise_m_s).max(tv);
        self.pos = to;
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
        s: Summary {
            distance_m: 0.0,
            time_s: 0.0,
            unbounded: false,
            lands: false,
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
                    p.leg(t, UP_M_S);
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
                    p.leg(Vec3::new(t.x, t.y, p.pos.z), UP_M_S);
                }
            }
            cmd::NAV_LAND => {
                if let Some(t) = ned_of(it, p.pos.z) {
                    p.leg(Vec3::new(t.x, t.y, p.pos.z), UP_M_S);
                }
                p.land();
                break;
            }
            cmd::NAV_RETURN_TO_LAUNCH => {
                let z = p.pos.z.min(-RTL_ALT_M);
                p.leg(Vec3::new(p.pos.x, p.pos.y, z), UP_M_S);
                p.leg(Vec3::new(0.0, 0.0, z), UP_M_S);
                p.land();
                break;
            }
            cmd::NAV_DELAY | cmd::CONDITION_DELAY => p.s.time_s += hold,
            cmd::DO_CHANGE_SPEED => match it.param(2) {
                Some(v) if v > 0.0 && it.param(1).unwrap_or(1.0) < 2.0 => p.cruise_m_s = v,
                Some(-2.0) => p.cruise_m_s = CRUISE_M_S,
                _ => {}
            },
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
}
