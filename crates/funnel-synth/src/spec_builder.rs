//! A [`SynthesisSpec`] set up in Rust, key by key, instead of written as a `[synthesis]` TOML
//! table.
//!
//! [`SynthesisSpec::builder`] starts from an empty table for a system; each setter writes one
//! key of the `[synthesis]` table (the keys and their meaning are documented in
//! [`super::spec`]), and [`SynthesisSpecBuilder::build`] hands the table to
//! [`SynthesisSpec::from_table`]. So the builder has no rules of its own: a key left unset
//! takes the same default (or is chosen from the system, see [`super::defaults`]) as a key
//! left out of the TOML, a value is checked by the same range and consistency checks, and a
//! bad value is refused with the same message, naming the key
//! (`[synthesis].degree_v: 5 must be in 2..=4`). A builder and a TOML table with the same
//! keys give equal specs.
//!
//! ```
//! use funnel_core::System;
//! use funnel_synth::SynthesisSpec;
//! // ẋ = u + d, |u| ≤ 1, |d| ≤ 0.3, reference ẋ_r = u_r; no [synthesis] table.
//! let system = System::from_toml_str(
//!     r#"
//! [system]
//! name = "scalar"
//! states = ["x"]
//! inputs = ["u"]
//! disturbances = ["d"]
//! error = "difference"
//! [system.dynamics]
//! x = "u + d"
//! [system.bounds]
//! u = [-1, 1]
//! d = [-0.3, 0.3]
//! [reference]
//! states = ["x_r"]
//! inputs = ["u_r"]
//! [reference.dynamics]
//! x_r = "u_r"
//! "#,
//! )?;
//! let spec = SynthesisSpec::builder(&system)
//!     .tracking("x", -0.2, 0.2)
//!     .region_max("x_r", -5.0, 5.0)
//!     .region_max("u_r", -1.0, 1.0)
//!     .region_expand("u_r", -1.0, 1.0)
//!     .degree_k(1)
//!     .build()?;
//! assert_eq!(spec.degree_k, 1);
//! assert_eq!(spec.bisection_tol, 0.005); // the TOML default
//!
//! // A bad value is refused with the key named, as in a TOML table.
//! let e = SynthesisSpec::builder(&system).tracking("x", -0.2, 0.2).degree_v(5).build().unwrap_err();
//! assert!(e.to_string().starts_with("[synthesis].degree_v: 5 must be in 2..=4"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Setters take `&mut self` and return it, so they chain, and a key can also be set
//! conditionally on a builder held in a variable; setting a key (or a name within `tracking`,
//! `nominal`, `region_max`, `region_expand`) again replaces its value. Only `build` checks.

use crate::error::Result;
use crate::spec::SynthesisSpec;
use funnel_core::System;

/// A bound of `nominal` or `region_max`: a number, or with a finite horizon a polynomial in
/// `t` written as in the TOML (`"1.5*(1 - t)"`). `From` a number or a string.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeBound {
    /// A constant.
    Constant(f64),
    /// An expression in `t`, parsed (and checked to be a polynomial) by `build`.
    Expr(String),
}

impl From<f64> for TimeBound {
    fn from(x: f64) -> Self {
        TimeBound::Constant(x)
    }
}

impl From<&str> for TimeBound {
    fn from(s: &str) -> Self {
        TimeBound::Expr(s.to_string())
    }
}

impl From<String> for TimeBound {
    fn from(s: String) -> Self {
        TimeBound::Expr(s)
    }
}

impl From<&String> for TimeBound {
    fn from(s: &String) -> Self {
        TimeBound::Expr(s.clone())
    }
}

impl From<TimeBound> for toml::Value {
    fn from(b: TimeBound) -> Self {
        match b {
            TimeBound::Constant(x) => toml::Value::Float(x),
            TimeBound::Expr(s) => toml::Value::String(s),
        }
    }
}

/// Builds a [`SynthesisSpec`] for one system key by key (see the [module doc](self)).
#[derive(Clone, Debug)]
pub struct SynthesisSpecBuilder<'a> {
    system: &'a System,
    table: toml::Table,
}

impl SynthesisSpec {
    /// A builder for a spec of `system`, with no key set. The system's own `[synthesis]`
    /// table, if it has one, is not read.
    pub fn builder(system: &System) -> SynthesisSpecBuilder<'_> {
        SynthesisSpecBuilder::new(system)
    }
}

fn interval(lo: impl Into<toml::Value>, hi: impl Into<toml::Value>) -> toml::Value {
    toml::Value::Array(vec![lo.into(), hi.into()])
}

impl<'a> SynthesisSpecBuilder<'a> {
    /// A builder for a spec of `system`, with no key set (as [`SynthesisSpec::builder`]).
    pub fn new(system: &'a System) -> Self {
        SynthesisSpecBuilder { system, table: toml::Table::new() }
    }

    /// The `[synthesis]` table the keys set so far make: what `build` checks, and what a spec
    /// file would hold (`toml::to_string` writes it).
    pub fn table(&self) -> &toml::Table {
        &self.table
    }

    /// Checks the keys set and makes the spec, exactly as [`SynthesisSpec::from_table`] does
    /// for a `[synthesis]` table with these keys: the same defaults, checks and
    /// [`crate::SynthError::Spec`] messages.
    pub fn build(&self) -> Result<SynthesisSpec> {
        SynthesisSpec::from_table(self.system, &self.table)
    }

    fn set(&mut self, key: &str, value: toml::Value) -> &mut Self {
        self.table.insert(key.to_string(), value);
        self
    }

    /// Sets `key.name` in the sub-table `key`.
    fn set_entry(&mut self, key: &str, name: &str, value: toml::Value) -> &mut Self {
        let entry = self.table.entry(key.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let toml::Value::Table(t) = entry {
            t.insert(name.to_string(), value);
        }
        self
    }

    fn set_uint(&mut self, key: &str, value: u32) -> &mut Self {
        self.set(key, toml::Value::Integer(i64::from(value)))
    }

    fn set_float(&mut self, key: &str, value: f64) -> &mut Self {
        self.set(key, toml::Value::Float(value))
    }

    fn set_bool(&mut self, key: &str, value: bool) -> &mut Self {
        self.set(key, toml::Value::Boolean(value))
    }

    /// `tracking.<name> = [lo, hi]`: the tracking bound of an error, named by the error
    /// (`e_theta`) or by its state (`theta`); it must contain 0 with room on both sides.
    pub fn tracking(&mut self, name: &str, lo: f64, hi: f64) -> &mut Self {
        self.set_entry("tracking", name, interval(lo, hi))
    }

    /// `nominal.<name> = value`: the nominal reference `r*` of a reference variable (default:
    /// the middle of its `region_max`, else 0); with a horizon it may be a polynomial in `t`.
    pub fn nominal(&mut self, name: &str, value: impl Into<TimeBound>) -> &mut Self {
        self.set_entry("nominal", name, value.into().into())
    }

    /// `region_max.<name> = [lo, hi]`: the largest region of a reference variable; with a
    /// horizon each bound may be a polynomial in `t`.
    pub fn region_max(&mut self, name: &str, lo: impl Into<TimeBound>, hi: impl Into<TimeBound>) -> &mut Self {
        self.set_entry("region_max", name, interval(lo.into(), hi.into()))
    }

    /// `region_expand.<name> = [lo, hi]`: the box a reference variable's region grows by per
    /// unit of `p` (it must contain 0).
    pub fn region_expand(&mut self, name: &str, lo: f64, hi: f64) -> &mut Self {
        self.set_entry("region_expand", name, interval(lo, hi))
    }

    /// `horizon = T`: a time-varying generator on `[0, T]` seconds; `f64::INFINITY` writes
    /// `horizon = "infinite"`, which is also what an unset horizon means.
    pub fn horizon(&mut self, seconds: f64) -> &mut Self {
        if seconds == f64::INFINITY {
            self.set("horizon", toml::Value::String("infinite".into()))
        } else {
            self.set_float("horizon", seconds)
        }
    }

    /// `degree_v`: the degree of V̂ in the errors, 2 (`V̂ = eᵀPe`, the default) or 4 (a quartic
    /// `V̂`, time-invariant and independent of the reference).
    pub fn degree_v(&mut self, degree: u32) -> &mut Self {
        self.set_uint("degree_v", degree)
    }

    /// `degree_v_ref`: the degree of `P(x_r)` in `V̂ = eᵀP(x_r)e` in the restricted reference
    /// states (0 to 2; 0, the default, is `P` constant).
    pub fn degree_v_ref(&mut self, degree: u32) -> &mut Self {
        self.set_uint("degree_v_ref", degree)
    }

    /// `v_ref_states`: the reference states `P(x_r)` depends on (with `degree_v_ref > 0`;
    /// default: the bounded reference states of the error dynamics).
    pub fn v_ref_states(&mut self, states: &[&str]) -> &mut Self {
        self.set(
            "v_ref_states",
            toml::Value::Array(states.iter().map(|s| toml::Value::String(s.to_string())).collect()),
        )
    }

    /// `degree_k`: the degree of K̂ (1 to 5).
    pub fn degree_k(&mut self, degree: u32) -> &mut Self {
        self.set_uint("degree_k", degree)
    }

    /// `taylor_degree`: the Taylor order of the sin/cos models (0 to 9; chosen when unset).
    pub fn taylor_degree(&mut self, degree: u32) -> &mut Self {
        self.set_uint("taylor_degree", degree)
    }

    /// `degree_lambda`: the degree of the free multiplier of `V̂ = 1` (0 to 4).
    pub fn degree_lambda(&mut self, degree: u32) -> &mut Self {
        self.set_uint("degree_lambda", degree)
    }

    /// `degree_multiplier`: the degree of the SOS box multipliers (0, 2 or 4).
    pub fn degree_multiplier(&mut self, degree: u32) -> &mut Self {
        self.set_uint("degree_multiplier", degree)
    }

    /// `degree_input_multiplier`: the degree of the SOS multipliers of the input-limit
    /// conditions (0, 2 or 4; chosen when unset).
    pub fn degree_input_multiplier(&mut self, degree: u32) -> &mut Self {
        self.set_uint("degree_input_multiplier", degree)
    }

    /// `bisection_tol`: the bisection stops when `p_failed − p_certified` is at most this.
    pub fn bisection_tol(&mut self, tol: f64) -> &mut Self {
        self.set_float("bisection_tol", tol)
    }

    /// `p_max`: the largest region scale tried (default: where every expanded bound saturates).
    pub fn p_max(&mut self, p: f64) -> &mut Self {
        self.set_float("p_max", p)
    }

    /// `feasibility_tol`: a `p` is feasible when `γ < −feasibility_tol`.
    pub fn feasibility_tol(&mut self, tol: f64) -> &mut Self {
        self.set_float("feasibility_tol", tol)
    }

    /// `min_gram_margin`: the check margin every Gram block of a certificate needs.
    pub fn min_gram_margin(&mut self, margin: f64) -> &mut Self {
        self.set_float("min_gram_margin", margin)
    }

    /// `max_iterations`: alternation rounds per `p` (1 to 100).
    pub fn max_iterations(&mut self, rounds: u32) -> &mut Self {
        self.set_uint("max_iterations", rounds)
    }

    /// `max_condition`: the cap on the condition number of `P` (`V̂ = eᵀPe`), in `[1, 10¹²]`.
    pub fn max_condition(&mut self, cap: f64) -> &mut Self {
        self.set_float("max_condition", cap)
    }

    /// `shape_search`: K̂-step solves per `p` for the search over V̂'s shape (0: off).
    pub fn shape_search(&mut self, solves: u32) -> &mut Self {
        self.set_uint("shape_search", solves)
    }

    /// `shape_search_gap`: search only where the alternation ended with `γ` below this.
    pub fn shape_search_gap(&mut self, gap: f64) -> &mut Self {
        self.set_float("shape_search_gap", gap)
    }

    /// `feedforward`: `K̂_j = u_r,j + feedback` (inputs paired with reference inputs by
    /// position).
    pub fn feedforward(&mut self, on: bool) -> &mut Self {
        self.set_bool("feedforward", on)
    }

    /// `symmetry`: detect a sign symmetry of the dynamics and block-diagonalise the Grams.
    pub fn symmetry(&mut self, on: bool) -> &mut Self {
        self.set_bool("symmetry", on)
    }

    /// `lump_remainders`: one remainder variable per equation with two or more.
    pub fn lump_remainders(&mut self, on: bool) -> &mut Self {
        self.set_bool("lump_remainders", on)
    }

    /// `lump_scale`: the state `x = x_r + e` that factors out of the lumped remainders, or
    /// `"none"` (chosen from the system when unset).
    pub fn lump_scale(&mut self, state: &str) -> &mut Self {
        self.set("lump_scale", toml::Value::String(state.to_string()))
    }

    /// `lump_ball`: also bound the scaled lumped remainders jointly by their Euclidean length.
    pub fn lump_ball(&mut self, on: bool) -> &mut Self {
        self.set_bool("lump_ball", on)
    }

    /// `simpler_first`: with `degree_v = 4` or `degree_v_ref > 0`, synthesise the quadratic /
    /// reference-free `V̂` first and keep the better (`false`: only the `V̂` asked for).
    pub fn simpler_first(&mut self, on: bool) -> &mut Self {
        self.set_bool("simpler_first", on)
    }

    /// Appends to `contains`: the funnel must contain `{V̂_B ≤ level·β_B}` of the generator in
    /// the file `generator` (relative paths from [`crate::SynthesisOptions::base_dir`]), over
    /// the clock window `clock` of a time-varying generator (`None`: its whole horizon).
    pub fn contains(&mut self, generator: &str, level: f64, clock: Option<(f64, f64)>) -> &mut Self {
        let mut entry = toml::Table::new();
        entry.insert("generator".into(), toml::Value::String(generator.to_string()));
        entry.insert("level".into(), toml::Value::Float(level));
        if let Some((t0, t1)) = clock {
            entry.insert("clock".into(), interval(t0, t1));
        }
        let list = self.table.entry("contains".to_string()).or_insert_with(|| toml::Value::Array(Vec::new()));
        if let toml::Value::Array(a) = list {
            a.push(toml::Value::Table(entry));
        }
        self
    }

    /// `max_gram_order`: refuse SDPs whose estimated largest Gram block is larger.
    pub fn max_gram_order(&mut self, order: u32) -> &mut Self {
        self.set_uint("max_gram_order", order)
    }

    /// `max_sdp_columns`: refuse SDPs with more (estimated) decision variables.
    pub fn max_sdp_columns(&mut self, columns: u32) -> &mut Self {
        self.set_uint("max_sdp_columns", columns)
    }

    /// `max_sdp_memory_mb`: refuse SDPs whose dense KKT blocks need more memory (MiB).
    pub fn max_sdp_memory_mb(&mut self, mib: u32) -> &mut Self {
        self.set_uint("max_sdp_memory_mb", mib)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCALAR: &str = include_str!("../../../tests/fixtures/scalar.toml");

    /// Every known key of the `[synthesis]` table has a setter: calling each setter once
    /// writes exactly the known keys.
    #[test]
    fn every_known_key_has_a_setter() {
        let system = System::from_toml_str(SCALAR).unwrap();
        let mut b = SynthesisSpec::builder(&system);
        b.tracking("x", -0.2, 0.2)
            .nominal("u_r", 0.0)
            .region_max("u_r", -1.0, 1.0)
            .region_max("x_r", -5.0, 5.0)
            .region_expand("u_r", -1.0, 1.0)
            .horizon(f64::INFINITY)
            .degree_v(2)
            .degree_v_ref(1)
            .v_ref_states(&["x_r"])
            .degree_k(1)
            .taylor_degree(3)
            .degree_lambda(2)
            .degree_multiplier(2)
            .degree_input_multiplier(2)
            .bisection_tol(0.005)
            .p_max(1.0)
            .feasibility_tol(1e-3)
            .min_gram_margin(1e-4)
            .max_iterations(6)
            .max_condition(1e3)
            .shape_search(20)
            .shape_search_gap(0.05)
            .feedforward(false)
            .symmetry(true)
            .lump_remainders(true)
            .lump_scale("none")
            .lump_ball(true)
            .simpler_first(true)
            .max_gram_order(150)
            .max_sdp_columns(100_000)
            .max_sdp_memory_mb(4096)
            .contains("other.json", 1.0, None);
        let mut set: Vec<&str> = b.table().keys().map(String::as_str).collect();
        let mut known = crate::spec::KEYS.to_vec();
        set.sort_unstable();
        known.sort_unstable();
        assert_eq!(set, known);
        b.build().unwrap();
    }
}
