//! How a generator was certified, as its file records it: the SOS check it passed, the proof
//! that re-checks it without a solver, the Monte Carlo check of the true system, the certified
//! shell rates (decreases and growth bounds of `V̂` for switching between generators), and the
//! digests that bind all of it to the fields it certifies.

use crate::region::Region;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The decision values of one SOS program at its certified point: with the program re-derived
/// from the file (the system's dynamics, `V̂/β`, `K̂`, the region), they are a certificate the
/// rigorous check can re-verify without a solver.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SosPoint {
    /// The fingerprint of the program's layout (its variables, Gram blocks with their bases,
    /// constraints and parameters; funnel-sos's `SosProgram::layout_digest`): a re-derived
    /// program with another layout cannot be checked against these values.
    pub layout: String,
    /// Every decision value, in the program's variable order (Gram entries, multipliers, `K̂`'s
    /// coefficients, `γ`, the Gram margin).
    pub values: Vec<f64>,
}

/// What re-proves a generator's certificate without a solver (`funnel check`): the points of
/// the SOS programs whose certificates synthesis accepted.
///
/// The check re-derives each program from the file's own system and `V̂/β`, `K̂`, region and
/// tracking box, overwrites the stored values of `K̂` and `γ` with the file's, and runs the
/// rigorous check on every condition; it trusts no stored flag or margin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Proof {
    /// The degree of `V̂` in the errors of the formulation that certified (2 or 4; synthesis
    /// may keep a simpler stage's `V̂` than the spec's `degree_v`).
    pub degree_v: u32,
    /// The degree of `V̂`'s matrix in the reference states (0: `V̂` does not depend on them).
    pub degree_v_ref: u32,
    /// The decrease condition `V̂̇ ≤ γ < 0` on the level set with the input limits: the point of
    /// the controller step's certificate program.
    pub decrease: SosPoint,
    /// The tracking containment and positivity of a quartic `V̂` (a quadratic `V̂`'s are matrix
    /// inequalities, proved directly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub containment: Option<SosPoint>,
    /// The `[synthesis]` tuning keys the decrease program was built with, as synthesis resolved
    /// the ones the spec leaves out: the check builds the same program without choosing them
    /// again (which costs as much as building the formulation). Any keys give a sound program
    /// (the Taylor remainders are rigorous at every degree); other keys give another layout,
    /// which the stored point does not fit. `None`: the check resolves them as synthesis does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub keys: Option<FormulationKeys>,
}

/// The resolved tuning keys of a proof's formulation ([`Proof::keys`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FormulationKeys {
    /// `degree_k`.
    pub degree_k: u32,
    /// `degree_lambda`.
    pub degree_lambda: u32,
    /// `degree_input_multiplier`.
    pub degree_input_multiplier: u32,
    /// `taylor_degree`.
    pub taylor_degree: u32,
    /// `degree_multiplier` (the box multipliers of the decrease condition); `None` in files
    /// written before it was recorded, whose programs used the spec's value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub degree_multiplier: Option<u32>,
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
    /// What re-proves the certificate without a solver; `None` in files written before proofs
    /// were recorded (those are not certified: `funnel prove` attaches one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub proof: Option<Proof>,
    /// The digest of every certified field, by name (`beta`, `K`, `certificate.shells`; see
    /// [`super::FunnelGenerator::seal`]): an edit to one of them makes every command refuse
    /// the file, naming the field. Empty in a file that was never sealed.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub digests: BTreeMap<String, String>,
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

    /// A generator is certified when its record says so and it can be re-checked: the rigorous
    /// SOS check passed ([`Certificate::check`] is `"rigorous"`), `γ < 0`, every margin is
    /// positive, (if it ran) the simulation check saw no escape, it carries a [`Proof`], and it
    /// was sealed ([`Certificate::digests`], which loading a file compares with its fields).
    ///
    /// This reads the record; re-verifying the proof itself needs the formulation, which is
    /// funnel-synth's `proof::check_generator` (`funnel check`, and `funnel check-plan` for
    /// every generator a plan uses).
    pub fn is_certified(&self) -> bool {
        self.sos_check_passed
            && self.check == Some(SosCheckLevel::Rigorous)
            && self.proof.is_some()
            && !self.digests.is_empty()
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
    /// The point of the shell's certificate program (re-derived from the generator, the level
    /// and the box); `None` in files written before proofs were recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proof: Option<SosPoint>,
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

    /// Whether the record claims a proof and carries it: the rigorous check passed on every
    /// constraint, the numbers are in range, and the point that re-checks it is attached.
    pub fn is_certified(&self) -> bool {
        self.check == SosCheckLevel::Rigorous
            && self.proof.is_some()
            && self.level > 0.0
            && self.level < 1.0
            && self.rate.is_finite()
            && !self.sos_margins.is_empty()
            && self.sos_margins.iter().all(|m| *m > 0.0)
    }
}
