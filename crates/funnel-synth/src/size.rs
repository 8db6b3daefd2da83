//! The size of the synthesis SDPs, estimated before they are built, and the limits they are
//! checked against.
//!
//! Building and solving an SOS program costs far more than its formulation: a Gram block of
//! order `N` is a PSD cone whose `N(N+1)/2` entries form a *dense* block of Clarabel's KKT
//! system, so memory grows like `N⁴` and time faster. A spec with a few more variables or a
//! higher degree than intended can ask for gigabytes; [`SizeEstimate::check`] refuses it before
//! anything is built, naming the estimate and the `[synthesis]` option that raises the limit.
//!
//! The estimate is an **upper bound**: every Gram basis is taken as the full basis of
//! monomials of half the condition's degree, `C(n + d/2, d/2)` for `n` variables, where the
//! programs use the (smaller) Newton-polytope basis and, with a sign symmetry, split it into
//! parity blocks. For the examples in `examples/` it is 1.3–1.8× the real largest order and
//! number of columns (the vehicle: order ≤ 45 estimated, 25 real).

use super::problem::Formulation;
use super::spec::SynthesisSpec;
use crate::error::{Result, SynthError};
use funnel_core::Polynomial;
use std::fmt;

pub use crate::spec::{DEFAULT_MAX_GRAM_ORDER, DEFAULT_MAX_SDP_COLUMNS, DEFAULT_MAX_SDP_MEMORY_MB};

/// Upper estimate of the larger of the two SDPs of a synthesis (the K̂ step and the V̂ step).
#[derive(Clone, Debug, PartialEq)]
pub struct SizeEstimate {
    /// The largest Gram block order and the condition it belongs to.
    pub largest_gram: (usize, String),
    /// Number of Gram blocks.
    pub gram_blocks: usize,
    /// Decision variables: Gram entries `N(N+1)/2` per block plus the free coefficients of `K̂`,
    /// `λ` and `V̂`.
    pub columns: usize,
    /// Memory of the dense KKT blocks in MiB: `16·Σ (N(N+1)/2)²` bytes over the Gram blocks
    /// (each PSD cone's dense block of 8-byte entries, and as much again for its factor).
    pub memory_mib: f64,
}

impl fmt::Display for SizeEstimate {
    /// `largest Gram block ≤ 45 (decrease), 27 blocks, ≤ 4321 columns, ≤ 120 MiB of KKT blocks`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "largest Gram block ≤ {} ({}), {} blocks, ≤ {} columns, ≤ {:.1} MiB of dense KKT blocks",
            self.largest_gram.0, self.largest_gram.1, self.gram_blocks, self.columns, self.memory_mib
        )
    }
}

/// `C(n + d, d)`, the number of monomials of degree ≤ `d` in `n` variables (saturating).
fn monomials(n: usize, d: u32) -> usize {
    let mut c = 1.0f64;
    for i in 1..=d as usize {
        c = c * (n + i) as f64 / i as f64;
    }
    if c >= usize::MAX as f64 {
        usize::MAX
    } else {
        c.round() as usize
    }
}

/// The half degree of the Gram basis of a condition of degree `d`: `⌈d/2⌉`.
fn half(d: u32) -> u32 {
    d.div_ceil(2)
}

struct Tally {
    largest: (usize, String),
    blocks: usize,
    columns: usize,
    memory: f64,
}

impl Tally {
    /// `count` Gram blocks of order `order` for `what`.
    fn gram(&mut self, what: &str, order: usize, count: usize) {
        if count == 0 {
            return;
        }
        if order > self.largest.0 {
            self.largest = (order, what.to_string());
        }
        let entries = order.saturating_mul(order.saturating_add(1)) / 2;
        self.blocks = self.blocks.saturating_add(count);
        self.columns = self.columns.saturating_add(entries.saturating_mul(count));
        self.memory += 16.0 * (entries as f64).powi(2) * count as f64;
    }
}

impl SizeEstimate {
    /// The estimate for `f` under `spec` (see the module doc for what it bounds).
    ///
    /// Degrees: with `F_i = f0_i + Σ_j fu_ij K̂_j`, the decrease condition
    /// `γ − ∇V̂·F − λ(V̂ − 1) − Σ μ_k g_k` has degree
    /// `max(1 + max_i deg F_i, deg λ + 2, deg μ + 2)` over the main variables; each input-limit
    /// condition `max(deg K̂, deg σ + 2)` over the input-condition variables. Every region or
    /// remainder box `g_k` has one multiplier per condition (two with a time-varying bound).
    pub fn new(f: &Formulation, spec: &SynthesisSpec) -> SizeEstimate {
        let (nm, nk, ni, ne) = (f.mvars.len(), f.kvars.len(), f.ivars.len(), f.evars.len());
        let inputs = f.input_bounds.len();
        let times = if f.horizon.is_some() { 2 } else { 1 };
        let deg_f = f.closed_loop_degree(spec.degree_k);
        // V̂ = eᵀP(x_r)e has degree 2 + d (a quartic V̂ degree 4); its rate term ∇_{x_r}V̂·ẋ_r
        // adds the rates' degree.
        let d = f.degree_v_ref;
        let dv = f.degree_v + d;
        let deg_rate = f.vref_rates.iter().map(Polynomial::degree).max().unwrap_or(0);
        let deg_main = (dv - 1 + deg_f).max(spec.degree_lambda + dv).max(dv - 1 + deg_rate);
        // The box multipliers reach the condition's degree (`multiplier_degree` in `problem/boxes.rs`).
        let even = |k: u32| k.div_ceil(2) * 2;
        let mult_main = spec.degree_multiplier.max(even(deg_main.saturating_sub(2)));
        let deg_main = deg_main.max(mult_main + 2);
        let deg_input = spec.degree_k.max(spec.degree_input_multiplier + dv);
        let mult_input = spec.degree_input_multiplier.max(even(deg_input.saturating_sub(2)));
        let deg_input = deg_input.max(mult_input + 2);
        // Boxes: one per region variable (two when its bound varies in time) and unit variable,
        // and the lumped remainders' ball.
        let boxes_over = |vars: &[String]| -> usize {
            let per_region = if f.horizon.is_some() { 2 } else { 1 };
            let ball = f.lumped_ball.as_ref().is_some_and(|b| b.terms.iter().all(|(n, _)| vars.contains(n)));
            f.region_vars.iter().chain(&f.rate_vars).filter(|v| vars.contains(v)).count() * per_region
                + f.unit_vars.iter().filter(|v| vars.contains(v)).count()
                + usize::from(ball)
        };
        let mut t = Tally { largest: (0, String::new()), blocks: 0, columns: 0, memory: 0.0 };
        t.gram("decrease", monomials(nm, half(deg_main)), times);
        t.gram("decrease multipliers", monomials(nm, mult_main / 2), boxes_over(&f.mvars));
        t.gram("input limits", monomials(ni, half(deg_input)), 2 * inputs * times);
        t.gram("input-limit multipliers σ", monomials(ni, spec.degree_input_multiplier / 2), 2 * inputs);
        t.gram("input-limit box multipliers", monomials(ni, mult_input / 2), 2 * inputs * boxes_over(&f.ivars));
        let tracked = f.tracking_radius.iter().filter(|c| c.is_some()).count();
        if f.degree_v == 4 {
            // Over the monomials of degree 1 and 2 in e, and the quartic floor over degree 2.
            t.gram("tracking and conditioning", monomials(ne, 2) - 1, tracked + 2);
            t.gram("quartic floor", monomials(ne, 2) - monomials(ne, 1), 1);
        } else if f.vref_vars.is_empty() {
            t.gram("tracking and conditioning", ne, (tracked + 2) * times);
        } else {
            // On the reference box: over (e, x_r), with multipliers of degree 2 + d.
            let nv = ne + f.vref_vars.len();
            t.gram("tracking and conditioning", monomials(nv, half(4 + d)), tracked + 2);
            t.gram("tracking multipliers", monomials(nv, half(2 + d)), (tracked + 2) * f.vref_vars.len());
        }
        let free = inputs.saturating_mul(monomials(nk, spec.degree_k))
            + monomials(nm, spec.degree_lambda)
            + times * (monomials(ne, f.degree_v) - monomials(ne, 1));
        SizeEstimate {
            largest_gram: t.largest,
            gram_blocks: t.blocks,
            columns: t.columns.saturating_add(free),
            memory_mib: t.memory / (1024.0 * 1024.0),
        }
    }

    /// The sizes of a program already built (its Gram blocks' orders, exact; the free
    /// variables are not counted), for programs the estimate does not cover — the shells'.
    pub fn of_program(prog: &funnel_sos::program::SosProgram) -> SizeEstimate {
        let mut t = Tally { largest: (0, String::new()), blocks: 0, columns: 0, memory: 0.0 };
        for (name, order) in prog.gram_orders() {
            t.gram(name, order, 1);
        }
        SizeEstimate {
            largest_gram: t.largest,
            gram_blocks: t.blocks,
            columns: t.columns,
            memory_mib: t.memory / (1024.0 * 1024.0),
        }
    }

    /// Refuses an estimate past the spec's limits (`max_gram_order`, `max_sdp_columns`,
    /// `max_sdp_memory_mb`), naming the estimate, the limit and the option that raises it.
    pub fn check(&self, spec: &SynthesisSpec) -> Result<()> {
        let refuse = |what: String, key: &str, limit: u32| {
            Err(SynthError::TooLarge(format!(
                "[synthesis].{key}: the SDPs of this spec are too large: {what}, beyond the limit {key} = {limit} \
                 (estimate: {self}); lower degree_k, degree_multiplier, degree_lambda, degree_input_multiplier or \
                 the number of variables, or raise {key} in [synthesis] if the machine can take it"
            )))
        };
        if self.largest_gram.0 > spec.max_gram_order as usize {
            return refuse(
                format!("a Gram block of order up to {} ({})", self.largest_gram.0, self.largest_gram.1),
                "max_gram_order",
                spec.max_gram_order,
            );
        }
        if self.columns > spec.max_sdp_columns as usize {
            return refuse(
                format!("up to {} decision variables", self.columns),
                "max_sdp_columns",
                spec.max_sdp_columns,
            );
        }
        if self.memory_mib > spec.max_sdp_memory_mb as f64 {
            return refuse(
                format!("up to {:.0} MiB of dense KKT blocks", self.memory_mib),
                "max_sdp_memory_mb",
                spec.max_sdp_memory_mb,
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monomial_counts() {
        assert_eq!(monomials(2, 2), 6);
        assert_eq!(monomials(8, 3), 165);
        assert_eq!(monomials(0, 5), 1);
        assert_eq!(monomials(10_000, 40), usize::MAX);
        assert_eq!((half(3), half(4), half(0)), (2, 2, 0));
    }
}
