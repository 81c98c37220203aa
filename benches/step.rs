//! Criterion benchmarks of the simulation's hot paths (filled in as stages land).
use criterion::{criterion_group, criterion_main, Criterion};

fn noop(c: &mut Criterion) {
    c.bench_function("noop", |b| b.iter(|| std::hint::black_box(1 + 1)));
}

criterion_group!(benches, noop);
criterion_main!(benches);
