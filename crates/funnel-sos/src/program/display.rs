//! Text of bases for messages and reports: a monomial (`1` for the constant) and the
//! polynomials `b_k = Σ_a W_ak m_a` of a reduced basis.

use super::gram::{FaceBasis, Gram};
use funnel_core::Monomial;
use num_traits::{One, Signed, Zero};

pub(crate) fn display_mono(m: &Monomial, vars: &[String]) -> String {
    let s = m.display(vars);
    if s.is_empty() {
        "1".into()
    } else {
        s
    }
}

/// The basis polynomials `b_k = Σ_a W_ak m_a` as text.
pub(crate) fn basis_strings(gram: &Gram, face: &FaceBasis) -> Vec<String> {
    (0..face.order())
        .map(|k| {
            let mut s = String::new();
            for (a, row) in face.w.iter().enumerate() {
                let c = &row[k];
                if c.is_zero() {
                    continue;
                }
                let mono = display_mono(&gram.basis[a], &gram.vars);
                let mag = c.abs();
                let sign = if c.is_negative() { "-" } else { "+" };
                if s.is_empty() {
                    s.push_str(if c.is_negative() { "-" } else { "" });
                } else {
                    s.push_str(&format!(" {sign} "));
                }
                if mag.is_one() {
                    s.push_str(&mono);
                } else if mono == "1" {
                    s.push_str(&mag.to_string());
                } else {
                    s.push_str(&format!("{mag}*{mono}"));
                }
            }
            s
        })
        .collect()
}
