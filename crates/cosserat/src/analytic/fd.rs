//! Finite differences of closed-form tensor fields, for [`super::ParametricSurface`]'s
//! derivative methods.

use crate::math::{Mat2, Real, Vec2};

/// 4th-order central differences of a 2×2-matrix field: `out[g] ≈ ∂f/∂x^g` at `uv`,
/// f′ ≈ (f(x − 2h) − 8 f(x − h) + 8 f(x + h) − f(x + 2h)) / (12 h). Truncation error
/// (h⁴/30)·|∂⁵f|, round-off about (18/12)·ε·|f|/h.
pub(super) fn central4(f: impl Fn(Vec2) -> Mat2, uv: Vec2, h: Real) -> [Mat2; 2] {
    let mut out = [Mat2::zeros(); 2];
    for (g, o) in out.iter_mut().enumerate() {
        let mut e = Vec2::zeros();
        e[g] = h;
        *o = (f(uv - 2.0 * e) - 8.0 * f(uv - e) + 8.0 * f(uv + e) - f(uv + 2.0 * e)) / (12.0 * h);
    }
    out
}
