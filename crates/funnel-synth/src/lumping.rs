//! Lumping the Taylor remainders of an equation into one jointly bounded variable, scaled by a
//! state where one factors out (`lump_scale`), and bounding the lumped variables of several
//! equations together by their length (`lump_ball`, [`LumpedBall`]).
//!
//! Each lumped variable stands for the sum of its equation's remainders, so its enclosure over
//! the domain is sound for every real state; the ball is the enclosure of the sum of their
//! squares.

use super::spec::SynthesisSpec;
use crate::error::Result;
use funnel_core::{ErrorDynamics, Interval, NamedBox, Polynomial, System};

/// What lumping made of the error dynamics.
pub(super) struct Lumping {
    /// The equations, each lumped one with `(x_r + e)·dw_e` or `dw_e` in place of its
    /// remainders.
    pub(super) eqs: Vec<Polynomial>,
    /// The lumped variables (name, bounds, what).
    pub(super) lumped: Vec<(String, Interval, String)>,
    /// Their joint bound, when it is tighter than their boxes.
    pub(super) ball: Option<LumpedBall>,
    /// What was chosen for keys the spec left out (`lump_scale`), with why.
    pub(super) choices: Vec<String>,
}

/// Lumps the remainders of each equation with two or more (affine in them, coefficients free
/// of inputs) into one variable bounded by interval evaluation over the domain.
pub(super) fn lump(system: &System, spec: &SynthesisSpec, dynamics: &ErrorDynamics) -> Result<Lumping> {
    let evars = &dynamics.error_vars;
    // Lump the remainders of each equation with two or more (affine in them, coefficients
    // free of inputs) into one variable bounded by interval evaluation over the domain:
    // sound, since for every real state the sum lies in that enclosure.
    let mut eqs = dynamics.dynamics.clone();
    let mut lumped = Vec::new();
    let rem_names: Vec<&str> = dynamics.remainders.iter().map(|w| w.name.as_str()).collect();
    let mut choices = Vec::new();
    let mut lumped_ball = None;
    if spec.lump_remainders {
        let mut bx = dynamics.domain.clone();
        for w in &dynamics.remainders {
            bx.set(&w.name, w.bounds);
        }
        // The equations whose remainders are lumped: two or more, affine in them, with
        // coefficients free of inputs; each with its input-free part and the rest.
        let lumpable: Vec<(usize, Vec<&str>, Polynomial, Polynomial)> = eqs
            .iter()
            .enumerate()
            .filter_map(|(i, fi)| {
                let here: Vec<&str> = rem_names.iter().copied().filter(|w| fi.depends_on(w)).collect();
                if here.len() < 2 || fi.degree_in_set(&here) > 1 {
                    return None;
                }
                let zero: Vec<(&str, Polynomial)> = here.iter().map(|w| (*w, Polynomial::zero())).collect();
                let base = fi.compose(&zero);
                let rest = fi - &base;
                let input_free = dynamics.input_vars.iter().all(|u| !rest.depends_on(u));
                input_free.then_some((i, here, base, rest))
            })
            .collect();
        let (scale, scaled_all) = match (&spec.lump_scale, spec.unset.lump_scale) {
            (Some((xr, e)), _) => (Some((xr.clone(), e.clone())), scaled_bounds(&lumpable, dynamics, &bx, xr, e)?),
            (None, true) => match auto_lump_scale(system, &lumpable, dynamics, &bx)? {
                Some((state, xr, e, bounds)) => {
                    let eqs_named: Vec<String> = lumpable.iter().map(|(i, ..)| format!("d/dt {}", evars[*i])).collect();
                    choices.push(format!(
                        "lump_scale = \"{state}\": the remainders of {} are {state}·(bounded), so they are lumped as ({xr} + {e})·η",
                        eqs_named.join(", ")
                    ));
                    (Some((xr, e)), bounds)
                }
                None => (None, vec![None; lumpable.len()]),
            },
            (None, false) => (None, vec![None; lumpable.len()]),
        };
        let all_scaled = scale.is_some() && scaled_all.iter().all(Option::is_some);
        let mut etas = Vec::new();
        for ((i, here, base, rest), scaled) in lumpable.iter().zip(scaled_all) {
            let i = *i;
            let name = format!("dw_{}", evars[i]);
            let (b, term) = match (&scaled, &scale) {
                (Some((b, _)), Some((xr, e))) => {
                    let x = &Polynomial::var(xr) + &Polynomial::var(e);
                    (*b, &x * &Polynomial::var(&name))
                }
                _ => (funnel_core::poly_range(rest, &bx)?, Polynomial::var(&name)),
            };
            // Symmetric about 0 (a widening, so still sound) keeps sign symmetries intact.
            let m = b.lo.abs().max(b.hi.abs());
            let b = Interval::new(-m, m);
            let what = match &scale {
                Some((xr, e)) if scaled.is_some() => {
                    format!("({} of d/dt {}) / ({xr} + {e})", here.join(" + "), evars[i])
                }
                _ => format!("{} of d/dt {}", here.join(" + "), evars[i]),
            };
            lumped.push((name.clone(), b, what));
            eqs[i] = base + &term;
            etas.extend(scaled.map(|(_, s)| s));
        }
        if spec.lump_ball && all_scaled && lumped.len() >= 2 {
            let names: Vec<String> = lumped.iter().map(|(n, ..)| n.clone()).collect();
            let m: Vec<f64> = lumped.iter().map(|(_, b, _)| b.hi).collect();
            lumped_ball = LumpedBall::new(&names, &etas, &m, dynamics, &bx)?;
        }
    }
    Ok(Lumping { eqs, lumped, ball: lumped_ball, choices })
}

/// `p / (x_r + e)` if it divides exactly (`None` otherwise).
fn divide_by_state(p: &Polynomial, xr: &str, e: &str) -> Option<Polynomial> {
    const X: &str = "__scale";
    let q = p.compose(&[(xr, &Polynomial::var(X) - &Polynomial::var(e))]);
    let xi = q.var_index(X)?;
    let scale = q.max_abs_coefficient().max(1e-300);
    let mut terms = Vec::new();
    for (m, c) in q.terms() {
        let mut ex = m.exponents().to_vec();
        if ex[xi] == 0 {
            if c.abs() > 1e-12 * scale {
                return None;
            }
            continue;
        }
        ex[xi] -= 1;
        terms.push((ex, c));
    }
    let d = Polynomial::from_terms(q.vars().to_vec(), terms).ok()?;
    Some(d.compose(&[(X, &Polynomial::var(xr) + &Polynomial::var(e))]).prune(0.0))
}

/// `η = rest / (x_r + e)` for the remainders `here` of one equation, as a polynomial over the
/// domain's variables and the remainders (and `sin θ_r`, `cos θ_r` when heading-dependent terms
/// are among them): every Taylor remainder's coefficient and every heading-dependent term must
/// divide exactly; `None` otherwise.
fn scaled_eta(rest: &Polynomial, here: &[&str], dynamics: &ErrorDynamics, xr: &str, e: &str) -> Option<ScaledEta> {
    let mut eta = Polynomial::zero();
    let mut heading = false;
    for w in here {
        let coef = rest.derivative(w);
        let rem = dynamics.remainders.iter().find(|r| r.name == *w).expect("a remainder");
        match &rem.source {
            funnel_core::RemainderSource::HeadingTerms { terms, .. } => {
                eta = &eta + &divide_by_state(&(&coef * terms), xr, e)?;
                heading = true;
            }
            funnel_core::RemainderSource::Taylor { .. } => {
                eta = &eta + &(&divide_by_state(&coef, xr, e)? * &Polynomial::var(w));
            }
        }
    }
    Some(ScaledEta { eta, heading })
}

/// `η` of one lumped equation ([`scaled_eta`]).
#[derive(Clone, Debug)]
struct ScaledEta {
    eta: Polynomial,
    /// Whether `η` depends on the reference heading through `sin θ_r`, `cos θ_r`.
    heading: bool,
}

/// A rigorous enclosure of the range of `q` (a polynomial in the [`ScaledEta`] variables) over
/// `bx`: over every heading on 256 pieces, like [`ErrorDynamics::build`], when `heading`.
fn eta_range(q: &Polynomial, heading: bool, dynamics: &ErrorDynamics, bx: &NamedBox) -> Result<Interval> {
    if !heading {
        return Ok(funnel_core::poly_range(q, bx)?);
    }
    let th = &dynamics.ref_state_vars[2];
    let phi = match bx.get(th) {
        Some(iv) if iv.width() < 2.0 * std::f64::consts::PI => iv,
        _ => Interval::new(-std::f64::consts::PI, std::f64::consts::PI),
    };
    Ok(funnel_core::taylor::heading_range(q, bx, &format!("sin({th})"), &format!("cos({th})"), phi)?)
}

/// The rigorous bound of `η = rest / (x_r + e)` ([`scaled_eta`]) with `η` itself, or `None`.
fn lump_scaled(
    rest: &Polynomial,
    here: &[&str],
    dynamics: &ErrorDynamics,
    bx: &NamedBox,
    xr: &str,
    e: &str,
) -> Result<Option<(Interval, ScaledEta)>> {
    let Some(s) = scaled_eta(rest, here, dynamics, xr, e) else { return Ok(None) };
    Ok(Some((eta_range(&s.eta, s.heading, dynamics, bx)?, s)))
}

/// A bound of the Euclidean norm of the lumped remainders of several equations together,
/// `‖(η_1, …, η_k)‖₂ ≤ r`: the constraint `Σ_i (m_i ŵ_i)² ≤ r²` on the normalised lumped
/// variables (`η_i = m_i ŵ_i`). Where the remainders are a vector turned by the heading — the
/// vehicle's slide `v·d·(cos, sin)` in the error frame — `r` is the vector's length, while the
/// boxes `|ŵ_i| ≤ 1` alone admit the corners, `√k` times longer.
#[derive(Clone, Debug, PartialEq)]
pub struct LumpedBall {
    /// The normalised lumped variables `ŵ_i` with their coefficients `(m_i / r)²`: the
    /// constraint is `1 − Σ_i a_i ŵ_i² ≥ 0`.
    pub terms: Vec<(String, f64)>,
    /// `r`.
    pub radius: f64,
}

impl LumpedBall {
    /// `r` from the rigorous range of `Σ_i η_i²` (`None` unless it is shorter than the box
    /// corner `√(Σ m_i²)` by at least 1 %: otherwise the ball adds nothing).
    fn new(
        names: &[String],
        etas: &[ScaledEta],
        m: &[f64],
        dynamics: &ErrorDynamics,
        bx: &NamedBox,
    ) -> Result<Option<Self>> {
        let sq = etas.iter().fold(Polynomial::zero(), |acc, s| &acc + &(&s.eta * &s.eta));
        let heading = etas.iter().any(|s| s.heading);
        let r = eta_range(&sq, heading, dynamics, bx)?.hi.max(0.0).sqrt();
        let corner = m.iter().map(|m| m * m).sum::<f64>().sqrt();
        if !(r > 0.0 && r < 0.99 * corner) {
            return Ok(None);
        }
        // Rounded up: the constraint stays implied by the true bound.
        let r = r * (1.0 + 1e-12);
        let terms = names.iter().zip(m).map(|(n, m)| (n.clone(), (m / r).powi(2))).collect();
        Ok(Some(LumpedBall { terms, radius: r }))
    }

    /// `1 − Σ_i a_i ŵ_i²`.
    pub fn polynomial(&self) -> Polynomial {
        self.terms.iter().fold(Polynomial::constant(1.0), |acc, (n, a)| {
            let w = Polynomial::var(n);
            &acc - &(&(&w * &w) * *a)
        })
    }
}

/// The lumpable equations: `(equation, its remainders, its part free of them, the rest)`.
type Lumpable<'a> = [(usize, Vec<&'a str>, Polynomial, Polynomial)];

/// Per lumpable equation, the bound of `η = rest / (x_r + e)` ([`lump_scaled`]), `None` where
/// the state does not divide its remainders.
fn scaled_bounds(
    lumpable: &Lumpable,
    dynamics: &ErrorDynamics,
    bx: &NamedBox,
    xr: &str,
    e: &str,
) -> Result<Vec<Option<(Interval, ScaledEta)>>> {
    lumpable.iter().map(|(_, here, _, rest)| lump_scaled(rest, here, dynamics, bx, xr, e)).collect()
}

/// The state chosen for `lump_scale` when the spec leaves it out: the first state `x = x_r + e`
/// (in state order) that divides the remainders of every lumped equation exactly
/// ([`lump_scaled`]), as `(state, x_r, e)` with the bounds of [`scaled_bounds`]; `None` if no
/// state does or nothing is lumped.
#[allow(clippy::type_complexity)]
fn auto_lump_scale(
    system: &System,
    lumpable: &Lumpable,
    dynamics: &ErrorDynamics,
    bx: &NamedBox,
) -> Result<Option<(String, String, String, Vec<Option<(Interval, ScaledEta)>>)>> {
    if lumpable.is_empty() {
        return Ok(None);
    }
    let evars = system.error_vars();
    for (i, state) in system.states.iter().enumerate() {
        let Some(j) = super::spec::additive_error(system, i) else {
            continue;
        };
        let (xr, e) = (&system.reference.states[i], &evars[j]);
        let bounds = scaled_bounds(lumpable, dynamics, bx, xr, e)?;
        if bounds.iter().all(Option::is_some) {
            return Ok(Some((state.clone(), xr.clone(), e.clone(), bounds)));
        }
    }
    Ok(None)
}
