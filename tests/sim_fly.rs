//! End-to-end `quadsitl fly`: missions flown headless by the release binary, with the
//! report checked against the plan, and determinism checked byte for byte.

use std::path::PathBuf;
use std::process::Command;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_quadsitl")
}

fn mission(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("missions")
        .join(name)
}

fn fly(args: &[&str]) -> (i32, serde_json::Value, String) {
    let out = Command::new(bin())
        .arg("fly")
        .args(args)
        .output()
        .expect("run quadsitl fly");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let report = serde_json::from_str(&stdout).unwrap_or(serde_json::Value::Null);
    (out.status.code().unwrap_or(-1), report, stderr)
}

#[test]
fn lake_mission_is_flown_within_two_metres_of_the_plan() {
    let m = mission("garasi_lake.waypoints");
    let (code, r, err) = fly(&[m.to_str().unwrap()]);
    assert_eq!(code, 0, "fly failed: {r}\n{err}");
    assert_eq!(r["completed"], true);
    assert_eq!(r["landed"], true);
    let xt = r["max_cross_track_m"].as_f64().unwrap();
    assert!(xt < 2.0, "max cross-track {xt} m");
    // The ArduPilot bar of issue 5: ±0.05 m altitude hold, 1-3 cm landing (we need < 3).
    let alt = r["max_alt_error_m"].as_f64().unwrap();
    assert!(alt < 0.05, "max altitude error {alt} m");
    let land = r["landing_error_m"].as_f64().unwrap();
    assert!(land < 0.03, "landing {land} m from home");
    // Every positional item of the file was reached, in order.
    let reached: Vec<u64> = r["items_reached"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    let text = std::fs::read_to_string(&m).unwrap();
    let file_items: Vec<u64> = text
        .lines()
        .skip(2) // header and home row
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect();
    assert_eq!(reached, file_items, "items reached in file order");
    for key in [
        "sim_time_s",
        "wall_time_s",
        "distance_m",
        "battery_used_pct",
    ] {
        assert!(r[key].as_f64().unwrap() > 0.0, "{key} = {}", r[key]);
    }
    assert_eq!(r["final_position"].as_array().unwrap().len(), 3);
}

#[test]
fn same_seed_gives_the_same_flight_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("quadsitl-det-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = mission("smoke.plan");
    let logs: Vec<Vec<u8>> = (0..2)
        .map(|i| {
            let log = dir.join(format!("state{i}.csv"));
            let (code, r, err) = fly(&[
                m.to_str().unwrap(),
                "--seed",
                "7",
                "--wind",
                "4,90,2",
                "--state-log",
                log.to_str().unwrap(),
            ]);
            assert_eq!(code, 0, "{r}\n{err}");
            std::fs::read(&log).unwrap()
        })
        .collect();
    assert!(logs[0].len() > 10_000, "state log too short");
    assert!(logs[0] == logs[1], "two runs with the same seed differ");
    // A different seed changes the gusts, and so the flight.
    let log = dir.join("state_other.csv");
    let (code, _, err) = fly(&[
        m.to_str().unwrap(),
        "--seed",
        "8",
        "--wind",
        "4,90,2",
        "--state-log",
        log.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read(&log).unwrap() != logs[0],
        "a different seed gave the same flight"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fly_refuses_a_missing_file_with_its_name() {
    let (code, _, err) = fly(&["/nonexistent/mission.plan"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/mission.plan"), "{err}");
}

#[test]
fn a_critical_battery_turns_the_vehicle_home_and_an_emergency_lands_it() {
    // The x650 with a pack far too small for the lake survey: at BAT_CRIT_THR the failsafe
    // (COM_LOW_BAT_ACT = 3, return) turns it home; 3.5 km out the pack cannot bring it
    // back, so at BAT_EMERGEN_THR it lands where it is — softly, not a crash.
    let dir = std::env::temp_dir().join(format!("quadsitl-bat-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let toml = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("airframes/x650.toml"),
    )
    .unwrap();
    let small = toml.replace("capacity_mah = 6000.0", "capacity_mah = 1500.0");
    assert_ne!(small, toml, "capacity line not found in x650.toml");
    let af = dir.join("x650_small.toml");
    std::fs::write(&af, small).unwrap();
    let m = mission("garasi_lake.waypoints");
    let (code, r, err) = fly(&[m.to_str().unwrap(), "--airframe", af.to_str().unwrap()]);
    assert_eq!(code, 1, "{r}\n{err}");
    assert_eq!(r["completed"], false);
    assert_eq!(r["crashed"], false, "{r}");
    assert_eq!(r["landed"], true, "{r}");
    let why = r["failure"].as_str().unwrap();
    assert!(
        why.contains("Critical battery") && why.contains("returning to launch"),
        "{why}"
    );
    assert!(why.contains("Emergency battery"), "{why}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Write a QGC WPL 110 mission (home at the lake shore, then `rows`, numbered from 1:
/// `FRAME COMMAND P1 P2 P3 P4 LAT LON ALT`) into `dir`.
fn wpl(dir: &std::path::Path, name: &str, rows: &[&str]) -> PathBuf {
    let mut text = String::from(
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t44.28913333\t20.44005278\t295.656\t1\n",
    );
    for (i, r) in rows.iter().enumerate() {
        text.push_str(&format!(
            "{}\t0\t{}\t1\n",
            i + 1,
            r.split_whitespace().collect::<Vec<_>>().join("\t")
        ));
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// (t [s], altitude above home [m], vertical speed up [m/s]) of a `--state-log` file.
fn climb_log(path: &std::path::Path) -> Vec<(f64, f64, f64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let f: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
            (f.len() >= 7).then(|| (f[0] * 1e-6, -f[3], -f[6]))
        })
        .collect()
}

#[test]
fn start_time_sets_the_utc_a_time_of_day_delay_waits_for() {
    let dir = std::env::temp_dir().join(format!("quadsitl-utc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Take off to 5 m, hold until second 30 of the minute (UTC), land.
    let m = wpl(
        &dir,
        "tod.waypoints",
        &[
            "3 22 0 0 0 NaN 0 0 5",
            "2 93 -1 -1 -1 30 0 0 0",
            "3 21 0 0 0 NaN 0 0 0",
        ],
    );
    // 1699999980 s = 2023-11-14 22:13:00 UTC: the hold ends 30 s in; 10 s later, 20 s in.
    let run = |start: &str, log: &str| {
        let log = dir.join(log);
        let (code, r, err) = fly(&[
            m.to_str().unwrap(),
            "--start-time",
            start,
            "--state-log",
            log.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{r}\n{err}");
        // The descent begins when the hold ends: the first time below 4.5 m after 5 m.
        let trace = climb_log(&log);
        let top = trace.iter().position(|s| s.1 > 4.9).unwrap();
        let t_down = trace[top..].iter().find(|s| s.1 < 4.5).unwrap().0;
        (std::fs::read(&log).unwrap(), t_down)
    };
    let (log_a, down_a) = run("1699999980", "a.csv");
    let (_, down_b) = run("1699999990", "b.csv");
    assert!(down_a > 30.0 && down_a < 32.0, "descent at {down_a} s");
    assert!(
        ((down_a - down_b) - 10.0).abs() < 0.2,
        "{down_a} vs {down_b}"
    );
    // Same --start-time and --seed: the same flight, bit for bit.
    let (log_c, _) = run("1699999980", "c.csv");
    assert!(log_a == log_c, "two runs with the same start time differ");
    // A bad value is refused with the option's name.
    let (code, _, err) = fly(&[m.to_str().unwrap(), "--start-time", "noon"]);
    assert_eq!(code, 2);
    assert!(err.contains("--start-time \"noon\""), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn climb_and_descent_speed_changes_reach_the_controller() {
    let dir = std::env::temp_dir().join(format!("quadsitl-vz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Take off to 5 m; climb at 1 m/s straight up to 25 m; descend at 0.5 m/s to 15 m.
    let m = wpl(
        &dir,
        "vz.waypoints",
        &[
            "3 22 0 0 0 NaN 0 0 5",
            "2 178 2 1 -1 0 0 0 0",
            "3 16 0 0 0 NaN 44.28913333 20.44005278 25",
            "2 178 3 0.5 -1 0 0 0 0",
            "3 16 0 0 0 NaN 44.28913333 20.44005278 15",
            "3 21 0 0 0 NaN 0 0 0",
        ],
    );
    let log = dir.join("vz.csv");
    let (code, r, err) = fly(&[m.to_str().unwrap(), "--state-log", log.to_str().unwrap()]);
    assert_eq!(code, 0, "{r}\n{err}");
    let trace = climb_log(&log);
    let top = trace.iter().position(|s| s.1 > 24.0).unwrap();
    // Ground truth of the full closed loop (plant, sensors, estimator, controller), away
    // from the ends of each leg: within 0.05 m/s of the override on average, 0.15 m/s at
    // every 10 ms sample.
    let window = |part: &[(f64, f64, f64)], lo: f64, hi: f64| -> Vec<f64> {
        part.iter()
            .filter(|s| s.1 > lo && s.1 < hi)
            .map(|s| s.2)
            .collect()
    };
    let up = window(&trace[..top], 9.0, 21.0);
    let down: Vec<f64> = window(&trace[top..], 17.0, 23.0);
    for (v, want, what) in [(&up, 1.0, "climb"), (&down, -0.5, "descent")] {
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let worst = v.iter().map(|x| (x - want).abs()).fold(0.0, f64::max);
        assert!(v.len() > 500, "{what}: {} samples", v.len());
        assert!((mean - want).abs() < 0.05, "{what}: mean {mean} m/s");
        assert!(worst < 0.15, "{what}: worst {worst} m/s off");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
