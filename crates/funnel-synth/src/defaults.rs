//! Defaults that certify: the tuning keys a `[synthesis]` table leaves out, chosen from the
//! system, each with the reason (synthesis prints them). A key the table gives is never
//! changed.
//!
//! * `degree_input_multiplier`: 0 when `degree_k ≤ 2` (with a quadratic `K̂` the input-limit
//!   conditions with constant multipliers are of degree 2, the same as the dynamics' ones),
//!   else the plain default 2.
//! * `taylor_degree`: the plain default 3, or the highest lower degree whose SDPs pass the
//!   spec's size limits (`super::size`) where 3 would not — a rigorous remainder covers what
//!   the lower degree leaves out.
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
use super::spec::SynthesisSpec;
use crate::error::Result;
use funnel_core::System;

/// The spec with the left-out keys chosen (but `lump_scale`, which
/// [`Formulation::new`] chooses), and one line per choice saying what and why.
pub fn resolve(system: &System, spec: &SynthesisSpec) -> Result<(SynthesisSpec, Vec<String>)> {
    let mut out = spec.clone();
    let mut why = Vec::new();
    if spec.unset.degree_input_multiplier && spec.degree_k <= 2 {
        out.degree_input_multiplier = 0;
        why.push(if spec.degree_v_ref == 0 && spec.degree_v == 2 {
            format!(
                "degree_input_multiplier = 0: K̂ has degree {} ≤ 2, so constant multipliers keep the input-limit conditions at degree 2",
                spec.degree_k
            )
        } else {
            format!(
                "degree_input_multiplier = 0: K̂ has degree {} ≤ 2, so σ± are constants (the box multipliers still rise to the degree V̂ gives the conditions)",
                spec.degree_k
            )
        });
    }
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
    Ok((out, why))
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
