//! The SOS program builder: decision variables, parameters, free and SOS polynomials, and
//! constraints, in the style of SumOfSquares.jl / JuMP.
//!
//! ```text
//! minimise / maximise  cᵀx
//! subject to           p_k(z; x, θ) is SOS                     (add_sos)
//!                      p_k(z; x, θ) − Σ_i μ_ki(z) g_i(z; θ) SOS, μ_ki SOS   (add_sos_on_set / _on_box)
//!                      p(z; x, θ) = q(z; x, θ) coefficient-wise              (add_equal)
//!                      e(x, θ) ≥ 0,  e(x, θ) = 0                            (add_nonneg, add_scalar_equal)
//! ```
//!
//! `x` are decision variables ([`Var`]), `θ` parameters ([`Param`], fixed numbers that can be
//! changed between solves), `z` the polynomials' named indeterminates. Every SOS constraint
//! `p = mᵀQm, Q ⪰ 0` gets its own Gram matrix `Q` over a Newton-polytope basis `m`
//! ([`crate::basis`]), computed when the constraint is added: the structure of the program is
//! fixed at build time, so [`SosSolver`](crate::SosSolver) can re-solve it for new parameter
//! values by recomputing numbers only.

use crate::basis::{full_basis, newton_basis_with_stats, BasisStats};
use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Param, Var};
use crate::poly::AffinePolynomial;
use funnel_core::{Monomial, NamedBox, Polynomial};
use num_traits::{One, Signed, Zero};

/// What a decision variable is.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum VarKind {
    Scalar,
    Coefficient,
    Gram(usize),
}

#[derive(Clone, Debug)]
pub(crate) struct VarInfo {
    pub name: String,
    pub kind: VarKind,
}

#[derive(Clone, Debug)]
pub(crate) struct ParamInfo {
    pub name: String,
    pub value: f64,
}

/// Where a Gram matrix comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GramOrigin {
    /// The Gram matrix of an SOS polynomial created by `new_sos_polynomial` (a multiplier).
    Multiplier,
    /// The Gram matrix of the SOS constraint with this index.
    Constraint(usize),
}

/// Which Gram matrices a Gram margin ([`SosProgram::set_gram_margin`]) lifts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MarginScope {
    /// The SOS constraints' Grams only.
    Constraints,
    /// Every Gram, the SOS multipliers' included: no block of the certificate on the PSD
    /// boundary (a robust certificate). It can cost accuracy where the multipliers have to grow
    /// to carry the margin (measured on a pendulum shell: the coefficient residual rose past
    /// `λ_min`).
    All,
}

impl MarginScope {
    /// Whether the margin lifts a Gram of this origin.
    pub fn lifts(self, origin: GramOrigin) -> bool {
        self == MarginScope::All || matches!(origin, GramOrigin::Constraint(_))
    }
}

/// The position of `Q_ij` (`i ≤ j`; either triangle) in the column-wise upper triangle of a
/// symmetric matrix, `j(j+1)/2 + i` — Clarabel's svec order, and the order of a Gram block's
/// decision variables. The one place that formula is written.
pub(crate) fn upper_index(i: usize, j: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    j * (j + 1) / 2 + i
}

/// A Gram matrix block: `Q` (symmetric, order `n = basis.len()`) with its upper triangle
/// `Q_ij, i ≤ j` stored as the decision variables `first + j(j+1)/2 + i` (column-wise, the
/// order of Clarabel's svec).
///
/// With a [`FaceBasis`] (facial reduction, [`crate::facial`]) the Gram is `Q′` over the
/// polynomial basis `b = Wᵀm` (`m = basis`, the monomials), of order `n′ = W.cols`: the
/// polynomial is `bᵀQ′b = mᵀ(WQ′Wᵀ)m`.
#[derive(Clone, Debug)]
pub(crate) struct Gram {
    pub name: String,
    pub vars: Vec<String>,
    pub basis: Vec<Monomial>,
    pub first: u32,
    pub origin: GramOrigin,
    /// `None`: the monomial basis. `Some`: a reduced polynomial basis.
    pub face: Option<std::sync::Arc<FaceBasis>>,
}

/// A polynomial Gram basis `b_k = Σ_a W_ak m_a` with an exact rational `W` (`n × n′`, rank
/// `n′`), found by facial reduction: every Gram `Q ⪰ 0` of the constraint has its range in
/// `range(W)`, so `Q = WQ′Wᵀ`.
///
/// The reduced Gram keeps its variable slots: `Q′` uses the first `n′(n′+1)/2` of the
/// `slots = n(n+1)/2` variables of the monomial Gram, and the rest are fixed to zero by the
/// compiled program (one zero row each), so that no other variable changes its index.
#[derive(Clone, Debug)]
pub(crate) struct FaceBasis {
    /// `W` row-major, `W[a][k]` (row `a`: monomial `m_a`; column `k`: polynomial `b_k`).
    pub w: Vec<Vec<crate::rational::Rat>>,
    /// Per upper-triangle entry `t = j(j+1)/2 + i` of `Q′`, the polynomial `w_ij·b_i b_j`
    /// (`w = 1` on the diagonal, `2` off it), exactly.
    pub products: Vec<Vec<(Vec<u32>, crate::rational::Rat)>>,
    /// The same, each coefficient rounded to the nearest `f64` (what the solver sees).
    pub products_f64: Vec<Vec<(Vec<u32>, f64)>>,
    /// The number of variable slots of the Gram (those of its original monomial Gram).
    pub slots: usize,
}

impl FaceBasis {
    /// `n′`, the number of basis polynomials.
    pub(crate) fn order(&self) -> usize {
        self.w.first().map_or(0, Vec::len)
    }
}

impl Gram {
    pub(crate) fn order(&self) -> usize {
        match &self.face {
            None => self.basis.len(),
            Some(f) => f.order(),
        }
    }
    /// The variables of the monomial Gram's slots that a reduced Gram does not use (empty
    /// without a face).
    pub(crate) fn unused_slots(&self) -> std::ops::Range<u32> {
        match &self.face {
            None => self.first..self.first,
            Some(f) => {
                let n = f.order();
                self.first + (n * (n + 1) / 2) as u32..self.first + f.slots as u32
            }
        }
    }
    /// Decision variable of `Q_ij` (either triangle).
    pub(crate) fn var(&self, i: usize, j: usize) -> u32 {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.first + upper_index(i, j) as u32
    }
    /// `mᵀQm` as an affine polynomial: `Σ_i Q_ii m_i² + Σ_{i<j} 2 Q_ij m_i m_j`.
    pub(crate) fn quadratic_form(&self) -> AffinePolynomial {
        let n = self.order();
        let mut terms = Vec::with_capacity(n * (n + 1) / 2);
        for j in 0..n {
            for i in 0..=j {
                let w = if i == j { 1.0 } else { 2.0 };
                terms.push((
                    self.basis[i].mul(&self.basis[j]).into_exponents(),
                    AffineExpr::from(Var(self.var(i, j))) * w,
                ));
            }
        }
        AffinePolynomial::from_terms(self.vars.clone(), terms).expect("gram vars are unique")
    }
}

#[derive(Clone, Debug)]
pub(crate) struct SosData {
    pub name: String,
    /// Over exactly the Gram's variables.
    pub poly: AffinePolynomial,
    /// The Gram blocks (`p = Σ_b m_bᵀQ_b m_b`, i.e. one block-diagonal Gram matrix); empty
    /// for an empty basis.
    pub grams: Vec<usize>,
    pub stats: BasisStats,
}

#[derive(Clone, Debug)]
pub(crate) struct EqData {
    pub name: String,
    pub diff: AffinePolynomial,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ScalarKind {
    Zero,
    Nonneg,
}

#[derive(Clone, Debug)]
pub(crate) struct ScalarData {
    pub name: String,
    pub expr: AffineExpr,
    pub kind: ScalarKind,
}

/// Direction of the objective.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// Minimise the objective.
    Minimize,
    /// Maximise the objective.
    Maximize,
}

/// Handle of an SOS constraint (index into the program's SOS constraints).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SosConstraint(pub(crate) usize);

/// Handle of a coefficient-wise polynomial equality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EqualityConstraint(pub(crate) usize);

/// Handle of a scalar constraint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ScalarConstraint(pub(crate) usize);

/// An SOS polynomial `σ(z) = m(z)ᵀ Q m(z)`, `Q ⪰ 0`, with its own Gram matrix — the S-procedure
/// multiplier. Use [`SosPolynomial::polynomial`] in expressions.
#[derive(Clone, Debug)]
pub struct SosPolynomial {
    poly: AffinePolynomial,
    pub(crate) gram: usize,
    first: u32,
    order: usize,
}

impl SosPolynomial {
    /// `mᵀQm` with the Gram entries as decision variables.
    pub fn polynomial(&self) -> &AffinePolynomial {
        &self.poly
    }

    /// Order `N` of the Gram matrix (the basis size).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The decision variable of the Gram entry `Q_ij` (`Q_ji` is the same variable); `None`
    /// out of range.
    pub fn entry(&self, i: usize, j: usize) -> Option<Var> {
        if i >= self.order || j >= self.order {
            return None;
        }
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        Some(Var(self.first + upper_index(i, j) as u32))
    }
}

/// The result of [`SosProgram::add_sos_on_set`] / [`SosProgram::add_sos_on_box`]: the main SOS
/// constraint `p − Σ μ_i g_i` and the multipliers `μ_i` (one per `g_i`).
#[derive(Clone, Debug)]
pub struct SosOnSet {
    /// The constraint `p − Σ μ_i g_i` SOS.
    pub constraint: SosConstraint,
    /// The SOS multipliers, in the order of the `g_i`.
    pub multipliers: Vec<SosPolynomial>,
}

/// A polynomial whose coefficients are parameters: a *fixed* polynomial (e.g. `V̂` in the
/// controller step of bilinear alternation) whose coefficients can be replaced between solves
/// without rebuilding the program. Its support is fixed when it is created.
#[derive(Clone, Debug)]
pub struct ParameterPolynomial {
    vars: Vec<String>,
    terms: Vec<(Monomial, Param)>,
}

impl ParameterPolynomial {
    /// `Σ θ_α z^α` as an affine polynomial (no decision variables).
    pub fn polynomial(&self) -> AffinePolynomial {
        AffinePolynomial::from_terms(
            self.vars.clone(),
            self.terms.iter().map(|(m, p)| (m.exponents().to_vec(), AffineExpr::from(*p))),
        )
        .expect("unique vars")
    }

    /// The variables.
    pub fn vars(&self) -> &[String] {
        &self.vars
    }

    /// The monomials and their parameters.
    pub fn terms(&self) -> &[(Monomial, Param)] {
        &self.terms
    }

    /// The parameter values that make this polynomial equal to `q` (monomials of the support
    /// that `q` lacks get 0).
    ///
    /// Fails if `q` has a term outside the support or a variable this polynomial lacks.
    pub fn assignment(&self, q: &Polynomial) -> Result<Vec<(Param, f64)>> {
        let q = q.with_vars(&self.vars)?;
        let mut out: Vec<(Param, f64)> = self.terms.iter().map(|(_, p)| (*p, 0.0)).collect();
        for (m, c) in q.terms() {
            match self.terms.iter().position(|(mm, _)| mm == m) {
                Some(k) => out[k].1 = c,
                None => {
                    return Err(SosError::Malformed(format!(
                        "term {c}*{} is outside the support of the parameter polynomial; create \
                         it with a larger degree or support",
                        m.display(&self.vars)
                    )))
                }
            }
        }
        Ok(out)
    }
}

/// An SOS program under construction (the problem data). Solve it with
/// [`SosProgram::solve`] or, to re-solve with changed parameters, through a
/// [`SosSolver`](crate::SosSolver).
#[derive(Clone, Debug, Default)]
pub struct SosProgram {
    vars: Vec<VarInfo>,
    params: Vec<ParamInfo>,
    grams: Vec<Gram>,
    sos: Vec<SosData>,
    equalities: Vec<EqData>,
    scalars: Vec<ScalarData>,
    objective: Option<(Sense, AffineExpr)>,
    gram_margin: Option<(Var, MarginScope)>,
}

/// The program's representation as the compiler ([`crate::sdp`]), the solution and the
/// certificate check read it: the records of the decision variables, parameters, Gram blocks
/// and constraints, in index order. Only the builder methods above write them (and
/// `SosProgram::set_face`, facial reduction's re-basing of one Gram).
impl SosProgram {
    /// The name and order of every Gram block, in index order: what a caller bounds before it
    /// compiles the program (the compiled SDP's dense blocks grow with the order's fourth power).
    pub fn gram_orders(&self) -> Vec<(&str, usize)> {
        self.grams.iter().map(|g| (g.name.as_str(), g.basis.len())).collect()
    }
    /// Every decision variable, by index.
    pub(crate) fn var_records(&self) -> &[VarInfo] {
        &self.vars
    }
    /// Every Gram block, by index.
    pub(crate) fn grams(&self) -> &[Gram] {
        &self.grams
    }
    /// Gram block `g`.
    pub(crate) fn gram(&self, g: usize) -> &Gram {
        &self.grams[g]
    }
    /// Every SOS constraint, by index ([`SosConstraint`]).
    pub(crate) fn sos_records(&self) -> &[SosData] {
        &self.sos
    }
    /// Every polynomial equality.
    pub(crate) fn equality_records(&self) -> &[EqData] {
        &self.equalities
    }
    /// Every scalar constraint.
    pub(crate) fn scalar_records(&self) -> &[ScalarData] {
        &self.scalars
    }
    /// The objective, if one was set.
    pub(crate) fn objective_record(&self) -> Option<&(Sense, AffineExpr)> {
        self.objective.as_ref()
    }
    /// The Gram margin variable and its scope, if one was set.
    pub(crate) fn gram_margin_record(&self) -> Option<(Var, MarginScope)> {
        self.gram_margin
    }
    /// Puts Gram block `g` over the reduced polynomial basis `face` (facial reduction).
    pub(crate) fn set_face(&mut self, g: usize, face: std::sync::Arc<FaceBasis>) {
        self.grams[g].face = Some(face);
    }
}

fn owned(vars: &[&str]) -> Result<Vec<String>> {
    let v: Vec<String> = vars.iter().map(|s| s.to_string()).collect();
    for (i, s) in v.iter().enumerate() {
        if v[..i].contains(s) {
            return Err(funnel_core::CoreError::DuplicateVariable(s.clone()).into());
        }
    }
    Ok(v)
}

impl SosProgram {
    /// An empty program.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of decision variables (scalars, polynomial coefficients and Gram entries).
    pub fn num_variables(&self) -> usize {
        self.vars.len()
    }

    /// Number of parameters.
    pub fn num_parameters(&self) -> usize {
        self.params.len()
    }

    /// Number of SOS constraints.
    pub fn num_sos_constraints(&self) -> usize {
        self.sos.len()
    }

    fn push_var(&mut self, name: String, kind: VarKind) -> Var {
        self.vars.push(VarInfo { name, kind });
        Var((self.vars.len() - 1) as u32)
    }

    /// A new free scalar decision variable.
    pub fn new_variable(&mut self, name: &str) -> Var {
        self.push_var(name.to_string(), VarKind::Scalar)
    }

    /// The name of a decision variable.
    pub fn variable_name(&self, v: Var) -> Option<&str> {
        self.vars.get(v.index()).map(|i| i.name.as_str())
    }

    /// The decision variable with this index (`None` out of range).
    pub fn variable(&self, index: usize) -> Option<Var> {
        (index < self.vars.len()).then_some(Var(index as u32))
    }

    /// The decision variable of entry `Q_ij` of an SOS constraint's Gram matrix.
    pub fn gram_entry(&self, c: SosConstraint, i: usize, j: usize) -> Option<Var> {
        let g = &self.grams[*self.sos.get(c.0)?.grams.first()?];
        (i < g.order() && j < g.order()).then(|| Var(g.var(i, j)))
    }

    /// True if `v` is an entry of a Gram matrix (rather than a scalar or a coefficient).
    pub fn is_gram_entry(&self, v: Var) -> bool {
        self.vars.get(v.index()).is_some_and(|i| matches!(i.kind, VarKind::Gram(_)))
    }

    /// The name of a parameter.
    pub fn parameter_name(&self, p: Param) -> Option<&str> {
        self.params.get(p.index()).map(|i| i.name.as_str())
    }

    /// A new parameter (a fixed scalar that can be changed between solves).
    ///
    /// Fails if `value` is not finite.
    pub fn new_parameter(&mut self, name: &str, value: f64) -> Result<Param> {
        check_finite(name, value)?;
        self.params.push(ParamInfo { name: name.to_string(), value });
        Ok(Param((self.params.len() - 1) as u32))
    }

    /// Sets a parameter's value (the value a new [`SosSolver`](crate::SosSolver) starts with).
    pub fn set_parameter(&mut self, p: Param, value: f64) -> Result<()> {
        check_finite("parameter", value)?;
        match self.params.get_mut(p.index()) {
            Some(info) => {
                info.value = value;
                Ok(())
            }
            None => Err(SosError::Malformed(format!("parameter index {} does not belong to this program", p.index()))),
        }
    }

    /// A parameter's current value.
    pub fn parameter_value(&self, p: Param) -> Option<f64> {
        self.params.get(p.index()).map(|i| i.value)
    }

    pub(crate) fn param_values(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.value).collect()
    }

    /// A parameter polynomial `Σ_{|α| ≤ degree} θ_α z^α` over `vars`, all parameters 0; set its
    /// coefficients with [`Self::set_parameter_polynomial`] or
    /// [`SosSolver::set_parameter_polynomial`](crate::SosSolver::set_parameter_polynomial).
    pub fn new_parameter_polynomial(
        &mut self,
        prefix: &str,
        vars: &[&str],
        degree: u32,
    ) -> Result<ParameterPolynomial> {
        let names = owned(vars)?;
        let basis = full_basis(names.len(), 0, degree);
        let mut terms = Vec::with_capacity(basis.len());
        for m in basis {
            let p = self.new_parameter(&format!("{prefix}[{}]", m.display(&names)), 0.0)?;
            terms.push((m, p));
        }
        Ok(ParameterPolynomial { vars: names, terms })
    }

    /// A parameter polynomial with the support and the current coefficients of `q`.
    pub fn new_parameter_polynomial_from(&mut self, prefix: &str, q: &Polynomial) -> Result<ParameterPolynomial> {
        let mut terms = Vec::with_capacity(q.num_terms());
        for (m, c) in q.terms() {
            let p = self.new_parameter(&format!("{prefix}[{}]", m.display(q.vars())), c)?;
            terms.push((m.clone(), p));
        }
        Ok(ParameterPolynomial { vars: q.vars().to_vec(), terms })
    }

    /// Sets the coefficients of a parameter polynomial to those of `q`.
    pub fn set_parameter_polynomial(&mut self, pp: &ParameterPolynomial, q: &Polynomial) -> Result<()> {
        for (p, v) in pp.assignment(q)? {
            self.set_parameter(p, v)?;
        }
        Ok(())
    }

    /// A free polynomial `Σ_{|α| ≤ degree} c_α z^α` in `vars`, each `c_α` a new decision
    /// variable.
    pub fn new_free_polynomial(&mut self, vars: &[&str], degree: u32) -> Result<AffinePolynomial> {
        let names = owned(vars)?;
        let basis = full_basis(names.len(), 0, degree);
        self.free_polynomial(names, &basis)
    }

    /// A free polynomial `Σ_{α ∈ basis} c_α z^α` (exponents aligned with `vars`).
    pub fn new_free_polynomial_with_basis(&mut self, vars: &[&str], basis: &[Monomial]) -> Result<AffinePolynomial> {
        let names = owned(vars)?;
        check_basis(&names, basis)?;
        self.free_polynomial(names, basis)
    }

    fn free_polynomial(&mut self, names: Vec<String>, basis: &[Monomial]) -> Result<AffinePolynomial> {
        let mut terms = Vec::with_capacity(basis.len());
        for m in basis {
            let v = self.push_var(format!("c[{}]", m.display(&names)), VarKind::Coefficient);
            terms.push((m.exponents().to_vec(), AffineExpr::from(v)));
        }
        AffinePolynomial::from_terms(names, terms)
    }

    fn push_gram(&mut self, name: String, vars: Vec<String>, basis: Vec<Monomial>, origin: GramOrigin) -> usize {
        let g = self.grams.len();
        let first = self.vars.len() as u32;
        let n = basis.len();
        for j in 0..n {
            for i in 0..=j {
                self.vars.push(VarInfo { name: format!("{name}.Q[{i},{j}]"), kind: VarKind::Gram(g) });
            }
        }
        self.grams.push(Gram { name, vars, basis, first, origin, face: None });
        g
    }

    /// An SOS polynomial `σ = mᵀQm, Q ⪰ 0` with `m` all monomials of degree `≤ degree/2` in
    /// `vars` (`degree` even).
    pub fn new_sos_polynomial(&mut self, vars: &[&str], degree: u32) -> Result<SosPolynomial> {
        if degree % 2 == 1 {
            return Err(SosError::Malformed(format!(
                "an SOS polynomial has even degree; asked for degree {degree}: use {} or {}",
                degree - 1,
                degree + 1
            )));
        }
        let names = owned(vars)?;
        let basis = full_basis(names.len(), 0, degree / 2);
        self.sos_polynomial(names, basis)
    }

    /// An SOS polynomial `σ = mᵀQm, Q ⪰ 0` with a given basis `m` (exponents aligned with
    /// `vars`).
    pub fn new_sos_polynomial_with_basis(&mut self, vars: &[&str], basis: &[Monomial]) -> Result<SosPolynomial> {
        let names = owned(vars)?;
        check_basis(&names, basis)?;
        self.sos_polynomial(names, basis.to_vec())
    }

    fn sos_polynomial(&mut self, names: Vec<String>, mut basis: Vec<Monomial>) -> Result<SosPolynomial> {
        basis.sort();
        basis.dedup();
        let name = format!("sigma{}", self.grams.len());
        let g = self.push_gram(name, names, basis, GramOrigin::Multiplier);
        let gram = &self.grams[g];
        Ok(SosPolynomial { poly: gram.quadratic_form(), gram: g, first: gram.first, order: gram.order() })
    }

    fn validate_expr(&self, e: &AffineExpr, what: &str) -> Result<()> {
        let (mv, mp) = e.max_indices();
        if let Some(v) = mv {
            if v as usize >= self.vars.len() {
                return Err(SosError::Malformed(format!(
                    "{what} uses decision variable x{v}, which does not belong to this program \
                     (it has {} variables); build every expression from this program's \
                     variables",
                    self.vars.len()
                )));
            }
        }
        if let Some(p) = mp {
            if p as usize >= self.params.len() {
                return Err(SosError::Malformed(format!(
                    "{what} uses parameter θ{p}, which does not belong to this program"
                )));
            }
        }
        if !e.is_finite() {
            return Err(SosError::Malformed(format!("{what} has a NaN or infinite coefficient: {e}")));
        }
        Ok(())
    }

    fn validate_poly(&self, p: &AffinePolynomial, what: &str) -> Result<()> {
        for (m, e) in p.terms() {
            self.validate_expr(e, &format!("coefficient of {} in {what}", display_mono(m, p.vars())))?;
        }
        Ok(())
    }

    /// Adds the constraint `p is SOS` (named `sos<k>`).
    pub fn add_sos(&mut self, p: &AffinePolynomial) -> Result<SosConstraint> {
        let name = format!("sos{}", self.sos.len());
        self.add_sos_named(&name, p)
    }

    /// Adds the constraint `p is SOS`: `p = mᵀQm, Q ⪰ 0` with `m` the Newton-polytope basis of
    /// `p`'s structural support ([`crate::basis::newton_basis`]).
    ///
    /// Fails with [`SosError::Malformed`] if `p` has odd degree or invalid coefficients.
    pub fn add_sos_named(&mut self, name: &str, p: &AffinePolynomial) -> Result<SosConstraint> {
        self.validate_poly(p, &format!("SOS constraint `{name}`"))?;
        let used = p.used_vars();
        let q = p.with_vars(&used)?;
        let deg = q.degree();
        if deg % 2 == 1 {
            let lead: Vec<String> =
                q.terms().filter(|(m, _)| m.degree() == deg).take(3).map(|(m, _)| m.display(&used)).collect();
            return Err(SosError::Malformed(format!(
                "SOS constraint `{name}` has odd degree {deg} (leading terms {}): a sum of \
                 squares has even degree — change the degrees of the free polynomials or \
                 multipliers so that the leading degree is even",
                lead.join(", ")
            )));
        }
        let support: Vec<Monomial> = q.terms().map(|(m, _)| m.clone()).collect();
        let (basis, stats) = newton_basis_with_stats(&support);
        self.push_sos(name, q, used, vec![basis], stats)
    }

    /// Adds `p is SOS` with a user-chosen Gram basis (exponents aligned with `vars`), e.g. one
    /// reduced by symmetry. `p` must only use variables in `vars`.
    pub fn add_sos_with_basis(
        &mut self,
        name: &str,
        p: &AffinePolynomial,
        vars: &[&str],
        basis: &[Monomial],
    ) -> Result<SosConstraint> {
        self.validate_poly(p, &format!("SOS constraint `{name}`"))?;
        let names = owned(vars)?;
        check_basis(&names, basis)?;
        let q = p.with_vars(&names)?;
        let mut b = basis.to_vec();
        b.sort();
        b.dedup();
        let stats = BasisStats { full: b.len(), candidates: b.len(), basis: b.len(), ..Default::default() };
        self.push_sos(name, q, names, vec![b], stats)
    }

    /// Adds `p is SOS` with a block-diagonal Gram matrix: `p = Σ_b m_bᵀ Q_b m_b`, `Q_b ⪰ 0`,
    /// one block per basis in `blocks` (exponents aligned with `vars`). This is the exact
    /// reduction for a polynomial invariant under a sign symmetry `z ↦ Sz` when the blocks are
    /// the parity classes of a Newton basis ([`crate::basis::parity_blocks`]); for any other
    /// choice it is a restriction, so still a valid certificate when it passes. The
    /// certificate check ([`crate::certificate`]) treats the blocks as one block-diagonal Gram
    /// matrix.
    pub fn add_sos_with_blocks(
        &mut self,
        name: &str,
        p: &AffinePolynomial,
        vars: &[&str],
        blocks: &[Vec<Monomial>],
    ) -> Result<SosConstraint> {
        self.validate_poly(p, &format!("SOS constraint `{name}`"))?;
        let names = owned(vars)?;
        let mut bs = Vec::new();
        let mut total = 0;
        for b in blocks {
            check_basis(&names, b)?;
            let mut b = b.clone();
            b.sort();
            b.dedup();
            total += b.len();
            if !b.is_empty() {
                bs.push(b);
            }
        }
        let q = p.with_vars(&names)?;
        let support: Vec<Monomial> = q.terms().map(|(m, _)| m.clone()).collect();
        let (bs, removed) = crate::basis::prune_blocks(&support, &bs);
        let stats = BasisStats {
            full: total,
            candidates: total,
            removed_diagonal: removed,
            basis: total - removed,
            ..Default::default()
        };
        self.push_sos(name, q, names, bs, stats)
    }

    /// An SOS polynomial with a block-diagonal Gram matrix, `σ = Σ_b m_bᵀ Q_b m_b` (one
    /// multiplier Gram per non-empty block).
    pub fn new_sos_polynomial_with_blocks(
        &mut self,
        vars: &[&str],
        blocks: &[Vec<Monomial>],
    ) -> Result<AffinePolynomial> {
        let mut out = AffinePolynomial::zero();
        for b in blocks.iter().filter(|b| !b.is_empty()) {
            let s = self.new_sos_polynomial_with_basis(vars, b)?;
            out = &out + s.polynomial();
        }
        Ok(out)
    }

    fn push_sos(
        &mut self,
        name: &str,
        q: AffinePolynomial,
        vars: Vec<String>,
        blocks: Vec<Vec<Monomial>>,
        stats: BasisStats,
    ) -> Result<SosConstraint> {
        let idx = self.sos.len();
        let nb = blocks.iter().filter(|b| !b.is_empty()).count();
        let mut grams = Vec::new();
        for (k, basis) in blocks.into_iter().filter(|b| !b.is_empty()).enumerate() {
            let gname = if nb > 1 { format!("{name}[{k}]") } else { name.to_string() };
            grams.push(self.push_gram(gname, vars.clone(), basis, GramOrigin::Constraint(idx)));
        }
        self.sos.push(SosData { name: name.to_string(), poly: q, grams, stats });
        Ok(SosConstraint(idx))
    }

    /// Adds `p ≥ 0 on {z : g_i(z) ≥ 0 ∀i}` by the S-procedure:
    ///
    /// ```text
    /// p − Σ_i μ_i g_i  is SOS,   μ_i SOS of degree `multiplier_degree`
    /// ```
    ///
    /// in all variables of `p` and the `g_i`. The `g_i` must be fixed (they may depend on
    /// parameters, e.g. a box scaled by `p` in a bisection).
    pub fn add_sos_on_set(
        &mut self,
        p: &AffinePolynomial,
        g: &[AffinePolynomial],
        multiplier_degree: u32,
    ) -> Result<SosOnSet> {
        let name = format!("sos{}", self.sos.len());
        self.add_sos_on_set_named(&name, p, g, multiplier_degree)
    }

    /// [`Self::add_sos_on_set`] with a name for reports.
    pub fn add_sos_on_set_named(
        &mut self,
        name: &str,
        p: &AffinePolynomial,
        g: &[AffinePolynomial],
        multiplier_degree: u32,
    ) -> Result<SosOnSet> {
        if multiplier_degree % 2 == 1 {
            return Err(SosError::Malformed(format!(
                "S-procedure multipliers are SOS and have even degree; `{name}` asked for \
                 degree {multiplier_degree}"
            )));
        }
        let mut vars = p.used_vars();
        for (k, gi) in g.iter().enumerate() {
            if gi.has_decision_vars() {
                return Err(SosError::Malformed(format!(
                    "set constraint g[{k}] of `{name}` contains decision variables: the \
                     S-procedure term μ·g would be bilinear; make g fixed (parameters are fine)"
                )));
            }
            self.validate_poly(gi, &format!("g[{k}] of `{name}`"))?;
            for v in gi.used_vars() {
                if !vars.contains(&v) {
                    vars.push(v);
                }
            }
        }
        let var_refs: Vec<&str> = vars.iter().map(String::as_str).collect();
        let mut rest = p.clone();
        let mut multipliers = Vec::with_capacity(g.len());
        for gi in g {
            let mu = self.new_sos_polynomial(&var_refs, multiplier_degree)?;
            let gi_name = format!("{name}.mult{}", multipliers.len());
            self.grams[mu.gram].name = gi_name;
            rest = &rest - &mu.polynomial().try_mul(gi)?;
            multipliers.push(mu);
        }
        let constraint = self.add_sos_named(name, &rest)?;
        Ok(SosOnSet { constraint, multipliers })
    }

    /// Adds `p ≥ 0` on a box by the S-procedure with one SOS multiplier per
    /// `(z_i − lo_i)(hi_i − z_i) ≥ 0` ([`Self::add_sos_on_set`]).
    pub fn add_sos_on_box(&mut self, p: &AffinePolynomial, bx: &NamedBox, multiplier_degree: u32) -> Result<SosOnSet> {
        let g: Vec<AffinePolynomial> = bx
            .iter()
            .map(|(name, iv)| {
                let z = Polynomial::var(name);
                AffinePolynomial::from(&(&z - iv.lo) * &(iv.hi - &z))
            })
            .collect();
        if g.is_empty() {
            return Err(SosError::Malformed(
                "add_sos_on_box with an empty box: use add_sos for a global constraint".into(),
            ));
        }
        self.add_sos_on_set(p, &g, multiplier_degree)
    }

    /// Adds `p = q` coefficient-wise.
    pub fn add_equal(&mut self, p: &AffinePolynomial, q: &AffinePolynomial) -> Result<EqualityConstraint> {
        let name = format!("eq{}", self.equalities.len());
        let diff = p - q;
        self.validate_poly(&diff, &format!("equality `{name}`"))?;
        self.equalities.push(EqData { name, diff });
        Ok(EqualityConstraint(self.equalities.len() - 1))
    }

    fn push_scalar(&mut self, expr: AffineExpr, kind: ScalarKind) -> Result<ScalarConstraint> {
        let name = format!("scalar{}", self.scalars.len());
        self.validate_expr(&expr, &format!("scalar constraint `{name}`"))?;
        self.scalars.push(ScalarData { name, expr, kind });
        Ok(ScalarConstraint(self.scalars.len() - 1))
    }

    /// Adds `e ≥ 0`.
    pub fn add_nonneg(&mut self, e: impl Into<AffineExpr>) -> Result<ScalarConstraint> {
        self.push_scalar(e.into(), ScalarKind::Nonneg)
    }

    /// Adds `a ≤ b`.
    pub fn add_le(&mut self, a: impl Into<AffineExpr>, b: impl Into<AffineExpr>) -> Result<ScalarConstraint> {
        self.push_scalar(b.into() - a.into(), ScalarKind::Nonneg)
    }

    /// Adds `a = b`.
    pub fn add_scalar_equal(&mut self, a: impl Into<AffineExpr>, b: impl Into<AffineExpr>) -> Result<ScalarConstraint> {
        self.push_scalar(a.into() - b.into(), ScalarKind::Zero)
    }

    /// Tightens the Gram matrix `Q` of every SOS constraint — and with [`MarginScope::All`] of
    /// every SOS multiplier too — from `Q ⪰ 0` to `Q ⪰ m·I`, with `m` a decision variable.
    /// With [`MarginScope::Constraints`] multipliers keep `Q ⪰ 0`: their check needs no residual
    /// margin (`σ = mᵀQm` holds exactly by construction), though a multiplier on the PSD
    /// boundary is a certificate without slack.
    ///
    /// Bound `m` (e.g. `0 ≤ m ≤ m̄` with a parameter `m̄`): with `m̄ = 0` the program is the
    /// plain one; maximising `m` gives the solution of largest uniform eigenvalue margin, the
    /// certificate the check of [`crate::certificate`] accepts most easily (an interior-point
    /// minimiser of a linear objective sits on the PSD boundary, `λ_min(Q) ≈ 0`).
    pub fn set_gram_margin(&mut self, m: Var, scope: MarginScope) -> Result<()> {
        if m.index() >= self.vars.len() {
            return Err(SosError::Malformed(format!("gram margin: variable {} does not exist", m.index())));
        }
        self.gram_margin = Some((m, scope));
        Ok(())
    }

    /// Sets the objective to minimise `e`.
    pub fn minimize(&mut self, e: impl Into<AffineExpr>) -> Result<()> {
        let e = e.into();
        self.validate_expr(&e, "objective")?;
        self.objective = Some((Sense::Minimize, e));
        Ok(())
    }

    /// Sets the objective to maximise `e`.
    pub fn maximize(&mut self, e: impl Into<AffineExpr>) -> Result<()> {
        let e = e.into();
        self.validate_expr(&e, "objective")?;
        self.objective = Some((Sense::Maximize, e));
        Ok(())
    }

    /// The Gram basis chosen for an SOS constraint (its first block; exponents aligned with
    /// [`Self::sos_constraint_vars`]).
    pub fn sos_constraint_basis(&self, c: SosConstraint) -> &[Monomial] {
        match self.sos.get(c.0).and_then(|s| s.grams.first().copied()) {
            Some(g) => &self.grams[g].basis,
            None => &[],
        }
    }

    /// The variables of an SOS constraint's polynomial and basis.
    pub fn sos_constraint_vars(&self, c: SosConstraint) -> Vec<String> {
        self.sos.get(c.0).map(|s| s.poly.vars().to_vec()).unwrap_or_default()
    }

    /// How the basis of an SOS constraint was reduced.
    pub fn basis_stats(&self, c: SosConstraint) -> Option<&BasisStats> {
        self.sos.get(c.0).map(|s| &s.stats)
    }
}

/// `(z − lo)(hi − z)` with bounds that are numbers or parameters — the box constraint of the
/// S-procedure, for boxes that change between solves (pass the results to
/// [`SosProgram::add_sos_on_set`]).
///
/// Fails if a bound contains decision variables.
pub fn box_polynomial(var: &str, lo: impl Into<AffineExpr>, hi: impl Into<AffineExpr>) -> Result<AffinePolynomial> {
    let (lo, hi) = (lo.into(), hi.into());
    if lo.has_decision_vars() || hi.has_decision_vars() {
        return Err(SosError::Malformed(format!("the bounds of `{var}` must be fixed numbers or parameters")));
    }
    let z = AffinePolynomial::from(Polynomial::var(var));
    let a = &z - &AffinePolynomial::constant(lo);
    let b = &AffinePolynomial::constant(hi) - &z;
    a.try_mul(&b)
}

fn check_finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SosError::Malformed(format!("value {v} of `{name}` is not finite")))
    }
}

fn check_basis(names: &[String], basis: &[Monomial]) -> Result<()> {
    for m in basis {
        if m.exponents().len() != names.len() {
            return Err(SosError::Malformed(format!(
                "basis monomial {:?} has {} exponents for {} variables",
                m.exponents(),
                m.exponents().len(),
                names.len()
            )));
        }
    }
    Ok(())
}

pub(crate) fn display_mono(m: &Monomial, vars: &[String]) -> String {
    let s = m.display(vars);
    if s.is_empty() {
        "1".into()
    } else {
        s
    }
}

/// The basis polynomials `b_k = Σ_a W_ak m_a` as text.
pub(crate) fn basis_strings(gram: &Gram, face: &FaceBasis) -> Vec<String> {
    (0..face.order())
        .map(|k| {
            let mut s = String::new();
            for (a, row) in face.w.iter().enumerate() {
                let c = &row[k];
                if c.is_zero() {
                    continue;
                }
                let mono = display_mono(&gram.basis[a], &gram.vars);
                let mag = c.abs();
                let sign = if c.is_negative() { "-" } else { "+" };
                if s.is_empty() {
                    s.push_str(if c.is_negative() { "-" } else { "" });
                } else {
                    s.push_str(&format!(" {sign} "));
                }
                if mag.is_one() {
                    s.push_str(&mono);
                } else if mono == "1" {
                    s.push_str(&mag.to_string());
                } else {
                    s.push_str(&format!("{mag}*{mono}"));
                }
            }
            s
        })
        .collect()
}
