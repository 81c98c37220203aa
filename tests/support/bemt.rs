//! An independent blade-element momentum-theory (BEMT) reference rotor, for validating
//! `src/world/rotor.rs` + `inflow.rs` (tests/physics_rotor.rs, examples/plot_rotor.rs).
//!
//! Written from the textbook formulation (Leishman, *Principles of Helicopter
//! Aerodynamics*, 2nd ed., §3.3 and §6.4), not from the model's closed forms:
//! * blade element at radius `x = r/R` and azimuth `ψ`: tangential velocity
//!   `u_T = x + μ sin ψ`, perpendicular velocity `u_P = λ` (uniform inflow), inflow angle
//!   `φ = atan(u_P/u_T)` (no small-angle approximation), angle of attack `α = θ(x) − φ`
//!   with the linear wash-out `θ = θ₀ − θ_tw x`, `c_l = a α`, `c_d = C̄_d`;
//! * thrust `dC_T = (σ/2) (u_T² + u_P²) (c_l cos φ − c_d sin φ) dx`, averaged over `ψ`
//!   (midpoint rule, 400 radial × 72 azimuthal stations; elements in reverse flow,
//!   `u_T ≤ 0`, carry nothing);
//! * uniform inflow from Glauert's momentum theory `λ = λ_c + C_T / (2 √(μ² + λ²))`,
//!   solved by bisection on the helicopter branch;
//! * the solidity σ is not in the airframe file: it is found by bisection so that the
//!   reference's static thrust equals the airframe's `k ω²` at hover speed.
//!
//! It shares no code with the model (only the airframe's numbers).

#![allow(dead_code)]

use std::f64::consts::PI;

/// A rotor for the reference.
#[derive(Clone, Copy, Debug)]
pub struct Bemt {
    /// [m] radius R.
    pub radius_m: f64,
    /// [rad] θ₀ (root pitch).
    pub theta0: f64,
    /// [rad] θ_tw (wash-out root to tip).
    pub theta_tw: f64,
    /// [1/rad] a.
    pub lift_slope: f64,
    /// C̄_d.
    pub cd: f64,
    /// σ (blade area / disc area).
    pub sigma: f64,
    /// [kg/m³] air density.
    pub rho: f64,
}

const NR: usize = 400;
const NPSI: usize = 72;

impl Bemt {
    /// The x650's propeller, σ calibrated to the airframe's `k` at hover speed.
    pub fn x650() -> Bemt {
        let a = quadsitl::world::Airframe::x650();
        let be = a.propeller.blade_element.expect("x650 has blade data");
        let mut b = Bemt {
            radius_m: a.propeller.diameter_m / 2.0,
            theta0: be.root_pitch_rad,
            theta_tw: be.twist_rad,
            lift_slope: be.lift_slope_per_rad,
            cd: be.profile_drag_coeff,
            sigma: 0.1,
            rho: 1.225,
        };
        let w = a.hover_rotor_speed_rad_s();
        let target = a.rotors[0].thrust_coeff * w * w;
        let (mut lo, mut hi) = (0.01, 0.5);
        for _ in 0..60 {
            b.sigma = 0.5 * (lo + hi);
            if b.thrust_n(w, 0.0, 0.0) < target {
                lo = b.sigma;
            } else {
                hi = b.sigma;
            }
        }
        b
    }

    /// Blade-element C_T at inflow ratio `lambda` and advance ratio `mu`.
    pub fn ct_blade(&self, lambda: f64, mu: f64) -> f64 {
        let npsi = if mu == 0.0 { 1 } else { NPSI };
        let mut sum = 0.0;
        for j in 0..npsi {
            let psi = 2.0 * PI * (j as f64 + 0.5) / npsi as f64;
            let s = psi.sin();
            for i in 0..NR {
                let x = (i as f64 + 0.5) / NR as f64;
                let ut = x + mu * s;
                if ut <= 0.0 {
                    continue;
                }
                let up = lambda;
                let phi = up.atan2(ut);
                let alpha = self.theta0 - self.theta_tw * x - phi;
                let cl = self.lift_slope * alpha;
                sum += (ut * ut + up * up) * (cl * phi.cos() - self.cd * phi.sin());
            }
        }
        0.5 * self.sigma * sum / (NR * npsi) as f64
    }

    /// Converged uniform inflow ratio λ and C_T at climb inflow `lambda_c`, advance ratio `mu`.
    pub fn trim(&self, lambda_c: f64, mu: f64) -> (f64, f64) {
        // f(λ) = λ − λ_c − C_T(λ)/(2√(μ²+λ²)) is negative just above max(λ_c, 0) + 0
        // (the momentum term is large) and positive far above.
        let f = |l: f64| l - lambda_c - self.ct_blade(l, mu) / (2.0 * (mu * mu + l * l).sqrt());
        let mut lo = lambda_c.max(0.0) + 1e-7;
        let mut hi = lambda_c.max(0.0) + 0.5;
        debug_assert!(f(lo) < 0.0 && f(hi) > 0.0);
        for _ in 0..80 {
            let m = 0.5 * (lo + hi);
            if f(m) < 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        let l = 0.5 * (lo + hi);
        (l, self.ct_blade(l, mu))
    }

    /// [N] thrust at rotor speed `w` [rad/s], climb speed `vc` [m/s] (along the shaft, up)
    /// and edgewise speed `v` [m/s] (in the disc plane).
    pub fn thrust_n(&self, w: f64, vc: f64, v: f64) -> f64 {
        let omega_r = w * self.radius_m;
        let (_, ct) = self.trim(vc / omega_r, v / omega_r);
        ct * self.rho * PI * self.radius_m.powi(2) * omega_r * omega_r
    }
}
