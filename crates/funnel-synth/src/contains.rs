//! Switch-aware synthesis: the funnel being synthesised must contain another generator's.
//!
//! A switch from generator `B` to the generator `A` being synthesised is sound where `B`'s
//! funnel (or the shell of it a switch back arrives at, `{V̂_B ≤ ℓβ_B}`) lies inside `A`'s. For
//! quadratic forms with the same errors, `V̂_B/(ℓβ_B) = eᵀMe` and `V̂_A = eᵀP_A(t, x_r)e` (`β_A = 1`
//! during synthesis),
//!
//! ```text
//! {eᵀMe ≤ 1} ⊆ {eᵀP_A e ≤ 1}   ⇔   M − P_A(t, x_r) ⪰ 0,
//! ```
//!
//! a matrix inequality affine in `V̂_A`'s coefficients, so the V̂ step imposes it as it imposes
//! the tracking containment: an SOS condition in `e` (with `P_A(x_r)`, on the box of `V̂`'s
//! reference states by the S-procedure), at both ends of the clock window (`P_A` is affine in
//! `t`, so the smallest eigenvalue of `M − P_A(t)` is concave in `t`). A certificate is accepted
//! only if the inequality is also *proved*: `M`'s entries enclosed with outward rounding from
//! `B`'s file, `P_A`'s over cells of the reference box, and Rump's verified Cholesky test
//! deciding ([`proved`], as [`crate::containment::quadratic_proved`] for the tracking box).
//!
//! What can be contained: a certified generator with the same error variables, time-invariant,
//! whose `V̂` is a quadratic form in the errors with constant coefficients, inside this spec's
//! tracking box (else no funnel in the box contains it, and [`resolve`] says so).

use crate::containment::{grid, proved_on_cells, reference_box};
use crate::error::{Result, SynthError};
use crate::problem::Formulation;
use crate::spec::{ContainsSpec, SynthesisSpec};
use funnel_core::{FunnelGenerator, Polynomial, TimePolynomial};
use funnel_sos::certificate::cholesky::verify_pd;
use funnel_sos::certificate::interval::{sub_down, sub_up};
use nalgebra::DMatrix;
use std::path::Path;

/// A funnel `{eᵀMe ≤ 1}` the synthesised funnel must contain, resolved from its generator file.
#[derive(Clone, Debug)]
pub struct ContainedFunnel {
    /// How conditions and margins name it: "contains `bicycle.json` (level 1)".
    pub label: String,
    /// `M = P_B/(ℓβ_B)`, over the formulation's errors in its order.
    pub matrix: DMatrix<f64>,
    /// Enclosures of the exact `M`'s entries (row-major): `P_B`'s entries are exact `f64`
    /// numbers, the division by `ℓβ_B` is rounded outward.
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// The clocks of the synthesised generator at which the condition is imposed and proved:
    /// the window's ends (`[0]` without a horizon, where `V̂` has no clock).
    pub times: Vec<f64>,
}

fn spec_error(i: usize, what: &str, msg: impl std::fmt::Display) -> SynthError {
    SynthError::Spec(format!("[synthesis].contains[{i}]{what}: {msg}"))
}

/// Loads and checks every `[synthesis].contains` entry of `spec` for the formulation `f`;
/// relative paths are read from `base` (the current folder when `None`).
pub fn resolve(f: &Formulation, spec: &SynthesisSpec, base: Option<&Path>) -> Result<Vec<ContainedFunnel>> {
    spec.contains.iter().enumerate().map(|(i, c)| resolve_one(f, spec, base, i, c)).collect()
}

fn resolve_one(
    f: &Formulation,
    spec: &SynthesisSpec,
    base: Option<&Path>,
    i: usize,
    c: &ContainsSpec,
) -> Result<ContainedFunnel> {
    if f.degree_v != 2 {
        return Err(spec_error(
            i,
            "",
            "needs a quadratic V̂ (degree_v = 2): the containment of a quartic funnel is not formulated",
        ));
    }
    let path = c.path(base);
    let g = FunnelGenerator::load(&path)
        .map_err(|e| spec_error(i, ".generator", format!("cannot read `{}`: {e}", path.display())))?;
    let name = format!("`{}`", c.generator);
    if !g.certificate.is_certified() {
        return Err(spec_error(
            i,
            ".generator",
            format!("{name} is not certified: only a certified funnel is worth containing"),
        ));
    }
    if g.time_varying {
        return Err(spec_error(
            i,
            ".generator",
            format!("{name} is time-varying: a funnel to contain must be fixed (V̂ = eᵀPe, no clock)"),
        ));
    }
    let mut theirs = g.error_vars.clone();
    let mut ours = f.evars.clone();
    theirs.sort();
    ours.sort();
    if theirs != ours {
        return Err(spec_error(
            i,
            ".generator",
            format!(
                "{name} has the errors ({}), this spec ({}): a switch needs the same errors",
                g.error_vars.join(", "),
                f.evars.join(", ")
            ),
        ));
    }
    let entries = g.v.quadratic_form_entries(&f.evars).map_err(|d| {
        spec_error(
            i,
            ".generator",
            format!("{name}'s V̂ has a term of degree {d} in the errors: only a quadratic form can be contained"),
        )
    })?;
    let n = f.evars.len();
    let scale = c.level * g.beta;
    if !(scale.is_finite() && scale > 0.0) {
        return Err(spec_error(i, ".generator", format!("{name}'s β = {} is not positive", g.beta)));
    }
    // ℓβ enclosed, then each entry p/(ℓβ) rounded outward by one ulp on each side.
    let (s_lo, s_hi) = (scale.next_down(), scale.next_up());
    let (mut lo, mut hi, mut m) = (vec![0.0; n * n], vec![0.0; n * n], DMatrix::zeros(n, n));
    for (r, row) in entries.iter().enumerate() {
        for (k, entry) in row.iter().enumerate() {
            if let Some(x) = entry.used_vars().first() {
                return Err(spec_error(
                    i,
                    ".generator",
                    format!("{name}'s V̂ depends on `{x}`: only a funnel with constant P can be contained"),
                ));
            }
            let p = entry.coefficient(&vec![0; entry.vars().len()]);
            let (a, b) = if p >= 0.0 { (p / s_hi, p / s_lo) } else { (p / s_lo, p / s_hi) };
            lo[r * n + k] = a.next_down();
            hi[r * n + k] = b.next_up();
            m[(r, k)] = p / scale;
        }
    }
    // No funnel inside the tracking box contains a set that leaves it: B's half-width in e_i is
    // √((M⁻¹)_ii).
    let inv = m
        .clone()
        .cholesky()
        .ok_or_else(|| spec_error(i, ".generator", format!("{name}'s V̂ is not positive definite")))?
        .inverse();
    for (k, radius) in f.tracking_radius.iter().enumerate() {
        if let Some(c_k) = radius {
            let w = inv[(k, k)].max(0.0).sqrt();
            if w >= *c_k {
                return Err(spec_error(
                    i,
                    "",
                    format!(
                        "the funnel of {name} at level {} reaches |{}| = {w:.4}, beyond this spec's tracking box ({c_k}): \
                         no funnel inside the box can contain it (lower its level or widen the tracking box)",
                        crate::spec::show(c.level),
                        f.evars[k],
                    ),
                ));
            }
        }
    }
    let times = match (spec.horizon, c.clock) {
        (None, _) => vec![0.0],
        (Some(_), Some((t0, t1))) if t0 == t1 => vec![t0],
        (Some(_), Some((t0, t1))) => vec![t0, t1],
        (Some(h), None) => vec![0.0, h],
    };
    Ok(ContainedFunnel {
        label: format!("contains {name} (level {})", crate::spec::show(c.level)),
        matrix: m,
        lo,
        hi,
        times,
    })
}

impl ContainedFunnel {
    /// `eᵀMe` over the formulation's errors, scaled by `factor` (the V̂ step backs off by 0.1 %).
    pub(crate) fn quadratic_form(&self, f: &Formulation, factor: f64) -> Result<Polynomial> {
        Ok(Polynomial::quadratic_form(&f.evars, &(&self.matrix * factor))?)
    }

    /// The name of its condition at clock `t`.
    pub(crate) fn condition_name(&self, f: &Formulation, t: f64) -> String {
        if f.horizon.is_some() {
            format!("{} (t = {t})", self.label)
        } else {
            self.label.clone()
        }
    }
}

/// `λ_min(M − P_A(t, x_r))` of every contained funnel at each of its clocks, the smallest over a
/// grid of `V̂`'s reference states (an estimate between grid points; [`proved`] is the proof).
pub fn margins(
    f: &Formulation,
    v: &Polynomial,
    region: &[(String, TimePolynomial, TimePolynomial)],
) -> Vec<(String, f64)> {
    let points = grid(&reference_box(f, region));
    let mut out = Vec::new();
    for c in &f.contained {
        for &t in &c.times {
            let vt = f.v_at(v, t);
            let worst = points
                .iter()
                .map(|pt| (&c.matrix - f.matrix_of(&f.v_at_reference(&vt, pt))).symmetric_eigenvalues().min())
                .fold(f64::INFINITY, f64::min);
            out.push((c.condition_name(f, t), worst));
        }
    }
    out
}

/// Proves `M − P_A(t, x_r) ≻ 0` for every contained funnel at each of its clocks and, for
/// `P_A(x_r)`, on the whole reference box of `region`, cutting it into cells as
/// [`crate::containment::quadratic_proved`] does.
pub fn proved(f: &Formulation, v: &Polynomial, region: &[(String, TimePolynomial, TimePolynomial)]) -> bool {
    let bx = reference_box(f, region);
    if bx.len() != f.vref_vars.len() {
        return false;
    }
    let n = f.evars.len();
    f.contained.iter().all(|c| {
        c.times.iter().all(|&t| {
            proved_on_cells(f, v, t, &bx, &|p_lo, p_hi| {
                // M − P ∈ [M_lo − P_hi, M_hi − P_lo], rounded outward.
                let d_lo: Vec<f64> = c.lo.iter().zip(p_hi).map(|(m, p)| sub_down(*m, *p)).collect();
                let d_hi: Vec<f64> = c.hi.iter().zip(p_lo).map(|(m, p)| sub_up(*m, *p)).collect();
                let r = d_lo.iter().zip(&d_hi).map(|(l, h)| sub_up(*h, *l)).fold(0.0, f64::max);
                verify_pd(&d_lo, n, r).is_ok()
            })
        })
    })
}
