//! The six-side accelerometer / magnetometer procedure (PX4 `calibration_routines.cpp`
//! `calibrate_from_orientation` and `detect_orientation`).

use super::{CalOutput, ACCEL_DEVICE_ID, CRITICAL, INFO, MAG_DEVICE_ID, TICK_US};
use crate::world::sensors::SensorSample;
use crate::Vec3;

/// Rest time before a side is detected [µs] (PX4 `detect_orientation`).
const STILL_US: u64 = 1_300_000;
const SIDE_SAMPLES: usize = 250;
const MAG_SIDE_US: u64 = 20_000_000;
pub(crate) const G: f64 = 9.80665;
/// Side names in PX4's order (`detect_orientation_str`).
const SIDES: [&str; 6] = ["back", "front", "left", "right", "up", "down"];

#[derive(Clone, Debug, PartialEq)]
pub(super) enum Phase {
    /// Announce the pending sides, then wait for rest.
    Prompt,
    /// At rest since (µs), "detected rest position" sent?
    Still(Option<u64>, bool),
    /// Collecting side `usize`: sample count, started at (µs), turn [rad].
    Side(usize, usize, u64, f64),
}

pub(super) fn word(mag: bool) -> &'static str {
    if mag {
        "mag"
    } else {
        "accel"
    }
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
pub(super) fn orient_tick(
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
