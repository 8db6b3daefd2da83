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

use crate::error::{CoreError, Result};
use crate::polynomial::Polynomial;
use crate::taylor::{TaylorContext, TaylorModel};
use std::collections::BTreeSet;
use std::fmt;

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

/// An expression tree.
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
    /// `a + b`.
    Add(Box<Expr>, Box<Expr>),
    /// `a − b`.
    Sub(Box<Expr>, Box<Expr>),
    /// `a · b`.
    Mul(Box<Expr>, Box<Expr>),
    /// `a / b`, `b` free of variables (checked by the parser).
    Div(Box<Expr>, Box<Expr>),
    /// `aᵏ`.
    Pow(Box<Expr>, u32),
    /// `sin a` or `cos a`.
    Fn(Trig, Box<Expr>),
}

impl Expr {
    /// Parses `text`. `context` (e.g. "dynamics of `omega`") labels errors; names must be in
    /// `scope`.
    pub fn parse(text: &str, context: &str, scope: &Scope) -> Result<Expr> {
        let mut p = Parser { text, context, scope, pos: 0 };
        p.skip_ws();
        if p.pos >= text.len() {
            return Err(p.err(0, "empty expression".into()));
        }
        let e = p.expr()?;
        p.skip_ws();
        if p.pos < text.len() {
            let tok = p.token_text(p.pos);
            return Err(p.err(p.pos, format!("unexpected `{tok}`")));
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
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                a.occurs_outside_trig(name) || b.occurs_outside_trig(name)
            }
        }
    }

    fn visit(&self, f: &mut impl FnMut(&Expr)) {
        f(self);
        match self {
            Expr::Num(_) | Expr::Const(..) | Expr::Var(_) => {}
            Expr::Neg(a) | Expr::Pow(a, _) | Expr::Fn(_, a) => a.visit(f),
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                a.visit(f);
                b.visit(f)
            }
        }
    }

    /// Exact evaluation (real `sin`/`cos`) with variable values from `value`.
    pub fn eval(&self, value: &dyn Fn(&str) -> Option<f64>) -> Result<f64> {
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => *x,
            Expr::Var(v) => value(v).ok_or_else(|| CoreError::MissingVariable(v.clone()))?,
            Expr::Neg(a) => -a.eval(value)?,
            Expr::Add(a, b) => a.eval(value)? + b.eval(value)?,
            Expr::Sub(a, b) => a.eval(value)? - b.eval(value)?,
            Expr::Mul(a, b) => a.eval(value)? * b.eval(value)?,
            Expr::Div(a, b) => a.eval(value)? / b.eval(value)?,
            Expr::Pow(a, k) => a.eval(value)?.powi(*k as i32),
            Expr::Fn(Trig::Sin, a) => a.eval(value)?.sin(),
            Expr::Fn(Trig::Cos, a) => a.eval(value)?.cos(),
        })
    }

    /// Compiles for allocation-free evaluation. Variable `v` is looked up in `slots`: the value
    /// of the `j`-th name of `slots[i]` is `args[i][j]` at evaluation ([`CompiledExpr::eval`]).
    pub fn compile<S: AsRef<str>>(&self, slots: &[&[S]]) -> Result<CompiledExpr> {
        Ok(CompiledExpr { root: self.node(slots)? })
    }

    fn node<S: AsRef<str>>(&self, slots: &[&[S]]) -> Result<Node> {
        let b = |e: &Expr| e.node(slots).map(Box::new);
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => Node::Num(*x),
            Expr::Var(v) => {
                let found = slots
                    .iter()
                    .enumerate()
                    .find_map(|(i, names)| names.iter().position(|n| n.as_ref() == v).map(|j| (i as u32, j as u32)));
                let (slot, idx) = found.ok_or_else(|| CoreError::MissingVariable(v.clone()))?;
                Node::Var(slot, idx)
            }
            Expr::Neg(a) => Node::Neg(b(a)?),
            Expr::Add(x, y) => Node::Add(b(x)?, b(y)?),
            Expr::Sub(x, y) => Node::Sub(b(x)?, b(y)?),
            Expr::Mul(x, y) => Node::Mul(b(x)?, b(y)?),
            Expr::Div(x, y) => Node::Mul(b(x)?, Box::new(Node::Num(1.0 / y.eval(&|_| None)?))),
            Expr::Pow(a, k) => Node::Pow(b(a)?, *k as i32),
            Expr::Fn(Trig::Sin, a) => Node::Sin(b(a)?),
            Expr::Fn(Trig::Cos, a) => Node::Cos(b(a)?),
        })
    }

    /// The expression as a polynomial; fails with [`CoreError::Domain`] if it contains `sin`
    /// or `cos` (use [`Expr::to_taylor`]).
    pub fn to_polynomial(&self) -> Result<Polynomial> {
        let b = |e: &Expr| e.to_polynomial();
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => Polynomial::constant(*x),
            Expr::Var(v) => Polynomial::var(v),
            Expr::Neg(a) => -b(a)?,
            Expr::Add(x, y) => b(x)? + b(y)?,
            Expr::Sub(x, y) => b(x)? - b(y)?,
            Expr::Mul(x, y) => b(x)? * b(y)?,
            Expr::Div(x, y) => b(x)? * (1.0 / y.eval(&|_| None)?),
            Expr::Pow(a, k) => b(a)?.pow(*k),
            Expr::Fn(..) => {
                return Err(CoreError::Domain(format!(
                    "`{self}` is not a polynomial; it needs a Taylor model over a domain"
                )))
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
    pub fn to_taylor_with(
        &self,
        ctx: &TaylorContext,
        subs: &[(&str, TaylorModel)],
        trig: &mut dyn FnMut(Trig, &TaylorModel) -> Result<TaylorModel>,
    ) -> Result<TaylorModel> {
        if self.is_constant() {
            return Ok(TaylorModel::constant(self.eval(&|_| None)?));
        }
        Ok(match self {
            Expr::Num(x) | Expr::Const(_, x) => TaylorModel::constant(*x),
            Expr::Var(v) => match subs.iter().find(|(n, _)| n == v) {
                Some((_, tm)) => tm.clone(),
                None => TaylorModel::var(v),
            },
            Expr::Neg(a) => a.to_taylor_with(ctx, subs, trig)?.neg(),
            Expr::Add(x, y) => x.to_taylor_with(ctx, subs, trig)?.add(&y.to_taylor_with(ctx, subs, trig)?),
            Expr::Sub(x, y) => x.to_taylor_with(ctx, subs, trig)?.sub(&y.to_taylor_with(ctx, subs, trig)?),
            Expr::Mul(x, y) => {
                let a = x.to_taylor_with(ctx, subs, trig)?;
                let b = y.to_taylor_with(ctx, subs, trig)?;
                ctx.mul(&a, &b)?
            }
            Expr::Div(x, y) => x.to_taylor_with(ctx, subs, trig)?.scale(1.0 / y.eval(&|_| None)?),
            Expr::Pow(a, k) => ctx.pow(&a.to_taylor_with(ctx, subs, trig)?, *k)?,
            Expr::Fn(f, a) => {
                let arg = a.to_taylor_with(ctx, subs, trig)?;
                trig(*f, &arg)?
            }
        })
    }

    fn precedence(&self) -> u8 {
        match self {
            Expr::Add(..) | Expr::Sub(..) => 1,
            Expr::Mul(..) | Expr::Div(..) => 2,
            Expr::Neg(_) => 3,
            Expr::Pow(..) => 4,
            _ => 5,
        }
    }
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
            Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) => {
                let op = match self {
                    Expr::Add(..) => " + ",
                    Expr::Sub(..) => " - ",
                    Expr::Mul(..) => "*",
                    _ => "/",
                };
                wrap(a, p, f)?;
                write!(f, "{op}")?;
                wrap(b, p + 1, f)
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
    Add(Box<Node>, Box<Node>),
    Sub(Box<Node>, Box<Node>),
    Mul(Box<Node>, Box<Node>),
    Pow(Box<Node>, i32),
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
        Node::Add(x, y) => eval_node(x, a) + eval_node(y, a),
        Node::Sub(x, y) => eval_node(x, a) - eval_node(y, a),
        Node::Mul(x, y) => eval_node(x, a) * eval_node(y, a),
        Node::Pow(x, k) => eval_node(x, a).powi(*k),
        Node::Sin(x) => eval_node(x, a).sin(),
        Node::Cos(x) => eval_node(x, a).cos(),
    }
}

struct Parser<'a> {
    text: &'a str,
    context: &'a str,
    scope: &'a Scope,
    pos: usize,
}

impl Parser<'_> {
    fn err(&self, position: usize, message: String) -> CoreError {
        CoreError::Parse { context: self.context.to_string(), text: self.text.to_string(), position, message }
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

    fn expr(&mut self) -> Result<Expr> {
        let mut lhs = self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.pos += 1;
            let rhs = self.term()?;
            lhs = if c == b'+' {
                Expr::Add(Box::new(lhs), Box::new(rhs))
            } else {
                Expr::Sub(Box::new(lhs), Box::new(rhs))
            };
        }
        Ok(lhs)
    }

    fn term(&mut self) -> Result<Expr> {
        let mut lhs = self.unary()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.pos += 1;
            let start = self.pos;
            self.skip_ws();
            let at = self.pos;
            let rhs = self.unary()?;
            if c == b'*' {
                lhs = Expr::Mul(Box::new(lhs), Box::new(rhs));
            } else {
                if let Some(v) = rhs.variables().into_iter().next() {
                    return Err(self.err(
                        at,
                        format!(
                            "division by `{}`, which depends on the variable `{v}`; only division by constants is allowed",
                            self.text[at..self.pos].trim()
                        ),
                    ));
                }
                let d = rhs.eval(&|_| None)?;
                if d == 0.0 || !d.is_finite() {
                    return Err(
                        self.err(at, format!("division by `{}`, which is {d}", self.text[start..self.pos].trim()))
                    );
                }
                lhs = Expr::Div(Box::new(lhs), Box::new(rhs));
            }
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Expr> {
        match self.peek() {
            Some(b'-') => {
                self.pos += 1;
                Ok(Expr::Neg(Box::new(self.unary()?)))
            }
            Some(b'+') => {
                self.pos += 1;
                self.unary()
            }
            _ => self.power(),
        }
    }

    fn power(&mut self) -> Result<Expr> {
        let base = self.primary()?;
        if self.peek() != Some(b'^') {
            return Ok(base);
        }
        self.pos += 1;
        self.skip_ws();
        let at = self.pos;
        let digits = self.bytes()[at..].iter().take_while(|b| b.is_ascii_digit()).count();
        let next = self.bytes().get(at + digits).copied();
        if digits == 0 || matches!(next, Some(b'.' | b'e' | b'E')) || next.is_some_and(|b| b.is_ascii_alphabetic()) {
            let tok = if at < self.text.len() { self.token_text(at) } else { "end of expression".into() };
            return Err(self.err(at, format!("exponent must be a non-negative integer, found `{tok}`")));
        }
        let k: u32 = self.text[at..at + digits].parse().ok().filter(|k| *k <= 64).ok_or_else(|| {
            self.err(at, format!("exponent `{}` is too large (at most 64)", &self.text[at..at + digits]))
        })?;
        self.pos = at + digits;
        if self.peek() == Some(b'^') {
            return Err(self.err(self.pos, "chained `^`; use parentheses, e.g. (x^2)^3".into()));
        }
        Ok(Expr::Pow(Box::new(base), k))
    }

    fn primary(&mut self) -> Result<Expr> {
        let Some(c) = self.peek() else {
            return Err(self.err(self.text.len(), "unexpected end of expression".into()));
        };
        let start = self.pos;
        if c == b'(' {
            self.pos += 1;
            let e = self.expr()?;
            if self.peek() != Some(b')') {
                return Err(self.err(start, "unclosed `(`".into()));
            }
            self.pos += 1;
            return Ok(e);
        }
        if c.is_ascii_digit() || c == b'.' {
            return self.number();
        }
        if c.is_ascii_alphabetic() || c == b'_' {
            let len = self.bytes()[start..].iter().take_while(|b| b.is_ascii_alphanumeric() || **b == b'_').count();
            let name = &self.text[start..start + len];
            self.pos = start + len;
            if self.peek() == Some(b'(') {
                let f = match name {
                    "sin" => Trig::Sin,
                    "cos" => Trig::Cos,
                    _ => {
                        return Err(
                            self.err(start, format!("unknown function `{name}` (only sin and cos are supported)"))
                        )
                    }
                };
                let open = self.pos;
                self.pos += 1;
                let arg = self.expr()?;
                if self.peek() != Some(b')') {
                    return Err(self.err(open, format!("unclosed `(` of `{name}`")));
                }
                self.pos += 1;
                return Ok(Expr::Fn(f, Box::new(arg)));
            }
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

    fn number(&mut self) -> Result<Expr> {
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
