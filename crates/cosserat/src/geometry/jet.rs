//! The jet geometry of a vertex from its stencil sums (spec §3.2–3.4), written once over a lane
//! type [`Simd`]: one vertex (`f64`: `Estimator::update`, [`crate::geometry::jet_at`], the
//! on-request per-vertex values) or four vertices per SIMD register (the step's fused sweep).
//! Only `+ − × ÷ √` are used, in the same order in every instantiation, so the lanes are
//! bitwise equal to the scalar kernel.
//!
//! Layout: a symmetric 2×2 tensor is its three independent entries `[x_00, x_01, x_11]` (the
//! jet estimates make a_αβ, b_αβ exactly symmetric); a 3-vector is `[x, y, z]` in Cartesian
//! components.

use crate::math::{Mat2, Vec3};
use crate::simd::Simd;

/// The jet geometry of one vertex (or of one vertex per lane), spec §3.2–3.4.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JetGeom<V> {
    /// Convected tangents a_0 = r_,0 and a_1 = r_,1 (length per chart length).
    pub t: [[V; 3]; 2],
    /// Unit normal a_3 = a_0 × a_1 / |a_0 × a_1| (eq 13; NaN when the tangents are parallel).
    pub n: [V; 3],
    /// Covariant metric a_αβ = a_α · a_β (eq 7), entries 00, 01, 11.
    pub a: [V; 3],
    /// Contravariant metric a^αβ (closed-form inverse; NaN unless 0 < a < ∞).
    pub au: [V; 3],
    /// a = det a_αβ = a_00 a_11 − a_01².
    pub det: V,
    /// Covariant curvature b_αβ = a_3 · r_,αβ (eq 10), entries 00, 01, 11 (1/m for unit chart
    /// scale; sphere with outward normal: −a_αβ/R).
    pub b: [V; 3],
    /// Second derivatives `[r_,00, r_,01, r_,11]`.
    pub h: [[V; 3]; 3],
}

/// (x_0 y_0 + x_1 y_1) + x_2 y_2.
#[inline(always)]
pub(crate) fn dot<V: Simd>(x: &[V; 3], y: &[V; 3]) -> V {
    (x[0] * y[0] + x[1] * y[1]) + x[2] * y[2]
}

/// The jet geometry (spec §3.2–3.4) from the stencil sums
/// `d = [r_,0, r_,1, r_,00, r_,01, r_,11]` (each a Cartesian 3-vector, per lane).
#[inline(always)]
pub(crate) fn jet_geometry<V: Simd>(d: &[[V; 3]; 5]) -> JetGeom<V> {
    let (t0, t1) = (d[0], d[1]);
    // a_0 × a_1, normalized (0/0 = NaN for parallel tangents).
    let c = [
        t0[1] * t1[2] - t0[2] * t1[1],
        t0[2] * t1[0] - t0[0] * t1[2],
        t0[0] * t1[1] - t0[1] * t1[0],
    ];
    let norm = dot(&c, &c).sqrt();
    let n = [c[0] / norm, c[1] / norm, c[2] / norm];
    let a = [dot(&t0, &t0), dot(&t0, &t1), dot(&t1, &t1)];
    let det = a[0] * a[2] - a[1] * a[1];
    let au = [
        V::nan_unless_positive(det, a[2] / det),
        V::nan_unless_positive(det, -a[1] / det),
        V::nan_unless_positive(det, a[0] / det),
    ];
    let h = [d[2], d[3], d[4]];
    let b = [dot(&n, &h[0]), dot(&n, &h[1]), dot(&n, &h[2])];
    JetGeom {
        t: [t0, t1],
        n,
        a,
        au,
        det,
        b,
        h,
    }
}

/// The three entries `[x_00, x_01, x_11]` of a symmetric 2×2 matrix as the matrix.
pub(crate) fn sym(x: &[f64; 3]) -> Mat2 {
    Mat2::new(x[0], x[1], x[1], x[2])
}

/// The entries `[m_00, m_01, m_11]` of a 2×2 matrix (its upper triangle).
pub(crate) fn entries(m: &Mat2) -> [f64; 3] {
    [m[(0, 0)], m[(0, 1)], m[(1, 1)]]
}

pub(crate) fn vec3(x: &[f64; 3]) -> Vec3 {
    Vec3::new(x[0], x[1], x[2])
}

pub(crate) fn arr3(x: &Vec3) -> [f64; 3] {
    [x.x, x.y, x.z]
}

impl<V: Simd> JetGeom<V> {
    /// Lane `l` as a scalar geometry.
    #[cfg(test)]
    pub(crate) fn lane(&self, l: usize) -> JetGeom<f64> {
        let v3 = |x: &[V; 3]| x.map(|c| c.lane(l));
        JetGeom {
            t: self.t.map(|x| v3(&x)),
            n: v3(&self.n),
            a: v3(&self.a),
            au: v3(&self.au),
            det: self.det.lane(l),
            b: v3(&self.b),
            h: self.h.map(|x| v3(&x)),
        }
    }
}

impl<V: crate::simd::Batch4> JetGeom<V> {
    /// Four scalar geometries in the lanes of one batch.
    #[inline(always)]
    pub(crate) fn from_scalar_lanes(g: &[JetGeom<f64>; 4]) -> Self {
        let v =
            |f: fn(&JetGeom<f64>) -> f64| V::from_lanes([f(&g[0]), f(&g[1]), f(&g[2]), f(&g[3])]);
        JetGeom {
            t: [
                [v(|g| g.t[0][0]), v(|g| g.t[0][1]), v(|g| g.t[0][2])],
                [v(|g| g.t[1][0]), v(|g| g.t[1][1]), v(|g| g.t[1][2])],
            ],
            n: [v(|g| g.n[0]), v(|g| g.n[1]), v(|g| g.n[2])],
            a: [v(|g| g.a[0]), v(|g| g.a[1]), v(|g| g.a[2])],
            au: [v(|g| g.au[0]), v(|g| g.au[1]), v(|g| g.au[2])],
            det: v(|g| g.det),
            b: [v(|g| g.b[0]), v(|g| g.b[1]), v(|g| g.b[2])],
            h: [
                [v(|g| g.h[0][0]), v(|g| g.h[0][1]), v(|g| g.h[0][2])],
                [v(|g| g.h[1][0]), v(|g| g.h[1][1]), v(|g| g.h[1][2])],
                [v(|g| g.h[2][0]), v(|g| g.h[2][1]), v(|g| g.h[2][2])],
            ],
        }
    }
}

impl JetGeom<f64> {
    /// True when the estimate is degenerate: a ≤ 0 (or NaN), or a non-finite curvature
    /// or normal (as `estimator::is_degenerate`).
    pub(crate) fn is_degenerate(&self) -> bool {
        !(self.det > 0.0
            && self.b.iter().all(|c| c.is_finite())
            && self.n.iter().all(|c| c.is_finite()))
    }
}
