//! Bilinear alternation at a fixed region scale `p` (docs/GUIDE.md §3 describes the synthesis).
//!
//! Start from a `V̂` (the LQR quadratic, or the best certified `V̂` of a smaller `p`); then
//! repeat: the **K̂ step** (minimise `γ` over `K̂`, `λ`, multipliers with `V̂` fixed) and the
//! **V̂ step** (minimise `γ` over `V̂` and the box multipliers with `K̂`, `λ`, `σ±` fixed, under
//! the tracking LMIs and the conditioning cap). Both are monotone: each step's optimum is
//! feasible for the next. Stop when `γ < −feasibility_tol` (then the **margin re-solve**: the
//! K̂ step again with `γ` fixed at `γ*/2` and the smallest eigenvalue of every constraint Gram
//! matrix maximised, and the certificate check — every Gram matrix's smallest eigenvalue above
//! the bound on its coefficient-matching residual in floating point, then the rigorous check of
//! [`funnel_sos::certificate`] and of the tracking LMIs ([`quadratic_proved`]) — decides) or when an iteration
//! improves `γ` by less than the stall tolerance. Where it stalls close to a certificate
//! (`γ < shape_search_gap`), the **shape search** ([`super::shape`]) looks for a better `V̂`.

pub use super::containment::{quadratic_margins, quadratic_proved};
use super::problem::{Formulation, KStep, KStepResult, VStep, MARGIN_CAP};
use super::spec::SynthesisSpec;
use super::{ProgressEvent, SdpRecord, StepKind};
use crate::error::Result;
use funnel_core::generator::SosCheckLevel;
use funnel_core::{Polynomial, Proof, SosPoint, TimePolynomial};
use funnel_sos::settings::SosSettings;
use funnel_sos::solution::{SolveInfo, SosSolution};
use std::time::Duration;

/// A certified solution at one `p`.
#[derive(Clone, Debug)]
pub struct CertifiedSolution {
    /// `V̂ = eᵀPe`.
    pub v: Polynomial,
    /// `K̂` (total input).
    pub k: Vec<Polynomial>,
    /// `γ` of the margin re-solve.
    pub gamma: f64,
    /// Solver status of the certificate SDP.
    pub status: String,
    /// Names and margins of every check: Gram blocks of the certificate SDP, then the tracking
    /// LMIs and `λ_min(P)` of the final `V̂`.
    pub margins: Vec<(String, f64)>,
    /// The check the certificate passed: [`SosCheckLevel::Rigorous`] when every Gram block of
    /// the certificate SDP passed the rigorous check and the tracking LMIs and `P ≻ 0` were
    /// proved by the verified Cholesky test ([`quadratic_proved`]). A solution is only accepted
    /// as certified then, so this is always `Rigorous`; it is recorded in the generator file.
    pub check: SosCheckLevel,
    /// What re-proves it without a solver: the certified points of the certificate SDP and
    /// (for a quartic `V̂`) of the containment program, with the formulation's degrees.
    pub proof: Proof,
}

/// The outcome of the alternation at one `p`.
#[derive(Clone, Debug)]
pub struct AttemptOutcome {
    /// The region scale.
    pub p: f64,
    /// The certified solution, if any.
    pub certified: Option<CertifiedSolution>,
    /// Best `γ` reached.
    pub best_gamma: f64,
    /// Why the attempt ended.
    pub reason: String,
    /// The `V̂` whose K̂ step reached the lowest `γ` in this attempt (alternation or shape
    /// search): a start for the next `p` of the bisection.
    pub best_v: Option<Polynomial>,
}

impl AttemptOutcome {
    /// Whether the attempt ended close to a certificate, best `γ < gap` (the spec's
    /// `shape_search_gap`): where the shape search runs, and what the bisection calls a near
    /// miss. An attempt that broke off (`γ` NaN) is not one.
    pub fn near_miss(&self, gap: f64) -> bool {
        self.best_gamma < gap
    }

    /// An attempt at `p` that ended without a certificate, its best `γ` and why; `best_v` is
    /// filled in by [`attempt`].
    fn failed(p: f64, best_gamma: f64, reason: impl Into<String>) -> Self {
        AttemptOutcome { p, certified: None, best_gamma, reason: reason.into(), best_v: None }
    }
}

/// The compiled programs of one synthesis.
pub struct Steps {
    /// The K̂ step.
    pub kstep: KStep,
    /// The V̂ step.
    pub vstep: VStep,
    /// Raised to stop the synthesis after the SDP in progress.
    pub cancel: Option<funnel_core::CancelFlag>,
    /// The settings of the certificate solve.
    settings: SosSettings,
}

/// How accurately an SDP is solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accuracy {
    /// The alternation's K̂ and V̂ steps and the shape search: they only score `V̂`, `K̂` and
    /// `γ` (to about 1e-6) for the next step, and every certificate comes from a margin
    /// re-solve at full accuracy, so gaps of 1e-6 and a feasibility tolerance of 1e-7 save
    /// interior-point iterations and lose nothing.
    Scoring,
    /// The margin re-solve, whose solution is the certificate: the settings as given.
    Certificate,
}

impl Steps {
    /// Compiles both programs.
    pub fn new(
        f: &Formulation,
        spec: &SynthesisSpec,
        settings: &SosSettings,
        cancel: Option<funnel_core::CancelFlag>,
    ) -> Result<Steps> {
        Ok(Steps {
            kstep: KStep::new(f, spec, settings)?,
            vstep: VStep::new(f, spec, settings)?,
            cancel,
            settings: settings.clone(),
        })
    }

    /// Sets the accuracy of the next solves of both programs.
    pub fn set_accuracy(&mut self, accuracy: Accuracy) {
        let mut s = self.settings.clone();
        if accuracy == Accuracy::Scoring {
            s.tol_gap_abs = s.tol_gap_abs.max(1e-6);
            s.tol_gap_rel = s.tol_gap_rel.max(1e-6);
            s.tol_feas = s.tol_feas.max(1e-7);
        }
        self.kstep.solver.set_settings(s.clone());
        self.vstep.solver.set_settings(s);
    }
}

fn time_of(info: &SolveInfo) -> Duration {
    info.assembly_time + info.setup_time + info.solve_time + info.check_time
}

fn record_of(step: StepKind, p: f64, iteration: u32, r: &Result<(SosSolution, f64)>) -> SdpRecord {
    match r {
        Ok((sol, g)) => SdpRecord {
            step,
            p,
            iteration,
            gamma: Some(*g),
            time: time_of(sol.info()),
            sizes: sol.info().sizes.clone(),
            iterations: sol.info().iterations,
            status: sol.status().to_string(),
            certified: sol.certified(),
        },
        Err(e) => SdpRecord {
            step,
            p,
            iteration,
            gamma: None,
            time: e.info().map(time_of).unwrap_or_default(),
            sizes: e.info().map(|i| i.sizes.clone()).unwrap_or_default(),
            iterations: e.info().map_or(0, |i| i.iterations),
            status: e.info().map_or_else(|| "error".to_string(), |i| i.status.to_string()),
            certified: false,
        },
    }
}

/// What every SDP of one attempt at a region scale `p` shares: the compiled programs, the
/// formulation and the spec, the region at `p`, and where its records and progress go.
struct Attempt<'a> {
    steps: &'a mut Steps,
    f: &'a Formulation,
    spec: &'a SynthesisSpec,
    p: f64,
    region: Vec<(String, TimePolynomial, TimePolynomial)>,
    records: &'a mut Vec<SdpRecord>,
    progress: &'a mut dyn FnMut(&ProgressEvent),
}

/// What the alternation hands from one run to the next within an attempt.
struct Carry {
    /// The last `V̂` it used.
    last: Polynomial,
    /// The `V̂` whose K̂ step reached the lowest `γ`, with that `γ`.
    best_v: Option<(Polynomial, f64)>,
    /// The last run stopped early to hand over to the shape search.
    handed_over: bool,
}

impl Attempt<'_> {
    /// Reports one SDP of this attempt, recorded as `kind`, to the progress callback and keeps
    /// its record; then stops the synthesis if it was cancelled (every SDP passes here, so a
    /// cancel is seen within one SDP's time).
    fn report(&mut self, kind: StepKind, iteration: u32, r: &Result<(SosSolution, f64)>) -> Result<()> {
        let rec = record_of(kind, self.p, iteration, r);
        (self.progress)(&ProgressEvent::Sdp(rec.clone()));
        self.records.push(rec);
        if self.steps.cancel.as_ref().is_some_and(|c| c.is_cancelled()) {
            return Err(crate::error::SynthError::Interrupted);
        }
        Ok(())
    }

    /// One K̂-step SDP minimising `γ` with `V̂ = v`, recorded as `kind`. The outer error is a
    /// malformed parameter; the inner one the solve's own outcome.
    fn kstep(&mut self, v: &Polynomial, kind: StepKind, iteration: u32) -> Result<Result<(SosSolution, KStepResult)>> {
        self.steps.kstep.set(v, &self.region, -1e3)?;
        let r = self.steps.kstep.solve();
        let rr = r.as_ref().map(|(s, k)| (s.clone(), k.gamma)).map_err(Clone::clone);
        self.report(kind, iteration, &rr)?;
        Ok(r)
    }
}

/// Runs the alternation at `p` from `v0`, recording every SDP; when it ends without a
/// certificate but close to one (`γ < shape_search_gap`), searches `V̂`'s shape
/// ([`super::shape`]) and, if a shape reaches `γ < 0`, alternates once more from it.
///
/// `starts` are candidate first `V̂`s (e.g. the certified `V̂` of a smaller `p` and the best
/// `V̂` of a failed larger one); the alternation starts from the first, or from another whose
/// K̂ step reaches a lower `γ` (one extra SDP per extra candidate).
pub fn attempt(
    steps: &mut Steps,
    f: &Formulation,
    spec: &SynthesisSpec,
    p: f64,
    starts: &[Polynomial],
    records: &mut Vec<SdpRecord>,
    progress: &mut dyn FnMut(&ProgressEvent),
) -> Result<AttemptOutcome> {
    let Some(first) = starts.first() else {
        return Err(crate::error::SynthError::Spec("attempt: no starting V̂".into()));
    };
    steps.set_accuracy(Accuracy::Scoring);
    let region = spec.region_at_t(p);
    let mut a = Attempt { steps, f, spec, p, region, records, progress };
    let mut v0 = first.clone();
    let mut pre = None;
    if starts.len() > 1 {
        let mut best = f64::INFINITY;
        for v in starts {
            let r = a.kstep(v, StepKind::Controller, 0)?;
            let g = r.as_ref().map_or(f64::INFINITY, |(_, k)| k.gamma);
            if pre.is_none() || g < best {
                best = g;
                v0 = v.clone();
                pre = Some(r);
            }
        }
    }
    let mut carry = Carry { last: v0.clone(), best_v: None, handed_over: false };
    let mut out = a.alternate(&v0, &mut carry, pre, true)?;
    if out.certified.is_some() || spec.shape_search == 0 || f.horizon.is_some() || !out.near_miss(spec.shape_search_gap)
    {
        out.best_v = carry.best_v.map(|(v, _)| v);
        return Ok(out);
    }
    let last = carry.last.clone();
    let Some((v, g)) = a.search_shape(&last, out.best_gamma)? else {
        out.best_v = carry.best_v.map(|(v, _)| v);
        return Ok(out);
    };
    if g >= out.best_gamma && carry.handed_over {
        // The shape search found nothing better than the alternation, which had handed over
        // early: let the alternation go on (measured on the vehicle, where it does certify).
        let mut again = a.alternate(&last, &mut carry, None, false)?;
        again.best_gamma = again.best_gamma.min(out.best_gamma);
        again.best_v = carry.best_v.map(|(v, _)| v);
        return Ok(again);
    }
    if g >= -spec.feasibility_tol {
        let keep = carry.best_v.filter(|(_, bg)| *bg <= g).map_or(v, |(bv, _)| bv);
        return Ok(AttemptOutcome {
            best_gamma: out.best_gamma.min(g),
            reason: format!("{}; shape search reached γ = {g:.4e}", out.reason),
            best_v: Some(keep),
            ..out
        });
    }
    let mut again = a.alternate(&v, &mut carry, None, true)?;
    again.best_gamma = again.best_gamma.min(out.best_gamma).min(g);
    if again.certified.is_some() {
        again.reason = "certified after the shape search".into();
    }
    again.best_v = carry.best_v.map(|(v, _)| v);
    Ok(again)
}

impl Attempt<'_> {
    /// The shape search at `p` from the quadratic `v`: the best `(V̂, γ)` it found (`None` if
    /// there is no shape to search).
    fn search_shape(&mut self, v: &Polynomial, alternation_gamma: f64) -> Result<Option<(Polynomial, f64)>> {
        let (f, spec) = (self.f, self.spec);
        // With P(x_r) the search moves P at the region's centre; its candidates are constant
        // shapes, and the alternation from the best one brings the dependence back.
        let centre: Vec<(String, f64)> = super::containment::reference_box(f, &self.region)
            .iter()
            .map(|(x, iv)| (x.to_string(), iv.mid()))
            .collect();
        let v = &f.v_at_reference(v, &centre);
        let Some(space) = super::shape::ShapeSpace::new(f, v, spec.max_condition) else { return Ok(None) };
        // Scoring a shape needs γ to ~1e-5, not a certificate.
        self.steps.set_accuracy(Accuracy::Scoring);
        let mut iteration = 0;
        let mut failure: Option<crate::error::SynthError> = None;
        let mut best: Option<(Polynomial, f64)> = None;
        let mut cost = |theta: &[f64]| -> f64 {
            let Some(pm) = space.matrix(theta) else { return f64::INFINITY };
            let Ok(vq) = f.symmetrize(&f.quadratic(&pm)).with_vars(&f.vvars) else { return f64::INFINITY };
            let vq = f.with_quartic_floor(&vq);
            let r = match self.kstep(&vq, StepKind::Shape, iteration) {
                Ok(r) => r,
                Err(e) => {
                    failure.get_or_insert(e);
                    return f64::INFINITY;
                }
            };
            iteration += 1;
            match r {
                Ok((_, k)) => {
                    if best.as_ref().is_none_or(|(_, g)| k.gamma < *g) {
                        best = Some((vq, k.gamma));
                    }
                    k.gamma
                }
                Err(e) if e.info().is_some() => f64::INFINITY,
                Err(e) => {
                    failure.get_or_insert(e);
                    f64::INFINITY
                }
            }
        };
        // Initial simplex steps of 1 in X (a factor e on a squared axis length, or a rotation of
        // about 0.5 rad): large steps find a certifying shape in fewer SDPs. Measured on the
        // pendulum (θ_r ≤ 0.5): step 0.15 → 127 SDPs, 0.3 → 104, 0.6 → 84, 1.0 → 72, 1.5 → 76,
        // the same bound 0.738 every time.
        let x0 = vec![0.0; space.dim()];
        super::shape::nelder_mead(&x0, 1.0, spec.shape_search, -spec.feasibility_tol, alternation_gamma, &mut cost);
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(best)
    }
}

/// Where the rounds' `γ`s are heading, if they will not reach `target`: with the last two
/// improvements `Δ₁ > Δ₂ > 0` shrinking by `r = Δ₂/Δ₁`, the rounds to come add at most about
/// `Δ₂ r/(1 − r)` (a geometric tail); the attempt is hopeless when even twice that leaves
/// `γ > target`. Returns the projected limit `γ − Δ₂ r/(1 − r)` then.
///
/// Measured on the vehicle (the lumped ball): attempts that failed after 9–12 SDPs stop after
/// 5–7, and no attempt that certified is stopped (their improvements do not shrink that fast
/// above 0).
pub(super) fn converges_above(rounds: &[f64], target: f64) -> Option<f64> {
    let [.., a, b, c] = rounds else { return None };
    let (d1, d2) = (a - b, b - c);
    if !(d1 > 0.0 && d2 > 0.0 && d2 < d1) {
        return None;
    }
    let r = d2 / d1;
    let tail = d2 * r / (1.0 - r);
    (c - 2.0 * tail > target).then_some(c - tail)
}

impl Attempt<'_> {
    /// The alternation proper (see the module docs) from `v0`, the K̂ step of `first` already
    /// solved if given; `carry.last` ends as the last `V̂` it used, `carry.best_v` as the best so
    /// far, `carry.handed_over` says whether it stopped early for the shape search (only with
    /// `may_hand_over`).
    fn alternate(
        &mut self,
        v0: &Polynomial,
        carry: &mut Carry,
        mut first: Option<Result<(SosSolution, KStepResult)>>,
        may_hand_over: bool,
    ) -> Result<AttemptOutcome> {
        let (f, spec, p) = (self.f, self.spec, self.p);
        let mut v = v0.clone();
        let mut best = f64::INFINITY;
        // γ of every round's K̂ step.
        let mut rounds: Vec<f64> = Vec::new();
        let stall_abs = 0.02 * spec.feasibility_tol.max(1e-4) + 1e-4;
        // Near a certificate with the shape search available, hand over as soon as a round closes
        // less than a quarter of the remaining gap to γ = −feasibility_tol: the shape search needs
        // ~5–15 SDPs, a slow alternation many more.
        let handover = may_hand_over && spec.shape_search > 0 && f.horizon.is_none();
        let stall = |g: f64| {
            if handover && g < spec.shape_search_gap {
                stall_abs.max(0.25 * (g + spec.feasibility_tol))
            } else {
                stall_abs
            }
        };
        for it in 0..spec.max_iterations {
            let r = match first.take() {
                // The caller already solved (and recorded) this K̂ step.
                Some(r) => r,
                None => self.kstep(&v, StepKind::Controller, it)?,
            };
            let (_, kr) = match r {
                Ok(x) => x,
                Err(e) if e.info().is_some() => {
                    return Ok(AttemptOutcome::failed(p, best, format!("K̂ step failed: {e}")))
                }
                Err(e) => return Err(e),
            };
            let improvement = best - kr.gamma;
            best = best.min(kr.gamma);
            rounds.push(kr.gamma);
            if carry.best_v.as_ref().is_none_or(|(_, g)| kr.gamma < *g) {
                carry.best_v = Some((v.clone(), kr.gamma));
            }
            if kr.gamma < -spec.feasibility_tol {
                // Margin re-solve at γ*/2.
                self.steps.kstep.set(&v, &self.region, -1e3)?;
                self.steps.kstep.set_certificate(0.5 * kr.gamma, MARGIN_CAP)?;
                self.steps.set_accuracy(Accuracy::Certificate);
                let m = self.steps.kstep.solve();
                self.steps.set_accuracy(Accuracy::Scoring);
                let mr = m.as_ref().map(|(s, k)| (s.clone(), k.gamma)).map_err(Clone::clone);
                self.report(StepKind::Margin, it, &mr)?;
                if let Ok((sol, km)) = m {
                    let mut margins: Vec<(String, f64)> =
                        sol.certificate().sos.iter().map(|c| (c.name.clone(), c.margin)).collect();
                    // A robust certificate: every Gram block clear of the PSD boundary.
                    let robust = margins.iter().all(|(_, m)| *m >= spec.min_gram_margin);
                    let eq_ok = sol.certificate().equalities.iter().all(|c| c.passed)
                        && sol.certificate().scalars.iter().all(|c| c.passed);
                    let (containment, proved, containment_point) =
                        super::containment::containment_checked(f, &v, &self.region, &self.steps.settings)?;
                    margins.extend(containment);
                    // The funnels of other generators it must contain: margins, and the proof.
                    margins.extend(crate::contains::margins(f, &v, &self.region));
                    let proved = proved && crate::contains::proved(f, &v, &self.region);
                    // `certified()` includes the rigorous check of every Gram block.
                    let ok = sol.certified()
                        && robust
                        && eq_ok
                        && km.gamma < 0.0
                        && margins.iter().all(|(_, m)| *m > 0.0)
                        && proved;
                    if ok {
                        return Ok(AttemptOutcome {
                            p,
                            certified: Some(CertifiedSolution {
                                v: v.clone(),
                                k: f.total_k(&km.k),
                                gamma: km.gamma,
                                status: sol.status().to_string(),
                                margins,
                                check: SosCheckLevel::Rigorous,
                                proof: Proof {
                                    degree_v: f.degree_v,
                                    degree_v_ref: f.degree_v_ref,
                                    decrease: SosPoint {
                                        layout: self.steps.kstep.solver.program().layout_digest(),
                                        values: sol.values().to_vec(),
                                    },
                                    containment: containment_point,
                                    keys: Some(spec.formulation_keys()),
                                },
                            }),
                            best_gamma: best,
                            reason: "certified".into(),
                            best_v: None,
                        });
                    }
                }
            } else if it > 0 && improvement < stall(kr.gamma) {
                carry.handed_over = improvement >= stall_abs;
                return Ok(AttemptOutcome::failed(
                    p,
                    best,
                    format!("stalled at γ = {:.4e} (improvement {improvement:.2e})", kr.gamma),
                ));
            } else if let Some(limit) = converges_above(&rounds, -spec.feasibility_tol) {
                return Ok(AttemptOutcome::failed(
                    p,
                    best,
                    format!("converging to γ ≈ {limit:.4e} > 0 (γ = {:.4e})", kr.gamma),
                ));
            }
            self.steps.vstep.set(&kr, &self.region, -1e3)?;
            let r = self.steps.vstep.solve();
            let rr = r.as_ref().map(|(s, g, _)| (s.clone(), *g)).map_err(Clone::clone);
            self.report(StepKind::Lyapunov, it, &rr)?;
            match r {
                Ok((_, g, vn)) => {
                    let gain = kr.gamma - g;
                    best = best.min(g);
                    v = vn;
                    carry.last = v.clone();
                    // A V̂ step that barely moved cannot give the next K̂ step room: stop here
                    // rather than spend one more SDP to confirm the stall.
                    if g >= -spec.feasibility_tol && gain < stall(g) {
                        carry.handed_over = gain >= stall_abs;
                        return Ok(AttemptOutcome::failed(
                            p,
                            best,
                            format!("stalled at γ = {g:.4e} (V̂ step improved by {gain:.2e})"),
                        ));
                    }
                }
                Err(e) if e.info().is_some() => {
                    return Ok(AttemptOutcome::failed(p, best, format!("V̂ step failed: {e}")))
                }
                Err(e) => return Err(e),
            }
        }
        Ok(AttemptOutcome::failed(
            p,
            best,
            format!("no certificate after {} iterations (best γ = {best:.4e})", spec.max_iterations),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::converges_above;

    #[test]
    fn a_geometric_approach_to_a_positive_limit_is_hopeless() {
        // γ = 0.1 + 0.1·2⁻ᵏ: improvements halve, the limit is 0.1.
        let g: Vec<f64> = (0..4).map(|k| 0.1 + 0.1 * 0.5f64.powi(k)).collect();
        let limit = converges_above(&g, -1e-3).expect("hopeless");
        assert!((limit - 0.1).abs() < 1e-12, "{limit}");
        // Too few rounds to tell.
        assert_eq!(converges_above(&g[..2], -1e-3), None);
    }

    #[test]
    fn rounds_that_may_still_cross_zero_go_on() {
        // Limit 0.06 − 0.04 = 0.02, but twice the tail reaches −0.02 < −1e-3: the next rounds
        // may still reach a certificate.
        assert_eq!(converges_above(&[0.18, 0.1, 0.06], -1e-3), None);
        // Improvements that do not shrink (or grow) say nothing about a limit.
        assert_eq!(converges_above(&[0.3, 0.2, 0.1], -1e-3), None);
        assert_eq!(converges_above(&[0.3, 0.25, 0.1], -1e-3), None);
        // A round that got worse.
        assert_eq!(converges_above(&[0.3, 0.2, 0.25], -1e-3), None);
        // Twice the tail still above the target: stop; the limit itself is reported.
        let l = converges_above(&[0.2, 0.1, 0.09], -1e-3).expect("hopeless");
        assert!((l - (0.09 - 0.01 * 0.1 / 0.9)).abs() < 1e-12, "{l}");
    }
}
