//! On-line latency of suspctl-core: the damper rule.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use suspctl_core::Damper;

fn damper(c: &mut Criterion) {
    let d64 = Damper::new(14345.0_f64, 800.0, 3000.0).expect("paper damper");
    let d32 = Damper::new(14345.0_f32, 800.0, 3000.0).expect("paper damper");
    c.bench_function("damper_coefficient_f64", |b| {
        b.iter(|| d64.coefficient(black_box(-250.0), black_box(0.004), black_box(-0.3)))
    });
    c.bench_function("damper_coefficient_f32", |b| {
        b.iter(|| d32.coefficient(black_box(-250.0), black_box(0.004), black_box(-0.3)))
    });
}

criterion_group!(benches, damper);
criterion_main!(benches);
