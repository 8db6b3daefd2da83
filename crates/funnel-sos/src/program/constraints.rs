//! The plain constraints and the objective: `p is SOS` (Newton, given or block-diagonal
//! Gram basis), `p = q` coefficient-wise, scalar `e ≥ 0` and `a = b`, the Gram margin
//! `Q ⪰ m·I`, `min / max cᵀx`, and what the program chose for an SOS constraint's basis.

use super::checks::{check_basis, owned};
use super::gram::{GramOrigin, MarginScope};
use super::records::{
    EqData, EqualityConstraint, ScalarConstraint, ScalarData, ScalarKind, Sense, SosConstraint, SosData, SosProgram,
};
use crate::basis::{newton_basis_with_stats, BasisStats};
use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Var};
use crate::poly::AffinePolynomial;
use funnel_core::Monomial;

impl SosProgram {
    /// Number of SOS constraints.
    pub fn num_sos_constraints(&self) -> usize {
        self.sos.len()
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
