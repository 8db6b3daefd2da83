//! Defaults that certify: the tuning keys a `[synthesis]` table leaves out, chosen from the
//! system, each with the reason (synthesis prints them). A key the table gives is never
//! changed.
//!
//! * error dynamics affine in every variable (a linear system with the difference error, any
//!   number of states): `degree_k = 1`, and `degree_lambda`, `degree_multiplier`,
//!   `degree_input_multiplier` 0 where left out — every condition is then a quadratic form, so
//!   the SOS programs are the LMIs of a linear design (`affine_error_dynamics`). The rules
//!   below are for the rest.
//! * `degree_k`: the plain default 3, or 2 where at 3 the SDPs pass the spec's size limits at
//!   every Taylor order the rule below may choose (a vehicle whose turn rate is speed times an
//!   input: `v·K̂` makes the closed loop one degree higher than `K̂`) and at 2 they do not —
//!   a quadratic `K̂` then certifies in minutes where the cubic one would be refused.
//! * `degree_k = 2` also where the Taylor models of the dynamics have degree ≤ 2 (chosen by
//!   the rule below or given): a cubic `K̂` lifts the closed loop above the model's degree and
//!   only adds Gram size: the steering car and the Dubins airplane of examples/robots/
//!   certify all of their `region_max` with a quadratic `K̂` in a tenth of the time or less
//!   (docs/BENCHMARKS.md, "Synthesis that scales").
//! * `degree_input_multiplier`: 0 when `degree_k ≤ 2` (with a quadratic `K̂` the input-limit
//!   conditions with constant multipliers are of degree 2, the same as the dynamics' ones),
//!   else the plain default 2.
//! * `taylor_degree`: the plain default 3, or the highest lower degree whose SDPs pass the
//!   spec's size limits (`super::size`) where 3 would not — a rigorous remainder covers what
//!   the lower degree leaves out.
//! * `degree_lambda`: the plain default 2, or `max_i deg F_i − 1` (at most 4) where the
//!   closed-loop dynamics `F = f₀ + f_u·K̂` have higher degree. The decrease condition's
//!   leading part is that of `−V̂̇`, of degree `deg V̂ − 1 + max_i deg F_i` and of no sign;
//!   only `λ(V̂ − 1)`, of degree `deg λ + deg V̂`, can cancel it, so a lower `λ` leaves the
//!   program with no SOS solution at any `p` (the pendulum with `taylor_degree = 5`: a
//!   coefficient of `e_θ⁵e_ω` no Gram product reaches).
//! * `lump_scale`: chosen by the formulation itself, which knows the remainders
//!   ([`super::Formulation::choices`]): the first state `x = x_r + e` that factors out of every
//!   lumped equation's remainders.
//!
//! `feedforward` is not chosen: it stays `false` unless given. Measured on the paper's tasks
//! (docs/REPRODUCTION.md), feed-forward certifies the same for the vehicle (u_r2 ≤ 0.793) and
//! the pendulum with θ_r ≤ 0.5 (u_r ≤ 0.738), 2.5 times faster for the vehicle, but less for
//! θ_r ≤ 0.9 (0.324 against 0.457): a speed choice the user makes, not a default.

use super::problem::Formulation;
use super::size::SizeEstimate;
use super::spec::{SynthesisSpec, MAX_DEGREE_LAMBDA};
use crate::error::Result;
use funnel_core::System;

/// The spec with the left-out keys chosen (but `lump_scale`, which
/// [`Formulation::new`] chooses), and one line per choice saying what and why.
pub fn resolve(system: &System, spec: &SynthesisSpec) -> Result<(SynthesisSpec, Vec<String>)> {
    if let Some(resolved) = affine_error_dynamics(system, spec)? {
        return Ok(resolved);
    }
    let mut out = spec.clone();
    let mut why = Vec::new();
    if spec.unset.degree_k && spec.degree_k > 2 {
        let at = |degree_k: u32| -> Result<Option<crate::error::SynthError>> {
            let mut s = spec.clone();
            s.degree_k = degree_k;
            if s.unset.degree_input_multiplier && degree_k <= 2 {
                s.degree_input_multiplier = 0;
            }
            let first = size_refusal(system, &s)?;
            if first.is_none() || !s.unset.taylor_degree {
                return Ok(first);
            }
            for d in (1..s.taylor_degree).rev() {
                s.taylor_degree = d;
                if size_refusal(system, &s)?.is_none() {
                    return Ok(None);
                }
            }
            Ok(first)
        };
        if let Some(e) = at(spec.degree_k)? {
            if at(2)?.is_none() {
                why.push(format!(
                    "degree_k = 2: at {} the SDPs are too large at every taylor_degree ({})",
                    spec.degree_k,
                    size_reason(&e)
                ));
                out.degree_k = 2;
            }
        }
    }
    input_multiplier_rule(spec, &mut out, &mut why);
    if spec.unset.taylor_degree {
        if let Some(e) = size_refusal(system, &out)? {
            let mut chosen = None;
            for d in (1..out.taylor_degree).rev() {
                let mut lower = out.clone();
                lower.taylor_degree = d;
                if size_refusal(system, &lower)?.is_none() {
                    chosen = Some(d);
                    break;
                }
            }
            // No lower degree helps: keep the default and let synthesis report the size.
            if let Some(d) = chosen {
                why.push(format!(
                    "taylor_degree = {d}: at {} the SDPs are too large ({}); the rigorous remainders cover the rest",
                    out.taylor_degree,
                    size_reason(&e)
                ));
                out.taylor_degree = d;
            }
        }
    }
    // K̂ no richer than the model of the dynamics: with Taylor models of degree ≤ 2 a cubic K̂
    // raises the closed loop above the model's own degree, and pays for it in Gram size.
    if spec.unset.degree_k && out.degree_k > 2 && out.taylor_degree <= 2 && uses_taylor_models(system, &out)? {
        why.push(format!(
            "degree_k = 2: the dynamics' Taylor models have degree {} ≤ 2, and a cubic K̂ would lift the closed loop \
             above them (Gram blocks of degree 3 terms the model does not resolve)",
            out.taylor_degree
        ));
        out.degree_k = 2;
    }
    input_multiplier_rule(spec, &mut out, &mut why);
    if spec.unset.degree_lambda {
        let deg_f = Formulation::new(system, &out)?.closed_loop_degree(out.degree_k);
        let wanted = deg_f.saturating_sub(1);
        let needed = wanted.min(MAX_DEGREE_LAMBDA);
        if needed > out.degree_lambda {
            why.push(format!(
                "degree_lambda = {needed}: the closed-loop dynamics have degree {deg_f}, so only λ(V̂ − 1) of degree \
                 deg V̂ + {wanted} can cancel the leading part of V̂'s rate{}",
                if wanted > MAX_DEGREE_LAMBDA {
                    " (the largest degree_lambda; lower taylor_degree or degree_k)"
                } else {
                    ""
                }
            ));
            out.degree_lambda = needed;
        }
    }
    Ok((out, why))
}

/// The keys of error dynamics that are affine in every variable of the formulation (errors,
/// disturbances, region variables: `ė = A e + B k + E w + c(r)`, no Taylor model anywhere) with
/// a quadratic, reference-free `V̂ = eᵀPe`, or `None` where the rule does not apply.
///
/// With `K̂` linear the closed loop is affine, so `V̂̇`, `λ(V̂ − 1)` with a constant `λ`, the
/// input limits `u_j(r, e)` with constant `σ±`, and the box products `(hi − z)(z − lo)` with
/// constant multipliers are all quadratic in `(1, e, w, r)`: every condition is a quadratic form,
/// and a quadratic form is SOS exactly when its matrix is PSD. The programs are then the LMIs of
/// a linear design (the S-procedure over the boxes), and the plain defaults (cubic `K̂`, multipliers
/// of degree 2) only raise each Gram block from `1 + n` monomials to `(n + 1)(n + 2)/2` — on a
/// 6-state double integrator with 3 disturbances 10 against 55 (docs/BENCHMARKS.md has the
/// times).
fn affine_error_dynamics(system: &System, spec: &SynthesisSpec) -> Result<Option<(SynthesisSpec, Vec<String>)>> {
    let u = &spec.unset;
    if !u.degree_k || spec.degree_v != 2 || spec.degree_v_ref != 0 {
        return Ok(None);
    }
    let f = Formulation::new(system, spec)?;
    // A Taylor remainder would make the model affine only up to a rigorous remainder: the rule
    // is for dynamics that are affine as written.
    if taylor_remainders(&f, system) || f.closed_loop_degree(1) > 1 {
        return Ok(None);
    }
    let mut out = spec.clone();
    out.degree_k = 1;
    let mut set = vec!["degree_k = 1"];
    for (unset, key, name) in [
        (u.degree_lambda, &mut out.degree_lambda, "degree_lambda = 0"),
        (u.degree_multiplier, &mut out.degree_multiplier, "degree_multiplier = 0"),
        (u.degree_input_multiplier, &mut out.degree_input_multiplier, "degree_input_multiplier = 0"),
    ] {
        if unset {
            *key = 0;
            set.push(name);
        }
    }
    let why = format!(
        "{}: the error dynamics are affine (degree 1 in the errors, disturbances and region), so with a linear K̂ and \
         constant multipliers every condition is a quadratic form, an LMI",
        set.join(", ")
    );
    Ok(Some((out, vec![why])))
}

/// `degree_input_multiplier = 0` once `K̂` has degree ≤ 2 (applied after each rule that may
/// lower `degree_k`; a second call changes nothing).
fn input_multiplier_rule(spec: &SynthesisSpec, out: &mut SynthesisSpec, why: &mut Vec<String>) {
    if spec.unset.degree_input_multiplier && out.degree_k <= 2 && out.degree_input_multiplier != 0 {
        out.degree_input_multiplier = 0;
        why.push(if spec.degree_v_ref == 0 && spec.degree_v == 2 {
            format!(
                "degree_input_multiplier = 0: K̂ has degree {} ≤ 2, so constant multipliers keep the input-limit conditions at degree 2",
                out.degree_k
            )
        } else {
            format!(
                "degree_input_multiplier = 0: K̂ has degree {} ≤ 2, so σ± are constants (the box multipliers still rise to the degree V̂ gives the conditions)",
                out.degree_k
            )
        });
    }
}

/// True if the error dynamics need Taylor models (some `sin`/`cos` or other non-polynomial
/// term): then `taylor_degree` is the degree of the model of the dynamics.
fn uses_taylor_models(system: &System, spec: &SynthesisSpec) -> Result<bool> {
    Ok(taylor_remainders(&Formulation::new(system, spec)?, system))
}

/// True if the formulation bounds a Taylor remainder: a unit-box variable that is not one of
/// the system's disturbances (a lumped remainder is one too).
fn taylor_remainders(f: &Formulation, system: &System) -> bool {
    f.unit_vars.iter().any(|v| !system.disturbances.contains(v))
}

/// The size check synthesis runs first, for `spec`: `Some(refusal)` when the SDPs would pass
/// the spec's limits; an error of the formulation itself is returned as it is.
fn size_refusal(system: &System, spec: &SynthesisSpec) -> Result<Option<crate::error::SynthError>> {
    let f = Formulation::new(system, spec)?;
    Ok(SizeEstimate::new(&f, spec).check(spec).err())
}

/// The first clause of a size refusal (which limit, by how much).
fn size_reason(e: &crate::error::SynthError) -> String {
    let text = e.to_string();
    let body = text.split("too large: ").nth(1).unwrap_or(&text);
    body.split(" (estimate").next().unwrap_or(body).to_string()
}
