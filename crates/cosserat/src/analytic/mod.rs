//! Exact parametric surfaces r(u, v), used as references by the tests and by `cosserat validate`.
//!
//! Each surface is given in a stated parametrization over a stated (u, v) rectangle. A mesh of a
//! surface is made as the paper does it (§6.1): take a flat mesh of the (u, v) rectangle and move
//! each vertex onto the surface. (u, v) are then the convected coordinates of the mesh, and the
//! estimators' errors are measured in that parametrization.
//!
//! Orientation: a_3 = r_,0 × r_,1 / |r_,0 × r_,1| and b_αβ = a_3 · r_,αβ (spec D1), so a sphere
//! with outward normal has b_αβ = −a_αβ / R.

use crate::math::{Contravariant2, Covariant2, Mat2, Mat3x2, Point3, Real, Vec2, Vec3};

/// Principal curvatures and directions at a point (classical sign: eigenvalues of b^α_β).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Principal {
    /// The smaller principal curvature k_1 ≤ k_2.
    pub k1: Real,
    /// The larger principal curvature.
    pub k2: Real,
    /// Unit Cartesian direction of k_1 (tangent to the surface).
    pub d1: Vec3,
    /// Unit Cartesian direction of k_2.
    pub d2: Vec3,
}

/// An exact surface r(u, v) over a (u, v) rectangle, with its closed-form derivatives.
///
/// Implementors give the position and its first and second partial derivatives in closed form;
/// every other quantity (a_αβ, a^αβ, b_αβ, Γ, H, K, principal curvatures) follows exactly from
/// them through the provided methods, and each surface module cross-checks the classical closed
/// forms of the spec's §6.1 table in its tests.
pub trait ParametricSurface: Send + Sync {
    /// Short name used in tables and JSON (e.g. `"saddle"`).
    fn name(&self) -> &'static str;
    /// The (u, v) rectangle `(lo, hi)` over which the surface is meshed.
    fn domain(&self) -> (Vec2, Vec2);
    /// r(u, v).
    fn position(&self, uv: Vec2) -> Point3;
    /// The convected basis a_α = r_,α as the columns of a 3×2 matrix (column α = ∂r/∂x^α).
    fn tangents(&self, uv: Vec2) -> Mat3x2;
    /// Second derivatives `[r_,00, r_,01, r_,11]`.
    fn second_derivatives(&self, uv: Vec2) -> [Vec3; 3];
    /// True where the surface is not C² (e.g. the kink line of flat-then-parabola), so that error
    /// tables may exclude a band around it. `h` is the mesh spacing.
    fn near_singularity(&self, uv: Vec2, h: Real) -> bool {
        let _ = (uv, h);
        false
    }

    /// Unit normal a_3 = a_0 × a_1 / |a_0 × a_1| (paper eq 13).
    fn normal(&self, uv: Vec2) -> Vec3 {
        let t = self.tangents(uv);
        t.column(0).cross(&t.column(1)).normalize()
    }
    /// Metric a_αβ = a_α · a_β (paper eq 8).
    fn metric(&self, uv: Vec2) -> Covariant2 {
        let t = self.tangents(uv);
        Covariant2(t.transpose() * t)
    }
    /// Inverse metric a^αβ.
    fn inverse_metric(&self, uv: Vec2) -> Contravariant2 {
        let g = self.metric(uv).0;
        Contravariant2(
            g.try_inverse()
                .unwrap_or_else(|| Mat2::from_element(Real::NAN)),
        )
    }
    /// Curvature tensor b_αβ = a_3 · r_,αβ (paper eq 10; spec D1 sign).
    fn curvature(&self, uv: Vec2) -> Covariant2 {
        let n = self.normal(uv);
        let [ruu, ruv, rvv] = self.second_derivatives(uv);
        Covariant2::new(n.dot(&ruu), n.dot(&ruv), n.dot(&ruv), n.dot(&rvv))
    }
    /// Christoffel symbols of the second kind, `out[g][(a, b)] = Γ^g_ab = a^g · r_,ab`.
    fn christoffel_second(&self, uv: Vec2) -> [Mat2; 2] {
        let t = self.tangents(uv);
        let ginv = self.inverse_metric(uv).0;
        let [ruu, ruv, rvv] = self.second_derivatives(uv);
        let mut out = [Mat2::zeros(); 2];
        for (g, o) in out.iter_mut().enumerate() {
            // dual basis a^g = a^{gl} a_l
            let dual = t.column(0) * ginv[(g, 0)] + t.column(1) * ginv[(g, 1)];
            let (uu, uv_, vv) = (dual.dot(&ruu), dual.dot(&ruv), dual.dot(&rvv));
            *o = Mat2::new(uu, uv_, uv_, vv);
        }
        out
    }
    /// Christoffel symbols of the first kind, `out[g][(a, b)] = Γ_abg = a_g · r_,ab`.
    fn christoffel_first(&self, uv: Vec2) -> [Mat2; 2] {
        let t = self.tangents(uv);
        let [ruu, ruv, rvv] = self.second_derivatives(uv);
        let mut out = [Mat2::zeros(); 2];
        for (g, o) in out.iter_mut().enumerate() {
            let a = t.column(g);
            *o = Mat2::new(a.dot(&ruu), a.dot(&ruv), a.dot(&ruv), a.dot(&rvv));
        }
        out
    }
    /// Mean curvature H = ½ a^αβ b_αβ.
    fn mean_curvature(&self, uv: Vec2) -> Real {
        0.5 * self.curvature(uv).contract(&self.inverse_metric(uv))
    }
    /// Gaussian curvature K = det b / det a.
    fn gaussian_curvature(&self, uv: Vec2) -> Real {
        self.curvature(uv).0.determinant() / self.metric(uv).0.determinant()
    }
}
