//! Expressions as polynomials ([`Expr::to_polynomial`]) and as Taylor models over a domain
//! ([`Expr::to_taylor`], [`Expr::to_taylor_with`]): the forms the error dynamics and the
//! synthesis compute with. A file of its own: it follows the polynomial and Taylor-model
//! arithmetic and their degree and size limits, which neither evaluation nor parsing touch.

use super::ast::{AddOp, Expr, MulOp, Res, Trig};
use super::display::excerpt;
use super::eval::{add_f64, mul_f64};
use crate::error::{CoreError, Result};
use crate::polynomial::Polynomial;
use crate::taylor::{TaylorContext, TaylorModel};

impl Expr {
    /// The expression as a polynomial; fails with [`CoreError::Domain`] if it contains `sin`
    /// or `cos` (use [`Expr::to_taylor`]), and with [`CoreError::DegreeLimit`] (or
    /// [`CoreError::ProductLimit`]) naming the subexpression whose product or power passes
    /// [`MAX_DEGREE`] (or [`crate::polynomial::MAX_PRODUCT_TERMS`]).
    ///
    /// [`MAX_DEGREE`]: crate::polynomial::MAX_DEGREE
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
