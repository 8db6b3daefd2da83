//! How a generator was certified, as its file records it: the SOS check it passed, the Monte
//! Carlo check of the true system, and the certified shell rates (decreases and growth bounds
//! of `V̂` for switching between generators).

use crate::region::Region;
use serde::{Deserialize, Serialize};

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
