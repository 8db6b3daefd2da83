//! What a solve and a check report, as plain data: the solver's status, the program's sizes
//! and times ([`SolveInfo`]), why a certificate failed ([`FailureCause`]) and what facial
//! reduction did ([`FacialReport`]). Every other module reads these; this one reads none of
//! them, so an error ([`crate::error::SosError`]) can carry them.

use clarabel::solver::SolverStatus;
use std::fmt;
use std::time::Duration;

/// The solver's status, mirroring Clarabel's `SolverStatus`, plus
/// [`SolveStatus::StructurallyInfeasible`] for programs rejected before the SDP is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolveStatus {
    /// Solved to the requested accuracy.
    Solved,
    /// Solved to reduced accuracy (never a certificate by itself; the check decides).
    AlmostSolved,
    /// Primal infeasible.
    PrimalInfeasible,
    /// Primal infeasible, reduced accuracy.
    AlmostPrimalInfeasible,
    /// Dual infeasible (unbounded objective).
    DualInfeasible,
    /// Dual infeasible, reduced accuracy.
    AlmostDualInfeasible,
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Numerical error.
    NumericalError,
    /// Insufficient progress.
    InsufficientProgress,
    /// A coefficient can never be matched (a fixed non-zero coefficient of a monomial no
    /// Gram product produces): infeasible without solving.
    StructurallyInfeasible,
    /// Any other solver state (unsolved, callback terminated).
    Other,
}

impl From<SolverStatus> for SolveStatus {
    fn from(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => SolveStatus::Solved,
            SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
            SolverStatus::PrimalInfeasible => SolveStatus::PrimalInfeasible,
            SolverStatus::AlmostPrimalInfeasible => SolveStatus::AlmostPrimalInfeasible,
            SolverStatus::DualInfeasible => SolveStatus::DualInfeasible,
            SolverStatus::AlmostDualInfeasible => SolveStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => SolveStatus::MaxIterations,
            SolverStatus::MaxTime => SolveStatus::MaxTime,
            SolverStatus::NumericalError => SolveStatus::NumericalError,
            SolverStatus::InsufficientProgress => SolveStatus::InsufficientProgress,
            _ => SolveStatus::Other,
        }
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// Sizes of the assembled conic problem `min qᵀx s.t. Ax + s = b, s ∈ K`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ProblemSize {
    /// Columns of `A` (decision variables).
    pub columns: usize,
    /// Rows of `A`.
    pub rows: usize,
    /// Stored non-zeros of `A` (no explicit zeros are stored).
    pub nnz: usize,
    /// Zero-cone rows (coefficient matching, equalities).
    pub zero_rows: usize,
    /// Nonnegative-cone rows (scalar inequalities and 1×1 Gram blocks).
    pub nonneg_rows: usize,
    /// Second-order cones of dimension 3 (2×2 Gram blocks).
    pub soc_cones: usize,
    /// Orders of the PSD triangle cones (Gram blocks of order ≥ 3).
    pub psd_orders: Vec<usize>,
    /// Orders of every Gram block, including the 1×1 and 2×2 ones, in program order.
    pub gram_orders: Vec<usize>,
}

impl fmt::Display for ProblemSize {
    /// `681 cols, 1200 rows (266 zero, 3 nonneg, 2 soc3, 5 psd [21, 15, 15, 6, 6]), nnz 4321`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} cols, {} rows ({} zero, {} nonneg, {} soc3, {} psd {:?}), nnz {}",
            self.columns,
            self.rows,
            self.zero_rows,
            self.nonneg_rows,
            self.soc_cones,
            self.psd_orders.len(),
            self.psd_orders,
            self.nnz
        )
    }
}

/// What one solve did: status, objective, iterations, times and sizes.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveInfo {
    /// The solver's status.
    pub status: SolveStatus,
    /// The objective `cᵀx + c₀` at the returned point (0 without an objective; NaN when
    /// there is no solution).
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// One-off compilation of the program into the conic structure (in `SosSolver::new`).
    pub compile_time: Duration,
    /// Numeric assembly of `A`, `b`, `q` for this solve (parameter evaluation, CSC build).
    pub assembly_time: Duration,
    /// Clarabel's setup (equilibration, KKT symbolic factorisation).
    pub setup_time: Duration,
    /// Clarabel's interior-point iterations.
    pub solve_time: Duration,
    /// The certificate check.
    pub check_time: Duration,
    /// Primal residual reported by Clarabel.
    pub primal_residual: f64,
    /// Dual residual reported by Clarabel.
    pub dual_residual: f64,
    /// Problem sizes.
    pub sizes: ProblemSize,
}

impl SolveInfo {
    /// Formulation time of this solve: compilation plus assembly.
    pub fn formulation_time(&self) -> Duration {
        self.compile_time + self.assembly_time
    }

    /// Clarabel's time: setup plus iterations.
    pub fn solver_time(&self) -> Duration {
        self.setup_time + self.solve_time
    }
}

impl fmt::Display for SolveInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} in {} it, objective {:.6e}, solver {:.1} ms (setup {:.1} ms), formulation {:.2} ms; {}",
            self.status,
            self.iterations,
            self.objective,
            self.solver_time().as_secs_f64() * 1e3,
            self.setup_time.as_secs_f64() * 1e3,
            self.formulation_time().as_secs_f64() * 1e3,
            self.sizes
        )
    }
}

/// Why a certificate check failed; [`fmt::Display`] gives the advice that fits.
#[derive(Clone, Debug, PartialEq)]
pub enum FailureCause {
    /// The floating-point check passed and the rigorous one did not: the margin is of the
    /// order of rounding.
    BelowRounding,
    /// A monomial that no product of basis monomials produces has a nonzero coefficient.
    UnmatchedMonomial,
    /// `λ_min(Q)` is zero to the solver's accuracy.
    SingularGram {
        /// `λ_min(Q)`.
        lambda_min: f64,
        /// `Q`'s largest diagonal entry.
        scale: f64,
        /// Why facial reduction stopped ([`crate::facial`]); `None`: not tried.
        facial: Option<FacialStop>,
    },
    /// `λ_min(Q)` is clearly negative: the solver's Gram matrix is not positive semidefinite.
    IndefiniteGram {
        /// `λ_min(Q)`.
        lambda_min: f64,
    },
    /// `λ_min(Q) > 0` but below the residual bound `N·max|r|`.
    ResidualTooLarge {
        /// `λ_min(Q)`.
        lambda_min: f64,
        /// `N·max|r|`.
        residual: f64,
    },
    /// An equality or scalar constraint is violated beyond `check_tol`.
    ConstraintViolated {
        /// The violation.
        violation: f64,
    },
}

impl fmt::Display for FailureCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureCause::BelowRounding => write!(
                f,
                "the floating-point check passed but the rigorous one did not: the margin is of the order of \
                 rounding; re-solve with a margin (a less ambitious objective bound) so that the Gram matrices are \
                 clearly positive definite"
            ),
            FailureCause::UnmatchedMonomial => write!(
                f,
                "a monomial that no product of the basis monomials produces has a nonzero coefficient, so no Gram \
                 matrix can represent the polynomial; enlarge the basis (higher multiplier degrees) or check that the \
                 polynomial's terms are the intended ones"
            ),
            FailureCause::SingularGram { lambda_min, scale, facial } => {
                write!(
                    f,
                    "its Gram matrix is singular to the solver's accuracy (λ_min = {lambda_min:.2e} against a largest \
                     diagonal entry of {scale:.2e}); if a less ambitious objective bound does not lift λ_min, no \
                     positive definite Gram matrix exists over this basis — some basis polynomials must vanish on \
                     every decomposition, as when the polynomial's top-degree part has real zeros (Rosenbrock's and \
                     Goldstein–Price's lower bounds)"
                )?;
                match facial {
                    None => write!(
                        f,
                        ": such programs need a reduced polynomial basis (facial reduction) — solve with \
                         SosSolver::solve_with_facial_reduction"
                    ),
                    Some(stop) => write!(f, "; facial reduction was tried and stopped: {stop}"),
                }
            }
            FailureCause::IndefiniteGram { lambda_min } => write!(
                f,
                "the solver's Gram matrix is indefinite (λ_min = {lambda_min:.2e}): the solve did not reach a \
                 positive semidefinite answer; re-solve at a less ambitious objective bound, or with tighter solver \
                 tolerances"
            ),
            FailureCause::ResidualTooLarge { lambda_min, residual } => write!(
                f,
                "the coefficient residual bound N·max|r| = {residual:.2e} exceeds λ_min = {lambda_min:.2e}; tighten the \
                 solver tolerances, or re-solve with a margin so that λ_min grows"
            ),
            FailureCause::ConstraintViolated { violation } => {
                write!(f, "the constraint is violated by {violation:.2e}, beyond check_tol")
            }
        }
    }
}

/// One reduction of one Gram block.
#[derive(Clone, Debug, PartialEq)]
pub struct FacialRound {
    /// The Gram block's name.
    pub gram: String,
    /// Its basis size before.
    pub from: usize,
    /// Its basis size after.
    pub to: usize,
    /// The reduced basis polynomials, as text (`x^2 - y`).
    pub basis: Vec<String>,
}

/// Why facial reduction stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum FacialStop {
    /// The certificate passed.
    Certified,
    /// The certificate failed, but not with a singular SOS-constraint Gram block (nothing
    /// facial reduction addresses; the certificate says what failed).
    NotSingular,
    /// The kernel of this Gram block is not rational to the settings' accuracy.
    KernelNotRational {
        /// The Gram block.
        gram: String,
    },
    /// The kernel would be the whole basis: the polynomial would have to vanish.
    WholeBasis {
        /// The Gram block.
        gram: String,
    },
    /// The re-solve over the reduced basis failed with this status (infeasible: the face was
    /// wrong, or there is no certificate at this objective value).
    ResolveFailed {
        /// The solver's status.
        status: SolveStatus,
    },
    /// [`crate::facial::FacialSettings::max_rounds`] re-solves did not certify.
    RoundLimit,
}

impl fmt::Display for FacialStop {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FacialStop::Certified => f.write_str("certified"),
            FacialStop::NotSingular => f.write_str("the remaining failure is not a singular Gram matrix"),
            FacialStop::KernelNotRational { gram } => write!(
                f,
                "the kernel of `{gram}` is not rational to the settings' accuracy (raise max_denominator or \
                 rational_tol, or identify the face at an objective value further from the optimum, where the \
                 kernel is computed more accurately)"
            ),
            FacialStop::WholeBasis { gram } => {
                write!(f, "the whole Gram matrix of `{gram}` vanishes: the polynomial would have to be zero")
            }
            FacialStop::ResolveFailed { status } => write!(
                f,
                "the re-solve over the reduced basis failed ({status}): the face was wrong, or no certificate \
                 exists at this objective value — back off the objective"
            ),
            FacialStop::RoundLimit => f.write_str(
                "the Gram stayed singular after every allowed reduction: the polynomial has a real zero at this \
                 objective value (its minimiser) — certify a less ambitious objective bound",
            ),
        }
    }
}

/// What facial reduction did ([`SosSolution::facial_reduction`](crate::SosSolution::facial_reduction)).
#[derive(Clone, Debug, PartialEq)]
pub struct FacialReport {
    /// Every reduction that was re-solved, in order.
    pub rounds: Vec<FacialRound>,
    /// Why it stopped.
    pub stop: FacialStop,
    /// The number of solves, the first one included.
    pub solves: usize,
}
