//! Closed-loop step responses (x650, calm air, 1 kHz).
use quadsitl::autopilot::control::scenarios::{position_step, roll_step};
use quadsitl::autopilot::params::ParamStore;
use quadsitl::world::Airframe;
use quadsitl::Vec3;

#[test]
fn horizontal_10m_step_overshoot_and_settling() {
    let p = ParamStore::default();
    let (m, tr) = position_step(&Airframe::x650(), &p, Vec3::new(10.0, 0.0, 0.0), 12.0);
    println!(
        "10 m step: {m:?}, max tilt {:.1} deg",
        tr.max_tilt_rad().to_degrees()
    );
    assert!(m.overshoot <= 0.10, "overshoot {}", m.overshoot);
    assert!(m.settle_2pct_s <= 6.0, "settle {}", m.settle_2pct_s);
    assert!(tr.max_tilt_rad() <= p.get("MPC_TILTMAX_AIR").to_radians());
    assert!(!tr.any_nan());
}

#[test]
fn climb_5m_step_overshoot_and_settling() {
    let (m, tr) = position_step(
        &Airframe::x650(),
        &ParamStore::default(),
        Vec3::new(0.0, 0.0, -5.0),
        10.0,
    );
    println!("5 m climb: {m:?}");
    assert!(m.overshoot <= 0.05, "overshoot {}", m.overshoot);
    assert!(m.settle_2pct_s <= 5.0, "settle {}", m.settle_2pct_s);
    assert!(!tr.any_nan());
}

#[test]
fn roll_20deg_step_rise_and_overshoot() {
    let (m, tr) = roll_step(
        &Airframe::x650(),
        &ParamStore::default(),
        20f64.to_radians(),
        1.5,
    );
    println!("20 deg roll step: {m:?}");
    assert!(m.rise_10_90_s <= 0.3, "rise {}", m.rise_10_90_s);
    assert!(m.overshoot <= 0.15, "overshoot {}", m.overshoot);
    assert!(!tr.any_nan());
}

#[test]
fn tilt_limit_holds_when_the_position_loop_asks_for_more() {
    // A 40 m step with an acceleration limit far above what 25 deg of tilt can give.
    let mut p = ParamStore::default();
    p.set("MPC_TILTMAX_AIR", 25.0).unwrap();
    p.set("MPC_ACC_HOR_MAX", 15.0).unwrap();
    let (m, tr) = position_step(&Airframe::x650(), &p, Vec3::new(40.0, 0.0, 0.0), 20.0);
    let max_tilt = tr.max_tilt_rad().to_degrees();
    let max_sp_tilt = tr
        .rows
        .iter()
        .map(|r| quadsitl::Quat::from_euler_angles(r.euler_sp_rad[0], r.euler_sp_rad[1], 0.0))
        .map(|q| (q * Vec3::z()).z.clamp(-1.0, 1.0).acos().to_degrees())
        .fold(0.0, f64::max);
    println!("40 m step at 25 deg limit: {m:?}, max tilt {max_tilt:.2} deg, setpoint {max_sp_tilt:.2} deg");
    assert!(max_sp_tilt <= 25.0 + 1e-6, "setpoint tilt {max_sp_tilt}");
    assert!(max_tilt <= 25.0, "tilt {max_tilt}");
    assert!(m.overshoot <= 0.10);
}
