//! Why a mesh is rejected: [`MeshError`], naming the offending face, edge or vertex.

use crate::ids::{FaceId, VertexId};
use crate::math::Real;

/// A mesh rejected by [`crate::mesh::MeshTopology::from_faces`] or [`crate::mesh::Mesh::try_new`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no vertices or no faces.
    ///
    /// # How to fix
    /// Give at least one triangle with three distinct vertices.
    #[error("empty mesh: {n_vertices} vertices and {n_faces} faces; give at least one triangle")]
    Empty {
        /// Number of vertices given.
        n_vertices: usize,
        /// Number of faces given.
        n_faces: usize,
    },
    /// A face refers to a vertex index outside `0..n_vertices`.
    ///
    /// # How to fix
    /// Indices are 0-based here (OBJ's 1-based indices are converted by the loader); remove the
    /// face or add the missing vertex.
    #[error("{face} refers to vertex index {index}, but the mesh has only {n_vertices} vertices (valid: 0..{n_vertices}); fix or remove the face")]
    IndexOutOfRange {
        /// The offending face.
        face: FaceId,
        /// The out-of-range index as given.
        index: i64,
        /// Number of vertices in the mesh.
        n_vertices: usize,
    },
    /// A face uses the same vertex twice, e.g. `(3, 3, 7)`.
    ///
    /// # How to fix
    /// A triangle needs three distinct corners; remove the collapsed face.
    #[error("{face} repeats a vertex: corners {corners:?}; a triangle needs three distinct vertices, remove it")]
    RepeatedIndex {
        /// The offending face.
        face: FaceId,
        /// Its corners.
        corners: [VertexId; 3],
    },
    /// Two faces have the same vertex set.
    ///
    /// # How to fix
    /// Delete one of the two copies.
    #[error("{face} duplicates {first} (same vertices {corners:?}); delete one copy")]
    DuplicateFace {
        /// The later copy.
        face: FaceId,
        /// The earlier face with the same vertices.
        first: FaceId,
        /// The shared corners.
        corners: [VertexId; 3],
    },
    /// An edge is shared by more than two faces.
    ///
    /// # How to fix
    /// Split the mesh along this edge or delete the extra face; cloth must be a 2-manifold.
    #[error("edge {edge:?} is shared by {} faces {faces:?}; a 2-manifold allows two: split the mesh along it or delete a face", faces.len())]
    NonManifoldEdge {
        /// The edge's two vertices (smaller id first).
        edge: [VertexId; 2],
        /// All faces on it.
        faces: Vec<FaceId>,
    },
    /// The faces around a vertex do not form a single fan (a bow-tie), so its one-ring is not a
    /// disc or half-disc.
    ///
    /// # How to fix
    /// Duplicate the vertex, one copy per fan, or remove faces so that one fan remains.
    #[error("{vertex} is non-manifold: its faces form {fans} separate fans (bow-tie); duplicate the vertex once per fan")]
    NonManifoldVertex {
        /// The offending vertex.
        vertex: VertexId,
        /// Number of separate face fans around it.
        fans: usize,
    },
    /// Two faces traverse a shared edge in the same direction, so their normals disagree.
    ///
    /// # How to fix
    /// Reverse the winding of one of the faces (and of its side of the component).
    #[error("inconsistent orientation: {first} and {second} both traverse edge {edge:?} in the same direction; reverse the winding of one of them")]
    InconsistentOrientation {
        /// The directed edge used twice.
        edge: [VertexId; 2],
        /// The first face using it.
        first: FaceId,
        /// The second face using it.
        second: FaceId,
    },
    /// A vertex is not used by any face: it would get zero mass.
    ///
    /// # How to fix
    /// Remove the vertex (and renumber) or add the faces that use it.
    #[error("{vertex} is not used by any face; remove it or add its faces")]
    UnreferencedVertex {
        /// The offending vertex.
        vertex: VertexId,
    },
    /// A vertex coordinate is NaN or infinite.
    ///
    /// # How to fix
    /// Give finite coordinates; values such as `1e400` overflow to infinity.
    #[error("{vertex} has a non-finite coordinate {value} (axis {axis}); give finite coordinates")]
    NonFiniteCoordinate {
        /// The offending vertex.
        vertex: VertexId,
        /// Axis 0, 1 or 2.
        axis: usize,
        /// The value found.
        value: Real,
    },
    /// A triangle has (near-)zero area: twice its area is below `1e-12 × (longest edge)²`.
    ///
    /// # How to fix
    /// Collapse or remove the sliver, or move its vertices apart.
    #[error("{face} is degenerate: area {area:.3e} with longest edge {longest_edge:.3e} (ratio 2A/l² = {ratio:.3e} < 1e-12); remove the sliver or move its vertices apart")]
    DegenerateTriangle {
        /// The offending face.
        face: FaceId,
        /// Its area.
        area: Real,
        /// Its longest edge length.
        longest_edge: Real,
        /// 2·area / longest_edge².
        ratio: Real,
    },
    /// The number of positions and the number of vertices implied by the topology differ.
    ///
    /// # How to fix
    /// Pass one position per vertex.
    #[error("{positions} positions given for a topology with {vertices} vertices; give one position per vertex")]
    PositionCount {
        /// Number of positions given.
        positions: usize,
        /// Number of vertices in the topology.
        vertices: usize,
    },
}
