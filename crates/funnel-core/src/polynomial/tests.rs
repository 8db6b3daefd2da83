use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const VARS: [&str; 3] = ["x", "y", "z"];

fn random_poly(rng: &mut ChaCha8Rng, nvars: usize, deg: u32, nterms: usize) -> Polynomial {
    let vars: Vec<String> = VARS[..nvars].iter().map(|s| s.to_string()).collect();
    let terms = (0..nterms).map(|_| {
        let mut e = vec![0u32; nvars];
        let d = rng.gen_range(0..=deg);
        for _ in 0..d {
            e[rng.gen_range(0..nvars)] += 1;
        }
        (e, rng.gen_range(-2.0..2.0))
    });
    Polynomial::from_terms(vars, terms).unwrap()
}

fn random_point(rng: &mut ChaCha8Rng) -> [f64; 3] {
    [rng.gen_range(-1.5..1.5), rng.gen_range(-1.5..1.5), rng.gen_range(-1.5..1.5)]
}

fn at(p: &Polynomial, x: &[f64; 3]) -> f64 {
    p.eval_named(&[("x", x[0]), ("y", x[1]), ("z", x[2])]).unwrap()
}

#[test]
fn ring_identities_hold_on_random_polynomials() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..50 {
        let a = random_poly(&mut rng, 3, 4, 8);
        let b = random_poly(&mut rng, 2, 3, 6);
        let c = random_poly(&mut rng, 3, 2, 5);
        // Distributivity, commutativity, associativity (to rounding).
        assert!((&a * &(&b + &c)).approx_eq(&(&(&a * &b) + &(&a * &c)), 1e-12));
        assert!((&a * &b).approx_eq(&(&b * &a), 1e-12));
        assert!((&(&a * &b) * &c).approx_eq(&(&a * &(&b * &c)), 1e-11));
        assert_eq!(&a - &a, Polynomial::zero());
        assert_eq!(&(&a + &b) - &b, a.clone().prune(0.0));
        // Evaluation is a ring homomorphism.
        let x = random_point(&mut rng);
        assert!((at(&(&a * &b), &x) - at(&a, &x) * at(&b, &x)).abs() < 1e-10);
        assert!((at(&(&a + &b), &x) - (at(&a, &x) + at(&b, &x))).abs() < 1e-12);
        // Powers.
        assert!((at(&a.pow(3), &x) - at(&a, &x).powi(3)).abs() < 1e-8 * (1.0 + at(&a, &x).abs().powi(3)));
        assert_eq!(a.pow(0), Polynomial::constant(1.0));
        // Degree of a product is the sum of degrees (generic coefficients).
        if !a.is_zero() && !b.is_zero() {
            assert_eq!((&a * &b).degree(), a.degree() + b.degree());
        }
    }
}

#[test]
fn derivatives_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..50 {
        let p = random_poly(&mut rng, 3, 5, 10);
        let x = random_point(&mut rng);
        for (i, v) in VARS.iter().enumerate() {
            let h = 1e-5;
            let mut xp = x;
            let mut xm = x;
            xp[i] += h;
            xm[i] -= h;
            let fd = (at(&p, &xp) - at(&p, &xm)) / (2.0 * h);
            let d = at(&p.derivative(v), &x);
            // Central differences: error O(h² p''') ≈ 1e-10 · (coefficient scale · 5³).
            assert!((fd - d).abs() < 1e-6 * (1.0 + d.abs()), "{v}: fd {fd} vs {d}");
        }
    }
    assert!(Polynomial::var("x").derivative("y").is_zero());
}

#[test]
fn composition_matches_evaluation() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..30 {
        let p = random_poly(&mut rng, 3, 4, 8);
        let qx = random_poly(&mut rng, 2, 2, 4);
        let qy = random_poly(&mut rng, 3, 2, 4);
        let composed = p.compose(&[("x", qx.clone()), ("y", qy.clone())]);
        let x = random_point(&mut rng);
        let inner = [at(&qx, &x), at(&qy, &x), x[2]];
        assert!((at(&composed, &x) - at(&p, &inner)).abs() < 1e-9 * (1.0 + at(&p, &inner).abs()));
        // Substituting a variable for itself is the identity.
        assert!(p.substitute("x", &Polynomial::var("x")).approx_eq(&p, 1e-14));
    }
}

#[test]
fn json_round_trip_preserves_polynomial() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for _ in 0..20 {
        let p = random_poly(&mut rng, 3, 4, 8);
        let s = serde_json::to_string(&p).unwrap();
        let q: Polynomial = serde_json::from_str(&s).unwrap();
        assert_eq!(p, q);
        assert_eq!(p.vars(), q.vars());
    }
    let q: Polynomial = serde_json::from_str(
        r#"{"vars": ["e_theta", "e_omega", "theta_r"], "terms": [[[2, 0, 0], 1.25], [[1, 1, 0], -0.3]]}"#,
    )
    .unwrap();
    assert_eq!(q.coefficient_of(&[("e_theta", 2)]), 1.25);
    assert_eq!(q.coefficient_of(&[("e_theta", 1), ("e_omega", 1)]), -0.3);
}

#[test]
fn malformed_json_is_rejected_with_a_reason() {
    let bad = [
        (r#"{"vars": ["x"], "terms": [[[1, 2], 1.0]]}"#, "exponent vector"),
        (r#"{"vars": ["x", "x"], "terms": []}"#, "listed twice"),
        (r#"{"vars": ["x"], "terms": [[[-1], 1.0]]}"#, "invalid value"),
        (r#"{"vars": ["x"], "terms": [[[1], 1.0]], "extra": 1}"#, "unknown field"),
    ];
    for (text, why) in bad {
        let err = serde_json::from_str::<Polynomial>(text).unwrap_err().to_string();
        assert!(err.contains(why), "{text}: {err}");
    }
}

#[test]
fn compiled_evaluation_matches_direct_evaluation() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..50 {
        let p = random_poly(&mut rng, 3, 6, 20);
        // A different order than the polynomial's own, plus an unused variable.
        let order = ["z", "w", "x", "y"];
        let c = CompiledPolynomial::new(&p, &order).unwrap();
        let x = random_point(&mut rng);
        let pt = [x[2], 7.0, x[0], x[1]];
        let direct = at(&p, &x);
        assert!((c.eval(&pt) - direct).abs() < 1e-11 * (1.0 + direct.abs()));
        assert!(c.try_eval(&pt[..3]).is_err());
    }
    let zero = CompiledPolynomial::from_polynomial(&Polynomial::zero());
    assert_eq!(zero.eval(&[]), 0.0);
    assert!(CompiledPolynomial::new(&Polynomial::var("q"), &["x"]).is_err());
}

#[test]
fn queries_and_display() {
    let x = Polynomial::var("x");
    let y = Polynomial::var("y");
    let p = &(&x.pow(3) * &y) - &(2.5 * &y) + 1.0;
    assert_eq!(p.degree(), 4);
    assert_eq!(p.degree_in("x"), 3);
    assert_eq!(p.degree_in_set(&["y"]), 1);
    assert_eq!(p.min_degree(), 0);
    assert_eq!(p.constant_term(), 1.0);
    assert_eq!(p.to_string(), "x^3*y - 2.5*y + 1");
    assert_eq!(Polynomial::zero().to_string(), "0");
    let small = &p + &(1e-14 * &x);
    assert_eq!(small.prune(1e-12), p);
    assert_eq!(small.num_terms(), 4);
    // Splitting by a variable group reassembles to the polynomial.
    let parts = p.coefficients_in(&["x"]);
    let back: Polynomial = parts.iter().map(|(e, q)| &x.pow(e[0]) * q).sum();
    assert_eq!(back, p);
    assert!(p.with_vars(&["x"]).is_err());
    assert_eq!(p.with_vars(&["y", "x", "t"]).unwrap(), p);
}

#[test]
fn compiled_dense_blocks_match_direct_evaluation_for_every_degree() {
    // Dense polynomials take the graded-block path; degrees 0 and 1 are its edge cases.
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for deg in 0..=5u32 {
        let vars: Vec<String> = VARS.iter().map(|s| s.to_string()).collect();
        let mut terms = Vec::new();
        for a in 0..=deg {
            for b in 0..=(deg - a) {
                for c in 0..=(deg - a - b) {
                    terms.push((vec![a, b, c], rng.gen_range(-1.0..1.0)));
                }
            }
        }
        let p = Polynomial::from_terms(vars, terms).unwrap();
        let c = CompiledPolynomial::new(&p, &["y", "x", "z"]).unwrap();
        for _ in 0..20 {
            let x = random_point(&mut rng);
            let direct = at(&p, &x);
            let got = c.eval(&[x[1], x[0], x[2]]);
            assert!((got - direct).abs() < 1e-12 * (1.0 + direct.abs()), "degree {deg}: {got} vs {direct}");
        }
    }
}
