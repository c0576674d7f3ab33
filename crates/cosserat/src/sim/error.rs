//! Why a simulation cannot be set up or cannot go on: [`SimError`], with the [`Subject`] (pin
//! group or load) a setup error is about.

use crate::forces::ForceSetupError;
use crate::geometry::ReferenceError;
use crate::ids::VertexId;
use crate::material::MaterialError;
use crate::math::Real;
use crate::mesh::MeshError;

#[cfg(doc)]
use super::TimeStep;

/// What a setup error of [`SimError::VertexOutOfRange`] or [`SimError::InvalidParameter`] is
/// about: the index in the lists given to [`super::Simulation::try_new`] (a front end maps it
/// to its own input, e.g. a scene file's `pins[index]`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Subject {
    /// A pin group: its index in the pin list and its name.
    PinGroup {
        /// Index in the pin-group list.
        index: usize,
        /// The group's name.
        name: String,
    },
    /// A load: its index in the load list.
    Load {
        /// Index in the load list.
        index: usize,
    },
}

impl std::fmt::Display for Subject {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::PinGroup { name, .. } => write!(f, "pin group `{name}`"),
            Self::Load { index } => write!(f, "load {index}"),
        }
    }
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
    ForceSetup(#[from] ForceSetupError),
    /// A clamped pin group was given a rotation: a clamp holds the rest slope, which a rotating
    /// group would not keep.
    ///
    /// # How to fix
    /// Use `clamp = false` for a rotating group, or a fixed or translating motion.
    #[error("{subject} is clamped and rotates: a clamp holds the rest slope; use clamp = false for a rotating group, or a fixed or translating motion")]
    ClampRotates {
        /// The pin group.
        subject: Subject,
    },
    /// A clamped pin group was given a target that is not a translation of its rest positions
    /// (a scaling, or positions that do not all move by the same vector): a clamp holds the
    /// rest slope, which a deformed group would not keep.
    ///
    /// # How to fix
    /// Use `clamp = false` for a scaled or reshaped group, or a target that only translates
    /// it (scale 1, an offset).
    #[error("{subject} is clamped and its target is not a translation of its rest positions: a clamp holds the rest slope; use clamp = false for a scaled or reshaped group, or a target that only translates it (scale 1, an offset)")]
    ClampDeforms {
        /// The pin group.
        subject: Subject,
    },
    /// An initial state ([`super::Simulation::set_initial_state`]) has the wrong number of
    /// positions or velocities.
    ///
    /// # How to fix
    /// Give one position and one velocity per vertex, in vertex order.
    #[error("initial {quantity}: {len} given for a mesh of {n_vertices} vertices; give one per vertex, in vertex order")]
    InitialStateSize {
        /// `"positions"` or `"velocities"`.
        quantity: &'static str,
        /// How many were given.
        len: usize,
        /// Number of vertices.
        n_vertices: usize,
    },
    /// An initial state has a non-finite position or velocity.
    ///
    /// # How to fix
    /// Give finite values (m, m/s).
    #[error("initial {quantity} of {vertex} is not finite; give finite values")]
    InitialStateNonFinite {
        /// The first offending vertex.
        vertex: VertexId,
        /// `"position"` or `"velocity"`.
        quantity: &'static str,
    },
    /// [`super::Simulation::set_initial_state`] was called after the first step.
    ///
    /// # How to fix
    /// Set the initial state before the first step (or edit the state with
    /// [`super::Simulation::state_mut`] between steps, which re-estimates nothing).
    #[error("the initial state can only be set before the first step (the simulation is at step {step})")]
    AlreadyStarted {
        /// Completed steps.
        step: u64,
    },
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
    /// A Newton solve of the implicit or static integrator did not converge (the state is left
    /// at the last good step).
    ///
    /// # How to fix
    /// Lower dt, turn on adaptive stepping (a failed step is retried as two half steps), raise
    /// the iteration limit or the tolerance, or try another linear solver (`direct` is exact
    /// per iteration).
    #[error("step {step} (t = {time:.6e} s): the Newton solve did not converge after {iterations} iterations (relative residual {residual:.3e}): {reason}; lower dt, turn on adaptive stepping, raise max_iterations or the tolerance, or try another linear solver")]
    NewtonFailed {
        /// The step that failed (completed steps before it).
        step: u64,
        /// Its start time (s).
        time: Real,
        /// Newton iterations done.
        iterations: u32,
        /// The last relative residual ‖∇G‖ / f_ref.
        residual: Real,
        /// What stopped it.
        reason: &'static str,
    },
    /// A cloth vertex starts inside a collider or within its contact thickness.
    ///
    /// # How to fix
    /// Move the collider or the cloth apart (the gap must be positive at t = 0), or lower the
    /// collider's thickness.
    #[error("contact: vertex {vertex} starts {gap:.3e} m from collider {collider}'s thickness layer (inside it); move the collider or the cloth apart, or lower the thickness")]
    StartsInCollider {
        /// The vertex.
        vertex: VertexId,
        /// The collider's index.
        collider: usize,
        /// Its gap d − t (m, ≤ 0).
        gap: Real,
    },
    /// Two non-adjacent parts of the cloth start closer than the self-contact thickness.
    ///
    /// # How to fix
    /// Lower `self_contact.thickness` below the closest non-adjacent distance given, or start
    /// the cloth untangled.
    #[error("contact: cloth {first} and {second} start {distance:.3e} m apart, within the self-contact thickness {thickness:.3e} m; lower the thickness below that distance, or start the cloth untangled")]
    StartsInSelfContact {
        /// The first primitive, e.g. "vertex 12" or "edge 3–4".
        first: String,
        /// The second, e.g. "triangle (5, 6, 7)".
        second: String,
        /// Their distance (m).
        distance: Real,
        /// The thickness (m).
        thickness: Real,
    },
    /// Self-contact needs the implicit or static integrator (its barrier lives in their
    /// incremental potential); the explicit integrator handles colliders only.
    ///
    /// # How to fix
    /// Use `integrator = "implicit"`, or turn self-contact off.
    #[error("self-contact needs the implicit or static integrator (the explicit one handles colliders only); set integrator = \"implicit\" or turn self-contact off")]
    SelfContactNeedsImplicit,
    /// The implicit and static integrators need the variational scheme's energy.
    ///
    /// # How to fix
    /// Use the default estimators and force scheme, or the explicit integrator.
    #[error("the {integrator} integrator minimizes the variational scheme's energy; use the default (dual-cell/jet) estimators and variational forces, or integrator = \"explicit\"")]
    ImplicitNeedsVariational {
        /// The integrator's name.
        integrator: &'static str,
    },
    /// A time step chosen as a fraction of the stable estimate ([`TimeStep::Stable`]) has no
    /// estimate to take it from: the stability check is off, or the sheet has no stiffness
    /// (the estimate is infinite), or the fraction is not in (0, 1].
    ///
    /// # How to fix
    /// Give a fixed dt ([`TimeStep::Fixed`]), or turn the stability check on, or give a
    /// fraction in (0, 1].
    #[error("no stable-step estimate to choose dt from ({why}); give a fixed dt")]
    NoStableEstimate {
        /// Why there is none.
        why: &'static str,
    },
    /// A constrained or loaded vertex index is out of range.
    ///
    /// # How to fix
    /// Use indices in 0..n_vertices.
    #[error("{subject}: vertex index {index} is out of range (mesh has {n_vertices} vertices)")]
    VertexOutOfRange {
        /// Which pin group or load.
        subject: Subject,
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
        vertex: VertexId,
        /// First group index.
        first: usize,
        /// Second group index.
        second: usize,
    },
    /// A load or motion parameter is not finite or out of range.
    ///
    /// # How to fix
    /// See the message; all parameters must be finite.
    #[error("invalid {subject}: {why}")]
    InvalidParameter {
        /// Which pin group or load.
        subject: Subject,
        /// Why it was refused.
        why: String,
    },
    /// The fold barrier's parameters are out of range.
    ///
    /// # How to fix
    /// Give 0 < threshold < 1 and a finite scale > 0 (the defaults are 1/4 and 1), or `None`
    /// to turn the barrier off.
    #[error("fold barrier: threshold {threshold} must lie in (0, 1) and scale {scale} must be positive and finite (defaults 0.25 and 1)")]
    InvalidFoldBarrier {
        /// ρ₀ as given.
        threshold: Real,
        /// k/ζ as given.
        scale: Real,
    },
    /// The jet membrane's face share is out of range.
    ///
    /// # How to fix
    /// Give 0 ≤ β < 1 (0, the vertex strains alone, is the rule measured in docs/method.md
    /// §3.6), or the P1 faces' membrane ([`crate::forces::Membrane::Faces`]).
    #[error("jet membrane: the faces' share {faces} must lie in [0, 1), e.g. 0")]
    InvalidMembrane {
        /// β as given.
        faces: Real,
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
        vertex: VertexId,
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
    #[error("step {step} (t = {time:.6e}): energy blow-up: the free sheet's mechanical energy, {energy:.3e} J, is more than the start state and the work of the loads and pins account for ({budget:.3e} J; gravity is measured from the start state, so either can be negative) by more than the largest energy seen before (largest density at {vertex}, term {term}); state kept at the last good step — {hint}")]
    EnergyBlowUp {
        /// The step that failed.
        step: u64,
        /// Simulated time.
        time: Real,
        /// The vertex with the largest energy density.
        vertex: VertexId,
        /// Its dominant term.
        term: &'static str,
        /// Mechanical energy found (J).
        energy: Real,
        /// Initial mechanical energy plus external and pin work (J).
        budget: Real,
        /// What to change, from what the step knew: sub-stepping on and still blowing up, dt
        /// near the stable limit, or dt well below it (then the loads or pins are the suspects).
        hint: &'static str,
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
        vertex: VertexId,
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
