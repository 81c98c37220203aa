//! Step-response plots and the measured-quality table of `docs/control.md`.
//!
//! ```text
//! cargo run --release --example plot_steps -- docs/plots
//! ```
//! Runs the same scenarios as `tests/control_*.rs` (x650, plant + sensors + estimator +
//! controller at 1 kHz), writes one SVG per experiment into the given directory and prints
//! the figures as a Markdown table.

use plotters::prelude::*;
use quadsitl::autopilot::control::scenarios::{self, Trace, START_Z_M};
use quadsitl::autopilot::params::ParamStore;
use quadsitl::world::Airframe;
use quadsitl::Vec3;
use std::path::{Path, PathBuf};

type Series<'a> = (&'a str, Vec<(f64, f64)>, RGBColor);

fn plot(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
) -> Result<(), Box<dyn std::error::Error>> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (_, s, _) in series {
        for &(x, y) in s {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let pad = ((y1 - y0) * 0.08).max(1e-3);
    let root = SVGBackend::new(path, (800, 450)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()?;
    for (name, s, color) in series {
        let c = *color;
        // At most ~800 points per curve keeps the SVGs small.
        let stride = (s.len() / 800).max(1);
        chart
            .draw_series(LineSeries::new(
                s.iter().step_by(stride).copied(),
                c.stroke_width(2),
            ))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn flat(t: &Trace, v: f64) -> Vec<(f64, f64)> {
    t.rows.iter().map(|r| (r.t_s, v)).collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/plots".into()),
    );
    std::fs::create_dir_all(&dir)?;
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut rows: Vec<(String, String, String)> = Vec::new();
    let mut add = |what: &str, measured: String, required: &str| {
        rows.push((what.into(), measured, required.into()))
    };

    // Hover.
    let (rms_calm, calm) = scenarios::hover(&a, &p, Vec3::zeros(), 0.0, 30.0);
    let (rms_wind, wind) = scenarios::hover(&a, &p, Vec3::new(0.0, 5.0, 0.0), 1.5, 30.0);
    let target = Vec3::new(0.0, 0.0, START_Z_M);
    plot(
        &dir.join("hover.svg"),
        "Hover: position error (30 s)",
        "time [s]",
        "error [m]",
        &[
            ("calm", calm.series(|r| (r.pos_ned_m - target).norm()), BLUE),
            (
                "5 m/s wind + 1.5 m/s gusts",
                wind.series(|r| (r.pos_ned_m - target).norm()),
                RED,
            ),
        ],
    )?;
    add(
        "hover RMS error, calm, 30 s",
        format!("{rms_calm:.4} m"),
        "< 0.05 m",
    );
    add(
        "hover RMS error, 5 m/s wind + gusts, 30 s",
        format!("{rms_wind:.3} m"),
        "< 0.5 m",
    );

    // 10 m horizontal step.
    let (m, tr) = scenarios::position_step(&a, &p, Vec3::new(10.0, 0.0, 0.0), 12.0);
    plot(
        &dir.join("step_xy_10m.svg"),
        "10 m horizontal position step",
        "time [s]",
        "north [m]",
        &[
            ("setpoint", flat(&tr, 10.0), BLACK),
            ("north position", tr.series(|r| r.pos_ned_m.x), BLUE),
        ],
    )?;
    add(
        "10 m step overshoot",
        format!("{:.1} %", m.overshoot * 100.0),
        "≤ 10 %",
    );
    add(
        "10 m step settling (2 %)",
        format!("{:.2} s", m.settle_2pct_s),
        "≤ 6 s",
    );
    add(
        "10 m step max tilt",
        format!("{:.1}°", tr.max_tilt_rad().to_degrees()),
        "≤ MPC_TILTMAX_AIR (45°)",
    );

    // 5 m climb.
    let (m, tr) = scenarios::position_step(&a, &p, Vec3::new(0.0, 0.0, -5.0), 10.0);
    plot(
        &dir.join("step_climb_5m.svg"),
        "5 m climb step",
        "time [s]",
        "height gained [m]",
        &[
            ("setpoint", flat(&tr, 5.0), BLACK),
            ("height", tr.series(|r| START_Z_M - r.pos_ned_m.z), BLUE),
        ],
    )?;
    add(
        "5 m climb overshoot",
        format!("{:.1} %", m.overshoot * 100.0),
        "≤ 5 %",
    );
    add(
        "5 m climb settling (2 %)",
        format!("{:.2} s", m.settle_2pct_s),
        "≤ 5 s",
    );

    // 20° roll step.
    let (m, tr) = scenarios::roll_step(&a, &p, 20f64.to_radians(), 1.0);
    plot(
        &dir.join("step_roll_20deg.svg"),
        "20° roll attitude step",
        "time [s]",
        "roll [deg]",
        &[
            (
                "setpoint",
                tr.series(|r| r.euler_sp_rad[0].to_degrees()),
                BLACK,
            ),
            ("roll", tr.series(|r| r.euler_rad[0].to_degrees()), BLUE),
        ],
    )?;
    add(
        "20° roll step rise 10-90 %",
        format!("{:.3} s", m.rise_10_90_s),
        "≤ 0.3 s",
    );
    add(
        "20° roll step overshoot",
        format!("{:.1} %", m.overshoot * 100.0),
        "≤ 15 %",
    );

    // Tilt limit.
    let mut p25 = p.clone();
    p25.set("MPC_TILTMAX_AIR", 25.0)?;
    p25.set("MPC_ACC_HOR_MAX", 15.0)?;
    let (_, tr) = scenarios::position_step(&a, &p25, Vec3::new(40.0, 0.0, 0.0), 20.0);
    plot(
        &dir.join("tilt_limit.svg"),
        "40 m step with MPC_TILTMAX_AIR = 25°, MPC_ACC_HOR_MAX = 15 m/s²",
        "time [s]",
        "tilt [deg]",
        &[
            ("limit", flat(&tr, 25.0), BLACK),
            ("tilt", tr.series(|r| r.tilt_rad.to_degrees()), BLUE),
        ],
    )?;
    add(
        "max tilt, 40 m step at a 25° limit",
        format!("{:.2}°", tr.max_tilt_rad().to_degrees()),
        "≤ 25°",
    );

    // 200 m line.
    let (lc, calm) = scenarios::line(&a, &p, 200.0, 10.0, Vec3::zeros(), 0.0);
    let (lw, wind) = scenarios::line(&a, &p, 200.0, 10.0, Vec3::new(0.0, 5.0, 0.0), 1.0);
    let xt = |t: &Trace| {
        t.rows
            .iter()
            .map(|r| (r.pos_ned_m.x, r.pos_ned_m.y))
            .collect::<Vec<_>>()
    };
    plot(
        &dir.join("line_200m.svg"),
        "200 m leg north at 10 m/s: cross-track (east) error",
        "along track [m]",
        "cross-track [m]",
        &[
            ("calm", xt(&calm), BLUE),
            ("5 m/s crosswind + 1 m/s gusts", xt(&wind), RED),
        ],
    )?;
    plot(
        &dir.join("line_200m_speed.svg"),
        "200 m leg north at 10 m/s: along-track speed",
        "time [s]",
        "speed [m/s]",
        &[
            ("calm", calm.series(|r| r.vel_ned_m_s.x), BLUE),
            ("crosswind", wind.series(|r| r.vel_ned_m_s.x), RED),
        ],
    )?;
    add(
        "200 m line at 10 m/s, max cross-track, calm",
        format!("{:.2} m", lc.max_cross_track_m),
        "≤ 1 m",
    );
    add(
        "200 m line at 10 m/s, max cross-track, 5 m/s crosswind",
        format!("{:.2} m", lw.max_cross_track_m),
        "≤ 2.5 m",
    );
    add(
        "200 m line, time to stop at the end (calm)",
        format!("{:.1} s", lc.arrival_s),
        "",
    );

    // Yaw 90°.
    let (err, tr) = scenarios::yaw_turn(&a, &p, std::f64::consts::FRAC_PI_2, 6.0);
    plot(
        &dir.join("yaw_90deg.svg"),
        "Yaw 90° while holding position",
        "time [s]",
        "yaw [deg] / position error [cm]",
        &[
            (
                "yaw [deg]",
                tr.series(|r| r.euler_rad[2].to_degrees()),
                BLUE,
            ),
            (
                "position error [cm]",
                tr.series(|r| (r.pos_ned_m - target).norm() * 100.0),
                RED,
            ),
        ],
    )?;
    add(
        "yaw 90° while holding, max position error",
        format!("{err:.3} m"),
        "< 0.3 m",
    );

    // Take-off and landing.
    let (tl, tr) = scenarios::takeoff_land(&a, &p);
    plot(
        &dir.join("takeoff_land.svg"),
        "Take-off to 10 m, hold, land",
        "time [s]",
        "height [m] / vertical speed [m/s]",
        &[
            ("height", tr.series(|r| -r.pos_ned_m.z), BLUE),
            ("climb rate", tr.series(|r| -r.vel_ned_m_s.z), RED),
        ],
    )?;
    add(
        "take-off max climb rate",
        format!("{:.2} m/s", tl.max_climb_m_s),
        "MPC_TKO_SPEED (1.5 m/s)",
    );
    add(
        "landing max descent rate",
        format!("{:.2} m/s", tl.max_descent_m_s),
        "≤ 1 m/s",
    );
    add(
        "touchdown speed",
        format!("{:.2} m/s", tl.touchdown_speed_m_s),
        "",
    );
    add(
        "land detected after start of descent",
        format!("{:.1} s", tl.landed_after_s),
        "detected",
    );

    println!("| experiment | measured | required |\n|---|---|---|");
    for (w, m, r) in rows {
        println!("| {w} | {m} | {r} |");
    }
    Ok(())
}
