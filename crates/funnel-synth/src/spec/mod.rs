//! The `[synthesis]` table of a spec, parsed and validated into a [`SynthesisSpec`].
//!
//! ```toml
//! [synthesis]
//! tracking = { theta = [-0.2, 0.2], omega = [-0.2, 0.2] }   # errors, by error or state name
//! nominal = { theta_r = 0.0, omega_r = 0.0, u_r = 0.0 }      # r*; default: mid of region_max, else 0
//! region_max = { theta_r = [-0.5, 0.5], omega_r = [-1, 1], u_r = [-1, 1] }  # absent: unbounded
//! region_expand = { theta_r = [-10, 10], omega_r = [-10, 10], u_r = [-1, 1] }
//! horizon = "infinite"        # or T in seconds: a time-varying generator on [0, T]; then
//!                             # nominal and region_max bounds may be polynomials in t given
//!                             # as strings, e.g. v_r = ["1.0*(1 - t)", "2.0*(1 - t)"]
//! degree_v = 2                # degree of V̂ in the errors: 2 (V̂ = eᵀPe) or 4 (a quartic
//!                             # V̂ = eᵀPe + terms of degree 3 and 4; no horizon, no degree_v_ref)
//! degree_v_ref = 0            # degree of V̂'s coefficients in the restricted reference states
//!                             # that occur in the error dynamics: V̂ = eᵀP(x_r)e (0: P constant)
//! v_ref_states = ["theta_r", "omega_r"]  # with degree_v_ref > 0: the reference states P
//!                             # depends on instead (each bounded by region_max)
//! degree_k = 3                # degree of K̂ in (e, reference variables that matter);
//!                             # chosen: 3, or 2 where at 3 no taylor_degree keeps the SDPs
//!                             # within the size limits
//! # optional, with their defaults (keys marked "chosen" are chosen from the system when
//! # absent — synthesis prints what it chose and why, see `super::defaults`):
//! taylor_degree = 3           # Taylor order of sin/cos models; chosen: 3, or lower where
//!                             # the SDPs at 3 would pass the size limits
//! degree_lambda = 2           # degree of the free multiplier of V̂ = 1; chosen: 2, or
//!                             # max deg F_i − 1 where the dynamics have higher degree
//! degree_multiplier = 2       # degree of the SOS box multipliers
//! degree_input_multiplier = 2 # degree of the SOS multipliers of the input-limit conditions;
//!                             # chosen: 0 when degree_k ≤ 2 (degree-2 conditions), else 2
//! bisection_tol = 0.005       # stop when p_failed − p_certified ≤ this
//! p_max = 1.0                 # default: the smallest p at which every expanded bound saturates
//! feasibility_tol = 1e-3      # a p is feasible when γ < −feasibility_tol
//! min_gram_margin = 1e-4      # a certificate needs every Gram block's check margin this large
//!                             # (a robust certificate, not one on the PSD boundary)
//! max_iterations = 6          # alternation rounds (K̂ step + V̂ step) per p
//! max_condition = 1000.0      # cap on the condition number of P (V̂ = eᵀPe)
//! shape_search = 20           # K̂-step solves per p for the search over V̂'s shape (0: off)
//! shape_search_gap = 0.05     # search only where the alternation ended with γ below this
//! feedforward = false         # K̂_j = u_r,j + feedback (inputs paired with reference inputs by
//!                             # position; not chosen: see `super::defaults` for why)
//! symmetry = true             # detect a sign symmetry of the dynamics and block-diagonalise the Grams
//! lump_remainders = true      # one remainder variable per equation with ≥ 2 (bounded jointly)
//! lump_scale = "v"            # a state x = x_r + e that factors out of the lumped remainders
//!                             # (bounded as x·η, η ∈ [−b, b]; e.g. the vehicle's speed), or
//!                             # "none"; chosen: the first state that factors out of every
//!                             # lumped equation's remainders, if one does
//! lump_ball = true            # also bound the scaled lumped remainders of all equations
//!                             # together by their Euclidean length (a ball inside the box)
//! simpler_first = true        # with degree_v = 4 or degree_v_ref > 0, synthesise the
//!                             # quadratic / reference-free V̂ first and keep the better
//!                             # (false: only the V̂ asked for)
//! max_gram_order = 150        # refuse SDPs whose estimated largest Gram block is larger
//! max_sdp_columns = 100000    # … that have more decision variables (estimated)
//! max_sdp_memory_mb = 4096    # … whose dense KKT blocks need more memory (estimated, MiB)
//! contains = [{ generator = "bicycle.json", level = 1.0, clock = [0.6, 1.0] }]
//!                             # switch-aware synthesis: the funnel must contain the level-1
//!                             # funnel of that generator at every clock in [0.6, 1]
//!                             # ([`ContainsSpec`], [`crate::contains`]); default: none
//! ```
//!
//! From Rust the same table is set up key by key with [`SynthesisSpec::builder`]
//! ([`super::spec_builder`]), which goes through [`SynthesisSpec::from_table`].
//!
//! The admissible region at scale `p` is `R^s_p = (r* ⊕ p·R^expand) ∩ R^max`: the nominal
//! reference grown by `p` times the expansion box, clipped to the largest region
//! (docs/GUIDE.md §3 outlines the synthesis).
//! A reference variable absent from `region_expand` keeps its `region_max` box at every `p`.
//! A reference *state* in neither is unrestricted (a position, an unconstrained heading): it is
//! left out of the region, and the formulation rejects it if it occurs in the error dynamics.
//! A reference *input* in neither is an error (every reference input must be bounded).
//!
//! **Errors name the key, the value and what is allowed.** Besides types and ranges, the
//! table is refused when it is *degenerate* — well-formed numbers the SOS programs cannot use:
//!
//! * a bound (of `tracking`, `region_max`, `region_expand`, `nominal`, a coefficient of a
//!   bound in `t`, or of `[system.bounds]`) beyond `±`[`MAX_MAGNITUDE`] = `±10⁶`: the programs
//!   are scaled to bounds of order one, and values this large leave no precision (rescale the
//!   variable instead, e.g. other units);
//! * a width below [`MIN_WIDTH`] = `10⁻⁶` where a width is needed: the radius `min(−lo, hi)`
//!   of a tracking bound (it must contain 0 inside; `lo = hi` is empty), an input's bound
//!   (zero width leaves the controller nothing to act with), and any bound of nonzero width
//!   (a width of `1e-300` is not a region; `lo = hi` pins a reference variable or makes a
//!   disturbance a constant, and is allowed);
//! * `p_max` and a finite `horizon` outside `[10⁻⁶, 10⁶]`, `max_condition` above `10¹²`;
//! * a tracking bound given twice (by the state's name and by the error's, `theta` and
//!   `e_theta`);
//! * an unknown key, with the closest known key suggested.

mod contains;
mod data;
mod limits;
mod message;
mod read;
mod region;
mod unset;

pub use contains::ContainsSpec;
pub use data::{SynthesisSpec, DEFAULT_MAX_GRAM_ORDER, DEFAULT_MAX_SDP_COLUMNS, DEFAULT_MAX_SDP_MEMORY_MB};
pub(crate) use limits::MAX_DEGREE_LAMBDA;
pub use limits::{MAX_MAGNITUDE, MIN_WIDTH};
pub(crate) use message::show;
pub(crate) use read::additive_error;
// The builder's tests check that it has a setter for every key.
#[cfg(test)]
pub(crate) use read::KEYS;
pub use unset::UnsetKeys;

impl SynthesisSpec {
    /// The tuning keys a proof records ([`funnel_core::FormulationKeys`]).
    pub fn formulation_keys(&self) -> funnel_core::FormulationKeys {
        funnel_core::FormulationKeys {
            degree_k: self.degree_k,
            degree_lambda: self.degree_lambda,
            degree_input_multiplier: self.degree_input_multiplier,
            taylor_degree: self.taylor_degree,
            degree_multiplier: Some(self.degree_multiplier),
        }
    }

    /// The spec with a proof's recorded tuning keys set.
    pub fn with_formulation_keys(&self, k: &funnel_core::FormulationKeys) -> SynthesisSpec {
        SynthesisSpec {
            degree_k: k.degree_k,
            degree_lambda: k.degree_lambda,
            degree_input_multiplier: k.degree_input_multiplier,
            taylor_degree: k.taylor_degree,
            degree_multiplier: k.degree_multiplier.unwrap_or(self.degree_multiplier),
            ..self.clone()
        }
    }
}
