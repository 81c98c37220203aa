//! Rigid-body validation: hover, seed 001 (5-4) closed forms, angular accelerations,
//! torque-free tumble.

use quadsitl::world::{Airframe, BodyState, Plant, PlantConfig};
use quadsitl::{Quat, Vec3, GRAVITY_M_S2};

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
fn hover_holds_position_for_10_s_with_drag_on() {
    let af = Airframe::x650(); // drag and blade-element corrections on
    let w = af.hover_rotor_speed_rad_s();
    let mut p = free_flight(&af);
    p.set_rotor_speeds(&[w; 4]);
    for _ in 0..10_000 {
        p.step_rotor_speeds(&[w; 4], 1e-3);
    }
    let drift = p.body().pos_ned_m.norm();
    let tilt = p.body().att.angle();
    println!(
        "hover at {w:.4} rad/s: drift after 10 s {drift:.3e} m, attitude change {tilt:.3e} rad"
    );
    assert!(drift < 1e-3, "drift {drift} m");
    assert!(tilt < 1e-9, "attitude {tilt}");
}

/// seed 001 (5-4) in NED: z'' = g - U1/m (level attitude), U1 = k sum w^2.
#[test]
fn free_fall_and_vertical_thrust_steps_match_seed001_closed_form() {
    let mut af = Airframe::x650();
    af.propeller.blade_element = None; // seed 001 (4-21): thrust b w^2 only
    af.drag.linear_n_s_m = Vec3::zeros(); // seed 001 assumption (3): no air resistance
    af.drag.quadratic_cd_area_m2 = Vec3::zeros();
    let m = af.mass_kg;
    let k = af.rotors[0].thrust_coeff;
    let dt = 1e-3;
    let mut p = free_flight(&af);
    // segments: (duration s, rotor speed rad/s)
    let segments = [
        (2.0, 0.0),
        (1.5, 900.0),
        (1.0, 750.0),
        (2.0, 600.0),
        (1.0, 1100.0),
    ];
    let (mut z, mut vz) = (0.0, 0.0);
    let mut max_err_z = 0.0f64;
    let mut max_err_v = 0.0f64;
    for (dur, w) in segments {
        let acc = GRAVITY_M_S2 - 4.0 * k * w * w / m;
        let n = (dur / dt) as usize;
        p.set_rotor_speeds(&[w; 4]);
        for j in 1..=n {
            p.step_rotor_speeds(&[w; 4], dt);
            let t = j as f64 * dt;
            let ze = z + vz * t + 0.5 * acc * t * t;
            let ve = vz + acc * t;
            max_err_z = max_err_z.max((p.body().pos_ned_m.z - ze).abs());
            max_err_v = max_err_v.max((p.body().vel_ned_m_s.z - ve).abs());
        }
        let t = n as f64 * dt;
        z += vz * t + 0.5 * acc * t * t;
        vz += acc * t;
    }
    println!("seed 001 (5-4): max |z - z_closed| {max_err_z:.3e} m, max |vz - vz_closed| {max_err_v:.3e} m/s over 7.5 s, final z {z:.3} m");
    assert!(max_err_z < 1e-9 * z.abs().max(1.0), "{max_err_z}");
    assert!(max_err_v < 1e-9 * vz.abs().max(1.0), "{max_err_v}");
    let xy = p.body().pos_ned_m.xy().norm();
    assert!(xy < 1e-12, "lateral {xy}");
}

#[test]
fn angular_accelerations_from_differential_speeds_equal_moment_over_inertia() {
    let mut af = Airframe::x650();
    af.propeller.blade_element = None;
    let wh = af.hover_rotor_speed_rad_s();
    let k = af.rotors[0].thrust_coeff;
    let d = af.rotors[0].torque_coeff;
    let i = af.inertia_kg_m2;
    let dw = 50.0;
    // PX4 quad X: 1 FR CCW, 2 RL CCW, 3 FL CW, 4 RR CW
    let cases: [(&str, [f64; 4], usize); 3] = [
        ("roll", [wh - dw, wh + dw, wh + dw, wh - dw], 0), // left side faster -> roll right
        ("pitch", [wh + dw, wh - dw, wh + dw, wh - dw], 1), // front faster -> pitch up
        ("yaw", [wh + dw, wh + dw, wh - dw, wh - dw], 2),  // CCW faster -> yaw right
    ];
    let dt = 1e-4;
    for (name, w, axis) in cases {
        let mut p = free_flight(&af);
        p.set_rotor_speeds(&w);
        p.step_rotor_speeds(&w, dt);
        let alpha = p.body().rate_frd_rad_s[axis] / dt;
        // independent moment from the geometry, seed 001 (4-22) generalised to X
        let mut mom = Vec3::zeros();
        for (r, wi) in af.rotors.iter().zip(w) {
            let t = k * wi * wi;
            let pos = r.position_frd_m;
            mom += Vec3::new(-pos.y * t, pos.x * t, -r.spin * d * wi * wi);
        }
        let expect = mom[axis] / i[(axis, axis)];
        let rel = (alpha - expect).abs() / expect.abs();
        println!("{name}: measured {alpha:.5} rad/s^2, M/I {expect:.5} rad/s^2, rel err {rel:.2e}");
        assert!(expect > 0.0);
        assert!(rel < 0.01, "{name}: {alpha} vs {expect}");
        // the other axes stay (almost) untouched
        for other in 0..3 {
            if other != axis {
                assert!(p.body().rate_frd_rad_s[other].abs() / dt < 1e-6 * expect.abs());
            }
        }
    }
}

#[test]
fn torque_free_tumble_conserves_momentum_and_energy_and_flips() {
    let mut af = Airframe::x650();
    af.drag.rotational_n_m_s_rad = Vec3::zeros();
    af.inertia_kg_m2 = quadsitl::Mat3::from_diagonal(&Vec3::new(0.02, 0.03, 0.045));
    let inertia = af.inertia_kg_m2;
    let mut p = free_flight(&af);
    let w0 = Vec3::new(1e-3, 2.0, 1e-3); // spin about the intermediate axis
    p.set_body(BodyState {
        pos_ned_m: Vec3::new(0.0, 0.0, -100.0),
        vel_ned_m_s: Vec3::zeros(),
        att: Quat::identity(),
        rate_frd_rad_s: w0,
    });
    let l_world = |p: &Plant| {
        p.body()
            .att
            .transform_vector(&(inertia * p.body().rate_frd_rad_s))
    };
    let energy = |p: &Plant| {
        0.5 * p
            .body()
            .rate_frd_rad_s
            .dot(&(inertia * p.body().rate_frd_rad_s))
    };
    let (l0, e0) = (l_world(&p), energy(&p));
    let (mut max_dl, mut max_de) = (0.0f64, 0.0f64);
    let mut flips = 0;
    let mut sign = w0.y.signum();
    for _ in 0..60_000 {
        p.step_rotor_speeds(&[0.0; 4], 1e-3);
        max_dl = max_dl.max((l_world(&p) - l0).norm() / l0.norm());
        max_de = max_de.max((energy(&p) - e0).abs() / e0);
        let s = p.body().rate_frd_rad_s.y.signum();
        if s != sign {
            flips += 1;
            sign = s;
        }
    }
    println!("tumble 60 s: max rel |dL| {max_dl:.3e}, max rel |dE| {max_de:.3e}, intermediate-axis flips {flips}");
    assert!(max_dl <= 1e-9, "{max_dl}");
    assert!(max_de <= 1e-9, "{max_de}");
    assert!(
        flips >= 2,
        "intermediate-axis rate changed sign {flips} times"
    );
}
