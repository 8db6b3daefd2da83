//! `funnel prove`: the proof of a generator file as it is ([`prove_generator`]).

use super::check::check_generator;
use super::derive::{derive, Derived};
use super::ProofFailure;
use crate::containment::quartic_checked;
use crate::problem::{KStep, MARGIN_CAP};
use crate::shell::ShellProgram;
use funnel_core::generator::SosCheckLevel;
use funnel_core::{FunnelGenerator, Proof, SosPoint};
use funnel_sos::sdp::SosSolver;
use funnel_sos::settings::SosSettings;

fn failed(e: impl std::fmt::Display) -> ProofFailure {
    ProofFailure::Derive(e.to_string())
}

/// The stages a file's `V̂` may come from, the likeliest first: the one its proof records, the
/// one its `V̂` shows (quartic terms, reference states), the spec's own.
fn stages(g: &FunnelGenerator) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    if let Some(p) = &g.certificate.proof {
        out.push((p.degree_v, p.degree_v_ref));
    }
    let quartic = g.v.degree() > 2 + u32::from(g.time_varying);
    let on_reference = g.ref_state_vars.iter().any(|x| g.v.depends_on(x));
    let spec_stage = g
        .system()
        .ok()
        .and_then(|s| {
            crate::spec::SynthesisSpec::from_system(&s).ok().and_then(|sp| crate::defaults::resolve(&s, &sp).ok())
        })
        .map(|(sp, _)| (sp.degree_v, sp.degree_v_ref));
    if let Some((dv, dvr)) = spec_stage {
        out.push((if quartic { dv } else { 2 }, if on_reference { dvr } else { 0 }));
        out.push((dv, dvr));
    }
    out.dedup();
    out
}

/// Certifies `g` as it is — its `V̂`, `β`, `K̂`, region and every shell's rate fixed — and
/// returns it with the proof attached, the certificate record rewritten from the new solve and
/// the file sealed; the result passes [`check_generator`] (that is checked before it is
/// returned). The Monte Carlo record is kept (it is about the same `V̂` and `K̂`).
///
/// For a file written before proofs were recorded, for one whose proof was made by another
/// version's formulation, or for a controller designed elsewhere. Fails, naming why, when the
/// file's `K̂` does not make `V̂` decrease on its region, or a shell does not hold at its rate.
pub fn prove_generator(g: &FunnelGenerator, settings: &SosSettings) -> Result<FunnelGenerator, ProofFailure> {
    g.validate().map_err(failed)?;
    let mut last = ProofFailure::NoProof;
    for (dv, dvr) in stages(g) {
        let d = match derive(g, dv, dvr, None) {
            Ok(d) => d,
            Err(
                e @ ProofFailure::Metadata {
                    field: "certificate.proof.degree_v" | "certificate.proof.degree_v_ref",
                    ..
                },
            ) => {
                last = e;
                continue;
            }
            Err(e) => return Err(e),
        };
        // A near-singular Gram or a residual just above λ_min at the given accuracy: once
        // more at a tighter one (the check, not the solver, decides either way).
        let tight = SosSettings {
            tol_gap_abs: settings.tol_gap_abs.min(1e-10),
            tol_gap_rel: settings.tol_gap_rel.min(1e-10),
            tol_feas: settings.tol_feas.min(1e-10),
            max_iter: settings.max_iter.max(400),
            ..settings.clone()
        };
        return prove_at(g, &d, dv, dvr, settings).or_else(|first| prove_at(g, &d, dv, dvr, &tight).map_err(|_| first));
    }
    Err(last)
}

fn prove_at(
    g: &FunnelGenerator,
    d: &Derived,
    degree_v: u32,
    degree_v_ref: u32,
    settings: &SosSettings,
) -> Result<FunnelGenerator, ProofFailure> {
    // The controller step's program with K̂ pinned to the file's: the pins are parameters and
    // scalar equalities added last, so the decision variables (and the layout the check
    // re-derives, taken before the pins) are those of the program without them.
    let (mut prog, form) = KStep::program(&d.f, &d.resolved).map_err(failed)?;
    let layout = prog.layout_digest();
    for (j, (k, fb)) in form.feedback().iter().zip(&d.feedback).enumerate() {
        let mut covered = 0;
        for (m, e) in k.terms() {
            let vars = e.decision_vars();
            let [v] = vars.as_slice() else { return Err(failed("a coefficient of K̂ is not one decision variable")) };
            let c = fb.coefficient(m.exponents());
            covered += usize::from(c != 0.0);
            let pin = prog.new_parameter(&format!("K.pin[{j}].{}", v.index()), c).map_err(failed)?;
            prog.add_scalar_equal(*v, pin).map_err(failed)?;
        }
        if fb.terms().filter(|(_, c)| *c != 0.0).count() != covered {
            return Err(ProofFailure::Form {
                field: "K",
                problem: format!(
                    "K̂ for input `{}` has a term outside the controller monomials the formulation certifies",
                    g.input_vars.get(j).map_or("?", String::as_str)
                ),
            });
        }
    }
    let mut solver = SosSolver::new(&prog, settings.clone()).map_err(failed)?;
    form.set(&mut solver, &d.v, &d.region).map_err(|e| ProofFailure::Form {
        field: "V",
        problem: format!("V̂/β or the region does not fit the certified form: {e}"),
    })?;
    form.set_minimize(&mut solver, -1e3).map_err(failed)?;
    let best = solver.solve().map_err(|e| failed(format!("the decrease SDP with the file's K̂: {e}")))?;
    let gamma_star = best.value(form.gamma());
    if gamma_star.is_nan() || gamma_star >= -d.resolved.feasibility_tol {
        return Err(ProofFailure::Gamma { gamma: Some(gamma_star) });
    }
    // The certificate solve at a γ with room both ways: the file's own γ first (what its K̂
    // was certified with), then fractions of the optimum. A Gram near-singular at one γ (the
    // rigorous check refuses it) may be clear of the boundary at another.
    let mut candidates: Vec<f64> =
        g.certificate.gamma.filter(|x| x.is_finite() && *x < 0.0 && *x >= gamma_star).into_iter().collect();
    candidates.extend([0.5, 0.25, 0.75].map(|c| c * gamma_star));
    let mut failure = None;
    let mut found = None;
    for gamma in candidates {
        form.set_certificate(&mut solver, gamma, MARGIN_CAP).map_err(failed)?;
        let cert = match solver.solve() {
            Ok(c) => c,
            Err(e) => {
                failure = Some(failed(format!("the certificate SDP with the file's K̂ at γ = {gamma:.4e}: {e}")));
                continue;
            }
        };
        match cert.certificate().failure() {
            None => {
                found = Some(cert);
                break;
            }
            Some(f) => {
                failure = Some(ProofFailure::Condition {
                    program: "decrease".into(),
                    constraint: f.constraint,
                    margin: f.margin,
                    cause: f.cause.to_string(),
                })
            }
        }
    }
    let Some(cert) = found else { return Err(failure.unwrap_or(ProofFailure::NoProof)) };
    let containment = if d.f.degree_v > 2 {
        let (_, proved, point) = quartic_checked(&d.f, &d.v, settings).map_err(failed)?;
        if !proved {
            return Err(ProofFailure::Containment);
        }
        point
    } else {
        None
    };
    let mut out = g.clone();
    for (i, sh) in out.certificate.shells.iter_mut().enumerate() {
        let bx = sh.region.at(0.0);
        let sp =
            ShellProgram::new(&d.system, &d.spec, g, sh.level, &bx).map_err(|e| failed(format!("shell {i}: {e}")))?;
        let mut solver = SosSolver::new(&sp.program, settings.clone()).map_err(failed)?;
        sp.region_params.set(&mut solver, &sp.region).map_err(failed)?;
        let cert = sp
            .certificate_solve(&mut solver, -sh.rate)
            .map_err(|why| failed(format!("shell {i} (level {}) at its rate {}: {why}", sh.level, sh.rate)))?;
        sh.check = SosCheckLevel::Rigorous;
        sh.sos_margins = cert.certificate().sos.iter().map(|c| c.margin).collect();
        sh.proof = Some(SosPoint { layout: sp.program.layout_digest(), values: cert.values().to_vec() });
    }
    let c = &mut out.certificate;
    c.solver = "clarabel 0.11 (funnel-sos, funnel prove)".into();
    c.statuses = vec![cert.status().to_string()];
    c.gamma = Some(cert.value(form.gamma()));
    c.check = Some(SosCheckLevel::Rigorous);
    c.proof = Some(Proof {
        degree_v,
        degree_v_ref,
        decrease: SosPoint { layout, values: cert.values().to_vec() },
        containment,
        keys: Some(d.resolved.formulation_keys()),
    });
    c.sos_margins = cert.certificate().sos.iter().map(|x| x.margin).collect();
    c.sos_check_passed = true;
    out.seal();
    // The record says what the re-check found.
    let report = check_generator(&out)?;
    let c = &mut out.certificate;
    c.sos_margins = report.conditions.iter().map(|x| x.margin).collect();
    c.sos_check_passed = c.sos_margins.iter().all(|m| *m > 0.0);
    out.seal();
    check_generator(&out)?;
    Ok(out)
}
