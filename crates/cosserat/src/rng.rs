//! The crate's one pseudo-random generator: SplitMix64, for seeded, reproducible meshes and
//! test data.
//!
//! SplitMix64 is the generator of Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators" (OOPSLA 2014): a Weyl sequence (add the golden-ratio constant 0x9E37_79B9_7F4A_7C15)
//! passed through a 64-bit finalizer. It is written out here rather than taken from a crate
//! because it is ten lines and because the generated meshes must stay bit-exact across versions
//! of any dependency: the same seed gives the same mesh, on every platform, for good.

use crate::math::Real;

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, well-mixed 64-bit generator, enough for
/// reproducible jitter and shuffles. Not cryptographic.
///
/// The state is the last Weyl-sequence value; `SplitMix64(seed)` starts the stream at `seed`.
///
/// ```
/// use cosserat::rng::SplitMix64;
/// let mut a = SplitMix64(7);
/// let mut b = SplitMix64(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.unit();
/// assert!((0.0..1.0).contains(&x));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits: state s ← s + 0x9E37_79B9_7F4A_7C15, then the finalizer
    /// z ← (z ⊕ z≫30)·0xBF58_476D_1CE4_E5B9, z ← (z ⊕ z≫27)·0x94D0_49BB_1331_11EB, z ⊕ z≫31
    /// (wrapping arithmetic).
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) with 53 random bits: `(next_u64() ≫ 11) / 2⁵³` (dimensionless).
    pub fn unit(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }

    /// Uniform in [−1, 1): `2·unit() − 1` (dimensionless).
    pub fn symmetric(&mut self) -> Real {
        2.0 * self.unit() - 1.0
    }

    /// Uniform in `0..n` (`n > 0`), by multiply-shift: `(next_u64() · n) ≫ 64` in 128 bits.
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::SplitMix64;

    /// The reference stream for seed 0 (the first outputs of the published algorithm).
    #[test]
    fn matches_the_reference_stream() {
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn floats_and_ranges_stay_in_bounds() {
        let mut r = SplitMix64(42);
        for _ in 0..1000 {
            assert!((0.0..1.0).contains(&r.unit()));
            assert!((-1.0..1.0).contains(&r.symmetric()));
            assert!(r.below(7) < 7);
        }
    }
}
