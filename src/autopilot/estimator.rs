//! State estimator: a GPS-aided complementary filter.
//!
//! * Attitude: the gyro is integrated every IMU sample (q̇ = ½ q ⊗ ω, seed 001 (5-4));
//!   tilt is corrected from the GPS velocity innovation (an attitude error δ makes the
//!   strapdown acceleration wrong by δ × f, so f × Δv points back along −δ; this works
//!   while accelerating, unlike a plain gravity-vector correction), heading from the
//!   magnetometer against the reference field.
//! * Velocity and position: strapdown integration of the accelerometer rotated to NED
//!   plus gravity between GPS fixes (10 Hz), pulled towards each fix with fixed gains;
//!   the barometer trims the height at 50 Hz.
//!
//! Until the first 3D fix the position is dead-reckoned from the start point.

use crate::autopilot::sensor_checks::{GpsVerdict, SensorChecks, SensorHealth};
use crate::autopilot::StateEstimate;
use crate::world::sensors::{mag_reference_ned, SensorSample};
use crate::{Quat, Vec3, GRAVITY_M_S2};

/// Fraction of the GPS position innovation applied per fix.
const K_GPS_POS: f64 = 0.35;
/// Fraction of the GPS velocity innovation applied per fix.
const K_GPS_VEL: f64 = 0.5;
/// Position innovation fed into velocity per fix [1/s].
const K_GPS_POS_TO_VEL: f64 = 0.8;
/// Tilt correction gain per fix (fraction of the observed tilt error).
const K_TILT: f64 = 0.1;
/// [1/s] heading correction gain from the magnetometer.
const K_MAG: f64 = 0.5;
/// Fraction of the baro height innovation applied per baro sample.
const K_BARO: f64 = 0.01;
/// [Hz] cut-off of the acceleration output filter.
const ACCEL_CUTOFF_HZ: f64 = 30.0;

/// The estimator of one vehicle.
#[derive(Clone, Debug)]
pub struct Estimator {
    est: StateEstimate,
    last_us: Option<u64>,
    /// Velocity at the previous GPS fix and the sum of Δv predicted since (for the tilt
    /// innovation).
    mag_ref_ned: Vec3,
    fixed: bool,
    /// [m] NED z of the barometer's zero (set at the first GPS fix).
    baro_zero_z_m: Option<f64>,
    /// [µs] time of the previous magnetometer reading.
    last_mag_us: Option<u64>,
    /// (dt [s], coefficient) of the acceleration low-pass, recomputed when dt changes.
    accel_lpf: (f64, f64),
    /// Sensor timeouts, stuck and innovation checks (what is fused, what is healthy).
    checks: SensorChecks,
}

impl Default for Estimator {
    fn default() -> Self {
        Self::new()
    }
}

impl Estimator {
    /// A new estimator; it initialises itself from the first sample.
    pub fn new() -> Self {
        Self {
            est: StateEstimate::default(),
            last_us: None,
            mag_ref_ned: mag_reference_ned(),
            fixed: false,
            baro_zero_z_m: None,
            last_mag_us: None,
            accel_lpf: (0.0, 0.0),
            checks: SensorChecks::default(),
        }
    }

    /// Each sensor's health as the checks judge it now.
    pub fn health(&self) -> SensorHealth {
        self.checks.health(self.est.time_us)
    }

    /// The latest estimate.
    pub fn estimate(&self) -> &StateEstimate {
        &self.est
    }

    /// Fold in one sensor sample and return the new estimate.
    #[inline]
    pub fn update(&mut self, s: &SensorSample) -> &StateEstimate {
        // A sum is finite only if every term is.
        let valid = (s.gyro_frd_rad_s.sum() + s.accel_frd_m_s2.sum() + s.mag_frd.sum()).is_finite();
        if !valid {
            self.est.time_us = s.time_us;
            return &self.est;
        }
        let dt = match self.last_us {
            None => {
                self.init(s);
                0.0
            }
            Some(last) => s.time_us.saturating_sub(last) as f64 * 1e-6,
        };
        self.last_us = Some(s.time_us);
        self.checks
            .imu(s.time_us, &s.gyro_frd_rad_s, &s.accel_frd_m_s2);
        let e = &mut self.est;
        // Attitude propagation: body rate integrated on the right.
        let w = s.gyro_frd_rad_s;
        // First order in ω·dt (≤ a few mrad per step), renormalised below.
        let h = w * (0.5 * dt);
        // q + q ⊗ (0, h), the product written out for a pure quaternion (nalgebra's
        // general product multiplies by the zero part too).
        let q = e.att.into_inner();
        let (qw, qx, qy, qz) = (q.w, q.i, q.j, q.k);
        e.att = Quat::new_unchecked(nalgebra::Quaternion::new(
            qw + (-(qx * h.x) - qy * h.y - qz * h.z),
            qx + (qw * h.x + qy * h.z - qz * h.y),
            qy + (qw * h.y - qx * h.z + qz * h.x),
            qz + (qw * h.z + qx * h.y - qy * h.x),
        ));
        e.rate_frd_rad_s = w;
        // Strapdown: a = R·f + g (seed 001 (4-19)).
        let f_ned = e.att * s.accel_frd_m_s2;
        let a = f_ned + Vec3::new(0.0, 0.0, GRAVITY_M_S2);
        e.pos_ned_m += e.vel_ned_m_s * dt + a * (0.5 * dt * dt);
        e.vel_ned_m_s += a * dt;
        if dt != self.accel_lpf.0 {
            // One division per change of the step, not per step.
            self.accel_lpf = (
                dt,
                dt / (dt + 1.0 / (2.0 * std::f64::consts::PI * ACCEL_CUTOFF_HZ)),
            );
        }
        let e = &mut self.est;
        e.accel_ned_m_s2 += (a - e.accel_ned_m_s2) * self.accel_lpf.1;
        // Heading from the magnetometer (50 Hz): compare horizontal projections.
        if s.mag_fresh {
            let m_ned = e.att * s.mag_frd;
            let (mh, rh) = (
                Vec3::new(m_ned.x, m_ned.y, 0.0),
                Vec3::new(self.mag_ref_ned.x, self.mag_ref_ned.y, 0.0),
            );
            let (nm, nr) = (mh.norm(), rh.norm());
            let err = if nm > 0.1 && nr > 0.1 {
                mh.cross(&rh).z / (nm * nr)
            } else {
                0.0
            };
            let fuse = self
                .checks
                .mag(s.time_us, &s.mag_frd, &m_ned, &self.mag_ref_ned, err);
            if fuse && nm > 0.1 && nr > 0.1 {
                let dt_mag = s
                    .time_us
                    .saturating_sub(self.last_mag_us.unwrap_or(s.time_us))
                    as f64
                    * 1e-6;
                let half = 0.5 * K_MAG * err * dt_mag;
                let q = e.att.into_inner();
                e.att = Quat::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, half) * q);
            }
            self.last_mag_us = Some(s.time_us);
        }
        if let Some(g) = s.gps.filter(|g| {
            g.fix
                && g.pos_ned_m
                    .iter()
                    .chain(g.vel_ned_m_s.iter())
                    .all(|v| v.is_finite())
        }) {
            let dv = g.vel_ned_m_s - e.vel_ned_m_s;
            let dp = g.pos_ned_m - e.pos_ned_m;
            match self
                .checks
                .gps(s.time_us, &g.pos_ned_m, &g.vel_ned_m_s, &dp, &dv)
            {
                GpsVerdict::Reset => {
                    // First fix, or the position was lost and is back: start from it.
                    e.pos_ned_m = g.pos_ned_m;
                    e.vel_ned_m_s = g.vel_ned_m_s;
                    if !self.fixed {
                        self.fixed = true;
                        self.baro_zero_z_m = Some(g.pos_ned_m.z + s.baro_alt_m);
                    }
                }
                GpsVerdict::Fuse => {
                    // Tilt: δθ ≈ (f × Δv) / (|f|²·T) with T the time since the last fix.
                    let f2 = f_ned.norm_squared();
                    if f2 > 1.0 {
                        let t_fix = 0.1;
                        let mut corr = f_ned.cross(&dv) / (f2 * t_fix) * K_TILT;
                        corr.z = 0.0; // heading is the magnetometer's job
                        let c = corr.norm();
                        if c > 0.05 {
                            corr *= 0.05 / c;
                        }
                        e.att = Quat::from_scaled_axis(corr) * e.att;
                    }
                    e.vel_ned_m_s += dv * K_GPS_VEL + dp * (K_GPS_POS_TO_VEL * 0.1);
                    e.pos_ned_m += dp * K_GPS_POS;
                }
                GpsVerdict::Reject => {}
            }
        }
        // Global position valid while fixes keep being accepted; dead reckoning otherwise.
        e.gps_fix = self.checks.gps_valid(s.time_us);
        if let Some(z0) = self
            .baro_zero_z_m
            .filter(|_| s.baro_fresh && s.baro_alt_m.is_finite())
        {
            let dz = z0 - s.baro_alt_m - e.pos_ned_m.z;
            if self
                .checks
                .baro(s.time_us, s.baro_alt_m, Some(dz), e.gps_fix)
            {
                e.pos_ned_m.z += dz * K_BARO;
            }
        }
        e.att = Quat::new_normalize(e.att.into_inner());
        e.time_us = s.time_us;
        &self.est
    }

    /// Level and heading from the first accelerometer and magnetometer readings.
    fn init(&mut self, s: &SensorSample) {
        self.last_us = Some(s.time_us);
        let f = s.accel_frd_m_s2;
        let (roll, pitch) = if f.norm() > 1.0 {
            (
                (-f.y).atan2(-f.z),
                f.x.atan2((f.y * f.y + f.z * f.z).sqrt()),
            )
        } else {
            (0.0, 0.0)
        };
        let tilt = Quat::from_euler_angles(roll, pitch, 0.0);
        let m = tilt * s.mag_frd;
        let yaw_mag = m.y.atan2(m.x);
        let yaw_ref = self.mag_ref_ned.y.atan2(self.mag_ref_ned.x);
        let yaw = -(yaw_mag - yaw_ref);
        self.est.att = Quat::from_euler_angles(roll, pitch, yaw);
        self.est.rate_frd_rad_s = s.gyro_frd_rad_s;
        self.est.time_us = s.time_us;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::rigid_body::BodyState;
    use crate::world::sensors::{SensorConfig, Sensors};
    use crate::world::{Airframe, Plant, PlantConfig};

    fn angle_between(a: &Quat, b: &Quat) -> f64 {
        a.angle_to(b)
    }

    #[test]
    fn initialises_from_a_tilted_yawed_vehicle_at_rest() {
        let mut plant = Plant::new(
            &Airframe::x650(),
            PlantConfig {
                ground: false,
                ..Default::default()
            },
        );
        let att = Quat::from_euler_angles(0.1, -0.05, 2.0);
        plant.set_body(BodyState {
            att,
            ..Default::default()
        });
        let mut s = Sensors::new(SensorConfig::default(), 1);
        let mut e = Estimator::new();
        // The plant's specific force at rest is −g along world z (no step taken).
        let est = *e.update(&s.sample(&plant, 0));
        // One noisy sample: within 0.03 rad (1.7°).
        assert!(
            angle_between(&est.att, &att) < 0.03,
            "{:?}",
            est.att.euler_angles()
        );
        assert!(!est.gps_fix);
    }

    #[test]
    fn position_follows_gps_and_tilt_error_is_corrected() {
        let plant = Plant::new(&Airframe::x650(), PlantConfig::default());
        let mut s = Sensors::new(SensorConfig::default(), 2);
        let mut e = Estimator::new();
        e.update(&s.sample(&plant, 0));
        // Inject a 3° roll error into the estimate.
        e.est.att = Quat::from_euler_angles(3f64.to_radians(), 0.0, 0.0) * e.est.att;
        let mut est = e.est;
        for k in 1..=20_000u64 {
            est = *e.update(&s.sample(&plant, k * 1000));
        }
        assert!(est.gps_fix);
        assert!(est.pos_ned_m.norm() < 0.05, "{:?}", est.pos_ned_m);
        assert!(est.vel_ned_m_s.norm() < 0.05, "{:?}", est.vel_ned_m_s);
        let err = angle_between(&est.att, &plant.body().att).to_degrees();
        // 3° initial error, GPS-velocity noise keeps a residual of a few tenths of a degree.
        assert!(err < 0.5, "attitude error {err} deg after 20 s");
    }

    #[test]
    fn non_finite_sample_is_ignored() {
        let plant = Plant::new(&Airframe::x650(), PlantConfig::default());
        let mut s = Sensors::new(SensorConfig::default(), 2);
        let mut e = Estimator::new();
        let before = *e.update(&s.sample(&plant, 0));
        let mut bad = s.sample(&plant, 1000);
        bad.gyro_frd_rad_s.x = f64::NAN;
        let after = *e.update(&bad);
        assert_eq!(after.att, before.att);
        assert!(after.pos_ned_m.iter().all(|v| v.is_finite()));
    }
}
