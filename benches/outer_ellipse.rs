//! The outer ellipse that planning checks a funnel of varying or non-quadratic shape by
//! (`funnel_core::generator::outer_quadratic`): for a quartic `V̂` a branch-and-bound proof in whitened
//! coordinates, for `V̂ = eᵀP(x_r)e` the corner bound over the region. Computed once per
//! generator by every planner and by `check-plan`.
//!
//! Run: `cargo bench --bench outer_ellipse`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use funnel_core::generator::outer_quadratic;
use funnel_core::FunnelGenerator;
use std::path::Path;

fn fixture(name: &str) -> FunnelGenerator {
    FunnelGenerator::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures").join(name)).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("outer ellipse");
    group.sample_size(20);
    for (label, name) in [
        ("quartic V̂, pendulum θ_r ≤ 0.5 (2 errors)", "pendulum_theta05_quartic.json"),
        ("quartic V̂, quadratic drift (1 error)", "quadratic_drift_quartic.json"),
        ("V̂ = eᵀP(θ_r)e, pendulum θ_r ≤ 0.5", "pendulum_theta05_vref.json"),
    ] {
        let g = fixture(name);
        assert!(outer_quadratic(&g).unwrap().is_some(), "{name}");
        group.bench_function(label, |b| b.iter(|| outer_quadratic(black_box(&g)).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
