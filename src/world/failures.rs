//! Injected failures of the simulated parts (MAVLink's FAILURE_UNIT × FAILURE_TYPE, as PX4
//! SITL's simulator modules apply them): a failed sensor stops reporting, repeats itself,
//! reports noise, a wrong value, slowly, late or now and then; a failed motor's ESC stops
//! driving it; a failed power monitor reports nothing. The autopilot is never told: it
//! finds out from what its sensors deliver, as PX4 does.
//!
//! [`SensorFaults`] sits inside [`super::sensors::Sensors`] (`None` while every sensor is
//! healthy, so the healthy step costs one predictable branch); [`WorldFailures`] holds
//! the rest (motors, battery monitor, the RC receiver and the telemetry radio).

use super::noise::Gaussian;
use super::sensors::{GpsSample, SensorSample};
use crate::{Quat, Vec3};
use std::collections::VecDeque;

/// A part of the vehicle that can fail (MAVLink FAILURE_UNIT).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureUnit {
    /// FAILURE_UNIT_SENSOR_GYRO (0).
    Gyro,
    /// FAILURE_UNIT_SENSOR_ACCEL (1).
    Accel,
    /// FAILURE_UNIT_SENSOR_MAG (2).
    Mag,
    /// FAILURE_UNIT_SENSOR_BARO (3).
    Baro,
    /// FAILURE_UNIT_SENSOR_GPS (4).
    Gps,
    /// FAILURE_UNIT_SYSTEM_BATTERY (100): the power monitor.
    Battery,
    /// FAILURE_UNIT_SYSTEM_MOTOR (101): one motor and its ESC.
    Motor,
    /// FAILURE_UNIT_SYSTEM_RC_SIGNAL (104): the RC receiver.
    RcSignal,
    /// FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL (105): the telemetry radio.
    MavlinkSignal,
}

/// How it fails (MAVLink FAILURE_TYPE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FailureType {
    /// FAILURE_TYPE_OK (0): working again.
    Ok,
    /// FAILURE_TYPE_OFF (1): no output at all.
    Off,
    /// FAILURE_TYPE_STUCK (2): repeats the last reading.
    Stuck,
    /// FAILURE_TYPE_GARBAGE (3): random readings.
    Garbage,
    /// FAILURE_TYPE_WRONG (4): a plausible but wrong (offset) reading.
    Wrong,
    /// FAILURE_TYPE_SLOW (5): a tenth of the rate.
    Slow,
    /// FAILURE_TYPE_DELAYED (6): readings arrive late.
    Delayed,
    /// FAILURE_TYPE_INTERMITTENT (7): readings dropped at random (half of them).
    Intermittent,
}

/// One failure injection (MAV_CMD_INJECT_FAILURE, already range-checked by the link).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FailureRequest {
    pub unit: FailureUnit,
    pub kind: FailureType,
    /// 0 = every instance, 1.. = that one (motors in the airframe's rotor numbering).
    pub instance: u8,
}

/// [µs] latency of a DELAYED GPS.
pub const GPS_DELAY_US: u64 = 500_000;
/// [m] offset (north) of a WRONG GPS position.
pub const GPS_WRONG_OFFSET_N_M: f64 = 50.0;
/// [m] σ of a GARBAGE GPS position and [m/s] of its velocity / 5.
pub const GPS_GARBAGE_SIGMA_M: f64 = 500.0;
/// [m] offset of a WRONG barometer (reads this much high).
pub const BARO_WRONG_OFFSET_M: f64 = 20.0;
/// [m] σ of a GARBAGE barometer.
pub const BARO_GARBAGE_SIGMA_M: f64 = 100.0;
/// [rad] rotation about body z of a WRONG magnetometer.
pub const MAG_WRONG_ROT_RAD: f64 = std::f64::consts::FRAC_PI_2;
/// [rad/s] bias of a WRONG gyro (body x).
pub const GYRO_WRONG_RAD_S: f64 = 0.3;
/// [rad/s] σ of a GARBAGE gyro (beyond any gyro's range).
pub const GYRO_GARBAGE_SIGMA_RAD_S: f64 = 100.0;
/// [m/s²] bias of a WRONG accelerometer (body x).
pub const ACCEL_WRONG_M_S2: f64 = 3.0;
/// [m/s²] σ of a GARBAGE accelerometer.
pub const ACCEL_GARBAGE_SIGMA_M_S2: f64 = 300.0;
/// SLOW: one reading of every this many.
pub const SLOW_DIVIDER: u32 = 10;

/// Does `kind` mean something for `unit` on this vehicle? (OK always does.)
pub fn supported(unit: FailureUnit, kind: FailureType) -> bool {
    use FailureType::*;
    use FailureUnit::*;
    match (unit, kind) {
        (_, Ok) => true,
        // One IMU, sampled every step: it cannot stop or slow down without the vehicle
        // losing its only rate sensor in a way the sample has no room to express.
        (Gyro | Accel, Stuck | Garbage | Wrong) => true,
        (Mag | Baro, Off | Stuck | Garbage | Wrong | Slow | Intermittent) => true,
        (Gps, _) => true,
        (Battery, Off) => true,
        (Motor, Off) => true,
        (RcSignal | MavlinkSignal, Off) => true,
        _ => false,
    }
}

/// Number of instances of `unit` (sensors and radios are single; `motors` motors).
pub fn instances(unit: FailureUnit, motors: usize) -> usize {
    match unit {
        FailureUnit::Motor => motors,
        _ => 1,
    }
}

/// Failure state of one sensor with the values a STUCK one repeats.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot<T> {
    kind: FailureType,
    held: Option<T>,
    count: u32,
}

impl<T: Copy> Slot<T> {
    fn new() -> Self {
        Self {
            kind: FailureType::Ok,
            held: None,
            count: 0,
        }
    }

    fn set(&mut self, kind: FailureType) {
        *self = Self {
            kind,
            held: None,
            count: 0,
        };
    }

    /// The STUCK value: the first reading after the injection, then that one forever.
    fn stuck(&mut self, v: T) -> T {
        *self.held.get_or_insert(v)
    }

    /// SLOW: true for one reading in `SLOW_DIVIDER`.
    fn slow_pass(&mut self) -> bool {
        self.count += 1;
        self.count % SLOW_DIVIDER == 1
    }
}

/// Sensor failures in effect (a healthy suite has none: `Sensors` keeps `None`).
#[derive(Clone, Debug)]
pub struct SensorFaults {
    rng: Gaussian,
    gyro: Slot<Vec3>,
    accel: Slot<Vec3>,
    mag: Slot<Vec3>,
    baro: Slot<f64>,
    gps: Slot<GpsSample>,
    /// DELAYED GPS: (due time [µs], sample) in order.
    gps_queue: VecDeque<(u64, GpsSample)>,
    /// Last baro / mag value delivered (held while OFF, SLOW or INTERMITTENT).
    baro_out: Option<f64>,
    mag_out: Option<Vec3>,
}

impl SensorFaults {
    /// No failure yet; GARBAGE and INTERMITTENT draw from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: Gaussian::new(seed ^ 0xfa11_u64),
            gyro: Slot::new(),
            accel: Slot::new(),
            mag: Slot::new(),
            baro: Slot::new(),
            gps: Slot::new(),
            gps_queue: VecDeque::new(),
            baro_out: None,
            mag_out: None,
        }
    }

    /// Set the failure of a sensor `unit` (non-sensor units are ignored).
    pub fn set(&mut self, unit: FailureUnit, kind: FailureType) {
        match unit {
            FailureUnit::Gyro => self.gyro.set(kind),
            FailureUnit::Accel => self.accel.set(kind),
            FailureUnit::Mag => self.mag.set(kind),
            FailureUnit::Baro => self.baro.set(kind),
            FailureUnit::Gps => {
                self.gps.set(kind);
                self.gps_queue.clear();
            }
            _ => {}
        }
    }

    /// True while any sensor is failed.
    pub fn any(&self) -> bool {
        [
            self.gyro.kind,
            self.accel.kind,
            self.mag.kind,
            self.baro.kind,
            self.gps.kind,
        ]
        .iter()
        .any(|k| *k != FailureType::Ok)
    }

    fn coin(&mut self) -> bool {
        self.rng.sample() > 0.0
    }

    /// Turn the healthy sample `s` into what the failed sensors deliver.
    pub fn apply(&mut self, s: &mut SensorSample) {
        use FailureType::*;
        let t = s.time_us;
        // IMU.
        match self.gyro.kind {
            Stuck => s.gyro_frd_rad_s = self.gyro.stuck(s.gyro_frd_rad_s),
            Garbage => s.gyro_frd_rad_s = self.n3(GYRO_GARBAGE_SIGMA_RAD_S),
            Wrong => s.gyro_frd_rad_s.x += GYRO_WRONG_RAD_S,
            _ => {}
        }
        match self.accel.kind {
            Stuck => s.accel_frd_m_s2 = self.accel.stuck(s.accel_frd_m_s2),
            Garbage => s.accel_frd_m_s2 = self.n3(ACCEL_GARBAGE_SIGMA_M_S2),
            Wrong => s.accel_frd_m_s2.x += ACCEL_WRONG_M_S2,
            _ => {}
        }
        // Barometer.
        if s.baro_fresh {
            let deliver = match self.baro.kind {
                Ok => Some(s.baro_alt_m),
                Off => None,
                Stuck => Some(self.baro.stuck(s.baro_alt_m)),
                Garbage => Some(self.rng.sample() * BARO_GARBAGE_SIGMA_M),
                Wrong => Some(s.baro_alt_m + BARO_WRONG_OFFSET_M),
                Slow => self.baro.slow_pass().then_some(s.baro_alt_m),
                _ => self.coin().then_some(s.baro_alt_m),
            };
            if let Some(v) = deliver {
                self.baro_out = Some(v);
            }
            s.baro_fresh = deliver.is_some();
        }
        if let Some(v) = self.baro_out.filter(|_| self.baro.kind != Ok) {
            s.baro_alt_m = v;
        }
        // Magnetometer.
        if s.mag_fresh {
            let deliver = match self.mag.kind {
                Ok => Some(s.mag_frd),
                Off => None,
                Stuck => Some(self.mag.stuck(s.mag_frd)),
                Garbage => Some(self.n3(1.0).try_normalize(1e-9).unwrap_or_else(Vec3::x)),
                Wrong => Some(Quat::from_euler_angles(0.0, 0.0, MAG_WRONG_ROT_RAD) * s.mag_frd),
                Slow => self.mag.slow_pass().then_some(s.mag_frd),
                _ => self.coin().then_some(s.mag_frd),
            };
            if let Some(v) = deliver {
                self.mag_out = Some(v);
            }
            s.mag_fresh = deliver.is_some();
        }
        if let Some(v) = self.mag_out.filter(|_| self.mag.kind != Ok) {
            s.mag_frd = v;
        }
        // GPS.
        if self.gps.kind == Delayed {
            if let Some(g) = s.gps.take() {
                self.gps_queue.push_back((t + GPS_DELAY_US, g));
            }
            if self.gps_queue.front().is_some_and(|(due, _)| *due <= t) {
                s.gps = self.gps_queue.pop_front().map(|(_, g)| g);
            }
            return;
        }
        if let Some(g) = s.gps.as_mut() {
            let keep = match self.gps.kind {
                Off => false,
                Stuck => {
                    *g = self.gps.stuck(*g);
                    true
                }
                Garbage => {
                    g.pos_ned_m = self.n3(GPS_GARBAGE_SIGMA_M);
                    g.vel_ned_m_s = self.n3(GPS_GARBAGE_SIGMA_M / 5.0);
                    true
                }
                Wrong => {
                    g.pos_ned_m.x += GPS_WRONG_OFFSET_N_M;
                    true
                }
                Slow => self.gps.slow_pass(),
                Intermittent => self.coin(),
                Ok | Delayed => true,
            };
            if !keep {
                s.gps = None;
            }
        }
    }

    fn n3(&mut self, sigma: f64) -> Vec3 {
        Vec3::new(self.rng.sample(), self.rng.sample(), self.rng.sample()) * sigma
    }
}

/// Failures outside the sensor suite: motors (ESCs), the power monitor and the radios.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WorldFailures {
    /// Motor i's ESC has stopped (FAILURE_TYPE_OFF).
    pub motor_off: [bool; 4],
    /// The power monitor reports nothing (no voltage, no current).
    pub battery_off: bool,
    /// The RC receiver delivers no input (MANUAL_CONTROL / RC override dropped).
    pub rc_off: bool,
    /// The telemetry radio carries nothing.
    pub mavlink_off: bool,
}

impl WorldFailures {
    /// Any motor failed?
    #[inline]
    pub fn any_motor(&self) -> bool {
        self.motor_off.iter().any(|m| *m)
    }

    /// The commands the ESCs actually carry out: a stopped ESC drives its motor with 0.
    pub fn esc_commands(&self, cmd: &[f64; 4]) -> [f64; 4] {
        let mut out = *cmd;
        for (o, off) in out.iter_mut().zip(self.motor_off) {
            if off {
                *o = 0.0;
            }
        }
        out
    }

    /// Apply a non-sensor request (sensor units are ignored here).
    pub fn set(&mut self, r: &FailureRequest) {
        let failed = r.kind != FailureType::Ok;
        match r.unit {
            FailureUnit::Motor => {
                for (i, m) in self.motor_off.iter_mut().enumerate() {
                    if r.instance == 0 || usize::from(r.instance) == i + 1 {
                        *m = failed;
                    }
                }
            }
            FailureUnit::Battery => self.battery_off = failed,
            FailureUnit::RcSignal => self.rc_off = failed,
            FailureUnit::MavlinkSignal => self.mavlink_off = failed,
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::sensors::{SensorConfig, Sensors};
    use crate::world::{Airframe, Plant, PlantConfig};

    fn run(unit: FailureUnit, kind: FailureType, steps: u64) -> Vec<SensorSample> {
        let p = Plant::new(&Airframe::x650(), PlantConfig::default());
        let mut s = Sensors::new(SensorConfig::default(), 1);
        for k in 0..1000 {
            s.sample(&p, k * 1000);
        }
        s.inject(unit, kind);
        (1000..1000 + steps)
            .map(|k| s.sample(&p, k * 1000))
            .collect()
    }

    #[test]
    fn gps_off_gives_no_fixes_and_ok_restores_them() {
        let x = run(FailureUnit::Gps, FailureType::Off, 2000);
        assert!(x.iter().all(|s| s.gps.is_none()));
        let p = Plant::new(&Airframe::x650(), PlantConfig::default());
        let mut s = Sensors::new(SensorConfig::default(), 1);
        s.inject(FailureUnit::Gps, FailureType::Off);
        s.inject(FailureUnit::Gps, FailureType::Ok);
        assert!(!s.has_faults(), "restored suite costs nothing extra");
        let n = (0..2000)
            .filter(|k| s.sample(&p, k * 1000).gps.is_some())
            .count();
        assert_eq!(n, 20);
    }

    #[test]
    fn gps_stuck_slow_delayed_intermittent() {
        let x = run(FailureUnit::Gps, FailureType::Stuck, 1000);
        let fixes: Vec<_> = x.iter().filter_map(|s| s.gps).collect();
        assert_eq!(fixes.len(), 10);
        assert!(fixes.iter().all(|g| *g == fixes[0]));
        let slow = run(FailureUnit::Gps, FailureType::Slow, 3000);
        assert_eq!(slow.iter().filter(|s| s.gps.is_some()).count(), 3);
        let d = run(FailureUnit::Gps, FailureType::Delayed, 1000);
        let first = d.iter().position(|s| s.gps.is_some()).unwrap();
        assert!(first as u64 >= GPS_DELAY_US / 1000 - 1, "{first}");
        let i = run(FailureUnit::Gps, FailureType::Intermittent, 10_000);
        let n = i.iter().filter(|s| s.gps.is_some()).count();
        assert!((25..=75).contains(&n), "{n} of 100");
        let w = run(FailureUnit::Gps, FailureType::Wrong, 200);
        let g = w.iter().find_map(|s| s.gps).unwrap();
        assert!((g.pos_ned_m.x - GPS_WRONG_OFFSET_N_M).abs() < 1.0);
    }

    #[test]
    fn baro_and_mag_off_and_stuck() {
        let x = run(FailureUnit::Baro, FailureType::Off, 500);
        assert!(x.iter().all(|s| !s.baro_fresh));
        let x = run(FailureUnit::Baro, FailureType::Stuck, 500);
        let v: Vec<_> = x
            .iter()
            .filter(|s| s.baro_fresh)
            .map(|s| s.baro_alt_m)
            .collect();
        assert_eq!(v.len(), 25);
        assert!(v.iter().all(|a| *a == v[0]));
        let x = run(FailureUnit::Mag, FailureType::Off, 500);
        assert!(x.iter().all(|s| !s.mag_fresh));
        let x = run(FailureUnit::Mag, FailureType::Wrong, 100);
        let m = x.iter().find(|s| s.mag_fresh).unwrap().mag_frd;
        assert!(m.x.abs() < 0.1, "the field turned by 90°: {m:?}");
    }

    #[test]
    fn imu_stuck_and_garbage() {
        let x = run(FailureUnit::Gyro, FailureType::Stuck, 10);
        assert!(x.iter().all(|s| s.gyro_frd_rad_s == x[0].gyro_frd_rad_s));
        let x = run(FailureUnit::Accel, FailureType::Garbage, 10);
        assert!(x.iter().any(|s| s.accel_frd_m_s2.norm() > 30.0));
    }

    #[test]
    fn motor_off_stops_that_esc_only() {
        let mut w = WorldFailures::default();
        w.set(&FailureRequest {
            unit: FailureUnit::Motor,
            kind: FailureType::Off,
            instance: 2,
        });
        assert_eq!(w.esc_commands(&[0.5; 4]), [0.5, 0.0, 0.5, 0.5]);
        w.set(&FailureRequest {
            unit: FailureUnit::Motor,
            kind: FailureType::Ok,
            instance: 0,
        });
        assert!(!w.any_motor());
    }

    #[test]
    fn support_table() {
        assert!(supported(FailureUnit::Gps, FailureType::Delayed));
        assert!(!supported(FailureUnit::Motor, FailureType::Garbage));
        assert!(!supported(FailureUnit::Gyro, FailureType::Off));
        assert!(supported(FailureUnit::Motor, FailureType::Ok));
        assert_eq!(instances(FailureUnit::Motor, 4), 4);
        assert_eq!(instances(FailureUnit::Baro, 4), 1);
    }
}
