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
/// Rest time before a side is detected [µs] (PX4 `detect_orientation`).
const STILL_US: u64 = 1_300_000;
const SIDE_SAMPLES: usize = 250;
const MAG_SIDE_US: u64 = 20_000_000;
const G: f64 = 9.80665;
/// Side names in PX4's order (`detect_orientation_str`).
const SIDES: [&str; 6] = ["back", "front", "left", "right", "up", "down"];

#[derive(Clone, Debug, PartialEq)]
enum Phase {
    /// Announce the pending sides, then wait for rest.
    Prompt,
    /// At rest since (µs), "detected rest position" sent?
    Still(Option<u64>, bool),
    /// Collecting side `usize`: sample count, started at (µs), turn [rad].
    Side(usize, usize, u64, f64),
}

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

fn word(mag: bool) -> &'static str {
    if mag {
        "mag"
    } else {
        "accel"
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

/// Which side the vehicle rests on, from the specific force (PX4 `detect_orientation`:
/// within 5 m/s² of ±g on one axis).
fn side_of(f: &Vec3) -> Option<usize> {
    let near = |v: f64, target: f64| (v - target).abs() < 5.0;
    let (x, y, z) = (f.x, f.y, f.z);
    let others_small = |a: f64, b: f64| a.abs() < 5.0 && b.abs() < 5.0;
    if near(x, G) && others_small(y, z) {
        Some(0) // back: tail down
    } else if near(x, -G) && others_small(y, z) {
        Some(1) // front: nose down
    } else if near(y, G) && others_small(x, z) {
        Some(2)
    } else if near(y, -G) && others_small(x, z) {
        Some(3)
    } else if near(z, G) && others_small(x, y) {
        Some(4) // up: upside down
    } else if near(z, -G) && others_small(x, y) {
        Some(5) // down: right side up
    } else {
        None
    }
}

#[allow(clippy::too_many_arguments)]
fn orient_tick(
    raw: &SensorSample,
    mag: bool,
    phase: &mut Phase,
    done: &mut [Option<Vec3>; 6],
    failures: &mut u32,
    sum: &mut Vec3,
    mag_acc: (&mut Vec3, &mut usize),
    now_us: u64,
    out: &mut CalOutput,
) -> bool {
    let f = raw.accel_frd_m_s2;
    let at_rest = raw.gyro_frd_rad_s.norm() < 0.1 && (f.norm() - G).abs() < 1.0;
    match phase {
        Phase::Prompt => {
            if *failures > 4 {
                out.texts.push((
                    CRITICAL,
                    "[cal] calibration failed: timeout: no motion".into(),
                ));
                return true;
            }
            let pending: String = (0..6)
                .filter(|&i| done[i].is_none())
                .map(|i| format!(" {}", SIDES[i]))
                .collect();
            out.texts.push((INFO, format!("[cal] pending:{pending}")));
            out.texts
                .push((INFO, "[cal] hold vehicle still on a pending side".into()));
            *phase = Phase::Still(None, false);
        }
        Phase::Still(since, told) => {
            if !at_rest {
                *since = None;
                return false;
            }
            let t0 = *since.get_or_insert(now_us);
            if !*told && now_us - t0 >= STILL_US / 2 {
                *told = true;
                out.texts
                    .push((INFO, "[cal] detected rest position, hold still...".into()));
            }
            if now_us - t0 < STILL_US {
                return false;
            }
            match side_of(&f) {
                None => {
                    *failures += 1;
                    out.texts
                        .push((INFO, "[cal] detected motion, hold still...".into()));
                    *phase = Phase::Prompt;
                }
                Some(s) if done[s].is_some() => {
                    *failures += 1;
                    out.texts
                        .push((INFO, format!("[cal] {} side already completed", SIDES[s])));
                    *phase = Phase::Prompt;
                }
                Some(s) => {
                    *failures = 0;
                    out.texts
                        .push((INFO, format!("[cal] {} orientation detected", SIDES[s])));
                    if mag {
                        out.texts.push((INFO, "[cal] Rotate vehicle".into()));
                    }
                    *sum = Vec3::zeros();
                    *phase = Phase::Side(s, 0, now_us, 0.0);
                }
            }
        }
        Phase::Side(s, n, t0, turn) => {
            let s = *s;
            *n += 1;
            *sum += if mag { raw.mag_frd } else { f };
            *turn += raw.gyro_frd_rad_s.norm() * TICK_US as f64 * 1e-6;
            if mag {
                *mag_acc.0 += raw.mag_frd;
                *mag_acc.1 += 1;
            }
            let enough = if mag {
                *turn >= std::f64::consts::TAU
            } else {
                *n >= SIDE_SAMPLES
            };
            if (*n).is_multiple_of(SIDE_SAMPLES / 2) && !mag {
                out.texts.push((
                    INFO,
                    format!(
                        "[cal] {} side calibration: progress <{}>",
                        SIDES[s],
                        *n * 100 / SIDE_SAMPLES
                    ),
                ));
            }
            if mag && !enough && now_us - *t0 >= MAG_SIDE_US {
                out.texts.push((
                    CRITICAL,
                    "[cal] calibration failed: timeout: no motion".into(),
                ));
                return true;
            }
            if !enough {
                return false;
            }
            let mean = *sum / *n as f64;
            done[s] = Some(mean);
            if !mag {
                out.texts.push((
                    INFO,
                    format!(
                        "[cal] {} side result: [{:.4} {:.4} {:.4}]",
                        SIDES[s], mean.x, mean.y, mean.z
                    ),
                ));
            }
            let count = done.iter().filter(|d| d.is_some()).count();
            out.texts
                .push((INFO, format!("[cal] progress <{}>", count * 100 / 6)));
            out.texts.push((
                INFO,
                format!("[cal] {} side done, rotate to a different side", SIDES[s]),
            ));
            if count == 6 {
                finish_orient(mag, done, mag_acc, out);
                return true;
            }
            *phase = Phase::Prompt;
        }
    }
    false
}

/// All six sides collected: accelerometer offsets are the midpoints of opposite sides'
/// readings on each axis; magnetometer offsets the mean of all readings (hard iron).
fn finish_orient(
    mag: bool,
    done: &[Option<Vec3>; 6],
    mag_acc: (&mut Vec3, &mut usize),
    out: &mut CalOutput,
) {
    if mag {
        let c = *mag_acc.0 / (*mag_acc.1).max(1) as f64;
        out.params.push(("CAL_MAG0_XOFF", c.x));
        out.params.push(("CAL_MAG0_YOFF", c.y));
        out.params.push(("CAL_MAG0_ZOFF", c.z));
        out.params.push(("CAL_MAG0_ID", MAG_DEVICE_ID));
    } else {
        let r = |i: usize| done[i].unwrap_or_else(Vec3::zeros);
        // back/front hold ±g on x, left/right on y, up/down on z.
        out.params.push(("CAL_ACC0_XOFF", (r(0).x + r(1).x) / 2.0));
        out.params.push(("CAL_ACC0_YOFF", (r(2).y + r(3).y) / 2.0));
        out.params.push(("CAL_ACC0_ZOFF", (r(4).z + r(5).z) / 2.0));
        out.params.push(("CAL_ACC0_ID", ACCEL_DEVICE_ID));
    }
    out.texts
        .push((INFO, format!("[cal] calibration done: {}", word(mag))));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(gyro: Vec3, accel: Vec3) -> SensorSample {
        SensorSample {
            time_us: 0,
            gyro_frd_rad_s: gyro,
            accel_frd_m_s2: accel,
            gps: None,
            baro_alt_m: 0.0,
            baro_fresh: false,
            mag_frd: Vec3::x(),
            mag_fresh: false,
        }
    }

    fn run(
        cal: &mut Calibration,
        from_us: u64,
        to_us: u64,
        f: impl Fn(u64) -> SensorSample,
        out: &mut CalOutput,
    ) -> u64 {
        let mut t = from_us;
        while t < to_us && cal.active() {
            cal.update(&f(t), &Quat::identity(), t, out);
            t += 1000;
        }
        t
    }

    const LEVEL: Vec3 = Vec3::new(0.0, 0.0, -G);

    #[test]
    fn gyro_of_a_still_vehicle_measures_the_bias() {
        let mut cal = Calibration::default();
        let mut out = CalOutput::default();
        assert_eq!(
            cal.start(
                CalibrationRequest::Gyro,
                false,
                &ParamStore::default(),
                0,
                &mut out
            ),
            CommandResult::Accepted
        );
        let bias = Vec3::new(0.01, -0.02, 0.003);
        let t = run(
            &mut cal,
            0,
            10_000_000,
            |t| {
                let n = ((t / 1000) % 7) as f64 * 1e-4;
                sample(bias + Vec3::repeat(n), LEVEL)
            },
            &mut out,
        );
        assert!(!cal.active(), "finished");
        assert!(
            t < 1_100_000,
            "250 samples at 4 ms take about 1 s, took {t} µs"
        );
        let texts: Vec<&str> = out.texts.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(texts[0], "[cal] calibration started: 2 gyro");
        assert!(texts.contains(&"[cal] progress <50>"));
        assert_eq!(*texts.last().unwrap(), "[cal] calibration done: gyro");
        let x = out
            .params
            .iter()
            .find(|p| p.0 == "CAL_GYRO0_XOFF")
            .unwrap()
            .1;
        assert!((x - bias.x).abs() < 5e-4, "{x}");
    }

    #[test]
    fn gyro_of_a_moving_vehicle_retries_then_fails() {
        let mut cal = Calibration::default();
        let mut out = CalOutput::default();
        cal.start(
            CalibrationRequest::Gyro,
            false,
            &ParamStore::default(),
            0,
            &mut out,
        );
        // A rate that ramps: the recent median is far from the window's mean.
        run(
            &mut cal,
            0,
            60_000_000,
            |t| {
                let phase = (t % 1_000_000) as f64 * 1e-6;
                sample(Vec3::new(phase, 0.0, 0.0), LEVEL)
            },
            &mut out,
        );
        assert!(!cal.active());
        let texts: Vec<&str> = out.texts.iter().map(|t| t.1.as_str()).collect();
        assert!(texts.contains(&"[cal] motion, retrying.."));
        assert_eq!(*texts.last().unwrap(), "[cal] calibration failed: gyro");
        assert!(out.params.is_empty(), "nothing stored");
    }

    #[test]
    fn accel_on_a_still_vehicle_does_the_down_side_then_times_out_and_cancel_works() {
        let mut cal = Calibration::default();
        let mut out = CalOutput::default();
        cal.start(
            CalibrationRequest::Accel,
            false,
            &ParamStore::default(),
            0,
            &mut out,
        );
        run(
            &mut cal,
            0,
            4_000_000,
            |_| sample(Vec3::zeros(), LEVEL),
            &mut out,
        );
        let texts: Vec<&str> = out.texts.iter().map(|t| t.1.as_str()).collect();
        assert!(texts.contains(&"[cal] pending: back front left right up down"));
        assert!(texts.contains(&"[cal] down orientation detected"));
        assert!(texts.contains(&"[cal] down side done, rotate to a different side"));
        assert!(texts.contains(&"[cal] pending: back front left right up"));
        // Cancel mid-way.
        let mut c2 = cal.clone();
        let mut o2 = CalOutput::default();
        c2.start(
            CalibrationRequest::Cancel,
            false,
            &ParamStore::default(),
            4_000_000,
            &mut o2,
        );
        assert!(!c2.active());
        assert_eq!(o2.texts[0].1, "[cal] calibration cancelled");
        // Left alone: five repeats of the done side, then the PX4 timeout.
        run(
            &mut cal,
            4_000_000,
            60_000_000,
            |_| sample(Vec3::zeros(), LEVEL),
            &mut out,
        );
        assert!(!cal.active());
        let last = &out.texts.last().unwrap().1;
        assert_eq!(last, "[cal] calibration failed: timeout: no motion");
        assert!(out.params.is_empty(), "no fake success");
    }

    #[test]
    fn refused_when_armed_or_busy_and_cancel_idle_is_harmless() {
        let mut cal = Calibration::default();
        let mut out = CalOutput::default();
        assert!(matches!(
            cal.start(
                CalibrationRequest::Level,
                true,
                &ParamStore::default(),
                0,
                &mut out
            ),
            CommandResult::TemporarilyRejected(_)
        ));
        assert_eq!(
            cal.start(
                CalibrationRequest::Cancel,
                false,
                &ParamStore::default(),
                0,
                &mut out
            ),
            CommandResult::Accepted
        );
        assert!(out.texts.is_empty());
        cal.start(
            CalibrationRequest::Mag,
            false,
            &ParamStore::default(),
            0,
            &mut out,
        );
        assert!(matches!(
            cal.start(
                CalibrationRequest::Gyro,
                false,
                &ParamStore::default(),
                0,
                &mut out
            ),
            CommandResult::TemporarilyRejected(_)
        ));
    }

    #[test]
    fn level_completes_on_a_level_still_vehicle() {
        let mut cal = Calibration::default();
        let mut out = CalOutput::default();
        cal.start(
            CalibrationRequest::Level,
            false,
            &ParamStore::default(),
            0,
            &mut out,
        );
        let att = Quat::from_euler_angles(0.01, -0.02, 0.0);
        let mut t = 0;
        while cal.active() && t < 5_000_000 {
            cal.update(&sample(Vec3::zeros(), LEVEL), &att, t, &mut out);
            t += 1000;
        }
        assert_eq!(out.texts.last().unwrap().1, "[cal] calibration done: level");
        let x = out
            .params
            .iter()
            .find(|p| p.0 == "SENS_BOARD_X_OFF")
            .unwrap()
            .1;
        assert!((x - 0.01f64.to_degrees()).abs() < 1e-6);
    }

    #[test]
    fn correction_removes_offsets_and_board_tilt() {
        let mut ps = ParamStore::default();
        ps.set("CAL_GYRO0_XOFF", 0.01).unwrap();
        ps.set("SENS_BOARD_X_OFF", 5.0).unwrap();
        let c = SensorCorrection::from_store(&ps);
        let r = 5f64.to_radians();
        // A board rolled by 5°: gravity shows on y.
        let raw = sample(
            Vec3::new(0.01, 0.0, 0.0),
            Vec3::new(0.0, -G * r.sin(), -G * r.cos()),
        );
        let out = c.apply(&raw).unwrap();
        assert!(out.gyro_frd_rad_s.norm() < 1e-12);
        assert!(
            (out.accel_frd_m_s2 - LEVEL).norm() < 1e-9,
            "{}",
            out.accel_frd_m_s2
        );
        assert!(SensorCorrection::from_store(&ParamStore::default())
            .apply(&raw)
            .is_none());
    }
}
