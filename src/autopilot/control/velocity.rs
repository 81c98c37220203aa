//! Velocity loop: velocity error → acceleration (PID + feed-forward) → thrust vector, with
//! the tilt and collective-thrust limits. Newton's second law (seed 001 (4-19)) gives the
//! thrust: T = m·(a − g). Yaw is not touched here.

use super::params::Gains;
use crate::{Vec3, GRAVITY_M_S2};

/// Fraction of `MPC_TILTMAX_AIR` the thrust-vector setpoint may use: the attitude loop
/// overshoots a tilt step by a few percent, and the airframe itself must never pass the
/// limit.
pub const TILT_SETPOINT_FRACTION: f64 = 0.94;

/// Result of the velocity stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustSetpoint {
    /// [N] thrust vector, world NED (points up: negative z in hover).
    pub thrust_ned_n: Vec3,
    /// [m/s²] acceleration demanded before limits, world NED.
    pub acc_sp_ned_m_s2: Vec3,
    /// Horizontal part was limited (tilt or total thrust).
    pub limited_xy: bool,
    /// Vertical part was limited (thrust min/max).
    pub limited_z: bool,
}

/// Velocity controller state (the integrators).
#[derive(Clone, Debug, Default)]
pub struct VelocityControl {
    /// [m/s²] integral per axis, NED.
    integral_ned_m_s2: Vec3,
}

/// Physical limits the stage needs from the airframe.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustLimits {
    /// [kg] vehicle mass.
    pub mass_kg: f64,
    /// [N] total thrust at full command.
    pub thrust_max_total_n: f64,
    /// [N] hover thrust (mass·g, or MPC_THR_HOVER × max).
    pub hover_thrust_n: f64,
}

impl VelocityControl {
    /// Clear the integrators.
    pub fn reset(&mut self) {
        self.integral_ned_m_s2 = Vec3::zeros();
    }

    /// [m/s²] integral (diagnostics).
    pub fn integral_ned_m_s2(&self) -> Vec3 {
        self.integral_ned_m_s2
    }

    /// Thrust vector for `vel_sp` given the estimated velocity and acceleration.
    /// `freeze` stops integration (landed / ground contact).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &mut self,
        g: &Gains,
        lim: &ThrustLimits,
        vel_sp_ned_m_s: &Vec3,
        acc_ff_ned_m_s2: &Vec3,
        vel_ned_m_s: &Vec3,
        acc_ned_m_s2: &Vec3,
        freeze: bool,
        dt_s: f64,
    ) -> ThrustSetpoint {
        let e = vel_sp_ned_m_s - vel_ned_m_s;
        let kp = Vec3::new(g.vel_p[0], g.vel_p[0], g.vel_p[1]);
        let kd = Vec3::new(g.vel_d[0], g.vel_d[0], g.vel_d[1]);
        let acc_sp = acc_ff_ned_m_s2 + kp.component_mul(&e) + self.integral_ned_m_s2
            - kd.component_mul(acc_ned_m_s2);
        // Hover feed-forward: the thrust needed at rest is hover_thrust_n, whatever the
        // mass says (MPC_THR_HOVER may override it).
        let m_eff = lim.hover_thrust_n / GRAVITY_M_S2;
        let t_max = lim.thrust_max_total_n * g.thr_max;
        let t_min = lim.thrust_max_total_n * g.thr_min;
        // Vertical first: upward thrust within [t_min, t_max].
        let up_wanted = m_eff * (GRAVITY_M_S2 - acc_sp.z);
        let up = up_wanted.clamp(t_min, t_max.max(t_min));
        let limited_z = up != up_wanted;
        // Horizontal: within the tilt limit and the remaining total thrust.
        let mut h = Vec3::new(m_eff * acc_sp.x, m_eff * acc_sp.y, 0.0);
        let h_wanted = h.norm();
        let h_tilt = up * (g.tilt_max_rad * TILT_SETPOINT_FRACTION).tan();
        let h_thr = (t_max * t_max - up * up).max(0.0).sqrt();
        let h_max = h_tilt.min(h_thr);
        let limited_xy = h_wanted > h_max;
        if limited_xy && h_wanted > 0.0 {
            h *= h_max / h_wanted;
        }
        let thrust_ned_n = Vec3::new(h.x, h.y, -up);
        if !freeze && dt_s > 0.0 {
            let ki = Vec3::new(g.vel_i[0], g.vel_i[0], g.vel_i[1]);
            let mut i_new = self.integral_ned_m_s2 + ki.component_mul(&e) * dt_s;
            // Conditional integration: an axis that hit its limit only integrates back.
            if limited_xy {
                for k in 0..2 {
                    if (i_new[k] - self.integral_ned_m_s2[k]) * acc_sp[k] > 0.0 {
                        i_new[k] = self.integral_ned_m_s2[k];
                    }
                }
            }
            if limited_z && (i_new.z - self.integral_ned_m_s2.z) * (up_wanted - up) < 0.0 {
                i_new.z = self.integral_ned_m_s2.z;
            }
            let lxy = g.vel_int_lim[0];
            let hxy = (i_new.x * i_new.x + i_new.y * i_new.y).sqrt();
            if hxy > lxy {
                i_new.x *= lxy / hxy;
                i_new.y *= lxy / hxy;
            }
            i_new.z = i_new.z.clamp(-g.vel_int_lim[1], g.vel_int_lim[1]);
            if i_new.iter().all(|v| v.is_finite()) {
                self.integral_ned_m_s2 = i_new;
            }
        }
        ThrustSetpoint {
            thrust_ned_n,
            acc_sp_ned_m_s2: acc_sp,
            limited_xy,
            limited_z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lim() -> ThrustLimits {
        ThrustLimits {
            mass_kg: 2.0,
            thrust_max_total_n: 40.0,
            hover_thrust_n: 2.0 * GRAVITY_M_S2,
        }
    }

    #[test]
    fn hover_and_tilt_limit() {
        let g = Gains::default();
        let mut v = VelocityControl::default();
        let z = Vec3::zeros();
        let t = v.update(&g, &lim(), &z, &z, &z, &z, false, 0.01);
        assert!((t.thrust_ned_n - Vec3::new(0.0, 0.0, -2.0 * GRAVITY_M_S2)).norm() < 1e-9);
        let t = v.update(
            &g,
            &lim(),
            &Vec3::new(100.0, 0.0, 0.0),
            &z,
            &z,
            &z,
            false,
            0.01,
        );
        let tilt = (t.thrust_ned_n.x.hypot(t.thrust_ned_n.y)).atan2(-t.thrust_ned_n.z);
        assert!(
            t.limited_xy && tilt <= g.tilt_max_rad + 1e-12 && t.thrust_ned_n.norm() <= 40.0 + 1e-9
        );
        // Climb demand is clipped at max thrust, the vertical part kept first.
        let t = v.update(
            &g,
            &lim(),
            &Vec3::new(0.0, 0.0, -100.0),
            &z,
            &z,
            &z,
            false,
            0.01,
        );
        assert!(t.limited_z && (t.thrust_ned_n.z + 40.0).abs() < 1e-9);
    }

    #[test]
    fn integrator_compensates_a_steady_error_and_is_limited() {
        let g = Gains::default();
        let mut v = VelocityControl::default();
        let z = Vec3::zeros();
        for _ in 0..100_000 {
            v.update(
                &g,
                &lim(),
                &Vec3::new(0.0, 1.0, 0.0),
                &z,
                &z,
                &z,
                false,
                0.01,
            );
        }
        assert!((v.integral_ned_m_s2().y - g.vel_int_lim[0]).abs() < 1e-9);
        v.reset();
        v.update(
            &g,
            &lim(),
            &Vec3::new(0.0, 1.0, 0.0),
            &z,
            &z,
            &z,
            true,
            0.01,
        );
        assert_eq!(v.integral_ned_m_s2(), Vec3::zeros());
    }
}
