//! Facial reduction end to end (`SosSolver::solve_with_facial_reduction`): Rosenbrock's lower
//! bound at `γ ≤ −10⁻⁴` and `(x² + y² + 1)·Motzkin`, each a plain solve that does not certify
//! (every Gram over the Newton basis is singular), the re-solve on the reduced basis, and the
//! exact check in rational arithmetic. Numbers in docs/BENCHMARKS.md.

use criterion::{criterion_group, criterion_main, Criterion};
use funnel_core::Polynomial;
use funnel_sos::{AffinePolynomial, FacialSettings, SosProgram, SosSettings, SosSolver};
use std::time::Instant;

fn rosenbrock() -> Polynomial {
    let (x, y) = (Polynomial::var("x"), Polynomial::var("y"));
    let a = &Polynomial::constant(1.0) - &x;
    let b = &y - &x.pow(2);
    &a.pow(2) + &(&b.pow(2) * 100.0)
}

fn motzkin_times_sos() -> Polynomial {
    let (x, y) = (Polynomial::var("x"), Polynomial::var("y"));
    let m = &(&(&(&x.pow(4) * &y.pow(2)) + &(&x.pow(2) * &y.pow(4))) - &(&(&x.pow(2) * &y.pow(2)) * 3.0)) + 1.0;
    &(&(&(&x * &x) + &(&y * &y)) + 1.0) * &m
}

/// `max γ s.t. p − γ SOS, γ ≤ cap`.
fn lower_bound(p: &Polynomial, cap: f64) -> SosSolver {
    let mut prog = SosProgram::new();
    let gamma = prog.new_variable("gamma");
    let c = prog.new_parameter("gamma_cap", cap).expect("a parameter");
    prog.add_sos(&(AffinePolynomial::from(p) - gamma)).expect("well-formed");
    prog.add_le(gamma, c).expect("well-formed");
    prog.maximize(gamma).expect("an objective");
    SosSolver::new(&prog, SosSettings::default()).expect("compiles")
}

fn bench(c: &mut Criterion) {
    let rosen = lower_bound(&rosenbrock(), -1e-4);
    let motzkin = {
        let mut prog = SosProgram::new();
        prog.add_sos(&AffinePolynomial::from(&motzkin_times_sos())).expect("well-formed");
        SosSolver::new(&prog, SosSettings::default()).expect("compiles")
    };
    let fs = FacialSettings::default();
    for (name, solver) in [("Rosenbrock, gamma <= -1e-4", &rosen), ("(x^2+y^2+1)*Motzkin", &motzkin)] {
        let t0 = Instant::now();
        let plain = solver.solve().expect("solves");
        let t_plain = t0.elapsed();
        let t1 = Instant::now();
        let sol = solver.solve_with_facial_reduction(&fs).expect("solves");
        let t_facial = t1.elapsed();
        let report = sol.facial_reduction().expect("facial reduction ran");
        println!(
            "{name}: plain solve {:.3} ms (certified: {}); with facial reduction {:.3} ms, {} re-solve(s), basis {}, stop {:?}, certified: {}, check {:.3} ms",
            t_plain.as_secs_f64() * 1e3,
            plain.certified(),
            t_facial.as_secs_f64() * 1e3,
            report.rounds.len(),
            report.rounds.iter().map(|r| format!("{} -> {}", r.from, r.to)).collect::<Vec<_>>().join(", "),
            report.stop,
            sol.certified(),
            sol.info().check_time.as_secs_f64() * 1e3
        );
        assert!(sol.certified(), "{name} must certify");
    }
    let mut g = c.benchmark_group("facial_reduction");
    g.sample_size(20);
    g.bench_function("Rosenbrock lower bound (plain solve, reduction, re-solve, exact check)", |b| {
        b.iter(|| rosen.solve_with_facial_reduction(&fs).expect("solves"))
    });
    g.bench_function("(x^2+y^2+1)*Motzkin SOS (plain solve, reduction, re-solve, exact check)", |b| {
        b.iter(|| motzkin.solve_with_facial_reduction(&fs).expect("solves"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
