//! Polynomial error dynamics `ė = F(e, r, u, d, w)` with Taylor remainders as bounded
//! variables (what `funnel model` prints; docs/GUIDE.md §1–2).
//!
//! # Construction
//! The true state is written through the error map in terms of the errors and the reference
//! (`difference`: `x = x_r + e`; `planar_vehicle`: `θ = θ_r + e_θ` and `x_i = x_r,i + e_i` for
//! every state but the position, which never enters). The dynamics expressions are then expanded by exact
//! polynomial algebra, except `sin`/`cos`: each distinct `f(g)` is replaced by its Taylor
//! model over the domain, `f(g) = p_f(g) + w_k`, where `w_k ∈ [lo_k, hi_k]` is the rigorous
//! remainder ([`crate::taylor`]) and becomes a new variable. `F` is therefore *exact* given
//! `w`: for every real state in the domain the implied `w_k = f(g) − p_f` lies in its bounds
//! ([`ErrorDynamics::implied_remainders`]). Nested functions are handled in the same way
//! (an argument may contain earlier `w`s, which are then bounded variables of the model).
//!
//! # `difference`
//! `ė = f(x_r + e, u, d) − f_r(x_r, u_r)`.
//!
//! # `planar_vehicle`
//! With the frame's axes `t(θ_r)`, `n(θ_r)` (linear in `s = sin θ_r`, `c = cos θ_r`; the
//! position, the heading and its convention come from [`crate::frame`]),
//! `ω_r = θ̇_r = f_r,θ(x_r, u_r)`, `Δṗ = ṗ − ṗ_r` on the plane:
//!
//! `ė_along = ω_r e_cross + t·Δṗ`, `ė_cross = −ω_r e_along + n·Δṗ`,
//! `ė_θ = θ̇ − θ̇_r`, `ė_i = ẋ_i − ẋ_r,i` for the other states, in state order. In the paper's
//! convention (heading from +y, clockwise) `t = (s, c)`, `n = (c, −s)`.
//!
//! Every `sin(a)`/`cos(a)` whose argument contains the reference heading must have the form
//! `a = k θ_r + g` (`k` an integer, `g` free of `θ_r`) and is expanded by angle addition,
//! `sin(kθ_r + g) = sin(kθ_r) cos g + cos(kθ_r) sin g` (and likewise for `cos`), with
//! `sin kθ_r`, `cos kθ_r` polynomials in `(s, c)` from `(c + i s)ᵏ`. The result is reduced with
//! `s² = 1 − c²` and split into its mean over the heading circle (`mean cᵇ = (b−1)!!/b!!` for
//! even `b`, zero otherwise) and a zero-mean rest. Rotation-invariant parts are exactly the
//! mean, free of `(s, c)`; the zero-mean rest —
//! e.g. the bicycle's slide terms `v d sin(θ + θ_r)`, `v d cos(θ + θ_r)` — is bounded, not
//! modelled: its interval enclosure over the domain and over all admissible headings
//! (`θ_r` subdivided into 256 pieces, `s`, `c` enclosed on each) becomes one more remainder
//! variable of that equation. So `F` never depends on the reference position or heading.
//!
//! For the bicycle this gives (with `ω_r = v_r u_r2 / l`, `v = v_r + e_v`; the same closed
//! form is derived by hand in the tests):
//! `ė_along = ω_r e_cross + v cos e_θ − v_r + v d sin(θ + θ_r)`,
//! `ė_cross = −ω_r e_along + v sin e_θ + v d cos(θ + θ_r)`,
//! `ė_θ = (v u₂ − v_r u_r2)/l`, `ė_v = u₁ − u_r1`, with `cos e_θ`, `sin e_θ` Taylor models.
//!
//! # Names
//! Error variables: [`System::error_vars`]. Remainder variables: `w_0, w_1, …` in order of
//! creation (Taylor remainders first, then heading-dependent terms per equation).

use crate::error::{CoreError, Result};
use crate::expr::Trig;
use crate::interval::{Interval, NamedBox};
use crate::polynomial::Polynomial;
use crate::spec::ErrorMapKind;
use crate::system::System;
use crate::taylor::{heading_range, TaylorContext, TaylorModel};
use serde::{Deserialize, Serialize};
use std::fmt;

/// What a remainder variable stands for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RemainderSource {
    /// `w = f(argument) − polynomial`, the remainder of a Taylor model.
    Taylor {
        /// `"sin"` or `"cos"`.
        function: String,
        /// The argument (over base variables and earlier remainder variables).
        argument: Polynomial,
        /// The Taylor polynomial of `f(argument)`.
        polynomial: Polynomial,
    },
    /// `w` = the part of equation `equation` that depends on the reference heading, bounded.
    HeadingTerms {
        /// Index of the equation (error variable).
        equation: usize,
        /// The bounded terms, over `sin(θ_r)`, `cos(θ_r)` and the other variables.
        terms: Polynomial,
    },
}

/// One remainder variable `w ∈ bounds`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Remainder {
    /// `w_0`, `w_1`, ….
    pub name: String,
    /// Rigorous bounds over the domain.
    pub bounds: Interval,
    /// Human-readable account of what it bounds.
    pub description: String,
    /// Machine-readable account.
    pub source: RemainderSource,
}

/// The error dynamics of a system over a domain.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorDynamics {
    /// Error variable names, in equation order.
    pub error_vars: Vec<String>,
    /// `ė_i = F_i`, polynomials over [`ErrorDynamics::all_vars`].
    pub dynamics: Vec<Polynomial>,
    /// The remainder variables and their bounds.
    pub remainders: Vec<Remainder>,
    /// System name.
    pub system: String,
    /// The error map.
    pub error_map: ErrorMapKind,
    /// Taylor order of the `sin`/`cos` models.
    pub taylor_degree: u32,
    /// Reference state names.
    pub ref_state_vars: Vec<String>,
    /// Reference input names.
    pub ref_input_vars: Vec<String>,
    /// Input names.
    pub input_vars: Vec<String>,
    /// Disturbance names.
    pub disturbance_vars: Vec<String>,
    /// `f_r` as polynomials in reference states and inputs, where it has no `sin`/`cos`.
    pub reference_dynamics: Vec<Option<Polynomial>>,
    /// The box the model is valid on (errors by error name, reference variables, inputs,
    /// disturbances).
    pub domain: NamedBox,
}

struct Builder<'a> {
    ctx: TaylorContext,
    remainders: Vec<Remainder>,
    /// Cache: (function, argument) -> model polynomial + w.
    cache: Vec<(Trig, Polynomial, Polynomial)>,
    label: &'a str,
}

impl Builder<'_> {
    /// `f(a)` as `p + w` with a fresh (or cached) remainder variable `w`.
    fn trig(&mut self, f: Trig, a: &TaylorModel) -> Result<TaylorModel> {
        debug_assert!(a.is_exact());
        let arg = a.poly.prune(0.0);
        if arg.degree() == 0 {
            let x = arg.constant_term();
            return Ok(TaylorModel::constant(if f == Trig::Sin { x.sin() } else { x.cos() }));
        }
        if let Some((_, _, p)) = self.cache.iter().find(|(g, q, _)| *g == f && *q == arg) {
            return Ok(TaylorModel::exact(p.clone()));
        }
        let fname = if f == Trig::Sin { "sin" } else { "cos" };
        let tm = match f {
            Trig::Sin => self.ctx.sin(a),
            Trig::Cos => self.ctx.cos(a),
        }
        .map_err(|e| CoreError::Domain(format!("{}: Taylor model of {fname}({arg}): {e}", self.label)))?;
        let mut out = tm.poly.clone();
        if !tm.is_exact() {
            let name = format!("w_{}", self.remainders.len());
            let range = self.ctx.bound(&TaylorModel::exact(arg.clone()))?;
            self.remainders.push(Remainder {
                name: name.clone(),
                bounds: tm.remainder,
                description: format!(
                    "{fname}({arg}) minus its degree-{} Taylor polynomial, argument in [{:.4}, {:.4}]",
                    self.ctx.degree, range.lo, range.hi
                ),
                source: RemainderSource::Taylor {
                    function: fname.to_string(),
                    argument: arg.clone(),
                    polynomial: tm.poly.clone(),
                },
            });
            self.ctx.domain.set(&name, tm.remainder);
            out += &Polynomial::var(&name);
        }
        self.cache.push((f, arg, out.clone()));
        Ok(TaylorModel::exact(out))
    }
}

/// `(sin kφ, cos kφ)` as polynomials in `s = sin φ`, `c = cos φ`, from `(c + i s)^|k|`.
fn multiple_angle(k: i64, s: &str, c: &str) -> (Polynomial, Polynomial) {
    let (mut re, mut im) = (Polynomial::constant(1.0), Polynomial::zero());
    let (ps, pc) = (Polynomial::var(s), Polynomial::var(c));
    for _ in 0..k.unsigned_abs() {
        let nre = &re * &pc - &im * &ps;
        let nim = &re * &ps + &im * &pc;
        re = nre;
        im = nim;
    }
    if k < 0 {
        im = -im;
    }
    (im, re)
}

/// Replaces `s²` by `1 − c²` until `s` has degree ≤ 1.
fn reduce_circle(p: &Polynomial, s: &str, c: &str) -> Polynomial {
    let Some(si) = p.var_index(s) else { return p.clone() };
    let one_minus_c2 = 1.0 - Polynomial::var(c).pow(2);
    let mut out = Polynomial::zero();
    for (m, coef) in p.terms() {
        let a = m.exponents()[si];
        let mut e = m.exponents().to_vec();
        e[si] = a % 2;
        let mono = Polynomial::from_terms(p.vars().to_vec(), [(e, coef)]).expect("same variables");
        out += &(&mono * &one_minus_c2.pow(a / 2));
    }
    out
}

/// Splits `p(s, c, z)` (reduced, `s` of degree ≤ 1) into its mean over the circle
/// `s = sin φ, c = cos φ` and the rest: `p = free + dep` with `free` free of `(s, c)` and
/// `dep` of zero mean in `φ`. Uses `mean(s·cᵇ) = 0`, `mean(cᵇ) = 0` for odd `b` and
/// `(b−1)!!/b!!` for even `b`. Rotation-invariant parts are thus never moved into `dep`.
fn split_heading_terms(p: &Polynomial, s: &str, c: &str) -> (Polynomial, Polynomial) {
    let si = p.var_index(s);
    let ci = p.var_index(c);
    let mut free = Polynomial::zero().with_vars(p.vars()).expect("no terms");
    let mut dep = free.clone();
    for (m, coef) in p.terms() {
        let a = si.map_or(0, |i| m.exponents()[i]);
        let b = ci.map_or(0, |i| m.exponents()[i]);
        let term = Polynomial::from_terms(p.vars().to_vec(), [(m.exponents().to_vec(), coef)]).expect("same variables");
        if a == 0 && b == 0 {
            free += &term;
            continue;
        }
        dep += &term;
        if a == 0 && b.is_multiple_of(2) {
            let mean: f64 = (1..=b).map(|k| if k % 2 == 1 { k as f64 } else { 1.0 / k as f64 }).product();
            let mut e = m.exponents().to_vec();
            e[ci.expect("b > 0")] = 0;
            let base = Polynomial::from_terms(p.vars().to_vec(), [(e, coef * mean)]).expect("same variables");
            free += &base;
            dep -= &base;
        }
    }
    (free, dep)
}

impl ErrorDynamics {
    /// Builds the error dynamics of `system` over `domain` with Taylor order `degree`.
    ///
    /// `domain` bounds the reference states and inputs (the region) and the errors (the tracking
    /// box; named `e_<state>`, `e_along`, … or, for `difference`, by the state name); it may
    /// override input and disturbance bounds, which default to the system's. Variables that
    /// occur inside `sin`/`cos` (and in heading-dependent terms) must be bounded; an unknown
    /// name is an error naming it.
    pub fn build(system: &System, domain: &NamedBox, degree: u32) -> Result<ErrorDynamics> {
        let evars = system.error_vars();
        let r = &system.reference;
        // Resolve the domain.
        let mut dom = system.input_box();
        dom.merge(&system.disturbance_box());
        for (name, iv) in domain.iter() {
            Interval::checked(name, iv.lo, iv.hi)?;
            if let Some(i) = system.error_var_index(name) {
                dom.set(&evars[i], iv);
            } else if r
                .states
                .iter()
                .chain(&r.inputs)
                .chain(&system.inputs)
                .chain(&system.disturbances)
                .any(|v| v == name)
            {
                dom.set(name, iv);
            } else {
                return Err(CoreError::Domain(format!(
                    "unknown variable `{name}` in the domain of `{}` (expected error variables {}, reference variables {}, inputs or disturbances)",
                    system.name,
                    evars.join(", "),
                    r.states.iter().chain(&r.inputs).cloned().collect::<Vec<_>>().join(", ")
                )));
            }
        }
        let label = format!("error dynamics of `{}`", system.name);
        let mut b =
            Builder { ctx: TaylorContext::new(dom.clone(), degree), remainders: vec![], cache: vec![], label: &label };
        let exact_ctx = TaylorContext::new(NamedBox::new(), degree);
        let n = system.n_states();
        let tm = |p: Polynomial| TaylorModel::exact(p);

        let mut eqs: Vec<Polynomial>;
        let heading_syms;
        match system.error_map {
            ErrorMapKind::Difference => {
                let subs: Vec<(&str, TaylorModel)> = (0..n)
                    .map(|i| {
                        (system.states[i].as_str(), tm(Polynomial::var(&r.states[i]) + Polynomial::var(&evars[i])))
                    })
                    .collect();
                eqs = Vec::with_capacity(n);
                for i in 0..n {
                    let fx = system.dynamics[i].to_taylor_with(&exact_ctx, &subs, &mut |f, a| b.trig(f, a))?;
                    let fr = r.dynamics[i].to_taylor_with(&exact_ctx, &[], &mut |f, a| b.trig(f, a))?;
                    eqs.push(&fx.poly - &fr.poly);
                }
                heading_syms = None;
            }
            ErrorMapKind::PlanarVehicle => {
                let h = system.heading_state().expect("a planar_vehicle system has a heading");
                let frame = system.frame().expect("a planar_vehicle system has a frame");
                let [px, py] = frame.plane();
                let conv = frame.heading.expect("checked").convention;
                let th_r = r.states[h].clone();
                let s_name = format!("sin({th_r})");
                let c_name = format!("cos({th_r})");
                let mut subs: Vec<(&str, TaylorModel)> = Vec::new();
                for (i, (st, rs)) in system.states.iter().zip(&r.states).enumerate() {
                    if let Some(j) = system.state_error(i) {
                        subs.push((st.as_str(), tm(Polynomial::var(rs) + Polynomial::var(&evars[j]))));
                    }
                }
                let mut hook = |f: Trig, a: &TaylorModel| -> Result<TaylorModel> {
                    let parts = a.poly.coefficients_in(&[th_r.as_str()]);
                    let mut k = 0i64;
                    let mut g = Polynomial::zero();
                    for (exps, q) in parts {
                        match exps[0] {
                            0 => g = q,
                            1 if q.degree() == 0 && (q.constant_term() - q.constant_term().round()).abs() < 1e-12 => {
                                k = q.constant_term().round() as i64
                            }
                            _ => {
                                return Err(CoreError::Domain(format!(
                                    "planar_vehicle: the argument {} of sin/cos must be an integer multiple of `{th_r}` plus terms free of it",
                                    a.poly
                                )))
                            }
                        }
                    }
                    if k == 0 {
                        return b.trig(f, a);
                    }
                    // sin(kθ_r) expands to a polynomial of degree |k| in (sin θ_r, cos θ_r): a
                    // multiple past the degree limit would be refused later anyway, and a huge
                    // one (`sin(1e9*theta)`) would loop for ever.
                    if k.unsigned_abs() > u64::from(crate::polynomial::MAX_DEGREE) {
                        return Err(CoreError::Domain(format!(
                            "planar_vehicle: the argument {} is {k}·`{th_r}`; multiples of the heading above MAX_DEGREE = {} are refused",
                            a.poly,
                            crate::polynomial::MAX_DEGREE
                        )));
                    }
                    let (sk, ck) = multiple_angle(k, &s_name, &c_name);
                    let gm = tm(g);
                    let (sg, cg) = (b.trig(Trig::Sin, &gm)?.poly, b.trig(Trig::Cos, &gm)?.poly);
                    Ok(tm(match f {
                        Trig::Sin => &sk * &cg + &ck * &sg,
                        Trig::Cos => &ck * &cg - &sk * &sg,
                    }))
                };
                let mut fx = Vec::with_capacity(n);
                let mut fr = Vec::with_capacity(n);
                for i in 0..n {
                    fx.push(system.dynamics[i].to_taylor_with(&exact_ctx, &subs, &mut hook)?.poly);
                    fr.push(r.dynamics[i].to_taylor_with(&exact_ctx, &[], &mut hook)?.poly);
                }
                let (s, c) = (Polynomial::var(&s_name), Polynomial::var(&c_name));
                // The frame's axes t, n as linear combinations of (sin θ_r, cos θ_r).
                let (tc, nc) = conv.axes_coefficients();
                let lin = |k: [f64; 2]| &(&s * k[0]) + &(&c * k[1]);
                let (tx, ty, nx, ny) = (lin(tc[0]), lin(tc[1]), lin(nc[0]), lin(nc[1]));
                let w = &fr[h];
                let (dvx, dvy) = (&fx[px] - &fr[px], &fx[py] - &fr[py]);
                eqs = vec![
                    w * &Polynomial::var(&evars[1]) + &tx * &dvx + &ty * &dvy,
                    -(w * &Polynomial::var(&evars[0])) + &nx * &dvx + &ny * &dvy,
                ];
                for i in 0..n {
                    if system.state_error(i).is_some() {
                        eqs.push(&fx[i] - &fr[i]);
                    }
                }
                for e in eqs.iter_mut() {
                    *e = reduce_circle(e, &s_name, &c_name);
                }
                heading_syms = Some((th_r, s_name, c_name));
            }
        }
        // Heading-dependent terms become remainders; the rest must be free of θ_r, s, c.
        let mut remainders = std::mem::take(&mut b.remainders);
        let ctx_domain = b.ctx.domain.clone();
        if let Some((th_r, s_name, c_name)) = &heading_syms {
            let phi = match ctx_domain.get(th_r) {
                Some(iv) if iv.width() < 2.0 * std::f64::consts::PI => iv,
                _ => Interval::new(-std::f64::consts::PI, std::f64::consts::PI),
            };
            for (i, e) in eqs.iter_mut().enumerate() {
                let (free, dep) = split_heading_terms(e, s_name, c_name);
                if dep.is_zero() {
                    continue;
                }
                let bounds = heading_range(&dep, &ctx_domain, s_name, c_name, phi).map_err(|err| {
                    CoreError::Domain(format!("{label}: bounding the heading-dependent terms of ė_{}: {err}", evars[i]))
                })?;
                let name = format!("w_{}", remainders.len());
                remainders.push(Remainder {
                    name: name.clone(),
                    bounds,
                    description: format!(
                        "terms of d/dt {} that depend on the reference heading {th_r} (e.g. slide terms), bounded over all headings",
                        evars[i]
                    ),
                    source: RemainderSource::HeadingTerms { equation: i, terms: dep.prune(0.0) },
                });
                *e = free + Polynomial::var(&name);
            }
        }
        // Final variable order.
        let mut all: Vec<String> = evars.clone();
        all.extend(r.states.iter().cloned());
        all.extend(r.inputs.iter().cloned());
        all.extend(system.inputs.iter().cloned());
        all.extend(system.disturbances.iter().cloned());
        all.extend(remainders.iter().map(|w| w.name.clone()));
        let dynamics = eqs
            .iter()
            .enumerate()
            .map(|(i, e)| {
                e.prune(0.0).with_vars(&all).map_err(|err| {
                    CoreError::Domain(format!(
                        "{label}: d/dt {} depends on {err} (for planar_vehicle: the heading must only enter through sin/cos)",
                        evars[i]
                    ))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let reference_dynamics = r.dynamics.iter().map(|e| e.to_polynomial().ok()).collect();
        let mut domain_out = NamedBox::new();
        for v in &all {
            if let Some(iv) = ctx_domain.get(v) {
                domain_out.set(v, iv);
            }
        }
        Ok(ErrorDynamics {
            error_vars: evars,
            dynamics,
            remainders,
            system: system.name.clone(),
            error_map: system.error_map,
            taylor_degree: degree,
            ref_state_vars: r.states.clone(),
            ref_input_vars: r.inputs.clone(),
            input_vars: system.inputs.clone(),
            disturbance_vars: system.disturbances.clone(),
            reference_dynamics,
            domain: domain_out,
        })
    }

    /// All variables of [`ErrorDynamics::dynamics`], in order: errors, reference states,
    /// reference inputs, inputs, disturbances, remainders.
    pub fn all_vars(&self) -> Vec<String> {
        let mut v = self.error_vars.clone();
        v.extend(self.ref_state_vars.iter().cloned());
        v.extend(self.ref_input_vars.iter().cloned());
        v.extend(self.input_vars.iter().cloned());
        v.extend(self.disturbance_vars.iter().cloned());
        v.extend(self.remainders.iter().map(|w| w.name.clone()));
        v
    }

    /// Remainder variable names.
    pub fn remainder_vars(&self) -> Vec<String> {
        self.remainders.iter().map(|w| w.name.clone()).collect()
    }

    /// The remainder box `W` as a [`NamedBox`].
    pub fn remainder_box(&self) -> NamedBox {
        let mut b = NamedBox::new();
        for w in &self.remainders {
            b.set(&w.name, w.bounds);
        }
        b
    }

    /// The values of the remainder variables that make `F` exact at a point: for a Taylor
    /// remainder `w = f(argument) − polynomial` (evaluated with the earlier `w`s), for
    /// heading terms the exact heading-dependent part of the equation. Compare with
    /// [`Remainder::bounds`] to check soundness along a trajectory.
    pub fn implied_remainders(
        &self,
        system: &System,
        e: &[f64],
        x_r: &[f64],
        u_r: &[f64],
        u: &[f64],
        d: &[f64],
    ) -> Result<Vec<f64>> {
        let mut point: Vec<(String, f64)> = Vec::new();
        for (names, vals) in [
            (&self.error_vars, e),
            (&self.ref_state_vars, x_r),
            (&self.ref_input_vars, u_r),
            (&self.input_vars, u),
            (&self.disturbance_vars, d),
        ] {
            point.extend(names.iter().cloned().zip(vals.iter().copied()));
        }
        let n = system.n_states();
        let mut x = vec![0.0; n];
        system.state_from_error(e, x_r, &mut x);
        let mut edot = vec![0.0; n];
        system.error_derivative(&x, x_r, u, d, u_r, &mut edot);
        let mut out = Vec::with_capacity(self.remainders.len());
        for w in &self.remainders {
            let named: Vec<(&str, f64)> = point.iter().map(|(n, v)| (n.as_str(), *v)).collect();
            let val = match &w.source {
                RemainderSource::Taylor { function, argument, polynomial } => {
                    let a = argument.eval_named(&named)?;
                    let f = if function == "sin" { a.sin() } else { a.cos() };
                    f - polynomial.eval_named(&named)?
                }
                RemainderSource::HeadingTerms { equation, .. } => {
                    let mut zeroed = named.clone();
                    zeroed.push((w.name.as_str(), 0.0));
                    edot[*equation] - self.dynamics[*equation].eval_named(&zeroed)?
                }
            };
            point.push((w.name.clone(), val));
            out.push(val);
        }
        Ok(out)
    }

    /// `F_i` evaluated at a named point (every variable that occurs needs a value).
    pub fn eval(&self, i: usize, point: &[(&str, f64)]) -> Result<f64> {
        self.dynamics[i].eval_named(point)
    }

    /// The JSON form `{"error_vars": [...], "dynamics": [polynomial JSON ...],
    /// "remainders": [{"name": ..., "bounds": [lo, hi], ...}, ...], ...}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("error dynamics serialise")
    }
}

impl fmt::Display for ErrorDynamics {
    /// The equations and each remainder's bounds and meaning.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "error dynamics of `{}` ({} error map, Taylor degree {})",
            self.system,
            self.error_map.as_str(),
            self.taylor_degree
        )?;
        let dom: Vec<String> = self.domain.iter().map(|(n, i)| format!("{n} ∈ [{}, {}]", i.lo, i.hi)).collect();
        writeln!(f, "domain: {}", dom.join(", "))?;
        for (v, p) in self.error_vars.iter().zip(&self.dynamics) {
            let p = p.prune(1e-14);
            match f.precision() {
                Some(k) => writeln!(f, "  d/dt {v} = {p:.k$}")?,
                None => writeln!(f, "  d/dt {v} = {p}")?,
            }
        }
        if self.remainders.is_empty() {
            writeln!(f, "no remainders (the error dynamics are polynomial)")?;
        } else {
            writeln!(f, "remainders:")?;
            for w in &self.remainders {
                writeln!(f, "  {} ∈ [{:.6e}, {:.6e}]  {}", w.name, w.bounds.lo, w.bounds.hi, w.description)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;
