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
use crate::polynomial::Polynomial;
use crate::region::Region;
use crate::spec::ErrorMapKind;
use crate::system::System;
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
    /// Reads a generator from JSON, checking the format version, consistency and the seal
    /// ([`Self::check_seal`]: an edited certified field is refused, named).
    pub fn from_json(text: &str) -> Result<Self> {
        let g = Self::from_json_unsealed(text)?;
        g.check_seal()?;
        Ok(g)
    }

    /// [`Self::from_json`] without comparing the seal: for `funnel prove`, which certifies a
    /// file as it is now (edits included) and seals it anew. Everything else reads files
    /// through [`Self::from_json`].
    pub fn from_json_unsealed(text: &str) -> Result<Self> {
        // Check the format tag first so that a file of another version gets that message,
        // not a complaint about some field it happens to lack.
        crate::json::check_unique_keys(text).map_err(|e| CoreError::Generator(format!("not valid JSON: {e}")))?;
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

mod certificate;
mod evaluator;
pub use certificate::{Certificate, FormulationKeys, MonteCarloResult, Proof, ShellRate, SosCheckLevel, SosPoint};
pub use evaluator::{Ellipsoid, FunnelEvaluator};
mod outer;
mod outer_quartic;
mod seal;
pub use outer::outer_quadratic;

#[cfg(test)]
mod tests;
