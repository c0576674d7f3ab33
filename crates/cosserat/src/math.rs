//! Scalar and linear-algebra aliases, and the index-placement newtypes for surface tensors.
//!
//! Surface tensors are 2×2 arrays of components in the convected basis {a_0, a_1} of one vertex.
//! Their index placement is part of the type: [`Covariant2`] (T_αβ), [`Contravariant2`] (T^αβ)
//! and [`Mixed2`] (T^α_β). Raising and lowering goes through [`crate::geometry::Metric`], so a
//! mixed-variance contraction has to be written on purpose.

use std::ops::{Add, Mul, Sub};

/// The scalar type: all numerics are `f64`.
pub type Real = f64;
/// A 2-vector of surface components or material coordinates (x^0, x^1).
pub type Vec2 = nalgebra::Vector2<Real>;
/// A Cartesian 3-vector.
pub type Vec3 = nalgebra::Vector3<Real>;
/// A Cartesian point.
pub type Point3 = nalgebra::Point3<Real>;
/// A 2×2 matrix of surface-tensor components.
pub type Mat2 = nalgebra::Matrix2<Real>;
/// A 3×3 Cartesian matrix.
pub type Mat3 = nalgebra::Matrix3<Real>;
/// A 3×2 matrix; as a frame its columns are the tangents a_0, a_1.
pub type Mat3x2 = nalgebra::Matrix3x2<Real>;

macro_rules! tensor2 {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[repr(transparent)]
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        pub struct $name(pub Mat2);

        impl $name {
            /// The zero tensor.
            #[must_use]
            pub fn zeros() -> Self {
                Self(Mat2::zeros())
            }
            /// Builds the tensor from its components `[[t00, t01], [t10, t11]]` (row = first index).
            #[must_use]
            pub fn new(t00: Real, t01: Real, t10: Real, t11: Real) -> Self {
                Self(Mat2::new(t00, t01, t10, t11))
            }
            /// Largest absolute component difference to `other` (max norm), used by error tables.
            #[must_use]
            pub fn max_abs_diff(&self, other: &Self) -> Real {
                (self.0 - other.0).amax()
            }
            /// The symmetric part ½(T + Tᵀ).
            #[must_use]
            pub fn sym(&self) -> Self {
                Self(0.5 * (self.0 + self.0.transpose()))
            }
        }
        impl Add for $name {
            type Output = Self;
            fn add(self, o: Self) -> Self {
                Self(self.0 + o.0)
            }
        }
        impl Sub for $name {
            type Output = Self;
            fn sub(self, o: Self) -> Self {
                Self(self.0 - o.0)
            }
        }
        impl Mul<$name> for Real {
            type Output = $name;
            fn mul(self, o: $name) -> $name {
                $name(self * o.0)
            }
        }
    };
}

tensor2!(
    /// T_αβ: both indices down (covariant), components in the convected basis {a_0, a_1}.
    ///
    /// Element `(α, β)` of the inner matrix is T_αβ. Examples: the metric a_αβ, the curvature
    /// b_αβ, the strains ε_αβ and κ_αβ.
    Covariant2
);
tensor2!(
    /// T^αβ: both indices up (contravariant), components in the dual basis {a^0, a^1}.
    ///
    /// Element `(α, β)` of the inner matrix is T^αβ. Examples: the inverse metric a^αβ, the stress
    /// resultants N′^αβ, N^αβ and M^αβ.
    Contravariant2
);
tensor2!(
    /// T^α_β: first index up, second down. Element `(α, β)` is T^α_β. Its eigenvalues are
    /// basis-independent: the principal curvatures are the eigenvalues of b^α_β.
    Mixed2
);

impl Covariant2 {
    /// Full contraction T_αβ S^αβ with a contravariant tensor (a scalar invariant).
    #[must_use]
    pub fn contract(&self, s: &Contravariant2) -> Real {
        self.0.component_mul(&s.0).sum()
    }
}

impl Mixed2 {
    /// The trace T^α_α, an invariant.
    #[must_use]
    pub fn trace(&self) -> Real {
        self.0.trace()
    }
    /// The determinant det(T^α_β), an invariant.
    #[must_use]
    pub fn determinant(&self) -> Real {
        self.0.determinant()
    }
}
