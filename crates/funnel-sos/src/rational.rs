//! Exact rationals: the facial bases' coefficients and the exact certificate check's numbers.

use num_rational::BigRational;
use num_traits::ToPrimitive;

/// An exact rational.
pub(crate) type Rat = BigRational;

/// The exact value of a finite `f64` (`None` for NaN and infinities).
pub(crate) fn rat(f: f64) -> Option<Rat> {
    if f.is_finite() {
        Rat::from_float(f)
    } else {
        None
    }
}

/// The nearest `f64` of a rational (for reports and for the solver's copy of exact data).
pub(crate) fn to_f64(r: &Rat) -> f64 {
    r.to_f64().unwrap_or(f64::NAN)
}
