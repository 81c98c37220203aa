//! The step machine: one tick of whatever the navigator is doing.

use super::{guidance, AfterClimb, AfterFly, Ctx, NavMode, Navigator, Step};
use crate::autopilot::command::GeoPoint;
use crate::autopilot::control::FlightTask;
use crate::autopilot::status::MissionState;
use crate::Vec3;

/// [m/s] below this speed the vehicle counts as still (landing detection).
const STILL_M_S: f64 = 0.15;
/// [s] still for this long during a landing = touchdown (when the caller's land detector
/// has not said so first).
const STILL_FOR_S: f64 = 1.0;
/// [m] longest straight sub-leg. A straight line in the local tangent frame between two
/// points at the same altitude AMSL sags below that altitude by L²/(8R) (0.17 m for a
/// 2.9 km leg, R = 6371 km); legs are flown as sub-legs of at most this length whose ends
/// lie at the interpolated altitude AMSL, so the sag stays below 250²/8R = 1.2 mm and the
/// vehicle holds its altitude above the ellipsoid, not above home's tangent plane.
pub const SEGMENT_M: f64 = 250.0;

/// Number of sub-legs of the leg `f → t` (NED).
fn segments(f: &Vec3, t: &Vec3) -> u32 {
    ((t - f).xy().norm() / SEGMENT_M)
        .ceil()
        .clamp(1.0, 10_000.0) as u32
}

/// End `k` of `n` sub-legs of `from → to`: on the straight NED line horizontally, at the
/// linearly interpolated altitude AMSL vertically (ends 0 and n are the leg's own ends).
fn sub_point(c: &Ctx, from: &GeoPoint, to: &GeoPoint, f: &Vec3, t: &Vec3, k: u32, n: u32) -> Vec3 {
    if k == 0 {
        return *f;
    }
    if k >= n {
        return *t;
    }
    let lambda = f64::from(k) / f64::from(n);
    let mut g = c.frame.to_geo(&(f + (t - f) * lambda));
    g.alt_amsl_m = from.alt_amsl_m + lambda * (to.alt_amsl_m - from.alt_amsl_m);
    c.frame.to_ned(&g)
}

/// NED points `a`, `b` computed for the leg `from → to` in the frame about `frame_home`,
/// kept while those stay the same (each point costs a geodetic conversion; the navigator
/// asks for them every tick).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct NedEnds {
    from: GeoPoint,
    to: GeoPoint,
    frame_home: GeoPoint,
    a: Vec3,
    b: Vec3,
}

impl NedEnds {
    /// The cached points if `cache` holds them for this leg and frame, else `make()`'s,
    /// stored.
    fn get(
        cache: &mut Option<NedEnds>,
        c: &Ctx,
        from: &GeoPoint,
        to: &GeoPoint,
        make: impl FnOnce() -> (Vec3, Vec3),
    ) -> (Vec3, Vec3) {
        let frame_home = c.frame.home();
        if let Some(e) =
            cache.filter(|e| e.from == *from && e.to == *to && e.frame_home == frame_home)
        {
            return (e.a, e.b);
        }
        let (a, b) = make();
        *cache = Some(NedEnds {
            from: *from,
            to: *to,
            frame_home,
            a,
            b,
        });
        (a, b)
    }
}

/// At most this many instantaneous steps (DO items, reached items) per tick.
const MAX_STEPS_PER_TICK: usize = 64;

impl Navigator {
    /// One tick: DO items a CONDITION_DELAY has let through, then steps until one
    /// yields a task.
    pub(super) fn run(&mut self, c: &Ctx) -> FlightTask {
        self.run_deferred(c);
        for _ in 0..MAX_STEPS_PER_TICK {
            if let Some(task) = self.tick_step(c) {
                return task;
            }
        }
        // A loop of DO items with no flight between them: hold and continue next tick.
        FlightTask::Hold {
            pos_ned_m: c.pos,
            yaw_rad: None,
        }
    }

    /// The NED ends of the leg `from → to` (cached, [`NedEnds`]).
    fn leg_ned(&mut self, c: &Ctx, from: &GeoPoint, to: &GeoPoint) -> (Vec3, Vec3) {
        NedEnds::get(&mut self.leg_cache, c, from, to, || {
            (c.frame.to_ned(from), c.frame.to_ned(to))
        })
    }

    /// Ends `k` and `k + 1` of the `n` sub-legs of `from → to` ([`sub_point`]; cached per
    /// sub-leg, [`NedEnds`]).
    #[allow(clippy::too_many_arguments)]
    fn sub_leg(
        &mut self,
        c: &Ctx,
        from: &GeoPoint,
        to: &GeoPoint,
        f: &Vec3,
        t: &Vec3,
        k: u32,
        n: u32,
    ) -> (Vec3, Vec3) {
        if self.sub_leg_k != k {
            self.sub_leg_cache = None;
            self.sub_leg_k = k;
        }
        NedEnds::get(&mut self.sub_leg_cache, c, from, to, || {
            (
                sub_point(c, from, to, f, t, k, n),
                sub_point(c, from, to, f, t, k + 1, n),
            )
        })
    }

    fn braking_geo(&self, c: &Ctx) -> GeoPoint {
        c.frame.to_geo(&guidance::braking_point(
            &c.pos,
            &c.vel,
            self.cfg.acc_hor_m_s2,
        ))
    }

    /// One step: `Some(task)` to fly now, `None` when the step changed and must run again.
    fn tick_step(&mut self, c: &Ctx) -> Option<FlightTask> {
        match self.step {
            Step::Start => {
                if self.mode != NavMode::Mission {
                    self.step = Step::HoldHere;
                } else {
                    self.begin_item(c);
                }
                None
            }
            Step::Next => {
                if self.mode != NavMode::Mission {
                    self.step = Step::HoldHere;
                } else {
                    self.advance(c);
                }
                None
            }
            Step::HoldHere => {
                self.step = Step::Hold {
                    at: self.braking_geo(c),
                    yaw_rad: None,
                };
                None
            }
            Step::Climb {
                from,
                to,
                yaw_rad,
                from_ground,
                then,
            } => {
                let target = c.frame.to_ned(&to);
                if c.geo.alt_amsl_m >= to.alt_amsl_m - self.cfg.alt_rad_m {
                    self.on_ground = false;
                    self.climbed(c, to, yaw_rad, then);
                    return None;
                }
                if from_ground {
                    Some(FlightTask::Takeoff {
                        xy_ned_m: [target.x, target.y],
                        alt_ned_z_m: target.z,
                        yaw_rad,
                    })
                } else {
                    Some(FlightTask::Line {
                        from_ned_m: c.frame.to_ned(&from),
                        to_ned_m: target,
                        cruise_m_s: self.up_speed(),
                        end_m_s: 0.0,
                        yaw_rad,
                    })
                }
            }
            Step::Fly {
                from,
                to,
                cruise_m_s,
                end_m_s,
                acc_rad_m,
                yaw_rad,
                then,
                seg,
            } => {
                let (f, t) = self.leg_ned(c, &from, &to);
                let d = t - c.pos;
                if d.xy().norm() <= acc_rad_m && d.z.abs() <= self.cfg.alt_rad_m {
                    self.arrived(c, to, yaw_rad, then);
                    return None;
                }
                let n = segments(&f, &t);
                let mut k = seg.min(n - 1);
                let (mut a, mut b) = self.sub_leg(c, &from, &to, &f, &t, k, n);
                // Move to the next sub-leg once the vehicle is past the end of this one.
                while k + 1 < n && (c.pos - a).dot(&(b - a)) >= (b - a).norm_squared() {
                    k += 1;
                    (a, b) = self.sub_leg(c, &from, &to, &f, &t, k, n);
                }
                if let Step::Fly { seg, .. } = &mut self.step {
                    *seg = k;
                }
                let end = if k + 1 < n { cruise_m_s } else { end_m_s };
                if k + 1 == n && end_m_s > 0.0 {
                    // A corner flown through: the line ends where the turn begins, one
                    // acceptance radius before the waypoint, so the controller's braking
                    // profile arrives there at the corner speed (see `corner_speed_m_s`).
                    // On a steep leg no farther back than `NAV_MC_ALT_RAD` vertically,
                    // so that the line's end lies inside the acceptance cylinder (else
                    // a vertical leg would end 1 m short of a 0.8 m vertical radius and
                    // never be reached).
                    let ab = b - a;
                    let len = ab.norm();
                    if len > 1e-6 {
                        let uz = (ab.z / len).abs().max(1e-9);
                        let back = acc_rad_m.min(self.cfg.alt_rad_m / uz).min(0.5 * len);
                        b -= ab * (back / len);
                    }
                }
                // The climb/descent speed limits the speed along a sloped leg (read every
                // tick, so a DO_CHANGE_SPEED of type 2/3 applies to this leg at once).
                let speed =
                    guidance::leg_speed_m_s(&a, &b, cruise_m_s, self.up_speed(), self.down_speed());
                Some(FlightTask::Line {
                    from_ned_m: a,
                    to_ned_m: b,
                    cruise_m_s: speed,
                    end_m_s: end.min(speed),
                    yaw_rad,
                })
            }
            Step::Wait {
                until_us,
                at,
                yaw_rad,
                then_next,
            } => {
                if c.now_us >= until_us {
                    self.step = if then_next {
                        Step::Next
                    } else {
                        Step::Hold { at, yaw_rad }
                    };
                    return None;
                }
                Some(FlightTask::Hold {
                    pos_ned_m: c.frame.to_ned(&at),
                    yaw_rad,
                })
            }
            Step::Hold { at, yaw_rad } => Some(FlightTask::Hold {
                pos_ned_m: c.frame.to_ned(&at),
                yaw_rad,
            }),
            Step::Landing {
                at,
                start_alt_amsl_m,
            } => {
                if self.touched_down(c, start_alt_amsl_m) {
                    self.on_ground = true;
                    self.finished_landing = true;
                    self.step = Step::Landed;
                    if self.mode == NavMode::Mission {
                        self.reached(c);
                        self.set_state(MissionState::Complete);
                    }
                    return None;
                }
                let p = c.frame.to_ned(&at);
                Some(FlightTask::Land {
                    xy_ned_m: Some([p.x, p.y]),
                    descent_m_s: self.cfg.land_m_s,
                    yaw_rad: None,
                })
            }
            Step::Landed => Some(FlightTask::Idle),
            Step::Orbit { spec, approach } => Some(self.orbit_tick(c, spec, approach)),
            Step::Follow { hold } => Some(self.follow_tick(c, hold)),
        }
    }

    /// Touchdown: reported by the caller, or still for `STILL_FOR_S` after having descended
    /// (or while within 0.5 m of home's altitude).
    fn touched_down(&mut self, c: &Ctx, start_alt_amsl_m: f64) -> bool {
        if self.touchdown_reported {
            return true;
        }
        if self.land_detector_external {
            // The caller's land detector (thrust-based) decides: stillness alone is also
            // what a hover in a gust lull looks like.
            return false;
        }
        if c.vel.norm() > STILL_M_S {
            self.still_since_us = None;
            return false;
        }
        let since = *self.still_since_us.get_or_insert(c.now_us);
        let descended = start_alt_amsl_m - c.geo.alt_amsl_m > 0.3 || c.alt_rel_m() < 0.5;
        descended && c.now_us.saturating_sub(since) as f64 * 1e-6 >= STILL_FOR_S
    }

    fn climbed(&mut self, c: &Ctx, at: GeoPoint, yaw_rad: Option<f64>, then: AfterClimb) {
        match then {
            AfterClimb::TakeoffItem { then_to } => {
                self.reached(c);
                self.leg_from = Some(at);
                self.step = match then_to {
                    Some(to) => Step::Fly {
                        from: at,
                        to,
                        cruise_m_s: self.cruise(),
                        end_m_s: 0.0,
                        acc_rad_m: self.cfg.acc_rad_m,
                        yaw_rad,
                        seg: 0,
                        then: AfterFly::Item {
                            hold_s: 0.0,
                            forever: false,
                        },
                    },
                    None => Step::Next,
                };
            }
            AfterClimb::Rebegin => {
                self.leg_from = Some(at);
                self.step = Step::Start;
            }
            AfterClimb::Rtl => self.step = self.rtl_return(c, at),
            AfterClimb::Hold => {
                self.takeoff_done = true;
                self.step = Step::Hold { at, yaw_rad };
            }
        }
    }

    fn arrived(&mut self, c: &Ctx, to: GeoPoint, yaw_rad: Option<f64>, then: AfterFly) {
        match then {
            AfterFly::Item { hold_s, forever } => {
                self.reached(c);
                self.leg_from = Some(to);
                let autocontinue = self
                    .items
                    .get(self.current)
                    .is_none_or(|it| it.autocontinue);
                self.step = if forever {
                    Step::Hold { at: to, yaw_rad }
                } else if hold_s > 0.0 {
                    let until_us = c.now_us.saturating_add((hold_s * 1e6) as u64);
                    Step::Wait {
                        until_us,
                        at: to,
                        yaw_rad,
                        then_next: autocontinue,
                    }
                } else if autocontinue {
                    Step::Next
                } else {
                    Step::Hold { at: to, yaw_rad }
                };
            }
            AfterFly::Land => {
                self.still_since_us = None;
                self.touchdown_reported = false;
                self.step = Step::Landing {
                    at: to,
                    start_alt_amsl_m: c.geo.alt_amsl_m,
                };
            }
            AfterFly::Hold => self.step = Step::Hold { at: to, yaw_rad },
            AfterFly::RtlHome => self.step = self.rtl_descend(c, to),
            AfterFly::RtlDescended => {
                self.step = Step::Landing {
                    at: to,
                    start_alt_amsl_m: c.geo.alt_amsl_m,
                };
            }
        }
    }
}
