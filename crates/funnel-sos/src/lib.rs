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
//!   [`Certificate`] (the check is explained in [`certificate`]) — a solution counts as
//!   certified only if [`SosSolution::certified`]: a floating-point pre-filter, then a
//!   rigorous check (directed-rounding residual bounds, a verified Cholesky test).
//! * A stored point re-checked without a solver: [`SosProgram::check_point`] runs the same
//!   certificate check on given decision values, and [`SosProgram::layout_digest`]
//!   fingerprints the layout those values belong to; [`SetParameters`] fills in parameters on
//!   the program or on a solver alike.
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
//!
//! `p ≥ 0` on a box by the S-procedure, and re-solving after a parameter change (a bisection
//! only changes numbers; the compiled structure is reused):
//!
//! ```no_run
//! use funnel_core::{NamedBox, Polynomial};
//! use funnel_sos::{box_polynomial, AffinePolynomial, SosProgram, SosSettings, SosSolver};
//! let x = Polynomial::var("x");
//! let p = AffinePolynomial::from(&(1.0 - &(&x * &x)));
//! let mut prog = SosProgram::new();
//! // fixed box: 1 − x² − μ(x)(x + 1)(1 − x) SOS, μ SOS of degree 2
//! prog.add_sos_on_box(&p, &NamedBox::new().with("x", -1.0, 1.0)?, 2)?;
//! // box [−r, r] with r a parameter
//! let r = prog.new_parameter("r", 0.5)?;
//! let g = box_polynomial("x", -(r * 1.0), r)?;
//! prog.add_sos_on_set(&p, &[g], 2)?;
//! let mut solver = SosSolver::new(&prog, SosSettings::default())?;
//! for value in [0.5, 0.9, 1.1] {
//!     solver.set_parameter(r, value)?;
//!     match solver.solve() {
//!         Ok(sol) => println!("r = {value}: certified {}", sol.certified()),
//!         Err(e) => println!("r = {value}: {e}"),
//!     }
//! }
//! # Ok::<(), funnel_sos::SosError>(())
//! ```
#![warn(missing_docs)]

// Clarabel's SDP support calls LAPACK: funnel-blas links the system's OpenBLAS.
extern crate funnel_blas;

pub mod basis;
mod blas;
pub mod certificate;
mod compiled;
pub mod error;
pub mod expr;
pub mod facial;
pub mod parameters;
pub mod poly;
pub mod program;
mod rational;
pub mod report;
pub mod sdp;
pub mod settings;
pub mod solution;

pub use certificate::{Certificate, CheckKind, ResidualCheck, SosCheck};
pub use error::{Result, SosError};
pub use expr::{AffineExpr, Param, Var};
pub use facial::{FacialReport, FacialRound, FacialSettings, FacialStop};
pub use parameters::SetParameters;
pub use poly::AffinePolynomial;
pub use program::{
    box_polynomial, EqualityConstraint, GramOrigin, MarginScope, ParameterPolynomial, ScalarConstraint, Sense,
    SosConstraint, SosOnSet, SosPolynomial, SosProgram,
};
pub use sdp::SosSolver;
pub use settings::{KktSolver, SosSettings, SosSettingsBuilder};
pub use solution::{GramMatrix, ProblemSize, SolveInfo, SolveStatus, SosSolution};
