//! Vertical acceleration loop: the inner-most stage of the altitude cascade, run at the
//! rate-loop cadence (every controller call) between the velocity stage and the mixer.
//!
//! The velocity stage (at `MPC_RATE_HZ`) turns the vertical velocity error into a
//! commanded vertical acceleration a_cmd and, by Newton's second law (seed 001 (4-19)),
//! the collective thrust m·(g − a_cmd) that would produce it *if the rotors gave the
//! thrust the mixer's static thrust curve promises*. In forward flight they do not: the
//! disc's angle of attack changes the inflow (seed 002 (15)-(18)), so braking from cruise
//! (the disc tilts back into the relative wind) gives tens of percent more thrust than
//! the same rotor speed gives in hover, and the vehicle balloons. This loop compares the
//! measured vertical acceleration a (the estimator's kinematic acceleration, NED) with
//! a_cmd and corrects the vertical force at once:
//!
//! Δa_up = Kp·(a − a_cmd) + Ki·∫(a − a_cmd) dt      (NED: a < a_cmd means too much lift)
//!
//! so a thrust disturbance d is cut to d/(1 + Kp) within the motor lag and removed by
//! the integrator within ≈ 1/Ki seconds, long before the velocity loop's integrator
//! (`MPC_Z_VEL_I_ACC`) would. This is ArduPilot's altitude cascade (position P →
//! velocity PI → acceleration PID → throttle, `PSC_ACCZ_P/I`), which PX4 lacks; the
//! gains here are physical (`MPC_Z_ACC_P` dimensionless, `MPC_Z_ACC_I` [1/s]).

/// State of the vertical acceleration loop (its integrator).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VerticalAccelLoop {
    /// [m/s²] integral of the acceleration error (NED sense).
    integral_m_s2: f64,
}

/// Inputs of one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccelInput {
    /// [m/s²] vertical acceleration the velocity stage commanded, NED (down positive).
    pub acc_cmd_ned_z_m_s2: f64,
    /// [m/s²] measured (estimated) vertical acceleration, NED.
    pub acc_ned_z_m_s2: f64,
    /// Proportional gain (dimensionless).
    pub kp: f64,
    /// [1/s] integral gain.
    pub ki: f64,
    /// [m/s²] integrator limit.
    pub int_lim_m_s2: f64,
    /// Hold the integrator (thrust limited in the direction of the error, or landed).
    pub hold: bool,
}

impl VerticalAccelLoop {
    /// Clear the integrator.
    pub fn reset(&mut self) {
        self.integral_m_s2 = 0.0;
    }

    /// [m/s²] integrator value (diagnostics).
    pub fn integral_m_s2(&self) -> f64 {
        self.integral_m_s2
    }

    /// [m/s²] upward acceleration to add to the commanded one (negative = less lift),
    /// after `dt_s` [s]. Non-finite inputs give 0 and leave the state untouched.
    #[inline]
    pub fn update(&mut self, i: &AccelInput, dt_s: f64) -> f64 {
        let e = i.acc_ned_z_m_s2 - i.acc_cmd_ned_z_m_s2;
        if !(e.is_finite() && i.kp.is_finite() && i.ki.is_finite() && dt_s.is_finite()) {
            return 0.0;
        }
        let lim = i.int_lim_m_s2.abs();
        if !i.hold && dt_s > 0.0 {
            self.integral_m_s2 = (self.integral_m_s2 + i.ki * e * dt_s).clamp(-lim, lim);
        }
        // Never ask for more than the integrator limit in total either: the loop trims
        // the thrust model, it does not fly the vehicle.
        (i.kp * e + self.integral_m_s2).clamp(-lim, lim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(cmd: f64, meas: f64) -> AccelInput {
        AccelInput {
            acc_cmd_ned_z_m_s2: cmd,
            acc_ned_z_m_s2: meas,
            kp: 1.0,
            ki: 10.0,
            int_lim_m_s2: 4.0,
            hold: false,
        }
    }

    /// A constant lift surplus d [m/s², upwards] on a vehicle whose lift follows the
    /// loop's correction through the motors' first-order lag (τ = 36 ms, the x650's
    /// mechanical pole −28 1/s): the measured NED acceleration is a_cmd − d − lift, and
    /// the lift correction must converge to −d without oscillating.
    #[test]
    fn removes_a_constant_thrust_disturbance() {
        let mut l = VerticalAccelLoop::default();
        let d_up = 1.5; // rotors give 1.5 m/s² more lift than the thrust model says
        let (dt, tau) = (0.001, 0.036);
        let (mut lift, mut peak_after_1s) = (0.0_f64, 0.0_f64);
        for k in 0..3000 {
            let meas = 0.0 - d_up - lift;
            let corr = l.update(&input(0.0, meas), dt);
            lift += (corr - lift) * dt / tau;
            if k >= 1000 {
                peak_after_1s = peak_after_1s.max((d_up + lift).abs());
            }
        }
        assert!(peak_after_1s < 1e-2, "residual after 1 s {peak_after_1s}");
        assert!((l.integral_m_s2() + d_up).abs() < 1e-2);
    }

    #[test]
    fn proportional_part_and_limits() {
        let mut l = VerticalAccelLoop::default();
        // Too much lift by 2 m/s² (measured −2 in NED against 0 commanded): ask for 2 less.
        assert!((l.update(&input(0.0, -2.0), 0.0) + 2.0).abs() < 1e-12);
        let mut i = input(0.0, 50.0);
        assert_eq!(l.update(&i, 0.0), 4.0);
        i.hold = true;
        l.update(&i, 1.0);
        assert_eq!(l.integral_m_s2(), 0.0);
        assert_eq!(l.update(&input(f64::NAN, 0.0), 0.01), 0.0);
        assert_eq!(l.integral_m_s2(), 0.0);
        i.hold = false;
        for _ in 0..100 {
            l.update(&i, 0.1);
        }
        assert_eq!(l.integral_m_s2(), 4.0);
        l.reset();
        assert_eq!(l.integral_m_s2(), 0.0);
    }
}
