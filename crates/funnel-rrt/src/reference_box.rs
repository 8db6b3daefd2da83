//! A region's bounds at `t = 0` as vectors aligned with a generator's reference states and
//! inputs (`±∞` where the region does not bound a variable): the form the linear-model margins,
//! the trajectory optimiser's rows and the dwell windows work in.

use funnel_core::{FunnelGenerator, Region};

/// Lower and upper bounds per reference state and per reference input.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ReferenceBox {
    pub state_lo: Vec<f64>,
    pub state_hi: Vec<f64>,
    pub input_lo: Vec<f64>,
    pub input_hi: Vec<f64>,
}

impl ReferenceBox {
    /// `region`'s bounds over `g`'s reference variables; a bound over another name is ignored.
    pub(crate) fn of(g: &FunnelGenerator, region: &Region) -> Self {
        let (n, m) = (g.ref_state_vars.len(), g.ref_input_vars.len());
        let mut b = ReferenceBox {
            state_lo: vec![f64::NEG_INFINITY; n],
            state_hi: vec![f64::INFINITY; n],
            input_lo: vec![f64::NEG_INFINITY; m],
            input_hi: vec![f64::INFINITY; m],
        };
        for (k, rb) in region.bounds().iter().enumerate() {
            let (lo, hi) = region.bounds_at(k, 0.0);
            if let Some(i) = g.ref_state_vars.iter().position(|v| *v == rb.name) {
                (b.state_lo[i], b.state_hi[i]) = (lo, hi);
            } else if let Some(j) = g.ref_input_vars.iter().position(|v| *v == rb.name) {
                (b.input_lo[j], b.input_hi[j]) = (lo, hi);
            }
        }
        b
    }

    /// The bounds of `(x, u)` stacked, states first.
    pub(crate) fn stacked(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.state_lo.iter().chain(&self.input_lo).copied().collect(),
            self.state_hi.iter().chain(&self.input_hi).copied().collect(),
        )
    }
}
