//! System specs in TOML: the file format of a system (docs/GUIDE.md).
//!
//! ```toml
//! [system]
//! name = "pendulum"
//! states = ["theta", "omega"]
//! inputs = ["u"]
//! disturbances = []
//! error = "difference"            # or "planar_vehicle"
//! [system.constants]              # optional, usable in expressions
//! g = 1.0
//! [system.dynamics]
//! theta = "omega - 0.2*sin(theta)"
//! omega = "g*sin(theta) + u"
//! [system.bounds]                 # inputs and disturbances
//! u = [-1.15, 1.15]
//! [reference]
//! states = ["theta_r", "omega_r"]
//! inputs = ["u_r"]
//! [reference.dynamics]
//! theta_r = "omega_r"
//! omega_r = "u_r"
//! ```
//!
//! Unknown keys inside `[system]` and `[reference]` are errors naming them; other top-level
//! tables (e.g. `[synthesis]`) are kept raw in [`Spec::extra`] for later stages.
//!
//! Variable names must not look like the names the error dynamics give their own variables
//! (`reserved_name`): `w_0, w_1, …` for the Taylor remainders, `dw_e_…` for the lumped
//! remainders of one equation, and names starting with `__` (internal temporaries). A
//! reference state called `w_0` would otherwise be confused with the first remainder.

use crate::error::{CoreError, Result};
use crate::interval::{Interval, NamedBox};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How tracking errors are formed from true and reference states.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorMapKind {
    /// `e = x − x_r`.
    Difference,
    /// A vehicle in the plane: the position errors in the reference's frame,
    /// `e_along = t(θ_r)·Δp`, `e_cross = n(θ_r)·Δp` ([`crate::frame`]: the position states, the
    /// heading θ and its convention, declared or recognised), `e_θ = wrap(θ − θ_r)`, and
    /// differences for the other states. For the paper's convention (heading from +y,
    /// clockwise) `e_along = sin θ_r Δx + cos θ_r Δy`, `e_cross = cos θ_r Δx − sin θ_r Δy`.
    PlanarVehicle,
}

impl ErrorMapKind {
    /// `"difference"` or `"planar_vehicle"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            ErrorMapKind::Difference => "difference",
            ErrorMapKind::PlanarVehicle => "planar_vehicle",
        }
    }
}

/// The `[system]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SystemSection {
    /// System name.
    pub name: String,
    /// State names, in order.
    pub states: Vec<String>,
    /// Input names, in order.
    #[serde(default)]
    pub inputs: Vec<String>,
    /// Disturbance names, in order.
    #[serde(default)]
    pub disturbances: Vec<String>,
    /// The error map.
    pub error: ErrorMapKind,
    /// Named constants usable in expressions.
    #[serde(default)]
    pub constants: BTreeMap<String, f64>,
    /// One expression per state: `ẋ_i`.
    pub dynamics: BTreeMap<String, String>,
    /// `[lo, hi]` for every input and disturbance.
    #[serde(default)]
    pub bounds: BTreeMap<String, [f64; 2]>,
}

/// The `[reference]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSection {
    /// Reference state names (one per true state, same order).
    pub states: Vec<String>,
    /// Reference input names.
    #[serde(default)]
    pub inputs: Vec<String>,
    /// One expression per reference state.
    pub dynamics: BTreeMap<String, String>,
    /// The frame (`[reference.frame]`): position states, heading and its convention; what is
    /// left out is recognised from the dynamics ([`crate::frame`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<crate::frame::FrameSection>,
}

/// A parsed spec: the system and reference tables, other top-level tables raw, and the text.
#[derive(Clone, Debug, PartialEq)]
pub struct Spec {
    /// `[system]`.
    pub system: SystemSection,
    /// `[reference]`.
    pub reference: ReferenceSection,
    /// Every other top-level table or key (e.g. `[synthesis]`), unparsed.
    pub extra: toml::Table,
    /// The TOML text the spec was read from.
    pub source: String,
}

/// Why `name` may not name a variable of a spec, or `None` if it may: it would clash with a
/// variable the error dynamics introduce (`w_<digits>`: a Taylor remainder; `dw_e_<…>`: the
/// lumped remainders of the equation of an error `e_<…>`), or with an internal temporary
/// (`__<…>`).
pub(crate) fn reserved_name(name: &str) -> Option<&'static str> {
    if name.strip_prefix("w_").is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())) {
        return Some("w_0, w_1, … name the Taylor remainders of the error dynamics");
    }
    if name.starts_with("dw_e_") {
        return Some("dw_e_… names the lumped remainders of an error equation");
    }
    if name.starts_with("__") {
        return Some("names starting with `__` are internal temporaries");
    }
    None
}

impl Spec {
    /// Parses a spec from TOML text. Errors are [`CoreError::Spec`] with the TOML parser's
    /// line and column, or naming the missing/unknown key.
    pub fn from_toml_str(text: &str) -> Result<Spec> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| CoreError::Spec(format!("TOML syntax: {e}")))?;
        let system = table.remove("system").ok_or_else(|| CoreError::Spec("missing table [system]".into()))?;
        let reference = table.remove("reference").ok_or_else(|| CoreError::Spec("missing table [reference]".into()))?;
        let system: SystemSection =
            system.try_into().map_err(|e: toml::de::Error| CoreError::Spec(format!("[system]: {}", e.message())))?;
        let reference: ReferenceSection = reference
            .try_into()
            .map_err(|e: toml::de::Error| CoreError::Spec(format!("[reference]: {}", e.message())))?;
        for (key, names) in [
            ("[system].states", &system.states),
            ("[system].inputs", &system.inputs),
            ("[system].disturbances", &system.disturbances),
            ("[reference].states", &reference.states),
            ("[reference].inputs", &reference.inputs),
        ] {
            if let Some((n, why)) = names.iter().find_map(|n| reserved_name(n).map(|w| (n, w))) {
                return Err(CoreError::Spec(format!("{key}: the name `{n}` is reserved: {why}; rename it")));
            }
        }
        Ok(Spec { system, reference, extra: table, source: text.to_string() })
    }

    /// Reads and parses a spec file.
    pub fn from_file(path: &std::path::Path) -> Result<Spec> {
        let text = crate::error::read_text(path)?;
        Spec::from_toml_str(&text).map_err(|e| match e {
            CoreError::Spec(m) => CoreError::Spec(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// `"line N"` of the entry `key = …` inside the table `[section]` of the source, if found.
    pub fn locate(&self, section: &str, key: &str) -> Option<usize> {
        let mut current = String::new();
        for (i, line) in self.source.lines().enumerate() {
            let t = line.trim();
            if let Some(h) = t.strip_prefix('[') {
                current = h.split(']').next().unwrap_or("").trim().to_string();
                continue;
            }
            if current == section {
                if let Some(rest) = t.strip_prefix(key) {
                    if rest.trim_start().starts_with('=') {
                        return Some(i + 1);
                    }
                }
            }
        }
        None
    }

    /// The box `[synthesis].tracking ∪ [synthesis].region_max` if the spec has one (numbers
    /// only), e.g. as the default domain of the error dynamics. `Ok(None)` without a
    /// `[synthesis]` table.
    pub fn synthesis_domain(&self) -> Result<Option<NamedBox>> {
        let Some(syn) = self.extra.get("synthesis").and_then(|v| v.as_table()) else {
            return Ok(None);
        };
        let mut b = NamedBox::new();
        for key in ["tracking", "region_max"] {
            let Some(t) = syn.get(key) else { continue };
            let t = t.as_table().ok_or_else(|| CoreError::Spec(format!("[synthesis].{key} must be a table")))?;
            for (name, v) in t {
                let pair = v
                    .as_array()
                    .filter(|a| a.len() == 2)
                    .ok_or_else(|| CoreError::Spec(format!("[synthesis].{key}.{name} must be [lo, hi]")))?;
                let num = |x: &toml::Value| {
                    x.as_float().or_else(|| x.as_integer().map(|i| i as f64)).ok_or_else(|| {
                        CoreError::Spec(format!(
                            "[synthesis].{key}.{name}: `{x}` is not a number (time-varying bounds need an explicit domain)"
                        ))
                    })
                };
                b.set(name, Interval::checked(name, num(&pair[0])?, num(&pair[1])?)?);
            }
        }
        Ok(Some(b))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn remainder_like_names_are_refused_naming_the_key() {
        for (name, ok) in [("w_0", false), ("w_12", false), ("dw_e_x", false), ("__scale", false)] {
            assert_eq!(reserved_name(name).is_none(), ok, "{name}");
        }
        for name in ["w", "w_", "w_x", "w0", "dw_wind", "omega_r", "u_r2"] {
            assert!(reserved_name(name).is_none(), "{name}");
        }
        let text = include_str!("../../../examples/pendulum.toml").replace("theta_r", "w_0");
        let e = Spec::from_toml_str(&text).unwrap_err().to_string();
        assert!(e.contains("[reference].states") && e.contains("`w_0`") && e.contains("Taylor remainders"), "{e}");
    }
}
