//! The reference-free outer funnel of a generator whose `V̂ = eᵀP(x_r)e` depends on the
//! reference: one quadratic `eᵀP_lo e` with `P_lo ⪯ P(x_r)` for every reference state of the
//! region, so that
//!
//! ```text
//! {e : V̂(e, x_r) ≤ β} ⊂ {e : eᵀP_lo e ≤ β}     for every x_r in R^s.
//! ```
//!
//! Geometry that needs a funnel of fixed shape — the planners' swept check between samples,
//! trajectory optimisation's padding — uses the outer funnel; levels and feedback stay the
//! generator's own.
//!
//! `P(x_r) = Σ_m P_m m(x_r)` is affine in its monomials `m`, and each `m` ranges over an interval
//! `[m_lo, m_hi]` on the region's box ([`crate::taylor::poly_range`], outward rounding). So every
//! `P(x_r)` is a convex combination of the corner matrices `P_c`, one per corner of the box of
//! monomial values (a superset of the values the monomials take together). Any `P_lo` below
//! every `P_c` is below every `P(x_r)`. With a reference matrix `P_ref ≻ 0`,
//! `P_lo = c·P_ref`, `c = min_c λ_min(P_ref^{-1/2} P_c P_ref^{-1/2})`, is one; `P_ref` is chosen
//! among the corners and the centre to make `det P_lo` largest (the smallest outer funnel).
//! This is tight when `P` changes mostly in scale over the region (the pendulum's `P₀ + θ_r²P₂`,
//! with `P₂` nearly proportional to `P₀`), where a bound `M − ρI` on the entries' spread would
//! lose the thin direction of a needle-shaped funnel. `c` is backed off by `10⁻⁹` of itself
//! for the floating-point eigenvalues.

use super::FunnelGenerator;
use crate::error::{CoreError, Result};
use crate::interval::NamedBox;
use crate::polynomial::Polynomial;
use nalgebra::DMatrix;

/// `P_lo` of the module doc for `g`, or `None` when `V̂` depends on no reference state; for a
/// `V̂` with terms of degree 3 or 4 in the errors, the outer ellipse of
/// `outer_quartic`.
///
/// Errors when `V̂` is not a quadratic form in `e`, depends on `t` as well, depends on a
/// reference state the region leaves unbounded, or when `P_lo` is not positive definite (the
/// funnel's union over the region is then not inside any ellipsoid this bound can give).
pub fn outer_quadratic(g: &FunnelGenerator) -> Result<Option<DMatrix<f64>>> {
    let errors: Vec<&str> = g.error_vars.iter().map(String::as_str).collect();
    if g.v.degree_in_set(&errors) > 2 {
        return super::outer_quartic::quartic_outer(g).map(Some);
    }
    let on: Vec<&String> = g.ref_state_vars.iter().filter(|x| g.v.depends_on(x)).collect();
    if on.is_empty() {
        return Ok(None);
    }
    let bad = |m: String| Err(CoreError::Generator(m));
    if g.v.depends_on(super::TIME_VAR) {
        return bad("V̂ depends on both t and the reference: no outer funnel of fixed shape is computed".into());
    }
    let hull = g.region.hull();
    let mut bx = NamedBox::new();
    for x in &on {
        match hull.get(x) {
            Some(iv) if iv.lo.is_finite() && iv.hi.is_finite() => bx.set(x, iv),
            _ => return bad(format!("V̂ depends on the reference state `{x}`, which the region leaves unbounded")),
        }
    }
    let n = g.error_vars.len();
    let entries = g
        .v
        .quadratic_form_entries(&g.error_vars)
        .map_err(|d| CoreError::Generator(format!("V̂ has a term of degree {d} in the errors: it is not eᵀP(x_r)e")))?;
    // The monomials of P's entries (exponents over the reference states), with P_m per monomial.
    let refs: Vec<String> = on.iter().map(|x| x.to_string()).collect();
    let mut monos: Vec<(Vec<u32>, DMatrix<f64>)> = Vec::new();
    for (i, row) in entries.iter().enumerate() {
        for (k, q) in row.iter().enumerate() {
            for (m, c) in q.with_vars(&refs)?.terms() {
                let at = match monos.iter().position(|(e, _)| e.as_slice() == m.exponents()) {
                    Some(at) => at,
                    None => {
                        monos.push((m.exponents().to_vec(), DMatrix::zeros(n, n)));
                        monos.len() - 1
                    }
                };
                monos[at].1[(i, k)] += c;
            }
        }
    }
    if monos.len() > MAX_MONOMIALS {
        return bad(format!("P(x_r) has {} monomials; the outer funnel handles at most {MAX_MONOMIALS}", monos.len()));
    }
    let mut ranges = Vec::new();
    for (ex, _) in &monos {
        let m = Polynomial::from_terms(refs.clone(), [(ex.clone(), 1.0)])?;
        ranges.push(crate::taylor::poly_range(&m, &bx)?);
    }
    let at = |pick: &dyn Fn(usize) -> f64| -> DMatrix<f64> {
        monos.iter().enumerate().fold(DMatrix::zeros(n, n), |acc, (j, (_, pm))| acc + pm * pick(j))
    };
    // A monomial of fixed value (the constant) has one value, not two corners.
    let free: Vec<usize> = (0..monos.len()).filter(|&j| ranges[j].lo < ranges[j].hi).collect();
    let corners: Vec<DMatrix<f64>> = (0..1usize << free.len())
        .map(|mask| {
            at(&|j| match free.iter().position(|&f| f == j) {
                Some(b) if mask & (1 << b) != 0 => ranges[j].hi,
                _ => ranges[j].lo,
            })
        })
        .collect();
    let centre = at(&|j| ranges[j].mid());
    let mut best: Option<(f64, DMatrix<f64>)> = None;
    for cand in corners.iter().chain(std::iter::once(&centre)) {
        let Some(ch) = cand.clone().cholesky() else { continue };
        let linv = ch.l().try_inverse().expect("a Cholesky factor is invertible");
        let c = corners
            .iter()
            .map(|pc| (&linv * pc * linv.transpose()).symmetric_eigenvalues().min())
            .fold(f64::INFINITY, f64::min);
        if c.is_nan() || c <= 0.0 {
            continue;
        }
        let c = c * (1.0 - 1e-9);
        let logdet = n as f64 * c.ln() + 2.0 * ch.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        if best.as_ref().is_none_or(|(b, _)| logdet > *b) {
            best = Some((logdet, cand * c));
        }
    }
    match best {
        Some((_, p)) => Ok(Some(p)),
        None => {
            bad("P(x_r) is not positive definite at every corner of the region's monomial box: no outer funnel of \
             fixed shape holds its funnels"
                .into())
        }
    }
}

/// The most monomials of `P(x_r)` (the corners are `2^k`).
const MAX_MONOMIALS: usize = 12;

impl FunnelGenerator {
    /// The generator with `V̂` replaced by its reference-free outer funnel `eᵀP_lo e`
    /// ([`outer_quadratic`]); the generator itself when `V̂` depends on no reference state.
    /// Only its funnel's geometry means anything: its certificate is the original's.
    pub fn reference_free_outer(&self) -> Result<FunnelGenerator> {
        let Some(p) = outer_quadratic(self)? else { return Ok(self.clone()) };
        let mut out = self.clone();
        out.v = Polynomial::quadratic_form(&self.error_vars, &p)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fixture(name: &str) -> FunnelGenerator {
        let path = format!("{}/../../tests/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
        FunnelGenerator::load(std::path::Path::new(&path)).unwrap()
    }

    #[test]
    fn the_outer_funnel_holds_the_funnel_at_every_reference_of_the_region() {
        // V̂ = eᵀ(P₀ + θ_r²P₂)e, θ_r ∈ [−0.5, 0.5] (synthesised with degree_v_ref = 2).
        let g = fixture("pendulum_theta05_vref.json");
        assert!(g.v.depends_on("theta_r"));
        let p = outer_quadratic(&g).unwrap().expect("V̂ depends on θ_r");
        let outer = g.reference_free_outer().unwrap();
        assert!(!outer.v.depends_on("theta_r"));
        let (ev, eo) = (g.evaluator().unwrap(), outer.evaluator().unwrap());
        let mut worst = f64::INFINITY;
        for a in 0..40 {
            for b in 0..21 {
                let ang = a as f64 * std::f64::consts::TAU / 40.0;
                let e = [0.2 * ang.cos(), 0.2 * ang.sin()];
                let th = -0.5 + 0.05 * b as f64;
                let v = ev.value(0.0, &e, &[th, 0.0]).unwrap();
                let q = eo.value(0.0, &e, &[th, 0.0]).unwrap();
                let pe = p[(0, 0)] * e[0] * e[0] + 2.0 * p[(0, 1)] * e[0] * e[1] + p[(1, 1)] * e[1] * e[1];
                assert!((q - pe).abs() <= 1e-9 * pe.abs().max(1.0));
                // V̂ ≥ eᵀP_lo e everywhere: {V̂ ≤ β} ⊂ {eᵀP_lo e ≤ β}.
                worst = worst.min(v - q);
            }
        }
        assert!(worst >= 0.0, "V̂ − eᵀP_lo e reaches {worst}");
        // Not vacuous: at θ_r = 0 (where P is smallest) the outer funnel is close to the real one.
        let e = [0.01, -0.01];
        let (v0, q0) = (ev.value(0.0, &e, &[0.0, 0.0]).unwrap(), eo.value(0.0, &e, &[0.0, 0.0]).unwrap());
        assert!(q0 > 0.5 * v0, "{q0} against {v0}");
    }

    #[test]
    fn a_reference_free_v_has_no_outer_funnel_to_compute() {
        let g = fixture("pendulum_theta05.json");
        assert!(outer_quadratic(&g).unwrap().is_none());
        assert_eq!(g.reference_free_outer().unwrap(), g);
        // A V̂ with a quartic term in e is refused, naming why.
        let mut quartic = fixture("pendulum_theta05_vref.json");
        quartic.v = &quartic.v + &(&Polynomial::var("e_theta").pow(4) * &Polynomial::var("theta_r"));
        let e = outer_quadratic(&quartic).unwrap_err().to_string();
        assert!(e.contains("degree 3 or 4 in the errors") && e.contains("theta_r"), "{e}");
    }
}
