//! The estimator's sensor checks, as PX4's sensors module and EKF2 make them: a sensor
//! that stops reporting times out, one whose readings repeat exactly is stuck (real
//! readings always carry noise), one whose readings are outside the sensor's range or
//! disagree with the estimate beyond a gate is rejected. The result is each sensor's
//! health, reported in SYS_STATUS (present / enabled / healthy bits) and used to decide
//! what the estimator fuses. Everything here comes from the samples, never from the
//! simulated world's failure state.

use crate::Vec3;

/// [µs] a magnetometer or barometer silent (or rejected) this long is unhealthy.
pub const SLOW_SENSOR_TIMEOUT_US: u64 = 1_000_000;
/// [µs] without an accepted GPS fix the global position is no longer valid (PX4's EKF2
/// stops GPS aiding after missing fixes and the commander flags the position invalid).
pub const GPS_TIMEOUT_US: u64 = 1_000_000;
/// Identical consecutive readings after which a sensor counts as stuck.
pub const STUCK_COUNT: u32 = 10;
/// [rad/s] gyro range (PX4's 2000 °/s): beyond it a reading is garbage.
pub const GYRO_RANGE_RAD_S: f64 = 35.0;
/// [m/s²] accelerometer range (16 g).
pub const ACCEL_RANGE_M_S2: f64 = 157.0;
/// [µs] an IMU reading out of range or stuck keeps the IMU unhealthy this long.
pub const IMU_HOLD_US: u64 = 1_000_000;
/// Consecutive out-of-range IMU readings that make it garbage (one alone is an impact:
/// touchdown stops the airframe within one sample).
pub const IMU_RANGE_COUNT: u32 = 3;
/// [m] baro height innovation gate (against the GPS-aided height).
pub const BARO_GATE_M: f64 = 5.0;
/// [m] horizontal and vertical GPS position innovation gate.
pub const GPS_POS_GATE_M: f64 = 10.0;
/// [m/s] GPS velocity innovation gate.
pub const GPS_VEL_GATE_M_S: f64 = 5.0;
/// [rad] magnetometer gate: inclination error, and heading innovation (sin).
pub const MAG_GATE_RAD: f64 = 0.5;

/// Health of each sensor as the autopilot judges it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SensorHealth {
    pub gyro: bool,
    pub accel: bool,
    pub mag: bool,
    pub baro: bool,
    /// A GPS fix was accepted within [`GPS_TIMEOUT_US`] (global position valid).
    pub gps: bool,
}

impl Default for SensorHealth {
    fn default() -> Self {
        Self {
            gyro: true,
            accel: true,
            mag: true,
            baro: true,
            gps: false,
        }
    }
}

/// Repeats of one vector / scalar reading.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Repeat<T> {
    last: Option<T>,
    count: u32,
}

impl<T: PartialEq + Copy> Repeat<T> {
    /// Feed a reading; true when it is stuck (the same value `STUCK_COUNT` times).
    #[inline]
    fn stuck(&mut self, v: T) -> bool {
        if self.last == Some(v) {
            self.count = self.count.saturating_add(1);
        } else {
            self.last = Some(v);
            self.count = 0;
        }
        self.count >= STUCK_COUNT
    }
}

/// State of the checks.
#[derive(Clone, Debug, Default)]
pub struct SensorChecks {
    gyro: Repeat<Vec3>,
    accel: Repeat<Vec3>,
    baro: Repeat<f64>,
    mag: Repeat<Vec3>,
    /// Consecutive out-of-range gyro / accel readings.
    gyro_over: u32,
    accel_over: u32,
    /// [µs] last time the gyro / accel were bad.
    gyro_bad_us: Option<u64>,
    accel_bad_us: Option<u64>,
    /// [µs] last accepted reading.
    baro_ok_us: Option<u64>,
    mag_ok_us: Option<u64>,
    gps_ok_us: Option<u64>,
    /// The previous GPS fix received (accepted or not): (pos, vel, time).
    gps_prev: Option<(Vec3, Vec3, u64)>,
}

impl SensorChecks {
    /// Every IMU sample: stuck or out-of-range readings.
    #[inline]
    pub fn imu(&mut self, t_us: u64, gyro: &Vec3, accel: &Vec3) {
        let over = |n: &mut u32, out: bool| {
            *n = if out { n.saturating_add(1) } else { 0 };
            *n >= IMU_RANGE_COUNT
        };
        let g_out = over(
            &mut self.gyro_over,
            gyro.norm_squared() > GYRO_RANGE_RAD_S * GYRO_RANGE_RAD_S,
        );
        if self.gyro.stuck(*gyro) || g_out {
            self.gyro_bad_us = Some(t_us);
        }
        let a_out = over(
            &mut self.accel_over,
            accel.norm_squared() > ACCEL_RANGE_M_S2 * ACCEL_RANGE_M_S2,
        );
        if self.accel.stuck(*accel) || a_out {
            self.accel_bad_us = Some(t_us);
        }
    }

    /// A fresh baro reading with its innovation `dz` [m] (None before the baro has a
    /// zero): fuse it?
    pub fn baro(&mut self, t_us: u64, alt_m: f64, dz: Option<f64>, gps_ok: bool) -> bool {
        let stuck = self.baro.stuck(alt_m);
        let gated = gps_ok && dz.is_some_and(|d| d.abs() > BARO_GATE_M);
        let ok = !stuck && !gated && alt_m.is_finite();
        if ok {
            self.baro_ok_us = Some(t_us);
        }
        ok
    }

    /// A fresh magnetometer reading (body FRD) with the attitude-rotated field `m_ned`,
    /// the reference `r_ned` and the heading innovation `sin_err`: fuse it?
    pub fn mag(
        &mut self,
        t_us: u64,
        m_frd: &Vec3,
        m_ned: &Vec3,
        r_ned: &Vec3,
        sin_err: f64,
    ) -> bool {
        let stuck = self.mag.stuck(*m_frd);
        let incl = (m_ned.z.clamp(-1.0, 1.0).asin() - r_ned.z.clamp(-1.0, 1.0).asin()).abs();
        let ok = !stuck && incl < MAG_GATE_RAD && sin_err.abs() < MAG_GATE_RAD.sin();
        if ok {
            self.mag_ok_us = Some(t_us);
        }
        ok
    }

    /// A GPS fix with its innovations against the estimate: fuse it (`Fuse`), reset the
    /// estimate to it (`Reset`: the position was lost and two consecutive fixes agree),
    /// or reject it.
    pub fn gps(&mut self, t_us: u64, pos: &Vec3, vel: &Vec3, dp: &Vec3, dv: &Vec3) -> GpsVerdict {
        let prev = self.gps_prev.replace((*pos, *vel, t_us));
        let stuck = prev.is_some_and(|(p, v, _)| p == *pos && v == *vel);
        if stuck {
            return GpsVerdict::Reject;
        }
        if self.gps_valid(t_us) {
            if dp.norm() <= GPS_POS_GATE_M && dv.norm() <= GPS_VEL_GATE_M_S {
                self.gps_ok_us = Some(t_us);
                return GpsVerdict::Fuse;
            }
            return GpsVerdict::Reject;
        }
        // Lost (or never had one): accept once two consecutive fixes are consistent.
        let consistent = prev.is_some_and(|(p, v, t0)| {
            let dt = t_us.saturating_sub(t0) as f64 * 1e-6;
            dt <= 1.0
                && (p + v * dt - pos).norm() <= GPS_POS_GATE_M
                && (v - vel).norm() <= GPS_VEL_GATE_M_S
        });
        if consistent || self.gps_ok_us.is_none() {
            self.gps_ok_us = Some(t_us);
            GpsVerdict::Reset
        } else {
            GpsVerdict::Reject
        }
    }

    /// A fix was accepted within the GPS timeout.
    #[inline]
    pub fn gps_valid(&self, t_us: u64) -> bool {
        self.gps_ok_us
            .is_some_and(|t| t_us.saturating_sub(t) <= GPS_TIMEOUT_US)
    }

    /// Health at `t_us`.
    pub fn health(&self, t_us: u64) -> SensorHealth {
        let recent =
            |t: Option<u64>, within: u64| t.is_some_and(|t| t_us.saturating_sub(t) <= within);
        SensorHealth {
            gyro: !recent(self.gyro_bad_us, IMU_HOLD_US),
            accel: !recent(self.accel_bad_us, IMU_HOLD_US),
            // Before the first reading there is nothing to judge (still initialising).
            mag: self.mag_ok_us.is_none() && self.mag.last.is_none()
                || recent(self.mag_ok_us, SLOW_SENSOR_TIMEOUT_US),
            baro: self.baro_ok_us.is_none() && self.baro.last.is_none()
                || recent(self.baro_ok_us, SLOW_SENSOR_TIMEOUT_US),
            gps: self.gps_valid(t_us),
        }
    }
}

/// What to do with a GPS fix.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GpsVerdict {
    Fuse,
    Reset,
    Reject,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stuck_and_out_of_range_imu() {
        let mut c = SensorChecks::default();
        let g = Vec3::new(0.01, 0.0, 0.0);
        let a = Vec3::new(0.0, 0.0, -9.8);
        for k in 0..5 {
            c.imu(k, &(g * k as f64), &(a + g * k as f64));
        }
        assert!(c.health(5).gyro && c.health(5).accel);
        for k in 5..20 {
            c.imu(k, &g, &(a + g * k as f64));
        }
        assert!(!c.health(20).gyro && c.health(20).accel);
        let hit = Vec3::new(500.0, 0.0, 0.0);
        c.imu(21, &(g * 2.0), &hit);
        assert!(c.health(21).accel, "one spike is an impact");
        c.imu(22, &(g * 3.0), &(hit * 1.1));
        c.imu(23, &(g * 4.0), &(hit * 1.2));
        assert!(!c.health(23).accel, "three in a row are garbage");
        assert!(c.health(23 + IMU_HOLD_US + 1).accel);
    }

    #[test]
    fn gps_gate_timeout_and_reset() {
        let mut c = SensorChecks::default();
        let z = Vec3::zeros();
        let p = |x: f64| Vec3::new(x, 0.0, 0.0);
        assert_eq!(c.gps(0, &p(0.0), &z, &z, &z), GpsVerdict::Reset);
        assert_eq!(c.gps(100_000, &p(0.01), &z, &p(0.01), &z), GpsVerdict::Fuse);
        assert_eq!(
            c.gps(200_000, &p(0.01), &z, &p(0.01), &z),
            GpsVerdict::Reject,
            "stuck"
        );
        assert_eq!(
            c.gps(300_000, &p(50.0), &z, &p(50.0), &z),
            GpsVerdict::Reject,
            "gate"
        );
        assert!(c.health(1_100_000).gps);
        assert!(!c.health(1_200_000).gps, "timed out");
        // Back after the timeout: the first fix alone does not reset, two consistent do.
        assert_eq!(
            c.gps(2_000_000, &p(3.0), &z, &p(30.0), &z),
            GpsVerdict::Reject
        );
        assert_eq!(
            c.gps(2_100_000, &p(3.01), &z, &p(30.0), &z),
            GpsVerdict::Reset
        );
        let mut c2 = c.clone();
        assert!(c2.health(2_100_000).gps);
        // Garbage: inconsistent consecutive fixes never reset.
        c2.gps_ok_us = Some(0);
        assert_eq!(
            c2.gps(3_500_000, &p(400.0), &z, &p(400.0), &z),
            GpsVerdict::Reject
        );
        assert_eq!(
            c2.gps(3_600_000, &p(-300.0), &z, &p(-300.0), &z),
            GpsVerdict::Reject
        );
    }
}
