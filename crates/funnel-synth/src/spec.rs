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
//! ```
//!
//! From Rust the same table is set up key by key with [`SynthesisSpec::builder`]
//! ([`super::spec_builder`]), which goes through [`SynthesisSpec::from_table`] below.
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

use crate::error::{Result, SynthError};
use funnel_core::{Interval, NamedBox, System, TimePolynomial};

/// Which of the tuning keys a `[synthesis]` table left out (see [`super::defaults`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UnsetKeys {
    /// `degree_k` absent.
    pub degree_k: bool,
    /// `taylor_degree` absent.
    pub taylor_degree: bool,
    /// `degree_input_multiplier` absent.
    pub degree_input_multiplier: bool,
    /// `degree_lambda` absent.
    pub degree_lambda: bool,
    /// `lump_scale` absent.
    pub lump_scale: bool,
}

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
    /// length ([`super::problem::LumpedBall`]).
    pub lump_ball: bool,
    /// With a quartic or reference-dependent `V̂`, run the quadratic / reference-free `V̂`
    /// first and keep whichever certifies more (`false`: only the `V̂` the spec asks for).
    pub simpler_first: bool,
    /// The tuning keys the table left out, which [`super::defaults::resolve`] chooses from
    /// the system (their fields above hold the plain defaults until then).
    pub unset: UnsetKeys,
    /// Largest estimated Gram block order ([`super::size::SizeEstimate`]).
    pub max_gram_order: u32,
    /// Most estimated decision variables of one SDP.
    pub max_sdp_columns: u32,
    /// Most estimated memory of the dense KKT blocks of one SDP, MiB.
    pub max_sdp_memory_mb: u32,
}

/// Largest magnitude of a bound (see the module doc).
pub const MAX_MAGNITUDE: f64 = 1e6;

/// Smallest width where a width is needed (see the module doc).
pub const MIN_WIDTH: f64 = 1e-6;

/// Largest `max_condition`.
pub(crate) const MAX_CONDITION_CAP: f64 = 1e12;

/// The edit distance (insertions, deletions, substitutions) between `a` and `b`.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb { prev } else { 1 + prev.min(row[j]).min(row[j + 1]) };
            prev = cur;
        }
    }
    row[b.len()]
}

/// `" (did you mean `x`?)"` for the candidate closest to `word`, if one is close: at most two
/// edits (and fewer than the word's letters), or one is the start of the other
/// (`bisection_tolerance` for `bisection_tol`).
pub(crate) fn suggestion<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let len = word.chars().count();
    let close = |c: &str| {
        let d = edit_distance(word, c);
        let prefix = len >= 4 && c.len() >= 4 && (c.starts_with(word) || word.starts_with(c));
        (d > 0 && d <= 2 && d < len) || (d > 0 && prefix)
    };
    let best = candidates.into_iter().filter(|c| close(c)).min_by_key(|c| edit_distance(word, c));
    best.map_or_else(String::new, |c| format!(" (did you mean `{c}`?)"))
}

/// `x` as the user would write it: plain for ordinary magnitudes, in exponent form for tiny
/// or huge ones (`1e-300`, not three hundred zeros).
pub(crate) fn show(x: f64) -> String {
    if x != 0.0 && !(1e-4..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Why a bound `x` is too large (beyond `±MAX_MAGNITUDE`), if it is.
fn magnitude_reason(x: f64) -> Option<String> {
    (x.abs() > MAX_MAGNITUDE).then(|| {
        format!(
            "{} is beyond ±{MAX_MAGNITUDE:e}: the SOS programs are scaled to bounds of order one and lose all \
             precision at this size; rescale the variable (e.g. other units)",
            show(x)
        )
    })
}

/// Why an interval's width is degenerate — nonzero but below `MIN_WIDTH` — if it is (zero is
/// allowed: a pinned value).
fn width_reason(iv: Interval) -> Option<String> {
    let w = iv.hi - iv.lo;
    (w > 0.0 && w < MIN_WIDTH).then(|| {
        format!(
            "[{}, {}] has width {}, below the smallest allowed {MIN_WIDTH:e}: give equal bounds to pin the value, \
             or a realistic width",
            show(iv.lo),
            show(iv.hi),
            show(w)
        )
    })
}

/// Refuses a bound beyond `±MAX_MAGNITUDE`.
fn magnitude(key: &str, x: f64) -> Result<()> {
    magnitude_reason(x).map_or(Ok(()), |m| Err(err(key, m)))
}

/// Refuses a nonzero width below `MIN_WIDTH`.
fn width(key: &str, iv: Interval) -> Result<()> {
    width_reason(iv).map_or(Ok(()), |m| Err(err(key, m)))
}

fn err(key: &str, msg: impl std::fmt::Display) -> SynthError {
    SynthError::Spec(format!("[synthesis].{key}: {msg}"))
}

fn num(key: &str, v: &toml::Value) -> Result<f64> {
    let x = v
        .as_float()
        .or_else(|| v.as_integer().map(|i| i as f64))
        .ok_or_else(|| err(key, format!("`{v}` is not a number")))?;
    if !x.is_finite() {
        return Err(err(key, format!("{x} is not finite")));
    }
    Ok(x)
}

/// A number, or (with `time`) a string expression in `t` that is a polynomial.
fn time_poly(key: &str, v: &toml::Value, time: bool) -> Result<TimePolynomial> {
    if let toml::Value::String(text) = v {
        if !time {
            return Err(err(key, format!("`{text}`: bounds in t need a finite horizon")));
        }
        let scope = funnel_core::Scope::new(&["t"], &[]);
        let e = funnel_core::Expr::parse(text, key, &scope).map_err(|e| err(key, e))?;
        let p = e.to_polynomial().map_err(|e| err(key, format!("`{text}` is not a polynomial in t: {e}")))?;
        let d = p.degree_in("t");
        let q = TimePolynomial((0..=d).map(|k| p.coefficient_of(&[("t", k)])).collect());
        if let Some(m) = q.0.iter().find_map(|c| magnitude_reason(*c)) {
            return Err(err(key, format!("`{text}`: a coefficient {m}")));
        }
        return Ok(q);
    }
    let x = num(key, v)?;
    magnitude(key, x)?;
    Ok(TimePolynomial::constant(x))
}

fn time_interval(key: &str, v: &toml::Value, time: bool) -> Result<(TimePolynomial, TimePolynomial)> {
    let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| err(key, format!("expected [lo, hi], got `{v}`")))?;
    Ok((time_poly(key, &a[0], time)?, time_poly(key, &a[1], time)?))
}

fn coeff_sum(a: &TimePolynomial, b: &TimePolynomial, wa: f64, wb: f64) -> TimePolynomial {
    TimePolynomial(
        (0..a.0.len().max(b.0.len()))
            .map(|i| wa * a.0.get(i).copied().unwrap_or(0.0) + wb * b.0.get(i).copied().unwrap_or(0.0))
            .collect(),
    )
}

/// `min lo(t)` over `span` (exact for constants, else a rigorous enclosure).
fn lower_over(p: &TimePolynomial, span: Interval) -> f64 {
    if p.is_constant() {
        p.0[0]
    } else {
        p.range(span).lo
    }
}

/// `max hi(t)` over `span` (exact for constants, else a rigorous enclosure).
fn upper_over(p: &TimePolynomial, span: Interval) -> f64 {
    if p.is_constant() {
        p.0[0]
    } else {
        p.range(span).hi
    }
}

fn interval(key: &str, v: &toml::Value) -> Result<Interval> {
    let a = v.as_array().filter(|a| a.len() == 2).ok_or_else(|| err(key, format!("expected [lo, hi], got `{v}`")))?;
    let (lo, hi) = (num(key, &a[0])?, num(key, &a[1])?);
    if lo > hi {
        return Err(err(key, format!("empty interval [{}, {}] (lower bound above upper)", show(lo), show(hi))));
    }
    magnitude(key, lo)?;
    magnitude(key, hi)?;
    Ok(Interval { lo, hi })
}

/// The error variable of state `i` when it is `x_r + e` under the system's error map and may
/// scale lumped remainders: every state of a difference map; the states of a planar vehicle's
/// but its position, whose errors are rotated, and its heading, whose error is wrapped.
pub(crate) fn additive_error(system: &System, i: usize) -> Option<usize> {
    if system.heading_state() == Some(i) {
        return None;
    }
    system.state_error(i)
}

fn uint(t: &toml::Table, key: &str, default: u32, range: std::ops::RangeInclusive<u32>) -> Result<u32> {
    match t.get(key) {
        None => Ok(default),
        Some(v) => {
            let i = v.as_integer().ok_or_else(|| err(key, format!("`{v}` is not an integer")))?;
            let i = u32::try_from(i).map_err(|_| err(key, format!("{i} is out of range")))?;
            if !range.contains(&i) {
                return Err(err(key, format!("{i} must be in {}..={}", range.start(), range.end())));
            }
            Ok(i)
        }
    }
}

fn positive(t: &toml::Table, key: &str, default: Option<f64>) -> Result<Option<f64>> {
    match t.get(key) {
        None => Ok(default),
        Some(v) => {
            let x = num(key, v)?;
            if x <= 0.0 {
                return Err(err(key, format!("{x} must be positive")));
            }
            Ok(Some(x))
        }
    }
}

/// `v_ref_states`: distinct reference states, each bounded by `region_max`, and only with
/// `degree_v_ref > 0`.
fn v_ref_states(system: &System, spec: &SynthesisSpec, v: &toml::Value) -> Result<Vec<String>> {
    let key = "v_ref_states";
    if spec.degree_v_ref == 0 {
        return Err(err(key, "names the reference states P(x_r) depends on, so it needs degree_v_ref > 0"));
    }
    let list = v.as_array().ok_or_else(|| err(key, format!("`{v}` is not a list of reference state names")))?;
    let states = &system.reference.states;
    let mut out: Vec<String> = Vec::new();
    for x in list {
        let name = x.as_str().ok_or_else(|| err(key, format!("`{x}` is not a reference state name")))?;
        let Some(i) = states.iter().position(|s| s == name) else {
            return Err(err(key, format!("`{name}` is not a reference state ({})", states.join(", "))));
        };
        if spec.region_max[i].is_none() {
            return Err(err(key, format!("`{name}` has no bound in region_max, so V̂ cannot depend on it")));
        }
        if out.iter().any(|o| o == name) {
            return Err(err(key, format!("`{name}` is named twice")));
        }
        out.push(name.to_string());
    }
    if out.is_empty() {
        return Err(err(key, "is empty (leave it out for the reference states of the error dynamics)"));
    }
    Ok(out)
}

/// The largest `degree_lambda` a spec may give (and the defaults choose).
pub(crate) const MAX_DEGREE_LAMBDA: u32 = 4;

/// The keys of the `[synthesis]` table (the builder has one setter for each).
pub(crate) const KEYS: &[&str] = &[
    "tracking",
    "nominal",
    "region_max",
    "region_expand",
    "horizon",
    "degree_v",
    "degree_v_ref",
    "v_ref_states",
    "degree_k",
    "taylor_degree",
    "degree_lambda",
    "degree_multiplier",
    "degree_input_multiplier",
    "bisection_tol",
    "p_max",
    "feasibility_tol",
    "min_gram_margin",
    "max_iterations",
    "max_condition",
    "shape_search",
    "shape_search_gap",
    "feedforward",
    "symmetry",
    "lump_remainders",
    "lump_scale",
    "lump_ball",
    "simpler_first",
    "max_gram_order",
    "max_sdp_columns",
    "max_sdp_memory_mb",
];

fn boolean(t: &toml::Table, key: &str, default: bool) -> Result<bool> {
    match t.get(key) {
        None => Ok(default),
        Some(v) => v.as_bool().ok_or_else(|| err(key, format!("`{v}` is not a boolean"))),
    }
}

impl SynthesisSpec {
    /// Parses the system's `[synthesis]` table (`system.spec.extra["synthesis"]`).
    pub fn from_system(system: &System) -> Result<SynthesisSpec> {
        let t = system
            .spec
            .extra
            .get("synthesis")
            .and_then(|v| v.as_table())
            .ok_or_else(|| SynthError::Spec("the spec has no [synthesis] table".into()))?;
        Self::from_table(system, t)
    }

    /// Parses a `[synthesis]` table for `system`.
    pub fn from_table(system: &System, t: &toml::Table) -> Result<SynthesisSpec> {
        for k in t.keys() {
            if !KEYS.contains(&k.as_str()) {
                return Err(err(
                    k,
                    format!("unknown key{}; known keys: {}", suggestion(k, KEYS.iter().copied()), KEYS.join(", ")),
                ));
            }
        }
        // The system's input and disturbance bounds enter the programs as scales too.
        for (names, bounds, input) in
            [(&system.inputs, &system.input_bounds, true), (&system.disturbances, &system.disturbance_bounds, false)]
        {
            for (n, b) in names.iter().zip(bounds.iter()) {
                let zero_width = (input && b.hi - b.lo < MIN_WIDTH).then(|| {
                    format!(
                        "the input bound [{}, {}] has width {}, below the smallest allowed {MIN_WIDTH:e}: the \
                         controller needs room to act",
                        show(b.lo),
                        show(b.hi),
                        show(b.hi - b.lo)
                    )
                });
                let reason = magnitude_reason(b.lo)
                    .or_else(|| magnitude_reason(b.hi))
                    .or(zero_width)
                    .or_else(|| width_reason(*b));
                if let Some(m) = reason {
                    return Err(SynthError::Spec(format!("[system.bounds].{n}: {m}")));
                }
            }
        }
        let error_vars = system.error_vars();
        let ref_vars: Vec<String> = system.reference.states.iter().chain(&system.reference.inputs).cloned().collect();
        let table = |key: &str| -> Result<Option<&toml::Table>> {
            match t.get(key) {
                None => Ok(None),
                Some(v) => v.as_table().map(Some).ok_or_else(|| err(key, "must be a table")),
            }
        };
        let mut tracking = vec![None; error_vars.len()];
        let mut tracking_key: Vec<Option<&str>> = vec![None; error_vars.len()];
        if let Some(tt) = table("tracking")? {
            for (name, v) in tt {
                let key = format!("tracking.{name}");
                let i = system.error_var_index(name).ok_or_else(|| {
                    let names = error_vars.iter().map(String::as_str).chain(system.states.iter().map(String::as_str));
                    err(
                        &key,
                        format!(
                            "`{name}` is not an error variable ({}){}",
                            error_vars.join(", "),
                            suggestion(name, names)
                        ),
                    )
                })?;
                if let Some(first) = tracking_key[i] {
                    return Err(err(
                        &key,
                        format!(
                            "the tracking bound of `{}` is given twice, as `{first}` and as `{name}`; give it once",
                            error_vars[i]
                        ),
                    ));
                }
                tracking_key[i] = Some(name);
                let iv = interval(&key, v)?;
                let radius = (-iv.lo).min(iv.hi);
                if radius < MIN_WIDTH {
                    return Err(err(
                        &key,
                        format!(
                            "[{}, {}]: a tracking bound must contain 0 with room on both sides, lo ≤ −{MIN_WIDTH:e} and \
                             hi ≥ {MIN_WIDTH:e} (the funnel is scaled to its radius min(−lo, hi) = {})",
                            show(iv.lo),
                            show(iv.hi),
                            show(radius)
                        ),
                    ));
                }
                tracking[i] = Some(iv);
            }
        }
        let ref_index = |key: &str, name: &str| -> Result<usize> {
            ref_vars.iter().position(|v| v == name).ok_or_else(|| {
                err(
                    key,
                    format!(
                        "`{name}` is not a reference variable ({}){}",
                        ref_vars.join(", "),
                        suggestion(name, ref_vars.iter().map(String::as_str))
                    ),
                )
            })
        };
        let boxes = |key: &str| -> Result<Vec<Option<Interval>>> {
            let mut out = vec![None; ref_vars.len()];
            if let Some(tt) = table(key)? {
                for (name, v) in tt {
                    let k = format!("{key}.{name}");
                    let iv = interval(&k, v)?;
                    width(&k, iv)?;
                    out[ref_index(&k, name)?] = Some(iv);
                }
            }
            Ok(out)
        };
        let horizon = match t.get("horizon") {
            None => None,
            Some(toml::Value::String(s)) if s == "infinite" => None,
            Some(v) => {
                let h = num("horizon", v)?;
                if !(MIN_WIDTH..=MAX_MAGNITUDE).contains(&h) {
                    return Err(err(
                        "horizon",
                        format!(
                            "{}: must be \"infinite\" or a number of seconds in [{MIN_WIDTH:e}, {MAX_MAGNITUDE:e}]",
                            show(h)
                        ),
                    ));
                }
                Some(h)
            }
        };
        let time = horizon.is_some();
        let span = Interval::new(0.0, horizon.unwrap_or(0.0));
        let mut region_max_t = vec![None; ref_vars.len()];
        if let Some(tt) = table("region_max")? {
            for (name, v) in tt {
                let k = format!("region_max.{name}");
                let (lo, hi) = time_interval(&k, v, time)?;
                if lo.is_constant() && hi.is_constant() {
                    width(&k, Interval { lo: lo.0[0], hi: hi.0[0].max(lo.0[0]) })?;
                }
                let gap = coeff_sum(&hi, &lo, 1.0, -1.0);
                // Sampled check of lo ≤ hi (the generator's Region re-checks rigorously).
                if (0..=64).any(|i| gap.eval(span.lo + span.width() * i as f64 / 64.0) < 0.0) {
                    return Err(err(&k, "empty interval (lo > hi) somewhere on [0, T]"));
                }
                region_max_t[ref_index(&k, name)?] = Some((lo, hi));
            }
        }
        let region_max: Vec<Option<Interval>> = region_max_t
            .iter()
            .map(|b| b.as_ref().map(|(lo, hi)| Interval::new(lower_over(lo, span), upper_over(hi, span))))
            .collect();
        let region_expand = boxes("region_expand")?;
        let mut nominal_t: Vec<TimePolynomial> = region_max_t
            .iter()
            .map(|b| match b {
                Some((lo, hi)) => coeff_sum(lo, hi, 0.5, 0.5),
                None => TimePolynomial::constant(0.0),
            })
            .collect();
        if let Some(tt) = table("nominal")? {
            for (name, v) in tt {
                let k = format!("nominal.{name}");
                nominal_t[ref_index(&k, name)?] = time_poly(&k, v, time)?;
            }
        }
        let nominal: Vec<f64> = nominal_t.iter().map(|p| p.eval(0.0)).collect();
        for (i, name) in ref_vars.iter().enumerate() {
            let tv = !nominal_t[i].is_constant()
                || region_max_t[i].as_ref().is_some_and(|(a, b)| !a.is_constant() || !b.is_constant());
            if tv && region_expand[i].is_some() && region_max_t[i].is_some() {
                return Err(err(
                    &format!("region_expand.{name}"),
                    "a variable with time-varying bounds may have region_max or region_expand, not both",
                ));
            }
        }
        for (i, name) in ref_vars.iter().enumerate() {
            if let (Some(b), true) = (region_max[i], nominal_t[i].is_constant()) {
                if !b.contains(nominal[i]) {
                    return Err(err(
                        &format!("nominal.{name}"),
                        format!("{} lies outside region_max [{}, {}]", nominal[i], b.lo, b.hi),
                    ));
                }
            }
            if let Some(b) = region_expand[i] {
                if !(b.lo <= 0.0 && b.hi >= 0.0) {
                    return Err(err(
                        &format!("region_expand.{name}"),
                        "must contain 0 (it is added to the nominal reference)",
                    ));
                }
            }
        }
        let degree_v = uint(t, "degree_v", 2, 2..=4)?;
        if degree_v == 3 {
            return Err(err(
                "degree_v",
                "3: V̂ must be even in the errors to be positive definite (2: V̂ = eᵀPe, 4: quartic)",
            ));
        }
        let degree_v_ref = uint(t, "degree_v_ref", 0, 0..=2)?;
        if degree_v == 4 && horizon.is_some() {
            return Err(err(
                "degree_v",
                "a time-varying generator's V̂ is quadratic in the errors (use 2 with a horizon)",
            ));
        }
        if degree_v == 4 && degree_v_ref > 0 {
            return Err(err(
                "degree_v",
                "a quartic V̂ cannot depend on the reference as well yet (use degree_v_ref = 0 with degree_v = 4)",
            ));
        }
        if degree_v_ref > 0 && horizon.is_some() {
            return Err(err(
                "degree_v_ref",
                "a time-varying generator's V̂ cannot depend on the reference yet (use 0 with a horizon)",
            ));
        }
        let degree_k = uint(t, "degree_k", 3, 1..=5)?;
        let taylor_degree = uint(t, "taylor_degree", 3, 0..=9)?;
        let degree_lambda = uint(t, "degree_lambda", 2, 0..=MAX_DEGREE_LAMBDA)?;
        let degree_multiplier = uint(t, "degree_multiplier", 2, 0..=4)?;
        if degree_multiplier % 2 == 1 {
            return Err(err("degree_multiplier", "SOS multipliers have even degree"));
        }
        let degree_input_multiplier = uint(t, "degree_input_multiplier", 2, 0..=4)?;
        if degree_input_multiplier % 2 == 1 {
            return Err(err("degree_input_multiplier", "SOS multipliers have even degree"));
        }
        let bisection_tol = positive(t, "bisection_tol", Some(0.005))?.unwrap();
        let feasibility_tol = positive(t, "feasibility_tol", Some(1e-3))?.unwrap();
        let min_gram_margin = positive(t, "min_gram_margin", Some(1e-4))?.unwrap();
        let max_iterations = uint(t, "max_iterations", 6, 1..=100)?;
        let max_condition = positive(t, "max_condition", Some(1e3))?.unwrap();
        if max_condition < 1.0 {
            return Err(err("max_condition", "a condition number is at least 1"));
        }
        if max_condition > MAX_CONDITION_CAP {
            return Err(err(
                "max_condition",
                format!(
                    "{} is beyond {MAX_CONDITION_CAP:e}: the cap νI ⪯ P ⪯ κνI would carry no information in floating point",
                    show(max_condition)
                ),
            ));
        }
        let shape_search = uint(t, "shape_search", 20, 0..=10_000)?;
        let shape_search_gap = positive(t, "shape_search_gap", Some(0.05))?.unwrap();
        let mut spec = SynthesisSpec {
            tracking,
            nominal,
            region_max,
            region_expand,
            ref_vars,
            error_vars,
            horizon,
            degree_v,
            degree_v_ref,
            v_ref_states: None,
            degree_k,
            taylor_degree,
            degree_lambda,
            degree_multiplier,
            degree_input_multiplier,
            nominal_t,
            region_max_t,
            bisection_tol,
            p_max: 1.0,
            feasibility_tol,
            min_gram_margin,
            max_iterations,
            max_condition,
            shape_search,
            shape_search_gap,
            feedforward: boolean(t, "feedforward", false)?,
            symmetry: boolean(t, "symmetry", true)?,
            lump_remainders: boolean(t, "lump_remainders", true)?,
            lump_scale: None,
            lump_ball: boolean(t, "lump_ball", true)?,
            simpler_first: boolean(t, "simpler_first", true)?,
            unset: UnsetKeys {
                degree_k: !t.contains_key("degree_k"),
                taylor_degree: !t.contains_key("taylor_degree"),
                degree_input_multiplier: !t.contains_key("degree_input_multiplier"),
                degree_lambda: !t.contains_key("degree_lambda"),
                lump_scale: !t.contains_key("lump_scale"),
            },
            max_gram_order: uint(t, "max_gram_order", DEFAULT_MAX_GRAM_ORDER, 1..=u32::MAX)?,
            max_sdp_columns: uint(t, "max_sdp_columns", DEFAULT_MAX_SDP_COLUMNS, 1..=u32::MAX)?,
            max_sdp_memory_mb: uint(t, "max_sdp_memory_mb", DEFAULT_MAX_SDP_MEMORY_MB, 1..=u32::MAX)?,
        };
        if let Some(v) = t.get("v_ref_states") {
            spec.v_ref_states = Some(v_ref_states(system, &spec, v)?);
        }
        if let Some(v) = t.get("lump_scale").filter(|v| v.as_str() != Some("none")) {
            let name = v.as_str().ok_or_else(|| err("lump_scale", format!("`{v}` is not a state name")))?;
            let i =
                system.states.iter().position(|x| x == name).ok_or_else(|| {
                    err("lump_scale", format!("`{name}` is not a state ({})", system.states.join(", ")))
                })?;
            let Some(j) = additive_error(system, i) else {
                return Err(err(
                    "lump_scale",
                    format!("state `{name}` is not of the form x_r + e under the error map"),
                ));
            };
            let e = system.error_vars()[j].clone();
            spec.lump_scale = Some((system.reference.states[i].clone(), e));
        }
        if spec.feedforward && system.inputs.len() != system.reference.inputs.len() {
            return Err(err(
                "feedforward",
                format!(
                    "pairs inputs with reference inputs by position, but there are {} inputs and {} reference inputs",
                    system.inputs.len(),
                    system.reference.inputs.len()
                ),
            ));
        }
        let n_ref_states = system.reference.states.len();
        for (i, name) in spec.ref_vars.iter().enumerate() {
            if i >= n_ref_states && spec.region_max[i].is_none() && spec.region_expand[i].is_none() {
                return Err(err(
                    "region_max",
                    format!("reference input `{name}` has no bound in region_max or region_expand (every reference input must be bounded)"),
                ));
            }
        }
        spec.p_max = match positive(t, "p_max", None)? {
            Some(p) => p,
            None => spec.saturation_p(),
        };
        if !(MIN_WIDTH..=MAX_MAGNITUDE).contains(&spec.p_max) {
            return Err(err(
                "p_max",
                format!(
                    "{}{}: the largest region scale must lie in [{MIN_WIDTH:e}, {MAX_MAGNITUDE:e}]",
                    show(spec.p_max),
                    if t.contains_key("p_max") { "" } else { " (the scale at which region_expand reaches region_max)" }
                ),
            ));
        }
        Ok(spec)
    }

    /// The smallest `p` at which every expanded bound reaches `R^max` (1 if some expanded
    /// variable is unbounded in `R^max` or nothing expands).
    pub fn saturation_p(&self) -> f64 {
        let mut p: f64 = 0.0;
        for i in 0..self.ref_vars.len() {
            let Some(x) = self.region_expand[i] else { continue };
            let Some(m) = self.region_max[i] else { return 1.0f64.max(p) };
            let r = self.nominal[i];
            if x.hi > 0.0 {
                p = p.max((m.hi - r) / x.hi);
            }
            if x.lo < 0.0 {
                p = p.max((m.lo - r) / x.lo);
            }
        }
        if p > 0.0 {
            p
        } else {
            1.0
        }
    }

    /// `R^s_p = (r* ⊕ p·R^expand) ∩ R^max`, over the restricted reference variables in order
    /// (unrestricted reference states are absent).
    pub fn region_at(&self, p: f64) -> NamedBox {
        let mut b = NamedBox::new();
        let span = Interval::new(0.0, self.horizon.unwrap_or(0.0));
        for (i, name) in self.ref_vars.iter().enumerate() {
            let r = self.nominal[i];
            // Time-varying bounds: the hull over [0, T].
            if self.horizon.is_some() {
                let tv_max = self.region_max_t[i].as_ref().filter(|(a, c)| !a.is_constant() || !c.is_constant());
                if let (None, Some((lo, hi))) = (self.region_expand[i], tv_max) {
                    b.set(name, Interval::new(lo.range(span).lo, hi.range(span).hi));
                    continue;
                }
                if let (Some(x), false) = (self.region_expand[i], self.nominal_t[i].is_constant()) {
                    let n = self.nominal_t[i].range(span);
                    b.set(name, Interval::new(n.lo + p * x.lo, n.hi + p * x.hi));
                    continue;
                }
            }
            let iv = match (self.region_expand[i], self.region_max[i]) {
                (Some(x), Some(m)) => Interval { lo: (r + p * x.lo).max(m.lo), hi: (r + p * x.hi).min(m.hi) },
                (Some(x), None) => Interval { lo: r + p * x.lo, hi: r + p * x.hi },
                (None, Some(m)) => m,
                // Unrestricted (a reference state that never enters the error dynamics).
                (None, None) => continue,
            };
            b.set(name, iv);
        }
        b
    }

    /// `R^s_p(t)` as polynomial bounds in `t` over the restricted reference variables (constant
    /// polynomials for a time-invariant spec): `nominal(t) + p·R^expand`, or `R^max(t)`, or
    /// their intersection where both are constant.
    pub fn region_at_t(&self, p: f64) -> Vec<(String, TimePolynomial, TimePolynomial)> {
        let mut out = Vec::new();
        let hull = self.region_at(p);
        for (i, name) in self.ref_vars.iter().enumerate() {
            let Some(iv) = hull.get(name) else { continue };
            let tv_max = self.region_max_t[i].as_ref().filter(|(a, b)| !a.is_constant() || !b.is_constant());
            let (lo, hi) = match (self.region_expand[i], tv_max, self.nominal_t[i].is_constant()) {
                (None, Some((a, b)), _) => (a.clone(), b.clone()),
                (Some(x), None, false) => {
                    let shift = |c: f64| {
                        let mut q = self.nominal_t[i].0.clone();
                        q[0] += p * c;
                        TimePolynomial(q)
                    };
                    (shift(x.lo), shift(x.hi))
                }
                _ => (TimePolynomial::constant(iv.lo), TimePolynomial::constant(iv.hi)),
            };
            out.push((name.clone(), lo, hi));
        }
        out
    }

    /// The tracking box `E` as a [`NamedBox`] over the error names that have a bound.
    pub fn tracking_box(&self) -> NamedBox {
        let mut b = NamedBox::new();
        for (n, t) in self.error_vars.iter().zip(&self.tracking) {
            if let Some(t) = t {
                b.set(n, *t);
            }
        }
        b
    }
}

impl SynthesisSpec {
    /// True if the box of reference variable `name` is symmetric about 0 at every `p`
    /// (nominal 0, `region_expand` and `region_max` symmetric or absent).
    pub fn symmetric_about_zero(&self, name: &str) -> bool {
        let Some(i) = self.ref_vars.iter().position(|v| v == name) else { return false };
        let sym = |b: Option<Interval>| b.is_none_or(|b| b.lo == -b.hi);
        self.nominal[i] == 0.0 && sym(self.region_expand[i]) && sym(self.region_max[i])
    }
}
