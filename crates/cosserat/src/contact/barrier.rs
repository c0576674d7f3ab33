//! The log barrier of Incremental Potential Contact (Li et al. 2020, eq 6) on a gap g.
//!
//! b(g) = −(g − ĝ)² ln(g / ĝ) for 0 < g < ĝ, 0 for g ≥ ĝ, +∞ for g ≤ 0: C² at g = ĝ, and
//! b → ∞ as g → 0⁺. Here g = d − t is a distance d minus a contact thickness t (m) and ĝ the
//! activation gap (m); b has units of m², its derivatives b′ (m) and b″ (dimensionless). The
//! contact energy is κ b(g) with the stiffness κ in N/m (J/m²).

use crate::math::Real;

/// b(g) (m²); +∞ for g ≤ 0.
pub fn value(g: Real, g_hat: Real) -> Real {
    if g <= 0.0 {
        Real::INFINITY
    } else if g >= g_hat {
        0.0
    } else {
        let r = g - g_hat;
        -r * r * (g / g_hat).ln()
    }
}

/// b′(g) = −2(g − ĝ) ln(g/ĝ) − (g − ĝ)²/g (m; ≤ 0: the barrier pushes the gap open).
pub fn first(g: Real, g_hat: Real) -> Real {
    if g >= g_hat || g <= 0.0 {
        return 0.0;
    }
    let r = g - g_hat;
    -2.0 * r * (g / g_hat).ln() - r * r / g
}

/// b″(g) = −2 ln(g/ĝ) − 4(g − ĝ)/g + (g − ĝ)²/g² (dimensionless; ≥ 0 on (0, ĝ)).
pub fn second(g: Real, g_hat: Real) -> Real {
    if g >= g_hat || g <= 0.0 {
        return 0.0;
    }
    let r = g - g_hat;
    -2.0 * (g / g_hat).ln() - 4.0 * r / g + r * r / (g * g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_match_finite_differences_and_vanish_at_the_activation_gap() {
        let gh = 1e-3;
        for &g in &[1e-6, 1e-5, 1e-4, 3e-4, 7e-4, 9.9e-4] {
            let e = 1e-9 * g;
            let fd1 = (value(g + e, gh) - value(g - e, gh)) / (2.0 * e);
            let fd2 = (first(g + e, gh) - first(g - e, gh)) / (2.0 * e);
            assert!(
                (fd1 - first(g, gh)).abs() <= 1e-5 * first(g, gh).abs(),
                "{g}"
            );
            assert!(
                (fd2 - second(g, gh)).abs() <= 1e-5 * second(g, gh).abs(),
                "{g}"
            );
            assert!(first(g, gh) < 0.0 && second(g, gh) > 0.0);
        }
        assert_eq!(value(gh, gh), 0.0);
        assert!(first(gh * (1.0 - 1e-9), gh).abs() < 1e-15);
        assert!(value(0.0, gh).is_infinite());
    }
}
