//! The re-check of a solution with no tolerance: what the solver's answer must satisfy before
//! a solve is reported as solved.

use super::dwell;
use super::problem::TrajoptProblem;
use super::schedule::Side;

impl TrajoptProblem {
    /// Every constraint of the QP that the states and inputs break, re-checked with no
    /// tolerance (the QP asked for [`CONSTRAINT_MARGIN`] inside each): dynamics to `1e-9`,
    /// regions with the between-samples margin, the workspace, the obstacles on their sides,
    /// the goal. Empty: the reference is admissible and its funnels clear the scene.
    pub(crate) fn violations(
        &self,
        gos: &[usize],
        sides: &[Side],
        windows: &[dwell::DwellBox],
        states: &[Vec<f64>],
        inputs: &[Vec<f64>],
    ) -> Vec<String> {
        let mut v = Vec::new();
        let c = self.coord;
        if states.len() != self.n_steps + 1 || inputs.len() != self.n_steps {
            return vec![format!("{} states and {} inputs for {} steps", states.len(), inputs.len(), self.n_steps)];
        }
        if states[0] != self.start {
            v.push(format!("x_0 = {:?} is not the start {:?}", states[0], self.start));
        }
        for k in 0..self.n_steps {
            let next = self.disc.step(&states[k], &inputs[k]);
            if next.iter().zip(&states[k + 1]).any(|(a, b)| (a - b).abs() > 1e-9 * (1.0 + a.abs())) {
                v.push(format!("step {k}: x_{{k+1}} = {:?}, the dynamics give {next:?}", states[k + 1]));
            }
            let l = &self.limits[gos[k]];
            for (j, u) in inputs[k].iter().enumerate() {
                if !(l.input_lo[j] <= *u && *u <= l.input_hi[j]) {
                    v.push(format!("step {k}: input {j} = {u} outside [{}, {}]", l.input_lo[j], l.input_hi[j]));
                }
            }
        }
        for (k, x) in states.iter().enumerate() {
            for g in self.gens_at(gos, k) {
                let l = &self.limits[g];
                for (i, xi) in x.iter().enumerate() {
                    let mg = l.between_samples[i];
                    if !(l.state_lo[i] + mg <= *xi && *xi <= l.state_hi[i] - mg) {
                        v.push(format!("sample {k}: state {i} = {xi} outside generator {g}'s region less {mg}"));
                    }
                }
            }
            let p = self.padding(gos, k);
            let (lo, hi) = (x[c] + p.lo - p.delta, x[c] + p.hi + p.delta);
            let ws = self.scene.workspace;
            if !(ws[1] <= lo && hi <= ws[3]) {
                v.push(format!("sample {k}: funnel [{lo}, {hi}] leaves the workspace"));
            }
            for (j, (o, side)) in self.obstacles.iter().zip(sides).enumerate() {
                let clear = match side {
                    Side::Above => lo >= o.hi,
                    Side::Below => hi <= o.lo,
                };
                if o.active_near(self.time(k), 0.5 * self.h) && !clear {
                    v.push(format!("sample {k}: funnel [{lo}, {hi}] meets obstacle {j} [{}, {}]", o.lo, o.hi));
                }
            }
        }
        for d in windows {
            let chord = &self.limits[d.generator].chord;
            for (k, x) in states.iter().enumerate().take(d.k1 + 1).skip(d.k0) {
                for (i, xi) in x.iter().enumerate() {
                    let bounded = d.state_lo[i].is_finite() || d.state_hi[i].is_finite();
                    if bounded && !(d.state_lo[i] + chord[i] <= *xi && *xi <= d.state_hi[i] - chord[i]) {
                        v.push(format!("sample {k}: state {i} = {xi} outside the dwell box less {}", chord[i]));
                    }
                }
            }
            for (k, uk) in inputs.iter().enumerate().take(d.k1).skip(d.k0) {
                for (j, u) in uk.iter().enumerate() {
                    if !(d.input_lo[j] <= *u && *u <= d.input_hi[j]) {
                        v.push(format!("step {k}: input {j} = {u} outside the dwell box"));
                    }
                }
            }
        }
        let p = self.padding(gos, self.n_steps);
        let xn = states[self.n_steps][c];
        if !(self.goal[0] <= xn + p.lo && xn + p.hi <= self.goal[1]) {
            v.push(format!("the final funnel [{}, {}] is not inside the goal {:?}", xn + p.lo, xn + p.hi, self.goal));
        }
        v
    }
}
