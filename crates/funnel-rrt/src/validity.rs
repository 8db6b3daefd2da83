//! The validity checker: a funnel cross-section against the scene.
//!
//! A reference sample is valid when its funnel's position cross-section lies in the workspace
//! and meets no obstacle present at that time. Between samples the check stays conservative:
//! over a step of length `h`, every point of the cross-section moves by at most
//!
//! ```text
//! δ = (h/2) · (v̄ + r · ω̄)
//! ```
//!
//! in each half of the step, where `v̄` bounds the reference's speed, `ω̄` its turn rate and
//! `r` the cross-section's reach (the largest distance from the reference position to a point
//! of the cross-section): a point `p_r + R(θ_r) q` with `|q| ≤ r` moves by
//! `|Δp_r| + |R(θ_r') − R(θ_r)| |q| ≤ v̄ s + 2 |sin(ω̄ s / 2)| r ≤ s (v̄ + r ω̄)` over a time `s`.
//! So every cross-section of the first half of the step lies in `E_k ⊕ B(δ)` and every one of
//! the second half in `E_{k+1} ⊕ B(δ)`, where `E_k` is the cross-section at sample `k`. Checking
//! each sample's ellipse grown to contain `E ⊕ B(δ)` ([`Ellipse::grown`]) against the obstacles
//! present at any time within half a step of the sample covers the whole continuous motion.
//! The bound needs the cross-section's shape to be fixed in the reference frame (`V̂`
//! independent of the reference), which [`crate::section::FunnelSection::is_fixed`] reports —
//! or, for a time-varying `V̂ = eᵀP(t)e` with `P` affine in `t`, a short enough step: between
//! two clocks `P(t)` is a convex combination of the ends', so `{V̂(t) ≤ β}` lies in the union of
//! the two ends' funnels, and the reach is the larger of the ends' (`substep_validity`).

use crate::collision::{inside_box, Ellipse, ObstacleIndex};
use crate::scene::Scene;

/// The outcome of a validity check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Validity {
    /// In the workspace, off every obstacle present.
    Free,
    /// Not inside the workspace.
    OutsideWorkspace,
    /// Meets this obstacle (its index in the scene).
    Obstacle(usize),
}

/// The grown-ellipse margin `δ = (h/2)(v̄ + r ω̄)` of a step (see the module doc).
#[inline]
pub(crate) fn swept_margin(h: f64, speed: f64, reach: f64, turn_rate: f64) -> f64 {
    0.5 * h * (speed + reach * turn_rate)
}

/// The funnel over one sub-step of `h` seconds from plan time `t` against the scene: the
/// cross-sections at both ends (`(clock, x_r)` each), each grown by the swept margin of the
/// sub-step with the reference's speed and turn-rate bounds `speed`, `turn`, and the reach of
/// `section` (for a section that is not fixed, the larger reach of the two ends), against the
/// obstacles present within `h/2` of each end. The first failing end's outcome, or `Free`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn substep_validity(
    section: &crate::section::FunnelSection,
    checker: &ValidityChecker,
    t: f64,
    h: f64,
    ends: [(f64, &[f64]); 2],
    speed: f64,
    turn: f64,
    checks: &mut u64,
) -> Validity {
    let es = ends.map(|(clock, xr)| section.at(clock, xr));
    let reach = section.reach().unwrap_or_else(|| {
        es.iter().zip(&ends).fold(0.0f64, |m, (e, (_, xr))| match e {
            Some(e) => {
                // From the reference's position: the plane's states, which need not be the
                // first two (a spec may order its states as it likes).
                let c = e.center();
                let [i, j] = section.plane();
                m.max((c[0] - xr[i]).hypot(c[1] - xr[j]) + e.semi_axes().0)
            }
            None => f64::INFINITY,
        })
    });
    let margin = swept_margin(h, speed, reach, turn);
    for (k, e) in es.iter().enumerate() {
        let tt = t + h * k as f64;
        let v = match e.as_ref().and_then(|e| e.grown(margin)) {
            Some(e) => checker.check(&e, [tt - 0.5 * h, tt + 0.5 * h], checks),
            None => Validity::OutsideWorkspace,
        };
        if v != Validity::Free {
            return v;
        }
    }
    Validity::Free
}

/// Funnel cross-sections against a scene: the workspace and an obstacle index.
#[derive(Debug)]
pub struct ValidityChecker {
    workspace: [f64; 4],
    obstacles: ObstacleIndex,
}

impl ValidityChecker {
    /// A checker for `scene` (builds the broad phase once).
    pub fn new(scene: &Scene) -> Self {
        Self { workspace: scene.workspace, obstacles: ObstacleIndex::new(&scene.obstacles) }
    }

    /// The obstacle index.
    pub fn obstacles(&self) -> &ObstacleIndex {
        &self.obstacles
    }

    /// Checks the cross-section `e` against the workspace and every obstacle present at some
    /// time in `window = [t0, t1]`; `checks` counts narrow-phase tests. No heap allocation.
    #[inline]
    pub fn check(&self, e: &Ellipse, window: [f64; 2], checks: &mut u64) -> Validity {
        if !inside_box(e, &self.workspace) {
            return Validity::OutsideWorkspace;
        }
        match self.obstacles.first_contact(e, window, checks) {
            Some(i) => Validity::Obstacle(i),
            None => Validity::Free,
        }
    }
}
