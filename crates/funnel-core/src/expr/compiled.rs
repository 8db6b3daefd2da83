//! Compiled evaluation: [`Expr::compile`] resolves the variable names to slice indices once, so
//! that [`CompiledExpr::eval`] evaluates with no name lookup and no heap allocation, as the
//! simulations need it at every integration step. A file of its own: the compiled tree and its
//! evaluator change with how fast expressions evaluate, not with what they mean.

use super::ast::{AddOp, Expr, MulOp, Res, Trig};
use crate::error::{CoreError, Result};
use crate::polynomial::powu;

impl Expr {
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
