//! The vehicle's sensors: IMU (gyro + accelerometer) every physics step, GPS at 10 Hz,
//! barometer at 50 Hz, magnetometer with the IMU. Ground truth from the plant plus seeded
//! Gaussian noise (xoshiro256++ and a ziggurat, `noise.rs`), so every run is reproducible from its seed.
//!
//! The noise levels are deliberately small (an RTK-grade GPS, a good IMU) so that the
//! controller's measured quality is the controller's, not the sensors'.

use super::failures::{FailureType, FailureUnit, SensorFaults};
use super::noise::Gaussian;
use super::plant::Plant;
use crate::{Quat, Vec3};

/// [rad] magnetic inclination (dip, positive down) of the reference field.
pub const MAG_INCLINATION_RAD: f64 = 1.047_197_551_196_597_7; // 60°
/// [rad] magnetic declination (east of true north) of the reference field.
pub const MAG_DECLINATION_RAD: f64 = 0.069_813_170_079_773_18; // 4°

/// Unit vector of the Earth's magnetic field, world NED (the estimator uses the same
/// model, as a real autopilot uses the world magnetic model).
pub fn mag_reference_ned() -> Vec3 {
    let (si, ci) = MAG_INCLINATION_RAD.sin_cos();
    let (sd, cd) = MAG_DECLINATION_RAD.sin_cos();
    Vec3::new(ci * cd, ci * sd, si)
}

/// Noise levels, rates and the GPS start-up. Every σ is one standard deviation of white
/// Gaussian noise per sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorConfig {
    /// [rad/s] gyro noise σ (default 0.002).
    pub gyro_noise_rad_s: f64,
    /// [rad/s] constant gyro bias, body FRD (default 0).
    pub gyro_bias_frd_rad_s: Vec3,
    /// [m/s²] accelerometer noise σ (default 0.02).
    pub accel_noise_m_s2: f64,
    /// [Hz] GPS rate (default 10).
    pub gps_rate_hz: f64,
    /// [s] time from power-up to the first 3D fix (default 0.5 s).
    pub gps_fix_delay_s: f64,
    /// [m] GPS horizontal position noise σ (default 0.01).
    pub gps_pos_noise_h_m: f64,
    /// [m] GPS vertical position noise σ (default 0.015).
    pub gps_pos_noise_v_m: f64,
    /// [m/s] GPS velocity noise σ (default 0.01).
    pub gps_vel_noise_m_s: f64,
    /// Satellites reported with a fix (default 14).
    pub gps_satellites: u8,
    /// [m] horizontal accuracy the receiver reports with a fix (default 0.3).
    pub gps_eph_m: f64,
    /// [m] vertical accuracy the receiver reports with a fix (default 0.5).
    pub gps_epv_m: f64,
    /// [Hz] barometer and magnetometer rate (default 50).
    pub baro_rate_hz: f64,
    /// [m] barometric altitude noise σ (default 0.03).
    pub baro_noise_m: f64,
    /// Magnetometer noise σ on the unit vector (default 0.002).
    pub mag_noise: f64,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            gyro_noise_rad_s: 0.002,
            gyro_bias_frd_rad_s: Vec3::zeros(),
            accel_noise_m_s2: 0.02,
            gps_rate_hz: 10.0,
            gps_fix_delay_s: 0.5,
            gps_pos_noise_h_m: 0.01,
            gps_pos_noise_v_m: 0.015,
            gps_vel_noise_m_s: 0.01,
            gps_satellites: 14,
            gps_eph_m: 0.3,
            gps_epv_m: 0.5,
            baro_rate_hz: 50.0,
            baro_noise_m: 0.03,
            mag_noise: 0.002,
        }
    }
}

/// One GPS solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GpsSample {
    /// [m] position, local NED about the plant origin (home).
    pub pos_ned_m: Vec3,
    /// [m/s] velocity, NED.
    pub vel_ned_m_s: Vec3,
    /// 3D fix valid.
    pub fix: bool,
    /// Satellites used.
    pub satellites: u8,
    /// [m] reported horizontal accuracy (99 without a fix).
    pub eph_m: f64,
    /// [m] reported vertical accuracy (99 without a fix).
    pub epv_m: f64,
}

/// Everything the sensors report at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorSample {
    /// [µs] simulated time of the sample.
    pub time_us: u64,
    /// [rad/s] body rate, FRD.
    pub gyro_frd_rad_s: Vec3,
    /// [m/s²] specific force (what an accelerometer measures), FRD.
    pub accel_frd_m_s2: Vec3,
    /// A new GPS solution, only on the tick it comes out (10 Hz).
    pub gps: Option<GpsSample>,
    /// [m] barometric altitude above the start point, up (the latest reading, held
    /// between the 50 Hz samples).
    pub baro_alt_m: f64,
    /// `baro_alt_m` is a new reading this tick.
    pub baro_fresh: bool,
    /// Magnetic field direction, body FRD, unit vector (the latest reading, held between
    /// the 50 Hz samples).
    pub mag_frd: Vec3,
    /// `mag_frd` is a new reading this tick.
    pub mag_fresh: bool,
}

/// The sensor suite of one vehicle.
#[derive(Clone, Debug)]
pub struct Sensors {
    cfg: SensorConfig,
    rng: Gaussian,
    start_us: Option<u64>,
    next_gps_us: u64,
    next_baro_us: u64,
    start_z_m: f64,
    baro_alt_m: f64,
    mag_frd: Vec3,
    mag_ned: Vec3,
    seed: u64,
    /// Injected failures; `None` while every sensor works (one branch per step).
    faults: Option<Box<SensorFaults>>,
}

impl Sensors {
    /// Sensors with `cfg`, noise seeded by `seed`.
    pub fn new(cfg: SensorConfig, seed: u64) -> Self {
        Self {
            cfg,
            rng: Gaussian::new(seed ^ 0x5e45_0125),
            start_us: None,
            next_gps_us: 0,
            next_baro_us: 0,
            start_z_m: 0.0,
            baro_alt_m: 0.0,
            mag_frd: Vec3::x(),
            mag_ned: mag_reference_ned(),
            seed,
            faults: None,
        }
    }

    /// Fail (or, with [`FailureType::Ok`], restore) the sensor `unit`; other units are
    /// ignored. Once every sensor works again the fault state is dropped.
    pub fn inject(&mut self, unit: FailureUnit, kind: FailureType) {
        let seed = self.seed;
        let f = self
            .faults
            .get_or_insert_with(|| Box::new(SensorFaults::new(seed)));
        f.set(unit, kind);
        if !f.any() {
            self.faults = None;
        }
    }

    /// True while a sensor failure is in effect.
    pub fn has_faults(&self) -> bool {
        self.faults.is_some()
    }

    #[inline(always)]
    fn n(&mut self) -> f64 {
        self.rng.sample()
    }

    #[inline(always)]
    fn n3(&mut self, sigma: f64) -> Vec3 {
        Vec3::new(self.n(), self.n(), self.n()) * sigma
    }

    /// Sample every sensor due at `time_us` (call once per physics step).
    #[inline]
    pub fn sample(&mut self, plant: &Plant, time_us: u64) -> SensorSample {
        let body = plant.body();
        let start = *self.start_us.get_or_insert_with(|| {
            self.start_z_m = body.pos_ned_m.z;
            self.next_gps_us = time_us;
            self.next_baro_us = time_us;
            time_us
        });
        // The IMU every step: only the fields it needs (a copy of the whole config each
        // step showed in the profile); the slower sensors read the config when due.
        let (gyro_bias, gyro_sigma, accel_sigma) = (
            self.cfg.gyro_bias_frd_rad_s,
            self.cfg.gyro_noise_rad_s,
            self.cfg.accel_noise_m_s2,
        );
        let gyro_frd_rad_s = body.rate_frd_rad_s + gyro_bias + self.n3(gyro_sigma);
        let accel_frd_m_s2 = plant.specific_force_frd_m_s2() + self.n3(accel_sigma);
        let gps = if time_us >= self.next_gps_us {
            let c = self.cfg;
            self.next_gps_us += (1e6 / c.gps_rate_hz.max(0.1)) as u64;
            let fix = (time_us - start) as f64 * 1e-6 >= c.gps_fix_delay_s;
            let e = Vec3::new(
                self.n() * c.gps_pos_noise_h_m,
                self.n() * c.gps_pos_noise_h_m,
                self.n() * c.gps_pos_noise_v_m,
            );
            let ev = self.n3(c.gps_vel_noise_m_s);
            Some(GpsSample {
                pos_ned_m: body.pos_ned_m + e,
                vel_ned_m_s: body.vel_ned_m_s + ev,
                fix,
                satellites: if fix { c.gps_satellites } else { 3 },
                eph_m: if fix { c.gps_eph_m } else { 99.0 },
                epv_m: if fix { c.gps_epv_m } else { 99.0 },
            })
        } else {
            None
        };
        // Barometer and magnetometer share the 50 Hz slot.
        let baro_fresh = time_us >= self.next_baro_us;
        if baro_fresh {
            let c = self.cfg;
            self.next_baro_us += (1e6 / c.baro_rate_hz.max(0.1)) as u64;
            self.baro_alt_m = self.start_z_m - body.pos_ned_m.z + self.n() * c.baro_noise_m;
            let att: Quat = body.att;
            let mag = att.inverse() * self.mag_ned + self.n3(c.mag_noise);
            self.mag_frd = mag.try_normalize(1e-9).unwrap_or_else(Vec3::x);
        }
        let mag_frd = self.mag_frd;
        let mag_fresh = baro_fresh;
        let mut out = SensorSample {
            time_us,
            gyro_frd_rad_s,
            accel_frd_m_s2,
            gps,
            baro_alt_m: self.baro_alt_m,
            baro_fresh,
            mag_frd,
            mag_fresh,
        };
        if let Some(f) = self.faults.as_deref_mut() {
            f.apply(&mut out);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Airframe, PlantConfig};

    fn plant() -> Plant {
        Plant::new(&Airframe::x650(), PlantConfig::default())
    }

    #[test]
    fn rates_fix_and_seeded_noise() {
        let p = plant();
        let mut s = Sensors::new(SensorConfig::default(), 7);
        let (mut gps, mut fixes, mut baro) = (0, 0, 0);
        let mut first_fix_us = None;
        for k in 0..2000u64 {
            let x = s.sample(&p, k * 1000);
            if let Some(g) = x.gps {
                gps += 1;
                if g.fix {
                    fixes += 1;
                    first_fix_us.get_or_insert(k * 1000);
                }
            }
            baro += x.baro_fresh as u32;
        }
        assert_eq!(gps, 20); // 10 Hz over 2 s
        assert_eq!(baro, 100); // 50 Hz
        assert_eq!(first_fix_us, Some(500_000));
        assert_eq!(fixes, 15);
        let mut a = Sensors::new(SensorConfig::default(), 7);
        let mut b = Sensors::new(SensorConfig::default(), 7);
        let mut c = Sensors::new(SensorConfig::default(), 8);
        let (sa, sb, sc) = (a.sample(&p, 0), b.sample(&p, 0), c.sample(&p, 0));
        assert_eq!(sa, sb);
        assert_ne!(sa.gyro_frd_rad_s, sc.gyro_frd_rad_s);
    }

    #[test]
    fn noise_has_the_configured_spread_and_truth_as_mean() {
        let p = plant();
        let cfg = SensorConfig::default();
        let mut s = Sensors::new(cfg, 3);
        let n = 20_000;
        let (mut sum, mut sq) = (Vec3::zeros(), 0.0);
        for k in 0..n {
            let x = s.sample(&p, k * 1000);
            sum += x.accel_frd_m_s2;
            sq += (x.accel_frd_m_s2.x).powi(2);
            assert!((x.mag_frd.norm() - 1.0).abs() < 1e-9);
        }
        let mean = sum / n as f64;
        assert!(
            (mean - Vec3::new(0.0, 0.0, -crate::GRAVITY_M_S2)).norm() < 1e-3,
            "{mean:?}"
        );
        let sigma = (sq / n as f64).sqrt();
        assert!(
            (sigma - cfg.accel_noise_m_s2).abs() < 0.05 * cfg.accel_noise_m_s2,
            "{sigma}"
        );
    }
}
