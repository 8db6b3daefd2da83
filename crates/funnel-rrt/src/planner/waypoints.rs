//! Waypoint planning with backward chaining (the paper's "motion planning with waypoints").
//!
//! The plan passes through the scene's waypoints ([`crate::scene::Scene::waypoints`]) in order,
//! from the start. Between two waypoints a **local step** (a *leg*) under one generator is one
//! of the reference model's exact connections between the two poses
//! ([`crate::model::ReferenceModel::pose_connections`]; for the kinematic car every Dubins
//! word, with the generator's sharpest turn and with wider ones, the alternatives when the
//! shortest path's funnel meets an obstacle, at a constant acceleration from one waypoint's
//! speed to the next's). A model without exact pose-to-pose steering is refused. A time-varying
//! generator (accelerating from rest, stopping) is placed at the clocks where the whole leg lies
//! in its region. A leg is **valid** when every sub-step is admissible for its generator and its
//! funnel is free over every sub-step (`validity::substep_validity`, the checker's own
//! test).
//!
//! **Backward chaining.** Legs are chosen from the last to the first, so that each funnel fits
//! into the next. A chosen leg `i` has an **entry level** `r_i`: the largest level `ℓ` of its
//! funnel at its start from which the level rule (`track_levels`) carries
//! the state through every later joint — along the leg from `ℓ`, the level at the joint into
//! leg `i + 1` needs at most `r_{i+1}` of that funnel. The last leg's is 1 (its whole funnel ends
//! in the goal). For leg `i` every valid candidate (generator, clock, path, heading at a free
//! waypoint) is scored by its entry level, found by bisection since the rule is monotone in
//! `ℓ`; the largest wins, the shorter on a tie. A leg with no candidate whose entry level
//! exists sends the search back to the next-best choice of the leg after it (depth first,
//! bounded by [`WaypointOptions::max_expansions`]). The plan is sound when the true start's
//! level (0: the reference starts at the true start) is at most `r_0`: by induction every joint
//! is then sound, which [`crate::check::check_plan`] re-checks from the file.

use crate::check::levels as check_levels;
use crate::check::{admissible, check_plan, CheckOptions};
use crate::goal::GoalRegion;
use crate::model::{Phase, PoseConnection, ReferenceModel};
use crate::plan::{Plan, PlanStats, Segment, PLAN_FORMAT};
use crate::problem::PlanningError;
use crate::scene::Scene;
use crate::section::FunnelSection;
use crate::switching::{track_levels, LevelStretch};
use crate::validity::{substep_validity, Validity, ValidityChecker};
use funnel_core::{FunnelEvaluator, FunnelGenerator, System};
use std::f64::consts::{PI, TAU};
use std::time::Instant;

/// Sub-steps per step at which a leg's admissibility is tested (the checker's count).
const ADMISSIBLE_SUB: usize = 16;
/// Sub-steps per step at which a leg's funnel is tested against the scene (the checker's).
const SCENE_SUB: usize = 4;
/// Bisection steps of an entry level.
const LEVEL_STEPS: usize = 30;

/// Options of [`plan_waypoints`].
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointOptions {
    /// Largest step of a leg, seconds.
    pub max_dt: f64,
    /// Candidate headings at a waypoint whose heading is free (evenly spaced, plus the
    /// directions to and from the neighbouring waypoints).
    pub headings: usize,
    /// Turn widths tried, as multiples of the sharpest turn's radius (1 = the sharpest).
    pub turn_widths: Vec<f64>,
    /// Candidate clocks of a time-varying generator over a leg (evenly spaced, plus both ends).
    pub clocks: usize,
    /// Most legs evaluated in all (each is a full validity test); the search fails past it.
    pub max_expansions: usize,
    /// Plan with generators whose certificate did not pass (the plan is then not certified).
    pub allow_uncertified: bool,
}

impl Default for WaypointOptions {
    fn default() -> Self {
        Self {
            max_dt: 0.05,
            headings: 16,
            turn_widths: vec![1.0, 1.5, 2.5],
            clocks: 40,
            max_expansions: 50_000,
            allow_uncertified: false,
        }
    }
}

/// One leg of the plan as chosen.
#[derive(Clone, Debug, PartialEq)]
pub struct LegReport {
    /// The generator (index into the list given).
    pub generator: usize,
    /// Its clock at the leg's start (0 for a time-invariant generator).
    pub clock0: f64,
    /// The leg's duration, seconds.
    pub duration: f64,
    /// The entry level `r_i` (see the module doc).
    pub entry_level: f64,
    /// The path: the Dubins word's pieces as `L`, `S`, `R` with lengths, e.g. `S0.09`.
    pub path: String,
}

/// What [`plan_waypoints`] found.
#[derive(Clone, Debug)]
pub struct WaypointOutcome {
    /// The plan (`stats.planner = "waypoints"`).
    pub plan: Plan,
    /// Every leg, in plan order.
    pub legs: Vec<LegReport>,
    /// The level of the first funnel at the start within which every start is carried through
    /// every joint (`r_0`).
    pub entry_level: f64,
    /// True if every generator is certified and the plan checker found no problem.
    pub certified: bool,
    /// What the plan checker found (empty: none).
    pub problems: Vec<String>,
    /// Legs evaluated.
    pub expansions: usize,
}

/// A leg: its generator and clock, its held-input phases, and the samples they give.
#[derive(Clone, Debug)]
struct Leg {
    generator: usize,
    clock0: f64,
    phases: Vec<Phase>,
    /// One segment per phase from the leg's start, at plan time 0 and clock 0: the leg's clock
    /// `clock0` is added to theirs.
    segments: Vec<Segment>,
    /// What path it drives (e.g. a Dubins word with its pieces' lengths).
    label: String,
    duration: f64,
    entry_level: f64,
}

impl Leg {
    fn start(&self) -> &[f64] {
        &self.segments[0].states[0]
    }
}

/// The fixed part of the search.
struct Search<'a> {
    scene: &'a Scene,
    generators: &'a [FunnelGenerator],
    system: System,
    model: Box<dyn ReferenceModel>,
    sections: Vec<FunnelSection>,
    evaluators: Vec<FunnelEvaluator>,
    /// Per generator, the between-samples margins at `max_dt`.
    chords: Vec<Vec<f64>>,
    /// The scene's checker with every obstacle present at all times (see [`Search::free`]).
    validity: ValidityChecker,
    goal: GoalRegion,
    /// The start, then the waypoints: `[x, y, θ?, v?]` (position, heading and speed of the
    /// model's poses).
    points: Vec<[Option<f64>; 4]>,
    opts: &'a WaypointOptions,
    expansions: usize,
    checks: u64,
}

/// Plans through the scene's waypoints with `generators` (see the module doc).
pub fn plan_waypoints(
    scene: &Scene,
    generators: &[FunnelGenerator],
    opts: &WaypointOptions,
) -> Result<WaypointOutcome, PlanningError> {
    let started = Instant::now();
    scene.validate()?;
    if scene.waypoints.is_empty() {
        return Err(PlanningError::Unsupported("the scene has no waypoints; the waypoint planner needs them".into()));
    }
    super::positive("max_dt", opts.max_dt)?;
    if opts.turn_widths.is_empty() || opts.turn_widths.iter().any(|w| !(w.is_finite() && *w >= 1.0)) {
        return Err(PlanningError::Option {
            name: "turn_widths",
            message: format!("must be a non-empty list of numbers ≥ 1, got {:?}", opts.turn_widths),
        });
    }
    if generators.is_empty() {
        return Err(PlanningError::Unsupported("a plan needs at least one generator".into()));
    }
    let gen_err =
        |i: usize, m: String| PlanningError::Generator { index: i, name: generators[i].name.clone(), message: m };
    let mut certified = true;
    for (i, g) in generators.iter().enumerate() {
        g.validate().map_err(|e| gen_err(i, e.to_string()))?;
        if !g.certificate.is_certified() {
            certified = false;
            if !opts.allow_uncertified {
                return Err(gen_err(i, "is not certified; pass --allow-uncertified to plan with it anyway".into()));
            }
        }
    }
    let probe = Plan {
        format: PLAN_FORMAT.into(),
        system: String::new(),
        scene: scene.clone(),
        generators: generators.to_vec(),
        start: scene.start.clone(),
        segments: vec![],
        duration: 0.0,
        stats: PlanStats::default(),
    };
    let system = probe.system().map_err(|e| PlanningError::Unsupported(e.reason()))?;
    if scene.start.len() != system.n_states() {
        return Err(PlanningError::Start {
            start: scene.start.clone(),
            message: format!(
                "has {} entries; the system `{}` has {} states",
                scene.start.len(),
                system.name,
                system.n_states()
            ),
        });
    }
    let model = crate::model::for_generators(&system, generators)?;
    let Some((start_pose, start_speed)) = model.pose_of(&scene.start) else {
        return Err(PlanningError::Unsupported(format!(
            "waypoint chaining joins poses exactly; the {} reference model of `{}` has no exact pose-to-pose steering (plan the scene without waypoints, with the funnel-tree RRT)",
            model.kind(),
            system.name
        )));
    };
    let mut sections = Vec::new();
    let mut chords = Vec::new();
    for (i, g) in generators.iter().enumerate() {
        let section = FunnelSection::new(g, &system).map_err(|e| gen_err(i, e.message))?;
        if !section.bounded_between_samples() {
            return Err(gen_err(
                i,
                "V̂ depends on the reference or is not affine in t; the funnel between samples cannot be bounded".into(),
            ));
        }
        sections.push(section);
        chords.push(model.chord_margins(i, opts.max_dt));
    }
    let mut points = vec![[Some(start_pose[0]), Some(start_pose[1]), Some(start_pose[2]), Some(start_speed)]];
    for w in &scene.waypoints {
        points.push([Some(w[0]), Some(w[1]), w.get(2).copied(), w.get(3).copied()]);
    }
    for (i, p) in points.iter_mut().enumerate().skip(1) {
        if p[3].is_none() {
            if start_speed == 0.0 {
                return Err(PlanningError::Unsupported(format!(
                    "waypoint {} has no speed and the start is at rest: give its speed ([x, y, θ, v])",
                    i - 1
                )));
            }
            p[3] = Some(start_speed);
        }
    }
    let mut search = Search {
        scene,
        generators,
        evaluators: sections.iter().map(|s| s.evaluator().clone()).collect(),
        sections,
        system,
        model,
        chords,
        validity: ValidityChecker::new(&always_present(scene)),
        goal: GoalRegion::new(scene.goal.clone()),
        points,
        opts,
        expansions: 0,
        checks: 0,
    };
    let n_legs = search.points.len() - 1;
    let mut chosen: Vec<Leg> = Vec::new();
    if !search.chain(n_legs - 1, &mut chosen) {
        return Err(PlanningError::NotFound(if search.expansions >= opts.max_expansions {
            format!(
                "no chain of legs through the waypoints within {} legs evaluated (max_expansions)",
                opts.max_expansions
            )
        } else {
            "no chain of legs through the waypoints: some leg has no admissible, collision-free path whose funnel fits the next one (try other waypoints, headings or speeds)".into()
        }));
    }
    chosen.reverse();
    let plan = search.assemble(&chosen, started);
    let report = check_plan(&plan, &CheckOptions { trials: 0, ..Default::default() })
        .map_err(|e| PlanningError::Unsupported(format!("the plan could not be checked: {e}")))?;
    let legs = chosen
        .iter()
        .map(|l| LegReport {
            generator: l.generator,
            clock0: l.clock0,
            duration: l.duration,
            entry_level: l.entry_level,
            path: l.label.clone(),
        })
        .collect();
    Ok(WaypointOutcome {
        entry_level: chosen[0].entry_level,
        certified: certified && report.problems.is_empty(),
        problems: report.problems,
        legs,
        expansions: search.expansions,
        plan,
    })
}

impl Search<'_> {
    /// Chooses leg `i` (ending where `chosen`'s last leg, the one after it, starts), then the
    /// legs before it; false if no choice works. `chosen` holds the legs from the last back.
    fn chain(&mut self, i: usize, chosen: &mut Vec<Leg>) -> bool {
        let candidates = self.candidates(i, chosen.last());
        for c in candidates {
            chosen.push(c);
            if i == 0 || self.chain(i - 1, chosen) {
                return true;
            }
            chosen.pop();
            if self.expansions >= self.opts.max_expansions {
                return false;
            }
        }
        false
    }

    /// The valid candidates of leg `i`, best first (largest entry level, then shortest).
    fn candidates(&mut self, i: usize, next: Option<&Leg>) -> Vec<Leg> {
        let (a, b) = (self.points[i], self.points[i + 1]);
        let starts = self.headings_at(i);
        let ends: Vec<f64> = match next {
            Some(n) => vec![self.model.pose_of(n.start()).expect("a model with poses").0[2]],
            None => self.headings_at(i + 1),
        };
        let (v0, v1) = (a[3].expect("speeds are filled"), b[3].expect("speeds are filled"));
        let mut out = Vec::new();
        for &th0 in &starts {
            for &th1 in &ends {
                let from = [a[0].unwrap(), a[1].unwrap(), th0];
                let to = [b[0].unwrap(), b[1].unwrap(), th1];
                let Some(start) = self.model.pose_state(from, v0) else { continue };
                for g in 0..self.generators.len() {
                    for c in
                        self.model.pose_connections(g, from, to, [v0, v1], &self.opts.turn_widths, self.opts.max_dt)
                    {
                        if self.expansions >= self.opts.max_expansions {
                            return sorted(out);
                        }
                        if let Some(leg) = self.leg(g, &start, c, next) {
                            out.push(leg);
                        }
                    }
                }
            }
        }
        sorted(out)
    }

    /// The candidate headings at point `i`: the given one, or evenly spaced ones and the
    /// directions to and from the neighbours.
    fn headings_at(&self, i: usize) -> Vec<f64> {
        if let Some(th) = self.points[i][2] {
            return vec![th];
        }
        let dir = |a: usize, b: usize| -> f64 {
            let (p, q) = (self.points[a], self.points[b]);
            // The heading, in the model's convention, of the direction from p to q.
            self.model.angle_of([q[0].unwrap() - p[0].unwrap(), q[1].unwrap() - p[1].unwrap()])
        };
        let mut hs = Vec::new();
        if i + 1 < self.points.len() {
            hs.push(dir(i, i + 1));
            hs.push(dir(i - 1, i + 1));
        }
        hs.push(dir(i - 1, i));
        let n = self.opts.headings;
        hs.extend((0..n).map(|k| -PI + TAU * k as f64 / n as f64));
        hs
    }

    /// The leg of generator `g` from `start` along the connection `c`, at its best clock, if
    /// one is valid and has an entry level.
    fn leg(&mut self, g: usize, start: &[f64], c: PoseConnection, next: Option<&Leg>) -> Option<Leg> {
        let phases = c.phases;
        let (mut x, mut t, mut segments) = (start.to_vec(), 0.0, Vec::new());
        super::assemble::push_phases(self.model.as_ref(), g, Some(0.0), &phases, &mut x, &mut t, &mut segments);
        let duration = t;
        let mut leg = Leg { generator: g, clock0: 0.0, phases, segments, label: c.label, duration, entry_level: 0.0 };
        let clocks: Vec<f64> = match self.generators[g].horizon {
            None => vec![0.0],
            Some(t) if duration <= t => {
                // The grid's last clock exactly `T − duration`, where a stopping leg must end.
                let n = self.opts.clocks.max(1);
                (0..=n).map(|k| if k == n { t - duration } else { (t - duration) * k as f64 / n as f64 }).collect()
            }
            Some(_) => return None,
        };
        let mut best: Option<(f64, f64)> = None;
        for clock in clocks {
            leg.clock0 = clock;
            if !self.admissible(&leg) {
                continue;
            }
            self.expansions += 1;
            if !self.free(&leg, next.is_none()) {
                continue;
            }

            if let Some(r) = self.entry_level(&leg, next) {
                if best.is_none_or(|(b, _)| r > b) {
                    best = Some((r, clock));
                }
            }
        }
        let (r, clock) = best?;
        leg.clock0 = clock;
        leg.entry_level = r;
        Some(leg)
    }

    /// Every sub-step of the leg admissible for its generator at its clock.
    fn admissible(&self, leg: &Leg) -> bool {
        let g = &self.generators[leg.generator];
        let mut pt = Vec::new();
        let mut y = Vec::new();
        for seg in &leg.segments {
            let h = seg.dt / ADMISSIBLE_SUB as f64;
            for (j, u) in seg.inputs.iter().enumerate() {
                let clock = leg.clock0 + seg.clock0 + seg.dt * j as f64;
                y.clone_from(&seg.states[j]);
                for s in 0..=ADMISSIBLE_SUB {
                    if !admissible(g, &y, u, clock + h * s as f64, &mut pt) {
                        return false;
                    }
                    if s < ADMISSIBLE_SUB {
                        self.model.propagate(&mut y, u, h);
                    }
                }
            }
        }
        true
    }

    /// The leg's funnel free over every sub-step, and (for the last leg) its final funnel in
    /// the goal. Plan time is unknown while chaining backwards, so obstacles with a time window
    /// count as always present.
    fn free(&mut self, leg: &Leg, last: bool) -> bool {
        let section = &self.sections[leg.generator];
        let (mut y, mut yq) = (Vec::new(), Vec::new());
        for seg in &leg.segments {
            let hq = seg.dt / SCENE_SUB as f64;
            for (j, u) in seg.inputs.iter().enumerate() {
                let clock = leg.clock0 + seg.clock0 + seg.dt * j as f64;
                y.clone_from(&seg.states[j]);
                for q in 0..SCENE_SUB {
                    yq.clone_from(&y);
                    self.model.propagate(&mut yq, u, hq);
                    let m = self.model.motion_bound(leg.generator, &y, u, hq);
                    let c = clock + hq * q as f64;
                    let ends = [(c, y.as_slice()), (c + hq, yq.as_slice())];
                    let v = substep_validity(section, &self.validity, 0.0, hq, ends, m.speed, m.turn, &mut self.checks);
                    if v != Validity::Free {
                        return false;
                    }
                    std::mem::swap(&mut y, &mut yq);
                }
            }
        }
        if last {
            let end = leg.segments.last().expect("a leg has a segment");
            let x = end.states.last().expect("a segment has samples");
            return section.at(leg.clock0 + end.t_end(), x).is_some_and(|e| self.goal.reached(&e));
        }
        true
    }

    /// The leg's entry level: the largest `ℓ ∈ [0, 1]` from which the level rule along the leg
    /// and through the joint into `next` leaves at most `next`'s entry level; `None` if even
    /// `ℓ = 0` fails.
    fn entry_level(&self, leg: &Leg, next: Option<&Leg>) -> Option<f64> {
        let Some(next) = next else { return Some(1.0) };
        let mut stretches: Vec<LevelStretch> = leg
            .segments
            .iter()
            .map(|seg| self.stretch(leg.generator, leg.clock0 + seg.clock0, seg.dt, &seg.states, &seg.inputs))
            .collect();
        let first = &next.segments[0];
        stretches.push(self.stretch(next.generator, next.clock0, first.dt, &first.states[..1], &[]));
        let fits = |l: f64| {
            track_levels(&stretches, l)
                .is_ok_and(|r| r.passes() && r.levels.last().is_some_and(|lv| lv[0] <= next.entry_level + 1e-12))
        };
        if !fits(0.0) {
            return None;
        }
        if fits(1.0) {
            return Some(1.0);
        }
        Some(check_levels::largest_level(0.0, 1.0, LEVEL_STEPS, fits))
    }

    fn stretch<'s>(
        &'s self,
        g: usize,
        clock0: f64,
        dt: f64,
        states: &'s [Vec<f64>],
        inputs: &'s [Vec<f64>],
    ) -> LevelStretch<'s> {
        LevelStretch {
            generator: &self.generators[g],
            evaluator: &self.evaluators[g],
            clock0,
            dt,
            states,
            inputs,
            between: &self.chords[g],
        }
    }

    /// The plan of the chosen legs (in plan order), propagated exactly from the start.
    fn assemble(&self, legs: &[Leg], started: Instant) -> Plan {
        let mut segments = Vec::new();
        let mut x = self.scene.start.clone();
        let mut t = 0.0;
        for leg in legs {
            let clock = self.generators[leg.generator].time_varying.then_some(leg.clock0);
            let model = self.model.as_ref();
            super::assemble::push_phases(model, leg.generator, clock, &leg.phases, &mut x, &mut t, &mut segments);
        }
        Plan {
            format: PLAN_FORMAT.into(),
            system: self.system.name.clone(),
            scene: self.scene.clone(),
            generators: self.generators.to_vec(),
            start: self.scene.start.clone(),
            segments,
            duration: t,
            stats: PlanStats {
                planning_ms: started.elapsed().as_secs_f64() * 1e3,
                nodes: self.expansions,
                collision_checks: self.checks,
                planner: "waypoints".into(),
                ..PlanStats::default()
            },
        }
    }
}

/// The scene with every obstacle present at all times.
fn always_present(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.obstacles.iter_mut().for_each(|o| o.time_window = None);
    s
}

/// Best first: the largest entry level, then the shortest.
fn sorted(mut legs: Vec<Leg>) -> Vec<Leg> {
    legs.sort_by(|a, b| b.entry_level.total_cmp(&a.entry_level).then(a.duration.total_cmp(&b.duration)));
    legs
}
