//! Position loop: position error → velocity setpoint (P), limited horizontally and
//! vertically, plus the trajectory's velocity feed-forward.

use super::params::Gains;
use crate::Vec3;

/// What the guidance asks the position/velocity loops for, world NED.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PosVelSetpoint {
    /// [m] horizontal position to hold; `None` = horizontal velocity control only.
    pub pos_xy_m: Option<[f64; 2]>,
    /// [m] NED z to hold; `None` = vertical velocity control only.
    pub pos_z_m: Option<f64>,
    /// [m/s] velocity feed-forward (the setpoint itself on axes without position).
    pub vel_ff_ned_m_s: Vec3,
    /// [m/s²] acceleration feed-forward.
    pub acc_ff_ned_m_s2: Vec3,
    /// [m/s] horizontal speed limit for this setpoint (≤ MPC_XY_VEL_MAX).
    pub xy_speed_max_m_s: f64,
    /// [m/s] climb-rate limit for this setpoint (≤ MPC_Z_VEL_MAX_UP).
    pub z_up_max_m_s: f64,
    /// [m/s] descent-rate limit for this setpoint (≤ MPC_Z_VEL_MAX_DN).
    pub z_dn_max_m_s: f64,
}

impl PosVelSetpoint {
    /// Hold `pos_ned_m` still.
    pub fn hold(pos_ned_m: &Vec3, g: &Gains) -> Self {
        Self {
            pos_xy_m: Some([pos_ned_m.x, pos_ned_m.y]),
            pos_z_m: Some(pos_ned_m.z),
            vel_ff_ned_m_s: Vec3::zeros(),
            acc_ff_ned_m_s2: Vec3::zeros(),
            xy_speed_max_m_s: g.xy_vel_max_m_s,
            z_up_max_m_s: g.z_vel_max_up_m_s,
            z_dn_max_m_s: g.z_vel_max_dn_m_s,
        }
    }

    /// Track the velocity `vel_ned_m_s` (with acceleration feed-forward), no position.
    pub fn velocity(vel_ned_m_s: &Vec3, acc_ned_m_s2: &Vec3, g: &Gains) -> Self {
        Self {
            pos_xy_m: None,
            pos_z_m: None,
            vel_ff_ned_m_s: *vel_ned_m_s,
            acc_ff_ned_m_s2: *acc_ned_m_s2,
            ..Self::hold(&Vec3::zeros(), g)
        }
    }
}

/// [m/s] velocity setpoint, NED, for `sp` at the position `pos_ned_m`.
pub fn velocity_setpoint(g: &Gains, sp: &PosVelSetpoint, pos_ned_m: &Vec3) -> Vec3 {
    let mut v = sp.vel_ff_ned_m_s;
    if let Some([x, y]) = sp.pos_xy_m {
        let e = nalgebra::Vector2::new(x - pos_ned_m.x, y - pos_ned_m.y);
        let d = e.norm();
        // P law, capped so the vehicle can still stop in time: |v| ≤ √(2·a·d).
        let speed = (g.pos_p[0] * d).min((2.0 * g.acc_hor_max_m_s2 * d).sqrt());
        if d > 1e-9 {
            v.x += e.x / d * speed;
            v.y += e.y / d * speed;
        }
    }
    if let Some(z) = sp.pos_z_m {
        v.z += g.pos_p[1] * (z - pos_ned_m.z);
    }
    let vmax = sp.xy_speed_max_m_s.clamp(0.0, g.xy_vel_max_m_s);
    let h = (v.x * v.x + v.y * v.y).sqrt();
    if h > vmax {
        v.x *= vmax / h;
        v.y *= vmax / h;
    }
    let up = sp.z_up_max_m_s.clamp(0.0, g.z_vel_max_up_m_s);
    let dn = sp.z_dn_max_m_s.clamp(0.0, g.z_vel_max_dn_m_s);
    v.z = v.z.clamp(-up, dn);
    v
}

/// Limit how fast the horizontal velocity setpoint changes: |Δv_xy| ≤ `acc_max`·`dt_s`
/// from `prev` (none = no limit). The vertical component is passed through.
pub fn slew_xy(prev: Option<Vec3>, new: Vec3, acc_max_m_s2: f64, dt_s: f64) -> Vec3 {
    let Some(p) = prev else { return new };
    let d = nalgebra::Vector2::new(new.x - p.x, new.y - p.y);
    let lim = acc_max_m_s2.max(0.0) * dt_s.max(0.0);
    let n = d.norm();
    if n > lim && n > 0.0 {
        Vec3::new(p.x + d.x * lim / n, p.y + d.y * lim / n, new.z)
    } else {
        new
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_and_limits() {
        let g = Gains::default();
        let sp = PosVelSetpoint::hold(&Vec3::new(1.0, 0.0, -2.0), &g);
        let v = velocity_setpoint(&g, &sp, &Vec3::zeros());
        assert!((v.x - g.pos_p[0]).abs() < 1e-12 && v.y == 0.0);
        assert!((v.z + (2.0 * g.pos_p[1]).min(g.z_vel_max_up_m_s)).abs() < 1e-12);
        let far = PosVelSetpoint::hold(&Vec3::new(1000.0, 1000.0, 1000.0), &g);
        let v = velocity_setpoint(&g, &far, &Vec3::zeros());
        assert!(((v.x * v.x + v.y * v.y).sqrt() - g.xy_vel_max_m_s).abs() < 1e-9);
        assert_eq!(v.z, g.z_vel_max_dn_m_s);
        let s = slew_xy(Some(Vec3::zeros()), Vec3::new(3.0, 4.0, 1.0), 5.0, 0.1);
        assert!((s - Vec3::new(0.3, 0.4, 1.0)).norm() < 1e-12);
        assert_eq!(
            slew_xy(None, Vec3::new(3.0, 4.0, 1.0), 5.0, 0.1),
            Vec3::new(3.0, 4.0, 1.0)
        );
    }
}
