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
        why.contains("Critical battery") && why.contains("ReturnToLaunch"),
        "{why}"
    );
    assert!(why.contains("Emergency battery"), "{why}");
    let _ = std::fs::remove_dir_all(&dir);
}
