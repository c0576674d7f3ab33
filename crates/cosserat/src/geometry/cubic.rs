//! Cubic jets on a three-ring stencil: the same five outputs as the quadratic jet
//! ([`super::stencil::jet_weights`]), one order more accurate on irregular meshes.
//!
//! A least-squares fit of degree d over scattered samples at spacing h reproduces every
//! polynomial of degree ≤ d, so the k-th derivative it returns carries the truncation error of
//! the first neglected terms, O(h^(d+1−k)), whatever the sample layout (Cazals & Pouget 2005,
//! "Estimating differential quantities using polynomial fitting of osculating jets", Thm. 2).
//! The quadratic jet therefore gives r_,αβ (hence b_αβ and Γ) only at O(h) on irregular meshes;
//! on symmetric stencils (a regular grid's interior) the odd cubic terms cancel and it shows
//! O(h²), which is why the defect appears only off the grid. A cubic fit makes the second
//! derivatives O(h²) on any layout, and the first derivatives O(h³).
//!
//! The fit has 9 unknowns (two first, three second, four third derivatives), so it needs at
//! least 9 well-spread samples; a two-ring has 12–20 on an irregular mesh but is one-sided and
//! thin at the boundary, so the stencil starts at three rings ([`CUBIC_FIRST_RINGS`], about 36
//! samples inside, 15 at a grid corner) and grows up to [`CUBIC_MAX_RINGS`] while the fit is
//! ill-conditioned. Only the first five coefficients are kept: the operator is still
//! `[r_,0, r_,1, r_,00, r_,01, r_,11](i) ≈ Σ_j C_ij (r_j − r_i)`, an
//! [`Operator<5>`](super::stencil::Operator) with a longer stencil, so everything downstream
//! (jet geometry, variational forces, SIMD sweep) is unchanged. Weights w_j = 1/|dx_j|² as for the quadratic jet (measured against w = 1 in
//! `docs/method.md` §2).

use nalgebra::{SMatrix, SVector};

use super::stencil::{build_operator, rms_length, ChartIncrements, JetOperator, MAX_JET_CONDITION};
use crate::ids::VertexId;
use crate::math::{Real, Vec2};
use crate::mesh::MeshTopology;

type Mat9 = SMatrix<Real, 9, 9>;
type Vec9 = SVector<Real, 9>;

/// Polynomial degree of the jet fit behind [`super::EstimatorKind::Jet`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JetOrder {
    /// Degree 2 over the [`super::JetStencil`] rule (the default): exact on quadratics; b_αβ and Γ
    /// at O(h²) in a regular grid's interior, O(h) on irregular meshes and at boundaries.
    #[default]
    Quadratic,
    /// Degree 3 over the three-ring (grown to at most [`CUBIC_MAX_RINGS`] rings; the
    /// [`super::JetStencil`] rule is ignored): exact on cubics; b_αβ at O(h²) on irregular
    /// meshes too, and a convergent covariant derivative of M there. About twice the stencil
    /// entries, so about twice the per-step cost of the stencil sums and of the force scatter.
    Cubic,
}

impl JetOrder {
    /// Name used in tables and on the command line: `"quadratic"` or `"cubic"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Quadratic => "quadratic",
            Self::Cubic => "cubic",
        }
    }
}

/// Rings of the first stencil tried for a cubic jet (see the module doc).
pub const CUBIC_FIRST_RINGS: usize = 3;

/// Largest stencil (in rings) a cubic jet grows to before the fit is refused.
pub const CUBIC_MAX_RINGS: usize = 5;

/// Largest accepted condition number of a cubic jet's scaled 9×9 normal matrix. Wider than the
/// quadratic's [`MAX_JET_CONDITION`] by 100: the cubic columns (x/h)³/6 are smaller and more
/// correlated with the linear ones; at 1e10 every vertex of the validation meshes (grid and
/// irregular, corners included) is accepted at three rings.
pub const MAX_CUBIC_CONDITION: Real = 100.0 * MAX_JET_CONDITION;

/// The scaled cubic basis row at (x, y) = dx/h:
/// `[x, y, ½x², xy, ½y², x³/6, x²y/2, xy²/2, y³/6]`, whose coefficients are the Taylor
/// coefficients h·f_,α, h²·f_,αβ, h³·f_,αβγ (dimensionless).
fn basis(x: Real, y: Real) -> Vec9 {
    Vec9::from([
        x,
        y,
        0.5 * x * x,
        x * y,
        0.5 * y * y,
        x * x * x / 6.0,
        0.5 * x * x * y,
        0.5 * x * y * y,
        y * y * y / 6.0,
    ])
}

/// Cubic-jet weights for the material increments `dx` = x_j − x_i (one per stencil neighbour,
/// length units): rows C_j = `[c_0, c_1, c_00, c_01, c_11]` such that
///
/// `[∂_0 f, ∂_1 f, ∂_00 f, ∂_01 f, ∂_11 f](i) ≈ Σ_j C_j (f_j − f_i)`
///
/// (first derivatives in 1/length, second in 1/length²; index 0/1 = material coordinate x⁰/x¹;
/// rows in the order of `dx`). The weights are those of the weighted least-squares fit of
/// f_j − f_i by the cubic Taylor polynomial without constant term (9 unknowns: the five outputs
/// and the four third derivatives, which are discarded), with weights w_j = 1/|dx_j|² and the
/// basis scaled column-wise by powers of h, the RMS increment length, for conditioning. Exact for
/// every cubic f.
///
/// Returns `None` for fewer than 9 increments, a zero or non-finite h, or a scaled normal matrix
/// whose condition number exceeds [`MAX_CUBIC_CONDITION`] (too few directions, e.g. collinear or
/// conic samples); the caller grows the stencil.
#[must_use]
pub fn cubic_jet_weights(dx: &[Vec2]) -> Option<Vec<[Real; 5]>> {
    if dx.len() < 9 {
        return None;
    }
    let h = rms_length(dx);
    if !(h.is_finite() && h > 0.0) {
        return None;
    }
    let rows: Vec<(Vec9, Real)> = dx
        .iter()
        .map(|d| {
            let (x, y) = (d.x / h, d.y / h);
            (basis(x, y), 1.0 / (x * x + y * y))
        })
        .collect();
    let mut g = Mat9::zeros();
    for (p, w) in &rows {
        g += *p * p.transpose() * *w;
    }
    let eig = g.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > 0.0 && hi / lo <= MAX_CUBIC_CONDITION) {
        return None;
    }
    let chol = g.cholesky()?;
    // Undo the column scaling: coefficient k of the scaled fit is h^(order k) times the
    // derivative.
    let unscale = [
        1.0 / h,
        1.0 / h,
        1.0 / (h * h),
        1.0 / (h * h),
        1.0 / (h * h),
    ];
    Some(
        rows.iter()
            .map(|(p, w)| {
                let c = chol.solve(&(*p * *w));
                std::array::from_fn(|k| c[k] * unscale[k])
            })
            .collect(),
    )
}

/// Builds the cubic jet operator for every vertex: stencil = the [`CUBIC_FIRST_RINGS`]-ring,
/// grown one ring at a time up to [`CUBIC_MAX_RINGS`] while [`cubic_jet_weights`] refuses it;
/// congruent stencils share their weight tables as for the quadratic jet
/// ([`super::stencil::Operator`]). Same layout and meaning as
/// [`super::stencil::build_jet_operator`]'s result.
///
/// # Errors
/// The first vertex whose [`CUBIC_MAX_RINGS`]-ring fit is still refused, with its stencil size.
pub fn build_cubic_jet_operator(
    topo: &MeshTopology,
    chart: &impl ChartIncrements,
) -> Result<JetOperator, (VertexId, usize)> {
    build_operator(
        topo,
        chart,
        |_| CUBIC_FIRST_RINGS,
        CUBIC_MAX_RINGS,
        cubic_jet_weights,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Applies weights to samples of `f` at the increments (f(0) = 0 for these polynomials).
    fn apply(dx: &[Vec2], w: &[[Real; 5]], f: impl Fn(&Vec2) -> Real) -> [Real; 5] {
        let mut est = [0.0; 5];
        for (d, c) in dx.iter().zip(w) {
            for k in 0..5 {
                est[k] += c[k] * f(d);
            }
        }
        est
    }

    /// 30 scattered increments in a disc of radius 0.3 (an irregular three-ring's extent at
    /// h = 0.1), fixed seed.
    fn scattered() -> Vec<Vec2> {
        let mut rng = SplitMix64(7);
        (0..30)
            .map(|_| {
                let r = 0.3 * rng.unit().sqrt().max(0.1);
                let t = 2.0 * std::f64::consts::PI * rng.unit();
                Vec2::new(r * t.cos(), r * t.sin())
            })
            .collect()
    }

    #[test]
    fn cubic_jet_reproduces_cubics_exactly() {
        let dx = scattered();
        let w = cubic_jet_weights(&dx).unwrap();
        // f = 3x − 2y + ½·4x² + 1.5xy + ½·(−3)y² + 5x³ − 7x²y + 2xy² + 0.5y³:
        // derivatives at 0: (3, −2, 4, 1.5, −3); the cubic terms must not leak into them.
        let f = |d: &Vec2| {
            let (x, y) = (d.x, d.y);
            3.0 * x - 2.0 * y + 2.0 * x * x + 1.5 * x * y - 1.5 * y * y + 5.0 * x * x * x
                - 7.0 * x * x * y
                + 2.0 * x * y * y
                + 0.5 * y * y * y
        };
        let est = apply(&dx, &w, f);
        let exact = [3.0, -2.0, 4.0, 1.5, -3.0];
        for k in 0..5 {
            assert!(
                (est[k] - exact[k]).abs() < 1e-10,
                "row {k}: {} vs {}",
                est[k],
                exact[k]
            );
        }
        // A pure cubic has zero first and second derivatives at the origin, to round-off.
        let est = apply(&dx, &w, |d| d.x * d.y * d.y - 2.0 * d.y * d.y * d.y);
        assert!(est.iter().all(|e| e.abs() < 1e-11), "{est:?}");
    }

    /// The quadratic jet on the same samples leaks the cubic terms into the second derivatives
    /// at O(h): the defect the cubic fit removes.
    #[test]
    fn quadratic_jet_is_not_exact_on_cubics_but_cubic_is() {
        let dx = scattered();
        let f = |d: &Vec2| d.x * d.x * d.x;
        let quad = apply(&dx, &super::super::stencil::jet_weights(&dx).unwrap(), f);
        let cubic = apply(&dx, &cubic_jet_weights(&dx).unwrap(), f);
        assert!(quad[2].abs() > 1e-2, "quadratic ∂_00 of x³: {}", quad[2]);
        assert!(cubic[2].abs() < 1e-11, "cubic ∂_00 of x³: {}", cubic[2]);
    }

    #[test]
    fn cubic_jet_refuses_too_few_or_degenerate_samples() {
        let dx = scattered();
        assert!(cubic_jet_weights(&dx[..8]).is_none());
        // Points on one circle cannot separate x² + y² from a constant: singular.
        let circle: Vec<Vec2> = (0..12)
            .map(|k| {
                let t = k as Real * std::f64::consts::PI / 6.0;
                Vec2::new(t.cos(), t.sin())
            })
            .collect();
        assert!(cubic_jet_weights(&circle).is_none());
        let line: Vec<Vec2> = (1..20).map(|k| Vec2::new(k as Real, 0.0)).collect();
        assert!(cubic_jet_weights(&line).is_none());
    }
}
