//! Every error type of the library in one place, for users: each lives with the code that
//! raises it (mesh, geometry, material, forces, sim) and is re-exported here. No module of the
//! library imports this one (it sits above all of them).

pub use crate::analytic::SurfaceError;
pub use crate::contact::ColliderError;
pub use crate::diagnostics::ThreadPoolError;
pub use crate::experiments::drape::DrapeError;
pub use crate::forces::ForceSetupError;
pub use crate::geometry::ReferenceError;
pub use crate::material::{MaterialError, Parameter};
pub use crate::mesh::MeshError;
pub use crate::sim::{CheckpointError, SimError, Subject};
pub use crate::validation::ValidationError;
