//! The Gram data of a program: the Gram blocks `Q` of its SOS constraints and multipliers,
//! where each comes from ([`GramOrigin`]) and which a margin lifts ([`MarginScope`]), the
//! position `j(j+1)/2 + i` of `Q_ij` among a block's decision variables ([`upper_index`]), and
//! the reduced polynomial bases of facial reduction ([`FaceBasis`]).

use crate::expr::{AffineExpr, Var};
use crate::poly::AffinePolynomial;
use funnel_core::Monomial;

/// Where a Gram matrix comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GramOrigin {
    /// The Gram matrix of an SOS polynomial created by `new_sos_polynomial` (a multiplier).
    Multiplier,
    /// The Gram matrix of the SOS constraint with this index.
    Constraint(usize),
}

/// Which Gram matrices a Gram margin
/// ([`SosProgram::set_gram_margin`](super::SosProgram::set_gram_margin)) lifts.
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
