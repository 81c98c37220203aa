//! Guidance: turns a [`FlightTask`] into what the loops track (position/velocity
//! setpoints, or an attitude + thrust), with the along-track speed profile of a line, the
//! take-off and landing descents, and the stick mappings.

use super::params::Gains;
use super::position::PosVelSetpoint;
use super::task::{FlightTask, StickMode};
use crate::autopilot::StateEstimate;
use crate::{Quat, Vec3};

/// Stick deadzone around centre (fraction of full deflection).
const STICK_DEADZONE: f64 = 0.05;
/// [m/s] horizontal speed below which released sticks capture the hold point.
const BRAKE_CAPTURE_M_S: f64 = 0.3;

/// How the heading setpoint moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum YawDemand {
    /// Keep the current heading setpoint.
    Keep,
    /// Turn towards this heading [rad] at up to the given rate [rad/s].
    Towards {
        /// [rad] target heading.
        yaw_rad: f64,
        /// [rad/s] slew-rate limit.
        rate_max_rad_s: f64,
    },
    /// Turn at this rate [rad/s] (world z, clockwise from above).
    Rate(f64),
}

/// What the loops must track this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Demand {
    /// Motors off.
    Idle,
    /// Position/velocity control.
    PosVel(PosVelSetpoint),
    /// Attitude setpoint [FRD→NED] (its heading is replaced by the yaw setpoint when
    /// `use_yaw_sp`) and collective thrust, fraction 0..1 of maximum.
    AttThrust {
        /// Attitude (or, with `use_yaw_sp`, the tilt relative to the heading).
        tilt: Quat,
        /// Collective thrust, fraction 0..1 of maximum.
        thrust: f64,
        /// Compose `tilt` with the controller's yaw setpoint.
        use_yaw_sp: bool,
    },
    /// Body rates [rad/s] + collective thrust fraction.
    Rates {
        /// [rad/s] body-rate setpoint, FRD.
        rate_frd_rad_s: Vec3,
        /// Collective thrust, fraction 0..1 of maximum.
        thrust: f64,
    },
    /// Tilt from the sticks (roll/pitch only) with the vertical axis under velocity control.
    TiltVertical {
        /// Tilt relative to the heading (roll/pitch only).
        tilt: Quat,
        /// Vertical setpoint (its horizontal parts are ignored).
        vertical: PosVelSetpoint,
    },
}

/// Along-track progress of a [`FlightTask::Line`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineProgress {
    /// [m] along-track distance still to go to the line's end (negative once past it).
    pub remaining_m: f64,
    /// [m] distance from the line (perpendicular).
    pub cross_track_m: f64,
    /// [m/s] current speed along the line (estimate).
    pub along_speed_m_s: f64,
    /// [m/s] along-track speed the profile commands.
    pub profile_speed_m_s: f64,
}

/// Guidance state: captured hold points and the line profile.
#[derive(Clone, Debug, Default)]
pub struct Guidance {
    /// Position captured when a hold starts without a given point (sticks centred, bad task).
    hold_ned_m: Option<Vec3>,
    /// Altitude captured when the throttle stick is centred.
    hold_z_m: Option<f64>,
    /// The line being flown (from, to) and its profile speed [m/s].
    line: Option<(Vec3, Vec3, f64)>,
    progress: Option<LineProgress>,
}

impl Guidance {
    /// Forget captures and the profile.
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// Progress along the current line, if a line is flown.
    pub fn line_progress(&self) -> Option<LineProgress> {
        self.progress
    }

    /// Capture (or reuse) a hold point at the current position.
    pub fn hold_here(&mut self, est: &StateEstimate) -> Vec3 {
        *self.hold_ned_m.get_or_insert(est.pos_ned_m)
    }

    /// Demand and yaw demand for `task`; `dt_s` is the position-loop period.
    pub fn update(
        &mut self,
        g: &Gains,
        task: &FlightTask,
        est: &StateEstimate,
        dt_s: f64,
    ) -> (Demand, YawDemand) {
        if !matches!(task, FlightTask::Line { .. }) {
            self.line = None;
            self.progress = None;
        }
        let auto_yaw = |y: Option<f64>| match y {
            Some(yaw_rad) => YawDemand::Towards {
                yaw_rad,
                rate_max_rad_s: g.yaw_rate_auto_rad_s,
            },
            None => YawDemand::Keep,
        };
        let keep_hold = matches!(
            task,
            FlightTask::Manual {
                mode: StickMode::Position,
                ..
            }
        );
        if !keep_hold {
            self.hold_ned_m = None;
        }
        if !matches!(
            task,
            FlightTask::Manual {
                mode: StickMode::Position | StickMode::Altitude,
                ..
            }
        ) {
            self.hold_z_m = None;
        }
        match *task {
            FlightTask::Idle => (Demand::Idle, YawDemand::Keep),
            FlightTask::Hold { pos_ned_m, yaw_rad } => (
                Demand::PosVel(PosVelSetpoint::hold(&pos_ned_m, g)),
                auto_yaw(yaw_rad),
            ),
            FlightTask::Line {
                from_ned_m,
                to_ned_m,
                cruise_m_s,
                end_m_s,
                yaw_rad,
            } => (
                Demand::PosVel(self.line(
                    g,
                    &from_ned_m,
                    &to_ned_m,
                    cruise_m_s,
                    end_m_s,
                    est,
                    dt_s,
                )),
                auto_yaw(yaw_rad),
            ),
            FlightTask::Takeoff {
                xy_ned_m,
                alt_ned_z_m,
                yaw_rad,
            } => {
                let mut sp =
                    PosVelSetpoint::hold(&Vec3::new(xy_ned_m[0], xy_ned_m[1], alt_ned_z_m), g);
                sp.z_up_max_m_s = g.tko_speed_m_s.min(g.z_vel_max_up_m_s);
                (Demand::PosVel(sp), auto_yaw(yaw_rad))
            }
            FlightTask::Land {
                xy_ned_m,
                descent_m_s,
                yaw_rad,
            } => {
                let xy = xy_ned_m.unwrap_or_else(|| {
                    let h = self.hold_here(est);
                    [h.x, h.y]
                });
                // Keep the captured hold for the next tick even though this is not a manual task.
                if xy_ned_m.is_none() {
                    self.hold_ned_m = Some(Vec3::new(xy[0], xy[1], 0.0));
                }
                let height_m = -est.pos_ned_m.z;
                let mut v = descent_m_s
                    .clamp(0.05, 1.0)
                    .min(g.land_speed_m_s)
                    .min(g.z_vel_max_dn_m_s);
                if height_m < g.land_alt2_m {
                    v = v.min(g.land_crawl_m_s);
                }
                let sp = PosVelSetpoint {
                    pos_xy_m: Some(xy),
                    pos_z_m: None,
                    vel_ff_ned_m_s: Vec3::new(0.0, 0.0, v),
                    ..PosVelSetpoint::hold(&Vec3::zeros(), g)
                };
                (Demand::PosVel(sp), auto_yaw(yaw_rad))
            }
            FlightTask::Trajectory {
                pos_ned_m,
                vel_ned_m_s,
                accel_ned_m_s2,
                yaw_rad,
                yaw_rate_rad_s,
            } => {
                let yaw = match (yaw_rad, yaw_rate_rad_s) {
                    (Some(y), _) => YawDemand::Towards {
                        yaw_rad: y,
                        rate_max_rad_s: g.rate_max_rad_s[2],
                    },
                    (None, Some(r)) => YawDemand::Rate(r),
                    (None, None) => YawDemand::Keep,
                };
                let acc = accel_ned_m_s2.unwrap_or_else(Vec3::zeros);
                let sp = match (pos_ned_m, vel_ned_m_s) {
                    (Some(p), v) => PosVelSetpoint {
                        vel_ff_ned_m_s: v.unwrap_or_else(Vec3::zeros),
                        acc_ff_ned_m_s2: acc,
                        ..PosVelSetpoint::hold(&p, g)
                    },
                    (None, Some(v)) => PosVelSetpoint::velocity(&v, &acc, g),
                    (None, None) if accel_ned_m_s2.is_some() => {
                        PosVelSetpoint::velocity(&est.vel_ned_m_s, &acc, g)
                    }
                    (None, None) => {
                        self.hold_ned_m.get_or_insert(est.pos_ned_m);
                        PosVelSetpoint::hold(&self.hold_ned_m.unwrap_or(est.pos_ned_m), g)
                    }
                };
                if pos_ned_m.is_some() || vel_ned_m_s.is_some() || accel_ned_m_s2.is_some() {
                    self.hold_ned_m = None;
                }
                (Demand::PosVel(sp), yaw)
            }
            FlightTask::Attitude {
                att,
                rate_frd_rad_s,
                thrust,
            } => {
                let thrust = thrust.clamp(0.0, 1.0);
                match (att, rate_frd_rad_s) {
                    (Some(q), _) => (
                        Demand::AttThrust {
                            tilt: q,
                            thrust,
                            use_yaw_sp: false,
                        },
                        YawDemand::Keep,
                    ),
                    (None, Some(w)) => (
                        Demand::Rates {
                            rate_frd_rad_s: w,
                            thrust,
                        },
                        YawDemand::Keep,
                    ),
                    (None, None) => (
                        Demand::AttThrust {
                            tilt: Quat::identity(),
                            thrust,
                            use_yaw_sp: true,
                        },
                        YawDemand::Keep,
                    ),
                }
            }
            FlightTask::Manual {
                roll,
                pitch,
                yaw,
                throttle,
                mode,
            } => {
                let (roll, pitch, yaw) = (
                    roll.clamp(-1.0, 1.0),
                    pitch.clamp(-1.0, 1.0),
                    yaw.clamp(-1.0, 1.0),
                );
                let throttle = throttle.clamp(0.0, 1.0);
                let yaw_d = YawDemand::Rate(deadzone(yaw) * g.man_yaw_max_rad_s);
                // Pitch stick forward (+) = nose down; roll stick right (+) = right side down.
                let tilt =
                    Quat::from_scaled_axis(Vec3::new(roll, -pitch, 0.0) * g.man_tilt_max_rad);
                match mode {
                    StickMode::Stabilized => (
                        Demand::AttThrust {
                            tilt,
                            thrust: stick_thrust(g, throttle),
                            use_yaw_sp: true,
                        },
                        yaw_d,
                    ),
                    StickMode::Altitude => (
                        Demand::TiltVertical {
                            tilt,
                            vertical: self.stick_vertical(g, throttle, est),
                        },
                        yaw_d,
                    ),
                    StickMode::Position => {
                        let mut sp = self.stick_vertical(g, throttle, est);
                        let (r, p) = (deadzone(roll), deadzone(pitch));
                        let speed_xy = est.vel_ned_m_s.x.hypot(est.vel_ned_m_s.y);
                        if r == 0.0
                            && p == 0.0
                            && (self.hold_ned_m.is_some() || speed_xy < BRAKE_CAPTURE_M_S)
                        {
                            // Sticks centred and (nearly) stopped: hold this point.
                            let h = *self.hold_ned_m.get_or_insert(est.pos_ned_m);
                            sp.pos_xy_m = Some([h.x, h.y]);
                        } else if r == 0.0 && p == 0.0 {
                            // Sticks just released: brake first (velocity 0), capture later.
                            sp.pos_xy_m = None;
                        } else {
                            self.hold_ned_m = None;
                            let psi = est.yaw_rad();
                            let (s, c) = psi.sin_cos();
                            let (fwd, right) = (p * g.vel_manual_m_s, r * g.vel_manual_m_s);
                            sp.pos_xy_m = None;
                            sp.vel_ff_ned_m_s.x = c * fwd - s * right;
                            sp.vel_ff_ned_m_s.y = s * fwd + c * right;
                        }
                        (Demand::PosVel(sp), yaw_d)
                    }
                }
            }
        }
    }

    /// Vertical setpoint from the throttle stick: centre = hold the captured altitude.
    fn stick_vertical(&mut self, g: &Gains, throttle: f64, est: &StateEstimate) -> PosVelSetpoint {
        let t = deadzone(2.0 * throttle - 1.0);
        let mut sp = PosVelSetpoint::velocity(&Vec3::zeros(), &Vec3::zeros(), g);
        if t == 0.0 {
            sp.pos_z_m = Some(*self.hold_z_m.get_or_insert(est.pos_ned_m.z));
        } else {
            self.hold_z_m = None;
            sp.vel_ff_ned_m_s.z = if t > 0.0 {
                -t * g.z_vel_max_up_m_s
            } else {
                -t * g.z_vel_max_dn_m_s
            };
        }
        sp
    }

    #[allow(clippy::too_many_arguments)]
    fn line(
        &mut self,
        g: &Gains,
        from: &Vec3,
        to: &Vec3,
        cruise_m_s: f64,
        end_m_s: f64,
        est: &StateEstimate,
        dt_s: f64,
    ) -> PosVelSetpoint {
        let seg = to - from;
        let len = seg.norm();
        if len < 1e-3 {
            self.progress = None;
            return PosVelSetpoint::hold(to, g);
        }
        let dir = seg / len;
        let p = est.pos_ned_m - from;
        let s = p.dot(&dir);
        let cross = p - dir * s;
        let remaining = len - s;
        let along = est.vel_ned_m_s.dot(&dir);
        // Speed limits along this direction: horizontal and vertical caps.
        let h = dir.x.hypot(dir.y);
        let mut vmax = cruise_m_s.max(0.0).min(g.xy_vel_max_m_s / h.max(1e-6));
        let vz_lim = if dir.z < 0.0 {
            g.z_vel_max_up_m_s
        } else {
            g.z_vel_max_dn_m_s
        };
        vmax = vmax.min(vz_lim / dir.z.abs().max(1e-6));
        let end = end_m_s.clamp(0.0, vmax);
        let a = g.acc_hor_m_s2;
        let mut prof = match self.line {
            Some((f, t, v)) if f == *from && t == *to => v,
            _ => along.clamp(0.0, vmax),
        };
        // Square-root braking law towards the end speed; P law in the last metres.
        let brake = if remaining > 0.0 {
            (end * end + 2.0 * a * remaining).sqrt()
        } else {
            end
        };
        let target = if end > 0.0 {
            vmax.min(brake)
        } else if remaining > 0.0 {
            vmax.min(brake).min(g.pos_p[0] * remaining)
        } else {
            // Past the end of a stop: come back under the P law.
            vmax.min(g.pos_p[0] * -remaining)
        };
        let prev = prof;
        prof = if target > prof {
            (prof + a * dt_s).min(target)
        } else {
            target
        };
        let accel = if dt_s > 0.0 {
            (prof - prev) / dt_s
        } else {
            0.0
        };
        self.line = Some((*from, *to, prof));
        self.progress = Some(LineProgress {
            remaining_m: remaining,
            cross_track_m: cross.norm(),
            along_speed_m_s: along,
            profile_speed_m_s: prof,
        });
        let sign = if end == 0.0 && remaining < 0.0 {
            -1.0
        } else {
            1.0
        };
        let vel = dir * (sign * prof)
            - Vec3::new(
                g.pos_p[0] * cross.x,
                g.pos_p[0] * cross.y,
                g.pos_p[1] * cross.z,
            );
        let mut sp = PosVelSetpoint::velocity(&vel, &(dir * accel.max(-a).min(a)), g);
        sp.xy_speed_max_m_s = g.xy_vel_max_m_s;
        sp
    }
}

/// Remove the centre deadzone and rescale to −1..1.
fn deadzone(x: f64) -> f64 {
    if x.abs() <= STICK_DEADZONE {
        0.0
    } else {
        (x - STICK_DEADZONE * x.signum()) / (1.0 - STICK_DEADZONE)
    }
}

/// Throttle stick 0..1 → collective thrust fraction: 0 → 0, ½ → hover, 1 → MPC_THR_MAX.
/// The hover point is filled in by the controller ([`Gains::thr_hover`] must be set).
pub fn stick_thrust(g: &Gains, throttle: f64) -> f64 {
    let hover = g.thr_hover.unwrap_or(0.5);
    if throttle <= 0.5 {
        2.0 * throttle * hover
    } else {
        hover + (2.0 * throttle - 1.0) * (g.thr_max - hover)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn est_at(p: Vec3, v: Vec3) -> StateEstimate {
        StateEstimate {
            pos_ned_m: p,
            vel_ned_m_s: v,
            ..Default::default()
        }
    }

    #[test]
    fn line_profile_accelerates_cruises_and_brakes() {
        let g = Gains::default();
        let mut gd = Guidance::default();
        let task = FlightTask::Line {
            from_ned_m: Vec3::zeros(),
            to_ned_m: Vec3::new(100.0, 0.0, 0.0),
            cruise_m_s: 10.0,
            end_m_s: 0.0,
            yaw_rad: None,
        };
        // At the start: profile grows by a·dt.
        let (d, _) = gd.update(&g, &task, &est_at(Vec3::zeros(), Vec3::zeros()), 0.01);
        let Demand::PosVel(sp) = d else { panic!() };
        assert!((sp.vel_ff_ned_m_s.x - g.acc_hor_m_s2 * 0.01).abs() < 1e-9);
        // Mid-line, off to the east by 1 m: cruise speed and a westward correction.
        for _ in 0..1000 {
            gd.update(
                &g,
                &task,
                &est_at(Vec3::new(50.0, 1.0, 0.0), Vec3::new(10.0, 0.0, 0.0)),
                0.01,
            );
        }
        let (d, _) = gd.update(
            &g,
            &task,
            &est_at(Vec3::new(50.0, 1.0, 0.0), Vec3::new(10.0, 0.0, 0.0)),
            0.01,
        );
        let Demand::PosVel(sp) = d else { panic!() };
        assert!((sp.vel_ff_ned_m_s.x - 10.0).abs() < 1e-9 && sp.vel_ff_ned_m_s.y < 0.0);
        let lp = gd.line_progress().unwrap();
        assert!((lp.remaining_m - 50.0).abs() < 1e-9 && (lp.cross_track_m - 1.0).abs() < 1e-9);
        // 10 m from the end: braking speed √(2·a·10); 2 m from it: the P law.
        let (d, _) = gd.update(
            &g,
            &task,
            &est_at(Vec3::new(90.0, 0.0, 0.0), Vec3::new(10.0, 0.0, 0.0)),
            0.01,
        );
        let Demand::PosVel(sp) = d else { panic!() };
        assert!((sp.vel_ff_ned_m_s.x - (2.0 * g.acc_hor_m_s2 * 10.0f64).sqrt()).abs() < 1e-9);
        let (d, _) = gd.update(
            &g,
            &task,
            &est_at(Vec3::new(98.0, 0.0, 0.0), Vec3::new(3.0, 0.0, 0.0)),
            0.01,
        );
        let Demand::PosVel(sp) = d else { panic!() };
        assert!((sp.vel_ff_ned_m_s.x - g.pos_p[0] * 2.0).abs() < 1e-9);
        // Past the end: come back.
        let (d, _) = gd.update(
            &g,
            &task,
            &est_at(Vec3::new(100.5, 0.0, 0.0), Vec3::zeros()),
            0.01,
        );
        let Demand::PosVel(sp) = d else { panic!() };
        assert!(sp.vel_ff_ned_m_s.x < 0.0);
    }

    #[test]
    fn land_slows_near_the_ground() {
        let g = Gains::default();
        let mut gd = Guidance::default();
        let task = FlightTask::Land {
            xy_ned_m: None,
            descent_m_s: 5.0,
            yaw_rad: None,
        };
        let (d, _) = gd.update(
            &g,
            &task,
            &est_at(Vec3::new(0.0, 0.0, -20.0), Vec3::zeros()),
            0.01,
        );
        let Demand::PosVel(sp) = d else { panic!() };
        assert!(
            sp.pos_z_m.is_none()
                && sp.vel_ff_ned_m_s.z <= 1.0
                && sp.vel_ff_ned_m_s.z == g.land_speed_m_s
        );
        let (d, _) = gd.update(
            &g,
            &task,
            &est_at(Vec3::new(0.0, 0.0, -1.0), Vec3::zeros()),
            0.01,
        );
        let Demand::PosVel(sp) = d else { panic!() };
        assert_eq!(sp.vel_ff_ned_m_s.z, g.land_crawl_m_s);
    }

    #[test]
    fn sticks() {
        let g = Gains {
            thr_hover: Some(0.4),
            ..Default::default()
        };
        assert!((stick_thrust(&g, 0.5) - 0.4).abs() < 1e-12);
        assert_eq!(stick_thrust(&g, 0.0), 0.0);
        assert!((stick_thrust(&g, 1.0) - g.thr_max).abs() < 1e-12);
        let mut gd = Guidance::default();
        let e = est_at(Vec3::new(3.0, 4.0, -5.0), Vec3::zeros());
        let t = FlightTask::Manual {
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            throttle: 0.5,
            mode: StickMode::Position,
        };
        let (d, _) = gd.update(&g, &t, &e, 0.01);
        let Demand::PosVel(sp) = d else { panic!() };
        assert_eq!(sp.pos_xy_m, Some([3.0, 4.0]));
        assert_eq!(sp.pos_z_m, Some(-5.0));
        let t = FlightTask::Manual {
            roll: 0.0,
            pitch: 1.0,
            yaw: 0.0,
            throttle: 1.0,
            mode: StickMode::Position,
        };
        let (d, _) = gd.update(&g, &t, &e, 0.01);
        let Demand::PosVel(sp) = d else { panic!() };
        assert!((sp.vel_ff_ned_m_s.x - g.vel_manual_m_s).abs() < 1e-9 && sp.vel_ff_ned_m_s.z < 0.0);
    }
}
