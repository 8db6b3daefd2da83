//! The shell-decrease certificate of a finished generator: the largest rate `r` with
//!
//! ```text
//! dV̂/dt ≤ −r·β   on   { c·β ≤ V̂ ≤ β }  ×  (R^s ∩ B)  ×  remainders, disturbances,
//! ```
//!
//! for a level `c ∈ (0, 1)` and a box `B` of references (a sub-box of the generator's region
//! `R^s`; for a time-varying generator, at every clock `t ∈ [0, T]`, with `∂V̂/∂t` in `V̇` and
//! the condition imposed at `t = 0` and `t = T` like synthesis does, since it is affine in `t`).
//! `V̂` and `K̂` are fixed, so this is one SDP in the multipliers (the same formulation
//! of the error dynamics, remainders and boxes as synthesis, [`super::problem`]):
//!
//! ```text
//! γ − V̇/β − σ₁(V̂/β − c) − σ₂(1 − V̂/β) − Σ_k μ_k g_k   SOS,   σ₁, σ₂, μ_k SOS,
//! ```
//!
//! minimising `γ`; a negative optimum `γ*` gives the rate `r = −γ*/2` through the certificate
//! solve at `γ = γ*/2` (the Gram margin maximised, then the rigorous check, as for the
//! generator itself). The result, a [`ShellRate`], makes switching back between
//! generators sound (docs/GUIDE.md §5): while the reference stays in `B`, a state in the
//! funnel reaches `{V̂ ≤ c·β}` within `(1 − c)/r` seconds and stays there.
//!
//! Where nothing decreases (`γ* ≥ 0`), [`ShellClaim::DecreaseOrGrowth`] certifies the growth
//! bound `dV̂/dt ≤ γ_c·β` instead, at `γ_c = γ* + max(γ*/4, 0.01)` (the slack the Gram margin
//! needs): a stretch that starts at a low level and is short ends at a low level.
//!
//! Why a shell and not `dV̂/dt ≤ −αV̂` on the whole funnel: when the reference model is not the
//! system's (the pendulum's `θ̇ = ω − 0.2 sin θ` against `θ̇_r = ω_r`) the error does not
//! converge to 0 but to an offset that grows with the reference, so only levels above the
//! offset's can shrink — hence the level `c` and the box `B` of references where it holds.

use super::problem::MARGIN_CAP;
use super::problem::{Formulation, Objective, OnBoxes, RegionParams};
use super::spec::SynthesisSpec;
use crate::error::{Result, SynthError};
use funnel_core::generator::SosCheckLevel;
use funnel_core::{FunnelGenerator, NamedBox, Polynomial, Region, ShellRate, SosPoint, System, TimePolynomial};
use funnel_sos::program::MarginScope;
use funnel_sos::program::SosProgram;
use funnel_sos::sdp::SosSolver;
use funnel_sos::settings::SosSettings;
use funnel_sos::AffinePolynomial;
use std::time::{Duration, Instant};

/// What a shell certificate may claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShellClaim {
    /// Only a decrease (`r > 0`): no certificate where `V̂` does not decrease.
    Decrease,
    /// A decrease where there is one, else a growth bound (`r ≤ 0`).
    DecreaseOrGrowth,
}

/// What [`certify_shell`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct ShellOutcome {
    /// The certified shell, if the claim holds (for [`ShellClaim::Decrease`]: the optimum rate
    /// is positive) and its certificate passed the rigorous check.
    pub shell: Option<ShellRate>,
    /// `−γ*`, the best rate of the first solve (not certified by itself); `None` if it failed.
    pub best_rate: Option<f64>,
    /// Why there is no shell (empty when there is one).
    pub reason: String,
    /// Solver and check time of both SDPs.
    pub time: Duration,
}

/// The box the shell program covers: the generator's region, intersected with `bx` on the
/// variables `bx` names (which must have constant bounds: a time-varying bound is kept as it
/// is, and a box over it is refused).
fn shell_region(g: &FunnelGenerator, bx: &NamedBox) -> Result<Vec<(String, TimePolynomial, TimePolynomial)>> {
    let mut out = Vec::new();
    for (k, b) in g.region.bounds().iter().enumerate() {
        let constant = b.lower.is_constant() && b.upper.is_constant();
        let Some(iv) = bx.get(&b.name) else {
            out.push((b.name.clone(), b.lower.clone(), b.upper.clone()));
            continue;
        };
        if !constant {
            return Err(SynthError::Argument(format!(
                "the shell's box bounds `{}`, whose region bound varies with t; box only variables with constant bounds",
                b.name
            )));
        }
        let (rlo, rhi) = g.region.bounds_at(k, 0.0);
        let (lo, hi) = (rlo.max(iv.lo), rhi.min(iv.hi));
        if lo > hi || lo.is_nan() || hi.is_nan() {
            return Err(SynthError::Argument(format!(
                "the shell's box for `{}` does not meet the generator's region [{rlo}, {rhi}]",
                b.name
            )));
        }
        out.push((b.name.clone(), TimePolynomial::constant(lo), TimePolynomial::constant(hi)));
    }
    Ok(out)
}

/// Certifies the shell decrease of `generator` at `level` (a fraction of `β`) for the
/// references in its region and in `bx` (see the module doc). `system` and `spec` are the ones
/// the generator was synthesised from ([`FunnelGenerator::system`] and its `[synthesis]`
/// table): the error dynamics, Taylor remainders and lumping must be the same.
///
/// Refuses (an error) a level outside `(0, 1)`, a box over a variable that is not a reference
/// variable, whose bound varies with `t`, or that misses the region, a generator of another
/// system.
/// "No positive rate" is a successful outcome with `shell = None` and the reason.
pub fn certify_shell(
    system: &System,
    spec: &SynthesisSpec,
    generator: &FunnelGenerator,
    level: f64,
    bx: &NamedBox,
    settings: &SosSettings,
) -> Result<ShellOutcome> {
    certify_shell_claim(system, spec, generator, level, bx, ShellClaim::Decrease, settings)
}

/// [`certify_shell`] with the claim chosen: [`ShellClaim::DecreaseOrGrowth`] certifies a growth
/// bound where `V̂` does not decrease (see the module doc).
pub fn certify_shell_claim(
    system: &System,
    spec: &SynthesisSpec,
    generator: &FunnelGenerator,
    level: f64,
    bx: &NamedBox,
    claim: ShellClaim,
    settings: &SosSettings,
) -> Result<ShellOutcome> {
    let started = Instant::now();
    let sp = ShellProgram::new(system, spec, generator, level, bx)?;
    let mut solver = SosSolver::new(&sp.program, settings.clone())?;
    sp.region_params.set(&mut solver, &sp.region)?;
    sp.objective.set_minimize(&mut solver, -1e3)?;
    let mut out = ShellOutcome { shell: None, best_rate: None, reason: String::new(), time: Duration::ZERO };
    let first = match solver.solve() {
        Ok(s) => s,
        Err(e) => {
            out.reason = format!("the rate SDP failed: {e}");
            out.time = started.elapsed();
            return Ok(out);
        }
    };
    let gamma = first.value(sp.objective.gamma);
    out.best_rate = Some(-gamma);
    if gamma.is_nan() || (gamma >= 0.0 && claim == ShellClaim::Decrease) {
        out.reason = format!(
            "V̂ does not decrease on the shell {level} ≤ V̂/β ≤ 1 for every reference in the box (best dV̂/dt ≤ {gamma:+.3e}·β): \
             the error's steady offset reaches the shell; raise the level or shrink the box"
        );
        out.time = started.elapsed();
        return Ok(out);
    }
    // Slack above the optimum, for the Gram margin: half the rate for a decrease, a quarter
    // of the growth (at least 0.01·β per second) for a growth bound.
    let gamma_c = if gamma < 0.0 { 0.5 * gamma } else { gamma + (0.25 * gamma).max(0.01) };
    let cert = match sp.certificate_solve(&mut solver, gamma_c) {
        Ok(c) => c,
        Err(reason) => {
            out.reason = reason;
            out.time = started.elapsed();
            return Ok(out);
        }
    };
    out.time = started.elapsed();
    let mut shell_box = NamedBox::new();
    for (name, lo, hi) in &sp.region {
        if bx.get(name).is_some() {
            shell_box.set(name, funnel_core::Interval::new(lo.eval(0.0), hi.eval(0.0)));
        }
    }
    let shell = ShellRate {
        level,
        rate: -gamma_c,
        region: Region::constant(&shell_box),
        check: SosCheckLevel::Rigorous,
        sos_margins: cert.certificate().sos.iter().map(|c| c.margin).collect(),
        proof: Some(SosPoint { layout: sp.program.layout_digest(), values: cert.values().to_vec() }),
    };
    if !shell.is_certified() {
        out.reason = "the certificate's margins are not all positive".into();
        return Ok(out);
    }
    out.shell = Some(shell);
    Ok(out)
}

/// The certificate program of a shell (the module doc), built from the generator's system, its
/// `V̂/β` and `K̂`, the level and the box: what [`certify_shell_claim`] solves, and what a stored
/// point of it is checked against ([`crate::proof`]).
pub(crate) struct ShellProgram {
    /// The problem data.
    pub(crate) program: SosProgram,
    /// `γ` and the Gram margin.
    pub(crate) objective: Objective,
    /// The region's parameters.
    pub(crate) region_params: RegionParams,
    /// The references it covers: the generator's region narrowed to the box.
    pub(crate) region: Vec<(String, TimePolynomial, TimePolynomial)>,
}

impl ShellProgram {
    /// Builds the program (see [`certify_shell_claim`] for what is refused).
    pub(crate) fn new(
        system: &System,
        spec: &SynthesisSpec,
        g: &FunnelGenerator,
        level: f64,
        bx: &NamedBox,
    ) -> Result<ShellProgram> {
        g.validate()?;
        if !(level > 0.0 && level < 1.0) {
            return Err(SynthError::Argument(format!(
                "the shell's level must be in (0, 1) (a fraction of β), got {level}"
            )));
        }
        let ref_vars: Vec<&String> = g.ref_state_vars.iter().chain(&g.ref_input_vars).collect();
        if let Some(x) = bx.names().find(|n| !ref_vars.iter().any(|r| r == n)) {
            return Err(SynthError::Argument(format!(
                "the shell's box bounds `{x}`, which is not a reference variable {ref_vars:?}"
            )));
        }
        let region = shell_region(g, bx)?;
        // Taylor remainders and lumped terms bounded over the shell's references only (the
        // condition claims nothing outside them): a smaller domain, tighter remainders.
        let mut local = spec.clone();
        for (name, lo, hi) in region.iter().filter(|(n, _, _)| bx.get(n).is_some()) {
            if let Some(i) = local.ref_vars.iter().position(|v| v == name) {
                local.region_max[i] = Some(funnel_core::Interval::new(lo.eval(0.0), hi.eval(0.0)));
                local.region_expand[i] = None;
            }
        }
        let domain = local.region_at(local.p_max);
        for (name, lo, hi) in region.iter().filter(|(n, _, _)| bx.get(n).is_some()) {
            let covered = domain.get(name).is_some_and(|iv| iv.lo <= lo.eval(0.0) && hi.eval(0.0) <= iv.hi);
            if !covered {
                return Err(SynthError::Argument(format!(
                    "the remainder domain does not cover the shell's bound of `{name}` (internal: the spec's region could not be narrowed)"
                )));
            }
        }
        // The keys the spec left out are chosen as synthesis chose them, so that the shell's
        // formulation is the generator's.
        let (local, _) = super::defaults::resolve(system, &local)?;
        let spec = &local;
        let f = Formulation::new(system, spec)?;
        if f.evars != g.error_vars {
            return Err(SynthError::Argument(format!(
                "the generator's errors {:?} are not the system's {:?}: it was synthesised for another system",
                g.error_vars, f.evars
            )));
        }
        let mut prog = SosProgram::new();
        let rp = RegionParams::new(&mut prog, &f, spec)?;
        // The conditions' Grams only: lifting the multipliers' as well cost this program its
        // accuracy (a pendulum shell at level 0.21: the residual bound rose past λ_min).
        let objective = Objective::new(&mut prog, MarginScope::Constraints)?;
        let v = AffinePolynomial::from(&((1.0 / g.beta) * &g.v));
        // The formulation's dynamics already hold the feed-forward u_r of each input that has one.
        let k: Vec<AffinePolynomial> =
            g.k.iter()
                .zip(&f.feedforward)
                .map(|(kj, ff)| match ff {
                    Some(u) => AffinePolynomial::from(&(kj - &Polynomial::var(u))),
                    None => AffinePolynomial::from(kj),
                })
                .collect();
        let vdot = f.vdot(&v, &k)?;
        let mv = Formulation::refs(&f.mvars);
        let s_in = prog.new_sos_polynomial(&mv, spec.degree_multiplier)?.polynomial().clone();
        let s_out = prog.new_sos_polynomial(&mv, spec.degree_multiplier)?.polynomial().clone();
        let above_c = &v - &AffinePolynomial::from(level);
        let below_1 = &AffinePolynomial::from(1.0) - &v;
        let cond = &(&(&AffinePolynomial::from(objective.gamma) - &vdot) - &s_in.try_mul(&above_c)?)
            - &s_out.try_mul(&below_1)?;
        let boxes = rp.boxes(&f, &f.mvars)?;
        OnBoxes { g: &boxes, vars: &f.mvars, degree: spec.degree_multiplier, split: false }.require_nonnegative(
            &mut prog,
            &f,
            "shell decrease",
            cond,
        )?;
        // Bounded work: the shell's multipliers rise with V̂'s degree (V̂ = eᵀP(x_r)e), so its SDP
        // is sized before it is compiled, against the same limits as synthesis.
        super::size::SizeEstimate::of_program(&prog).check(spec)?;
        Ok(ShellProgram { program: prog, objective, region_params: rp, region })
    }

    /// The certificate solve at `γ = gamma` (the Gram margin maximised), after the region has
    /// been set on `solver`: the certified solution, or why there is none.
    pub(crate) fn certificate_solve(
        &self,
        solver: &mut SosSolver,
        gamma: f64,
    ) -> std::result::Result<funnel_sos::solution::SosSolution, String> {
        self.objective.set_certificate(solver, gamma, MARGIN_CAP).map_err(|e| e.to_string())?;
        let cert = solver.solve().map_err(|e| format!("the certificate SDP failed: {e}"))?;
        if !cert.certified() {
            return Err(match cert.certificate().failure() {
                Some(fail) => format!(
                    "the certificate check failed at `{}` (margin {:.3e}): {}",
                    fail.constraint, fail.margin, fail.cause
                ),
                None => "the certificate check failed".into(),
            });
        }
        Ok(cert)
    }
}

/// The lowest level with a certified shell for the box, by bisection over `(0, 1)` in `steps`
/// halvings (to within `2^−steps`), and its outcome; `None` when no level tried certifies.
/// Each step is one [`certify_shell`] (two SDPs when it certifies).
pub fn lowest_level(
    system: &System,
    spec: &SynthesisSpec,
    generator: &FunnelGenerator,
    bx: &NamedBox,
    steps: u32,
    settings: &SosSettings,
) -> Result<Option<ShellOutcome>> {
    let (mut ok, mut bad) = (1.0f64, 0.0f64);
    let mut best = None;
    for _ in 0..steps {
        let mid = 0.5 * (ok + bad);
        let r = certify_shell(system, spec, generator, mid, bx, settings)?;
        if r.shell.is_some() {
            ok = mid;
            best = Some(r);
        } else {
            bad = mid;
        }
    }
    Ok(best)
}
