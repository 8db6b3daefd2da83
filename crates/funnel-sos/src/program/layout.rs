//! The fingerprint of a program's layout ([`SosProgram::layout_digest`]): what a stored point of
//! decision values must belong to before the certificate check can read it.

use super::records::{SosProgram, VarKind};
use std::fmt::Write;

impl SosProgram {
    /// A digest (`sha256:…`) of the program's layout: every decision variable's name and kind,
    /// every parameter's name, every Gram block's name, variables and monomial basis, every
    /// constraint's name and kind. It does not cover the data (coefficients, parameter values):
    /// a point stored with one program is checked against another with the same layout, whose
    /// data the check then reads as they are.
    pub fn layout_digest(&self) -> String {
        let mut text = String::new();
        for v in &self.vars {
            let kind = match v.kind {
                VarKind::Scalar => "s".to_string(),
                VarKind::Coefficient => "c".to_string(),
                VarKind::Gram(g) => format!("g{g}"),
            };
            let _ = writeln!(text, "var {kind} {}", v.name);
        }
        for p in &self.params {
            let _ = writeln!(text, "param {}", p.name);
        }
        for g in &self.grams {
            let basis: Vec<String> = g.basis.iter().map(|m| format!("{:?}", m.exponents())).collect();
            let _ =
                writeln!(text, "gram {} {} [{}] {:?} {}", g.name, g.first, g.vars.join(","), g.origin, basis.join(" "));
        }
        for s in &self.sos {
            let _ = writeln!(text, "sos {} {:?}", s.name, s.grams);
        }
        for e in &self.equalities {
            let _ = writeln!(text, "eq {}", e.name);
        }
        for s in &self.scalars {
            let _ = writeln!(text, "scalar {} {:?}", s.name, s.kind);
        }
        let _ = writeln!(text, "margin {:?}", self.gram_margin.map(|(v, s)| (v.index(), s)));
        funnel_core::digest::sha256_hex(text.as_bytes())
    }
}
