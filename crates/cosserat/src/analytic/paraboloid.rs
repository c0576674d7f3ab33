//! The elliptic paraboloid z = c(u² + v²).

use super::error::check_finite;
use super::graph::HeightField;
use super::SurfaceError;
use crate::math::{Mat2, Real, Vec2};

/// The paraboloid r(u, v) = (u, v, c(u² + v²)) over (u, v) ∈ [−1, 1]², name `"paraboloid"`.
///
/// A [`HeightField`] (graph formulas of spec §6.1); a_3 points to the +z side, i.e. into the
/// bowl for c > 0. At the origin b = 2c·I, H = 2c, K = 4c² (an umbilic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Paraboloid {
    /// c, in 1/length: z = c(u² + v²). Default ½ (spec §6.1). Any finite value.
    pub c: Real,
}

surface_constructors!(Paraboloid, "paraboloid z = c(u² + v²)", c = 0.5);

impl Paraboloid {
    /// Checks the parameters: `c` finite.
    ///
    /// # Errors
    /// [`SurfaceError::InvalidParameter`] naming `c`.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        check_finite("paraboloid", "c", self.c)
    }
}

impl HeightField for Paraboloid {
    fn name(&self) -> &'static str {
        "paraboloid"
    }
    fn height(&self, uv: Vec2) -> Real {
        self.c * (uv.x * uv.x + uv.y * uv.y)
    }
    fn gradient(&self, uv: Vec2) -> Vec2 {
        2.0 * self.c * uv
    }
    fn hessian(&self, _uv: Vec2) -> Mat2 {
        Mat2::new(2.0 * self.c, 0.0, 0.0, 2.0 * self.c)
    }
}
