//! The workspace's dimension as a type: what the planners and the plan checker need of the plane
//! ([`Planar`]) or of space ([`Spatial`]), so that one funnel-tree RRT, one shortcutter and one
//! checker serve both.
//!
//! A [`Geometry`] names the scene, the funnel's cross-section on the position (an ellipse or an
//! ellipsoid), the validity checker, the goal and a position, and gives the few operations
//! whose formula depends on the dimension: sampling the workspace, the position of a reference
//! state, the speed that bounds the swept margin (`|ṗ_r|` in the plane, `hypot(|ṗ_r|, |ż_r|)`
//! in space), the sub-step test between samples, and for the plan checker ([`crate::check`])
//! the system's position states, whether a true position is free (in the workspace box, in no
//! obstacle present at the time) and whether the goal contains it. Everything else — propagation, admissibility,
//! steering, switching — is the reference model's and the generators', and does not know the
//! dimension.

use crate::collision::{Ellipse, Ellipsoid};
use crate::goal::GoalRegion;
use crate::goal3::SpatialGoal;
use crate::model::{Motion, ReferenceModel, Target};
use crate::plan::PlanScene;
use crate::scene::{Scene, Shape, Shape3, SpatialScene};
use crate::section::{FunnelSection, SectionError};
use crate::section3::{position_space, SpatialSection};
use crate::validity::{substep_validity, Validity, ValidityChecker};
use crate::validity3::{substep_validity3, SpatialValidity};
use funnel_core::{FunnelEvaluator, FunnelGenerator, System};
use rand::Rng;

/// A generator's funnel cut on the position: [`FunnelSection`] in the plane, [`SpatialSection`]
/// in space.
pub trait CrossSection: Clone + std::fmt::Debug + Send + Sync + Sized {
    /// The cross-section at one reference: an [`Ellipse`] or an [`Ellipsoid`].
    type Shape;
    /// The world cross-section at clock `t` and reference state `x_r`.
    fn at(&self, t: f64, xr: &[f64]) -> Option<Self::Shape>;
    /// The section grown to contain `E ⊕ B(δ)` at every reference (fixed sections).
    fn grown(&self, delta: f64) -> Option<Self>;
    /// The largest distance from the reference position to the cross-section (fixed sections).
    fn reach(&self) -> Option<f64>;
    /// The compiled generator.
    fn evaluator(&self) -> &FunnelEvaluator;
    /// True if the cross-section's shape in the reference frame is the same everywhere.
    fn is_fixed(&self) -> bool;
    /// True when the funnel between two samples lies in the two samples' grown funnels.
    fn bounded_between_samples(&self) -> bool;
}

macro_rules! cross_section {
    ($t:ty, $shape:ty) => {
        impl CrossSection for $t {
            type Shape = $shape;
            fn at(&self, t: f64, xr: &[f64]) -> Option<$shape> {
                <$t>::at(self, t, xr)
            }
            fn grown(&self, delta: f64) -> Option<Self> {
                <$t>::grown(self, delta)
            }
            fn reach(&self) -> Option<f64> {
                <$t>::reach(self)
            }
            fn evaluator(&self) -> &FunnelEvaluator {
                <$t>::evaluator(self)
            }
            fn is_fixed(&self) -> bool {
                <$t>::is_fixed(self)
            }
            fn bounded_between_samples(&self) -> bool {
                <$t>::bounded_between_samples(self)
            }
        }
    };
}
cross_section!(FunnelSection, Ellipse);
cross_section!(SpatialSection, Ellipsoid);

/// The dimension of a workspace (see the module doc).
pub trait Geometry: Copy + std::fmt::Debug + Send + Sync + 'static {
    /// The scene.
    type Scene: PlanScene + Send + Sync;
    /// The cross-section at one reference.
    type Shape: Clone + std::fmt::Debug;
    /// A generator's cross-section.
    type Section: CrossSection<Shape = Self::Shape>;
    /// The scene's validity checker (workspace and obstacles, with a broad phase).
    type Validity: std::fmt::Debug + Send + Sync;
    /// The goal region.
    type Goal: std::fmt::Debug + Send + Sync;
    /// A workspace position.
    type Point: Copy + std::fmt::Debug + AsRef<[f64]>;
    /// The state indices of a position: `[x, y]` or `[x, y, z]`.
    type States: Copy + std::fmt::Debug + Send + Sync + AsRef<[usize]>;

    /// `"2D"` or `"3D"`, for messages.
    const NAME: &'static str;
    /// The number of position coordinates: 2 or 3.
    const DIMENSION: usize;

    /// Generator `g`'s cross-section for `system`.
    fn section(g: &FunnelGenerator, system: &System) -> Result<Self::Section, SectionError>;
    /// The validity checker of `scene` (builds its broad phase once).
    fn validity(scene: &Self::Scene) -> Self::Validity;
    /// The goal of `scene`.
    fn goal(scene: &Self::Scene) -> Self::Goal;
    /// Tests cross-section `e` against the workspace and the obstacles present in `window`.
    fn check(validity: &Self::Validity, e: &Self::Shape, window: [f64; 2], checks: &mut u64) -> Validity;
    /// The funnel over one sub-step against the scene (see [`crate::validity`]).
    #[allow(clippy::too_many_arguments)]
    fn substep(
        section: &Self::Section,
        validity: &Self::Validity,
        t: f64,
        h: f64,
        ends: [(f64, &[f64]); 2],
        speed: f64,
        turn: f64,
        checks: &mut u64,
    ) -> Validity;
    /// True if a funnel around a reference at `p` may lie in the goal (`p` in its bounding box).
    fn may_hold(goal: &Self::Goal, p: Self::Point) -> bool;
    /// The goal's shape, for messages.
    fn describe_goal(goal: &Self::Goal) -> String;
    /// True if cross-section `e` lies inside the goal.
    fn reached(goal: &Self::Goal, e: &Self::Shape) -> bool;
    /// True if some of `shapes` (translated to the goal's centre) fits inside the goal.
    fn can_hold(goal: &Self::Goal, shapes: impl IntoIterator<Item = Self::Shape>) -> bool;
    /// A point of the goal, drawn uniformly.
    fn sample_goal(goal: &Self::Goal, rng: &mut impl Rng) -> Self::Point;
    /// A point of the workspace, drawn uniformly.
    fn sample_workspace(scene: &Self::Scene, rng: &mut impl Rng) -> Self::Point;
    /// The position of reference state `x`.
    fn position(model: &dyn ReferenceModel, x: &[f64]) -> Self::Point;
    /// The position's coordinates in the horizontal plane.
    fn plane_of(p: Self::Point) -> [f64; 2];
    /// The squared distance between two positions.
    fn distance2(a: Self::Point, b: Self::Point) -> f64;
    /// The point of the given coordinates (the first [`Geometry::DIMENSION`] of `c`).
    fn point(c: &[f64]) -> Self::Point;
    /// The ball of radius `r` about `p`, as a cross-section.
    fn ball(p: Self::Point, r: f64) -> Option<Self::Shape>;
    /// The centre of the goal's bounding box.
    fn goal_center(goal: &Self::Goal) -> Self::Point;
    /// A steering target at `p` with the direction of travel `d` (horizontal).
    fn target(p: Self::Point, direction: [f64; 2]) -> Target;
    /// The bound on the position's speed that the swept margin uses.
    fn speed(m: &Motion) -> f64;
    /// True if some obstacle of `scene` has a time window.
    fn timed(scene: &Self::Scene) -> bool;
    /// The states of `system` that are the position: the plane of its frame
    /// ([`System::position_plane`]; the first two states without one) or the frame's three
    /// position states ([`crate::section3::position_space`]); why not, if it has none.
    fn position_states(system: &System) -> Result<Self::States, String>;
    /// The position `(x_i)_{i ∈ states}` of a state `x` (of the system or of its reference,
    /// which share the position's indices); `None` if `x` is too short.
    fn point_at(x: &[f64], states: Self::States) -> Option<Self::Point>;
    /// True if the point `p` lies in the (closed) workspace box and in no obstacle present at
    /// time `t`: where the true system may be.
    fn position_free(scene: &Self::Scene, p: Self::Point, t: f64) -> bool;
    /// True if the point `p` lies in the (closed) goal region.
    fn in_goal(scene: &Self::Scene, p: Self::Point) -> bool;
    /// Why the funnel-tree RRT cannot plan `scene`, if it cannot (obstacles in state
    /// coordinates, waypoints: another planner's scenes).
    fn rrt_refusal(scene: &Self::Scene) -> Option<String>;
}

/// The geometry a scene lives in: what lets `Problem::new(scene, …)` know its dimension from
/// the scene alone.
pub trait SceneGeometry: Sized {
    /// [`Planar`] or [`Spatial`].
    type Geometry: Geometry<Scene = Self>;
}

impl SceneGeometry for Scene {
    type Geometry = Planar;
}

impl SceneGeometry for SpatialScene {
    type Geometry = Spatial;
}

/// The plane: scenes with a workspace of 4 numbers, ellipses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Planar;

/// Space: scenes with a workspace of 6 numbers, ellipsoids.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Spatial;

impl Geometry for Planar {
    type Scene = Scene;
    type Shape = Ellipse;
    type Section = FunnelSection;
    type Validity = ValidityChecker;
    type Goal = GoalRegion;
    type Point = [f64; 2];
    type States = [usize; 2];
    const NAME: &'static str = "2D";
    const DIMENSION: usize = 2;

    fn section(g: &FunnelGenerator, system: &System) -> Result<FunnelSection, SectionError> {
        FunnelSection::new(g, system)
    }
    fn validity(scene: &Scene) -> ValidityChecker {
        ValidityChecker::new(scene)
    }
    fn goal(scene: &Scene) -> GoalRegion {
        GoalRegion::new(scene.goal.clone())
    }
    #[inline]
    fn check(validity: &ValidityChecker, e: &Ellipse, window: [f64; 2], checks: &mut u64) -> Validity {
        validity.check(e, window, checks)
    }
    fn substep(
        section: &FunnelSection,
        validity: &ValidityChecker,
        t: f64,
        h: f64,
        ends: [(f64, &[f64]); 2],
        speed: f64,
        turn: f64,
        checks: &mut u64,
    ) -> Validity {
        substep_validity(section, validity, t, h, ends, speed, turn, checks)
    }
    #[inline]
    fn may_hold(goal: &GoalRegion, p: [f64; 2]) -> bool {
        goal.may_hold(p)
    }
    fn describe_goal(goal: &GoalRegion) -> String {
        format!("{:?}", goal.shape())
    }
    #[inline]
    fn reached(goal: &GoalRegion, e: &Ellipse) -> bool {
        goal.reached(e)
    }
    fn can_hold(goal: &GoalRegion, shapes: impl IntoIterator<Item = Ellipse>) -> bool {
        goal.can_hold(shapes)
    }
    fn sample_goal(goal: &GoalRegion, rng: &mut impl Rng) -> [f64; 2] {
        goal.sample(rng)
    }
    fn sample_workspace(scene: &Scene, rng: &mut impl Rng) -> [f64; 2] {
        let w = scene.workspace;
        [rng.gen_range(w[0]..=w[2]), rng.gen_range(w[1]..=w[3])]
    }
    #[inline]
    fn position(model: &dyn ReferenceModel, x: &[f64]) -> [f64; 2] {
        model.position(x)
    }
    fn plane_of(p: [f64; 2]) -> [f64; 2] {
        p
    }
    fn distance2(a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
    }
    fn point(c: &[f64]) -> [f64; 2] {
        [c[0], c[1]]
    }
    fn ball(p: [f64; 2], r: f64) -> Option<Ellipse> {
        Ellipse::disc(p, r)
    }
    fn goal_center(goal: &GoalRegion) -> [f64; 2] {
        goal.center()
    }
    fn target(p: [f64; 2], direction: [f64; 2]) -> Target {
        Target { position: p, direction, height: None }
    }
    fn speed(m: &Motion) -> f64 {
        m.speed
    }
    fn timed(scene: &Scene) -> bool {
        scene.obstacles.iter().any(|o| o.time_window.is_some())
    }
    fn position_states(system: &System) -> Result<[usize; 2], String> {
        Ok(system.position_plane())
    }
    fn point_at(x: &[f64], [i, j]: [usize; 2]) -> Option<[f64; 2]> {
        Some([*x.get(i)?, *x.get(j)?])
    }
    fn position_free(scene: &Scene, p: [f64; 2], t: f64) -> bool {
        Shape::Box(scene.workspace).contains(p)
            && !scene.obstacles.iter().any(|o| o.active_at(t) && o.shape.contains(p))
    }
    fn in_goal(scene: &Scene, p: [f64; 2]) -> bool {
        scene.goal.contains(p)
    }
    fn rrt_refusal(scene: &Scene) -> Option<String> {
        if let Some(c) = &scene.coords {
            return Some(format!(
                "the funnel-tree RRT plans in the position plane; this scene's obstacles live in ({}, {}): plan it \
                 with trajectory optimisation (planner::trajopt)",
                c[0], c[1]
            ));
        }
        (!scene.waypoints.is_empty()).then(|| {
            "this scene has waypoints, which the funnel-tree RRT does not follow: plan it with the waypoint planner (planner::waypoints)".into()
        })
    }
}

impl Geometry for Spatial {
    type Scene = SpatialScene;
    type Shape = Ellipsoid;
    type Section = SpatialSection;
    type Validity = SpatialValidity;
    type Goal = SpatialGoal;
    type Point = [f64; 3];
    type States = [usize; 3];
    const NAME: &'static str = "3D";
    const DIMENSION: usize = 3;

    fn section(g: &FunnelGenerator, system: &System) -> Result<SpatialSection, SectionError> {
        SpatialSection::new(g, system)
    }
    fn validity(scene: &SpatialScene) -> SpatialValidity {
        SpatialValidity::new(scene)
    }
    fn goal(scene: &SpatialScene) -> SpatialGoal {
        SpatialGoal::new(scene.goal.clone())
    }
    #[inline]
    fn check(validity: &SpatialValidity, e: &Ellipsoid, window: [f64; 2], checks: &mut u64) -> Validity {
        validity.check(e, window, checks)
    }
    fn substep(
        section: &SpatialSection,
        validity: &SpatialValidity,
        t: f64,
        h: f64,
        ends: [(f64, &[f64]); 2],
        speed: f64,
        turn: f64,
        checks: &mut u64,
    ) -> Validity {
        substep_validity3(section, validity, t, h, ends, speed, turn, checks)
    }
    #[inline]
    fn may_hold(goal: &SpatialGoal, p: [f64; 3]) -> bool {
        goal.may_hold(p)
    }
    fn describe_goal(goal: &SpatialGoal) -> String {
        format!("{:?}", goal.shape())
    }
    #[inline]
    fn reached(goal: &SpatialGoal, e: &Ellipsoid) -> bool {
        goal.reached(e)
    }
    fn can_hold(goal: &SpatialGoal, shapes: impl IntoIterator<Item = Ellipsoid>) -> bool {
        goal.can_hold(shapes)
    }
    fn sample_goal(goal: &SpatialGoal, rng: &mut impl Rng) -> [f64; 3] {
        goal.sample(rng)
    }
    fn sample_workspace(scene: &SpatialScene, rng: &mut impl Rng) -> [f64; 3] {
        let w = scene.workspace;
        [0, 1, 2].map(|i| rng.gen_range(w[i]..=w[i + 3]))
    }
    #[inline]
    fn position(model: &dyn ReferenceModel, x: &[f64]) -> [f64; 3] {
        model.position3(x)
    }
    fn plane_of(p: [f64; 3]) -> [f64; 2] {
        [p[0], p[1]]
    }
    fn distance2(a: [f64; 3], b: [f64; 3]) -> f64 {
        (0..3).map(|i| (a[i] - b[i]).powi(2)).sum()
    }
    fn point(c: &[f64]) -> [f64; 3] {
        [c[0], c[1], c[2]]
    }
    fn ball(p: [f64; 3], r: f64) -> Option<Ellipsoid> {
        Ellipsoid::ball(p, r)
    }
    fn goal_center(goal: &SpatialGoal) -> [f64; 3] {
        goal.center()
    }
    fn target(p: [f64; 3], direction: [f64; 2]) -> Target {
        Target { position: [p[0], p[1]], direction, height: Some(p[2]) }
    }
    fn speed(m: &Motion) -> f64 {
        m.speed3()
    }
    fn timed(scene: &SpatialScene) -> bool {
        scene.obstacles.iter().any(|o| o.time_window.is_some())
    }
    fn position_states(system: &System) -> Result<[usize; 3], String> {
        position_space(system).map(|s| s.position)
    }
    fn point_at(x: &[f64], [i, j, k]: [usize; 3]) -> Option<[f64; 3]> {
        Some([*x.get(i)?, *x.get(j)?, *x.get(k)?])
    }
    fn position_free(scene: &SpatialScene, p: [f64; 3], t: f64) -> bool {
        Shape3::Box(scene.workspace).contains(p)
            && !scene.obstacles.iter().any(|o| o.active_at(t) && o.shape.contains(p))
    }
    fn in_goal(scene: &SpatialScene, p: [f64; 3]) -> bool {
        scene.goal.contains(p)
    }
    fn rrt_refusal(scene: &SpatialScene) -> Option<String> {
        (!scene.waypoints.is_empty()).then(|| {
            "this 3D scene has waypoints; the funnel-tree RRT does not follow them and the waypoint planner plans in the plane only".into()
        })
    }
}
