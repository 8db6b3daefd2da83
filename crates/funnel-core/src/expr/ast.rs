//! The expression tree: the names an expression may use ([`Scope`]), the operators and nodes
//! ([`Trig`], [`AddOp`], [`MulOp`], [`Expr`]), and the queries that only read the tree's shape
//! (which variables occur, and whether inside `sin`/`cos`). A file of its own because every
//! other file of the module builds, walks or prints these types: they change only when the
//! language does.

use crate::error::CoreError;
use std::collections::BTreeSet;

/// The result of the recursive passes and the parser: the error boxed, so that a `Result` is
/// two words and each recursion frame stays small (unoptimised builds reserve stack for the
/// error at every `?`). The public functions unbox it.
pub(super) type Res<T> = std::result::Result<T, Box<CoreError>>;

/// The names an expression may use.
#[derive(Clone, Debug, Default)]
pub struct Scope {
    /// Variable names.
    pub variables: Vec<String>,
    /// Named constants and their values.
    pub constants: Vec<(String, f64)>,
}

impl Scope {
    /// A scope with the given variables and constants.
    pub fn new<S: AsRef<str>>(variables: &[S], constants: &[(String, f64)]) -> Self {
        Self { variables: variables.iter().map(|s| s.as_ref().to_string()).collect(), constants: constants.to_vec() }
    }

    pub(super) fn constant(&self, name: &str) -> Option<f64> {
        self.constants
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
            .or_else(|| (name == "pi").then_some(std::f64::consts::PI))
    }
}

/// The two transcendental functions expressions may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Trig {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
}

/// The operator before a term of an [`Expr::Sum`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AddOp {
    /// `+`.
    Add,
    /// `−`.
    Sub,
}

/// The operator before a factor of an [`Expr::Product`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MulOp {
    /// `·`.
    Mul,
    /// `/`; the divisor is free of variables (checked by the parser).
    Div,
}

/// An expression tree.
///
/// Sums and products are flat lists evaluated left to right — `a₀ ∘₁ a₁ ∘₂ a₂ …` means
/// `((a₀ ∘₁ a₁) ∘₂ a₂) …` — so every result is exactly that of the left-nested binary tree, and
/// long chains do not deepen the tree (see the module's [limits]). Passes recurse over the tree:
/// trees from [`Expr::parse`] are at most [`MAX_EXPR_DEPTH`] deep; a tree built by hand should
/// be too.
///
/// [limits]: super#limits
/// [`MAX_EXPR_DEPTH`]: super::MAX_EXPR_DEPTH
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A literal number.
    Num(f64),
    /// A named constant and its value.
    Const(String, f64),
    /// A variable.
    Var(String),
    /// `−a`.
    Neg(Box<Expr>),
    /// `a₀ ± a₁ ± … ± aₖ` (`k ≥ 1` terms after the first), left to right.
    Sum(Box<Expr>, Vec<(AddOp, Expr)>),
    /// `a₀ ·/ a₁ ·/ … aₖ` (`k ≥ 1` factors after the first), left to right; divisors are free
    /// of variables (checked by the parser).
    Product(Box<Expr>, Vec<(MulOp, Expr)>),
    /// `aᵏ`.
    Pow(Box<Expr>, u32),
    /// `sin a` or `cos a`.
    Fn(Trig, Box<Expr>),
}

impl Expr {
    /// The variables the expression uses (constants excluded).
    pub fn variables(&self) -> BTreeSet<String> {
        let mut out = BTreeSet::new();
        self.visit(&mut |e| {
            if let Expr::Var(v) = e {
                out.insert(v.clone());
            }
        });
        out
    }

    /// True if the expression uses no variable.
    pub fn is_constant(&self) -> bool {
        self.variables().is_empty()
    }

    /// True if `sin` or `cos` occurs.
    pub fn has_trig(&self) -> bool {
        let mut t = false;
        self.visit(&mut |e| t |= matches!(e, Expr::Fn(..)));
        t
    }

    /// True if the variable `name` occurs somewhere that is not inside a `sin`/`cos` argument.
    pub fn occurs_outside_trig(&self, name: &str) -> bool {
        match self {
            Expr::Var(v) => v == name,
            Expr::Num(_) | Expr::Const(..) | Expr::Fn(..) => false,
            Expr::Neg(a) | Expr::Pow(a, _) => a.occurs_outside_trig(name),
            Expr::Sum(a, rest) => a.occurs_outside_trig(name) || rest.iter().any(|(_, b)| b.occurs_outside_trig(name)),
            Expr::Product(a, rest) => {
                a.occurs_outside_trig(name) || rest.iter().any(|(_, b)| b.occurs_outside_trig(name))
            }
        }
    }

    /// True if the variable `name` occurs inside the argument of some `sin`/`cos`.
    pub fn occurs_inside_trig(&self, name: &str) -> bool {
        let mut found = false;
        self.visit(&mut |e| {
            if let Expr::Fn(_, a) = e {
                found |= a.variables().contains(name);
            }
        });
        found
    }

    fn visit(&self, f: &mut impl FnMut(&Expr)) {
        f(self);
        match self {
            Expr::Num(_) | Expr::Const(..) | Expr::Var(_) => {}
            Expr::Neg(a) | Expr::Pow(a, _) | Expr::Fn(_, a) => a.visit(f),
            Expr::Sum(a, rest) => {
                a.visit(f);
                rest.iter().for_each(|(_, b)| b.visit(f));
            }
            Expr::Product(a, rest) => {
                a.visit(f);
                rest.iter().for_each(|(_, b)| b.visit(f));
            }
        }
    }
}
