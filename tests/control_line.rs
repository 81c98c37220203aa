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
