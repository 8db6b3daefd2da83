//! A generator's funnel cross-section on the scene's plane, ready for the planner's inner loop.
//!
//! The scene lives in the plane of the system's position states (its frame's plane,
//! [`funnel_core::Frame`]; the first two states when a system has no frame). For a
//! `planar_vehicle` error map the position errors live in the reference frame,
//! `Δp = R(θ_r) (e_along, e_cross)` with `R = [t n]` the frame's axes at the reference heading
//! (`[[sin θ_r, cos θ_r], [cos θ_r, −sin θ_r]]` in the paper's convention), so the world
//! cross-section at a reference `x_r` is the ellipse with centre `p_r + R c` and shape `R Σ Rᵀ`,
//! where `(c, Σ)` is the projection of `{e : V̂(e, x_r) ≤ β}` onto the position errors. For a
//! `difference` map it is `p_r + c` with shape `Σ`.
//!
//! When `V̂` does not depend on `t`, `(c, Σ)` is computed once and every query is a 2×2
//! rotation: no allocation, no factorisation but the 2×2 Cholesky of [`Ellipse::new`].
//! Otherwise each query projects `V̂` afresh.
//!
//! A `V̂ = eᵀP(x_r)e` that depends on the reference (`degree_v_ref`) is drawn and checked by its
//! reference-free outer funnel ([`FunnelGenerator::reference_free_outer`]): one fixed shape
//! that holds the funnel at every reference state of the region. That is sound for every check
//! here (each cross-section lies inside the outer one) and makes the swept bound between samples
//! apply; it is conservative by how much `P` varies over the region. Levels and feedback
//! ([`FunnelSection::evaluator`]) stay the generator's own.

use crate::collision::Ellipse;
use funnel_core::{FunnelEvaluator, FunnelGenerator, HeadingConvention, System};

/// The evaluator of `g`'s funnel geometry: `g`'s own, or its reference-free outer funnel's when
/// `V̂` depends on the reference (see the module doc). Every check of a funnel against a scene
/// goes through it; levels and feedback use `g.evaluator()`.
pub(crate) fn geometry_evaluator(g: &FunnelGenerator) -> funnel_core::Result<FunnelEvaluator> {
    g.reference_free_outer()?.evaluator()
}

/// What a cross-section of either dimension needs of a generator: its evaluator (levels and
/// feedback), the evaluator of its geometry (see [`geometry_evaluator`]), whether that geometry
/// moves with `t` (else one projection serves every query), and whether the funnel between two
/// samples is bounded by the two samples' funnels (the outer `V̂` at most affine in `t`).
pub(crate) struct FunnelGeometry {
    /// `g.evaluator()`.
    pub(crate) evaluator: FunnelEvaluator,
    /// The reference-free outer funnel's evaluator.
    pub(crate) geometry: FunnelEvaluator,
    /// The outer funnel depends on `t` (it depends on no reference state by construction).
    pub(crate) varies: bool,
    /// The outer `V̂` has degree ≤ 1 in `t`.
    pub(crate) between_samples: bool,
}

impl FunnelGeometry {
    /// The geometry of `g`, or the core's error in words.
    pub(crate) fn of(g: &FunnelGenerator) -> Result<Self, String> {
        let evaluator = g.evaluator().map_err(|e| e.to_string())?;
        let outer = g.reference_free_outer().map_err(|e| e.to_string())?;
        let geometry = outer.evaluator().map_err(|e| e.to_string())?;
        let varies = outer.v.depends_on(funnel_core::generator::TIME_VAR);
        let between_samples = outer.v.degree_in(funnel_core::generator::TIME_VAR) <= 1;
        Ok(Self { evaluator, geometry, varies, between_samples })
    }
}

/// A vehicle's heading state and its convention: the first two position errors rotate with it.
pub(crate) type VehicleHeading = (usize, HeadingConvention);

/// The error coordinates of the position states `states` (the frame's position, in its order)
/// and the heading that rotates the first two, as [`position_plane`] and
/// [`crate::section3::position_space`] take them: for a `planar_vehicle` map with a heading,
/// `e_along, e_cross` (errors 0 and 1) for the first two and the additive error of each further
/// one; otherwise every state's additive error ([`System::state_error`]). An error if a state
/// has no additive error.
pub(crate) fn position_errors<const N: usize>(
    system: &System,
    states: [usize; N],
) -> Result<([usize; N], Option<VehicleHeading>), String> {
    let heading = match (system.error_map, system.frame().and_then(|f| f.heading)) {
        (funnel_core::ErrorMapKind::PlanarVehicle, Some(h)) => Some((h.state, h.convention)),
        _ => None,
    };
    let rotated = if heading.is_some() { 2.min(N) } else { 0 };
    let mut coords = [0usize; N];
    for (k, (c, &i)) in coords.iter_mut().zip(&states).enumerate() {
        *c = if k < rotated {
            k
        } else {
            system.state_error(i).ok_or_else(|| {
                format!("the position state {i} of `{}` has no additive error under its error map", system.name)
            })?
        };
    }
    Ok((coords, heading))
}

/// The position cross-section of one generator's funnel.
#[derive(Clone, Debug)]
pub struct FunnelSection {
    evaluator: FunnelEvaluator,
    /// The evaluator of the funnel's geometry: the generator's, or its reference-free outer
    /// funnel's when `V̂` depends on the reference.
    geometry: FunnelEvaluator,
    /// The position states of the plane.
    plane: [usize; 2],
    /// The error coordinates of the position: `e_along, e_cross` (0, 1) for a vehicle, the
    /// plane's states' errors for a difference map.
    coords: [usize; 2],
    /// A vehicle's heading state and its convention: the position errors rotate with it.
    heading: Option<(usize, HeadingConvention)>,
    /// `(c, Σ)` in error coordinates when `V̂` is independent of `t` and `x_r`.
    fixed: Option<([f64; 2], [[f64; 2]; 2])>,
    /// The largest distance from the reference position to a point of the cross-section, when
    /// fixed: `|c| + a` with `a` the largest semi-axis.
    reach: Option<f64>,
    /// Whether the funnel between two samples is bounded by the two samples' funnels: a fixed
    /// shape (the outer funnel's, for `V̂` depending on `x_r`), or `V̂` affine in `t` (see
    /// [`crate::validity`]).
    between_samples: bool,
}

/// Why a generator has no usable position cross-section.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("generator `{name}`: {message}")]
pub struct SectionError {
    /// The generator's name.
    pub name: String,
    /// What is wrong.
    pub message: String,
}

impl FunnelSection {
    /// The cross-section of `g`'s funnel for `system` (the system it was computed for).
    pub fn new(g: &FunnelGenerator, system: &System) -> Result<Self, SectionError> {
        let err = |m: String| SectionError { name: g.name.clone(), message: m };
        let PositionPlane { plane, coords, heading } = position_plane(system).map_err(err)?;
        // The outer funnel depends on no reference state: only t can move its shape.
        let FunnelGeometry { evaluator, geometry, varies, between_samples } = FunnelGeometry::of(g).map_err(err)?;
        let (fixed, reach) = if varies {
            (None, None)
        } else {
            let zeros = vec![0.0; g.ref_state_vars.len()];
            let el = geometry.project(0.0, &zeros, &coords).map_err(|e| err(e.to_string()))?;
            let c = [el.center[0], el.center[1]];
            let s = [[el.shape[(0, 0)], el.shape[(0, 1)]], [el.shape[(1, 0)], el.shape[(1, 1)]]];
            let probe =
                Ellipse::new(c, s).ok_or_else(|| err("the funnel's position cross-section is degenerate".into()))?;
            let a = probe.semi_axes().0;
            (Some((c, s)), Some(c[0].hypot(c[1]) + a))
        };
        Ok(Self { evaluator, geometry, plane, coords, heading, fixed, reach, between_samples })
    }

    /// The same section grown to contain `E ⊕ B(δ)` at every reference (for a fixed section):
    /// the disc is rotation-invariant and [`Ellipse::grown`] depends only on the shape's
    /// semi-axes, so growing in the reference frame once equals growing every world ellipse.
    /// `None` if the section is not fixed or `δ` is not a valid margin.
    pub fn grown(&self, delta: f64) -> Option<Self> {
        let (c, s) = self.fixed?;
        let g = Ellipse::new(c, s)?.grown(delta)?;
        let a = g.semi_axes().0;
        Some(Self {
            evaluator: self.evaluator.clone(),
            geometry: self.geometry.clone(),
            plane: self.plane,
            coords: self.coords,
            heading: self.heading,
            fixed: Some((c, g.shape())),
            reach: Some(c[0].hypot(c[1]) + a),
            between_samples: true,
        })
    }

    /// The compiled generator (its own `V̂`, for levels and feedback).
    pub fn evaluator(&self) -> &FunnelEvaluator {
        &self.evaluator
    }

    /// True if the cross-section's shape in the reference frame is the same everywhere (`V̂`
    /// independent of `t`; one that depends on `x_r` is taken by its outer funnel), which the
    /// swept-volume bound between samples needs.
    pub fn is_fixed(&self) -> bool {
        self.fixed.is_some()
    }

    /// True when the funnel between two samples lies in the union of the two samples' funnels
    /// (each grown by the motion margin): a fixed shape (for `V̂ = eᵀP(x_r)e`, its outer
    /// funnel's), or `V̂ = eᵀP(t)e + …` free of `x_r` with `P` affine in `t`, so that over a
    /// step `P(t)` is a convex combination of its ends'.
    /// The planners and the checker's test between samples need it.
    pub fn bounded_between_samples(&self) -> bool {
        self.between_samples
    }

    /// The largest distance from the reference position to a point of the cross-section, for a
    /// fixed cross-section.
    pub fn reach(&self) -> Option<f64> {
        self.reach
    }

    /// The position states of the plane the section lives in.
    pub fn plane(&self) -> [usize; 2] {
        self.plane
    }

    /// The world cross-section at clock `t` and reference state `x_r`; `None` if `x_r` is not
    /// finite or the funnel has no ellipse there.
    pub fn at(&self, t: f64, xr: &[f64]) -> Option<Ellipse> {
        if xr.len() <= self.plane[0].max(self.plane[1]) || !xr.iter().all(|x| x.is_finite()) {
            return None;
        }
        let (c, s) = match self.fixed {
            Some(cs) => cs,
            None => {
                let el = self.geometry.project(t, xr, &self.coords).ok()?;
                (
                    [el.center[0], el.center[1]],
                    [[el.shape[(0, 0)], el.shape[(0, 1)]], [el.shape[(1, 0)], el.shape[(1, 1)]]],
                )
            }
        };
        let p = [xr[self.plane[0]], xr[self.plane[1]]];
        match self.heading {
            None => Ellipse::new([p[0] + c[0], p[1] + c[1]], s),
            Some((h, conv)) => {
                // R = [t n]: centre p_r + R c, shape R Σ Rᵀ.
                let (tv, nv) = conv.axes(*xr.get(h)?);
                let center = [p[0] + tv[0] * c[0] + nv[0] * c[1], p[1] + tv[1] * c[0] + nv[1] * c[1]];
                let (a, b, d) = (s[0][0], s[0][1], s[1][1]);
                // R Σ = [[a t₀ + b n₀, b t₀ + d n₀], [a t₁ + b n₁, b t₁ + d n₁]], then times Rᵀ.
                let r0 = [a * tv[0] + b * nv[0], b * tv[0] + d * nv[0]];
                let r1 = [a * tv[1] + b * nv[1], b * tv[1] + d * nv[1]];
                let s00 = r0[0] * tv[0] + r0[1] * nv[0];
                let s01 = r0[0] * tv[1] + r0[1] * nv[1];
                let s11 = r1[0] * tv[1] + r1[1] * nv[1];
                Ellipse::new(center, [[s00, s01], [s01, s11]])
            }
        }
    }
}

/// The plane a system's funnels are drawn and checked in (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionPlane {
    /// The position states.
    pub plane: [usize; 2],
    /// The error coordinates of the position: `e_along, e_cross` for a vehicle, the plane's
    /// states' errors for a difference map.
    pub coords: [usize; 2],
    /// A vehicle's heading state and its convention.
    pub heading: Option<(usize, HeadingConvention)>,
}

/// The plane of `system`'s funnels, or why it has none.
pub fn position_plane(system: &System) -> Result<PositionPlane, String> {
    if system.n_states() < 2 {
        return Err(format!("the system `{}` has fewer than two states; there is no plane to plan in", system.name));
    }
    let plane = system.position_plane();
    if system.frame().is_none() {
        // No recognised position: the first two states.
        return Ok(PositionPlane { plane, coords: plane, heading: None });
    }
    let (coords, heading) = position_errors(system, plane)?;
    Ok(PositionPlane { plane, coords, heading })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_form_rotation_agrees_with_the_general_projection() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/bicycle.json");
        let g = FunnelGenerator::load(std::path::Path::new(path)).unwrap();
        let sys = g.system().unwrap();
        let sec = FunnelSection::new(&g, &sys).unwrap();
        assert!(sec.is_fixed());
        let ev = g.evaluator().unwrap();
        for k in 0..50 {
            let th = -4.0 + 0.16 * k as f64;
            let xr = [1.5 - 0.1 * k as f64, -2.0, th, 1.5];
            let fast = sec.at(0.0, &xr).unwrap();
            let slow = ev.world_ellipse(&sys, 0.0, &xr, &[0, 1]).unwrap();
            for i in 0..2 {
                assert!((fast.center()[i] - slow.center[i]).abs() < 1e-12);
                for j in 0..2 {
                    assert!((fast.shape()[i][j] - slow.shape[(i, j)]).abs() < 1e-12, "θ = {th}");
                }
            }
            // Growing once in the reference frame equals growing the world ellipse.
            let grown = sec.grown(0.05).unwrap().at(0.0, &xr).unwrap();
            let direct = fast.grown(0.05).unwrap();
            for i in 0..2 {
                for j in 0..2 {
                    assert!((grown.shape()[i][j] - direct.shape()[i][j]).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn a_reference_dependent_funnel_is_checked_by_an_outer_section_that_holds_it() {
        // V̂ = eᵀ(P₀ + θ_r²P₂)e (degree_v_ref = 2), θ_r ∈ [−0.5, 0.5].
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/pendulum_theta05_vref.json");
        let g = FunnelGenerator::load(std::path::Path::new(path)).unwrap();
        let sys = g.system().unwrap();
        let sec = FunnelSection::new(&g, &sys).unwrap();
        assert!(sec.is_fixed() && sec.bounded_between_samples());
        let ev = g.evaluator().unwrap();
        let mut tightest = f64::INFINITY;
        for k in 0..=20 {
            let xr = [-0.5 + 0.05 * k as f64, 0.3];
            let outer = sec.at(0.0, &xr).unwrap();
            let exact = ev.world_ellipse(&sys, 0.0, &xr, &[0, 1]).unwrap();
            let exact = Ellipse::new(
                [exact.center[0], exact.center[1]],
                [[exact.shape[(0, 0)], exact.shape[(0, 1)]], [exact.shape[(1, 0)], exact.shape[(1, 1)]]],
            )
            .unwrap();
            // The outer section holds the funnel's: its support is no smaller in any direction.
            for a in 0..72 {
                let ang = a as f64 * std::f64::consts::TAU / 72.0;
                let n = [ang.cos(), ang.sin()];
                let (so, se) = (outer.support(n), exact.support(n));
                assert!(so >= se - 1e-12, "θ_r = {}: support {so} < {se}", xr[0]);
                tightest = tightest.min(so - se);
            }
        }
        // And it is tight where P is smallest (θ_r = 0): not a vacuous box.
        assert!(tightest < 1e-3, "{tightest}");
        // Levels stay the generator's own.
        let e = [0.001, -0.001];
        assert_eq!(sec.evaluator().value(0.0, &e, &[0.4, 0.0]).unwrap(), ev.value(0.0, &e, &[0.4, 0.0]).unwrap());
    }
}
