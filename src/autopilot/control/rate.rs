//! Body-rate loop: rate setpoint → angular acceleration → torque.
//!
//! PID per axis with the derivative on the (low-pass filtered) measurement, feed-forward
//! on the setpoint, and an integrator that stops while the mixer saturates the axis or
//! the vehicle is on the ground. Euler's equation (seed 001 (4-14)) turns the commanded
//! angular acceleration into torque: τ = J·α + ω × J·ω.

use super::params::Gains;
use crate::{Mat3, Vec3};

/// Inputs the integrator needs besides the setpoint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateFlags {
    /// Mixer could not meet roll/pitch last tick.
    pub saturated_rp: bool,
    /// Mixer could not meet yaw last tick.
    pub saturated_yaw: bool,
    /// Vehicle on the ground: integrators held at zero.
    pub landed: bool,
}

/// Rate controller state.
#[derive(Clone, Debug)]
pub struct RateControl {
    inertia_kg_m2: Mat3,
    /// The diagonal of the inertia when the tensor is exactly diagonal (the usual case:
    /// τ = J·α + ω × J·ω then needs three products per term instead of nine).
    inertia_diag_kg_m2: Option<Vec3>,
    integral_rad_s2: Vec3,
    prev_rate_frd_rad_s: Option<Vec3>,
    /// [rad/s²] filtered derivative of the measured rate.
    rate_dot_frd_rad_s2: Vec3,
    /// (dt [s], cut-off [Hz], low-pass coefficient) last used.
    lpf_key: (f64, f64, f64),
}

impl RateControl {
    /// Rate loop for a body of inertia `inertia_kg_m2` (body FRD about the CoM).
    pub fn new(inertia_kg_m2: Mat3) -> Self {
        let off_diagonal_zero =
            (0..3).all(|r| (0..3).all(|c| r == c || inertia_kg_m2[(r, c)] == 0.0));
        Self {
            inertia_kg_m2,
            inertia_diag_kg_m2: off_diagonal_zero.then(|| inertia_kg_m2.diagonal()),
            integral_rad_s2: Vec3::zeros(),
            prev_rate_frd_rad_s: None,
            rate_dot_frd_rad_s2: Vec3::zeros(),
            lpf_key: (0.0, 0.0, 0.0),
        }
    }

    /// Clear integrators and the derivative memory.
    pub fn reset(&mut self) {
        self.integral_rad_s2 = Vec3::zeros();
        self.prev_rate_frd_rad_s = None;
        self.rate_dot_frd_rad_s2 = Vec3::zeros();
    }

    /// [rad/s²] current integrator per axis (diagnostics).
    pub fn integral_rad_s2(&self) -> Vec3 {
        self.integral_rad_s2
    }

    /// [N·m] torque setpoint, body FRD, for `rate_sp_frd_rad_s` given the measured rate.
    #[inline]
    pub fn update(
        &mut self,
        g: &Gains,
        rate_sp_frd_rad_s: &Vec3,
        rate_frd_rad_s: &Vec3,
        flags: RateFlags,
        dt_s: f64,
    ) -> Vec3 {
        if dt_s > 0.0 {
            if let Some(prev) = self.prev_rate_frd_rad_s {
                let raw = (rate_frd_rad_s - prev) / dt_s;
                // Low-pass coefficient, recomputed only when dt or the cut-off changes.
                if dt_s != self.lpf_key.0 || g.dterm_cutoff_hz != self.lpf_key.1 {
                    let rc = 1.0 / (2.0 * std::f64::consts::PI * g.dterm_cutoff_hz.max(1e-3));
                    self.lpf_key = (dt_s, g.dterm_cutoff_hz, dt_s / (rc + dt_s));
                }
                let a = self.lpf_key.2;
                self.rate_dot_frd_rad_s2 += (raw - self.rate_dot_frd_rad_s2) * a;
            }
            self.prev_rate_frd_rad_s = Some(*rate_frd_rad_s);
        }
        let err = rate_sp_frd_rad_s - rate_frd_rad_s;
        let mut alpha = Vec3::zeros();
        for i in 0..3 {
            alpha[i] = g.rate_p[i] * err[i] + self.integral_rad_s2[i]
                - g.rate_d[i] * self.rate_dot_frd_rad_s2[i]
                + g.rate_ff[i] * rate_sp_frd_rad_s[i];
        }
        // Integrate after computing the output (the output uses the previous integral).
        if flags.landed {
            self.integral_rad_s2 = Vec3::zeros();
        } else {
            for i in 0..3 {
                let sat = if i < 2 {
                    flags.saturated_rp
                } else {
                    flags.saturated_yaw
                };
                if !sat {
                    let lim = g.rate_int_lim[i];
                    let v = self.integral_rad_s2[i] + g.rate_i[i] * err[i] * dt_s;
                    self.integral_rad_s2[i] = v.clamp(-lim, lim);
                }
            }
        }
        // seed 001 (4-14): τ = J·α + ω × (J·ω)
        let tau = match self.inertia_diag_kg_m2 {
            Some(d) => {
                d.component_mul(&alpha) + rate_frd_rad_s.cross(&d.component_mul(rate_frd_rad_s))
            }
            None => {
                let j = &self.inertia_kg_m2;
                j * alpha + rate_frd_rad_s.cross(&(j * rate_frd_rad_s))
            }
        };
        if tau.iter().all(|v| v.is_finite()) {
            tau
        } else {
            Vec3::zeros()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn p_term_direction_and_integrator_freeze() {
        let g = Gains::default();
        let mut r = RateControl::new(Mat3::from_diagonal(&Vec3::new(0.1, 0.1, 0.2)));
        let sp = Vec3::new(1.0, 0.0, 0.0);
        let tau = r.update(&g, &sp, &Vec3::zeros(), RateFlags::default(), 0.001);
        assert!((tau.x - 0.1 * g.rate_p[0]).abs() < 1e-9 && tau.y == 0.0);
        for _ in 0..100 {
            r.update(&g, &sp, &Vec3::zeros(), RateFlags::default(), 0.001);
        }
        let i1 = r.integral_rad_s2().x;
        assert!((i1 - g.rate_i[0] * 0.101).abs() < 1e-9);
        let sat = RateFlags {
            saturated_rp: true,
            ..Default::default()
        };
        for _ in 0..100 {
            r.update(&g, &sp, &Vec3::zeros(), sat, 0.001);
        }
        assert_eq!(r.integral_rad_s2().x, i1);
        let landed = RateFlags {
            landed: true,
            ..Default::default()
        };
        r.update(&g, &sp, &Vec3::zeros(), landed, 0.001);
        assert_eq!(r.integral_rad_s2(), Vec3::zeros());
    }

    #[test]
    fn derivative_opposes_measured_acceleration() {
        let g = Gains {
            rate_p: [0.0; 3],
            rate_i: [0.0; 3],
            ..Default::default()
        };
        let mut r = RateControl::new(Mat3::identity());
        let mut tau = Vec3::zeros();
        for k in 0..200 {
            let w = Vec3::new(0.001 * k as f64, 0.0, 0.0); // 1 rad/s² spin-up
            tau = r.update(&g, &Vec3::zeros(), &w, RateFlags::default(), 0.001);
        }
        assert!((tau.x + g.rate_d[0]).abs() < 0.01 * g.rate_d[0], "{tau:?}");
    }
}
