//! Brushless motor as a DC motor (seed 000) or its first-order reduction (seed 002 (23)).
//!
//! seed 000: `L di/dt = u − R i − Kφ ω`, `J ω̇ = Kφ i − d ω² − f ω`, with R the winding plus
//! ESC resistance, J the rotor (propeller + bell) inertia and `d ω²` the propeller drag torque.
//!
//! Integration. The electrical pole is near −R/L (≈ −2600 1/s for the x650 motor), so
//! at 1 kHz `|λ dt| ≈ 2.6`: explicit RK4 would sit at the edge of its stability region
//! (2.78) and be inaccurate. The motor is therefore integrated with the linearly implicit
//! trapezoidal rule (a 2-stage Rosenbrock method, second order, A-stable):
//! `x₁ = x₀ + (I − h/2 J_f)⁻¹ h f(x₀)`, with J_f the exact 2×2 Jacobian. It keeps fixed
//! points exactly (steady speed = analytic root) and damps the electrical mode at any step.

use super::airframe::{Airframe, MotorModel};

/// [rad/s] a rotor slower than this has stopped. A spun-down rotor decays exponentially
/// towards zero; without this floor its speed (and ω² in the thrust) would crawl through
/// the subnormal floating-point range for thousands of steps, where every operation on it
/// costs a microcode assist (a disarmed vehicle's step measured 3× slower).
pub const SPEED_FLUSH_RAD_S: f64 = 1e-6;
/// [A] a motor current smaller than this is zero (same reason).
pub const CURRENT_FLUSH_A: f64 = 1e-9;

/// `x`, or 0 when |x| < `floor`.
#[inline(always)]
fn flush(x: f64, floor: f64) -> f64 {
    if x.abs() < floor {
        0.0
    } else {
        x
    }
}

/// State of one motor.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MotorState {
    /// [A] winding current.
    pub current_a: f64,
    /// [rad/s] rotor speed (≥ 0).
    pub speed_rad_s: f64,
}

/// Constants of the motor + rotor, precomputed from the airframe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotorConst {
    /// Model.
    pub model: MotorModel,
    /// [Ω] winding + ESC resistance.
    pub r_ohm: f64,
    /// [H] inductance.
    pub l_h: f64,
    /// [V s/rad] Kφ.
    pub kphi: f64,
    /// [kg m²] rotor inertia J.
    pub j: f64,
    /// [N m/(rad/s)²] propeller drag torque coefficient d (seed 000 α).
    pub d: f64,
    /// [N m s/rad] viscous friction f_m.
    pub f: f64,
    /// 1/L [1/H] (0 for the first-order model).
    inv_l: f64,
    /// 1/J [1/(kg m²)].
    inv_j: f64,
}

impl MotorConst {
    /// From the airframe (rotor 0's coefficients; the four rotors share one propeller type).
    pub fn new(a: &Airframe) -> MotorConst {
        MotorConst {
            model: a.motor.model,
            r_ohm: a.motor_circuit_resistance_ohm(),
            l_h: a.motor.inductance_h,
            kphi: a.motor.kphi_v_s_rad,
            j: a.rotors[0].inertia_kg_m2,
            d: a.rotors[0].torque_coeff,
            f: a.motor.friction_n_m_s_rad,
            inv_l: if a.motor.inductance_h > 0.0 {
                1.0 / a.motor.inductance_h
            } else {
                0.0
            },
            inv_j: 1.0 / a.rotors[0].inertia_kg_m2,
        }
    }

    /// Advance one motor by `h` [s] with motor voltage `u` [V] held over the step. A
    /// speed below [`SPEED_FLUSH_RAD_S`] or a current below [`CURRENT_FLUSH_A`] is zero.
    #[inline(always)]
    pub fn step(&self, s: &mut MotorState, u: f64, h: f64) {
        let (i1, w1) = match self.model {
            MotorModel::Dc => self.dc_step(s.current_a, s.speed_rad_s, u, h),
            MotorModel::FirstOrder => self.first_order_step(s.speed_rad_s, u, h),
        };
        s.current_a = i1;
        s.speed_rad_s = w1;
    }

    /// [`Self::step`] for the four motors at once (the model is matched once, and the four
    /// independent updates can share vector registers); bit-identical to four `step`s.
    #[inline(always)]
    pub fn step4(&self, s: &mut [MotorState; 4], u: &[f64; 4], h: f64) {
        let mut out = [(0.0, 0.0); 4];
        match self.model {
            MotorModel::Dc => {
                for k in 0..4 {
                    out[k] = self.dc_step(s[k].current_a, s[k].speed_rad_s, u[k], h);
                }
            }
            MotorModel::FirstOrder => {
                for k in 0..4 {
                    out[k] = self.first_order_step(s[k].speed_rad_s, u[k], h);
                }
            }
        }
        for k in 0..4 {
            s[k].current_a = out[k].0;
            s[k].speed_rad_s = out[k].1;
        }
    }

    /// seed 000 DC motor, linearly implicit trapezoidal step from current `i` [A] and
    /// speed `w` [rad/s]: returns the new (current, speed).
    #[inline(always)]
    fn dc_step(&self, i: f64, w: f64, u: f64, h: f64) -> (f64, f64) {
        // seed 000 electrical and mechanical equations
        let f1 = (u - self.r_ohm * i - self.kphi * w) * self.inv_l;
        let f2 = (self.kphi * i - self.d * w * w - self.f * w) * self.inv_j;
        // A = I - h/2 J_f
        let hl = 0.5 * h * self.inv_l;
        let hj = 0.5 * h * self.inv_j;
        let a00 = 1.0 + hl * self.r_ohm;
        let a01 = hl * self.kphi;
        let a10 = -hj * self.kphi;
        let a11 = 1.0 + hj * (2.0 * self.d * w + self.f);
        let inv_det = 1.0 / (a00 * a11 - a01 * a10);
        let b0 = h * f1;
        let b1 = h * f2;
        let di = (a11 * b0 - a01 * b1) * inv_det;
        let dw = (a00 * b1 - a10 * b0) * inv_det;
        (
            flush(i + di, CURRENT_FLUSH_A),
            flush((w + dw).max(0.0), SPEED_FLUSH_RAD_S),
        )
    }

    /// seed 002 (23) first-order motor, linearly implicit trapezoidal step from speed `w`
    /// [rad/s]: returns the new (current, speed).
    #[inline(always)]
    fn first_order_step(&self, w: f64, u: f64, h: f64) -> (f64, f64) {
        // seed 002 (23): J w' = Kphi (u - Kphi w)/R - d w^2 - f w
        let fw =
            (self.kphi * (u - self.kphi * w) / self.r_ohm - self.d * w * w - self.f * w) / self.j;
        let jac = -(self.kphi * self.kphi / self.r_ohm + 2.0 * self.d * w + self.f) / self.j;
        let dw = h * fw / (1.0 - 0.5 * h * jac);
        let w1 = flush((w + dw).max(0.0), SPEED_FLUSH_RAD_S);
        let i1 = flush((u - self.kphi * w1) / self.r_ohm, CURRENT_FLUSH_A);
        (i1, w1)
    }

    /// [A] current of a motor that holds speed `w` in steady state.
    #[inline]
    pub fn steady_current_a(&self, w: f64) -> f64 {
        (self.d * w * w + self.f * w) / self.kphi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dc_motor_reaches_analytic_root_at_1khz() {
        let a = Airframe::x650();
        let c = MotorConst::new(&a);
        let mut s = MotorState::default();
        for _ in 0..3000 {
            c.step(&mut s, 12.0, 1e-3);
        }
        let w = a.steady_rotor_speed_rad_s(12.0);
        assert!(
            (s.speed_rad_s - w).abs() < 1e-9 * w,
            "{} vs {w}",
            s.speed_rad_s
        );
    }

    #[test]
    fn step4_is_four_steps() {
        for model in [MotorModel::Dc, MotorModel::FirstOrder] {
            let mut a = Airframe::x650();
            a.motor.model = model;
            let c = MotorConst::new(&a);
            let mut one = [MotorState::default(); 4];
            let mut four = one;
            for n in 0..500 {
                let u = [
                    12.0,
                    3.0 + n as f64 * 0.01,
                    0.0,
                    if n < 250 { 16.0 } else { 0.0 },
                ];
                for k in 0..4 {
                    c.step(&mut one[k], u[k], 1e-3);
                }
                c.step4(&mut four, &u, 1e-3);
                for k in 0..4 {
                    assert_eq!(one[k].current_a.to_bits(), four[k].current_a.to_bits());
                    assert_eq!(one[k].speed_rad_s.to_bits(), four[k].speed_rad_s.to_bits());
                }
            }
        }
    }

    #[test]
    fn first_order_matches_dc_steady_state() {
        let mut a = Airframe::x650();
        a.motor.model = MotorModel::FirstOrder;
        let c = MotorConst::new(&a);
        let mut s = MotorState::default();
        for _ in 0..3000 {
            c.step(&mut s, 12.0, 1e-3);
        }
        let w = a.steady_rotor_speed_rad_s(12.0);
        assert!((s.speed_rad_s - w).abs() < 1e-9 * w);
    }
}
