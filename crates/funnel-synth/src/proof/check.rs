//! `funnel check`: a generator's proof re-verified without a solver ([`check_generator`]).

use super::derive::{derive, Derived};
use super::ProofFailure;
use crate::containment::{quadratic_proved, quartic_program};
use crate::problem::{KStep, MARGIN_CAP};
use crate::shell::ShellProgram;
use funnel_core::{CoreError, FunnelGenerator, NamedBox, Polynomial, SosPoint};
use funnel_sos::settings::SosSettings;
use funnel_sos::{AffinePolynomial, SosProgram};
use std::time::{Duration, Instant};

/// One condition that was re-checked.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedCondition {
    /// The program (`decrease`, `containment`, `shell 0 (level 0.5)`).
    pub program: String,
    /// The constraint (a Gram block or a multiplier) or the matrix inequality.
    pub name: String,
    /// Its margin, `λ_min(Q) − N·max|residual|` (positive: proved).
    pub margin: f64,
}

/// What a passing check re-verified.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ProofReport {
    /// Every condition, in order: the decrease program's, then the containment's, then every
    /// shell's.
    pub conditions: Vec<CheckedCondition>,
    /// How many programs were re-derived and checked.
    pub programs: usize,
    /// Wall time of the whole check (derivation included).
    pub time: Duration,
}

impl ProofReport {
    /// The smallest margin of any condition (`+∞` without SOS conditions).
    pub fn min_margin(&self) -> f64 {
        self.conditions.iter().map(|c| c.margin).fold(f64::INFINITY, f64::min)
    }
}

/// Re-verifies a generator's proof (see the module doc of [`super`]): `Ok` with what was
/// checked, or the first obligation that fails.
///
/// Order: the seal (an edited field is named), the proof's presence, `γ < 0` and the Monte
/// Carlo record, the metadata against the spec, then every program — the decrease condition
/// with the input limits, the containment, each shell.
pub fn check_generator(g: &FunnelGenerator) -> Result<ProofReport, ProofFailure> {
    let started = Instant::now();
    g.validate().map_err(|e| ProofFailure::Derive(e.to_string()))?;
    g.check_seal().map_err(|e| match e {
        CoreError::Tampered { field } => ProofFailure::Tampered { field },
        other => ProofFailure::Derive(other.to_string()),
    })?;
    if !g.is_sealed() {
        return Err(ProofFailure::Unsealed);
    }
    let proof = g.certificate.proof.as_ref().ok_or(ProofFailure::NoProof)?;
    let gamma = match g.certificate.gamma {
        Some(x) if x.is_finite() && x < 0.0 => x,
        other => return Err(ProofFailure::Gamma { gamma: other }),
    };
    if let Some(mc) = &g.certificate.monte_carlo {
        if mc.funnel_escapes > 0 || mc.tracking_escapes > 0 {
            return Err(ProofFailure::MonteCarlo {
                funnel_escapes: mc.funnel_escapes,
                tracking_escapes: mc.tracking_escapes,
            });
        }
    }
    let d = derive(g, proof.degree_v, proof.degree_v_ref, proof.keys.as_ref())?;
    let tol = SosSettings::default().check_tol;
    let mut report = ProofReport::default();

    // The decrease condition and the input limits: the controller step's certificate program.
    let (mut prog, form) = KStep::program(&d.f, &d.resolved).map_err(|e| ProofFailure::Derive(e.to_string()))?;
    form.set(&mut prog, &d.v, &d.region).map_err(|e| ProofFailure::Form {
        field: "V",
        problem: format!("V̂/β or the region does not fit the certified form: {e}"),
    })?;
    form.set_certificate(&mut prog, gamma, MARGIN_CAP).map_err(|e| ProofFailure::Derive(e.to_string()))?;
    let mut x = point_values(&prog, &proof.decrease, "decrease")?;
    x[form.gamma().index()] = gamma;
    substitute_feedback(&mut x, form.feedback(), &d.feedback, g)?;
    checked(&prog, &x, tol, "decrease", &mut report)?;

    containment(&d, proof.containment.as_ref(), tol, &mut report)?;

    for (i, sh) in g.certificate.shells.iter().enumerate() {
        let name = format!("shell {i} (level {})", sh.level);
        let point = sh.proof.as_ref().ok_or(ProofFailure::NoProof)?;
        let bx: NamedBox = sh.region.at(0.0);
        let sp = ShellProgram::new(&d.system, &d.spec, g, sh.level, &bx)
            .map_err(|e| ProofFailure::Derive(format!("{name}: {e}")))?;
        let mut prog = sp.program;
        sp.region_params.set(&mut prog, &sp.region).map_err(|e| ProofFailure::Derive(e.to_string()))?;
        sp.objective
            .set_certificate(&mut prog, -sh.rate, MARGIN_CAP)
            .map_err(|e| ProofFailure::Derive(format!("{name}: rate {}: {e}", sh.rate)))?;
        let mut x = point_values(&prog, point, &name)?;
        x[sp.objective.gamma.index()] = -sh.rate;
        checked(&prog, &x, tol, &name, &mut report)?;
    }
    // What the file says must agree with what it proves.
    let c = &g.certificate;
    if !c.sos_check_passed {
        return Err(ProofFailure::Record("`certificate.sos_check_passed` is false".into()));
    }
    if c.check != Some(funnel_core::generator::SosCheckLevel::Rigorous) {
        return Err(ProofFailure::Record(format!("`certificate.check` is {:?}, not \"rigorous\"", c.check)));
    }
    if c.sos_margins.is_empty() || c.sos_margins.iter().any(|m| m.is_nan() || *m <= 0.0) {
        return Err(ProofFailure::Record(
            "`certificate.sos_margins` is empty or has a margin that is not positive".into(),
        ));
    }
    if let Some((i, _)) = c.shells.iter().enumerate().find(|(_, s)| !s.is_certified()) {
        return Err(ProofFailure::Record(format!("shell {i} does not claim a rigorous certificate")));
    }
    report.time = started.elapsed();
    Ok(report)
}

/// The containment of `{V̂ ≤ 1}` in the tracking box and `V̂ ≻ 0`: proved from `V̂` directly for
/// a quadratic `V̂`, by its own program's stored point for a quartic one.
fn containment(d: &Derived, point: Option<&SosPoint>, tol: f64, report: &mut ProofReport) -> Result<(), ProofFailure> {
    if d.f.degree_v > 2 {
        let point = point.ok_or(ProofFailure::NoProof)?;
        let prog = quartic_program(&d.f, &d.v).map_err(|e| ProofFailure::Form {
            field: "V",
            problem: format!("the quartic V̂ does not fit the certified form: {e}"),
        })?;
        let x = point_values(&prog, point, "containment")?;
        checked(&prog, &x, tol, "containment", report)
    } else {
        report.programs += 1;
        if quadratic_proved(&d.f, &d.v, &d.region) {
            report.conditions.extend(
                crate::containment::quadratic_margins(&d.f, &d.v, &d.region)
                    .into_iter()
                    .map(|(name, margin)| CheckedCondition { program: "containment".into(), name, margin }),
            );
            Ok(())
        } else {
            Err(ProofFailure::Containment)
        }
    }
}

/// The stored values, if they belong to a program of `prog`'s layout.
fn point_values(prog: &SosProgram, point: &SosPoint, program: &str) -> Result<Vec<f64>, ProofFailure> {
    if point.layout != prog.layout_digest() || point.values.len() != prog.num_variables() {
        return Err(ProofFailure::Layout { program: program.to_string() });
    }
    Ok(point.values.clone())
}

/// Overwrites the stored coefficients of the searched feedback with the file's `K̂` (less its
/// feed-forward): the check is about the file's controller, whatever values were stored.
fn substitute_feedback(
    x: &mut [f64],
    searched: &[AffinePolynomial],
    feedback: &[Polynomial],
    g: &FunnelGenerator,
) -> Result<(), ProofFailure> {
    for (j, (k, fb)) in searched.iter().zip(feedback).enumerate() {
        let mut covered = 0;
        for (m, e) in k.terms() {
            let vars = e.decision_vars();
            let [v] = vars.as_slice() else {
                return Err(ProofFailure::Derive("a coefficient of K̂ is not one decision variable".into()));
            };
            let c = fb.coefficient(m.exponents());
            if c != 0.0 {
                covered += 1;
            }
            x[v.index()] = c;
        }
        let nonzero = fb.terms().filter(|(_, c)| *c != 0.0).count();
        if nonzero != covered {
            return Err(ProofFailure::Form {
                field: "K",
                problem: format!(
                    "K̂ for input `{}` has a term outside the certified controller's monomials",
                    g.input_vars.get(j).map_or("?", String::as_str)
                ),
            });
        }
    }
    Ok(())
}

/// Checks `prog` at `x` and records its conditions, or names the first that fails.
fn checked(
    prog: &SosProgram,
    x: &[f64],
    tol: f64,
    program: &str,
    report: &mut ProofReport,
) -> Result<(), ProofFailure> {
    let cert = prog.check_point(x, tol).map_err(|e| ProofFailure::Derive(format!("{program}: {e}")))?;
    report.programs += 1;
    if let Some(fail) = cert.failure() {
        return Err(ProofFailure::Condition {
            program: program.to_string(),
            constraint: fail.constraint,
            margin: fail.margin,
            cause: fail.cause.to_string(),
        });
    }
    if !cert.passed() {
        return Err(ProofFailure::Condition {
            program: program.to_string(),
            constraint: "an equality or scalar constraint".into(),
            margin: f64::NAN,
            cause: "its residual is above the check tolerance".into(),
        });
    }
    report.conditions.extend(cert.sos.iter().map(|c| CheckedCondition {
        program: program.to_string(),
        name: c.name.clone(),
        margin: c.margin,
    }));
    Ok(())
}
