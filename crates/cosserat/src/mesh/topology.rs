//! Connectivity: construction with validation, ordered one-rings, boundary loops, components.

use crate::error::MeshError;
use crate::ids::{FaceId, VertexId};
use crate::math::Point3;

/// Validated, immutable connectivity of a consistently oriented 2-manifold triangle mesh
/// (with or without boundary, any number of components, any vertex valence).
#[derive(Debug, Clone)]
pub struct MeshTopology {
    n_vertices: usize,
    faces: Vec<[VertexId; 3]>,
}

impl MeshTopology {
    /// Builds and validates the connectivity of `faces` over `n_vertices` vertices.
    ///
    /// Faces are 0-based index triples; counter-clockwise winding (seen from the side the
    /// normal points to) defines the orientation. Checks, each with its own [`MeshError`]
    /// variant naming the element: empty mesh, out-of-range index, repeated index within a
    /// face, duplicate face, non-manifold edge (> 2 faces), inconsistent orientation (a
    /// directed edge used twice), non-manifold (bow-tie) vertex, unreferenced vertex.
    ///
    /// # Errors
    /// The first violation found.
    pub fn from_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, MeshError> {
        let _ = (n_vertices, faces);
        todo!("mesh topology")
    }

    /// Number of vertices.
    #[must_use]
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of faces.
    #[must_use]
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// The faces, as given (0-based corners, counter-clockwise).
    #[must_use]
    pub fn faces(&self) -> &[[VertexId; 3]] {
        &self.faces
    }

    /// Number of undirected edges.
    #[must_use]
    pub fn n_edges(&self) -> usize {
        todo!()
    }

    /// The one-ring of `v`: its neighbours in counter-clockwise order about the normal.
    ///
    /// Consecutive entries `(ring[k], ring[k+1])` form a face with `v`, i.e. face
    /// `(v, ring[k], ring[k+1])` up to rotation; for an interior vertex this wraps around
    /// (`ring[len-1], ring[0]`). For a boundary vertex the ring starts at the neighbour across
    /// the boundary edge that leaves `v` and ends at the neighbour across the boundary edge that
    /// enters `v`, so it has `faces + 1` entries.
    #[must_use]
    pub fn one_ring(&self, v: VertexId) -> &[VertexId] {
        let _ = v;
        todo!()
    }

    /// The faces around `v`, in the order of [`Self::one_ring`]: entry k is the face with
    /// corners `v, ring[k], ring[k+1]`.
    #[must_use]
    pub fn vertex_faces(&self, v: VertexId) -> &[FaceId] {
        let _ = v;
        todo!()
    }

    /// Number of neighbours of `v`.
    #[must_use]
    pub fn valence(&self, v: VertexId) -> usize {
        self.one_ring(v).len()
    }

    /// True when `v` lies on a boundary loop.
    #[must_use]
    pub fn is_boundary(&self, v: VertexId) -> bool {
        let _ = v;
        todo!()
    }

    /// The boundary loops, each a closed cycle of vertices (first vertex not repeated) ordered so
    /// that the surface lies to the left when walking along the loop with the normal up.
    #[must_use]
    pub fn boundary_loops(&self) -> &[Vec<VertexId>] {
        todo!()
    }

    /// Component index of every vertex (0-based, numbered in order of the lowest vertex id).
    #[must_use]
    pub fn vertex_components(&self) -> &[u32] {
        todo!()
    }

    /// Number of connected components.
    #[must_use]
    pub fn n_components(&self) -> usize {
        todo!()
    }

    /// Euler characteristic χ = V − E + F (2 for a sphere, 0 for a torus, 1 for a disc).
    #[must_use]
    pub fn euler_characteristic(&self) -> i64 {
        self.n_vertices as i64 - self.n_edges() as i64 + self.n_faces() as i64
    }

    /// All vertices within `k` edges of `v`, excluding `v` itself, deterministic order: the
    /// one-ring in [`Self::one_ring`] order, then each further ring in order of discovery.
    #[must_use]
    pub fn k_ring(&self, v: VertexId, k: usize) -> Vec<VertexId> {
        let _ = (v, k);
        todo!()
    }

    /// Graph distance (in edges) of every vertex from the nearest boundary vertex; 0 on the
    /// boundary, `u32::MAX` for vertices of closed components.
    #[must_use]
    pub fn boundary_distance(&self) -> Vec<u32> {
        todo!()
    }
}

pub(super) fn check_positions(
    topology: &MeshTopology,
    positions: &[Point3],
) -> Result<(), MeshError> {
    let _ = (topology, positions);
    todo!()
}
