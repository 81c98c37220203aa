//! Rotor aerodynamics: thrust `k ω²` and drag torque `d ω²` (seed 000, seed 001 (4-21),
//! (4-22)), optionally corrected for forward flight and axial inflow with the blade-element
//! expressions of seed 002 (15)-(18).
//!
//! The blade-element option is *calibrated* so that at hover (μ = 0, λ = λ_h, the
//! momentum-theory hover inflow) it gives exactly `k ω²` and `d ω²`; away from hover it
//! scales them by the ratio of the seed 002 coefficients and adds the H-force (16) and
//! the rolling moment (18). The induced inflow is held at its hover value λ_h (no Glauert
//! iteration), the climb inflow is added to it.

use super::airframe::{BladeElement, RotorGeometry};
use crate::Vec3;

/// Precomputed constants of the seed 002 blade-element model for one propeller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BladeConst {
    /// [m] rotor radius R.
    pub radius_m: f64,
    /// seed 002 θ₀ [rad].
    pub theta0: f64,
    /// seed 002 θ_tw [rad].
    pub theta_tw: f64,
    /// seed 002 C̄_d / a.
    pub cd_over_a: f64,
    /// Hover inflow ratio λ_h = sqrt(C_T0 / 2) (momentum theory).
    pub lambda_h: f64,
    /// seed 002 (15) C_T/(σa) at hover.
    pub ct_h: f64,
    /// seed 002 (17) C_MQ/(σa) at hover.
    pub cq_h: f64,
    /// 1 / ct_h.
    pub inv_ct_h: f64,
    /// 1 / cq_h.
    pub inv_cq_h: f64,
    /// θ₀/6 − θ_tw/8 (the μ- and λ-free part of seed 002 (15)).
    pub base: f64,
    /// θ₀/4 − θ_tw/8 (the μ² factor of seed 002 (15)).
    pub ct_mu2: f64,
    /// θ₀ − θ_tw/2 (the λ factor of seed 002 (16)).
    pub ch_lambda: f64,
    /// C̄_d/(4a) (seed 002 (16)).
    pub cd_over_4a: f64,
}

impl BladeConst {
    /// Calibrate from the propeller, its thrust coefficient `k` [N/(rad/s)²] and the air
    /// density `rho` [kg/m³]: `C_T0 = k / (ρ A R²)`.
    pub fn new(be: &BladeElement, diameter_m: f64, k: f64, rho: f64) -> BladeConst {
        let r = diameter_m / 2.0;
        let area = std::f64::consts::PI * r * r;
        let ct0 = k / (rho * area * r * r);
        let lambda_h = (ct0 / 2.0).sqrt();
        let cd_over_a = be.profile_drag_coeff / be.lift_slope_per_rad;
        let (t0, tw) = (be.root_pitch_rad, be.twist_rad);
        let ct_h = t0 / 6.0 - tw / 8.0 - lambda_h / 4.0;
        let cq_h = cd_over_a / 8.0 + lambda_h * (t0 / 6.0 - tw / 8.0 - lambda_h / 4.0);
        BladeConst {
            radius_m: r,
            theta0: t0,
            theta_tw: tw,
            cd_over_a,
            lambda_h,
            ct_h: ct_h.max(1e-6),
            cq_h: cq_h.max(1e-9),
            inv_ct_h: 1.0 / ct_h.max(1e-6),
            inv_cq_h: 1.0 / cq_h.max(1e-9),
            base: t0 / 6.0 - tw / 8.0,
            ct_mu2: t0 / 4.0 - tw / 8.0,
            ch_lambda: t0 - 0.5 * tw,
            cd_over_4a: cd_over_a / 4.0,
        }
    }
}

/// Force and moment of all rotors on the body, and the rotors' angular momentum.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RotorWrench {
    /// [N] total rotor force, body FRD (thrust along -z, H-forces in the rotor plane).
    pub force_frd_n: Vec3,
    /// [N m] total rotor moment about the centre of mass, body FRD (r × F, drag torques,
    /// rolling moments, reaction to rotor acceleration).
    pub moment_frd_n_m: Vec3,
    /// [kg m²/s] Σ h_i = Σ spin_i J_r ω_i ẑ, rotor angular momentum relative to the body, FRD.
    pub momentum_frd: Vec3,
}

/// Wrench of the four rotors at speeds `w` [rad/s], with rotor accelerations `w_dot`
/// [rad/s²] (reaction torque, seed 002 (22) `J_r Ω̇_r`), body air-relative velocity
/// `v_air_frd` [m/s] and body rate `rate_frd` [rad/s] (for the hub velocities).
#[inline(always)]
pub fn rotor_wrench(
    rotors: &[RotorGeometry; 4],
    blade: Option<&BladeConst>,
    w: &[f64; 4],
    w_dot: &[f64; 4],
    v_air_frd: &Vec3,
    rate_frd: &Vec3,
) -> RotorWrench {
    let mut out = RotorWrench::default();
    // Straight-line, one rotor after another (no loop counter, the rotor's constants at
    // fixed offsets); the same operations in the same order as a loop over the rotors.
    // The blade-element option is matched once, not per rotor.
    match blade {
        Some(b) => {
            let mut add = |i: usize| {
                for_rotor(
                    &mut out,
                    &rotors[i],
                    Some(b),
                    w[i],
                    w_dot[i],
                    v_air_frd,
                    rate_frd,
                )
            };
            add(0);
            add(1);
            add(2);
            add(3);
        }
        None => {
            let mut add = |i: usize| {
                for_rotor(
                    &mut out, &rotors[i], None, w[i], w_dot[i], v_air_frd, rate_frd,
                )
            };
            add(0);
            add(1);
            add(2);
            add(3);
        }
    }
    out
}

/// Add rotor `r`'s force, moment and angular momentum at speed `wi` [rad/s] and
/// acceleration `w_dot` [rad/s²] to `out` (see [`rotor_wrench`]).
#[inline(always)]
fn for_rotor(
    out: &mut RotorWrench,
    r: &RotorGeometry,
    blade: Option<&BladeConst>,
    wi: f64,
    w_dot: f64,
    v_air_frd: &Vec3,
    rate_frd: &Vec3,
) {
    let kw2 = r.thrust_coeff * wi * wi;
    let dw2 = r.torque_coeff * wi * wi;
    // seed 000 / seed 001 (4-21): T = k w^2 along -z FRD; Q = d w^2.
    let mut f = Vec3::new(0.0, 0.0, -kw2);
    // Reaction of the drag torque on the body: -spin d w^2 about +z FRD (seed 001 (4-17)).
    let mut m_local = Vec3::new(0.0, 0.0, -r.spin * dw2);
    if let Some(b) = blade {
        let omega_r = wi * b.radius_m;
        if omega_r > 1.0 {
            let inv_or = 1.0 / omega_r;
            // Hub velocity relative to the air, body FRD.
            let v_hub = v_air_frd + rate_frd.cross(&r.position_frd_m);
            let v_ip2 = v_hub.x * v_hub.x + v_hub.y * v_hub.y;
            // advance ratio μ = v_ip·inv_or; only μ² is needed on its own
            let mu2 = v_ip2 * inv_or * inv_or;
            // inflow ratio: hover induced inflow + climb inflow (air through the disc downwards)
            let lambda = b.lambda_h - v_hub.z * inv_or;
            let base = b.base;
            // seed 002 (15)
            // (1/6 + mu^2/4) theta0 - (1 + mu^2) theta_tw/8 - lambda/4
            let ct = base + mu2 * b.ct_mu2 - lambda / 4.0;
            // seed 002 (16) C_H/(σa) = μ · ch_per_mu
            let ch_per_mu = b.cd_over_4a + 0.25 * lambda * b.ch_lambda;
            // seed 002 (17)
            let cq = (1.0 + mu2) * b.cd_over_a / 8.0 + lambda * (base - lambda / 4.0);
            // seed 002 (18) C_MR/(σa) = μ · cr_per_mu
            let cr_per_mu = base - lambda / 8.0;
            let thrust = kw2 * (ct * b.inv_ct_h).max(0.0);
            let torque = dw2 * (cq * b.inv_cq_h).max(0.0);
            f.z = -thrust;
            m_local.z = -r.spin * torque;
            // H-force and rolling moment act along the in-plane hub velocity v_ip with
            // magnitudes ∝ μ = |v_ip|·inv_or: per unit of v_ip the μ cancels into inv_or,
            // so no |v_ip| (square root) or division by it is needed, and both vanish
            // smoothly in hover.
            let s = kw2 * b.inv_ct_h * inv_or;
            let h_per_v = ch_per_mu * s;
            let m_per_v = b.radius_m * cr_per_mu * s * r.spin;
            // H-force opposes the in-plane motion of the hub.
            f.x = -h_per_v * v_hub.x;
            f.y = -h_per_v * v_hub.y;
            // Advancing blade lifts more: moment about the direction of motion,
            // sign by spin (CW rotor moving forward rolls right).
            m_local.x += m_per_v * v_hub.x;
            m_local.y += m_per_v * v_hub.y;
        }
    }
    out.force_frd_n += f;
    out.moment_frd_n_m += r.position_frd_m.cross(&f) + m_local;
    // Reaction to the rotor's angular acceleration: -spin J w_dot about +z.
    out.moment_frd_n_m.z -= r.spin * r.inertia_kg_m2 * w_dot;
    out.momentum_frd.z += r.spin * r.inertia_kg_m2 * wi;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::airframe::Airframe;

    #[test]
    fn blade_element_reproduces_hover_coefficients() {
        let a = Airframe::x650();
        let be = a.propeller.blade_element.unwrap();
        let bc = BladeConst::new(&be, a.propeller.diameter_m, a.rotors[0].thrust_coeff, 1.225);
        let w = [700.0; 4];
        let zero = Vec3::zeros();
        let plain = rotor_wrench(&a.rotors, None, &w, &[0.0; 4], &zero, &zero);
        let bem = rotor_wrench(&a.rotors, Some(&bc), &w, &[0.0; 4], &zero, &zero);
        assert!((plain.force_frd_n - bem.force_frd_n).norm() < 1e-12);
        assert!((plain.moment_frd_n_m - bem.moment_frd_n_m).norm() < 1e-12);
        // climbing at 2 m/s reduces thrust, forward flight makes a backward H-force
        let climb = rotor_wrench(
            &a.rotors,
            Some(&bc),
            &w,
            &[0.0; 4],
            &Vec3::new(0.0, 0.0, -2.0),
            &zero,
        );
        assert!(climb.force_frd_n.z > plain.force_frd_n.z);
        let fwd = rotor_wrench(
            &a.rotors,
            Some(&bc),
            &w,
            &[0.0; 4],
            &Vec3::new(10.0, 0.0, 0.0),
            &zero,
        );
        assert!(fwd.force_frd_n.x < 0.0);
        // symmetric counter-rotating pairs: rolling moments cancel
        assert!(fwd.moment_frd_n_m.x.abs() < 1e-9, "{}", fwd.moment_frd_n_m);
    }

    #[test]
    fn yaw_reaction_sign() {
        let a = Airframe::x650();
        // Only rotor 1 (CCW, spin -1) turning: body yaw torque +d w^2 (yaws right).
        let w = [1000.0, 0.0, 0.0, 0.0];
        let z = Vec3::zeros();
        let m = rotor_wrench(&a.rotors, None, &w, &[0.0; 4], &z, &z).moment_frd_n_m;
        assert!((m.z - a.rotors[0].torque_coeff * 1e6).abs() < 1e-12);
        // front-right thrust: roll left (-x), pitch up (+y)
        assert!(m.x < 0.0 && m.y > 0.0);
    }
}
