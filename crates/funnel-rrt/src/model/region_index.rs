//! A generator's region indexed by the slots of the reference state and input it bounds, so
//! that the planners' inner loop tests admissibility without looking names up.

use funnel_core::{FunnelGenerator, Interval, NamedBox, Region};

/// Which value a region bound constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    State(usize),
    Input(usize),
}

/// The region of one generator, bound by bound, over its reference states and inputs.
#[derive(Clone, Debug)]
pub(crate) struct RegionIndex {
    region: Region,
    slots: Vec<Option<Slot>>,
    /// `(lo, hi)` per bound for a region that does not depend on time.
    constant: Option<Vec<(f64, f64)>>,
}

impl RegionIndex {
    /// The index of `g`'s region.
    pub(crate) fn new(g: &FunnelGenerator) -> Self {
        let slots = g
            .region
            .bounds()
            .iter()
            .map(|b| {
                g.ref_state_vars
                    .iter()
                    .position(|v| *v == b.name)
                    .map(Slot::State)
                    .or_else(|| g.ref_input_vars.iter().position(|v| *v == b.name).map(Slot::Input))
            })
            .collect();
        let constant = (!g.region.is_time_varying())
            .then(|| (0..g.region.bounds().len()).map(|k| g.region.bounds_at(k, 0.0)).collect());
        Self { region: g.region.clone(), slots, constant }
    }

    /// Whether the reference state `x` with the held input `u` lies in the region at `clock`
    /// (inside its horizon), with a tolerance of `tol` times `1 + ` the largest magnitude.
    #[inline]
    pub(crate) fn contains(&self, x: &[f64], u: &[f64], clock: f64, tol: f64) -> bool {
        if clock < 0.0 || self.region.horizon().is_some_and(|h| clock > h * (1.0 + 1e-12) + 1e-12) {
            return false;
        }
        let clock = clock.min(self.region.horizon().unwrap_or(f64::INFINITY));
        for (k, slot) in self.slots.iter().enumerate() {
            let Some(slot) = slot else { continue };
            let v = match *slot {
                Slot::State(i) => x[i],
                Slot::Input(j) => u[j],
            };
            let (lo, hi) = match &self.constant {
                Some(c) => c[k],
                None => self.region.bounds_at(k, clock),
            };
            let slack = tol * (1.0 + v.abs());
            if !(v >= lo - slack && v <= hi + slack) {
                return false;
            }
        }
        true
    }

    /// Whether the reference state `x` alone lies in the region at `clock` (the inputs
    /// unchecked): where a generator may take over a reference.
    pub(crate) fn contains_state(&self, x: &[f64], clock: f64, tol: f64) -> bool {
        self.slots.iter().enumerate().all(|(k, slot)| match slot {
            Some(Slot::State(i)) => {
                let (lo, hi) = match &self.constant {
                    Some(c) => c[k],
                    None => self.region.bounds_at(k, clock),
                };
                let slack = tol * (1.0 + x[*i].abs());
                x[*i] >= lo - slack && x[*i] <= hi + slack
            }
            _ => true,
        })
    }

    /// The hull of the region over its horizon as a box over names (`±∞` where unbounded).
    pub(crate) fn hull(&self) -> NamedBox {
        self.region.hull()
    }

    /// The hull's interval of a reference state or input, `(−∞, ∞)` where unbounded.
    pub(crate) fn hull_of(&self, name: &str) -> Interval {
        self.region.hull().get(name).unwrap_or(Interval::new(f64::NEG_INFINITY, f64::INFINITY))
    }
}
