//! Exact parametric surfaces r(u, v), used as references by the tests and by `cosserat validate`.
//!
//! Each surface is given in a stated parametrization over a stated (u, v) rectangle. A mesh of a
//! surface is made as the paper does it (§6.1): take a flat mesh of the (u, v) rectangle and move
//! each vertex onto the surface. (u, v) are then the convected coordinates of the mesh, and the
//! estimators' errors are measured in that parametrization.
//!
//! Orientation: a_3 = r_,0 × r_,1 / |r_,0 × r_,1| and b_αβ = a_3 · r_,αβ (spec D1), so a sphere
//! with outward normal has b_αβ = −a_αβ / R.
//!
//! # The surfaces (spec §6.1)
//!
//! | name | type | r(u, v) | default parameters | (u, v) domain | a_3 |
//! |---|---|---|---|---|---|
//! | `plane` | [`Plane`] | (u, v, 0) | — | [−1, 1]² | +e_z |
//! | `saddle` | [`Saddle`] | (u, v, c(u² − v²)) | c = 1 | [−1, 1]² | upward (+e_z side) |
//! | `paraboloid` | [`Paraboloid`] | (u, v, c(u² + v²)) | c = ½ | [−1, 1]² | upward |
//! | `cylinder` | [`Cylinder`] | (R cos(u/R), R sin(u/R), v) | R = 1 | [−1, 1]² | outward |
//! | `sphere` | [`SphereCap`] | R(cos v cos u, cos v sin u, sin v) | R = 1.5 | [−1, 1] × [−0.8, 0.8] | outward |
//! | `torus` | [`Torus`] | ((R0+ρ cos v) cos u, (R0+ρ cos v) sin u, ρ sin v) | R0 = 2, ρ = 0.75 | [−1, 1] × [−1.5, 1.5] | outward |
//! | `flat-then-parabola` | [`FlatThenParabola`] | (u, v, c·max(u − u0, 0)²) | c = ½, u0 = 0 | [−1, 1]² | upward |
//!
//! [`all_surfaces`] returns them in this order with their default parameters;
//! [`surface_by_name`] looks one up by its name. Graph surfaces z = h(u, v) implement
//! [`HeightField`] and get [`ParametricSurface`] through a blanket implementation.
//!
//! Every position, tangent and second derivative is a closed form; the only finite differences
//! in this module are [`ParametricSurface::curvature_derivative`] and
//! [`ParametricSurface::metric_derivative`], which difference the closed-form b_αβ and a_αβ.

/// Writes `Default` and `impl $ty { new, try_new }` for a surface with the `Real` parameters
/// `$field` (defaults `$default`): `new` takes them as given (unchecked; `$what` describes the
/// result in its doc), `try_new` is `new` followed by the surface's own `validate`.
macro_rules! surface_constructors {
    ($ty:ident, $what:literal, $($field:ident = $default:expr),+) => {
        impl Default for $ty {
            fn default() -> Self {
                Self { $($field: $default),+ }
            }
        }

        impl $ty {
            #[doc = concat!("The ", $what, ", unchecked (see [`Self::try_new`]).")]
            #[must_use]
            pub fn new($($field: Real),+) -> Self {
                Self { $($field),+ }
            }
            /// As [`Self::new`], rejecting the parameters that [`Self::validate`] rejects.
            ///
            /// # Errors
            /// [`SurfaceError::InvalidParameter`] naming the first bad parameter.
            pub fn try_new($($field: Real),+) -> Result<Self, SurfaceError> {
                let s = Self::new($($field),+);
                s.validate()?;
                Ok(s)
            }
        }
    };
}

mod cylinder;
mod error;
mod fd;
mod flat_then_parabola;
mod graph;
mod paraboloid;
mod plane;
mod saddle;
mod sphere;
mod torus;

pub use cylinder::Cylinder;
pub use error::SurfaceError;
pub use flat_then_parabola::FlatThenParabola;
pub use graph::HeightField;
pub use paraboloid::Paraboloid;
pub use plane::Plane;
pub use saddle::Saddle;
pub use sphere::SphereCap;
pub use torus::Torus;

use crate::math::{Contravariant2, Covariant2, Mat2, Mat3x2, Mixed2, Point3, Real, Vec2, Vec3};

/// Step of the 4th-order central differences in [`ParametricSurface::curvature_derivative`] and
/// [`ParametricSurface::metric_derivative`], in units of (u, v).
///
/// Chosen to balance truncation, (h⁴/30)·|∂⁵f| ≈ 3·10⁻¹⁴·|∂⁵f|, against round-off,
/// ≈ (18/12)·ε·|f|/h ≈ 3·10⁻¹³·|f| (ε = 2.2·10⁻¹⁶), for the O(1)-scaled surfaces here.
pub const DERIVATIVE_FD_STEP: Real = 1e-3;

/// The names of [`all_surfaces`], in the same order.
pub const SURFACE_NAMES: [&str; 7] = [
    "plane",
    "saddle",
    "paraboloid",
    "cylinder",
    "sphere",
    "torus",
    "flat-then-parabola",
];

/// Every surface of spec §6.1 with its default parameters, in the order of [`SURFACE_NAMES`]:
/// plane, saddle, paraboloid, cylinder, sphere, torus, flat-then-parabola.
#[must_use]
pub fn all_surfaces() -> Vec<Box<dyn ParametricSurface>> {
    SURFACE_NAMES
        .iter()
        .filter_map(|name| surface_by_name(name))
        .collect()
}

/// The surface called `name` (one of [`SURFACE_NAMES`], exact match) with its default
/// parameters, or `None` for an unknown name.
#[must_use]
pub fn surface_by_name(name: &str) -> Option<Box<dyn ParametricSurface>> {
    let s: Box<dyn ParametricSurface> = match name {
        "plane" => Box::new(Plane),
        "saddle" => Box::new(Saddle::default()),
        "paraboloid" => Box::new(Paraboloid::default()),
        "cylinder" => Box::new(Cylinder::default()),
        "sphere" => Box::new(SphereCap::default()),
        "torus" => Box::new(Torus::default()),
        "flat-then-parabola" => Box::new(FlatThenParabola::default()),
        _ => return None,
    };
    Some(s)
}

/// Principal curvatures and directions at a point (classical sign: eigenvalues of b^α_β).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Principal {
    /// The smaller principal curvature k_1 ≤ k_2.
    pub k1: Real,
    /// The larger principal curvature.
    pub k2: Real,
    /// Unit Cartesian direction of k_1 (tangent to the surface).
    pub d1: Vec3,
    /// Unit Cartesian direction of k_2.
    pub d2: Vec3,
}

/// An exact surface r(u, v) over a (u, v) rectangle, with its closed-form derivatives.
///
/// Implementors give the position and its first and second partial derivatives in closed form;
/// every other quantity (a_αβ, a^αβ, b_αβ, Γ, H, K, principal curvatures) follows exactly from
/// them through the provided methods, and each surface module cross-checks the classical closed
/// forms of the spec's §6.1 table in its tests.
pub trait ParametricSurface: Send + Sync {
    /// Short name used in tables and JSON (e.g. `"saddle"`).
    fn name(&self) -> &'static str;
    /// The (u, v) rectangle `(lo, hi)` over which the surface is meshed.
    fn domain(&self) -> (Vec2, Vec2);
    /// r(u, v).
    fn position(&self, uv: Vec2) -> Point3;
    /// The convected basis a_α = r_,α as the columns of a 3×2 matrix (column α = ∂r/∂x^α).
    fn tangents(&self, uv: Vec2) -> Mat3x2;
    /// Second derivatives `[r_,00, r_,01, r_,11]`.
    fn second_derivatives(&self, uv: Vec2) -> [Vec3; 3];
    /// True where the surface is not C² (e.g. the kink line of flat-then-parabola), so that error
    /// tables may exclude a band around it. `h` is the mesh spacing.
    fn near_singularity(&self, uv: Vec2, h: Real) -> bool {
        let _ = (uv, h);
        false
    }

    /// Unit normal a_3 = a_0 × a_1 / |a_0 × a_1| (paper eq 13).
    fn normal(&self, uv: Vec2) -> Vec3 {
        let t = self.tangents(uv);
        t.column(0).cross(&t.column(1)).normalize()
    }
    /// Metric a_αβ = a_α · a_β (paper eq 8).
    fn metric(&self, uv: Vec2) -> Covariant2 {
        let t = self.tangents(uv);
        Covariant2(t.transpose() * t)
    }
    /// Inverse metric a^αβ.
    fn inverse_metric(&self, uv: Vec2) -> Contravariant2 {
        let g = self.metric(uv).0;
        Contravariant2(
            g.try_inverse()
                .unwrap_or_else(|| Mat2::from_element(Real::NAN)),
        )
    }
    /// Curvature tensor b_αβ = a_3 · r_,αβ (paper eq 10; spec D1 sign).
    fn curvature(&self, uv: Vec2) -> Covariant2 {
        let n = self.normal(uv);
        let [ruu, ruv, rvv] = self.second_derivatives(uv);
        Covariant2::new(n.dot(&ruu), n.dot(&ruv), n.dot(&ruv), n.dot(&rvv))
    }
    /// Christoffel symbols of the second kind, `out[g][(a, b)] = Γ^g_ab = a^g · r_,ab`.
    fn christoffel_second(&self, uv: Vec2) -> [Mat2; 2] {
        let t = self.tangents(uv);
        let ginv = self.inverse_metric(uv).0;
        let [ruu, ruv, rvv] = self.second_derivatives(uv);
        let mut out = [Mat2::zeros(); 2];
        for (g, o) in out.iter_mut().enumerate() {
            // dual basis a^g = a^{gl} a_l
            let dual = t.column(0) * ginv[(g, 0)] + t.column(1) * ginv[(g, 1)];
            let (uu, uv_, vv) = (dual.dot(&ruu), dual.dot(&ruv), dual.dot(&rvv));
            *o = Mat2::new(uu, uv_, uv_, vv);
        }
        out
    }
    /// Christoffel symbols of the first kind, `out[g][(a, b)] = Γ_abg = a_g · r_,ab`.
    fn christoffel_first(&self, uv: Vec2) -> [Mat2; 2] {
        let t = self.tangents(uv);
        let [ruu, ruv, rvv] = self.second_derivatives(uv);
        let mut out = [Mat2::zeros(); 2];
        for (g, o) in out.iter_mut().enumerate() {
            let a = t.column(g);
            *o = Mat2::new(a.dot(&ruu), a.dot(&ruv), a.dot(&ruv), a.dot(&rvv));
        }
        out
    }
    /// Mean curvature H = ½ a^αβ b_αβ.
    fn mean_curvature(&self, uv: Vec2) -> Real {
        0.5 * self.curvature(uv).contract(&self.inverse_metric(uv))
    }
    /// Gaussian curvature K = det b / det a.
    fn gaussian_curvature(&self, uv: Vec2) -> Real {
        self.curvature(uv).0.determinant() / self.metric(uv).0.determinant()
    }
    /// The mixed curvature tensor (Weingarten map) b^α_β = a^αγ b_γβ; element `(α, β)` is
    /// b^α_β. Its trace is 2H and its determinant K. NaN where the metric is singular.
    fn curvature_mixed(&self, uv: Vec2) -> Mixed2 {
        Mixed2(self.inverse_metric(uv).0 * self.curvature(uv).0)
    }
    /// Principal curvatures k_1 ≤ k_2 and their unit Cartesian directions (spec §1, D1 sign).
    ///
    /// The k_i are the eigenvalues of b^α_β = a^αγ b_γβ, i.e. the generalized eigenvalues of
    /// (b_αβ, a_αβ); the direction of k_i is d_i = x_i^α a_α for the eigenvector x_i^α,
    /// normalized to |d_i| = 1. Computed by writing b in the orthonormal tangent frame
    /// {e_0 = a_0/|a_0|, e_1 = a_3 × e_0} (Cholesky a = L Lᵀ, C = L⁻¹ b L⁻ᵀ) and diagonalizing the
    /// symmetric 2×2 C in closed form, so d_1 · d_2 = 0 and d_1 × d_2 = +a_3 hold to round-off.
    /// With the D1 sign a sphere with outward normal has k_1 = k_2 = −1/R.
    ///
    /// At an umbilic (k_1 = k_2, e.g. the plane or a sphere) every tangent direction is
    /// principal; the pair returned is then d_2 = e_0, d_1 = −e_1. Callers must not rely on that
    /// choice: any orthonormal tangent pair is equally valid there.
    ///
    /// All fields are NaN where the metric is singular (a_0 ∥ a_1 or a_0 = 0).
    fn principal(&self, uv: Vec2) -> Principal {
        principal_from_forms(&self.tangents(uv), &self.metric(uv), &self.curvature(uv))
    }
    /// Partial derivatives of the curvature tensor, `out[g][(a, b)] = ∂b_ab/∂x^g` (index γ outer).
    ///
    /// These are **finite differences of the closed-form [`Self::curvature`]**: 4th-order central
    /// differences, f′ ≈ (f(x−2h) − 8f(x−h) + 8f(x+h) − f(x+2h))/(12h), with
    /// h = [`DERIVATIVE_FD_STEP`] = 10⁻³. Error ≈ (h⁴/30)|∂⁵b| + 1.5ε|b|/h, about 10⁻¹² absolute
    /// for the default surfaces (checked against closed forms in the tests). The stencil reaches
    /// 2h outside `domain()`, where every surface here is still defined. Meaningless within 2h of
    /// a curvature jump (flat-then-parabola's kink: see [`Self::near_singularity`]).
    fn curvature_derivative(&self, uv: Vec2) -> [Mat2; 2] {
        fd::central4(|p| self.curvature(p).0, uv, DERIVATIVE_FD_STEP)
    }
    /// Partial derivatives of the metric, `out[g][(a, b)] = ∂a_ab/∂x^g` (index γ outer).
    ///
    /// Finite differences of the closed-form [`Self::metric`], with the same stencil, step and
    /// accuracy (≈ 10⁻¹²) as [`Self::curvature_derivative`]. Exactly,
    /// ∂_γ a_αβ = Γ_αγβ + Γ_βγα with Γ_abg = a_g · r_,ab ([`Self::christoffel_first`]).
    fn metric_derivative(&self, uv: Vec2) -> [Mat2; 2] {
        fd::central4(|p| self.metric(p).0, uv, DERIVATIVE_FD_STEP)
    }
}

/// Principal curvatures and directions from a frame, its metric and its curvature tensor (the
/// body of [`ParametricSurface::principal`]). NaN fields where `metric` is not positive definite.
fn principal_from_forms(
    tangents: &Mat3x2,
    metric: &Covariant2,
    curvature: &Covariant2,
) -> Principal {
    let g = metric.0;
    let b = curvature.0;
    // Cholesky a = L Lᵀ: the columns of Q = T L⁻ᵀ are the Gram–Schmidt frame {e_0, e_1}.
    let l00 = g[(0, 0)].sqrt();
    let l10 = g[(0, 1)] / l00;
    let l11 = (g[(1, 1)] - l10 * l10).sqrt();
    let linv = Mat2::new(1.0 / l00, 0.0, -l10 / (l00 * l11), 1.0 / l11);
    let q = tangents * linv.transpose();
    // b in the orthonormal frame: C_ij = b(e_i, e_j), symmetric.
    let c = linv * b * linv.transpose();
    let (p, r, s) = (c[(0, 0)], c[(1, 1)], 0.5 * (c[(0, 1)] + c[(1, 0)]));
    let mean = 0.5 * (p + r);
    let half_gap = (0.5 * (p - r)).hypot(s);
    // C = R(θ) diag(k2, k1) R(θ)ᵀ with tan 2θ = 2s/(p − r); atan2(0, 0) = 0 at umbilics.
    let theta = 0.5 * (2.0 * s).atan2(p - r);
    let (sin, cos) = theta.sin_cos();
    let y2 = Vec2::new(cos, sin);
    let y1 = Vec2::new(sin, -cos); // y1 × y2 = +1, so d1 × d2 = +a_3
    let d1 = q * y1;
    let d2 = q * y2;
    Principal {
        k1: mean - half_gap,
        k2: mean + half_gap,
        d1: d1.normalize(),
        d2: d2.normalize(),
    }
}
