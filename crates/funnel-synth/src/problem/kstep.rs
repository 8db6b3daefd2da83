//! The K̂ step ([`KStep`]): `V̂` fixed, `K̂`, `λ`, `σ±` and the box multipliers searched; and
//! what it finds ([`KStepResult`]).

use super::boxes::OnBoxes;
use super::formulation::Formulation;
use super::inputs::{input_constraints, InputLimits};
use super::objective::Objective;
use super::region::RegionParams;
use crate::error::Result;
use crate::spec::SynthesisSpec;
use funnel_core::{Polynomial, TimePolynomial};
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::{MarginScope, ParameterPolynomial, SosProgram};
use funnel_sos::sdp::SosSolver;
use funnel_sos::settings::SosSettings;
use funnel_sos::solution::SosSolution;

/// The K̂ step: `V̂` fixed, search `K̂`, `λ`, `σ±` and the box multipliers; minimise `γ`.
pub struct KStep {
    /// The compiled program.
    pub solver: SosSolver,
    v: ParameterPolynomial,
    k: Vec<AffinePolynomial>,
    lambda: AffinePolynomial,
    sigma: Vec<AffinePolynomial>,
    objective: Objective,
    region: RegionParams,
}

/// What a K̂ step found.
#[derive(Clone, Debug)]
pub struct KStepResult {
    /// `γ`.
    pub gamma: f64,
    /// `K̂` (total input), one polynomial per input.
    pub k: Vec<Polynomial>,
    /// `λ`.
    pub lambda: Polynomial,
    /// `σ⁺_0, σ⁻_0, σ⁺_1, …`.
    pub sigma: Vec<Polynomial>,
}

impl KStep {
    /// Builds and compiles the K̂-step program.
    pub fn new(f: &Formulation, spec: &SynthesisSpec, settings: &SosSettings) -> Result<KStep> {
        let mut prog = SosProgram::new();
        let region = RegionParams::new(&mut prog, f, spec)?;
        let v = prog.new_parameter_polynomial_from("V", &f.v_support())?;
        let vp = v.polynomial();
        let kv = Formulation::refs(&f.kvars);
        let mut k = Vec::new();
        for j in 0..f.input_bounds.len() {
            k.push(prog.new_free_polynomial_with_basis(&kv, &f.k_basis(spec.degree_k, j))?);
        }
        let lambda =
            prog.new_free_polynomial_with_basis(&Formulation::refs(&f.mvars), &f.lambda_basis(spec.degree_lambda))?;
        // Every Gram lifted: a robust certificate (`min_gram_margin`).
        let objective = Objective::new(&mut prog, MarginScope::All)?;
        let gamma = objective.gamma;
        let vdot = f.vdot(&vp, &k)?;
        let main =
            &(&AffinePolynomial::from(gamma) - &vdot) - &lambda.try_mul(&(&vp - &AffinePolynomial::from(1.0)))?;
        let g = region.boxes(f, &f.mvars)?;
        OnBoxes { g: &g, vars: &f.mvars, degree: spec.degree_multiplier, split: true }
            .require_nonnegative(&mut prog, f, "decrease", main)?;
        let mut sigma = Vec::new();
        let iv = Formulation::refs(&f.ivars);
        for _ in 0..2 * f.input_bounds.len() {
            let s = prog.new_sos_polynomial(&iv, spec.degree_input_multiplier)?.polynomial().clone();
            sigma.push(s.with_vars(&f.ivars)?);
        }
        let sp: Vec<AffinePolynomial> = sigma.clone();
        input_constraints(&mut prog, f, spec, &region, InputLimits { gamma, v: &vp, k: &k, sigma: &sp })?;
        let solver = SosSolver::new(&prog, settings.clone())?;
        Ok(KStep { solver, v, k, lambda, sigma, objective, region })
    }

    /// Sets `V̂`, the region and the `γ` floor for the next solve (which minimises `γ`).
    pub fn set(
        &mut self,
        v: &Polynomial,
        region: &[(String, TimePolynomial, TimePolynomial)],
        gamma_floor: f64,
    ) -> Result<()> {
        self.solver.set_parameter_polynomial(&self.v, v)?;
        self.region.set(&mut self.solver, region)?;
        self.objective.set_minimize(&mut self.solver, gamma_floor)
    }

    /// Turns the next solve into the certificate solve: `γ` fixed at `gamma`, the smallest
    /// eigenvalue of every Gram matrix maximised (up to `margin_cap`). Call after [`Self::set`].
    pub fn set_certificate(&mut self, gamma: f64, margin_cap: f64) -> Result<()> {
        self.objective.set_certificate(&mut self.solver, gamma, margin_cap)
    }

    /// Solves.
    pub fn solve(&self) -> Result<(SosSolution, KStepResult)> {
        let sol = self.solver.solve()?;
        let r = KStepResult {
            gamma: sol.value(self.objective.gamma),
            k: self.k.iter().map(|k| sol.polynomial(k)).collect(),
            lambda: sol.polynomial(&self.lambda),
            sigma: self.sigma.iter().map(|s| sol.polynomial(s)).collect(),
        };
        Ok((sol, r))
    }
}
