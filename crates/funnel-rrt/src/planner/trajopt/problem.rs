//! The formulation: a trajectory-optimisation problem built from the scene and the generators
//! and checked (the QP's bounds per generator, the obstacles as bands of the plane, the sides
//! each admits, the padding of each sample).

use super::schedule::{Schedule, Side, TrajoptOptions};
use super::{CONSTRAINT_MARGIN, MAX_TRAJOPT_STEPS};
use crate::model::{Discretisation, LinearModel};
use crate::problem::PlanningError;
use crate::reference_box::ReferenceBox;
use crate::scene::{Coord, Scene, Shape};
use funnel_core::{ErrorMapKind, FunnelEvaluator, FunnelGenerator, System};

/// Bounds of one generator in the QP's terms.
#[derive(Clone, Debug)]
pub(crate) struct Limits {
    pub(super) state_lo: Vec<f64>,
    pub(super) state_hi: Vec<f64>,
    pub(super) input_lo: Vec<f64>,
    pub(super) input_hi: Vec<f64>,
    /// `(h²/8) M_i` per state restricted by the region (0 for the others).
    pub(super) between_samples: Vec<f64>,
    /// `(h²/8) M_i` per state (`∞` where the region does not bound `ẍ_i`): how far the
    /// reference leaves the chord between samples, for the dwell boxes and the level rule.
    pub(super) chord: Vec<f64>,
    /// `r̄ ≥ |ẋ_c|` of the plane's state over the region.
    pub(super) rate: f64,
    /// The funnel interval's offsets `c − w`, `c + w` in the plane's state.
    pub(super) off_lo: f64,
    pub(super) off_hi: f64,
}

/// An obstacle of the plane as the QP sees it: present on `[t0, t1]`, covering `[lo, hi]`.
#[derive(Clone, Debug)]
pub(crate) struct Band {
    t0: f64,
    t1: f64,
    pub(super) lo: f64,
    pub(super) hi: f64,
}

impl Band {
    pub(super) fn active_near(&self, t: f64, half: f64) -> bool {
        self.t0 <= t + half && t - half <= self.t1
    }
}

/// The padding of sample `k`.
pub(crate) struct Pad {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) delta: f64,
}

/// A trajectory-optimisation problem: a scene in `(t, state)` coordinates and generators of a
/// linear reference model, checked.
#[derive(Debug)]
pub struct TrajoptProblem {
    /// The scene.
    pub scene: Scene,
    /// The generators.
    pub generators: Vec<FunnelGenerator>,
    /// Their evaluators.
    pub evaluators: Vec<FunnelEvaluator>,
    /// The system.
    pub system: System,
    /// The reference model.
    pub model: LinearModel,
    /// Its discretisation at the step.
    pub disc: Discretisation,
    /// The step `h`.
    pub h: f64,
    /// The number of steps `N`.
    pub n_steps: usize,
    /// The index of the plane's state.
    pub coord: usize,
    /// The start (the true start, which is also the reference's start).
    pub start: Vec<f64>,
    /// The goal's `y` range.
    pub goal: [f64; 2],
    pub(crate) obstacles: Vec<Band>,
    pub(crate) limits: Vec<Limits>,
    /// The sides each kept obstacle admits.
    pub(crate) side_options: Vec<Vec<Side>>,
    pub(super) constraint_margin: f64,
}

/// `max |Σ_j r_j v_j|` over `v_j ∈ [lo_j, hi_j]`, as `Σ |r_j| max(|lo_j|, |hi_j|)` (∞ if an
/// unbounded variable has a non-zero coefficient).
fn abs_bound(coef: impl Iterator<Item = f64>, lo: &[f64], hi: &[f64]) -> f64 {
    coef.zip(lo.iter().zip(hi)).map(|(r, (l, h))| if r == 0.0 { 0.0 } else { r.abs() * l.abs().max(h.abs()) }).sum()
}

impl TrajoptProblem {
    /// Checks the scene and the generators and builds the problem. Refuses, with the reason: a
    /// scene without `coords` or whose first coordinate is not time, obstacles or a goal that
    /// are not boxes, a nonlinear reference model, generators of different systems, not
    /// certified, time-varying, with another error map than `difference` or with `V̂`
    /// depending on the reference, a goal no step count reaches.
    pub fn new(scene: Scene, generators: Vec<FunnelGenerator>, opts: &TrajoptOptions) -> Result<Self, PlanningError> {
        scene.validate()?;
        if generators.is_empty() {
            return Err(PlanningError::Unsupported("trajectory optimisation needs at least one generator".into()));
        }
        crate::planner::positive("dt", opts.dt)?;
        let gen_err = |i: usize, g: &FunnelGenerator, m: String| PlanningError::Generator {
            index: i,
            name: g.name.clone(),
            message: m,
        };
        let system = generators[0].system().map_err(|e| gen_err(0, &generators[0], e.to_string()))?;
        let coords = scene.resolve_coords(&system.states)?.ok_or_else(|| {
            PlanningError::Unsupported(
                "trajectory optimisation plans in state coordinates: the scene needs `coords`, e.g. [\"t\", \"theta\"] (without it, its obstacles are in the position plane)".into(),
            )
        })?;
        let coord = match coords {
            [Coord::Time, Coord::State(i)] => i,
            _ => {
                return Err(PlanningError::Unsupported(format!(
                    "trajectory optimisation needs coords [\"t\", state]; the scene has {:?}",
                    scene.coords.as_ref().expect("resolved")
                )))
            }
        };
        // The reference model the planners share; trajectory optimisation needs it linear.
        let reference = crate::model::for_generators(&system, &generators)?;
        let model = match reference.linear() {
            Some(m) => m.clone(),
            None => {
                let why = LinearModel::detect(&system).err().unwrap_or_default();
                return Err(PlanningError::Unsupported(format!(
                    "trajectory optimisation needs a linear reference model; `{}` has a {} one: {why}",
                    system.name,
                    reference.kind()
                )));
            }
        };
        let (n, m) = (model.n(), model.m());
        // The goal: a box whose time range holds some N h.
        let Shape::Box(gb) = scene.goal else {
            return Err(PlanningError::Goal(format!(
                "trajectory optimisation needs a box goal in (t, {}), got {:?}",
                system.states[coord], scene.goal
            )));
        };
        let h = opts.dt;
        let wanted = match opts.steps {
            Some(s) => s as f64,
            None => (gb[0] / h - 1e-9).ceil().max(1.0),
        };
        // The QP has (n + m)·N variables and a dense row per obstacle and sample: refuse a step
        // count no solve can hold before allocating for it.
        if wanted.is_nan() || wanted > MAX_TRAJOPT_STEPS as f64 {
            return Err(PlanningError::Option {
                name: "steps",
                message: format!(
                    "{wanted:e} steps of dt = {h:e} s are more than MAX_TRAJOPT_STEPS = {MAX_TRAJOPT_STEPS}; use a larger dt"
                ),
            });
        }
        let n_steps = wanted as usize;
        let t_end = n_steps as f64 * h;
        if n_steps == 0 || t_end < gb[0] - 1e-9 || t_end > gb[2] + 1e-9 {
            return Err(PlanningError::Goal(format!(
                "the plan ends at t = {t_end} ({n_steps} steps of {h} s), outside the goal's time range [{}, {}]",
                gb[0], gb[2]
            )));
        }
        if scene.workspace[0] > 0.0 || scene.workspace[2] < t_end {
            return Err(PlanningError::Goal(format!(
                "the plan's time span [0, {t_end}] is not inside the workspace's [{}, {}]",
                scene.workspace[0], scene.workspace[2]
            )));
        }
        let mut obstacles = Vec::new();
        for (j, o) in scene.obstacles.iter().enumerate() {
            let Shape::Box(b) = o.shape else {
                return Err(PlanningError::Unsupported(format!(
                    "obstacle {j}: trajectory optimisation handles boxes in (t, {}) only",
                    system.states[coord]
                )));
            };
            let (mut t0, mut t1) = (b[0], b[2]);
            if let Some(w) = o.time_window {
                t0 = t0.max(w[0]);
                t1 = t1.min(w[1]);
            }
            if t0 <= t1 && t0 <= t_end {
                obstacles.push(Band { t0, t1, lo: b[1], hi: b[3] });
            }
        }
        let disc = model.discretise(h);
        let a2 = &model.a * &model.a;
        let ab = &model.a * &model.b;
        let mut evaluators = Vec::new();
        let mut limits = Vec::new();
        for (i, g) in generators.iter().enumerate() {
            g.validate().map_err(|e| gen_err(i, g, e.to_string()))?;
            if !g.certificate.is_certified() {
                return Err(gen_err(
                    i,
                    g,
                    "is not certified (its SOS check or its simulation check did not pass)".into(),
                ));
            }
            let sys = g.system().map_err(|e| gen_err(i, g, e.to_string()))?;
            if sys.name != system.name || sys.states != system.states || sys.reference.states != system.reference.states
            {
                return Err(gen_err(
                    i,
                    g,
                    format!("is for the system `{}`, generator 0 for `{}`", sys.name, system.name),
                ));
            }
            if g.time_varying || g.horizon.is_some() {
                return Err(gen_err(i, g, "is time-varying; trajectory optimisation pads by fixed funnels".into()));
            }
            if g.error != ErrorMapKind::Difference {
                return Err(gen_err(
                    i,
                    g,
                    "its error map is not `difference`; the funnel interval in a state needs e = x − x_r".into(),
                ));
            }
            let ev = g.evaluator().map_err(|e| gen_err(i, g, e.to_string()))?;
            let rb = ReferenceBox::of(g, &g.region);
            let (lo, hi) = rb.stacked();
            let mut l = Limits {
                state_lo: rb.state_lo,
                state_hi: rb.state_hi,
                input_lo: rb.input_lo,
                input_hi: rb.input_hi,
                between_samples: vec![0.0; n],
                chord: vec![f64::INFINITY; n],
                rate: 0.0,
                off_lo: 0.0,
                off_hi: 0.0,
            };
            for s in 0..n {
                let acc = abs_bound((0..n).map(|j| a2[(s, j)]).chain((0..m).map(|j| ab[(s, j)])), &lo, &hi);
                let restricted = l.state_lo[s].is_finite() || l.state_hi[s].is_finite();
                if restricted && !acc.is_finite() {
                    return Err(gen_err(
                        i,
                        g,
                        format!(
                            "the region does not bound d²{}/dt², which the between-samples margin of `{}` needs",
                            system.reference.states[s], system.reference.states[s]
                        ),
                    ));
                }
                l.between_samples[s] = if restricted { h * h / 8.0 * acc } else { 0.0 };
            }
            l.chord = model.chord_margins(&lo, &hi, h);
            l.rate =
                abs_bound((0..n).map(|j| model.a[(coord, j)]).chain((0..m).map(|j| model.b[(coord, j)])), &lo, &hi);
            if !l.rate.is_finite() {
                return Err(gen_err(
                    i,
                    g,
                    format!(
                        "the region does not bound d{}/dt, which the swept margin needs",
                        system.reference.states[coord]
                    ),
                ));
            }
            let centre: Vec<f64> = (0..n)
                .map(|s| {
                    if l.state_lo[s].is_finite() && l.state_hi[s].is_finite() {
                        0.5 * (l.state_lo[s] + l.state_hi[s])
                    } else {
                        0.0
                    }
                })
                .collect();
            // The padding is one interval for the whole region: for V̂ = eᵀP(x_r)e, the outer
            // funnel's, which holds the funnel at every reference state; for a quartic V̂, its
            // proved outer ellipse's.
            let shape = crate::section::geometry_evaluator(g).map_err(|e| gen_err(i, g, e.to_string()))?;
            let e = shape.project(0.0, &centre, &[coord]).map_err(|e| gen_err(i, g, e.to_string()))?;
            let w = e.shape[(0, 0)].max(0.0).sqrt();
            (l.off_lo, l.off_hi) = (e.center[0] - w, e.center[0] + w);
            evaluators.push(ev);
            limits.push(l);
        }
        // The sides an obstacle admits: some generator's region (tightened by its funnel) and
        // the workspace leave room there.
        let side_options = obstacles
            .iter()
            .map(|o| {
                let mut s = Vec::new();
                let room_above =
                    limits.iter().any(|l| l.state_hi[coord] + l.off_lo > o.hi) && scene.workspace[3] > o.hi;
                let room_below =
                    limits.iter().any(|l| l.state_lo[coord] + l.off_hi < o.lo) && scene.workspace[1] < o.lo;
                if room_above {
                    s.push(Side::Above);
                }
                if room_below {
                    s.push(Side::Below);
                }
                s
            })
            .collect();
        Ok(Self {
            start: scene.start.clone(),
            goal: [gb[1], gb[3]],
            scene,
            generators,
            evaluators,
            system,
            model,
            disc,
            h,
            n_steps,
            coord,
            obstacles,
            limits,
            side_options,
            constraint_margin: CONSTRAINT_MARGIN,
        })
    }

    /// Plan time of sample `k`.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.h
    }

    /// The generator of every step of a schedule.
    pub fn gen_of_step(&self, s: &Schedule) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.n_steps);
        for k in 0..self.n_steps {
            let j = s.switch_steps.iter().filter(|&&sw| sw <= k).count();
            out.push(s.sequence[j]);
        }
        out
    }

    /// The generators sample `k` touches: those of steps `k − 1` and `k`.
    pub(crate) fn gens_at(&self, gen_of_step: &[usize], k: usize) -> impl Iterator<Item = usize> {
        let before = k.checked_sub(1).map(|j| gen_of_step[j]);
        let after = gen_of_step.get(k).copied().filter(|g| Some(*g) != before);
        before.into_iter().chain(after)
    }

    /// The funnel interval offsets and the swept margin of sample `k`.
    pub(crate) fn padding(&self, gen_of_step: &[usize], k: usize) -> Pad {
        let mut p = Pad { lo: f64::INFINITY, hi: f64::NEG_INFINITY, delta: 0.0 };
        for g in self.gens_at(gen_of_step, k) {
            let l = &self.limits[g];
            p.lo = p.lo.min(l.off_lo);
            p.hi = p.hi.max(l.off_hi);
            p.delta = p.delta.max(0.5 * self.h * l.rate);
        }
        p
    }

    /// The funnel half-width `w` of generator `g` in the plane's state.
    pub fn half_width(&self, g: usize) -> f64 {
        0.5 * (self.limits[g].off_hi - self.limits[g].off_lo)
    }

    pub(super) fn without_obstacles(&self) -> TrajoptProblem {
        TrajoptProblem {
            scene: self.scene.clone(),
            generators: self.generators.clone(),
            evaluators: self.evaluators.clone(),
            system: self.system.clone(),
            model: self.model.clone(),
            disc: self.disc.clone(),
            obstacles: vec![],
            limits: self.limits.clone(),
            side_options: vec![],
            start: self.start.clone(),
            goal: self.goal,
            ..*self
        }
    }
}
