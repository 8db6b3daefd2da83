//! The validity checker in space: a funnel's 3D cross-section against a [`SpatialScene`].
//!
//! As in the plane ([`crate::validity`]): a reference sample is valid when its funnel's
//! cross-section, an [`Ellipsoid`], lies in the workspace box and meets no obstacle present at
//! that time. Between samples the same swept margin holds: over a step of length `h` every point
//! `p_r + R₃(θ_r) q` of the cross-section (`|q| ≤ r`, the section's reach; `R₃` the rotation
//! about the vertical axis of [`crate::section3`], the identity without a heading) moves in a
//! time `s` by at most `|Δp_r| + |R₃(θ_r') − R₃(θ_r)| |q| ≤ v̄ s + 2 |sin(ω̄ s / 2)| r
//! ≤ s (v̄ + r ω̄)` — `R₃` leaves the height alone, so the plane's bound on the rotation carries
//! over — with `v̄` the bound on the reference's speed (now in 3D: `|ṗ_r|` including the climb
//! rate) and `ω̄` on its turn rate. So every cross-section of the first half of the step lies in
//! `E_k ⊕ B(δ)` and every one of the second half in `E_{k+1} ⊕ B(δ)`, `δ = (h/2)(v̄ + r ω̄)`;
//! checking each end's ellipsoid grown to contain `E ⊕ B(δ)` ([`Ellipsoid::grown`]) against the
//! obstacles present within half a step of it covers the whole continuous motion. The bound
//! needs what the plane's needs: [`SpatialSection::bounded_between_samples`].

use crate::collision::{inside_box3, Ellipsoid, ObstacleIndex3};
use crate::scene::SpatialScene;
use crate::section3::SpatialSection;
use crate::validity::{swept_margin, Validity};

/// Funnel cross-sections in space against a 3D scene: the workspace box and an obstacle index.
#[derive(Debug)]
pub struct SpatialValidity {
    workspace: [f64; 6],
    obstacles: ObstacleIndex3,
}

impl SpatialValidity {
    /// A checker for `scene` (builds the broad phase once).
    pub fn new(scene: &SpatialScene) -> Self {
        Self { workspace: scene.workspace, obstacles: ObstacleIndex3::new(&scene.obstacles) }
    }

    /// The workspace `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    pub fn workspace(&self) -> [f64; 6] {
        self.workspace
    }

    /// The obstacle index.
    pub fn obstacles(&self) -> &ObstacleIndex3 {
        &self.obstacles
    }

    /// Checks the cross-section `e` against the workspace ([`inside_box3`], exact) and every
    /// obstacle present at some time in `window = [t0, t1]` ([`ObstacleIndex3::first_contact`]:
    /// *some* obstacle it meets, not necessarily the lowest index); `checks` counts
    /// narrow-phase tests. No heap allocation.
    #[inline]
    pub fn check(&self, e: &Ellipsoid, window: [f64; 2], checks: &mut u64) -> Validity {
        if !inside_box3(e, &self.workspace) {
            return Validity::OutsideWorkspace;
        }
        match self.obstacles.first_contact(e, window, checks) {
            Some(i) => Validity::Obstacle(i),
            None => Validity::Free,
        }
    }
}

/// The funnel over one sub-step of `h` seconds from plan time `t` against the scene, as
/// [`crate::validity`]'s planar sub-step check: the cross-sections at both ends (`(clock, x_r)`
/// each), each grown by the swept margin `δ = (h/2)(speed + r · turn)` with `r` the section's
/// reach (for a section that is not fixed, the larger of the two ends' `|c − p_r| + a₀`), against
/// the obstacles present within `h/2` of each end. The first failing end's outcome, or `Free`; an
/// end without a cross-section (a non-finite reference) or a margin that is not a valid one (a
/// negative or non-finite `h`, `speed` or `turn`) is `OutsideWorkspace`, never a panic.
///
/// Sound between the samples only when [`SpatialSection::bounded_between_samples`] holds.
#[allow(clippy::too_many_arguments)]
pub fn substep_validity3(
    section: &SpatialSection,
    checker: &SpatialValidity,
    t: f64,
    h: f64,
    ends: [(f64, &[f64]); 2],
    speed: f64,
    turn: f64,
    checks: &mut u64,
) -> Validity {
    let es = ends.map(|(clock, xr)| section.at(clock, xr));
    let p = section.space().position;
    let reach = section.reach().unwrap_or_else(|| {
        es.iter().zip(&ends).fold(0.0f64, |m, (e, (_, xr))| match e {
            Some(e) => {
                let c = e.center();
                let d = [0, 1, 2].map(|i| c[i] - xr[p[i]]);
                m.max((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() + e.semi_axes()[0])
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
