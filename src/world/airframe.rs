//! Airframe: the vehicle's physical parameters, as data (TOML files in `airframes/`).
//!
//! The file gives components (seed 000: box body, disc propellers, cylinder motors, arm
//! length) and propulsion figures (seed 002 §8); [`Airframe`] holds the *effective*
//! parameters after everything is derived: total mass, inertia tensor about the centre
//! of mass (seed 000, generalised with the parallel-axis theorem to X and + layouts),
//! rotor positions and spin directions, and the motor/battery constants.
//!
//! Frames: body FRD. Rotor spin: +1 turns clockwise seen from above (positive about
//! +z FRD, which points down), -1 counter-clockwise.

use crate::{Mat3, Vec3, GRAVITY_M_S2};

pub use super::airframe_file::AirframeError;

/// The built-in default airframe file, so `x650` works without `airframes/` on disk.
pub const X650_TOML: &str = include_str!("../../airframes/x650.toml");

/// One rotor: where it is, which way it turns and its coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorGeometry {
    /// [m] rotor hub position, body FRD, relative to the centre of mass.
    pub position_frd_m: Vec3,
    /// +1 = clockwise seen from above (angular velocity along +z FRD), -1 = counter-clockwise.
    pub spin: f64,
    /// [N/(rad/s)²] thrust `T = k ω²` along -z FRD (seed 000, seed 001 (4-21)).
    pub thrust_coeff: f64,
    /// [N m/(rad/s)²] drag torque `Q = d ω²` (seed 000 α, seed 001 (4-17) d).
    pub torque_coeff: f64,
    /// [kg m²] inertia of everything that spins (propeller disc + motor bell) about the shaft.
    pub inertia_kg_m2: f64,
}

/// How rotor positions were given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// Quad X, PX4 order: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
    X,
    /// Quad +, PX4 order: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW.
    Plus,
    /// Explicit `[[rotor]]` list.
    Custom,
}

impl Layout {
    /// Name as written in the TOML file.
    pub fn as_str(self) -> &'static str {
        match self {
            Layout::X => "x",
            Layout::Plus => "plus",
            Layout::Custom => "custom",
        }
    }
}

/// Seed 002 (15)-(18) blade-element parameters of the propeller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BladeElement {
    /// [rad] seed 002 θ₀, root collective pitch.
    pub root_pitch_rad: f64,
    /// [rad] seed 002 θ_tw, linear wash-out from root to tip (θ = θ₀ − θ_tw r/R).
    pub twist_rad: f64,
    /// [1/rad] seed 002 `a`, section lift-curve slope.
    pub lift_slope_per_rad: f64,
    /// seed 002 C̄_d, mean profile drag coefficient.
    pub profile_drag_coeff: f64,
}

/// Propeller parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Propeller {
    /// [m] diameter (seed 002 §8: 0.203).
    pub diameter_m: f64,
    /// [m] geometric pitch (seed 002 §8: 0.143).
    pub pitch_m: f64,
    /// [kg] mass (seed 000 thin disc m_r).
    pub mass_kg: f64,
    /// Forward-flight aerodynamics; `None` = pure `k ω²`, `d ω²`.
    pub blade_element: Option<BladeElement>,
}

/// Which motor model drives the rotor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorModel {
    /// seed 000: `L di/dt = u − R i − Kφ ω`, `J ω̇ = Kφ i − d ω² − f ω`.
    Dc,
    /// seed 002 (23): `Ω̇ = −Ω/τ − d/J Ω² + u/(Kφ τ)`, `1/τ = Kφ²/(R J)` (the DC motor with L → 0).
    FirstOrder,
}

/// Brushless motor, seen as a DC motor (seed 000, seed 002 (23)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    /// Model used by the plant.
    pub model: MotorModel,
    /// [rpm/V] speed constant (seed 002 §8: 640).
    pub kv_rpm_per_v: f64,
    /// [V s/rad] = [N m/A] back-EMF / torque constant Kφ = 60/(2π Kv).
    pub kphi_v_s_rad: f64,
    /// [Ω] winding resistance R_es.
    pub resistance_ohm: f64,
    /// [H] winding inductance L.
    pub inductance_h: f64,
    /// [kg m²] inertia of the spinning bell (the propeller's is added in the rotor inertia).
    pub rotor_inertia_kg_m2: f64,
    /// [N m s/rad] viscous shaft friction f_m.
    pub friction_n_m_s_rad: f64,
    /// [kg] motor mass m_m (seed 000 cylinder).
    pub mass_kg: f64,
    /// [m] motor radius r_m.
    pub radius_m: f64,
    /// [m] motor height h_m.
    pub height_m: f64,
}

/// Electronic speed controller: motor voltage = command × battery voltage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Esc {
    /// [Ω] series resistance of FETs and wiring, added to the winding resistance.
    pub resistance_ohm: f64,
}

/// Maximum number of points in the battery's OCV table.
pub const OCV_TABLE_MAX: usize = 16;

/// LiPo battery pack (seed 002 §2.3).
#[derive(Clone, Debug, PartialEq)]
pub struct Battery {
    /// Cells in series.
    pub cells: u8,
    /// [mAh] capacity.
    pub capacity_mah: f64,
    /// [Ω] pack internal resistance.
    pub internal_resistance_ohm: f64,
    /// [A] constant current of the avionics.
    pub avionics_current_a: f64,
    /// State-of-charge points (0..1, increasing) of the open-circuit-voltage table.
    pub ocv_soc: Vec<f64>,
    /// [V] open-circuit voltage per cell at each `ocv_soc` point.
    pub ocv_v_per_cell: Vec<f64>,
}

impl Battery {
    /// [V] open-circuit voltage of one cell at state of charge `soc` (0..1), linear
    /// interpolation in the table, clamped at its ends.
    pub fn ocv_per_cell_v(&self, soc: f64) -> f64 {
        ocv_lookup(&self.ocv_soc, &self.ocv_v_per_cell, soc)
    }
    /// [V] open-circuit voltage of the full pack when fully charged.
    pub fn full_voltage_v(&self) -> f64 {
        f64::from(self.cells) * self.ocv_per_cell_v(1.0)
    }
}

/// Linear interpolation in a monotone table (clamped). Shared with the plant's copy.
pub(crate) fn ocv_lookup(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len().min(ys.len());
    if n == 0 {
        return 0.0;
    }
    if x <= xs[0] {
        return ys[0];
    }
    for j in 1..n {
        if x <= xs[j] {
            let t = (x - xs[j - 1]) / (xs[j] - xs[j - 1]);
            return ys[j - 1] + t * (ys[j] - ys[j - 1]);
        }
    }
    ys[n - 1]
}

/// Body aerodynamic drag, all air-relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drag {
    /// [N s/m] per body axis: `F = −γ_t v` (seed 000).
    pub linear_n_s_m: Vec3,
    /// [m²] C·A per body axis: `F = −½ C A ρ v|v|` (seed 002 §3.2.1).
    pub quadratic_cd_area_m2: Vec3,
    /// [N m s/rad] per body axis: `τ = −γ_r Ω` (seed 000).
    pub rotational_n_m_s_rad: Vec3,
}

/// Landing gear / ground contact parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// [m/s] touchdown vertical speed above which the vehicle crashes.
    pub crash_speed_m_s: f64,
    /// [rad] tilt at touchdown above which the vehicle tips over (crash).
    pub crash_tilt_rad: f64,
}

/// seed 000 body box (present when the inertia was composed from components).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyBox {
    /// [kg] m_b.
    pub mass_kg: f64,
    /// [m] a_b, side of the square top.
    pub side_m: f64,
    /// [m] h_b.
    pub height_m: f64,
}

/// The effective physical parameters of one vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct Airframe {
    /// Airframe name (`name` in the file).
    pub name: String,
    /// Free text.
    pub description: String,
    /// Where it was loaded from (a path, or `built-in`).
    pub source: String,
    /// [kg] total take-off mass.
    pub mass_kg: f64,
    /// [kg m²] inertia tensor about the centre of mass, body FRD.
    pub inertia_kg_m2: Mat3,
    /// True if composed from components (seed 000), false if given in the file.
    pub inertia_from_components: bool,
    /// The four rotors, in motor-output order (PX4 numbering for `x` and `plus`).
    pub rotors: [RotorGeometry; 4],
    /// [rad/s] steady rotor speed at full command on a full pack (with sag).
    pub max_rotor_speed_rad_s: f64,
    /// How the rotor positions were given.
    pub layout: Layout,
    /// [m] arm length (centre to motor axis), mean over the rotors for custom layouts.
    pub arm_length_m: f64,
    /// Body box of seed 000 when composed from components.
    pub body_box: Option<BodyBox>,
    /// Propeller.
    pub propeller: Propeller,
    /// Motor.
    pub motor: Motor,
    /// ESC.
    pub esc: Esc,
    /// Battery.
    pub battery: Battery,
    /// Body drag.
    pub drag: Drag,
    /// Ground contact.
    pub ground: Ground,
}

impl Airframe {
    /// Load an airframe by name (`airframes/NAME.toml`, searched in `./airframes` and in the
    /// crate's own `airframes/`) or by path. `x650` falls back to the built-in copy.
    pub fn load(name_or_path: &str) -> Result<Airframe, AirframeError> {
        super::airframe_file::load(name_or_path)
    }

    /// Parse an airframe from TOML text; `file` names it in error messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Airframe, AirframeError> {
        super::airframe_file::parse(text, file)
    }

    /// The default airframe (built into the binary).
    pub fn x650() -> Airframe {
        match Self::from_toml_str(X650_TOML, "built-in x650.toml") {
            Ok(a) => a,
            // The built-in file is checked by a unit test; this branch is unreachable in a
            // tested build.
            Err(e) => panic!("built-in x650 airframe is invalid: {e}"),
        }
    }

    /// [rad/s] rotor speed at which the four rotors carry the weight: `sqrt(m g / Σk)`.
    pub fn hover_rotor_speed_rad_s(&self) -> f64 {
        let sum_k: f64 = self.rotors.iter().map(|r| r.thrust_coeff).sum();
        (self.mass_kg * GRAVITY_M_S2 / sum_k).sqrt()
    }

    /// [Ω] total series resistance seen by the motor (winding + ESC).
    pub fn motor_circuit_resistance_ohm(&self) -> f64 {
        self.motor.resistance_ohm + self.esc.resistance_ohm
    }

    /// [rad/s] analytic steady rotor speed for motor voltage `u_v` (seed 000 with
    /// `di/dt = 0`, `dω/dt = 0`): root of `d ω² + (f + Kφ²/R) ω − Kφ u / R = 0`, rotor 0's `d`.
    pub fn steady_rotor_speed_rad_s(&self, u_v: f64) -> f64 {
        let d = self.rotors[0].torque_coeff;
        let r = self.motor_circuit_resistance_ohm();
        let kphi = self.motor.kphi_v_s_rad;
        let b = self.motor.friction_n_m_s_rad + kphi * kphi / r;
        let c = kphi * u_v.max(0.0) / r;
        // Stable form of the positive root of d w^2 + b w - c = 0.
        2.0 * c / (b + (b * b + 4.0 * d * c).sqrt())
    }

    /// [A] steady motor current at rotor speed `w` (torque balance `Kφ i = d ω² + f ω`).
    pub fn steady_motor_current_a(&self, w_rad_s: f64) -> f64 {
        let d = self.rotors[0].torque_coeff;
        (d * w_rad_s * w_rad_s + self.motor.friction_n_m_s_rad * w_rad_s) / self.motor.kphi_v_s_rad
    }

    /// [V] motor voltage that holds rotor speed `w` in steady state.
    pub fn steady_motor_voltage_v(&self, w_rad_s: f64) -> f64 {
        self.motor.kphi_v_s_rad * w_rad_s
            + self.motor_circuit_resistance_ohm() * self.steady_motor_current_a(w_rad_s)
    }

    /// Steady state with all four commands equal to `cmd` on a pack at open-circuit
    /// voltage `ocv_v`: returns (rotor speed [rad/s], battery terminal voltage [V]).
    /// Solved by fixed-point iteration on the sag (converges in a few steps).
    pub fn steady_state_at_command(&self, cmd: f64, ocv_v: f64) -> (f64, f64) {
        let cmd = cmd.clamp(0.0, 1.0);
        let mut v_batt = ocv_v;
        let mut w = 0.0;
        for _ in 0..50 {
            w = self.steady_rotor_speed_rad_s(cmd * v_batt);
            let i_motor = self.steady_motor_current_a(w);
            let i_batt = 4.0 * cmd * i_motor + self.battery.avionics_current_a;
            v_batt = ocv_v - self.battery.internal_resistance_ohm * i_batt;
        }
        (w, v_batt)
    }

    /// Normalised ESC command that holds hover on a full pack (steady state, with sag).
    pub fn hover_command_full_battery(&self) -> f64 {
        let w = self.hover_rotor_speed_rad_s();
        let u = self.steady_motor_voltage_v(w);
        let i_motor = self.steady_motor_current_a(w);
        let ocv = self.battery.full_voltage_v();
        // V_b = OCV - R_b (4 c i + I_av), c = u / V_b  ->  V_b^2 - (OCV - R_b I_av) V_b + 4 R_b i u = 0
        let rb = self.battery.internal_resistance_ohm;
        let p = ocv - rb * self.battery.avionics_current_a;
        let disc = (p * p - 16.0 * rb * i_motor * u).max(0.0);
        let v_b = 0.5 * (p + disc.sqrt());
        u / v_b
    }

    /// The two poles [1/s] (both real and negative for a sane motor) of the seed 000 motor
    /// linearised about rotor speed `w0`: state (i, ω),
    /// `s² + (R/L + b/J) s + (R b + Kφ²)/(L J) = 0`, `b = 2 d ω₀ + f`.
    /// For the first-order model the electrical pole is absent (returned as `-inf`).
    pub fn motor_poles(&self, w0_rad_s: f64) -> (f64, f64) {
        let j = self.rotors[0].inertia_kg_m2;
        let d = self.rotors[0].torque_coeff;
        let r = self.motor_circuit_resistance_ohm();
        let l = self.motor.inductance_h;
        let kphi = self.motor.kphi_v_s_rad;
        let b = 2.0 * d * w0_rad_s + self.motor.friction_n_m_s_rad;
        match self.motor.model {
            MotorModel::FirstOrder => (-(b + kphi * kphi / r) / j, f64::NEG_INFINITY),
            MotorModel::Dc => {
                let a1 = r / l + b / j;
                let a0 = (r * b + kphi * kphi) / (l * j);
                let disc = (a1 * a1 - 4.0 * a0).max(0.0).sqrt();
                // slow pole first, in the stable (cancellation-free) form
                let fast = -(a1 + disc) / 2.0;
                let slow = a0 / fast;
                (slow, fast)
            }
        }
    }

    /// The effective parameters as JSON (`quadsitl airframe show NAME --json`).
    /// CONTRACT: `mass_kg`, `inertia_kg_m2` (3x3), `rotors[]` with `position_m`, `spin`,
    /// `thrust_coeff`, `torque_coeff`; plus everything derived.
    pub fn to_json(&self) -> serde_json::Value {
        super::airframe_json::to_json(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_x650_parses_and_is_px4_quad_x() {
        let a = Airframe::x650();
        assert_eq!(a.name, "x650");
        let r = &a.rotors;
        // 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW
        assert!(r[0].position_frd_m.x > 0.0 && r[0].position_frd_m.y > 0.0 && r[0].spin < 0.0);
        assert!(r[1].position_frd_m.x < 0.0 && r[1].position_frd_m.y < 0.0 && r[1].spin < 0.0);
        assert!(r[2].position_frd_m.x > 0.0 && r[2].position_frd_m.y < 0.0 && r[2].spin > 0.0);
        assert!(r[3].position_frd_m.x < 0.0 && r[3].position_frd_m.y > 0.0 && r[3].spin > 0.0);
        let hover = a.hover_command_full_battery();
        assert!((0.5..0.6).contains(&hover), "hover command {hover}");
    }

    #[test]
    fn ocv_table_interpolates_and_clamps() {
        let xs = [0.0, 0.5, 1.0];
        let ys = [3.0, 3.5, 4.2];
        assert_eq!(ocv_lookup(&xs, &ys, -1.0), 3.0);
        assert_eq!(ocv_lookup(&xs, &ys, 2.0), 4.2);
        assert!((ocv_lookup(&xs, &ys, 0.75) - 3.85).abs() < 1e-12);
    }

    #[test]
    fn steady_speed_is_root_of_torque_balance() {
        let a = Airframe::x650();
        let w = a.steady_rotor_speed_rad_s(12.0);
        let u = a.steady_motor_voltage_v(w);
        assert!((u - 12.0).abs() < 1e-9, "{u}");
    }
}
