//! Follow target (AUTO.FOLLOW_TARGET, MAVSDK FollowMe), after PX4's
//! `FlightTaskAutoFollowTarget`: the vehicle keeps `FLW_TGT_DST` from the target at the
//! angle `FLW_TGT_FA` from the target's course (0 = in front, 180 = behind, positive
//! clockwise), `FLW_TGT_HT` above home (`FLW_TGT_ALT_M` 0; 1, terrain, is the same over
//! this world's flat ground) or above the target (2), its front towards the target.
//!
//! * Target positions come from FOLLOW_TARGET messages; each one is blended into the
//!   estimate as `p ← RS·p + (1 − RS)·p_new` (`FLW_TGT_RS`: lower = more responsive).
//!   The target's velocity is the message's when it gives one, else the change of the
//!   estimate between messages; it is fed forward.
//! * The course is the direction of the target's horizontal velocity while it moves
//!   faster than 0.5 m/s, else the last one (initially: from the vehicle to the target,
//!   so a new follow starts without a jump when FLW_TGT_FA = 180).
//! * A change of the follow angle is flown around the target at no more than
//!   `FLW_TGT_MAX_VEL` tangentially.
//! * No FOLLOW_TARGET for 3 s (PX4's target estimator timeout) = target lost: the
//!   vehicle holds where it comes to rest (STATUSTEXT), and follows again when messages
//!   return.

use super::{Ctx, Navigator, Step};
use crate::autopilot::command::FollowTargetSample;
use crate::autopilot::control::FlightTask;
use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use crate::geo::LocalFrame;
use crate::Vec3;

/// Parameters of follow target (PX4 `follow_target_params.c`; the names, types and
/// defaults MAVSDK's `FollowMe.set_config` writes).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "FLW_TGT_HT",
        kind: ParamKind::Float,
        default: 8.0,
        min: 8.0,
        max: 1000.0,
        unit: "m",
        description: "Follow target: height above home (or above the target, FLW_TGT_ALT_M 2)",
    },
    ParamDef {
        name: "FLW_TGT_DST",
        kind: ParamKind::Float,
        default: 8.0,
        min: 1.0,
        max: 1000.0,
        unit: "m",
        description: "Follow target: horizontal distance to keep from the target",
    },
    ParamDef {
        name: "FLW_TGT_FA",
        kind: ParamKind::Float,
        default: 180.0,
        min: -180.0,
        max: 180.0,
        unit: "deg",
        description:
            "Follow target: angle from the target's course (0 front, 90 right, 180 behind)",
    },
    ParamDef {
        name: "FLW_TGT_RS",
        kind: ParamKind::Float,
        default: 0.1,
        min: 0.0,
        max: 1.0,
        unit: "",
        description:
            "Follow target: estimator weight of the old estimate (lower = more responsive)",
    },
    ParamDef {
        name: "FLW_TGT_ALT_M",
        kind: ParamKind::Int,
        default: 0.0,
        min: 0.0,
        max: 2.0,
        unit: "",
        description:
            "Follow target altitude mode: 0 constant above home, 1 terrain, 2 track target",
    },
    ParamDef {
        name: "FLW_TGT_MAX_VEL",
        kind: ParamKind::Float,
        default: 5.0,
        min: 0.0,
        max: 20.0,
        unit: "m/s",
        description:
            "Follow target: highest tangential speed around the target when the angle changes",
    },
];

/// [µs] without FOLLOW_TARGET after which the target counts as lost (PX4: 3 s).
pub const TARGET_TIMEOUT_US: u64 = 3_000_000;
/// [m/s] the target's course follows its velocity above this speed.
const COURSE_MIN_SPEED_M_S: f64 = 0.5;

/// The follow parameters in use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FollowConfig {
    /// [m] `FLW_TGT_HT`.
    pub height_m: f64,
    /// [m] `FLW_TGT_DST`.
    pub distance_m: f64,
    /// [rad] `FLW_TGT_FA`.
    pub angle_rad: f64,
    /// `FLW_TGT_RS`, 0..1.
    pub responsiveness: f64,
    /// `FLW_TGT_ALT_M`: true = track the target's altitude (2).
    pub track_alt: bool,
    /// [m/s] `FLW_TGT_MAX_VEL`.
    pub max_tangential_m_s: f64,
}

impl FollowConfig {
    /// Read from the parameters (undeclared ones take PX4's defaults).
    pub fn from_params(p: &ParamStore) -> Self {
        let get = |n: &str, d: f64| super::params::or(p, n, d);
        Self {
            height_m: get("FLW_TGT_HT", 8.0),
            distance_m: get("FLW_TGT_DST", 8.0).max(0.1),
            angle_rad: get("FLW_TGT_FA", 180.0).to_radians(),
            responsiveness: get("FLW_TGT_RS", 0.1).clamp(0.0, 1.0),
            track_alt: get("FLW_TGT_ALT_M", 0.0) == 2.0,
            max_tangential_m_s: get("FLW_TGT_MAX_VEL", 5.0).max(0.0),
        }
    }
}

/// The target estimate and the follow geometry (kept across mode changes, so that
/// messages sent before the mode starts count).
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Follow {
    /// [m] target position estimate, NED about home.
    pos: Option<Vec3>,
    /// [m/s] target velocity estimate, NED.
    vel: Vec3,
    /// [µs] when the last FOLLOW_TARGET arrived.
    last_us: Option<u64>,
    /// [rad] target course.
    course_rad: Option<f64>,
    /// [rad] bearing from the target at which the vehicle is kept (rate-limited).
    bearing_rad: Option<f64>,
    /// [µs] the last follow tick.
    tick_us: Option<u64>,
    /// The loss has been announced.
    lost: bool,
}

fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let w = (a + std::f64::consts::PI).rem_euclid(t) - std::f64::consts::PI;
    if w <= -std::f64::consts::PI {
        w + t
    } else {
        w
    }
}

impl Navigator {
    /// A FOLLOW_TARGET sample arrived at `now_us` [µs]; `frame` is the navigator's frame
    /// about home.
    pub fn follow_target_sample(
        &mut self,
        s: &FollowTargetSample,
        frame: &LocalFrame,
        now_us: u64,
    ) {
        let raw = frame.to_ned(&s.at);
        let f = &mut self.follow;
        let rs = self.cfg.follow.responsiveness;
        let fresh = f
            .last_us
            .is_some_and(|t| now_us.saturating_sub(t) <= TARGET_TIMEOUT_US);
        match (f.pos, fresh) {
            (Some(p), true) => {
                let dt_s = now_us.saturating_sub(f.last_us.unwrap_or(now_us)) as f64 * 1e-6;
                let new = p * rs + raw * (1.0 - rs);
                f.vel = match s.vel_ned_m_s {
                    Some(v) => v,
                    None if dt_s > 1e-3 => (new - p) / dt_s,
                    None => f.vel,
                };
                f.pos = Some(new);
            }
            _ => {
                f.pos = Some(raw);
                f.vel = s.vel_ned_m_s.unwrap_or_else(Vec3::zeros);
            }
        }
        f.last_us = Some(now_us);
    }

    /// Enter follow target: the geometry starts from where the vehicle is.
    pub(super) fn start_follow(&mut self) {
        self.follow.bearing_rad = None;
        self.follow.course_rad = None;
        self.follow.tick_us = None;
        self.follow.lost = false;
        self.step = Step::Follow { hold: None };
    }

    /// One follow tick; `hold` is where the vehicle holds while the target is lost.
    pub(super) fn follow_tick(&mut self, c: &Ctx, hold: Option<Vec3>) -> FlightTask {
        let cfg = self.cfg.follow;
        let fresh = self
            .follow
            .last_us
            .is_some_and(|t| c.now_us.saturating_sub(t) <= TARGET_TIMEOUT_US);
        let target = self.follow.pos.filter(|_| fresh);
        let Some(pt) = target else {
            if !self.follow.lost {
                self.follow.lost = true;
                let why = if self.follow.last_us.is_some() {
                    "Follow target lost: holding position"
                } else {
                    "Follow target: no target position yet, holding"
                };
                self.text(4, why.into());
            }
            let at = hold.unwrap_or_else(|| {
                super::guidance::braking_point(&c.pos, &c.vel, self.cfg.acc_hor_m_s2)
            });
            self.step = Step::Follow { hold: Some(at) };
            return FlightTask::Hold {
                pos_ned_m: at,
                yaw_rad: None,
            };
        };
        if self.follow.lost {
            self.follow.lost = false;
            self.text(6, "Follow target: target found, following".into());
        }
        self.step = Step::Follow { hold: None };
        let f = &mut self.follow;
        let vt = f.vel;
        let to_vehicle = c.pos - pt;
        let here_bearing = to_vehicle.y.atan2(to_vehicle.x);
        if vt.xy().norm() > COURSE_MIN_SPEED_M_S {
            f.course_rad = Some(vt.y.atan2(vt.x));
        }
        // Initially the target "faces" away from the vehicle.
        let course = *f
            .course_rad
            .get_or_insert(wrap_pi(here_bearing + std::f64::consts::PI));
        let want = wrap_pi(course + cfg.angle_rad);
        let dt_s = f
            .tick_us
            .map_or(0.0, |t| c.now_us.saturating_sub(t) as f64 * 1e-6)
            .min(0.1);
        f.tick_us = Some(c.now_us);
        let bearing = match f.bearing_rad {
            None => {
                if to_vehicle.xy().norm() > 0.5 {
                    here_bearing
                } else {
                    want
                }
            }
            Some(b) => {
                let step = cfg.max_tangential_m_s / cfg.distance_m * dt_s;
                wrap_pi(b + wrap_pi(want - b).clamp(-step, step))
            }
        };
        f.bearing_rad = Some(bearing);
        let z = if cfg.track_alt {
            pt.z - cfg.height_m
        } else {
            -cfg.height_m
        };
        let pos = Vec3::new(
            pt.x + cfg.distance_m * bearing.cos(),
            pt.y + cfg.distance_m * bearing.sin(),
            z,
        );
        let vel = Vec3::new(vt.x, vt.y, if cfg.track_alt { vt.z } else { 0.0 });
        let look = pt - c.pos;
        let yaw = (look.xy().norm() > 1.0).then(|| look.y.atan2(look.x));
        FlightTask::Trajectory {
            pos_ned_m: Some(pos),
            vel_ned_m_s: Some(vel),
            accel_ned_m_s2: None,
            yaw_rad: yaw,
            yaw_rate_rad_s: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::wrap_pi;
    use std::f64::consts::PI;

    #[test]
    fn wrap_keeps_angles_in_minus_pi_to_pi() {
        assert!((wrap_pi(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_pi(-PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_pi(2.5 * PI) - PI / 2.0).abs() < 1e-12);
    }
}
