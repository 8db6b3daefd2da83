//! The exact check of an SOS constraint whose Gram is over a reduced polynomial basis
//! (facial reduction, [`crate::facial`]) — after H. Peyrl and P. A. Parrilo, *Computing sum of
//! squares decompositions with rational coefficients*, Theor. Comput. Sci. 409 (2008) 269–281.
//!
//! **Why not the interval check.** Over a reduced basis `b = Wᵀm` the floating-point
//! residual `r = p − Σ_b b_bᵀQ′_b b_b` generally has components outside the span of the
//! products `{b_i b_j}`: no correction `R` of `Q′` can absorb them, so "enclose `r`, then prove
//! every matrix within `ρ` of `Q′` positive definite" proves nothing.
//!
//! **What is proved instead**, in exact rational arithmetic (`num-rational` over `num-bigint`):
//! with `p` the polynomial whose coefficients are the exact values of the program's affine
//! expressions at the returned decision values and the parameters (every `f64` is an exact
//! rational), and `W` exact,
//!
//! ```text
//! p = Σ_b b_bᵀ Q*_b b_b   coefficient by coefficient, exactly,   every Q*_b ≻ 0,
//! ```
//!
//! so `p` is a sum of squares. `Q*` is found by projecting the solver's `Q′` onto the affine
//! space `{y : A y = p}` (`y` the upper triangles of every block, `A` the linear map to the
//! coefficients): `y* = y₀ + Aᵀz` with `AAᵀz = p − Ay₀`, solved by exact Gauss–Jordan
//! elimination. If `p` is not in that space — a wrong `W`, a coefficient off the face by one
//! ulp — there is no `z` and the check fails ([`RigorousStatus::NotOnFace`]): soundness never
//! depends on `W` being the true face, only success does. Positive definiteness is an exact
//! `LDLᵀ` decomposition with every pivot `> 0`. A block without a face takes `W = I`.
//!
//! The multipliers of an S-procedure constraint enter `p` at their returned values; their Gram
//! matrices are proved positive definite by the interval check as usual, which may perturb
//! them to repair unmatched coefficients elsewhere — a constraint checked here that uses such
//! a perturbed entry fails ([`RigorousStatus::FaceUsesRepairedMultiplier`]), since its proof
//! is about the returned values.

use super::{ProofMethod, RigorousCheck, RigorousStatus};
use crate::expr::AffineExpr;
use crate::program::{SosData, SosProgram};
pub(crate) use crate::rational::{rat, to_f64, Rat};
use num_traits::{Signed, Zero};
use std::collections::HashMap;

/// The exact value of `e(x, θ) = Σ_k c_k·θ_{i₁}⋯θ_{i_j}·x_{v_k}` (`None`: a value is missing or
/// not finite).
pub(crate) fn exact_value(e: &AffineExpr, x: &[f64], theta: &[f64]) -> Option<Rat> {
    let mut acc = Rat::zero();
    for (key, c) in e.terms() {
        let mut t = rat(c)?;
        for &p in &key.params {
            t *= rat(*theta.get(p as usize)?)?;
        }
        if let Some(v) = key.var {
            t *= rat(*x.get(v as usize)?)?;
        }
        acc += t;
    }
    Some(acc)
}

/// `LDLᵀ` of the symmetric `n × n` matrix `q` (row-major), exactly: `Ok` iff every pivot is
/// `> 0`, i.e. `q ≻ 0`; `Err(k)` names the first pivot `≤ 0`. Only the lower triangle is read.
///
/// The pivots are `d_k = det(q_{1..k})/det(q_{1..k−1})`, so all positive ⇔ every leading
/// principal minor positive ⇔ positive definite (Sylvester).
pub(crate) fn ldl_positive_definite(q: &[Rat], n: usize) -> Result<(), usize> {
    let mut a = q.to_vec();
    for k in 0..n {
        let d = a[k * n + k].clone();
        if !d.is_positive() {
            return Err(k);
        }
        for i in k + 1..n {
            if a[i * n + k].is_zero() {
                continue;
            }
            let l = &a[i * n + k] / &d;
            for j in k + 1..=i {
                if !a[j * n + k].is_zero() {
                    let t = &l * &a[j * n + k];
                    a[i * n + j] -= t;
                }
            }
        }
    }
    Ok(())
}

/// The Euclidean projection of `y0` onto `{y : A y = p}`, exactly: `y0 + Aᵀz` with
/// `AAᵀz = p − A y0` (`A` by rows: `(column, coefficient)` pairs). `None` iff `p` is not in the
/// range of `A` — no `y` at all reproduces `p`.
pub(crate) fn project(rows: &[Vec<(usize, Rat)>], p: &[Rat], y0: &[Rat]) -> Option<Vec<Rat>> {
    let m = rows.len();
    // The columns of A: which rows each unknown touches.
    let mut cols: Vec<Vec<(usize, &Rat)>> = vec![Vec::new(); y0.len()];
    for (a, row) in rows.iter().enumerate() {
        for (t, c) in row {
            cols[*t].push((a, c));
        }
    }
    // G = AAᵀ and r = p − A y0, as one augmented matrix [G | r].
    let w = m + 1;
    let mut g = vec![Rat::zero(); m * w];
    for col in &cols {
        for &(a, ca) in col {
            for &(b, cb) in col {
                g[a * w + b] += ca * cb;
            }
        }
    }
    for (a, row) in rows.iter().enumerate() {
        let mut r = p[a].clone();
        for (t, c) in row {
            r -= c * &y0[*t];
        }
        g[a * w + m] = r;
    }
    // Gauss–Jordan elimination with exact zero tests; rank-deficient G is expected (the
    // products b_i b_j are linearly dependent on their monomials).
    let mut pivots: Vec<usize> = Vec::new();
    let mut rank = 0;
    for c in 0..m {
        let Some(pr) = (rank..m).find(|&r| !g[r * w + c].is_zero()) else { continue };
        if pr != rank {
            for k in 0..w {
                g.swap(pr * w + k, rank * w + k);
            }
        }
        let piv = g[rank * w + c].clone();
        for k in c..w {
            let v = &g[rank * w + k] / &piv;
            g[rank * w + k] = v;
        }
        for r in 0..m {
            if r == rank || g[r * w + c].is_zero() {
                continue;
            }
            let f = g[r * w + c].clone();
            for k in c..w {
                if !g[rank * w + k].is_zero() {
                    let t = &f * &g[rank * w + k];
                    g[r * w + k] -= t;
                }
            }
        }
        pivots.push(c);
        rank += 1;
    }
    // Consistency: the rows left over must have a zero right-hand side.
    if (rank..m).any(|r| !g[r * w + m].is_zero()) {
        return None;
    }
    let mut z = vec![Rat::zero(); m];
    for (r, &c) in pivots.iter().enumerate() {
        z[c] = g[r * w + m].clone();
    }
    let mut y = y0.to_vec();
    for (t, col) in cols.iter().enumerate() {
        for &(a, c) in col {
            if !z[a].is_zero() {
                y[t] += c * &z[a];
            }
        }
    }
    Some(y)
}

/// The exact check of constraint `s` at decision values `x`, parameters `theta` (see the
/// module doc). `repaired`: the multiplier entries the interval check perturbs.
pub(crate) fn check_constraint(
    program: &SosProgram,
    s: &SosData,
    x: &[f64],
    theta: &[f64],
    repaired: &HashMap<u32, f64>,
) -> RigorousCheck {
    let basis: usize = s.grams.iter().map(|&g| program.gram(g).order()).sum();
    let mut out = RigorousCheck {
        status: RigorousStatus::Proved,
        residual_bound: f64::NAN,
        unmatched_bound: 0.0,
        shift: 0.0,
        multiplier_perturbation: 0.0,
        proof: ProofMethod::ExactOnFace { basis, correction: f64::NAN },
    };
    let fail = |mut out: RigorousCheck, status| {
        out.status = status;
        out
    };
    if s.poly.terms().any(|(_, e)| e.terms().any(|(k, _)| k.var.is_some_and(|v| repaired.contains_key(&v)))) {
        return fail(out, RigorousStatus::FaceUsesRepairedMultiplier);
    }
    // Monomial rows: p's support first, then every product's.
    let mut row_of: HashMap<Vec<u32>, usize> = HashMap::new();
    let mut p: Vec<Rat> = Vec::new();
    for (m, e) in s.poly.terms() {
        let Some(v) = exact_value(e, x, theta) else { return fail(out, RigorousStatus::NotFinite) };
        row_of.insert(m.exponents().to_vec(), p.len());
        p.push(v);
    }
    let mut rows: Vec<Vec<(usize, Rat)>> = vec![Vec::new(); p.len()];
    let mut y0: Vec<Rat> = Vec::new();
    let mut blocks: Vec<(usize, usize)> = Vec::new(); // (offset in y, order)
    for &g in &s.grams {
        let gram = &program.gram(g);
        let n = gram.order();
        blocks.push((y0.len(), n));
        for j in 0..n {
            for i in 0..=j {
                let t = y0.len();
                let Some(v) = x.get(gram.var(i, j) as usize).copied().and_then(rat) else {
                    return fail(out, RigorousStatus::NotFinite);
                };
                y0.push(v);
                let terms: Vec<(Vec<u32>, Rat)> = match &gram.face {
                    Some(face) => face.products[crate::program::upper_index(i, j)].clone(),
                    None => {
                        let w = if i == j { 1 } else { 2 };
                        vec![(gram.basis[i].mul(&gram.basis[j]).into_exponents(), Rat::from_integer(w.into()))]
                    }
                };
                for (a, c) in terms {
                    let r = *row_of.entry(a).or_insert_with(|| {
                        p.push(Rat::zero());
                        rows.push(Vec::new());
                        p.len() - 1
                    });
                    rows[r].push((t, c));
                }
            }
        }
    }
    // The residual of the returned Gram, for the report.
    let residual = |y: &[Rat]| {
        rows.iter()
            .zip(&p)
            .map(|(row, pa)| {
                let mut r = pa.clone();
                for (t, c) in row {
                    r -= c * &y[*t];
                }
                r
            })
            .collect::<Vec<Rat>>()
    };
    out.residual_bound = residual(&y0).iter().map(|r| to_f64(&r.abs())).fold(0.0, f64::max);
    let Some(y) = project(&rows, &p, &y0) else { return fail(out, RigorousStatus::NotOnFace) };
    // The identity p = Σ bᵀQ*b, verified coefficient by coefficient (independently of how the
    // projection found y).
    if residual(&y).iter().any(|r| !r.is_zero()) {
        return fail(out, RigorousStatus::NotOnFace);
    }
    let correction = y.iter().zip(&y0).map(|(a, b)| to_f64(&(a - b).abs())).fold(0.0, f64::max);
    out.proof = ProofMethod::ExactOnFace { basis, correction };
    for (b, &(off, n)) in blocks.iter().enumerate() {
        let mut q = vec![Rat::zero(); n * n];
        for j in 0..n {
            for i in 0..=j {
                let v = &y[off + crate::program::upper_index(i, j)];
                q[i * n + j] = v.clone();
                q[j * n + i] = v.clone();
            }
        }
        if let Err(pivot) = ldl_positive_definite(&q, n) {
            return fail(out, RigorousStatus::ExactPivotNotPositive { block: b, pivot });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(n: i64, d: i64) -> Rat {
        Rat::new(n.into(), d.into())
    }

    #[test]
    fn ldl_decides_definiteness_exactly() {
        // [[2, 1], [1, 1]]: pivots 2, 1/2.
        assert_eq!(ldl_positive_definite(&[r(2, 1), r(1, 1), r(1, 1), r(1, 1)], 2), Ok(()));
        // [[1, 1], [1, 1]] is singular: the second pivot is exactly 0.
        assert_eq!(ldl_positive_definite(&[r(1, 1), r(1, 1), r(1, 1), r(1, 1)], 2), Err(1));
        // … and [[1, 1], [1, 1 + 2⁻⁶⁰]] is definite, by a margin no float check could see.
        let e = rat(2f64.powi(-60)).unwrap();
        assert_eq!(ldl_positive_definite(&[r(1, 1), r(1, 1), r(1, 1), r(1, 1) + e], 2), Ok(()));
        assert_eq!(ldl_positive_definite(&[r(-1, 1)], 1), Err(0));
    }

    /// `p = 2 + 2x + 3x² + 2x³ + x⁴` over the reduced basis `b = (1, x + x²)` (`W` the 3 × 2
    /// matrix taking `m = (1, x, x²)` to `b`): the products are `1`, `2(x + x²)`,
    /// `x² + 2x³ + x⁴` on the monomials `1, x, x², x³, x⁴`, so `Q′ = [[2, 1], [1, 1]]` is the
    /// only Gram matrix. A float `Q′` off by `10⁻⁹` projects onto it exactly; the LDLᵀ proves it
    /// definite. With `p`'s `x³` coefficient moved off the face by one ulp, no `Q′` exists.
    #[test]
    fn projection_lands_on_the_unique_gram_and_rejects_a_polynomial_off_the_face() {
        // Unknowns (Q′₀₀, Q′₀₁, Q′₁₁); rows 1, x, x², x³, x⁴.
        let rows: Vec<Vec<(usize, Rat)>> = vec![
            vec![(0, r(1, 1))],
            vec![(1, r(2, 1))],
            vec![(1, r(2, 1)), (2, r(1, 1))],
            vec![(2, r(2, 1))],
            vec![(2, r(1, 1))],
        ];
        let p: Vec<Rat> = [2, 2, 3, 2, 1].iter().map(|&c| r(c, 1)).collect();
        let y0: Vec<Rat> = [2.0 + 1e-9, 1.0 - 1e-9, 1.0 + 3e-9].iter().map(|&v| rat(v).unwrap()).collect();
        let y = project(&rows, &p, &y0).expect("p is on the face");
        assert_eq!(y, vec![r(2, 1), r(1, 1), r(1, 1)]);
        assert_eq!(ldl_positive_definite(&[y[0].clone(), y[1].clone(), y[1].clone(), y[2].clone()], 2), Ok(()));
        let mut off = p.clone();
        off[3] = rat(2.0f64.next_up()).unwrap();
        assert_eq!(project(&rows, &off, &y0), None);
    }
}
