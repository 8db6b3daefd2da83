//! Funnel generators: the certified `(V̂, β, K̂, R^s)` and their file format
//! `funnelgen.generator/1` (docs/GUIDE.md §3 describes both).
//!
//! For every reference `r(·) = (x_r(·), u_r(·))` that stays in the admissible region `R^s(t)`,
//! the set
//!
//! ```text
//! F(t) = { x : V̂(t, e(x, x_r(t)), x_r(t)) ≤ β }
//! ```
//!
//! is a funnel for the closed loop `u = K̂(t, e, x_r, u_r)`: a real state inside it stays inside.
//! [`FunnelGenerator`] is the plain data (what the JSON file holds); [`FunnelEvaluator`] is its
//! compiled form for closed-form, allocation-free evaluation of `V̂` and `K̂` at run time.
//!
//! **Forward compatibility.** A file may carry fields this version does not know (a newer
//! writer added them, or a user annotated the file): they are kept in the `extra` map of
//! [`FunnelGenerator`], [`Certificate`] and [`MonteCarloResult`] and written back unchanged, so
//! that `funnel verify`, which rewrites the file in place, never drops them.

use crate::error::{CoreError, Result};
use crate::interval::Interval;
use crate::polynomial::{CompiledPolynomial, Polynomial};
use crate::region::Region;
use crate::spec::ErrorMapKind;
use crate::system::System;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The format tag of generator files this version reads and writes.
pub const GENERATOR_FORMAT: &str = "funnelgen.generator/1";

/// The name of the time variable in `V̂` and `K̂`.
pub const TIME_VAR: &str = "t";

/// Largest number of variables of `V̂`/`K̂` the allocation-free evaluator supports.
pub(crate) const MAX_EVAL_VARS: usize = 64;

/// The system a generator was computed for: its name and its spec (TOML text), so that a
/// generator file is self-contained.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SystemRef {
    /// The system's name (`pendulum`, `bicycle`, …).
    pub name: String,
    /// The system's spec as TOML text.
    pub spec: String,
}

/// The result of the Monte Carlo check ([`crate::verify()`]): closed-loop runs of the true system
/// that start on the funnel boundary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloResult {
    /// Number of simulated closed-loop runs.
    pub trials: u64,
    /// Runs whose state left the funnel `V̂ ≤ β`.
    pub funnel_escapes: u64,
    /// Runs whose error left the tracking box `E`.
    pub tracking_escapes: u64,
    /// Seed of the random references, disturbances and initial errors.
    pub seed: u64,
    /// Largest `V̂/β` seen over all runs and times.
    pub max_level: f64,
    /// Length of every run in seconds (the horizon of a time-varying generator); `None` in
    /// files written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Fields this version does not know, kept as they were.
    #[serde(flatten, default)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// Which certificate check the SOS solution of a generator passed (funnel-sos's
/// `certificate` module describes both).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SosCheckLevel {
    /// The rigorous check: residuals enclosed with directed rounding, every Gram matrix proved
    /// positive definite by a verified Cholesky test — a proof about the program's `f64` data
    /// and the returned values (not about the floating-point construction of the program).
    #[serde(rename = "rigorous")]
    Rigorous,
    /// Only the floating-point check (eigenvalues and residuals in ordinary `f64`): evidence,
    /// not a proof.
    #[serde(rename = "floating-point")]
    FloatingPoint,
}

/// How a generator was certified: the SOS solves and the independent simulation check.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Certificate {
    /// Solver used for the SOS programs (`clarabel 0.11`).
    pub solver: String,
    /// Solver status of every SDP of the final certificate.
    pub statuses: Vec<String>,
    /// `γ` of the final main condition `dV̂/dt ≤ γ` on the level set (negative: certified).
    pub gamma: Option<f64>,
    /// True only if the certificate check passed on every SOS constraint: with
    /// [`Certificate::check`] `= "rigorous"`, both the floating-point check (every Gram
    /// matrix's smallest eigenvalue exceeds the bound on its coefficient-matching residual) and
    /// the rigorous one; in an older file without `check`, the floating-point check.
    pub sos_check_passed: bool,
    /// Margin `λ_min(Q) − N·max|residual|` of every SOS constraint, in order.
    pub sos_margins: Vec<f64>,
    /// Which check the SOS certificate passed: `"rigorous"` or `"floating-point"`. Files
    /// written before the rigorous check existed lack the field (`None`): they were checked in
    /// floating point only and still count as certified (see [`Certificate::is_certified`]);
    /// `funnel synth` always writes it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub check: Option<SosCheckLevel>,
    /// The Monte Carlo check, once `funnel verify` has run.
    pub monte_carlo: Option<MonteCarloResult>,
    /// Certified rates of `V̂` on shells of the funnel ([`ShellRate`]): decreases, which give
    /// the dwell times that make switching back between generators sound, and growth bounds;
    /// empty when none was computed (`funnel dwell` adds them).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub shells: Vec<ShellRate>,
    /// Fields this version does not know, kept as they were.
    #[serde(flatten)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

/// A certified rate of `V̂` on a shell of the funnel: for every reference in the generator's
/// region that also lies in `region` (a box over some reference variables), every error with
/// `c·β ≤ V̂ ≤ β`, every admissible remainder and disturbance (and, for a time-varying
/// generator, every clock `t ∈ [0, T]`),
///
/// ```text
/// dV̂/dt ≤ −r·β        (c = level, r = rate),
/// ```
///
/// proved by the SOS certificate `−r − V̇/β − σ₁(V̂/β − c) − σ₂(1 − V̂/β) − Σ μ_k g_k` SOS
/// with `σ₁, σ₂, μ_k` SOS.
///
/// * A **decrease** (`r > 0`): while the reference stays in `region`, a state that starts at
///   level `ℓ = V̂/β ≤ 1` is at level `max(c, ℓ − r·τ)` or below after `τ` seconds, and
///   `{V̂ ≤ c·β}` is invariant: after the **dwell time** `(ℓ − c)/r` the state is in the smaller
///   funnel `{V̂ ≤ c·β}`, which may fit inside another generator's funnel where the whole one
///   does not.
/// * A **growth bound** (`r ≤ 0`): the level grows at most at the rate `|r|`, so from `ℓ` it is
///   at most `min(1, max(c, ℓ) + |r|·τ)` after `τ` seconds. A stretch that starts low and is
///   short then ends low, although nothing shrinks — how a funnel with no decrease anywhere
///   (the vehicle accelerating from rest) can still hand over to a funnel that does not hold
///   it whole.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShellRate {
    /// The inner level `c ∈ (0, 1)`, a fraction of `β`.
    pub level: f64,
    /// The rate `r`: `dV̂/dt ≤ −r·β` on the shell (`r > 0` a decrease, `r ≤ 0` a growth bound).
    pub rate: f64,
    /// The references it holds for (with the generator's region): a constant box over some
    /// reference states and inputs.
    pub region: Region,
    /// The check its SOS certificate passed.
    pub check: SosCheckLevel,
    /// Margin of every SOS constraint of the certificate (all positive).
    pub sos_margins: Vec<f64>,
}

impl ShellRate {
    /// The level bound after `τ ≥ 0` seconds with the reference in the shell's region, from a
    /// level `ℓ ≤ 1`: `max(c, ℓ − r·τ)` for a decrease, `min(1, max(c, ℓ) − r·τ)` for a growth
    /// bound.
    pub fn level_after(&self, level: f64, tau: f64) -> f64 {
        if self.is_decrease() {
            self.level.max(level - self.rate * tau)
        } else {
            (self.level.max(level) - self.rate * tau).min(1.0)
        }
    }

    /// True for a decrease (`r > 0`), false for a growth bound.
    pub fn is_decrease(&self) -> bool {
        self.rate > 0.0
    }

    /// The dwell time `(ℓ − c)/r` (0 if `ℓ ≤ c`) that brings a state at level `ℓ` into
    /// `{V̂ ≤ c·β}`; infinite for a growth bound when `ℓ > c`.
    pub fn dwell_time(&self, level: f64) -> f64 {
        if level <= self.level {
            0.0
        } else if self.is_decrease() {
            (level - self.level) / self.rate
        } else {
            f64::INFINITY
        }
    }

    /// Whether the certificate is a proof: the rigorous check passed on every constraint, and
    /// the numbers are in range.
    pub fn is_certified(&self) -> bool {
        self.check == SosCheckLevel::Rigorous
            && self.level > 0.0
            && self.level < 1.0
            && self.rate.is_finite()
            && !self.sos_margins.is_empty()
            && self.sos_margins.iter().all(|m| *m > 0.0)
    }
}

impl Certificate {
    /// Adds a shell, replacing one of the same level and box (a shell certified again).
    pub fn add_shell(&mut self, shell: ShellRate) {
        self.shells.retain(|o| !(o.level == shell.level && o.region == shell.region));
        self.shells.push(shell);
    }

    /// A generator is certified when its SOS check passed — the rigorous check for every file
    /// that records [`Certificate::check`]; a file without the field predates it and was
    /// checked in floating point only, which is still accepted (see
    /// [`Certificate::sos_check_level`]) — `γ < 0`, every margin is positive, and (if it ran)
    /// the simulation check saw no escape.
    pub fn is_certified(&self) -> bool {
        self.sos_check_passed
            && self.check != Some(SosCheckLevel::FloatingPoint)
            && self.gamma.is_some_and(|g| g < 0.0)
            && !self.sos_margins.is_empty()
            && self.sos_margins.iter().all(|m| *m > 0.0)
            && self.monte_carlo.as_ref().is_none_or(|mc| mc.funnel_escapes == 0 && mc.tracking_escapes == 0)
    }

    /// The check the SOS certificate passed: [`Certificate::check`], or
    /// [`SosCheckLevel::FloatingPoint`] for a file without the field ("checked in floating
    /// point only").
    pub fn sos_check_level(&self) -> SosCheckLevel {
        self.check.unwrap_or(SosCheckLevel::FloatingPoint)
    }
}

/// A funnel generator as stored in a `funnelgen.generator/1` file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FunnelGenerator {
    /// Always [`GENERATOR_FORMAT`].
    pub format: String,
    /// A name for the generator (`pendulum-theta0.5`).
    pub name: String,
    /// The system it was computed for.
    pub system: SystemRef,
    /// The error map: `"difference"` or `"planar_vehicle"`.
    pub error: ErrorMapKind,
    /// True system state variables.
    pub state_vars: Vec<String>,
    /// True system input variables.
    pub input_vars: Vec<String>,
    /// Reference state variables `x_r`.
    pub ref_state_vars: Vec<String>,
    /// Reference input variables `u_r`.
    pub ref_input_vars: Vec<String>,
    /// Error variables `e`.
    pub error_vars: Vec<String>,
    /// Disturbance variables `d`.
    #[serde(default)]
    pub disturbance_vars: Vec<String>,
    /// True if `V̂` and `K̂` depend on time (finite horizon).
    pub time_varying: bool,
    /// The horizon `T` in seconds, or `None` for a time-invariant generator.
    pub horizon: Option<f64>,
    /// `V̂(t, e, x_r)`.
    #[serde(rename = "V")]
    pub v: Polynomial,
    /// The level `β` of the funnel `V̂ ≤ β`.
    pub beta: f64,
    /// `K̂(t, e, x_r, u_r)`: one polynomial per input, giving the total input.
    #[serde(rename = "K")]
    pub k: Vec<Polynomial>,
    /// The admissible region `R^s(t)`: bounds for every reference input and for the reference
    /// states that are restricted (a state it does not list — a position, an unconstrained
    /// heading — is unrestricted).
    pub region: Region,
    /// Input limits `U`, one interval per input.
    pub input_bounds: Vec<Interval>,
    /// Disturbance bounds `D`, one interval per disturbance.
    pub disturbance_bounds: Vec<Interval>,
    /// Tracking requirement `E`, one interval (or none) per error variable.
    pub tracking_bounds: Vec<Option<Interval>>,
    /// How it was certified.
    #[serde(default)]
    pub certificate: Certificate,
    /// Fields this version does not know, kept as they were (see the module doc).
    #[serde(flatten, default)]
    pub extra: serde_json::Map<String, serde_json::Value>,
}

impl FunnelGenerator {
    /// Reads a generator from JSON, checking the format version and consistency.
    pub fn from_json(text: &str) -> Result<Self> {
        // Check the format tag first so that a file of another version gets that message,
        // not a complaint about some field it happens to lack.
        let raw: serde_json::Value =
            serde_json::from_str(text).map_err(|e| CoreError::Generator(format!("not valid JSON: {e}")))?;
        match raw.get("format").and_then(|f| f.as_str()) {
            Some(GENERATOR_FORMAT) => {}
            Some(other) => {
                return Err(CoreError::Generator(format!(
                    "file has format `{other}`, this version reads `{GENERATOR_FORMAT}`"
                )))
            }
            None => return Err(CoreError::Generator(format!("no `format` field; expected `{GENERATOR_FORMAT}`"))),
        }
        let g: FunnelGenerator = serde_json::from_value(raw).map_err(|e| CoreError::Generator(e.to_string()))?;
        g.validate()?;
        Ok(g)
    }

    /// Writes the generator as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("generator serialises")
    }

    /// Reads a generator file.
    pub fn load(path: &std::path::Path) -> Result<Self> {
        let text = crate::error::read_text(path)?;
        Self::from_json(&text).map_err(|e| match e {
            CoreError::Generator(m) => CoreError::Generator(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Writes a generator file, atomically: on any failure an existing file is left intact.
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        crate::atomic::write_atomic(path, self.to_json().as_bytes())
    }

    /// The system the generator was computed for: from its embedded spec, or the built-in of
    /// that name when the file embeds none.
    pub fn system(&self) -> Result<System> {
        if self.system.spec.trim().is_empty() {
            System::builtin(&self.system.name).map_err(|_| {
                CoreError::Generator(format!(
                    "the generator embeds no spec and `{}` is not a built-in system",
                    self.system.name
                ))
            })
        } else {
            System::from_toml_str(&self.system.spec)
        }
    }

    /// The variables of `V̂`, in evaluation order: `t`, errors, reference states.
    pub fn v_vars(&self) -> Vec<String> {
        std::iter::once(TIME_VAR.to_string())
            .chain(self.error_vars.iter().cloned())
            .chain(self.ref_state_vars.iter().cloned())
            .collect()
    }

    /// The reference state in the middle of the region at time `t`, narrowed to `within` on
    /// the variables it bounds; 0 for a state neither bounds (unrestricted, such as a
    /// position) or whose middle is not finite.
    pub fn reference_centre(&self, t: f64, within: &crate::interval::NamedBox) -> Vec<f64> {
        let region = self.region.at(t);
        self.ref_state_vars
            .iter()
            .map(|v| {
                let (lo, hi) = match (within.get(v), region.get(v)) {
                    (Some(w), Some(r)) => (w.lo.max(r.lo), w.hi.min(r.hi)),
                    (Some(iv), None) | (None, Some(iv)) => (iv.lo, iv.hi),
                    (None, None) => (0.0, 0.0),
                };
                let mid = 0.5 * (lo + hi);
                if mid.is_finite() {
                    mid
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// The variables of `K̂`, in evaluation order: `t`, errors, reference states and inputs.
    pub fn k_vars(&self) -> Vec<String> {
        let mut v = self.v_vars();
        v.extend(self.ref_input_vars.iter().cloned());
        v
    }

    /// Checks internal consistency: format, dimensions, variables of `V̂`/`K̂`, `β`, region
    /// variables and horizon, bounds.
    pub fn validate(&self) -> Result<()> {
        let bad = |m: String| Err(CoreError::Generator(m));
        if self.format != GENERATOR_FORMAT {
            return bad(format!("format `{}` is not `{GENERATOR_FORMAT}`", self.format));
        }
        if !(self.beta.is_finite() && self.beta > 0.0) {
            return bad(format!("beta must be a positive number, got {}", self.beta));
        }
        if self.k.len() != self.input_vars.len() {
            return bad(format!(
                "K has {} polynomials for {} inputs {:?}",
                self.k.len(),
                self.input_vars.len(),
                self.input_vars
            ));
        }
        if self.input_bounds.len() != self.input_vars.len() {
            return bad(format!("{} input bounds for {} inputs", self.input_bounds.len(), self.input_vars.len()));
        }
        if self.disturbance_bounds.len() != self.disturbance_vars.len() {
            return bad(format!(
                "{} disturbance bounds for {} disturbances",
                self.disturbance_bounds.len(),
                self.disturbance_vars.len()
            ));
        }
        if self.tracking_bounds.len() != self.error_vars.len() {
            return bad(format!(
                "{} tracking bounds for {} error variables",
                self.tracking_bounds.len(),
                self.error_vars.len()
            ));
        }
        if self.time_varying != self.horizon.is_some() {
            return bad("time_varying must be true exactly when a horizon is given".into());
        }
        if self.region.horizon() != self.horizon {
            return bad(format!(
                "region horizon {:?} differs from generator horizon {:?}",
                self.region.horizon(),
                self.horizon
            ));
        }
        let ref_vars: Vec<&str> = self.ref_state_vars.iter().chain(&self.ref_input_vars).map(String::as_str).collect();
        if let Some(x) = self.region.names().find(|n| !ref_vars.contains(n)) {
            return bad(format!("region bounds `{x}`, which is not a reference variable {ref_vars:?}"));
        }
        if let Some(x) = self.ref_input_vars.iter().find(|u| !self.region.names().any(|n| n == *u)) {
            return bad(format!(
                "region has no bounds for the reference input `{x}`; every reference input must be bounded"
            ));
        }
        let v_vars = self.v_vars();
        if let Some(x) = self.v.used_vars().into_iter().find(|x| !v_vars.iter().any(|v| v == x)) {
            return bad(format!("V depends on `{x}`, which is not t, an error or a reference state"));
        }
        let k_vars = self.k_vars();
        for (i, k) in self.k.iter().enumerate() {
            if let Some(x) = k.used_vars().into_iter().find(|x| !k_vars.iter().any(|v| v == x)) {
                return bad(format!(
                    "K for input `{}` depends on `{x}`, which is not t, an error or a reference variable",
                    self.input_vars[i]
                ));
            }
        }
        if !self.time_varying && (self.v.depends_on(TIME_VAR) || self.k.iter().any(|k| k.depends_on(TIME_VAR))) {
            return bad("a time-invariant generator's V or K depends on t".into());
        }
        if k_vars.len() > MAX_EVAL_VARS {
            return bad(format!("K has {} variables; at most {MAX_EVAL_VARS} are supported", k_vars.len()));
        }
        for (i, sh) in self.certificate.shells.iter().enumerate() {
            if !(sh.level > 0.0 && sh.level < 1.0 && sh.rate.is_finite()) {
                return bad(format!(
                    "shell {i}: level must be in (0, 1) and rate finite, got level {} and rate {}",
                    sh.level, sh.rate
                ));
            }
            if sh.region.is_time_varying() {
                return bad(format!("shell {i}: its region must be a constant box"));
            }
            if let Some(x) = sh.region.names().find(|n| !ref_vars.contains(n)) {
                return bad(format!("shell {i}: its region bounds `{x}`, which is not a reference variable"));
            }
        }
        Ok(())
    }

    /// Compiles `V̂` and `K̂` for fast evaluation.
    pub fn evaluator(&self) -> Result<FunnelEvaluator> {
        self.validate()?;
        FunnelEvaluator::new(self)
    }
}

/// An ellipsoid `{ y : (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1 }` with centre `c` and shape matrix `Σ ≻ 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipsoid {
    /// The centre `c`.
    pub center: DVector<f64>,
    /// The shape matrix `Σ` (its eigenvalues are the squared semi-axes).
    pub shape: DMatrix<f64>,
}

impl Ellipsoid {
    /// The semi-axis lengths, `√eig(Σ)`, in ascending order.
    pub fn semi_axes(&self) -> Vec<f64> {
        let mut ev: Vec<f64> = self.shape.clone().symmetric_eigenvalues().iter().map(|l| l.max(0.0).sqrt()).collect();
        ev.sort_by(f64::total_cmp);
        ev
    }

    /// True if `y` lies in the ellipsoid.
    pub fn contains(&self, y: &[f64]) -> bool {
        let d = DVector::from_column_slice(y) - &self.center;
        match self.shape.clone().cholesky() {
            Some(ch) => d.dot(&ch.solve(&d)) <= 1.0,
            None => false,
        }
    }
}

/// The compiled generator: `V̂`, `K̂` and the quadratic-in-`e` structure of `V̂` for projections.
///
/// Points are passed as separate slices `t`, `e`, `x_r`, `u_r` in the generator's variable
/// orders; evaluation copies them into a fixed-size stack buffer, so it never allocates.
#[derive(Clone, Debug)]
pub struct FunnelEvaluator {
    v: CompiledPolynomial,
    k: Vec<CompiledPolynomial>,
    beta: f64,
    n_e: usize,
    n_xr: usize,
    n_ur: usize,
    /// `V̂ = Σ_m m(e)·c_m(t, x_r)` split by monomials `m` of degree ≤ 2 in `e`, when `V̂` is at
    /// most quadratic in `e`; `None` otherwise.
    quadratic: Option<Vec<(Vec<u32>, CompiledPolynomial)>>,
    /// `V̂` itself as `Σ q_ij e_i e_j + Σ b_i e_i + c` with constant coefficients, when it
    /// depends on the errors alone (no `t`, no `x_r`): evaluated in straight loops, without
    /// the general compiled form (a batch of a million pendulum levels from Python).
    fixed: Option<FixedQuadratic>,
    /// For a `V̂` of degree 3 or 4 in `e`: the generator, and its outer ellipse `P_lo`
    /// ([`outer_quadratic`]) once a projection has asked for it (the proof runs once).
    outer: Option<std::sync::Arc<OuterEllipse>>,
}

/// The outer ellipse of a quartic generator's funnel, computed on first use.
#[derive(Debug)]
struct OuterEllipse {
    generator: FunnelGenerator,
    p: std::sync::OnceLock<std::result::Result<DMatrix<f64>, String>>,
}

impl OuterEllipse {
    fn matrix(&self) -> Result<DMatrix<f64>> {
        self.p
            .get_or_init(|| match outer_quadratic(&self.generator) {
                Ok(Some(p)) => Ok(p),
                Ok(None) => Err("V̂ has no outer ellipse".to_string()),
                Err(e) => Err(e.to_string()),
            })
            .clone()
            .map_err(CoreError::Generator)
    }
}

/// A quadratic form with constant coefficients: `Σ q_ij e_i e_j + Σ b_i e_i + c`.
#[derive(Clone, Debug)]
struct FixedQuadratic {
    quadratic: Vec<(usize, usize, f64)>,
    linear: Vec<(usize, f64)>,
    constant: f64,
}

impl FixedQuadratic {
    /// The form of `parts` (monomials of degree ≤ 2 in `e` with their coefficients), or `None`
    /// when a coefficient is not a constant.
    fn new(parts: &[(Vec<u32>, Polynomial)]) -> Option<Self> {
        let mut f = FixedQuadratic { quadratic: Vec::new(), linear: Vec::new(), constant: 0.0 };
        for (m, c) in parts {
            if c.degree() > 0 {
                return None;
            }
            let c = c.constant_term();
            let idx: Vec<usize> = m.iter().enumerate().flat_map(|(i, &k)| std::iter::repeat_n(i, k as usize)).collect();
            match idx.as_slice() {
                [] => f.constant += c,
                [i] => f.linear.push((*i, c)),
                [i, j] => f.quadratic.push((*i, *j, c)),
                _ => return None,
            }
        }
        Some(f)
    }

    #[inline]
    fn eval(&self, e: &[f64]) -> f64 {
        let q: f64 = self.quadratic.iter().map(|&(i, j, c)| c * e[i] * e[j]).sum();
        let b: f64 = self.linear.iter().map(|&(i, c)| c * e[i]).sum();
        q + b + self.constant
    }
}

impl FunnelEvaluator {
    fn new(g: &FunnelGenerator) -> Result<Self> {
        let v_vars = g.v_vars();
        let k_vars = g.k_vars();
        let v = CompiledPolynomial::new(&g.v, &v_vars)?;
        let k = g.k.iter().map(|p| CompiledPolynomial::new(p, &k_vars)).collect::<Result<_>>()?;
        let quadratic_in_e = g.v.degree_in_set(&g.error_vars.iter().map(String::as_str).collect::<Vec<_>>()) <= 2;
        let outer = (!quadratic_in_e)
            .then(|| std::sync::Arc::new(OuterEllipse { generator: g.clone(), p: std::sync::OnceLock::new() }));
        let (quadratic, fixed) = if quadratic_in_e {
            let parts = g.v.coefficients_in(&g.error_vars);
            let fixed = FixedQuadratic::new(&parts);
            let compiled = parts
                .into_iter()
                .map(|(m, c)| Ok((m, CompiledPolynomial::new(&c, &v_vars)?)))
                .collect::<Result<_>>()?;
            (Some(compiled), fixed)
        } else {
            (None, None)
        };
        Ok(Self {
            v,
            k,
            beta: g.beta,
            n_e: g.error_vars.len(),
            n_xr: g.ref_state_vars.len(),
            n_ur: g.ref_input_vars.len(),
            quadratic,
            fixed,
            outer,
        })
    }

    /// True when `V̂ = eᵀP(t, x_r)e` is a quadratic form in `e` — every term of degree exactly 2
    /// in the errors, with coefficients that may depend on `t` and `x_r` (a time-varying
    /// generator's `P(t)`): at each `(t, x_r)` its sublevel sets `{V̂ ≤ ℓβ}` are the funnel
    /// scaled by `√ℓ` about `e = 0`.
    pub fn is_quadratic_form(&self) -> bool {
        match &self.fixed {
            Some(f) => f.linear.iter().all(|&(_, c)| c == 0.0) && f.constant == 0.0,
            None => self.quadratic.as_ref().is_some_and(|parts| parts.iter().all(|(m, _)| m.iter().sum::<u32>() == 2)),
        }
    }

    /// True when [`Self::project`] is the exact projection of the funnel (`V̂` at most quadratic
    /// in `e`); false for a quartic `V̂`, whose projection is an outer ellipse.
    pub fn projection_is_exact(&self) -> bool {
        self.quadratic.is_some()
    }

    /// The level `β`.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Number of error variables.
    pub fn num_errors(&self) -> usize {
        self.n_e
    }

    /// Number of inputs.
    pub fn num_inputs(&self) -> usize {
        self.k.len()
    }

    fn pack(&self, t: f64, e: &[f64], xr: &[f64], ur: &[f64], buf: &mut [f64; MAX_EVAL_VARS]) -> Result<usize> {
        if e.len() != self.n_e || xr.len() != self.n_xr || ur.len() > self.n_ur {
            return Err(CoreError::Generator(format!(
                "point has {} errors, {} reference states, {} reference inputs; the generator has {}, {}, {}",
                e.len(),
                xr.len(),
                ur.len(),
                self.n_e,
                self.n_xr,
                self.n_ur
            )));
        }
        buf[0] = t;
        let mut n = 1;
        for &x in e.iter().chain(xr).chain(ur) {
            buf[n] = x;
            n += 1;
        }
        Ok(n)
    }

    /// `V̂(t, e, x_r)`.
    pub fn value(&self, t: f64, e: &[f64], xr: &[f64]) -> Result<f64> {
        if let (Some(f), true) = (&self.fixed, e.len() == self.n_e && xr.len() == self.n_xr) {
            return Ok(f.eval(e));
        }
        let mut buf = [0.0; MAX_EVAL_VARS];
        let n = self.pack(t, e, xr, &[], &mut buf)?;
        Ok(self.v.eval(&buf[..n]))
    }

    /// True if the error `e` lies in the funnel at `(t, x_r)`: `V̂(t, e, x_r) ≤ β`.
    pub fn contains_error(&self, t: f64, e: &[f64], xr: &[f64]) -> Result<bool> {
        Ok(self.value(t, e, xr)? <= self.beta)
    }

    /// `u = K̂(t, e, x_r, u_r)` written into `u` (one entry per input).
    pub fn feedback(&self, t: f64, e: &[f64], xr: &[f64], ur: &[f64], u: &mut [f64]) -> Result<()> {
        if ur.len() != self.n_ur || u.len() != self.k.len() {
            return Err(CoreError::Generator(format!(
                "feedback needs {} reference inputs and room for {} inputs, got {} and {}",
                self.n_ur,
                self.k.len(),
                ur.len(),
                u.len()
            )));
        }
        let mut buf = [0.0; MAX_EVAL_VARS];
        let n = self.pack(t, e, xr, ur, &mut buf)?;
        for (ui, k) in u.iter_mut().zip(&self.k) {
            *ui = k.eval(&buf[..n]);
        }
        Ok(())
    }

    /// True if the true state `x` lies in the funnel around `x_r` at time `t`:
    /// `V̂(t, φ(x, x_r), x_r) ≤ β` with the system's error map `φ`.
    pub fn contains_state(&self, system: &System, t: f64, x: &[f64], xr: &[f64]) -> Result<bool> {
        let n = system.n_states();
        if x.len() != n || xr.len() != n || n != self.n_e || n > MAX_EVAL_VARS {
            return Err(CoreError::Generator(format!(
                "state has {} entries and reference {}; the system has {n} states and the generator {} errors",
                x.len(),
                xr.len(),
                self.n_e
            )));
        }
        let mut e = [0.0; MAX_EVAL_VARS];
        system.error(x, xr, &mut e[..n]);
        self.contains_error(t, &e[..n], xr)
    }

    /// The funnel's cross-section on the state coordinates `states` in world coordinates, as
    /// an outer ellipsoid: the set of `(x_i)_{i ∈ states}` of the states in the funnel.
    ///
    /// For `difference` errors this is [`FunnelEvaluator::project`] on the same indices,
    /// centred at the reference. For `planar_vehicle` the position errors live in the
    /// reference frame, `Δp = R (e_along, e_cross)` with `R = [t n]` the frame's axes at the
    /// reference heading ([`crate::frame`]; `R = [[sin θ_r, cos θ_r], [cos θ_r, −sin θ_r]]` in
    /// the paper's convention), so the world ellipse has centre `p_r + R c` and shape `R Σ Rᵀ`
    /// (only `states` = the frame's plane, the position, is supported).
    pub fn world_ellipse(&self, system: &System, t: f64, xr: &[f64], states: &[usize]) -> Result<Ellipsoid> {
        if xr.len() != system.n_states() {
            return Err(CoreError::Generator(format!(
                "reference has {} entries, the system {} states",
                xr.len(),
                system.n_states()
            )));
        }
        match system.error_map {
            ErrorMapKind::Difference => {
                let el = self.project(t, xr, states)?;
                let offset = DVector::from_iterator(states.len(), states.iter().map(|&i| xr[i]));
                Ok(Ellipsoid { center: &el.center + offset, shape: el.shape })
            }
            ErrorMapKind::PlanarVehicle => {
                let frame = system.frame().expect("a planar_vehicle system has a frame");
                let plane = frame.plane();
                if states != plane {
                    return Err(CoreError::Generator(format!(
                        "for planar_vehicle errors the world cross-section is only defined on the position, states {plane:?}"
                    )));
                }
                // The position errors are e_along, e_cross: errors 0 and 1.
                let el = self.project(t, xr, &[0, 1])?;
                let h = frame.heading.expect("a planar_vehicle frame has a heading");
                let (t, n) = h.convention.axes(xr[h.state]);
                // Δp = e_along t + e_cross n: the columns of R are t and n.
                let m = DMatrix::from_row_slice(2, 2, &[t[0], n[0], t[1], n[1]]);
                let center = DVector::from_column_slice(&[xr[plane[0]], xr[plane[1]]]) + &m * &el.center;
                let shape = &m * &el.shape * m.transpose();
                Ok(Ellipsoid { center, shape })
            }
        }
    }

    /// The funnel's cross-section `{e : V̂(t, e, x_r) ≤ β}` projected onto the error
    /// coordinates `coords` (indices into the error variables), as an outer ellipsoid.
    ///
    /// For `V̂ = eᵀPe + bᵀe + c` (quadratic in `e` at fixed `t, x_r`) with `P ≻ 0` the
    /// cross-section is the ellipsoid centred at `e₀ = −½P⁻¹b` with shape `Σ = ρP⁻¹`,
    /// `ρ = β − c + ¼bᵀP⁻¹b`; its projection onto coordinates `I` is exactly the ellipsoid with
    /// centre `e₀[I]` and shape `Σ[I, I]`. For a `V̂` of degree 3 or 4 in `e` it is the same
    /// projection of the proved outer ellipse `{eᵀP_lo e ≤ β}` ([`outer_quadratic`]; computed
    /// on the first call), a sound but not exact bound. Fails if `P` is not positive definite,
    /// the cross-section is empty (`ρ ≤ 0`), or a quartic `V̂`'s outer ellipse is not proved.
    pub fn project(&self, t: f64, xr: &[f64], coords: &[usize]) -> Result<Ellipsoid> {
        if let Some(&i) = coords.iter().find(|&&i| i >= self.n_e) {
            return Err(CoreError::Generator(format!("coordinate {i} is not an error index (< {})", self.n_e)));
        }
        let Some(parts) = self.quadratic.as_ref() else {
            let outer = self.outer.as_ref().expect("a V̂ of degree > 2 in e has an outer ellipse");
            let p = outer.matrix()?;
            return self.ellipse_of(t, xr, p, DVector::zeros(self.n_e), 0.0, coords);
        };
        let mut buf = [0.0; MAX_EVAL_VARS];
        let zeros = [0.0; MAX_EVAL_VARS];
        let n = self.pack(t, &zeros[..self.n_e], xr, &[], &mut buf)?;
        let ne = self.n_e;
        let mut p = DMatrix::<f64>::zeros(ne, ne);
        let mut b = DVector::<f64>::zeros(ne);
        let mut c = 0.0;
        for (m, coef) in parts {
            let val = coef.eval(&buf[..n]);
            let nz: Vec<usize> = (0..ne).filter(|&i| m[i] > 0).collect();
            match (nz.as_slice(), m.iter().sum::<u32>()) {
                ([], _) => c += val,
                ([i], 1) => b[*i] += val,
                ([i], 2) => p[(*i, *i)] += val,
                ([i, j], 2) => {
                    p[(*i, *j)] += 0.5 * val;
                    p[(*j, *i)] += 0.5 * val;
                }
                _ => unreachable!("degree ≤ 2 in e by construction"),
            }
        }
        self.ellipse_of(t, xr, p, b, c, coords)
    }

    /// The projection onto `coords` of `{e : eᵀPe + bᵀe + c ≤ β}` (see [`Self::project`]).
    fn ellipse_of(
        &self,
        t: f64,
        xr: &[f64],
        p: DMatrix<f64>,
        b: DVector<f64>,
        c: f64,
        coords: &[usize],
    ) -> Result<Ellipsoid> {
        let ch = p.clone().cholesky().ok_or_else(|| {
            CoreError::Generator(format!("V's quadratic part is not positive definite at t = {t}, x_r = {xr:?}"))
        })?;
        let pinv = ch.inverse();
        let pinv_b = &pinv * &b;
        let e0 = -0.5 * &pinv_b;
        let rho = self.beta - c + 0.25 * b.dot(&pinv_b);
        if rho <= 0.0 {
            return Err(CoreError::Generator(format!("the funnel is empty at t = {t}, x_r = {xr:?}")));
        }
        let k = coords.len();
        let center = DVector::from_iterator(k, coords.iter().map(|&i| e0[i]));
        let shape = DMatrix::from_fn(k, k, |a, bb| rho * pinv[(coords[a], coords[bb])]);
        Ok(Ellipsoid { center, shape })
    }
}

mod outer;
mod outer_quartic;
pub use outer::outer_quadratic;

#[cfg(test)]
mod tests;
