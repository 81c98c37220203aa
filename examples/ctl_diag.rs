use quadsitl::autopilot::control::scenarios::*;
use quadsitl::autopilot::control::FlightTask;
use quadsitl::world::Airframe;
use quadsitl::Vec3;
fn main() {
    let a = Airframe::x650();
    let mut cl = settled(
        &a,
        &quadsitl::autopilot::params::ParamStore::default(),
        plant_cfg(Vec3::zeros(), 0.0),
        0.0,
    );
    let target = Vec3::new(0.0, 0.0, START_Z_M);
    for k in 0..200 {
        cl.run(
            &FlightTask::Hold {
                pos_ned_m: target,
                yaw_rad: Some(0.0),
            },
            0.1,
            |_| {},
        );
        if k % 10 == 0 || k < 10 {
            let b = cl.body();
            let (r, p, y) = b.att.euler_angles();
            let (er, ep, ey) = cl.est.att.euler_angles();
            println!("t {:.1} pos {:.3?} est {:.3?} vel {:.3?} estv {:.3?} att {:.2} {:.2} {:.2} est {:.2} {:.2} {:.2} cmd {:.3?} thr {:.3}", cl.time_s(), b.pos_ned_m.as_slice(), cl.est.pos_ned_m.as_slice(), b.vel_ned_m_s.as_slice(), cl.est.vel_ned_m_s.as_slice(), r.to_degrees(),p.to_degrees(),y.to_degrees(), er.to_degrees(),ep.to_degrees(),ey.to_degrees(), cl.out.motor_cmd, cl.out.thrust_sp);
        }
    }
}
