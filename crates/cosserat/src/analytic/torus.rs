//! A patch of the torus of revolution.

use super::error::{check, check_positive};
use super::{ParametricSurface, SurfaceError};
use crate::math::{Mat3x2, Point3, Real, Vec2, Vec3};

/// The torus patch r(u, v) = ((R0 + ρ cos v) cos u, (R0 + ρ cos v) sin u, ρ sin v) over
/// (u, v) ∈ [−1, 1] × [−1.5, 1.5], name `"torus"` (spec §6.1: (u, v) = (X1, 1.5·X2)). u is the
/// angle around the axis e_z, v the angle around the tube (v = 0 on the outer equator).
///
/// a_3 = (cos v cos u, cos v sin u, sin v) points **outward** (away from the tube's core circle).
/// Closed forms (spec §6.1, D1), with w = R0 + ρ cos v:
/// a_αβ = diag(w², ρ²), b_αβ = diag(−w cos v, −ρ), K = cos v/(ρ w) (> 0 on the outer half
/// |v| < π/2, which contains the whole domain since 1.5 < π/2; < 0 on the inner half, where the
/// methods still evaluate the same closed forms),
/// H = −(w + ρ cos v)/(2ρw); non-zero Christoffel symbols (0-based) Γ^0_01 = Γ^0_10 = −ρ sin v/w
/// and Γ^1_00 = w sin v/ρ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Torus {
    /// R0, the distance from the axis to the tube's core circle, in length units. Default 2.
    pub major_radius: Real,
    /// ρ, the tube radius, in length units. Default 0.75. Must satisfy 0 < ρ < R0.
    pub minor_radius: Real,
}

surface_constructors!(
    Torus,
    "torus with core radius `major_radius` (R0) and tube radius `minor_radius` (ρ)",
    major_radius = 2.0,
    minor_radius = 0.75
);

impl Torus {
    /// Checks the parameters: both finite, 0 < ρ (`minor_radius`) < R0 (`major_radius`), so that
    /// w = R0 + ρ cos v > 0 and the surface does not self-intersect.
    ///
    /// # Errors
    /// [`SurfaceError::InvalidParameter`] naming the first bad parameter.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let (r0, rho) = (self.major_radius, self.minor_radius);
        check_positive("torus", "minor_radius", rho)?;
        check(
            "torus",
            "major_radius",
            r0,
            r0 > rho,
            "finite and > minor_radius",
        )
    }
}

impl ParametricSurface for Torus {
    fn name(&self) -> &'static str {
        "torus"
    }
    fn domain(&self) -> (Vec2, Vec2) {
        (Vec2::new(-1.0, -1.5), Vec2::new(1.0, 1.5))
    }
    fn position(&self, uv: Vec2) -> Point3 {
        let rho = self.minor_radius;
        let (su, cu) = uv.x.sin_cos();
        let (sv, cv) = uv.y.sin_cos();
        let w = self.major_radius + rho * cv;
        Point3::new(w * cu, w * su, rho * sv)
    }
    fn tangents(&self, uv: Vec2) -> Mat3x2 {
        let rho = self.minor_radius;
        let (su, cu) = uv.x.sin_cos();
        let (sv, cv) = uv.y.sin_cos();
        let w = self.major_radius + rho * cv;
        Mat3x2::from_columns(&[
            Vec3::new(-w * su, w * cu, 0.0),
            Vec3::new(-rho * sv * cu, -rho * sv * su, rho * cv),
        ])
    }
    fn second_derivatives(&self, uv: Vec2) -> [Vec3; 3] {
        let rho = self.minor_radius;
        let (su, cu) = uv.x.sin_cos();
        let (sv, cv) = uv.y.sin_cos();
        let w = self.major_radius + rho * cv;
        [
            Vec3::new(-w * cu, -w * su, 0.0),
            Vec3::new(rho * sv * su, -rho * sv * cu, 0.0),
            Vec3::new(-rho * cv * cu, -rho * cv * su, -rho * sv),
        ]
    }
}
