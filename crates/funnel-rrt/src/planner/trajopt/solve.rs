//! The method: one schedule solved, every admissible combination of obstacle sides as one QP
//! (built in `qp.rs`), the cheapest feasible kept, re-checked (`recheck.rs`) and assembled into
//! a plan.

use super::outcome::{status_of, JointReport, TrajoptOutcome, TrajoptStatus};
use super::problem::TrajoptProblem;
use super::schedule::{Schedule, Side, TrajoptOptions};
use super::{dwell, qp, MAX_SIDE_COMBINATIONS};
use crate::plan::{Plan, PlanStats, Segment, PLAN_FORMAT};
use crate::switching;
use clarabel::solver::SolverStatus;
use std::time::Instant;

impl TrajoptProblem {
    /// Solves one schedule: every admissible combination of obstacle sides (see the module
    /// doc), keeping the cheapest feasible.
    pub fn solve(&self, schedule: &Schedule, opts: &TrajoptOptions) -> TrajoptOutcome {
        let started = Instant::now();
        let mut out = TrajoptOutcome {
            status: TrajoptStatus::Infeasible,
            schedule: schedule.clone(),
            sides: vec![],
            solve_time: 0.0,
            qps: 0,
            cost: None,
            plan: None,
            joints: vec![],
            certified: false,
        };
        if let Err(why) = self.check_schedule(schedule, opts) {
            out.status = TrajoptStatus::Refused(why);
            return out;
        }
        let gos = self.gen_of_step(schedule);
        let windows = match dwell::dwell_windows(self, schedule, &gos) {
            Ok(w) => w,
            Err(why) => {
                out.status = TrajoptStatus::Refused(why);
                return out;
            }
        };
        let combos: usize = self.side_options.iter().map(|s| s.len()).product();
        let side_sets: Vec<Vec<Side>> = if combos == 0 {
            vec![] // an obstacle with no side: infeasible for every schedule
        } else if combos <= MAX_SIDE_COMBINATIONS {
            (0..combos)
                .map(|mut c| {
                    self.side_options
                        .iter()
                        .map(|s| {
                            let v = s[c % s.len()];
                            c /= s.len();
                            v
                        })
                        .collect()
                })
                .collect()
        } else {
            // The side the obstacle-free solution lies on.
            let free = qp::solve(&self.without_obstacles(), &gos, &[], &windows);
            out.qps += 1;
            out.solve_time += free.solve_time;
            if !matches!(free.status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
                out.status = status_of(free.status);
                return out;
            }
            vec![self
                .obstacles
                .iter()
                .map(|o| {
                    let ks: Vec<usize> =
                        (0..=self.n_steps).filter(|&k| o.active_near(self.time(k), 0.5 * self.h)).collect();
                    let mean = ks.iter().map(|&k| free.z[k * self.model.n() + self.coord]).sum::<f64>()
                        / ks.len().max(1) as f64;
                    if mean >= 0.5 * (o.lo + o.hi) {
                        Side::Above
                    } else {
                        Side::Below
                    }
                })
                .collect()]
        };
        let mut best: Option<(qp::QpResult, Vec<Side>)> = None;
        let mut failure: Option<TrajoptStatus> = None;
        for sides in side_sets {
            let r = qp::solve(self, &gos, &sides, &windows);
            out.qps += 1;
            out.solve_time += r.solve_time;
            match r.status {
                SolverStatus::Solved | SolverStatus::AlmostSolved => {
                    if best.as_ref().is_none_or(|(b, _)| r.cost < b.cost) {
                        best = Some((r, sides));
                    }
                }
                SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {}
                s => failure = Some(status_of(s)),
            }
        }
        let Some((r, sides)) = best else {
            out.status = failure.unwrap_or(TrajoptStatus::Infeasible);
            return out;
        };
        out.sides = sides.clone();
        // Re-propagate from x_0 with the inputs clamped into their bounds, and re-check.
        let (n, m) = (self.model.n(), self.model.m());
        let mut inputs = Vec::with_capacity(self.n_steps);
        let mut states = vec![self.start.clone()];
        for (k, &g) in gos.iter().enumerate() {
            let l = &self.limits[g];
            let u: Vec<f64> =
                (0..m).map(|j| r.z[n * (self.n_steps + 1) + k * m + j].clamp(l.input_lo[j], l.input_hi[j])).collect();
            let next = self.disc.step(&states[k], &u);
            states.push(next);
            inputs.push(u);
        }
        let violations = self.violations(&gos, &sides, &windows, &states, &inputs);
        if let Some(v) = violations.first() {
            out.status = TrajoptStatus::SolverFailed(format!(
                "Clarabel's solution ({:?}) fails the re-check: {v} ({} violations)",
                r.status,
                violations.len()
            ));
            return out;
        }
        out.cost = Some(self.h * inputs.iter().flatten().map(|u| u * u).sum::<f64>());
        let mut bounds = vec![0];
        bounds.extend(&schedule.switch_steps);
        bounds.push(self.n_steps);
        let stretches: Vec<switching::LevelStretch> = bounds
            .windows(2)
            .map(|w| {
                let g = gos[w[0]];
                switching::LevelStretch {
                    generator: &self.generators[g],
                    evaluator: &self.evaluators[g],
                    clock0: 0.0,
                    dt: self.h,
                    states: &states[w[0]..=w[1]],
                    inputs: &inputs[w[0]..w[1]],
                    between: &self.limits[g].chord,
                }
            })
            .collect();
        let levels = match switching::track_levels(&stretches, 0.0) {
            Ok(l) => l,
            Err(e) => {
                out.status = TrajoptStatus::SolverFailed(format!("the level rule could not be evaluated: {e}"));
                return out;
            }
        };
        out.joints = levels
            .joints
            .iter()
            .map(|j| {
                let s = bounds[j.stretch + 1];
                JointReport {
                    step: s,
                    time: self.time(s),
                    from: gos[s - 1],
                    to: gos[s],
                    inclusion_ratio: j.inclusion_ratio,
                    level_before: j.level_before,
                    level_after: j.level_after,
                    can_switch: j.passes,
                }
            })
            .collect();
        out.certified = out.joints.iter().all(|j| j.can_switch);
        out.plan = Some(self.plan(schedule, &gos, states, inputs, started.elapsed().as_secs_f64() * 1e3));
        out.status = TrajoptStatus::Solved;
        out
    }

    fn check_schedule(&self, s: &Schedule, opts: &TrajoptOptions) -> Result<(), String> {
        if s.sequence.is_empty() || s.sequence.len() != s.switch_steps.len() + 1 {
            return Err(format!(
                "a sequence of {} generators needs {} switch steps, got {}",
                s.sequence.len(),
                s.sequence.len().saturating_sub(1),
                s.switch_steps.len()
            ));
        }
        if let Some(g) = s.sequence.iter().find(|&&g| g >= self.generators.len()) {
            return Err(format!("generator {g} does not exist; the problem has {}", self.generators.len()));
        }
        if s.sequence.windows(2).any(|w| w[0] == w[1]) {
            return Err(format!("sequence {:?} repeats a generator at a joint", s.sequence));
        }
        opts.switch_rule.admits(&s.switch_steps, self.n_steps)?;
        let g0 = s.sequence[0];
        let inside = self.evaluators[g0].contains_state(&self.system, 0.0, &self.start, &self.start).unwrap_or(false);
        if !inside {
            return Err(format!("the start {:?} is not inside generator {g0}'s funnel around itself", self.start));
        }
        Ok(())
    }

    fn plan(&self, s: &Schedule, gos: &[usize], states: Vec<Vec<f64>>, inputs: Vec<Vec<f64>>, ms: f64) -> Plan {
        // Embed the generators used, in order of first use.
        let mut used: Vec<usize> = Vec::new();
        for &g in &s.sequence {
            if !used.contains(&g) {
                used.push(g);
            }
        }
        let mut bounds = vec![0];
        bounds.extend(&s.switch_steps);
        bounds.push(self.n_steps);
        let segments = bounds
            .windows(2)
            .map(|w| Segment {
                generator: used.iter().position(|&g| g == gos[w[0]]).expect("used"),
                t0: self.time(w[0]),
                clock0: 0.0,
                dt: self.h,
                states: states[w[0]..=w[1]].to_vec(),
                inputs: inputs[w[0]..w[1]].to_vec(),
            })
            .collect();
        Plan {
            format: PLAN_FORMAT.into(),
            system: self.system.name.clone(),
            scene: self.scene.clone(),
            generators: used.iter().map(|&g| self.generators[g].clone()).collect(),
            start: self.start.clone(),
            segments,
            duration: self.time(self.n_steps),
            stats: PlanStats { planning_ms: ms, planner: "trajopt".into(), ..PlanStats::default() },
        }
    }
}
