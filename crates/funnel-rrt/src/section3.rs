//! A generator's funnel cross-section on the three position states, for scenes in space.
//!
//! The 3D counterpart of [`crate::section`]: the funnel `{e : V̂(t, e, x_r) ≤ β}` projected onto
//! the errors of the frame's three position states `(x, y, z)` ([`funnel_core::Frame`]) and
//! placed in the world, an [`Ellipsoid`]. With `(c, Σ)` the projection
//! ([`FunnelEvaluator::project`]) onto the position errors:
//!
//! - `difference` map: the errors are `Δp = (e_px, e_py, e_pz)`, so the cross-section has
//!   centre `p_r + c` and shape `Σ`;
//! - `planar_vehicle` map with a heading: the horizontal position errors live in the
//!   reference's frame, `Δp_xy = e_along t + e_cross n` with `(t, n)` the frame's axes at the
//!   reference heading `θ_r` ([`funnel_core::HeadingConvention::axes`]), and the height's error
//!   `e_z` is additive. The projection is onto `(e_along, e_cross, e_z)` and the world map is the
//!   rotation about the vertical axis
//!
//!   ```text
//!   R₃ = [[t₀, n₀, 0],
//!         [t₁, n₁, 0],
//!         [0,  0,  1]],     centre p_r + R₃ c,   shape R₃ Σ R₃ᵀ.
//!   ```
//!
//! As in the plane, a `V̂` that depends on the reference is placed by its reference-free outer
//! funnel ([`FunnelGenerator::reference_free_outer`], as in [`crate::section`]); when that outer
//! funnel does not depend on `t` either, `(c, Σ)` is computed once and each query is the rotation
//! above — no allocation, no factorisation but the 3×3 Cholesky and eigen-decomposition of
//! [`Ellipsoid::new`]. Otherwise each query projects afresh.
//!
//! Growing by a ball commutes with the rotation: [`Ellipsoid::grown`] maps `Σ` to
//! `(1 + 1/q) Σ + (1 + q) δ² I` with `q` from `det Σ`, and `R₃ (αΣ + γI) R₃ᵀ = α R₃ Σ R₃ᵀ + γI`,
//! so [`SpatialSection::grown`] grows the reference-frame shape once. The swept margin of
//! [`crate::validity`] holds unchanged: `R₃` leaves the height alone, so a point `p_r + R₃ q`
//! moves by at most `|Δp_r| + 2 |sin(Δθ/2)| |q|`.

use crate::collision::Ellipsoid;
use crate::section::{position_errors, FunnelGeometry, SectionError};
use funnel_core::{FunnelEvaluator, FunnelGenerator, HeadingConvention, System};

/// The position states of a system in space and how their errors are read (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionSpace {
    /// The position states `(x, y, z)`.
    pub position: [usize; 3],
    /// The error coordinates of the position: `e_along, e_cross, e_z` for a vehicle, the
    /// position states' errors for a difference map.
    pub coords: [usize; 3],
    /// A vehicle's heading state and its convention (it rotates `x`, `y`).
    pub heading: Option<(usize, HeadingConvention)>,
}

/// The position space of `system`'s funnels, or why it has none: the system needs a frame
/// with three position states.
pub fn position_space(system: &System) -> Result<PositionSpace, String> {
    let Some(frame) = system.frame() else {
        let why = system.frame_error().unwrap_or("no frame was recognised");
        return Err(format!("the system `{}` has no position frame, so no 3D cross-section: {why}", system.name));
    };
    let &[x, y, z] = frame.position.as_slice() else {
        return Err(format!(
            "the system `{}` has {} position states; a 3D cross-section needs three (x, y, z)",
            system.name,
            frame.position.len()
        ));
    };
    let position = [x, y, z];
    let (coords, heading) = position_errors(system, position)?;
    Ok(PositionSpace { position, coords, heading })
}

/// The position cross-section of one generator's funnel in space.
#[derive(Clone, Debug)]
pub struct SpatialSection {
    evaluator: FunnelEvaluator,
    /// The evaluator of the funnel's geometry (the reference-free outer funnel's).
    geometry: FunnelEvaluator,
    space: PositionSpace,
    /// `(c, Σ)` in error coordinates when the geometry is independent of `t`.
    fixed: Option<([f64; 3], [[f64; 3]; 3])>,
    /// The fixed cross-section about the origin when it does not turn with a heading: every
    /// cross-section is then this one translated (no factorisation per sample).
    translate: Option<Ellipsoid>,
    /// `|c| + a₀` when fixed: the largest distance from the reference position to a point of
    /// the cross-section.
    reach: Option<f64>,
    /// See [`SpatialSection::bounded_between_samples`].
    between_samples: bool,
}

impl SpatialSection {
    /// The cross-section of `g`'s funnel for `system` (the system it was computed for); an
    /// error if the system has no three position states or the funnel's section is degenerate.
    pub fn new(g: &FunnelGenerator, system: &System) -> Result<Self, SectionError> {
        let err = |m: String| SectionError { name: g.name.clone(), message: m };
        let space = position_space(system).map_err(err)?;
        let FunnelGeometry { evaluator, geometry, varies, between_samples } = FunnelGeometry::of(g).map_err(err)?;
        let (fixed, reach) = if varies {
            (None, None)
        } else {
            let zeros = vec![0.0; g.ref_state_vars.len()];
            let (c, s) = projected(&geometry, 0.0, &zeros, &space.coords).map_err(err)?;
            let probe =
                Ellipsoid::new(c, s).ok_or_else(|| err("the funnel's position cross-section is degenerate".into()))?;
            (Some((c, s)), Some(norm(c) + probe.semi_axes()[0]))
        };
        let translate = Self::translated_shape(fixed, &space);
        Ok(Self { evaluator, geometry, space, fixed, translate, reach, between_samples })
    }

    /// The same section grown to contain `E ⊕ B(δ)` at every reference (for a fixed section;
    /// see the module doc for why growing once in the reference frame suffices). `None` if the
    /// section is not fixed or `δ` is not a valid margin.
    pub fn grown(&self, delta: f64) -> Option<Self> {
        let (c, s) = self.fixed?;
        let g = Ellipsoid::new(c, s)?.grown(delta)?;
        let fixed = Some((c, g.shape()));
        Some(Self {
            evaluator: self.evaluator.clone(),
            geometry: self.geometry.clone(),
            space: self.space,
            fixed,
            translate: Self::translated_shape(fixed, &self.space),
            reach: Some(norm(c) + g.semi_axes()[0]),
            between_samples: true,
        })
    }

    fn translated_shape(fixed: Option<([f64; 3], [[f64; 3]; 3])>, space: &PositionSpace) -> Option<Ellipsoid> {
        let (c, s) = fixed?;
        space.heading.is_none().then(|| Ellipsoid::new(c, s)).flatten()
    }

    /// The compiled generator (its own `V̂`, for levels and feedback).
    pub fn evaluator(&self) -> &FunnelEvaluator {
        &self.evaluator
    }

    /// True if the cross-section's shape in the reference frame is the same everywhere.
    pub fn is_fixed(&self) -> bool {
        self.fixed.is_some()
    }

    /// True when the funnel between two samples lies in the union of the two samples' funnels
    /// (each grown by the motion margin), as [`crate::section::FunnelSection::bounded_between_samples`].
    pub fn bounded_between_samples(&self) -> bool {
        self.between_samples
    }

    /// The largest distance from the reference position to a point of the cross-section, for a
    /// fixed cross-section.
    pub fn reach(&self) -> Option<f64> {
        self.reach
    }

    /// The position states, their error coordinates and the heading.
    pub fn space(&self) -> PositionSpace {
        self.space
    }

    /// The world cross-section at clock `t` and reference state `x_r`; `None` if `x_r` is too
    /// short, `t` or `x_r` not finite, or the funnel has no ellipsoid there.
    pub fn at(&self, t: f64, xr: &[f64]) -> Option<Ellipsoid> {
        let p = self.space.position;
        if !t.is_finite() || xr.len() <= p[0].max(p[1]).max(p[2]) || !xr.iter().all(|x| x.is_finite()) {
            return None;
        }
        let pr = [xr[p[0]], xr[p[1]], xr[p[2]]];
        if let Some(e) = &self.translate {
            return e.translated(pr);
        }
        let (c, s) = match self.fixed {
            Some(cs) => cs,
            None => projected(&self.geometry, t, xr, &self.space.coords).ok()?,
        };
        match self.space.heading {
            None => Ellipsoid::new([pr[0] + c[0], pr[1] + c[1], pr[2] + c[2]], s),
            Some((h, conv)) => {
                let (tv, nv) = conv.axes(*xr.get(h)?);
                let r = [[tv[0], nv[0], 0.0], [tv[1], nv[1], 0.0], [0.0, 0.0, 1.0]];
                let rc = mul_vec(&r, c);
                Ellipsoid::new([pr[0] + rc[0], pr[1] + rc[1], pr[2] + rc[2]], congruence(&r, &s))
            }
        }
    }
}

/// `(c, Σ)` of the projection of `ev`'s funnel at `(t, x_r)` onto the three `coords`.
fn projected(
    ev: &FunnelEvaluator,
    t: f64,
    xr: &[f64],
    coords: &[usize; 3],
) -> Result<([f64; 3], [[f64; 3]; 3]), String> {
    let el = ev.project(t, xr, coords).map_err(|e| e.to_string())?;
    let c = [el.center[0], el.center[1], el.center[2]];
    let s = [0, 1, 2].map(|i| [0, 1, 2].map(|j| el.shape[(i, j)]));
    Ok((c, s))
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `R v`.
fn mul_vec(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2])
}

/// `R Σ Rᵀ`, symmetric by construction (the upper triangle mirrored).
fn congruence(r: &[[f64; 3]; 3], s: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    // RΣ row by row, then (RΣ)Rᵀ.
    let rs = [0, 1, 2].map(|i| [0, 1, 2].map(|j| r[i][0] * s[0][j] + r[i][1] * s[1][j] + r[i][2] * s[2][j]));
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            let v = rs[i][0] * r[j][0] + rs[i][1] * r[j][1] + rs[i][2] * r[j][2];
            out[i][j] = v;
            out[j][i] = v;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(name: &str) -> (FunnelGenerator, System) {
        let path = format!("{}/../../tests/fixtures/robots/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let g = FunnelGenerator::load(std::path::Path::new(&path)).unwrap();
        let sys = g.system().unwrap();
        (g, sys)
    }

    /// The section with its fast path switched off: every query projects.
    fn general(sec: &SpatialSection) -> SpatialSection {
        SpatialSection { fixed: None, reach: None, ..sec.clone() }
    }

    #[test]
    fn the_fast_path_agrees_with_the_general_one_and_growing_commutes_with_the_rotation() {
        for name in ["quadrotor", "airplane"] {
            let (g, sys) = load(name);
            let sec = SpatialSection::new(&g, &sys).unwrap();
            assert!(sec.is_fixed() && sec.bounded_between_samples(), "{name}");
            let slow = general(&sec);
            let n = sys.n_states();
            for k in 0..60 {
                let mut xr: Vec<f64> = (0..n).map(|i| ((k * 7 + i * 3) % 11) as f64 * 0.37 - 1.5).collect();
                if let Some((h, _)) = sec.space().heading {
                    xr[h] = -9.0 + 0.3 * k as f64;
                }
                let (a, b) = (sec.at(0.0, &xr).unwrap(), slow.at(0.0, &xr).unwrap());
                let grown = sec.grown(0.07).unwrap().at(0.0, &xr).unwrap();
                let direct = a.grown(0.07).unwrap();
                for i in 0..3 {
                    assert!((a.center()[i] - b.center()[i]).abs() < 1e-12, "{name}");
                    for j in 0..3 {
                        assert!((a.shape()[i][j] - b.shape()[i][j]).abs() < 1e-12, "{name}");
                        assert!((grown.shape()[i][j] - direct.shape()[i][j]).abs() < 1e-12, "{name}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_planar_system_has_no_3d_section() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/fixtures/bicycle.json");
        let g = FunnelGenerator::load(std::path::Path::new(path)).unwrap();
        let sys = g.system().unwrap();
        let e = SpatialSection::new(&g, &sys).unwrap_err();
        assert!(e.message.contains("three"), "{e}");
    }

    #[test]
    fn non_finite_or_short_references_give_no_section() {
        for name in ["quadrotor", "airplane"] {
            let (g, sys) = load(name);
            let sec = SpatialSection::new(&g, &sys).unwrap();
            let n = sys.n_states();
            for sec in [sec.clone(), general(&sec)] {
                for i in 0..n {
                    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                        let mut xr = vec![0.5; n];
                        xr[i] = bad;
                        assert!(sec.at(0.0, &xr).is_none(), "{name}: state {i} = {bad}");
                    }
                }
                assert!(sec.at(0.0, &[1.0, 2.0]).is_none());
                assert!(sec.at(f64::NAN, &vec![0.5; n]).is_none());
                assert!(sec.at(0.0, &[]).is_none());
            }
            assert!(sec.grown(f64::NAN).is_none() && sec.grown(-1.0).is_none());
            assert!(general(&sec).grown(0.1).is_none());
        }
    }
}
