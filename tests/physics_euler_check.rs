//! seed 000 §4 "Dynamic model checking": an independent Euler-angle (ZYX) formulation is
//! integrated beside the quaternion plant with the same motor voltages 9, 9.1, 8.9, 9.2 V;
//! attitude and velocity must agree to <= 1e-8 while the Euler model is away from its
//! gimbal lock (seed 000 compares "before 10 s" for the same reason).

use quadsitl::world::{Airframe, Plant, PlantConfig};
use quadsitl::{Mat3, Vec3, GRAVITY_M_S2};

/// Euler-angle state: position, velocity (NED), (roll, pitch, yaw) ZYX, body rates.
#[derive(Clone, Copy)]
struct E {
    p: Vec3,
    v: Vec3,
    a: Vec3,
    w: Vec3,
}

/// seed 000 DCM R = Rz(psi) Ry(theta) Rx(phi) (body -> world), seed 003 (2).
fn dcm(a: &Vec3) -> Mat3 {
    let (sf, cf) = a.x.sin_cos();
    let (st, ct) = a.y.sin_cos();
    let (sp, cp) = a.z.sin_cos();
    Mat3::new(
        ct * cp,
        sf * st * cp - cf * sp,
        cf * st * cp + sf * sp,
        ct * sp,
        sf * st * sp + cf * cp,
        cf * st * sp - sf * cp,
        -st,
        sf * ct,
        cf * ct,
    )
}

struct Params {
    m: f64,
    ix: f64,
    iy: f64,
    iz: f64,
    lin: Vec3,
    quad: Vec3,
    rot: Vec3,
}

fn deriv(c: &Params, f_b: &Vec3, m_b: &Vec3, h: &Vec3, s: &E) -> E {
    let r = dcm(&s.a);
    let va = r.transpose() * s.v;
    let drag = Vec3::new(
        -c.lin.x * va.x - c.quad.x * va.x * va.x.abs(),
        -c.lin.y * va.y - c.quad.y * va.y * va.y.abs(),
        -c.lin.z * va.z - c.quad.z * va.z * va.z.abs(),
    );
    let acc = Vec3::new(0.0, 0.0, GRAVITY_M_S2) + r * (f_b + drag) / c.m;
    let (sf, cf) = s.a.x.sin_cos();
    let (p, q, rr) = (s.w.x, s.w.y, s.w.z);
    let tt = s.a.y.tan();
    let ct = s.a.y.cos();
    // seed 003 (3): Euler-angle rates from body rates
    let ad = Vec3::new(
        p + sf * tt * q + cf * tt * rr,
        cf * q - sf * rr,
        (sf * q + cf * rr) / ct,
    );
    // seed 001 (4-16)/(4-20) component form, with the rotor momentum h = (0, 0, hz)
    let wd = Vec3::new(
        (m_b.x - c.rot.x * p + (c.iy - c.iz) * q * rr - q * h.z) / c.ix,
        (m_b.y - c.rot.y * q + (c.iz - c.ix) * p * rr + p * h.z) / c.iy,
        (m_b.z - c.rot.z * rr + (c.ix - c.iy) * p * q) / c.iz,
    );
    E {
        p: s.v,
        v: acc,
        a: ad,
        w: wd,
    }
}

fn add(s: &E, k: &E, h: f64) -> E {
    E {
        p: s.p + k.p * h,
        v: s.v + k.v * h,
        a: s.a + k.a * h,
        w: s.w + k.w * h,
    }
}

fn rk4(c: &Params, f: &Vec3, m: &Vec3, h: &Vec3, s: &E, dt: f64) -> E {
    let k1 = deriv(c, f, m, h, s);
    let k2 = deriv(c, f, m, h, &add(s, &k1, dt / 2.0));
    let k3 = deriv(c, f, m, h, &add(s, &k2, dt / 2.0));
    let k4 = deriv(c, f, m, h, &add(s, &k3, dt));
    E {
        p: s.p + (k1.p + 2.0 * k2.p + 2.0 * k3.p + k4.p) * dt / 6.0,
        v: s.v + (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v) * dt / 6.0,
        a: s.a + (k1.a + 2.0 * k2.a + 2.0 * k3.a + k4.a) * dt / 6.0,
        w: s.w + (k1.w + 2.0 * k2.w + 2.0 * k3.w + k4.w) * dt / 6.0,
    }
}

struct Outcome {
    t_compared: f64,
    max_pitch_deg: f64,
    max_att: f64,
    max_vel: f64,
    max_rate: f64,
}

/// Run both models for up to `t_end` s, stopping when the Euler pitch reaches `pitch_limit_deg`.
fn compare(af: &Airframe, t_end: f64, pitch_limit_deg: f64) -> Outcome {
    let i = af.inertia_kg_m2;
    assert!(
        i[(0, 1)].abs() + i[(0, 2)].abs() + i[(1, 2)].abs() < 1e-15,
        "x650 inertia is diagonal"
    );
    let c = Params {
        m: af.mass_kg,
        ix: i[(0, 0)],
        iy: i[(1, 1)],
        iz: i[(2, 2)],
        lin: af.drag.linear_n_s_m,
        quad: af.drag.quadratic_cd_area_m2 * (0.5 * 1.225),
        rot: af.drag.rotational_n_m_s_rad,
    };
    let mut plant = Plant::new(
        af,
        PlantConfig {
            ground: false,
            ..PlantConfig::default()
        },
    );
    let mut e = E {
        p: Vec3::zeros(),
        v: Vec3::zeros(),
        a: Vec3::zeros(),
        w: Vec3::zeros(),
    };
    let u = [9.0, 9.1, 8.9, 9.2]; // seed 000 §4
    let dt = 1e-3;
    let mut o = Outcome {
        t_compared: 0.0,
        max_pitch_deg: 0.0,
        max_att: 0.0,
        max_vel: 0.0,
        max_rate: 0.0,
    };
    let n = (t_end / dt).round() as usize;
    for _ in 0..n {
        plant.step_voltages(&u, dt);
        let wr = *plant.rotor_wrench();
        e = rk4(
            &c,
            &wr.force_frd_n,
            &wr.moment_frd_n_m,
            &wr.momentum_frd,
            &e,
            dt,
        );
        if e.a.y.abs().to_degrees() > pitch_limit_deg {
            break;
        }
        let b = plant.body();
        let rq = b.att.to_rotation_matrix().into_inner();
        o.max_att = o.max_att.max((rq - dcm(&e.a)).amax());
        o.max_vel = o.max_vel.max((b.vel_ned_m_s - e.v).amax());
        o.max_rate = o.max_rate.max((b.rate_frd_rad_s - e.w).amax());
        o.max_pitch_deg = o.max_pitch_deg.max(e.a.y.abs().to_degrees());
        o.t_compared = plant.time_s();
    }
    println!(
        "compared {:.3} s, max |pitch| {:.1} deg, max |dR| {:.3e}, max |dv| {:.3e} m/s, max |dOmega| {:.3e} rad/s",
        o.t_compared, o.max_pitch_deg, o.max_att, o.max_vel, o.max_rate
    );
    o
}

#[test]
fn seed000_euler_and_quaternion_models_agree_for_10_s() {
    // The x650 as it is (blade-element corrections off so the rotor loads do not depend on
    // the body state). With these voltages its pitch stays below ~64 deg, so the Euler
    // model stays clear of its singularity for the whole 10 s; the guard stops the
    // comparison at 85 deg should a parameter change ever tumble it through.
    let mut af = Airframe::x650();
    af.propeller.blade_element = None;
    let o = compare(&af, 10.0, 85.0);
    assert!(
        (o.t_compared - 10.0).abs() < 1e-9,
        "compared only {} s",
        o.t_compared
    );
    assert!(
        o.max_pitch_deg > 30.0,
        "the check must exercise large angles"
    );
    assert!(o.max_att <= 1e-8, "attitude {:e}", o.max_att);
    assert!(o.max_vel <= 1e-8, "velocity {:e}", o.max_vel);
    assert!(o.max_rate <= 1e-8, "rate {:e}", o.max_rate);
}
