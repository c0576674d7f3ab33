//! Lane types for the per-vertex kernels: one scalar (`f64`), four vertices in a portable
//! array ([`P4`]) and four vertices in a 256-bit AVX register ([`A4`], x86-64 only).
//!
//! The kernels of `geometry::jet`, `constitutive::law` and `forces::variational::kernel` are written once, generic over [`Simd`], and use only the
//! IEEE operations `+ − × ÷ √` (never a fused multiply-add), so every lane of a four-vertex
//! batch is **bitwise equal** to the scalar kernel on the same inputs: batching vertices changes
//! speed, not results.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value of one or more independent lanes with the IEEE operations lane by lane.
pub(crate) trait Simd:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lane-wise square root.
    fn sqrt(self) -> Self;
    /// `x` where `det` is finite and positive, NaN elsewhere (lane-wise): the inverse metric of
    /// a degenerate vertex (see [`crate::geometry::Metric::from_lower_or_nan`]).
    fn nan_unless_positive(det: Self, x: Self) -> Self;
    /// Lane `l` (0 for a scalar, < 4 for a batch).
    #[cfg(test)]
    fn lane(self, l: usize) -> f64;
}

impl Simd for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn nan_unless_positive(det: Self, x: Self) -> Self {
        if det.is_finite() && det > 0.0 {
            x
        } else {
            f64::NAN
        }
    }
    #[cfg(test)]
    fn lane(self, _l: usize) -> f64 {
        self
    }
}

/// Four lanes in a plain array (the portable path; LLVM maps it to SSE2 pairs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct P4(pub [f64; 4]);

/// Implements the binary operators `$tr::$f` (each with its `$op`) for the lane type `$ty` as
/// `$lanewise!(self, other, $op)`, `#[inline(always)]`.
macro_rules! lane_ops {
    ($ty:ident, $lanewise:ident; $($tr:ident $f:ident $op:tt),+ $(,)?) => {
        $(
            impl $tr for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $f(self, o: $ty) -> $ty {
                    $lanewise!(self, o, $op)
                }
            }
        )+
    };
}

/// `a $op b` lane by lane on [`P4`].
macro_rules! p4_lanewise {
    ($a:expr, $b:expr, $op:tt) => {
        P4(std::array::from_fn(|l| $a.0[l] $op $b.0[l]))
    };
}
lane_ops!(P4, p4_lanewise; Add add +, Sub sub -, Mul mul *, Div div /);

impl Neg for P4 {
    type Output = P4;
    #[inline(always)]
    fn neg(self) -> P4 {
        P4(self.0.map(|x| -x))
    }
}

impl Simd for P4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        P4([x; 4])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        P4(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn nan_unless_positive(det: Self, x: Self) -> Self {
        P4(std::array::from_fn(|l| {
            f64::nan_unless_positive(det.0[l], x.0[l])
        }))
    }
    #[cfg(test)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
}

/// A four-lane [`Simd`] type built from and read back as four scalars (one per vertex of a
/// batch).
pub(crate) trait Batch4: Simd {
    /// The lanes `x[0..4]`.
    fn from_lanes(x: [f64; 4]) -> Self;
    /// The four lanes.
    fn to_lanes(self) -> [f64; 4];
    /// `self × b + c`, fused (one rounding) where the lane type has FMA (AVX), else a product
    /// and a sum. Not used by the kernels of `geometry::jet`, `constitutive::law` and `forces::variational::kernel` (which stay bitwise equal to the
    /// scalar ones); used by the force scatter.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `self` with lane 3 replaced by `x`.
    fn with_lane3(self, x: f64) -> Self;
    /// The 4×4 transpose: lane l of output c is lane c of row l.
    fn transpose4(rows: [[f64; 4]; 4]) -> [Self; 4];
}

impl Batch4 for P4 {
    #[inline(always)]
    fn from_lanes(x: [f64; 4]) -> Self {
        P4(x)
    }
    #[inline(always)]
    fn to_lanes(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn with_lane3(self, x: f64) -> Self {
        let mut v = self.0;
        v[3] = x;
        P4(v)
    }
    #[inline(always)]
    fn transpose4(r: [[f64; 4]; 4]) -> [Self; 4] {
        [0, 1, 2, 3].map(|c| P4([r[0][c], r[1][c], r[2][c], r[3][c]]))
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::A4;

#[cfg(target_arch = "x86_64")]
mod avx {
    use super::Simd;
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_and_pd, _mm256_blend_pd, _mm256_blendv_pd, _mm256_cmp_pd,
        _mm256_div_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute2f128_pd,
        _mm256_set1_pd, _mm256_sqrt_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_unpackhi_pd,
        _mm256_unpacklo_pd, _mm256_xor_pd, _CMP_GT_OQ, _CMP_LT_OQ,
    };
    use std::ops::{Add, Div, Mul, Neg, Sub};

    /// Four lanes in a 256-bit AVX register. Only constructed inside functions compiled with
    /// AVX enabled (after run-time detection, see `parallel::has_avx`): its operations are
    /// `#[inline(always)]` wrappers of the AVX intrinsics and are inlined into those callers.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct A4(pub __m256d);

    impl A4 {
        /// The four lanes of `x`.
        #[inline(always)]
        pub(crate) fn load(x: &[f64; 4]) -> Self {
            // SAFETY: `x` holds four f64; A4 values exist only where AVX was detected.
            A4(unsafe { _mm256_loadu_pd(x.as_ptr()) })
        }
        /// The four lanes as an array.
        #[inline(always)]
        pub(crate) fn to_array(self) -> [f64; 4] {
            let mut out = [0.0; 4];
            // SAFETY: as in `load`.
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
            out
        }
    }

    /// The AVX intrinsic `$intr` applied to the registers of `a` and `b`.
    macro_rules! a4_lanewise {
        ($a:expr, $b:expr, $intr:tt) => {
            // SAFETY: A4 values exist only where AVX was detected.
            A4(unsafe { $intr($a.0, $b.0) })
        };
    }
    lane_ops!(A4, a4_lanewise;
        Add add _mm256_add_pd,
        Sub sub _mm256_sub_pd,
        Mul mul _mm256_mul_pd,
        Div div _mm256_div_pd,
    );

    impl Neg for A4 {
        type Output = A4;
        #[inline(always)]
        fn neg(self) -> A4 {
            // SAFETY: as above. Flipping the sign bit is IEEE negation.
            A4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    impl super::Batch4 for A4 {
        #[inline(always)]
        fn from_lanes(x: [f64; 4]) -> Self {
            A4::load(&x)
        }
        #[inline(always)]
        fn to_lanes(self) -> [f64; 4] {
            self.to_array()
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            // SAFETY: A4 values exist only where AVX and FMA were detected.
            A4(unsafe { _mm256_fmadd_pd(self.0, b.0, c.0) })
        }
        #[inline(always)]
        fn transpose4(r: [[f64; 4]; 4]) -> [Self; 4] {
            // SAFETY: as above.
            unsafe {
                let [a, b, c, d] = [
                    _mm256_loadu_pd(r[0].as_ptr()),
                    _mm256_loadu_pd(r[1].as_ptr()),
                    _mm256_loadu_pd(r[2].as_ptr()),
                    _mm256_loadu_pd(r[3].as_ptr()),
                ];
                // (a0 b0 a2 b2), (a1 b1 a3 b3), (c0 d0 c2 d2), (c1 d1 c3 d3)
                let (ab0, ab1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
                let (cd0, cd1) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
                [
                    A4(_mm256_permute2f128_pd::<0x20>(ab0, cd0)),
                    A4(_mm256_permute2f128_pd::<0x20>(ab1, cd1)),
                    A4(_mm256_permute2f128_pd::<0x31>(ab0, cd0)),
                    A4(_mm256_permute2f128_pd::<0x31>(ab1, cd1)),
                ]
            }
        }
        #[inline(always)]
        fn with_lane3(self, x: f64) -> Self {
            // SAFETY: as above.
            A4(unsafe { _mm256_blend_pd::<0b1000>(self.0, _mm256_set1_pd(x)) })
        }
    }

    impl Simd for A4 {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            // SAFETY: as above.
            A4(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            // SAFETY: as above.
            A4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn nan_unless_positive(det: Self, x: Self) -> Self {
            // SAFETY: as above. det > 0 (ordered: false for NaN) and det < ∞.
            unsafe {
                let ok = _mm256_and_pd(
                    _mm256_cmp_pd::<_CMP_GT_OQ>(det.0, _mm256_set1_pd(0.0)),
                    _mm256_cmp_pd::<_CMP_LT_OQ>(det.0, _mm256_set1_pd(f64::INFINITY)),
                );
                A4(_mm256_blendv_pd(_mm256_set1_pd(f64::NAN), x.0, ok))
            }
        }
        #[cfg(test)]
        fn lane(self, l: usize) -> f64 {
            self.to_array()[l]
        }
    }
}
