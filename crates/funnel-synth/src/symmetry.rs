//! A sign symmetry of the error dynamics, found by enumeration; the SOS programs of an
//! invariant problem lose nothing by being block-diagonalised over its parity classes.

use super::spec::SynthesisSpec;
use funnel_core::{Interval, Polynomial};

/// A sign symmetry `z ↦ Sz` (`S` diagonal, entries ±1) of the error dynamics: with the inputs
/// mapped by `u_j ↦ ±u_j`, `F_i(Sz, Su) = S_ii F_i(z, u)` for every equation, and every box of
/// a flipped variable is symmetric about 0. The SOS programs are then invariant, and their
/// symmetric solutions lose nothing (average any solution with its mirror image).
#[derive(Clone, Debug, PartialEq)]
pub struct Symmetry {
    /// Flipped variables (errors, region variables, remainders).
    pub flipped: Vec<String>,
    /// Per input, whether it flips.
    pub input_odd: Vec<bool>,
}

impl Symmetry {
    /// Flip flags aligned with `vars`.
    pub fn flags(&self, vars: &[String]) -> Vec<bool> {
        vars.iter().map(|v| self.flipped.contains(v)).collect()
    }

    /// True if the monomial (exponents aligned with `vars`) is odd under the symmetry.
    pub fn is_odd(&self, vars: &[String], exps: &[u32]) -> bool {
        vars.iter().zip(exps).filter(|(v, _)| self.flipped.contains(v)).map(|(_, a)| *a).sum::<u32>() % 2 == 1
    }
}

/// One parity condition on a set of sign flips, a bit per candidate variable: the flips `mask`
/// satisfy it when `popcount(mask & bits)` is even, or odd where `odd` is set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Parity {
    bits: u64,
    odd: bool,
}

impl Parity {
    fn holds(self, mask: u64) -> bool {
        ((mask & self.bits).count_ones() % 2 == 1) == self.odd
    }
}

/// The conditions under which `p(Sz) = σ·p(z)` (to `1e-12` relative, as
/// [`Polynomial::approx_eq_relative`] compares): `p(Sz)` negates exactly the terms whose
/// flipped exponents sum to an odd number, so the identity holds iff every term whose
/// coefficient matters (`2|c| > 1e-12·max(1, max|c|)`) has that parity equal to `σ`'s. `bit_of`
/// gives a variable's candidate bit (`None`: it never flips); `sign` is `σ` as a parity (its
/// bits, and `fixed` for flips already decided). Turning the check into bit arithmetic is what
/// lets the enumeration below try a million flips in well under a second, where forming
/// `p(Sz)` for each took minutes on a 16-state chain.
fn parity_conditions(
    p: &Polynomial,
    bit_of: &dyn Fn(&str) -> Option<usize>,
    fixed: &dyn Fn(&str) -> bool,
    sign: Parity,
) -> Vec<Parity> {
    let tol = 1e-12 * p.max_abs_coefficient().max(1.0);
    let bits: Vec<Option<usize>> = p.vars().iter().map(|v| bit_of(v)).collect();
    let fixed: Vec<bool> = p.vars().iter().map(|v| fixed(v)).collect();
    let mut out: Vec<Parity> = p
        .terms()
        .filter(|(_, c)| 2.0 * c.abs() > tol)
        .map(|(m, _)| {
            let mut cond = sign;
            for (k, &a) in m.exponents().iter().enumerate() {
                if a % 2 == 1 {
                    if let Some(b) = bits[k] {
                        cond.bits ^= 1 << b;
                    }
                    if fixed[k] {
                        cond.odd = !cond.odd;
                    }
                }
            }
            cond
        })
        .filter(|c| c.bits != 0 || c.odd)
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// Finds a nontrivial sign symmetry (some error flips) by enumeration over the flips of the
/// variables that occur and of the inputs; the first in enumeration order wins (masks in
/// increasing order, bit `i` the `i`-th of errors, symmetric region variables, remainders,
/// then the symmetric inputs). The variable names are distinct: they are one polynomial ring's.
///
/// `symmetric` says which region variables have boxes symmetric about 0
/// ([`SynthesisSpec::symmetric_about_zero`]): only those may flip.
pub(super) fn detect_symmetry(
    f0: &[Polynomial],
    fu: &[Vec<Polynomial>],
    evars: &[String],
    region_vars: &[String],
    unit_vars: &[String],
    input_bounds: &[Interval],
    symmetric: &dyn Fn(&str) -> bool,
) -> Option<Symmetry> {
    let mut cands: Vec<String> = evars.to_vec();
    cands.extend(region_vars.iter().filter(|v| symmetric(v)).cloned());
    cands.extend(unit_vars.iter().cloned());
    let inputs: Vec<usize> = (0..input_bounds.len()).filter(|&j| input_bounds[j].lo == -input_bounds[j].hi).collect();
    let n = cands.len() + inputs.len();
    if n > 20 {
        return None;
    }
    let bit_of = |v: &str| cands.iter().position(|c| c == v);
    let never = |_: &str| false;
    let mut conditions: Vec<Parity> = Vec::new();
    for i in 0..evars.len() {
        // F_i(Sz, Su) = s_i F_i(z, u): the drift with the sign of e_i, each input column with
        // the sign of e_i times its input's.
        let e_i = Parity { bits: 1 << i, odd: false };
        conditions.extend(parity_conditions(&f0[i], &bit_of, &never, e_i));
        for (j, column) in fu[i].iter().enumerate().take(input_bounds.len()) {
            let mut sign = e_i;
            if let Some(k) = inputs.iter().position(|&x| x == j) {
                sign.bits ^= 1 << (cands.len() + k);
            }
            conditions.extend(parity_conditions(column, &bit_of, &never, sign));
        }
    }
    conditions.sort_unstable();
    conditions.dedup();
    let errors: u64 = (1u64 << evars.len()) - 1;
    let mask = (1u64..(1u64 << n)).find(|&m| m & errors != 0 && conditions.iter().all(|c| c.holds(m)))?;
    let flipped: Vec<String> = (0..cands.len()).filter(|&i| mask & (1 << i) != 0).map(|i| cands[i].clone()).collect();
    let mut input_odd = vec![false; input_bounds.len()];
    for (k, &j) in inputs.iter().enumerate() {
        input_odd[j] = mask & (1 << (cands.len() + k)) != 0;
    }
    Some(Symmetry { flipped, input_odd })
}

/// `sym` extended to the variables of the reference rates `ẋ_r` that `V̂ = eᵀP(x_r)e` brings into
/// the decrease condition: each of `rate_vars` flips or not so that every rate is equivariant,
/// `ẋ_r(Sz) = ±ẋ_r(z)` with the sign of `x_r`'s own flip (then `∇_{x_r}V̂ · ẋ_r` is invariant
/// with `V̂`). `None` when no choice of flips does it (the formulation then has no symmetry); a
/// rate variable flips only if its box is symmetric about 0.
pub(super) fn extend_to_rates(
    sym: Symmetry,
    vref_vars: &[String],
    rates: &[Polynomial],
    rate_vars: &[String],
    spec: &SynthesisSpec,
) -> Option<Symmetry> {
    if vref_vars.is_empty() {
        return Some(sym);
    }
    let n = rate_vars.len();
    if n > 16 {
        return None;
    }
    // A variable `sym` flips already stays flipped whatever its bit (the flips are a union), so
    // its bit decides nothing and the least mask leaves it clear.
    let fixed = |v: &str| sym.flipped.iter().any(|f| f == v);
    let bit_of = |v: &str| if fixed(v) { None } else { rate_vars.iter().position(|r| r == v) };
    let mut conditions: Vec<Parity> = Vec::new();
    for (x, r) in vref_vars.iter().zip(rates) {
        // ẋ_r(Sz) = ±ẋ_r(z) with the sign of x_r's flip (decided already, or one of the rates).
        let sign = match bit_of(x) {
            Some(b) => Parity { bits: 1 << b, odd: false },
            None => Parity { bits: 0, odd: fixed(x) },
        };
        conditions.extend(parity_conditions(r, &bit_of, &fixed, sign));
    }
    let allowed: u64 = (0..n).filter(|&k| spec.symmetric_about_zero(&rate_vars[k])).fold(0, |m, k| m | 1 << k);
    let mask = (0u64..(1u64 << n)).find(|&m| m & !allowed == 0 && conditions.iter().all(|c| c.holds(m)))?;
    let mut flipped = sym.flipped;
    flipped.extend((0..n).filter(|&k| mask & (1 << k) != 0).map(|k| rate_vars[k].clone()));
    Some(Symmetry { flipped, input_odd: sym.input_odd })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// `p(Sz)` for the sign flips `flip`, formed term by term: the definition the parity
    /// conditions above stand for.
    fn flip_poly(p: &Polynomial, flip: &dyn Fn(&str) -> bool) -> Polynomial {
        let signs: Vec<bool> = p.vars().iter().map(|v| flip(v)).collect();
        let terms = p.terms().map(|(m, c)| {
            let odd = m.exponents().iter().zip(&signs).filter(|(_, s)| **s).map(|(a, _)| *a).sum::<u32>() % 2 == 1;
            (m.exponents().to_vec(), if odd { -c } else { c })
        });
        Polynomial::from_terms(p.vars().to_vec(), terms).unwrap()
    }

    /// The enumeration as it was written first, forming `F(Sz, Su)` for every mask.
    fn detect_by_polynomials(
        f0: &[Polynomial],
        fu: &[Vec<Polynomial>],
        evars: &[String],
        cands: &[String],
        inputs: &[usize],
        m: usize,
    ) -> Option<u64> {
        let n = cands.len() + inputs.len();
        (1u64..(1u64 << n)).find(|&mask| {
            if (0..evars.len()).all(|i| mask & (1 << i) == 0) {
                return false;
            }
            let flip = |v: &str| cands.iter().position(|c| c == v).is_some_and(|i| mask & (1 << i) != 0);
            (0..evars.len()).all(|i| {
                let s = if flip(&evars[i]) { -1.0 } else { 1.0 };
                flip_poly(&f0[i], &flip).approx_eq_relative(&(&f0[i] * s), 1e-12)
                    && (0..m).all(|j| {
                        let odd =
                            inputs.iter().position(|&x| x == j).is_some_and(|k| mask & (1 << (cands.len() + k)) != 0);
                        let su = if odd { -1.0 } else { 1.0 };
                        (&flip_poly(&fu[i][j], &flip) * su).approx_eq_relative(&(&fu[i][j] * s), 1e-12)
                    })
            })
        })
    }

    /// A random sparse polynomial over `vars`: a few terms of degree ≤ 3, some with a
    /// coefficient below the comparison's tolerance.
    fn random_poly(rng: &mut rand::rngs::StdRng, vars: &[String]) -> Polynomial {
        let terms: Vec<(Vec<u32>, f64)> = (0..rng.gen_range(0..4))
            .map(|_| {
                let e: Vec<u32> =
                    vars.iter().map(|_| if rng.gen_bool(0.3) { rng.gen_range(1..3) } else { 0 }).collect();
                let c = if rng.gen_bool(0.15) { 1e-14 } else { rng.gen_range(-2.0..2.0) };
                (e, c)
            })
            .collect();
        Polynomial::from_terms(vars.to_vec(), terms).unwrap()
    }

    #[test]
    fn parity_enumeration_finds_the_symmetry_the_polynomials_do() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let evars: Vec<String> = vec!["e1".into(), "e2".into(), "e3".into()];
        let cands: Vec<String> = evars.iter().cloned().chain(["r".to_string(), "w".to_string()]).collect();
        let vars: Vec<String> = cands.iter().cloned().chain(["c".to_string()]).collect();
        let mut found = 0;
        for _ in 0..300 {
            let f0: Vec<Polynomial> = (0..3).map(|_| random_poly(&mut rng, &vars)).collect();
            let fu: Vec<Vec<Polynomial>> =
                (0..3).map(|_| (0..2).map(|_| random_poly(&mut rng, &vars)).collect()).collect();
            // Input 0 symmetric (flips are tried), input 1 not.
            let bounds = [Interval::new(-1.0, 1.0), Interval::new(0.0, 1.0)];
            let region: Vec<String> = vec!["r".into(), "w".into()];
            let expected = detect_by_polynomials(&f0, &fu, &evars, &cands, &[0], 2);
            let got = detect_symmetry(&f0, &fu, &evars, &region, &[], &bounds, &|_| true);
            let got_mask = got.map(|s| {
                let mut m =
                    cands.iter().enumerate().filter(|(_, c)| s.flipped.contains(c)).fold(0u64, |m, (i, _)| m | 1 << i);
                if s.input_odd[0] {
                    m |= 1 << cands.len();
                }
                assert!(!s.input_odd[1]);
                m
            });
            assert_eq!(got_mask, expected, "f0 = {f0:?}, fu = {fu:?}");
            found += usize::from(expected.is_some());
        }
        // The sample exercises both outcomes.
        assert!(found > 10 && found < 290, "{found}");
    }
}
