//! # funnel-core
//!
//! The modelling core of funnelgen: sparse polynomials with named variables, Taylor models,
//! dynamics expressions, systems and their error dynamics, admissible regions, funnel
//! generators, and simulation. It contains no solver; `funnel-sos` builds on it.
//!
//! **What to use.** The crate root re-exports what the other crates and users name:
//! * systems: [`System`] (from a TOML [`Spec`] or a built-in name) with its [`Frame`]
//!   (position, [`Heading`], [`HeadingConvention`]) and [`ErrorDynamics`];
//! * funnels: [`FunnelGenerator`] (the file: `V̂`, `β`, `K̂`, [`Region`], [`Certificate`]) and
//!   its compiled [`FunnelEvaluator`]; [`verify()`] (Monte Carlo, [`VerifyOptions`],
//!   [`VerifyReport`]);
//! * the maths underneath: [`Polynomial`], [`Interval`] and [`NamedBox`], [`TaylorModel`],
//!   [`Expr`]; simulation ([`simulate_closed_loop`], [`Integrator`]);
//! * errors: [`CoreError`]; cancellation: [`CancelFlag`].
//!
//! The modules hold the rest: [`lqr`] (the linearisation and the Riccati solution that seed
//! synthesis), [`atomic`] (the one atomic file writer every command uses), [`error_dynamics`]
//! (how the error map turns the dynamics into the error's), [`taylor`].
#![warn(missing_docs)]

pub mod atomic;
pub mod cancel;
pub mod digest;
pub mod error;
pub mod error_dynamics;
pub mod expr;
pub mod frame;
pub mod generator;
pub mod interval;
pub mod json;
pub mod linalg;
pub mod lqr;
pub mod polynomial;
pub mod region;
pub mod simulate;
pub mod spec;
pub mod system;
pub mod taylor;
pub mod verify;

#[cfg(test)]
mod test_support;

pub use cancel::CancelFlag;
pub use error::{CoreError, Result};
pub use error_dynamics::{ErrorDynamics, Remainder, RemainderSource};
pub use expr::{CompiledExpr, Expr, Scope, Trig};
pub use frame::{Axis, Frame, Heading, HeadingConvention, Turn};
pub use generator::{
    Certificate, Ellipsoid, FormulationKeys, FunnelEvaluator, FunnelGenerator, Proof, ShellRate, SosPoint, SystemRef,
};
pub use interval::{Interval, NamedBox};
pub use polynomial::{CompiledPolynomial, Monomial, Polynomial};
pub use region::{Region, RegionBound, TimePolynomial};
pub use simulate::{
    integrate, simulate_closed_loop, simulate_reference, Disturbance, Feedback, Integrator, NoDisturbance, OdeSystem,
    ReferenceInputs, Trajectory,
};
pub use spec::{ErrorMapKind, Spec};
pub use system::System;
pub use taylor::{poly_range, TaylorContext, TaylorModel};
pub use verify::{
    boundary_point, gaussian, verify, verify_and_record, DisturbanceSchedule, Escape, VerifyOptions, VerifyReport,
};
