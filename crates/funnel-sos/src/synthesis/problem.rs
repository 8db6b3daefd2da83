//! The SOS formulation of the funnel-generator conditions (DESIGN §3.2) for a region scale `p`.
//!
//! With `V̂ = eᵀPe`, `β = 1`, `K̂` the total input, box constraints `g_k ≥ 0` on every bounded
//! non-error variable that occurs (region variables scaled by `p`, Taylor remainders `w_i`
//! and disturbances normalised to `[−1, 1]`):
//!
//! ```text
//! main     γ − ∇_e V̂·F(e, r, K̂, d, w) − λ(V̂ − 1) − Σ_k μ_k g_k        SOS, λ free, μ_k SOS
//! input j  hi_j + ρ_j γ − K̂_j − σ⁺_j (1 − V̂) − Σ_k ν⁺_jk g_k          SOS, σ⁺, ν⁺ SOS
//!          K̂_j − lo_j + ρ_j γ − σ⁻_j (1 − V̂) − Σ_k ν⁻_jk g_k          SOS
//! ```
//!
//! (`ρ_j` the half-width of input `j`): one `γ` measures the violation of the decrease
//! condition and of the input limits, so every program is feasible and `γ < 0` certifies
//! both. The tracking requirement `{V̂ ≤ 1} ⊂ {|e_i| ≤ c_i}` is the LMI `P − E_ii/c_i² ⪰ 0`,
//! an SOS constraint on the quadratic form `V̂ − e_i²/c_i²` with the linear basis; the
//! conditioning cap is `νI ⪯ P ⪯ κνI`.
//!
//! Two programs are compiled once per synthesis and re-solved with new parameter values:
//! the **K̂ step** ([`KStep`]: `V̂` a parameter polynomial; searches `K̂`, `λ`, the
//! multipliers) and the **V̂ step** ([`VStep`]: `K̂`, `λ`, `σ±` parameter polynomials;
//! searches `V̂`, the box multipliers). Region bounds are parameters in both.
//!
//! Variables that occur in no dynamics equation (for the pendulum `ω_r`) are left out of
//! every polynomial and multiplier.

use super::spec::SynthesisSpec;
use crate::basis::full_basis;
use crate::error::{Result, SosError};
use crate::expr::{Param, Var};
use crate::poly::AffinePolynomial;
use crate::program::{box_polynomial, ParameterPolynomial, SosPolynomial, SosProgram};
use crate::sdp::SosSolver;
use crate::settings::SosSettings;
use crate::solution::SosSolution;
use funnel_core::{ErrorDynamics, Interval, NamedBox, Polynomial, System};
use nalgebra::DMatrix;

/// Variables and dynamics of the SOS programs, shared by both steps.
#[derive(Clone, Debug)]
pub struct Formulation {
    /// Error variables.
    pub evars: Vec<String>,
    /// Variables of `K̂`: errors and the reference variables that occur in the dynamics.
    pub kvars: Vec<String>,
    /// Variables of the main condition: `kvars`, remainders and disturbances that occur.
    pub mvars: Vec<String>,
    /// Reference variables among `kvars` (they get `p`-scaled boxes).
    pub region_vars: Vec<String>,
    /// Remainder and disturbance variables (normalised to `[−1, 1]`).
    pub unit_vars: Vec<String>,
    /// `F_i = f0_i + Σ_j fu_ij u_j`, over `mvars`.
    pub f0: Vec<Polynomial>,
    /// Input coefficients `fu[i][j]`.
    pub fu: Vec<Vec<Polynomial>>,
    /// Input limits.
    pub input_bounds: Vec<Interval>,
    /// Symmetric tracking radii `c_i` (the tightest side of each tracking interval).
    pub tracking_radius: Vec<Option<f64>>,
    /// The error dynamics the formulation was built from.
    pub dynamics: ErrorDynamics,
    /// The LQR quadratic `eᵀPe`, scaled to the tracking box.
    pub lqr_v: Polynomial,
}

fn zero_aware_vars(polys: &[Polynomial], candidates: &[String]) -> Vec<String> {
    candidates
        .iter()
        .filter(|v| polys.iter().any(|p| p.depends_on(v)))
        .cloned()
        .collect()
}

impl Formulation {
    /// Builds the error dynamics over `(hull of R^s at p_max) × E` and splits them.
    pub fn new(system: &System, spec: &SynthesisSpec) -> Result<Formulation> {
        if spec.tracking.iter().all(|t| t.is_none()) {
            return Err(SosError::Malformed(
                "[synthesis].tracking: at least one error needs a tracking bound (it fixes the \
                 scale of the funnel)"
                    .into(),
            ));
        }
        let mut domain = spec.region_at(spec.p_max);
        domain.merge(&spec.tracking_box());
        let dynamics = ErrorDynamics::build(system, &domain, spec.taylor_degree)?;
        let evars = dynamics.error_vars.clone();
        // Normalise remainders and disturbances: z = mid + rad·ẑ, ẑ ∈ [−1, 1] (same name).
        let mut subs: Vec<(String, Polynomial)> = Vec::new();
        let mut unit_candidates = Vec::new();
        let dist_box = system.disturbance_box();
        let mut bounded: Vec<(String, Interval)> =
            dynamics.remainders.iter().map(|w| (w.name.clone(), w.bounds)).collect();
        for (n, iv) in dist_box.iter() {
            bounded.push((n.to_string(), domain.get(n).unwrap_or(iv)));
        }
        for (n, iv) in &bounded {
            let (mid, rad) = (iv.mid(), 0.5 * iv.width());
            let s = if rad > 0.0 {
                unit_candidates.push(n.clone());
                &Polynomial::var(n) * rad + mid
            } else {
                Polynomial::constant(mid)
            };
            subs.push((n.clone(), s));
        }
        let sub_refs: Vec<(&str, Polynomial)> = subs.iter().map(|(n, p)| (n.as_str(), p.clone())).collect();
        let inputs = &dynamics.input_vars;
        let mut f0 = Vec::new();
        let mut fu = Vec::new();
        for (i, f) in dynamics.dynamics.iter().enumerate() {
            let f = f.compose(&sub_refs);
            let mut row0 = Polynomial::zero();
            let mut row = vec![Polynomial::zero(); inputs.len()];
            for (m, q) in f.coefficients_in(inputs) {
                let deg: u32 = m.iter().sum();
                match deg {
                    0 => row0 = q,
                    1 => {
                        let j = m.iter().position(|&a| a == 1).unwrap();
                        row[j] = q;
                    }
                    _ => {
                        return Err(SosError::Malformed(format!(
                            "d/dt {} is not affine in the inputs ({}): the controller \
                             substitution needs control-affine dynamics",
                            evars[i],
                            inputs.join(", ")
                        )))
                    }
                }
            }
            f0.push(row0);
            fu.push(row);
        }
        let all: Vec<Polynomial> = f0.iter().cloned().chain(fu.iter().flatten().cloned()).collect();
        let region_vars = zero_aware_vars(&all, &spec.ref_vars);
        let unit_vars = zero_aware_vars(&all, &unit_candidates);
        let kvars: Vec<String> = evars.iter().chain(&region_vars).cloned().collect();
        let mvars: Vec<String> = kvars.iter().chain(&unit_vars).cloned().collect();
        let tracking_radius: Vec<Option<f64>> =
            spec.tracking.iter().map(|t| t.map(|t| (-t.lo).min(t.hi))).collect();
        let mut f = Formulation {
            evars,
            kvars,
            mvars,
            region_vars,
            unit_vars,
            f0,
            fu,
            input_bounds: system.input_bounds.clone(),
            tracking_radius,
            dynamics,
            lqr_v: Polynomial::zero(),
        };
        f.lqr_v = f.lqr_quadratic(spec)?;
        Ok(f)
    }

    fn nominal_point(&self, spec: &SynthesisSpec, u: &[f64]) -> Vec<(String, f64)> {
        let mut pt: Vec<(String, f64)> = self.evars.iter().map(|e| (e.clone(), 0.0)).collect();
        for (n, v) in spec.ref_vars.iter().zip(&spec.nominal) {
            pt.push((n.clone(), *v));
        }
        for n in &self.unit_vars {
            pt.push((n.clone(), 0.0));
        }
        for (n, v) in self.dynamics.input_vars.iter().zip(u) {
            pt.push((n.clone(), *v));
        }
        pt
    }

    fn eval(p: &Polynomial, pt: &[(String, f64)]) -> Result<f64> {
        let refs: Vec<(&str, f64)> = pt.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        Ok(p.eval_named(&refs)?)
    }

    /// LQR on the linearisation at `e = 0`, `r = r*`, `w = mid`, with the input that keeps
    /// `e = 0` (least squares), Bryson weights; scaled so `{V̂ ≤ 1}` fits the tracking box.
    fn lqr_quadratic(&self, spec: &SynthesisSpec) -> Result<Polynomial> {
        let (n, m) = (self.evars.len(), self.input_bounds.len());
        let pt0 = self.nominal_point(spec, &vec![0.0; m]);
        let mut f0v = nalgebra::DVector::zeros(n);
        let mut b = DMatrix::zeros(n, m);
        for i in 0..n {
            f0v[i] = Self::eval(&self.f0[i], &pt0)?;
            for j in 0..m {
                b[(i, j)] = Self::eval(&self.fu[i][j], &pt0)?;
            }
        }
        let ustar = b.clone().svd(true, true).solve(&(-&f0v), 1e-12).map_err(|e| SosError::Malformed(e.to_string()))?;
        let pt = self.nominal_point(spec, ustar.as_slice());
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n {
            let fi = &self.f0[i]
                + &(0..m).map(|j| &self.fu[i][j] * ustar[j]).fold(Polynomial::zero(), |acc, x| &acc + &x);
            for k in 0..n {
                a[(i, k)] = Self::eval(&fi.derivative(&self.evars[k]), &pt)?;
            }
        }
        let q = DMatrix::from_fn(n, n, |i, k| {
            if i == k {
                self.tracking_radius[i].map_or(1.0, |c| 1.0 / (c * c))
            } else {
                0.0
            }
        });
        let r = DMatrix::from_fn(m, m, |i, k| {
            if i == k {
                let rad = 0.5 * self.input_bounds[i].width();
                1.0 / (rad * rad).max(1e-12)
            } else {
                0.0
            }
        });
        let l = funnel_core::lqr::lqr(&a, &b, &q, &r)?;
        let pinv = l.p.clone().try_inverse().ok_or_else(|| SosError::Malformed("LQR P is singular".into()))?;
        let mut s: f64 = 0.0;
        for i in 0..n {
            if let Some(c) = self.tracking_radius[i] {
                let c = c * (1.0 - 2e-3);
                s = s.max(pinv[(i, i)] / (c * c));
            }
        }
        Ok(self.quadratic(&(l.p * s)))
    }

    /// `eᵀPe` as a polynomial.
    pub fn quadratic(&self, p: &DMatrix<f64>) -> Polynomial {
        let n = self.evars.len();
        let mut terms = Vec::new();
        for i in 0..n {
            for k in i..n {
                let mut ex = vec![0u32; n];
                ex[i] += 1;
                ex[k] += 1;
                let c = if i == k { p[(i, i)] } else { p[(i, k)] + p[(k, i)] };
                terms.push((ex, c));
            }
        }
        Polynomial::from_terms(self.evars.clone(), terms).expect("unique")
    }

    /// `P` of a quadratic form `eᵀPe`.
    pub fn matrix_of(&self, v: &Polynomial) -> DMatrix<f64> {
        let n = self.evars.len();
        DMatrix::from_fn(n, n, |i, k| {
            let mut ex = vec![0u32; n];
            ex[i] += 1;
            ex[k] += 1;
            let c = v.with_vars(&self.evars).map(|q| q.coefficient(&ex)).unwrap_or(0.0);
            if i == k {
                c
            } else {
                0.5 * c
            }
        })
    }

    fn refs(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }

    fn quadratic_support(&self) -> Polynomial {
        let basis = full_basis(self.evars.len(), 2, 2);
        Polynomial::from_terms(self.evars.clone(), basis.iter().map(|m| (m.exponents().to_vec(), 1.0)))
            .expect("unique")
    }

    fn k_support(&self, degree: u32) -> Polynomial {
        let basis = full_basis(self.kvars.len(), 0, degree);
        Polynomial::from_terms(self.kvars.clone(), basis.iter().map(|m| (m.exponents().to_vec(), 1.0)))
            .expect("unique")
    }

    /// `∇_e V̂ · F(K̂)`.
    fn vdot(&self, v: &AffinePolynomial, k: &[AffinePolynomial]) -> Result<AffinePolynomial> {
        let mut out = AffinePolynomial::zero();
        for (i, e) in self.evars.iter().enumerate() {
            let mut fi = AffinePolynomial::from(&self.f0[i]);
            for (j, kj) in k.iter().enumerate() {
                if !self.fu[i][j].is_zero() {
                    fi = &fi + &kj.mul_poly(&self.fu[i][j]);
                }
            }
            out = &out + &v.derivative(e).try_mul(&fi)?;
        }
        Ok(out)
    }
}

/// Region-bound parameters shared by the constraints of one program.
#[derive(Clone, Debug)]
pub struct RegionParams {
    params: Vec<(String, Param, Param)>,
}

impl RegionParams {
    fn new(prog: &mut SosProgram, f: &Formulation) -> Result<Self> {
        let mut params = Vec::new();
        for v in &f.region_vars {
            let lo = prog.new_parameter(&format!("{v}.lo"), -1.0)?;
            let hi = prog.new_parameter(&format!("{v}.hi"), 1.0)?;
            params.push((v.clone(), lo, hi));
        }
        Ok(RegionParams { params })
    }

    /// The box constraints `g_k` for the region and unit variables among `vars`.
    fn boxes(&self, f: &Formulation, vars: &[String]) -> Result<Vec<AffinePolynomial>> {
        let mut g = Vec::new();
        for (v, lo, hi) in &self.params {
            if vars.contains(v) {
                g.push(box_polynomial(v, *lo, *hi)?);
            }
        }
        for v in &f.unit_vars {
            if vars.contains(v) {
                g.push(box_polynomial(v, -1.0, 1.0)?);
            }
        }
        Ok(g)
    }

    /// Sets the bounds to `R^s_p`.
    pub fn set(&self, solver: &mut SosSolver, region: &NamedBox) -> Result<()> {
        for (v, lo, hi) in &self.params {
            let iv = region
                .get(v)
                .ok_or_else(|| SosError::Malformed(format!("region has no bound for `{v}`")))?;
            solver.set_parameter(*lo, iv.lo)?;
            solver.set_parameter(*hi, iv.hi)?;
        }
        Ok(())
    }
}

/// Adds `p − Σ μ_k g_k` SOS with SOS multipliers of `degree` in `vars`.
fn add_with_boxes(
    prog: &mut SosProgram,
    name: &str,
    p: AffinePolynomial,
    g: &[AffinePolynomial],
    vars: &[String],
    degree: u32,
) -> Result<()> {
    let mut rest = p;
    for (k, gk) in g.iter().enumerate() {
        let mu = prog.new_sos_polynomial(&Formulation::refs(vars), degree)?;
        let _ = k;
        rest = &rest - &mu.polynomial().try_mul(gk)?;
    }
    prog.add_sos_named(name, &rest)?;
    Ok(())
}

fn gamma_vars(prog: &mut SosProgram) -> Result<(Var, Param)> {
    let gamma = prog.new_variable("gamma");
    let floor = prog.new_parameter("gamma_floor", -1e3)?;
    prog.add_le(floor, gamma)?;
    prog.minimize(gamma)?;
    Ok((gamma, floor))
}

#[allow(clippy::too_many_arguments)]
fn input_constraints(
    prog: &mut SosProgram,
    f: &Formulation,
    spec: &SynthesisSpec,
    rp: &RegionParams,
    gamma: Var,
    v: &AffinePolynomial,
    k: &[AffinePolynomial],
    sigma: &[AffinePolynomial],
) -> Result<()> {
    let g = rp.boxes(f, &f.kvars)?;
    let one_minus_v = &AffinePolynomial::from(1.0) - v;
    for (j, kj) in k.iter().enumerate() {
        let b = f.input_bounds[j];
        let rho = 0.5 * b.width();
        let up = &(&AffinePolynomial::from(b.hi) + &(AffinePolynomial::from(gamma) * rho)) - kj;
        let up = &up - &sigma[2 * j].try_mul(&one_minus_v)?;
        add_with_boxes(prog, &format!("input {j} upper"), up, &g, &f.kvars, spec.degree_multiplier)?;
        let lo = &(kj - &AffinePolynomial::from(b.lo)) + &(AffinePolynomial::from(gamma) * rho);
        let lo = &lo - &sigma[2 * j + 1].try_mul(&one_minus_v)?;
        add_with_boxes(prog, &format!("input {j} lower"), lo, &g, &f.kvars, spec.degree_multiplier)?;
    }
    Ok(())
}

/// The K̂ step: `V̂` fixed, search `K̂`, `λ`, `σ±` and the box multipliers; minimise `γ`.
pub struct KStep {
    /// The compiled program.
    pub solver: SosSolver,
    v: ParameterPolynomial,
    k: Vec<AffinePolynomial>,
    lambda: AffinePolynomial,
    sigma: Vec<SosPolynomial>,
    gamma: Var,
    floor: Param,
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
        let region = RegionParams::new(&mut prog, f)?;
        let v = prog.new_parameter_polynomial_from("V", &f.quadratic_support())?;
        let vp = v.polynomial();
        let kv = Formulation::refs(&f.kvars);
        let mut k = Vec::new();
        for _ in &f.input_bounds {
            k.push(prog.new_free_polynomial(&kv, spec.degree_k)?);
        }
        let lambda = prog.new_free_polynomial(&Formulation::refs(&f.mvars), spec.degree_lambda)?;
        let (gamma, floor) = gamma_vars(&mut prog)?;
        let vdot = f.vdot(&vp, &k)?;
        let main = &(&AffinePolynomial::from(gamma) - &vdot) - &lambda.try_mul(&(&vp - &AffinePolynomial::from(1.0)))?;
        let g = region.boxes(f, &f.mvars)?;
        add_with_boxes(&mut prog, "decrease", main, &g, &f.mvars, spec.degree_multiplier)?;
        let mut sigma = Vec::new();
        for _ in 0..2 * f.input_bounds.len() {
            sigma.push(prog.new_sos_polynomial(&kv, 2)?);
        }
        let sp: Vec<AffinePolynomial> = sigma.iter().map(|s| s.polynomial().clone()).collect();
        input_constraints(&mut prog, f, spec, &region, gamma, &vp, &k, &sp)?;
        let solver = SosSolver::new(&prog, settings.clone())?;
        Ok(KStep { solver, v, k, lambda, sigma, gamma, floor, region })
    }

    /// Sets `V̂`, the region and the `γ` floor for the next solve.
    pub fn set(&mut self, v: &Polynomial, region: &NamedBox, gamma_floor: f64) -> Result<()> {
        self.solver.set_parameter_polynomial(&self.v, v)?;
        self.region.set(&mut self.solver, region)?;
        self.solver.set_parameter(self.floor, gamma_floor)
    }

    /// Solves.
    pub fn solve(&self) -> Result<(SosSolution, KStepResult)> {
        let sol = self.solver.solve()?;
        let r = KStepResult {
            gamma: sol.value(self.gamma),
            k: self.k.iter().map(|k| sol.polynomial(k)).collect(),
            lambda: sol.polynomial(&self.lambda),
            sigma: self.sigma.iter().map(|s| sol.polynomial(s.polynomial())).collect(),
        };
        Ok((sol, r))
    }
}

/// The V̂ step: `K̂`, `λ`, `σ±` fixed; search `V̂ = eᵀPe` and the box multipliers under the
/// tracking LMIs and the conditioning cap; minimise `γ`.
pub struct VStep {
    /// The compiled program.
    pub solver: SosSolver,
    v: AffinePolynomial,
    k: Vec<ParameterPolynomial>,
    lambda: ParameterPolynomial,
    sigma: Vec<ParameterPolynomial>,
    gamma: Var,
    floor: Param,
    region: RegionParams,
}

impl VStep {
    /// Builds and compiles the V̂-step program.
    pub fn new(f: &Formulation, spec: &SynthesisSpec, settings: &SosSettings) -> Result<VStep> {
        let mut prog = SosProgram::new();
        let region = RegionParams::new(&mut prog, f)?;
        let ev = Formulation::refs(&f.evars);
        let quad = full_basis(f.evars.len(), 2, 2);
        let lin = full_basis(f.evars.len(), 1, 1);
        let v = prog.new_free_polynomial_with_basis(&ev, &quad)?;
        let ksup = f.k_support(spec.degree_k);
        let mut k = Vec::new();
        for j in 0..f.input_bounds.len() {
            k.push(prog.new_parameter_polynomial_from(&format!("K{j}"), &ksup)?);
        }
        let kp: Vec<AffinePolynomial> = k.iter().map(|k| k.polynomial()).collect();
        let lsup = Polynomial::from_terms(
            f.mvars.clone(),
            full_basis(f.mvars.len(), 0, spec.degree_lambda).iter().map(|m| (m.exponents().to_vec(), 1.0)),
        )?;
        let lambda = prog.new_parameter_polynomial_from("lambda", &lsup)?;
        let ssup = Polynomial::from_terms(
            f.kvars.clone(),
            full_basis(f.kvars.len(), 0, 2).iter().map(|m| (m.exponents().to_vec(), 1.0)),
        )?;
        let mut sigma = Vec::new();
        for j in 0..2 * f.input_bounds.len() {
            sigma.push(prog.new_parameter_polynomial_from(&format!("sigma{j}"), &ssup)?);
        }
        let (gamma, floor) = gamma_vars(&mut prog)?;
        let vdot = f.vdot(&v, &kp)?;
        let main = &(&AffinePolynomial::from(gamma) - &vdot)
            - &lambda.polynomial().try_mul(&(&v - &AffinePolynomial::from(1.0)))?;
        let g = region.boxes(f, &f.mvars)?;
        add_with_boxes(&mut prog, "decrease", main, &g, &f.mvars, spec.degree_multiplier)?;
        let sp: Vec<AffinePolynomial> = sigma.iter().map(|s| s.polynomial()).collect();
        input_constraints(&mut prog, f, spec, &region, gamma, &v, &kp, &sp)?;
        // Tracking containment P − E_ii/c_i² ⪰ 0 (with a 0.1 % back-off, checked exactly later).
        for (i, c) in f.tracking_radius.iter().enumerate() {
            if let Some(c) = c {
                let c = c * (1.0 - 1e-3);
                let ei = Polynomial::var(&f.evars[i]);
                let q = &v - &AffinePolynomial::from(&(&(&ei * &ei) * (1.0 / (c * c))));
                prog.add_sos_with_basis(&format!("tracking {}", f.evars[i]), &q, &ev, &lin)?;
            }
        }
        // Conditioning: νI ⪯ P ⪯ κνI.
        let nu = prog.new_variable("nu");
        let n2 = f.evars.iter().fold(Polynomial::zero(), |acc, e| &acc + &(&Polynomial::var(e) * &Polynomial::var(e)));
        let lower = &v - &(AffinePolynomial::from(nu).mul_poly(&n2));
        prog.add_sos_with_basis("P >= nu I", &lower, &ev, &lin)?;
        let upper = &(AffinePolynomial::from(nu).mul_poly(&n2) * spec.max_condition) - &v;
        prog.add_sos_with_basis("P <= kappa nu I", &upper, &ev, &lin)?;
        let solver = SosSolver::new(&prog, settings.clone())?;
        Ok(VStep { solver, v, k, lambda, sigma, gamma, floor, region })
    }

    /// Sets `K̂`, `λ`, `σ±` (from a K̂ step), the region and the `γ` floor.
    pub fn set(&mut self, kr: &KStepResult, region: &NamedBox, gamma_floor: f64) -> Result<()> {
        for (pp, q) in self.k.iter().zip(&kr.k) {
            self.solver.set_parameter_polynomial(pp, q)?;
        }
        self.solver.set_parameter_polynomial(&self.lambda, &kr.lambda)?;
        for (pp, q) in self.sigma.iter().zip(&kr.sigma) {
            self.solver.set_parameter_polynomial(pp, q)?;
        }
        self.region.set(&mut self.solver, region)?;
        self.solver.set_parameter(self.floor, gamma_floor)
    }

    /// Solves; returns `(γ, V̂)`.
    pub fn solve(&self) -> Result<(SosSolution, f64, Polynomial)> {
        let sol = self.solver.solve()?;
        let g = sol.value(self.gamma);
        let v = sol.polynomial(&self.v);
        Ok((sol, g, v))
    }
}
