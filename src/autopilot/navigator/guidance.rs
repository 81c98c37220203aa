//! Small geometric rules of the navigator: corner speeds, braking points, leg headings,
//! the along-leg speed that respects the vertical speed limits.

use crate::Vec3;

/// [m/s] speed at which to pass a corner: the turn of angle θ between the incoming leg
/// `a` and the outgoing leg `b` (NED vectors) is flown as an arc that starts at the
/// acceptance radius `r_m`: arc radius ρ = r / tan(θ/2), lateral acceleration v²/ρ ≤ `acc`,
/// so v = √(acc · r / tan(θ/2)), capped at `cruise`. Straight on (θ → 0) gives `cruise`,
/// a reversal (θ → 180°) gives 0.
pub fn corner_speed_m_s(a: &Vec3, b: &Vec3, r_m: f64, acc_m_s2: f64, cruise_m_s: f64) -> f64 {
    let (na, nb) = (a.norm(), b.norm());
    if na < 1e-6 || nb < 1e-6 {
        return 0.0;
    }
    let cos_t = (a.dot(b) / (na * nb)).clamp(-1.0, 1.0);
    let half = 0.5 * cos_t.acos();
    let t = half.tan();
    if t < 1e-9 {
        return cruise_m_s;
    }
    (acc_m_s2 * r_m / t).sqrt().min(cruise_m_s).max(0.0)
}

/// [m] where a vehicle at `pos` moving at `vel` comes to rest braking horizontally at
/// `acc` [m/s²] (altitude kept): pos + v·|v| / (2·acc).
pub fn braking_point(pos: &Vec3, vel: &Vec3, acc_m_s2: f64) -> Vec3 {
    let v = Vec3::new(vel.x, vel.y, 0.0);
    pos + v * v.norm() / (2.0 * acc_m_s2)
}

/// [rad] heading of the leg `from → to`, `None` when it is (nearly) vertical.
pub fn leg_yaw_rad(from: &Vec3, to: &Vec3) -> Option<f64> {
    let d = to - from;
    (d.xy().norm() > 2.0).then(|| d.y.atan2(d.x))
}

/// [m/s] speed along the leg `from → to` (NED): `cruise_m_s`, lowered so that the climb
/// rate stays ≤ `up_m_s` and the descent rate ≤ `down_m_s` — on a leg whose unit
/// direction has vertical part u_z the vertical speed is v·|u_z|, so v ≤ up / |u_z| when
/// climbing (u_z < 0, NED) and v ≤ down / u_z when descending. The horizontal speed drops
/// in proportion (the vehicle stays on the line), as PX4's auto modes scale the whole
/// velocity to meet `MPC_Z_V_AUTO_UP/DN`. A level or zero-length leg gives `cruise_m_s`.
pub fn leg_speed_m_s(from: &Vec3, to: &Vec3, cruise_m_s: f64, up_m_s: f64, down_m_s: f64) -> f64 {
    let d = to - from;
    let len = d.norm();
    if len < 1e-9 {
        return cruise_m_s;
    }
    let uz = d.z / len;
    let limit = if uz < 0.0 { up_m_s } else { down_m_s };
    if uz.abs() < 1e-12 {
        cruise_m_s
    } else {
        cruise_m_s.min(limit.max(0.0) / uz.abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corner_speeds() {
        let n = Vec3::new(1.0, 0.0, 0.0);
        let e = Vec3::new(0.0, 1.0, 0.0);
        assert_eq!(corner_speed_m_s(&n, &n, 2.0, 1.5, 10.0), 10.0);
        // 90°: √(1.5·2/1) = 1.732 m/s.
        assert!((corner_speed_m_s(&n, &e, 2.0, 1.5, 10.0) - 3f64.sqrt()).abs() < 1e-9);
        assert!(corner_speed_m_s(&n, &(-n), 2.0, 1.5, 10.0) < 1e-6);
        let shallow = Vec3::new(1.0, 0.2, 0.0);
        let v = corner_speed_m_s(&n, &shallow, 2.0, 1.5, 10.0);
        assert!(v > 3.0 && v < 10.0, "{v}");
    }

    #[test]
    fn braking_and_heading() {
        let p = braking_point(&Vec3::zeros(), &Vec3::new(6.0, 0.0, 1.0), 3.0);
        assert!((p - Vec3::new(6.0, 0.0, 0.0)).norm() < 1e-12);
        let y = leg_yaw_rad(&Vec3::zeros(), &Vec3::new(0.0, -10.0, 0.0)).unwrap();
        assert!((y + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(
            leg_yaw_rad(&Vec3::zeros(), &Vec3::new(0.0, 0.0, -10.0)),
            None
        );
    }

    #[test]
    fn leg_speed_meets_the_vertical_limits() {
        let o = Vec3::zeros();
        // Level: cruise.
        assert_eq!(
            leg_speed_m_s(&o, &Vec3::new(100.0, 0.0, 0.0), 10.0, 1.0, 0.5),
            10.0
        );
        // Straight up at 1 m/s, straight down at 0.5 m/s.
        assert!(
            (leg_speed_m_s(&o, &Vec3::new(0.0, 0.0, -20.0), 10.0, 1.0, 0.5) - 1.0).abs() < 1e-12
        );
        assert!(
            (leg_speed_m_s(&o, &Vec3::new(0.0, 0.0, 20.0), 10.0, 1.0, 0.5) - 0.5).abs() < 1e-12
        );
        // 45° climb: v·sin 45° = 1 m/s.
        let v = leg_speed_m_s(&o, &Vec3::new(30.0, 0.0, -30.0), 10.0, 1.0, 0.5);
        assert!(
            (v * std::f64::consts::FRAC_1_SQRT_2 - 1.0).abs() < 1e-12,
            "{v}"
        );
        // A shallow climb the limit does not bind: cruise.
        assert_eq!(
            leg_speed_m_s(&o, &Vec3::new(100.0, 0.0, -5.0), 10.0, 3.0, 1.5),
            10.0
        );
        assert_eq!(leg_speed_m_s(&o, &o, 7.0, 1.0, 1.0), 7.0);
    }
}
