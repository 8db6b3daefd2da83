//! Printing: [`Expr`]'s `Display`, in the parser's syntax with the parentheses precedence
//! needs (so a printed expression parses back to the same value), and the capped excerpt that
//! error messages quote. A file of its own: the output syntax changes apart from the passes.

use super::ast::{AddOp, Expr, MulOp, Trig};
use std::fmt;

impl Expr {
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

/// Longest rendering of a subexpression an error message quotes (in bytes, then `…`).
const EXCERPT_LEN: usize = 80;

/// The expression printed, cut after about [`EXCERPT_LEN`] bytes (printing stops there, so
/// quoting a huge expression costs nothing).
pub(super) fn excerpt(e: &Expr) -> String {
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
