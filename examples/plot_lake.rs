//! Ground-track plot of the seed 003 Garaši lake mission for docs/missions.md:
//! the planned polyline (seed Fig. 8 points 0..20) and the track the navigator makes a
//! kinematic point mass fly, in metres east/north of home.
//!
//! `cargo run --release --example plot_lake [MISSION] [OUT.svg]`
//! (defaults: missions/garasi_lake.waypoints, docs/garasi_lake_track.svg)

use std::path::PathBuf;
use std::process::ExitCode;

use plotters::prelude::*;
use quadsitl::autopilot::mission;
use quadsitl::autopilot::navigator::point_mass::fly_mission;
use quadsitl::geo::{GeoPoint, LocalFrame};

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let src = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("missions/garasi_lake.waypoints"));
    let out = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/garasi_lake_track.svg"));
    match run(&src, &out) {
        Ok(()) => {
            println!("written: {}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("plot_lake: error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run(src: &std::path::Path, out: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    let m = mission::load(src)?;
    let home = m.home.ok_or("the mission file gives no home")?;
    let f = LocalFrame::new(home);
    // Planned points: home (seed point 0) and every item with a position.
    let mut planned = vec![(0.0, 0.0)];
    for it in &m.items {
        if let Some((lat_deg, lon_deg)) = it.target_lat_lon_deg() {
            let p = f.to_ned(&GeoPoint {
                lat_deg,
                lon_deg,
                alt_amsl_m: home.alt_amsl_m,
            });
            planned.push((p.y, p.x));
        }
    }
    let track = fly_mission(home, m.items.clone(), 4000.0);
    let flown: Vec<(f64, f64)> = track
        .samples
        .iter()
        .step_by(10)
        .map(|(_, p)| (p.y, p.x))
        .collect();
    let (mut e0, mut e1, mut n0, mut n1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (e, n) in planned.iter().chain(&flown) {
        e0 = e0.min(*e);
        e1 = e1.max(*e);
        n0 = n0.min(*n);
        n1 = n1.max(*n);
    }
    let pad = 150.0;
    let (w_m, h_m) = (e1 - e0 + 2.0 * pad, n1 - n0 + 2.0 * pad);
    let width = 1100u32;
    let height = ((f64::from(width) - 90.0) * h_m / w_m + 110.0) as u32;
    let area = SVGBackend::new(out, (width, height)).into_drawing_area();
    area.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&area)
        .caption(
            "Garaši lake mission (seed 003, Fig. 8): ground track, 350 m AMSL",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d((e0 - pad)..(e1 + pad), (n0 - pad)..(n1 + pad))?;
    chart
        .configure_mesh()
        .x_desc("east of home [m]")
        .y_desc("north of home [m]")
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    chart
        .draw_series(LineSeries::new(planned.clone(), BLUE.stroke_width(2)))?
        .label("planned polyline (points 0-20)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(flown, RED.stroke_width(1)))?
        .label("navigator + point mass, RTL at the end")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    chart.draw_series(planned.iter().enumerate().map(|(i, (e, n))| {
        EmptyElement::at((*e, *n))
            + Circle::new((0, 0), 4, BLUE.filled())
            + Text::new(format!("{i}"), (6, -14), ("sans-serif", 13))
    }))?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()?;
    area.present()?;
    Ok(())
}
