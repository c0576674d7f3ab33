//! Graph surfaces r(u, v) = (u, v, h(u, v)) from a closed-form height field.

use super::ParametricSurface;
use crate::math::{Mat2, Mat3x2, Point3, Real, Vec2, Vec3};

/// A height field h(u, v) with closed-form first and second derivatives; the surface is the
/// graph r(u, v) = (u, v, h(u, v)).
///
/// Every `HeightField` is a [`ParametricSurface`] (blanket implementation) with
/// a_0 = (1, 0, h_u), a_1 = (0, 1, h_v), r_,αβ = (0, 0, h_αβ). The normal
/// a_3 = (−h_u, −h_v, 1)/W, W = √(1 + h_u² + h_v²), points to the +z side (spec D1), and the
/// closed forms of spec §6.1 follow:
///
/// - a_αβ = δ_αβ + h_α h_β,
/// - b_αβ = h_αβ / W,
/// - Γ_αβγ = h_γ h_αβ (first kind, `christoffel_first()[γ][(α, β)]`),
/// - Γ^λ_αβ = h_λ h_αβ / W² (second kind, since a^λγ h_γ = h_λ / W²).
pub trait HeightField: Send + Sync {
    /// Short name used in tables and JSON (e.g. `"saddle"`).
    fn name(&self) -> &'static str;
    /// The (u, v) rectangle `(lo, hi)` over which the surface is meshed; by default the square
    /// [−1, 1]² of every graph surface of spec §6.1.
    fn domain(&self) -> (Vec2, Vec2) {
        unit_square()
    }
    /// h(u, v), in the same length unit as u and v.
    fn height(&self, uv: Vec2) -> Real;
    /// The gradient (h_u, h_v) = (∂h/∂u, ∂h/∂v), dimensionless.
    fn gradient(&self, uv: Vec2) -> Vec2;
    /// The Hessian, element `(α, β)` = ∂²h/∂x^α∂x^β (symmetric), in 1/length.
    fn hessian(&self, uv: Vec2) -> Mat2;
    /// True where h is not C² (see [`ParametricSurface::near_singularity`]); `h` is the mesh
    /// spacing.
    fn near_singularity(&self, uv: Vec2, h: Real) -> bool {
        let _ = (uv, h);
        false
    }
}

impl<T: HeightField + ?Sized> ParametricSurface for T {
    fn name(&self) -> &'static str {
        HeightField::name(self)
    }
    fn domain(&self) -> (Vec2, Vec2) {
        HeightField::domain(self)
    }
    fn position(&self, uv: Vec2) -> Point3 {
        Point3::new(uv.x, uv.y, self.height(uv))
    }
    fn tangents(&self, uv: Vec2) -> Mat3x2 {
        let g = self.gradient(uv);
        Mat3x2::new(1.0, 0.0, 0.0, 1.0, g.x, g.y)
    }
    fn second_derivatives(&self, uv: Vec2) -> [Vec3; 3] {
        let hess = self.hessian(uv);
        [
            Vec3::new(0.0, 0.0, hess[(0, 0)]),
            Vec3::new(0.0, 0.0, hess[(0, 1)]),
            Vec3::new(0.0, 0.0, hess[(1, 1)]),
        ]
    }
    fn near_singularity(&self, uv: Vec2, h: Real) -> bool {
        HeightField::near_singularity(self, uv, h)
    }
}

/// The square [−1, 1]², the domain of the graph surfaces and of the cylinder.
pub(super) fn unit_square() -> (Vec2, Vec2) {
    (Vec2::new(-1.0, -1.0), Vec2::new(1.0, 1.0))
}
