//! The measured-quality experiments of `docs/control.md`, shared by the closed-loop tests
//! (`tests/control_*.rs`) and the plot generator (`examples/plot_steps.rs`), so that the
//! numbers in the docs, the plots and the tests are the same runs.
//!
//! Every scenario is x650 (or the given airframe), plant + sensors + estimator +
//! controller at 1 kHz, deterministic (fixed seeds).

use super::closed_loop::{step_metrics, ClosedLoop, StepMetrics};
use super::FlightTask;
use crate::autopilot::params::ParamStore;
use crate::world::environment::WindConfig;
use crate::world::sensors::SensorConfig;
use crate::world::{Airframe, PlantConfig};
use crate::{Quat, Vec3};

/// [µs] step of every scenario (1 kHz).
pub const DT_US: u64 = 1000;
/// [m] NED z of the hover point scenarios start from (10 m up).
pub const START_Z_M: f64 = -10.0;

/// One recorded instant (ground truth unless stated).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceRow {
    /// [s] time since the start of the recording.
    pub t_s: f64,
    /// [m] position, NED.
    pub pos_ned_m: Vec3,
    /// [m/s] velocity, NED.
    pub vel_ned_m_s: Vec3,
    /// [rad] roll, pitch, yaw.
    pub euler_rad: [f64; 3],
    /// [rad] tilt of the body z axis from vertical.
    pub tilt_rad: f64,
    /// [rad] roll, pitch, yaw of the attitude setpoint.
    pub euler_sp_rad: [f64; 3],
    /// Motor commands.
    pub motor_cmd: [f64; 4],
    /// Any output was non-finite.
    pub nan: bool,
}

/// A recorded run.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// The recorded instants, in time order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// `(t, f(row))` pairs.
    pub fn series(&self, f: impl Fn(&TraceRow) -> f64) -> Vec<(f64, f64)> {
        self.rows.iter().map(|r| (r.t_s, f(r))).collect()
    }

    /// [rad] largest tilt seen.
    pub fn max_tilt_rad(&self) -> f64 {
        self.rows.iter().map(|r| r.tilt_rad).fold(0.0, f64::max)
    }

    /// True if any output was non-finite.
    pub fn any_nan(&self) -> bool {
        self.rows.iter().any(|r| r.nan)
    }
}

fn row(cl: &ClosedLoop, t0: f64) -> TraceRow {
    let b = cl.body();
    let (r, p, y) = b.att.euler_angles();
    let (rs, ps, ys) = cl.out.att_sp.euler_angles();
    let z = b.att * Vec3::z();
    let o = &cl.out;
    TraceRow {
        t_s: cl.time_s() - t0,
        pos_ned_m: b.pos_ned_m,
        vel_ned_m_s: b.vel_ned_m_s,
        euler_rad: [r, p, y],
        tilt_rad: z.z.clamp(-1.0, 1.0).acos(),
        euler_sp_rad: [rs, ps, ys],
        motor_cmd: o.motor_cmd,
        nan: !o.motor_cmd.iter().all(|m| m.is_finite())
            || !cl.est.pos_ned_m.iter().all(|m| m.is_finite()),
    }
}

/// Record `task` for `duration_s`, every `every` steps.
pub fn record(cl: &mut ClosedLoop, task: &FlightTask, duration_s: f64, every: usize) -> Trace {
    let t0 = cl.time_s();
    let mut trace = Trace::default();
    let mut k = 0usize;
    cl.run(task, duration_s, |c| {
        if k.is_multiple_of(every.max(1)) {
            trace.rows.push(row(c, t0));
        }
        k += 1;
    });
    trace
}

/// Plant configuration with a wind (mean, NED) and gust σ [m/s].
pub fn plant_cfg(wind_ned_m_s: Vec3, gust_m_s: f64) -> PlantConfig {
    PlantConfig {
        wind: WindConfig {
            mean_ned_m_s: wind_ned_m_s,
            gust_m_s,
        },
        ..PlantConfig::default()
    }
}

/// A vehicle hovering at (0, 0, [`START_Z_M`]) that has held it for `settle_s`.
pub fn settled(
    airframe: &Airframe,
    params: &ParamStore,
    cfg: PlantConfig,
    settle_s: f64,
) -> ClosedLoop {
    let start = Vec3::new(0.0, 0.0, START_Z_M);
    let mut cl = ClosedLoop::hovering(airframe, cfg, SensorConfig::default(), DT_US, start);
    cl.controller.apply_params(params);
    cl.run(
        &FlightTask::Hold {
            pos_ned_m: start,
            yaw_rad: Some(0.0),
        },
        settle_s,
        |_| {},
    );
    cl
}

/// [m] RMS of the 3D distance to `target` over a trace.
pub fn rms_error_m(trace: &Trace, target: &Vec3) -> f64 {
    let n = trace.rows.len().max(1) as f64;
    (trace
        .rows
        .iter()
        .map(|r| (r.pos_ned_m - target).norm_squared())
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Hover for `duration_s` after 5 s of settling, in the given wind; RMS error [m] and trace.
pub fn hover(
    airframe: &Airframe,
    params: &ParamStore,
    wind_ned_m_s: Vec3,
    gust_m_s: f64,
    duration_s: f64,
) -> (f64, Trace) {
    let mut cl = settled(airframe, params, plant_cfg(wind_ned_m_s, gust_m_s), 5.0);
    let target = Vec3::new(0.0, 0.0, START_Z_M);
    let tr = record(
        &mut cl,
        &FlightTask::Hold {
            pos_ned_m: target,
            yaw_rad: Some(0.0),
        },
        duration_s,
        10,
    );
    (rms_error_m(&tr, &target), tr)
}

/// Hold a point `offset_ned_m` away from the settled hover: metrics of the offset axis.
pub fn position_step(
    airframe: &Airframe,
    params: &ParamStore,
    offset_ned_m: Vec3,
    duration_s: f64,
) -> (StepMetrics, Trace) {
    let mut cl = settled(airframe, params, PlantConfig::default(), 3.0);
    let start = Vec3::new(0.0, 0.0, START_Z_M);
    let target = start + offset_ned_m;
    let tr = record(
        &mut cl,
        &FlightTask::Hold {
            pos_ned_m: target,
            yaw_rad: Some(0.0),
        },
        duration_s,
        5,
    );
    let axis = offset_ned_m.normalize();
    let m = step_metrics(
        &tr.series(|r| (r.pos_ned_m - start).dot(&axis)),
        0.0,
        offset_ned_m.norm(),
    );
    (m, tr)
}

/// Attitude step to `roll_rad` at hover-compensated thrust: metrics of the roll angle.
pub fn roll_step(
    airframe: &Airframe,
    params: &ParamStore,
    roll_rad: f64,
    duration_s: f64,
) -> (StepMetrics, Trace) {
    let mut cl = settled(airframe, params, PlantConfig::default(), 3.0);
    let thrust = (cl.controller.hover_thrust() / roll_rad.cos().max(0.3)).min(1.0);
    let task = FlightTask::Attitude {
        att: Some(Quat::from_euler_angles(roll_rad, 0.0, 0.0)),
        rate_frd_rad_s: None,
        thrust,
    };
    let tr = record(&mut cl, &task, duration_s, 1);
    let m = step_metrics(&tr.series(|r| r.euler_rad[0]), 0.0, roll_rad);
    (m, tr)
}

/// Line results: worst cross-track error [m] while on the line, and the trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineResult {
    /// [m] largest distance from the line during the leg.
    pub max_cross_track_m: f64,
    /// [m] final distance to the end point.
    pub final_error_m: f64,
    /// [s] time to reach the end (within 1 m, along-track speed < 0.5 m/s).
    pub arrival_s: f64,
    /// [m/s] highest along-track speed.
    pub max_speed_m_s: f64,
}

/// A `length_m` leg north at `speed_m_s`, in a wind (NED, m/s) with gust σ.
pub fn line(
    airframe: &Airframe,
    params: &ParamStore,
    length_m: f64,
    speed_m_s: f64,
    wind_ned_m_s: Vec3,
    gust_m_s: f64,
) -> (LineResult, Trace) {
    let mut cl = settled(airframe, params, plant_cfg(wind_ned_m_s, gust_m_s), 5.0);
    let from = Vec3::new(0.0, 0.0, START_Z_M);
    let to = from + Vec3::new(length_m, 0.0, 0.0);
    let task = FlightTask::Line {
        from_ned_m: from,
        to_ned_m: to,
        cruise_m_s: speed_m_s,
        end_m_s: 0.0,
        yaw_rad: Some(0.0),
    };
    let dur = length_m / speed_m_s.max(0.1) + 15.0;
    let tr = record(&mut cl, &task, dur, 10);
    let max_cross_track_m = tr
        .rows
        .iter()
        .map(|r| (r.pos_ned_m.y.powi(2) + (r.pos_ned_m.z - from.z).powi(2)).sqrt())
        .fold(0.0, f64::max);
    let arrival_s = tr
        .rows
        .iter()
        .find(|r| (r.pos_ned_m - to).norm() < 1.0 && r.vel_ned_m_s.x.abs() < 0.5)
        .map_or(f64::INFINITY, |r| r.t_s);
    let final_error_m = tr
        .rows
        .last()
        .map_or(f64::INFINITY, |r| (r.pos_ned_m - to).norm());
    let max_speed_m_s = tr.rows.iter().map(|r| r.vel_ned_m_s.x).fold(0.0, f64::max);
    (
        LineResult {
            max_cross_track_m,
            final_error_m,
            arrival_s,
            max_speed_m_s,
        },
        tr,
    )
}

/// Turn to `yaw_rad` while holding the hover point: largest position error [m] and trace.
pub fn yaw_turn(
    airframe: &Airframe,
    params: &ParamStore,
    yaw_rad: f64,
    duration_s: f64,
) -> (f64, Trace) {
    let mut cl = settled(airframe, params, PlantConfig::default(), 3.0);
    let target = Vec3::new(0.0, 0.0, START_Z_M);
    let tr = record(
        &mut cl,
        &FlightTask::Hold {
            pos_ned_m: target,
            yaw_rad: Some(yaw_rad),
        },
        duration_s,
        5,
    );
    let max = tr
        .rows
        .iter()
        .map(|r| (r.pos_ned_m - target).norm())
        .fold(0.0, f64::max);
    (max, tr)
}

/// Take-off from the ground to 10 m, hold, then land in place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TakeoffLandResult {
    /// [m/s] fastest climb during the take-off.
    pub max_climb_m_s: f64,
    /// [m] highest point reached (up).
    pub max_height_m: f64,
    /// [m/s] fastest descent during the landing.
    pub max_descent_m_s: f64,
    /// [m/s] descent speed at touchdown.
    pub touchdown_speed_m_s: f64,
    /// [s] from the start of the landing to the land detector firing (∞ = never).
    pub landed_after_s: f64,
    /// The plant reports a crash.
    pub crashed: bool,
    /// Motor commands after landing were all zero.
    pub motors_off: bool,
}

/// Ground start, `Takeoff` to 10 m, 5 s hold, `Land` in place.
pub fn takeoff_land(airframe: &Airframe, params: &ParamStore) -> (TakeoffLandResult, Trace) {
    use crate::world::GroundContact;
    let mut cl = ClosedLoop::new(
        airframe,
        PlantConfig::default(),
        SensorConfig::default(),
        DT_US,
    );
    cl.controller.apply_params(params);
    // Wait for the GPS fix on the ground, motors idle.
    cl.run(&FlightTask::Idle, 1.0, |_| {});
    cl.controller.reset();
    let tko = FlightTask::Takeoff {
        xy_ned_m: [0.0, 0.0],
        alt_ned_z_m: -10.0,
        yaw_rad: None,
    };
    let mut tr = record(&mut cl, &tko, 15.0, 10);
    let max_climb_m_s = tr.rows.iter().map(|r| -r.vel_ned_m_s.z).fold(0.0, f64::max);
    let max_height_m = tr.rows.iter().map(|r| -r.pos_ned_m.z).fold(0.0, f64::max);
    let land = FlightTask::Land {
        xy_ned_m: None,
        descent_m_s: 1.0,
        yaw_rad: None,
    };
    let t0 = tr.rows.last().map_or(0.0, |r| r.t_s);
    let rec = record(&mut cl, &land, 30.0, 10);
    let mut max_descent_m_s: f64 = 0.0;
    let mut touchdown_speed_m_s = 0.0;
    let mut was_air = true;
    for r in &rec.rows {
        max_descent_m_s = max_descent_m_s.max(r.vel_ned_m_s.z);
        if was_air && r.pos_ned_m.z >= -0.01 {
            touchdown_speed_m_s = r.vel_ned_m_s.z;
            was_air = false;
        }
    }
    let crashed = matches!(cl.plant.contact(), GroundContact::Crashed { .. });
    let motors_off = cl.out.motor_cmd.iter().all(|m| *m == 0.0);
    // The controller cuts the motors the moment its land detector fires.
    let landed_at = if cl.controller.landed_detected() {
        rec.rows
            .iter()
            .find(|r| r.motor_cmd.iter().all(|m| *m == 0.0))
            .map(|r| r.t_s)
    } else {
        None
    };
    tr.rows.extend(rec.rows.into_iter().map(|mut r| {
        r.t_s += t0;
        r
    }));
    let res = TakeoffLandResult {
        max_climb_m_s,
        max_height_m,
        max_descent_m_s,
        touchdown_speed_m_s,
        landed_after_s: landed_at.unwrap_or(f64::INFINITY),
        crashed,
        motors_off,
    };
    (res, tr)
}
