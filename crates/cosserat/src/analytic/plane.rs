//! The plane z = 0.

use super::graph::HeightField;
use crate::math::{Mat2, Real, Vec2};

/// The plane r(u, v) = (u, v, 0) over (u, v) ∈ [−1, 1]², name `"plane"`.
///
/// a_αβ = δ_αβ, b_αβ = 0, Γ = 0, a_3 = +e_z. Every point is an umbilic (k_1 = k_2 = 0).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Plane;

impl Plane {
    /// The plane (it has no parameters).
    #[must_use]
    pub fn new() -> Self {
        Self
    }
}

impl HeightField for Plane {
    fn name(&self) -> &'static str {
        "plane"
    }
    fn height(&self, _uv: Vec2) -> Real {
        0.0
    }
    fn gradient(&self, _uv: Vec2) -> Vec2 {
        Vec2::zeros()
    }
    fn hessian(&self, _uv: Vec2) -> Mat2 {
        Mat2::zeros()
    }
}
