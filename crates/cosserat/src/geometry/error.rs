//! Why a rest state is rejected: [`ReferenceError`], naming the offending vertex.

use crate::ids::VertexId;
use crate::math::Real;

/// A rest state rejected by [`crate::geometry::ReferenceGeometry::new`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    /// The material chart has a different number of entries than the mesh has vertices.
    ///
    /// # How to fix
    /// Give one material (u, v) coordinate per vertex, or use the tangent chart.
    #[error("material chart has {given} coordinates for {vertices} vertices; give one (u, v) per vertex or use per-vertex tangent charts")]
    ChartLength {
        /// Entries given.
        given: usize,
        /// Vertices in the mesh.
        vertices: usize,
    },
    /// A material coordinate is NaN or infinite.
    ///
    /// # How to fix
    /// Give finite (u, v) coordinates.
    #[error("{vertex} has a non-finite material coordinate; give finite (u, v)")]
    NonFiniteChart {
        /// The offending vertex.
        vertex: VertexId,
    },
    /// No well-conditioned least-squares fit exists at a vertex even with the grown stencil:
    /// its neighbours' material coordinates are (nearly) collinear or coincide.
    ///
    /// # How to fix
    /// Check the vertex's material (u, v) coordinates for duplicates, or refine the mesh
    /// around it; a component needs at least 6 vertices.
    #[error("{vertex}: the {what} fit is singular with {stencil} stencil points (material coordinates collinear or coincident); check its (u, v) or refine around it")]
    SingularFit {
        /// The offending vertex.
        vertex: VertexId,
        /// Which fit ("quadratic jet", "linear gradient", "reference edges", "tangent chart").
        what: &'static str,
        /// Number of stencil points tried last.
        stencil: usize,
    },
    /// The rest metric is not positive definite at a vertex (a folded or collapsed rest shape
    /// in the material chart).
    ///
    /// # How to fix
    /// Check that the material coordinates are not mirrored relative to the face winding and
    /// that the rest triangles around the vertex are not collapsed.
    #[error("{vertex}: rest metric determinant {det:.3e} is not positive; the rest shape is folded or collapsed there (check winding against the (u, v) chart)")]
    DegenerateRestMetric {
        /// The offending vertex.
        vertex: VertexId,
        /// det(A_αβ) found.
        det: Real,
    },
    /// A clamped boundary was asked of an estimator set that cannot hold a slope: only the
    /// dual-cell operator evaluates boundary pieces, which a clamp fixes at rest.
    ///
    /// # How to fix
    /// Use the default estimator options (the dual-cell operator), or drop the clamp and fix a
    /// second ring of vertices instead.
    #[error("clamped edges need the dual-cell operator, not the `{estimator}` estimators; use the default estimator options or drop `clamp`")]
    ClampUnsupported {
        /// The estimator set's label.
        estimator: &'static str,
    },
}
