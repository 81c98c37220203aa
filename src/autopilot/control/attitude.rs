//! Attitude: thrust vector + yaw → attitude setpoint; quaternion-error P → body rates.
//!
//! The error is split in two (reduced-attitude control): first the shortest rotation that
//! aligns the body z axis with the desired one (roll/pitch, full gain), then the rotation
//! about the new z axis to the desired heading, scaled by `MC_YAW_WEIGHT` so that a large
//! heading change never delays the tilt the position loop asked for.

use super::params::Gains;
use crate::{Quat, Vec3};
use nalgebra::{Matrix3, Quaternion, Rotation3};

/// Attitude setpoint whose body −z axis points along `thrust_ned` (any magnitude > 0) and
/// whose heading is `yaw_rad`. Falls back to level when the vector is degenerate.
pub fn attitude_from_thrust(thrust_ned: &Vec3, yaw_rad: f64) -> Quat {
    let n = thrust_ned.norm();
    if !n.is_finite() || n <= 1e-9 || !yaw_rad.is_finite() {
        return Quat::from_euler_angles(0.0, 0.0, if yaw_rad.is_finite() { yaw_rad } else { 0.0 });
    }
    let z_b = -thrust_ned / n;
    let y_c = Vec3::new(-yaw_rad.sin(), yaw_rad.cos(), 0.0);
    let mut x_b = y_c.cross(&z_b);
    if x_b.norm() < 1e-6 {
        // Thrust horizontal along the heading's right axis: keep x on the horizon.
        x_b = Vec3::new(yaw_rad.cos(), yaw_rad.sin(), 0.0)
            .cross(&z_b)
            .cross(&z_b)
            * -1.0;
    }
    let x_b = x_b.normalize();
    let y_b = z_b.cross(&x_b);
    let m = Matrix3::from_columns(&[x_b, y_b, z_b]);
    Quat::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// [rad] tilt of an attitude: angle between its body z axis and world down.
pub fn tilt_rad(att: &Quat) -> f64 {
    let z = att * Vec3::z();
    z.z.clamp(-1.0, 1.0).acos()
}

/// [rad/s] body-rate setpoint (FRD) to go from `att` to `att_sp`, plus `yaw_rate_ff_rad_s`
/// (world-z yaw rate feed-forward), limited per axis.
#[inline]
pub fn rate_setpoint(g: &Gains, att: &Quat, att_sp: &Quat, yaw_rate_ff_rad_s: f64) -> Vec3 {
    let q = *att.quaternion();
    let e_z = att * Vec3::z();
    let e_z_d = att_sp * Vec3::z();
    // Shortest rotation taking the current z axis onto the desired one (world frame):
    // the half-way quaternion (1 + a·b, a × b), normalised; no trigonometry.
    let d = e_z.dot(&e_z_d);
    let c = e_z.cross(&e_z_d);
    let q_red_delta = if d > -1.0 + 1e-9 {
        let h = Quaternion::new(1.0 + d, c.x, c.y, c.z);
        h / h.norm()
    } else {
        // Opposite axes: rotate about the body x axis by π.
        let x = att * Vec3::x();
        Quaternion::new(0.0, x.x, x.y, x.z)
    };
    let q_red = q_red_delta * q;
    // Remaining rotation about the (new) z axis, scaled by the yaw weight.
    let mut q_mix = q_red.conjugate() * att_sp.quaternion();
    if q_mix.w < 0.0 {
        q_mix = -q_mix;
    }
    let yaw_w = g.yaw_weight.clamp(0.0, 1.0);
    let half = q_mix.k.atan2(q_mix.w) * yaw_w;
    let (s, co) = half.sin_cos();
    let q_sp = q_red * Quaternion::new(co, 0.0, 0.0, s);
    let q_err = q.conjugate() * q_sp;
    let sign = if q_err.w >= 0.0 { 2.0 } else { -2.0 };
    let e = Vec3::new(q_err.i, q_err.j, q_err.k) * sign;
    let mut rate = Vec3::new(
        g.att_p[0] * e.x,
        g.att_p[1] * e.y,
        g.att_p[2] * e.z / yaw_w.max(1e-3),
    );
    // Yaw feed-forward, world z expressed in body.
    if yaw_rate_ff_rad_s != 0.0 {
        rate += att.inverse_transform_vector(&Vec3::z()) * yaw_rate_ff_rad_s;
    }
    for i in 0..3 {
        let lim = g.rate_max_rad_s[i];
        rate[i] = if rate[i].is_finite() {
            rate[i].clamp(-lim, lim)
        } else {
            0.0
        };
    }
    rate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thrust_up_is_level_and_yaw_is_kept() {
        let q = attitude_from_thrust(&Vec3::new(0.0, 0.0, -10.0), 0.7);
        let (r, p, y) = q.euler_angles();
        assert!(r.abs() < 1e-12 && p.abs() < 1e-12 && (y - 0.7).abs() < 1e-12);
    }

    #[test]
    fn forward_thrust_pitches_nose_down() {
        // Thrust tilted north with heading north: pitch negative (nose down), roll 0.
        let q = attitude_from_thrust(&Vec3::new(1.0, 0.0, -1.0), 0.0);
        let (r, p, _) = q.euler_angles();
        assert!(
            r.abs() < 1e-9 && (p + std::f64::consts::FRAC_PI_4).abs() < 1e-9,
            "{r} {p}"
        );
        assert!((tilt_rad(&q) - std::f64::consts::FRAC_PI_4).abs() < 1e-9);
        // Thrust east: roll right (positive).
        let q = attitude_from_thrust(&Vec3::new(0.0, 1.0, -1.0), 0.0);
        let (r, p, _) = q.euler_angles();
        assert!(
            p.abs() < 1e-9 && (r - std::f64::consts::FRAC_PI_4).abs() < 1e-9,
            "{r} {p}"
        );
    }

    #[test]
    fn rate_sp_points_towards_the_setpoint_and_roll_pitch_come_first() {
        let g = Gains::default();
        let att = Quat::identity();
        let sp = Quat::from_euler_angles(0.1, 0.0, 0.0);
        let w = rate_setpoint(&g, &att, &sp, 0.0);
        assert!((w.x - g.att_p[0] * 0.1).abs() < 1e-3 && w.y.abs() < 1e-9 && w.z.abs() < 1e-9);
        let sp = Quat::from_euler_angles(0.0, -0.1, 0.0);
        assert!(rate_setpoint(&g, &att, &sp, 0.0).y < 0.0);
        let sp = Quat::from_euler_angles(0.0, 0.0, 0.3);
        let w = rate_setpoint(&g, &att, &sp, 0.0);
        assert!(w.z > 0.0 && w.x.abs() < 1e-9);
        // Yaw error of 90 deg: yaw rate is the full-weight P of the (limited) weighted error.
        let sp = Quat::from_euler_angles(0.0, 0.0, 1.5);
        let w = rate_setpoint(&g, &att, &sp, 0.0);
        assert!(w.z > 0.0 && w.z <= g.rate_max_rad_s[2]);
    }

    #[test]
    fn degenerate_inputs_are_safe() {
        let q = attitude_from_thrust(&Vec3::new(f64::NAN, 0.0, 0.0), f64::INFINITY);
        assert!(q.coords.iter().all(|v| v.is_finite()));
        let g = Gains::default();
        let w = rate_setpoint(
            &g,
            &Quat::identity(),
            &Quat::from_euler_angles(std::f64::consts::PI, 0.0, 0.0),
            0.0,
        );
        assert!(w.iter().all(|v| v.is_finite()));
    }
}
