//! What the builder refuses: duplicate variable names, basis monomials of the wrong length,
//! and expressions that name another program's variables or parameters or are not finite.

use super::display::display_mono;
use super::records::SosProgram;
use crate::error::{Result, SosError};
use crate::expr::AffineExpr;
use crate::poly::AffinePolynomial;
use funnel_core::Monomial;

pub(super) fn owned(vars: &[&str]) -> Result<Vec<String>> {
    let v: Vec<String> = vars.iter().map(|s| s.to_string()).collect();
    for (i, s) in v.iter().enumerate() {
        if v[..i].contains(s) {
            return Err(funnel_core::CoreError::DuplicateVariable(s.clone()).into());
        }
    }
    Ok(v)
}

pub(super) fn check_basis(names: &[String], basis: &[Monomial]) -> Result<()> {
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

impl SosProgram {
    pub(super) fn validate_expr(&self, e: &AffineExpr, what: &str) -> Result<()> {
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

    pub(super) fn validate_poly(&self, p: &AffinePolynomial, what: &str) -> Result<()> {
        for (m, e) in p.terms() {
            self.validate_expr(e, &format!("coefficient of {} in {what}", display_mono(m, p.vars())))?;
        }
        Ok(())
    }
}
