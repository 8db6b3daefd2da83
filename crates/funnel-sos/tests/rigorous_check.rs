//! The rigorous certificate check (issue "Synthesis, second generation", item 5): certificates
//! that pass the floating-point check by a hair but are false must fail it; comfortable ones
//! pass both; the interval arithmetic encloses exact results; the verified Cholesky test
//! refuses singular and 1-ulp-indefinite matrices and accepts well-conditioned ones; generator
//! files record which check they passed.

use funnel_core::generator::SosCheckLevel;
use funnel_core::{Monomial, Polynomial};
use funnel_sos::certificate::cholesky::{verify_pd, PdFailure};
use funnel_sos::certificate::interval::{add_down, add_up, mul_down, mul_up, Interval};
use funnel_sos::certificate::{RigorousStatus, SosCheck};
use funnel_sos::{AffineExpr, AffinePolynomial, SosProgram, SosSettings, SosSolution, Var};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn mono(e: &[u32]) -> Monomial {
    Monomial::new(e.to_vec())
}

fn var_of(e: &AffineExpr) -> Var {
    e.decision_vars()[0]
}

fn only_constraint(sol: &SosSolution) -> &SosCheck {
    sol.certificate().sos.iter().find(|c| c.kind == funnel_sos::CheckKind::Constraint).unwrap()
}

/// (1a) The eigen-solver's error. `p(x, y) = mᵀQm` over `m = [1, x, y]` (every product of two
/// basis monomials is a distinct monomial, so the Gram matrix of `p` is unique) with
///
/// ```text
/// Q = [[(b−1)s, bs, ½], [bs, (b+1)s, ½], [½, ½, 2]],   s = 2⁻²⁶, b = 2²⁶ + k.
/// ```
///
/// Its leading 2×2 minor is `((b−1)(b+1) − b²)s² = −s² < 0`, so `Q` is indefinite, and
/// `p(x, 0) = s((b−1) + 2bx + (b+1)x²)` is negative at `x = −b/(b+1)`: `p` is not
/// nonnegative, let alone SOS. The residual is exactly zero (the coefficients of `p` are set to
/// those of `mᵀQm`), but the true `λ_min(Q) ≈ −s/(2b)·… ≈ −10⁻¹⁶` is below the eigen-solver's
/// accuracy: for many `k` nalgebra returns `λ_min ≥ 0` and the floating-point check passes with
/// a margin of a few ulps. The rigorous check must refuse every one of them.
#[test]
fn indefinite_gram_that_the_eigen_solver_calls_psd_fails_rigorously() {
    let mut prog = SosProgram::new();
    let basis = [mono(&[0, 0]), mono(&[1, 0]), mono(&[0, 1])];
    let p = prog.new_free_polynomial(&["x", "y"], 2).unwrap();
    let c = prog.add_sos_with_basis("indefinite", &p, &["x", "y"], &basis).unwrap();
    // Any solution to start from; the values are replaced below.
    let sol = prog.solve(&SosSettings::default()).unwrap();
    let s = 2f64.powi(-26);
    let mut fooled = 0;
    for k in 0..200u64 {
        let b = (1u64 << 26) + k;
        // Exact integer arithmetic: the leading minor (b−1)(b+1) − b² is −1.
        assert_eq!((b as i128 - 1) * (b as i128 + 1) - (b as i128) * (b as i128), -1);
        let b = b as f64;
        let q = [[(b - 1.0) * s, b * s, 0.5], [b * s, (b + 1.0) * s, 0.5], [0.5, 0.5, 2.0]];
        let mut xs = sol.values().to_vec();
        // The program sorts the basis: place Q by monomial, not by position.
        let pos = |m: &Monomial| basis.iter().position(|b| b == m).unwrap();
        let gb = prog.sos_constraint_basis(c).to_vec();
        for j in 0..3 {
            for i in 0..=j {
                xs[prog.gram_entry(c, i, j).unwrap().index()] = q[pos(&gb[i])][pos(&gb[j])];
            }
        }
        // p's coefficients: constant, x, y, x², xy, y² — exactly those of mᵀQm.
        let coef = |e: &[u32]| var_of(&p.coefficient(e)).index();
        xs[coef(&[0, 0])] = q[0][0];
        xs[coef(&[1, 0])] = 2.0 * q[0][1];
        xs[coef(&[0, 1])] = 2.0 * q[0][2];
        xs[coef(&[2, 0])] = q[1][1];
        xs[coef(&[1, 1])] = 2.0 * q[1][2];
        xs[coef(&[0, 2])] = q[2][2];
        let bad = sol.with_values(xs);
        let chk = only_constraint(&bad);
        assert_eq!(chk.max_residual, 0.0);
        if chk.float_passed {
            fooled += 1;
            if fooled == 1 {
                println!("k = {k}: floating point passes with λ_min = {:e}\n{}", chk.lambda_min, bad.certificate());
            }
            assert_eq!(chk.rigorous.residual_bound, 0.0, "the residual is exactly zero");
            assert!(
                matches!(chk.rigorous.status, RigorousStatus::NotPositiveDefinite { .. }),
                "k = {k}: {:?}",
                chk.rigorous
            );
        }
        assert!(!chk.passed && !bad.certified(), "k = {k}");
    }
    // The construction is only a test of the rigorous check if the eigen-solver is fooled.
    assert!(fooled > 0, "nalgebra's eigen-solver classified every Q correctly; pick other matrices");
    println!("the floating-point check passed {fooled}/200 indefinite certificates; the rigorous check none");
}

/// (1b) A residual that `f64` evaluation underestimates. The coefficient of `x²` is
/// `v_a + v_b + v_c + v_d` with decision values `2⁵³, 1.25, −2⁵³, −1 + 2⁻²⁰`: evaluated left to
/// right in `f64` it is `1 + 2⁻²⁰` (`2⁵³ + 1.25` rounds to `2⁵³ + 2`), exactly the Gram entry
/// `Q₁₁`, so the floating-point residual is zero and `λ_min(Q) ≈ 2⁻²¹` passes. The true
/// coefficient is `0.25 + 2⁻²⁰`: the true `p = 1 + 2x + (0.25 + 2⁻²⁰)x²` has
/// `p(−2) = −2 + 2⁻¹⁸ < 0`. The rigorous enclosure of the residual contains `−0.75`, the shift
/// `2ρ ≥ 1.5` exceeds `λ_min`, and the check fails.
#[test]
fn residual_that_f64_underestimates_fails_rigorously() {
    let mut prog = SosProgram::new();
    let v: Vec<Var> = ["a", "b", "c", "d"].iter().map(|n| prog.new_variable(n)).collect();
    let e2 = v.iter().fold(AffineExpr::zero(), |acc, &vi| acc + vi);
    let p = AffinePolynomial::from_terms(
        vec!["x".into()],
        [(vec![2], e2), (vec![1], AffineExpr::constant(2.0)), (vec![0], AffineExpr::constant(1.0))],
    )
    .unwrap();
    let c = prog.add_sos_with_basis("underestimated", &p, &["x"], &[mono(&[0]), mono(&[1])]).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    let mut xs = sol.values().to_vec();
    let t53 = 2f64.powi(53);
    let vals = [t53, 1.25, -t53, -1.0 + 2f64.powi(-20)];
    for (vi, val) in v.iter().zip(vals) {
        xs[vi.index()] = val;
    }
    let q11 = 1.0 + 2f64.powi(-20);
    assert_eq!(((t53 + 1.25) - t53) + vals[3], q11, "the f64 evaluation this test relies on");
    for (i, j, val) in [(0, 0, 1.0), (0, 1, 1.0), (1, 1, q11)] {
        xs[prog.gram_entry(c, i, j).unwrap().index()] = val;
    }
    let bad = sol.with_values(xs);
    println!("{}", bad.certificate());
    let chk = only_constraint(&bad);
    assert!(chk.float_passed, "the floating-point check must pass: {chk:?}");
    assert_eq!(chk.max_residual, 0.0);
    assert!(chk.lambda_min > 0.0 && chk.lambda_min < 1e-6);
    assert!(chk.rigorous.residual_bound >= 0.75, "{:?}", chk.rigorous);
    assert!(matches!(chk.rigorous.status, RigorousStatus::NotPositiveDefinite { .. }), "{:?}", chk.rigorous);
    assert!(!chk.passed && !bad.certified());
    let err = bad.require_certified().unwrap_err().to_string();
    assert!(err.contains("rigorous check"), "{err}");
    // The true polynomial is negative at x = −2 (exact: 1 − 4 + 4·(0.25 + 2⁻²⁰) = −2 + 2⁻¹⁸).
    assert!(1.0 - 4.0 + 4.0 * (0.25 + 2f64.powi(-20)) < 0.0);
}

/// (2) `x⁴ + 2x² + 1 = (x² + 1)²` and `(x² + 1)² − γ` at `γ = 0.5`: comfortably certified, both
/// checks pass, with a residual bound far below the solver tolerance and a small shift.
#[test]
fn comfortable_certificates_pass_both_checks() {
    let x = Polynomial::var("x");
    let p = &(&x.pow(4) + &(&x.pow(2) * 2.0)) + 1.0;
    for gamma in [0.0, 0.5] {
        let mut prog = SosProgram::new();
        prog.add_sos(&(AffinePolynomial::from(&p) - gamma)).unwrap();
        let sol = prog.solve(&SosSettings::default()).unwrap();
        println!("γ = {gamma}: {}", sol.certificate());
        let chk = &sol.certificate().sos[0];
        assert!(chk.float_passed && chk.rigorous.proved() && chk.passed, "{chk:?}");
        assert_eq!(chk.rigorous.unmatched_bound, 0.0);
        assert!(chk.rigorous.residual_bound < 1e-6);
        assert!(chk.rigorous.shift < 1e-5 && chk.rigorous.shift < chk.lambda_min);
        assert!(sol.certified() && sol.certificate().rigorous());
    }
    // An S-procedure certificate: x² + 1 ≥ 0 on [−1, 1], multipliers proved too.
    let mut prog = SosProgram::new();
    let bx = funnel_core::NamedBox::new().with("x", -1.0, 1.0).unwrap();
    prog.add_sos_on_box(&AffinePolynomial::from(&(&(&x * &x) + 1.0)), &bx, 2).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    println!("{}", sol.certificate());
    assert!(sol.certificate().sos.iter().all(|c| c.rigorous.proved()), "{}", sol.certificate());
    assert!(sol.certificate().sos.iter().any(|c| c.kind == funnel_sos::CheckKind::Multiplier));
}

/// A number `n / 2^DEN` with an `i128` numerator, for exact comparisons with `f64` ends.
const DEN: i32 = 72;

/// `k·2^-s` as a numerator over `2^DEN` (`s ≤ DEN`).
fn exact(k: i64, s: i32) -> i128 {
    (k as i128) << (DEN - s)
}

/// Compares the real `f` with `n / 2^DEN`: `Less`, `Equal` or `Greater`.
fn cmp_exact(f: f64, n: i128) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    assert!(f.is_finite());
    if f == 0.0 {
        return 0i128.cmp(&n);
    }
    let bits = f.to_bits();
    let sign = if bits >> 63 == 1 { -1i128 } else { 1 };
    let exp = ((bits >> 52) & 0x7ff) as i32;
    let frac = (bits & ((1u64 << 52) - 1)) as i128;
    // |f| = m · 2^e with an integer m.
    let (m, e) = if exp == 0 { (frac, -1074) } else { (frac | (1i128 << 52), exp - 1075) };
    let m = sign * m;
    // Compare m·2^(e+DEN) with n (|n| < 2^124 and |f| < 2^53 in this test).
    let sh = e + DEN;
    if sh >= 0 {
        assert!(sh <= 72, "value out of the test's range");
        (m << sh).cmp(&n)
    } else {
        // m·2^sh = m / 2^d: compare floor(m / 2^d) (and the remainder) with n. |m| < 2^53, so
        // a shift by more than 60 leaves 0 or −1 with the same meaning.
        let d = (-sh).min(60) as u32;
        let q = m >> d;
        let rem = m - (q << d);
        match q.cmp(&n) {
            Ordering::Equal if rem > 0 => Ordering::Greater,
            o => o,
        }
    }
}

/// (3) The interval arithmetic encloses exact results: random sums of products of
/// small-integers-over-powers-of-two, computed exactly in `i128` and with [`Interval`]; the
/// exact value lies in the enclosure, and exact operations give a point.
#[test]
fn interval_arithmetic_encloses_exact_rational_results() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut inexact = 0;
    for _ in 0..20_000 {
        let terms = rng.gen_range(1..=6);
        let mut acc = Interval::ZERO;
        let mut truth: i128 = 0;
        let mut scale = 0.0;
        for _ in 0..terms {
            // c·θ·x with |k| < 2^16 and denominators 2^0 … 2^24: products exact in 2^-72.
            let f: Vec<(i64, i32)> =
                (0..3).map(|_| (rng.gen_range(-(1i64 << 16)..(1i64 << 16)), rng.gen_range(0..=24))).collect();
            let v: Vec<f64> = f.iter().map(|(k, s)| *k as f64 * 2f64.powi(-s)).collect();
            let t = Interval::point(v[0]).mul_point(v[1]).mul_point(v[2]);
            let num = (f[0].0 as i128) * (f[1].0 as i128) * (f[2].0 as i128);
            let s = f[0].1 + f[1].1 + f[2].1;
            let exact_term = num << (DEN - s);
            assert_ne!(cmp_exact(t.lo, exact_term), std::cmp::Ordering::Greater, "{f:?} {v:?} {t:?} {exact_term}");
            assert_ne!(cmp_exact(t.hi, exact_term), std::cmp::Ordering::Less, "{f:?} {v:?} {t:?} {exact_term}");
            acc = acc + t;
            truth += exact_term;
            scale += (v[0] * v[1] * v[2]).abs();
            // Occasionally subtract an exact point.
            if rng.gen_bool(0.3) {
                let (k, s) = (rng.gen_range(-(1i64 << 40)..(1i64 << 40)), rng.gen_range(0..=60));
                acc = acc.sub_point(k as f64 * 2f64.powi(-s));
                truth -= exact(k, s);
                scale += (k as f64 * 2f64.powi(-s)).abs();
            }
        }
        assert!(acc.lo <= acc.hi);
        assert_ne!(cmp_exact(acc.lo, truth), std::cmp::Ordering::Greater, "{acc:?} vs {truth}");
        assert_ne!(cmp_exact(acc.hi, truth), std::cmp::Ordering::Less, "{acc:?} vs {truth}");
        if acc.lo != acc.hi {
            inexact += 1;
            // The width is a few ulps of the terms' magnitude: not a uselessly wide enclosure.
            assert!(acc.hi - acc.lo <= 1e-14 * scale, "{acc:?} for terms of size {scale}");
        } else {
            assert_eq!(cmp_exact(acc.lo, truth), std::cmp::Ordering::Equal, "a point must be exact");
        }
    }
    assert!(inexact > 1000, "the test must exercise rounding ({inexact} inexact)");
    // The directed operations on single floats against exact values, including an exact
    // product that round-to-nearest would not reveal.
    let a = 1.0 + 2f64.powi(-30);
    let b = 1.0 - 2f64.powi(-30);
    // a·b = 1 − 2⁻⁶⁰: not a float; the ends are 1 − 2⁻⁵³ and 1.
    assert_eq!(mul_down(a, b), 1.0f64.next_down());
    assert_eq!(mul_up(a, b), 1.0);
    assert_eq!(add_down(1e16, 1.0), 1e16);
    assert_eq!(add_up(1e16, 1.0), 1e16 + 2.0);
}

fn tridiagonal(n: usize) -> Vec<f64> {
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        a[i * n + i] = 2.0;
        if i + 1 < n {
            a[i * n + i + 1] = -1.0;
            a[(i + 1) * n + i] = -1.0;
        }
    }
    a
}

/// (4) The verified Cholesky test refuses singular matrices and matrices indefinite by one
/// ulp, and accepts well-conditioned positive definite ones.
#[test]
fn verified_cholesky_refuses_singular_and_one_ulp_indefinite_accepts_spd() {
    // Singular: [[1, 1], [1, 1]], and a rank-2 4×4 integer matrix vvᵀ + wwᵀ.
    assert!(matches!(verify_pd(&[1.0, 1.0, 1.0, 1.0], 2, 0.0), Err(PdFailure::CholeskyFailed { .. })));
    let (v, w) = ([1.0, 2.0, 3.0, 4.0], [2.0, -1.0, 0.0, 1.0]);
    let rank2: Vec<f64> = (0..16).map(|k| v[k / 4] * v[k % 4] + w[k / 4] * w[k % 4]).collect();
    assert!(verify_pd(&rank2, 4, 0.0).is_err());
    // Indefinite by one ulp: [[1, 1], [1, 1 − 2⁻⁵³]] has determinant −2⁻⁵³ < 0, and
    // [[1, 1 + 2⁻⁵²], [1 + 2⁻⁵², 1]] has λ_min = −2⁻⁵².
    let one_minus = 1.0f64.next_down();
    assert!(verify_pd(&[1.0, 1.0, 1.0, one_minus], 2, 0.0).is_err());
    let one_plus = 1.0f64.next_up();
    assert!(verify_pd(&[1.0, one_plus, one_plus, 1.0], 2, 0.0).is_err());
    // Nonpositive diagonal, NaN, asymmetric.
    assert_eq!(verify_pd(&[0.0, 0.0, 0.0, 1.0], 2, 0.0), Err(PdFailure::NonPositiveDiagonal { index: 0 }));
    assert_eq!(verify_pd(&[1.0, f64::NAN, f64::NAN, 1.0], 2, 0.0), Err(PdFailure::NotFinite));
    assert_eq!(verify_pd(&[1.0, 0.5, 0.25, 1.0], 2, 0.0), Err(PdFailure::NotSymmetric));
    // Well conditioned: the [−1, 2, −1] tridiagonal matrix of order 50 (λ_min = 2 − 2cos(π/51)
    // ≈ 3.8·10⁻³), and BᵀB + I for a random B of order 30.
    let t = tridiagonal(50);
    let shift = verify_pd(&t, 50, 0.0).unwrap();
    assert!(shift > 0.0 && shift < 1e-11, "{shift}");
    // With a radius: every X within r of it is PD while n·r < λ_min, not beyond.
    assert!(verify_pd(&t, 50, 5e-5).is_ok());
    assert!(verify_pd(&t, 50, 1e-4).is_err());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 30;
    let b: Vec<f64> = (0..n * n).map(|_| rng.gen_range(-1.0..1.0)).collect();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = (0..n).map(|k| b[k * n + i] * b[k * n + j]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
        }
    }
    // Exactly symmetric by construction (the same sum in the same order).
    assert!(verify_pd(&a, n, 0.0).is_ok());
    // A diagonal matrix with a tiny eigenvalue: provable above the rounding threshold only.
    assert!(verify_pd(&[1.0, 0.0, 0.0, 1e-10], 2, 0.0).is_ok());
    assert!(verify_pd(&[1.0, 0.0, 0.0, 1e-17], 2, 0.0).is_err());
}

/// Generator files record the check: `"rigorous"` / `"floating-point"`; a file without the
/// field (written before the rigorous check) still loads and counts as certified, checked in
/// floating point only; a file that says `"floating-point"` does not count.
#[test]
fn generator_certificates_record_the_check() {
    let base = serde_json::json!({
        "solver": "clarabel 0.11 (funnel-sos)",
        "statuses": ["Solved"],
        "gamma": -0.01,
        "sos_check_passed": true,
        "sos_margins": [0.1, 0.2],
    });
    let old: funnel_core::Certificate = serde_json::from_value(base.clone()).unwrap();
    assert_eq!(old.check, None);
    // A file from before the rigorous check (and before proofs) is no longer certified: it
    // cannot be re-checked (`funnel prove` attaches a proof).
    assert!(!old.is_certified());
    assert_eq!(old.sos_check_level(), SosCheckLevel::FloatingPoint);
    // Round trip: the old file is written back without the field.
    assert!(serde_json::to_value(&old).unwrap().get("check").is_none());
    let mut new = base.clone();
    new["check"] = "rigorous".into();
    let new: funnel_core::Certificate = serde_json::from_value(new).unwrap();
    assert_eq!(new.check, Some(SosCheckLevel::Rigorous));
    // Rigorous, but without a proof and a seal the record alone does not certify.
    assert!(!new.is_certified());
    let mut proved = new.clone();
    proved.proof = Some(funnel_core::Proof {
        degree_v: 2,
        degree_v_ref: 0,
        decrease: funnel_core::SosPoint { layout: String::new(), values: vec![] },
        containment: None,
        keys: None,
    });
    proved.digests.insert("V".into(), "sha256:…".into());
    assert!(proved.is_certified());
    assert_eq!(serde_json::to_value(&new).unwrap()["check"], "rigorous");
    let mut fp = base;
    fp["check"] = "floating-point".into();
    let fp: funnel_core::Certificate = serde_json::from_value(fp).unwrap();
    assert_eq!(fp.check, Some(SosCheckLevel::FloatingPoint));
    assert!(!fp.is_certified());
}
