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
//!
//! [`CoreError::Parse`]: crate::CoreError::Parse
//! [`CoreError::DegreeLimit`]: crate::CoreError::DegreeLimit

mod ast;
mod compiled;
mod convert;
mod display;
mod eval;
mod parse;

pub use ast::{AddOp, Expr, MulOp, Scope, Trig};
pub use compiled::CompiledExpr;
pub use parse::{MAX_EXPR_DEPTH, MAX_EXPR_LEN};

#[cfg(test)]
mod tests;
