//! Certificate checking: is the solver's answer really a sum-of-squares decomposition?
//!
//! An interior-point solver returns a Gram matrix `Q` that is only approximately positive
//! semidefinite and only approximately reproduces the polynomial; its status says nothing
//! about how large those errors are. So for every SOS constraint `p = mᵀQm`, after the solve
//! and independently of the solver's status:
//!
//! * the coefficient residual `r = p(x) − mᵀQm`, computed from the returned values;
//! * `λ_min(Q)` by a symmetric eigen-decomposition;
//! * **pass** iff `λ_min(Q) ≥ N·max_α |r_α|` (`N` the basis size) and `λ_min(Q) ≥ 0`, and every
//!   residual on a monomial that no product `m_i m_j` produces is zero (up to
//!   [`UNMATCHED_TOL`] relative to the polynomial's largest coefficient).
//!
//! Why the test suffices in exact arithmetic: write `r = mᵀRm` with `R` symmetric, putting
//! each `r_α` on one diagonal entry or one symmetric pair (so `|R_ij| ≤ max|r_α|`). Then
//! `p = mᵀ(Q + R)m` and `‖R‖₂ ≤ N·max|R_ij|`, so `Q + R ⪰ 0` whenever `λ_min(Q) ≥ N·max|r|`.
//! The reported margin is `λ_min(Q) − N·max|r|`. A block-diagonal Gram
//! ([`crate::SosProgram::add_sos_with_blocks`]) is checked as one matrix: `N` is the total
//! basis size and `λ_min` the smallest over the blocks.
//!
//! What the check is not: a rigorous (computer-assisted) proof. The coefficients of `p`, the
//! residual and `λ_min(Q)` are computed in plain `f64` — ordinary rounding, `λ_min` from
//! nalgebra's iterative symmetric eigen-solver — with no directed rounding, no interval
//! arithmetic and no bound on the eigen-solver's error; [`UNMATCHED_TOL`] and `check_tol`
//! absorb rounding rather than bound it. A margin far above those rounding errors (of the
//! order of `N·ε·‖Q‖`, `ε ≈ 2.2·10⁻¹⁶`) is strong numerical evidence, not a proof;
//! `funnel synth` prints every margin so that the reader can judge. (The Taylor-remainder
//! bounds that enter `p` are rigorous interval enclosures; the `f64` polynomial arithmetic
//! that builds `p`, and this check, are not.)
//!
//! SOS multipliers (`mᵀQm` by construction, zero residual) pass iff `λ_min(Q) ≥ 0`.
//! Coefficient-wise equalities and scalar constraints are reported with their residuals and
//! pass within `SosSettings::check_tol` (they are not positivity certificates).

use crate::program::{display_mono, GramOrigin, ScalarKind, SosProgram};
use funnel_core::Monomial;
use nalgebra::DMatrix;
use std::collections::HashMap;
use std::fmt;

/// Relative tolerance on residuals of monomials that no Gram product can produce (rounding
/// only: `1e-12 · max(1, max|p_α|)`).
pub const UNMATCHED_TOL: f64 = 1e-12;

/// Which kind of Gram block a check is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckKind {
    /// An SOS constraint `p = mᵀQm`.
    Constraint,
    /// An SOS polynomial (S-procedure multiplier) `σ = mᵀQm`.
    Multiplier,
}

/// The check of one Gram block.
#[derive(Clone, Debug, PartialEq)]
pub struct SosCheck {
    /// Constraint or multiplier name.
    pub name: String,
    /// Constraint or multiplier.
    pub kind: CheckKind,
    /// Basis size `N`.
    pub basis_size: usize,
    /// `max |r_α|` over monomials that Gram products produce.
    pub max_residual: f64,
    /// `max |r_α|` over monomials no Gram product produces (must vanish).
    pub unmatched_residual: f64,
    /// `λ_min(Q)` (`+∞` for an empty basis).
    pub lambda_min: f64,
    /// `λ_min(Q) − N·max_residual`.
    pub margin: f64,
    /// The verdict.
    pub passed: bool,
}

/// The residual check of an equality or scalar constraint.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidualCheck {
    /// Constraint name.
    pub name: String,
    /// Largest violation (`|p − q|` coefficient-wise, `|e|` for `e = 0`, `max(0, −e)` for
    /// `e ≥ 0`).
    pub violation: f64,
    /// `violation ≤ check_tol`.
    pub passed: bool,
}

/// The certificate of a solution: one entry per Gram block, equality and scalar constraint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Certificate {
    /// SOS constraints and multipliers.
    pub sos: Vec<SosCheck>,
    /// Coefficient-wise equalities.
    pub equalities: Vec<ResidualCheck>,
    /// Scalar constraints.
    pub scalars: Vec<ResidualCheck>,
}

impl Certificate {
    /// True iff every entry passed.
    pub fn passed(&self) -> bool {
        self.sos.iter().all(|c| c.passed)
            && self.equalities.iter().all(|c| c.passed)
            && self.scalars.iter().all(|c| c.passed)
    }

    /// The smallest SOS margin (`+∞` without SOS constraints).
    pub fn min_margin(&self) -> f64 {
        self.sos.iter().map(|c| c.margin).fold(f64::INFINITY, f64::min)
    }

    /// The first failed entry's name and margin (negative violation for residual checks).
    pub fn first_failure(&self) -> Option<(String, f64)> {
        self.sos.iter().find(|c| !c.passed).map(|c| (c.name.clone(), c.margin.min(-c.unmatched_residual))).or_else(
            || self.equalities.iter().chain(&self.scalars).find(|c| !c.passed).map(|c| (c.name.clone(), -c.violation)),
        )
    }
}

impl fmt::Display for Certificate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "certificate: {}", if self.passed() { "PASSED" } else { "FAILED" })?;
        for c in &self.sos {
            writeln!(
                f,
                "  {:<24} {:?} N={:<3} λmin={:+.3e} max|r|={:.3e} unmatched={:.1e} margin={:+.3e} {}",
                c.name,
                c.kind,
                c.basis_size,
                c.lambda_min,
                c.max_residual,
                c.unmatched_residual,
                c.margin,
                if c.passed { "ok" } else { "FAIL" }
            )?;
        }
        for c in self.equalities.iter().chain(&self.scalars) {
            writeln!(f, "  {:<24} violation={:.3e} {}", c.name, c.violation, if c.passed { "ok" } else { "FAIL" })?;
        }
        Ok(())
    }
}

fn lambda_min(m: &DMatrix<f64>) -> f64 {
    if m.nrows() == 0 {
        return f64::INFINITY;
    }
    let e = m.clone().symmetric_eigen().eigenvalues;
    if e.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    e.min()
}

/// Checks every constraint of `program` at decision-variable values `x`, parameters `theta`.
pub(crate) fn check(program: &SosProgram, x: &[f64], theta: &[f64], tol: f64) -> Certificate {
    let mut cert = Certificate::default();
    for s in &program.sos {
        let p = s.poly.eval_coefficients(x, theta);
        let mut res: HashMap<Vec<u32>, f64> = p.terms().map(|(m, c)| (m.exponents().to_vec(), c)).collect();
        let scale = p.max_abs_coefficient().max(1.0);
        let mut matched: std::collections::HashSet<Vec<u32>> = Default::default();
        // A block-diagonal Gram: N is the total basis size, λ_min the smallest over blocks.
        let mut n = 0;
        let mut lmin = f64::INFINITY;
        for &g in &s.grams {
            let gram = &program.grams[g];
            let k = gram.order();
            let q = DMatrix::from_fn(k, k, |i, j| x.get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN));
            for j in 0..k {
                for i in 0..=j {
                    let w = if i == j { 1.0 } else { 2.0 };
                    let a = gram.basis[i].mul(&gram.basis[j]).into_exponents();
                    *res.entry(a.clone()).or_insert(0.0) -= w * q[(i, j)];
                    matched.insert(a);
                }
            }
            n += k;
            let l = lambda_min(&q);
            lmin = if l.is_nan() || lmin.is_nan() { f64::NAN } else { lmin.min(l) };
        }
        let mut max_r: f64 = 0.0;
        let mut unmatched: f64 = 0.0;
        let mut nan = false;
        for (a, r) in &res {
            nan |= r.is_nan();
            if matched.contains(a) {
                max_r = max_r.max(r.abs());
            } else {
                unmatched = unmatched.max(r.abs());
            }
        }
        let margin = lmin - n as f64 * max_r;
        let passed = !nan && !lmin.is_nan() && margin >= 0.0 && lmin >= 0.0 && unmatched <= UNMATCHED_TOL * scale;
        cert.sos.push(SosCheck {
            name: s.name.clone(),
            kind: CheckKind::Constraint,
            basis_size: n,
            max_residual: max_r,
            unmatched_residual: unmatched,
            lambda_min: lmin,
            margin,
            passed,
        });
    }
    for gram in program.grams.iter().filter(|g| g.origin == GramOrigin::Multiplier) {
        let n = gram.order();
        let q = DMatrix::from_fn(n, n, |i, j| x.get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN));
        let lmin = lambda_min(&q);
        cert.sos.push(SosCheck {
            name: gram.name.clone(),
            kind: CheckKind::Multiplier,
            basis_size: n,
            max_residual: 0.0,
            unmatched_residual: 0.0,
            lambda_min: lmin,
            margin: lmin,
            passed: lmin >= 0.0,
        });
    }
    for e in &program.equalities {
        let d = e.diff.eval_coefficients(x, theta);
        let v = d.terms().map(|(_, c)| c.abs()).fold(0.0, f64::max);
        let v = if d.terms().any(|(_, c)| c.is_nan()) { f64::NAN } else { v };
        cert.equalities.push(ResidualCheck { name: e.name.clone(), violation: v, passed: v <= tol });
    }
    for s in &program.scalars {
        let val = s.expr.eval(x, theta);
        let v = match s.kind {
            ScalarKind::Zero => val.abs(),
            ScalarKind::Nonneg => (-val).max(0.0),
        };
        let v = if val.is_nan() { f64::NAN } else { v };
        cert.scalars.push(ResidualCheck { name: s.name.clone(), violation: v, passed: v <= tol });
    }
    cert
}

/// Human-readable basis, `[1, x, x*y]`.
pub fn basis_to_string(basis: &[Monomial], vars: &[String]) -> String {
    let v: Vec<String> = basis.iter().map(|m| display_mono(m, vars)).collect();
    format!("[{}]", v.join(", "))
}
