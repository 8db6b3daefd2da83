//! `[synthesis].contains`: funnels of other generators this generator's funnel must contain, the
//! requirement of switch-aware synthesis ([`crate::contains`] builds and proves it).
//!
//! ```toml
//! contains = [{ generator = "bicycle.json", level = 1.0, clock = [0.65, 1.0] }]
//! ```

use super::message::{err, show};
use crate::error::Result;

/// One entry of `[synthesis].contains`: `{V̂_B ≤ level·β_B} ⊆ {V̂ ≤ β}` for the generator `B` in
/// the file `generator`, at every clock of `clock` (a time-varying generator's window; the whole
/// horizon when absent) and every reference of the region.
#[derive(Clone, Debug, PartialEq)]
pub struct ContainsSpec {
    /// The generator file, as written: relative paths are read from the spec's folder
    /// ([`crate::SynthesisOptions::base_dir`]).
    pub generator: String,
    /// The level of `B`'s funnel to contain, in `(0, 1]`: 1 is its whole funnel, lower a shell
    /// of it (the level a switch back arrives at).
    pub level: f64,
    /// The clock window `[t₀, t₁] ⊆ [0, T]` over which the containment must hold (`None`: the
    /// whole horizon; only with a horizon).
    pub clock: Option<(f64, f64)>,
}

impl ContainsSpec {
    /// The generator file: `generator` itself when absolute, else under `base` (the current
    /// folder when `None`).
    pub fn path(&self, base: Option<&std::path::Path>) -> std::path::PathBuf {
        let own = std::path::Path::new(&self.generator);
        match base {
            Some(b) if own.is_relative() => b.join(own),
            _ => own.to_path_buf(),
        }
    }
}

/// Parses `contains` for a generator with `horizon`.
pub(super) fn parse(v: &toml::Value, horizon: Option<f64>) -> Result<Vec<ContainsSpec>> {
    let list = v.as_array().ok_or_else(|| {
        err("contains", format!("`{v}` is not a list of tables `{{ generator = \"FILE.json\", level = 1.0 }}`"))
    })?;
    let mut out = Vec::new();
    for (i, entry) in list.iter().enumerate() {
        let key = format!("contains[{i}]");
        let t = entry.as_table().ok_or_else(|| err(&key, format!("`{entry}` is not a table")))?;
        for k in t.keys() {
            if !["generator", "level", "clock"].contains(&k.as_str()) {
                return Err(err(&format!("{key}.{k}"), "unknown key; known keys: generator, level, clock"));
            }
        }
        let generator = t
            .get("generator")
            .and_then(|g| g.as_str())
            .filter(|g| !g.is_empty())
            .ok_or_else(|| err(&format!("{key}.generator"), "missing: the path of a generator file"))?
            .to_string();
        let level = match t.get("level") {
            None => 1.0,
            Some(l) => {
                let x = l.as_float().or_else(|| l.as_integer().map(|i| i as f64));
                match x {
                    Some(x) if x > 0.0 && x <= 1.0 => x,
                    _ => return Err(err(&format!("{key}.level"), format!("`{l}` must be a number in (0, 1]"))),
                }
            }
        };
        let clock = match t.get("clock") {
            None => None,
            Some(c) => {
                let ck = format!("{key}.clock");
                let Some(h) = horizon else {
                    return Err(err(&ck, "the generator is time-invariant (no horizon): a clock window needs one"));
                };
                let ends: Option<Vec<f64>> = c.as_array().filter(|a| a.len() == 2).map(|a| {
                    a.iter().filter_map(|x| x.as_float().or_else(|| x.as_integer().map(|i| i as f64))).collect()
                });
                match ends.as_deref() {
                    Some(&[t0, t1]) if 0.0 <= t0 && t0 <= t1 && t1 <= h => Some((t0, t1)),
                    _ => {
                        return Err(err(
                            &ck,
                            format!("`{c}` must be [t0, t1] with 0 ≤ t0 ≤ t1 ≤ the horizon {}", show(h)),
                        ))
                    }
                }
            }
        };
        out.push(ContainsSpec { generator, level, clock });
    }
    Ok(out)
}
