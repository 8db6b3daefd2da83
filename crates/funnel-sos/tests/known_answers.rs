//! Known-answer tests of the SOS engine: the answers the engine must reproduce.

use funnel_core::{Monomial, NamedBox, Polynomial};
use funnel_sos::basis::full_basis;
use funnel_sos::{AffinePolynomial, MarginScope, SosError, SosProgram, SosSettings, SosSolver};

fn x() -> Polynomial {
    Polynomial::var("x")
}
fn y() -> Polynomial {
    Polynomial::var("y")
}

fn motzkin() -> Polynomial {
    let (x, y) = (x(), y());
    &(&(&x.pow(4) * &y.pow(2)) + &(&x.pow(2) * &y.pow(4))) - &(&(&(&x.pow(2) * &y.pow(2)) * 3.0) - 1.0)
}

#[test]
fn quartic_is_sos_and_certified() {
    let x = x();
    let p = &(&x.pow(4) + &(&x.pow(2) * 2.0)) + 1.0;
    let mut prog = SosProgram::new();
    let c = prog.add_sos(&AffinePolynomial::from(&p)).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    println!("{}\n{}", sol.info(), sol.certificate());
    assert!(sol.certified(), "{}", sol.certificate());
    let g = sol.gram(c).unwrap();
    println!("basis {}", g.basis_string());
    assert_eq!(g.basis.len(), 3);
    assert!(g.polynomial().approx_eq(&p, 1e-6));
    assert!(sol.require_certified().is_ok());
}

#[test]
fn motzkin_is_not_sos() {
    let mut prog = SosProgram::new();
    let c = prog.add_sos(&AffinePolynomial::from(&motzkin())).unwrap();
    let st = prog.basis_stats(c).unwrap().clone();
    println!("Motzkin: Newton basis {} vs full basis {}", st.basis, st.full);
    match prog.solve(&SosSettings::default()) {
        Err(e @ SosError::Infeasible { .. }) => println!("{e}"),
        other => panic!("Motzkin must be reported infeasible, got {other:?}"),
    }
}

#[test]
fn motzkin_times_sum_of_squares_is_sos() {
    let (x, y) = (x(), y());
    let q = &(&(&x * &x) + &(&y * &y)) + 1.0;
    let p = &q * &motzkin();
    let mut prog = SosProgram::new();
    let c = prog.add_sos(&AffinePolynomial::from(&p)).unwrap();
    let st = prog.basis_stats(c).unwrap().clone();
    println!("(x²+y²+1)·Motzkin: Newton basis {} vs full basis {}", st.basis, st.full);
    assert!(st.basis < st.full);
    let sol = prog.solve(&SosSettings::default()).expect("(x²+y²+1)·Motzkin is SOS");
    println!("{}\n{}", sol.info(), sol.certificate());
    let chk = &sol.certificate().sos[0];
    assert!(chk.max_residual < 1e-6, "{}", sol.certificate());
    // p has real zeros at (±1, ±1), so every Gram matrix of p is singular
    // (m(1,1)ᵀ Q m(1,1) = p(1,1) = 0): a floating-point certificate with a positive margin
    // cannot exist, and the check must say so rather than trust the solver.
    assert!(chk.lambda_min < 1e-6);
    let g = sol.gram(c).unwrap();
    assert!(g.polynomial().approx_eq(&p, 1e-5));
}

fn camel() -> Polynomial {
    let (x, y) = (x(), y());
    let terms =
        [&x.pow(2) * 4.0, &x.pow(4) * -2.1, &x.pow(6) * (1.0 / 3.0), &x * &y, &y.pow(2) * -4.0, &y.pow(4) * 4.0];
    terms.into_iter().sum()
}

#[test]
fn six_hump_camel_minimum() {
    let p = camel();
    let mut prog = SosProgram::new();
    let gamma = prog.new_variable("gamma");
    let c = prog.add_sos(&(AffinePolynomial::from(&p) - gamma)).unwrap();
    prog.maximize(gamma).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    let g = sol.value(gamma);
    println!("camel: γ* = {g:.6}; {}", sol.info());
    println!("basis {}", sol.gram(c).unwrap().basis_string());
    assert!((g - (-1.0316)).abs() < 1e-3, "γ* = {g}");
    println!("{}", sol.certificate());

    // Re-solve the same compiled program with γ a parameter: certified below γ*, infeasible
    // above it. Only numbers change between the solves.
    let mut prog = SosProgram::new();
    let t = prog.new_parameter("gamma", 0.0).unwrap();
    prog.add_sos(&(AffinePolynomial::from(&p) - t)).unwrap();
    let mut solver = SosSolver::new(&prog, SosSettings::default()).unwrap();
    solver.set_parameter(t, g - 0.01).unwrap();
    let below = solver.solve().unwrap();
    println!("γ = γ* − 0.01: {}\n{}", below.info(), below.certificate());
    assert!(below.certified());
    solver.set_parameter(t, g + 0.01).unwrap();
    let above = solver.solve();
    assert!(matches!(above, Err(SosError::Infeasible { .. })), "{above:?}");
}

/// Searches a quadratic V = a x² + b xy + c y² with V − ε(x² + y²) SOS and
/// −V̇ − ε(x² + y²) ≥ 0 on the box [−r, r]² by the S-procedure
/// `−V̇ − ε|z|² − Σ μ_i (r² − z_i²)` SOS, with μ_i SOS quadratic forms (basis {x, y}: a constant
/// term in μ_i would force p(0) < 0 unless it vanished, making every Gram matrix singular).
fn lyapunov(fx: &Polynomial, fy: &Polynomial, r: f64) -> Result<funnel_sos::SosSolution, SosError> {
    let eps = 1e-2;
    let mut prog = SosProgram::new();
    let quad = full_basis(2, 2, 2);
    let lin = full_basis(2, 1, 1);
    let v = prog.new_free_polynomial_with_basis(&["x", "y"], &quad).unwrap();
    let n2 = &(&x() * &x()) + &(&y() * &y());
    prog.add_sos(&(&v - &(&n2 * eps))).unwrap();
    let vdot = &(&v.derivative("x") * fx) + &(&v.derivative("y") * fy);
    let mut p = &(-&vdot) - &(&n2 * eps);
    for z in [x(), y()] {
        let mu = prog.new_sos_polynomial_with_basis(&["x", "y"], &lin).unwrap();
        p = &p - &(mu.polynomial() * &(r * r - &(&z * &z)));
    }
    prog.add_sos_named("lyapunov decrease", &p).unwrap();
    let sol = prog.solve(&SosSettings::default())?;
    println!("V = {:.4}; {}\n{}", sol.polynomial(&v), sol.info(), sol.certificate());
    Ok(sol)
}

#[test]
fn add_sos_on_box_runs() {
    // x² + 1 ≥ 0 on [−1, 1] with degree-0 multipliers: trivially certified.
    let p = AffinePolynomial::from(&(&(&x() * &x()) + 1.0));
    let mut prog = SosProgram::new();
    let bx = NamedBox::new().with("x", -1.0, 1.0).unwrap();
    let on = prog.add_sos_on_box(&p, &bx, 0).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    println!("{}\n{}", sol.info(), sol.certificate());
    assert!(sol.certified());
    assert_eq!(sol.multiplier_gram(&on.multipliers[0]).unwrap().basis.len(), 1);
    // 1 − x² ≥ 0 on [−1, 1] needs the multiplier (global SOS fails).
    let p = AffinePolynomial::from(&(1.0 - &(&x() * &x())));
    let mut prog = SosProgram::new();
    prog.add_sos_on_box(&p, &bx, 0).unwrap();
    assert!(prog.solve(&SosSettings::default()).is_ok());
    let mut prog = SosProgram::new();
    prog.add_sos(&p).unwrap();
    assert!(prog.solve(&SosSettings::default()).unwrap_err().is_infeasible());
}

#[test]
fn lyapunov_found_for_stable_rejected_for_unstable() {
    // ẋ = −x + y², ẏ = −y: locally asymptotically stable.
    let fx = &-&x() + &(&y() * &y());
    let fy = -&y();
    let sol = lyapunov(&fx, &fy, 0.5).expect("stable system has a quadratic Lyapunov function");
    assert!(sol.certified(), "{}", sol.certificate());
    // ẋ = x + y², ẏ = −y: a saddle, unstable.
    let fx = &x() + &(&y() * &y());
    match lyapunov(&fx, &fy, 0.5) {
        Err(e) => {
            println!("unstable: {e}");
            assert!(e.is_infeasible());
        }
        Ok(sol) => panic!("unstable system must have no Lyapunov function: {}", sol.info()),
    }
}

#[test]
fn equality_constrained_program() {
    // q free quartic with q = x⁴ + b x² + 1 coefficient-wise, q SOS, minimise b: b* = −2
    // ((x² − 1)² + (b + 2)x²).
    let xx = x();
    let mut prog = SosProgram::new();
    let q = prog.new_free_polynomial(&["x"], 4).unwrap();
    let b = prog.new_variable("b");
    let target = AffinePolynomial::from(&(&xx.pow(4) + 1.0)) + AffinePolynomial::from(b).mul_poly(&xx.pow(2));
    prog.add_equal(&q, &target).unwrap();
    prog.add_sos(&q).unwrap();
    prog.minimize(b).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    println!("b* = {}; {}\n{}", sol.value(b), sol.info(), sol.certificate());
    assert!((sol.value(b) + 2.0).abs() < 1e-5);
    assert!(sol.certificate().equalities[0].passed);
    assert!(sol.polynomial(&q).approx_eq(&(&(&xx.pow(4) - &(&xx.pow(2) * 2.0)) + 1.0), 1e-4));
}

#[test]
fn newton_basis_smaller_on_sparse_example() {
    // x⁴y⁴ + x²y² + x² + 1 in (x, y, z-free): Newton basis vs all monomials of degree ≤ 4.
    let (x, y) = (x(), y());
    let p = &(&(&(&x.pow(4) * &y.pow(4)) + &(&x.pow(2) * &y.pow(2))) + &x.pow(2)) + 1.0;
    let mut prog = SosProgram::new();
    let c = prog.add_sos(&AffinePolynomial::from(&p)).unwrap();
    let st = prog.basis_stats(c).unwrap().clone();
    let basis: Vec<String> =
        prog.sos_constraint_basis(c).iter().map(|m: &Monomial| m.display(&prog.sos_constraint_vars(c))).collect();
    println!("Newton basis {} {:?} vs full basis {}", st.basis, basis, st.full);
    assert!(st.basis < st.full);
    let sol = prog.solve(&SosSettings::default()).unwrap();
    assert!(sol.certified(), "{}", sol.certificate());
}

/// `x⁴ + 2x² + 1 = mᵀQm` with `m = (1, x, x²)`: `Q = [[1, 0, a], [0, 2 − 2a, 0], [a, 0, 1]]`,
/// eigenvalues `1 ± a` and `2 − 2a`. The largest uniform margin `Q ⪰ mI` is `m = 1` (at
/// `a = 0`); maximising the Gram margin must find it, and the Gram read back must be `Q`,
/// not the slack `Q − mI`.
#[test]
fn gram_margin_is_maximised_and_read_back() {
    let x = x();
    let p = &(&x.pow(4) + &(&x.pow(2) * 2.0)) + 1.0;
    let mut prog = SosProgram::new();
    let c = prog.add_sos(&AffinePolynomial::from(&p)).unwrap();
    let m = prog.new_variable("margin");
    prog.add_nonneg(m).unwrap();
    prog.add_le(m, 10.0).unwrap();
    prog.set_gram_margin(m, MarginScope::Constraints).unwrap();
    prog.maximize(m).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    assert!(sol.certified(), "{}", sol.certificate());
    assert!((sol.value(m) - 1.0).abs() < 1e-6, "margin {}", sol.value(m));
    let g = sol.gram(c).unwrap();
    assert!((g.lambda_min() - 1.0).abs() < 1e-6, "λ_min {}", g.lambda_min());
    assert!(g.polynomial().approx_eq(&p, 1e-7));
    // Without the margin the same program is the plain one (any PSD Gram).
    let mut plain = SosProgram::new();
    plain.add_sos(&AffinePolynomial::from(&p)).unwrap();
    assert!(plain.solve(&SosSettings::default()).unwrap().certified());
}

/// `x² + 1 − σ` SOS with a multiplier `σ ≥ 0` (degree 0): lifting the constraint's Gram only,
/// `σ = 0` leaves `diag(1, 1)` and the largest margin is 1; lifting every Gram, `σ ≥ m` and
/// `1 − σ ≥ m` give 1/2.
#[test]
fn the_margin_scope_decides_which_grams_are_lifted() {
    let mut margins = Vec::new();
    for scope in [MarginScope::Constraints, MarginScope::All] {
        let mut prog = SosProgram::new();
        let sigma = prog.new_sos_polynomial(&["x"], 0).unwrap().polynomial().clone();
        let p = &AffinePolynomial::from(&(&x().pow(2) + 1.0)) - &sigma;
        prog.add_sos(&p).unwrap();
        let m = prog.new_variable("margin");
        prog.add_nonneg(m).unwrap();
        prog.add_le(m, 10.0).unwrap();
        prog.set_gram_margin(m, scope).unwrap();
        prog.maximize(m).unwrap();
        let sol = prog.solve(&SosSettings::default()).unwrap();
        assert!(sol.certified(), "{}", sol.certificate());
        margins.push(sol.value(m));
    }
    assert!((margins[0] - 1.0).abs() < 1e-6 && (margins[1] - 0.5).abs() < 1e-6, "{margins:?}");
}

/// Diagonal consistency inside the blocks of a block-diagonal Gram: `x` alone in its block
/// cannot produce `x²` when the support lacks it.
#[test]
fn block_diagonal_consistency_drops_unreachable_monomials() {
    let mono = |e: &[u32]| Monomial::new(e.to_vec());
    // Support {1, x⁴}: blocks [1, x²] and [x]; x² (2·(2) = 4 ∈ S) stays, x (2 ∉ S) goes.
    let support = [mono(&[0]), mono(&[4])];
    let blocks = vec![vec![mono(&[0]), mono(&[2])], vec![mono(&[1])]];
    let (kept, removed) = funnel_sos::basis::prune_blocks(&support, &blocks);
    assert_eq!(removed, 1);
    assert_eq!(kept, vec![vec![mono(&[0]), mono(&[2])], vec![]]);
    // In one block x stays: the product 1·x² also produces x², so Q_xx need not vanish.
    let (kept, removed) = funnel_sos::basis::prune_blocks(&support, &[vec![mono(&[0]), mono(&[1]), mono(&[2])]]);
    assert_eq!(removed, 0);
    assert_eq!(kept[0].len(), 3);
}

#[test]
fn substitute_and_degree_in() {
    let t = Polynomial::var("t");
    let p = &(&x() + &(&t * &y())) + &(&t * &t);
    let ap = AffinePolynomial::from(&p);
    assert_eq!(ap.degree_in("t"), 2);
    assert_eq!(ap.degree_in("z"), 0);
    let at2 = ap.substitute("t", 2.0);
    assert_eq!(at2.degree_in("t"), 0);
    assert!(!at2.vars().iter().any(|v| v == "t"));
    let expect = &(&x() + &(&y() * 2.0)) + 4.0;
    let got = at2.eval_coefficients(&[], &[]);
    assert!(got.approx_eq(&expect, 1e-15), "{got}");
}

/// Rosenbrock's `(1 − x)² + 100(y − x²)²`: its lower bound `γ* = 0` is right, but every Gram
/// matrix over the Newton basis `[1, x, y, x²]` is singular (the `{y, x²}` block is
/// `[[100, −100], [−100, 100]]` for every γ), so no γ certifies — below γ* too. The failure
/// must say that, not advise "a less ambitious objective", which cannot help.
#[test]
fn rosenbrocks_bound_fails_with_advice_that_fits_the_singular_gram() {
    let (x, y) = (Polynomial::var("x"), Polynomial::var("y"));
    let a = &Polynomial::constant(1.0) - &x;
    let b = &y - &x.pow(2);
    let p = &a.pow(2) + &(&b.pow(2) * 100.0);
    let mut prog = SosProgram::new();
    let t = prog.new_parameter("gamma", 0.0).unwrap();
    prog.add_sos(&(AffinePolynomial::from(&p) - t)).unwrap();
    let mut solver = SosSolver::new(&prog, SosSettings::default()).unwrap();
    solver.set_parameter(t, -0.1).unwrap();
    let sol = solver.solve().unwrap();
    let e = sol.require_certified().unwrap_err();
    let text = e.to_string();
    assert!(
        matches!(e, SosError::NotCertified { cause: funnel_sos::certificate::FailureCause::SingularGram { .. }, .. }),
        "{text}"
    );
    assert!(text.contains("singular") && text.contains("facial reduction"), "{text}");
    assert!(!text.contains("re-solve at a less ambitious"), "{text}");
}
