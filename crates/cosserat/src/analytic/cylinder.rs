//! The circular cylinder in arc-length parametrization.

use super::error::check_positive;
use super::graph::unit_square;
use super::{ParametricSurface, SurfaceError};
use crate::math::{Mat3x2, Point3, Real, Vec2, Vec3};

/// The cylinder r(u, v) = (R cos(u/R), R sin(u/R), v) over (u, v) ∈ [−1, 1]², name
/// `"cylinder"`: u is arc length around the axis e_z, v the height.
///
/// a_0 = (−sin φ, cos φ, 0), a_1 = e_z with φ = u/R, so a_3 = a_0 × a_1 = (cos φ, sin φ, 0)
/// points **outward** (away from the axis). Closed forms (spec §6.1): a_αβ = δ_αβ,
/// b_αβ = diag(−1/R, 0), Γ = 0, H = −1/(2R), K = 0, principal curvatures k_1 = −1/R along a_0
/// and k_2 = 0 along the axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// R, the radius, in length units. Default 1 (spec §6.1). Must be finite and > 0.
    pub radius: Real,
}

surface_constructors!(Cylinder, "cylinder of radius `radius`", radius = 1.0);

impl Cylinder {
    /// Checks the parameters: `radius` finite and > 0.
    ///
    /// # Errors
    /// [`SurfaceError::InvalidParameter`] naming `radius`.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        check_positive("cylinder", "radius", self.radius)
    }
}

impl ParametricSurface for Cylinder {
    fn name(&self) -> &'static str {
        "cylinder"
    }
    fn domain(&self) -> (Vec2, Vec2) {
        unit_square()
    }
    fn position(&self, uv: Vec2) -> Point3 {
        let r = self.radius;
        let (s, c) = (uv.x / r).sin_cos();
        Point3::new(r * c, r * s, uv.y)
    }
    fn tangents(&self, uv: Vec2) -> Mat3x2 {
        let (s, c) = (uv.x / self.radius).sin_cos();
        Mat3x2::from_columns(&[Vec3::new(-s, c, 0.0), Vec3::z()])
    }
    fn second_derivatives(&self, uv: Vec2) -> [Vec3; 3] {
        let r = self.radius;
        let (s, c) = (uv.x / r).sin_cos();
        [Vec3::new(-c / r, -s / r, 0.0), Vec3::zeros(), Vec3::zeros()]
    }
}
