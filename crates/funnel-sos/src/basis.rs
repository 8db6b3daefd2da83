//! Monomial bases for Gram matrices: Newton-polytope reduction and diagonal-consistency pruning.
//!
//! If `p = Σ_k q_k²` then every `q_k` is supported in `½·New(p)`, where `New(p) = conv(S)` is
//! the Newton polytope of `p`'s support `S` (Reznick, 1978). So a Gram basis for `p = mᵀQm` only
//! needs the lattice points `α` with `2α ∈ conv(S)`.
//!
//! [`newton_basis`] computes it in three stages:
//! 1. **Candidates**: monomials with `⌈min_i/2⌉ ≤ α_i ≤ ⌊max_i/2⌋` for every variable and
//!    `⌈d_min/2⌉ ≤ |α| ≤ ⌊d_max/2⌋` (the axis and degree faces of the polytope's bounding box),
//!    then the cheap necessary test `w·2α ≤ max_{s∈S} w·s` for the directions `w = e_i ± e_j`.
//! 2. **Diagonal consistency** (to a fixpoint): if `2α ∉ S` and `2α` is not `β + γ` for two
//!    *other* basis elements `β ≠ γ`, then the coefficient of `z^{2α}` in `mᵀQm` is `Q_αα`
//!    alone, it must vanish, and since `Q ⪰ 0` the whole row `α` of `Q` vanishes: drop `α`.
//! 3. **Exact hull test** for the remaining `α` with `2α ∉ S`: the LP feasibility problem
//!    `find λ ≥ 0, Σλ_s = 1, Σ λ_s s = 2α` solved by Clarabel; `α` is dropped only when Clarabel
//!    reports the LP *primal infeasible* (a numerical doubt keeps `α`: a larger basis is
//!    never unsound, only slower). Stages 2 and 3 repeat until nothing changes.
//!
//! With affine coefficients the support `S` is the set of monomials whose coefficient is not
//! identically zero: every value of the decision variables has a support inside `S`, so the
//! basis is valid for all of them.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use funnel_core::Monomial;
use std::collections::HashSet;

/// All monomials in `nvars` variables with total degree in `[min_deg, max_deg]`, in graded
/// order. Its length is `C(n + max_deg, n) − C(n + min_deg − 1, n)`.
pub fn full_basis(nvars: usize, min_deg: u32, max_deg: u32) -> Vec<Monomial> {
    let lo = vec![0; nvars];
    let hi = vec![max_deg; nvars];
    let mut out = Vec::new();
    enumerate(&lo, &hi, min_deg, max_deg, &mut out);
    out.sort();
    out
}

/// Enumerates exponent vectors with `lo ≤ α ≤ hi` and `dlo ≤ |α| ≤ dhi`.
///
/// Degree sums are taken in `u64`, so exponents near `u32::MAX` cannot overflow them.
fn enumerate(lo: &[u32], hi: &[u32], dlo: u32, dhi: u32, out: &mut Vec<Monomial>) {
    struct Walk<'a> {
        lo: &'a [u32],
        hi: &'a [u32],
        /// `rest_lo[i] = Σ_{j ≥ i} lo[j]`.
        rest_lo: Vec<u64>,
        dlo: u64,
        dhi: u64,
        cur: Vec<u32>,
    }
    impl Walk<'_> {
        fn rec(&mut self, i: usize, sum: u64, out: &mut Vec<Monomial>) {
            if i == self.lo.len() {
                if sum >= self.dlo && sum <= self.dhi {
                    out.push(Monomial::new(self.cur.clone()));
                }
                return;
            }
            // The recursion is one level per variable; the loop runs over one exponent.
            for k in self.lo[i]..=self.hi[i] {
                if sum + u64::from(k) + self.rest_lo[i + 1] > self.dhi {
                    break;
                }
                self.cur.push(k);
                self.rec(i + 1, sum + u64::from(k), out);
                self.cur.pop();
            }
        }
    }
    let n = lo.len();
    if lo.iter().zip(hi).any(|(a, b)| a > b) {
        return;
    }
    let mut rest_lo = vec![0u64; n + 1];
    for i in (0..n).rev() {
        rest_lo[i] = rest_lo[i + 1] + u64::from(lo[i]);
    }
    let mut w = Walk { lo, hi, rest_lo, dlo: u64::from(dlo), dhi: u64::from(dhi), cur: Vec::with_capacity(n) };
    w.rec(0, 0, out);
}

/// `C(n + max_deg, n) − C(n + min_deg − 1, n)`: the length of [`full_basis`]`(n, min_deg,
/// max_deg)`, computed without enumerating it and saturating at `usize::MAX` (a support of
/// huge degree must not make a statistic allocate the whole basis).
pub(crate) fn basis_len(nvars: usize, min_deg: u32, max_deg: u32) -> usize {
    if min_deg > max_deg {
        return 0;
    }
    // C(n + d, n) = number of monomials of degree ≤ d in n variables; n multiplications.
    let upto = |d: u64| -> u128 {
        let mut c: u128 = 1;
        for i in 1..=nvars as u128 {
            c = c.saturating_mul(u128::from(d) + i) / i;
            if c > usize::MAX as u128 {
                return u128::MAX;
            }
        }
        c
    };
    let all = upto(u64::from(max_deg));
    let below = if min_deg == 0 { 0 } else { upto(u64::from(min_deg) - 1) };
    usize::try_from(all.saturating_sub(below)).unwrap_or(usize::MAX)
}

/// Statistics of a basis reduction, for reports.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BasisStats {
    /// Size of the full basis (all monomials of degree `⌈d_min/2⌉ … ⌊d_max/2⌋`).
    pub full: usize,
    /// Candidates after the bounding-box and direction tests.
    pub candidates: usize,
    /// Monomials removed by diagonal consistency.
    pub removed_diagonal: usize,
    /// Monomials removed by the exact hull LP.
    pub removed_hull: usize,
    /// Number of hull LPs solved.
    pub lps: usize,
    /// Final basis size.
    pub basis: usize,
}

/// The Newton-polytope basis of a support `S` (exponent vectors of equal length): the
/// monomials `α` with `2α ∈ conv(S)` that survive diagonal-consistency pruning. Sorted in
/// graded order. Empty for an empty support.
pub fn newton_basis(support: &[Monomial]) -> Vec<Monomial> {
    newton_basis_with_stats(support).0
}

/// [`newton_basis`] together with its [`BasisStats`].
pub fn newton_basis_with_stats(support: &[Monomial]) -> (Vec<Monomial>, BasisStats) {
    let mut stats = BasisStats::default();
    if support.is_empty() {
        return (Vec::new(), stats);
    }
    let n = support[0].exponents().len();
    let sset: HashSet<&[u32]> = support.iter().map(|m| m.exponents()).collect();
    let mut lo = vec![u32::MAX; n];
    let mut hi = vec![0; n];
    let (mut dmin, mut dmax) = (u32::MAX, 0);
    for m in support {
        for (i, &k) in m.exponents().iter().enumerate() {
            lo[i] = lo[i].min(k);
            hi[i] = hi[i].max(k);
        }
        dmin = dmin.min(m.degree());
        dmax = dmax.max(m.degree());
    }
    let lo: Vec<u32> = lo.iter().map(|&k| k.div_ceil(2)).collect();
    let hi: Vec<u32> = hi.iter().map(|&k| k / 2).collect();
    stats.full = basis_len(n, dmin.div_ceil(2), dmax / 2);
    let mut cand = Vec::new();
    enumerate(&lo, &hi, dmin.div_ceil(2), dmax / 2, &mut cand);

    // Direction test with w = e_i ± e_j.
    let mut dirs: Vec<(usize, usize, i64)> = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            dirs.push((i, j, 1));
            dirs.push((i, j, -1));
        }
    }
    let dot = |e: &[u32], (i, j, s): (usize, usize, i64)| e[i] as i64 + s * e[j] as i64;
    let support_max: Vec<i64> =
        dirs.iter().map(|&d| support.iter().map(|m| dot(m.exponents(), d)).max().unwrap_or(0)).collect();
    let neg_min: Vec<i64> =
        dirs.iter().map(|&d| support.iter().map(|m| -dot(m.exponents(), d)).max().unwrap_or(0)).collect();
    cand.retain(|a| {
        dirs.iter().enumerate().all(|(k, &d)| {
            let v = 2 * dot(a.exponents(), d);
            v <= support_max[k] && -v <= neg_min[k]
        })
    });
    stats.candidates = cand.len();

    // Candidates have α_i ≤ ⌊max_i/2⌋, so 2α_i ≤ max_i fits in u32.
    let doubled = |a: &Monomial| -> Vec<u32> { a.exponents().iter().map(|k| 2 * k).collect() };
    let mut basis: Vec<Monomial> = cand;
    let mut in_hull: HashSet<Vec<u32>> = HashSet::new();
    loop {
        // Diagonal consistency to a fixpoint.
        stats.removed_diagonal += diagonal_consistency(&sset, &mut basis);
        // Exact hull test for the doubtful ones.
        let mut removed = false;
        let mut keep = Vec::with_capacity(basis.len());
        for a in &basis {
            let two = doubled(a);
            if sset.contains(two.as_slice()) || in_hull.contains(&two) {
                keep.push(true);
                continue;
            }
            stats.lps += 1;
            let inside = hull_contains(support, &two);
            if inside {
                in_hull.insert(two);
            } else {
                removed = true;
            }
            keep.push(inside);
        }
        let before = basis.len();
        let mut it = keep.iter();
        basis.retain(|_| *it.next().expect("same length"));
        stats.removed_hull += before - basis.len();
        if !removed {
            break;
        }
    }
    basis.sort();
    stats.basis = basis.len();
    (basis, stats)
}

/// Stage 2 of [`newton_basis`] on one Gram block, to a fixpoint: drops every `α` with
/// `2α ∉ S` that is not `β + γ` for two other elements `β ≠ γ` of the block (its diagonal
/// entry `Q_αα` must then vanish, and with it the whole row). Returns how many were dropped.
fn diagonal_consistency(support: &HashSet<&[u32]>, basis: &mut Vec<Monomial>) -> usize {
    let removed_before = basis.len();
    loop {
        let set: HashSet<&[u32]> = basis.iter().map(|m| m.exponents()).collect();
        let keep: Vec<bool> = basis
            .iter()
            .map(|a| {
                // 2α in u64: a block passed to `prune_blocks` may hold any exponents. If 2α does
                // not fit u32 it is in no support, and γ = 2α − β must still fit to be in the set.
                let two: Vec<u64> = a.exponents().iter().map(|&k| 2 * u64::from(k)).collect();
                let two32: Option<Vec<u32>> = two.iter().map(|&t| u32::try_from(t).ok()).collect();
                if two32.is_some_and(|t| support.contains(t.as_slice())) {
                    return true;
                }
                basis.iter().any(|b| {
                    if b == a {
                        return false;
                    }
                    let mut g = Vec::with_capacity(two.len());
                    for (&t, &bk) in two.iter().zip(b.exponents()) {
                        match t.checked_sub(u64::from(bk)).and_then(|d| u32::try_from(d).ok()) {
                            Some(d) => g.push(d),
                            None => return false,
                        }
                    }
                    set.contains(g.as_slice())
                })
            })
            .collect();
        let before = basis.len();
        let mut it = keep.iter();
        basis.retain(|_| *it.next().expect("same length"));
        if basis.len() == before {
            return removed_before - basis.len();
        }
    }
}

/// Diagonal consistency ([`newton_basis`], stage 2) for a block-diagonal Gram matrix
/// `p = Σ_b m_bᵀQ_b m_b`: products only pair monomials of the same block, so a monomial kept
/// by the whole basis can still be forced to zero inside its block (e.g. `e²t` when `e⁴t²`
/// is not in the support and the block holds no other pair that multiplies to it). Returns
/// the pruned blocks and the number of monomials dropped.
pub fn prune_blocks(support: &[Monomial], blocks: &[Vec<Monomial>]) -> (Vec<Vec<Monomial>>, usize) {
    let sset: HashSet<&[u32]> = support.iter().map(|m| m.exponents()).collect();
    let mut removed = 0;
    let out = blocks
        .iter()
        .map(|b| {
            let mut b = b.clone();
            removed += diagonal_consistency(&sset, &mut b);
            b
        })
        .collect();
    (out, removed)
}

/// Exact-as-possible test `point ∈ conv(support)` by the LP `λ ≥ 0, Σλ = 1, Σ λ_s s = point`.
/// Returns `false` only if Clarabel proves the LP infeasible.
fn hull_contains(support: &[Monomial], point: &[u32]) -> bool {
    let n = point.len();
    let k = support.len();
    let m = n + 1 + k;
    let mut colptr = Vec::with_capacity(k + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for (s, mono) in support.iter().enumerate() {
        for (i, &e) in mono.exponents().iter().enumerate() {
            if e != 0 {
                rowval.push(i);
                nzval.push(e as f64);
            }
        }
        rowval.push(n);
        nzval.push(1.0);
        rowval.push(n + 1 + s);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, k, colptr, rowval, nzval);
    let mut b: Vec<f64> = point.iter().map(|&e| e as f64).collect();
    b.push(1.0);
    b.extend(std::iter::repeat_n(0.0, k));
    let p = CscMatrix::zeros((k, k));
    let q = vec![0.0; k];
    let cones = [SupportedConeT::ZeroConeT(n + 1), SupportedConeT::NonnegativeConeT(k)];
    let settings = DefaultSettings { verbose: false, ..DefaultSettings::default() };
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, settings) else {
        return true;
    };
    solver.solve();
    !matches!(solver.solution.status, SolverStatus::PrimalInfeasible)
}

/// Splits a basis into the parity classes of a sign symmetry `z_i ↦ −z_i` for the variables
/// with `flipped[i]` (exponents aligned with `flipped`): monomials even under the symmetry
/// first, then the odd ones. A polynomial invariant under the symmetry that is `mᵀQm` with
/// `Q ⪰ 0` is also `m_evenᵀQ_e m_even + m_oddᵀQ_o m_odd` (average `Q` with its image under the
/// symmetry: the cross blocks cancel), so the block-diagonal Gram loses nothing.
pub fn parity_blocks(basis: &[Monomial], flipped: &[bool]) -> Vec<Vec<Monomial>> {
    let mut even = Vec::new();
    let mut odd = Vec::new();
    for m in basis {
        // Only the parity of the flipped degree matters: XOR of the low bits, no sum to overflow.
        let is_odd = m.exponents().iter().zip(flipped).filter(|(_, f)| **f).fold(false, |p, (a, _)| p ^ (a % 2 == 1));
        if !is_odd {
            even.push(m.clone());
        } else {
            odd.push(m.clone());
        }
    }
    vec![even, odd]
}

/// Splits a basis into the parity classes of a group of sign symmetries given by generators,
/// `flipped[g][i]` whether generator `g` flips variable `i` (exponents aligned with each
/// `flipped[g]`): one block per class `c` (bit `g` of `c` set when the monomial is odd under
/// generator `g`), in increasing `c`; with several generators only the classes some monomial
/// falls in (there are `2^k` classes and a decoupled system has one generator per axis). With
/// one generator it is [`parity_blocks`], whose two blocks may be empty. A polynomial invariant under the group that is `mᵀQm` with `Q ⪰ 0` is
/// also the sum over the classes (average `Q` over the group: a cross block between two
/// classes changes sign under a generator that separates them, and cancels), so the
/// block-diagonal Gram loses nothing.
pub fn class_blocks(basis: &[Monomial], flipped: &[Vec<bool>]) -> Vec<Vec<Monomial>> {
    if let [one] = flipped {
        return parity_blocks(basis, one);
    }
    let mut blocks: std::collections::BTreeMap<u64, Vec<Monomial>> = std::collections::BTreeMap::new();
    for m in basis {
        let class = flipped.iter().enumerate().fold(0u64, |c, (g, f)| {
            let odd = m.exponents().iter().zip(f).filter(|(_, f)| **f).fold(false, |p, (a, _)| p ^ (a % 2 == 1));
            if odd {
                c | 1 << g
            } else {
                c
            }
        });
        blocks.entry(class).or_default().push(m.clone());
    }
    blocks.into_values().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn monos(v: &[&[u32]]) -> Vec<Monomial> {
        v.iter().map(|e| Monomial::new(e.to_vec())).collect()
    }

    #[test]
    fn full_basis_counts() {
        assert_eq!(full_basis(2, 0, 2).len(), 6);
        assert_eq!(full_basis(7, 0, 2).len(), 36);
        assert_eq!(full_basis(3, 1, 1).len(), 3);
        for n in 0..5 {
            for lo in 0..5 {
                for hi in 0..6 {
                    assert_eq!(basis_len(n, lo, hi), full_basis(n, lo, hi).len(), "n {n}, degrees {lo}..={hi}");
                }
            }
        }
        // No overflow and no enumeration for absurd degrees.
        assert_eq!(basis_len(1, 0, u32::MAX), 1 << 32);
        assert_eq!(basis_len(40, 0, u32::MAX), usize::MAX);
    }

    #[test]
    fn exponents_near_u32_max_do_not_overflow() {
        let top = u32::MAX;
        // Enumeration with an exponent range ending at u32::MAX stops without `k += 1` overflow.
        let mut out = Vec::new();
        enumerate(&[top - 1], &[top], top - 1, top, &mut out);
        assert_eq!(out, monos(&[&[top - 1], &[top]]));
        // Degree sums beyond u32 are excluded, not wrapped into range.
        let mut out = Vec::new();
        enumerate(&[top, top], &[top, top], 0, top, &mut out);
        assert!(out.is_empty());
        // Diagonal consistency and parity with huge exponents: no `2 * k` or sum overflow.
        let (blocks, _) = prune_blocks(&monos(&[&[0, 0]]), &[monos(&[&[top, 1], &[0, 0]])]);
        assert_eq!(blocks[0], monos(&[&[0, 0]]));
        let p = parity_blocks(&monos(&[&[top, top], &[top, top - 1]]), &[true, true]);
        assert_eq!((p[0].len(), p[1].len()), (1, 1));
    }

    #[test]
    fn motzkin_basis() {
        // x^4y^2 + x^2y^4 - 3x^2y^2 + 1
        let s = monos(&[&[4, 2], &[2, 4], &[2, 2], &[0, 0]]);
        let (b, st) = newton_basis_with_stats(&s);
        assert_eq!(b, monos(&[&[0, 0], &[1, 1], &[1, 2], &[2, 1]]));
        assert!(st.full > b.len());
    }

    #[test]
    fn hull_lp_removes_interior_gap() {
        // x^4 + y^4 + 1: half Newton polytope is the triangle 0, (2,0), (0,2): basis = all of
        // degree ≤ 2 (6 monomials) — every point of the triangle is a lattice point of ½ conv.
        let s = monos(&[&[0, 0], &[4, 0], &[0, 4]]);
        assert_eq!(newton_basis(&s).len(), 6);
        // x^4 y^0 + x^0 y^4 (homogeneous quartic): basis x^2, xy, y^2.
        let s = monos(&[&[4, 0], &[0, 4]]);
        assert_eq!(newton_basis(&s), monos(&[&[0, 2], &[1, 1], &[2, 0]]));
        // Point outside the hull but inside the bounding box and direction tests:
        // support {(0,0),(2,0),(0,2),(6,6)}?  conv contains (3,3)/… use the LP directly.
        assert!(hull_contains(&monos(&[&[0, 0], &[4, 0], &[0, 4]]), &[2, 2]));
        assert!(!hull_contains(&monos(&[&[0, 0], &[4, 0], &[0, 4]]), &[2, 4]));
    }
}
