//! Ellipsoid against a convex shape given by its support map: parry's GJK in the whitened frame,
//! certified by a separating plane in the original one.
//!
//! Under `z = L⁻¹ (y − c)` the ellipsoid is the unit ball and a convex shape `S` becomes
//! `T(S)`, whose support map is `support_{T(S)}(d) = T(support_S(L⁻ᵀ d))` (the linear form
//! `d·z` is `(L⁻ᵀ d)·(y − c)`), so GJK needs no more than the shape's own support map.
//! `E ∩ S ≠ ∅ ⇔ dist(0, T(S)) ≤ 1`; GJK approximates the point of `T(S)` nearest to the origin.
//!
//! GJK's answer is not trusted: it stops on a relative tolerance (`√(10 ε) ≈ 4.7e-8` in parry
//! 0.31), caps its iterations, and its "intersection" verdict is a numerical judgement. It only
//! proposes a direction. A separation is reported when the direction `n` it found (or one of its
//! variants) *proves* it: with `m = L⁻ᵀ n` and `y* ∈ S` the minimiser of `m·y` over `S` (the
//! shape's support point in `−m`),
//!
//! `m·(y* − c) > √(mᵀ Σ m) + τ`
//!
//! says that the plane `m·(y − c) = √(mᵀΣm)` supports `E` and leaves `S` strictly on its other
//! side. `√(mᵀΣm)` is evaluated with the stored `Σ`, so the certificate does not rely on `L⁻¹`
//! being exact either. `τ = CONTACT_SLACK · (√(mᵀΣm) + Σᵢ |mᵢ (yᵢ* − cᵢ)|) + 8ε Σᵢ |mᵢ| (|yᵢ*| + |cᵢ|)`
//! covers the rounding of both sides (the last term that of `y* − c` far from the origin).
//! Otherwise the answer is a contact. So every miss is proved and rounding or an unconverged
//! GJK can only add contacts: for the shapes here, separations of less than about `5e-8`
//! relative (in the whitened distance) may be reported as contacts, never the reverse.

use super::{Ellipsoid, CONTACT_SLACK};
use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::gjk::{closest_points, ConstantOrigin, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::shape::SupportMap;

/// A closed convex shape in the original coordinates, given by its support map: what
/// [`intersects_support3`] needs of a shape.
///
/// The certificate is only as good as the support map: `support_point` must return a point of
/// the shape (up to rounding) that maximises `m·y` over it — a point that is not the maximiser
/// could make a separation look proved.
pub trait Support3 {
    /// A point of the shape maximising `m·y` (any point of the shape for `m = 0`).
    fn support_point(&self, m: [f64; 3]) -> [f64; 3];
    /// The shape's axis-aligned bounding box `[xmin, ymin, zmin, xmax, ymax, zmax]`; a
    /// non-finite coordinate marks input the test answers conservatively.
    fn aabb(&self) -> [f64; 6];
}

/// The whitened shape `T(S)` as a parry support map.
struct Whitened<'a, S: Support3> {
    e: &'a Ellipsoid,
    s: &'a S,
}

impl<S: Support3> SupportMap for Whitened<'_, S> {
    #[inline]
    fn local_support_point(&self, dir: Vector) -> Vector {
        let y = self.s.support_point(self.e.unwhiten_direction([dir.x, dir.y, dir.z]));
        let z = self.e.whiten(y);
        Vector::new(z[0], z[1], z[2])
    }
}

/// The largest whitened coordinate GJK is handed: parry asserts that its bounds stay finite, and
/// squares of coordinates below `1e100` cannot overflow.
const MAX_WHITENED: f64 = 1e100;

/// True if the ellipsoid meets the convex shape, decided as the module documentation says: the
/// bounding boxes first (disjoint boxes are a separating axis), then GJK's direction, certified.
/// Conservative: a contact that is there is never missed; separations closer than GJK's
/// tolerance may be reported as contacts. A non-finite or inverted bounding box, or a shape whose
/// whitened image would exceed `1e100` (a degenerately thin ellipsoid), reports a contact. No
/// allocation.
pub fn intersects_support3<S: Support3>(e: &Ellipsoid, s: &S) -> bool {
    let b = s.aabb();
    if !b.iter().all(|x| x.is_finite()) {
        return true;
    }
    if !(b[0] <= b[3] && b[1] <= b[4] && b[2] <= b[5]) {
        return true; // an inverted box: input outside the contract, answered conservatively
    }
    let eb = e.aabb();
    let c = e.center();
    for i in 0..3 {
        // The axis eᵢ separates when the gap exceeds the rounding of both boxes.
        let slack =
            CONTACT_SLACK * (eb[i + 3] - eb[i]) + 8.0 * f64::EPSILON * (c[i].abs() + b[i].abs() + b[i + 3].abs());
        if b[i] - eb[i + 3] > slack || eb[i] - b[i + 3] > slack {
            return false;
        }
    }
    // |L⁻¹ (y − c)| ≤ ‖L⁻¹‖_F |y − c| for every y in the shape's box.
    let w = e.whitening();
    let frobenius = w.iter().flatten().map(|x| x * x).sum::<f64>().sqrt();
    let reach = (0..3).map(|i| (b[i] - c[i]).abs().max((b[i + 3] - c[i]).abs()).powi(2)).sum::<f64>().sqrt();
    let bound = frobenius * reach;
    if bound.is_nan() || bound >= MAX_WHITENED {
        return true;
    }
    let shape = Whitened { e, s };
    let id = Pose::IDENTITY;
    // Start from the support point towards the origin as seen from the box's centre.
    let mid = e.whiten([0, 1, 2].map(|i| 0.5 * (b[i] + b[i + 3])));
    let start = Vector::new(-mid[0], -mid[1], -mid[2]);
    let start = if start.length_squared() > 0.0 { start.normalize() } else { Vector::X };
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&id, &shape, &ConstantOrigin, start));
    // The CSO is T(S) itself; `dir` points from it towards the origin, the nearest point `p1`
    // away from it: both are candidate normals of a separating plane.
    let proves = |n: Vector| separated(e, s, [n.x, n.y, n.z]);
    match closest_points(&id, &shape, &ConstantOrigin, f64::MAX, true, &mut simplex) {
        GJKResult::Intersection => true,
        GJKResult::ClosestPoints(p1, p2, dir) => !(proves(p1 - p2) || proves(-dir) || proves(dir)),
        GJKResult::Proximity(dir) | GJKResult::NoIntersection(dir) => !(proves(-dir) || proves(dir)),
    }
}

/// True if the whitened direction `n` proves that `S` and `E` are disjoint: with `m = L⁻ᵀ n`,
/// `min_{y ∈ S} m·(y − c) > √(mᵀΣm) + τ` (the module documentation gives `τ`). A NaN anywhere
/// fails the comparison: no proof.
#[inline]
pub(crate) fn separated<S: Support3>(e: &Ellipsoid, s: &S, n: [f64; 3]) -> bool {
    let m = e.unwhiten_direction(n);
    let y = s.support_point([-m[0], -m[1], -m[2]]);
    let c = e.center();
    let t = [0, 1, 2].map(|i| m[i] * (y[i] - c[i]));
    let spread = e.spread(m);
    let gap = t[0] + t[1] + t[2] - spread;
    let rounding = CONTACT_SLACK * (spread + t[0].abs() + t[1].abs() + t[2].abs())
        + 8.0 * f64::EPSILON * (0..3).map(|i| m[i].abs() * (y[i].abs() + c[i].abs())).sum::<f64>();
    gap > rounding
}

/// A closed ball as a support map (the sphere has its closed form in
/// [`super::intersects_sphere`]; this one serves the tests as a second opinion).
#[cfg(test)]
pub(crate) struct BallSupport {
    pub(crate) center: [f64; 3],
    pub(crate) radius: f64,
}

#[cfg(test)]
impl Support3 for BallSupport {
    fn support_point(&self, m: [f64; 3]) -> [f64; 3] {
        let len = super::ellipsoid::dot(m, m).sqrt();
        if len > 0.0 {
            [0, 1, 2].map(|i| self.center[i] + self.radius * m[i] / len)
        } else {
            self.center
        }
    }

    fn aabb(&self) -> [f64; 6] {
        let (c, r) = (self.center, self.radius);
        [c[0] - r, c[1] - r, c[2] - r, c[0] + r, c[1] + r, c[2] + r]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::intersects_sphere;
    use crate::collision::testing::{ellipsoid, sphere_point};

    #[test]
    fn the_generic_path_agrees_with_the_sphere_closed_form_away_from_tangency() {
        let mut disagree = 0;
        for (k, a) in [[1.0, 1.0, 1.0], [2.0, 0.3, 0.1], [1.0, 1e-2, 1e-2], [3.0, 3.0, 0.05]].into_iter().enumerate() {
            let e = ellipsoid([0.3, -0.2, 0.1], a, (0.3 * k as f64, 0.7, -0.2));
            for j in 0..300 {
                let u = sphere_point(j, 300);
                let dist = 0.5 + 3.0 * (j % 7) as f64 / 7.0;
                let p = [0.3 + dist * u[0], -0.2 + dist * u[1], 0.1 + dist * u[2]];
                for r in [0.05, 0.5, 1.5] {
                    let closed = intersects_sphere(&e, p, r);
                    // A clear answer of the closed form, both ways: shrink or grow the ball.
                    let sure = intersects_sphere(&e, p, r * (1.0 - 1e-4)) == closed
                        && intersects_sphere(&e, p, r * (1.0 + 1e-4)) == closed;
                    if sure && intersects_support3(&e, &BallSupport { center: p, radius: r }) != closed {
                        disagree += 1;
                    }
                }
            }
        }
        assert_eq!(disagree, 0);
    }

    #[test]
    fn a_separation_is_only_reported_with_a_proof() {
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        let ball = BallSupport { center: [3.0, 0.0, 0.0], radius: 1.0 };
        // The x direction proves it; a direction across it does not.
        assert!(separated(&e, &ball, [1.0, 0.0, 0.0]));
        assert!(!separated(&e, &ball, [0.0, 1.0, 0.0]));
        assert!(!separated(&e, &ball, [f64::NAN, 0.0, 0.0]));
        // Touching balls: no direction proves a separation.
        let touching = BallSupport { center: [2.0, 0.0, 0.0], radius: 1.0 };
        assert!(!separated(&e, &touching, [1.0, 0.0, 0.0]));
        assert!(intersects_support3(&e, &touching));
        assert!(!intersects_support3(&e, &BallSupport { center: [2.0 + 1e-6, 0.0, 0.0], radius: 1.0 }));
    }

    #[test]
    fn degenerate_input_is_conservative() {
        let e = Ellipsoid::ball([0.0; 3], 1.0).unwrap();
        assert!(intersects_support3(&e, &BallSupport { center: [f64::NAN, 0.0, 0.0], radius: 1.0 }));
        assert!(intersects_support3(&e, &BallSupport { center: [0.0, 0.0, 0.0], radius: f64::INFINITY }));
        // A needle so thin that the whitened shape would exceed 1e100: a contact, no panic.
        let needle = Ellipsoid::new([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1e-250, 0.0], [0.0, 0.0, 1.0]]).unwrap();
        assert!(intersects_support3(&needle, &BallSupport { center: [0.5, 0.05, 0.0], radius: 0.1 }));
    }
}
