//! The SOS formulation of the funnel-generator conditions for a region scale `p` (the decrease
//! of `V̂` on its level set, the input limits, the tracking box; docs/GUIDE.md §3).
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
//! **A quartic `V̂`** (`degree_v = 4`: terms of degree 2 to 4 in `e`, no horizon, no `x_r`):
//! `{V̂ ≤ 1} ⊂ {|e_i| ≤ c_i}` becomes `V̂ − e_i²/c_i²` SOS over the monomials of degree 1 and 2
//! (sufficient: then `V̂ ≥ e_i²/c_i²` everywhere); the cap becomes `V̂ − ν|e|²` SOS and
//! `κν|e|² − eᵀPe` SOS on the quadratic part `eᵀPe`; and the quartic part is held above
//! `ν·μ|e|⁴` ([`QUARTIC_FLOOR`]) so that the input-limit conditions, whose leading part is
//! `σ·(quartic part)`, can have strictly positive definite Grams.
//!
//! Two programs are compiled once per synthesis and re-solved with new parameter values:
//! the **K̂ step** ([`KStep`]: `V̂` a parameter polynomial; searches `K̂`, `λ`, the
//! multipliers) and the **V̂ step** ([`VStep`]: `K̂`, `λ`, `σ±` parameter polynomials;
//! searches `V̂`, the box multipliers). Region bounds are parameters in both.
//!
//! Variables that occur in no dynamics equation (for the pendulum `ω_r`) are left out of
//! every polynomial and multiplier.
//!
//! **Time-varying generators** (a horizon `T`): only `V̂ = eᵀ(P₀ + tP₁)e` depends on `t`, and
//! `∂V̂/∂t = eᵀP₁e` joins `V̂̇`. `K̂`, `λ` and every multiplier are independent of `t`, and an
//! affine time-varying region bound enters as `(z − lo(t))(H − z) ≥ 0`, `(z − L)(hi(t) − z) ≥ 0`
//! ([`RegionParams`]). Every condition is then affine in `t`, so it holds for all
//! `t ∈ [0, T]` iff it holds at `t = 0` and `t = T`: each condition becomes two SOS
//! constraints without `t` (exact, and no Gram basis contains `t`).

pub use super::lumping::LumpedBall;
use super::lumping::{lump, Lumping};
use super::spec::SynthesisSpec;
pub use super::symmetry::Symmetry;
use super::symmetry::{detect_symmetry, extend_to_rates};
use crate::error::{Result, SynthError};
use funnel_core::{ErrorDynamics, Interval, Polynomial, System, TimePolynomial};
use funnel_sos::basis::full_basis;
use funnel_sos::expr::{Param, Var};
use funnel_sos::poly::AffinePolynomial;
use funnel_sos::program::{box_polynomial, MarginScope, ParameterPolynomial, SosProgram};
use funnel_sos::sdp::SosSolver;
use funnel_sos::settings::SosSettings;
use funnel_sos::solution::SosSolution;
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
    /// Per input, the reference input added to the feedback (`K̂_j = u_r,j + feedback`), or
    /// `None` (the searched polynomial is the total input).
    pub feedforward: Vec<Option<String>>,
    /// Variables of the input-limit conditions: `kvars` and the feed-forward reference inputs.
    pub ivars: Vec<String>,
    /// A sign symmetry of the dynamics: the variables it flips (among `mvars`), and per input
    /// whether the input flips. `None` when there is none (or `symmetry = false`).
    pub symmetry: Option<Symmetry>,
    /// Remainders replaced by one jointly bounded variable per equation (name, bounds, what).
    pub lumped: Vec<(String, Interval, String)>,
    /// The joint bound of the lumped remainders, when it is tighter than their boxes.
    pub lumped_ball: Option<LumpedBall>,
    /// What the formulation chose for keys the spec left out, each with why
    /// (see [`super::defaults`]).
    pub choices: Vec<String>,
    /// The horizon `T` of a time-varying generator (`t` is then a variable of `V̂` only; every
    /// condition is imposed at `t = 0` and `t = T`).
    pub horizon: Option<f64>,
    /// Variables of `V̂`: the errors, `t` with a horizon (`V̂ = eᵀ(P₀ + tP₁)e`), and the
    /// reference states of [`Self::vref_vars`] (`V̂ = eᵀP(x_r)e`).
    pub vvars: Vec<String>,
    /// The restricted reference states `P(x_r)` depends on (`degree_v_ref > 0`): those among
    /// [`Self::region_vars`]. Empty otherwise.
    pub vref_vars: Vec<String>,
    /// `ẋ_r` of each of [`Self::vref_vars`] (the reference model), for `∂V̂/∂x_r · ẋ_r` in `V̂̇`.
    pub vref_rates: Vec<Polynomial>,
    /// Reference variables of `V̂` or of [`Self::vref_rates`] that `K̂` does not have (for the
    /// pendulum `ω_r`, as `θ̇_r = ω_r`, or as `V̂` depends on it by `v_ref_states`): variables of
    /// the decrease condition, with their region boxes, but not of `K̂`.
    pub rate_vars: Vec<String>,
    /// The degree of `P(x_r)` in [`Self::vref_vars`].
    pub degree_v_ref: u32,
    /// The degree of `V̂` in the errors: 2 (`V̂ = eᵀPe`) or 4 (terms of degree 2 to 4 in `e`).
    pub degree_v: u32,
}

/// The time variable of time-varying generators.
pub(crate) const TIME: &str = "t";

/// The cap on the Gram margin of the certificate solve. Gram entries are of order one (the
/// conditions are scaled to the unit box and `β = 1`); the cap only keeps the program bounded.
pub(super) const MARGIN_CAP: f64 = 1.0;

fn zero_aware_vars(polys: &[Polynomial], candidates: &[String]) -> Vec<String> {
    candidates.iter().filter(|v| polys.iter().any(|p| p.depends_on(v))).cloned().collect()
}

/// What `V̂ = eᵀP(x_r)e` depends on (`degree_v_ref > 0`): the spec's `v_ref_states`, else the
/// restricted reference states among `region_vars`; their rates `ẋ_r` from the reference model;
/// and the reference variables of `V̂` and of those rates that are not already variables of `K̂`
/// (for the pendulum with `v_ref_states = ["theta_r", "omega_r"]`, `ω_r`: V̂ depends on it and
/// `θ̇_r = ω_r`).
fn reference_dependence(
    system: &System,
    spec: &SynthesisSpec,
    dynamics: &ErrorDynamics,
    region_vars: &[String],
    kvars: &[String],
) -> Result<(Vec<String>, Vec<Polynomial>, Vec<String>)> {
    if spec.degree_v_ref == 0 {
        return Ok((Vec::new(), Vec::new(), Vec::new()));
    }
    let states = &system.reference.states;
    let vref: Vec<String> = match &spec.v_ref_states {
        Some(given) => given.clone(),
        None => region_vars.iter().filter(|v| states.contains(v)).cloned().collect(),
    };
    if vref.is_empty() {
        return Err(SynthError::Spec(
            "[synthesis].degree_v_ref: no bounded reference state occurs in the error dynamics, so \
             V̂ has nothing to depend on (use 0)"
                .into(),
        ));
    }
    let mut rates = Vec::new();
    let mut rate_vars: Vec<String> = vref.iter().filter(|x| !kvars.contains(x)).cloned().collect();
    for x in &vref {
        let i = states.iter().position(|s| s == x).expect("a reference state");
        let Some(r) = dynamics.reference_dynamics.get(i).cloned().flatten() else {
            return Err(SynthError::Spec(format!(
                "[synthesis].degree_v_ref: the reference dynamics of `{x}` are not polynomial, so \
                 ∂V̂/∂{x} · d{x}/dt cannot enter the decrease condition"
            )));
        };
        for y in r.used_vars() {
            if !kvars.iter().any(|k| k == y) && !rate_vars.iter().any(|k| k == y) {
                rate_vars.push(y.to_string());
            }
        }
        rates.push(r);
    }
    Ok((vref, rates, rate_vars))
}

impl Formulation {
    /// Builds the error dynamics over `(hull of R^s at p_max) × E` and splits them.
    pub fn new(system: &System, spec: &SynthesisSpec) -> Result<Formulation> {
        if spec.tracking.iter().all(|t| t.is_none()) {
            return Err(SynthError::Spec(
                "[synthesis].tracking: at least one error needs a tracking bound (it fixes the \
                 scale of the funnel)"
                    .into(),
            ));
        }
        let mut domain = spec.region_at(spec.p_max);
        domain.merge(&spec.tracking_box());
        let dynamics = ErrorDynamics::build(system, &domain, spec.taylor_degree)?;
        let evars = dynamics.error_vars.clone();
        let Lumping { eqs, lumped, ball: lumped_ball, choices } = lump(system, spec, &dynamics)?;
        let mut bounded: Vec<(String, Interval)> = lumped.iter().map(|(n, b, _)| (n.clone(), *b)).collect();
        let mut used_rems: Vec<String> = Vec::new();
        for w in &dynamics.remainders {
            if eqs.iter().any(|f| f.depends_on(&w.name)) {
                used_rems.push(w.name.clone());
            }
        }
        // Normalise remainders and disturbances: z = mid + rad·ẑ, ẑ ∈ [−1, 1] (same name).
        let mut subs: Vec<(String, Polynomial)> = Vec::new();
        let mut unit_candidates = Vec::new();
        let dist_box = system.disturbance_box();
        for w in &dynamics.remainders {
            if used_rems.contains(&w.name) {
                bounded.push((w.name.clone(), w.bounds));
            }
        }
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
        for (i, f) in eqs.iter().enumerate() {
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
                        return Err(SynthError::Spec(format!(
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
        let feedforward: Vec<Option<String>> = if spec.feedforward {
            system.reference.inputs.iter().map(|u| Some(u.clone())).collect()
        } else {
            vec![None; inputs.len()]
        };
        // With feed-forward, F = f0 + Σ fu (u_r + K̂_fb): fold fu·u_r into f0.
        for (i, row) in fu.iter().enumerate() {
            for (j, q) in row.iter().enumerate() {
                if let Some(ur) = &feedforward[j] {
                    f0[i] = (&f0[i] + &(q * &Polynomial::var(ur))).prune(0.0);
                }
            }
        }
        let all: Vec<Polynomial> = f0.iter().cloned().chain(fu.iter().flatten().cloned()).collect();
        let region_vars = zero_aware_vars(&all, &spec.ref_vars);
        let region_box = spec.region_at(spec.p_max);
        if let Some(x) = region_vars.iter().find(|v| region_box.get(v).is_none()) {
            return Err(SynthError::Spec(format!(
                "[synthesis].region_max: reference state `{x}` occurs in the error dynamics but has no bound"
            )));
        }
        let unit_vars = zero_aware_vars(&all, &unit_candidates);
        let kvars: Vec<String> = evars.iter().chain(&region_vars).cloned().collect();
        let mut vvars = evars.clone();
        // With a horizon only V̂ depends on t: K̂, λ and every multiplier do not, so that every
        // condition is affine in t (see `add_with_boxes`).
        if spec.horizon.is_some() {
            vvars.push(TIME.to_string());
        }
        let (vref_vars, vref_rates, rate_vars) = reference_dependence(system, spec, &dynamics, &region_vars, &kvars)?;
        if let Some(x) = rate_vars.iter().find(|v| region_box.get(v).is_none()) {
            return Err(SynthError::Spec(format!(
                "[synthesis].degree_v_ref: V̂ depends on the reference, so its rate needs `{x}` bounded, \
                 but region_max has no bound for it"
            )));
        }
        vvars.extend(vref_vars.iter().cloned());
        let mvars: Vec<String> = kvars.iter().chain(&rate_vars).chain(&unit_vars).cloned().collect();
        let mut ivars = kvars.clone();
        // V̂ is in the input-limit conditions too (σ(1 − V̂)): its reference states join them,
        // with their boxes.
        for u in feedforward.iter().flatten().chain(vref_vars.iter()) {
            if !ivars.contains(u) {
                ivars.push(u.clone());
            }
        }
        let symmetry = if spec.symmetry {
            detect_symmetry(&f0, &fu, &evars, &region_vars, &unit_vars, &system.input_bounds, spec)
                .and_then(|s| extend_to_rates(s, &vref_vars, &vref_rates, &rate_vars, spec))
        } else {
            None
        };
        let tracking_radius: Vec<Option<f64>> = spec.tracking.iter().map(|t| t.map(|t| (-t.lo).min(t.hi))).collect();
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
            feedforward,
            ivars,
            symmetry,
            lumped,
            lumped_ball,
            choices,
            horizon: spec.horizon,
            vvars,
            vref_vars,
            vref_rates,
            rate_vars,
            degree_v_ref: spec.degree_v_ref,
            degree_v: spec.degree_v,
        };
        f.lqr_v = f.symmetrize(&f.lqr_quadratic(spec)?).with_vars(&f.vvars)?;
        Ok(f)
    }

    /// Drops the terms of `q` that are odd under the symmetry (an invariant polynomial is
    /// its own average with its mirror image).
    pub fn symmetrize(&self, q: &Polynomial) -> Polynomial {
        match &self.symmetry {
            None => q.clone(),
            Some(s) => {
                let vars = q.vars().to_vec();
                let terms = q
                    .terms()
                    .filter(|(m, _)| !s.is_odd(&vars, m.exponents()))
                    .map(|(m, c)| (m.exponents().to_vec(), c));
                Polynomial::from_terms(vars.clone(), terms).expect("same variables")
            }
        }
    }

    /// `basis` restricted to monomials of the given parity (`odd`) over `vars` (all of it
    /// without a symmetry).
    fn with_parity(&self, vars: &[String], basis: Vec<funnel_core::Monomial>, odd: bool) -> Vec<funnel_core::Monomial> {
        match &self.symmetry {
            None => basis,
            Some(s) => basis.into_iter().filter(|m| s.is_odd(vars, m.exponents()) == odd).collect(),
        }
    }

    /// Gram blocks for `basis` over `vars`: the parity classes under the symmetry, or one block.
    fn blocks(&self, vars: &[String], basis: Vec<funnel_core::Monomial>) -> Vec<Vec<funnel_core::Monomial>> {
        match &self.symmetry {
            None => vec![basis],
            Some(s) => funnel_sos::basis::parity_blocks(&basis, &s.flags(vars)),
        }
    }

    /// `max_i deg F_i` of the closed-loop error dynamics `F = f₀ + f_u·K̂` with `K̂` of degree
    /// `degree_k` (feed-forward folded into `f₀`): `V̂̇ = ∇_e V̂ · F` has degree
    /// `deg V̂ − 1 + max_i deg F_i`.
    pub fn closed_loop_degree(&self, degree_k: u32) -> u32 {
        let mut deg = 0;
        for (f0, fu) in self.f0.iter().zip(&self.fu) {
            deg = deg.max(f0.degree());
            for q in fu.iter().filter(|q| !q.is_zero()) {
                deg = deg.max(q.degree() + degree_k);
            }
        }
        deg
    }

    /// The total inputs `u_r,j + feedback_j` (feedback alone without feed-forward).
    pub fn total_k(&self, feedback: &[Polynomial]) -> Vec<Polynomial> {
        feedback
            .iter()
            .zip(&self.feedforward)
            .map(|(k, ff)| match ff {
                Some(u) => k + &Polynomial::var(u),
                None => k.clone(),
            })
            .collect()
    }

    fn nominal_point(&self, spec: &SynthesisSpec, u: &[f64]) -> Vec<(String, f64)> {
        let mut pt: Vec<(String, f64)> = self.evars.iter().map(|e| (e.clone(), 0.0)).collect();
        // With a horizon, the nominal reference at mid-horizon: at an end it may stand still
        // (an accelerating task starts at v_r = 0, where the steering is not stabilisable).
        let t_mid = 0.5 * self.horizon.unwrap_or(0.0);
        for (n, v) in spec.ref_vars.iter().zip(&spec.nominal_t) {
            pt.push((n.clone(), v.eval(t_mid)));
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

    /// LQR on the linearisation at `e = 0`, `r = r*` (at `T/2` with a horizon), `w = mid`, with the input that keeps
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
        let ustar = b.clone().svd(true, true).solve(&(-&f0v), 1e-12).map_err(|e| SynthError::Spec(e.to_string()))?;
        let pt = self.nominal_point(spec, ustar.as_slice());
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n {
            let fi =
                &self.f0[i] + &(0..m).map(|j| &self.fu[i][j] * ustar[j]).fold(Polynomial::zero(), |acc, x| &acc + &x);
            for k in 0..n {
                a[(i, k)] = Self::eval(&fi.derivative(&self.evars[k]), &pt)?;
            }
        }
        let q =
            DMatrix::from_fn(
                n,
                n,
                |i, k| {
                    if i == k {
                        self.tracking_radius[i].map_or(1.0, |c| 1.0 / (c * c))
                    } else {
                        0.0
                    }
                },
            );
        let r = DMatrix::from_fn(m, m, |i, k| {
            if i == k {
                let rad = 0.5 * self.input_bounds[i].width();
                1.0 / (rad * rad).max(1e-12)
            } else {
                0.0
            }
        });
        let modes = funnel_core::lqr::unstabilisable_modes(&a, &b, 1e-9);
        if !modes.is_empty() {
            return Err(SynthError::Spec(self.unstabilisable_message(spec, &modes)));
        }
        let l = funnel_core::lqr::lqr(&a, &b, &q, &r)?;
        let pinv = l.p.clone().try_inverse().ok_or_else(|| SynthError::Spec("LQR P is singular".into()))?;
        let mut s: f64 = 0.0;
        for i in 0..n {
            if let Some(c) = self.tracking_radius[i] {
                let c = c * (1.0 - 2e-3);
                s = s.max(pinv[(i, i)] / (c * c));
            }
        }
        Ok(self.quadratic(&(l.p * s)))
    }

    /// Why the LQR start does not exist, in the spec's terms: which errors the inputs cannot
    /// steer at the nominal reference, and what to change.
    fn unstabilisable_message(&self, spec: &SynthesisSpec, modes: &[funnel_core::lqr::UncontrollableMode]) -> String {
        let t_mid = 0.5 * self.horizon.unwrap_or(0.0);
        let nominal: Vec<String> = spec
            .ref_vars
            .iter()
            .zip(&spec.nominal_t)
            .map(|(n, v)| format!("{n} = {}", super::spec::show(v.eval(t_mid))))
            .collect();
        let mut named: Vec<String> = Vec::new();
        for m in modes {
            let mut parts: Vec<(f64, &str)> = m
                .direction
                .iter()
                .zip(&self.evars)
                .filter(|(w, _)| w.abs() >= 0.3)
                .map(|(w, e)| (w.abs(), e.as_str()))
                .collect();
            parts.sort_by(|a, b| b.0.total_cmp(&a.0));
            let what = parts.iter().map(|(_, e)| format!("`{e}`")).collect::<Vec<_>>().join(" with ");
            let growth = if m.growth.abs() <= 1e-9 {
                "does not decay".to_string()
            } else {
                format!("grows at rate {:.3}", m.growth)
            };
            let line = format!("{what} ({growth})");
            if !named.contains(&line) {
                named.push(line);
            }
        }
        format!(
            "the linearisation of the error dynamics at the nominal reference ({}) is not stabilisable: no input moves {}, so no feedback starts the synthesis. \
             Check that the nominal reference can be tracked there (a vehicle whose reference stands still cannot steer: give [synthesis].nominal a speed inside region_max), \
             that every state's dynamics reach an input, and, for a vehicle, the frame the synthesis prints (position, heading and its convention decide e_along and e_cross; declare them in [reference.frame] if they were recognised wrongly)",
            nominal.join(", "),
            named.join("; ")
        )
    }

    /// A quadratic `V̂ = eᵀPe` made a candidate of the shape search for a quartic `V̂`
    /// (`degree_v = 4`): `V̂ + μ·λ_min(P)·|e|⁴`, whose quartic part meets the V̂ step's floor
    /// `ν·μ|e|⁴` with `ν = λ_min(P)`, so the V̂ step after its K̂ step can keep it. From the
    /// quadratic candidate itself the K̂ step's multipliers fit a funnel the floor excludes,
    /// and the V̂ step was measured infeasible (the pendulum with θ_r ≤ 0.9). The LQR start is
    /// left quadratic: floored, it stalled the quadratic drift at 0.641 instead of 0.691. Any
    /// other `V̂` is returned as it is.
    pub fn with_quartic_floor(&self, v: &Polynomial) -> Polynomial {
        if self.degree_v != 4 || v.degree() > 2 {
            return v.clone();
        }
        let lmin = self.matrix_of(v).symmetric_eigenvalues().min();
        if lmin.is_nan() || lmin <= 0.0 {
            return v.clone();
        }
        let n2 = self.squared_error_norm();
        let floor = &(&n2 * &n2) * (lmin * self.quartic_floor_scale());
        (v + &floor).with_vars(&self.vvars).unwrap_or_else(|_| v.clone())
    }

    /// `|e|² = Σ e_i²`.
    pub(super) fn squared_error_norm(&self) -> Polynomial {
        self.evars.iter().fold(Polynomial::zero(), |acc, e| &acc + &(&Polynomial::var(e) * &Polynomial::var(e)))
    }

    /// The Gram basis of a condition over the errors alone of degree `degree` (2 or 4): the
    /// monomials of degree 1 to `degree/2` in `e` (a quadratic form needs the linear ones only).
    pub(super) fn error_sos_basis(&self, degree: u32) -> Vec<funnel_core::Monomial> {
        full_basis(self.evars.len(), 1, degree.div_ceil(2))
    }

    /// `μ = QUARTIC_FLOOR/Σc_i²` of the quartic floor `ν·μ|e|⁴`.
    pub(super) fn quartic_floor_scale(&self) -> f64 {
        let c2: f64 = self.tracking_radius.iter().flatten().map(|c| c * c).sum();
        QUARTIC_FLOOR / c2
    }

    /// `eᵀPe` as a polynomial.
    pub fn quadratic(&self, p: &DMatrix<f64>) -> Polynomial {
        Polynomial::quadratic_form(&self.evars, p).expect("P is square of the errors' number")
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

    pub(super) fn refs(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }

    /// Monomials of `V̂` over [`Self::vvars`]: `e_i e_j` (and every monomial of degree 3 and 4
    /// in `e` with `degree_v = 4`), `t e_i e_j` with a horizon, and `e_i e_j m(x_r)` for the
    /// monomials `m` of degree up to `degree_v_ref` in [`Self::vref_vars`]; those odd under the
    /// symmetry are left out.
    fn v_basis(&self) -> Vec<funnel_core::Monomial> {
        let n = self.evars.len();
        let with_t = usize::from(self.horizon.is_some());
        let refs = full_basis(self.vref_vars.len(), 0, self.degree_v_ref);
        let mut out = Vec::new();
        for m in &full_basis(n, 2, self.degree_v) {
            for t in 0..=with_t {
                for r in &refs {
                    let mut e = m.exponents().to_vec();
                    if with_t == 1 {
                        e.push(t as u32);
                    }
                    e.extend_from_slice(r.exponents());
                    out.push(funnel_core::Monomial::new(e));
                }
            }
        }
        self.with_parity(&self.vvars, out, false)
    }

    /// `V̂` at the reference state `xr` (named values of [`Self::vref_vars`]; itself when `V̂`
    /// does not depend on the reference).
    pub fn v_at_reference(&self, v: &Polynomial, xr: &[(String, f64)]) -> Polynomial {
        let mut out = v.clone();
        for (x, val) in xr {
            out = out.substitute(x, &Polynomial::constant(*val));
        }
        if xr.is_empty() {
            out
        } else {
            let rest: Vec<&String> = self.vvars.iter().filter(|x| !xr.iter().any(|(n, _)| n == *x)).collect();
            out.with_vars(&rest).unwrap_or(out)
        }
    }

    /// `V̂` at time `t` (itself without a horizon).
    pub fn v_at(&self, v: &Polynomial, t: f64) -> Polynomial {
        if self.horizon.is_some() {
            v.substitute(TIME, &Polynomial::constant(t)).with_vars(&self.evars).unwrap_or_else(|_| v.clone())
        } else {
            v.clone()
        }
    }

    /// The times at which conditions affine in `t` are imposed and checked: `0` and `T`.
    pub fn check_times(&self) -> Vec<f64> {
        match self.horizon {
            Some(t) => vec![0.0, t],
            None => vec![0.0],
        }
    }

    fn k_basis(&self, degree: u32, j: usize) -> Vec<funnel_core::Monomial> {
        let odd = self.symmetry.as_ref().is_some_and(|s| s.input_odd[j]);
        self.with_parity(&self.kvars, full_basis(self.kvars.len(), 0, degree), odd)
    }

    fn lambda_basis(&self, degree: u32) -> Vec<funnel_core::Monomial> {
        self.with_parity(&self.mvars, full_basis(self.mvars.len(), 0, degree), false)
    }

    /// Support of the input-limit multipliers `σ±`.
    fn sigma_basis(&self, degree: u32) -> Vec<funnel_core::Monomial> {
        full_basis(self.ivars.len(), 0, degree)
    }

    fn v_support(&self) -> Polynomial {
        let basis = self.v_basis();
        Polynomial::from_terms(self.vvars.clone(), basis.iter().map(|m| (m.exponents().to_vec(), 1.0))).expect("unique")
    }

    fn k_support(&self, degree: u32, j: usize) -> Polynomial {
        let basis = self.k_basis(degree, j);
        Polynomial::from_terms(self.kvars.clone(), basis.iter().map(|m| (m.exponents().to_vec(), 1.0))).expect("unique")
    }

    /// `V̂̇ = ∇_e V̂ · F(K̂) + ∂V̂/∂t + ∇_{x_r} V̂ · ẋ_r`.
    pub(super) fn vdot(&self, v: &AffinePolynomial, k: &[AffinePolynomial]) -> Result<AffinePolynomial> {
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
        if self.horizon.is_some() {
            out = &out + &v.derivative(TIME);
        }
        for (x, rate) in self.vref_vars.iter().zip(&self.vref_rates) {
            out = &out + &v.derivative(x).mul_poly(rate);
        }
        Ok(out)
    }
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

/// The floor of a quartic `V̂`'s quartic part, relative to `ν/Σc_i²` (see the V̂ step): at the
/// tracking box's corner it is this fraction of the quadratic floor `ν|e|²`.
pub const QUARTIC_FLOOR: f64 = 1e-2;

/// Region-bound parameters shared by the constraints of one program.
///
/// A bound that varies with time must be affine, `lo(t) = lo₀ + lo₁t`. Its box is then
/// imposed as the two products `(z − lo(t))(H − z) ≥ 0` and `(z − L)(hi(t) − z) ≥ 0`, with
/// `L = min_{[0,T]} lo`, `H = max_{[0,T]} hi` (parameters as well): both are valid on the
/// region and affine in `t`, where the product `(z − lo(t))(hi(t) − z)` would be quadratic.
#[derive(Clone, Debug)]
pub struct RegionParams {
    /// Per variable: the parameters of the coefficients of `lo(t)` and `hi(t)`.
    params: Vec<(String, Vec<Param>, Vec<Param>)>,
    /// Per time-varying variable (same order, `None` for constant bounds): `L` and `H`.
    hull: Vec<Option<(Param, Param)>>,
    horizon: Option<f64>,
}

impl RegionParams {
    pub(super) fn new(prog: &mut SosProgram, f: &Formulation, spec: &SynthesisSpec) -> Result<Self> {
        let mut params = Vec::new();
        let mut hull = Vec::new();
        let shape = spec.region_at_t(spec.p_max);
        for v in f.ivars.iter().chain(&f.region_vars).chain(&f.rate_vars).filter(|v| !f.evars.contains(v)) {
            if params.iter().any(|(n, _, _): &(String, Vec<Param>, Vec<Param>)| n == v) {
                continue;
            }
            let (dl, dh) =
                shape.iter().find(|(n, _, _)| n == v).map_or((1, 1), |(_, lo, hi)| (lo.degree() + 1, hi.degree() + 1));
            if dl > 2 || dh > 2 {
                return Err(SynthError::Spec(format!(
                    "[synthesis] region bound of `{v}`: a time-varying bound must be affine in t \
                     (e.g. \"2.0*(1 - t)\"), this one has degree {}",
                    dl.max(dh) - 1
                )));
            }
            let lo = (0..dl)
                .map(|k| prog.new_parameter(&format!("{v}.lo[{k}]"), -1.0))
                .collect::<funnel_sos::Result<Vec<_>>>()?;
            let hi = (0..dh)
                .map(|k| prog.new_parameter(&format!("{v}.hi[{k}]"), 1.0))
                .collect::<funnel_sos::Result<Vec<_>>>()?;
            hull.push(if dl > 1 || dh > 1 {
                Some((prog.new_parameter(&format!("{v}.min"), -1.0)?, prog.new_parameter(&format!("{v}.max"), 1.0)?))
            } else {
                None
            });
            params.push((v.clone(), lo, hi));
        }
        Ok(RegionParams { params, hull, horizon: f.horizon })
    }

    fn time_poly(c: &[Param]) -> Result<AffinePolynomial> {
        Ok(AffinePolynomial::from_terms(
            vec![TIME.to_string()],
            c.iter().enumerate().map(|(k, p)| (vec![k as u32], funnel_sos::expr::AffineExpr::from(*p))),
        )?)
    }

    /// The box constraints `g_k` for the region and unit variables among `vars`.
    pub(super) fn boxes(&self, f: &Formulation, vars: &[String]) -> Result<Vec<AffinePolynomial>> {
        let mut g = Vec::new();
        for ((v, lo, hi), hull) in self.params.iter().zip(&self.hull) {
            if vars.contains(v) {
                match hull {
                    None => g.push(box_polynomial(v, lo[0], hi[0])?),
                    Some((l, h)) => {
                        let z = AffinePolynomial::from(&Polynomial::var(v));
                        let above_lo = &z - &Self::time_poly(lo)?;
                        let below_hi = &Self::time_poly(hi)? - &z;
                        let above_min = &z - &AffinePolynomial::constant(*l);
                        let below_max = &AffinePolynomial::constant(*h) - &z;
                        g.push(above_lo.try_mul(&below_max)?);
                        g.push(above_min.try_mul(&below_hi)?);
                    }
                }
            }
        }
        for v in &f.unit_vars {
            if vars.contains(v) {
                g.push(box_polynomial(v, -1.0, 1.0)?);
            }
        }
        if let Some(ball) = &f.lumped_ball {
            if ball.terms.iter().all(|(n, _)| vars.contains(n)) {
                g.push(AffinePolynomial::from(&ball.polynomial()));
            }
        }
        Ok(g)
    }

    /// Sets the bounds to `R^s_p(t)` ([`SynthesisSpec::region_at_t`]).
    pub fn set(&self, solver: &mut SosSolver, region: &[(String, TimePolynomial, TimePolynomial)]) -> Result<()> {
        for ((v, lo, hi), hull) in self.params.iter().zip(&self.hull) {
            let (_, l, h) = region
                .iter()
                .find(|(n, _, _)| n == v)
                .ok_or_else(|| SynthError::Spec(format!("region has no bound for `{v}`")))?;
            for (side, params, q) in [("lower", lo, l), ("upper", hi, h)] {
                if q.degree() + 1 > params.len() {
                    return Err(SynthError::Spec(format!(
                        "the {side} bound of `{v}` has degree {} in t, more than the program's {}",
                        q.degree(),
                        params.len() - 1
                    )));
                }
                for (k, p) in params.iter().enumerate() {
                    solver.set_parameter(*p, q.0.get(k).copied().unwrap_or(0.0))?;
                }
            }
            if let Some((pl, ph)) = hull {
                // Affine bounds: the extremes over [0, T] are at the ends.
                let t_end = self.horizon.unwrap_or(0.0);
                solver.set_parameter(*pl, l.eval(0.0).min(l.eval(t_end)))?;
                solver.set_parameter(*ph, h.eval(0.0).max(h.eval(t_end)))?;
            }
        }
        Ok(())
    }
}

/// Where a condition must hold, and how the S-procedure proves it there: on the set
/// `{g_k ≥ 0 for every k}` (the region's boxes), with SOS multipliers `μ_k` of `degree` in
/// `vars`. With `split` (a condition invariant under the formulation's symmetry) the
/// multipliers and the condition's Gram matrix are block-diagonal over the parity classes of
/// their bases.
pub(super) struct OnBoxes<'a> {
    /// The box polynomials `g_k`.
    pub g: &'a [AffinePolynomial],
    /// The variables of the multipliers.
    pub vars: &'a [String],
    /// The multipliers' degree.
    pub degree: u32,
    /// Block-diagonal Grams under the symmetry.
    pub split: bool,
}

impl OnBoxes<'_> {
    /// Adds "`p ≥ 0` on the boxes", named `name`: `p − Σ μ_k g_k` SOS, `μ_k` SOS.
    pub(super) fn require_nonnegative(
        &self,
        prog: &mut SosProgram,
        f: &Formulation,
        name: &str,
        p: AffinePolynomial,
    ) -> Result<()> {
        add_with_boxes(prog, f, name, p, self)
    }
}

/// The degree of the box multipliers of a condition of degree `p_degree`: `degree`, or more
/// where `μ_k g_k` would not reach the condition's degree. A box term must be able to dominate
/// the condition's leading terms: with `V̂ = eᵀP(x_r)e` of degree `2 + d`, `λ(V̂ − 1)` has degree
/// `4 + d`, and multipliers of degree 2 leave every Gram block that carries a leading reference
/// monomial singular (measured on the pendulum with `P(θ_r)`: Gram margins −10⁻⁶, no robust
/// certificate at any `p`). For every condition with `V̂ = eᵀPe` the given degree already
/// reaches the condition's, so nothing changes there.
fn multiplier_degree(degree: u32, p_degree: u32, g: &[AffinePolynomial]) -> u32 {
    let box_degree = g.iter().map(AffinePolynomial::degree).max().unwrap_or(0);
    let needed = p_degree.saturating_sub(box_degree);
    degree.max(needed.div_ceil(2) * 2)
}

/// [`OnBoxes::require_nonnegative`].
fn add_with_boxes(prog: &mut SosProgram, f: &Formulation, name: &str, p: AffinePolynomial, on: &OnBoxes) -> Result<()> {
    let (g, vars) = (on.g, on.vars);
    // The multipliers do not depend on t, and the condition is imposed at fixed clocks.
    let p_degree = if f.horizon.is_some() { p.substitute(TIME, 1.0).degree() } else { p.degree() };
    let degree = multiplier_degree(on.degree, p_degree, g);
    let split = on.split && f.symmetry.is_some();
    let mut rest = p;
    for gk in g {
        let mu = if split {
            prog.new_sos_polynomial_with_blocks(
                &Formulation::refs(vars),
                &f.blocks(vars, full_basis(vars.len(), 0, degree / 2)),
            )?
        } else {
            prog.new_sos_polynomial(&Formulation::refs(vars), degree)?.polynomial().clone()
        };
        rest = &rest - &mu.try_mul(gk)?;
    }
    // With a horizon only V̂ depends on t, affinely, so `rest = A(z) + t·B(z)`: it is
    // nonnegative for every t ∈ [0, T] iff it is at t = 0 and t = T. Two SOS constraints in z
    // replace one in (z, t) — no t in any Gram basis, and no multiplier of t(T − t).
    let ends: Vec<(String, AffinePolynomial)> = match f.horizon {
        Some(_) if rest.degree_in(TIME) > 0 => {
            if rest.degree_in(TIME) > 1 {
                return Err(SynthError::Spec(format!(
                    "condition `{name}` has degree {} in t: the time-varying formulation needs it affine",
                    rest.degree_in(TIME)
                )));
            }
            f.check_times().into_iter().map(|t| (format!("{name} (t = {t})"), rest.substitute(TIME, t))).collect()
        }
        _ => vec![(name.to_string(), rest)],
    };
    for (name, rest) in &ends {
        if split {
            let used = rest.used_vars();
            let q = rest.with_vars(&used)?;
            let support: Vec<funnel_core::Monomial> = q.terms().map(|(m, _)| m.clone()).collect();
            let basis = funnel_sos::basis::newton_basis(&support);
            prog.add_sos_with_blocks(name, &q, &Formulation::refs(&used), &f.blocks(&used, basis))?;
        } else {
            prog.add_sos_named(name, rest)?;
        }
    }
    Ok(())
}

/// The objective variables of both steps: `γ` with a floor and a ceiling, and the Gram margin
/// `m ∈ [0, m̄]` (every Gram `Q ⪰ mI`); minimise `γ − m`.
///
/// Ordinary solves set `m̄ = 0` (minimise `γ`). The certificate solve fixes `γ` (floor =
/// ceiling = `γ*/2`) and sets `m̄ > 0`: it maximises the smallest Gram eigenvalue, so the
/// certificate check (smallest Gram eigenvalue against the residual bound) sees a strictly
/// feasible certificate instead of a boundary point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Objective {
    pub(super) gamma: Var,
    floor: Param,
    ceiling: Param,
    margin_cap: Param,
}

impl Objective {
    pub(super) fn new(prog: &mut SosProgram, scope: MarginScope) -> Result<Objective> {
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
    pub(super) fn set_minimize(&self, solver: &mut SosSolver, floor: f64) -> Result<()> {
        solver.set_parameter(self.floor, floor)?;
        solver.set_parameter(self.ceiling, 1e3)?;
        Ok(solver.set_parameter(self.margin_cap, 0.0)?)
    }

    /// Fix `γ` and maximise the Gram margin (at most `cap`).
    pub(super) fn set_certificate(&self, solver: &mut SosSolver, gamma: f64, cap: f64) -> Result<()> {
        solver.set_parameter(self.floor, gamma)?;
        solver.set_parameter(self.ceiling, gamma)?;
        Ok(solver.set_parameter(self.margin_cap, cap)?)
    }
}

/// The input limits of both steps: for every input `j` with `u_j ∈ [lo, hi]` (`ρ` its
/// half-width), `hi + γρ − K̂_j − σ⁺_j(1 − V̂) ≥ 0` and `K̂_j − lo + γρ − σ⁻_j(1 − V̂) ≥ 0` on the
/// region's boxes: inside the funnel the input stays within its limits once `γ ≤ 0`.
struct InputLimits<'a> {
    /// `γ`.
    gamma: Var,
    /// `V̂` (fixed or a decision polynomial, by step).
    v: &'a AffinePolynomial,
    /// `K̂` without its feed-forward term.
    k: &'a [AffinePolynomial],
    /// `σ⁺_0, σ⁻_0, σ⁺_1, …`.
    sigma: &'a [AffinePolynomial],
}

/// Adds the [`InputLimits`] to `prog`, over the region `rp` sets.
fn input_constraints(
    prog: &mut SosProgram,
    f: &Formulation,
    spec: &SynthesisSpec,
    rp: &RegionParams,
    limits: InputLimits,
) -> Result<()> {
    let InputLimits { gamma, v, k, sigma } = limits;
    let g = rp.boxes(f, &f.ivars)?;
    let on = OnBoxes { g: &g, vars: &f.ivars, degree: spec.degree_input_multiplier, split: false };
    let one_minus_v = &AffinePolynomial::from(1.0) - v;
    for (j, kj) in k.iter().enumerate() {
        let kj = &match &f.feedforward[j] {
            Some(u) => kj + &AffinePolynomial::from(&Polynomial::var(u)),
            None => kj.clone(),
        };
        let b = f.input_bounds[j];
        let rho = 0.5 * b.width();
        let up = &(&AffinePolynomial::from(b.hi) + &(AffinePolynomial::from(gamma) * rho)) - kj;
        let up = &up - &sigma[2 * j].try_mul(&one_minus_v)?;
        on.require_nonnegative(prog, f, &format!("input {j} upper"), up)?;
        let lo = &(kj - &AffinePolynomial::from(b.lo)) + &(AffinePolynomial::from(gamma) * rho);
        let lo = &lo - &sigma[2 * j + 1].try_mul(&one_minus_v)?;
        on.require_nonnegative(prog, f, &format!("input {j} lower"), lo)?;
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
                    let mut terms: Vec<(Vec<u32>, funnel_sos::expr::AffineExpr)> = Vec::new();
                    for (m, c) in v.terms() {
                        let mut e = m.exponents().to_vec();
                        let w = if f.horizon.is_some() { t.powi(e.pop().unwrap_or(0) as i32) } else { 1.0 };
                        terms.push((e, c.clone() * w));
                    }
                    let at = if f.horizon.is_some() { format!(" (t = {t})") } else { String::new() };
                    Ok((at, AffinePolynomial::from_terms(f.evars.clone(), terms)?))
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
