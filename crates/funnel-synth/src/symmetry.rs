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

/// `p(Sz)` for the sign flips `flip`.
fn flip_poly(p: &Polynomial, flip: &dyn Fn(&str) -> bool) -> Polynomial {
    let signs: Vec<bool> = p.vars().iter().map(|v| flip(v)).collect();
    let terms = p.terms().map(|(m, c)| {
        let odd = m.exponents().iter().zip(&signs).filter(|(_, s)| **s).map(|(a, _)| *a).sum::<u32>() % 2 == 1;
        (m.exponents().to_vec(), if odd { -c } else { c })
    });
    Polynomial::from_terms(p.vars().to_vec(), terms).expect("same variables")
}

/// Finds a nontrivial sign symmetry (some error flips) by enumeration over the flips of the
/// variables that occur and of the inputs; the first in enumeration order wins.
pub(super) fn detect_symmetry(
    f0: &[Polynomial],
    fu: &[Vec<Polynomial>],
    evars: &[String],
    region_vars: &[String],
    unit_vars: &[String],
    input_bounds: &[Interval],
    spec: &SynthesisSpec,
) -> Option<Symmetry> {
    let mut cands: Vec<String> = evars.to_vec();
    cands.extend(region_vars.iter().filter(|v| spec.symmetric_about_zero(v)).cloned());
    cands.extend(unit_vars.iter().cloned());
    let inputs: Vec<usize> = (0..input_bounds.len()).filter(|&j| input_bounds[j].lo == -input_bounds[j].hi).collect();
    let n = cands.len() + inputs.len();
    if n > 20 {
        return None;
    }
    for mask in 1u64..(1u64 << n) {
        if (0..evars.len()).all(|i| mask & (1 << i) == 0) {
            continue;
        }
        let flipped: Vec<String> =
            (0..cands.len()).filter(|&i| mask & (1 << i) != 0).map(|i| cands[i].clone()).collect();
        let mut input_odd = vec![false; input_bounds.len()];
        for (k, &j) in inputs.iter().enumerate() {
            input_odd[j] = mask & (1 << (cands.len() + k)) != 0;
        }
        let flip = |v: &str| flipped.iter().any(|f| f == v);
        let ok = (0..evars.len()).all(|i| {
            let s = if flip(&evars[i]) { -1.0 } else { 1.0 };
            flip_poly(&f0[i], &flip).approx_eq_relative(&(&f0[i] * s), 1e-12)
                && (0..input_bounds.len()).all(|j| {
                    let su = if input_odd[j] { -1.0 } else { 1.0 };
                    (&flip_poly(&fu[i][j], &flip) * su).approx_eq_relative(&(&fu[i][j] * s), 1e-12)
                })
        });
        if ok {
            return Some(Symmetry { flipped, input_odd });
        }
    }
    None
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
    for mask in 0u64..(1u64 << n) {
        if (0..n).any(|k| mask & (1 << k) != 0 && !spec.symmetric_about_zero(&rate_vars[k])) {
            continue;
        }
        let mut flipped = sym.flipped.clone();
        flipped.extend((0..n).filter(|&k| mask & (1 << k) != 0).map(|k| rate_vars[k].clone()));
        let flip = |v: &str| flipped.iter().any(|f| f == v);
        let ok = vref_vars.iter().zip(rates).all(|(x, r)| {
            let s = if flip(x) { -1.0 } else { 1.0 };
            flip_poly(r, &flip).approx_eq_relative(&(r * s), 1e-12)
        });
        if ok {
            return Some(Symmetry { flipped, input_odd: sym.input_odd });
        }
    }
    None
}
