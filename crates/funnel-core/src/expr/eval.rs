//! The values of an expression: exact evaluation at a point ([`Expr::eval`], real `sin`/`cos`)
//! and an enclosure of its values over a box ([`Expr::eval_interval`]). A file of its own: the
//! arithmetic of the operators on numbers and on intervals; the parser (constant divisors), the
//! compiler and the Taylor models reuse the exact one for constant subexpressions.

use super::ast::{AddOp, Expr, MulOp, Res, Trig};
use crate::error::{CoreError, Result};
use crate::interval::Interval;
use crate::polynomial::powu;

/// `a ± b`, the step of a sum.
pub(super) fn add_f64(op: AddOp, a: f64, b: f64) -> f64 {
    match op {
        AddOp::Add => a + b,
        AddOp::Sub => a - b,
    }
}

/// `a ·/ b`, the step of a product.
pub(super) fn mul_f64(op: MulOp, a: f64, b: f64) -> f64 {
    match op {
        MulOp::Mul => a * b,
        MulOp::Div => a / b,
    }
}

impl Expr {
    /// Exact evaluation (real `sin`/`cos`) with variable values from `value`.
    pub fn eval(&self, value: &dyn Fn(&str) -> Option<f64>) -> Result<f64> {
        self.eval_in(value).map_err(|e| *e)
    }

    pub(super) fn eval_in(&self, value: &dyn Fn(&str) -> Option<f64>) -> Res<f64> {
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
}
