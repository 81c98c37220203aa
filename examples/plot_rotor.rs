//! Rotor thrust vs axial climb speed and vs edgewise speed at hover rotor speed (x650):
//! the model (seed 002 (15) + Glauert inflow), the frozen-inflow model it replaced, the
//! independent BEMT reference of `tests/support/bemt.rs`, and the published slopes of
//! 8-inch propellers quoted in docs/validation.md.
//!
//! ```text
//! cargo run --release --example plot_rotor -- docs/plots
//! ```
//! writes `rotor_axial.svg` and `rotor_edgewise.svg` and prints the plotted numbers.

#[path = "../tests/support/bemt.rs"]
mod bemt;

use plotters::prelude::*;
use quadsitl::world::rotor::{settled_wrench, BladeConst};
use quadsitl::world::Airframe;
use quadsitl::Vec3;
use std::path::PathBuf;

type Curve = (String, Vec<(f64, f64)>, RGBColor, bool);

fn plot(
    path: &PathBuf,
    title: &str,
    x_desc: &str,
    curves: &[Curve],
) -> Result<(), Box<dyn std::error::Error>> {
    let (mut x1, mut y0, mut y1) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for (_, s, _, _) in curves {
        for &(x, y) in s {
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let pad = (y1 - y0) * 0.05;
    let root = SVGBackend::new(path, (800, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x1, (y0 - pad)..(y1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc("thrust / static thrust at hover rotor speed")
        .draw()?;
    for (name, s, color, points) in curves {
        let c = *color;
        if *points {
            chart
                .draw_series(s.iter().map(|&p| Circle::new(p, 4, c.filled())))?
                .label(name.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "docs/plots".into()),
    );
    let a = Airframe::x650();
    let be = a.propeller.blade_element.expect("x650 blade data");
    let b = BladeConst::new(&be, a.propeller.diameter_m, a.rotors[0].thrust_coeff, 1.225);
    let r = bemt::Bemt::x650();
    let w = a.hover_rotor_speed_rad_s();
    let omega_r = w * b.radius_m;
    let model = |v: Vec3| {
        -settled_wrench(&a.rotors, Some(&b), None, &[w; 4], &v, &Vec3::zeros())
            .force_frd_n
            .z
    };
    let t0 = model(Vec3::zeros());
    let r0 = r.thrust_n(w, 0.0, 0.0);
    let speeds: Vec<f64> = (0..=30).map(|k| 0.5 * k as f64).collect();

    // axial climb 0..5 m/s
    let axial: Vec<f64> = speeds.iter().copied().filter(|v| *v <= 5.0).collect();
    let m_ax: Vec<(f64, f64)> = axial
        .iter()
        .map(|&v| (v, model(Vec3::new(0.0, 0.0, -v)) / t0))
        .collect();
    let old_ax: Vec<(f64, f64)> = axial
        .iter()
        .map(|&v| (v, 1.0 - 0.25 * v / omega_r * b.inv_ct_h))
        .collect();
    let r_ax: Vec<(f64, f64)> = axial
        .iter()
        .map(|&v| (v, r.thrust_n(w, v, 0.0) / r0))
        .collect();
    let slope = |s: f64| -> Vec<(f64, f64)> { vec![(0.0, 1.0), (2.0, 1.0 - 0.02 * s)] };
    let mut curves: Vec<Curve> = vec![
        (
            "model: seed 002 (15) + Glauert inflow".into(),
            m_ax.clone(),
            BLUE,
            false,
        ),
        (
            "before: inflow frozen at hover".into(),
            old_ax.clone(),
            RED,
            false,
        ),
        (
            "BEMT reference (tests/support/bemt.rs)".into(),
            r_ax.clone(),
            BLACK,
            true,
        ),
    ];
    for (s, name, c) in [
        (
            0.2,
            "UIUC/Brandt-Selig 8x6-class, 0.2 %/(m/s)",
            RGBColor(0, 150, 0),
        ),
        (
            2.3,
            "UIUC/Brandt-Selig 8x6-class, 2.3 %/(m/s)",
            RGBColor(0, 150, 0),
        ),
        (3.0, "UIUC 8x4, 3 %/(m/s)", RGBColor(200, 120, 0)),
        (4.7, "UIUC 8x4, 4.7 %/(m/s)", RGBColor(200, 120, 0)),
    ] {
        curves.push((name.into(), slope(s), c, false));
    }
    plot(
        &dir.join("rotor_axial.svg"),
        "x650 rotor at hover speed: axial climb",
        "climb speed [m/s]",
        &curves,
    )?;

    // edgewise 0..15 m/s
    let m_ed: Vec<(f64, f64)> = speeds
        .iter()
        .map(|&v| (v, model(Vec3::new(v, 0.0, 0.0)) / t0))
        .collect();
    let old_ed: Vec<(f64, f64)> = speeds
        .iter()
        .map(|&v| (v, 1.0 + (v / omega_r).powi(2) * b.ct_mu2 * b.inv_ct_h))
        .collect();
    let r_ed: Vec<(f64, f64)> = speeds
        .iter()
        .map(|&v| (v, r.thrust_n(w, 0.0, v) / r0))
        .collect();
    let curves: Vec<Curve> = vec![
        (
            "model: seed 002 (15) + Glauert inflow".into(),
            m_ed.clone(),
            BLUE,
            false,
        ),
        (
            "before: inflow frozen at hover".into(),
            old_ed.clone(),
            RED,
            false,
        ),
        (
            "BEMT reference (tests/support/bemt.rs)".into(),
            r_ed.clone(),
            BLACK,
            true,
        ),
    ];
    plot(
        &dir.join("rotor_edgewise.svg"),
        "x650 rotor at hover speed: edgewise flight",
        "edgewise speed [m/s]",
        &curves,
    )?;

    println!("| speed [m/s] | axial: model | before | BEMT | edgewise: model | before | BEMT |");
    println!("|---|---|---|---|---|---|---|");
    for (k, &v) in speeds.iter().enumerate().step_by(2) {
        let ax = |s: &Vec<(f64, f64)>| s.get(k).map_or("".to_string(), |p| format!("{:.4}", p.1));
        println!(
            "| {v:.0} | {} | {} | {} | {:.4} | {:.4} | {:.4} |",
            ax(&m_ax),
            ax(&old_ax),
            ax(&r_ax),
            m_ed[k].1,
            old_ed[k].1,
            r_ed[k].1
        );
    }
    Ok(())
}
