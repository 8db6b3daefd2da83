//! Facial reduction: re-solving an SOS constraint whose Gram matrices are all singular over a
//! reduced *polynomial* basis, so that it can be certified exactly.
//!
//! **Why.** If `Q ⪰ 0` and `vᵀQv = 0` then `Qv = 0`. When the polynomial forces some
//! combination `vᵀm` of the basis monomials to vanish in every decomposition — Rosenbrock's
//! `(1 − x)² + 100(y − x²)²` over the Newton basis `m = [1, y, x, x²]` forces `v = (0, 1, 0, 1)`:
//! the `{y, x²}` block of every Gram is `[[100, −100], [−100, 100]]` — every feasible Gram lies
//! on the face `Q = WQ′Wᵀ` of the PSD cone, `W` spanning `v⊥`. No Gram is positive definite, so
//! the rigorous check (which needs a margin) never passes, at any objective value. Over the
//! polynomial basis `b = Wᵀm` (for Rosenbrock `[1, x, x² − y]`) the Gram `Q′` can be
//! definite. Dropping monomials is not enough: `v` is not a coordinate vector.
//!
//! **How** ([`SosSolver::solve_with_facial_reduction`]):
//!
//! 1. Solve as [`SosSolver::solve`]. If the certificate passes, that solution is returned
//!    untouched — a program that certifies is never re-solved.
//! 2. For every SOS constraint whose check failed with a Gram block singular to the solver's
//!    accuracy (`λ_min ≤ kernel_tol·max_i Q_ii`): the numerical kernel `N` is the eigenvectors
//!    below that threshold, cut at the largest ratio between consecutive eigenvalues (the
//!    forced zeros sit orders of magnitude below the smallest genuine eigenvalue).
//! 3. *Rationalise* `N`: its reduced row echelon form (full pivoting, so that a pivot is never
//!    an entry polluted by the solver's error), each row rounded to integers over the smallest
//!    common denominator `d ≤` [`FacialSettings::max_denominator`] that moves no `d·v_c` by
//!    more than [`FacialSettings::rational_tol`]; each rational kernel vector must still nearly be a
//!    kernel vector of the solved Gram (`‖Qv‖_∞ ≤ rational_tol·max Q_ii·‖v‖`). `W`, exact, spans the
//!    rational null space of the echelon rows: one basis polynomial `b_f = m_f − Σ_r R_rf m_{p_r}`
//!    per non-pivot monomial `m_f`, divided by a power of two to a norm near 1 (so that the
//!    re-solve is well scaled). (On a Gram already reduced, `W ← W·W″`.) If the widest gap
//!    does not rationalise, the other cuts are tried, widest first, and an echelon row that
//!    does not rationalise is dropped (its pivot turns free): a near-zero eigenvalue that is
//!    not forced — the polynomial's near-minimiser, when the objective bound is close to the
//!    optimum — can fall below the widest gap, and its eigenvector is not a rational kernel
//!    vector. The first cut whose rows all rationalise is taken, otherwise the one that keeps
//!    the most rows.
//! 4. Re-solve with the Gram over `b` (same variables, parameters and settings; the reduced
//!    Gram keeps the variable slots, [`crate::program`]), and check: a reduced constraint gets
//!    the exact check of [`crate::certificate`]'s `face` module (exact projection onto the
//!    polynomial's affine space, exact `LDLᵀ`). Repeat from 2 while the check fails with a
//!    singular Gram, at most [`FacialSettings::max_rounds`] re-solves.
//!
//! **Soundness never depends on `W`.** A wrong face (a kernel rounded to the wrong rational)
//! makes the re-solve infeasible or the exact check fail; it cannot make a false certificate.
//!
//! **Objective values.** A real zero of the polynomial at the optimum (Rosenbrock's minimiser
//! `(1, 1)` at `γ* = 0`) makes even the reduced Gram singular at `γ*`: certify a value below
//! `γ*` (a margin, as for any rigorous check), and identify the face there — the forced zeros
//! are then far below the genuine eigenvalues, and the kernel is accurate.
//!
//! Why a method and not the default of `solve`: the synthesis re-solves programs that fail
//! certification on purpose (bisection probes), and its results must not change; facial
//! reduction is for programs whose failure is structural.

use crate::error::{Result, SosError};
use crate::program::{basis_strings, FaceBasis, Gram, SosProgram};
use crate::rational::{to_f64, Rat};
use crate::report::SolveStatus;
pub use crate::report::{FacialReport, FacialRound, FacialStop};
use crate::sdp::SosSolver;
use crate::solution::SosSolution;
use crate::CheckKind;
use nalgebra::DMatrix;
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use std::collections::BTreeMap;
use std::sync::Arc;

/// Settings of facial reduction.
#[derive(Clone, Debug, PartialEq)]
pub struct FacialSettings {
    /// At most this many re-solves.
    pub max_rounds: usize,
    /// An eigenvalue of a solved Gram block is a kernel candidate iff it is at most this
    /// fraction of the block's largest diagonal entry.
    pub kernel_tol: f64,
    /// The largest denominator of a rationalised kernel entry.
    pub max_denominator: u64,
    /// The largest rounding of `d·v` to an integer, for a row `v` of the kernel's echelon form
    /// (pivot `1`) and its common denominator `d`.
    pub rational_tol: f64,
}

impl Default for FacialSettings {
    /// 4 rounds; kernel below `10⁻⁶` of the largest diagonal entry (interior-point solvers stop
    /// at about `10⁻⁸` relative, and a forced zero came out at `10⁻¹³`–`10⁻⁹` on the tests'
    /// problems); denominators up to 100; `d·v` rounded by at most `0.05` — the solver's error
    /// pollutes a kernel vector by about its residual over the gap to the next eigenvalue
    /// (`2·10⁻³` for Rosenbrock at `γ = −10⁻⁴`, `5·10⁻⁴` for Goldstein–Price at `γ = 2.99`,
    /// times `d = 27` there).
    fn default() -> Self {
        FacialSettings { max_rounds: 4, kernel_tol: 1e-6, max_denominator: 100, rational_tol: 0.05 }
    }
}

impl SosSolver {
    /// [`SosSolver::solve`], then facial reduction while the certificate fails with a singular
    /// SOS-constraint Gram (see [`crate::facial`]). A solution that certifies at once is
    /// returned untouched. Otherwise the last successful solve is returned, certified or not,
    /// with [`SosSolution::facial_reduction`] saying what was done; its program
    /// ([`SosSolution::program`]) has the reduced bases. Errors of the first solve are
    /// returned as from `solve`.
    pub fn solve_with_facial_reduction(&self, fs: &FacialSettings) -> Result<SosSolution> {
        let mut sol = self.solve()?;
        if sol.certified() {
            return Ok(sol);
        }
        let mut report = FacialReport { rounds: Vec::new(), stop: FacialStop::RoundLimit, solves: 1 };
        let mut current = self.clone();
        loop {
            if sol.certified() {
                report.stop = FacialStop::Certified;
                break;
            }
            if report.solves > fs.max_rounds {
                report.stop = FacialStop::RoundLimit;
                break;
            }
            let (program, rounds) = match reduce(current.program(), &sol, fs) {
                Ok(r) => r,
                Err(stop) => {
                    report.stop = stop;
                    break;
                }
            };
            let next = current.recompiled(&program)?;
            report.solves += 1;
            match next.solve() {
                Ok(s) => {
                    sol = s;
                    current = next;
                    report.rounds.extend(rounds);
                }
                Err(e) => {
                    report.stop = FacialStop::ResolveFailed { status: status_of(&e) };
                    break;
                }
            }
        }
        sol.facial = Some(report);
        Ok(sol)
    }
}

fn status_of(e: &SosError) -> SolveStatus {
    match e {
        SosError::Infeasible { info, .. }
        | SosError::DualInfeasible { info }
        | SosError::IterationLimit { info }
        | SosError::TimeLimit { info }
        | SosError::NumericalTrouble { info, .. } => info.status,
        _ => SolveStatus::Other,
    }
}

/// The program with every singular Gram block of a failed SOS constraint reduced, or why not.
fn reduce(
    program: &SosProgram,
    sol: &SosSolution,
    fs: &FacialSettings,
) -> std::result::Result<(SosProgram, Vec<FacialRound>), FacialStop> {
    let cert = sol.certificate();
    let mut out = program.clone();
    let mut rounds = Vec::new();
    for (s, chk) in program.sos_records().iter().zip(cert.sos.iter().filter(|c| c.kind == CheckKind::Constraint)) {
        // (NaN counts as not singular.)
        let singular = chk.lambda_min <= fs.kernel_tol * chk.gram_scale;
        if chk.passed || !singular {
            continue;
        }
        for &g in &s.grams {
            let gram = &program.gram(g);
            let n = gram.order();
            let q =
                DMatrix::from_fn(n, n, |i, j| sol.values().get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN));
            let kernels = kernels(&q, fs.kernel_tol);
            if kernels.is_empty() {
                continue;
            }
            if kernels[0].ncols() == n {
                return Err(FacialStop::WholeBasis { gram: gram.name.clone() });
            }
            // The widest gap first; a cut that does not rationalise (a near-zero that is not
            // forced, such as the polynomial's near-minimiser, fell below the gap) falls back
            // to the next widest.
            // (Module doc, step 3: the first cut whose rows all rationalise, otherwise the one
            // that keeps the most rows.)
            let mut best: Option<Vec<Vec<Rat>>> = None;
            for k in kernels.iter().filter(|k| k.ncols() < n) {
                let Some(w2) = rational_complement(&q, k, fs) else { continue };
                let cols = w2.first().map_or(0, Vec::len);
                if cols == n - k.ncols() {
                    best = Some(w2);
                    break;
                }
                if best.as_ref().is_none_or(|b| cols < b.first().map_or(0, Vec::len)) {
                    best = Some(w2);
                }
            }
            let Some(w2) = best else {
                return Err(FacialStop::KernelNotRational { gram: gram.name.clone() });
            };
            let face = compose(gram, w2);
            let round =
                FacialRound { gram: gram.name.clone(), from: n, to: face.order(), basis: basis_strings(gram, &face) };
            out.set_face(g, Arc::new(face));
            rounds.push(round);
        }
    }
    if rounds.is_empty() {
        Err(FacialStop::NotSingular)
    } else {
        Ok((out, rounds))
    }
}

/// The candidate numerical kernels of a symmetric block: for every `k` with the `k` smallest
/// eigenvalues at most `tol·max_i Q_ii`, the eigenvectors of those `k`, ordered by the ratio
/// `λ_k / λ_{k−1}` (the gap above the cut), largest first (empty: none below, or not finite).
fn kernels(q: &DMatrix<f64>, tol: f64) -> Vec<DMatrix<f64>> {
    let n = q.nrows();
    if n == 0 || q.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let scale = (0..n).map(|i| q[(i, i)].abs()).fold(0.0, f64::max);
    let e = q.clone().symmetric_eigen();
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let lam: Vec<f64> = idx.iter().map(|&i| e.eigenvalues[i]).collect();
    let below = lam.iter().take_while(|&&l| l <= tol * scale).count();
    // Ratios against a floor, so that zero or slightly negative eigenvalues compare.
    let floor = (f64::EPSILON * scale).max(f64::MIN_POSITIVE);
    let ratio = |k: usize| lam.get(k).map_or(f64::INFINITY, |&next| next.max(floor) / lam[k - 1].max(floor));
    let mut ks: Vec<usize> = (1..=below).collect();
    ks.sort_by(|&a, &b| ratio(b).total_cmp(&ratio(a)));
    ks.into_iter().map(|k| DMatrix::from_fn(n, k, |i, j| e.eigenvectors[(i, idx[j])])).collect()
}

/// The smallest common denominator `d ≤ max_den` with every `d·v_c` within `tol` of an
/// integer, and those integers over `d` (`None`: there is none). Rounding a row of the echelon
/// form *simultaneously* is what makes a polluted kernel rationalise to the right face: the
/// entries of one row share the denominator of their pivot minor (27 on Goldstein–Price), and
/// rounding each entry to its own simplest fraction picks a wrong one (`13/25` for
/// `14/27 + 5·10⁻⁴`).
fn common_denominator(v: &[f64], tol: f64, max_den: u64) -> Option<Vec<Rat>> {
    if v.iter().any(|x| !x.is_finite() || x.abs() > 1e12) {
        return None;
    }
    (1..=max_den).find_map(|d| {
        let df = d as f64;
        v.iter()
            .all(|x| (df * x - (df * x).round()).abs() <= tol)
            .then(|| v.iter().map(|x| Rat::new(BigInt::from((df * x).round() as i64), BigInt::from(d))).collect())
    })
}

/// An exact `W` whose columns span the orthogonal complement of a rational approximation of
/// the numerical kernel `K` (`n × k`): `n × (n − k)` if every row of `K`'s echelon form
/// rationalises, one column more for every row that does not (`None`: none does).
fn rational_complement(q: &DMatrix<f64>, kernel: &DMatrix<f64>, fs: &FacialSettings) -> Option<Vec<Vec<Rat>>> {
    let (n, k) = (kernel.nrows(), kernel.ncols());
    // Reduced row echelon form of Kᵀ with full pivoting.
    let mut a: Vec<Vec<f64>> = (0..k).map(|r| (0..n).map(|c| kernel[(c, r)]).collect()).collect();
    let mut pivot_cols: Vec<usize> = Vec::with_capacity(k);
    for r in 0..k {
        let mut best = (0.0, r, 0);
        for (rr, row) in a.iter().enumerate().skip(r) {
            for (c, v) in row.iter().enumerate() {
                if !pivot_cols.contains(&c) && v.abs() > best.0 {
                    best = (v.abs(), rr, c);
                }
            }
        }
        let (mag, pr, pc) = best;
        if mag < 1e-3 {
            return None; // numerically rank-deficient: eigenvectors are orthonormal, so not expected
        }
        a.swap(r, pr);
        let p = a[r][pc];
        for v in &mut a[r] {
            *v /= p;
        }
        let pivot_row = a[r].clone();
        for (rr, row) in a.iter_mut().enumerate() {
            if rr != r {
                let f = row[pc];
                for (v, p) in row.iter_mut().zip(&pivot_row) {
                    *v -= f * p;
                }
            }
        }
        pivot_cols.push(pc);
    }
    // Rationalise, with the pivot structure exact (1 on the pivot, 0 in the other pivot
    // columns). Each rational vector must still be nearly in the Gram's kernel: the solver's
    // error pollutes the float kernel by up to the rounding allowed (10⁻⁴ on the Motzkin
    // product), so the test is at that level; it catches a gross misrounding, and soundness
    // does not rest on it. A row that fails either is dropped (its pivot column turns free):
    // the kept rows still span part of the kernel.
    let scale = (0..n).map(|i| q[(i, i)].abs()).fold(0.0, f64::max);
    let near_kernel = |row: &[Rat]| {
        let v: Vec<f64> = row.iter().map(to_f64).collect();
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let qv = (0..n).map(|i| (0..n).map(|j| q[(i, j)] * v[j]).sum::<f64>().abs()).fold(0.0, f64::max);
        qv <= fs.rational_tol * scale * norm
    };
    let mut kept: Vec<(usize, Vec<Rat>)> = Vec::with_capacity(k);
    for (r, row) in a.iter().enumerate() {
        let mut v = row.clone();
        for (pr, &pc) in pivot_cols.iter().enumerate() {
            v[pc] = if pr == r { 1.0 } else { 0.0 };
        }
        if let Some(rat_row) = common_denominator(&v, fs.rational_tol, fs.max_denominator) {
            if near_kernel(&rat_row) {
                kept.push((pivot_cols[r], rat_row));
            }
        }
    }
    if kept.is_empty() {
        return None;
    }
    // The null space of the kept rows: one column per free (non-pivot) column f.
    let free: Vec<usize> = (0..n).filter(|c| !kept.iter().any(|(pc, _)| pc == c)).collect();
    let mut w = vec![vec![Rat::zero(); free.len()]; n];
    for (col, &f) in free.iter().enumerate() {
        w[f][col] = Rat::one();
        for (pc, row) in &kept {
            w[*pc][col] = -row[f].clone();
        }
    }
    Some(integral_columns(w))
}

/// `W` with every column scaled by the least common multiple of its denominators (and divided
/// by the gcd of its numerators), then divided by the power of two nearest its norm: the same
/// face, and basis polynomials whose coefficients are small integers over a power of two, so
/// that the products `b_i b_j` the solver sees are exact in `f64`. With rounded coefficients a
/// face without an interior point can turn infeasible. The power of two keeps every column's
/// norm within `√2` of 1: with integer columns alone, Goldstein–Price's `27y⁴ + 13x³y − 14x⁴`
/// (norm 33) scaled its Gram entries by `10⁻³` against the monomials', and the re-solve on the
/// face stopped at reduced accuracy (`max|r| = 5·10⁻²`, against `10⁻⁴` normalised).
fn integral_columns(mut w: Vec<Vec<Rat>>) -> Vec<Vec<Rat>> {
    let cols = w.first().map_or(0, Vec::len);
    for c in 0..cols {
        let mut den = BigInt::one();
        let mut num = BigInt::zero();
        for row in &w {
            den = den.lcm(row[c].denom());
            num = num.gcd(row[c].numer());
        }
        if num.is_zero() {
            continue;
        }
        let f = Rat::new(den.clone(), BigInt::one()) / Rat::new(num.clone(), BigInt::one());
        for row in &mut w {
            row[c] = &row[c] * &f;
        }
        // Divided by the power of two 2ᵏ (k ≥ 0) with ‖w_c‖²/4ᵏ in (1/2, 2].
        let norm2: f64 = w.iter().map(|row| to_f64(&row[c]).powi(2)).sum();
        let k = ((norm2.log2() - 1.0) / 2.0 - 1e-9).ceil();
        if k > 0.0 && k.is_finite() {
            let f = Rat::new(BigInt::one(), BigInt::one() << (k as usize));
            for row in &mut w {
                row[c] = &row[c] * &f;
            }
        }
    }
    w
}

/// The face of `gram` after a further reduction `W″` of its current Gram: `W = W₀·W″` over the
/// monomials (`W₀ = I` for a monomial Gram), with the products `w_ij b_i b_j` expanded exactly.
fn compose(gram: &Gram, w2: Vec<Vec<Rat>>) -> FaceBasis {
    let (w, slots) = match &gram.face {
        None => {
            let n = gram.basis.len();
            (w2, n * (n + 1) / 2)
        }
        Some(f) => {
            let cols = w2.first().map_or(0, Vec::len);
            let w = f
                .w
                .iter()
                .map(|row| {
                    (0..cols).map(|c| row.iter().zip(&w2).fold(Rat::zero(), |acc, (a, r2)| acc + a * &r2[c])).collect()
                })
                .collect();
            (integral_columns(w), f.slots)
        }
    };
    let m = &gram.basis;
    let n2 = w.first().map_or(0, Vec::len);
    let mut products = Vec::with_capacity(n2 * (n2 + 1) / 2);
    for j in 0..n2 {
        for i in 0..=j {
            let weight = Rat::from_integer(if i == j { 1 } else { 2 }.into());
            let mut poly: BTreeMap<Vec<u32>, Rat> = BTreeMap::new();
            for (a, ra) in w.iter().enumerate().filter(|(_, r)| !r[i].is_zero()) {
                for (c, rc) in w.iter().enumerate().filter(|(_, r)| !r[j].is_zero()) {
                    let e = m[a].mul(&m[c]).into_exponents();
                    *poly.entry(e).or_insert_with(Rat::zero) += &weight * &ra[i] * &rc[j];
                }
            }
            products.push(poly.into_iter().filter(|(_, c)| !c.is_zero()).collect::<Vec<_>>());
        }
    }
    let products_f64 = products
        .iter()
        .map(|p: &Vec<(Vec<u32>, Rat)>| p.iter().map(|(e, c)| (e.clone(), to_f64(c))).collect())
        .collect();
    FaceBasis { w, products, products_f64, slots }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_to_a_common_denominator() {
        let r = |n: i64, d: i64| Rat::new(n.into(), d.into());
        assert_eq!(common_denominator(&[0.0018, 1.0], 0.05, 100), Some(vec![r(0, 1), r(1, 1)]));
        // Goldstein–Price's second kernel row (14/27, −2/9, 2/3, 0, 1), polluted by 5·10⁻⁴:
        // each entry alone would round to 13/25.
        let row = [0.51905, -0.22207, 0.66696, 0.0, 1.0];
        assert_eq!(common_denominator(&row, 0.05, 100), Some(vec![r(14, 27), r(-2, 9), r(2, 3), r(0, 1), r(1, 1)]));
        assert_eq!(common_denominator(&[std::f64::consts::PI, 1.0], 1e-6, 100), None);
        assert_eq!(common_denominator(&[f64::NAN], 0.05, 100), None);
    }

    /// Rosenbrock's forced kernel `(0, 1, 0, 1)` over `[1, y, x, x²]`, polluted by `10⁻³`:
    /// `W` spans `[1, x, x² − y]` (or `[1, y − x², x]`, by the pivot), exactly.
    #[test]
    fn a_polluted_kernel_rationalises_to_the_exact_face() {
        let q = DMatrix::from_row_slice(
            4,
            4,
            &[1.0, 0.0, -1.0, 0.0, 0.0, 100.0, 0.0, -100.0, -1.0, 0.0, 1.0, 0.0, 0.0, -100.0, 0.0, 100.0],
        );
        let k = DMatrix::from_column_slice(4, 1, &[-0.0013, -0.7070, -0.0013, -0.7072]);
        let w = rational_complement(&q, &k, &FacialSettings::default()).expect("rational");
        // W's columns are orthogonal to (0, 1, 0, 1) exactly, and there are three.
        assert_eq!(w[0].len(), 3);
        for (a, b) in w[1].iter().zip(&w[3]) {
            assert!((a + b).is_zero());
        }
    }
}
