//! Setting a program's parameters, on the problem data or on a compiled solver
//! ([`SetParameters`]): the code that fills in a formulation's parameters (a region's bounds, a
//! fixed `V̂`) writes it once and serves both a solve and a solver-free check of a stored point.

use crate::error::Result;
use crate::expr::Param;
use crate::program::{ParameterPolynomial, SosProgram};
use crate::sdp::SosSolver;
use funnel_core::Polynomial;

/// Something whose parameter values can be set: [`SosProgram`] (the values a check reads and a
/// new solver starts with) and [`SosSolver`] (the values of its next solve).
pub trait SetParameters {
    /// Sets one parameter; fails for a value that is not finite or a parameter of another
    /// program.
    fn set_parameter(&mut self, p: Param, value: f64) -> Result<()>;

    /// Sets the coefficients of a parameter polynomial to those of `q`; fails when `q` has a
    /// term outside the parameter polynomial's support.
    fn set_parameter_polynomial(&mut self, pp: &ParameterPolynomial, q: &Polynomial) -> Result<()> {
        for (p, v) in pp.assignment(q)? {
            self.set_parameter(p, v)?;
        }
        Ok(())
    }
}

impl SetParameters for SosProgram {
    fn set_parameter(&mut self, p: Param, value: f64) -> Result<()> {
        SosProgram::set_parameter(self, p, value)
    }
}

impl SetParameters for SosSolver {
    fn set_parameter(&mut self, p: Param, value: f64) -> Result<()> {
        SosSolver::set_parameter(self, p, value)
    }
}
