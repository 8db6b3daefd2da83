//! JSON form: `{"vars": [...], "terms": [[[exponents...], coefficient], ...]}` (the format of
//! polynomials in generator files; see `docs/GUIDE.md`).
//!
//! Reading checks everything a file could get wrong: duplicate names, exponent vectors whose
//! length differs from `vars`, non-finite coefficients, exponents that are not `u32` (serde),
//! and monomials of total degree above [`MAX_DEGREE`]. JSON nesting is bounded by serde_json's
//! recursion limit (128), so a deeply nested file is an error, not a stack overflow.

use super::{Polynomial, MAX_DEGREE};
use crate::error::CoreError;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PolynomialJson {
    vars: Vec<String>,
    terms: Vec<(Vec<u32>, f64)>,
}

impl Serialize for Polynomial {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        PolynomialJson {
            vars: self.vars.clone(),
            terms: self.terms().map(|(m, c)| (m.exponents().to_vec(), c)).collect(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Polynomial {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let j = PolynomialJson::deserialize(d)?;
        for (exps, _) in &j.terms {
            // Summed in u64: the exponents of a hostile file may overflow a u32 sum.
            let degree: u64 = exps.iter().map(|&k| u64::from(k)).sum();
            if degree > u64::from(MAX_DEGREE) {
                let e = CoreError::DegreeLimit {
                    what: format!("the monomial {exps:?} of the polynomial over {:?}", j.vars),
                    degree,
                    limit: MAX_DEGREE,
                };
                return Err(serde::de::Error::custom(e));
            }
        }
        Polynomial::from_terms(j.vars, j.terms).map_err(serde::de::Error::custom)
    }
}
