//! Closed-loop line tracking: a 200 m leg at 10 m/s (x650, 1 kHz).
use quadsitl::autopilot::control::scenarios::line;
use quadsitl::autopilot::params::ParamStore;
use quadsitl::world::Airframe;
use quadsitl::Vec3;

#[test]
fn line_200m_at_10m_s_calm_cross_track_below_1m() {
    let p = ParamStore::default();
    let (r, tr) = line(&Airframe::x650(), &p, 200.0, 10.0, Vec3::zeros(), 0.0);
    println!("line calm: {r:?}");
    assert!(r.max_cross_track_m <= 1.0, "{r:?}");
    assert!(r.final_error_m < 0.2 && r.arrival_s < 30.0, "{r:?}");
    assert!(r.max_speed_m_s > 9.5 && r.max_speed_m_s < 10.5, "{r:?}");
    assert!(tr.max_tilt_rad() <= p.get("MPC_TILTMAX_AIR").to_radians());
}

#[test]
fn line_200m_at_10m_s_in_5m_s_crosswind_below_2_5m() {
    let (r, tr) = line(
        &Airframe::x650(),
        &ParamStore::default(),
        200.0,
        10.0,
        Vec3::new(0.0, 5.0, 0.0),
        1.0,
    );
    println!("line crosswind: {r:?}");
    assert!(r.max_cross_track_m <= 2.5, "{r:?}");
    assert!(r.final_error_m < 0.5, "{r:?}");
    assert!(!tr.any_nan());
}

#[test]
fn line_with_end_speed_arrives_at_that_speed_and_reports_progress() {
    use quadsitl::autopilot::control::scenarios::{settled, START_Z_M};
    use quadsitl::autopilot::control::FlightTask;
    use quadsitl::world::PlantConfig;
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let from = Vec3::new(0.0, 0.0, START_Z_M);
    let to = from + Vec3::new(60.0, 30.0, 0.0);
    let task = FlightTask::Line {
        from_ned_m: from,
        to_ned_m: to,
        cruise_m_s: 8.0,
        end_m_s: 4.0,
        yaw_rad: None,
    };
    let mut at_end = None;
    let mut worst_xt: f64 = 0.0;
    for _ in 0..30_000 {
        cl.step(&task);
        let lp = cl
            .controller
            .line_progress()
            .expect("line progress while flying a line");
        worst_xt = worst_xt.max(lp.cross_track_m);
        if lp.remaining_m <= 0.0 {
            at_end = Some(lp);
            break;
        }
    }
    let lp = at_end.expect("reached the end");
    println!("end of line: {lp:?}, worst cross-track {worst_xt:.2} m");
    assert!((lp.along_speed_m_s - 4.0).abs() < 0.5, "{lp:?}");
    assert!(worst_xt < 0.5, "{worst_xt}");
    // A hold clears the progress (at the next position-loop tick, ≤ 10 ms).
    cl.run(
        &FlightTask::Hold {
            pos_ned_m: to,
            yaw_rad: None,
        },
        0.02,
        |_| {},
    );
    assert!(cl.controller.line_progress().is_none());
}
