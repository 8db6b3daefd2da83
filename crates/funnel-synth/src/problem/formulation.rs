//! The variables and dynamics of the SOS programs ([`Formulation`]), built from the system and
//! the spec: the variables of each polynomial, the closed-loop dynamics split by input, the
//! Gram bases and supports under the sign symmetry, the LQR start and `V̂̇`; with the time
//! variable and the quartic floor they use.

use crate::error::{Result, SynthError};
use crate::lumping::{lump, LumpedBall, Lumping};
use crate::spec::SynthesisSpec;
use crate::symmetry::{detect_symmetry, extend_to_rates, Symmetry};
use funnel_core::{ErrorDynamics, Interval, Polynomial, System};
use funnel_sos::basis::full_basis;
use funnel_sos::poly::AffinePolynomial;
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
    /// (see [`crate::defaults`]).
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
    /// Funnels of other generators `V̂` must contain (`[synthesis].contains`, resolved by
    /// [`crate::contains::resolve`]; empty until then): imposed by the V̂ step, proved on
    /// acceptance.
    pub contained: Vec<crate::contains::ContainedFunnel>,
}

/// The time variable of time-varying generators.
pub(crate) const TIME: &str = "t";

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
        // condition is affine in t (see `add_with_boxes` in `boxes.rs`).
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
            detect_symmetry(&f0, &fu, &evars, &region_vars, &unit_vars, &system.input_bounds, &|v| {
                spec.symmetric_about_zero(v)
            })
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
            contained: Vec::new(),
        };
        f.lqr_v = f.symmetrize(&f.lqr_quadratic(spec)?).with_vars(&f.vvars)?;
        Ok(f)
    }

    /// Drops the terms of `q` that are not invariant under the symmetries (an invariant
    /// polynomial is its own average over the group).
    pub fn symmetrize(&self, q: &Polynomial) -> Polynomial {
        match &self.symmetry {
            None => q.clone(),
            Some(s) => {
                let vars = q.vars().to_vec();
                let terms = q
                    .terms()
                    .filter(|(m, _)| s.is_invariant(&vars, m.exponents()))
                    .map(|(m, c)| (m.exponents().to_vec(), c));
                Polynomial::from_terms(vars.clone(), terms).expect("same variables")
            }
        }
    }

    /// `basis` restricted to monomials of the parity class `class` over `vars` (all of it
    /// without a symmetry; see [`Symmetry::class`]).
    fn with_class(&self, vars: &[String], basis: Vec<funnel_core::Monomial>, class: u64) -> Vec<funnel_core::Monomial> {
        match &self.symmetry {
            None => basis,
            Some(s) => basis.into_iter().filter(|m| s.class(vars, m.exponents()) == class).collect(),
        }
    }

    /// Gram blocks for `basis` over `vars`: the parity classes under the symmetries, or one
    /// block.
    pub(super) fn blocks(&self, vars: &[String], basis: Vec<funnel_core::Monomial>) -> Vec<Vec<funnel_core::Monomial>> {
        match &self.symmetry {
            None => vec![basis],
            Some(s) => funnel_sos::basis::class_blocks(&basis, &s.flags(vars)),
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
        let modes = funnel_core::lqr::unstabilisable_modes(&a, &b, 1e-9)?;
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
            .map(|(n, v)| format!("{n} = {}", crate::spec::show(v.eval(t_mid))))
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
    pub(crate) fn error_sos_basis(&self, degree: u32) -> Vec<funnel_core::Monomial> {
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

    pub(crate) fn refs(v: &[String]) -> Vec<&str> {
        v.iter().map(String::as_str).collect()
    }

    /// Monomials of `V̂` over [`Self::vvars`]: `e_i e_j` (and every monomial of degree 3 and 4
    /// in `e` with `degree_v = 4`), `t e_i e_j` with a horizon, and `e_i e_j m(x_r)` for the
    /// monomials `m` of degree up to `degree_v_ref` in [`Self::vref_vars`]; those odd under the
    /// symmetry are left out.
    pub(super) fn v_basis(&self) -> Vec<funnel_core::Monomial> {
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
        self.with_class(&self.vvars, out, 0)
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

    pub(super) fn k_basis(&self, degree: u32, j: usize) -> Vec<funnel_core::Monomial> {
        let class = self.symmetry.as_ref().map_or(0, |s| s.input_class(j));
        self.with_class(&self.kvars, full_basis(self.kvars.len(), 0, degree), class)
    }

    pub(super) fn lambda_basis(&self, degree: u32) -> Vec<funnel_core::Monomial> {
        self.with_class(&self.mvars, full_basis(self.mvars.len(), 0, degree), 0)
    }

    /// Support of the input-limit multipliers `σ±`.
    pub(super) fn sigma_basis(&self, degree: u32) -> Vec<funnel_core::Monomial> {
        full_basis(self.ivars.len(), 0, degree)
    }

    pub(super) fn v_support(&self) -> Polynomial {
        let basis = self.v_basis();
        Polynomial::from_terms(self.vvars.clone(), basis.iter().map(|m| (m.exponents().to_vec(), 1.0))).expect("unique")
    }

    pub(super) fn k_support(&self, degree: u32, j: usize) -> Polynomial {
        let basis = self.k_basis(degree, j);
        Polynomial::from_terms(self.kvars.clone(), basis.iter().map(|m| (m.exponents().to_vec(), 1.0))).expect("unique")
    }

    /// `V̂̇ = ∇_e V̂ · F(K̂) + ∂V̂/∂t + ∇_{x_r} V̂ · ẋ_r`.
    pub(crate) fn vdot(&self, v: &AffinePolynomial, k: &[AffinePolynomial]) -> Result<AffinePolynomial> {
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

/// The floor of a quartic `V̂`'s quartic part, relative to `ν/Σc_i²` (see the V̂ step): at the
/// tracking box's corner it is this fraction of the quadratic floor `ν|e|²`.
pub const QUARTIC_FLOOR: f64 = 1e-2;
