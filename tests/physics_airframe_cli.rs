//! Airframe files and the `airframe show` / `openloop` subcommands, through the binary.

use std::path::PathBuf;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_quadsitl");

fn x650_text() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/airframes/x650.toml")).unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("quadsitl-physics-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Write a modified x650 and run `airframe show` on it: (exit code, stderr).
fn show_modified(name: &str, from: &str, to: &str) -> (i32, String, String) {
    let text = x650_text();
    assert!(text.contains(from), "{from}");
    let path = tmp(name);
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    let out = Command::new(BIN)
        .args(["airframe", "show", path.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).to_string(),
        path.display().to_string(),
    )
}

#[test]
fn bad_airframe_files_are_refused_with_file_field_reason_and_exit_2() {
    let cases = [
        (
            "missing.toml",
            "kv_rpm_per_v = 640.0",
            "",
            "motor.kv_rpm_per_v",
            "missing field",
        ),
        (
            "negative.toml",
            "mass_kg = 1.00",
            "mass_kg = -1.00",
            "body.mass_kg",
            "must be > 0",
        ),
        (
            "nan.toml",
            "thrust_coeff = 5.927e-6",
            "thrust_coeff = nan",
            "propeller.thrust_coeff",
            "finite",
        ),
        (
            "unknown.toml",
            "[esc]",
            "[esc]\nvoltage_boost = 2",
            "esc.voltage_boost",
            "unknown key",
        ),
    ];
    for (file, from, to, field, reason) in cases {
        let (code, err, path) = show_modified(file, from, to);
        println!("{file}: exit {code}: {}", err.trim());
        assert_eq!(code, 2, "{file}");
        assert!(err.contains(&path), "{file}: names the file: {err}");
        assert!(
            err.contains(&format!("field `{field}`")),
            "{file}: names the field: {err}"
        );
        assert!(err.contains(reason), "{file}: gives the reason: {err}");
    }
}

#[test]
fn airframe_show_json_has_the_contract_fields() {
    let out = Command::new(BIN)
        .args(["airframe", "show", "x650", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["mass_kg"].as_f64().unwrap() - 1.36).abs() < 1e-9);
    let i = v["inertia_kg_m2"].as_array().unwrap();
    assert_eq!(i.len(), 3);
    assert!(i.iter().all(|r| r.as_array().unwrap().len() == 3));
    let rotors = v["rotors"].as_array().unwrap();
    assert_eq!(rotors.len(), 4);
    let spins: Vec<f64> = rotors.iter().map(|r| r["spin"].as_f64().unwrap()).collect();
    assert_eq!(spins, vec![-1.0, -1.0, 1.0, 1.0]); // PX4 quad X: 1,2 CCW; 3,4 CW
    for r in rotors {
        assert_eq!(r["position_m"].as_array().unwrap().len(), 3);
        assert!(r["thrust_coeff"].as_f64().unwrap() > 0.0);
        assert!(r["torque_coeff"].as_f64().unwrap() > 0.0);
    }
    let hover = v["derived"]["hover_command_full_battery"].as_f64().unwrap();
    assert!((0.5..0.6).contains(&hover), "{hover}");
}

#[test]
fn openloop_writes_the_contract_csv() {
    let csv = tmp("ol.csv");
    let out = Command::new(BIN)
        .args([
            "openloop",
            "--airframe",
            "x650",
            "--voltages",
            "9,9.1,8.9,9.2",
            "--duration",
            "0.5",
        ])
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,x,y,z,vx,vy,vz,qw,qx,qy,qz,p,q,r,w1,w2,w3,w4"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 501);
    assert!(rows.iter().all(|r| r.len() == 18));
    let last = rows.last().unwrap();
    assert!((last[0] - 0.5).abs() < 1e-9);
    assert!(
        last[3] > 0.0,
        "under-powered at 9 V: it falls (z down grows)"
    );
    // rotor 4 (9.2 V) spins fastest, rotor 3 (8.9 V) slowest
    assert!(last[17] > last[15] && last[15] > last[14] && last[14] > last[16]);

    // rotor speeds imposed: hover speed holds altitude
    let out = Command::new(BIN)
        .args([
            "openloop",
            "--rotor-speeds",
            "750.0364,750.0364,750.0364,750.0364",
            "--duration",
            "1",
        ])
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let last: Vec<f64> = text
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    assert!(last[3].abs() < 1e-4, "{}", last[3]);
    assert_eq!(last[14], 750.0364);

    // bad input: exit 2
    let out = Command::new(BIN)
        .args([
            "openloop",
            "--rotor-speeds",
            "1,2,3",
            "--duration",
            "1",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
