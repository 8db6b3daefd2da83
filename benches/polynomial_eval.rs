//! Compiled evaluation of V̂/K̂-sized polynomials: dense degree 4 in 7 variables (330 terms),
//! the size of a quartic V̂(e, x_r) or a K̂(e, x_r, u_r) for the vehicle.
//!
//! Run: `cargo bench --bench polynomial_eval`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use funnel_core::{CompiledPolynomial, Polynomial};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// All monomials of total degree ≤ `deg` in `n` variables, with random coefficients.
fn dense(n: usize, deg: u32, rng: &mut ChaCha8Rng) -> Polynomial {
    fn rec(n: usize, left: u32, cur: &mut Vec<u32>, out: &mut Vec<Vec<u32>>) {
        if cur.len() == n {
            out.push(cur.clone());
            return;
        }
        for k in 0..=left {
            cur.push(k);
            rec(n, left - k, cur, out);
            cur.pop();
        }
    }
    let mut exps = Vec::new();
    rec(n, deg, &mut Vec::new(), &mut exps);
    let vars = (0..n).map(|i| format!("z{i}")).collect();
    Polynomial::from_terms(vars, exps.into_iter().map(|e| (e, rng.gen_range(-1.0..1.0)))).unwrap()
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let p = dense(7, 4, &mut rng);
    assert_eq!(p.num_terms(), 330);
    let compiled = CompiledPolynomial::from_polynomial(&p);
    let x: Vec<f64> = (0..7).map(|_| rng.gen_range(-1.0..1.0)).collect();
    println!("polynomial: {} terms, degree {} in {} variables", p.num_terms(), p.degree(), p.vars().len());
    c.bench_function("compiled eval, degree 4 in 7 vars (330 terms)", |b| b.iter(|| compiled.eval(black_box(&x))));
    c.bench_function("uncompiled eval, degree 4 in 7 vars (330 terms)", |b| b.iter(|| p.eval(black_box(&x)).unwrap()));
    let q = dense(7, 2, &mut rng);
    let cq = CompiledPolynomial::from_polynomial(&q);
    c.bench_function("compiled eval, degree 2 in 7 vars (36 terms)", |b| b.iter(|| cq.eval(black_box(&x))));
}

criterion_group!(benches, bench);
criterion_main!(benches);
