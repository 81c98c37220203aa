//! The plant: one quadrotor in its environment, stepped at a fixed rate.
//!
//! One step is a fixed sequence of phases (STYLE.md):
//! ESC → motors → battery → wind → rotor forces → rigid-body RK4 → ground → bookkeeping.
//! Rotor speeds, rotor forces and wind are held constant over the step (zero-order hold,
//! evaluated at the mid-step rotor speed); gravity, attitude, drag, gyroscopic and
//! Euler terms are evaluated at every RK4 stage. Nothing here allocates.

use super::airframe::Airframe;
use super::battery::{BatteryConst, BatteryState, SimDrain};
use super::environment::{air_density_kg_m3, Wind};
use super::ground_effect::{CG_HEIGHT_LANDED_M, MAX_HEIGHT_OVER_R};
use super::motor::{MotorConst, MotorState};
use super::rigid_body::{rk4_step_at, rot_matrix, BodyConst, BodyLoad};
use super::rotor::{rotor_wrench, BladeConst, GroundPlane};

// The plant's interface types, importable from here as well as from `world`.
pub use super::battery::BatteryStatus;
pub use super::environment::WindConfig;
pub use super::ground::GroundContact;
pub use super::rigid_body::BodyState;
pub use super::rotor::RotorWrench;
use crate::{Quat, Vec3, GRAVITY_M_S2};

/// How the plant is set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantConfig {
    /// Seed of every random process in the plant (gusts).
    pub seed: u64,
    /// Wind.
    pub wind: WindConfig,
    /// true: flat ground at z = 0 NED (the vehicle starts landed); false: free flight (openloop).
    pub ground: bool,
    /// [m] home altitude AMSL, sets the air density (ISA).
    pub home_alt_amsl_m: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            seed: 1,
            wind: WindConfig::default(),
            ground: true,
            home_alt_amsl_m: 0.0,
        }
    }
}

/// How the rotors are driven this step.
#[derive(Clone, Copy)]
enum Drive<'a> {
    Esc(&'a [f64; 4]),
    Voltages(&'a [f64; 4]),
    Speeds(&'a [f64; 4]),
}

/// One simulated quadrotor.
#[derive(Clone, Debug)]
pub struct Plant {
    airframe: Airframe,
    cfg: PlantConfig,
    body_c: BodyConst,
    blade: Option<BladeConst>,
    motor_c: MotorConst,
    batt_c: BatteryConst,
    body: BodyState,
    motors: [MotorState; 4],
    batt: BatteryState,
    wind: Wind,
    wind_ned: Vec3,
    contact: GroundContact,
    wrench: RotorWrench,
    /// Induced-inflow ratio λ of each rotor (rotor.rs / inflow.rs), the Newton warm start.
    inflow: [f64; 4],
    accel_ned: Vec3,
    time_s: f64,
    /// PX4 SITL's accelerated battery drain; `None` (default) = the physical pack.
    sim_drain: Option<SimDrain>,
    /// The autopilot's arming output as the ESCs see it (the accelerated drain runs only
    /// while armed, as PX4's battery simulator does).
    esc_armed: bool,
}

#[inline]
fn clean(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        0.0
    } else {
        x.clamp(lo, hi)
    }
}

impl Plant {
    /// A vehicle at rest, level, at the origin, battery full, rotors stopped; landed if
    /// `cfg.ground`.
    pub fn new(airframe: &Airframe, cfg: PlantConfig) -> Plant {
        let rho = air_density_kg_m3(cfg.home_alt_amsl_m);
        let body_c = BodyConst::new(
            airframe.mass_kg,
            airframe.inertia_kg_m2,
            airframe.drag.linear_n_s_m,
            airframe.drag.quadratic_cd_area_m2,
            airframe.drag.rotational_n_m_s_rad,
            rho,
        );
        let blade = airframe.propeller.blade_element.map(|be| {
            BladeConst::new(
                &be,
                airframe.propeller.diameter_m,
                airframe.rotors[0].thrust_coeff,
                rho,
            )
        });
        let batt_c = BatteryConst::new(airframe);
        let mut batt = BatteryState::default();
        batt.voltage_v = batt_c.ocv_v(&batt);
        Plant {
            airframe: airframe.clone(),
            cfg,
            body_c,
            blade,
            motor_c: MotorConst::new(airframe),
            batt_c,
            body: BodyState::default(),
            motors: [MotorState::default(); 4],
            batt,
            wind: Wind::new(cfg.wind, cfg.seed),
            wind_ned: cfg.wind.mean_ned_m_s,
            contact: if cfg.ground {
                GroundContact::OnGround
            } else {
                GroundContact::Airborne
            },
            wrench: RotorWrench::default(),
            inflow: [blade.map_or(0.0, |b| b.lambda_h); 4],
            accel_ned: Vec3::zeros(),
            time_s: 0.0,
            sim_drain: None,
            esc_armed: false,
        }
    }

    /// Advance `dt_s` [s] with normalised ESC commands (0..1, clamped, NaN = 0): motor
    /// voltage = command × battery voltage.
    pub fn step(&mut self, esc_cmd: &[f64; 4], dt_s: f64) {
        self.step_drive(Drive::Esc(esc_cmd), dt_s);
    }

    /// Open loop (seed 003): rotor speeds [rad/s] imposed directly, no motor lag, no
    /// reaction torque from speed changes.
    pub fn step_rotor_speeds(&mut self, w_rad_s: &[f64; 4], dt_s: f64) {
        self.step_drive(Drive::Speeds(w_rad_s), dt_s);
    }

    /// Open loop (seed 000): motor voltages [V] imposed (e.g. 9, 9.1, 8.9, 9.2 V), driving
    /// the motor model.
    pub fn step_voltages(&mut self, u_v: &[f64; 4], dt_s: f64) {
        self.step_drive(Drive::Voltages(u_v), dt_s);
    }

    #[inline]
    fn step_drive(&mut self, drive: Drive, dt_s: f64) {
        let dt = if dt_s.is_finite() && dt_s > 0.0 {
            dt_s
        } else {
            return;
        };
        if let GroundContact::Crashed { .. } = self.contact {
            self.motors = [MotorState::default(); 4];
            self.wrench = RotorWrench::default();
            self.accel_ned = Vec3::zeros();
            self.draw_battery(self.batt_c.avionics_a, dt);
            self.time_s += dt;
            return;
        }
        // --- ESC and motors -------------------------------------------------------------
        let w0 = self.rotor_speed_rad_s();
        let v_batt = self.batt.voltage_v;
        let inv_vb = 1.0 / v_batt.max(1e-3);
        let mut i_batt = self.batt_c.avionics_a;
        let mut w_dot = [0.0; 4];
        match drive {
            Drive::Esc(cmd) => {
                let i_start = self.motor_current_a();
                let duty = cmd.map(|c| clean(c, 0.0, 1.0));
                self.motor_c
                    .step4(&mut self.motors, &duty.map(|c| c * v_batt), dt);
                for k in 0..4 {
                    // ideal ESC: battery current = duty × motor current (mean over the step)
                    i_batt += duty[k] * 0.5 * (i_start[k] + self.motors[k].current_a);
                }
            }
            Drive::Voltages(u) => {
                let i_start = self.motor_current_a();
                let u = u.map(|uk| clean(uk, 0.0, 1e3));
                self.motor_c.step4(&mut self.motors, &u, dt);
                for k in 0..4 {
                    i_batt += u[k] * 0.5 * (i_start[k] + self.motors[k].current_a) * inv_vb;
                }
            }
            Drive::Speeds(w) => {
                for (k, m) in self.motors.iter_mut().enumerate() {
                    m.speed_rad_s = clean(w[k], 0.0, 1e5);
                    m.current_a = self.motor_c.steady_current_a(m.speed_rad_s);
                    let u = self.motor_c.kphi * m.speed_rad_s + self.motor_c.r_ohm * m.current_a;
                    i_batt += u * m.current_a * inv_vb;
                }
            }
        }
        let w1 = self.rotor_speed_rad_s();
        let inv_dt = 1.0 / dt;
        let mut w_mid = [0.0; 4];
        for k in 0..4 {
            w_mid[k] = 0.5 * (w0[k] + w1[k]);
            if !matches!(drive, Drive::Speeds(_)) {
                w_dot[k] = (w1[k] - w0[k]) * inv_dt;
            }
        }
        if let Drive::Speeds(_) = drive {
            w_mid = w1;
        }
        // --- battery --------------------------------------------------------------------
        self.draw_battery(i_batt, dt);
        // --- wind -----------------------------------------------------------------------
        self.wind_ned = self.wind.step(dt);
        // --- at rest ---------------------------------------------------------------------
        // On the gear, still, with every rotor stopped, nothing can move the body: the
        // ground holds it up and friction holds it against wind drag. The step would end
        // where it started (the ground phase undoes it), so it is skipped.
        if self.contact == GroundContact::OnGround
            && w0 == [0.0; 4]
            && w1 == [0.0; 4]
            && self.body.vel_ned_m_s == Vec3::zeros()
            && self.body.rate_frd_rad_s == Vec3::zeros()
        {
            self.wrench = RotorWrench::default();
            self.accel_ned = Vec3::zeros();
            self.time_s += dt;
            return;
        }
        // --- rotor forces ---------------------------------------------------------------
        // One rotation matrix for the rotors' inflow and the first RK4 stage.
        let r0 = rot_matrix(self.body.att.quaternion());
        let v_air = r0.tr_mul(&(self.body.vel_ned_m_s - self.wind_ned));
        // Ground effect (ground_effect.rs) within reach of the ground only.
        let cg_height_m = CG_HEIGHT_LANDED_M - self.body.pos_ned_m.z;
        let radius_m = 0.5 * self.airframe.propeller.diameter_m;
        let ground = (self.cfg.ground
            && cg_height_m < MAX_HEIGHT_OVER_R * radius_m + self.airframe.arm_length_m + 0.1)
            .then(|| GroundPlane {
                cg_height_m,
                down_frd: Vec3::new(r0[(2, 0)], r0[(2, 1)], r0[(2, 2)]),
                rotor_radius_m: radius_m,
            });
        self.wrench = rotor_wrench(
            &self.airframe.rotors,
            self.blade.as_ref(),
            &mut self.inflow,
            ground.as_ref(),
            &w_mid,
            &w_dot,
            &v_air,
            &self.body.rate_frd_rad_s,
        );
        let load = BodyLoad {
            force_frd_n: self.wrench.force_frd_n,
            moment_frd_n_m: self.wrench.moment_frd_n_m,
            rotor_momentum_frd: self.wrench.momentum_frd,
            wind_ned_m_s: self.wind_ned,
        };
        // --- rigid body -----------------------------------------------------------------
        let v_before = self.body.vel_ned_m_s;
        let pos_before = self.body.pos_ned_m;
        self.body = rk4_step_at(&self.body_c, &load, &self.body, &r0, dt);
        // --- ground ---------------------------------------------------------------------
        if self.cfg.ground {
            self.ground_phase(&pos_before);
        }
        self.accel_ned = (self.body.vel_ned_m_s - v_before) * inv_dt;
        self.time_s += dt;
    }

    /// Flat ground at z = 0: no sinking, no bounce; touchdown above the crash limits is a crash.
    /// `pos_before` [m] is the position at the start of the step: a vehicle already resting
    /// keeps its place (friction), whatever horizontal force the step applied.
    fn ground_phase(&mut self, pos_before: &Vec3) {
        let resting = self.contact == GroundContact::OnGround;
        let b = &mut self.body;
        if b.pos_ned_m.z < 0.0 {
            self.contact = GroundContact::Airborne;
            return;
        }
        if self.contact == GroundContact::Airborne {
            let impact = b.vel_ned_m_s.z;
            let body_down = b.att.transform_vector(&Vec3::z());
            let tilt = body_down.z.clamp(-1.0, 1.0).acos();
            self.contact = if impact > self.airframe.ground.crash_speed_m_s
                || tilt > self.airframe.ground.crash_tilt_rad
            {
                GroundContact::Crashed { impact_m_s: impact }
            } else {
                GroundContact::OnGround
            };
        }
        // Resting: the gear holds the vehicle level at z = 0, friction holds it in place.
        let (_, _, yaw) = b.att.euler_angles();
        if resting {
            b.pos_ned_m.x = pos_before.x;
            b.pos_ned_m.y = pos_before.y;
        }
        b.pos_ned_m.z = 0.0;
        b.vel_ned_m_s = Vec3::zeros();
        b.rate_frd_rad_s = Vec3::zeros();
        if !matches!(self.contact, GroundContact::Crashed { .. }) {
            b.att = Quat::from_euler_angles(0.0, 0.0, yaw);
        } else {
            self.motors = [MotorState::default(); 4];
        }
    }

    /// The rigid-body state.
    pub fn body(&self) -> &BodyState {
        &self.body
    }

    /// Replace the rigid-body state (tests, scenario set-up). Contact becomes Airborne if
    /// the vehicle is above the ground.
    pub fn set_body(&mut self, state: BodyState) {
        self.body = state;
        if state.pos_ned_m.z < 0.0 || !self.cfg.ground {
            self.contact = GroundContact::Airborne;
        }
    }

    /// Set all rotor speeds [rad/s] (motor currents set to their steady values).
    pub fn set_rotor_speeds(&mut self, w_rad_s: &[f64; 4]) {
        for (m, w) in self.motors.iter_mut().zip(w_rad_s) {
            m.speed_rad_s = clean(*w, 0.0, 1e5);
            m.current_a = self.motor_c.steady_current_a(m.speed_rad_s);
        }
    }

    /// [m/s²] kinematic acceleration over the last step, world NED.
    pub fn accel_ned_m_s2(&self) -> Vec3 {
        self.accel_ned
    }

    /// [m/s²] specific force (what an accelerometer measures), body FRD: `Rᵀ (a − g)`;
    /// (0, 0, −g) at rest.
    pub fn specific_force_frd_m_s2(&self) -> Vec3 {
        self.body
            .att
            .inverse_transform_vector(&(self.accel_ned - Vec3::new(0.0, 0.0, GRAVITY_M_S2)))
    }

    /// [rad/s] rotor speeds, motor-output order.
    pub fn rotor_speed_rad_s(&self) -> [f64; 4] {
        [
            self.motors[0].speed_rad_s,
            self.motors[1].speed_rad_s,
            self.motors[2].speed_rad_s,
            self.motors[3].speed_rad_s,
        ]
    }

    /// [A] motor currents, motor-output order.
    pub fn motor_current_a(&self) -> [f64; 4] {
        [
            self.motors[0].current_a,
            self.motors[1].current_a,
            self.motors[2].current_a,
            self.motors[3].current_a,
        ]
    }

    /// Rotor force, moment and angular momentum applied during the last step (body FRD).
    pub fn rotor_wrench(&self) -> &RotorWrench {
        &self.wrench
    }

    /// [m/s] wind during the last step, world NED.
    pub fn wind_ned_m_s(&self) -> Vec3 {
        self.wind_ned
    }

    #[inline(always)]
    fn draw_battery(&mut self, i_a: f64, dt: f64) {
        match &self.sim_drain {
            None => self.batt_c.draw(&mut self.batt, i_a, dt),
            Some(d) => self
                .batt_c
                .draw_drained(&mut self.batt, i_a, dt, d, self.esc_armed),
        }
    }

    /// Switch PX4 SITL's accelerated battery drain on (`Some`) or back to the physical
    /// pack (`None`, the default; the charge drawn so far is kept).
    pub fn set_sim_drain(&mut self, drain: Option<SimDrain>) {
        self.sim_drain = drain;
    }

    /// The autopilot's arming output (ESC arm signal).
    #[inline]
    pub fn set_esc_armed(&mut self, armed: bool) {
        self.esc_armed = armed;
    }

    /// Battery monitor.
    pub fn battery(&self) -> BatteryStatus {
        self.batt_c.status(&self.batt)
    }

    /// Ground contact.
    pub fn contact(&self) -> GroundContact {
        self.contact
    }

    /// The airframe.
    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }

    /// The plant's configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// [s] simulated time since `new`.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_parked_vehicle_in_gusty_wind_stays_exactly_where_it_is() {
        // Rotors stopped on the gear: wind drag must not creep it over the ground (an RK4
        // step undone only in z and velocity used to move it ≈ 1e-7 m a step).
        let a = Airframe::x650();
        let cfg = PlantConfig {
            wind: WindConfig::from_speed_direction(10.0, 90.0, 3.0),
            ..PlantConfig::default()
        };
        let mut p = Plant::new(&a, cfg);
        let start = *p.body();
        for _ in 0..20_000 {
            p.step(&[0.0; 4], 1e-3);
        }
        assert_eq!(p.contact(), GroundContact::OnGround);
        assert_eq!(*p.body(), start);
        assert_eq!(p.accel_ned_m_s2(), Vec3::zeros());
        // Rotors at idle, below lift-off thrust: friction still holds it in place.
        for _ in 0..2000 {
            p.step(&[0.1; 4], 1e-3);
        }
        assert_eq!(p.contact(), GroundContact::OnGround);
        assert_eq!(p.body().pos_ned_m, start.pos_ned_m);
        // The rotors spin up and it lifts off as before.
        for _ in 0..3000 {
            p.step(&[0.8; 4], 1e-3);
        }
        assert_eq!(p.contact(), GroundContact::Airborne);
    }

    #[test]
    fn rests_on_ground_without_sinking_and_accelerometer_reads_minus_g() {
        let a = Airframe::x650();
        let mut p = Plant::new(&a, PlantConfig::default());
        for _ in 0..2000 {
            p.step(&[0.2; 4], 1e-3);
        }
        assert_eq!(p.contact(), GroundContact::OnGround);
        assert_eq!(p.body().pos_ned_m, Vec3::zeros());
        let f = p.specific_force_frd_m_s2();
        assert!(
            (f - Vec3::new(0.0, 0.0, -GRAVITY_M_S2)).norm() < 1e-12,
            "{f}"
        );
    }

    #[test]
    fn takes_off_at_high_command_and_crashes_on_hard_touchdown() {
        let a = Airframe::x650();
        let mut p = Plant::new(&a, PlantConfig::default());
        for _ in 0..1500 {
            p.step(&[0.8; 4], 1e-3);
        }
        assert_eq!(p.contact(), GroundContact::Airborne);
        assert!(p.body().pos_ned_m.z < -0.5);
        // cut the motors: falls, hits faster than 3 m/s
        for _ in 0..5000 {
            p.step(&[0.0; 4], 1e-3);
        }
        match p.contact() {
            GroundContact::Crashed { impact_m_s } => assert!(impact_m_s > 3.0),
            c => panic!("{c:?}"),
        }
        assert_eq!(p.rotor_speed_rad_s(), [0.0; 4]);
    }

    #[test]
    fn gusts_are_reproducible_per_seed() {
        let a = Airframe::x650();
        let run = |seed: u64| {
            let cfg = PlantConfig {
                seed,
                ground: false,
                wind: WindConfig::from_speed_direction(3.0, 45.0, 2.0),
                ..PlantConfig::default()
            };
            let mut p = Plant::new(&a, cfg);
            let w = a.hover_rotor_speed_rad_s();
            p.set_rotor_speeds(&[w; 4]);
            for _ in 0..2000 {
                p.step_rotor_speeds(&[w; 4], 1e-3);
            }
            *p.body()
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5).pos_ned_m, run(6).pos_ned_m);
        // drag pulls the vehicle along with the wind (from the north-east -> south-west)
        let b = run(5);
        assert!(
            b.vel_ned_m_s.x < 0.0 && b.vel_ned_m_s.y < 0.0,
            "{}",
            b.vel_ned_m_s
        );
    }

    #[test]
    fn soft_touchdown_lands_without_bounce() {
        let a = Airframe::x650();
        let mut p = Plant::new(&a, PlantConfig::default());
        let mut s = *p.body();
        s.pos_ned_m.z = -0.3; // dropped from 30 cm: touches down at ~2.4 m/s (< 3 m/s)
        p.set_body(s);
        assert_eq!(p.contact(), GroundContact::Airborne);
        let mut touchdown_speed = 0.0;
        for _ in 0..2000 {
            let vz = p.body().vel_ned_m_s.z;
            p.step(&[0.0; 4], 1e-3);
            if touchdown_speed == 0.0 && p.contact() == GroundContact::OnGround {
                touchdown_speed = vz;
            }
            if p.contact() == GroundContact::OnGround {
                assert_eq!(p.body().pos_ned_m.z, 0.0); // never below, never bounces up
            }
        }
        assert!(
            touchdown_speed > 2.0 && touchdown_speed < 3.0,
            "{touchdown_speed}"
        );
        assert_eq!(p.contact(), GroundContact::OnGround);
        assert_eq!(p.body().vel_ned_m_s, Vec3::zeros());
    }

    #[test]
    fn nan_command_is_zero() {
        let a = Airframe::x650();
        let mut p = Plant::new(&a, PlantConfig::default());
        p.step(&[f64::NAN, 2.0, -1.0, 0.5], 1e-3);
        let w = p.rotor_speed_rad_s();
        assert_eq!(w[0], 0.0);
        assert_eq!(w[2], 0.0);
        assert!(w[1] > w[3] && w[3] > 0.0);
    }
}
