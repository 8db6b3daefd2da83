//! The rigorous check of a program's SOS constraints and multipliers (the module doc of
//! [`super`] states what it proves), including the exact repair of unmatched coefficients.

use super::cholesky::{shift_for, verify_pd};
use super::exact::sign_of_sum_of_products;
use super::interval::{div_up, Interval};
use super::{ProofMethod, RigorousCheck, RigorousStatus};
use crate::expr::AffineExpr;
use crate::program::{Gram, GramOrigin, SosData, SosProgram, VarKind};
use std::cmp::Ordering;
use std::collections::{HashMap, HashSet};

/// The terms of an affine expression that multiply one decision variable (`None`: the
/// constant): `K_v(θ) = Σ c·θ_{i₁}⋯θ_{i_k}` enclosed, and its products for exact evaluation.
struct Group {
    var: Option<u32>,
    k: Interval,
    products: Vec<Vec<f64>>,
}

impl Group {
    /// `K_v(θ)` is exactly zero.
    fn k_is_zero(&self) -> bool {
        self.k.is_zero() || sign_of_sum_of_products(self.products.iter().map(Vec::as_slice)) == Some(Ordering::Equal)
    }
}

/// `e = K₀(θ) + Σ_v K_v(θ)·x_v`, grouped by variable (the terms of one variable are consecutive
/// in `e`'s key order; the grouping is exact algebra and lets interval arithmetic see an exact
/// cancellation inside `K_v`, such as the `−(lo + hi)` of a symmetric box). Every product
/// `c·θ⋯` and every sum is rounded outward. A parameter index out of range gives NaN.
fn groups(e: &AffineExpr, theta: &[f64]) -> Vec<Group> {
    let mut out: Vec<Group> = Vec::new();
    for (key, c) in e.terms() {
        if out.last().is_none_or(|g| g.var != key.var) {
            out.push(Group { var: key.var, k: Interval::ZERO, products: Vec::new() });
        }
        let g = out.last_mut().expect("pushed");
        let mut t = Interval::point(c);
        let mut factors = vec![c];
        for &p in &key.params {
            let th = theta.get(p as usize).copied().unwrap_or(f64::NAN);
            t = t.mul_point(th);
            factors.push(th);
        }
        g.k = g.k + t;
        g.products.push(factors);
    }
    out
}

/// The decision values as enclosures: the returned `x_v`, widened to `[x_v − d_v, x_v + d_v]`
/// for the multiplier entries that the repair perturbs. A missing value is NaN.
pub(crate) struct Values<'a> {
    x: &'a [f64],
    radius: HashMap<u32, f64>,
}

impl Values<'_> {
    fn get(&self, v: u32) -> Interval {
        let x = self.x.get(v as usize).copied().unwrap_or(f64::NAN);
        match self.radius.get(&v) {
            Some(&r) => Interval::around(x, r),
            None => Interval::point(x),
        }
    }
}

/// The enclosure of `Σ_v K_v·x_v` over the groups.
fn enclose_groups(gs: &[Group], vals: &Values) -> Interval {
    gs.iter().fold(Interval::ZERO, |acc, g| match g.var {
        None => acc + g.k,
        Some(v) => acc + g.k * vals.get(v),
    })
}

/// The exact sign of `Σ_v K_v·x_v` at the returned values (`None`: not finite).
fn exact_sign(gs: &[Group], x: &[f64]) -> Option<Ordering> {
    let mut all: Vec<Vec<f64>> = Vec::new();
    for g in gs {
        for p in &g.products {
            let mut f = p.clone();
            if let Some(v) = g.var {
                f.push(x.get(v as usize).copied().unwrap_or(f64::NAN));
            }
            all.push(f);
        }
    }
    sign_of_sum_of_products(all.iter().map(Vec::as_slice))
}

/// The Gram block `Q` of `gram` at `x`, row-major (NaN for a missing value).
pub(crate) fn gram_values(gram: &Gram, x: &[f64]) -> Vec<f64> {
    let n = gram.order();
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            q[i * n + j] = x.get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN);
        }
    }
    q
}

/// The products `m_i m_j` (`i ≤ j`, column-wise) of every Gram block of `s`.
fn products(program: &SosProgram, s: &SosData) -> Vec<Vec<Vec<u32>>> {
    s.grams
        .iter()
        .map(|&g| {
            let gram = &program.gram(g);
            let k = gram.order();
            let mut out = Vec::with_capacity(k * (k + 1) / 2);
            for j in 0..k {
                for i in 0..=j {
                    out.push(gram.basis[i].mul(&gram.basis[j]).into_exponents());
                }
            }
            out
        })
        .collect()
}

/// An unmatched coefficient of a constraint: its groups, its enclosure at the returned values,
/// and whether it is exactly zero there.
struct Unmatched {
    groups: Vec<Group>,
    value: Interval,
    zero: bool,
}

/// The rigorous checks of the SOS constraints whose floating-point pre-filter passed
/// (`run[c]`) and of every multiplier (in program order; `run_mult[k]` for the k-th
/// multiplier Gram).
///
/// 1. For every checked constraint, each coefficient of a monomial no Gram product produces
///    must be exactly zero: its enclosure is `[0, 0]`, or its exact value is (big-integer
///    arithmetic, [`super::exact`]).
/// 2. **Repair.** A nonzero one, `L_α = Σ_v K_v x_v ≠ 0`, is absorbed, when possible, by a real
///    perturbation `δ_v = −L_α / K_v` of one *multiplier* Gram entry `x_v` whose coefficient
///    `K_v` is provably nonzero in `L_α` and exactly zero in every other unmatched coefficient
///    of every checked constraint (so each repair zeroes its own coefficient and touches no
///    other; `|δ_v| ≤ d_v = |L_α|/|K_v|`, rounded up). The multipliers are existentially
///    quantified in the certificate — `V̂`, `K̂`, `γ` and the constraints' own Gram matrices
///    are not perturbed — so the proof then holds for multipliers within `d_v` of the returned
///    ones: every matched residual is enclosed with `x_v ∈ [x_v − d_v, x_v + d_v]`, and the
///    multiplier's Gram matrix is proved positive definite with radius `d_v` (Rump's
///    Corollary 2.7 covers every matrix in that box).
/// 3. Matched residuals enclosed, `ρ`, Rump's test per block ([`super::cholesky`]).
///
/// Also returns the repair radii `d_v` of the perturbed multiplier entries (the exact check on
/// a reduced basis must not rely on them, [`super::face`]).
pub(crate) fn check_program(
    program: &SosProgram,
    x: &[f64],
    theta: &[f64],
    run: &[bool],
    run_mult: &[bool],
) -> (Vec<RigorousCheck>, Vec<RigorousCheck>, HashMap<u32, f64>) {
    let is_multiplier_entry = |v: u32| {
        program
            .var_records()
            .get(v as usize)
            .is_some_and(|i| matches!(i.kind, VarKind::Gram(g) if program.gram(g).origin == GramOrigin::Multiplier))
    };
    let prods: Vec<Vec<Vec<Vec<u32>>>> = program
        .sos_records()
        .iter()
        .zip(run)
        .map(|(s, &r)| if r { products(program, s) } else { Vec::new() })
        .collect();
    // 1. Unmatched coefficients.
    let mut unmatched: Vec<Vec<(Vec<u32>, Unmatched)>> = Vec::with_capacity(program.sos_records().len());
    for (c, s) in program.sos_records().iter().enumerate() {
        let mut out = Vec::new();
        if run[c] {
            let matched: HashSet<&[u32]> = prods[c].iter().flatten().map(Vec::as_slice).collect();
            for (m, e) in s.poly.terms() {
                if matched.contains(m.exponents()) {
                    continue;
                }
                let gs = groups(e, theta);
                let value = enclose_groups(&gs, &Values { x, radius: HashMap::new() });
                let zero = value.is_zero() || exact_sign(&gs, x) == Some(Ordering::Equal);
                out.push((m.exponents().to_vec(), Unmatched { groups: gs, value, zero }));
            }
        }
        unmatched.push(out);
    }
    // 2. Repair: which unmatched coefficients each multiplier entry touches.
    let mut touches: HashMap<u32, usize> = HashMap::new();
    for u in unmatched.iter().flatten() {
        for g in &u.1.groups {
            if let Some(v) = g.var {
                if is_multiplier_entry(v) && !g.k_is_zero() {
                    *touches.entry(v).or_insert(0) += 1;
                }
            }
        }
    }
    let mut radius: HashMap<u32, f64> = HashMap::new();
    // Per constraint: every unmatched coefficient zero or repaired, and the largest repair.
    let mut repaired_ok = vec![true; program.sos_records().len()];
    let mut repair_size = vec![0.0f64; program.sos_records().len()];
    let mut unmatched_bound = vec![0.0f64; program.sos_records().len()];
    for (c, list) in unmatched.iter().enumerate() {
        for (_, u) in list {
            if u.zero {
                continue;
            }
            unmatched_bound[c] = unmatched_bound[c].max(u.value.mag());
            let pick = u.groups.iter().find_map(|g| {
                let v = g.var?;
                let private = touches.get(&v) == Some(&1) && !radius.contains_key(&v);
                (is_multiplier_entry(v) && private && g.k.mig() > 0.0 && u.value.is_finite()).then_some((v, g.k.mig()))
            });
            match pick {
                Some((v, kmig)) => {
                    let d = div_up(u.value.mag(), kmig);
                    if d.is_finite() {
                        radius.insert(v, d);
                        repair_size[c] = repair_size[c].max(d);
                    } else {
                        repaired_ok[c] = false;
                    }
                }
                None => repaired_ok[c] = false,
            }
        }
    }
    let vals = Values { x, radius };
    // 3. Matched residuals and Rump's test, per constraint.
    let mut checks = Vec::with_capacity(program.sos_records().len());
    for (c, s) in program.sos_records().iter().enumerate() {
        if !run[c] {
            checks.push(RigorousCheck::SKIPPED);
            continue;
        }
        let mut out = RigorousCheck {
            status: RigorousStatus::Proved,
            residual_bound: 0.0,
            unmatched_bound: unmatched_bound[c],
            shift: 0.0,
            multiplier_perturbation: repair_size[c],
            proof: ProofMethod::IntervalCholesky,
        };
        if !repaired_ok[c] {
            out.status = RigorousStatus::UnmatchedResidual;
            checks.push(out);
            continue;
        }
        let unmatched_set: HashSet<&[u32]> = unmatched[c].iter().map(|(a, _)| a.as_slice()).collect();
        // Coefficient α ↦ enclosure of r_α (matched monomials only).
        let mut res: HashMap<&[u32], Interval> = HashMap::with_capacity(s.poly.num_terms());
        for (m, e) in s.poly.terms() {
            if !unmatched_set.contains(m.exponents()) {
                res.insert(m.exponents(), enclose_groups(&groups(e, theta), &vals));
            }
        }
        let mut blocks = Vec::with_capacity(s.grams.len());
        for (b, &g) in s.grams.iter().enumerate() {
            let gram = &program.gram(g);
            let k = gram.order();
            let q = gram_values(gram, x);
            let mut t = 0;
            for j in 0..k {
                for i in 0..=j {
                    // 2·Q_ij is exact (or overflows to ±∞, which fails below).
                    let w = if i == j { q[i * k + j] } else { 2.0 * q[i * k + j] };
                    let e = res.entry(prods[c][b][t].as_slice()).or_insert(Interval::ZERO);
                    *e = e.sub_point(w);
                    t += 1;
                }
            }
            blocks.push((k, q));
        }
        let mut finite = true;
        for r in res.values() {
            finite &= r.is_finite();
            out.residual_bound = out.residual_bound.max(r.mag());
        }
        if !finite {
            out.status = RigorousStatus::NotFinite;
            checks.push(out);
            continue;
        }
        let rho = out.residual_bound;
        for (b, (k, q)) in blocks.iter().enumerate() {
            let diag: Vec<f64> = (0..*k).map(|i| q[i * k + i]).collect();
            out.shift = out.shift.max(shift_for(&diag, rho));
            if let Err(reason) = verify_pd(q, *k, rho) {
                out.status = RigorousStatus::NotPositiveDefinite { block: b, reason };
                break;
            }
        }
        checks.push(out);
    }
    // Multipliers: σ = mᵀQm by construction; Q (perturbed by the repair within its radius) is
    // proved positive definite.
    let mut mult = Vec::new();
    for (k, gram) in program.grams().iter().filter(|g| g.origin == GramOrigin::Multiplier).enumerate() {
        if !run_mult.get(k).copied().unwrap_or(false) {
            mult.push(RigorousCheck::SKIPPED);
            continue;
        }
        let n = gram.order();
        let q = gram_values(gram, x);
        let mut r = 0.0f64;
        for j in 0..n {
            for i in 0..=j {
                if let Some(&d) = vals.radius.get(&gram.var(i, j)) {
                    r = r.max(d);
                }
            }
        }
        let mut out = RigorousCheck {
            status: RigorousStatus::Proved,
            residual_bound: 0.0,
            unmatched_bound: 0.0,
            shift: shift_for(&(0..n).map(|i| q[i * n + i]).collect::<Vec<_>>(), r),
            multiplier_perturbation: r,
            proof: ProofMethod::IntervalCholesky,
        };
        if let Err(reason) = verify_pd(&q, n, r) {
            out.status = RigorousStatus::NotPositiveDefinite { block: 0, reason };
        }
        mult.push(out);
    }
    (checks, mult, vals.radius)
}
