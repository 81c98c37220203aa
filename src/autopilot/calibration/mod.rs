//! Sensor calibration (MAV_CMD_PREFLIGHT_CALIBRATION) the way PX4's commander runs it:
//! gyro, accelerometer, magnetometer and level horizon, on simulated time over the raw
//! sensor samples the autopilot receives, with PX4's `[cal]` STATUSTEXT protocol
//! (`calibration_messages.h`) that QGroundControl and MAVSDK's calibration plugin parse.
//!
//! * Gyro (PX4 `gyro_calibration.cpp`): average 250 samples (one per 4 ms tick = 1 s),
//!   progress every 10 %; motion check: the median of the last 9 samples must be within
//!   0.6 °/s of the mean on every axis, else "motion, retrying.." (at most 20 tries).
//!   Stores `CAL_GYRO0_XOFF/YOFF/ZOFF` [rad/s].
//! * Level horizon (PX4 `level_calibration.cpp`): 0.5 s windows of the estimated roll and
//!   pitch until one has a spread < 0.5° (at most 50); refused above 0.8 rad; adds the
//!   mean to `SENS_BOARD_X_OFF` / `SENS_BOARD_Y_OFF` [deg].
//! * Accelerometer and magnetometer (PX4 `calibration_routines.cpp`
//!   `calibrate_from_orientation`): six sides, each detected from the accelerometer once
//!   the vehicle has rested 1.3 s. A side already done counts a failure; more than 4 →
//!   "calibration failed: timeout: no motion". A magnetometer side also needs one full
//!   turn of the vehicle within 20 s. Nobody can turn a SITL vehicle, so a still vehicle
//!   completes the "down" side and then reports what it waits for until it times out or
//!   is cancelled — never a fake success.
//!
//! Offsets apply to later samples through [`SensorCorrection`] (raw − offset, then the
//! board rotation), only when some offset is non-zero.

use crate::autopilot::command::CommandResult;
use crate::autopilot::params::{ParamDef, ParamKind, ParamStore};
use crate::world::sensors::SensorSample;
use crate::{Mat3, Quat, Vec3};

mod orientation;
#[cfg(test)]
use orientation::G;
use orientation::{orient_tick, word, Phase};

/// Which calibration a command asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationRequest {
    Gyro,
    Accel,
    Mag,
    Level,
    /// All params zero: cancel the running calibration.
    Cancel,
}

/// PX4 SITL's simulated IMU / magnetometer device ids (`CAL_*_ID`).
pub const GYRO_DEVICE_ID: f64 = 1_310_988.0;
pub const ACCEL_DEVICE_ID: f64 = 1_310_988.0;
pub const MAG_DEVICE_ID: f64 = 197_388.0;

const fn p(
    name: &'static str,
    kind: ParamKind,
    default: f64,
    unit: &'static str,
    d: &'static str,
) -> ParamDef {
    let (min, max) = match kind {
        ParamKind::Int => (0.0, 2_147_483_647.0),
        ParamKind::Float => (-1000.0, 1000.0),
    };
    ParamDef {
        name,
        kind,
        default,
        min,
        max,
        unit,
        description: d,
    }
}

/// Calibration parameters (PX4 names; device ids are PX4 SITL's).
pub const PARAMS: &[ParamDef] = &[
    p(
        "CAL_GYRO0_ID",
        ParamKind::Int,
        GYRO_DEVICE_ID,
        "",
        "Gyro 0 device id (0 = uncalibrated)",
    ),
    p(
        "CAL_GYRO0_XOFF",
        ParamKind::Float,
        0.0,
        "rad/s",
        "Gyro 0 X-axis offset",
    ),
    p(
        "CAL_GYRO0_YOFF",
        ParamKind::Float,
        0.0,
        "rad/s",
        "Gyro 0 Y-axis offset",
    ),
    p(
        "CAL_GYRO0_ZOFF",
        ParamKind::Float,
        0.0,
        "rad/s",
        "Gyro 0 Z-axis offset",
    ),
    p(
        "CAL_ACC0_ID",
        ParamKind::Int,
        ACCEL_DEVICE_ID,
        "",
        "Accelerometer 0 device id",
    ),
    p(
        "CAL_ACC0_XOFF",
        ParamKind::Float,
        0.0,
        "m/s^2",
        "Accelerometer 0 X-axis offset",
    ),
    p(
        "CAL_ACC0_YOFF",
        ParamKind::Float,
        0.0,
        "m/s^2",
        "Accelerometer 0 Y-axis offset",
    ),
    p(
        "CAL_ACC0_ZOFF",
        ParamKind::Float,
        0.0,
        "m/s^2",
        "Accelerometer 0 Z-axis offset",
    ),
    p(
        "CAL_MAG0_ID",
        ParamKind::Int,
        MAG_DEVICE_ID,
        "",
        "Magnetometer 0 device id",
    ),
    p(
        "CAL_MAG0_XOFF",
        ParamKind::Float,
        0.0,
        "gauss",
        "Magnetometer 0 X-axis offset",
    ),
    p(
        "CAL_MAG0_YOFF",
        ParamKind::Float,
        0.0,
        "gauss",
        "Magnetometer 0 Y-axis offset",
    ),
    p(
        "CAL_MAG0_ZOFF",
        ParamKind::Float,
        0.0,
        "gauss",
        "Magnetometer 0 Z-axis offset",
    ),
    p(
        "SENS_BOARD_X_OFF",
        ParamKind::Float,
        0.0,
        "deg",
        "Board rotation roll offset (level horizon)",
    ),
    p(
        "SENS_BOARD_Y_OFF",
        ParamKind::Float,
        0.0,
        "deg",
        "Board rotation pitch offset (level horizon)",
    ),
    p(
        "SENS_BOARD_Z_OFF",
        ParamKind::Float,
        0.0,
        "deg",
        "Board rotation yaw offset",
    ),
];

/// Offsets and board rotation applied to raw samples before the estimator (PX4
/// `sensors` module: corrected = R_board · (raw − offset)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorCorrection {
    gyro_off: Vec3,
    accel_off: Vec3,
    mag_off: Vec3,
    board: Mat3,
    identity: bool,
}

impl SensorCorrection {
    /// Read from the parameter store.
    pub fn from_store(ps: &ParamStore) -> Self {
        let v = |a: &str, b: &str, c: &str| Vec3::new(ps.get(a), ps.get(b), ps.get(c));
        let gyro_off = v("CAL_GYRO0_XOFF", "CAL_GYRO0_YOFF", "CAL_GYRO0_ZOFF");
        let accel_off = v("CAL_ACC0_XOFF", "CAL_ACC0_YOFF", "CAL_ACC0_ZOFF");
        let mag_off = v("CAL_MAG0_XOFF", "CAL_MAG0_YOFF", "CAL_MAG0_ZOFF");
        let e = v("SENS_BOARD_X_OFF", "SENS_BOARD_Y_OFF", "SENS_BOARD_Z_OFF").map(f64::to_radians);
        let board = *nalgebra::Rotation3::from_euler_angles(e.x, e.y, e.z).matrix();
        let identity = gyro_off == Vec3::zeros()
            && accel_off == Vec3::zeros()
            && mag_off == Vec3::zeros()
            && e == Vec3::zeros();
        Self {
            gyro_off,
            accel_off,
            mag_off,
            board,
            identity,
        }
    }

    /// The corrected sample, or `None` when nothing is to be corrected.
    #[inline]
    pub fn apply(&self, s: &SensorSample) -> Option<SensorSample> {
        if self.identity {
            return None;
        }
        let mut c = *s;
        c.gyro_frd_rad_s = self.board * (s.gyro_frd_rad_s - self.gyro_off);
        c.accel_frd_m_s2 = self.board * (s.accel_frd_m_s2 - self.accel_off);
        c.mag_frd = self.board * (s.mag_frd - self.mag_off);
        Some(c)
    }
}

/// A STATUSTEXT to send and a parameter to store, produced by [`Calibration::update`].
#[derive(Debug, Default, PartialEq)]
pub struct CalOutput {
    /// (MAV_SEVERITY, text)
    pub texts: Vec<(u8, String)>,
    /// (name, value) to write to the parameter store.
    pub params: Vec<(&'static str, f64)>,
}

const INFO: u8 = 6;
const CRITICAL: u8 = 2;
/// Sampling period of every calibration [µs].
const TICK_US: u64 = 4_000;
const GYRO_COUNT: usize = 250;
const GYRO_MAX_TRIES: u32 = 20;
const LEVEL_WINDOW_US: u64 = 500_000;
const LEVEL_MAX_TRIES: u32 = 50;
#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // one per autopilot, only while calibrating
enum State {
    Idle,
    Gyro {
        tries: u32,
        sum: Vec3,
        n: usize,
        last: Vec<Vec3>,
    },
    Level {
        /// SENS_BOARD_X_OFF / Y_OFF at the start [deg] (the result is added to them).
        base_deg: (f64, f64),
        tries: u32,
        since_us: u64,
        sum: (f64, f64),
        n: usize,
        min: (f64, f64),
        max: (f64, f64),
        reported: i64,
    },
    Orient {
        mag: bool,
        phase: Phase,
        done: [Option<Vec3>; 6],
        failures: u32,
        sum: Vec3,
        mag_sum: Vec3,
        mag_n: usize,
    },
}

/// The calibration worker of one autopilot.
#[derive(Clone, Debug)]
pub struct Calibration {
    state: State,
    next_us: u64,
}

impl Default for Calibration {
    fn default() -> Self {
        Self {
            state: State::Idle,
            next_us: 0,
        }
    }
}

impl Calibration {
    /// True while a calibration runs (the autopilot then calls [`Self::update`]).
    #[inline]
    pub fn active(&self) -> bool {
        self.state != State::Idle
    }

    /// Start (or cancel) a calibration at `now_us`. PX4: refused (TEMPORARILY_REJECTED)
    /// while armed or while another calibration runs; a cancel with nothing running is
    /// accepted and does nothing (MAVSDK sends its cancel twice).
    pub fn start(
        &mut self,
        req: CalibrationRequest,
        armed: bool,
        params: &ParamStore,
        now_us: u64,
        out: &mut CalOutput,
    ) -> CommandResult {
        if req == CalibrationRequest::Cancel {
            if self.active() {
                self.state = State::Idle;
                out.texts
                    .push((CRITICAL, "[cal] calibration cancelled".into()));
            }
            return CommandResult::Accepted;
        }
        if armed {
            return CommandResult::TemporarilyRejected("Calibration denied: vehicle armed".into());
        }
        if self.active() {
            return CommandResult::TemporarilyRejected(
                "Calibration denied: a calibration is already running".into(),
            );
        }
        let (name, state) = match req {
            CalibrationRequest::Gyro => (
                "gyro",
                State::Gyro {
                    tries: 0,
                    sum: Vec3::zeros(),
                    n: 0,
                    last: Vec::with_capacity(9),
                },
            ),
            CalibrationRequest::Level => (
                "level",
                State::Level {
                    base_deg: (
                        params.get("SENS_BOARD_X_OFF"),
                        params.get("SENS_BOARD_Y_OFF"),
                    ),
                    tries: 0,
                    since_us: now_us,
                    sum: (0.0, 0.0),
                    n: 0,
                    min: (f64::MAX, f64::MAX),
                    max: (f64::MIN, f64::MIN),
                    reported: -100,
                },
            ),
            CalibrationRequest::Accel | CalibrationRequest::Mag => {
                let mag = req == CalibrationRequest::Mag;
                (
                    word(mag),
                    State::Orient {
                        mag,
                        phase: Phase::Prompt,
                        done: [None; 6],
                        failures: 0,
                        sum: Vec3::zeros(),
                        mag_sum: Vec3::zeros(),
                        mag_n: 0,
                    },
                )
            }
            CalibrationRequest::Cancel => unreachable!("handled above"),
        };
        out.texts
            .push((INFO, format!("[cal] calibration started: 2 {name}")));
        self.state = state;
        self.next_us = now_us;
        CommandResult::Accepted
    }

    /// One tick: `raw` is the uncorrected sensor sample, `att` the estimated attitude.
    /// Runs every [`TICK_US`]; cheap otherwise.
    pub fn update(&mut self, raw: &SensorSample, att: &Quat, now_us: u64, out: &mut CalOutput) {
        if now_us < self.next_us {
            return;
        }
        self.next_us = now_us + TICK_US;
        let finished = match &mut self.state {
            State::Idle => false,
            State::Gyro {
                tries,
                sum,
                n,
                last,
            } => gyro_tick(raw, tries, sum, n, last, out),
            State::Level {
                base_deg,
                tries,
                since_us,
                sum,
                n,
                min,
                max,
                reported,
            } => {
                let (roll, pitch, _) = att.euler_angles();
                *sum = (sum.0 + roll, sum.1 + pitch);
                *n += 1;
                *min = (min.0.min(roll), min.1.min(pitch));
                *max = (max.0.max(roll), max.1.max(pitch));
                let progress = ((now_us - *since_us) * 100 / LEVEL_WINDOW_US) as i64;
                if progress >= *reported + 20 && progress < 100 {
                    *reported = progress;
                    out.texts
                        .push((INFO, format!("[cal] progress <{progress}>")));
                }
                if now_us - *since_us < LEVEL_WINDOW_US {
                    false
                } else {
                    level_window_end(
                        *base_deg, tries, since_us, sum, n, min, max, reported, now_us, out,
                    )
                }
            }
            State::Orient {
                mag,
                phase,
                done,
                failures,
                sum,
                mag_sum,
                mag_n,
            } => orient_tick(
                raw,
                *mag,
                phase,
                done,
                failures,
                sum,
                (mag_sum, mag_n),
                now_us,
                out,
            ),
        };
        if finished {
            self.state = State::Idle;
        }
    }
}

fn gyro_tick(
    raw: &SensorSample,
    tries: &mut u32,
    sum: &mut Vec3,
    n: &mut usize,
    last: &mut Vec<Vec3>,
    out: &mut CalOutput,
) -> bool {
    let w = raw.gyro_frd_rad_s;
    if !w.iter().all(|x| x.is_finite()) {
        out.texts
            .push((CRITICAL, "[cal] calibration failed: reading sensor".into()));
        return true;
    }
    *sum += w;
    *n += 1;
    if last.len() == 9 {
        last.remove(0);
    }
    last.push(w);
    if (*n).is_multiple_of(GYRO_COUNT / 10) {
        out.texts
            .push((INFO, format!("[cal] progress <{}>", *n * 100 / GYRO_COUNT)));
    }
    if *n < GYRO_COUNT {
        return false;
    }
    let mean = *sum / *n as f64;
    let median = |axis: usize| {
        let mut v: Vec<f64> = last.iter().map(|s| s[axis]).collect();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let max_off = 0.6f64.to_radians();
    let still = (0..3).all(|a| (median(a) - mean[a]).abs() <= max_off);
    if still {
        out.params.push(("CAL_GYRO0_XOFF", mean.x));
        out.params.push(("CAL_GYRO0_YOFF", mean.y));
        out.params.push(("CAL_GYRO0_ZOFF", mean.z));
        out.params.push(("CAL_GYRO0_ID", GYRO_DEVICE_ID));
        out.texts
            .push((INFO, "[cal] calibration done: gyro".into()));
        return true;
    }
    *tries += 1;
    out.texts
        .push((CRITICAL, "[cal] motion, retrying..".into()));
    if *tries >= GYRO_MAX_TRIES {
        out.texts
            .push((CRITICAL, "[cal] ERROR: Motion during calibration".into()));
        out.texts
            .push((CRITICAL, "[cal] calibration failed: gyro".into()));
        return true;
    }
    *sum = Vec3::zeros();
    *n = 0;
    last.clear();
    false
}

#[allow(clippy::too_many_arguments)]
fn level_window_end(
    base_deg: (f64, f64),
    tries: &mut u32,
    since_us: &mut u64,
    sum: &mut (f64, f64),
    n: &mut usize,
    min: &mut (f64, f64),
    max: &mut (f64, f64),
    reported: &mut i64,
    now_us: u64,
    out: &mut CalOutput,
) -> bool {
    let spread = 0.5f64.to_radians();
    let moved = max.0 - min.0 >= spread || max.1 - min.1 >= spread;
    *tries += 1;
    if moved && *tries < LEVEL_MAX_TRIES {
        *since_us = now_us;
        *sum = (0.0, 0.0);
        *n = 0;
        *min = (f64::MAX, f64::MAX);
        *max = (f64::MIN, f64::MIN);
        *reported = -100;
        return false;
    }
    out.texts.push((INFO, "[cal] progress <100>".into()));
    let (roll, pitch) = (sum.0 / *n as f64, sum.1 / *n as f64);
    let fail = if moved {
        Some("[cal] motion during calibration")
    } else if roll.abs() > 0.8 {
        Some("[cal] excess roll angle")
    } else if pitch.abs() > 0.8 {
        Some("[cal] excess pitch angle")
    } else {
        None
    };
    match fail {
        Some(why) => {
            out.texts.push((CRITICAL, why.into()));
            out.texts
                .push((CRITICAL, "[cal] calibration failed: level".into()));
        }
        None => {
            // PX4 adds the mean to the current offsets.
            out.params
                .push(("SENS_BOARD_X_OFF", base_deg.0 + roll.to_degrees()));
            out.params
                .push(("SENS_BOARD_Y_OFF", base_deg.1 + pitch.to_degrees()));
            out.texts
                .push((INFO, "[cal] calibration done: level".into()));
        }
    }
    true
}

#[cfg(test)]
mod tests;
