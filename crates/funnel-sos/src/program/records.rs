//! The records of an SOS program: its decision variables, parameters, SOS, equality and
//! scalar constraints and objective ([`SosProgram`], the problem data), the handles of its
//! constraints, and the read access the compiler, the solution and the certificate check use.

use super::gram::{FaceBasis, Gram, MarginScope};
use crate::basis::BasisStats;
use crate::expr::{AffineExpr, Var};
use crate::poly::AffinePolynomial;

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

/// An SOS program under construction (the problem data). Solve it with
/// [`SosProgram::solve`] or, to re-solve with changed parameters, through a
/// [`SosSolver`](crate::SosSolver).
#[derive(Clone, Debug, Default)]
pub struct SosProgram {
    pub(super) vars: Vec<VarInfo>,
    pub(super) params: Vec<ParamInfo>,
    pub(super) grams: Vec<Gram>,
    pub(super) sos: Vec<SosData>,
    pub(super) equalities: Vec<EqData>,
    pub(super) scalars: Vec<ScalarData>,
    pub(super) objective: Option<(Sense, AffineExpr)>,
    pub(super) gram_margin: Option<(Var, MarginScope)>,
}

impl SosProgram {
    /// An empty program.
    pub fn new() -> Self {
        Self::default()
    }
}

/// The program's representation as the compiler ([`crate::sdp`]), the solution and the
/// certificate check read it: the records of the decision variables, parameters, Gram blocks
/// and constraints, in index order. Only the builder methods (in `variables`, `constraints`
/// and `on_set`) write them (and `SosProgram::set_face`, facial reduction's re-basing of one
/// Gram).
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
