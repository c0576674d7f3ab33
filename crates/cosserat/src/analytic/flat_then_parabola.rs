//! The C¹ surface z = c·max(u − u0, 0)²: flat for u ≤ u0, a parabolic cylinder beyond.

use super::error::check_finite;
use super::graph::HeightField;
use super::SurfaceError;
use crate::math::{Mat2, Real, Vec2};

/// Flat-then-parabola r(u, v) = (u, v, c·max(u − u0, 0)²) over (u, v) ∈ [−1, 1]², name
/// `"flat-then-parabola"` (the paper's Fig. 5b).
///
/// A [`HeightField`] (graph formulas of spec §6.1); a_3 points to the +z side. The surface is C¹
/// but not C² on the line u = u0: b_00 jumps from 0 to 2c/W there (W = 1 on the line), so
/// [`crate::analytic::ParametricSurface::near_singularity`] flags |u − u0| < 2h. At u = u0
/// itself the one-sided value from the flat side is returned (h_uu = 0). Everywhere b_01 = b_11
/// = 0 and K = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatThenParabola {
    /// c, in 1/length: z = c·(u − u0)² for u > u0. Default ½ (spec §6.1). Any finite value.
    pub c: Real,
    /// u0, the kink line u = u0. Default 0 (spec §6.1). Any finite value.
    pub u0: Real,
}

surface_constructors!(
    FlatThenParabola,
    "surface z = c·max(u − u0, 0)²",
    c = 0.5,
    u0 = 0.0
);

impl FlatThenParabola {
    /// Checks the parameters: `c` and `u0` finite.
    ///
    /// # Errors
    /// [`SurfaceError::InvalidParameter`] naming the first bad parameter.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        check_finite("flat-then-parabola", "c", self.c)?;
        check_finite("flat-then-parabola", "u0", self.u0)
    }
}

impl HeightField for FlatThenParabola {
    fn name(&self) -> &'static str {
        "flat-then-parabola"
    }
    fn height(&self, uv: Vec2) -> Real {
        let s = (uv.x - self.u0).max(0.0);
        self.c * s * s
    }
    fn gradient(&self, uv: Vec2) -> Vec2 {
        Vec2::new(2.0 * self.c * (uv.x - self.u0).max(0.0), 0.0)
    }
    fn hessian(&self, uv: Vec2) -> Mat2 {
        let huu = if uv.x > self.u0 { 2.0 * self.c } else { 0.0 };
        Mat2::new(huu, 0.0, 0.0, 0.0)
    }
    /// True when the kink line is within two mesh spacings: |u − u0| < 2h.
    fn near_singularity(&self, uv: Vec2, h: Real) -> bool {
        (uv.x - self.u0).abs() < 2.0 * h
    }
}
