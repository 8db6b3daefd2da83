//! The objective of the programs ([`Objective`]: `γ` and the Gram margin) and the cap on that
//! margin in the certificate solve.

use crate::error::Result;
use funnel_sos::expr::{Param, Var};
use funnel_sos::program::{MarginScope, SosProgram};
use funnel_sos::SetParameters;

/// The cap on the Gram margin of the certificate solve. Gram entries are of order one (the
/// conditions are scaled to the unit box and `β = 1`); the cap only keeps the program bounded.
pub(crate) const MARGIN_CAP: f64 = 1.0;

/// The objective variables of the K̂ and V̂ steps and the shell certificate: `γ` with a floor
/// and a ceiling, and the Gram margin `m ∈ [0, m̄]` (every Gram `Q ⪰ mI`); minimise `γ − m`.
///
/// Ordinary solves set `m̄ = 0` (minimise `γ`). The certificate solve fixes `γ` (floor =
/// ceiling = `γ*/2`) and sets `m̄ > 0`: it maximises the smallest Gram eigenvalue, so the
/// certificate check (smallest Gram eigenvalue against the residual bound) sees a strictly
/// feasible certificate instead of a boundary point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Objective {
    pub(crate) gamma: Var,
    floor: Param,
    ceiling: Param,
    margin_cap: Param,
}

impl Objective {
    pub(crate) fn new(prog: &mut SosProgram, scope: MarginScope) -> Result<Objective> {
        let gamma = prog.new_variable("gamma");
        let floor = prog.new_parameter("gamma_floor", -1e3)?;
        let ceiling = prog.new_parameter("gamma_ceiling", 1e3)?;
        let margin = prog.new_variable("gram_margin");
        let margin_cap = prog.new_parameter("gram_margin_cap", 0.0)?;
        prog.add_le(floor, gamma)?;
        prog.add_le(gamma, ceiling)?;
        prog.add_nonneg(margin)?;
        prog.add_le(margin, margin_cap)?;
        prog.set_gram_margin(margin, scope)?;
        prog.minimize(funnel_sos::expr::AffineExpr::from(gamma) - funnel_sos::expr::AffineExpr::from(margin))?;
        Ok(Objective { gamma, floor, ceiling, margin_cap })
    }

    /// Minimise `γ ≥ floor`.
    pub(crate) fn set_minimize(&self, solver: &mut impl SetParameters, floor: f64) -> Result<()> {
        solver.set_parameter(self.floor, floor)?;
        solver.set_parameter(self.ceiling, 1e3)?;
        Ok(solver.set_parameter(self.margin_cap, 0.0)?)
    }

    /// Fix `γ` and maximise the Gram margin (at most `cap`).
    pub(crate) fn set_certificate(&self, solver: &mut impl SetParameters, gamma: f64, cap: f64) -> Result<()> {
        solver.set_parameter(self.floor, gamma)?;
        solver.set_parameter(self.ceiling, gamma)?;
        Ok(solver.set_parameter(self.margin_cap, cap)?)
    }
}
