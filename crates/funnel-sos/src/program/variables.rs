//! The unknowns of a program: a new program's decision variables and parameters, parameter
//! polynomials, free polynomials `Σ c_α z^α` and SOS polynomials `σ = mᵀQm, Q ⪰ 0` with their
//! Gram blocks.

use super::checks::{check_basis, owned};
use super::gram::{Gram, GramOrigin};
use super::polynomials::{ParameterPolynomial, SosPolynomial};
use super::records::{ParamInfo, SosConstraint, SosProgram, VarInfo, VarKind};
use crate::basis::full_basis;
use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Param, Var};
use crate::poly::AffinePolynomial;
use funnel_core::{Monomial, Polynomial};

impl SosProgram {
    /// Number of decision variables (scalars, polynomial coefficients and Gram entries).
    pub fn num_variables(&self) -> usize {
        self.vars.len()
    }

    /// Number of parameters.
    pub fn num_parameters(&self) -> usize {
        self.params.len()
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

    pub(super) fn push_gram(
        &mut self,
        name: String,
        vars: Vec<String>,
        basis: Vec<Monomial>,
        origin: GramOrigin,
    ) -> usize {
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
}

fn check_finite(name: &str, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SosError::Malformed(format!("value {v} of `{name}` is not finite")))
    }
}
