//! Shared helpers for the CLI's integration tests: the loader and writer modules compiled into
//! the test binary (the CLI crate has no library target), a byte builder for binary PLY
//! fixtures, a fixed-seed PRNG and the built-in scene names.
#![allow(dead_code)]

#[path = "../../src/input/mod.rs"]
pub mod input;

// `meshio` refers to `super::atomic`, so both sit side by side here as in `src/output/`.
#[path = "../../src/output/atomic.rs"]
pub mod atomic;
#[path = "../../src/output/meshio.rs"]
pub mod meshio;

use cosserat::rng::SplitMix64;
use input::LoadError;

/// Little- or big-endian byte builder for binary PLY bodies.
pub struct Bytes {
    pub buf: Vec<u8>,
    pub be: bool,
}

impl Bytes {
    pub fn new(header: &str, be: bool) -> Self {
        Self {
            buf: header.as_bytes().to_vec(),
            be,
        }
    }
    /// Appends `x` in the builder's byte order.
    pub fn put<T: Endian>(mut self, x: T) -> Self {
        x.append(&mut self.buf, self.be);
        self
    }
    pub fn raw(mut self, b: &[u8]) -> Self {
        self.buf.extend_from_slice(b);
        self
    }
    pub fn done(self) -> Vec<u8> {
        self.buf
    }
}

/// A number that [`Bytes`] can append in either byte order.
pub trait Endian: Copy {
    /// Appends the little-endian (`be == false`) or big-endian bytes of `self` to `buf`.
    fn append(self, buf: &mut Vec<u8>, be: bool);
}

/// Implements [`Endian`] for each number type and gives [`Bytes`] a method of the type's name
/// (`.f64(x)`, `.i32(x)`, …) that appends one.
macro_rules! endian {
    ($($t:ident),*) => {$(
        impl Endian for $t {
            fn append(self, buf: &mut Vec<u8>, be: bool) {
                let b = if be { self.to_be_bytes() } else { self.to_le_bytes() };
                buf.extend_from_slice(&b);
            }
        }
        impl Bytes {
            pub fn $t(self, x: $t) -> Self {
                self.put(x)
            }
        }
    )*};
}
endian!(f64, f32, i32, u32, i16, u16, u8);

#[path = "names.rs"]
pub mod names;

/// The library's SplitMix64 stream ([`cosserat::rng::SplitMix64`]) for reproducible
/// mutation cases, with [`Rng::below`] by remainder (the reduction the seeded cases were
/// written with; the library's `below` multiply-shifts instead).
pub struct Rng(pub SplitMix64);

impl Rng {
    /// The next 64 bits of the stream.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform in `0..n` (`n > 0`): `next_u64() % n`.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// The variant name of a [`LoadError`]; exhaustive, so a new variant must be named here.
pub fn variant(e: &LoadError) -> &'static str {
    match e {
        LoadError::Io { .. } => "Io",
        LoadError::TooLarge { .. } => "TooLarge",
        LoadError::UnknownExtension { .. } => "UnknownExtension",
        LoadError::Empty { .. } => "Empty",
        LoadError::InvalidUtf8 { .. } => "InvalidUtf8",
        LoadError::LineTooLong { .. } => "LineTooLong",
        LoadError::Syntax { .. } => "Syntax",
        LoadError::NonFinite { .. } => "NonFinite",
        LoadError::Underflow { .. } => "Underflow",
        LoadError::NonTriangle { .. } => "NonTriangle",
        LoadError::IndexOutOfRange { .. } => "IndexOutOfRange",
        LoadError::Unsupported { .. } => "Unsupported",
        LoadError::BadMagic { .. } => "BadMagic",
        LoadError::UnknownFormat { .. } => "UnknownFormat",
        LoadError::MissingEndHeader { .. } => "MissingEndHeader",
        LoadError::MissingProperty { .. } => "MissingProperty",
        LoadError::CountTooLarge { .. } => "CountTooLarge",
        LoadError::CountExceedsData { .. } => "CountExceedsData",
        LoadError::Truncated { .. } => "Truncated",
        LoadError::BadListLength { .. } => "BadListLength",
        LoadError::TrailingData { .. } => "TrailingData",
        LoadError::OutOfMemory { .. } => "OutOfMemory",
        LoadError::Mesh { .. } => "Mesh",
    }
}

/// The standard binary PLY header: `n_v` double x y z vertices, `n_f` faces with a
/// `uchar int` index list.
pub fn bin_header(be: bool, n_v: u64, n_f: u64) -> String {
    format!(
        "ply\nformat {} 1.0\nelement vertex {n_v}\nproperty double x\nproperty double y\nproperty double z\nelement face {n_f}\nproperty list uchar int vertex_indices\nend_header\n",
        if be { "binary_big_endian" } else { "binary_little_endian" }
    )
}

/// A valid binary PLY triangle: vertices (0,0,0), (1,0,0), (0,1,0), face (0 1 2).
pub fn bin_triangle(be: bool) -> Vec<u8> {
    let mut b = Bytes::new(&bin_header(be, 3, 1), be);
    for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for x in p {
            b = b.f64(x);
        }
    }
    b.u8(3).i32(0).i32(1).i32(2).done()
}
