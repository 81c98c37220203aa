//! Induced inflow of one rotor: Glauert's uniform momentum-theory inflow coupled to the
//! seed 002 (15) blade-element thrust, solved by a warm-started Newton iteration.
//!
//! Momentum theory (Glauert, as in Leishman, *Principles of Helicopter Aerodynamics*,
//! 2nd ed., eq. 2.129 / 4.77 for axial and forward flight) gives the inflow ratio
//!
//! `λ = λ_c + C_T / (2 √(μ² + λ²))`
//!
//! with `λ_c` the climb inflow (air through the disc from above, `−v_hub,z / ΩR` in FRD),
//! `μ` the advance ratio and `C_T` the thrust coefficient. Blade-element theory gives
//! `C_T` as a function of `λ` and `μ` (seed 002 (15), calibrated in
//! [`BladeConst`](super::rotor::BladeConst) so that hover is exactly `k ω²`):
//!
//! `C_T(λ, μ) = C_T0 · τ`, `τ = 1 + (μ² (θ₀/4 − θ_tw/8) − (λ − λ_h)/4) / (C_T/(σa))_h`.
//!
//! With `C_T0 = 2 λ_h²` the coupled equation is the root of
//!
//! `g(λ) = (λ − λ_c) √(μ² + λ²) − λ_h² τ(λ) = 0`,
//!
//! written as a product (no division by the square root), so that at hover (`μ = 0`,
//! `λ_c = 0`, `λ = λ_h`) `g` is exactly zero in floating point and the state stays at
//! `λ_h` bit for bit: hover thrust stays exactly `k ω²`.
//!
//! The physics step is 0.1-10 ms, over which `λ` moves very little, so one Newton step
//! from the previous step's root (the warm start) keeps the residual below 3e-8 of λ_h
//! even in a 10 m/s² edgewise, 3 m/s² climbing manoeuvre at 1 kHz, below 1e-4 at 100 Hz
//! (quadratic convergence; measured in the tests below). The solve is algebraic
//! (quasi-steady inflow, no dynamic-inflow state), so there is no stability limit on the
//! physics rate: at 100 Hz the warm start is simply one step older.
//!
//! Validity: momentum theory has no physical solution in the vortex-ring state (axial
//! descent between about `−0.4 v_h` and `−2 v_h`, `v_h = λ_h ΩR ≈ 6.5 m/s` for the x650, so
//! descents faster than ≈ 2.6 m/s). There the iteration follows the smooth continuation of
//! the helicopter branch (`λ > 0`), which gives a thrust that rises steadily with descent
//! speed; the real rotor loses thrust unsteadily and shakes there. See docs/model.md §3.

use super::rotor::BladeConst;

/// One Newton step on `g(λ)` (module docs) from `lambda`, for climb inflow `lambda_c` and
/// squared advance ratio `mu2`. Returns the new inflow ratio (a non-finite result falls
/// back to the hover value `λ_h`).
#[inline(always)]
pub fn newton_step(b: &BladeConst, lambda: f64, lambda_c: f64, mu2: f64) -> f64 {
    let s = (mu2 + lambda * lambda).sqrt();
    let lambda_i = lambda - lambda_c;
    let tau = 1.0 + (mu2 * b.ct_mu2 - 0.25 * (lambda - b.lambda_h)) * b.inv_ct_h;
    let g = lambda_i * s - b.lambda_h_sq * tau;
    // dτ/dλ = −inv_ct_h/4; d(λ_i s)/dλ = s + λ_i λ / s. The thrust-slope term is always
    // positive; the derivative is kept at least that large so that a windmilling rotor
    // (λ < 0 < λ_i) cannot make the step divide by ~0.
    let dg = s + lambda_i * lambda / s.max(1e-9) + b.dtau_term;
    let next = lambda - g / dg.max(b.dtau_term);
    if next.is_finite() {
        next
    } else {
        b.lambda_h
    }
}

/// The converged inflow ratio for `lambda_c`, `mu2` (up to `iterations` Newton steps from
/// the hover value): for tests, validation and the first step after a state reset.
pub fn solve(b: &BladeConst, lambda_c: f64, mu2: f64, iterations: usize) -> f64 {
    let mut l = b.lambda_h + lambda_c.max(0.0);
    for _ in 0..iterations {
        let next = newton_step(b, l, lambda_c, mu2);
        if next == l {
            break;
        }
        l = next;
    }
    l
}

/// The momentum residual `λ − λ_c − C_T/(2√(μ² + λ²))` (in units of λ) of `lambda`: how far a
/// state is from the Glauert root.
pub fn residual(b: &BladeConst, lambda: f64, lambda_c: f64, mu2: f64) -> f64 {
    let s = (mu2 + lambda * lambda).sqrt();
    let tau = 1.0 + (mu2 * b.ct_mu2 - 0.25 * (lambda - b.lambda_h)) * b.inv_ct_h;
    lambda - lambda_c - b.lambda_h_sq * tau / s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::airframe::Airframe;

    fn blade() -> (BladeConst, f64) {
        let a = Airframe::x650();
        let be = a.propeller.blade_element.unwrap();
        let b = BladeConst::new(&be, a.propeller.diameter_m, a.rotors[0].thrust_coeff, 1.225);
        (b, a.hover_rotor_speed_rad_s() * b.radius_m)
    }

    #[test]
    fn hover_is_a_fixed_point_bit_for_bit() {
        let (b, _) = blade();
        assert_eq!(newton_step(&b, b.lambda_h, 0.0, 0.0), b.lambda_h);
        assert_eq!(solve(&b, 0.0, 0.0, 10), b.lambda_h);
    }

    #[test]
    fn converges_quadratically_in_climb_descent_and_edgewise_flight() {
        let (b, omega_r) = blade();
        for (vc, v_ip) in [
            (0.0, 5.0),
            (0.0, 15.0),
            (2.0, 0.0),
            (5.0, 10.0),
            (-1.0, 0.0),
            (-2.5, 3.0),
            (-15.0, 0.0),
        ] {
            let (lc, mu2) = (vc / omega_r, (v_ip / omega_r).powi(2));
            let l = solve(&b, lc, mu2, 30);
            let r = residual(&b, l, lc, mu2);
            assert!(r.abs() < 1e-14, "vc {vc} v_ip {v_ip}: residual {r}");
        }
    }

    #[test]
    fn one_warm_started_newton_step_a_physics_step_tracks_the_root() {
        // Accelerate edgewise at 10 m/s² and climb at 3 m/s² for 2 s (harder than any
        // manoeuvre of the x650), one Newton step per 1 ms step, warm-started.
        let (b, omega_r) = blade();
        let worst_over_2_s = |dt: f64| {
            let mut l = b.lambda_h;
            let mut worst: f64 = 0.0;
            for k in 1..=(2.0 / dt).round() as usize {
                let t = k as f64 * dt;
                let (lc, mu2) = (3.0 * t / omega_r, (10.0 * t / omega_r).powi(2));
                l = newton_step(&b, l, lc, mu2);
                worst = worst.max(residual(&b, l, lc, mu2).abs() / b.lambda_h);
            }
            worst
        };
        let worst = worst_over_2_s(1e-3);
        assert!(worst < 1e-7, "1 kHz: worst relative residual {worst:e}");
        // the same at 100 Hz (the slowest --physics-hz): still well below 1e-4
        let worst = worst_over_2_s(1e-2);
        assert!(worst < 1e-4, "100 Hz: worst relative residual {worst:e}");
    }

    #[test]
    fn climb_lowers_the_induced_inflow_edgewise_flight_too() {
        let (b, omega_r) = blade();
        let climb = solve(&b, 2.0 / omega_r, 0.0, 30);
        assert!(climb - 2.0 / omega_r < b.lambda_h);
        let fwd = solve(&b, 0.0, (10.0 / omega_r).powi(2), 30);
        assert!(fwd < 0.8 * b.lambda_h, "{fwd} vs {}", b.lambda_h);
        // nonsense in: a finite answer out
        assert!(newton_step(&b, f64::NAN, 0.0, 0.0).is_finite());
    }
}
