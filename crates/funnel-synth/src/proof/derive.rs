//! The programs of a generator's proof, re-derived from the file alone ([`Derived`]): the
//! embedded spec gives the system and the formulation (the spec's tuning keys resolved as
//! synthesis resolves them, at the stage the proof records), the file's fields the data. Every
//! claim the spec can answer is compared with it, and the region must lie where the
//! formulation's Taylor remainders were bounded.

use super::ProofFailure;
use crate::problem::Formulation;
use crate::spec::SynthesisSpec;
use funnel_core::interval::Interval;
use funnel_core::{FunnelGenerator, Polynomial, System, TimePolynomial};

/// What the proof's programs are built from.
pub(super) struct Derived {
    /// The file's system.
    pub(super) system: System,
    /// Its `[synthesis]` table as read (what `funnel dwell` certified shells with).
    pub(super) spec: SynthesisSpec,
    /// The same with the keys it leaves out resolved and the proof's stage applied: the spec of
    /// the decrease program.
    pub(super) resolved: SynthesisSpec,
    /// The formulation of [`Self::resolved`].
    pub(super) f: Formulation,
    /// The file's region as the programs' parameters take it.
    pub(super) region: Vec<(String, TimePolynomial, TimePolynomial)>,
    /// `V̂/β`: the programs are written for the level 1.
    pub(super) v: Polynomial,
    /// `K̂` less the feed-forward the formulation adds, one per input.
    pub(super) feedback: Vec<Polynomial>,
}

fn derive_error(e: impl std::fmt::Display) -> ProofFailure {
    ProofFailure::Derive(e.to_string())
}

/// Compares one claim of the file with what its spec gives.
fn same<T: PartialEq + std::fmt::Debug>(field: &'static str, file: &T, derived: &T) -> Result<(), ProofFailure> {
    if file == derived {
        Ok(())
    } else {
        Err(ProofFailure::Metadata { field, file: format!("{file:?}"), derived: format!("{derived:?}") })
    }
}

/// The programs' data for `g` at the stage `(degree_v, degree_v_ref)` its proof records, with
/// the tuning keys it records (`None`: resolved as synthesis resolves them).
pub(super) fn derive(
    g: &FunnelGenerator,
    degree_v: u32,
    degree_v_ref: u32,
    keys: Option<&funnel_core::FormulationKeys>,
) -> Result<Derived, ProofFailure> {
    let system = g.system().map_err(derive_error)?;
    same("system.name", &g.system.name, &system.name)?;
    same("error", &g.error, &system.error_map)?;
    same("state_vars", &g.state_vars, &system.states)?;
    same("input_vars", &g.input_vars, &system.inputs)?;
    same("ref_state_vars", &g.ref_state_vars, &system.reference.states)?;
    same("ref_input_vars", &g.ref_input_vars, &system.reference.inputs)?;
    same("error_vars", &g.error_vars, &system.error_vars())?;
    same("disturbance_vars", &g.disturbance_vars, &system.disturbances)?;
    same("input_bounds", &g.input_bounds, &system.input_bounds)?;
    same("disturbance_bounds", &g.disturbance_bounds, &system.disturbance_bounds)?;
    let spec = SynthesisSpec::from_system(&system).map_err(derive_error)?;
    same("tracking_bounds", &g.tracking_bounds, &spec.tracking)?;
    same("horizon", &g.horizon, &spec.horizon)?;
    let resolved = match keys {
        Some(k) => spec.with_formulation_keys(k),
        None => crate::defaults::resolve(&system, &spec).map_err(derive_error)?.0,
    };
    // The stage synthesis kept: the spec's own, or its simpler V̂ (`lib.rs`' SimplerStage).
    let resolved = if (degree_v, degree_v_ref) == (resolved.degree_v, resolved.degree_v_ref) {
        resolved
    } else {
        match crate::SimplerStage::of(&resolved) {
            Some(stage) if (stage.spec.degree_v, stage.spec.degree_v_ref) == (degree_v, degree_v_ref) => stage.spec,
            _ if degree_v != resolved.degree_v => {
                return Err(ProofFailure::Metadata {
                    field: "certificate.proof.degree_v",
                    file: degree_v.to_string(),
                    derived: format!("degree_v = {} (or 2 with simpler_first)", resolved.degree_v),
                })
            }
            _ => {
                return Err(ProofFailure::Metadata {
                    field: "certificate.proof.degree_v_ref",
                    file: degree_v_ref.to_string(),
                    derived: format!("degree_v_ref = {} (or 0 with simpler_first)", resolved.degree_v_ref),
                })
            }
        }
    };
    let f = Formulation::new(&system, &resolved).map_err(derive_error)?;
    let region = region_of(g, &resolved)?;
    let v = (1.0 / g.beta) * &g.v;
    let mut feedback = Vec::with_capacity(g.k.len());
    for (j, (k, ff)) in g.k.iter().zip(&f.feedforward).enumerate() {
        let fb = match ff {
            Some(u) => k - &Polynomial::var(u),
            None => k.clone(),
        };
        let fb = fb.with_vars(&f.kvars).map_err(|_| ProofFailure::Form {
            field: "K",
            problem: format!(
                "K̂ for input `{}` depends on {:?}; the certified K̂ has only {:?}",
                g.input_vars.get(j).map_or("?", String::as_str),
                fb.used_vars(),
                f.kvars
            ),
        })?;
        feedback.push(fb);
    }
    Ok(Derived { system, spec, resolved, f, region, v, feedback })
}

/// The file's region as `(name, lo(t), hi(t))`, refused where it reaches outside the hull of
/// the spec's largest region (the remainders' domain) or is empty.
fn region_of(
    g: &FunnelGenerator,
    spec: &SynthesisSpec,
) -> Result<Vec<(String, TimePolynomial, TimePolynomial)>, ProofFailure> {
    let domain = spec.region_at(spec.p_max);
    let span = Interval::new(0.0, g.horizon.unwrap_or(0.0));
    let mut out = Vec::new();
    for b in g.region.bounds() {
        let (lo, hi) = (extent(&b.lower, span), extent(&b.upper, span));
        if let Some(d) = domain.get(&b.name) {
            // Within the domain over the whole clock span.
            if lo.lo < d.lo || hi.hi > d.hi || lo.lo.is_nan() || hi.hi.is_nan() {
                return Err(ProofFailure::Region {
                    variable: b.name.clone(),
                    problem: format!(
                        "[{}, {}] reaches outside [{}, {}], the largest region the spec's remainders are bounded over",
                        lo.lo, hi.hi, d.lo, d.hi
                    ),
                });
            }
        }
        for t in [span.lo, span.hi] {
            if b.lower.eval(t) > b.upper.eval(t) {
                return Err(ProofFailure::Region { variable: b.name.clone(), problem: format!("empty at t = {t}") });
            }
        }
        out.push((b.name.clone(), b.lower.clone(), b.upper.clone()));
    }
    Ok(out)
}

/// The range of a bound over the clock span: exact at the ends for an affine bound (the
/// programs take no other), an outward enclosure otherwise.
fn extent(q: &TimePolynomial, span: Interval) -> Interval {
    if q.degree() <= 1 {
        let (a, b) = (q.eval(span.lo), q.eval(span.hi));
        Interval::new(a.min(b), a.max(b))
    } else {
        q.range(span)
    }
}
