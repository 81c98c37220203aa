use quadsitl::autopilot::control::scenarios::*;
use quadsitl::world::Airframe;
use quadsitl::Vec3;
fn main() {
    let a = Airframe::x650();
    let mut p = quadsitl::autopilot::params::ParamStore::default();
    for kv in std::env::args().skip(1) {
        let (k, v) = kv.split_once('=').unwrap();
        p.set(k, v.parse().unwrap()).unwrap();
    }
    println!(
        "mass {} hover w {} wmax {}",
        a.mass_kg,
        a.hover_rotor_speed_rad_s(),
        a.max_rotor_speed_rad_s
    );
    let (rms, tr) = hover(&a, &p, Vec3::zeros(), 0.0, 30.0);
    println!("hover calm rms {rms:.4} nan {}", tr.any_nan());
    let (rms, _) = hover(&a, &p, Vec3::new(0.0, 5.0, 0.0), 1.5, 30.0);
    println!("hover wind rms {rms:.4}");
    let (m, tr) = position_step(&a, &p, Vec3::new(10.0, 0.0, 0.0), 12.0);
    println!("xy step {m:?} tilt {:.1}", tr.max_tilt_rad().to_degrees());
    let (m, _) = position_step(&a, &p, Vec3::new(0.0, 0.0, -5.0), 10.0);
    println!("climb {m:?}");
    let (m, _) = roll_step(&a, &p, 20f64.to_radians(), 1.5);
    println!("roll {m:?}");
    let (r, tr) = line(&a, &p, 200.0, 10.0, Vec3::zeros(), 0.0);
    println!("line calm {r:?} tilt {:.1}", tr.max_tilt_rad().to_degrees());
    let (r, _) = line(&a, &p, 200.0, 10.0, Vec3::new(0.0, 5.0, 0.0), 1.0);
    println!("line wind {r:?}");
    let (e, _) = yaw_turn(&a, &p, std::f64::consts::FRAC_PI_2, 6.0);
    println!("yaw err {e:.3}");
    let (r, _) = takeoff_land(&a, &p);
    println!("tko/land {r:?}");
}
#[allow(dead_code)]
fn x() {}
