//! # funnel-core
//!
//! The modelling core of funnelgen: sparse polynomials with named variables, Taylor models,
//! dynamics expressions, systems and their error dynamics, admissible regions, funnel
//! generators, and simulation. It contains no solver; `funnel-sos` builds on it.
#![warn(missing_docs)]

pub mod error;
pub mod generator;
pub mod interval;
pub mod lqr;
pub mod polynomial;
pub mod region;

pub use error::{CoreError, Result};
pub use generator::{Certificate, Ellipsoid, FunnelEvaluator, FunnelGenerator, SystemRef};
pub use interval::{Interval, NamedBox};
pub use polynomial::{CompiledPolynomial, Monomial, Polynomial};
pub use region::{Region, RegionBound, TimePolynomial};
