//! Closed-loop hover quality (x650, plant + sensors + estimator + controller at 1 kHz).
use quadsitl::autopilot::control::scenarios::{hover, yaw_turn};
use quadsitl::autopilot::params::ParamStore;
use quadsitl::world::Airframe;
use quadsitl::Vec3;

#[test]
fn hover_calm_30s_rms_below_5cm() {
    let (rms, tr) = hover(
        &Airframe::x650(),
        &ParamStore::default(),
        Vec3::zeros(),
        0.0,
        30.0,
    );
    println!("hover calm RMS {rms:.4} m");
    assert!(rms < 0.05, "RMS {rms} m");
    assert!(!tr.any_nan());
}

#[test]
fn hover_in_5m_s_wind_with_gusts_rms_below_half_metre() {
    // 5 m/s mean wind from the west (blowing east) with 1.5 m/s gusts (σ).
    let (rms, tr) = hover(
        &Airframe::x650(),
        &ParamStore::default(),
        Vec3::new(0.0, 5.0, 0.0),
        1.5,
        30.0,
    );
    println!("hover wind RMS {rms:.4} m");
    assert!(rms < 0.5, "RMS {rms} m");
    assert!(!tr.any_nan());
}

#[test]
fn yaw_90_deg_while_holding_stays_within_30cm() {
    let (max_err, tr) = yaw_turn(
        &Airframe::x650(),
        &ParamStore::default(),
        std::f64::consts::FRAC_PI_2,
        6.0,
    );
    let yaw_end = tr.rows.last().map(|r| r.euler_rad[2]).unwrap_or(0.0);
    println!(
        "yaw turn max position error {max_err:.3} m, final yaw {:.2} deg",
        yaw_end.to_degrees()
    );
    assert!(max_err < 0.3, "max error {max_err} m");
    assert!(
        (yaw_end - std::f64::consts::FRAC_PI_2).abs() < 2f64.to_radians(),
        "yaw {yaw_end}"
    );
}
