//! The parser: text to [`Expr`] by the module's grammar, names resolved against a [`Scope`],
//! and the limits it enforces ([`MAX_EXPR_DEPTH`], [`MAX_EXPR_LEN`], exponents up to
//! [`MAX_DEGREE`]), each refusal a [`CoreError::Parse`] naming the text and the position. A
//! file of its own: the accepted syntax and its messages change apart from what an expression
//! means.

use super::ast::{AddOp, Expr, MulOp, Res, Scope, Trig};
use crate::error::{CoreError, Result};
use crate::polynomial::MAX_DEGREE;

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
