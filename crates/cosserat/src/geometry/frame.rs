//! The convected frame {a_0, a_1, a_2} at a vertex (paper eqs 11, 13, §5.1) and the minimal
//! rotation that brings tangents into the plane normal to a_2.

use crate::math::{Mat3, Mat3x2, Real, Vec3};

use super::metric::Metric;

/// Convected basis at a vertex: tangents a_α = ∂r/∂x^α and unit normal a_3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Columns a_0, a_1 (Cartesian components; units length / material length).
    pub tangents: Mat3x2,
    /// Unit normal a_3 (the paper's a_3, index 2 in code). For the jet estimator it is
    /// a_0 × a_1 / |a_0 × a_1| (eq 13); for the paper's estimator it is the Max-weighted vertex
    /// normal and the tangents are rotated to be orthogonal to it.
    pub normal: Vec3,
}

impl Default for Frame {
    fn default() -> Self {
        Self {
            tangents: Mat3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0),
            normal: Vec3::z(),
        }
    }
}

impl Frame {
    /// The metric a_αβ = a_α · a_β of the tangents.
    #[must_use]
    pub fn metric_or_nan(&self) -> Metric {
        Metric::from_lower_or_nan(crate::math::Covariant2(
            self.tangents.transpose() * self.tangents,
        ))
    }

    /// The dual basis a^α = a^αβ a_β as the columns of a 3×2 matrix, so that a^α · a_β = δ^α_β.
    #[must_use]
    pub fn dual(&self, metric: &Metric) -> Mat3x2 {
        self.tangents * metric.upper.0
    }
}

/// Minimal rotation taking the unit vector `from` to the unit vector `to` (Rodrigues:
/// `I + [v]× + [v]×² / (1 + c)` with `v = from × to`, `c = from · to`; spec §3.3).
///
/// Returns `None` when `c ≤ −0.9` (the normals are nearly opposite: a fold), so the caller
/// can record the degeneracy instead of applying a wild rotation.
#[must_use]
pub fn minimal_rotation(from: &Vec3, to: &Vec3) -> Option<Mat3> {
    let c: Real = from.dot(to);
    if c.is_nan() || c <= -0.9 {
        return None;
    }
    let v = from.cross(to);
    let vx = v.cross_matrix();
    Some(Mat3::identity() + vx + vx * vx / (1.0 + c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_maps_from_to_to_and_preserves_lengths() {
        let from = Vec3::new(0.0, 0.0, 1.0);
        let to = Vec3::new(0.3, -0.2, 0.9).normalize();
        let r = minimal_rotation(&from, &to).unwrap();
        assert!((r * from - to).norm() < 1e-15);
        assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-15);
        assert!(minimal_rotation(&from, &(-from)).is_none());
    }

    #[test]
    fn dual_basis_is_biorthogonal() {
        let f = Frame {
            tangents: Mat3x2::new(2.0, 1.0, 0.0, 1.0, 0.0, 0.0),
            normal: Vec3::z(),
        };
        let m = f.metric_or_nan();
        let d = f.dual(&m);
        let id = d.transpose() * f.tangents;
        assert!((id - crate::math::Mat2::identity()).amax() < 1e-15);
    }
}
