//! `quadsitl bench`: the simulation's own speed — vehicles flying (armed, taken off,
//! holding) stepped as fast as the machine allows on all cores, without links.

use std::time::Instant;

use serde::Serialize;

use crate::autopilot::api::VehicleApi;
use crate::autopilot::command::Command;
use crate::sim::clock::SimClock;
use crate::sim::config::SimConfig;
use crate::sim::runner::build_vehicles;
use crate::sim::vehicle::SimVehicle;

/// What `bench` measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    pub vehicles: u32,
    pub threads: usize,
    /// [s] simulated time per vehicle.
    pub sim_time_s: f64,
    /// [s] wall time of the measured part.
    pub wall_time_s: f64,
    /// Vehicle physics steps per wall second, all vehicles together.
    pub steps_per_s: f64,
    /// Simulated seconds per wall second (of every vehicle at once).
    pub realtime_factor: f64,
    /// [ns] wall time per vehicle step, per core (threads × wall / steps).
    pub ns_per_vehicle_step: f64,
}

/// Fly `cfg.vehicles` vehicles for `seconds` of simulated time, after a 20 s warm-up in
/// which they arm and take off.
pub fn bench(cfg: &SimConfig, seconds: f64) -> BenchReport {
    let mut vehicles = build_vehicles(cfg);
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(vehicles.len())
        .max(1);
    let chunk = vehicles.len().div_ceil(threads);
    let hz = cfg.physics_hz;
    let warmup_steps = (20.0 * hz) as u64;
    let steps = (seconds.max(0.001) * hz).round() as u64;
    let wall = std::thread::scope(|scope| {
        let handles: Vec<_> = vehicles
            .chunks_mut(chunk)
            .map(|part| {
                scope.spawn(move || {
                    let mut clock = SimClock::from_rate_hz(hz);
                    let dt = clock.step_s();
                    run_steps(part, &mut clock, dt, warmup_steps, true);
                    let t0 = Instant::now();
                    run_steps(part, &mut clock, dt, steps, false);
                    t0.elapsed().as_secs_f64()
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or(f64::NAN))
            .fold(0.0, f64::max)
    });
    let total_steps = steps as f64 * cfg.vehicles as f64;
    let sim_time_s = steps as f64 / hz;
    BenchReport {
        vehicles: cfg.vehicles,
        threads,
        sim_time_s,
        wall_time_s: wall,
        steps_per_s: total_steps / wall,
        realtime_factor: sim_time_s / wall,
        ns_per_vehicle_step: wall * threads as f64 / total_steps * 1e9,
    }
}

fn run_steps(
    vehicles: &mut [SimVehicle],
    clock: &mut SimClock,
    dt: f64,
    steps: u64,
    takeoff: bool,
) {
    for _ in 0..steps {
        let now = clock.now_us();
        for v in vehicles.iter_mut() {
            v.step(now, dt);
            if takeoff && now.is_multiple_of(100_000) && !v.autopilot.armed() {
                v.refresh_status();
                if v.autopilot.status().armable {
                    let _ = v.autopilot.command(Command::Arm { force: false });
                    let _ = v.autopilot.command(Command::Takeoff {
                        alt_amsl_m: None,
                        yaw_rad: None,
                    });
                }
            }
        }
        clock.tick();
    }
}
