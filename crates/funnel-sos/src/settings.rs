//! Solver settings, built with [`SosSettingsBuilder`] in the style of Clarabel's
//! `DefaultSettingsBuilder`.

use crate::error::{Result, SosError};
use clarabel::solver::DefaultSettings;

/// Settings of an SOS solve: Clarabel's tolerances and limits, plus the certificate check.
#[derive(Clone, Debug, PartialEq)]
pub struct SosSettings {
    /// Interior-point iteration limit.
    pub max_iter: u32,
    /// Time limit in seconds (`f64::INFINITY` for none).
    pub time_limit: f64,
    /// Print Clarabel's iteration log.
    pub verbose: bool,
    /// Absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Feasibility tolerance.
    pub tol_feas: f64,
    /// Absolute infeasibility tolerance.
    pub tol_infeas_abs: f64,
    /// Relative infeasibility tolerance.
    pub tol_infeas_rel: f64,
    /// Ruiz equilibration of the problem data.
    pub equilibrate_enable: bool,
    /// Clarabel's presolve (drops rows with infinite bounds; none arise here).
    pub presolve_enable: bool,
    /// Clarabel's chordal decomposition of PSD cones.
    pub chordal_decomposition_enable: bool,
    /// Tolerance on the residuals of equality constraints and scalar constraints in the
    /// certificate. Those residual checks are floating point and not proofs; SOS constraints
    /// and multipliers do not use this tolerance: they get the floating-point pre-filter and
    /// then the rigorous check of [`crate::certificate`] (directed-rounding residual bounds and
    /// a verified Cholesky test — a proof about the program's `f64` data and the returned
    /// values, not about how that data was computed).
    pub check_tol: f64,
    /// The sparse factorisation of Clarabel's KKT systems.
    pub kkt_solver: KktSolver,
}

/// The direct solver of Clarabel's KKT systems.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum KktSolver {
    /// [`KktSolver::Faer`] when the PSD cones' dense Hessian blocks are large
    /// ([`KktSolver::for_cones`]), otherwise [`KktSolver::Qdldl`].
    #[default]
    Auto,
    /// QDLDL: a simplicial LDLᵀ, fastest on small systems.
    Qdldl,
    /// faer's supernodal LDLᵀ, which factors dense blocks with blocked kernels.
    Faer,
}

/// Above this many entries in the dense Hessian blocks of the PSD cones, `Σ (n(n+1)/2)²`,
/// [`KktSolver::Auto`] picks faer: its blocked kernels win on the vehicle's blocks (25 and 20,
/// about 150 000 entries) and lose on the pendulum's (one block of 16, about 19 000); the
/// per-SDP times are in docs/BENCHMARKS.md ("Choices made by measurement").
pub(crate) const FAER_ABOVE_HESSIAN_ENTRIES: usize = 60_000;

impl KktSolver {
    /// The solver for PSD cones of these orders (`Auto` resolved).
    pub fn for_cones(self, psd_orders: &[usize]) -> KktSolver {
        match self {
            KktSolver::Auto => {
                let entries: usize = psd_orders.iter().map(|n| (n * (n + 1) / 2).pow(2)).sum();
                if entries > FAER_ABOVE_HESSIAN_ENTRIES {
                    KktSolver::Faer
                } else {
                    KktSolver::Qdldl
                }
            }
            other => other,
        }
    }

    fn clarabel_name(self) -> &'static str {
        match self {
            KktSolver::Auto => "auto",
            KktSolver::Qdldl => "qdldl",
            KktSolver::Faer => "faer",
        }
    }
}

impl Default for SosSettings {
    fn default() -> Self {
        let d = DefaultSettings::<f64>::default();
        SosSettings {
            max_iter: d.max_iter,
            time_limit: d.time_limit,
            verbose: false,
            tol_gap_abs: d.tol_gap_abs,
            tol_gap_rel: d.tol_gap_rel,
            tol_feas: d.tol_feas,
            tol_infeas_abs: d.tol_infeas_abs,
            tol_infeas_rel: d.tol_infeas_rel,
            equilibrate_enable: d.equilibrate_enable,
            presolve_enable: d.presolve_enable,
            chordal_decomposition_enable: d.chordal_decomposition_enable,
            check_tol: 1e-6,
            kkt_solver: KktSolver::Auto,
        }
    }
}

impl SosSettings {
    /// The equivalent Clarabel settings.
    pub fn to_clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            max_iter: self.max_iter,
            time_limit: self.time_limit,
            verbose: self.verbose,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            tol_infeas_abs: self.tol_infeas_abs,
            tol_infeas_rel: self.tol_infeas_rel,
            equilibrate_enable: self.equilibrate_enable,
            presolve_enable: self.presolve_enable,
            chordal_decomposition_enable: self.chordal_decomposition_enable,
            direct_solve_method: self.kkt_solver.clarabel_name().into(),
            // One thread: faer's parallel factorisation was slower on these problems (the
            // vehicle's SDPs, docs/BENCHMARKS.md "Choices made by measurement"), and parallel
            // syntheses (bisection probes, batches) use the cores already.
            max_threads: 1,
            ..DefaultSettings::default()
        }
    }

    fn validate(&self) -> Result<()> {
        let pos = [
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
            ("tol_feas", self.tol_feas),
            ("tol_infeas_abs", self.tol_infeas_abs),
            ("tol_infeas_rel", self.tol_infeas_rel),
            ("check_tol", self.check_tol),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(SosError::Malformed(format!("setting `{name}` = {v} must be a positive finite number")));
            }
        }
        if self.time_limit.is_nan() || self.time_limit <= 0.0 {
            return Err(SosError::Malformed(format!(
                "setting `time_limit` = {} must be positive (f64::INFINITY for none)",
                self.time_limit
            )));
        }
        if self.max_iter == 0 {
            return Err(SosError::Malformed("setting `max_iter` must be at least 1".into()));
        }
        Ok(())
    }
}

/// Builder for [`SosSettings`]: `SosSettingsBuilder::default().max_iter(100).verbose(true).build()?`.
#[derive(Clone, Debug, Default)]
pub struct SosSettingsBuilder {
    s: SosSettings,
}

macro_rules! setter {
    ($name:ident, $t:ty, $doc:literal) => {
        #[doc = $doc]
        pub fn $name(mut self, v: $t) -> Self {
            self.s.$name = v;
            self
        }
    };
}

impl SosSettingsBuilder {
    setter!(max_iter, u32, "Interior-point iteration limit.");
    setter!(time_limit, f64, "Time limit in seconds.");
    setter!(verbose, bool, "Print Clarabel's iteration log.");
    setter!(tol_gap_abs, f64, "Absolute duality-gap tolerance.");
    setter!(tol_gap_rel, f64, "Relative duality-gap tolerance.");
    setter!(tol_feas, f64, "Feasibility tolerance.");
    setter!(tol_infeas_abs, f64, "Absolute infeasibility tolerance.");
    setter!(tol_infeas_rel, f64, "Relative infeasibility tolerance.");
    setter!(equilibrate_enable, bool, "Ruiz equilibration.");
    setter!(presolve_enable, bool, "Clarabel's presolve.");
    setter!(chordal_decomposition_enable, bool, "Chordal decomposition of PSD cones.");
    setter!(kkt_solver, KktSolver, "The KKT solver (`Auto`: by the size of the PSD cones).");
    setter!(
        check_tol,
        f64,
        "Tolerance for equality and scalar constraints in the certificate (not used by SOS checks)."
    );

    /// Validates and returns the settings.
    pub fn build(self) -> Result<SosSettings> {
        self.s.validate()?;
        Ok(self.s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_picks_faer_for_large_psd_cones_only() {
        // The vehicle's decrease Grams (25 + 20) against the pendulum's (16 + 5s).
        assert_eq!(KktSolver::Auto.for_cones(&[5, 4, 25, 20, 8, 8]), KktSolver::Faer);
        assert_eq!(KktSolver::Auto.for_cones(&[5, 5, 5, 16, 5, 5, 5]), KktSolver::Qdldl);
        assert_eq!(KktSolver::Auto.for_cones(&[]), KktSolver::Qdldl);
        // An explicit choice is kept.
        assert_eq!(KktSolver::Qdldl.for_cones(&[25, 20]), KktSolver::Qdldl);
        assert_eq!(KktSolver::Faer.for_cones(&[3]), KktSolver::Faer);
    }

    #[test]
    fn builder_validates() {
        assert!(SosSettingsBuilder::default().max_iter(10).build().is_ok());
        assert!(matches!(SosSettingsBuilder::default().tol_feas(-1.0).build(), Err(SosError::Malformed(_))));
    }
}
