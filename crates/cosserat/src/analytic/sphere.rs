//! A latitude–longitude patch of the sphere.

use super::error::check_positive;
use super::{ParametricSurface, SurfaceError};
use crate::math::{Mat3x2, Point3, Real, Vec2, Vec3};

/// The sphere patch r(u, v) = R(cos v cos u, cos v sin u, sin v), u = longitude, v = latitude,
/// over (u, v) ∈ [−1, 1] × [−0.8, 0.8], name `"sphere"` (spec §6.1: (u, v) = (X1, 0.8·X2)).
///
/// a_3 = a_0 × a_1 / |·| = r/R points **outward**. Closed forms (spec §6.1, D1):
/// a_αβ = diag(R² cos² v, R²), b_αβ = −a_αβ/R, H = −1/R, K = 1/R², every point an umbilic with
/// k_1 = k_2 = −1/R; non-zero Christoffel symbols Γ^0_01 = Γ^0_10 = −tan v and
/// Γ^1_00 = sin v cos v (0-based indices; the spec's Γ^1_12 and Γ^2_11). The parametrization
/// degenerates at the poles v = ±π/2, well outside the domain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereCap {
    /// R, the radius, in length units. Default 1.5 (spec §6.1). Must be finite and > 0.
    pub radius: Real,
}

surface_constructors!(SphereCap, "sphere patch of radius `radius`", radius = 1.5);

impl SphereCap {
    /// Checks the parameters: `radius` finite and > 0.
    ///
    /// # Errors
    /// [`SurfaceError::InvalidParameter`] naming `radius`.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        check_positive("sphere", "radius", self.radius)
    }
}

impl ParametricSurface for SphereCap {
    fn name(&self) -> &'static str {
        "sphere"
    }
    fn domain(&self) -> (Vec2, Vec2) {
        (Vec2::new(-1.0, -0.8), Vec2::new(1.0, 0.8))
    }
    fn position(&self, uv: Vec2) -> Point3 {
        let r = self.radius;
        let (su, cu) = uv.x.sin_cos();
        let (sv, cv) = uv.y.sin_cos();
        Point3::new(r * cv * cu, r * cv * su, r * sv)
    }
    fn tangents(&self, uv: Vec2) -> Mat3x2 {
        let r = self.radius;
        let (su, cu) = uv.x.sin_cos();
        let (sv, cv) = uv.y.sin_cos();
        Mat3x2::from_columns(&[
            Vec3::new(-r * cv * su, r * cv * cu, 0.0),
            Vec3::new(-r * sv * cu, -r * sv * su, r * cv),
        ])
    }
    fn second_derivatives(&self, uv: Vec2) -> [Vec3; 3] {
        let r = self.radius;
        let (su, cu) = uv.x.sin_cos();
        let (sv, cv) = uv.y.sin_cos();
        [
            Vec3::new(-r * cv * cu, -r * cv * su, 0.0),
            Vec3::new(r * sv * su, -r * sv * cu, 0.0),
            Vec3::new(-r * cv * cu, -r * cv * su, -r * sv),
        ]
    }
}
