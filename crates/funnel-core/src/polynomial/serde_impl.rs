//! JSON form of DESIGN §4.1: `{"vars": [...], "terms": [[[exponents...], coefficient], ...]}`.

use super::Polynomial;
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
        Polynomial::from_terms(j.vars, j.terms).map_err(serde::de::Error::custom)
    }
}
