//! The SOS program builder: decision variables, parameters, free and SOS polynomials, and
//! constraints, in the style of SumOfSquares.jl / JuMP.
//!
//! ```text
//! minimise / maximise  cᵀx
//! subject to           p_k(z; x, θ) is SOS                     (add_sos)
//!                      p_k(z; x, θ) − Σ_i μ_ki(z) g_i(z; θ) SOS, μ_ki SOS   (add_sos_on_set / _on_box)
//!                      p(z; x, θ) = q(z; x, θ) coefficient-wise              (add_equal)
//!                      e(x, θ) ≥ 0,  e(x, θ) = 0                            (add_nonneg, add_scalar_equal)
//! ```
//!
//! `x` are decision variables ([`Var`](crate::Var)), `θ` parameters ([`Param`](crate::Param),
//! fixed numbers that can be changed between solves), `z` the polynomials' named
//! indeterminates. Every SOS constraint
//! `p = mᵀQm, Q ⪰ 0` gets its own Gram matrix `Q` over a Newton-polytope basis `m`
//! ([`crate::basis`]), computed when the constraint is added: the structure of the program is
//! fixed at build time, so [`SosSolver`](crate::SosSolver) can re-solve it for new parameter
//! values by recomputing numbers only.
//!
//! The module by job: the records of the program ([`SosProgram`] and the constraint handles),
//! its Gram data, the polynomials it hands out (SOS and parameter polynomials), its unknowns
//! (variables, parameters, free and SOS polynomials), its plain constraints and objective, the
//! S-procedure constraints on sets and boxes, the builder's argument checks, and the text of
//! bases.

mod checks;
mod constraints;
mod display;
mod gram;
mod layout;
mod on_set;
mod polynomials;
mod records;
mod variables;

pub use gram::{GramOrigin, MarginScope};
pub use on_set::{box_polynomial, SosOnSet};
pub use polynomials::{ParameterPolynomial, SosPolynomial};
pub use records::{EqualityConstraint, ScalarConstraint, Sense, SosConstraint, SosProgram};

pub(crate) use display::{basis_strings, display_mono};
pub(crate) use gram::{upper_index, FaceBasis, Gram};
pub(crate) use records::{ScalarKind, SosData, VarKind};
