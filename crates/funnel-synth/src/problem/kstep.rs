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
use funnel_sos::SetParameters;

/// The K̂ step: `V̂` fixed, search `K̂`, `λ`, `σ±` and the box multipliers; minimise `γ`.
pub struct KStep {
    /// The compiled program.
    pub solver: SosSolver,
    form: KStepForm,
}

/// The handles of the K̂-step program's unknowns and parameters, apart from the program: what
/// sets `V̂`, the region and `γ` on a solver for a solve, or on the program itself for a
/// solver-free check of a stored certificate ([`crate::proof`]).
#[derive(Clone, Debug)]
pub(crate) struct KStepForm {
    v: ParameterPolynomial,
    k: Vec<AffinePolynomial>,
    lambda: AffinePolynomial,
    sigma: Vec<AffinePolynomial>,
    objective: Objective,
    region: RegionParams,
}

impl KStepForm {
    /// Sets `V̂` (with `β = 1`) and the region `R^s_p(t)`.
    pub(crate) fn set(
        &self,
        target: &mut impl SetParameters,
        v: &Polynomial,
        region: &[(String, TimePolynomial, TimePolynomial)],
    ) -> Result<()> {
        target.set_parameter_polynomial(&self.v, v)?;
        self.region.set(target, region)
    }

    /// Minimise `γ ≥ floor` (no Gram margin).
    pub(crate) fn set_minimize(&self, target: &mut impl SetParameters, floor: f64) -> Result<()> {
        self.objective.set_minimize(target, floor)
    }

    /// Fixes `γ` and sets the Gram-margin cap, as the certificate solve does.
    pub(crate) fn set_certificate(&self, target: &mut impl SetParameters, gamma: f64, margin_cap: f64) -> Result<()> {
        self.objective.set_certificate(target, gamma, margin_cap)
    }

    /// The decision variable of `γ`.
    pub(crate) fn gamma(&self) -> funnel_sos::Var {
        self.objective.gamma
    }

    /// The searched feedback polynomials of `K̂` (one per input; total input minus the
    /// feed-forward `u_r` where the formulation adds one), each coefficient one decision
    /// variable.
    pub(crate) fn feedback(&self) -> &[AffinePolynomial] {
        &self.k
    }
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
        let (prog, form) = Self::program(f, spec)?;
        let solver = SosSolver::new(&prog, settings.clone())?;
        Ok(KStep { solver, form })
    }

    /// The K̂-step program (the problem data) and its handles, uncompiled.
    pub(crate) fn program(f: &Formulation, spec: &SynthesisSpec) -> Result<(SosProgram, KStepForm)> {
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
        Ok((prog, KStepForm { v, k, lambda, sigma, objective, region }))
    }

    /// Sets `V̂`, the region and the `γ` floor for the next solve (which minimises `γ`).
    pub fn set(
        &mut self,
        v: &Polynomial,
        region: &[(String, TimePolynomial, TimePolynomial)],
        gamma_floor: f64,
    ) -> Result<()> {
        self.form.set(&mut self.solver, v, region)?;
        self.form.set_minimize(&mut self.solver, gamma_floor)
    }

    /// Turns the next solve into the certificate solve: `γ` fixed at `gamma`, the smallest
    /// eigenvalue of every Gram matrix maximised (up to `margin_cap`). Call after [`Self::set`].
    pub fn set_certificate(&mut self, gamma: f64, margin_cap: f64) -> Result<()> {
        self.form.set_certificate(&mut self.solver, gamma, margin_cap)
    }

    /// Solves.
    pub fn solve(&self) -> Result<(SosSolution, KStepResult)> {
        let sol = self.solver.solve()?;
        let f = &self.form;
        let r = KStepResult {
            gamma: sol.value(f.objective.gamma),
            k: f.k.iter().map(|k| sol.polynomial(k)).collect(),
            lambda: sol.polynomial(&f.lambda),
            sigma: f.sigma.iter().map(|s| sol.polynomial(s)).collect(),
        };
        Ok((sol, r))
    }
}
