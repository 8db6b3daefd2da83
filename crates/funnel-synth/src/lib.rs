//! # funnel-synth
//!
//! Funnel-generator synthesis: from a system and its `[synthesis]` spec, the largest region
//! scale `p` with a checked SOS certificate, and the [`FunnelGenerator`] (docs/GUIDE.md §3
//! outlines the method). It builds its SOS programs with `funnel-sos` and reports its own
//! errors ([`SynthError`]).
//!
//! * [`error`]: [`SynthError`] — the spec, a size refusal, a call's arguments, cancellation,
//!   and the SOS layer's and the core's errors as variants of their own;
//! * [`spec`]: the `[synthesis]` table as a typed [`SynthesisSpec`];
//! * [`spec_builder`]: the same spec set up in Rust without TOML,
//!   [`SynthesisSpec::builder`] → [`SynthesisSpecBuilder`], one setter per key, checked by the
//!   very code that reads the table;
//! * [`problem`]: the formulation and the SOS programs of the K̂ step and the V̂ step, with
//!   the remainders lumped (`lumping`) and a sign symmetry detected (`symmetry`);
//! * [`alternation`]: bilinear alternation at one `p`, with the margin re-solve;
//! * [`shape`]: the search over `V̂`'s shape where the alternation stalls;
//! * [`bisection`]: bisection over `p`;
//! * [`proof`]: proof-carrying generators — the certified points a generator file carries,
//!   re-checked without a solver from the file alone (`funnel check`), or found for a file as
//!   it is (`funnel prove`);
//! * [`shell`]: the shell-decrease certificate of a finished generator (dwell times for
//!   switching between generators);
//! * [`size`]: the SDP sizes, estimated and checked against the spec's limits before anything
//!   is built;
//! * [`defaults`]: the tuning keys a spec leaves out, chosen from the system (defaults that
//!   certify), each with its reason.
//!
//! ```no_run
//! use funnel_core::System;
//! use funnel_synth::{synthesize, SynthesisOptions, SynthesisSpec};
//! let system = System::load("examples/pendulum.toml")?;
//! let spec = SynthesisSpec::from_system(&system)?;
//! let result = synthesize(&system, &spec, &SynthesisOptions::default(), &mut |ev| println!("{ev}"))?;
//! match &result.generator {
//!     Some(g) => println!("certified: {:?}", g.region),
//!     None => println!("no certificate; bracket {:?}", result.bracket()),
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A generator is returned only when the certificate SDP passed the certificate check on every
//! Gram block — the floating-point pre-filter (its smallest eigenvalue exceeds the bound on the
//! coefficient-matching residual) and the rigorous check ([`funnel_sos::certificate`]) — `γ < 0`,
//! and the tracking LMIs and `P ≻ 0` hold with positive margins and are proved by the verified
//! Cholesky test ([`alternation::quadratic_proved`]); its file records `"check": "rigorous"`
//! ([`funnel_core::Certificate::is_certified`]).
//!
//! **Bounded work.** Before anything is built the SDP sizes are estimated and checked
//! ([`size`]); the bisection makes at most [`bisection::MAX_BISECTION_STEPS`] halvings; every
//! attempt at one `p` makes at most `max_iterations` alternation rounds and `shape_search`
//! shape solves.

#![warn(missing_docs)]

pub mod alternation;
pub mod bisection;
pub mod containment;
pub mod contains;
pub mod defaults;
pub mod error;
mod lumping;
pub mod problem;
pub mod proof;
pub mod shape;
pub mod shell;
pub mod size;
pub mod spec;
pub mod spec_builder;
mod symmetry;

pub use alternation::{AttemptOutcome, CertifiedSolution};
pub use error::{Result, SynthError};
pub use problem::Formulation;
pub use size::SizeEstimate;
pub use spec::SynthesisSpec;
pub use spec_builder::{SynthesisSpecBuilder, TimeBound};

use funnel_core::{Certificate, FunnelGenerator, NamedBox, Region, System, SystemRef};
use funnel_sos::settings::SosSettings;
use funnel_sos::solution::ProblemSize;
use std::fmt;
use std::time::{Duration, Instant};

/// Which step an SDP belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// The K̂ step (controller and multipliers, `V̂` fixed).
    Controller,
    /// The V̂ step (`V̂` and box multipliers, `K̂` and `λ` fixed).
    Lyapunov,
    /// The margin re-solve at `γ*/2` whose solution is the certificate.
    Margin,
    /// A K̂ step scoring a candidate shape of `V̂` ([`shape`]).
    Shape,
}

impl fmt::Display for StepKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            StepKind::Controller => "K-step",
            StepKind::Lyapunov => "V-step",
            StepKind::Margin => "margin",
            StepKind::Shape => "shape",
        })
    }
}

/// The record of one SDP.
#[derive(Clone, Debug, PartialEq)]
pub struct SdpRecord {
    /// The step.
    pub step: StepKind,
    /// Region scale.
    pub p: f64,
    /// Alternation round.
    pub iteration: u32,
    /// `γ` (`None` when the solve failed).
    pub gamma: Option<f64>,
    /// Assembly + solver + check time.
    pub time: Duration,
    /// Sizes of the conic problem.
    pub sizes: ProblemSize,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Solver status.
    pub status: String,
    /// Whether the solution passed the certificate check.
    pub certified: bool,
}

impl fmt::Display for SdpRecord {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let g = self.gamma.map_or_else(|| "—".to_string(), |g| format!("{g:+.4e}"));
        write!(
            f,
            "p = {:.4} {} #{}: γ = {g}, {} in {} it, {:.1} ms, check {}",
            self.p,
            self.step,
            self.iteration,
            self.status,
            self.iterations,
            self.time.as_secs_f64() * 1e3,
            if self.certified { "passed" } else { "failed" }
        )
    }
}

/// What the progress callback hears.
#[derive(Clone, Debug, PartialEq)]
pub enum ProgressEvent {
    /// The tuning keys the spec left out were chosen from the system: one line per key, what
    /// and why ([`defaults`]). Sent first, only when something was chosen.
    Chosen(Vec<String>),
    /// The sign symmetries found in the error dynamics, in words ([`problem::Symmetry::describe`]):
    /// each splits every Gram block by parity. Sent before [`ProgressEvent::Planned`], only when
    /// there is one.
    Symmetry(String),
    /// The SDP sizes were estimated and are within the spec's limits; the programs are built
    /// next, then solved.
    Planned(SizeEstimate),
    /// A stage of the synthesis starts: a quartic `V̂` first synthesises the quadratic one
    /// ([`synthesize`]). What the stage does.
    Stage(String),
    /// An attempt at region scale `p` starts.
    AttemptStarted {
        /// Region scale.
        p: f64,
    },
    /// The bisection tries region scale `p` once more, from the certificate at `from`: it
    /// failed far from a certificate, started from the certificate at `first_from` (`None`:
    /// the LQR start), and the bracket closed just below it ([`bisection`]). An
    /// [`ProgressEvent::AttemptStarted`] follows.
    Retry {
        /// Region scale.
        p: f64,
        /// The certified scale whose `V̂` the retry starts from.
        from: f64,
        /// The certified scale the failed attempt started from.
        first_from: Option<f64>,
    },
    /// An SDP was solved (or failed).
    Sdp(SdpRecord),
    /// An attempt ended.
    AttemptFinished {
        /// Region scale.
        p: f64,
        /// Whether it certified.
        certified: bool,
        /// Best `γ`.
        best_gamma: f64,
        /// Why it ended.
        reason: String,
    },
}

impl fmt::Display for ProgressEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ProgressEvent::Chosen(c) => write!(f, "chosen from the system: {}", c.join("; ")),
            ProgressEvent::Symmetry(s) => write!(f, "symmetry: {s}"),
            ProgressEvent::Planned(e) => write!(f, "SDP sizes (estimated upper bounds): {e}"),
            ProgressEvent::Stage(s) => write!(f, "stage: {s}"),
            ProgressEvent::AttemptStarted { p } => write!(f, "p = {p:.4}: start"),
            ProgressEvent::Retry { p, from, first_from } => write!(
                f,
                "p = {p:.4}: tried again, from the certificate at p = {from:.4} (it failed far from a certificate, started from {})",
                first_from.map_or_else(|| "the LQR quadratic".to_string(), |q| format!("the certificate at p = {q:.4}"))
            ),
            ProgressEvent::Sdp(r) => write!(f, "{r}"),
            ProgressEvent::AttemptFinished { p, certified, reason, .. } => {
                write!(f, "p = {p:.4}: {} ({reason})", if *certified { "CERTIFIED" } else { "failed" })
            }
        }
    }
}

/// Options that are not part of the spec.
#[derive(Clone, Debug, Default)]
pub struct SynthesisOptions {
    /// Solver settings for every SDP.
    pub settings: SosSettings,
    /// Name of the generator (default: the system's name).
    pub name: Option<String>,
    /// Raised to stop the synthesis after the SDP in progress ([`SynthError::Interrupted`]).
    pub cancel: Option<funnel_core::CancelFlag>,
    /// Region scales tried at once, one thread each ([`bisection::bisect`]); `None` is one,
    /// the plain bisection. More threads try more scales per round, each probe farther from
    /// the last certified `V̂`, in more SDPs: the pendulum (θ_r ≤ 0.5) certifies 0.738 in 61
    /// SDPs with one and 0.741 in 115 with two, the vehicle 0.793 in 52 and 0.794 in 84, but
    /// θ_r ≤ 0.9 0.460 in 82 and 0.388 in 93 (docs/BENCHMARKS.md).
    pub threads: Option<usize>,
    /// The folder relative paths in the spec are read from (`[synthesis].contains`): the spec
    /// file's own, for a spec read from a file; `None` is the current folder.
    pub base_dir: Option<std::path::PathBuf>,
}

/// Most threads (region scales per bisection round) a synthesis uses.
pub const MAX_THREADS: usize = 8;

impl SynthesisOptions {
    /// The number of threads [`Self::threads`] asks for, in `1..=MAX_THREADS`.
    pub fn thread_count(&self) -> usize {
        self.threads.unwrap_or(1).clamp(1, MAX_THREADS)
    }
}

/// The result of a synthesis.
#[derive(Clone, Debug)]
pub struct SynthesisResult {
    /// The best certified generator, if any.
    pub generator: Option<FunnelGenerator>,
    /// Largest certified `p`.
    pub p_certified: Option<f64>,
    /// Smallest failed `p`.
    pub p_failed: Option<f64>,
    /// The certified region `R^s_p`, if any.
    pub region: Option<NamedBox>,
    /// Check margins of the certificate (name, margin).
    pub margins: Vec<(String, f64)>,
    /// Every SDP, in order.
    pub sdps: Vec<SdpRecord>,
    /// Every attempt (one per `p` tried), those of the quadratic stage of a quartic `V̂` first.
    pub attempts: Vec<AttemptOutcome>,
    /// Wall time, including formulation and compilation.
    pub total_time: Duration,
    /// Time to build and compile both programs.
    pub setup_time: Duration,
    /// The SDP sizes estimated before the programs were built.
    pub size_estimate: SizeEstimate,
    /// True if the bisection stopped at [`bisection::MAX_BISECTION_STEPS`] halvings before the
    /// bracket was as narrow as `bisection_tol`.
    pub bisection_capped: bool,
    /// What was chosen for the tuning keys the spec left out, each with why ([`defaults`]),
    /// and, for a quartic `V̂`, which `V̂` the generator has and why ([`synthesize`]).
    pub choices: Vec<String>,
}

impl SynthesisResult {
    /// `[p_certified, p_failed]`.
    pub fn bracket(&self) -> (Option<f64>, Option<f64>) {
        (self.p_certified, self.p_failed)
    }

    /// Why nothing was certified: how the attempt at the smallest `p` tried ended (the
    /// easiest region, so its failure is the one that binds — an infeasible program, a stall, a
    /// size). `None` when a generator was certified or nothing was tried.
    pub fn why_uncertified(&self) -> Option<&str> {
        if self.generator.is_some() {
            return None;
        }
        self.attempts.iter().min_by(|a, b| a.p.total_cmp(&b.p)).map(|a| a.reason.as_str())
    }

    /// Total SDP time (assembly, solver, check).
    pub fn sdp_time(&self) -> Duration {
        self.sdps.iter().map(|r| r.time).sum()
    }
}

/// Synthesises a funnel generator: formulation, the size check ([`size`]), LQR start,
/// bisection over `p` with bilinear alternation at each `p`, margin re-solve and certificate
/// check.
///
/// A quartic `V̂` (`degree_v = 4`) is synthesised in two stages: first the same spec with a
/// quadratic `V̂`, then the quartic; the generator keeps whichever certifies the larger `p`
/// (the quadratic on a tie: its funnel is an ellipse, projected exactly). The quartic programs
/// are larger and their alternation, from the same LQR start, can stall below what the
/// quadratic reaches (θ_r ≤ 0.9: 0.374 against 0.460), so `degree_v = 4` never certifies less
/// than `degree_v = 2`, at the cost of the quadratic's seconds. Starting the quartic from the
/// quadratic's certificate instead was measured and kept nothing of the quartic's gain where
/// it has one (`quadratic_drift`: 0.643 against 0.691 from the LQR start). A `V̂` that
/// depends on the reference (`degree_v_ref > 0`) runs against the reference-free one the same
/// way (`SimplerStage`): its larger programs stall lower on the pendulum (θ_r ≤ 0.5 with
/// `v_ref_states = ["theta_r", "omega_r"]`: 0.715 against 0.738). `simpler_first = false`
/// runs only the `V̂` the spec asks for. [`SynthesisResult::choices`] says which `V̂` the
/// generator has.
///
/// Fails only for malformed input (spec, dynamics), SDPs past the spec's size limits, or
/// solver setup errors; "no certificate at any `p`" is a successful result with
/// `generator = None` and the bracket.
pub fn synthesize(
    system: &System,
    spec: &SynthesisSpec,
    options: &SynthesisOptions,
    progress: &mut dyn FnMut(&ProgressEvent),
) -> Result<SynthesisResult> {
    let t0 = Instant::now();
    let (resolved, mut choices) = defaults::resolve(system, spec)?;
    let spec = &resolved;
    let mut f = Formulation::new(system, spec)?;
    f.contained = contains::resolve(&f, spec, options.base_dir.as_deref())?;
    choices.extend(f.choices.iter().cloned());
    if !choices.is_empty() {
        progress(&ProgressEvent::Chosen(choices.clone()));
    }
    if let Some(s) = &f.symmetry {
        progress(&ProgressEvent::Symmetry(s.describe()));
    }
    let size_estimate = SizeEstimate::new(&f, spec);
    size_estimate.check(spec)?;
    progress(&ProgressEvent::Planned(size_estimate.clone()));
    let mut sdps = Vec::new();
    let mut attempts = Vec::new();
    let mut setup_time = t0.elapsed();
    // The simpler V̂'s stage and its bisection, when the spec asks for a richer V̂.
    let first = match SimplerStage::of(spec) {
        Some(stage) => {
            progress(&ProgressEvent::Stage(format!(
                "a {} V̂ first ({}, every other key the same); the generator keeps whichever V̂ certifies more",
                stage.simple, stage.keys
            )));
            let t = Instant::now();
            let mut fs = Formulation::new(system, &stage.spec)?;
            fs.contained = contains::resolve(&fs, &stage.spec, options.base_dir.as_deref())?;
            setup_time += t.elapsed();
            let (mut b, setup) = run_bisection(&fs, &stage.spec, options, &mut sdps, progress)?;
            setup_time += setup;
            attempts.append(&mut b.attempts);
            Some((stage, b))
        }
        None => None,
    };
    let stage_sdps = sdps.len();
    let b = match first {
        // The simpler V̂ already holds the whole of R^max: the richer one cannot certify more.
        Some((stage, q)) if q.p_certified().is_some_and(|p| p >= spec.p_max) => {
            choices.push(format!(
                "V̂ {}: it certifies all of region_max (p = {:.4}), so the {} V̂ was not tried",
                stage.simple, spec.p_max, stage.rich
            ));
            q
        }
        first => {
            if let Some((stage, _)) = &first {
                progress(&ProgressEvent::Stage(format!("the {} V̂", stage.rich)));
            }
            let (mut b, setup) = run_bisection(&f, spec, options, &mut sdps, progress)?;
            setup_time += setup;
            attempts.append(&mut b.attempts);
            match first {
                Some((stage, q)) => {
                    let (kept, why) = better_of(q, b, (stage.simple, stage.rich));
                    choices.push(format!("{why} ({stage_sdps} + {} SDPs)", sdps.len() - stage_sdps));
                    kept
                }
                None => b,
            }
        }
    };
    let (generator, p_certified, region, margins) = match &b.best {
        Some((p, c)) => {
            let region = spec.region_at(*p);
            let g = FunnelGenerator {
                format: funnel_core::generator::GENERATOR_FORMAT.to_string(),
                name: options.name.clone().unwrap_or_else(|| system.name.clone()),
                system: SystemRef { name: system.name.clone(), spec: system.spec.source.clone() },
                error: system.error_map,
                state_vars: system.states.clone(),
                input_vars: system.inputs.clone(),
                ref_state_vars: system.reference.states.clone(),
                ref_input_vars: system.reference.inputs.clone(),
                error_vars: system.error_vars(),
                disturbance_vars: system.disturbances.clone(),
                time_varying: spec.horizon.is_some(),
                horizon: spec.horizon,
                v: c.v.clone(),
                beta: 1.0,
                k: c.k.clone(),
                region: match spec.horizon {
                    None => Region::constant(&region),
                    Some(h) => Region::new(
                        spec.region_at_t(*p)
                            .into_iter()
                            .map(|(name, lower, upper)| funnel_core::RegionBound { name, lower, upper })
                            .collect(),
                        Some(h),
                    )?,
                },
                input_bounds: system.input_bounds.clone(),
                disturbance_bounds: system.disturbance_bounds.clone(),
                tracking_bounds: spec.tracking.clone(),
                certificate: Certificate {
                    solver: "clarabel 0.11 (funnel-sos)".into(),
                    statuses: vec![c.status.clone()],
                    gamma: Some(c.gamma),
                    sos_check_passed: c.margins.iter().all(|(_, m)| *m > 0.0),
                    sos_margins: c.margins.iter().map(|(_, m)| *m).collect(),
                    check: Some(c.check),
                    monte_carlo: None,
                    shells: vec![],
                    proof: Some(c.proof.clone()),
                    digests: Default::default(),
                    extra: Default::default(),
                },
                extra: Default::default(),
            };
            g.validate()?;
            let mut g = g;
            g.seal();
            // Never hand out a generator whose certificate does not hold.
            let g = g.certificate.is_certified().then_some(g);
            (g, Some(*p), Some(region), c.margins.clone())
        }
        None => (None, None, None, Vec::new()),
    };
    Ok(SynthesisResult {
        generator,
        p_certified,
        p_failed: b.p_failed,
        region,
        margins,
        sdps,
        attempts,
        total_time: t0.elapsed(),
        setup_time,
        size_estimate,
        bisection_capped: b.capped,
        choices,
    })
}

/// The simpler or the richer `V̂`'s bisection (`SimplerStage`), whichever certified the larger
/// `p` (the simpler on a tie), and a line saying which and both `p`s, by the two names.
fn better_of(
    simple: bisection::BisectionResult,
    rich: bisection::BisectionResult,
    (simple_name, rich_name): (&str, &str),
) -> (bisection::BisectionResult, String) {
    let (ps, pr) = (simple.p_certified(), rich.p_certified());
    let show = |p: Option<f64>| p.map_or_else(|| "none".to_string(), |p| format!("{p:.4}"));
    if pr > ps {
        (rich, format!("V̂ {rich_name}: it certifies p = {}, the {simple_name} V̂ {}", show(pr), show(ps)))
    } else {
        (simple, format!("V̂ {simple_name}: it certifies p = {}, the {rich_name} V̂ {}", show(ps), show(pr)))
    }
}

/// The simpler `V̂` a richer one runs against, so that the richer never certifies less: a
/// quartic `V̂` (`degree_v = 4`) against the quadratic, a `V̂` that depends on the reference
/// (`degree_v_ref > 0`) against the reference-free one. The simpler is kept on a tie: its funnel
/// is an ellipse the planners project exactly, without an outer funnel.
struct SimplerStage {
    /// The spec of the simpler `V̂` (every other key the same).
    spec: SynthesisSpec,
    /// The keys that differ, as the progress line shows them.
    keys: &'static str,
    /// What the two `V̂` are called in the `chosen` line.
    simple: &'static str,
    rich: &'static str,
}

impl SimplerStage {
    /// `None` when the spec asks for no richer `V̂`, or turns the race off (`simpler_first`).
    fn of(spec: &SynthesisSpec) -> Option<SimplerStage> {
        let mut simple = spec.clone();
        if !spec.simpler_first {
            None
        } else if spec.degree_v > 2 {
            simple.degree_v = 2;
            Some(SimplerStage { spec: simple, keys: "degree_v = 2", simple: "quadratic", rich: "quartic" })
        } else if spec.degree_v_ref > 0 {
            simple.degree_v_ref = 0;
            simple.v_ref_states = None;
            Some(SimplerStage {
                spec: simple,
                keys: "degree_v_ref = 0",
                simple: "reference-free",
                rich: "reference-dependent",
            })
        } else {
            None
        }
    }
}

/// Compiles `f`'s programs (one pair per thread) and runs the bisection; returns it with the
/// time the programs took to compile.
fn run_bisection(
    f: &Formulation,
    spec: &SynthesisSpec,
    options: &SynthesisOptions,
    sdps: &mut Vec<SdpRecord>,
    progress: &mut dyn FnMut(&ProgressEvent),
) -> Result<(bisection::BisectionResult, Duration)> {
    let t0 = Instant::now();
    let mut steps = (0..options.thread_count())
        .map(|_| alternation::Steps::new(f, spec, &options.settings, options.cancel.clone()))
        .collect::<Result<Vec<_>>>()?;
    let setup = t0.elapsed();
    Ok((bisection::bisect(&mut steps, f, spec, sdps, progress)?, setup))
}

#[cfg(test)]
mod tests {
    use super::alternation::CertifiedSolution;
    use super::better_of;
    use super::bisection::BisectionResult;
    use funnel_core::generator::SosCheckLevel;
    use funnel_core::Polynomial;

    fn ended_at(p: Option<f64>, degree: u32) -> BisectionResult {
        let best = p.map(|p| {
            let v = Polynomial::var("e").pow(degree);
            (
                p,
                CertifiedSolution {
                    v,
                    k: vec![],
                    gamma: -1.0,
                    status: String::new(),
                    margins: vec![],
                    check: SosCheckLevel::Rigorous,
                    proof: funnel_core::Proof {
                        degree_v: degree,
                        degree_v_ref: 0,
                        decrease: funnel_core::SosPoint { layout: String::new(), values: vec![] },
                        containment: None,
                        keys: None,
                    },
                },
            )
        });
        BisectionResult { best, p_failed: None, attempts: vec![], capped: false }
    }

    #[test]
    fn the_generator_keeps_the_v_that_certifies_more_and_the_quadratic_on_a_tie() {
        let better_of = |a, b| better_of(a, b, ("quadratic", "quartic"));
        let degree = |b: &BisectionResult| b.best.as_ref().map(|(_, c)| c.v.degree());
        let (b, why) = better_of(ended_at(Some(0.46), 2), ended_at(Some(0.374), 4));
        assert_eq!(degree(&b), Some(2));
        assert_eq!(why, "V̂ quadratic: it certifies p = 0.4600, the quartic V̂ 0.3740");
        let (b, why) = better_of(ended_at(Some(0.641), 2), ended_at(Some(0.691), 4));
        assert_eq!(degree(&b), Some(4), "{why}");
        assert_eq!(degree(&better_of(ended_at(Some(0.5), 2), ended_at(Some(0.5), 4)).0), Some(2));
        // Either one alone certifying is kept; neither: no certificate, and the line says so.
        assert_eq!(degree(&better_of(ended_at(None, 2), ended_at(Some(0.1), 4)).0), Some(4));
        assert_eq!(degree(&better_of(ended_at(Some(0.1), 2), ended_at(None, 4)).0), Some(2));
        let (b, why) = better_of(ended_at(None, 2), ended_at(None, 4));
        assert!(b.best.is_none() && why.contains("none"), "{why}");
    }
}
