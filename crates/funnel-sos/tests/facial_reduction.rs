//! Facial reduction (`SosSolver::solve_with_facial_reduction`): programs whose Gram matrices
//! are all singular over the Newton basis, certified exactly over a reduced polynomial basis.

use funnel_core::Polynomial;
use funnel_sos::certificate::{FailureCause, ProofMethod, RigorousStatus};
use funnel_sos::{
    AffinePolynomial, CheckKind, FacialSettings, FacialStop, SosError, SosProgram, SosSettings, SosSolver,
};

fn x() -> Polynomial {
    Polynomial::var("x")
}
fn y() -> Polynomial {
    Polynomial::var("y")
}

fn rosenbrock() -> Polynomial {
    let a = &Polynomial::constant(1.0) - &x();
    let b = &y() - &x().pow(2);
    &a.pow(2) + &(&b.pow(2) * 100.0)
}

fn goldstein_price() -> Polynomial {
    let (x, y) = (x(), y());
    let s = &(&x + &y) + 1.0;
    let t1: Polynomial =
        [Polynomial::constant(19.0), &x * -14.0, &x.pow(2) * 3.0, &y * -14.0, &(&x * &y) * 6.0, &y.pow(2) * 3.0]
            .into_iter()
            .sum();
    let a = &(&s.pow(2) * &t1) + 1.0;
    let d = &(&x * 2.0) - &(&y * 3.0);
    let t2: Polynomial =
        [Polynomial::constant(18.0), &x * -32.0, &x.pow(2) * 12.0, &y * 48.0, &(&x * &y) * -36.0, &y.pow(2) * 27.0]
            .into_iter()
            .sum();
    let b = &(&d.pow(2) * &t2) + 30.0;
    &a * &b
}

fn motzkin_times_sos() -> Polynomial {
    let (x, y) = (x(), y());
    let m = &(&(&(&x.pow(4) * &y.pow(2)) + &(&x.pow(2) * &y.pow(4))) - &(&(&x.pow(2) * &y.pow(2)) * 3.0)) + 1.0;
    &(&(&(&x * &x) + &(&y * &y)) + 1.0) * &m
}

/// `max γ s.t. p − γ SOS, γ ≤ γ̄` with `γ̄` a parameter.
fn lower_bound_program(p: &Polynomial) -> (SosSolver, funnel_sos::Var, funnel_sos::Param, funnel_sos::SosConstraint) {
    let mut prog = SosProgram::new();
    let gamma = prog.new_variable("gamma");
    let cap = prog.new_parameter("gamma_cap", 1e6).unwrap();
    let c = prog.add_sos(&(AffinePolynomial::from(p) - gamma)).unwrap();
    prog.add_le(gamma, cap).unwrap();
    prog.maximize(gamma).unwrap();
    (SosSolver::new(&prog, SosSettings::default()).unwrap(), gamma, cap, c)
}

/// Rosenbrock's lower bound: the plain solve finds γ* ≈ 0 but cannot certify it (every Gram
/// over `[1, y, x, x²]` is singular). Facial reduction finds the face `[1, x, x² − y]`
/// (`y − x²` up to sign) and certifies exactly. The certified bound needs a margin below
/// `γ* = 0`: the minimiser `(1, 1)` is a real zero of `p − γ*`, so at `γ*` even the reduced
/// Gram is singular (`b(1, 1) = (1, 1, 0)` is in its kernel), and its smallest eigenvalue grows
/// like `(γ* − γ)/2` below — `γ̄ = γ₁ − 10⁻⁴` gives `λ_min(Q′) = 5·10⁻⁵`, far above the
/// solver's residual (`10⁻⁹`), hence the tolerance `γ ≥ −10⁻³`.
#[test]
fn rosenbrocks_lower_bound_certifies_on_the_reduced_basis() {
    let (mut solver, gamma, cap, c) = lower_bound_program(&rosenbrock());
    let first = solver.solve().unwrap();
    let g1 = first.value(gamma);
    assert!(!first.certified());
    assert!(g1.abs() < 1e-6, "γ₁ = {g1}");
    solver.set_parameter(cap, g1 - 1e-4).unwrap();
    let sol = solver.solve_with_facial_reduction(&FacialSettings::default()).unwrap();
    let g = sol.value(gamma);
    println!("Rosenbrock: certified γ = {g:.9e}\n{:?}\n{}", sol.facial_reduction(), sol.certificate());
    sol.require_certified().unwrap();
    // γ* = 0: a certified γ > 0 would be a false proof.
    assert!((-1e-3..=0.0).contains(&g), "γ = {g}");
    let report = sol.facial_reduction().unwrap();
    assert_eq!(report.stop, FacialStop::Certified);
    assert_eq!((report.rounds.len(), report.rounds[0].from, report.rounds[0].to), (1, 4, 3));
    let chk = sol.certificate().sos.iter().find(|c| c.kind == CheckKind::Constraint).unwrap();
    assert!(matches!(chk.rigorous.proof, ProofMethod::ExactOnFace { basis: 3, .. }), "{:?}", chk.rigorous);
    let (basis, _) = sol.reduced_gram(c).unwrap();
    assert!(basis.iter().any(|b| b == "y - x^2" || b == "x^2 - y"), "{basis:?}");
}

/// At γ̄ = ∞ the optimum γ₁ ≈ 0 is a real zero: facial reduction drops it as well, and the
/// face it finds forces `γ = 0` exactly, which the solver's `γ₁` is not — the exact check
/// refuses it, and no false certificate comes out.
#[test]
fn at_the_optimum_itself_facial_reduction_certifies_nothing_false() {
    let (solver, gamma, _, _) = lower_bound_program(&rosenbrock());
    let sol = solver.solve_with_facial_reduction(&FacialSettings::default()).unwrap();
    println!("{:?}\n{}", sol.facial_reduction(), sol.certificate());
    if sol.certified() {
        assert!(sol.value(gamma) <= 0.0, "false proof: γ = {}", sol.value(gamma));
    }
}

/// The plain solve keeps its advice (facial reduction not tried); with facial reduction
/// switched off by calling `solve`, nothing changes.
#[test]
fn without_facial_reduction_the_advice_points_to_it() {
    let (mut solver, _, cap, _) = lower_bound_program(&rosenbrock());
    solver.set_parameter(cap, -0.1).unwrap();
    let e = solver.solve().unwrap().require_certified().unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, SosError::NotCertified { cause: FailureCause::SingularGram { facial: None, .. }, .. }));
    assert!(text.contains("solve_with_facial_reduction"), "{text}");
    // The same at γ = −0.1 with facial reduction certifies.
    let sol = solver.solve_with_facial_reduction(&FacialSettings::default()).unwrap();
    sol.require_certified().unwrap();
}

/// With no room to reduce (one round allowed, and the kernel tolerance so tight that nothing
/// counts as a kernel), the advice says facial reduction was tried and why it stopped.
#[test]
fn when_facial_reduction_stops_the_advice_says_why() {
    let (mut solver, _, cap, _) = lower_bound_program(&rosenbrock());
    solver.set_parameter(cap, -0.1).unwrap();
    let fs = FacialSettings { kernel_tol: 1e-30, ..FacialSettings::default() };
    let sol = solver.solve_with_facial_reduction(&fs).unwrap();
    assert_eq!(sol.facial_reduction().unwrap().stop, FacialStop::NotSingular);
    let e = sol.require_certified().unwrap_err();
    let text = e.to_string();
    assert!(matches!(e, SosError::NotCertified { cause: FailureCause::SingularGram { facial: Some(_), .. }, .. }));
    assert!(text.contains("facial reduction was tried"), "{text}");
}

/// `(x² + y² + 1)·Motzkin` is SOS with real zeros `(±1, ±1)`: every Gram over the Newton basis
/// is singular; on the face (basis 9 → 5) the exact check proves it.
#[test]
fn motzkin_times_a_square_is_proved_sos_on_its_face() {
    let mut prog = SosProgram::new();
    prog.add_sos(&AffinePolynomial::from(&motzkin_times_sos())).unwrap();
    let solver = SosSolver::new(&prog, SosSettings::default()).unwrap();
    assert!(!solver.solve().unwrap().certified());
    let sol = solver.solve_with_facial_reduction(&FacialSettings::default()).unwrap();
    println!("{:?}\n{}", sol.facial_reduction(), sol.certificate());
    sol.require_certified().unwrap();
    let chk = &sol.certificate().sos[0];
    assert!(matches!(chk.rigorous.proof, ProofMethod::ExactOnFace { basis: 5, .. }), "{:?}", chk.rigorous);
}

/// A polynomial moved off the face by one ulp is rejected: over `[1, x, x² − y]` the
/// coefficients of `x⁴, x²y, y²` come from one Gram entry and must stay `1 : −2 : 1`.
#[test]
fn a_polynomial_one_ulp_off_the_face_is_rejected() {
    let mut prog = SosProgram::new();
    let c = prog.new_variable("c");
    let gamma = prog.new_parameter("gamma", -1e-3).unwrap();
    let (x, y) = (x(), y());
    let rest = &(&(&Polynomial::constant(1.0) - &x).pow(2) + &(&(&x.pow(2) * &y) * -200.0)) + &(&x.pow(4) * 100.0);
    let p = (&AffinePolynomial::from(&rest) + &AffinePolynomial::constant(c).mul_poly(&y.pow(2)))
        - AffinePolynomial::constant(gamma);
    prog.add_sos(&p).unwrap();
    prog.add_scalar_equal(c, 100.0).unwrap();
    let sol = SosSolver::new(&prog, SosSettings::default())
        .unwrap()
        .solve_with_facial_reduction(&FacialSettings::default())
        .unwrap();
    sol.require_certified().unwrap();
    let mut values = sol.values().to_vec();
    values[c.index()] = 100f64.next_up();
    let off = sol.with_values(values);
    let chk = &off.certificate().sos[0];
    assert_eq!(chk.rigorous.status, RigorousStatus::NotOnFace, "{}", off.certificate());
    assert!(!off.certified());
}

/// Goldstein–Price (degree 8, Newton basis 15, 45 monomials) is `A(x + y)·B(2x − 3y)` with
/// `A`, `B` univariate quartics, so its Gram lives on the 9 polynomials `sⁱuʲ` (`s = x + y`,
/// `u = 2x − 3y`, `i, j ≤ 2`), a face reached in two reductions (singularity degree 2): the
/// first finds the top-degree zeros at infinity (`s⁴`, `u⁴` forced to vanish: basis 15 → 13,
/// with `(27y⁴ + 13x³y − 14x⁴)/32` among the new polynomials), the second the four it then
/// forces (`s³`, `u³`, `s³u`, `su³`: 13 → 9, with `s²u²/16`). The bound certifies exactly on
/// that face at `γ̄ = 2.99` (measured: γ = 2.99 + 9·10⁻⁹, 3 solves). The tolerance `γ ≥ 2.989`
/// is the cap less the solver's accuracy; `γ* = 3`, so a certified `γ > 3` would be a false
/// proof. Closer to `γ*` (measured): at `γ̄ = 2.993` the face of 9 is reached, but `λ_min(Q′)`
/// (shrinking with `3 − γ`) is `1.3·10⁻³` against `max|r| = 1.8·10⁻⁴` (solver stopped at
/// reduced accuracy, tighter tolerances do not change it), and the floating-point pre-filter
/// `λ_min ≥ N·max|r|` fails before the exact check runs; from `γ̄ = 2.995` the near-minimiser
/// `(0, −1)` makes an unforced near-zero eigenvalue that rationalises to the evaluation at
/// `(0, −1)`, a face that forces `γ = 3` exactly, and the exact check refuses the solver's `γ`
/// — no false proof, checked at `γ̄ = 2.999`.
#[test]
fn goldstein_prices_lower_bound_certifies_on_its_second_face() {
    let (mut solver, gamma, cap, c) = lower_bound_program(&goldstein_price());
    let g1 = solver.solve().unwrap().value(gamma);
    assert!((g1 - 3.0).abs() < 1e-3, "γ₁ = {g1}");
    solver.set_parameter(cap, 2.99).unwrap();
    let sol = solver.solve_with_facial_reduction(&FacialSettings::default()).unwrap();
    let report = sol.facial_reduction().unwrap().clone();
    let g = sol.value(gamma);
    println!("Goldstein–Price: γ = {g}\n{report:?}\n{}", sol.certificate());
    sol.require_certified().unwrap();
    assert!((2.989..=3.0).contains(&g), "γ = {g}");
    assert_eq!(report.stop, FacialStop::Certified);
    let first = &report.rounds[0];
    assert_eq!((first.from, first.to), (15, 13));
    assert!(first.basis.iter().any(|b| b == "27/32*y^4 + 13/32*x^3*y - 7/16*x^4"), "{:?}", first.basis);
    assert_eq!(report.rounds.last().unwrap().to, 9, "{report:?}");
    let chk = sol.certificate().sos.iter().find(|c| c.kind == CheckKind::Constraint).unwrap();
    assert!(matches!(chk.rigorous.proof, ProofMethod::ExactOnFace { basis: 9, .. }), "{:?}", chk.rigorous);
    let (basis, _) = sol.reduced_gram(c).unwrap();
    assert_eq!(basis.len(), 9, "{basis:?}");

    // At γ̄ = 2.999, closer than the near-minimiser's eigenvalue allows: nothing false.
    solver.set_parameter(cap, 2.999).unwrap();
    let near = solver.solve_with_facial_reduction(&FacialSettings::default()).unwrap();
    println!("γ̄ = 2.999: γ = {}\n{:?}\n{}", near.value(gamma), near.facial_reduction(), near.certificate());
    if near.certified() {
        assert!(near.value(gamma) <= 3.0, "false proof: γ = {}", near.value(gamma));
    }
}
