//! Typed element ids: `u32` newtypes so that a vertex index cannot be used as a face index.

use std::fmt;

/// Defines a `u32` id newtype `$name` for the element `$long` with `idx()`, `Debug` as
/// `{$short}{id}` (e.g. `v3`) and `Display` as `{$long} {id}` (e.g. `vertex 3`).
macro_rules! element_id {
    ($(#[$doc:meta])* $name:ident, $short:literal, $long:literal) => {
        $(#[$doc])*
        #[repr(transparent)]
        #[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
        pub struct $name(pub u32);

        impl $name {
            #[doc = concat!("The id as a `usize`, for indexing per-", $long, " arrays.")]
            #[must_use]
            #[inline]
            pub fn idx(self) -> usize {
                self.0 as usize
            }
        }

        impl fmt::Debug for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($short, "{}"), self.0)
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, concat!($long, " {}"), self.0)
            }
        }
    };
}

element_id!(
    /// Index of a vertex in a mesh (0-based).
    VertexId,
    "v",
    "vertex"
);

element_id!(
    /// Index of a triangle in a mesh (0-based, in input order).
    FaceId,
    "f",
    "face"
);
