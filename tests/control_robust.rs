//! Closed-loop robustness: NaN, ±inf and 1e30 in every field of every task never reach
//! a stage; the vehicle holds where it was and never outputs NaN (x650, 1 kHz).
use quadsitl::autopilot::control::scenarios::{record, settled, START_Z_M};
use quadsitl::autopilot::control::{FlightTask, StickMode};
use quadsitl::autopilot::params::ParamStore;
use quadsitl::world::{Airframe, PlantConfig};
use quadsitl::{Quat, Vec3};

fn bad_tasks(b: f64) -> Vec<FlightTask> {
    let v = Vec3::new(b, 1.0, -b);
    vec![
        FlightTask::Hold {
            pos_ned_m: v,
            yaw_rad: None,
        },
        FlightTask::Hold {
            pos_ned_m: Vec3::zeros(),
            yaw_rad: Some(b),
        },
        FlightTask::Line {
            from_ned_m: Vec3::zeros(),
            to_ned_m: v,
            cruise_m_s: 5.0,
            end_m_s: 0.0,
            yaw_rad: None,
        },
        FlightTask::Line {
            from_ned_m: Vec3::zeros(),
            to_ned_m: Vec3::x(),
            cruise_m_s: b,
            end_m_s: b,
            yaw_rad: Some(b),
        },
        FlightTask::Takeoff {
            xy_ned_m: [b, 0.0],
            alt_ned_z_m: b,
            yaw_rad: None,
        },
        FlightTask::Land {
            xy_ned_m: Some([0.0, b]),
            descent_m_s: b,
            yaw_rad: Some(b),
        },
        FlightTask::Trajectory {
            pos_ned_m: Some(v),
            vel_ned_m_s: None,
            accel_ned_m_s2: None,
            yaw_rad: None,
            yaw_rate_rad_s: None,
        },
        FlightTask::Trajectory {
            pos_ned_m: None,
            vel_ned_m_s: Some(v),
            accel_ned_m_s2: Some(v),
            yaw_rad: None,
            yaw_rate_rad_s: Some(b),
        },
        FlightTask::Attitude {
            att: Some(Quat::new_unchecked(nalgebra::Quaternion::new(
                b, 0.0, 0.0, 0.0,
            ))),
            rate_frd_rad_s: None,
            thrust: 0.5,
        },
        FlightTask::Attitude {
            att: None,
            rate_frd_rad_s: Some(v),
            thrust: b,
        },
        FlightTask::Manual {
            roll: b,
            pitch: b,
            yaw: b,
            throttle: b,
            mode: StickMode::Position,
        },
        FlightTask::Manual {
            roll: 0.0,
            pitch: 0.0,
            yaw: 0.0,
            throttle: b,
            mode: StickMode::Stabilized,
        },
    ]
}

#[test]
fn non_finite_and_huge_setpoints_hold_position_and_never_nan() {
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let here = Vec3::new(0.0, 0.0, START_Z_M);
    let tilt_max = p.get("MPC_TILTMAX_AIR").to_radians();
    let mut worst: f64 = 0.0;
    for b in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e30, -1e30] {
        for task in bad_tasks(b) {
            let tr = record(&mut cl, &task, 0.5, 5);
            assert!(!tr.any_nan(), "NaN for {task:?}");
            for r in &tr.rows {
                assert!(
                    r.motor_cmd.iter().all(|m| (0.0..=1.0).contains(m)),
                    "{task:?}"
                );
                assert!(r.tilt_rad <= tilt_max, "tilt {} for {task:?}", r.tilt_rad);
            }
            let err = (cl.body().pos_ned_m - here).norm();
            worst = worst.max(err);
            assert!(err < 0.3, "moved {err} m for {task:?}");
        }
    }
    println!("largest distance from the hold point: {worst:.3} m");
}
