//! Reading a `[synthesis]` TOML table into a [`SynthesisSpec`]: the keys, the value of each
//! (numbers, intervals, bounds in `t`, names) and the checks between keys.

use super::data::{SynthesisSpec, DEFAULT_MAX_GRAM_ORDER, DEFAULT_MAX_SDP_COLUMNS, DEFAULT_MAX_SDP_MEMORY_MB};
use super::limits::{
    magnitude, magnitude_reason, width, width_reason, MAX_CONDITION_CAP, MAX_DEGREE_LAMBDA, MAX_MAGNITUDE, MIN_WIDTH,
};
use super::message::{err, show, suggestion};
use super::unset::UnsetKeys;
use crate::error::{Result, SynthError};
use funnel_core::{Interval, System, TimePolynomial};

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
    "contains",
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
                degree_multiplier: !t.contains_key("degree_multiplier"),
                lump_scale: !t.contains_key("lump_scale"),
            },
            max_gram_order: uint(t, "max_gram_order", DEFAULT_MAX_GRAM_ORDER, 1..=u32::MAX)?,
            max_sdp_columns: uint(t, "max_sdp_columns", DEFAULT_MAX_SDP_COLUMNS, 1..=u32::MAX)?,
            max_sdp_memory_mb: uint(t, "max_sdp_memory_mb", DEFAULT_MAX_SDP_MEMORY_MB, 1..=u32::MAX)?,
            contains: match t.get("contains") {
                None => Vec::new(),
                Some(v) => super::contains::parse(v, horizon)?,
            },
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
}
