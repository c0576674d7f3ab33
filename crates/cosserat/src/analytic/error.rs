//! Typed errors for surface parameters.

use crate::math::Real;

/// A surface parameter rejected by a `try_new` / `validate` of this module.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    /// A parameter is non-finite or outside its admissible range.
    ///
    /// # How to fix
    /// Give a finite value satisfying `requirement` (e.g. a radius R > 0, or a torus tube radius
    /// 0 < ρ < R0 so that R0 + ρ cos v > 0 and the torus does not self-intersect).
    #[error("{surface}: parameter `{parameter}` = {value} is invalid; it must be {requirement}")]
    InvalidParameter {
        /// The surface's name, e.g. `"torus"`.
        surface: &'static str,
        /// The parameter's field name, e.g. `"rho"`.
        parameter: &'static str,
        /// The value given.
        value: Real,
        /// What it must satisfy, in words.
        requirement: &'static str,
    },
}

/// `Ok` when `value` is finite and `ok`, else [`SurfaceError::InvalidParameter`] naming
/// `surface`, `parameter` and the `requirement` (in words).
pub(super) fn check(
    surface: &'static str,
    parameter: &'static str,
    value: Real,
    ok: bool,
    requirement: &'static str,
) -> Result<(), SurfaceError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(SurfaceError::InvalidParameter {
            surface,
            parameter,
            value,
            requirement,
        })
    }
}

/// [`check`] for a parameter that must only be finite (requirement `"finite"`).
pub(super) fn check_finite(
    surface: &'static str,
    parameter: &'static str,
    value: Real,
) -> Result<(), SurfaceError> {
    check(surface, parameter, value, true, "finite")
}

/// [`check`] for a length that must be finite and > 0, such as a radius (requirement
/// `"finite and > 0"`).
pub(super) fn check_positive(
    surface: &'static str,
    parameter: &'static str,
    value: Real,
) -> Result<(), SurfaceError> {
    check(surface, parameter, value, value > 0.0, "finite and > 0")
}
