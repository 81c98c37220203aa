//! RTL's return altitude: PX4's cone rule (`RTL_CONE_ANG`, `RTL_MIN_DIST`).
//!
//! PX4 (navigator `rtl.cpp`, `RTL::computeReturnAltitude`, multicopter with a cone angle
//! > 0) picks the return altitude from the horizontal distance `d` to the destination:
//! * `d ≤ NAV_ACC_RAD`: `2 d` above the destination (in effect: no climb);
//! * `NAV_ACC_RAD < d ≤ RTL_MIN_DIST`: the altitude at which the vehicle enters the cone of
//!   half-angle `RTL_CONE_ANG` (clamped to 1..89°) standing on the destination,
//!   `d / tan(angle)`, but at least `2 NAV_ACC_RAD` and at most `RTL_RETURN_ALT`;
//! * farther: `RTL_RETURN_ALT` (and at least `2 NAV_ACC_RAD`);
//!
//! and never below the current altitude nor above `RTL_RETURN_ALT` (a vehicle higher than
//! that keeps its altitude). `RTL_CONE_ANG` 0 turns the cone off: `RTL_RETURN_ALT`, or the
//! current altitude when higher. So with PX4's defaults (45°, 10 m, 60 m) a vehicle 30 m
//! from home still climbs to 60 m; one 6 m from home at 3 m returns at 6 m.

use crate::autopilot::params::{ParamDef, ParamKind};

/// Parameters of the cone rule (PX4 names, types and defaults).
pub const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "RTL_CONE_ANG",
        kind: ParamKind::Int,
        default: 45.0,
        min: 0.0,
        max: 90.0,
        unit: "deg",
        description:
            "Half-angle of the RTL altitude cone above home (0 = always climb to RTL_RETURN_ALT)",
    },
    ParamDef {
        name: "RTL_MIN_DIST",
        kind: ParamKind::Float,
        default: 10.0,
        min: 0.5,
        max: 1000.0,
        unit: "m",
        description:
            "Within this horizontal distance of home the return altitude comes from RTL_CONE_ANG",
    },
];

/// The inputs of the rule, all heights above the destination (home) [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeRule {
    /// [m] `RTL_RETURN_ALT`.
    pub return_alt_m: f64,
    /// [deg] `RTL_CONE_ANG`, 0 = no cone.
    pub cone_half_angle_deg: f64,
    /// [m] `RTL_MIN_DIST`.
    pub min_dist_m: f64,
    /// [m] `NAV_ACC_RAD`.
    pub acc_rad_m: f64,
}

impl ConeRule {
    /// [m above the destination] the altitude RTL returns at, from the horizontal distance
    /// `dist_m` [m] to the destination and the current height `height_m` [m] above it.
    pub fn return_height_m(&self, dist_m: f64, height_m: f64) -> f64 {
        let max_h = self.return_alt_m;
        if self.cone_half_angle_deg <= 0.0 {
            return max_h.max(height_m);
        }
        let h = if dist_m <= self.acc_rad_m {
            2.0 * dist_m
        } else {
            let mut h = max_h;
            if dist_m <= self.min_dist_m {
                let angle = self.cone_half_angle_deg.clamp(1.0, 89.0).to_radians();
                h = h.min(dist_m / angle.tan());
            }
            h.max(2.0 * self.acc_rad_m)
        };
        // PX4: constrain(h, current, max); when current > max the current wins.
        h.min(max_h).max(height_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn px4_defaults() -> ConeRule {
        ConeRule {
            return_alt_m: 60.0,
            cone_half_angle_deg: 45.0,
            min_dist_m: 10.0,
            acc_rad_m: 2.0,
        }
    }

    #[test]
    fn beyond_min_dist_climbs_to_return_alt() {
        let r = px4_defaults();
        assert_eq!(r.return_height_m(30.0, 25.0), 60.0);
        assert_eq!(r.return_height_m(500.0, 5.0), 60.0);
        // Higher already: keeps its altitude.
        assert_eq!(r.return_height_m(30.0, 80.0), 80.0);
    }

    #[test]
    fn inside_min_dist_the_cone_decides() {
        let r = px4_defaults();
        // 45°: cone altitude = distance.
        assert!((r.return_height_m(6.0, 3.0) - 6.0).abs() < 1e-9);
        // At least 2 NAV_ACC_RAD.
        assert!((r.return_height_m(3.0, 0.5) - 4.0).abs() < 1e-9);
        // Never descends to the cone.
        assert_eq!(r.return_height_m(6.0, 25.0), 25.0);
        // A narrower cone asks for more height: 25° → d / tan 25°.
        let narrow = ConeRule {
            cone_half_angle_deg: 25.0,
            ..r
        };
        let want = 8.0 / 25f64.to_radians().tan();
        assert!((narrow.return_height_m(8.0, 1.0) - want).abs() < 1e-9);
        // ... but never more than RTL_RETURN_ALT.
        let low = ConeRule {
            return_alt_m: 10.0,
            ..narrow
        };
        assert_eq!(low.return_height_m(8.0, 1.0), 10.0);
    }

    #[test]
    fn within_acceptance_radius_no_climb_and_no_cone_means_return_alt() {
        let r = px4_defaults();
        assert!((r.return_height_m(1.0, 0.5) - 2.0).abs() < 1e-9);
        assert_eq!(r.return_height_m(1.0, 5.0), 5.0);
        let off = ConeRule {
            cone_half_angle_deg: 0.0,
            ..r
        };
        assert_eq!(off.return_height_m(3.0, 2.0), 60.0);
        assert_eq!(off.return_height_m(3.0, 70.0), 70.0);
        // 90° is clamped to 89°: almost no climb inside RTL_MIN_DIST.
        let flat = ConeRule {
            cone_half_angle_deg: 90.0,
            ..r
        };
        assert!((flat.return_height_m(9.0, 1.0) - 4.0).abs() < 1e-9);
    }
}
