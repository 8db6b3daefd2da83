//! The limits a `[synthesis]` table's values are held to (magnitude, width, condition number,
//! `degree_lambda`) and the checks that refuse a degenerate value.

use super::message::{err, show};
use crate::error::Result;
use funnel_core::Interval;

/// Largest magnitude of a bound (see the module doc of [`crate::spec`]).
pub const MAX_MAGNITUDE: f64 = 1e6;

/// Smallest width where a width is needed (see the module doc of [`crate::spec`]).
pub const MIN_WIDTH: f64 = 1e-6;

/// Largest `max_condition`.
pub(super) const MAX_CONDITION_CAP: f64 = 1e12;

/// Why a bound `x` is too large (beyond `±MAX_MAGNITUDE`), if it is.
pub(super) fn magnitude_reason(x: f64) -> Option<String> {
    (x.abs() > MAX_MAGNITUDE).then(|| {
        format!(
            "{} is beyond ±{MAX_MAGNITUDE:e}: the SOS programs are scaled to bounds of order one and lose all \
             precision at this size; rescale the variable (e.g. other units)",
            show(x)
        )
    })
}

/// Why an interval's width is degenerate — nonzero but below `MIN_WIDTH` — if it is (zero is
/// allowed: a pinned value).
pub(super) fn width_reason(iv: Interval) -> Option<String> {
    let w = iv.hi - iv.lo;
    (w > 0.0 && w < MIN_WIDTH).then(|| {
        format!(
            "[{}, {}] has width {}, below the smallest allowed {MIN_WIDTH:e}: give equal bounds to pin the value, \
             or a realistic width",
            show(iv.lo),
            show(iv.hi),
            show(w)
        )
    })
}

/// Refuses a bound beyond `±MAX_MAGNITUDE`.
pub(super) fn magnitude(key: &str, x: f64) -> Result<()> {
    magnitude_reason(x).map_or(Ok(()), |m| Err(err(key, m)))
}

/// Refuses a nonzero width below `MIN_WIDTH`.
pub(super) fn width(key: &str, iv: Interval) -> Result<()> {
    width_reason(iv).map_or(Ok(()), |m| Err(err(key, m)))
}

/// The largest `degree_lambda` a spec may give (and the defaults choose).
pub(crate) const MAX_DEGREE_LAMBDA: u32 = 4;
