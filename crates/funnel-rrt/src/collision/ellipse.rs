//! The funnel's position cross-section: a planar ellipse as plain data.
//!
//! `E = { y ∈ ℝ² : (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1 }` with centre `c` and shape `Σ ≻ 0`. The narrow
//! phase works in the *whitened* frame `z = L⁻¹ (y − c)`, `Σ = L Lᵀ` (Cholesky), where `E` is
//! the unit disc; the ellipse stores `L⁻¹` so that no query factorises anything.

/// A closed planar ellipse `{ y : (y − c)ᵀ Σ⁻¹ (y − c) ≤ 1 }`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    center: [f64; 2],
    shape: [[f64; 2]; 2],
    /// `L⁻¹` of the Cholesky factor `Σ = L Lᵀ`, lower triangular: `[[a, 0], [b, d]]`.
    whiten: [f64; 3],
}

impl Ellipse {
    /// The ellipse with centre `c` and shape `Σ` (symmetrised); `None` unless every number is
    /// finite and `Σ` is positive definite.
    pub fn new(center: [f64; 2], shape: [[f64; 2]; 2]) -> Option<Self> {
        let s01 = 0.5 * (shape[0][1] + shape[1][0]);
        let (s00, s11) = (shape[0][0], shape[1][1]);
        if !(center.iter().all(|x| x.is_finite()) && s00.is_finite() && s11.is_finite() && s01.is_finite()) {
            return None;
        }
        // Σ = L Lᵀ with L = [[l00, 0], [l10, l11]].
        if s00 <= 0.0 {
            return None;
        }
        let l00 = s00.sqrt();
        let l10 = s01 / l00;
        let r = s11 - l10 * l10;
        if r <= 0.0 || !r.is_finite() {
            return None;
        }
        let l11 = r.sqrt();
        let whiten = [1.0 / l00, -l10 / (l00 * l11), 1.0 / l11];
        // A nearly singular Σ can overflow `L⁻¹`; every query relies on finite coefficients.
        if !whiten.iter().all(|w| w.is_finite()) {
            return None;
        }
        Some(Self { center, shape: [[s00, s01], [s01, s11]], whiten })
    }

    /// The ellipse with semi-axes `a, b > 0` whose `a` axis makes the angle `angle` (radians,
    /// counter-clockwise) with +x: `S = R diag(a², b²) Rᵀ`, `R` the rotation by `angle`.
    pub fn from_axes(center: [f64; 2], a: f64, b: f64, angle: f64) -> Option<Self> {
        let (s, c) = angle.sin_cos();
        let s00 = a * a * c * c + b * b * s * s;
        let s11 = a * a * s * s + b * b * c * c;
        let s01 = (a * a - b * b) * c * s;
        Self::new(center, [[s00, s01], [s01, s11]])
    }

    /// A disc of radius `r > 0` as an ellipse.
    pub fn disc(center: [f64; 2], r: f64) -> Option<Self> {
        Self::new(center, [[r * r, 0.0], [0.0, r * r]])
    }

    /// The centre `c`.
    pub fn center(&self) -> [f64; 2] {
        self.center
    }

    /// The shape matrix `Σ` (its eigenvalues are the squared semi-axes).
    pub fn shape(&self) -> [[f64; 2]; 2] {
        self.shape
    }

    /// The whitening map `z = L⁻¹ (y − c)`, under which the ellipse is the unit disc.
    #[inline]
    pub fn whiten(&self, y: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (y[0] - self.center[0], y[1] - self.center[1]);
        [self.whiten[0] * dx, self.whiten[1] * dx + self.whiten[2] * dy]
    }

    /// The coefficients `[w₀₀, w₁₀, w₁₁]` of the lower-triangular whitening matrix
    /// `L⁻¹ = [[w₀₀, 0], [w₁₀, w₁₁]]`; `w₀₀ = 1/√Σ₀₀` and both diagonal entries are positive, so
    /// the map preserves orientation.
    #[inline]
    pub(crate) fn whitening(&self) -> [f64; 3] {
        self.whiten
    }

    /// The principal axes `(a, b, u)`: semi-axes `a ≥ b > 0` and the unit direction `u` of the
    /// major axis (the minor axis is `u` turned by +90°), from the eigen-decomposition of `Σ`.
    ///
    /// `b² = det Σ / a²` rather than the smaller root of the characteristic polynomial, which
    /// loses all precision on thin ellipses; the eigenvector is taken from the column of
    /// `Σ − b² I` that involves no cancellation.
    pub fn principal_axes(&self) -> (f64, f64, [f64; 2]) {
        let [[s00, s01], [_, s11]] = self.shape;
        let half_gap = 0.5 * (s00 - s11);
        let h = half_gap.hypot(s01);
        let a2 = 0.5 * (s00 + s11) + h;
        // det Σ = (l₀₀ l₁₁)² = 1 / (w₀₀ w₁₁)², positive by construction.
        let det = 1.0 / (self.whiten[0] * self.whiten[2]).powi(2);
        let b2 = (det / a2).min(a2);
        // (Σ − a² I) u = 0: u ∝ (a² − s₁₁, s₀₁) = (half_gap + h, s₀₁) when s₀₀ ≥ s₁₁, else
        // u ∝ (s₀₁, a² − s₀₀) = (s₀₁, h − half_gap); both first terms are sums of non-negatives.
        let u = if half_gap >= 0.0 { [half_gap + h, s01] } else { [s01, h - half_gap] };
        let norm = u[0].hypot(u[1]);
        let u = if norm > 0.0 && norm.is_finite() { [u[0] / norm, u[1] / norm] } else { [1.0, 0.0] };
        (a2.sqrt(), b2.sqrt(), u)
    }

    /// `(y − c)ᵀ Σ⁻¹ (y − c)`: ≤ 1 exactly on the ellipse.
    #[inline]
    pub fn level(&self, y: [f64; 2]) -> f64 {
        let z = self.whiten(y);
        z[0] * z[0] + z[1] * z[1]
    }

    /// The half-widths of the axis-aligned bounding box, `(√Σ₀₀, √Σ₁₁)` (exact: the box touches
    /// the ellipse on every side).
    #[inline]
    pub fn half_widths(&self) -> [f64; 2] {
        [self.shape[0][0].sqrt(), self.shape[1][1].sqrt()]
    }

    /// The axis-aligned bounding box `[xmin, ymin, xmax, ymax]`.
    #[inline]
    pub fn aabb(&self) -> [f64; 4] {
        let h = self.half_widths();
        [self.center[0] - h[0], self.center[1] - h[1], self.center[0] + h[0], self.center[1] + h[1]]
    }

    /// The semi-axes `(a, b)`, `a ≥ b`: square roots of the eigenvalues of `Σ`.
    pub fn semi_axes(&self) -> (f64, f64) {
        let [[a, b], [_, d]] = self.shape;
        let m = 0.5 * (a + d);
        let r = (0.25 * (a - d) * (a - d) + b * b).sqrt();
        ((m + r).sqrt(), (m - r).max(0.0).sqrt())
    }

    /// The support function `h(n) = max_{y ∈ E} n·y = n·c + √(nᵀ Σ n)`.
    #[inline]
    pub fn support(&self, n: [f64; 2]) -> f64 {
        let [[a, b], [_, d]] = self.shape;
        n[0] * self.center[0]
            + n[1] * self.center[1]
            + (a * n[0] * n[0] + 2.0 * b * n[0] * n[1] + d * n[1] * n[1]).max(0.0).sqrt()
    }

    /// An ellipse containing the Minkowski sum `E ⊕ B(δ)` of this ellipse and the disc of
    /// radius `δ ≥ 0`: `Σ' = (1 + 1/q) Σ + (1 + q) δ² I` with `q = √(ab)/δ`.
    ///
    /// Sound for every `q > 0`: for a unit direction `n` with `s = √(nᵀΣn)`, the support of
    /// `Σ'` is `√((1 + 1/q)s² + (1 + q)δ²) ≥ s + δ`, the support of `E ⊕ B(δ)`, because
    /// `s²/q + qδ² ≥ 2sδ`. The choice of `q` makes it tight where `s = √(ab)`. Merely adding `δ`
    /// to the semi-axes does *not* contain the sum (a thin ellipse is a counter-example).
    pub fn grown(&self, delta: f64) -> Option<Self> {
        if delta == 0.0 {
            return Some(*self);
        }
        if !(delta > 0.0 && delta.is_finite()) {
            return None;
        }
        let (a, b) = self.semi_axes();
        let q = (a * b).sqrt().max(f64::MIN_POSITIVE) / delta;
        let (f, g) = (1.0 + 1.0 / q, (1.0 + q) * delta * delta);
        let [[s00, s01], [_, s11]] = self.shape;
        Self::new(self.center, [[f * s00 + g, f * s01], [f * s01, f * s11 + g]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_ellipse_from_its_axes_has_those_axes() {
        for (a, b, angle) in [(2.0, 0.5, 0.3), (1.0, 1.0, 1.2), (0.3, 3.0, -2.0)] {
            let e = Ellipse::from_axes([1.0, -2.0], a, b, angle).unwrap();
            let (big, small) = e.semi_axes();
            assert!((big - f64::max(a, b)).abs() < 1e-12 && (small - f64::min(a, b)).abs() < 1e-12);
            // The point at distance a along the angle lies on the boundary (level 1).
            let p = [1.0 + a * angle.cos(), -2.0 + a * angle.sin()];
            assert!((e.level(p) - 1.0).abs() < 1e-12, "{}", e.level(p));
        }
        assert!(Ellipse::from_axes([0.0, 0.0], 0.0, 1.0, 0.0).is_none());
    }

    #[test]
    fn whitening_maps_the_ellipse_to_the_unit_disc() {
        let e = Ellipse::new([1.0, -2.0], [[4.0, 1.0], [1.0, 1.0]]).unwrap();
        for k in 0..64 {
            let t = k as f64 * std::f64::consts::TAU / 64.0;
            // A boundary point y = c + L u for |u| = 1 (L the Cholesky factor of Σ).
            let l00 = 2.0;
            let l10 = 0.5;
            let l11 = (1.0f64 - 0.25).sqrt();
            let u = [t.cos(), t.sin()];
            let y = [1.0 + l00 * u[0], -2.0 + l10 * u[0] + l11 * u[1]];
            assert!((e.level(y) - 1.0).abs() < 1e-12);
            assert!(e.support(u) >= u[0] * y[0] + u[1] * y[1] - 1e-12);
        }
        let (a, b) = e.semi_axes();
        assert!((a * a + b * b - 5.0).abs() < 1e-12 && (a * a * b * b - 3.0).abs() < 1e-12);
        assert!(Ellipse::new([0.0, 0.0], [[1.0, 2.0], [2.0, 1.0]]).is_none(), "indefinite");
        assert!(Ellipse::new([f64::NAN, 0.0], [[1.0, 0.0], [0.0, 1.0]]).is_none());
    }

    #[test]
    fn grown_contains_the_minkowski_sum_of_a_thin_ellipse() {
        let e = Ellipse::new([0.0, 0.0], [[1.0, 0.0], [0.0, 1e-4]]).unwrap();
        let g = e.grown(0.05).unwrap();
        for k in 0..720 {
            let t = k as f64 * std::f64::consts::TAU / 720.0;
            let n = [t.cos(), t.sin()];
            let want = e.support(n) + 0.05;
            assert!(g.support(n) >= want - 1e-12, "direction {n:?}: {} < {want}", g.support(n));
        }
        assert!(e.grown(-1.0).is_none());
    }
}
