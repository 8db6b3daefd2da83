//! Ellipsoid against axis-aligned box, in closed form.
//!
//! Under the whitening map `z = L⁻¹ (y − c)` the ellipsoid is the unit ball and the box `B` a
//! parallelepiped `P`; `E ∩ B ≠ ∅ ⇔ min_{z ∈ P} |z|² ≤ 1`. With the offsets `s = y − c`, a point
//! of `P` is `z = s₀ w₀ + s₁ w₁ + s₂ w₂`, `wᵢ` the columns of `L⁻¹`, and `sᵢ` ranges over
//! `[loᵢ, hiᵢ] = [bᵢ − cᵢ, bᵢ₊₃ − cᵢ]`.
//!
//! If the centre lies in the box the answer is a contact. Otherwise the point `z*` of `P` nearest
//! to the origin lies on a facet `F` of `P` whose plane separates `F` from the origin: `−z*` lies
//! in the normal cone of `P` at `z*`, a non-negative combination `Σ λ_F n_F` of the outward
//! normals of the facets through `z*`, and `|z*|² = Σ λ_F (−n_F·z*) > 0` makes some term
//! positive — the origin lies strictly beyond that facet's plane. Being beyond a facet's plane is
//! affine-invariant and is read off the original coordinates exactly (`c_x > x_max` and so on),
//! so at most three faces are measured.
//!
//! On a face (one offset fixed, `sᵢ = σ`) the minimum of `|σ wᵢ + u w_j + v w_k|²` over the
//! rectangle `(u, v) ∈ [lo_j, hi_j] × [lo_k, hi_k]` is the plane's unconstrained minimiser if
//! that lies in the rectangle, and otherwise lies on one of the rectangle's four edges (the same
//! argument one dimension down), where it is a clamped one-dimensional quadratic. Every
//! candidate measured is a point of the box, so no rounding of the minimiser can make the
//! smallest candidate undercut the true minimum by more than the rounding of `|z|²`.

use super::ellipse_polygon::UNIT_LIMIT;
use super::ellipsoid::dot;
use super::{at_most, Ellipsoid};

/// True if the ellipsoid meets the closed box `b = [xmin, ymin, zmin, xmax, ymax, zmax]`.
///
/// Exact up to rounding and conservative: the contact condition
/// `min_{y ∈ B} (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1` is decided as `≤ 1 + CONTACT_SLACK` in the whitened
/// frame, so rounding can only add a contact. No allocation, no iteration. A non-finite
/// coordinate, or an inverted box (`zmin > zmax`), reports a contact; a flat box (`zmin = zmax`)
/// is the rectangle it is.
pub fn intersects_box3(e: &Ellipsoid, b: &[f64; 6]) -> bool {
    if !b.iter().all(|x| x.is_finite()) {
        return true;
    }
    if !(b[0] <= b[3] && b[1] <= b[4] && b[2] <= b[5]) {
        return true; // inverted: conservative
    }
    let c = e.center();
    let lo = [b[0] - c[0], b[1] - c[1], b[2] - c[2]];
    let hi = [b[3] - c[0], b[4] - c[1], b[5] - c[2]];
    if (0..3).all(|i| lo[i] <= 0.0 && 0.0 <= hi[i]) {
        return true; // the centre is in the box
    }
    let w = e.whitening();
    let col = |i: usize| [w[0][i], w[1][i], w[2][i]];
    (0..3).any(|i| {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let face = |sigma: f64| {
            let wi = col(i);
            face_meets([sigma * wi[0], sigma * wi[1], sigma * wi[2]], col(j), [lo[j], hi[j]], col(k), [lo[k], hi[k]])
        };
        (hi[i] < 0.0 && face(hi[i])) || (lo[i] > 0.0 && face(lo[i]))
    })
}

/// True if the unit ball meets the parallelogram `{a + u p + v q : u ∈ [u₀, u₁], v ∈ [v₀, v₁]}`.
///
/// The plane's minimiser comes from Gram–Schmidt rather than the normal equations: with
/// `q⊥ = q − (q·p / p·p) p`, `v* = −a·q⊥ / |q⊥|²` and `u* = −(a + v* q)·p / |p|²`, whose rounding
/// grows like `ε / sin θ` in the angle `θ` between `p` and `q` instead of `ε / sin² θ`. A
/// parallelogram too flat to tell (`|q⊥|² ≤ ε² |q|²`, or a NaN) reports a contact.
#[inline(always)]
fn face_meets(a: [f64; 3], p: [f64; 3], [u0, u1]: [f64; 2], q: [f64; 3], [v0, v1]: [f64; 2]) -> bool {
    let pp = dot(p, p);
    let k = dot(q, p) / pp;
    let qp = [q[0] - k * p[0], q[1] - k * p[1], q[2] - k * p[2]];
    let qpqp = dot(qp, qp);
    if qpqp.is_nan() || qpqp <= f64::EPSILON * f64::EPSILON * dot(q, q) {
        return true;
    }
    let v = -dot(a, qp) / qpqp;
    let av = [a[0] + v * q[0], a[1] + v * q[1], a[2] + v * q[2]];
    let u = -dot(av, p) / pp;
    if u0 <= u && u <= u1 && v0 <= v && v <= v1 {
        let z = [av[0] + u * p[0], av[1] + u * p[1], av[2] + u * p[2]];
        return at_most(dot(z, z), UNIT_LIMIT);
    }
    let along =
        |base: [f64; 3], t: f64, dir: [f64; 3]| [base[0] + t * dir[0], base[1] + t * dir[1], base[2] + t * dir[2]];
    segment_meets(along(a, u0, p), q, v0, v1)
        || segment_meets(along(a, u1, p), q, v0, v1)
        || segment_meets(along(a, v0, q), p, u0, u1)
        || segment_meets(along(a, v1, q), p, u0, u1)
}

/// True if the unit ball meets the segment `{a + t d : t ∈ [t₀, t₁]}` (`t₀ ≤ t₁`): the clamped
/// minimiser `t* = clamp(−a·d / d·d)`. A zero `d` gives a NaN, which reports a contact.
#[inline(always)]
fn segment_meets(a: [f64; 3], d: [f64; 3], t0: f64, t1: f64) -> bool {
    let t = (-dot(a, d) / dot(d, d)).clamp(t0, t1);
    let z = [a[0] + t * d[0], a[1] + t * d[1], a[2] + t * d[2]];
    at_most(dot(z, z), UNIT_LIMIT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::testing::ellipsoid;

    const UNIT_BOX: [f64; 6] = [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0];

    #[test]
    fn centre_inside_far_away_and_swallowing() {
        assert!(intersects_box3(&ellipsoid([0.2, -0.3, 0.9], [0.1, 0.01, 0.001], (1.0, 0.3, 0.2)), &UNIT_BOX));
        assert!(intersects_box3(&ellipsoid([0.0; 3], [100.0, 50.0, 20.0], (0.3, 0.1, 0.0)), &UNIT_BOX), "box inside");
        assert!(!intersects_box3(&ellipsoid([40.0, -70.0, 3.0], [2.0, 1.0, 0.5], (0.3, 0.2, 0.1)), &UNIT_BOX));
    }

    #[test]
    fn touching_faces_edges_and_corners() {
        // Balls of radius 2 tangent to a face, an edge and a corner of the unit cube, then 1e-7
        // farther out along the same normal.
        let s3 = 3.0f64.sqrt();
        let s2 = std::f64::consts::SQRT_2;
        let cases = [
            ([3.0, 0.3, -0.2], [1.0, 0.0, 0.0]),
            ([0.1, -0.4, -3.0], [0.0, 0.0, -1.0]),
            ([1.0 + 2.0 / s2, 1.0 + 2.0 / s2, 0.5], [1.0 / s2, 1.0 / s2, 0.0]),
            ([-1.0 - 2.0 / s3, 1.0 + 2.0 / s3, -1.0 - 2.0 / s3], [-1.0 / s3, 1.0 / s3, -1.0 / s3]),
        ];
        for (c, n) in cases {
            assert!(intersects_box3(&Ellipsoid::ball(c, 2.0).unwrap(), &UNIT_BOX), "tangent at {c:?}");
            let out = [c[0] + 1e-7 * n[0], c[1] + 1e-7 * n[1], c[2] + 1e-7 * n[2]];
            assert!(!intersects_box3(&Ellipsoid::ball(out, 2.0).unwrap(), &UNIT_BOX), "clear at {out:?}");
            let inn = [c[0] - 1e-7 * n[0], c[1] - 1e-7 * n[1], c[2] - 1e-7 * n[2]];
            assert!(intersects_box3(&Ellipsoid::ball(inn, 2.0).unwrap(), &UNIT_BOX), "pushed in at {inn:?}");
        }
    }

    #[test]
    fn a_thin_rotated_ellipsoid_near_an_edge() {
        // A needle (semi-axes 2, 1e-3, 1e-3) along (1, −1, 0)/√2, centred on the diagonal of the
        // x–y plane beyond the cube's edge x = y = 1: its axis is perpendicular to the diagonal,
        // so it clears the edge iff its centre lies beyond it by more than its half-width.
        let s2 = std::f64::consts::SQRT_2;
        let axes = [[1.0 / s2, -1.0 / s2, 0.0], [1.0 / s2, 1.0 / s2, 0.0], [0.0, 0.0, 1.0]];
        let at = |gap: f64| {
            let d = 1.0 + (1e-3 + gap) / s2;
            Ellipsoid::from_axes([d, d, 0.3], [2.0, 1e-3, 1e-3], axes).unwrap()
        };
        assert!(intersects_box3(&at(-1e-9), &UNIT_BOX));
        assert!(!intersects_box3(&at(1e-8), &UNIT_BOX));
        // Its AABB overlaps the cube, yet it passes the edge x = −1, y = 1 at a distance.
        let axes = [[1.0 / s2, 1.0 / s2, 0.0], [-1.0 / s2, 1.0 / s2, 0.0], [0.0, 0.0, 1.0]];
        let past = Ellipsoid::from_axes([-0.5, 1.7, 0.0], [2.0, 1e-3, 1e-3], axes).unwrap();
        let b = past.aabb();
        assert!(b[1] < 1.0 && b[0] < -1.0);
        assert!(!intersects_box3(&past, &UNIT_BOX));
    }

    #[test]
    fn the_nearest_point_inside_a_face() {
        // A flat ellipsoid tilted over the top face: its nearest point to the face is interior to
        // the face, found by the face's unconstrained minimiser.
        let e = ellipsoid([0.2, 0.1, 1.5], [1.0, 0.6, 0.05], (0.4, 0.6, 0.2));
        // Tangent height: the support of E in −z is c_z − √Σ₂₂.
        let h = e.half_widths()[2];
        let just_above = [0.2, 0.1, 1.0 + h + 1e-7];
        let touching = [0.2, 0.1, 1.0 + h - 1e-9];
        let moved = |c: [f64; 3]| Ellipsoid::new(c, e.shape()).unwrap();
        assert!(!intersects_box3(&moved(just_above), &[-3.0, -3.0, -1.0, 3.0, 3.0, 1.0]));
        assert!(intersects_box3(&moved(touching), &[-3.0, -3.0, -1.0, 3.0, 3.0, 1.0]));
    }

    #[test]
    fn degenerate_and_non_finite_boxes() {
        let e = Ellipsoid::ball([5.0, 5.0, 5.0], 1.0).unwrap();
        assert!(intersects_box3(&e, &[f64::NAN, -1.0, -1.0, 1.0, 1.0, 1.0]));
        assert!(intersects_box3(&e, &[-1.0, -1.0, -1.0, f64::INFINITY, 1.0, 1.0]));
        assert!(intersects_box3(&e, &[-1.0, -1.0, 1.0, 1.0, 1.0, -1.0]), "inverted");
        // A flat box (a square at z = 4.5) is still tested for what it is.
        assert!(intersects_box3(&e, &[4.0, 4.0, 4.5, 6.0, 6.0, 4.5]));
        assert!(!intersects_box3(&e, &[4.0, 4.0, 3.9, 6.0, 6.0, 3.9]));
        // Finite but huge coordinates: no panic, a conservative answer either way is allowed.
        let _ = intersects_box3(&e, &[-1e308, -1e308, -1e308, 1e308, 1e308, 1e308]);
    }
}
