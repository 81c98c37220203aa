//! Calibration unit tests: synthetic sensor samples on simulated time.

use super::*;
use crate::autopilot::params::ParamStore;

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

/// A calibration of `req` started at 0 on a disarmed vehicle with default params.
fn started(req: CalibrationRequest) -> (Calibration, CalOutput) {
    let mut cal = Calibration::default();
    let mut out = CalOutput::default();
    let r = cal.start(req, false, &ParamStore::default(), 0, &mut out);
    assert_eq!(r, CommandResult::Accepted);
    (cal, out)
}

fn texts_of(out: &CalOutput) -> Vec<&str> {
    out.texts.iter().map(|t| t.1.as_str()).collect()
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
    let texts = texts_of(&out);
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
    let (mut cal, mut out) = started(CalibrationRequest::Gyro);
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
    let texts = texts_of(&out);
    assert!(texts.contains(&"[cal] motion, retrying.."));
    assert_eq!(*texts.last().unwrap(), "[cal] calibration failed: gyro");
    assert!(out.params.is_empty(), "nothing stored");
}

#[test]
fn accel_on_a_still_vehicle_does_the_down_side_then_times_out_and_cancel_works() {
    let (mut cal, mut out) = started(CalibrationRequest::Accel);
    run(
        &mut cal,
        0,
        4_000_000,
        |_| sample(Vec3::zeros(), LEVEL),
        &mut out,
    );
    let texts = texts_of(&out);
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
    let (mut cal, mut out) = started(CalibrationRequest::Level);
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

#[test]
fn accel_six_sides_store_the_midpoints_and_mag_needs_a_turn() {
    let (mut cal, mut out) = started(CalibrationRequest::Accel);
    // A bias of (0.1, -0.2, 0.3) m/s² on a vehicle turned to each side for 4 s.
    let bias = Vec3::new(0.1, -0.2, 0.3);
    let sides = [
        Vec3::new(G, 0.0, 0.0),
        Vec3::new(-G, 0.0, 0.0),
        Vec3::new(0.0, G, 0.0),
        Vec3::new(0.0, -G, 0.0),
        Vec3::new(0.0, 0.0, G),
        Vec3::new(0.0, 0.0, -G),
    ];
    run(
        &mut cal,
        0,
        24_000_000,
        |t| sample(Vec3::zeros(), sides[(t / 4_000_000) as usize % 6] + bias),
        &mut out,
    );
    assert!(!cal.active());
    assert_eq!(out.texts.last().unwrap().1, "[cal] calibration done: accel");
    let get = |n: &str| out.params.iter().find(|p| p.0 == n).unwrap().1;
    assert!((get("CAL_ACC0_XOFF") - bias.x).abs() < 1e-9);
    assert!((get("CAL_ACC0_YOFF") - bias.y).abs() < 1e-9);
    assert!((get("CAL_ACC0_ZOFF") - bias.z).abs() < 1e-9);

    let (mut cal, mut out) = started(CalibrationRequest::Mag);
    run(
        &mut cal,
        0,
        40_000_000,
        |_| sample(Vec3::zeros(), LEVEL),
        &mut out,
    );
    let texts = texts_of(&out);
    assert!(texts.contains(&"[cal] Rotate vehicle"), "{texts:?}");
    assert_eq!(
        *texts.last().unwrap(),
        "[cal] calibration failed: timeout: no motion"
    );
    assert!(out.params.is_empty());
}
