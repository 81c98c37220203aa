//! Closed-loop flight behaviours: take-off and landing, manual sticks, offboard
//! trajectories and rates, in-flight parameter changes (x650, 1 kHz).
use quadsitl::autopilot::control::scenarios::{record, settled, takeoff_land, START_Z_M};
use quadsitl::autopilot::control::{FlightTask, StickMode};
use quadsitl::autopilot::params::ParamStore;
use quadsitl::world::{Airframe, PlantConfig};
use quadsitl::Vec3;

fn sticks(roll: f64, pitch: f64, yaw: f64, throttle: f64, mode: StickMode) -> FlightTask {
    FlightTask::Manual {
        roll,
        pitch,
        yaw,
        throttle,
        mode,
    }
}

fn start() -> Vec3 {
    Vec3::new(0.0, 0.0, START_Z_M)
}

#[test]
fn takeoff_climbs_at_tko_speed_and_land_touches_down_gently() {
    let p = ParamStore::default();
    let (r, tr) = takeoff_land(&Airframe::x650(), &p);
    println!("{r:?}");
    let tko = p.get("MPC_TKO_SPEED");
    assert!(
        r.max_climb_m_s <= tko * 1.1 && r.max_climb_m_s >= tko * 0.9,
        "{r:?}"
    );
    assert!((r.max_height_m - 10.0).abs() < 0.3, "{r:?}");
    assert!(r.max_descent_m_s <= 1.0, "{r:?}");
    assert!(
        r.touchdown_speed_m_s <= p.get("MPC_LAND_CRWL") + 0.1,
        "{r:?}"
    );
    assert!(
        r.landed_after_s.is_finite() && r.motors_off && !r.crashed,
        "{r:?}"
    );
    assert!(!tr.any_nan());
}

#[test]
fn manual_position_mode_flies_the_sticks_and_holds_when_centred() {
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let centred = sticks(0.0, 0.0, 0.0, 0.5, StickMode::Position);
    let tr = record(&mut cl, &centred, 5.0, 10);
    let drift = tr
        .rows
        .iter()
        .map(|r| (r.pos_ned_m - start()).norm())
        .fold(0.0, f64::max);
    assert!(drift < 0.1, "centred sticks drift {drift}");
    // Full forward pitch: north at MPC_VEL_MANUAL.
    let fwd = sticks(0.0, 1.0, 0.0, 0.5, StickMode::Position);
    record(&mut cl, &fwd, 8.0, 10);
    let v = cl.body().vel_ned_m_s;
    println!("stick forward velocity {v:?}");
    assert!(
        (v.x - p.get("MPC_VEL_MANUAL")).abs() < 0.5 && v.y.abs() < 0.3,
        "{v:?}"
    );
    // Release: stops and holds where it stopped.
    record(&mut cl, &centred, 6.0, 10);
    let held = cl.body().pos_ned_m;
    let tr = record(&mut cl, &centred, 4.0, 10);
    let move_m = tr
        .rows
        .iter()
        .map(|r| (r.pos_ned_m - held).norm())
        .fold(0.0, f64::max);
    assert!(
        move_m < 0.1 && (held.z - START_Z_M).abs() < 0.3,
        "held {held:?} moved {move_m}"
    );
}

#[test]
fn manual_stabilized_and_altitude_modes() {
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let stab = sticks(0.5, 0.0, 0.0, 0.5, StickMode::Stabilized);
    let tr = record(&mut cl, &stab, 1.0, 10);
    let roll = tr
        .rows
        .last()
        .map(|r| r.euler_rad[0])
        .unwrap_or(0.0)
        .to_degrees();
    let want = 0.5 * p.get("MPC_MAN_TILT_MAX");
    assert!((roll - want).abs() < 1.0, "roll {roll} want {want}");
    // Altitude mode, throttle centred: the height is held while rolling.
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let alt = sticks(0.3, 0.0, 0.0, 0.5, StickMode::Altitude);
    let tr = record(&mut cl, &alt, 4.0, 10);
    let dz = tr
        .rows
        .iter()
        .map(|r| (r.pos_ned_m.z - START_Z_M).abs())
        .fold(0.0, f64::max);
    assert!(dz < 0.3, "altitude error {dz}");
    let up = sticks(0.0, 0.0, 0.0, 1.0, StickMode::Altitude);
    record(&mut cl, &up, 4.0, 10);
    let vz = cl.body().vel_ned_m_s.z;
    assert!((vz + p.get("MPC_Z_VEL_MAX_UP")).abs() < 0.2, "climb {vz}");
    // Yaw stick turns at MPC_MAN_Y_MAX × deflection.
    let yaw = sticks(0.0, 0.0, 0.5, 0.5, StickMode::Altitude);
    record(
        &mut cl,
        &sticks(0.0, 0.0, 0.0, 0.5, StickMode::Altitude),
        2.0,
        10,
    );
    record(&mut cl, &yaw, 1.0, 10);
    let r = cl.body().rate_frd_rad_s.z.to_degrees();
    let want = (0.5 - 0.05) / 0.95 * p.get("MPC_MAN_Y_MAX");
    assert!((r - want).abs() < 0.1 * want, "yaw rate {r} want {want}");
}

#[test]
fn offboard_velocity_and_yaw_rate_are_tracked() {
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let v_sp = Vec3::new(2.0, -1.0, -0.5);
    let task = FlightTask::Trajectory {
        pos_ned_m: None,
        vel_ned_m_s: Some(v_sp),
        accel_ned_m_s2: None,
        yaw_rad: None,
        yaw_rate_rad_s: Some(0.3),
    };
    let tr = record(&mut cl, &task, 5.0, 10);
    let v = cl.body().vel_ned_m_s;
    assert!((v - v_sp).norm() < 0.1, "{v:?}");
    let yaw_rate = cl.body().rate_frd_rad_s.z;
    assert!((yaw_rate - 0.3).abs() < 0.05, "{yaw_rate}");
    assert!(!tr.any_nan());
    // Position + velocity feed-forward: converges onto the point.
    let target = start() + Vec3::new(5.0, 5.0, -2.0);
    let task = FlightTask::Trajectory {
        pos_ned_m: Some(target),
        vel_ned_m_s: None,
        accel_ned_m_s2: None,
        yaw_rad: Some(1.0),
        yaw_rate_rad_s: None,
    };
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    record(&mut cl, &task, 10.0, 10);
    assert!((cl.body().pos_ned_m - target).norm() < 0.1);
    assert!((cl.body().att.euler_angles().2 - 1.0).abs() < 0.02);
}

#[test]
fn offboard_body_rates_are_tracked() {
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let hover = cl.controller.hover_thrust();
    let task = FlightTask::Attitude {
        att: None,
        rate_frd_rad_s: Some(Vec3::new(0.0, 0.0, 1.0)),
        thrust: hover,
    };
    record(&mut cl, &task, 1.0, 10);
    let w = cl.body().rate_frd_rad_s;
    assert!(
        (w.z - 1.0).abs() < 0.05 && w.x.abs() < 0.05 && w.y.abs() < 0.05,
        "{w:?}"
    );
}

#[test]
fn gains_changed_in_flight_take_effect_and_stay_stable() {
    let a = Airframe::x650();
    let mut p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    p.set("MPC_XY_VEL_MAX", 2.0).unwrap();
    cl.controller.apply_params(&p);
    let task = FlightTask::Hold {
        pos_ned_m: start() + Vec3::new(20.0, 0.0, 0.0),
        yaw_rad: None,
    };
    let tr = record(&mut cl, &task, 20.0, 10);
    // The new limit holds while cruising (default MPC_XY_VEL_MAX is 12 m/s: without the
    // change the vehicle would pass 5 m/s here); the velocity integrator, wound up while
    // accelerating, keeps the cruise 1-5 % above the limit for a few seconds ...
    let x0 = start().x;
    let cruise: Vec<f64> = tr
        .rows
        .iter()
        .filter(|r| r.pos_ned_m.x > x0 + 3.0 && r.pos_ned_m.x < x0 + 15.0)
        .map(|r| r.vel_ned_m_s.x)
        .collect();
    assert!(cruise.len() > 100, "{} cruise samples", cruise.len());
    let mean = cruise.iter().sum::<f64>() / cruise.len() as f64;
    assert!((mean - 2.0).abs() < 0.1, "cruise mean {mean} m/s");
    // ... the peak overshoots it by no more than the 10 % a step may overshoot (issue 3's
    // bound; measured 2.09-2.10 m/s, depending on the noise realisation) ...
    let vmax = tr.rows.iter().map(|r| r.vel_ned_m_s.x).fold(0.0, f64::max);
    assert!(vmax <= 2.2 && vmax > 1.9, "vmax {vmax}");
    // ... and the vehicle arrives and stays.
    assert!((cl.body().pos_ned_m.x - (x0 + 20.0)).abs() < 0.1);
}

#[test]
fn idle_outputs_zero() {
    let a = Airframe::x650();
    let mut cl = settled(&a, &ParamStore::default(), PlantConfig::default(), 1.0);
    let o = *cl.step(&FlightTask::Idle);
    assert_eq!(o.motor_cmd, [0.0; 4]);
}

#[test]
fn descending_in_flight_is_not_taken_for_a_landing() {
    let a = Airframe::x650();
    let p = ParamStore::default();
    let mut cl = settled(&a, &p, PlantConfig::default(), 2.0);
    let down = FlightTask::Hold {
        pos_ned_m: start() + Vec3::new(0.0, 0.0, 8.0),
        yaw_rad: None,
    };
    let mut landed = false;
    cl.run(&down, 12.0, |c| landed |= c.controller.landed_detected());
    assert!(!landed);
    assert!((cl.body().pos_ned_m.z - (START_Z_M + 8.0)).abs() < 0.1);
    // A slow offboard descent neither.
    let slow = FlightTask::Trajectory {
        pos_ned_m: None,
        vel_ned_m_s: Some(Vec3::new(0.0, 0.0, 0.1)),
        accel_ned_m_s2: None,
        yaw_rad: None,
        yaw_rate_rad_s: None,
    };
    cl.run(&slow, 5.0, |c| landed |= c.controller.landed_detected());
    assert!(!landed);
}
