//! The problem definition: a scene, the generators a plan may use, and what follows from them
//! (the system, each generator's cross-section and limits, the start reference).
//!
//! Building a [`Problem`] is where bad input is refused, each with what is wrong: a generator
//! that is not certified (unless allowed), generators of different systems, a start of another
//! dimension than the system's, a start outside the first funnel or whose funnel meets an
//! obstacle, a goal smaller than every funnel.

use crate::geometry::{CrossSection, Geometry, Planar, SceneGeometry, Spatial};
use crate::model::{ModelError, ReferenceModel, RegionIndex};
use crate::plan::PlanScene;
use crate::scene::SceneError;
use crate::validity::Validity;
use funnel_core::{FunnelGenerator, System};
use thiserror::Error;

/// Why a problem cannot be planned, or a plan was not found.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanningError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A generator cannot be used.
    #[error("generator {index} (`{name}`): {message}")]
    Generator {
        /// Its position in the list given.
        index: usize,
        /// Its name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The start cannot begin a plan.
    #[error("start {start:?}: {message}")]
    Start {
        /// The true start state.
        start: Vec<f64>,
        /// What is wrong.
        message: String,
    },
    /// The goal region cannot hold any funnel.
    #[error("goal: {0}")]
    Goal(String),
    /// The planner has no steering for this system's reference model.
    #[error("{0}")]
    Unsupported(String),
    /// The system's reference model cannot be planned with (no position, an unbounded
    /// motion).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The search ended without a plan (the waypoint planner's: no chain of legs), with why.
    #[error("no plan: {0}")]
    NotFound(String),
    /// An option is out of range.
    #[error("option `{name}`: {message}")]
    Option {
        /// The option.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// Options of [`Problem::new`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProblemOptions {
    /// Accept generators whose certificate did not pass (for experiments; plans made with them
    /// are never reported as certified).
    pub allow_uncertified: bool,
}

/// A planning problem, checked: in the plane (`Problem`, [`Planar`]) or in space
/// ([`SpatialProblem`]).
#[derive(Debug)]
pub struct Problem<G: Geometry = Planar> {
    /// The scene.
    pub scene: G::Scene,
    /// The generators, in the order given.
    pub generators: Vec<FunnelGenerator>,
    /// The system they were computed for.
    pub system: System,
    /// Each generator's position cross-section.
    pub sections: Vec<G::Section>,
    /// The reference model of the system, with each generator's limits.
    pub model: Box<dyn ReferenceModel>,
    /// Each generator's region, indexed for admissibility tests.
    pub(crate) regions: Vec<RegionIndex>,
    /// The validity checker of the scene.
    pub validity: G::Validity,
    /// The goal.
    pub goal: G::Goal,
    /// The start reference: the true start with restricted states clamped into the region.
    pub start_reference: Vec<f64>,
    /// The generator whose funnel contains the true start.
    pub start_generator: usize,
    /// True if every generator is certified.
    pub certified: bool,
}

/// A planning problem in space.
pub type SpatialProblem = Problem<Spatial>;

impl<G: Geometry> Problem<G> {
    /// Checks the scene and the generators and builds the problem.
    pub fn new<S>(scene: S, generators: Vec<FunnelGenerator>, opts: ProblemOptions) -> Result<Self, PlanningError>
    where
        S: SceneGeometry<Geometry = G> + PlanScene,
        G: Geometry<Scene = S>,
    {
        scene.validate()?;
        if let Some(why) = G::rrt_refusal(&scene) {
            return Err(PlanningError::Unsupported(why));
        }
        if generators.is_empty() {
            return Err(PlanningError::Unsupported("a plan needs at least one generator".into()));
        }
        let gen_err = |i: usize, g: &FunnelGenerator, m: String| PlanningError::Generator {
            index: i,
            name: g.name.clone(),
            message: m,
        };
        let mut system: Option<System> = None;
        let mut certified = true;
        for (i, g) in generators.iter().enumerate() {
            g.validate().map_err(|e| gen_err(i, g, e.to_string()))?;
            if !g.certificate.is_certified() {
                certified = false;
                if !opts.allow_uncertified {
                    return Err(gen_err(i, g, "is not certified (its SOS check or its simulation check did not pass); pass --allow-uncertified to plan with it anyway".into()));
                }
            }
            let sys = g.system().map_err(|e| gen_err(i, g, e.to_string()))?;
            if sys.states != g.state_vars
                || sys.reference.states != g.ref_state_vars
                || sys.reference.inputs != g.ref_input_vars
            {
                return Err(gen_err(i, g, format!("its variables do not match its system `{}`", sys.name)));
            }
            match &system {
                None => system = Some(sys),
                Some(s0) => {
                    if s0.name != sys.name || s0.states != sys.states || s0.reference.states != sys.reference.states {
                        return Err(gen_err(
                            i,
                            g,
                            format!("is for the system `{}`, generator 0 for `{}`", sys.name, s0.name),
                        ));
                    }
                }
            }
        }
        let system = system.expect("at least one generator");
        let start = scene.start().to_vec();
        if start.len() != system.n_states() {
            return Err(PlanningError::Start {
                start: start.clone(),
                message: format!(
                    "has {} entries; the system `{}` has the {} states {:?}",
                    start.len(),
                    system.name,
                    system.n_states(),
                    system.states
                ),
            });
        }
        if let (None, Some(why)) = (system.frame(), system.frame_error()) {
            return Err(ModelError::NoPosition { system: system.name.clone(), why: why.to_string() }.into());
        }
        let model = crate::model::for_generators(&system, &generators)?;
        let mut sections = Vec::new();
        for (i, g) in generators.iter().enumerate() {
            let s = G::section(g, &system).map_err(|e| gen_err(i, g, e.message))?;
            if !s.is_fixed() {
                return Err(gen_err(i, g, "V̂ depends on the reference or on time; the planner's swept check between samples needs a cross-section of fixed shape".into()));
            }
            if g.region.horizon().is_some() {
                return Err(gen_err(
                    i,
                    g,
                    "the region is time-varying; the RRT plans with time-invariant generators".into(),
                ));
            }
            let m = model.top_motion(i);
            if !(G::speed(&m).is_finite() && m.turn.is_finite()) {
                return Err(gen_err(
                    i,
                    g,
                    format!(
                        "its region does not bound how fast the reference moves (speed ≤ {}, turn rate ≤ {}): bound the states and inputs the position's and heading's reference dynamics use",
                        G::speed(&m), m.turn
                    ),
                ));
            }
            if G::speed(&m) <= 0.0 {
                return Err(gen_err(i, g, "its region does not let the reference's position move".into()));
            }
            if let Some(why) = model.steering_refusal(i) {
                return Err(gen_err(i, g, why));
            }
            sections.push(s);
        }
        let regions: Vec<RegionIndex> = generators.iter().map(RegionIndex::new).collect();
        let validity = G::validity(&scene);
        let goal = G::goal(&scene);
        // The goal must hold some funnel (at some heading, for a model with one).
        let mut probe = start.clone();
        let headings: Vec<Option<f64>> = match model.heading() {
            Some(_) => (0..72).map(|k| Some(-std::f64::consts::PI + k as f64 * std::f64::consts::TAU / 72.0)).collect(),
            None => vec![None],
        };
        let fits = sections.iter().any(|s| {
            G::can_hold(
                &goal,
                headings.iter().filter_map(|th| {
                    if let (Some(th), Some(h)) = (th, model.heading()) {
                        probe[h] = *th;
                    }
                    s.at(0.0, &probe)
                }),
            )
        });
        if !fits {
            return Err(PlanningError::Goal(format!(
                "the goal region {} is smaller than every funnel's cross-section at every heading; no plan can end with the funnel inside it",
                G::describe_goal(&goal)
            )));
        }
        // The start reference: the true start, with restricted reference states clamped into
        // the region; the true start must then lie in that funnel.
        let mut start_generator = None;
        let mut start_reference = start.clone();
        let mut why = String::new();
        for (i, g) in generators.iter().enumerate() {
            let mut xr = start.clone();
            for b in g.region.bounds() {
                if let Some(k) = g.ref_state_vars.iter().position(|v| *v == b.name) {
                    xr[k] = xr[k].clamp(b.lower.eval(0.0), b.upper.eval(0.0));
                }
            }
            let inside = sections[i].evaluator().contains_state(&system, 0.0, &start, &xr).unwrap_or(false);
            if inside {
                start_generator = Some(i);
                start_reference = xr;
                break;
            }
            why = format!(
                "the nearest admissible reference {xr:?} of generator `{}` has the start outside its funnel",
                g.name
            );
        }
        let start_generator = start_generator.ok_or_else(|| PlanningError::Start {
            start: start.clone(),
            message: format!("lies in no generator's funnel around an admissible reference: {why}"),
        })?;
        let e = sections[start_generator].at(0.0, &start_reference).ok_or_else(|| PlanningError::Start {
            start: start.clone(),
            message: "the first funnel has no cross-section".into(),
        })?;
        let mut checks = 0;
        match G::check(&validity, &e, [0.0, 0.0], &mut checks) {
            Validity::Free => {}
            Validity::OutsideWorkspace => {
                return Err(PlanningError::Start {
                    start: start.clone(),
                    message: "the first funnel's cross-section is not inside the workspace".into(),
                })
            }
            Validity::Obstacle(i) => {
                return Err(PlanningError::Start {
                    start: start.clone(),
                    message: format!("the first funnel's cross-section meets obstacle {i}"),
                })
            }
        }
        Ok(Self {
            scene,
            generators,
            system,
            sections,
            model,
            regions,
            validity,
            goal,
            start_reference,
            start_generator,
            certified,
        })
    }

    /// The cross-section of generator `g` at reference `x_r` (time-invariant generators).
    pub fn section(&self, g: usize, xr: &[f64]) -> Option<G::Shape> {
        self.sections[g].at(0.0, xr)
    }
}
