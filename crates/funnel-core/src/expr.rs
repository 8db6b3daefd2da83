//! Dynamics expressions: parsing, exact evaluation, polynomials and Taylor models.
//!
//! Grammar (whitespace is ignored between tokens):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*        division only by constant subexpressions
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' INTEGER)?            non-negative integer exponent; -x^2 = -(x^2)
//! primary := NUMBER | NAME | ('sin' | 'cos') '(' expr ')' | '(' expr ')'
//! NUMBER  := 12 | 1.5 | .5 | 1e-3 | 2.5E+4
//! ```
//!
//! Names resolve against a [`Scope`]: variables (states, inputs, disturbances) and named
//! constants (`l = 0.3`; `pi` is always known unless the scope defines it). Every error is a
//! [`CoreError::Parse`] naming the offending text and its byte position.
//!
//! # Limits
//!
//! Every pass over an expression (evaluation, compilation, polynomials, Taylor models,
//! printing, cloning, dropping) recurses over the tree, so the tree's depth must stay small
//! whatever the input. Three rules keep it so:
//!
//! - chains `a + b − c …` and `a · b / c …` are parsed iteratively into *flat* [`Expr::Sum`] and
//!   [`Expr::Product`] nodes, so `x + x + … + x` with 100 000 terms is one node with 100 000
//!   children, not a tree 100 000 deep (and signs `- - - x` are read in a loop too);
//! - a parsed tree has at most [`MAX_EXPR_DEPTH`] operation nodes (sums, products, signs,
//!   powers, `sin`/`cos`) on any root-to-leaf path, so every pass recurses at most that deep;
//! - parentheses and `sin`/`cos` calls nest at most [`MAX_EXPR_DEPTH`] deep (parentheses add no
//!   node, but the parser recurses on them), checked before each recursive call.
//!
//! Both depths are counted while parsing and refused with a [`CoreError::Parse`] naming the
//! limit and the position. Texts longer than [`MAX_EXPR_LEN`] bytes are refused, exponents
//! above [`crate::polynomial::MAX_DEGREE`] are refused by the parser, and polynomials and Taylor
//! models of an expression refuse degrees above that limit ([`CoreError::DegreeLimit`]).

use crate::error::{CoreError, Result};
use crate::interval::Interval;
use crate::polynomial::{powu, Polynomial, MAX_DEGREE};
use crate::taylor::{TaylorContext, TaylorModel};
use std::collections::BTreeSet;
use std::fmt;

/// The result of the recursive passes and the parser: the error boxed, so that a `Result` is
/// two words and each recursion frame stays small (unoptimised builds reserve stack for the
/// error at every `?`). The public functions unbox it.
type Res<T> = std::result::Result<T, Box<CoreError>>;

/// Deepest a parsed expression may be: at most 200 operations (sums, products, signs,
/// powers, `sin`/`cos`) nested inside one another on any path, and at most 200 nested
/// parentheses and `sin`/`cos` calls.
///
/// Why: every pass over an expression is recursive, one stack frame per tree level, and the
/// parser recurses on parentheses. At 200 levels the worst pass or parse uses about 160 KiB of
/// stack in the optimised test and release builds and about 1 MiB unoptimised: inside the 2 MiB
/// of a test or worker thread in every build. Real dynamics nest a handful of levels.
pub const MAX_EXPR_DEPTH: usize = 200;

/// Longest expression text the parser accepts: 1 MiB. A guard on parse time and memory; flat
/// sums and products of 100 000 terms fit easily.
pub const MAX_EXPR_LEN: usize = 1 << 20;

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

    fn constant(&self, name: &str) -> Option<f64> {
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
/// long chains do not deepen the tree (see the module's limits). Passes recurse over the tree:
/// trees from [`Expr::parse`] are at most [`MAX_EXPR_DEPTH`] deep; a tree built by hand should
/// be too.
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

/// `a ± b`, the step of a sum.
fn add_f64(op: AddOp, a: f64, b: f64) -> f64 {
    match op {
        AddOp::Add => a + b,
        AddOp::Sub => a - b,
    }
}

/// `a ·/ b`, the step of a product.
fn mul_f64(op: MulOp, a: f64, b: f64) -> f64 {
    match op {
        MulOp::Mul => a * b,
        MulOp::Div => a / b,
    }
}

impl Expr {
    /// Parses `text`. `context` (e.g. "dynamics of `omega`") labels errors; names must be in
    /// `scope`.
    ///
    /// Fails with [`CoreError::Parse`] on malformed input, on nesting deeper than
    /// [`MAX_EXPR_DEPTH`], on a text longer than [`MAX_EXPR_LEN`] and on an exponent above
    /// [`MAX_DEGREE`], each naming the limit.
    pub fn parse(text: &str, context: &str, scope: &Scope) -> Result<Expr> {
        let mut p = Parser { text, context, scope, pos: 0, nesting: 0 };
        if text.len() > MAX_EXPR_LEN {
            return Err(*p.err(
                MAX_EXPR_LEN,
                format!("expression of {} bytes is longer than the limit MAX_EXPR_LEN = {MAX_EXPR_LEN}", text.len()),
            ));
        }
        p.skip_ws();
        if p.pos >= text.len() {
            return Err(*p.err(0, "empty expression".into()));
        }
        let (e, _) = p.expr().map_err(|e| *e)?;
        p.skip_ws();
        if p.pos < text.len() {
            let tok = p.token_text(p.pos);
            return Err(*p.err(p.pos, format!("unexpected `{tok}`")));
        }
        Ok(e)
    }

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

    /// Exact evaluation (real `sin`/`cos`) with variable values from `value`.
    pub fn eval(&self, value: &dyn Fn(&str) -> Option<f64>) -> Result<f64> {
        self.eval_in(value).map_err(|e| *e)
    }

    fn eval_in(&self, value: &dyn Fn(&str) -> Option<f64>) -> Res<f64> {
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => *x,
            Expr::Var(v) => value(v).ok_or_else(|| Box::new(CoreError::MissingVariable(v.clone())))?,
            Expr::Neg(a) => -a.eval_in(value)?,
            Expr::Sum(a, rest) => {
                let mut acc = a.eval_in(value)?;
                for (op, b) in rest {
                    acc = add_f64(*op, acc, b.eval_in(value)?);
                }
                acc
            }
            Expr::Product(a, rest) => {
                let mut acc = a.eval_in(value)?;
                for (op, b) in rest {
                    acc = mul_f64(*op, acc, b.eval_in(value)?);
                }
                acc
            }
            Expr::Pow(a, k) => powu(a.eval_in(value)?, *k),
            Expr::Fn(Trig::Sin, a) => a.eval_in(value)?.sin(),
            Expr::Fn(Trig::Cos, a) => a.eval_in(value)?.cos(),
        })
    }

    /// An enclosure of the expression's values when every variable ranges over the interval
    /// `value` gives it (natural interval extension, outward-rounded): every value at a point of
    /// the box lies inside. An unbounded variable gives an unbounded result, except inside
    /// `sin`/`cos`, whose values stay in `[−1, 1]`.
    pub fn eval_interval(&self, value: &dyn Fn(&str) -> Option<Interval>) -> Result<Interval> {
        self.interval_in(value).map_err(|e| *e)
    }

    fn interval_in(&self, value: &dyn Fn(&str) -> Option<Interval>) -> Res<Interval> {
        let unbounded = |iv: Interval| iv.lo.is_nan() || iv.hi.is_nan();
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => Interval::point(*x),
            Expr::Var(v) => value(v).ok_or_else(|| Box::new(CoreError::MissingVariable(v.clone())))?,
            Expr::Neg(a) => -a.interval_in(value)?,
            Expr::Sum(a, rest) => {
                let mut acc = a.interval_in(value)?;
                for (op, b) in rest {
                    let b = b.interval_in(value)?;
                    acc = match op {
                        AddOp::Add => acc + b,
                        AddOp::Sub => acc - b,
                    };
                }
                acc
            }
            Expr::Product(a, rest) => {
                let mut acc = a.interval_in(value)?;
                for (op, b) in rest {
                    let b = b.interval_in(value)?;
                    acc = match op {
                        MulOp::Mul => acc * b,
                        // The parser makes divisors constants: a point interval.
                        MulOp::Div => acc * Interval::new(1.0 / b.hi, 1.0 / b.lo).widen_ulp(),
                    };
                }
                acc
            }
            Expr::Pow(a, k) => a.interval_in(value)?.powi(*k),
            Expr::Fn(f, a) => {
                let x = a.interval_in(value)?;
                if unbounded(x) || !x.lo.is_finite() || !x.hi.is_finite() {
                    Interval::new(-1.0, 1.0)
                } else if *f == Trig::Sin {
                    x.sin()
                } else {
                    x.cos()
                }
            }
        })
    }

    /// Compiles for allocation-free evaluation. Variable `v` is looked up in `slots`: the value
    /// of the `j`-th name of `slots[i]` is `args[i][j]` at evaluation ([`CompiledExpr::eval`]).
    pub fn compile<S: AsRef<str>>(&self, slots: &[&[S]]) -> Result<CompiledExpr> {
        Ok(CompiledExpr { root: self.node(slots).map_err(|e| *e)? })
    }

    fn node<S: AsRef<str>>(&self, slots: &[&[S]]) -> Res<Node> {
        let b = |e: &Expr| e.node(slots).map(Box::new);
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => Node::Num(*x),
            Expr::Var(v) => {
                let found = slots
                    .iter()
                    .enumerate()
                    .find_map(|(i, names)| names.iter().position(|n| n.as_ref() == v).map(|j| (i as u32, j as u32)));
                let (slot, idx) = found.ok_or_else(|| Box::new(CoreError::MissingVariable(v.clone())))?;
                Node::Var(slot, idx)
            }
            Expr::Neg(a) => Node::Neg(b(a)?),
            Expr::Sum(a, rest) => {
                let terms = rest.iter().map(|(op, t)| Ok((*op == AddOp::Sub, t.node(slots)?))).collect::<Res<_>>()?;
                Node::Sum(b(a)?, terms)
            }
            // `x / y` becomes `x · (1/y)`, `y` being constant.
            Expr::Product(a, rest) => {
                let factors = rest
                    .iter()
                    .map(|(op, t)| match op {
                        MulOp::Mul => t.node(slots),
                        MulOp::Div => Ok(Node::Num(1.0 / t.eval_in(&|_| None)?)),
                    })
                    .collect::<Res<_>>()?;
                Node::Product(b(a)?, factors)
            }
            Expr::Pow(a, k) => Node::Pow(b(a)?, *k),
            Expr::Fn(Trig::Sin, a) => Node::Sin(b(a)?),
            Expr::Fn(Trig::Cos, a) => Node::Cos(b(a)?),
        })
    }

    /// The expression as a polynomial; fails with [`CoreError::Domain`] if it contains `sin`
    /// or `cos` (use [`Expr::to_taylor`]), and with [`CoreError::DegreeLimit`] (or
    /// [`CoreError::ProductLimit`]) naming the subexpression whose product or power passes
    /// [`MAX_DEGREE`] (or [`crate::polynomial::MAX_PRODUCT_TERMS`]).
    pub fn to_polynomial(&self) -> Result<Polynomial> {
        self.poly_in().map_err(|e| *e)
    }

    fn poly_in(&self) -> Res<Polynomial> {
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => Polynomial::constant(*x),
            Expr::Var(v) => Polynomial::var(v),
            Expr::Neg(a) => -a.poly_in()?,
            Expr::Sum(a, rest) => {
                let mut acc = a.poly_in()?;
                for (op, t) in rest {
                    let p = t.poly_in()?;
                    match op {
                        AddOp::Add => acc += &p,
                        AddOp::Sub => acc -= &p,
                    }
                }
                acc
            }
            Expr::Product(a, rest) => {
                let mut acc = a.poly_in()?;
                for (op, t) in rest {
                    acc = match op {
                        MulOp::Mul => acc.try_mul(&t.poly_in()?).map_err(|e| in_expr(e, self))?,
                        MulOp::Div => acc * (1.0 / t.eval_in(&|_| None)?),
                    };
                }
                acc
            }
            Expr::Pow(a, k) => a.poly_in()?.try_pow(*k).map_err(|e| in_expr(e, self))?,
            Expr::Fn(..) => {
                return Err(Box::new(CoreError::Domain(format!(
                    "`{}` is not a polynomial; it needs a Taylor model over a domain",
                    excerpt(self)
                ))))
            }
        })
    }

    /// A Taylor model of the expression over `ctx.domain`. Variables named in `subs` are
    /// replaced by the given models (e.g. `theta ↦ theta_r + e_theta`); others stay variables.
    pub fn to_taylor(&self, ctx: &TaylorContext, subs: &[(&str, TaylorModel)]) -> Result<TaylorModel> {
        self.to_taylor_with(ctx, subs, &mut |f, a| match f {
            Trig::Sin => ctx.sin(a),
            Trig::Cos => ctx.cos(a),
        })
    }

    /// Like [`Expr::to_taylor`], with `trig(f, a)` building the model of `f(a)` (used by the
    /// planar-vehicle error map to expand headings by angle addition).
    ///
    /// Constant subexpressions — including every constant leading run `a₀ ∘ a₁ ∘ … ∘ aⱼ` of a
    /// sum or product — are evaluated exactly ([`Expr::eval`]) and enter as constant models.
    pub fn to_taylor_with(
        &self,
        ctx: &TaylorContext,
        subs: &[(&str, TaylorModel)],
        trig: &mut dyn FnMut(Trig, &TaylorModel) -> Result<TaylorModel>,
    ) -> Result<TaylorModel> {
        self.taylor_in(ctx, subs, trig).map_err(|e| *e)
    }

    fn taylor_in(
        &self,
        ctx: &TaylorContext,
        subs: &[(&str, TaylorModel)],
        trig: &mut dyn FnMut(Trig, &TaylorModel) -> Result<TaylorModel>,
    ) -> Res<TaylorModel> {
        if self.is_constant() {
            return Ok(TaylorModel::constant(self.eval_in(&|_| None)?));
        }
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => TaylorModel::constant(*x),
            Expr::Var(v) => match subs.iter().find(|(n, _)| n == v) {
                Some((_, tm)) => tm.clone(),
                None => TaylorModel::var(v),
            },
            Expr::Neg(a) => a.taylor_in(ctx, subs, trig)?.neg(),
            Expr::Sum(a, rest) => {
                let (mut acc, skip) = leading_constant(a, rest, add_f64, |e| e.taylor_in(ctx, subs, trig))?;
                for (op, t) in &rest[skip..] {
                    let b = t.taylor_in(ctx, subs, trig)?;
                    acc = match op {
                        AddOp::Add => acc.add(&b),
                        AddOp::Sub => acc.sub(&b),
                    };
                }
                acc
            }
            Expr::Product(a, rest) => {
                let (mut acc, skip) = leading_constant(a, rest, mul_f64, |e| e.taylor_in(ctx, subs, trig))?;
                for (op, t) in &rest[skip..] {
                    acc = match op {
                        MulOp::Mul => {
                            let b = t.taylor_in(ctx, subs, trig)?;
                            ctx.mul(&acc, &b).map_err(|e| in_expr(e, self))?
                        }
                        MulOp::Div => acc.scale(1.0 / t.eval_in(&|_| None)?),
                    };
                }
                acc
            }
            Expr::Pow(a, k) => ctx.pow(&a.taylor_in(ctx, subs, trig)?, *k).map_err(|e| in_expr(e, self))?,
            Expr::Fn(f, a) => {
                let arg = a.taylor_in(ctx, subs, trig)?;
                trig(*f, &arg).map_err(|e| in_expr(e, self))?
            }
        })
    }

    fn precedence(&self) -> u8 {
        match self {
            Expr::Sum(..) => 1,
            Expr::Product(..) => 2,
            Expr::Neg(_) => 3,
            Expr::Pow(..) => 4,
            _ => 5,
        }
    }
}

/// The start of a sum or product for [`Expr::to_taylor_with`]: if the first term is constant,
/// the longest constant run `a₀ ∘ a₁ ∘ … ∘ aⱼ` folded in `f64` (exactly what the left-nested
/// binary tree's constant subtrees evaluate to) as a constant model, and the number of `rest`
/// entries it used; else the model of `a₀` and 0.
fn leading_constant<Op: Copy>(
    first: &Expr,
    rest: &[(Op, Expr)],
    step: fn(Op, f64, f64) -> f64,
    mut model: impl FnMut(&Expr) -> Res<TaylorModel>,
) -> Res<(TaylorModel, usize)> {
    if !first.is_constant() {
        return Ok((model(first)?, 0));
    }
    let mut acc = first.eval_in(&|_| None)?;
    let mut used = 0;
    for (op, t) in rest {
        if !t.is_constant() {
            break;
        }
        acc = step(*op, acc, t.eval_in(&|_| None)?);
        used += 1;
    }
    Ok((TaylorModel::constant(acc), used))
}

/// Names the subexpression `e` in a limit error raised while building its polynomial or model.
#[cold]
#[inline(never)]
fn in_expr(err: CoreError, e: &Expr) -> Box<CoreError> {
    Box::new(match err {
        CoreError::DegreeLimit { what, degree, limit } => {
            CoreError::DegreeLimit { what: format!("`{}` ({what})", excerpt(e)), degree, limit }
        }
        CoreError::ProductLimit { what, left, right, limit } => {
            CoreError::ProductLimit { what: format!("`{}` ({what})", excerpt(e)), left, right, limit }
        }
        other => other,
    })
}

/// Longest rendering of a subexpression an error message quotes (in bytes, then `…`).
const EXCERPT_LEN: usize = 80;

/// The expression printed, cut after about [`EXCERPT_LEN`] bytes (printing stops there, so
/// quoting a huge expression costs nothing).
fn excerpt(e: &Expr) -> String {
    struct Capped(String);
    impl fmt::Write for Capped {
        fn write_str(&mut self, s: &str) -> fmt::Result {
            let room = EXCERPT_LEN.saturating_sub(self.0.len());
            if s.len() <= room {
                self.0.push_str(s);
                return Ok(());
            }
            let mut cut = room;
            while !s.is_char_boundary(cut) {
                cut -= 1;
            }
            self.0.push_str(&s[..cut]);
            self.0.push('…');
            Err(fmt::Error)
        }
    }
    let mut out = Capped(String::new());
    let _ = fmt::write(&mut out, format_args!("{e}"));
    out.0
}

impl fmt::Display for Expr {
    /// Prints in the parser's syntax with the parentheses precedence needs.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.precedence();
        let wrap = |e: &Expr, min: u8, f: &mut fmt::Formatter<'_>| {
            if e.precedence() < min {
                write!(f, "({e})")
            } else {
                write!(f, "{e}")
            }
        };
        match self {
            Expr::Num(x) => write!(f, "{x}"),
            Expr::Const(n, _) | Expr::Var(n) => write!(f, "{n}"),
            Expr::Neg(a) => {
                write!(f, "-")?;
                wrap(a, p + 1, f)
            }
            Expr::Sum(a, rest) => {
                wrap(a, p, f)?;
                for (op, b) in rest {
                    write!(f, "{}", if *op == AddOp::Add { " + " } else { " - " })?;
                    wrap(b, p + 1, f)?;
                }
                Ok(())
            }
            Expr::Product(a, rest) => {
                wrap(a, p, f)?;
                for (op, b) in rest {
                    write!(f, "{}", if *op == MulOp::Mul { "*" } else { "/" })?;
                    wrap(b, p + 1, f)?;
                }
                Ok(())
            }
            Expr::Pow(a, k) => {
                wrap(a, p + 1, f)?;
                write!(f, "^{k}")
            }
            Expr::Fn(t, a) => {
                let name = if *t == Trig::Sin { "sin" } else { "cos" };
                write!(f, "{name}({a})")
            }
        }
    }
}

/// An expression with variables resolved to slice indices, for allocation-free evaluation.
#[derive(Clone, Debug)]
pub struct CompiledExpr {
    root: Node,
}

#[derive(Clone, Debug)]
enum Node {
    Num(f64),
    Var(u32, u32),
    Neg(Box<Node>),
    /// The first term, then `(subtract?, term)`, left to right.
    Sum(Box<Node>, Vec<(bool, Node)>),
    /// The first factor, then the others (divisions became reciprocal factors), left to right.
    Product(Box<Node>, Vec<Node>),
    Pow(Box<Node>, u32),
    Sin(Box<Node>),
    Cos(Box<Node>),
}

impl CompiledExpr {
    /// Evaluates with `args[i][j]` the value of the `j`-th name of slot `i` given at
    /// compilation. No heap allocation.
    ///
    /// # Panics
    /// If a slice is shorter than the names compiled against.
    #[inline]
    pub fn eval(&self, args: &[&[f64]]) -> f64 {
        eval_node(&self.root, args)
    }
}

fn eval_node(n: &Node, a: &[&[f64]]) -> f64 {
    match n {
        Node::Num(x) => *x,
        Node::Var(i, j) => a[*i as usize][*j as usize],
        Node::Neg(x) => -eval_node(x, a),
        Node::Sum(x, rest) => {
            let mut acc = eval_node(x, a);
            for (sub, y) in rest {
                let v = eval_node(y, a);
                acc = if *sub { acc - v } else { acc + v };
            }
            acc
        }
        Node::Product(x, rest) => {
            let mut acc = eval_node(x, a);
            for y in rest {
                acc *= eval_node(y, a);
            }
            acc
        }
        Node::Pow(x, k) => powu(eval_node(x, a), *k),
        Node::Sin(x) => eval_node(x, a).sin(),
        Node::Cos(x) => eval_node(x, a).cos(),
    }
}

/// A parsed subexpression and its depth: the number of operation nodes on its tree's longest
/// root-to-leaf path (a leaf has depth 0).
type Parsed = (Expr, usize);

struct Parser<'a> {
    text: &'a str,
    context: &'a str,
    scope: &'a Scope,
    pos: usize,
    /// Parentheses and function calls open at `pos` (the parser's recursion depth, in levels).
    nesting: usize,
}

// The recursive path (expr → term → unary → power → primary → expr) keeps its frames small:
// error messages, exponents, divisor checks and leaves are built in separate non-recursive
// functions, so even an unoptimised build parses MAX_EXPR_DEPTH levels in a few hundred KiB.
impl Parser<'_> {
    #[cold]
    #[inline(never)]
    fn err(&self, position: usize, message: String) -> Box<CoreError> {
        let (context, text) = (self.context.to_string(), self.text.to_string());
        Box::new(CoreError::Parse { context, text, position, message })
    }

    #[cold]
    #[inline(never)]
    fn too_deep(&self, at: usize) -> Box<CoreError> {
        self.err(
            at,
            format!(
                "expression nested deeper than the limit MAX_EXPR_DEPTH = {MAX_EXPR_DEPTH} (every operator, sign, \
                 power and sin/cos inside another is a level)"
            ),
        )
    }

    /// The depth of a node over children of depth `child`, refused past [`MAX_EXPR_DEPTH`]
    /// (`at`: where the node starts).
    fn node_depth(&self, child: usize, at: usize) -> Res<usize> {
        if child >= MAX_EXPR_DEPTH {
            return Err(self.too_deep(at));
        }
        Ok(child + 1)
    }

    /// Opens a parenthesis or function call at byte `at`, refusing to nest more than
    /// [`MAX_EXPR_DEPTH`] deep. The check comes before the recursive call, so the parser never
    /// recurses deeper than the limit.
    fn enter(&mut self, at: usize) -> Res<()> {
        if self.nesting >= MAX_EXPR_DEPTH {
            return Err(self.err(
                at,
                format!("parentheses and sin/cos calls nested deeper than the limit MAX_EXPR_DEPTH = {MAX_EXPR_DEPTH}"),
            ));
        }
        self.nesting += 1;
        Ok(())
    }

    fn bytes(&self) -> &[u8] {
        self.text.as_bytes()
    }

    fn skip_ws(&mut self) {
        while self.pos < self.text.len() && self.bytes()[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.bytes().get(self.pos).copied()
    }

    /// The token starting at `pos`, for messages (a name, a number or one character).
    fn token_text(&self, pos: usize) -> String {
        let rest = &self.text[pos..];
        let n = rest
            .char_indices()
            .take_while(|(_, c)| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
            .last()
            .map_or(0, |(i, c)| i + c.len_utf8());
        if n > 0 {
            rest[..n].to_string()
        } else {
            rest.chars().next().map(String::from).unwrap_or_default()
        }
    }

    /// A sum, read in a loop into one flat [`Expr::Sum`] (however many terms).
    fn expr(&mut self) -> Res<Parsed> {
        self.skip_ws();
        let start = self.pos;
        let (first, mut depth) = self.term()?;
        let mut rest = Vec::new();
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.pos += 1;
            let (rhs, d) = self.term()?;
            depth = depth.max(d);
            rest.push((if c == b'+' { AddOp::Add } else { AddOp::Sub }, rhs));
        }
        if rest.is_empty() {
            return Ok((first, depth));
        }
        Ok((Expr::Sum(Box::new(first), rest), self.node_depth(depth, start)?))
    }

    /// A product, read in a loop into one flat [`Expr::Product`].
    fn term(&mut self) -> Res<Parsed> {
        self.skip_ws();
        let start = self.pos;
        let (first, mut depth) = self.unary()?;
        let mut rest = Vec::new();
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.pos += 1;
            let after_op = self.pos;
            self.skip_ws();
            let at = self.pos;
            let (rhs, d) = self.unary()?;
            depth = depth.max(d);
            if c == b'*' {
                rest.push((MulOp::Mul, rhs));
            } else {
                self.check_divisor(&rhs, after_op, at)?;
                rest.push((MulOp::Div, rhs));
            }
        }
        if rest.is_empty() {
            return Ok((first, depth));
        }
        Ok((Expr::Product(Box::new(first), rest), self.node_depth(depth, start)?))
    }

    /// Refuses a divisor (text from `after_op` or `at` to `pos`) that depends on a variable or
    /// is zero or not finite.
    #[inline(never)]
    fn check_divisor(&self, rhs: &Expr, after_op: usize, at: usize) -> Res<()> {
        if let Some(v) = rhs.variables().into_iter().next() {
            return Err(self.err(
                at,
                format!(
                    "division by `{}`, which depends on the variable `{v}`; only division by constants is allowed",
                    self.text[at..self.pos].trim()
                ),
            ));
        }
        let d = rhs.eval_in(&|_| None)?;
        if d == 0.0 || !d.is_finite() {
            return Err(self.err(at, format!("division by `{}`, which is {d}", self.text[after_op..self.pos].trim())));
        }
        Ok(())
    }

    /// Signs, read in a loop: each `-` adds an [`Expr::Neg`] level, a `+` adds nothing.
    fn unary(&mut self) -> Res<Parsed> {
        let mut signs = Vec::new();
        loop {
            match self.peek() {
                Some(b'-') => {
                    // Each sign is a level above what follows: refuse a run of them at once.
                    if signs.len() >= MAX_EXPR_DEPTH {
                        return Err(self.too_deep(self.pos));
                    }
                    signs.push(self.pos);
                    self.pos += 1;
                }
                Some(b'+') => self.pos += 1,
                _ => break,
            }
        }
        let (mut e, mut depth) = self.power()?;
        for &at in signs.iter().rev() {
            depth = self.node_depth(depth, at)?;
            e = Expr::Neg(Box::new(e));
        }
        Ok((e, depth))
    }

    fn power(&mut self) -> Res<Parsed> {
        self.skip_ws();
        let start = self.pos;
        let (base, depth) = self.primary()?;
        if self.peek() != Some(b'^') {
            return Ok((base, depth));
        }
        self.pos += 1;
        let k = self.exponent()?;
        Ok((Expr::Pow(Box::new(base), k), self.node_depth(depth, start)?))
    }

    /// The integer after `^`, at most [`MAX_DEGREE`]; a further `^` is refused.
    #[inline(never)]
    fn exponent(&mut self) -> Res<u32> {
        self.skip_ws();
        let at = self.pos;
        let digits = self.bytes()[at..].iter().take_while(|b| b.is_ascii_digit()).count();
        let next = self.bytes().get(at + digits).copied();
        if digits == 0 || matches!(next, Some(b'.' | b'e' | b'E')) || next.is_some_and(|b| b.is_ascii_alphabetic()) {
            let tok = if at < self.text.len() { self.token_text(at) } else { "end of expression".into() };
            return Err(self.err(at, format!("exponent must be a non-negative integer, found `{tok}`")));
        }
        let k: u32 = self.text[at..at + digits].parse().ok().filter(|k| *k <= MAX_DEGREE).ok_or_else(|| {
            self.err(
                at,
                format!("exponent `{}` is above the limit MAX_DEGREE = {MAX_DEGREE}", &self.text[at..at + digits]),
            )
        })?;
        self.pos = at + digits;
        if self.peek() == Some(b'^') {
            return Err(self.err(self.pos, "chained `^`; use parentheses, e.g. (x^2)^3".into()));
        }
        Ok(k)
    }

    /// A parenthesised expression, a function call (the two recursive cases) or a leaf.
    fn primary(&mut self) -> Res<Parsed> {
        let Some(c) = self.peek() else {
            return Err(self.err(self.text.len(), "unexpected end of expression".into()));
        };
        let start = self.pos;
        if c == b'(' {
            self.enter(start)?;
            self.pos += 1;
            let e = self.expr()?;
            if self.peek() != Some(b')') {
                return Err(self.err(start, "unclosed `(`".into()));
            }
            self.pos += 1;
            self.nesting -= 1;
            return Ok(e);
        }
        if let Some((f, open)) = self.function()? {
            self.enter(start)?;
            self.pos = open + 1;
            let (arg, depth) = self.expr()?;
            if self.peek() != Some(b')') {
                return Err(self.unclosed_call(f, open));
            }
            self.pos += 1;
            self.nesting -= 1;
            return Ok((Expr::Fn(f, Box::new(arg)), self.node_depth(depth, start)?));
        }
        Ok((self.leaf()?, 0))
    }

    #[cold]
    #[inline(never)]
    fn unclosed_call(&self, f: Trig, open: usize) -> Box<CoreError> {
        let name = if f == Trig::Sin { "sin" } else { "cos" };
        self.err(open, format!("unclosed `(` of `{name}`"))
    }

    /// If a name followed by `(` starts at `pos`: the function (unknown names are an error) and
    /// the position of the `(`; `pos` is unchanged either way.
    #[inline(never)]
    fn function(&mut self) -> Res<Option<(Trig, usize)>> {
        let start = self.pos;
        let b = self.bytes();
        if !(b[start].is_ascii_alphabetic() || b[start] == b'_') {
            return Ok(None);
        }
        let len = b[start..].iter().take_while(|b| b.is_ascii_alphanumeric() || **b == b'_').count();
        let name = &self.text[start..start + len];
        self.pos = start + len;
        let call = self.peek() == Some(b'(');
        let open = self.pos;
        self.pos = start;
        if !call {
            return Ok(None);
        }
        match name {
            "sin" => Ok(Some((Trig::Sin, open))),
            "cos" => Ok(Some((Trig::Cos, open))),
            _ => Err(self.err(start, format!("unknown function `{name}` (only sin and cos are supported)"))),
        }
    }

    /// A number, variable or constant at `pos` (not a function call).
    #[inline(never)]
    fn leaf(&mut self) -> Res<Expr> {
        let start = self.pos;
        let c = self.bytes()[start];
        if c.is_ascii_digit() || c == b'.' {
            return self.number();
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let len = self.bytes()[start..].iter().take_while(|b| b.is_ascii_alphanumeric() || **b == b'_').count();
            let name = &self.text[start..start + len];
            self.pos = start + len;
            if self.scope.variables.iter().any(|v| v == name) {
                return Ok(Expr::Var(name.to_string()));
            }
            if let Some(v) = self.scope.constant(name) {
                return Ok(Expr::Const(name.to_string(), v));
            }
            if name == "sin" || name == "cos" {
                return Err(self.err(start, format!("`{name}` needs an argument in parentheses")));
            }
            let mut known: Vec<&str> = self.scope.variables.iter().map(String::as_str).collect();
            known.extend(self.scope.constants.iter().map(|(n, _)| n.as_str()));
            return Err(self.err(start, format!("unknown variable `{name}` (known: {})", known.join(", "))));
        }
        let tok = self.token_text(start);
        Err(self.err(start, format!("unexpected `{tok}`")))
    }

    fn number(&mut self) -> Res<Expr> {
        let start = self.pos;
        let b = self.bytes();
        let mut i = start;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            i += 1;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                while j < b.len() && b[j].is_ascii_digit() {
                    j += 1;
                }
                i = j;
            }
        }
        let text = &self.text[start..i];
        let x: f64 =
            text.parse().map_err(|_| self.err(start, format!("malformed number `{}`", self.token_text(start))))?;
        if !x.is_finite() {
            return Err(self.err(start, format!("number `{text}` is not finite")));
        }
        self.pos = i;
        if let Some(c) = self.bytes().get(i) {
            if c.is_ascii_alphabetic() || *c == b'_' {
                return Err(self.err(
                    i,
                    format!("unexpected `{}` after the number `{text}` (write `*` to multiply)", self.token_text(i)),
                ));
            }
        }
        Ok(Expr::Num(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interval::NamedBox;

    fn scope() -> Scope {
        Scope::new(&["theta", "omega", "u", "v", "d"], &[("l".to_string(), 0.3)])
    }

    fn parse(s: &str) -> Result<Expr> {
        Expr::parse(s, "test", &scope())
    }

    fn at(e: &Expr, theta: f64, omega: f64) -> f64 {
        e.eval(&|n| match n {
            "theta" => Some(theta),
            "omega" => Some(omega),
            "u" => Some(0.5),
            "v" => Some(2.0),
            "d" => Some(-0.01),
            _ => None,
        })
        .unwrap()
    }

    #[test]
    fn parses_and_evaluates() {
        let cases: [(&str, f64); 10] = [
            ("omega - 0.2*sin(theta)", 0.7 - 0.2 * 0.3f64.sin()),
            ("sin(theta) + u", 0.3f64.sin() + 0.5),
            ("-theta^2", -0.09),
            ("2^3*theta", 2.4),
            ("1e-3*omega + .5 - 2.5E+1", 0.0007 + 0.5 - 25.0),
            ("v/l*u", 2.0 / 0.3 * 0.5),
            ("theta / (2*l)", 0.3 / 0.6),
            ("cos(theta + omega)^2 - -1", 1.0f64.cos().powi(2) + 1.0),
            ("v*sin(theta) + v*cos(theta)*d", 2.0 * 0.3f64.sin() - 0.02 * 0.3f64.cos()),
            ("pi*(theta - omega)", std::f64::consts::PI * -0.4),
        ];
        for (s, want) in cases {
            let e = parse(s).unwrap();
            assert!((at(&e, 0.3, 0.7) - want).abs() < 1e-12, "{s}: {} vs {want}", at(&e, 0.3, 0.7));
            // Display re-parses to the same value.
            let again = parse(&e.to_string()).unwrap();
            assert!((at(&again, 0.3, 0.7) - want).abs() < 1e-12, "{s} -> {e}");
            // Compiled evaluation agrees.
            let c = e.compile(&[&["theta", "omega"][..], &["u", "v", "d"][..]]).unwrap();
            assert!((c.eval(&[&[0.3, 0.7], &[0.5, 2.0, -0.01]]) - want).abs() < 1e-12);
        }
        let e = parse("omega - 0.2*sin(theta)").unwrap();
        assert_eq!(e.variables().into_iter().collect::<Vec<_>>(), vec!["omega", "theta"]);
    }

    #[test]
    fn polynomials_and_taylor_models() {
        let e = parse("(theta + 2*omega)^2/4 - l*u").unwrap();
        let p = e.to_polynomial().unwrap();
        assert!(
            (p.eval_named(&[("theta", 0.3), ("omega", 0.7), ("u", 0.5)]).unwrap() - at(&e, 0.3, 0.7)).abs() < 1e-12
        );
        let trig = parse("sin(theta)*omega").unwrap();
        assert!(trig.to_polynomial().is_err());
        let dom = NamedBox::new().with("theta", -0.5, 0.5).unwrap().with("omega", -1.0, 1.0).unwrap();
        let ctx = TaylorContext::new(dom, 3);
        let tm = trig.to_taylor(&ctx, &[]).unwrap();
        for i in 0..=40 {
            for j in 0..=40 {
                let (t, w) = (-0.5 + i as f64 / 40.0, -1.0 + 2.0 * j as f64 / 40.0);
                let err = at(&trig, t, w) - tm.poly.eval_named(&[("theta", t), ("omega", w)]).unwrap();
                assert!(tm.remainder.contains(err));
            }
        }
        // Substitution theta -> theta_r + e.
        let sub = TaylorModel::exact(Polynomial::var("theta_r") + Polynomial::var("e"));
        let dom = NamedBox::new().with("theta_r", -0.3, 0.3).unwrap().with("e", -0.2, 0.2).unwrap();
        let tm = parse("sin(theta)").unwrap().to_taylor(&TaylorContext::new(dom, 3), &[("theta", sub)]).unwrap();
        let err = 0.4f64.sin() - tm.poly.eval_named(&[("theta_r", 0.25), ("e", 0.15)]).unwrap();
        assert!(tm.remainder.contains(err));
    }

    #[test]
    fn errors_name_the_text_and_position() {
        let cases = [
            ("omega - 0.2*sin(theta", "unclosed", 15),
            ("omega + foo", "unknown variable `foo`", 8),
            ("omega / theta", "variable `theta`", 8),
            ("omega / (2*u + 1)", "variable `u`", 8),
            ("theta^-1", "non-negative integer", 6),
            ("theta^1.5", "non-negative integer", 6),
            ("tan(theta)", "unknown function `tan`", 0),
            ("2theta", "write `*`", 1),
            ("omega +", "end of expression", 7),
            ("", "empty", 0),
            ("omega ) ", "unexpected `)`", 6),
            ("theta / 0", "which is 0", 8),
            ("1e999", "not finite", 0),
            ("theta^2^2", "chained", 7),
            ("sin theta", "needs an argument", 0),
        ];
        for (text, msg, pos) in cases {
            match parse(text) {
                Err(CoreError::Parse { position, message, text: t, context }) => {
                    assert!(message.contains(msg), "{text}: {message}");
                    assert_eq!(position, pos, "{text}: {message}");
                    assert_eq!(t, text);
                    assert_eq!(context, "test");
                }
                other => panic!("{text}: expected a parse error, got {other:?}"),
            }
        }
    }

    #[test]
    fn garbage_never_panics() {
        let garbage = [
            "((((",
            "))))",
            "*",
            "^",
            "sin(",
            "cos()",
            "1..2",
            "1e",
            "e1",
            "θ + 1",
            "x@y",
            "--",
            "+-+-1",
            "sin(sin(sin(",
            "\u{0}",
            "1/",
            "1/(",
            "é",
            "omega*",
            "(omega))",
            "9999999999999999999999^2",
            "theta^99999999999",
        ];
        for g in garbage {
            let _ = parse(g);
        }
        assert!(parse("--omega").is_ok());
    }
}
