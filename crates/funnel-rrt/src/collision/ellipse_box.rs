//! Ellipse against axis-aligned box, in closed form.
//!
//! Under the whitening map `z = L⁻¹ (y − c)`, `L⁻¹ = [[w₀₀, 0], [w₁₀, w₁₁]]`, the ellipse is the
//! unit disc and the box `[x₀, x₁] × [y₀, y₁]` a parallelogram. With the offsets
//! `sᵢ = xᵢ − c_x`, `tⱼ = yⱼ − c_y`:
//!
//! - a vertical edge `x = xᵢ` maps to the vertical segment `z₀ = w₀₀ sᵢ`,
//!   `z₁ ∈ [w₁₀ sᵢ + w₁₁ t₀, w₁₀ sᵢ + w₁₁ t₁]`, whose nearest point to the origin is a clamp;
//! - a horizontal edge `y = yⱼ` maps to `z(s) = (w₀₀ s, w₁₀ s + w₁₁ tⱼ)`, `s ∈ [s₀, s₁]`, with
//!   the unconstrained minimiser `s* = −w₁₀ w₁₁ tⱼ / g`, `g = w₀₀² + w₁₀²`, and the
//!   perpendicular squared distance `(w₀₀ w₁₁ tⱼ)² / g`.
//!
//! If the centre lies in the box the answer is a contact. Otherwise the point of the
//! parallelogram nearest to the origin lies on an edge whose line separates it from the origin
//! (at the nearest point `x*`, `0 − x*` is an outward normal of one of the edges through `x*`
//! with a positive component), and that property is affine-invariant: it is read off the original
//! coordinates exactly (`c_x > x₁` and so on). So at most two edges are measured, with no square
//! root and no division.

use super::ellipse_polygon::UNIT_LIMIT;
use super::{at_most, Ellipse};
use std::cmp::Ordering;

/// True if the ellipse meets the closed box `b = [xmin, ymin, xmax, ymax]`.
///
/// Exact up to rounding and conservative: the contact condition
/// `min_{y ∈ B} (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1` is decided as `≤ 1 + CONTACT_SLACK` in the whitened
/// frame, so rounding can only add a contact. No allocation, no square root. A non-finite
/// coordinate, or an inverted box (`ymin > ymax`), reports a contact.
#[inline]
pub fn intersects_box(e: &Ellipse, b: &[f64; 4]) -> bool {
    if !(b[0].is_finite() && b[1].is_finite() && b[2].is_finite() && b[3].is_finite()) {
        return true;
    }
    let [cx, cy] = e.center();
    let (right, left, above, below) = (cx > b[2], cx < b[0], cy > b[3], cy < b[1]);
    if !(right || left || above || below) {
        return true; // the centre is in the box
    }
    let w = e.whitening();
    let (s0, s1, t0, t1) = (b[0] - cx, b[2] - cx, b[1] - cy, b[3] - cy);
    (right && vertical_edge_meets(w, s1, t0, t1))
        || (left && vertical_edge_meets(w, s0, t0, t1))
        || (above && horizontal_edge_meets(w, t1, s0, s1))
        || (below && horizontal_edge_meets(w, t0, s0, s1))
}

/// The unit disc against the whitened vertical edge at offset `s`, spanning offsets `[t0, t1]`.
#[inline(always)]
fn vertical_edge_meets(w: [f64; 3], s: f64, t0: f64, t1: f64) -> bool {
    let z0 = w[0] * s;
    let (lo, hi) = (w[1] * s + w[2] * t0, w[1] * s + w[2] * t1);
    if !matches!(lo.partial_cmp(&hi), Some(Ordering::Less | Ordering::Equal)) {
        return true; // NaN from an overflow, or an inverted box: conservative
    }
    let z1 = if lo > 0.0 {
        lo
    } else if hi < 0.0 {
        hi
    } else {
        0.0
    };
    at_most(z0 * z0 + z1 * z1, UNIT_LIMIT)
}

/// The unit disc against the whitened horizontal edge at offset `t`, spanning offsets `[s0, s1]`.
#[inline(always)]
fn horizontal_edge_meets(w: [f64; 3], t: f64, s0: f64, s1: f64) -> bool {
    let g = w[0] * w[0] + w[1] * w[1];
    let k = -w[1] * w[2] * t; // s* = k / g
    let at = |s: f64| {
        let (z0, z1) = (w[0] * s, w[1] * s + w[2] * t);
        at_most(z0 * z0 + z1 * z1, UNIT_LIMIT)
    };
    if k < g * s0 {
        at(s0)
    } else if k > g * s1 {
        at(s1)
    } else {
        let perp = w[0] * w[2] * t;
        at_most(perp * perp, UNIT_LIMIT * g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotated(center: [f64; 2], a: f64, b: f64, angle: f64) -> Ellipse {
        Ellipse::from_axes(center, a, b, angle).unwrap()
    }

    const UNIT_BOX: [f64; 4] = [-1.0, -1.0, 1.0, 1.0];

    #[test]
    fn centre_inside_and_far_away() {
        assert!(intersects_box(&rotated([0.2, -0.3], 0.1, 0.01, 1.0), &UNIT_BOX));
        assert!(intersects_box(&rotated([0.0, 0.0], 100.0, 50.0, 0.3), &UNIT_BOX), "box inside");
        assert!(!intersects_box(&rotated([40.0, -70.0], 2.0, 1.0, 0.3), &UNIT_BOX));
    }

    #[test]
    fn touching_each_side_and_a_corner() {
        for (c, n) in
            [([3.0, 0.3], [1.0, 0.0]), ([-3.0, 0.3], [-1.0, 0.0]), ([0.3, 3.0], [0.0, 1.0]), ([0.3, -3.0], [0.0, -1.0])]
        {
            let touching = Ellipse::disc(c, 2.0).unwrap();
            assert!(intersects_box(&touching, &UNIT_BOX), "tangent at {c:?}");
            let clear = Ellipse::disc([c[0] + 1e-7 * n[0], c[1] + 1e-7 * n[1]], 2.0).unwrap();
            assert!(!intersects_box(&clear, &UNIT_BOX), "clear at {c:?}");
        }
        // A disc tangent to the corner (1, 1) along the diagonal: only the vertex is near.
        let r = 0.5;
        let d = 1.0 + r / std::f64::consts::SQRT_2;
        assert!(intersects_box(&Ellipse::disc([d, d], r).unwrap(), &UNIT_BOX));
        assert!(!intersects_box(&Ellipse::disc([d + 1e-7, d + 1e-7], r).unwrap(), &UNIT_BOX));
    }

    #[test]
    fn thin_rotated_ellipse_near_a_corner() {
        // A needle of half-length 2 along the anti-diagonal direction, centred on the diagonal
        // beyond the corner (1, 1): it clears the box iff its centre is farther than the corner
        // by more than its half-width 1e-3 (its axis is perpendicular to the diagonal).
        let angle = 3.0 * std::f64::consts::FRAC_PI_4;
        let at = |gap: f64| {
            let d = 1.0 + (1e-3 + gap) / std::f64::consts::SQRT_2;
            rotated([d, d], 2.0, 1e-3, angle)
        };
        assert!(intersects_box(&at(-1e-9), &UNIT_BOX));
        assert!(!intersects_box(&at(1e-8), &UNIT_BOX));
        // The same needle rotated onto the diagonal reaches deep into the box.
        assert!(intersects_box(&rotated([2.5, 2.5], 2.5, 1e-3, std::f64::consts::FRAC_PI_4), &UNIT_BOX));
        // Its AABB overlaps the box, yet along y = x + 2.2 it passes the corner (−1, 1) at
        // distance 0.2/√2.
        let past = rotated([-0.5, 1.7], 2.0, 1e-3, std::f64::consts::FRAC_PI_4);
        assert!(past.aabb()[1] < 1.0 && past.aabb()[0] < -1.0);
        assert!(!intersects_box(&past, &UNIT_BOX));
    }

    #[test]
    fn non_finite_and_inverted_boxes_report_a_contact() {
        let e = Ellipse::disc([5.0, 5.0], 1.0).unwrap();
        assert!(intersects_box(&e, &[f64::NAN, -1.0, 1.0, 1.0]));
        assert!(intersects_box(&e, &[-1.0, -1.0, f64::INFINITY, 1.0]));
        assert!(intersects_box(&e, &[-1.0, 1.0, 1.0, -1.0]));
    }
}
