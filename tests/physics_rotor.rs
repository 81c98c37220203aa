//! Rotor inflow validation (issue 13 §1): the model (seed 002 (15) + Glauert inflow,
//! `src/world/rotor.rs`, `inflow.rs`) against an independent BEMT reference
//! (`tests/support/bemt.rs`) and the published propeller data quoted in docs/validation.md.
//!
//! `cargo test --release --test physics_rotor -- --nocapture --test-threads=1` prints the
//! measured figures.

#[path = "support/bemt.rs"]
mod bemt;

use bemt::Bemt;
use quadsitl::world::rotor::{settled_wrench, BladeConst};
use quadsitl::world::{Airframe, Plant, PlantConfig};
use quadsitl::{Vec3, GRAVITY_M_S2};

/// ±30 % of the reference, as the issue asks.
const BAND: f64 = 0.30;

fn model() -> (Airframe, BladeConst) {
    let a = Airframe::x650();
    let be = a.propeller.blade_element.unwrap();
    let b = BladeConst::new(&be, a.propeller.diameter_m, a.rotors[0].thrust_coeff, 1.225);
    (a, b)
}

/// [N] total thrust of the four rotors of the model at speed `w`, body air velocity `v_air`
/// (FRD), inflow converged.
fn model_thrust(a: &Airframe, b: &BladeConst, w: f64, v_air: Vec3) -> f64 {
    -settled_wrench(&a.rotors, Some(b), None, &[w; 4], &v_air, &Vec3::zeros())
        .force_frd_n
        .z
}

fn within(name: &str, model: f64, reference: f64) {
    let rel = model / reference - 1.0;
    println!(
        "{name}: model {model:.4}, BEMT {reference:.4} ({:+.1} %)",
        100.0 * rel
    );
    assert!(rel.abs() <= BAND, "{name}: {model} vs BEMT {reference}");
}

#[test]
fn axial_climb_thrust_slope_matches_bemt_and_measured_props() {
    let (a, b) = model();
    let r = Bemt::x650();
    let w = a.hover_rotor_speed_rad_s();
    // thrust lost per m/s of axial climb at hover rotor speed, mean over 0..2 m/s, in %/(m/s)
    let t0 = model_thrust(&a, &b, w, Vec3::zeros());
    let t2 = model_thrust(&a, &b, w, Vec3::new(0.0, 0.0, -2.0));
    let slope_model = 100.0 * (1.0 - t2 / t0) / 2.0;
    let slope_ref = 100.0 * (1.0 - r.thrust_n(w, 2.0, 0.0) / r.thrust_n(w, 0.0, 0.0)) / 2.0;
    println!(
        "BEMT solidity calibrated to k at hover: sigma = {:.4}",
        r.sigma
    );
    within("climb thrust slope [%/(m/s)]", slope_model, slope_ref);
    // Published static/wind-tunnel CT(J) of 8-inch props (UIUC Propeller Data Site,
    // Brandt & Selig; figures as quoted in issue 13): 0.2..2.3 %/(m/s) for P/D ~ 0.7,
    // 3..4.7 %/(m/s) for the low-pitch 8x4. The union, widened by 30 %:
    let (lo, hi) = (0.2 * (1.0 - BAND), 4.7 * (1.0 + BAND));
    println!("measured band (widened 30 %): {lo:.2} .. {hi:.2} %/(m/s); P/D 0.7 alone 0.2 .. 2.3");
    assert!((lo..=hi).contains(&slope_model), "{slope_model}");
    // the frozen-inflow model this replaces lost 12.2 %/(m/s); make sure that is gone
    assert!(slope_model < 8.0);
}

#[test]
fn edgewise_thrust_gain_matches_bemt_with_glauert_inflow() {
    let (a, b) = model();
    let r = Bemt::x650();
    let w = a.hover_rotor_speed_rad_s();
    let t0 = model_thrust(&a, &b, w, Vec3::zeros());
    let r0 = r.thrust_n(w, 0.0, 0.0);
    for v in [5.0, 10.0, 15.0] {
        let gain_model = 100.0 * (model_thrust(&a, &b, w, Vec3::new(v, 0.0, 0.0)) / t0 - 1.0);
        let gain_ref = 100.0 * (r.thrust_n(w, 0.0, v) / r0 - 1.0);
        within(
            &format!("edgewise thrust gain at {v} m/s [%]"),
            gain_model,
            gain_ref,
        );
    }
}

#[test]
fn terminal_climb_speeds_under_imposed_rotor_speeds_match_bemt() {
    let (a, _) = model();
    let r = Bemt::x650();
    let wh = a.hover_rotor_speed_rad_s();
    let weight = a.mass_kg * GRAVITY_M_S2;
    let (lin, quad) = (a.drag.linear_n_s_m.z, a.drag.quadratic_cd_area_m2.z);
    for f in [1.05, 1.1, 1.2] {
        let w = f * wh;
        // model: free flight, rotor speeds imposed, 20 s at 1 kHz
        let mut p = Plant::new(
            &a,
            PlantConfig {
                ground: false,
                ..PlantConfig::default()
            },
        );
        p.set_rotor_speeds(&[w; 4]);
        for _ in 0..20_000 {
            p.step_rotor_speeds(&[w; 4], 1e-3);
        }
        let vz = -p.body().vel_ned_m_s.z;
        let az = p.accel_ned_m_s2().z;
        assert!(az.abs() < 1e-3, "not terminal yet: a_z {az}");
        // reference: 4 T(w, V) (anchored to k w^2 at V = 0) = m g + body drag(V)
        let t_static = 4.0 * a.rotors[0].thrust_coeff * w * w;
        let r_static = r.thrust_n(w, 0.0, 0.0);
        let excess = |v: f64| {
            t_static * r.thrust_n(w, v, 0.0) / r_static
                - weight
                - lin * v
                - 0.5 * 1.225 * quad * v * v
        };
        let (mut lo, mut hi) = (0.0, 30.0);
        for _ in 0..50 {
            let m = 0.5 * (lo + hi);
            if excess(m) > 0.0 {
                lo = m;
            } else {
                hi = m;
            }
        }
        within(
            &format!("terminal climb at {f} x hover speed [m/s]"),
            vz,
            0.5 * (lo + hi),
        );
    }
}

#[test]
fn roll_damping_matches_bemt() {
    let (a, b) = model();
    let r = Bemt::x650();
    let w = a.hover_rotor_speed_rad_s();
    // model: rolling moment per roll rate at hover, inflow converged (quasi-steady)
    let p = 0.2;
    let m = |rate: f64| {
        settled_wrench(
            &a.rotors,
            Some(&b),
            None,
            &[w; 4],
            &Vec3::zeros(),
            &Vec3::new(rate, 0.0, 0.0),
        )
        .moment_frd_n_m
        .x
    };
    let lp_model = -(m(p) - m(-p)) / (2.0 * p);
    // reference: a roll rate p moves a hub at y down at p y: dL/dp = -Σ y² dT/dv_down
    let dv = 0.05;
    let dt_dvc = (r.thrust_n(w, dv, 0.0) - r.thrust_n(w, -dv, 0.0)) / (2.0 * dv);
    let dt_dvc = dt_dvc * a.rotors[0].thrust_coeff * w * w / r.thrust_n(w, 0.0, 0.0);
    let lp_ref: f64 = a
        .rotors
        .iter()
        .map(|ro| -dt_dvc * ro.position_frd_m.y.powi(2))
        .sum();
    within("roll damping [N m s/rad]", lp_model, lp_ref);
    let ixx = a.inertia_kg_m2[(0, 0)];
    let gr = a.drag.rotational_n_m_s_rad.x;
    println!(
        "roll damping time constant I_xx/(L_p + gamma_r): model {:.3} s, BEMT {:.3} s",
        ixx / (lp_model + gr),
        ixx / (lp_ref + gr)
    );
}

#[test]
fn ground_effect_adds_thrust_below_about_a_diameter_in_a_hover_at_fixed_rotor_speed() {
    // Hover rotor speed imposed, released at 0.3 m: the ground effect holds it up so it
    // climbs until the gain has faded; at hover speed without ground effect it would stay.
    let a = Airframe::x650();
    let w = a.hover_rotor_speed_rad_s();
    let mut p = Plant::new(&a, PlantConfig::default());
    let mut s = *p.body();
    s.pos_ned_m.z = -0.05;
    p.set_body(s);
    p.set_rotor_speeds(&[w; 4]);
    p.step_rotor_speeds(&[w; 4], 1e-3);
    let gain = -p.rotor_wrench().force_frd_n.z / (a.mass_kg * GRAVITY_M_S2);
    println!(
        "ground effect at 0.25 m rotor height: thrust {:.4} x weight",
        gain
    );
    assert!(gain > 1.005 && gain < 1.03, "{gain}");
    for _ in 0..5000 {
        p.step_rotor_speeds(&[w; 4], 1e-3);
    }
    let z = -p.body().pos_ned_m.z;
    println!("released at 0.05 m: after 5 s at {z:.3} m");
    assert!(z > 0.1);
}

#[test]
fn axial_descent_follows_the_helicopter_branch_smoothly() {
    // Outside momentum theory's validity (vortex-ring state from ~2.6 m/s descent): the
    // model is documented to continue the helicopter branch — thrust rising steadily and
    // smoothly with descent speed, finite, no jumps (docs/model.md §3).
    let (a, b) = model();
    let w = a.hover_rotor_speed_rad_s();
    let t0 = model_thrust(&a, &b, w, Vec3::zeros());
    let mut last = t0;
    for k in 1..=60 {
        let v = 0.25 * k as f64;
        let t = model_thrust(&a, &b, w, Vec3::new(0.0, 0.0, v));
        assert!(
            t.is_finite() && t > last && t - last < 0.02 * t0,
            "{v} m/s: {t}"
        );
        if k % 12 == 0 {
            println!("descent {v} m/s: thrust {:+.1} %", 100.0 * (t / t0 - 1.0));
        }
        last = t;
    }
    // ground effect of the landed x650 (rotor plane 0.20 m up), for docs/model.md
    let g = quadsitl::world::rotor::GroundPlane {
        cg_height_m: quadsitl::world::ground_effect::CG_HEIGHT_LANDED_M,
        down_frd: Vec3::z(),
        rotor_radius_m: b.radius_m,
    };
    let landed = -settled_wrench(
        &a.rotors,
        Some(&b),
        Some(&g),
        &[w; 4],
        &Vec3::zeros(),
        &Vec3::zeros(),
    )
    .force_frd_n
    .z;
    println!(
        "landed: ground effect {:+.2} %",
        100.0 * (landed / t0 - 1.0)
    );
}
