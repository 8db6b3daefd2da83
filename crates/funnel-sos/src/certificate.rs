//! Certificate checking: is the solver's answer really a sum-of-squares decomposition — and
//! can we prove it?
//!
//! An interior-point solver returns a Gram matrix `Q` that is only approximately positive
//! semidefinite and only approximately reproduces the polynomial; its status says nothing
//! about how large those errors are. So every SOS constraint `p = Σ_b m_bᵀQ_b m_b` (one block
//! `b` per Gram block; most constraints have one) and every SOS multiplier `σ = mᵀQm` is
//! checked after the solve, independently of the solver's status, in two stages. **A block
//! passes only if both pass** ([`SosCheck::passed`]).
//!
//! # 1. The floating-point pre-filter (fast, not a proof)
//!
//! * the coefficient residual `r = p − mᵀQm`, computed in `f64` from the returned values;
//! * `λ_min(Q)` by nalgebra's symmetric eigen-decomposition;
//! * **pass** iff `λ_min(Q) ≥ N·max_α |r_α|` (`N` the basis size) and `λ_min(Q) ≥ 0`, and every
//!   residual on a monomial that no product `m_i m_j` produces is below [`UNMATCHED_TOL`]
//!   relative to the polynomial's largest coefficient.
//!
//! In exact arithmetic this would suffice: write `r = mᵀRm` with `R` symmetric (below), then
//! `p = mᵀ(Q + R)m` and `‖R‖₂ ≤ N·max|R_ij|`. But `r` and `λ_min` are computed with ordinary
//! rounding, the eigen-solver's error is not bounded, and [`UNMATCHED_TOL`] absorbs rounding
//! rather than bounding it. The reported margin `λ_min(Q) − N·max|r|` ([`SosCheck::margin`])
//! is evidence. A block-diagonal Gram is checked as one matrix (`N` the total basis size,
//! `λ_min` the smallest over the blocks); a multiplier passes iff `λ_min(Q) ≥ 0`.
//!
//! # 2. The rigorous check (a proof)
//!
//! It runs on every block that passed the pre-filter ([`SosCheck::rigorous`]).
//!
//! **About which data.** The program as built — every `f64` coefficient of its affine
//! expressions, the parameter values `θ`, the Gram bases — and the decision values `x` the
//! solver returned, all taken as *exact* binary64 numbers. They define, without any rounding,
//! the polynomial `p` whose coefficient `p_α` is the exact real value of the affine expression
//! `e_α(x, θ) = Σ_k c_k·θ_{i₁}⋯θ_{i_j}·x_{v_k}`, and the exact Gram matrices `Q_b`.
//!
//! **What is proved.** `p = Σ_b m_bᵀ X_b m_b` with every `X_b` positive definite — so `p` is a
//! sum of squares and `p ≥ 0` everywhere — and, for every multiplier, that its Gram matrix is
//! positive definite. For an S-procedure constraint `p₀ − Σ_i μ_i g_i` with proved multipliers
//! this proves `p₀ ≥ 0` on `{g ≥ 0}`. (When the repair of step 2 is used, the multipliers of
//! the proof are within [`RigorousCheck::multiplier_perturbation`] of the returned ones; every
//! other decision value is used exactly as returned.)
//!
//! **How.**
//!
//! 1. *Residual enclosure.* Every `r_α = p_α − Σ_{m_i m_j = α, i ≤ j} w_ij Q_ij` (`w = 1` on the
//!    diagonal, `2` for an off-diagonal pair; `2·Q_ij` is exact) is enclosed in an interval
//!    `[lo, hi]` by arithmetic with directed rounding: each product and sum is rounded outward,
//!    using the exact rounding errors of error-free transformations (`TwoSum`, `fma`), so an
//!    exact operation stays exact ([`interval`]). `ρ = max_α max(|lo_α|, |hi_α|)` over the
//!    monomials that Gram products produce is a guaranteed upper bound on `max_α |r_α|`
//!    ([`RigorousCheck::residual_bound`]).
//! 2. *Unmatched monomials must be exactly zero.* A residual `r = Σ_b m_bᵀR_b m_b` can only
//!    have monomials `m_i m_j`; and for any `X`, `mᵀXm` has no term `z^α` with `α` not such a
//!    product. So `p = Σ m_bᵀX_b m_b` forces `p_α = 0` *exactly* for every unmatched `α`, and
//!    a nonzero one, however small, cannot be absorbed into `R`: it is genuinely outside
//!    what the basis can certify (`x² + εx³` is negative somewhere for every `ε ≠ 0`). The
//!    rule: every unmatched coefficient must be provably zero — its enclosure is `[0, 0]`, or
//!    its exact value, computed in big-integer arithmetic from the `f64` data (`exact`), is
//!    `0` (a cancellation such as the `−(lo + hi)` of a symmetric box, or two terms that the
//!    enclosure rounds apart). Otherwise:
//!
//!    *Repair.* The coefficient is linear in the decision values, `L_α = Σ_v K_v x_v`. If some
//!    *multiplier* Gram entry `x_v` has a provably nonzero `K_v` in `L_α` and an exactly zero
//!    one in every other unmatched coefficient of every checked constraint, the real
//!    perturbation `δ_v = −L_α/K_v` (`|δ_v| ≤ d_v = |L_α|/|K_v|`, rounded up) zeroes `L_α`
//!    exactly and no other unmatched coefficient. Multipliers are existentially quantified in
//!    an S-procedure certificate, so the proof may use `x_v + δ_v` instead of `x_v`: every
//!    matched residual is then enclosed with `x_v ∈ [x_v − d_v, x_v + d_v]`, and the
//!    multiplier's Gram matrix is proved positive definite for every perturbation within
//!    `d_v` (step 4 with radius `d_v`). This is what makes symmetric formulations certify,
//!    whose odd coefficients vanish only when two mirror-image multipliers are equal — which an
//!    interior-point solver satisfies to `10⁻¹⁵`, not exactly. Without such an entry the check
//!    fails with [`RigorousStatus::UnmatchedResidual`] ([`RigorousCheck::unmatched_bound`]
//!    reports the bound; [`RigorousCheck::multiplier_perturbation`] the repair used).
//! 3. *Decomposition.* Put each matched `r_α` on one diagonal entry `R_ii = r_α` or one
//!    symmetric pair `R_ij = R_ji = r_α/2` of one block `b` with `m_i m_j = α`. Then
//!    `p = Σ_b m_bᵀ(Q_b + R_b)m_b` exactly and `|R_b,ij| ≤ ρ` for all entries.
//! 4. *Positive definiteness.* Rump's verified test ([`cholesky`]; S. M. Rump, *Verification
//!    of positive definiteness*, BIT Numer. Math. 46 (2006) 433–452, Corollaries 2.4/2.7, in
//!    the form formally proved by P. Roux, J. Autom. Reasoning 57 (2016) 135–156): with
//!    `N_b` the order of block `b`, `u = 2⁻⁵³`, `η = 2⁻¹⁰⁷⁴` and
//!
//!    ```text
//!    shift_b = (N_b+1)u/(1 − 2(N_b+1)u) · tr(Q_b) + 4ηN_b(2(N_b+1) + max_i Q_b,ii)  +  N_b·ρ
//!    ```
//!
//!    (rounded up), if the floating-point Cholesky decomposition of `Q_b − shift_b·I` (its
//!    diagonal rounded down) succeeds, then every matrix within `ρ` of `Q_b` entrywise — in
//!    particular `Q_b + R_b` — is positive definite. [`RigorousCheck::shift`] reports the
//!    largest shift of the constraint's blocks. Multipliers: the same test with radius `0`
//!    (their polynomial is `mᵀQm` by construction), or the largest repair `d_v` of their
//!    entries.
//!
//! The test is one-sided: it needs a margin, `λ_min(Q_b)` above about `shift_b`, i.e.
//! `N_b·ρ + (N_b+1)·u·tr(Q_b)`. A singular Gram (a polynomial with real zeros, a Gram
//! forced onto a face of the PSD cone) never passes, whatever the pre-filter said.
//!
//! **What is not proved.**
//!
//! * *The construction of `p` from the spec.* The coefficients `c_k` — the error dynamics and
//!   their Taylor expansion, `V̂`'s derivative, box polynomials, the scaling to the unit box,
//!   the substitution `t = T` of a time-varying `V̂` — are computed in ordinary `f64`
//!   arithmetic before they enter the program. The proof is about the polynomial those `f64`
//!   numbers define, not about the exact polynomial of the spec; the difference (rounding of
//!   that construction, of relative order `10⁻¹⁶` per operation) is not bounded here. (The
//!   Taylor-remainder bounds themselves are rigorous interval enclosures, but they enter `p`
//!   through the same `f64` polynomial arithmetic.)
//! * *Equality and scalar constraints* ([`ResidualCheck`]) are residual checks within
//!   `SosSettings::check_tol`, not proofs; a value the synthesis reads off the solution (such
//!   as `γ`) is what the proof is about, as a returned value.
//! * *Arithmetic.* IEEE 754 binary64 with round-to-nearest and a correctly rounded `fma`, as
//!   Rust guarantees on its supported targets.
//!
//! The synthesis proves the tracking LMIs and `P ≻ 0` of its `V̂` with the same Cholesky test
//! (`funnel_synth::alternation::quadratic_proved`, a crate on top of this one).

pub mod cholesky;
mod exact;
pub(crate) mod face;
pub mod interval;
pub(crate) mod rigorous;

pub use cholesky::PdFailure;

use crate::program::{display_mono, GramOrigin, ScalarKind, SosProgram};
pub use crate::report::FailureCause;
use funnel_core::Monomial;
use nalgebra::DMatrix;
use std::collections::HashMap;
use std::fmt;

/// Relative tolerance of the floating-point pre-filter on residuals of monomials that no Gram
/// product can produce (rounding only: `1e-12 · max(1, max|p_α|)`). The rigorous check
/// requires them to be exactly zero.
pub const UNMATCHED_TOL: f64 = 1e-12;

/// Which kind of Gram block a check is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckKind {
    /// An SOS constraint `p = mᵀQm`.
    Constraint,
    /// An SOS polynomial (S-procedure multiplier) `σ = mᵀQm`.
    Multiplier,
}

/// The outcome of the rigorous check of one constraint or multiplier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RigorousStatus {
    /// Proved: `p = Σ_b m_bᵀX_b m_b` with every `X_b` positive definite (a multiplier: its Gram
    /// matrix is positive definite).
    Proved,
    /// Not run, because the floating-point pre-filter failed.
    Skipped,
    /// A returned value or an enclosure is NaN or infinite.
    NotFinite,
    /// The coefficient of a monomial that no Gram product produces is not provably zero.
    UnmatchedResidual,
    /// Rump's test did not prove the Gram block `block` (index among the constraint's blocks)
    /// positive definite within the residual bound.
    NotPositiveDefinite {
        /// The block.
        block: usize,
        /// Why.
        reason: PdFailure,
    },
    /// Exact check on a reduced basis (the `face` module): the polynomial is not exactly a combination
    /// of the products `b_i b_j` of the basis polynomials — no Gram matrix over this basis
    /// reproduces it (a wrong face, or coefficients off the face).
    NotOnFace,
    /// Exact check on a reduced basis: the projected Gram block `block` has the exact `LDLᵀ`
    /// pivot `pivot` `≤ 0`, so it is not positive definite (a real zero of the polynomial at
    /// this objective value: back off the objective).
    ExactPivotNotPositive {
        /// The block.
        block: usize,
        /// The pivot's index.
        pivot: usize,
    },
    /// Exact check on a reduced basis: the constraint uses a multiplier entry that the
    /// interval check perturbs to repair another constraint, while the exact proof is about
    /// the returned value.
    FaceUsesRepairedMultiplier,
}

/// Which proof a rigorous check ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProofMethod {
    /// Over the monomial basis: an interval enclosure of the residual and Rump's verified
    /// Cholesky test (steps 1–4 of the module doc).
    IntervalCholesky,
    /// Over a reduced polynomial basis (facial reduction): the solver's Gram projected exactly
    /// onto the polynomial's affine space and proved positive definite by an exact `LDLᵀ`, in
    /// rational arithmetic (the `face` module).
    ExactOnFace {
        /// The reduced basis size (over all blocks).
        basis: usize,
        /// The largest change of a Gram entry made by the projection (rounded to nearest; NaN
        /// when the projection failed).
        correction: f64,
    },
}

impl fmt::Display for RigorousStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RigorousStatus::Proved => f.write_str("proved"),
            RigorousStatus::Skipped => f.write_str("not run (the floating-point check failed)"),
            RigorousStatus::NotFinite => f.write_str("a value or bound is not finite"),
            RigorousStatus::UnmatchedResidual => {
                f.write_str("a coefficient no Gram product produces is not provably zero")
            }
            RigorousStatus::NotPositiveDefinite { block, reason } => {
                write!(f, "Gram block {block} not proved positive definite: {reason}")
            }
            RigorousStatus::NotOnFace => f.write_str(
                "the polynomial is not exactly a combination of the reduced basis' products (wrong face, or \
                 coefficients off it)",
            ),
            RigorousStatus::ExactPivotNotPositive { block, pivot } => {
                write!(f, "the projected Gram block {block} is not positive definite (exact LDLᵀ pivot {pivot} ≤ 0)")
            }
            RigorousStatus::FaceUsesRepairedMultiplier => {
                f.write_str("the exact check uses a multiplier entry that the repair of another constraint perturbs")
            }
        }
    }
}

/// The rigorous check of one Gram block (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigorousCheck {
    /// The outcome.
    pub status: RigorousStatus,
    /// A guaranteed upper bound on `max_α |r_α|` over the monomials Gram products produce
    /// (`0` for a multiplier; NaN when not run).
    pub residual_bound: f64,
    /// A guaranteed upper bound on `max_α |r_α|` over the monomials no Gram product produces;
    /// the proof needs it to be `0` (NaN when not run).
    pub unmatched_bound: f64,
    /// The largest diagonal shift `c + N_b·ρ` subtracted (or, on failure, to be subtracted)
    /// before the verified Cholesky decomposition (`0` when not reached).
    pub shift: f64,
    /// The largest perturbation of a multiplier's Gram entry that the repair of unmatched
    /// coefficients uses (`0`: none; for a multiplier, the radius its Gram matrix was proved
    /// positive definite with). See the module doc.
    pub multiplier_perturbation: f64,
    /// Which proof ran. With [`ProofMethod::ExactOnFace`], `residual_bound` is the largest
    /// exact residual of the returned Gram rounded to nearest (the proof does not use it) and
    /// `shift` is `0`.
    pub proof: ProofMethod,
}

impl RigorousCheck {
    /// The check that was not run.
    pub const SKIPPED: RigorousCheck = RigorousCheck {
        status: RigorousStatus::Skipped,
        residual_bound: f64::NAN,
        unmatched_bound: f64::NAN,
        shift: 0.0,
        multiplier_perturbation: 0.0,
        proof: ProofMethod::IntervalCholesky,
    };

    /// True iff proved.
    pub fn proved(&self) -> bool {
        self.status == RigorousStatus::Proved
    }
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
    /// `max |r_α|` over monomials that Gram products produce (floating point).
    pub max_residual: f64,
    /// `max |r_α|` over monomials no Gram product produces (floating point; must vanish).
    pub unmatched_residual: f64,
    /// `λ_min(Q)` (`+∞` for an empty basis), from the eigen-solver.
    pub lambda_min: f64,
    /// `Q`'s largest diagonal entry (over every block): the scale `λ_min` is judged against.
    pub gram_scale: f64,
    /// `λ_min(Q) − N·max_residual`.
    pub margin: f64,
    /// The verdict of the floating-point pre-filter.
    pub float_passed: bool,
    /// The rigorous check ([`RigorousCheck::SKIPPED`] when the pre-filter failed).
    pub rigorous: RigorousCheck,
    /// The verdict: both the pre-filter and the rigorous check passed.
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
    /// Time of the rigorous check (part of `SolveInfo::check_time`, which also counts the
    /// floating-point pre-filter and the residual checks).
    pub rigorous_time: std::time::Duration,
    /// Coefficient-wise equalities.
    pub equalities: Vec<ResidualCheck>,
    /// Scalar constraints.
    pub scalars: Vec<ResidualCheck>,
}

impl Certificate {
    /// True iff every entry passed (every SOS block both checks).
    pub fn passed(&self) -> bool {
        self.sos.iter().all(|c| c.passed)
            && self.equalities.iter().all(|c| c.passed)
            && self.scalars.iter().all(|c| c.passed)
    }

    /// True iff every SOS block passed the floating-point pre-filter and every residual check
    /// passed (the verdict before the rigorous check existed).
    pub fn float_passed(&self) -> bool {
        self.sos.iter().all(|c| c.float_passed)
            && self.equalities.iter().all(|c| c.passed)
            && self.scalars.iter().all(|c| c.passed)
    }

    /// True iff every SOS block was proved by the rigorous check.
    pub fn rigorous(&self) -> bool {
        self.sos.iter().all(|c| c.rigorous.proved())
    }

    /// The smallest SOS margin (`+∞` without SOS constraints).
    pub fn min_margin(&self) -> f64 {
        self.sos.iter().map(|c| c.margin).fold(f64::INFINITY, f64::min)
    }

    /// The first failed entry's name and margin (negative violation for residual checks).
    ///
    /// For a block that passed the pre-filter but not the rigorous check, the name says why
    /// and the margin is `min(0, λ_min − shift)`, the pre-filter's estimate of how far the
    /// rigorous test is from passing.
    pub fn first_failure(&self) -> Option<(String, f64)> {
        self.failure().map(|f| (f.constraint, f.margin))
    }

    /// The first failed check with what it means and what to do ([`FailureCause`]), or `None`
    /// when every check passed.
    pub fn failure(&self) -> Option<CheckFailure> {
        if let Some(c) = self.sos.iter().find(|c| !c.passed) {
            if c.float_passed {
                return Some(CheckFailure {
                    constraint: format!("{} (rigorous check: {})", c.name, c.rigorous.status),
                    margin: (c.lambda_min - c.rigorous.shift).min(0.0),
                    cause: FailureCause::BelowRounding,
                });
            }
            let scale = c.gram_scale.max(f64::MIN_POSITIVE);
            let cause = if c.unmatched_residual > 0.0 && c.margin >= 0.0 && c.lambda_min >= 0.0 {
                FailureCause::UnmatchedMonomial
            } else if c.lambda_min.abs() <= SINGULAR_GRAM * scale {
                FailureCause::SingularGram { lambda_min: c.lambda_min, scale, facial: None }
            } else if c.lambda_min < 0.0 {
                FailureCause::IndefiniteGram { lambda_min: c.lambda_min }
            } else {
                FailureCause::ResidualTooLarge {
                    lambda_min: c.lambda_min,
                    residual: c.basis_size as f64 * c.max_residual,
                }
            };
            return Some(CheckFailure {
                constraint: c.name.clone(),
                margin: c.margin.min(-c.unmatched_residual),
                cause,
            });
        }
        self.equalities.iter().chain(&self.scalars).find(|c| !c.passed).map(|c| CheckFailure {
            constraint: c.name.clone(),
            margin: -c.violation,
            cause: FailureCause::ConstraintViolated { violation: c.violation },
        })
    }
}

/// `|λ_min(Q)|` at most this fraction of `Q`'s largest diagonal entry: the Gram matrix is
/// singular to the solver's accuracy (interior-point solvers stop at about `1e-8` relative).
pub(crate) const SINGULAR_GRAM: f64 = 1e-7;

/// The first failed check of a certificate ([`Certificate::failure`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CheckFailure {
    /// The constraint's name (with the rigorous status when only that check failed).
    pub constraint: String,
    /// Its margin (negative).
    pub margin: f64,
    /// Why it failed, which decides the advice.
    pub cause: FailureCause,
}

impl fmt::Display for Certificate {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let level = if self.passed() {
            "PASSED (rigorous)"
        } else if self.float_passed() {
            "FAILED (floating-point check passed, rigorous check failed)"
        } else {
            "FAILED"
        };
        writeln!(f, "certificate: {level}")?;
        for c in &self.sos {
            write!(
                f,
                "  {:<24} {:?} N={:<3} λmin={:+.3e} max|r|={:.3e} unmatched={:.1e} margin={:+.3e}",
                c.name, c.kind, c.basis_size, c.lambda_min, c.max_residual, c.unmatched_residual, c.margin,
            )?;
            match (c.rigorous.status, c.rigorous.proof) {
                (RigorousStatus::Skipped, _) => writeln!(f, " FAIL")?,
                (RigorousStatus::Proved, ProofMethod::ExactOnFace { basis, correction }) => writeln!(
                    f,
                    " | exact on a reduced basis of {basis}: projection moved Q′ by ≤{correction:.1e}, LDLᵀ proved ok"
                )?,
                (RigorousStatus::Proved, _) if c.rigorous.multiplier_perturbation > 0.0 => writeln!(
                    f,
                    " | ρ≤{:.3e} shift={:.3e} repair≤{:.1e} proved ok",
                    c.rigorous.residual_bound, c.rigorous.shift, c.rigorous.multiplier_perturbation
                )?,
                (RigorousStatus::Proved, _) => {
                    writeln!(f, " | ρ≤{:.3e} shift={:.3e} proved ok", c.rigorous.residual_bound, c.rigorous.shift)?
                }
                (s, ProofMethod::ExactOnFace { basis, .. }) => writeln!(
                    f,
                    " | exact on a reduced basis of {basis}: max|r|={:.3e} FAIL: {s}",
                    c.rigorous.residual_bound
                )?,
                (s, _) => writeln!(
                    f,
                    " | ρ≤{:.3e} unmatched≤{:.1e} shift={:.3e} FAIL: {s}",
                    c.rigorous.residual_bound, c.rigorous.unmatched_bound, c.rigorous.shift
                )?,
            }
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

impl SosProgram {
    /// The certificate check at a given point: every constraint of the program, with its
    /// current parameter values, at the decision values `x` (one per variable, in order) — the
    /// same check a solve ends with (the floating-point pre-filter, then the rigorous check),
    /// with no solver involved. This is how a stored certificate is re-verified: re-derive the
    /// program from the data it claims to certify, then check the stored point.
    ///
    /// Fails if `x` has the wrong length or a value that is not finite.
    pub fn check_point(&self, x: &[f64], tol: f64) -> crate::Result<Certificate> {
        if x.len() != self.num_variables() {
            return Err(crate::SosError::Malformed(format!(
                "{} values for a program of {} decision variables",
                x.len(),
                self.num_variables()
            )));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            return Err(crate::SosError::Malformed(format!("value {i} is not finite ({})", x[i])));
        }
        Ok(check(self, x, &self.param_values(), tol))
    }
}

/// Checks every constraint of `program` at decision-variable values `x`, parameters `theta`:
/// the floating-point pre-filter on every SOS block, the rigorous check on those that pass it.
pub(crate) fn check(program: &SosProgram, x: &[f64], theta: &[f64], tol: f64) -> Certificate {
    let mut cert = Certificate::default();
    for s in program.sos_records() {
        let p = s.poly.eval_coefficients(x, theta);
        let mut res: HashMap<Vec<u32>, f64> = p.terms().map(|(m, c)| (m.exponents().to_vec(), c)).collect();
        let scale = p.max_abs_coefficient().max(1.0);
        let mut matched: std::collections::HashSet<Vec<u32>> = Default::default();
        // A block-diagonal Gram: N is the total basis size, λ_min the smallest over blocks.
        let mut n = 0;
        let mut lmin = f64::INFINITY;
        let mut diag: f64 = 0.0;
        for &g in &s.grams {
            let gram = &program.gram(g);
            let k = gram.order();
            let q = DMatrix::from_fn(k, k, |i, j| x.get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN));
            for j in 0..k {
                for i in 0..=j {
                    match &gram.face {
                        None => {
                            let w = if i == j { 1.0 } else { 2.0 };
                            let a = gram.basis[i].mul(&gram.basis[j]).into_exponents();
                            *res.entry(a.clone()).or_insert(0.0) -= w * q[(i, j)];
                            matched.insert(a);
                        }
                        // A reduced basis: Q′_ij carries the polynomial w_ij·b_i b_j.
                        Some(face) => {
                            for (a, c) in &face.products_f64[crate::program::upper_index(i, j)] {
                                *res.entry(a.clone()).or_insert(0.0) -= c * q[(i, j)];
                                matched.insert(a.clone());
                            }
                        }
                    }
                }
            }
            n += k;
            diag = (0..k).map(|i| q[(i, i)].abs()).fold(diag, f64::max);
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
        let float_passed = !nan && !lmin.is_nan() && margin >= 0.0 && lmin >= 0.0 && unmatched <= UNMATCHED_TOL * scale;
        cert.sos.push(SosCheck {
            name: s.name.clone(),
            kind: CheckKind::Constraint,
            basis_size: n,
            max_residual: max_r,
            unmatched_residual: unmatched,
            lambda_min: lmin,
            gram_scale: diag,
            margin,
            float_passed,
            rigorous: RigorousCheck::SKIPPED,
            passed: false,
        });
    }
    for gram in program.grams().iter().filter(|g| g.origin == GramOrigin::Multiplier) {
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
            gram_scale: (0..n).map(|i| q[(i, i)].abs()).fold(0.0, f64::max),
            margin: lmin,
            float_passed: lmin >= 0.0,
            rigorous: RigorousCheck::SKIPPED,
            passed: false,
        });
    }
    // The rigorous check of every block that passed the pre-filter (program-wide: the repair of
    // unmatched coefficients may perturb a multiplier shared by several constraints).
    // A constraint with a reduced basis gets the exact check instead (the `face` module).
    let nc = program.sos_records().len();
    let faced: Vec<bool> =
        program.sos_records().iter().map(|s| s.grams.iter().any(|&g| program.gram(g).face.is_some())).collect();
    let run: Vec<bool> = cert.sos[..nc].iter().zip(&faced).map(|(c, &f)| c.float_passed && !f).collect();
    let run_face: Vec<bool> = cert.sos[..nc].iter().zip(&faced).map(|(c, &f)| c.float_passed && f).collect();
    let run_mult: Vec<bool> = cert.sos[nc..].iter().map(|c| c.float_passed).collect();
    if run.iter().chain(&run_mult).chain(&run_face).any(|&r| r) {
        let t0 = std::time::Instant::now();
        let (constraints, multipliers, repaired) = rigorous::check_program(program, x, theta, &run, &run_mult);
        for (c, r) in cert.sos.iter_mut().zip(constraints.into_iter().chain(multipliers)) {
            c.rigorous = r;
        }
        for (k, s) in program.sos_records().iter().enumerate().filter(|(k, _)| run_face[*k]) {
            cert.sos[k].rigorous = face::check_constraint(program, s, x, theta, &repaired);
        }
        cert.rigorous_time = t0.elapsed();
    }
    for c in &mut cert.sos {
        c.passed = c.float_passed && c.rigorous.proved();
    }
    for e in program.equality_records() {
        let d = e.diff.eval_coefficients(x, theta);
        let v = d.terms().map(|(_, c)| c.abs()).fold(0.0, f64::max);
        let v = if d.terms().any(|(_, c)| c.is_nan()) { f64::NAN } else { v };
        cert.equalities.push(ResidualCheck { name: e.name.clone(), violation: v, passed: v <= tol });
    }
    for s in program.scalar_records() {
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
pub(crate) fn basis_to_string(basis: &[Monomial], vars: &[String]) -> String {
    let v: Vec<String> = basis.iter().map(|m| display_mono(m, vars)).collect();
    format!("[{}]", v.join(", "))
}
