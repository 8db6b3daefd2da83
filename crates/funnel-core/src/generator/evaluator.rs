//! The compiled generator: closed-form, allocation-free evaluation of `V̂` and `K̂`, and the
//! funnel's projections (ellipsoids) for the planners.

use super::{outer_quadratic, FunnelGenerator, MAX_EVAL_VARS};
use crate::error::{CoreError, Result};
use crate::polynomial::{CompiledPolynomial, Polynomial};
use crate::spec::ErrorMapKind;
use crate::system::System;
use nalgebra::{DMatrix, DVector};

/// An ellipsoid `{ y : (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1 }` with centre `c` and shape matrix `Σ ≻ 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Ellipsoid {
    /// The centre `c`.
    pub center: DVector<f64>,
    /// The shape matrix `Σ` (its eigenvalues are the squared semi-axes).
    pub shape: DMatrix<f64>,
}

impl Ellipsoid {
    /// The semi-axis lengths, `√eig(Σ)`, in ascending order.
    pub fn semi_axes(&self) -> Vec<f64> {
        let mut ev: Vec<f64> = self.shape.clone().symmetric_eigenvalues().iter().map(|l| l.max(0.0).sqrt()).collect();
        ev.sort_by(f64::total_cmp);
        ev
    }

    /// True if `y` lies in the ellipsoid.
    pub fn contains(&self, y: &[f64]) -> bool {
        let d = DVector::from_column_slice(y) - &self.center;
        match self.shape.clone().cholesky() {
            Some(ch) => d.dot(&ch.solve(&d)) <= 1.0,
            None => false,
        }
    }
}

/// The compiled generator: `V̂`, `K̂` and the quadratic-in-`e` structure of `V̂` for projections.
///
/// Points are passed as separate slices `t`, `e`, `x_r`, `u_r` in the generator's variable
/// orders; evaluation copies them into a fixed-size stack buffer, so it never allocates.
#[derive(Clone, Debug)]
pub struct FunnelEvaluator {
    v: CompiledPolynomial,
    k: Vec<CompiledPolynomial>,
    beta: f64,
    n_e: usize,
    n_xr: usize,
    n_ur: usize,
    /// `V̂ = Σ_m m(e)·c_m(t, x_r)` split by monomials `m` of degree ≤ 2 in `e`, when `V̂` is at
    /// most quadratic in `e`; `None` otherwise.
    quadratic: Option<Vec<(Vec<u32>, CompiledPolynomial)>>,
    /// `V̂` itself as `Σ q_ij e_i e_j + Σ b_i e_i + c` with constant coefficients, when it
    /// depends on the errors alone (no `t`, no `x_r`): evaluated in straight loops, without
    /// the general compiled form (a batch of a million pendulum levels from Python).
    pub(super) fixed: Option<FixedQuadratic>,
    /// For a `V̂` of degree 3 or 4 in `e`: the generator, and its outer ellipse `P_lo`
    /// ([`outer_quadratic`]) once a projection has asked for it (the proof runs once).
    outer: Option<std::sync::Arc<OuterEllipse>>,
}

/// The outer ellipse of a quartic generator's funnel, computed on first use.
#[derive(Debug)]
struct OuterEllipse {
    generator: FunnelGenerator,
    p: std::sync::OnceLock<std::result::Result<DMatrix<f64>, String>>,
}

impl OuterEllipse {
    fn matrix(&self) -> Result<DMatrix<f64>> {
        self.p
            .get_or_init(|| match outer_quadratic(&self.generator) {
                Ok(Some(p)) => Ok(p),
                Ok(None) => Err("V̂ has no outer ellipse".to_string()),
                Err(e) => Err(e.to_string()),
            })
            .clone()
            .map_err(CoreError::Generator)
    }
}

/// A quadratic form with constant coefficients: `Σ q_ij e_i e_j + Σ b_i e_i + c`.
#[derive(Clone, Debug)]
pub(super) struct FixedQuadratic {
    quadratic: Vec<(usize, usize, f64)>,
    linear: Vec<(usize, f64)>,
    constant: f64,
}

impl FixedQuadratic {
    /// The form of `parts` (monomials of degree ≤ 2 in `e` with their coefficients), or `None`
    /// when a coefficient is not a constant.
    fn new(parts: &[(Vec<u32>, Polynomial)]) -> Option<Self> {
        let mut f = FixedQuadratic { quadratic: Vec::new(), linear: Vec::new(), constant: 0.0 };
        for (m, c) in parts {
            if c.degree() > 0 {
                return None;
            }
            let c = c.constant_term();
            let idx: Vec<usize> = m.iter().enumerate().flat_map(|(i, &k)| std::iter::repeat_n(i, k as usize)).collect();
            match idx.as_slice() {
                [] => f.constant += c,
                [i] => f.linear.push((*i, c)),
                [i, j] => f.quadratic.push((*i, *j, c)),
                _ => return None,
            }
        }
        Some(f)
    }

    #[inline]
    fn eval(&self, e: &[f64]) -> f64 {
        let q: f64 = self.quadratic.iter().map(|&(i, j, c)| c * e[i] * e[j]).sum();
        let b: f64 = self.linear.iter().map(|&(i, c)| c * e[i]).sum();
        q + b + self.constant
    }
}

impl FunnelEvaluator {
    pub(super) fn new(g: &FunnelGenerator) -> Result<Self> {
        let v_vars = g.v_vars();
        let k_vars = g.k_vars();
        let v = CompiledPolynomial::new(&g.v, &v_vars)?;
        let k = g.k.iter().map(|p| CompiledPolynomial::new(p, &k_vars)).collect::<Result<_>>()?;
        let quadratic_in_e = g.v.degree_in_set(&g.error_vars.iter().map(String::as_str).collect::<Vec<_>>()) <= 2;
        let outer = (!quadratic_in_e)
            .then(|| std::sync::Arc::new(OuterEllipse { generator: g.clone(), p: std::sync::OnceLock::new() }));
        let (quadratic, fixed) = if quadratic_in_e {
            let parts = g.v.coefficients_in(&g.error_vars);
            let fixed = FixedQuadratic::new(&parts);
            let compiled = parts
                .into_iter()
                .map(|(m, c)| Ok((m, CompiledPolynomial::new(&c, &v_vars)?)))
                .collect::<Result<_>>()?;
            (Some(compiled), fixed)
        } else {
            (None, None)
        };
        Ok(Self {
            v,
            k,
            beta: g.beta,
            n_e: g.error_vars.len(),
            n_xr: g.ref_state_vars.len(),
            n_ur: g.ref_input_vars.len(),
            quadratic,
            fixed,
            outer,
        })
    }

    /// True when `V̂ = eᵀP(t, x_r)e` is a quadratic form in `e` — every term of degree exactly 2
    /// in the errors, with coefficients that may depend on `t` and `x_r` (a time-varying
    /// generator's `P(t)`): at each `(t, x_r)` its sublevel sets `{V̂ ≤ ℓβ}` are the funnel
    /// scaled by `√ℓ` about `e = 0`.
    pub fn is_quadratic_form(&self) -> bool {
        match &self.fixed {
            Some(f) => f.linear.iter().all(|&(_, c)| c == 0.0) && f.constant == 0.0,
            None => self.quadratic.as_ref().is_some_and(|parts| parts.iter().all(|(m, _)| m.iter().sum::<u32>() == 2)),
        }
    }

    /// True when [`Self::project`] is the exact projection of the funnel (`V̂` at most quadratic
    /// in `e`); false for a quartic `V̂`, whose projection is an outer ellipse.
    pub fn projection_is_exact(&self) -> bool {
        self.quadratic.is_some()
    }

    /// The level `β`.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// Number of error variables.
    pub fn num_errors(&self) -> usize {
        self.n_e
    }

    /// Number of inputs.
    pub fn num_inputs(&self) -> usize {
        self.k.len()
    }

    fn pack(&self, t: f64, e: &[f64], xr: &[f64], ur: &[f64], buf: &mut [f64; MAX_EVAL_VARS]) -> Result<usize> {
        if e.len() != self.n_e || xr.len() != self.n_xr || ur.len() > self.n_ur {
            return Err(CoreError::Generator(format!(
                "point has {} errors, {} reference states, {} reference inputs; the generator has {}, {}, {}",
                e.len(),
                xr.len(),
                ur.len(),
                self.n_e,
                self.n_xr,
                self.n_ur
            )));
        }
        buf[0] = t;
        let mut n = 1;
        for &x in e.iter().chain(xr).chain(ur) {
            buf[n] = x;
            n += 1;
        }
        Ok(n)
    }

    /// `V̂(t, e, x_r)`.
    pub fn value(&self, t: f64, e: &[f64], xr: &[f64]) -> Result<f64> {
        if let (Some(f), true) = (&self.fixed, e.len() == self.n_e && xr.len() == self.n_xr) {
            return Ok(f.eval(e));
        }
        let mut buf = [0.0; MAX_EVAL_VARS];
        let n = self.pack(t, e, xr, &[], &mut buf)?;
        Ok(self.v.eval(&buf[..n]))
    }

    /// True if the error `e` lies in the funnel at `(t, x_r)`: `V̂(t, e, x_r) ≤ β`.
    pub fn contains_error(&self, t: f64, e: &[f64], xr: &[f64]) -> Result<bool> {
        Ok(self.value(t, e, xr)? <= self.beta)
    }

    /// `u = K̂(t, e, x_r, u_r)` written into `u` (one entry per input).
    pub fn feedback(&self, t: f64, e: &[f64], xr: &[f64], ur: &[f64], u: &mut [f64]) -> Result<()> {
        if ur.len() != self.n_ur || u.len() != self.k.len() {
            return Err(CoreError::Generator(format!(
                "feedback needs {} reference inputs and room for {} inputs, got {} and {}",
                self.n_ur,
                self.k.len(),
                ur.len(),
                u.len()
            )));
        }
        let mut buf = [0.0; MAX_EVAL_VARS];
        let n = self.pack(t, e, xr, ur, &mut buf)?;
        for (ui, k) in u.iter_mut().zip(&self.k) {
            *ui = k.eval(&buf[..n]);
        }
        Ok(())
    }

    /// True if the true state `x` lies in the funnel around `x_r` at time `t`:
    /// `V̂(t, φ(x, x_r), x_r) ≤ β` with the system's error map `φ`.
    pub fn contains_state(&self, system: &System, t: f64, x: &[f64], xr: &[f64]) -> Result<bool> {
        let n = system.n_states();
        if x.len() != n || xr.len() != n || n != self.n_e || n > MAX_EVAL_VARS {
            return Err(CoreError::Generator(format!(
                "state has {} entries and reference {}; the system has {n} states and the generator {} errors",
                x.len(),
                xr.len(),
                self.n_e
            )));
        }
        let mut e = [0.0; MAX_EVAL_VARS];
        system.error(x, xr, &mut e[..n]);
        self.contains_error(t, &e[..n], xr)
    }

    /// The funnel's cross-section on the state coordinates `states` in world coordinates, as
    /// an outer ellipsoid: the set of `(x_i)_{i ∈ states}` of the states in the funnel.
    ///
    /// For `difference` errors this is [`FunnelEvaluator::project`] on the same indices,
    /// centred at the reference. For `planar_vehicle` the position errors live in the
    /// reference frame, `Δp = R (e_along, e_cross)` with `R = [t n]` the frame's axes at the
    /// reference heading ([`crate::frame`]; `R = [[sin θ_r, cos θ_r], [cos θ_r, −sin θ_r]]` in
    /// the paper's convention), so the world ellipse has centre `p_r + R c` and shape `R Σ Rᵀ`
    /// (only `states` = the frame's plane, the position, is supported).
    pub fn world_ellipse(&self, system: &System, t: f64, xr: &[f64], states: &[usize]) -> Result<Ellipsoid> {
        if xr.len() != system.n_states() {
            return Err(CoreError::Generator(format!(
                "reference has {} entries, the system {} states",
                xr.len(),
                system.n_states()
            )));
        }
        match system.error_map {
            ErrorMapKind::Difference => {
                let el = self.project(t, xr, states)?;
                let offset = DVector::from_iterator(states.len(), states.iter().map(|&i| xr[i]));
                Ok(Ellipsoid { center: &el.center + offset, shape: el.shape })
            }
            ErrorMapKind::PlanarVehicle => {
                let frame = system.frame().expect("a planar_vehicle system has a frame");
                let plane = frame.plane();
                if states != plane {
                    return Err(CoreError::Generator(format!(
                        "for planar_vehicle errors the world cross-section is only defined on the position, states {plane:?}"
                    )));
                }
                // The position errors are e_along, e_cross: errors 0 and 1.
                let el = self.project(t, xr, &[0, 1])?;
                let h = frame.heading.expect("a planar_vehicle frame has a heading");
                let (t, n) = h.convention.axes(xr[h.state]);
                // Δp = e_along t + e_cross n: the columns of R are t and n.
                let m = DMatrix::from_row_slice(2, 2, &[t[0], n[0], t[1], n[1]]);
                let center = DVector::from_column_slice(&[xr[plane[0]], xr[plane[1]]]) + &m * &el.center;
                let shape = &m * &el.shape * m.transpose();
                Ok(Ellipsoid { center, shape })
            }
        }
    }

    /// The funnel's cross-section `{e : V̂(t, e, x_r) ≤ β}` projected onto the error
    /// coordinates `coords` (indices into the error variables), as an outer ellipsoid.
    ///
    /// For `V̂ = eᵀPe + bᵀe + c` (quadratic in `e` at fixed `t, x_r`) with `P ≻ 0` the
    /// cross-section is the ellipsoid centred at `e₀ = −½P⁻¹b` with shape `Σ = ρP⁻¹`,
    /// `ρ = β − c + ¼bᵀP⁻¹b`; its projection onto coordinates `I` is exactly the ellipsoid with
    /// centre `e₀[I]` and shape `Σ[I, I]`. For a `V̂` of degree 3 or 4 in `e` it is the same
    /// projection of the proved outer ellipse `{eᵀP_lo e ≤ β}` ([`outer_quadratic`]; computed
    /// on the first call), a sound but not exact bound. Fails if `P` is not positive definite,
    /// the cross-section is empty (`ρ ≤ 0`), or a quartic `V̂`'s outer ellipse is not proved.
    pub fn project(&self, t: f64, xr: &[f64], coords: &[usize]) -> Result<Ellipsoid> {
        if let Some(&i) = coords.iter().find(|&&i| i >= self.n_e) {
            return Err(CoreError::Generator(format!("coordinate {i} is not an error index (< {})", self.n_e)));
        }
        let Some(parts) = self.quadratic.as_ref() else {
            let outer = self.outer.as_ref().expect("a V̂ of degree > 2 in e has an outer ellipse");
            let p = outer.matrix()?;
            return self.ellipse_of(t, xr, p, DVector::zeros(self.n_e), 0.0, coords);
        };
        let mut buf = [0.0; MAX_EVAL_VARS];
        let zeros = [0.0; MAX_EVAL_VARS];
        let n = self.pack(t, &zeros[..self.n_e], xr, &[], &mut buf)?;
        let ne = self.n_e;
        let mut p = DMatrix::<f64>::zeros(ne, ne);
        let mut b = DVector::<f64>::zeros(ne);
        let mut c = 0.0;
        for (m, coef) in parts {
            let val = coef.eval(&buf[..n]);
            let nz: Vec<usize> = (0..ne).filter(|&i| m[i] > 0).collect();
            match (nz.as_slice(), m.iter().sum::<u32>()) {
                ([], _) => c += val,
                ([i], 1) => b[*i] += val,
                ([i], 2) => p[(*i, *i)] += val,
                ([i, j], 2) => {
                    p[(*i, *j)] += 0.5 * val;
                    p[(*j, *i)] += 0.5 * val;
                }
                _ => unreachable!("degree ≤ 2 in e by construction"),
            }
        }
        self.ellipse_of(t, xr, p, b, c, coords)
    }

    /// The projection onto `coords` of `{e : eᵀPe + bᵀe + c ≤ β}` (see [`Self::project`]).
    fn ellipse_of(
        &self,
        t: f64,
        xr: &[f64],
        p: DMatrix<f64>,
        b: DVector<f64>,
        c: f64,
        coords: &[usize],
    ) -> Result<Ellipsoid> {
        let ch = p.clone().cholesky().ok_or_else(|| {
            CoreError::Generator(format!("V's quadratic part is not positive definite at t = {t}, x_r = {xr:?}"))
        })?;
        let pinv = ch.inverse();
        let pinv_b = &pinv * &b;
        let e0 = -0.5 * &pinv_b;
        let rho = self.beta - c + 0.25 * b.dot(&pinv_b);
        if rho <= 0.0 {
            return Err(CoreError::Generator(format!("the funnel is empty at t = {t}, x_r = {xr:?}")));
        }
        let k = coords.len();
        let center = DVector::from_iterator(k, coords.iter().map(|&i| e0[i]));
        let shape = DMatrix::from_fn(k, k, |a, bb| rho * pinv[(coords[a], coords[bb])]);
        Ok(Ellipsoid { center, shape })
    }
}
