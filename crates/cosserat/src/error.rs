//! Typed errors raised at the library's edges. Every variant names the offending element and its
//! doc says how to fix the input.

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
}

/// A material rejected by [`crate::material::CosseratMaterial::try_new`], its `with_*` builders,
/// [`crate::material::CosseratMaterial::validate`] or the engineering-constant constructors.
///
/// `parameter` names the offending constant with its symbol, e.g. `"stretch ζ"`, `"density μ"`,
/// `"tensile stiffness Eh"`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    /// A constant is NaN or infinite.
    ///
    /// # How to fix
    /// Give a finite value; note that text such as `"inf"`, `"nan"` or `"1e400"` parses to a
    /// non-finite `f64` without error.
    #[error("material {parameter} = {value} is not finite; give a finite value")]
    NonFinite {
        /// The constant, with its symbol.
        parameter: &'static str,
        /// The value given.
        value: Real,
    },
    /// A constant that must be strictly positive is zero or negative: the stretch modulus ζ
    /// (no membrane stiffness leaves the effective thickness and the stable time step undefined),
    /// the density μ (the acceleration is force / μ), or the tensile stiffness Eh.
    ///
    /// # How to fix
    /// Give a value `> 0`; typical cloth has ζ ~ 10–1000 N/m and μ ~ 0.05–0.5 kg/m².
    #[error("material {parameter} = {value:e} must be > 0; give a positive value")]
    NotPositive {
        /// The constant, with its symbol.
        parameter: &'static str,
        /// The value given.
        value: Real,
    },
    /// A constant that must be non-negative is negative: the bending modulus ξ, the damping ϱ,
    /// or the bending stiffness D.
    ///
    /// # How to fix
    /// Give a value `>= 0` (0 switches the term off).
    #[error("material {parameter} = {value:e} must be >= 0; give a non-negative value (0 switches it off)")]
    Negative {
        /// The constant, with its symbol.
        parameter: &'static str,
        /// The value given.
        value: Real,
    },
    /// The coupling φ is too large: with `φ² ≥ ζ ξ` the stored energy
    /// W = ½ζ C(ε,ε) + ½ξ C(κ,κ) + φ C(ε,κ) is not positive definite (a strain pair with
    /// `κ = −(φ/ξ) ε` has W ≤ 0), so the sheet can gain energy by deforming.
    ///
    /// # How to fix
    /// Keep `|φ| < √(ζ ξ)` (`bound`), e.g. reduce |φ| or raise ζ or ξ. With ξ = 0 only φ = 0 is
    /// allowed. Use φ = 0 for every classical plate comparison.
    #[error("material coupling φ = {coupling:e} makes the energy indefinite: need |φ| < √(ζ ξ) = {bound:e} (ζ = {stretch:e}, ξ = {bend:e}), or φ = 0; reduce |φ| or raise ζ or ξ")]
    IndefiniteCoupling {
        /// The coupling φ given.
        coupling: Real,
        /// The stretch modulus ζ.
        stretch: Real,
        /// The bending modulus ξ.
        bend: Real,
        /// The bound √(ζ ξ) that |φ| must stay below.
        bound: Real,
    },
    /// A Poisson ratio other than 1/3 was asked for. The paper's isotropic tensor (eq 19) has
    /// equal Lamé-like constants, which fixes ν = 1/3 for both stretching and bending.
    ///
    /// # How to fix
    /// Use ν = 1/3 (or [`crate::material::CosseratMaterial::from_engineering`], which assumes
    /// it); a free ν needs the two-constant tensors of spec §2.4, not implemented here.
    #[error("Poisson ratio ν = {poisson} is not supported: this model fixes ν = 1/3 (paper eq 19, λ = μ); use ν = 1/3")]
    UnsupportedPoisson {
        /// The Poisson ratio given.
        poisson: Real,
    },
}

/// A simulation that cannot be set up or cannot go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The mesh was rejected.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The rest state was rejected.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The material was rejected.
    #[error(transparent)]
    Material(#[from] MaterialError),
    /// The force scheme does not fit the estimators.
    #[error(transparent)]
    ForceSetup(#[from] crate::forces::ForceSetupError),
    /// The time step is not a positive finite number.
    ///
    /// # How to fix
    /// Give dt > 0.
    #[error("time step dt = {dt} must be positive and finite")]
    InvalidTimeStep {
        /// The value given.
        dt: Real,
    },
    /// The time step is above the estimated explicit stability limit.
    ///
    /// # How to fix
    /// Use dt ≤ the safe value, or enable sub-stepping.
    #[error("time step dt = {dt:.3e} exceeds the stable limit: estimated critical dt = {critical:.3e} (safe dt = 0.9 × that = {safe:.3e}); lower dt or enable sub-stepping")]
    TimeStepTooLarge {
        /// The value given.
        dt: Real,
        /// Estimated critical dt = 2/ω_max.
        critical: Real,
        /// 0.9 × critical.
        safe: Real,
    },
    /// A constrained or loaded vertex index is out of range.
    ///
    /// # How to fix
    /// Use indices in 0..n_vertices.
    #[error("{what}: vertex index {index} is out of range (mesh has {n_vertices} vertices)")]
    VertexOutOfRange {
        /// Which pin group or load.
        what: String,
        /// The index given.
        index: usize,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// A vertex is pinned by two groups.
    ///
    /// # How to fix
    /// Put every vertex in at most one pin group.
    #[error("{vertex} is pinned by two groups ({first} and {second}); put it in one group only")]
    DoublyPinned {
        /// The vertex.
        vertex: crate::ids::VertexId,
        /// First group index.
        first: usize,
        /// Second group index.
        second: usize,
    },
    /// A load or motion parameter is not finite or out of range.
    ///
    /// # How to fix
    /// See the message; all parameters must be finite.
    #[error("invalid {what}: {why}")]
    InvalidParameter {
        /// Which parameter.
        what: String,
        /// Why it was refused.
        why: String,
    },
    /// A NaN or infinite value appeared during a step; the state was left at the last good step.
    ///
    /// # How to fix
    /// Lower dt, raise damping, or check loads; the named term is the largest energy term at the
    /// vertex.
    #[error("step {step} (t = {time:.6e}): non-finite {quantity} at {vertex} (dominant term: {term}); state kept at the last good step — lower dt or check the loads")]
    NonFinite {
        /// The step that failed (0-based count of completed steps before it).
        step: u64,
        /// Simulated time at the start of that step.
        time: Real,
        /// The first offending vertex.
        vertex: crate::ids::VertexId,
        /// `"position"`, `"velocity"` or `"force"`.
        quantity: &'static str,
        /// `"stretch"`, `"bend"`, `"coupling"` or `"external"`.
        term: &'static str,
    },
    /// The mechanical energy grew beyond what the loads supplied by more than the largest
    /// energy scale seen before: an instability.
    ///
    /// # How to fix
    /// Lower dt, or turn on sub-stepping (which renews the stable-step estimate as the sheet
    /// stiffens), or raise damping.
    #[error("step {step} (t = {time:.6e}): energy blow-up, mechanical energy {energy:.3e} exceeds the supplied budget {budget:.3e} by more than the largest energy scale seen before (largest density at {vertex}, term {term}); state kept at the last good step — lower dt or turn on sub-stepping (time.substep = true)")]
    EnergyBlowUp {
        /// The step that failed.
        step: u64,
        /// Simulated time.
        time: Real,
        /// The vertex with the largest energy density.
        vertex: crate::ids::VertexId,
        /// Its dominant term.
        term: &'static str,
        /// Mechanical energy found (J).
        energy: Real,
        /// Initial mechanical energy plus external and pin work (J).
        budget: Real,
    },
    /// The surface collapsed at a vertex during the motion: the deformed metric determinant of
    /// its jet fit fell to ≤ 1e-8 × rest.
    ///
    /// # How to fix
    /// Usually a fold narrower than the two-ring jet stencil closed onto the vertex (the mesh is
    /// too coarse for the bending stiffness: refine it or raise the bending modulus ξ); else the
    /// sheet was crushed by the loads or an unstable step (lower them or dt).
    #[error("step {step} (t = {time:.6e}): the surface collapsed at {vertex} (area ratio a/A = {ratio:.3e}); state kept at the last good step — usually a fold narrower than the mesh can represent: refine the mesh or raise material.bend (else lower the loads or dt)")]
    Collapsed {
        /// The step that failed.
        step: u64,
        /// Simulated time.
        time: Real,
        /// The vertex.
        vertex: crate::ids::VertexId,
        /// det(a)/det(A) found.
        ratio: Real,
    },
    /// `step` was called again after an error.
    #[error("the simulation stopped at step {step} after an error; build a new one to continue")]
    Stopped {
        /// The step at which it stopped.
        step: u64,
    },
}
