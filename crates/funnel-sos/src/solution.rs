//! Solve results: typed status, sizes, times, decision-variable values, Gram matrices, and the
//! certificate check.

use crate::certificate::Certificate;
use crate::error::{Result, SosError};
use crate::expr::{AffineExpr, Var};
use crate::poly::AffinePolynomial;
use crate::program::{SosConstraint, SosPolynomial, SosProgram};
use crate::report::FailureCause;
pub use crate::report::{ProblemSize, SolveInfo, SolveStatus};
use funnel_core::{Monomial, Polynomial};
use nalgebra::DMatrix;
use std::sync::Arc;

/// A Gram matrix with its basis: the polynomial `m(z)ᵀ Q m(z)`.
#[derive(Clone, Debug, PartialEq)]
pub struct GramMatrix {
    /// Name of the constraint or multiplier.
    pub name: String,
    /// The variables the basis monomials are over.
    pub vars: Vec<String>,
    /// The basis `m`.
    pub basis: Vec<Monomial>,
    /// `Q` (symmetric).
    pub matrix: DMatrix<f64>,
}

impl GramMatrix {
    /// Smallest eigenvalue of `Q` (`+∞` for an empty basis).
    pub fn lambda_min(&self) -> f64 {
        if self.basis.is_empty() {
            return f64::INFINITY;
        }
        self.matrix.clone().symmetric_eigen().eigenvalues.min()
    }

    /// `mᵀQm` as a polynomial.
    pub fn polynomial(&self) -> Polynomial {
        let n = self.basis.len();
        let mut terms = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                terms.push((self.basis[i].mul(&self.basis[j]).into_exponents(), self.matrix[(i, j)]));
            }
        }
        Polynomial::from_terms(self.vars.clone(), terms).expect("unique vars")
    }

    /// The basis as text: `[1, x, y, x^2]`.
    pub fn basis_string(&self) -> String {
        let v: Vec<String> = self.basis.iter().map(|m| crate::program::display_mono(m, &self.vars)).collect();
        format!("[{}]", v.join(", "))
    }
}

/// The compiled program shared by a solver and its solutions.
pub(crate) type Shared = Arc<crate::compiled::Compiled>;

/// A solution: the point the solver returned (Gram entries taken from the cone slacks, which
/// are strictly inside their cones), its [`SolveInfo`], and its [`Certificate`].
///
/// **A solution counts as certified only if [`SosSolution::certified`] is true**, whatever
/// [`SolveInfo::status`] says; [`SosSolution::require_certified`] turns a failed check into an
/// error. The check is a floating-point pre-filter followed by a rigorous check (see
/// [`crate::certificate`] for what it does and does not establish).
#[derive(Clone, Debug)]
pub struct SosSolution {
    pub(crate) info: SolveInfo,
    pub(crate) x: Vec<f64>,
    pub(crate) theta: Vec<f64>,
    pub(crate) compiled: Shared,
    pub(crate) certificate: Certificate,
    pub(crate) check_tol: f64,
    /// What facial reduction did (`None`: not tried, [`SosSolver::solve`]).
    ///
    /// [`SosSolver::solve`]: crate::SosSolver::solve
    pub(crate) facial: Option<crate::report::FacialReport>,
}

impl SosSolution {
    /// Status, objective, iterations, times and sizes.
    pub fn info(&self) -> &SolveInfo {
        &self.info
    }

    /// The solver's status.
    pub fn status(&self) -> SolveStatus {
        self.info.status
    }

    /// The objective value.
    pub fn objective(&self) -> f64 {
        self.info.objective
    }

    /// The certificate check of every constraint.
    pub fn certificate(&self) -> &Certificate {
        &self.certificate
    }

    /// True only if every check of the certificate passed.
    pub fn certified(&self) -> bool {
        self.certificate.passed()
    }

    /// `Ok(self)` if certified, otherwise [`SosError::NotCertified`] naming the first failure
    /// (for a singular Gram, with what facial reduction did, if it was tried).
    pub fn require_certified(&self) -> Result<&Self> {
        match self.certificate.failure() {
            None => Ok(self),
            Some(mut f) => {
                if let FailureCause::SingularGram { facial, .. } = &mut f.cause {
                    *facial = self.facial.as_ref().map(|r| r.stop.clone());
                }
                Err(SosError::NotCertified { constraint: f.constraint, margin: f.margin, cause: f.cause })
            }
        }
    }

    /// What facial reduction did, if this solution comes from
    /// [`SosSolver::solve_with_facial_reduction`] and the first solve did not certify.
    ///
    /// [`SosSolver::solve_with_facial_reduction`]: crate::SosSolver::solve_with_facial_reduction
    pub fn facial_reduction(&self) -> Option<&crate::report::FacialReport> {
        self.facial.as_ref()
    }

    /// The reduced basis polynomials `b = Wᵀm` of an SOS constraint's first Gram block and its
    /// Gram `Q′` (`p ≈ bᵀQ′b`), if facial reduction reduced it.
    pub fn reduced_gram(&self, c: SosConstraint) -> Option<(Vec<String>, DMatrix<f64>)> {
        let g = *self.compiled.program.sos_records().get(c.0)?.grams.first()?;
        let gram = &self.compiled.program.gram(g);
        let face = gram.face.as_ref()?;
        let n = face.order();
        let q = DMatrix::from_fn(n, n, |i, j| self.x.get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN));
        Some((crate::program::basis_strings(gram, face), q))
    }

    /// The value of a decision variable (NaN if it is not one of this program's).
    pub fn value(&self, v: Var) -> f64 {
        self.x.get(v.index()).copied().unwrap_or(f64::NAN)
    }

    /// All decision-variable values, indexed by [`Var::index`].
    pub fn values(&self) -> &[f64] {
        &self.x
    }

    /// The parameter values this solution was computed with.
    pub fn parameters(&self) -> &[f64] {
        &self.theta
    }

    /// An affine expression evaluated at the solution.
    pub fn eval(&self, e: &AffineExpr) -> f64 {
        e.eval(&self.x, &self.theta)
    }

    /// An affine polynomial with the solution substituted into its coefficients.
    pub fn polynomial(&self, p: &AffinePolynomial) -> Polynomial {
        p.eval_coefficients(&self.x, &self.theta)
    }

    /// The Gram over the monomial basis; for a reduced Gram `Q′`, `WQ′Wᵀ` (rounded).
    fn gram_matrix(&self, g: usize) -> GramMatrix {
        let gram = &self.compiled.program.gram(g);
        let n = gram.order();
        let q = DMatrix::from_fn(n, n, |i, j| self.x.get(gram.var(i, j) as usize).copied().unwrap_or(f64::NAN));
        let matrix = match &gram.face {
            None => q,
            Some(face) => {
                let w = DMatrix::from_fn(gram.basis.len(), n, |a, k| crate::rational::to_f64(&face.w[a][k]));
                &w * q * w.transpose()
            }
        };
        GramMatrix { name: gram.name.clone(), vars: gram.vars.clone(), basis: gram.basis.clone(), matrix }
    }

    /// The Gram matrix of an SOS constraint (its first block for a block-diagonal Gram;
    /// `None` for a constraint with an empty basis or a handle of another program).
    pub fn gram(&self, c: SosConstraint) -> Option<GramMatrix> {
        let g = *self.compiled.program.sos_records().get(c.0)?.grams.first()?;
        Some(self.gram_matrix(g))
    }

    /// Every Gram block of the program (constraints, then multipliers, in creation order), for
    /// inspection: which monomials a near-singular certificate cannot use, what a multiplier
    /// came out as.
    pub fn grams(&self) -> Vec<GramMatrix> {
        (0..self.compiled.program.grams().len()).map(|g| self.gram_matrix(g)).collect()
    }

    /// The Gram matrix of an SOS polynomial (multiplier).
    pub fn multiplier_gram(&self, s: &SosPolynomial) -> Option<GramMatrix> {
        (s.gram < self.compiled.program.grams().len()).then(|| self.gram_matrix(s.gram))
    }

    /// The program that was solved.
    pub fn program(&self) -> &SosProgram {
        &self.compiled.program
    }

    /// The same solution with other decision-variable values, re-checked: the way to test that
    /// the check can fail (perturb a value) or to check a rounded solution.
    pub fn with_values(&self, x: Vec<f64>) -> SosSolution {
        let certificate = crate::certificate::check(&self.compiled.program, &x, &self.theta, self.check_tol);
        SosSolution { x, certificate, ..self.clone() }
    }
}
