//! Orbit (MAV_CMD_DO_ORBIT), PX4's `FlightTaskOrbit`: fly to the nearest point of a
//! circle, then around it at a tangential speed, with one of MAVLink's
//! ORBIT_YAW_BEHAVIOURs. PX4 reports it as POSCTL main mode, ORBIT sub mode.
//!
//! * Radius 1 m .. `MC_ORBIT_RAD_MAX`; its sign is the direction (positive = clockwise seen
//!   from above). Outside that range the command is refused.
//! * Speed: the command's, else the current orbit's, else 1 m/s (PX4's start value);
//!   limited to `MPC_XY_VEL_MAX` and to v²/r ≤ 2 m/s² (PX4's `_acceleration_max`): a
//!   small radius wins over a high speed, the speed is lowered.
//! * Centre: the command's latitude/longitude/altitude, each unset one from the current
//!   orbit's centre, else from the vehicle. A new orbit (or new parameters) first flies
//!   a straight line at `MPC_XY_CRUISE` to the nearest point of the circle (PX4's circle
//!   approach), then orbits.
//! * While orbiting the controller gets the point of the circle nearest the vehicle as
//!   position setpoint, the tangential velocity as feed-forward and the centripetal
//!   acceleration v²/r as acceleration feed-forward.
//! * PX4 ignores the number of orbits (param 4); so does this.

use super::{guidance, Ctx, Navigator, Step};
use crate::autopilot::command::GeoPoint;
use crate::autopilot::control::FlightTask;
use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use crate::autopilot::StateEstimate;
use crate::geo::LocalFrame;
use crate::Vec3;

/// Parameters of the orbit (PX4 `flight_task_orbit_params.yaml`).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "MC_ORBIT_RAD_MAX",
        kind: ParamKind::Float,
        default: 1000.0,
        min: 1.0,
        max: 10_000.0,
        unit: "m",
        description: "Maximum radius of an orbit (MAV_CMD_DO_ORBIT)",
    },
    ParamDef {
        name: "MC_ORBIT_YAW_MOD",
        kind: ParamKind::Int,
        default: 0.0,
        min: 0.0,
        max: 4.0,
        unit: "",
        description: "Orbit yaw behaviour when a DO_ORBIT gives none (ORBIT_YAW_BEHAVIOUR 0..4)",
    },
];

/// [m] smallest orbit radius (PX4 `_radius_min`).
pub const RADIUS_MIN_M: f64 = 1.0;
/// [m/s²] largest centripetal acceleration v²/r (PX4 `_acceleration_max`).
pub const ACCEL_MAX_M_S2: f64 = 2.0;
/// [m/s] speed of a first orbit that gives none (PX4 starts at 1 m/s).
pub const DEFAULT_SPEED_M_S: f64 = 1.0;
/// [m] the circle approach ends this close to its target point.
const APPROACH_DONE_M: f64 = 0.5;

/// MAVLink ORBIT_YAW_BEHAVIOUR 0..4.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrbitYaw {
    /// 0: the vehicle's front points at the centre (PX4's default).
    FrontToCenter,
    /// 1: keep the heading the vehicle had when the orbit was commanded.
    HoldInitialHeading,
    /// 2: yaw not controlled (kept as it is).
    Uncontrolled,
    /// 3: front along the flight path (tangent to the circle).
    FrontTangent,
    /// 4: yaw by RC; this vehicle has no RC yaw in orbit, so as `Uncontrolled`.
    RcControlled,
}

impl OrbitYaw {
    /// The behaviour for ORBIT_YAW_BEHAVIOUR `v` (0..4), `None` for any other value.
    pub fn from_index(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::FrontToCenter,
            1 => Self::HoldInitialHeading,
            2 => Self::Uncontrolled,
            3 => Self::FrontTangent,
            4 => Self::RcControlled,
            _ => return None,
        })
    }

    /// The MAVLink value.
    pub fn index(self) -> u8 {
        match self {
            Self::FrontToCenter => 0,
            Self::HoldInitialHeading => 1,
            Self::Uncontrolled => 2,
            Self::FrontTangent => 3,
            Self::RcControlled => 4,
        }
    }
}

/// A DO_ORBIT request; `None` = keep the current orbit's value, or the default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitRequest {
    /// [m] signed radius: positive = clockwise.
    pub radius_m: Option<f64>,
    /// [m/s] tangential speed (≥ 0).
    pub speed_m_s: Option<f64>,
    /// Yaw behaviour (`None`: NaN or ORBIT_YAW_BEHAVIOUR_UNCHANGED).
    pub yaw: Option<OrbitYaw>,
    /// [deg] centre latitude / longitude.
    pub lat_deg: Option<f64>,
    pub lon_deg: Option<f64>,
    /// [m AMSL] centre (orbit) altitude.
    pub alt_amsl_m: Option<f64>,
}

/// The orbit being flown.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitSpec {
    /// Centre; its altitude is the orbit's altitude.
    pub center: GeoPoint,
    /// [m] radius, 1 .. `MC_ORBIT_RAD_MAX`.
    pub radius_m: f64,
    /// Clockwise seen from above.
    pub clockwise: bool,
    /// [m/s] tangential speed after the limits.
    pub speed_m_s: f64,
    pub yaw: OrbitYaw,
    /// [rad] heading when commanded (for `HoldInitialHeading`).
    pub initial_yaw_rad: f64,
}

impl OrbitSpec {
    /// [m] the signed radius MAVLink reports (positive = clockwise).
    pub fn signed_radius_m(&self) -> f64 {
        if self.clockwise {
            self.radius_m
        } else {
            -self.radius_m
        }
    }
}

/// The limits that apply to a request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitLimits {
    /// [m] `MC_ORBIT_RAD_MAX`.
    pub radius_max_m: f64,
    /// [m/s] `MPC_XY_VEL_MAX`.
    pub speed_max_m_s: f64,
    /// `MC_ORBIT_YAW_MOD`.
    pub default_yaw: OrbitYaw,
}

impl OrbitLimits {
    /// Read from the parameters (undeclared ones take PX4's defaults).
    pub fn from_params(p: &ParamStore) -> Self {
        let get = |n: &str, d: f64| super::params::or(p, n, d);
        Self {
            radius_max_m: get("MC_ORBIT_RAD_MAX", 1000.0),
            speed_max_m_s: get("MPC_XY_VEL_MAX", 12.0).max(0.1),
            default_yaw: OrbitYaw::from_index(get("MC_ORBIT_YAW_MOD", 0.0) as u8)
                .unwrap_or(OrbitYaw::FrontToCenter),
        }
    }
}

/// The orbit a request asks for, given the orbit flown now (`current`), the vehicle's
/// position `here` and heading `yaw_rad`. `Ok((orbit, note))`: `note` says why the speed
/// was lowered; `Err(reason)` for an out-of-range radius or a negative speed.
pub fn resolve(
    req: &OrbitRequest,
    current: Option<&OrbitSpec>,
    here: &GeoPoint,
    yaw_rad: f64,
    lim: &OrbitLimits,
) -> Result<(OrbitSpec, Option<String>), String> {
    let (radius_m, clockwise) = match req.radius_m {
        Some(r) => {
            if !(RADIUS_MIN_M..=lim.radius_max_m).contains(&r.abs()) {
                return Err(format!(
                    "Orbit denied: radius {:.1} m outside {RADIUS_MIN_M:.0}..{:.0} m",
                    r.abs(),
                    lim.radius_max_m
                ));
            }
            (r.abs(), r > 0.0)
        }
        None => current.map_or((RADIUS_MIN_M, true), |o| (o.radius_m, o.clockwise)),
    };
    let asked = match req.speed_m_s {
        Some(v) if v < 0.0 => {
            return Err(format!(
                "Orbit denied: velocity {v:.1} m/s is negative (the radius sign sets the direction)"
            ))
        }
        Some(v) => v,
        None => current.map_or(DEFAULT_SPEED_M_S, |o| o.speed_m_s),
    };
    let accel_limit = (ACCEL_MAX_M_S2 * radius_m).sqrt();
    let speed_m_s = asked.min(lim.speed_max_m_s).min(accel_limit);
    let note = (speed_m_s < asked - 1e-9).then(|| {
        format!(
            "Orbit: velocity limited to {speed_m_s:.1} m/s (v^2/r <= {ACCEL_MAX_M_S2:.0} m/s^2, MPC_XY_VEL_MAX {:.0} m/s)",
            lim.speed_max_m_s
        )
    });
    let base = current.map_or(*here, |o| o.center);
    let center = GeoPoint {
        lat_deg: req.lat_deg.unwrap_or(base.lat_deg),
        lon_deg: req.lon_deg.unwrap_or(base.lon_deg),
        alt_amsl_m: req
            .alt_amsl_m
            .unwrap_or(current.map_or(here.alt_amsl_m, |o| o.center.alt_amsl_m)),
    };
    let yaw = req
        .yaw
        .or(current.map(|o| o.yaw))
        .unwrap_or(lim.default_yaw);
    Ok((
        OrbitSpec {
            center,
            radius_m,
            clockwise,
            speed_m_s,
            yaw,
            initial_yaw_rad: yaw_rad,
        },
        note,
    ))
}

/// The horizontal unit vector from the centre `c` to `p` (north when `p` is on it).
fn radial(c: &Vec3, p: &Vec3) -> (f64, f64) {
    let (dx, dy) = (p.x - c.x, p.y - c.y);
    let d = dx.hypot(dy);
    if d > 1e-6 {
        (dx / d, dy / d)
    } else {
        (1.0, 0.0)
    }
}

impl Navigator {
    /// Begin an orbit: the approach line from where the vehicle is to the circle's nearest
    /// point.
    pub(super) fn start_orbit(&mut self, spec: OrbitSpec, est: &StateEstimate, frame: &LocalFrame) {
        let center = frame.to_ned(&spec.center);
        let (ux, uy) = radial(&center, &est.pos_ned_m);
        let to = Vec3::new(
            center.x + ux * spec.radius_m,
            center.y + uy * spec.radius_m,
            center.z,
        );
        self.step = Step::Orbit {
            spec,
            approach: Some((frame.to_geo(&est.pos_ned_m), frame.to_geo(&to))),
        };
    }

    /// The orbit flown now (approach included), if any.
    pub fn orbit(&self) -> Option<&OrbitSpec> {
        match &self.step {
            Step::Orbit { spec, .. } => Some(spec),
            _ => None,
        }
    }

    /// One orbit tick.
    pub(super) fn orbit_tick(
        &mut self,
        c: &Ctx,
        spec: OrbitSpec,
        approach: Option<(GeoPoint, GeoPoint)>,
    ) -> FlightTask {
        let center = c.frame.to_ned(&spec.center);
        if let Some((from, to)) = approach {
            let (f, t) = (c.frame.to_ned(&from), c.frame.to_ned(&to));
            if (t - c.pos).norm() > APPROACH_DONE_M {
                let cruise = self.cfg.cruise_m_s;
                let speed =
                    guidance::leg_speed_m_s(&f, &t, cruise, self.up_speed(), self.down_speed());
                // PX4: the front points along the approach (towards the circle).
                let yaw = guidance::leg_yaw_rad(&f, &t);
                return FlightTask::Line {
                    from_ned_m: f,
                    to_ned_m: t,
                    cruise_m_s: speed,
                    end_m_s: 0.0,
                    yaw_rad: yaw,
                };
            }
            self.step = Step::Orbit {
                spec,
                approach: None,
            };
        }
        let (ux, uy) = radial(&center, &c.pos);
        let r = spec.radius_m;
        let v = if spec.clockwise {
            spec.speed_m_s
        } else {
            -spec.speed_m_s
        };
        let on_circle = Vec3::new(center.x + ux * r, center.y + uy * r, center.z);
        let vel = Vec3::new(-uy * v, ux * v, 0.0);
        let acc = Vec3::new(-ux, -uy, 0.0) * (v * v / r);
        let sgn = v.signum();
        let yaw = match spec.yaw {
            OrbitYaw::FrontToCenter => Some((-uy).atan2(-ux)),
            OrbitYaw::HoldInitialHeading => Some(spec.initial_yaw_rad),
            OrbitYaw::FrontTangent => Some((sgn * ux).atan2(-sgn * uy)),
            OrbitYaw::Uncontrolled | OrbitYaw::RcControlled => None,
        };
        FlightTask::Trajectory {
            pos_ned_m: Some(on_circle),
            vel_ned_m_s: Some(vel),
            accel_ned_m_s2: Some(acc),
            yaw_rad: yaw,
            yaw_rate_rad_s: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> OrbitLimits {
        OrbitLimits {
            radius_max_m: 1000.0,
            speed_max_m_s: 12.0,
            default_yaw: OrbitYaw::FrontToCenter,
        }
    }

    const HERE: GeoPoint = GeoPoint {
        lat_deg: 47.0,
        lon_deg: 8.0,
        alt_amsl_m: 500.0,
    };

    fn req(r: Option<f64>, v: Option<f64>) -> OrbitRequest {
        OrbitRequest {
            radius_m: r,
            speed_m_s: v,
            yaw: None,
            lat_deg: None,
            lon_deg: None,
            alt_amsl_m: None,
        }
    }

    #[test]
    fn radius_sign_is_direction_and_range_is_enforced() {
        let (o, note) = resolve(&req(Some(-20.0), Some(3.0)), None, &HERE, 0.0, &lim()).unwrap();
        assert!(!o.clockwise);
        assert_eq!(o.radius_m, 20.0);
        assert_eq!(o.signed_radius_m(), -20.0);
        assert_eq!(o.speed_m_s, 3.0);
        assert_eq!(note, None);
        assert_eq!(o.center, HERE);
        assert!(resolve(&req(Some(0.5), None), None, &HERE, 0.0, &lim()).is_err());
        assert!(resolve(&req(Some(1001.0), None), None, &HERE, 0.0, &lim()).is_err());
        assert!(resolve(&req(Some(10.0), Some(-1.0)), None, &HERE, 0.0, &lim()).is_err());
    }

    #[test]
    fn speed_is_limited_by_centripetal_acceleration() {
        // v²/r ≤ 2 → at r = 8 m at most 4 m/s.
        let (o, note) = resolve(&req(Some(8.0), Some(10.0)), None, &HERE, 0.0, &lim()).unwrap();
        assert!((o.speed_m_s - 4.0).abs() < 1e-9);
        assert!(note.unwrap().contains("limited"));
        // MPC_XY_VEL_MAX caps a large circle.
        let (o, _) = resolve(&req(Some(500.0), Some(20.0)), None, &HERE, 0.0, &lim()).unwrap();
        assert_eq!(o.speed_m_s, 12.0);
    }

    #[test]
    fn unset_values_come_from_the_current_orbit_then_defaults() {
        let (first, _) = resolve(&req(None, None), None, &HERE, 1.0, &lim()).unwrap();
        assert_eq!(first.radius_m, RADIUS_MIN_M);
        assert!(first.clockwise);
        assert_eq!(first.speed_m_s, DEFAULT_SPEED_M_S);
        assert_eq!(first.yaw, OrbitYaw::FrontToCenter);
        let cur = OrbitSpec {
            center: GeoPoint {
                lat_deg: 47.001,
                ..HERE
            },
            radius_m: 30.0,
            clockwise: false,
            speed_m_s: 5.0,
            yaw: OrbitYaw::FrontTangent,
            initial_yaw_rad: 0.0,
        };
        let (o, _) = resolve(&req(None, None), Some(&cur), &HERE, 0.0, &lim()).unwrap();
        assert_eq!(o.center, cur.center);
        assert_eq!((o.radius_m, o.clockwise, o.speed_m_s), (30.0, false, 5.0));
        assert_eq!(o.yaw, OrbitYaw::FrontTangent);
    }

    #[test]
    fn yaw_behaviours_round_trip() {
        for i in 0..5 {
            assert_eq!(OrbitYaw::from_index(i).unwrap().index(), i);
        }
        assert_eq!(OrbitYaw::from_index(5), None);
    }
}
