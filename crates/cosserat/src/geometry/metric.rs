//! The first fundamental form at a vertex: a_αβ, a^αβ and a = det(a_αβ) (paper eqs 7–8, §2.3).

use crate::math::{Contravariant2, Covariant2, Mat2, Mixed2, Real};

/// First fundamental form at a vertex (paper eqs 7–8).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metric {
    /// a_αβ = a_α · a_β, covariant, symmetric. Units: (length / material length)².
    pub lower: Covariant2,
    /// a^αβ, the inverse of `lower`, contravariant, symmetric.
    pub upper: Contravariant2,
    /// a = a_00 a_11 − a_01², > 0 at a non-degenerate vertex. √a is the area ratio.
    pub det: Real,
}

impl Default for Metric {
    fn default() -> Self {
        Self::identity()
    }
}

impl Metric {
    /// The Euclidean metric δ_αβ.
    #[must_use]
    pub fn identity() -> Self {
        Self {
            lower: Covariant2(Mat2::identity()),
            upper: Contravariant2(Mat2::identity()),
            det: 1.0,
        }
    }

    /// Builds the metric from a_αβ with the closed-form 2×2 inverse
    /// a^00 = a_11/a, a^01 = −a_01/a, a^11 = a_00/a (spec §1.1).
    ///
    /// The input is symmetrized first. Returns `None` when `det <= min_det` or it is not
    /// finite. See also [`Self::from_lower_or_identity`].
    #[must_use]
    pub fn try_from_lower(lower: Covariant2, min_det: Real) -> Option<Self> {
        let g = lower.sym().0;
        let det = g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)];
        if !det.is_finite() || det <= min_det {
            return None;
        }
        let upper = Mat2::new(g[(1, 1)], -g[(0, 1)], -g[(1, 0)], g[(0, 0)]) / det;
        Some(Self {
            lower: Covariant2(g),
            upper: Contravariant2(upper),
            det,
        })
    }

    /// Like [`Self::try_from_lower`] with `min_det = 0`, falling back to a metric whose
    /// `upper` is NaN (so that the failure propagates to the end-of-step finite check).
    #[must_use]
    pub fn from_lower_or_nan(lower: Covariant2) -> Self {
        Self::try_from_lower(lower, 0.0).unwrap_or(Self {
            lower,
            upper: Contravariant2(Mat2::from_element(Real::NAN)),
            det: lower.0.determinant(),
        })
    }

    /// Like [`Self::try_from_lower`] with `min_det = 0`, falling back to the identity.
    #[must_use]
    pub fn from_lower_or_identity(lower: Covariant2) -> Self {
        Self::try_from_lower(lower, 0.0).unwrap_or_else(Self::identity)
    }

    /// √a, the ratio of surface area to material-coordinate area.
    #[must_use]
    pub fn sqrt_det(&self) -> Real {
        self.det.sqrt()
    }

    /// T^αβ = a^αγ a^βδ T_γδ.
    #[must_use]
    pub fn raise_both(&self, t: &Covariant2) -> Contravariant2 {
        Contravariant2(self.upper.0 * t.0 * self.upper.0)
    }

    /// T^α_β = a^αγ T_γβ.
    #[must_use]
    pub fn raise_first(&self, t: &Covariant2) -> Mixed2 {
        Mixed2(self.upper.0 * t.0)
    }

    /// T_αβ = a_αγ a_βδ T^γδ.
    #[must_use]
    pub fn lower_both(&self, t: &Contravariant2) -> Covariant2 {
        Covariant2(self.lower.0 * t.0 * self.lower.0)
    }

    /// The trace a^αβ T_αβ of a covariant tensor (an invariant).
    #[must_use]
    pub fn trace(&self, t: &Covariant2) -> Real {
        t.contract(&self.upper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_right_triangle_frame() {
        // a_0 = (2, 0, 0), a_1 = (1, 1, 0): a_αβ = [[4, 2], [2, 2]], a = 4.
        let m = Metric::try_from_lower(Covariant2::new(4.0, 2.0, 2.0, 2.0), 0.0).unwrap();
        assert_eq!(m.det, 4.0);
        assert_eq!(m.upper, Contravariant2::new(0.5, -0.5, -0.5, 1.0));
        let id = m.upper.0 * m.lower.0;
        assert!((id - Mat2::identity()).amax() < 1e-15);
    }

    #[test]
    fn raise_then_lower_is_identity() {
        let m = Metric::try_from_lower(Covariant2::new(1.5, 0.3, 0.3, 0.8), 0.0).unwrap();
        let t = Covariant2::new(0.2, -0.7, -0.7, 1.1);
        let back = m.lower_both(&m.raise_both(&t));
        assert!(back.max_abs_diff(&t) < 1e-14);
    }

    #[test]
    fn degenerate_metric_is_refused() {
        assert!(Metric::try_from_lower(Covariant2::new(1.0, 1.0, 1.0, 1.0), 0.0).is_none());
        assert!(Metric::try_from_lower(Covariant2::new(Real::NAN, 0.0, 0.0, 1.0), 0.0).is_none());
    }
}
