//! `funnel check`'s work: a generator's proof re-verified without a solver
//! (`funnel_synth::proof::check_generator`: the seal, the programs re-derived from the file,
//! the rigorous check at the stored points), for the committed generators of the paper's
//! pendulum and vehicle (with and without shells, time-varying) and the example robots.
//!
//! Run: `cargo bench --bench proof_check`.

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::FunnelGenerator;
use funnel_synth::proof::check_generator;
use std::time::Duration;

const FILES: &[&str] = &[
    "tests/fixtures/pendulum_theta05.json",
    "tests/fixtures/pendulum_theta09_dwell.json",
    "tests/fixtures/pendulum_theta05_quartic.json",
    "tests/fixtures/bicycle.json",
    "tests/fixtures/bicycle_accelerating.json",
    "tests/fixtures/robots/unicycle.json",
    "tests/fixtures/robots/steering_car.json",
];

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("funnel check");
    group.sample_size(10).measurement_time(Duration::from_secs(8));
    for path in FILES {
        let g = FunnelGenerator::load(std::path::Path::new(path)).expect("a committed generator");
        let r = check_generator(&g).expect("the committed generator passes");
        println!("{path}: {} programs, {} conditions", r.programs, r.conditions.len());
        let name = std::path::Path::new(path).file_stem().unwrap().to_string_lossy().into_owned();
        group.bench_function(name, |b| b.iter(|| check_generator(&g).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
