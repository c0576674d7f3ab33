//! The hyperbolic paraboloid (saddle) z = c(u² − v²).

use super::error::check_finite;
use super::graph::HeightField;
use super::SurfaceError;
use crate::math::{Mat2, Real, Vec2};

/// The saddle r(u, v) = (u, v, c(u² − v²)) over (u, v) ∈ [−1, 1]², name `"saddle"` (the
/// paper's Fig. 5a surface z = u² − v², so c = 1 by default).
///
/// A [`HeightField`], so the graph formulas hold (b_αβ = h_αβ/W, Γ^λ_αβ = h_λ h_αβ/W²); a_3 points
/// to the +z side. At the origin b = diag(2c, −2c), H = 0, K = −4c².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saddle {
    /// c, in 1/length: z = c(u² − v²). Default 1 (paper Fig. 5a; spec §6.1's error tables use
    /// ½). Any finite value; c = 0 is the plane, c < 0 swaps the roles of u and v.
    pub c: Real,
}

surface_constructors!(Saddle, "saddle z = c(u² − v²)", c = 1.0);

impl Saddle {
    /// Checks the parameters: `c` finite.
    ///
    /// # Errors
    /// [`SurfaceError::InvalidParameter`] naming `c`.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        check_finite("saddle", "c", self.c)
    }
}

impl HeightField for Saddle {
    fn name(&self) -> &'static str {
        "saddle"
    }
    fn height(&self, uv: Vec2) -> Real {
        self.c * (uv.x * uv.x - uv.y * uv.y)
    }
    fn gradient(&self, uv: Vec2) -> Vec2 {
        Vec2::new(2.0 * self.c * uv.x, -2.0 * self.c * uv.y)
    }
    fn hessian(&self, _uv: Vec2) -> Mat2 {
        Mat2::new(2.0 * self.c, 0.0, 0.0, -2.0 * self.c)
    }
}
