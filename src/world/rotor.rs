//! Rotor aerodynamics: thrust `k ω²` and drag torque `d ω²` (seed 000, seed 001 (4-21),
//! (4-22)), optionally corrected for forward flight and axial inflow with the blade-element
//! expressions of seed 002 (15)-(18).
//!
//! The blade-element option is *calibrated* so that at hover (μ = 0, λ = λ_h, the
//! momentum-theory hover inflow) it gives exactly `k ω²` and `d ω²`; away from hover it
//! scales them by the ratio of the seed 002 coefficients and adds the H-force (16) and
//! the rolling moment (18). The induced inflow λ of each rotor is solved every step from
//! Glauert's momentum theory coupled to (15) (`inflow.rs`, one warm-started Newton step),
//! and the thrust is multiplied by the Cheeseman-Bennett ground effect near the ground
//! (`ground_effect.rs`).

use super::airframe::{BladeElement, RotorGeometry};
use super::{ground_effect, inflow};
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
    /// λ_h · λ_h (= C_T0 / 2 to rounding; the product, so hover is an exact root of `inflow`).
    pub lambda_h_sq: f64,
    /// λ_h² · inv_ct_h / 4: −λ_h² dτ/dλ, the thrust-slope part of the Newton derivative.
    pub dtau_term: f64,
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
            lambda_h_sq: lambda_h * lambda_h,
            dtau_term: lambda_h * lambda_h / ct_h.max(1e-6) / 4.0,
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

/// Where the ground is, for the ground effect.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundPlane {
    /// [m] height of the centre of mass over the ground (the plant adds the landing-gear
    /// height, [`ground_effect::CG_HEIGHT_LANDED_M`]).
    pub cg_height_m: f64,
    /// World down (NED +z) in body FRD: a hub at `p` is `cg_height_m − down_frd · p` over
    /// the ground.
    pub down_frd: Vec3,
    /// [m] rotor radius R.
    pub rotor_radius_m: f64,
}

/// Wrench of the four rotors at speeds `w` [rad/s], with rotor accelerations `w_dot`
/// [rad/s²] (reaction torque, seed 002 (22) `J_r Ω̇_r`), body air-relative velocity
/// `v_air_frd` [m/s] and body rate `rate_frd` [rad/s] (for the hub velocities).
/// `inflow` holds each rotor's induced-inflow ratio λ, the warm start of this step's
/// Newton step and its result (used only with the blade-element option; start it at
/// `BladeConst::lambda_h`). `ground`: `None` in free air.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rotor_wrench(
    rotors: &[RotorGeometry; 4],
    blade: Option<&BladeConst>,
    inflow: &mut [f64; 4],
    ground: Option<&GroundPlane>,
    w: &[f64; 4],
    w_dot: &[f64; 4],
    v_air_frd: &Vec3,
    rate_frd: &Vec3,
) -> RotorWrench {
    let mut out = RotorWrench::default();
    // Straight-line, one rotor after another (no loop counter, the rotor's constants at
    // fixed offsets); the same operations in the same order as a loop over the rotors.
    // The blade-element option is matched once, not per rotor.
    let air = Air {
        v_air_frd,
        rate_frd,
        ground,
    };
    match blade {
        Some(b) => {
            let mut add = |i: usize| {
                for_rotor(
                    &mut out,
                    &rotors[i],
                    Some(b),
                    &mut inflow[i],
                    w[i],
                    w_dot[i],
                    &air,
                )
            };
            add(0);
            add(1);
            add(2);
            add(3);
        }
        None => {
            let mut add = |i: usize| {
                let mut unused = 0.0;
                for_rotor(
                    &mut out,
                    &rotors[i],
                    None,
                    &mut unused,
                    w[i],
                    w_dot[i],
                    &air,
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

/// What the air and the ground do to every rotor this step.
struct Air<'a> {
    v_air_frd: &'a Vec3,
    rate_frd: &'a Vec3,
    ground: Option<&'a GroundPlane>,
}

/// Add rotor `r`'s force, moment and angular momentum at speed `wi` [rad/s] and
/// acceleration `w_dot` [rad/s²] to `out` (see [`rotor_wrench`]); `lambda` is its inflow
/// state.
#[inline(always)]
fn for_rotor(
    out: &mut RotorWrench,
    r: &RotorGeometry,
    blade: Option<&BladeConst>,
    lambda: &mut f64,
    wi: f64,
    w_dot: f64,
    air: &Air,
) {
    let kw2 = r.thrust_coeff * wi * wi;
    let dw2 = r.torque_coeff * wi * wi;
    // seed 000 / seed 001 (4-21): T = k w^2 along -z FRD; Q = d w^2.
    let mut f = Vec3::new(0.0, 0.0, -kw2);
    // Reaction of the drag torque on the body: -spin d w^2 about +z FRD (seed 001 (4-17)).
    let mut m_local = Vec3::new(0.0, 0.0, -r.spin * dw2);
    // (V/v_i)² for the ground effect: 0 without the blade-element model.
    let mut edgewise2 = 0.0;
    if let Some(b) = blade {
        let omega_r = wi * b.radius_m;
        if omega_r > 1.0 {
            let inv_or = 1.0 / omega_r;
            // Hub velocity relative to the air, body FRD.
            let v_hub = air.v_air_frd + air.rate_frd.cross(&r.position_frd_m);
            let v_ip2 = v_hub.x * v_hub.x + v_hub.y * v_hub.y;
            // advance ratio μ = v_ip·inv_or; only μ² is needed on its own
            let mu2 = v_ip2 * inv_or * inv_or;
            // climb inflow (air through the disc downwards), then the Glauert inflow
            let lambda_c = -v_hub.z * inv_or;
            let l = inflow::newton_step(b, *lambda, lambda_c, mu2);
            *lambda = l;
            let base = b.base;
            // seed 002 (15), as a change from hover so that hover is exactly 1:
            // (1/6 + mu^2/4) theta0 - (1 + mu^2) theta_tw/8 - lambda/4
            let dct = mu2 * b.ct_mu2 - 0.25 * (l - b.lambda_h);
            // seed 002 (16) C_H/(σa) = μ · ch_per_mu
            let ch_per_mu = b.cd_over_4a + 0.25 * l * b.ch_lambda;
            // seed 002 (17)
            let cq = (1.0 + mu2) * b.cd_over_a / 8.0 + l * (base - l / 4.0);
            // seed 002 (18) C_MR/(σa) = μ · cr_per_mu
            let cr_per_mu = base - l / 8.0;
            let thrust = kw2 * (1.0 + dct * b.inv_ct_h).max(0.0);
            let torque = dw2 * (1.0 + (cq - b.cq_h) * b.inv_cq_h).max(0.0);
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
            if air.ground.is_some() {
                let li = l - lambda_c;
                edgewise2 = mu2 / (li * li).max(1e-12);
            }
        }
    }
    if let Some(g) = air.ground {
        let h = g.cg_height_m - g.down_frd.dot(&r.position_frd_m);
        f.z *= ground_effect::thrust_gain(g.rotor_radius_m, h, edgewise2);
    }
    out.force_frd_n += f;
    out.moment_frd_n_m += r.position_frd_m.cross(&f) + m_local;
    // Reaction to the rotor's angular acceleration: -spin J w_dot about +z.
    out.moment_frd_n_m.z -= r.spin * r.inertia_kg_m2 * w_dot;
    out.momentum_frd.z += r.spin * r.inertia_kg_m2 * wi;
}

/// The wrench with every rotor's inflow converged (quasi-steady: the same inputs held
/// for 50 steps from the hover inflow): for validation, plots and tests, not the hot path.
pub fn settled_wrench(
    rotors: &[RotorGeometry; 4],
    blade: Option<&BladeConst>,
    ground: Option<&GroundPlane>,
    w: &[f64; 4],
    v_air_frd: &Vec3,
    rate_frd: &Vec3,
) -> RotorWrench {
    let mut inflow = [blade.map_or(0.0, |b| b.lambda_h); 4];
    let mut out = RotorWrench::default();
    for _ in 0..50 {
        out = rotor_wrench(
            rotors,
            blade,
            &mut inflow,
            ground,
            w,
            &[0.0; 4],
            v_air_frd,
            rate_frd,
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::airframe::Airframe;

    fn x650() -> (Airframe, BladeConst) {
        let a = Airframe::x650();
        let be = a.propeller.blade_element.unwrap();
        let bc = BladeConst::new(&be, a.propeller.diameter_m, a.rotors[0].thrust_coeff, 1.225);
        (a, bc)
    }

    #[test]
    fn blade_element_reproduces_hover_coefficients_exactly() {
        let (a, bc) = x650();
        let w = [700.0; 4];
        let zero = Vec3::zeros();
        let plain = settled_wrench(&a.rotors, None, None, &w, &zero, &zero);
        let bem = settled_wrench(&a.rotors, Some(&bc), None, &w, &zero, &zero);
        // hover: k w^2 and d w^2 bit for bit, the inflow stays at lambda_h
        assert_eq!(plain, bem);
        let mut inflow = [bc.lambda_h; 4];
        rotor_wrench(
            &a.rotors,
            Some(&bc),
            &mut inflow,
            None,
            &w,
            &[0.0; 4],
            &zero,
            &zero,
        );
        assert_eq!(inflow, [bc.lambda_h; 4]);
        // climbing at 2 m/s reduces thrust, forward flight makes a backward H-force and
        // more thrust (translational lift)
        let climb = settled_wrench(
            &a.rotors,
            Some(&bc),
            None,
            &w,
            &Vec3::new(0.0, 0.0, -2.0),
            &zero,
        );
        assert!(climb.force_frd_n.z > plain.force_frd_n.z);
        let fwd = settled_wrench(
            &a.rotors,
            Some(&bc),
            None,
            &w,
            &Vec3::new(10.0, 0.0, 0.0),
            &zero,
        );
        assert!(fwd.force_frd_n.x < 0.0);
        assert!(fwd.force_frd_n.z < plain.force_frd_n.z * 1.1);
        // symmetric counter-rotating pairs: rolling moments cancel
        assert!(fwd.moment_frd_n_m.x.abs() < 1e-9, "{}", fwd.moment_frd_n_m);
    }

    #[test]
    fn ground_effect_lifts_near_the_ground_and_rights_a_tilted_vehicle() {
        let (a, bc) = x650();
        let w = [750.0; 4];
        let zero = Vec3::zeros();
        let r = a.propeller.diameter_m / 2.0;
        let at = |h: f64, down: Vec3| {
            let g = GroundPlane {
                cg_height_m: h,
                down_frd: down,
                rotor_radius_m: r,
            };
            settled_wrench(&a.rotors, Some(&bc), Some(&g), &w, &zero, &zero)
        };
        let free = settled_wrench(&a.rotors, Some(&bc), None, &w, &zero, &zero);
        let level = Vec3::z();
        // far above: exactly free air
        assert_eq!(at(5.0, level), free);
        // rotor plane at 0.2 m (landed): about +1.5 %
        let near = at(0.17, level);
        let gain = near.force_frd_n.z / free.force_frd_n.z;
        assert!(gain > 1.01 && gain < 1.02, "{gain}");
        // rolled right (right rotors lower): the right rotors gain more, rolling it back left
        let roll = 0.2_f64;
        let tilted = at(0.17, Vec3::new(0.0, roll.sin(), roll.cos()));
        assert!(tilted.moment_frd_n_m.x < 0.0, "{}", tilted.moment_frd_n_m);
    }

    #[test]
    fn yaw_reaction_sign() {
        let a = Airframe::x650();
        // Only rotor 1 (CCW, spin -1) turning: body yaw torque +d w^2 (yaws right).
        let w = [1000.0, 0.0, 0.0, 0.0];
        let z = Vec3::zeros();
        let m = settled_wrench(&a.rotors, None, None, &w, &z, &z).moment_frd_n_m;
        assert!((m.z - a.rotors[0].torque_coeff * 1e6).abs() < 1e-12);
        // front-right thrust: roll left (-x), pitch up (+y)
        assert!(m.x < 0.0 && m.y > 0.0);
    }
}
