//! The V̂ step ([`VStep`]): `K̂`, `λ`, `σ±` fixed, `V̂` and the box multipliers searched under
//! the tracking containment, the conditioning cap and, for a quartic `V̂`, the floor of its
//! quartic part; with the parts of `V̂` of one degree those conditions take.

use super::boxes::OnBoxes;
use super::formulation::Formulation;
use super::inputs::{input_constraints, InputLimits};
use super::kstep::KStepResult;
use super::objective::Objective;
use super::region::RegionParams;
use crate::error::Result;
use crate::spec::SynthesisSpec;
use funnel_core::{Polynomial, TimePolynomial};
use funnel_sos::basis::full_basis;
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::{MarginScope, ParameterPolynomial, SosProgram};
use funnel_sos::sdp::SosSolver;
use funnel_sos::settings::SosSettings;
use funnel_sos::solution::SosSolution;

/// The V̂ step: `K̂`, `λ`, `σ±` fixed; search `V̂` (`eᵀPe`, `eᵀP(x_r)e` or quartic) and the box
/// multipliers under the tracking containment and the conditioning cap; minimise `γ`.
pub struct VStep {
    /// The compiled program.
    pub solver: SosSolver,
    v: AffinePolynomial,
    k: Vec<ParameterPolynomial>,
    lambda: ParameterPolynomial,
    sigma: Vec<ParameterPolynomial>,
    objective: Objective,
    region: RegionParams,
}

impl VStep {
    /// Builds and compiles the V̂-step program.
    pub fn new(f: &Formulation, spec: &SynthesisSpec, settings: &SosSettings) -> Result<VStep> {
        let mut prog = SosProgram::new();
        let region = RegionParams::new(&mut prog, f, spec)?;
        let ev = Formulation::refs(&f.evars);
        let quad = f.v_basis();
        let vv = Formulation::refs(&f.vvars);
        let v = prog.new_free_polynomial_with_basis(&vv, &quad)?;
        let mut k = Vec::new();
        for j in 0..f.input_bounds.len() {
            k.push(prog.new_parameter_polynomial_from(&format!("K{j}"), &f.k_support(spec.degree_k, j))?);
        }
        let kp: Vec<AffinePolynomial> = k.iter().map(|k| k.polynomial()).collect();
        let lsup = Polynomial::from_terms(
            f.mvars.clone(),
            f.lambda_basis(spec.degree_lambda).iter().map(|m| (m.exponents().to_vec(), 1.0)),
        )?;
        let lambda = prog.new_parameter_polynomial_from("lambda", &lsup)?;
        let ssup = Polynomial::from_terms(
            f.ivars.clone(),
            f.sigma_basis(spec.degree_input_multiplier).iter().map(|m| (m.exponents().to_vec(), 1.0)),
        )?;
        let mut sigma = Vec::new();
        for j in 0..2 * f.input_bounds.len() {
            sigma.push(prog.new_parameter_polynomial_from(&format!("sigma{j}"), &ssup)?);
        }
        // Every Gram lifted: a robust certificate (`min_gram_margin`).
        let objective = Objective::new(&mut prog, MarginScope::All)?;
        let gamma = objective.gamma;
        let vdot = f.vdot(&v, &kp)?;
        let main = &(&AffinePolynomial::from(gamma) - &vdot)
            - &lambda.polynomial().try_mul(&(&v - &AffinePolynomial::from(1.0)))?;
        let g = region.boxes(f, &f.mvars)?;
        OnBoxes { g: &g, vars: &f.mvars, degree: spec.degree_multiplier, split: true }
            .require_nonnegative(&mut prog, f, "decrease", main)?;
        let sp: Vec<AffinePolynomial> = sigma.iter().map(|s| s.polynomial()).collect();
        input_constraints(&mut prog, f, spec, &region, InputLimits { gamma, v: &v, k: &kp, sigma: &sp })?;
        // Tracking containment P − E_ii/c_i² ⪰ 0 (with a 0.1 % back-off, checked exactly later).
        // With P(x_r) each is "eᵀ(P(x_r) − E_ii/c_i²)e ≥ 0 on the box of V̂'s reference states"
        // (S-procedure, multipliers of degree 2 in (e, x_r)); otherwise an LMI at each check time.
        let nu = prog.new_variable("nu");
        let n2 = f.squared_error_norm();
        let ref_boxes = region.boxes(f, &f.vref_vars)?;
        let on_ref = OnBoxes { g: &ref_boxes, vars: &f.vvars, degree: 2, split: true };
        // The tracking conditions' V̂: at the check times, named by them (V̂ is affine in t, so
        // conditions affine in V̂ hold on [0, T] when they hold at both ends); with P(x_r), V̂
        // itself (no horizon then).
        let ends: Vec<(String, AffinePolynomial)> = if f.vref_vars.is_empty() {
            f.check_times()
                .into_iter()
                .map(|t| {
                    let at = if f.horizon.is_some() { format!(" (t = {t})") } else { String::new() };
                    Ok((at, v_at_time(f, &v, t)?))
                })
                .collect::<Result<Vec<_>>>()?
        } else {
            vec![(String::new(), v.clone())]
        };
        let require = |prog: &mut SosProgram, name: String, q: AffinePolynomial| -> Result<()> {
            if f.vref_vars.is_empty() {
                prog.add_sos_with_basis(&name, &q, &ev, &f.error_sos_basis(q.degree()))?;
                Ok(())
            } else {
                on_ref.require_nonnegative(prog, f, &name, q)
            }
        };
        for (at, ve) in &ends {
            for (i, c) in f.tracking_radius.iter().enumerate() {
                if let Some(c) = c {
                    let c = c * (1.0 - 1e-3);
                    let ei = Polynomial::var(&f.evars[i]);
                    let q = ve - &AffinePolynomial::from(&(&(&ei * &ei) * (1.0 / (c * c))));
                    require(&mut prog, format!("tracking {}{at}", f.evars[i]), q)?;
                }
            }
            // Conditioning: νI ⪯ P ⪯ κνI. A quartic V̂ is held above ν|e|² everywhere and its
            // quadratic part P below κν|e|² (V̂ itself outgrows any quadratic).
            let lower = ve - &(AffinePolynomial::from(nu).mul_poly(&n2));
            require(&mut prog, format!("P >= nu I{at}"), lower)?;
            let upper = &(AffinePolynomial::from(nu).mul_poly(&n2) * spec.max_condition) - &quadratic_part(ve)?;
            require(&mut prog, format!("P <= kappa nu I{at}"), upper)?;
            if f.degree_v == 4 {
                // The quartic part above ν·μ|e|⁴, μ = QUARTIC_FLOOR/Σc_i²: every later condition
                // whose leading part is σ·(quartic part) (the input limits) then has a Gram
                // that can be strictly positive definite; with a singular quartic part the
                // certificate solve cannot lift it (measured on the pendulum: input-limit
                // margins −10⁻³, no certificate).
                let floor = AffinePolynomial::from(nu).mul_poly(&(&n2 * &n2)) * f.quartic_floor_scale();
                let quartic = &quartic_part(ve)? - &floor;
                prog.add_sos_with_basis(
                    &format!("quartic part >= nu mu |e|^4{at}"),
                    &quartic,
                    &ev,
                    &full_basis(f.evars.len(), 2, 2),
                )?;
            }
        }
        // Switch-aware synthesis: eᵀMe − V̂(t) ≥ 0 for every funnel {eᵀMe ≤ 1} to contain, at
        // the ends of its clock window (with the 0.1 % back-off; proved on acceptance,
        // crate::contains::proved).
        for c in &f.contained {
            let m = AffinePolynomial::from(&c.quadratic_form(f, 1.0 - 1e-3)?);
            for &t in &c.times {
                let ve = if f.vref_vars.is_empty() { v_at_time(f, &v, t)? } else { v.clone() };
                require(&mut prog, c.condition_name(f, t), &m - &ve)?;
            }
        }
        let solver = SosSolver::new(&prog, settings.clone())?;
        Ok(VStep { solver, v, k, lambda, sigma, objective, region })
    }

    /// Sets `K̂`, `λ`, `σ±` (from a K̂ step), the region and the `γ` floor.
    pub fn set(
        &mut self,
        kr: &KStepResult,
        region: &[(String, TimePolynomial, TimePolynomial)],
        gamma_floor: f64,
    ) -> Result<()> {
        for (pp, q) in self.k.iter().zip(&kr.k) {
            self.solver.set_parameter_polynomial(pp, q)?;
        }
        self.solver.set_parameter_polynomial(&self.lambda, &kr.lambda)?;
        for (pp, q) in self.sigma.iter().zip(&kr.sigma) {
            self.solver.set_parameter_polynomial(pp, q)?;
        }
        self.region.set(&mut self.solver, region)?;
        self.objective.set_minimize(&mut self.solver, gamma_floor)
    }

    /// Solves; returns `(γ, V̂)`.
    pub fn solve(&self) -> Result<(SosSolution, f64, Polynomial)> {
        let sol = self.solver.solve()?;
        let g = sol.value(self.objective.gamma);
        let v = sol.polynomial(&self.v);
        Ok((sol, g, v))
    }
}

/// `V̂` at clock `t` over the errors alone (`V̂` itself without a horizon): `V̂` is affine in `t`,
/// so conditions affine in `V̂` hold on a clock window when they hold at both its ends.
fn v_at_time(f: &Formulation, v: &AffinePolynomial, t: f64) -> Result<AffinePolynomial> {
    let mut terms: Vec<(Vec<u32>, funnel_sos::expr::AffineExpr)> = Vec::new();
    for (m, c) in v.terms() {
        let mut e = m.exponents().to_vec();
        let w = if f.horizon.is_some() { t.powi(e.pop().unwrap_or(0) as i32) } else { 1.0 };
        terms.push((e, c.clone() * w));
    }
    Ok(AffinePolynomial::from_terms(f.evars.clone(), terms)?)
}

/// The terms of `v` of degree exactly `d` (of a `V̂` over the errors alone).
fn part_of_degree(v: &AffinePolynomial, d: u32) -> Result<AffinePolynomial> {
    let terms = v.terms().filter(|(m, _)| m.exponents().iter().sum::<u32>() == d);
    Ok(AffinePolynomial::from_terms(v.vars().to_vec(), terms.map(|(m, c)| (m.exponents().to_vec(), c.clone())))?)
}

/// `eᵀPe` of a `V̂` over the errors alone.
fn quadratic_part(v: &AffinePolynomial) -> Result<AffinePolynomial> {
    part_of_degree(v, 2)
}

/// The quartic terms of a `V̂` over the errors alone.
fn quartic_part(v: &AffinePolynomial) -> Result<AffinePolynomial> {
    part_of_degree(v, 4)
}
