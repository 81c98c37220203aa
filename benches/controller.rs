//! Criterion benchmarks of the flight controller (control helper's part):
//! one controller tick, and one full vehicle tick (sensors + estimator + controller + plant).
//!
//! ```text
//! cargo bench --bench controller
//! ```
use criterion::{criterion_group, criterion_main, Criterion};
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

/// One controller tick at 1 kHz simulated time (rate loop every tick, attitude and
/// position stages at their configured rates, so this is the average tick).
fn controller_tick(c: &mut Criterion) {
    let a = Airframe::x650();
    let mut ctl = Controller::new(&a, &ParamStore::default());
    ctl.set_airborne();
    let est = StateEstimate {
        pos_ned_m: Vec3::new(0.0, 0.0, -10.0),
        ..Default::default()
    };
    let task = hover_task();
    let mut t_us = 0u64;
    c.bench_function("controller_tick", |b| {
        b.iter(|| {
            t_us += 1000;
            black_box(ctl.update(black_box(&task), black_box(&est), t_us, 0.001))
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
            black_box(est.update(&s))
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
criterion_main!(controller);
