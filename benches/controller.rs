//! Criterion benchmarks of the flight controller (control helper's part):
//! one controller tick, and one full vehicle tick (sensors + estimator + controller + plant).
//!
//! ```text
//! cargo bench --bench controller
//! QUADSITL_BENCH_MODE=controller|estimator|vehicle QUADSITL_BENCH_TICKS=2000000 \
//!     perf stat -e task-clock target/release/deps/controller-<hash>   # CPU time, no criterion
//! ```
use criterion::{criterion_group, Criterion};
use quadsitl::autopilot::control::closed_loop::ClosedLoop;
use quadsitl::autopilot::control::{Controller, FlightTask};
use quadsitl::autopilot::estimator::Estimator;
use quadsitl::autopilot::params::ParamStore;
use quadsitl::autopilot::StateEstimate;
use quadsitl::world::sensors::{SensorConfig, Sensors};
use quadsitl::world::{Airframe, Plant, PlantConfig};
use quadsitl::Vec3;
use std::hint::black_box;

fn hover_task() -> FlightTask {
    FlightTask::Hold {
        pos_ned_m: Vec3::new(1.0, -1.0, -10.0),
        yaw_rad: Some(0.3),
    }
}

/// 2000 consecutive estimates (2 s) of a vehicle hovering in gusty wind, so the controller
/// sees realistic, unsaturated inputs.
fn recorded_estimates() -> Vec<StateEstimate> {
    let a = Airframe::x650();
    let mut cfg = PlantConfig::default();
    cfg.wind.mean_ned_m_s = Vec3::new(0.0, 3.0, 0.0);
    cfg.wind.gust_m_s = 1.0;
    let mut cl = ClosedLoop::hovering(
        &a,
        cfg,
        SensorConfig::default(),
        1000,
        Vec3::new(0.0, 0.0, -10.0),
    );
    let task = hover_task();
    cl.run(&task, 3.0, |_| {});
    let mut v = Vec::with_capacity(2000);
    cl.run(&task, 2.0, |c| v.push(c.est));
    v
}

/// One controller tick at 1 kHz simulated time (rate loop every tick, attitude and
/// position stages at their configured rates, so this is the average tick).
fn controller_tick(c: &mut Criterion) {
    let a = Airframe::x650();
    let mut ctl = Controller::new(&a, &ParamStore::default());
    ctl.set_airborne();
    let ests = recorded_estimates();
    let task = hover_task();
    let mut k = 0usize;
    c.bench_function("controller_tick", |b| {
        b.iter(|| {
            k += 1;
            let est = &ests[k % ests.len()];
            black_box(ctl.update(black_box(&task), black_box(est), k as u64 * 1000, 0.001))
        })
    });
}

/// Sensors + estimator only.
fn sensors_estimator_tick(c: &mut Criterion) {
    let a = Airframe::x650();
    let plant = Plant::new(&a, PlantConfig::default());
    let mut sensors = Sensors::new(SensorConfig::default(), 1);
    let mut est = Estimator::new();
    let mut t_us = 0u64;
    c.bench_function("sensors_estimator_tick", |b| {
        b.iter(|| {
            t_us += 1000;
            let s = sensors.sample(black_box(&plant), t_us);
            black_box(*est.update(&s))
        })
    });
}

/// One full vehicle tick in hover: controller, plant step, sensors, estimator.
fn vehicle_tick(c: &mut Criterion) {
    let a = Airframe::x650();
    let mut cl = ClosedLoop::hovering(
        &a,
        PlantConfig::default(),
        SensorConfig::default(),
        1000,
        Vec3::new(0.0, 0.0, -10.0),
    );
    let task = hover_task();
    cl.run(&task, 2.0, |_| {});
    c.bench_function("vehicle_tick", |b| {
        b.iter(|| black_box(*cl.step(black_box(&task))))
    });
}

criterion_group!(
    controller,
    controller_tick,
    sensors_estimator_tick,
    vehicle_tick
);

/// Plain loop of `QUADSITL_BENCH_TICKS` ticks of one kind (for `perf stat`), no criterion.
fn plain_loop(mode: &str, n: u64) {
    let a = Airframe::x650();
    let task = hover_task();
    match mode {
        "controller" => {
            let mut ctl = Controller::new(&a, &ParamStore::default());
            ctl.set_airborne();
            let ests = recorded_estimates();
            for k in 0..n {
                let est = &ests[k as usize % ests.len()];
                black_box(ctl.update(black_box(&task), black_box(est), k * 1000, 0.001));
            }
        }
        "estimator" => {
            let plant = Plant::new(&a, PlantConfig::default());
            let mut sensors = Sensors::new(SensorConfig::default(), 1);
            let mut est = Estimator::new();
            for k in 0..n {
                let s = sensors.sample(black_box(&plant), k * 1000);
                black_box(est.update(&s));
            }
        }
        _ => {
            let mut cl = ClosedLoop::hovering(
                &a,
                PlantConfig::default(),
                SensorConfig::default(),
                1000,
                Vec3::new(0.0, 0.0, -10.0),
            );
            for _ in 0..n {
                black_box(cl.step(black_box(&task)));
            }
        }
    }
}

fn main() {
    if let Ok(n) = std::env::var("QUADSITL_BENCH_TICKS") {
        let mode = std::env::var("QUADSITL_BENCH_MODE").unwrap_or_else(|_| "vehicle".into());
        plain_loop(&mode, n.parse().unwrap_or(1_000_000));
        return;
    }
    controller();
    Criterion::default().configure_from_args().final_summary();
}
