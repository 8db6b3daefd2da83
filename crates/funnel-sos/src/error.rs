//! The error type of funnel-sos.
//!
//! Every variant says what went wrong *and what to change*. Solver outcomes that are not a
//! solution (infeasible, unbounded, iteration limit, …) carry the [`SolveInfo`] of the attempt
//! so that a caller (a bisection, the synthesis log) can still report sizes and times.

use crate::report::{FailureCause, SolveInfo};
use thiserror::Error;

/// Everything that can go wrong while building or solving an SOS program.
#[derive(Debug, Clone, Error)]
pub enum SosError {
    /// The synthesis was cancelled (its [`funnel_core::CancelFlag`] was raised, e.g. by
    /// Ctrl-C); nothing was written.
    #[error("interrupted")]
    Interrupted,
    /// The program is primal infeasible: no choice of the decision variables makes every SOS
    /// constraint a sum of squares (or a coefficient can never be matched).
    #[error(
        "infeasible: no SOS certificate exists for this program ({reason}); raise the degree of \
         the free polynomials or multipliers, shrink the box the S-procedure covers, or relax \
         the constraints [{info}]"
    )]
    Infeasible {
        /// Why (the solver's status, or the coefficient that cannot be matched).
        reason: String,
        /// Status, sizes and times of the attempt.
        info: Box<SolveInfo>,
    },
    /// The program is dual infeasible: the objective is unbounded over the feasible set.
    #[error(
        "dual infeasible: the objective is unbounded; bound the objective variable (e.g. \
         add_nonneg(gamma_max - gamma)) or add the constraint that should limit it [{info}]"
    )]
    DualInfeasible {
        /// Status, sizes and times of the attempt.
        info: Box<SolveInfo>,
    },
    /// The solver stopped on a numerical error or for lack of progress.
    #[error(
        "numerical trouble ({reason}): rescale the polynomials so coefficients are of order 1, \
         lower multiplier degrees, loosen the tolerances, or add a margin so the optimum is not \
         on the boundary [{info}]"
    )]
    NumericalTrouble {
        /// The solver's status.
        reason: String,
        /// Status, sizes and times of the attempt.
        info: Box<SolveInfo>,
    },
    /// The iteration limit was reached before convergence.
    #[error("iteration limit reached: raise `max_iter` in SosSettings or rescale the problem [{info}]")]
    IterationLimit {
        /// Status, sizes and times of the attempt.
        info: Box<SolveInfo>,
    },
    /// The time limit was reached before convergence.
    #[error("time limit reached: raise `time_limit` in SosSettings or shrink the bases [{info}]")]
    TimeLimit {
        /// Status, sizes and times of the attempt.
        info: Box<SolveInfo>,
    },
    /// The program is malformed (odd-degree SOS constraint, bilinear product, unknown variable,
    /// non-finite data, empty program, …). The message says what to change.
    #[error("malformed SOS program: {0}")]
    Malformed(String),
    /// A solution was required to be certified but its certificate check failed.
    #[error("not certified: the certificate check failed on `{constraint}` (margin {margin:.3e}): {cause}")]
    NotCertified {
        /// The first constraint whose check failed.
        constraint: String,
        /// Its margin (negative).
        margin: f64,
        /// Why, with the advice that fits.
        cause: FailureCause,
    },
    /// An error from the modelling core (e.g. duplicate variable names).
    #[error(transparent)]
    Core(#[from] funnel_core::CoreError),
    /// Clarabel rejected the assembled problem or the settings (a bug in funnel-sos or
    /// invalid settings).
    #[error("solver setup failed: {0}; check the settings (e.g. direct_solve_method)")]
    Solver(String),
}

/// Result alias for funnel-sos.
pub type Result<T> = std::result::Result<T, SosError>;

impl SosError {
    /// The solve information carried by solver outcomes, if any.
    pub fn info(&self) -> Option<&SolveInfo> {
        match self {
            SosError::Infeasible { info, .. }
            | SosError::DualInfeasible { info }
            | SosError::NumericalTrouble { info, .. }
            | SosError::IterationLimit { info }
            | SosError::TimeLimit { info } => Some(info),
            _ => None,
        }
    }

    /// True for [`SosError::Infeasible`].
    pub fn is_infeasible(&self) -> bool {
        matches!(self, SosError::Infeasible { .. })
    }
}
