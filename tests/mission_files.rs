//! Mission files end to end: the shipped missions round-trip in both formats, bad files are
//! refused with file/line/field messages, and `quadsitl mission check` behaves as
//! CONTRACT.md says.

use std::path::{Path, PathBuf};
use std::process::Command;

use quadsitl::autopilot::mission::file::{parse, ErrorAt};
use quadsitl::autopilot::mission::{self, cmd, ItemErrorKind, MissionFile};

const MISSIONS: [&str; 4] = ["smoke", "survey", "do_jump", "garasi_lake"];

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadsitl-mission-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

#[test]
fn shipped_missions_round_trip_in_both_formats() {
    for m in MISSIONS {
        let wpl = mission::load(&repo(&format!("missions/{m}.waypoints"))).unwrap();
        let plan = mission::load(&repo(&format!("missions/{m}.plan"))).unwrap();
        assert_eq!(wpl.home, plan.home, "{m}");
        assert_eq!(wpl.items, plan.items, "{m}: .plan and .waypoints differ");
        for (ext, orig) in [("plan", &plan), ("waypoints", &wpl)] {
            for out_ext in ["plan", "waypoints", "txt"] {
                let out = tmp(&format!("{m}-{ext}.{out_ext}"));
                mission::save(&out, orig).unwrap();
                let back = mission::load(&out).unwrap();
                assert_eq!(&back, orig, "{m}.{ext} -> .{out_ext} -> read");
            }
        }
    }
}

#[test]
fn garasi_lake_mission_matches_the_seed_table() {
    let m = mission::load(&repo("missions/garasi_lake.waypoints")).unwrap();
    let home = m.home.unwrap();
    // Seed 003 Fig. 8 point 0: 44°17'20.88" N, 20°26'24.19" E, 970 ft.
    assert!((home.lat_deg - (44.0 + 17.0 / 60.0 + 20.88 / 3600.0)).abs() < 1e-8);
    assert!((home.lon_deg - (20.0 + 26.0 / 60.0 + 24.19 / 3600.0)).abs() < 1e-8);
    assert!((home.alt_amsl_m - 970.0 * 0.3048).abs() < 1e-3);
    // Take-off, points 1..20 once each, RTL.
    assert_eq!(m.items.len(), 22);
    assert_eq!(m.items[0].command, cmd::NAV_TAKEOFF);
    assert_eq!(m.items[21].command, cmd::NAV_RETURN_TO_LAUNCH);
    let p20 = &m.items[20];
    assert!((p20.lat_deg.unwrap() - (44.0 + 17.0 / 60.0 + 14.95 / 3600.0)).abs() < 1e-8);
    assert!((p20.lon_deg.unwrap() - (20.0 + 28.0 / 60.0 + 22.6 / 3600.0)).abs() < 1e-8);
    // 350 m AMSL everywhere: 30 m above the highest ground point (9: 1049 ft = 319.7 m).
    for it in &m.items[..21] {
        assert_eq!(it.alt_m, Some(350.0));
        assert_eq!(it.frame, mission::MissionFrame::Global);
    }
}

fn wpl_err(text: &str) -> mission::MissionFileError {
    parse(Path::new("m.waypoints"), text, false).unwrap_err()
}

const HOME: &str = "0\t1\t0\t16\t0\t0\t0\t0\t44.3\t20.4\t100\t1\n";

#[test]
fn bad_wpl_files_give_file_line_field() {
    let e = wpl_err("QGC WPL 100\n");
    assert_eq!(
        e.to_string(),
        "m.waypoints:1: field `header`: expected `QGC WPL 110`, found `QGC WPL 100`"
    );
    let e = wpl_err("");
    assert_eq!(
        e.to_string(),
        "m.waypoints:1: field `header`: expected `QGC WPL 110`, found ``"
    );
    let e = wpl_err(&format!(
        "QGC WPL 110\n{HOME}1 0 3 70000 0 0 0 0 44.3 20.4 30 1\n"
    ));
    assert_eq!(
        e.to_string(),
        "m.waypoints:3: field `command`: unsupported command 70000"
    );
    let e = wpl_err(&format!(
        "QGC WPL 110\n{HOME}1\t0\t3\t16\t0\t0\t0\t0\t44.3x\t20.4\t30\t1\n"
    ));
    assert_eq!(
        e.to_string(),
        "m.waypoints:3: field `latitude`: `44.3x` is not a number"
    );
    let e = wpl_err(&format!(
        "QGC WPL 110\n{HOME}1\t0\t3\t16\t0\t0\t0\t0\t44.3\t20.4\n"
    ));
    assert_eq!(e.at, ErrorAt::Line(3));
    assert_eq!(e.field, "line");
    let e = wpl_err(&format!(
        "QGC WPL 110\n{HOME}\n1 0 3 31337 0 0 0 0 44.3 20.4 30 1\n"
    ));
    assert_eq!(
        e.to_string(),
        "m.waypoints:4: field `command`: unsupported command 31337"
    );
    assert_eq!(e.kind, Some(ItemErrorKind::UnsupportedCommand));
    let e = wpl_err(&format!(
        "QGC WPL 110\n{HOME}1\t0\t3\t16\t0\t0\t0\t0\t95\t20.4\t30\t1\n"
    ));
    assert_eq!(
        e.to_string(),
        "m.waypoints:3: field `latitude`: latitude 95 outside -90..90"
    );
    assert_eq!(e.kind, Some(ItemErrorKind::InvalidParam(5)));
    let e = wpl_err(&format!(
        "QGC WPL 110\n{HOME}1\t0\t1\t16\t0\t0\t0\t0\t44\t20.4\t30\t1\n"
    ));
    assert_eq!(e.field, "frame");
    let e = wpl_err(&format!("QGC WPL 110\n{HOME}1\t0\t3\t16\t0\t0\t0\t0\t44\t20.4\t30\t1\n2\t0\t2\t177\t7\t1\t0\t0\t0\t0\t0\t1\n"));
    assert_eq!(
        e.to_string(),
        "m.waypoints:4: field `param1`: DO_JUMP target 7 is not the index of a mission row"
    );
}

#[test]
fn wpl_accepts_spaces_nan_and_int_frames() {
    let text =
        "QGC WPL 110\n0 1 0 16 0 0 0 0 44.3 20.4 100 1\n1 0 6 16 0 nan 0 NaN 44.3001 20.4 30 1\n";
    let m = parse(Path::new("m.txt"), text, false).unwrap();
    assert_eq!(m.items.len(), 1);
    assert_eq!(m.items[0].frame, mission::MissionFrame::GlobalRelativeAlt);
    assert_eq!(m.items[0].params, [Some(0.0), None, Some(0.0), None]);
    assert_eq!(m.numbers, vec![1]);
}

fn plan(items: &str) -> String {
    format!(
        r#"{{"fileType": "Plan", "version": 1, "mission": {{"version": 2,
        "plannedHomePosition": [44.3, 20.4, 100], "items": [{items}]}}}}"#
    )
}

const WP: &str = r#"{"type": "SimpleItem", "command": 16, "frame": 3, "doJumpId": 1, "autoContinue": true, "params": [0, null, null, null, 44.3, 20.4, 30]}"#;

fn plan_err(text: &str) -> mission::MissionFileError {
    parse(Path::new("m.plan"), text, true).unwrap_err()
}

#[test]
fn bad_plan_files_give_file_item_field() {
    let e = plan_err("{\"fileType\": \"Plan\",\n \"mission\": [}");
    assert_eq!(e.at, ErrorAt::Line(2));
    assert!(
        e.to_string()
            .starts_with("m.plan:2: field `json`: not valid JSON"),
        "{e}"
    );
    let e = plan_err(r#"{"fileType": "Mission"}"#);
    assert_eq!(
        e.to_string(),
        "m.plan: field `fileType`: expected \"Plan\", found \"Mission\""
    );
    let bad_lat = WP.replace("44.3, 20.4, 30", "95, 20.4, 30");
    let e = plan_err(&plan(&format!("{WP}, {bad_lat}")));
    assert_eq!(
        e.to_string(),
        "m.plan: item 2: field `latitude`: latitude 95 outside -90..90"
    );
    let unknown = WP.replace("\"command\": 16", "\"command\": 31337");
    let e = plan_err(&plan(&unknown));
    assert_eq!(
        e.to_string(),
        "m.plan: item 1: field `command`: unsupported command 31337"
    );
    let text_lat = WP.replace("44.3, 20.4", "\"44.3\", 20.4");
    let e = plan_err(&plan(&text_lat));
    assert_eq!(
        e.to_string(),
        "m.plan: item 1: field `params`: params[4]: expected a number or null, found a string"
    );
    let e = plan_err(&plan(
        r#"{"type": "ComplexItem", "complexItemType": "survey", "polygon": []}"#,
    ));
    assert_eq!(e.field, "complexItemType");
    assert!(
        e.to_string()
            .starts_with("m.plan: item 1: field `complexItemType`: complex item `survey`"),
        "{e}"
    );
}

#[test]
fn plan_null_is_not_set_and_jumps_follow_do_jump_id() {
    let jump = r#"{"type": "SimpleItem", "command": 177, "frame": 2, "doJumpId": 2, "params": [1, 3, null, null, null, null, null]}"#;
    let m = parse(Path::new("m.plan"), &plan(&format!("{WP}, {jump}")), true).unwrap();
    assert_eq!(m.items[0].params, [Some(0.0), None, None, None]);
    assert_eq!(
        m.items[1].params[0],
        Some(0.0),
        "doJumpId 1 is item index 0"
    );
    assert_eq!(m.numbers, vec![1, 2]);
    // A survey ComplexItem is read from the waypoints stored inside it.
    let survey = format!(
        r#"{{"type": "ComplexItem", "complexItemType": "survey", "TransectStyleComplexItem": {{"Items": [{WP}, {WP}]}}}}"#
    );
    let m = parse(Path::new("m.plan"), &plan(&format!("{WP}, {survey}")), true).unwrap();
    assert_eq!(m.items.len(), 3);
    assert_eq!(m.numbers, vec![1, 2, 2]);
}

fn quadsitl(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_quadsitl"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn mission_check_prints_summary_and_converts() {
    let src = repo("missions/smoke.waypoints");
    let out = tmp("smoke-converted.plan");
    let (rc, stdout, _) = quadsitl(&[
        "mission",
        "check",
        src.to_str().unwrap(),
        "--write",
        out.to_str().unwrap(),
    ]);
    assert_eq!(rc, 0, "{stdout}");
    assert!(
        stdout.contains("NAV_TAKEOFF") && stdout.contains("NAV_LAND"),
        "{stdout}"
    );
    // 10 m up, 50 + 50 + 50 m, 50 m home at 10 m, 10 m down.
    assert!(stdout.contains("total distance: 220.2 m"), "{stdout}");
    assert!(stdout.contains("estimated time: "), "{stdout}");
    let a: MissionFile = mission::load(&src).unwrap();
    let b = mission::load(&out).unwrap();
    assert_eq!(a.items, b.items);
    assert_eq!(a.home, b.home);
}

#[test]
fn mission_check_refuses_bad_files_with_exit_2() {
    let bad = tmp("bad-lat.waypoints");
    std::fs::write(
        &bad,
        format!("QGC WPL 110\n{HOME}1\t0\t3\t16\t0\t0\t0\t0\t95\t20.4\t30\t1\n"),
    )
    .unwrap();
    let (rc, _, stderr) = quadsitl(&["mission", "check", bad.to_str().unwrap()]);
    assert_eq!(rc, 2);
    assert!(
        stderr.contains(&format!(
            "{}:3: field `latitude`: latitude 95 outside -90..90",
            bad.display()
        )),
        "{stderr}"
    );
    let (rc, _, stderr) = quadsitl(&["mission", "check", "/nonexistent/m.plan"]);
    assert_eq!(rc, 2);
    assert!(
        stderr.contains("/nonexistent/m.plan: field `file`: cannot read"),
        "{stderr}"
    );
}
