//! The on-board flight controller: a cascade position → velocity → attitude → rate →
//! mixer, fed by one [`FlightTask`] per tick.
//!
//! The navigator and commander only ever say *what* to fly (a [`FlightTask`]); the
//! controller decides *how*. Every value in a task is finite by contract (the link and
//! commander refuse NaN/inf before a task is built); the controller checks anyway and
//! replaces a task holding a non-finite or absurd (|x| > 1e7) value by a position hold.
//!
//! Stages (one file each, pure math, no I/O):
//! [`guidance`] task → setpoints, [`position`] P → velocity setpoint, [`velocity`] PID →
//! thrust vector, [`attitude`] thrust + yaw → attitude → rate setpoint, [`rate`] PID →
//! torque, [`accel_z`] PI on the measured vertical acceleration → collective trim,
//! [`mixer`] torque + thrust → ESC commands. Each runs at its own rate in simulated time
//! (`MC_ATT_RATE_HZ`, `MPC_RATE_HZ`; the rate and vertical-acceleration loops run every
//! call).

pub mod accel_z;
pub mod attitude;
pub mod closed_loop;
pub mod guidance;
pub mod mixer;
pub mod params;
pub mod position;
pub mod rate;
pub mod scenarios;
pub mod task;
pub mod velocity;

pub use guidance::LineProgress;
pub use params::{Gains, PARAMS};
pub use task::{FlightTask, StickMode};

use crate::autopilot::params::ParamStore;
use crate::autopilot::StateEstimate;
use crate::world::Airframe;
use crate::{Mat3, Quat, Vec3, GRAVITY_M_S2};
use accel_z::{AccelInput, VerticalAccelLoop};
use guidance::{Demand, Guidance, YawDemand};
use mixer::{Mixer, RotorLayout};
use rate::{RateControl, RateFlags};
use velocity::{ThrustLimits, VelocityControl};

/// Largest magnitude accepted in a task (positions in metres, speeds, angles); beyond it
/// the task is refused and replaced by a hold.
const TASK_VALUE_MAX: f64 = 1e7;

/// The airframe as the controller needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleModel {
    /// [kg] total mass.
    pub mass_kg: f64,
    /// [kg·m²] inertia about the CoM, body FRD.
    pub inertia_kg_m2: Mat3,
    /// Rotors in motor order (PX4 quad X: 1 FR CCW, 2 RL CCW, 3 FL CW, 4 RR CW).
    pub rotors: [RotorLayout; 4],
    /// [rad/s] rotor speed at full ESC command.
    pub max_rotor_speed_rad_s: f64,
    /// Thrust fraction at ESC command `i/(N−1)` (see [`mixer::THRUST_CURVE_N`]).
    pub thrust_curve: [f64; mixer::THRUST_CURVE_N],
}

/// What one controller tick produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerOutput {
    /// ESC commands 0..1, motor order of the airframe.
    pub motor_cmd: [f64; 4],
    /// The mixer or the thrust limits could not meet the demand this tick.
    pub saturated: bool,
    /// Attitude setpoint (FRD → NED).
    pub att_sp: Quat,
    /// [rad/s] body-rate setpoint, FRD.
    pub rate_sp_frd_rad_s: Vec3,
    /// [N·m] torque setpoint, FRD.
    pub torque_sp_frd_nm: Vec3,
    /// Collective thrust setpoint, fraction 0..1 of the maximum.
    pub thrust_sp: f64,
    /// [m/s] velocity setpoint, NED, when the velocity loop is in use.
    pub vel_sp_ned_m_s: Option<Vec3>,
    /// The land detector says the vehicle is on the ground.
    pub landed: bool,
}

/// Stage scheduler on simulated time.
#[derive(Clone, Copy, Debug, Default)]
struct Schedule {
    last_us: Option<u64>,
}

impl Schedule {
    /// `Some(dt_s)` when the stage is due at `now_us` with period `period_us`.
    fn due(&mut self, now_us: u64, period_us: u64) -> Option<f64> {
        match self.last_us {
            Some(last) if now_us >= last && now_us - last + 1 < period_us => None,
            Some(last) if now_us >= last => {
                // Keep the phase unless more than a period late.
                let dt_us = now_us - last;
                let next = if dt_us < 2 * period_us {
                    last + period_us
                } else {
                    now_us
                };
                self.last_us = Some(next.min(now_us));
                Some(dt_us as f64 * 1e-6)
            }
            _ => {
                self.last_us = Some(now_us);
                Some(period_us as f64 * 1e-6)
            }
        }
    }
}

/// The flight controller of one vehicle.
#[derive(Clone, Debug)]
pub struct Controller {
    model: VehicleModel,
    gains: Gains,
    mixer: Mixer,
    limits: ThrustLimits,
    rate: RateControl,
    vel: VelocityControl,
    guidance: Guidance,
    pos_sched: Schedule,
    att_sched: Schedule,
    /// [µs] position/velocity and attitude stage periods.
    pos_period_us: u64,
    att_period_us: u64,
    yaw_sp_rad: Option<f64>,
    yaw_rate_ff_rad_s: f64,
    att_sp: Quat,
    rate_sp_frd_rad_s: Vec3,
    rates_direct: bool,
    thrust_n: f64,
    /// Vertical acceleration loop, active while the velocity stage flies the vertical axis.
    acc_z: VerticalAccelLoop,
    /// [m/s²] NED vertical acceleration the velocity stage commanded (`None` = the loop
    /// is off: direct thrust or rates, idle).
    acc_z_cmd_m_s2: Option<f64>,
    /// 1 / cos(tilt) of the thrust setpoint: body-axis thrust per unit of vertical force.
    thrust_per_lift: f64,
    /// [N] collective thrust applied at the last call (with the acceleration trim).
    thrust_applied_n: f64,
    vel_sp: Option<Vec3>,
    /// Horizontal velocity setpoint of the previous position tick (slew limit memory).
    vel_sp_prev: Option<Vec3>,
    thrust_limited: bool,
    flags: RateFlags,
    landed: bool,
    land_timer_s: f64,
    airborne_timer_s: f64,
    landed_z_m: Option<f64>,
    bad_task_hold: Option<Vec3>,
    shutdown: bool,
}

impl VehicleModel {
    /// What the controller needs from an airframe.
    pub fn from_airframe(a: &Airframe) -> Self {
        let r = |i: usize| RotorLayout {
            position_frd_m: a.rotors[i].position_frd_m,
            spin: a.rotors[i].spin,
            thrust_coeff: a.rotors[i].thrust_coeff,
            torque_coeff: a.rotors[i].torque_coeff,
        };
        Self {
            mass_kg: a.mass_kg,
            inertia_kg_m2: a.inertia_kg_m2,
            rotors: [r(0), r(1), r(2), r(3)],
            max_rotor_speed_rad_s: a.max_rotor_speed_rad_s,
            thrust_curve: airframe_thrust_curve(a),
        }
    }
}

/// The airframe's static thrust curve (what a bench test of motor + ESC + propeller on a
/// full pack gives): steady rotor speed at command·V_full (seed 000 motor balance, via
/// [`Airframe::steady_rotor_speed_rad_s`]), thrust ∝ ω², normalised at full command.
pub fn airframe_thrust_curve(a: &Airframe) -> [f64; mixer::THRUST_CURVE_N] {
    let v = a.battery.full_voltage_v();
    let w1 = a.steady_rotor_speed_rad_s(v);
    std::array::from_fn(|i| {
        let u = i as f64 / (mixer::THRUST_CURVE_N - 1) as f64;
        let w = a.steady_rotor_speed_rad_s(u * v);
        if w1 > 0.0 {
            (w / w1).powi(2)
        } else {
            u * u
        }
    })
}

impl Controller {
    /// Controller for `airframe`: mixer = pseudo-inverse of the allocation derived from
    /// its rotor geometry, hover thrust from its mass; gains from `params`.
    pub fn new(airframe: &Airframe, params: &ParamStore) -> Self {
        Self::with_model(VehicleModel::from_airframe(airframe), params)
    }

    /// Controller for `model` with the gains in `params`.
    pub fn with_model(model: VehicleModel, params: &ParamStore) -> Self {
        let mixer = Mixer::with_thrust_curve(
            &model.rotors,
            model.max_rotor_speed_rad_s,
            &model.thrust_curve,
        );
        let mut c = Self {
            model,
            gains: Gains::default(),
            limits: ThrustLimits {
                mass_kg: model.mass_kg,
                thrust_max_total_n: mixer.thrust_max_total_n(),
                hover_thrust_n: model.mass_kg * GRAVITY_M_S2,
            },
            mixer,
            rate: RateControl::new(model.inertia_kg_m2),
            vel: VelocityControl::default(),
            guidance: Guidance::default(),
            pos_sched: Schedule::default(),
            att_sched: Schedule::default(),
            pos_period_us: 10_000,
            att_period_us: 4_000,
            yaw_sp_rad: None,
            yaw_rate_ff_rad_s: 0.0,
            att_sp: Quat::identity(),
            rate_sp_frd_rad_s: Vec3::zeros(),
            rates_direct: false,
            thrust_n: 0.0,
            acc_z: VerticalAccelLoop::default(),
            acc_z_cmd_m_s2: None,
            thrust_per_lift: 1.0,
            thrust_applied_n: 0.0,
            vel_sp: None,
            vel_sp_prev: None,
            thrust_limited: false,
            flags: RateFlags {
                landed: true,
                ..Default::default()
            },
            landed: true,
            land_timer_s: 0.0,
            airborne_timer_s: 0.0,
            landed_z_m: None,
            bad_task_hold: None,
            shutdown: false,
        };
        c.apply_params(params);
        c
    }

    /// Re-read every gain and limit (call after a parameter changed; safe in flight).
    pub fn apply_params(&mut self, params: &ParamStore) {
        let mut g = Gains::from_params(params);
        let tmax = self.limits.thrust_max_total_n;
        let hover_frac = match g.thr_hover {
            Some(h) => h,
            None if tmax > 0.0 => (self.model.mass_kg * GRAVITY_M_S2 / tmax).clamp(0.05, 0.95),
            None => 0.5,
        };
        g.thr_hover = Some(hover_frac);
        self.limits.hover_thrust_n = hover_frac * tmax;
        self.pos_period_us = ((1e6 / g.pos_rate_hz.max(1.0)) as u64).max(1);
        self.att_period_us = ((1e6 / g.att_rate_hz.max(1.0)) as u64).max(1);
        self.gains = g;
    }

    /// Clear integrators, profiles and the schedule (on arm). The vehicle is assumed on
    /// the ground until the land detector sees it fly.
    pub fn reset(&mut self) {
        self.rate.reset();
        self.vel.reset();
        self.guidance.reset();
        self.pos_sched = Schedule::default();
        self.att_sched = Schedule::default();
        self.yaw_sp_rad = None;
        self.yaw_rate_ff_rad_s = 0.0;
        self.rates_direct = false;
        self.thrust_n = 0.0;
        self.acc_z.reset();
        self.acc_z_cmd_m_s2 = None;
        self.thrust_per_lift = 1.0;
        self.thrust_applied_n = 0.0;
        self.vel_sp = None;
        self.vel_sp_prev = None;
        self.thrust_limited = false;
        self.flags = RateFlags {
            landed: true,
            ..Default::default()
        };
        self.landed = true;
        self.land_timer_s = 0.0;
        self.airborne_timer_s = 0.0;
        self.landed_z_m = None;
        self.bad_task_hold = None;
        self.shutdown = false;
    }

    /// Declare the vehicle airborne now (for a start in the air, e.g. tests).
    pub fn set_airborne(&mut self) {
        self.landed = false;
        self.flags.landed = false;
        self.landed_z_m = None;
    }

    /// The gains in use.
    pub fn gains(&self) -> &Gains {
        &self.gains
    }

    /// The mixer in use.
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// Hover collective thrust, fraction 0..1 of the maximum.
    pub fn hover_thrust(&self) -> f64 {
        self.gains.thr_hover.unwrap_or(0.5)
    }

    /// Collective thrust applied at the last call, fraction 0..1 of the maximum.
    pub fn collective_thrust(&self) -> f64 {
        let tmax = self.limits.thrust_max_total_n;
        if tmax > 0.0 {
            self.thrust_applied_n / tmax
        } else {
            0.0
        }
    }

    /// True while the land detector says the vehicle is on the ground.
    pub fn landed_detected(&self) -> bool {
        self.landed
    }

    /// Progress along the line of a [`FlightTask::Line`] being flown.
    pub fn line_progress(&self) -> Option<LineProgress> {
        self.guidance.line_progress()
    }

    /// One tick: `task` to fly, the state estimate, simulated time `now_us` [µs] and the
    /// time since the previous call `dt_s` [s]. Call every physics step.
    #[inline]
    pub fn update(
        &mut self,
        task: &FlightTask,
        est: &StateEstimate,
        now_us: u64,
        dt_s: f64,
    ) -> ControllerOutput {
        let est_fixed;
        let est = if estimate_is_finite(est) {
            est
        } else {
            est_fixed = sanitize(est);
            &est_fixed
        };
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s.min(0.1)
        } else {
            0.0
        };
        if matches!(*task, FlightTask::Idle) {
            self.reset();
            return self.output([0.0; 4], Vec3::zeros(), false);
        }
        let tmax = self.limits.thrust_max_total_n;
        if let Some(dt_pos) = self.pos_sched.due(now_us, self.pos_period_us) {
            // The task is only read here (and at this rate): validate it here.
            let task = if task_is_valid(task) {
                self.bad_task_hold = None;
                *task
            } else {
                let p = *self.bad_task_hold.get_or_insert(est.pos_ned_m);
                FlightTask::Hold {
                    pos_ned_m: p,
                    yaw_rad: None,
                }
            };
            let g = self.gains;
            let (demand, yaw_d) = self.guidance.update(&g, &task, est, dt_pos);
            // One Euler conversion per position tick, shared by the yaw stages.
            let yaw_now = est.yaw_rad();
            self.update_yaw(&yaw_d, yaw_now, dt_pos);
            let yaw_sp = self.yaw_sp_rad.unwrap_or(yaw_now);
            let freeze = self.landed;
            self.rates_direct = false;
            self.vel_sp = None;
            let prev_v = self.vel_sp_prev.take();
            self.thrust_limited = false;
            let acc_z_was_on = self.acc_z_cmd_m_s2.take().is_some();
            let m_eff = self.limits.hover_thrust_n / GRAVITY_M_S2;
            match demand {
                Demand::Idle => {
                    self.thrust_n = 0.0;
                }
                Demand::PosVel(sp) => {
                    let v_raw = position::velocity_setpoint(&g, &sp, &est.pos_ned_m);
                    let prev = prev_v.or(Some(est.vel_ned_m_s));
                    let v_sp = position::slew_xy(prev, v_raw, g.acc_hor_max_m_s2, dt_pos);
                    self.vel_sp_prev = Some(v_sp);
                    let t = self.vel.update(
                        &g,
                        &self.limits,
                        &v_sp,
                        &sp.acc_ff_ned_m_s2,
                        &est.vel_ned_m_s,
                        &est.accel_ned_m_s2,
                        freeze,
                        dt_pos,
                    );
                    self.vel_sp = Some(v_sp);
                    self.thrust_limited = t.limited_xy || t.limited_z;
                    self.att_sp = attitude::attitude_from_thrust(&t.thrust_ned_n, yaw_sp);
                    self.thrust_n = t.thrust_ned_n.norm();
                    let lift = -t.thrust_ned_n.z;
                    if lift > 0.0 && m_eff > 0.0 {
                        self.acc_z_cmd_m_s2 = Some(GRAVITY_M_S2 - lift / m_eff);
                        self.thrust_per_lift = (self.thrust_n / lift).min(1.0 / 0.3);
                    }
                }
                Demand::TiltVertical { tilt, vertical } => {
                    let mut v_sp = position::velocity_setpoint(&g, &vertical, &est.pos_ned_m);
                    v_sp.x = est.vel_ned_m_s.x;
                    v_sp.y = est.vel_ned_m_s.y;
                    let acc_z = Vec3::new(0.0, 0.0, est.accel_ned_m_s2.z);
                    let t = self.vel.update(
                        &g,
                        &self.limits,
                        &v_sp,
                        &Vec3::zeros(),
                        &est.vel_ned_m_s,
                        &acc_z,
                        freeze,
                        dt_pos,
                    );
                    self.vel_sp = Some(v_sp);
                    self.thrust_limited = t.limited_z;
                    self.att_sp = Quat::from_axis_angle(&Vec3::z_axis(), yaw_sp) * tilt;
                    let cos_tilt = attitude::tilt_rad(&self.att_sp).cos().max(0.3);
                    self.thrust_n = (-t.thrust_ned_n.z / cos_tilt).min(tmax * g.thr_max);
                    let lift = self.thrust_n * cos_tilt;
                    if lift > 0.0 && m_eff > 0.0 {
                        self.acc_z_cmd_m_s2 = Some(GRAVITY_M_S2 - lift / m_eff);
                        self.thrust_per_lift = 1.0 / cos_tilt;
                    }
                }
                Demand::AttThrust {
                    tilt,
                    thrust,
                    use_yaw_sp,
                } => {
                    self.att_sp = if use_yaw_sp {
                        Quat::from_axis_angle(&Vec3::z_axis(), yaw_sp) * tilt
                    } else {
                        tilt
                    };
                    if !use_yaw_sp {
                        self.yaw_sp_rad = None;
                    }
                    self.thrust_n = thrust * tmax;
                }
                Demand::Rates {
                    rate_frd_rad_s,
                    thrust,
                } => {
                    self.rates_direct = true;
                    self.yaw_sp_rad = None;
                    self.att_sp = est.att;
                    for i in 0..3 {
                        let lim = g.rate_max_rad_s[i];
                        self.rate_sp_frd_rad_s[i] = rate_frd_rad_s[i].clamp(-lim, lim);
                    }
                    self.thrust_n = thrust * tmax;
                }
            }
            if acc_z_was_on && self.acc_z_cmd_m_s2.is_none() {
                self.acc_z.reset();
            }
            self.land_detector(&task, est, dt_pos);
        }
        if self.att_sched.due(now_us, self.att_period_us).is_some() && !self.rates_direct {
            self.rate_sp_frd_rad_s = attitude::rate_setpoint(
                &self.gains,
                &est.att,
                &self.att_sp,
                self.yaw_rate_ff_rad_s,
            );
        }
        if self.shutdown {
            // Landed at the end of a landing: spool down and wait for disarm.
            self.rate.reset();
            return self.output([0.0; 4], Vec3::zeros(), false);
        }
        self.flags.landed = self.landed;
        let torque = self.rate.update(
            &self.gains,
            &self.rate_sp_frd_rad_s,
            &est.rate_frd_rad_s,
            self.flags,
            dt_s,
        );
        let thrust = self.collective_n(est, dt_s);
        self.thrust_applied_n = thrust;
        let m = self.mixer.mix(&torque, thrust);
        self.flags.saturated_rp = m.saturated_rp;
        self.flags.saturated_yaw = m.saturated_yaw;
        let sat = m.saturated_rp || m.saturated_yaw || self.thrust_limited;
        self.output(m.motor_cmd, torque, sat)
    }

    /// [N] collective thrust for this call: the velocity stage's, trimmed by the vertical
    /// acceleration loop when it is on ([`accel_z`]), within `MPC_THR_MIN..MPC_THR_MAX`.
    fn collective_n(&mut self, est: &StateEstimate, dt_s: f64) -> f64 {
        let tmax = self.limits.thrust_max_total_n;
        if !self.thrust_n.is_finite() {
            return 0.0;
        }
        let g = &self.gains;
        let on = !self.landed && (g.acc_z_pi[0] > 0.0 || g.acc_z_pi[1] > 0.0);
        let Some(acc_cmd) = self.acc_z_cmd_m_s2.filter(|_| on) else {
            // On the ground the measured acceleration says nothing about lift.
            self.acc_z.reset();
            return self.thrust_n.clamp(0.0, tmax);
        };
        let (lo, hi) = (tmax * g.thr_min, tmax * g.thr_max);
        let m_eff = self.limits.hover_thrust_n / GRAVITY_M_S2;
        let input = AccelInput {
            acc_cmd_ned_z_m_s2: acc_cmd,
            acc_ned_z_m_s2: est.accel_ned_m_s2.z,
            kp: g.acc_z_pi[0],
            ki: g.acc_z_pi[1],
            int_lim_m_s2: g.acc_z_lim_m_s2,
            // Do not integrate further into a thrust limit.
            hold: self.thrust_n >= hi || self.thrust_n <= lo,
        };
        let lift_m_s2 = self.acc_z.update(&input, dt_s);
        (self.thrust_n + m_eff * lift_m_s2 * self.thrust_per_lift).clamp(lo.min(hi), hi)
    }

    fn output(&self, motor_cmd: [f64; 4], torque: Vec3, saturated: bool) -> ControllerOutput {
        let tmax = self.limits.thrust_max_total_n;
        ControllerOutput {
            motor_cmd,
            saturated,
            att_sp: self.att_sp,
            rate_sp_frd_rad_s: self.rate_sp_frd_rad_s,
            torque_sp_frd_nm: torque,
            thrust_sp: if tmax > 0.0 && motor_cmd.iter().any(|c| *c > 0.0) {
                self.thrust_applied_n / tmax
            } else {
                0.0
            },
            vel_sp_ned_m_s: self.vel_sp,
            landed: self.landed,
        }
    }

    /// `yaw_now` [rad] is the estimate's yaw.
    fn update_yaw(&mut self, d: &YawDemand, yaw_now: f64, dt_s: f64) {
        let mut sp = self.yaw_sp_rad.unwrap_or(yaw_now);
        self.yaw_rate_ff_rad_s = 0.0;
        match *d {
            YawDemand::Keep => {}
            YawDemand::Towards {
                yaw_rad,
                rate_max_rad_s,
            } => {
                let step_max = rate_max_rad_s * dt_s;
                let step = wrap_pi(yaw_rad - sp).clamp(-step_max, step_max);
                sp += step;
                if dt_s > 0.0 && step.abs() >= step_max * 0.999 {
                    self.yaw_rate_ff_rad_s = step / dt_s;
                }
            }
            YawDemand::Rate(r) => {
                sp += r * dt_s;
                self.yaw_rate_ff_rad_s = r;
                // Never run away from a vehicle that cannot follow.
                let lead = wrap_pi(sp - yaw_now).clamp(-1.0, 1.0);
                sp = yaw_now + lead;
            }
        }
        self.yaw_sp_rad = Some(wrap_pi(sp));
    }

    /// Land detection from the estimate and the thrust: ground contact = descent
    /// commanded, no vertical motion and thrust well below hover, held 0.5 s.
    fn land_detector(&mut self, task: &FlightTask, est: &StateEstimate, dt_s: f64) {
        let hover = self.limits.hover_thrust_n;
        let speed_z = est.vel_ned_m_s.z.abs();
        let speed_xy = est.vel_ned_m_s.x.hypot(est.vel_ned_m_s.y);
        if self.landed {
            let z0 = *self.landed_z_m.get_or_insert(est.pos_ned_m.z);
            if self.thrust_n >= 0.9 * hover {
                self.airborne_timer_s += dt_s;
            } else {
                self.airborne_timer_s = 0.0;
            }
            if est.pos_ned_m.z < z0 - 0.3 || self.airborne_timer_s > 1.0 {
                self.landed = false;
                self.landed_z_m = None;
                self.airborne_timer_s = 0.0;
            }
        } else {
            let descending =
                matches!(task, FlightTask::Land { .. }) || self.vel_sp.is_some_and(|v| v.z > 0.0);
            if descending && speed_z < 0.25 && speed_xy < 0.5 && self.thrust_n < 0.5 * hover {
                self.land_timer_s += dt_s;
            } else {
                self.land_timer_s = 0.0;
            }
            if self.land_timer_s > 0.5 {
                self.landed = true;
                self.land_timer_s = 0.0;
                self.rate.reset();
                self.vel.reset();
            }
        }
        self.shutdown = self.landed && matches!(task, FlightTask::Land { .. });
    }
}

/// Wrap an angle to −π..π.
fn wrap_pi(a: f64) -> f64 {
    if !a.is_finite() {
        return 0.0;
    }
    let two_pi = 2.0 * std::f64::consts::PI;
    let r = (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI;
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

fn ok(x: f64) -> bool {
    x.is_finite() && x.abs() <= TASK_VALUE_MAX
}

fn ok3(v: &Vec3) -> bool {
    v.iter().all(|x| ok(*x))
}

fn ok_opt(x: &Option<f64>) -> bool {
    x.is_none_or(ok)
}

fn ok_quat(q: &Quat) -> bool {
    q.coords.iter().all(|x| x.is_finite()) && (q.coords.norm() - 1.0).abs() < 1e-3
}

/// Every value of `task` finite and within ±[`TASK_VALUE_MAX`].
pub fn task_is_valid(task: &FlightTask) -> bool {
    match task {
        FlightTask::Idle => true,
        FlightTask::Hold { pos_ned_m, yaw_rad } => ok3(pos_ned_m) && ok_opt(yaw_rad),
        FlightTask::Line {
            from_ned_m,
            to_ned_m,
            cruise_m_s,
            end_m_s,
            yaw_rad,
        } => ok3(from_ned_m) && ok3(to_ned_m) && ok(*cruise_m_s) && ok(*end_m_s) && ok_opt(yaw_rad),
        FlightTask::Takeoff {
            xy_ned_m,
            alt_ned_z_m,
            yaw_rad,
        } => xy_ned_m.iter().all(|x| ok(*x)) && ok(*alt_ned_z_m) && ok_opt(yaw_rad),
        FlightTask::Land {
            xy_ned_m,
            descent_m_s,
            yaw_rad,
        } => {
            xy_ned_m.is_none_or(|xy| xy.iter().all(|x| ok(*x)))
                && ok(*descent_m_s)
                && ok_opt(yaw_rad)
        }
        FlightTask::Trajectory {
            pos_ned_m,
            vel_ned_m_s,
            accel_ned_m_s2,
            yaw_rad,
            yaw_rate_rad_s,
        } => {
            pos_ned_m.as_ref().is_none_or(ok3)
                && vel_ned_m_s.as_ref().is_none_or(ok3)
                && accel_ned_m_s2.as_ref().is_none_or(ok3)
                && ok_opt(yaw_rad)
                && ok_opt(yaw_rate_rad_s)
        }
        FlightTask::Attitude {
            att,
            rate_frd_rad_s,
            thrust,
        } => {
            att.as_ref().is_none_or(ok_quat)
                && rate_frd_rad_s.as_ref().is_none_or(ok3)
                && ok(*thrust)
        }
        FlightTask::Manual {
            roll,
            pitch,
            yaw,
            throttle,
            ..
        } => ok(*roll) && ok(*pitch) && ok(*yaw) && ok(*throttle),
    }
}

/// Every field of the estimate finite (a sum is finite only if all terms are) and the
/// attitude a unit quaternion (|q|² within 2e-3 of 1, i.e. |q| within 1e-3: no square
/// root per step).
fn estimate_is_finite(e: &StateEstimate) -> bool {
    let s = e.pos_ned_m.sum()
        + e.vel_ned_m_s.sum()
        + e.accel_ned_m_s2.sum()
        + e.rate_frd_rad_s.sum()
        + e.att.coords.sum();
    s.is_finite() && (e.att.coords.norm_squared() - 1.0).abs() < 2e-3
}

/// The estimate with any non-finite field replaced by a neutral value.
fn sanitize(est: &StateEstimate) -> StateEstimate {
    let v = |x: &Vec3| {
        if x.iter().all(|c| c.is_finite()) {
            *x
        } else {
            Vec3::zeros()
        }
    };
    StateEstimate {
        pos_ned_m: v(&est.pos_ned_m),
        vel_ned_m_s: v(&est.vel_ned_m_s),
        accel_ned_m_s2: v(&est.accel_ned_m_s2),
        rate_frd_rad_s: v(&est.rate_frd_rad_s),
        att: if ok_quat(&est.att) {
            est.att
        } else {
            Quat::identity()
        },
        ..*est
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn model() -> VehicleModel {
        let a = 0.23;
        let mk = |x: f64, y: f64, spin: f64| RotorLayout {
            position_frd_m: Vec3::new(x, y, 0.0),
            spin,
            thrust_coeff: 1.5e-5,
            torque_coeff: 2.5e-7,
        };
        VehicleModel {
            mass_kg: 2.0,
            inertia_kg_m2: Mat3::from_diagonal(&Vec3::new(0.03, 0.03, 0.05)),
            rotors: [
                mk(a, a, -1.0),
                mk(-a, -a, -1.0),
                mk(a, -a, 1.0),
                mk(-a, a, 1.0),
            ],
            max_rotor_speed_rad_s: 900.0,
            thrust_curve: mixer::quadratic_thrust_curve(),
        }
    }

    fn params() -> ParamStore {
        ParamStore::new(PARAMS.iter().collect())
    }

    #[test]
    fn idle_is_zero_and_hover_is_balanced() {
        let mut c = Controller::with_model(model(), &params());
        let est = StateEstimate::default();
        let o = c.update(&FlightTask::Idle, &est, 0, 0.001);
        assert_eq!(o.motor_cmd, [0.0; 4]);
        c.set_airborne();
        let o = c.update(
            &FlightTask::Hold {
                pos_ned_m: Vec3::zeros(),
                yaw_rad: None,
            },
            &est,
            1000,
            0.001,
        );
        let hover_cmd = c.hover_thrust().sqrt();
        for m in o.motor_cmd {
            assert!((m - hover_cmd).abs() < 1e-3, "{m} vs {hover_cmd}");
        }
        assert!((o.thrust_sp - c.hover_thrust()).abs() < 1e-9);
    }

    #[test]
    fn bad_values_never_reach_the_stages() {
        let mut c = Controller::with_model(model(), &params());
        c.set_airborne();
        let est = StateEstimate {
            pos_ned_m: Vec3::new(1.0, 2.0, -3.0),
            ..Default::default()
        };
        let bads = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e30, -1e30];
        let mut t = 0u64;
        for b in bads {
            let tasks = [
                FlightTask::Hold {
                    pos_ned_m: Vec3::new(b, 0.0, 0.0),
                    yaw_rad: Some(b),
                },
                FlightTask::Line {
                    from_ned_m: Vec3::zeros(),
                    to_ned_m: Vec3::new(0.0, b, 0.0),
                    cruise_m_s: b,
                    end_m_s: 0.0,
                    yaw_rad: None,
                },
                FlightTask::Takeoff {
                    xy_ned_m: [b, 0.0],
                    alt_ned_z_m: b,
                    yaw_rad: None,
                },
                FlightTask::Land {
                    xy_ned_m: Some([0.0, b]),
                    descent_m_s: b,
                    yaw_rad: None,
                },
                FlightTask::Trajectory {
                    pos_ned_m: None,
                    vel_ned_m_s: Some(Vec3::new(b, b, b)),
                    accel_ned_m_s2: None,
                    yaw_rad: None,
                    yaw_rate_rad_s: Some(b),
                },
                FlightTask::Attitude {
                    att: None,
                    rate_frd_rad_s: Some(Vec3::new(b, 0.0, 0.0)),
                    thrust: b,
                },
                FlightTask::Manual {
                    roll: b,
                    pitch: b,
                    yaw: b,
                    throttle: b,
                    mode: StickMode::Stabilized,
                },
            ];
            for task in tasks {
                assert!(!task_is_valid(&task));
                for _ in 0..20 {
                    t += 1000;
                    let o = c.update(&task, &est, t, 0.001);
                    assert!(o
                        .motor_cmd
                        .iter()
                        .all(|m| m.is_finite() && (0.0..=1.0).contains(m)));
                    assert!(
                        o.vel_sp_ned_m_s.is_none_or(|v| v.norm() < 1e-9),
                        "held in place: {:?}",
                        o.vel_sp_ned_m_s
                    );
                }
            }
        }
        // A NaN estimate still gives finite commands.
        let nan_est = StateEstimate {
            pos_ned_m: Vec3::new(f64::NAN, 0.0, 0.0),
            ..Default::default()
        };
        let o = c.update(
            &FlightTask::Hold {
                pos_ned_m: Vec3::zeros(),
                yaw_rad: None,
            },
            &nan_est,
            t + 1000,
            f64::NAN,
        );
        assert!(o.motor_cmd.iter().all(|m| m.is_finite()));
    }

    #[test]
    fn stages_run_at_their_rates() {
        let mut s = Schedule::default();
        let runs = (0..1000u64)
            .filter(|k| s.due(k * 1000, 10_000).is_some())
            .count();
        assert_eq!(runs, 100);
        let mut s = Schedule::default();
        let runs = (0..1000u64)
            .filter(|k| s.due(k * 1000, 4_000).is_some())
            .count();
        assert_eq!(runs, 250);
    }

    #[test]
    fn wrap() {
        assert!(
            (wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-9
                || (wrap_pi(3.0 * std::f64::consts::PI) + std::f64::consts::PI).abs() < 1e-9
        );
        assert!((wrap_pi(0.5) - 0.5).abs() < 1e-12);
        assert_eq!(wrap_pi(f64::NAN), 0.0);
    }
}
