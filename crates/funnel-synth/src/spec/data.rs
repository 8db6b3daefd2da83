//! The typed `[synthesis]` table ([`SynthesisSpec`]) and the defaults of its size limits.

use super::contains::ContainsSpec;
use super::unset::UnsetKeys;
use funnel_core::{Interval, TimePolynomial};

/// Default of `[synthesis].max_gram_order`: the largest Gram block order allowed (a block of
/// order 150 is a dense 11 325 × 11 325 KKT block, about 2 GB with its factor).
pub const DEFAULT_MAX_GRAM_ORDER: u32 = 150;

/// Default of `[synthesis].max_sdp_columns`: the most decision variables one SDP may have.
pub const DEFAULT_MAX_SDP_COLUMNS: u32 = 100_000;

/// Default of `[synthesis].max_sdp_memory_mb`: the most memory the dense KKT blocks of one SDP
/// may take, in MiB ([`crate::size::SizeEstimate::memory_mib`]).
pub const DEFAULT_MAX_SDP_MEMORY_MB: u32 = 4096;

/// A typed, validated `[synthesis]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthesisSpec {
    /// Tracking bounds `E`, one entry (or none) per error variable, in error order.
    pub tracking: Vec<Option<Interval>>,
    /// The nominal reference `r*` over reference states then inputs.
    pub nominal: Vec<f64>,
    /// `R^max`, one entry (or none: unbounded) per reference variable.
    pub region_max: Vec<Option<Interval>>,
    /// `R^expand`, one entry (or none: held at `R^max`) per reference variable.
    pub region_expand: Vec<Option<Interval>>,
    /// Reference variable names (states then inputs), aligned with the vectors above.
    pub ref_vars: Vec<String>,
    /// Error variable names.
    pub error_vars: Vec<String>,
    /// `None` for a time-invariant generator.
    pub horizon: Option<f64>,
    /// Degree of V̂ in the errors.
    pub degree_v: u32,
    /// Degree of `P(x_r)` in `V̂ = eᵀP(x_r)e`, in the restricted reference states that occur in
    /// the error dynamics (0: `P` constant).
    pub degree_v_ref: u32,
    /// The reference states `P(x_r)` depends on when the spec names them (`v_ref_states`);
    /// `None`: those of the error dynamics that `region_max` bounds.
    pub v_ref_states: Option<Vec<String>>,
    /// Degree of K̂.
    pub degree_k: u32,
    /// Taylor order of the sin/cos models.
    pub taylor_degree: u32,
    /// Degree of the free multiplier λ of `V̂ = 1`.
    pub degree_lambda: u32,
    /// Degree of the SOS box multipliers.
    pub degree_multiplier: u32,
    /// Degree of the SOS multipliers (of `1 − V̂` and of the boxes) in the input-limit
    /// conditions.
    pub degree_input_multiplier: u32,
    /// With a horizon: `nominal(t)`, per reference variable (constants otherwise).
    pub nominal_t: Vec<TimePolynomial>,
    /// With a horizon: `R^max(t)`, per reference variable (constants otherwise).
    pub region_max_t: Vec<Option<(TimePolynomial, TimePolynomial)>>,
    /// Bisection tolerance on `p`.
    pub bisection_tol: f64,
    /// Largest `p` tried.
    pub p_max: f64,
    /// `p` is feasible when `γ < −feasibility_tol`.
    pub feasibility_tol: f64,
    /// The smallest check margin (`λ_min(Q)` less the residual bound) every Gram block of a
    /// certificate needs; below it the alternation goes on, as without a certificate.
    pub min_gram_margin: f64,
    /// Alternation rounds per `p`.
    pub max_iterations: u32,
    /// Cap on `cond(P)`.
    pub max_condition: f64,
    /// K̂-step solves the search over `V̂`'s shape may spend at one `p` (0: no search).
    pub shape_search: u32,
    /// The shape search runs only at a `p` whose alternation ended with `γ` below this (far
    /// above 0 no shape will certify, and the budget would be spent for nothing).
    pub shape_search_gap: f64,
    /// `K̂_j = u_r,j + feedback` (input `j` paired with reference input `j`).
    pub feedforward: bool,
    /// Exploit a sign symmetry of the dynamics (block-diagonal Grams, symmetric supports).
    pub symmetry: bool,
    /// Replace the remainders of an equation with two or more by one jointly bounded variable.
    pub lump_remainders: bool,
    /// `(reference state, error)` of a state `x = x_r + e` that factors out of the lumped
    /// remainders.
    pub lump_scale: Option<(String, String)>,
    /// Also bound the scaled lumped remainders of several equations jointly by their Euclidean
    /// length ([`crate::problem::LumpedBall`]).
    pub lump_ball: bool,
    /// With a quartic or reference-dependent `V̂`, run the quadratic / reference-free `V̂`
    /// first and keep whichever certifies more (`false`: only the `V̂` the spec asks for).
    pub simpler_first: bool,
    /// The tuning keys the table left out, which [`crate::defaults::resolve`] chooses from
    /// the system (their fields above hold the plain defaults until then).
    pub unset: UnsetKeys,
    /// Largest estimated Gram block order ([`crate::size::SizeEstimate`]).
    pub max_gram_order: u32,
    /// Most estimated decision variables of one SDP.
    pub max_sdp_columns: u32,
    /// Most estimated memory of the dense KKT blocks of one SDP, MiB.
    pub max_sdp_memory_mb: u32,
    /// Funnels of other generators the funnel must contain (switch-aware synthesis).
    pub contains: Vec<ContainsSpec>,
}
