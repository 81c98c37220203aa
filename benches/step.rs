//! Criterion benchmarks of the plant: one physics step, one simulated second at 1 kHz.
//! `cargo bench --bench step`
use criterion::{criterion_group, Criterion};
use quadsitl::world::{Airframe, Plant, PlantConfig, WindConfig};
use std::hint::black_box;

fn hovering_plant(gusts: bool) -> Plant {
    let af = Airframe::x650();
    let cfg = PlantConfig {
        ground: false, // free flight: the bench must not land, tumble or crash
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
    let mut p = hovering_plant(false);
    let cmd = [Airframe::x650().hover_command_full_battery(); 4];
    c.bench_function("plant_step_1khz", |b| {
        b.iter(|| {
            p.step(black_box(&cmd), black_box(1e-3));
        })
    });
    let mut p = hovering_plant(true);
    c.bench_function("plant_step_1khz_gusts", |b| {
        b.iter(|| {
            p.step(black_box(&cmd), black_box(1e-3));
        })
    });
    let mut p = hovering_plant(false);
    c.bench_function("plant_one_simulated_second", |b| {
        b.iter(|| {
            for _ in 0..1000 {
                p.step(black_box(&cmd), 1e-3);
            }
            // keep it in the air for the next iteration
            let mut s = *p.body();
            s.pos_ned_m.z = -10.0;
            s.vel_ned_m_s = quadsitl::Vec3::zeros();
            p.set_body(s);
        })
    });
}

criterion_group!(benches, plant_step);

/// `QUADSITL_BENCH_STEPS=N` runs N plant steps and exits (for `perf stat`, which counts
/// CPU cycles and is immune to other processes sharing the machine); otherwise criterion.
fn main() {
    if let Some(n) = std::env::var("QUADSITL_BENCH_STEPS")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
    {
        let mut p = hovering_plant(false);
        let cmd = [Airframe::x650().hover_command_full_battery(); 4];
        for _ in 0..n {
            p.step(black_box(&cmd), black_box(1e-3));
        }
        println!("{n} steps, final z {:.3} m", p.body().pos_ned_m.z);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
