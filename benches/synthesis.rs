//! End-to-end pendulum synthesis (issue 4): spec → certified generator (examples/pendulum.toml,
//! θ_r ∈ [−0.5, 0.5]). Prints one instrumented run (every SDP's time and size), then criterion.
//!
//! Run: `cargo bench --bench synthesis`

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::System;
use funnel_sos::synthesis::{synthesize, SynthesisOptions, SynthesisSpec};
use std::time::Duration;

fn load() -> (System, SynthesisSpec) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/pendulum.toml");
    let system = System::load(path).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    (system, spec)
}

fn bench(c: &mut Criterion) {
    let (system, spec) = load();
    let opts = SynthesisOptions::default();
    let r = synthesize(&system, &spec, &opts, &mut |_| {}).unwrap();
    println!(
        "single run: bracket {:?}, {} SDPs, total {:.3} s (setup {:.1} ms, SDPs {:.3} s)",
        r.bracket(),
        r.sdps.len(),
        r.total_time.as_secs_f64(),
        r.setup_time.as_secs_f64() * 1e3,
        r.sdp_time().as_secs_f64()
    );
    for s in &r.sdps {
        println!("  {s}; {}", s.sizes);
    }
    assert!(r.generator.is_some());
    let mut g = c.benchmark_group("synthesis");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    g.bench_function("pendulum theta_r<=0.5 end to end", |b| {
        b.iter(|| synthesize(&system, &spec, &opts, &mut |_| {}).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
