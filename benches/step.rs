//! Criterion benchmarks of the plant: one physics step, one simulated second at 1 kHz.
//!
//! `cargo bench --bench step`; `QUADSITL_BENCH_STEPS=1000000 perf stat -e task-clock
//! target/release/deps/step-*` runs a fixed number of steps for CPU-time counting (the
//! machine is shared, so wall-clock criterion figures include other processes' load).
use criterion::{criterion_group, BatchSize, Criterion};
use quadsitl::world::{Airframe, Plant, PlantConfig, WindConfig};
use std::hint::black_box;

/// A vehicle hovering in free flight (no ground: the bench must not land or crash).
fn hovering_plant(gusts: bool) -> Plant {
    let af = Airframe::x650();
    let cfg = PlantConfig {
        ground: false,
        wind: if gusts {
            WindConfig::from_speed_direction(5.0, 270.0, 2.0)
        } else {
            WindConfig::default()
        },
        ..PlantConfig::default()
    };
    let mut p = Plant::new(&af, cfg);
    let w = af.hover_rotor_speed_rad_s();
    p.set_rotor_speeds(&[w; 4]);
    p
}

fn plant_step(c: &mut Criterion) {
    let cmd = [Airframe::x650().hover_command_full_battery(); 4];
    for (name, gusts) in [("plant_step_1khz", false), ("plant_step_1khz_gusts", true)] {
        let template = hovering_plant(gusts);
        // a fresh copy of the hovering plant for each batch of steps (copy not timed)
        c.bench_function(name, |b| {
            b.iter_batched_ref(
                || template.clone(),
                |p| p.step(black_box(&cmd), black_box(1e-3)),
                BatchSize::SmallInput,
            )
        });
    }
    let template = hovering_plant(false);
    c.bench_function("plant_one_simulated_second_1khz", |b| {
        b.iter_batched_ref(
            || template.clone(),
            |p| {
                for _ in 0..1000 {
                    p.step(black_box(&cmd), 1e-3);
                }
            },
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, plant_step);

/// `QUADSITL_BENCH_STEPS=N` runs N hovering plant steps and exits (`QUADSITL_BENCH_NO_BLADE=1`:
/// blade-element corrections off); otherwise criterion.
fn main() {
    if let Some(n) = std::env::var("QUADSITL_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
    {
        let cmd = [Airframe::x650().hover_command_full_battery(); 4];
        let template = if std::env::var("QUADSITL_BENCH_NO_BLADE").is_ok() {
            let mut af = Airframe::x650();
            af.propeller.blade_element = None;
            let mut p = Plant::new(
                &af,
                PlantConfig {
                    ground: false,
                    ..PlantConfig::default()
                },
            );
            p.set_rotor_speeds(&[af.hover_rotor_speed_rad_s(); 4]);
            p
        } else {
            hovering_plant(false)
        };
        let mut p = template.clone();
        for j in 0..n {
            p.step(black_box(&cmd), black_box(1e-3));
            if j % 100_000 == 99_999 {
                p = template.clone(); // stay near the hover point
            }
        }
        println!("{n} steps, z {:.3} m", p.body().pos_ned_m.z);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
