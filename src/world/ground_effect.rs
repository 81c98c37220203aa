//! Ground effect: the thrust gain of a rotor close to the ground.
//!
//! Cheeseman & Bennett, "The effect of the ground on a helicopter rotor in forward
//! flight", ARC R&M 3021 (1955), method of images for a uniform-inflow rotor:
//!
//! `T_IGE / T_OGE = 1 / (1 − (R / 4z)² / (1 + (V/v_i)²))`
//!
//! with `z` the height of the rotor plane over the ground, `V` the speed along the ground
//! and `v_i` the induced velocity (`V/v_i = μ / λ_i`). It is applied as a multiplier on the
//! thrust at the rotor's speed, the way it is commonly used in multirotor models
//! (e.g. Sanchez-Cuevas, Heredia & Ollero, "Characterization of the aerodynamic ground effect
//! and its influence in multirotor control", Int. J. Aerospace Eng. 2017, which measures it
//! on single rotors and quadrotors and finds the single-rotor data on this curve).
//!
//! Limits:
//! * The image solution diverges at `z = R/4`; it is capped at `z = R/2`
//!   ([`MIN_HEIGHT_OVER_R`], gain 4/3), about where Cheeseman-Bennett's data end.
//! * Far from the ground the gain is `1 + (R/4z)²` and never quite 1; it is faded out by
//!   subtracting its value at `z = 8R` (about 0.1 %) so that the thrust is exactly the
//!   free-air thrust above [`MAX_HEIGHT_OVER_R`] and continuous at that height.
//! * The drag torque is left unchanged (the induced power saved near the ground is not
//!   modelled), which slightly overstates the current near the ground.

/// Capped lower end of the model, in rotor radii.
pub const MIN_HEIGHT_OVER_R: f64 = 0.5;
/// Above this height (rotor radii) there is no ground effect.
pub const MAX_HEIGHT_OVER_R: f64 = 8.0;
/// [m] height of the rotor plane above the ground when the plant's centre of mass is at
/// z = 0 NED (landed), less the airframe's rotor height: the x650's landing gear holds the
/// centre of mass about 0.17 m above the ground and the rotors sit 0.03 m above it, so the
/// rotor plane is about 0.20 m (≈ 2 R) over the ground when landed. Estimate (X650-class
/// landing gear, not in the seeds).
pub const CG_HEIGHT_LANDED_M: f64 = 0.17;

/// `(R/4z)²` at the fade-out height.
const FAR: f64 = 1.0 / (16.0 * MAX_HEIGHT_OVER_R * MAX_HEIGHT_OVER_R);

/// Thrust multiplier (≥ 1) for a rotor of radius `radius_m` whose plane is `height_m` over
/// the ground, with `edgewise2` = (V/v_i)² (0 in hover). Exactly 1 above
/// `MAX_HEIGHT_OVER_R · R`.
#[inline]
pub fn thrust_gain(radius_m: f64, height_m: f64, edgewise2: f64) -> f64 {
    if height_m.is_nan() || height_m >= MAX_HEIGHT_OVER_R * radius_m {
        return 1.0;
    }
    let z = height_m.max(MIN_HEIGHT_OVER_R * radius_m);
    let q = radius_m / (4.0 * z);
    let x = (q * q - FAR).max(0.0) / (1.0 + edgewise2.max(0.0));
    1.0 / (1.0 - x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cheeseman_bennett_values_cap_and_fade() {
        let r = 0.1015;
        // z = R: 1/(1 - 1/16) = 1.0667 (less the 0.1 % fade)
        let g = thrust_gain(r, r, 0.0);
        assert!((g - 1.0 / (1.0 - (1.0 / 16.0 - FAR))).abs() < 1e-12, "{g}");
        assert!(g > 1.06 && g < 1.067);
        // capped at R/2: 4/3 less the fade, whatever lower
        let cap = thrust_gain(r, 0.5 * r, 0.0);
        assert_eq!(thrust_gain(r, 0.0, 0.0), cap);
        assert_eq!(thrust_gain(r, -1.0, 0.0), cap);
        assert!((cap - 1.0 / (1.0 - (0.25 - FAR))).abs() < 1e-12);
        // continuous at the fade-out height and exactly 1 above
        assert_eq!(thrust_gain(r, 8.0 * r, 0.0), 1.0);
        assert!(thrust_gain(r, 7.999 * r, 0.0) - 1.0 < 1e-6);
        assert_eq!(thrust_gain(r, 100.0, 0.0), 1.0);
        assert_eq!(thrust_gain(r, f64::NAN, 0.0), 1.0);
        // forward speed washes it out: V = v_i halves the effect
        let fwd = thrust_gain(r, r, 1.0);
        assert!(((fwd - 1.0) / (g - 1.0) - 0.5).abs() < 0.02, "{fwd}");
        // monotone in height
        let mut last = f64::INFINITY;
        for k in 0..100 {
            let gk = thrust_gain(r, r * (0.5 + 0.1 * k as f64), 0.0);
            assert!(gk <= last);
            last = gk;
        }
    }
}
