//! Motor and propulsion validation: seed 000 steady state and linearised poles, seed 002
//! §8 propulsion figures.

use quadsitl::world::airframe::MotorModel;
use quadsitl::world::{Airframe, BodyState, Plant, PlantConfig};

const RPM: f64 = 2.0 * std::f64::consts::PI / 60.0;

fn free_flight(af: &Airframe) -> Plant {
    Plant::new(
        af,
        PlantConfig {
            ground: false,
            ..PlantConfig::default()
        },
    )
}

#[test]
fn steady_speed_equals_analytic_root_of_seed000_equations() {
    for model in [MotorModel::Dc, MotorModel::FirstOrder] {
        let mut af = Airframe::x650();
        af.motor.model = model;
        for u in [6.0, 9.0, 12.0, 18.0] {
            let mut p = free_flight(&af);
            for _ in 0..3000 {
                p.step_voltages(&[u; 4], 1e-3);
            }
            let w = p.rotor_speed_rad_s()[0];
            let root = af.steady_rotor_speed_rad_s(u);
            println!("{model:?} u = {u} V: simulated {w:.6} rad/s, analytic root {root:.6} rad/s");
            assert!((w - root).abs() <= 1e-9 * root, "{w} vs {root}");
        }
    }
}

/// Normalised step response of `K/((s-p1)(s-p2))`: 1 - (p2 e^{p1 t} - p1 e^{p2 t})/(p2 - p1).
fn two_pole_step(p1: f64, p2: f64, t: f64) -> f64 {
    1.0 - (p2 * (p1 * t).exp() - p1 * (p2 * t).exp()) / (p2 - p1)
}

fn step_response(af: &Airframe, dt: f64, du: f64, t_end: f64) -> Vec<(f64, f64)> {
    let w0 = af.hover_rotor_speed_rad_s();
    let u0 = af.steady_motor_voltage_v(w0);
    let mut p = free_flight(af);
    p.set_rotor_speeds(&[w0; 4]);
    let mut out = vec![(0.0, 0.0)];
    let n = (t_end / dt).round() as usize;
    for j in 1..=n {
        p.step_voltages(&[u0 + du; 4], dt);
        out.push((j as f64 * dt, p.rotor_speed_rad_s()[0] - w0));
    }
    out
}

#[test]
fn step_response_has_the_two_real_poles_of_the_seed000_linearisation() {
    let af = Airframe::x650();
    let w0 = af.hover_rotor_speed_rad_s();
    let (p_slow, p_fast) = af.motor_poles(w0);
    println!("x650 motor linearised at w0 = {w0:.1} rad/s: poles {p_slow:.3} and {p_fast:.1} 1/s (seed 000's own motor: -11.9, -166.1)");
    assert!(p_slow < 0.0 && p_fast < p_slow);
    let du = 0.01; // V: small step, linear regime
                   // steady-state gain of the linearised system: dw/du = Kphi / (R b + Kphi^2)
    let r = af.motor_circuit_resistance_ohm();
    let kphi = af.motor.kphi_v_s_rad;
    let b = 2.0 * af.rotors[0].torque_coeff * w0 + af.motor.friction_n_m_s_rad;
    let dw_ss = du * kphi / (r * b + kphi * kphi);
    for (dt, tol) in [(1e-5, 0.002), (1e-3, 0.02)] {
        let resp = step_response(&af, dt, du, 0.25);
        let mut max_err = 0.0f64;
        for &(t, dw) in &resp {
            let e = (dw / dw_ss - two_pole_step(p_slow, p_fast, t)).abs();
            max_err = max_err.max(e);
        }
        println!("dt = {dt:e} s: max |response - two-pole prediction| = {max_err:.2e} of the step");
        assert!(max_err < tol, "dt {dt}: {max_err}");
        if dt == 1e-5 {
            // slow pole from the decay of the remaining error between 0.05 s and 0.15 s
            let at = |t: f64| resp[(t / dt).round() as usize].1;
            let fitted = ((dw_ss - at(0.15)) / (dw_ss - at(0.05))).ln() / 0.10;
            let rel = (fitted - p_slow).abs() / p_slow.abs();
            println!("fitted slow pole {fitted:.3} 1/s (rel err {rel:.2e})");
            assert!(rel < 0.01);
            // fast pole: a one-pole model (slow pole only) misses the response by far more
            // than the two-pole prediction does.
            let one_pole_err = resp
                .iter()
                .map(|&(t, dw)| (dw / dw_ss - (1.0 - (p_slow * t).exp())).abs())
                .fold(0.0, f64::max);
            println!("one-pole model error {one_pole_err:.2e} of the step");
            assert!(one_pole_err > 20.0 * max_err);
        }
    }
}

#[test]
fn thrust_at_10000_rpm_matches_seed002() {
    let af = Airframe::x650();
    let mut p = free_flight(&af);
    let w = 10_000.0 * RPM;
    p.set_rotor_speeds(&[w; 4]);
    p.step_rotor_speeds(&[w; 4], 1e-3);
    let thrust = -p.rotor_wrench().force_frd_n.z / 4.0;
    println!("thrust per rotor at 10,000 rpm: {thrust:.3} N (seed 002 §8: about 6.5 N)");
    assert!((thrust - 6.5).abs() / 6.5 < 0.05);
}

#[test]
fn top_speed_on_full_battery_matches_seed002() {
    let af = Airframe::x650();
    let mut p = Plant::new(&af, PlantConfig::default());
    // thrust stand: full command, vehicle held at rest, 2 s
    for _ in 0..2000 {
        p.step(&[1.0; 4], 1e-3);
        p.set_body(BodyState::default());
    }
    let rpm = p.rotor_speed_rad_s()[0] / RPM;
    let b = p.battery();
    println!(
        "full command, full 5S pack: {rpm:.0} rpm at {:.2} V, {:.1} A (seed 002 §8: 12,180 rpm at about 20 V)",
        b.voltage_v, b.current_a
    );
    assert!((rpm - 12_180.0).abs() / 12_180.0 < 0.05);
    assert!((b.voltage_v - 20.0).abs() < 1.0);
}

#[test]
fn derived_hover_command_holds_the_vehicle_through_esc_motor_and_battery() {
    let af = Airframe::x650();
    let c = af.hover_command_full_battery();
    let mut p = free_flight(&af);
    p.set_rotor_speeds(&[af.hover_rotor_speed_rad_s(); 4]);
    for _ in 0..3000 {
        p.step(&[c; 4], 1e-3);
    }
    let az = p.accel_ned_m_s2().z;
    let vz = p.body().vel_ned_m_s.z;
    let b = p.battery();
    println!(
        "hover command {c:.4}: after 3 s a_z {az:.2e} m/s^2, v_z {vz:.2e} m/s, {:.2} V {:.2} A, w {:.2} rad/s",
        b.voltage_v,
        b.current_a,
        p.rotor_speed_rad_s()[0]
    );
    assert!(az.abs() < 0.01, "{az}");
    assert!(vz.abs() < 0.05, "{vz}");
}

/// A rotor spun down from hover stops exactly (speed 0, never a subnormal float: those
/// cost a microcode assist per operation) within a minute, and stays stopped.
#[test]
fn a_spun_down_rotor_stops_exactly() {
    for model in [MotorModel::Dc, MotorModel::FirstOrder] {
        let mut af = Airframe::x650();
        af.motor.model = model;
        let mut p = free_flight(&af);
        p.set_rotor_speeds(&[af.hover_rotor_speed_rad_s(); 4]);
        let mut stopped_at = None;
        for k in 0..60_000 {
            p.step(&[0.0; 4], 1e-3);
            for w in p.rotor_speed_rad_s() {
                assert!(
                    w == 0.0 || w.is_normal(),
                    "{model:?}: speed {w:e} at step {k}"
                );
            }
            if stopped_at.is_none() && p.rotor_speed_rad_s() == [0.0; 4] {
                stopped_at = Some(k);
            }
        }
        assert!(stopped_at.is_some(), "{model:?}: still turning after 60 s");
        assert_eq!(p.rotor_speed_rad_s(), [0.0; 4]);
    }
}
