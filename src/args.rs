//! Argument value parsers shared by the subcommands.

use anyhow::{anyhow, bail, Result};
use funnel_core::{Interval, NamedBox};

/// Parses `VAR=LO:HI` into a name and a checked interval.
pub fn parse_bound(text: &str) -> Result<(String, Interval)> {
    let (name, range) =
        text.split_once('=').ok_or_else(|| anyhow!("`{text}`: expected VAR=LO:HI, e.g. theta_r=-0.5:0.5"))?;
    let (lo, hi) =
        range.split_once(':').ok_or_else(|| anyhow!("`{text}`: expected VAR=LO:HI with a `:` between the bounds"))?;
    let num = |s: &str, which: &str| -> Result<f64> {
        s.trim().parse::<f64>().map_err(|_| anyhow!("`{text}`: {which} bound `{s}` is not a number"))
    };
    let name = name.trim();
    if name.is_empty() {
        bail!("`{text}`: the variable name is missing");
    }
    let iv = Interval::checked(name, num(lo, "lower")?, num(hi, "upper")?)?;
    Ok((name.to_string(), iv))
}

/// Adds every `VAR=LO:HI` of `bounds` to `into`, replacing what was there.
pub fn apply_bounds(into: &mut NamedBox, bounds: &[String]) -> Result<()> {
    for b in bounds {
        let (n, iv) = parse_bound(b)?;
        into.set(&n, iv);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_parse_and_bad_ones_are_named() {
        let (n, iv) = parse_bound("theta_r=-0.5:0.5").unwrap();
        assert_eq!((n.as_str(), iv.lo, iv.hi), ("theta_r", -0.5, 0.5));
        for (bad, why) in [
            ("theta_r", "VAR=LO:HI"),
            ("x=1", "`:`"),
            ("x=a:1", "lower bound `a`"),
            ("x=0:nan", "not a finite"),
            ("x=2:1", "empty interval"),
            ("=0:1", "name is missing"),
        ] {
            let e = format!("{:#}", parse_bound(bad).unwrap_err());
            assert!(e.contains(why), "{bad}: {e}");
        }
    }
}
