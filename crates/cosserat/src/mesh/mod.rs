//! Triangle-mesh topology, validated at construction, plus quality measures and generators.
//!
//! [`MeshTopology`] holds connectivity only (faces, ordered one-rings, boundary loops,
//! components). [`Mesh`] adds positions and the geometric checks (finite coordinates,
//! non-degenerate triangles). Per-vertex neighbourhoods are stored in compressed (CSR) arrays.

pub mod build;
mod error;
pub mod quality;
mod topology;

pub use error::MeshError;
pub use topology::MeshTopology;

use crate::math::Point3;

/// Positions plus validated topology: what the geometry and simulation stages consume.
#[derive(Debug, Clone)]
pub struct Mesh {
    /// Vertex positions, indexed by [`crate::VertexId`].
    pub positions: Vec<Point3>,
    /// The validated connectivity.
    pub topology: MeshTopology,
}

impl Mesh {
    /// Validates topology ([`MeshTopology::from_faces`]) and geometry ([`check_positions`]).
    ///
    /// # Errors
    /// The first [`MeshError`] found: topology errors before geometry errors.
    pub fn try_new(positions: Vec<Point3>, faces: &[[u32; 3]]) -> Result<Self, MeshError> {
        let topology = MeshTopology::from_faces(positions.len(), faces)?;
        check_positions(&topology, &positions)?;
        Ok(Self {
            positions,
            topology,
        })
    }
}

/// Geometric validation of positions against a topology.
///
/// Rejects: a position count that differs from the vertex count
/// ([`MeshError::PositionCount`]); NaN or infinite coordinates
/// ([`MeshError::NonFiniteCoordinate`]); triangles with `2A < 1e-12 · l_max²`
/// ([`MeshError::DegenerateTriangle`]), which includes zero-length edges.
///
/// # Errors
/// The first offending element, in vertex then face order.
pub fn check_positions(topology: &MeshTopology, positions: &[Point3]) -> Result<(), MeshError> {
    topology::check_positions(topology, positions)
}
