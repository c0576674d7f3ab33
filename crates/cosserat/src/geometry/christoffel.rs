//! Christoffel symbols of the surface (paper §2.6, spec §1.2).

use crate::math::{Mat2, Mat3x2, Vec3};

use super::metric::Metric;

/// Christoffel symbols at a vertex, both kinds.
///
/// Layout: `first_kind[g][(a, b)] = Γ_abg` (the last index lowered, symmetric in a, b) and
/// `second_kind[g][(a, b)] = Γ^g_ab`. Units: 1 / material length.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Christoffel {
    /// Γ_abg = ½(∂_b a_ag + ∂_a a_bg − ∂_g a_ab) = a_g · r_,ab; outer index g.
    pub first_kind: [Mat2; 2],
    /// Γ^g_ab = a^gl Γ_abl = a^g · r_,ab; outer index g.
    pub second_kind: [Mat2; 2],
}

impl Christoffel {
    /// From the tangents and the second derivatives r_,ab (spec §3.5 R): Γ_abg = a_g · r_,ab and
    /// Γ^g_ab = a^gl Γ_abl. `hessian = [r_,00, r_,01, r_,11]`.
    #[must_use]
    #[inline]
    pub fn from_second_derivatives(
        tangents: &Mat3x2,
        metric: &Metric,
        hessian: &[Vec3; 3],
    ) -> Self {
        let mut first = [Mat2::zeros(); 2];
        for (g, f) in first.iter_mut().enumerate() {
            let a = tangents.column(g);
            let (uu, uv, vv) = (a.dot(&hessian[0]), a.dot(&hessian[1]), a.dot(&hessian[2]));
            *f = Mat2::new(uu, uv, uv, vv);
        }
        Self::from_first_kind(first, metric)
    }

    /// From metric derivatives (paper §5.1, spec §3.5 P): `dmetric[g]` = ∂_g a_ab, then
    /// Γ_abg = ½(∂_b a_ag + ∂_a a_bg − ∂_g a_ab).
    #[must_use]
    pub fn from_metric_derivatives(dmetric: &[Mat2; 2], metric: &Metric) -> Self {
        let mut first = [Mat2::zeros(); 2];
        for (g, f) in first.iter_mut().enumerate() {
            for a in 0..2 {
                for b in 0..2 {
                    f[(a, b)] =
                        0.5 * (dmetric[b][(a, g)] + dmetric[a][(b, g)] - dmetric[g][(a, b)]);
                }
            }
        }
        Self::from_first_kind(first, metric)
    }

    /// Raises the last index: Γ^g_ab = a^gl Γ_abl.
    #[must_use]
    #[inline]
    pub fn from_first_kind(first: [Mat2; 2], metric: &Metric) -> Self {
        let up = metric.upper.0;
        let second = [
            first[0] * up[(0, 0)] + first[1] * up[(0, 1)],
            first[0] * up[(1, 0)] + first[1] * up[(1, 1)],
        ];
        Self {
            first_kind: first,
            second_kind: second,
        }
    }

    /// Largest absolute difference of the second-kind components to `other`.
    #[must_use]
    pub fn max_abs_diff_second(&self, other: &[Mat2; 2]) -> f64 {
        (self.second_kind[0] - other[0])
            .amax()
            .max((self.second_kind[1] - other[1]).amax())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Covariant2;

    #[test]
    fn plane_has_zero_symbols() {
        let t = Mat3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let m = Metric::identity();
        let c = Christoffel::from_second_derivatives(&t, &m, &[Vec3::zeros(); 3]);
        assert_eq!(c.second_kind, [Mat2::zeros(); 2]);
    }

    #[test]
    fn polar_coordinates() {
        // r = (ρ cos θ, ρ sin θ, 0) at ρ = 2, θ = 0: Γ^0_11 = −ρ, Γ^1_01 = 1/ρ.
        let rho = 2.0;
        let t = Mat3x2::new(1.0, 0.0, 0.0, rho, 0.0, 0.0);
        let m = Metric::try_from_lower(Covariant2(t.transpose() * t), 0.0).unwrap();
        let h = [
            Vec3::zeros(),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(-rho, 0.0, 0.0),
        ];
        let c = Christoffel::from_second_derivatives(&t, &m, &h);
        assert!((c.second_kind[0][(1, 1)] + rho).abs() < 1e-15);
        assert!((c.second_kind[1][(0, 1)] - 1.0 / rho).abs() < 1e-15);
        // metric-derivative route: ∂_0 a_11 = 2ρ, everything else 0.
        let dm = [Mat2::new(0.0, 0.0, 0.0, 2.0 * rho), Mat2::zeros()];
        let c2 = Christoffel::from_metric_derivatives(&dm, &m);
        assert!(c2.max_abs_diff_second(&c.second_kind) < 1e-15);
    }
}
