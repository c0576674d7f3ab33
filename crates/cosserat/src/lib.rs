//! # cosserat — cloth and thin elastic sheets as discrete Cosserat surfaces
//!
//! The model is the elastic Cosserat surface of Green, Naghdi and Wainwright with the director
//! constrained to the unit normal, discretized per vertex on triangle meshes of any valence, after
//! the method of the paper in `shared/paper/` (its Fig. 1 data flow):
//!
//! 1. [`mesh`]: validated topology (one-rings, boundary loops, components).
//! 2. [`analytic`]: exact parametric surfaces, used as references by tests and `cosserat validate`.
//! 3. [`geometry`]: per-vertex convected basis a_α, normal a_3, metric a_αβ, Christoffel symbols
//!    Γ^γ_αβ and curvature b_αβ, by the paper's estimators or by quadratic "jet" fits (default).
//!
//! Index conventions: Greek indices are 0-based in code (α, β ∈ {0, 1}); the paper's a_1, a_2 are
//! columns 0 and 1 of [`geometry::Frame::tangents`], and the normal a_3 is index 2.
#![warn(missing_docs)]
// `!(x > t)` is deliberate throughout: it is true for NaN, so non-finite values are rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops over tensor components read like the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analytic;
pub mod constitutive;
pub mod contact;
pub mod diagnostics;
pub mod error;
pub mod experiments;
pub mod forces;
pub mod geometry;
pub mod ids;
pub mod linalg;
pub mod material;
pub mod math;
pub mod mesh;
mod parallel;
pub mod rng;
pub mod sim;
mod simd;
pub mod validation;

pub use error::{MaterialError, MeshError, ReferenceError, SimError};
pub use ids::{FaceId, VertexId};
pub use math::{Contravariant2, Covariant2, Mat2, Mixed2, Point3, Real, Vec2, Vec3};
pub use mesh::{Mesh, MeshTopology};
pub use parallel::set_portable_lanes;
