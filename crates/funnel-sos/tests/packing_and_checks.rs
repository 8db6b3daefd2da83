//! svec packing of Gram blocks of orders 1–8 (nonnegative, second-order and PSD triangle
//! cones in one problem), certificate checks that fail on perturbed solutions, and typed
//! errors.

use funnel_core::{Monomial, Polynomial};
use funnel_sos::{
    box_polynomial, AffineExpr, AffinePolynomial, SolveStatus, SosError, SosProgram, SosSettings, SosSettingsBuilder,
    SosSolver,
};
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_symmetric(n: usize, rng: &mut ChaCha8Rng) -> DMatrix<f64> {
    let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
    // Distinct, non-symmetric-looking entries so a wrong packing (row-wise order, missing √2)
    // changes the answer.
    &a + a.transpose() + DMatrix::from_diagonal_element(n, n, 0.3)
}

fn power_basis(n: usize) -> Vec<Monomial> {
    (0..n as u32).map(|k| Monomial::new(vec![k])).collect()
}

/// For each order n = 1…8: a Gram block G_n with G_n = M_n − t_n I entry-wise (scalar
/// equalities), maximise Σ t_n ⇒ t_n = λ_min(M_n). All eight cones are in one problem:
/// 1×1 → nonnegative cone, 2×2 → second-order cone, ≥ 3 → PSD triangle cones.
#[test]
fn svec_packing_orders_1_to_8_in_one_problem() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut prog = SosProgram::new();
    let mut blocks = Vec::new();
    let mut objective = AffineExpr::zero();
    for n in 1..=8 {
        let m = random_symmetric(n, &mut rng);
        let sigma = prog.new_sos_polynomial_with_basis(&["x"], &power_basis(n)).unwrap();
        let t = prog.new_variable(&format!("t{n}"));
        for j in 0..n {
            for i in 0..=j {
                let q = sigma.entry(i, j).unwrap();
                if i == j {
                    prog.add_scalar_equal(q + t, m[(i, j)]).unwrap();
                } else {
                    prog.add_scalar_equal(q, m[(i, j)]).unwrap();
                }
            }
        }
        objective = objective + t;
        blocks.push((m, sigma, t));
    }
    prog.maximize(objective).unwrap();
    let settings = SosSettingsBuilder::default().tol_gap_rel(1e-10).tol_gap_abs(1e-10).build().unwrap();
    let solver = SosSolver::new(&prog, settings).unwrap();
    let sizes = solver.sizes();
    println!("{sizes}");
    assert_eq!(sizes.nonneg_rows, 1);
    assert_eq!(sizes.soc_cones, 1);
    assert_eq!(sizes.psd_orders, vec![3, 4, 5, 6, 7, 8]);
    let sol = solver.solve().unwrap();
    println!("{}", sol.info());
    for (m, sigma, t) in &blocks {
        let n = m.nrows();
        let lmin = m.clone().symmetric_eigen().eigenvalues.min();
        let got = sol.value(*t);
        println!("order {n}: t = {got:.9}, λ_min(M) = {lmin:.9}");
        assert!((got - lmin).abs() < 1e-6, "order {n}: {got} vs {lmin}");
        // The recovered Gram matrix is M − t I.
        let g = sol.multiplier_gram(sigma).unwrap();
        let expect = m - DMatrix::from_diagonal_element(n, n, got);
        assert!((g.matrix - expect).amax() < 1e-6, "order {n}");
    }
}

/// Recover a known PSD matrix: Gram block with fixed off-diagonals, minimise the trace ⟨I, Q⟩
/// with diag(Q) ≥ diag(M) fixed below by the scalar constraints and Q = M feasible and
/// optimal (M's diagonal is the minimum once off-diagonals are fixed and M is PD with the
/// diagonal lower bounds active).
#[test]
fn recover_known_pd_matrix_orders_4_to_8() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for n in 4..=8 {
        let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let m = &a * a.transpose() + DMatrix::from_diagonal_element(n, n, 0.5);
        let mut prog = SosProgram::new();
        let sigma = prog.new_sos_polynomial_with_basis(&["x"], &power_basis(n)).unwrap();
        let mut trace = AffineExpr::zero();
        for j in 0..n {
            for i in 0..=j {
                let q = sigma.entry(i, j).unwrap();
                if i == j {
                    prog.add_le(m[(i, i)], q).unwrap();
                    trace = trace + q;
                } else {
                    prog.add_scalar_equal(q, m[(i, j)]).unwrap();
                }
            }
        }
        prog.minimize(trace).unwrap();
        let sol = prog.solve(&SosSettings::default()).unwrap();
        let g = sol.multiplier_gram(&sigma).unwrap();
        assert!((g.matrix - &m).amax() < 1e-6, "order {n}");
        assert!(sol.certified(), "{}", sol.certificate());
    }
}

#[test]
fn perturbed_solution_fails_the_check() {
    let x = Polynomial::var("x");
    let p = &(&x.pow(4) + &(&x.pow(2) * 2.0)) + 1.0;
    let mut prog = SosProgram::new();
    let c = prog.add_sos(&AffinePolynomial::from(&p)).unwrap();
    let sol = prog.solve(&SosSettings::default()).unwrap();
    assert!(sol.certified());
    let lmin = sol.certificate().sos[0].lambda_min;
    // 1. Perturb one Gram entry: the residual exceeds λ_min / N.
    let g = sol.gram(c).unwrap();
    let mut xs = sol.values().to_vec();
    let k = prog.gram_entry(c, 0, 0).unwrap().index();
    assert_eq!(xs[k], g.matrix[(0, 0)]);
    xs[k] += lmin; // residual lmin on the constant monomial; N·lmin > λ_min(Q + δ) fails
    let bad = sol.with_values(xs);
    println!("{}", bad.certificate());
    assert!(!bad.certified());
    assert!(matches!(bad.require_certified(), Err(SosError::NotCertified { .. })));
    // 2. A residual-free but indefinite Gram matrix: x⁴ + 2x² + 1 = mᵀQm for
    //    Q = [[1, 0, -a], [0, 2 + 2a, 0], [-a, 0, 1]] for every a; a = 2 makes Q indefinite.
    let mut xs = sol.values().to_vec();
    let n = 3;
    let gm = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, -2.0, 0.0, 6.0, 0.0, -2.0, 0.0, 1.0]);
    for j in 0..n {
        for i in 0..=j {
            xs[prog.gram_entry(c, i, j).unwrap().index()] = gm[(i, j)];
        }
    }
    let bad = sol.with_values(xs);
    println!("{}", bad.certificate());
    let chk = &bad.certificate().sos[0];
    assert!(chk.max_residual < 1e-12 && chk.lambda_min < 0.0 && !bad.certified());
}

#[test]
fn typed_errors() {
    let x = Polynomial::var("x");
    // Odd degree.
    let mut prog = SosProgram::new();
    let e = prog.add_sos(&AffinePolynomial::from(&x.pow(3))).unwrap_err();
    println!("{e}");
    assert!(matches!(e, SosError::Malformed(ref m) if m.contains("odd degree")));
    // Odd multiplier degree, odd SOS polynomial degree.
    assert!(prog.new_sos_polynomial(&["x"], 3).is_err());
    // Empty program.
    let e = SosProgram::new().solve(&SosSettings::default()).unwrap_err();
    println!("{e}");
    assert!(matches!(e, SosError::Malformed(_)));
    // Bilinear product.
    let mut prog = SosProgram::new();
    let a = prog.new_free_polynomial(&["x"], 1).unwrap();
    assert!(matches!(a.try_mul(&a), Err(SosError::Malformed(_))));
    // Variable of another program.
    let mut other = SosProgram::new();
    let _ = other.new_variable("a");
    let b = other.new_variable("b");
    let mut prog = SosProgram::new();
    assert!(matches!(prog.add_nonneg(b), Err(SosError::Malformed(_))));
    // Non-finite data.
    let mut prog = SosProgram::new();
    let v = prog.new_variable("v");
    assert!(prog.add_nonneg(v * f64::NAN).is_err());
    assert!(prog.new_parameter("p", f64::INFINITY).is_err());
    // Unbounded objective: maximise γ s.t. (1 + γ) x² SOS.
    let mut prog = SosProgram::new();
    let g = prog.new_variable("gamma");
    prog.add_sos(&(AffinePolynomial::from(g + 1.0)).mul_poly(&(&x * &x))).unwrap();
    prog.maximize(g).unwrap();
    let e = prog.solve(&SosSettings::default()).unwrap_err();
    println!("{e}");
    assert!(matches!(e, SosError::DualInfeasible { .. }));
    // Iteration limit.
    let p = &(&x.pow(4) + &(&x.pow(2) * 2.0)) + 1.0;
    let mut prog = SosProgram::new();
    prog.add_sos(&AffinePolynomial::from(&p)).unwrap();
    let s = SosSettingsBuilder::default().max_iter(1).build().unwrap();
    let e = prog.solve(&s).unwrap_err();
    println!("{e}");
    assert!(matches!(e, SosError::IterationLimit { .. }));
    assert_eq!(e.info().unwrap().iterations, 1);
    // Structurally infeasible: x y is not SOS (no basis monomial can produce it).
    let mut prog = SosProgram::new();
    let xy = &x * &Polynomial::var("y");
    prog.add_sos(&AffinePolynomial::from(&xy)).unwrap();
    let _ = prog.new_variable("unused");
    let e = prog.solve(&SosSettings::default()).unwrap_err();
    println!("{e}");
    assert!(matches!(&e, SosError::Infeasible { info, .. } if info.status == SolveStatus::StructurallyInfeasible));
}

/// A box whose bounds are parameters: bisection on its size only changes numbers.
#[test]
fn parametrised_box_bisection() {
    // 1 − x² + 0.5 x ≥ 0 on [−r, r] holds iff r ≤ r* where r* = smaller |root| of 1 + 0.5x − x²:
    // roots (0.5 ± √4.25)/2 → −0.7808, 1.2808; so r* = 0.7808.
    let x = Polynomial::var("x");
    let p = AffinePolynomial::from(&(&(1.0 - &(&x * &x)) + &(&x * 0.5)));
    let mut prog = SosProgram::new();
    let lo = prog.new_parameter("lo", -0.5).unwrap();
    let hi = prog.new_parameter("hi", 0.5).unwrap();
    let g = box_polynomial("x", lo, hi).unwrap();
    prog.add_sos_on_set(&p, &[g], 2).unwrap();
    let mut solver = SosSolver::new(&prog, SosSettings::default()).unwrap();
    let (mut ok, mut bad) = (0.0, 2.0);
    let mut solves = 0;
    while bad - ok > 1e-3 {
        let r = 0.5 * (ok + bad);
        solver.set_parameter(lo, -r).unwrap();
        solver.set_parameter(hi, r).unwrap();
        solves += 1;
        match solver.solve() {
            Ok(s) if s.certified() => ok = r,
            _ => bad = r,
        }
    }
    println!("bisection: certified r = {ok:.4} after {solves} solves");
    assert!((ok - 0.7808).abs() < 5e-3, "{ok}");
}

/// The controller/multiplier step of bilinear alternation: V̂ is a parameter polynomial (fixed
/// data), multipliers are decision variables; replacing V̂'s coefficients re-solves the same
/// compiled program.
#[test]
fn parameter_polynomial_resolve() {
    let (x, y) = (Polynomial::var("x"), Polynomial::var("y"));
    // ẋ = −x + y², ẏ = −y on the box [−0.5, 0.5]².
    let fx = &-&x + &(&y * &y);
    let fy = -&y;
    let mut prog = SosProgram::new();
    let v = prog.new_parameter_polynomial("V", &["x", "y"], 2).unwrap();
    let vp = v.polynomial();
    let vdot = &(&vp.derivative("x") * &fx) + &(&vp.derivative("y") * &fy);
    let n2 = &(&x * &x) + &(&y * &y);
    let lin = funnel_sos::basis::full_basis(2, 1, 1);
    let mut p = &(-&vdot) - &(AffinePolynomial::from(&n2) * 1e-2);
    for z in [&x, &y] {
        let mu = prog.new_sos_polynomial_with_basis(&["x", "y"], &lin).unwrap();
        p = &p - &(mu.polynomial() * &(0.25 - &(z * z)));
    }
    prog.add_sos(&p).unwrap();
    let mut solver = SosSolver::new(&prog, SosSettings::default()).unwrap();
    solver.set_parameter_polynomial(&v, &n2).unwrap();
    let good = solver.solve().unwrap();
    assert!(good.certified(), "{}", good.certificate());
    // V = x² − y² is not a Lyapunov function: its derivative is positive along y.
    solver.set_parameter_polynomial(&v, &(&(&x * &x) - &(&y * &y))).unwrap();
    assert!(solver.solve().map(|s| !s.certified()).unwrap_or(true));
    // A term outside the parameter polynomial's support is rejected.
    assert!(solver.set_parameter_polynomial(&v, &x.pow(3)).is_err());
}
