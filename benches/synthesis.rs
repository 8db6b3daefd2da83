//! End-to-end syntheses, spec → certified generator: the pendulum (examples/pendulum.toml and
//! examples/pendulum_cubic.toml, θ_r ∈ [−0.5, 0.5], the built-in's quadratic K̂ and the cubic
//! one `funnel reproduce` runs; examples/pendulum_theta09.toml, θ_r ∈ [−0.9, 0.9]) and the vehicle's
//! manoeuvring task (examples/bicycle.toml); and the example robots that synthesis scales to
//! (examples/robots/: the quadrotor, 6 states, an LMI design split per axis; the Dubins
//! airplane, 5 states; the steering car). Prints one instrumented run of each (the bound, the
//! SDP count, the time per SDP, the largest Gram block), then criterion.
//!
//! Run: `cargo bench --bench synthesis`

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::System;
use funnel_synth::{synthesize, SynthesisOptions, SynthesisSpec};
use std::time::Duration;

fn load(file: &str) -> (System, SynthesisSpec) {
    let path = format!("{}/examples/{file}", env!("CARGO_MANIFEST_DIR"));
    let system = System::load(&path).unwrap();
    let spec = SynthesisSpec::from_system(&system).unwrap();
    (system, spec)
}

/// One instrumented run: what the bench measures, with its bound and SDP count.
fn single_run(name: &str, system: &System, spec: &SynthesisSpec, opts: &SynthesisOptions, every_sdp: bool) {
    let r = synthesize(system, spec, opts, &mut |_| {}).unwrap();
    let n = r.sdps.len();
    let largest = r.sdps.iter().flat_map(|s| s.sizes.psd_orders.iter().copied()).max().unwrap_or(0);
    println!(
        "{name}: bracket {:?}, {n} SDPs, largest Gram block {largest}, total {:.3} s (setup {:.1} ms, SDPs {:.3} s, {:.1} ms per SDP)",
        r.bracket(),
        r.total_time.as_secs_f64(),
        r.setup_time.as_secs_f64() * 1e3,
        r.sdp_time().as_secs_f64(),
        r.sdp_time().as_secs_f64() * 1e3 / n.max(1) as f64
    );
    if every_sdp {
        for s in &r.sdps {
            println!("  {s}; {}", s.sizes);
        }
    }
    assert!(r.generator.is_some(), "{name}: no certificate");
}

fn bench(c: &mut Criterion) {
    let opts = SynthesisOptions::default();
    let tasks = [
        ("pendulum theta_r<=0.5 end to end", "pendulum.toml", true),
        ("pendulum theta_r<=0.5 cubic K end to end", "pendulum_cubic.toml", false),
        ("pendulum theta_r<=0.9 end to end", "pendulum_theta09.toml", false),
        ("vehicle manoeuvring end to end", "bicycle.toml", false),
        ("quadrotor end to end", "robots/quadrotor.toml", false),
        ("airplane end to end", "robots/airplane.toml", false),
        ("steering car end to end", "robots/steering_car.toml", false),
    ];
    let mut g = c.benchmark_group("synthesis");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    for (name, file, every_sdp) in tasks {
        let (system, spec) = load(file);
        single_run(name, &system, &spec, &opts, every_sdp);
        g.bench_function(name, |b| b.iter(|| synthesize(&system, &spec, &opts, &mut |_| {}).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
