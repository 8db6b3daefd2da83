//! # funnel-sos
//!
//! Sum-of-squares programs on Clarabel, with certificate checking.
//!
//! ```text
//! SosProgram (problem data, builder)  ──SosSolver::new──▶  SosSolver (compiled structure,
//!                                                              parameter values, settings)
//!                                       ──solve()──▶  SosSolution (values, Gram matrices,
//!                                                       SolveInfo, Certificate)
//! ```
//!
//! * [`SosProgram`]: decision variables ([`Var`]), parameters ([`Param`]), polynomials with
//!   affine coefficients ([`AffinePolynomial`]), free and SOS polynomials, constraints
//!   `p SOS`, `p SOS on a box / semialgebraic set` (S-procedure), `p = q`, scalar constraints,
//!   a linear objective.
//! * [`basis`]: Newton-polytope bases with diagonal-consistency pruning.
//! * [`SosSolver`]: assembly into Clarabel's image form ([`sdp`]), re-solvable after
//!   [`SosSolver::set_parameter`] without rebuilding the structure.
//! * [`SosSolution`]: typed status, sizes, times, values, Gram matrices, and the
//!   [`Certificate`] (DESIGN §3.4) — a solution is a proof only if
//!   [`SosSolution::certified`].
//!
//! ```no_run
//! use funnel_core::Polynomial;
//! use funnel_sos::{AffinePolynomial, SosProgram, SosSettings};
//! let x = Polynomial::var("x");
//! let p = &(&x.pow(4) + &(&x.pow(2) * 2.0)) + 1.0;       // x⁴ + 2x² + 1
//! let mut prog = SosProgram::new();
//! let gamma = prog.new_variable("gamma");
//! prog.add_sos(&(AffinePolynomial::from(&p) - gamma))?;   // p − γ SOS
//! prog.maximize(gamma)?;
//! let sol = prog.solve(&SosSettings::default())?;
//! println!("{} {}", sol.value(gamma), sol.info());
//! # Ok::<(), funnel_sos::SosError>(())
//! ```
#![warn(missing_docs)]

// Clarabel's SDP support calls LAPACK; linking openblas-src with "system" uses Debian's OpenBLAS.
extern crate openblas_src;

pub mod basis;
pub mod certificate;
pub mod error;
pub mod expr;
pub mod poly;
pub mod program;
pub mod sdp;
pub mod settings;
pub mod solution;

pub use certificate::{Certificate, CheckKind, ResidualCheck, SosCheck};
pub use error::{Result, SosError};
pub use expr::{AffineExpr, Param, Var};
pub use poly::AffinePolynomial;
pub use program::{
    box_polynomial, EqualityConstraint, GramOrigin, ParameterPolynomial, ScalarConstraint, Sense,
    SosConstraint, SosOnSet, SosPolynomial, SosProgram,
};
pub use sdp::SosSolver;
pub use settings::{SosSettings, SosSettingsBuilder};
pub use solution::{GramMatrix, ProblemSize, SolveInfo, SolveStatus, SosSolution};
