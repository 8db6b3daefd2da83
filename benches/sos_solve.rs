//! Formulation vs solve of a mid-size SOS program: a degree-4 SOS constraint in 7
//! variables with box multipliers.
//!
//! maximise γ  s.t.  f(z) − γ − Σ_{i<4} μ_i(z) (1 − z_i²)  SOS,  μ_i SOS of degree 2,
//! f = Σ z_i⁴ + Σ_{i<j} a_ij z_i z_j + Σ b_i z_i³ (fixed pseudo-random a, b).
//!
//! Run: `cargo bench --bench sos_solve`

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::{NamedBox, Polynomial};
use funnel_sos::{AffinePolynomial, SosProgram, SosSettings, SosSolver};
use std::time::{Duration, Instant};

const N: usize = 7;
const BOXED: usize = 4;

fn names() -> Vec<String> {
    (0..N).map(|i| format!("z{i}")).collect()
}

fn objective_poly() -> Polynomial {
    let z: Vec<Polynomial> = names().iter().map(|n| Polynomial::var(n)).collect();
    let mut f = Polynomial::zero();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 33) as f64 / (1u64 << 31) as f64) * 2.0 - 1.0
    };
    for i in 0..N {
        f += &z[i].pow(4);
        f += &(&z[i].pow(3) * (0.5 * rnd()));
        for j in i + 1..N {
            f += &(&(&z[i] * &z[j]) * rnd());
        }
    }
    f
}

fn formulate(f: &Polynomial) -> (SosProgram, funnel_sos::Var) {
    let mut prog = SosProgram::new();
    let gamma = prog.new_variable("gamma");
    let mut bx = NamedBox::new();
    for n in names().iter().take(BOXED) {
        bx = bx.with(n, -1.0, 1.0).expect("valid interval");
    }
    prog.add_sos_on_box(&(AffinePolynomial::from(f) - gamma), &bx, 2).expect("well-formed");
    prog.maximize(gamma).expect("valid objective");
    (prog, gamma)
}

fn bench(c: &mut Criterion) {
    let f = objective_poly();
    // One instrumented run: sizes, bases and the time breakdown.
    let t0 = Instant::now();
    let (prog, gamma) = formulate(&f);
    let build = t0.elapsed();
    let solver = SosSolver::new(&prog, SosSettings::default()).expect("compiles");
    let sol = solver.solve().expect("solves");
    let info = sol.info();
    println!("sizes: {}", info.sizes);
    println!("Gram orders: {:?}", info.sizes.gram_orders);
    print!("{}", solver.describe_bases());
    println!(
        "gamma* = {:.6}, status {}, {} iterations, certificate margin {:.3e} ({})",
        sol.value(gamma),
        info.status,
        info.iterations,
        sol.certificate().min_margin(),
        if sol.certified() { "certified" } else { "not certified: optimum on the boundary" }
    );
    let formulation = build + info.compile_time + info.assembly_time;
    let solve = info.setup_time + info.solve_time;
    println!(
        "single run: build {:.3} ms + compile {:.3} ms + assembly {:.3} ms = formulation {:.3} ms; \
         Clarabel setup {:.3} ms + solve {:.3} ms = {:.3} ms; check {:.3} ms; formulation/solve = {:.1}%",
        ms(build),
        ms(info.compile_time),
        ms(info.assembly_time),
        ms(formulation),
        ms(info.setup_time),
        ms(info.solve_time),
        ms(solve),
        ms(info.check_time),
        100.0 * formulation.as_secs_f64() / solve.as_secs_f64()
    );

    let mut g = c.benchmark_group("sos_solve");
    g.sample_size(20);
    g.bench_function("formulate (build + compile)", |b| {
        b.iter(|| {
            let (prog, _) = formulate(&f);
            SosSolver::new(&prog, SosSettings::default()).expect("compiles")
        })
    });
    g.bench_function("solve (assembly + Clarabel + check)", |b| b.iter(|| solver.solve().expect("solves")));
    g.finish();
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

criterion_group!(benches, bench);
criterion_main!(benches);
