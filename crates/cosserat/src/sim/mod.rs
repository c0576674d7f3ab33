//! Time stepping: explicit symplectic Euler with implicit damping (paper eq 29 with the damping
//! term of eq 1; spec §3.11, D9, D10), loads, pins that move, the stable-step estimate and
//! blow-up detection.
//!
//! Per step of size h, for every free vertex i with lumped mass m_i = μ A_i and damping
//! c_i = ϱ A_i:
//! ```text
//! v_i ← (m_i v_i + h (F_i^int + F_i^ext)) / (m_i + h c_i)      (damping implicit: stable for any ϱ)
//! r_i ← r_i + h v_i                                             (uses the NEW velocity)
//! ```
//! Pinned vertices follow their prescribed motion. Forward Euler (r updated with the old v) is
//! unconditionally unstable for undamped oscillators and is not offered.
//!
//! The explicit step is limited by dt < 2/ω_max with ω_max² = λ_max(M⁻¹K) (spec §5.5).
//! [`Simulation::estimate_critical_dt`] finds λ_max by power iteration with matrix-free
//! directional differences of the forces; a dt above 0.9 × that is refused, or sub-stepped when
//! the caller opts in.
//!
//! Files: `state` (r, v, t), `pins`, `loads` and `air` (what drives the sheet), `integrator` (the
//! update of one sub-step), `guard` (blow-up detection), `residual` (the static force balance,
//! dynamic relaxation's stop test), `stability` (dt estimate, [`TimeStep`]),
//! `error` ([`SimError`]); this file holds [`Simulation`] and the step that runs them in order.

mod air;
mod checkpoint;
mod contact;
mod error;
mod guard;
mod initial;
mod integrator;
mod loads;
mod pins;
mod residual;
mod stability;
mod state;

use web_time::Instant;

use crate::diagnostics::{self, vec_bytes, StageTimings};
pub use crate::forces::fold::FoldBarrier;
use crate::forces::{ForceScheme, InternalEnergy, InternalForces, Membrane, VertexStress};
use crate::geometry::{
    EstimatorKind, EstimatorOptions, MaterialChart, ReferenceGeometry, StepGeometry, VertexGeometry,
};
use crate::ids::VertexId;
use crate::material::CosseratMaterial;
use crate::math::{Mat3, Point3, Real, Vec3};
use crate::mesh::Mesh;
use crate::mesh::MeshTopology;

pub use crate::forces::hessian::StressStiffness;
pub use air::{Air, WindField, WindMode, AIR_DENSITY, PLATE_NORMAL, SKIN_FRICTION};
pub use checkpoint::{Checkpoint, CheckpointError};
pub use error::{SimError, Subject};
pub use integrator::implicit::{
    ImplicitOptions, ImplicitScheme, Integrator, SolveStats, StaticReport, MAX_STEP_HALVINGS,
};
pub use integrator::newton::{
    LinearSolver, NewtonOptions, NewtonReport, MAX_HALVINGS, REFACTOR_ITERATIONS,
};
pub use loads::Load;
pub use pins::{PinGroup, PinMotion, PinRamp, PinTarget, RampShape};
pub use residual::ForceResidual;
pub use stability::{TimeStep, NICE_MANTISSAS, RECHECK_INTERVAL};
pub use state::State;

use guard::Guard;
use stability::{nice_floor, Renewal};

/// Options of [`Simulation::try_new`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Material chart (default: the mesh's (x, y) projection is NOT assumed; give
    /// [`MaterialChart::Global`] for flat patterns or [`MaterialChart::Tangent`]).
    pub chart: MaterialChart,
    /// Estimators (default: jet with two-ring stencils everywhere, which the energy needs for an
    /// accurate bending spectrum: the lowest bending eigenvalue of a 12×12 simply supported plate
    /// is 11% below the continuum value with two-ring stencils and 27% below with adaptive ones).
    pub estimator: EstimatorOptions,
    /// Force assembly (default variational).
    pub scheme: ForceScheme,
    /// Time step (default 1 ms; see [`TimeStep`]).
    pub dt: TimeStep,
    /// Sub-step when dt is above the stable estimate instead of refusing it (default false).
    /// The estimate is then also renewed every [`RECHECK_INTERVAL`] steps at the current state
    /// (a stretched or folded sheet can be stiffer than at rest), and the sub-step count follows
    /// it, up or down.
    pub substep: bool,
    /// Skip the stable-step check entirely (for reproducing unstable runs; default false).
    pub skip_stability_check: bool,
    /// How each step advances the state (default [`Integrator::Explicit`]). The implicit and
    /// static integrators have no stability limit: no estimate is made for them, and dt must be
    /// given ([`TimeStep::Fixed`]).
    pub integrator: Integrator,
    /// Colliders and self-contact (default: none).
    pub contact: crate::contact::ContactOptions,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            chart: MaterialChart::Tangent { reference_shift: 0 },
            estimator: EstimatorOptions {
                stencil: crate::geometry::JetStencil::TwoRing,
                ..EstimatorOptions::default()
            },
            scheme: ForceScheme::Variational,
            dt: TimeStep::Fixed(1e-3),
            substep: false,
            skip_stability_check: false,
            integrator: Integrator::Explicit,
            contact: crate::contact::ContactOptions::default(),
        }
    }
}

/// Energies of the current state (J).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energies {
    /// ½ Σ m_i |v_i|².
    pub kinetic: Real,
    /// Internal energy by term.
    pub internal: InternalEnergy,
    /// Potential of the gravity loads, −Σ m_i g · r_i.
    pub gravity: Real,
}

impl Energies {
    /// kinetic + internal + gravity.
    #[must_use]
    pub fn total(&self) -> Real {
        self.kinetic + self.internal.total() + self.gravity
    }
}

/// What one call of [`Simulation::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Completed steps after this one.
    pub step: u64,
    /// Time after this step.
    pub time: Real,
    /// Sub-steps taken.
    pub substeps: u32,
    /// Energies at the start of the last sub-step (internal at r_n, kinetic at v_n).
    pub energies: Energies,
    /// Largest vertex speed after the step.
    pub max_speed: Real,
    /// Vertices with a degenerate geometry estimate in the last sub-step.
    pub degenerate_vertices: usize,
    /// Vertices the fold barrier acted on (a cell folded below ρ₀, [`crate::forces::fold`]) at
    /// the step's last evaluation of the internal forces.
    pub folded_vertices: usize,
    /// Wall-clock time of each stage, summed over the sub-steps.
    pub timings: StageTimings,
    /// The Newton solves of the step (implicit and static integrators; zero for explicit).
    pub solve: SolveStats,
    /// Contact activity at the step's end (`None` without contact).
    pub contact: Option<crate::contact::ContactStats>,
}

/// A running simulation: the mesh, its rest state, the material, the state, the pins and
/// loads, and the step's buffers. Read it through the accessors; change it through
/// [`Self::state_mut`], [`Self::set_load`] and [`Self::set_dt`] between steps.
#[derive(Debug, Clone)]
pub struct Simulation {
    topology: MeshTopology,
    reference: ReferenceGeometry,
    material: CosseratMaterial,
    state: State,
    pins: Vec<PinGroup>,
    loads: Vec<Load>,
    /// Time step (s) and its sub-steps.
    dt: Real,
    substeps: u32,
    /// The stable-step estimate (s), `None` when the check was skipped.
    critical_dt: Option<Real>,
    /// Per-step geometry (the paper's scheme stores every vertex; the sweep only the padded
    /// positions and the degenerate list).
    geometry: StepGeometry,
    internal: InternalForces,
    /// Internal nodal forces of the last evaluation (N).
    internal_forces: Vec<Vec3>,
    /// Lumped masses m_i = μ A_i (kg).
    masses: Vec<Real>,
    /// The pin group of every vertex (`None`: free).
    pinned: Vec<Option<u32>>,
    /// Each pinned vertex's index in its group (empty unless a group has a
    /// [`PinTarget::Positions`] target, the only reader).
    pin_slots: Vec<u32>,
    /// How dt was chosen (re-chosen by [`Self::set_initial_state`]).
    time_step: TimeStep,
    /// Non-gravity external nodal forces (N): empty while every load is gravity (sized by the
    /// first step that has another load).
    external: Vec<Vec3>,
    /// The air's drag matrices D_i (kg/s) of the last linearized assembly
    /// ([`Self::assemble_external_linearized`]): empty without an air load, else one per
    /// vertex; a buffer reused from step to step.
    drag: Vec<Mat3>,
    /// The step's start state, restored when a check fails.
    backup: (Vec<Point3>, Vec<Vec3>),
    /// The last step's start time (s) and step count ([`Self::reject_step`]).
    backup_clock: (Real, u64),
    /// Buffers of the stable-step renewal (sub-stepping only).
    renewal: Option<Box<Renewal>>,
    guard: Guard,
    /// Whether `step` records stage timings ([`Self::set_timing`]).
    timing: bool,
    /// How each step advances the state.
    integrator: Integrator,
    /// The Newton solver's model and factorizations (implicit and static integrators).
    newton: Option<Box<integrator::newton::NewtonState>>,
    /// The previous step's state (BDF2).
    history: integrator::implicit::History,
    /// The internal energy at the current positions when the last implicit step's final force
    /// evaluation was made there (its buffers then hold that evaluation; the next step skips
    /// re-evaluating them). Cleared by anything that moves the state.
    evaluated: Option<InternalEnergy>,
    /// Colliders and self-contact (`None`: no contact).
    contact: Option<Box<crate::contact::ContactModel>>,
}

impl Simulation {
    /// Builds a simulation at rest at the mesh's positions (which are the rest shape), except
    /// that the vertices of pin groups with a target ([`PinGroup::target`]) start at their
    /// pin position at t = 0 ([`Self::pin_position`]); velocities are zero. The stable-step
    /// estimate is taken at that state. [`Self::set_initial_state`] gives another start.
    ///
    /// # Errors
    /// Mesh, rest-state, material or force-scheme errors; invalid pins or loads; a dt that is
    /// not positive, or above the stable estimate without `substep`; a [`TimeStep::Stable`]
    /// without an estimate ([`SimError::NoStableEstimate`]).
    pub fn try_new(
        mesh: Mesh,
        material: CosseratMaterial,
        pins: Vec<PinGroup>,
        loads: Vec<Load>,
        options: &SimOptions,
    ) -> Result<Self, SimError> {
        material.validate()?;
        if let TimeStep::Fixed(dt) = options.dt {
            if !(dt > 0.0 && dt.is_finite()) {
                return Err(SimError::InvalidTimeStep { dt });
            }
        }
        let Mesh {
            positions,
            topology,
        } = mesh;
        let n = topology.n_vertices();
        let pinned = pins::pin_map(&pins, &positions)?;
        let pin_slots = pins::slot_map(&pins, n);
        let mut reference = ReferenceGeometry::with_clamp(
            &topology,
            &positions,
            &options.chart,
            options.estimator,
            &pins::clamp_map(&pins, n),
        )?;
        if options.scheme == ForceScheme::Variational && reference.estimator.jet.is_some() {
            // Jets with variational forces never read the LSQ-1 operator (the paper's
            // Christoffel symbols and divergence): drop it.
            reference.estimator.gradient = None;
        }
        let mut internal = InternalForces::new(&topology, &reference, options.scheme)?;
        if options.integrator != Integrator::Explicit && options.scheme != ForceScheme::Variational
        {
            return Err(SimError::ImplicitNeedsVariational {
                integrator: options.integrator.name(),
            });
        }
        if options.scheme == ForceScheme::PaperDivergence && !material.is_paper_law() {
            return Err(crate::forces::ForceSetupError::PaperNeedsPaperLaw.into());
        }
        internal.set_material(&topology, &reference, &material)?;
        for (index, load) in loads.iter().enumerate() {
            loads::validate_load(load, index, n)?;
        }
        let masses: Vec<Real> = reference
            .rest_areas
            .iter()
            .map(|a| material.density * a)
            .collect();
        let mut sim = Self {
            geometry: StepGeometry::default(),
            internal_forces: vec![Vec3::zeros(); n],
            external: Vec::new(),
            drag: Vec::new(),
            backup: (positions.clone(), vec![Vec3::zeros(); n]),
            backup_clock: (0.0, 0),
            state: State {
                velocities: vec![Vec3::zeros(); n],
                positions,
                time: 0.0,
                step: 0,
            },
            topology,
            reference,
            material,
            pins,
            loads,
            dt: 0.0,
            substeps: 1,
            critical_dt: None,
            internal,
            masses,
            pinned,
            pin_slots,
            time_step: options.dt,
            renewal: None,
            guard: Guard::default(),
            timing: false,
            integrator: options.integrator,
            newton: None,
            history: integrator::implicit::History::default(),
            evaluated: None,
            contact: None,
        };
        // Targeted pins start at their t = 0 position, and the estimate is taken there.
        sim.place_targeted_pins();
        let critical = if options.skip_stability_check || options.integrator != Integrator::Explicit
        {
            None
        } else {
            let mut buffers = Renewal::new(&sim.pinned);
            let critical = sim.power_iteration(&mut buffers, 40);
            sim.critical_dt = Some(critical);
            if options.substep {
                sim.renewal = Some(Box::new(buffers));
            }
            Some(critical)
        };
        let dt = match options.dt {
            TimeStep::Fixed(dt) => dt,
            TimeStep::Stable { fraction } => {
                let why = if !(fraction > 0.0 && fraction <= 1.0) {
                    Some("the fraction must be in (0, 1]")
                } else {
                    match critical {
                        None if options.integrator != Integrator::Explicit => Some(
                            "the implicit and static integrators have no stability limit; give dt",
                        ),
                        None => Some("the stability check is off"),
                        Some(c) if !c.is_finite() => {
                            Some("the sheet has no stiffness to estimate it from")
                        }
                        Some(_) => None,
                    }
                };
                if let Some(why) = why {
                    return Err(SimError::NoStableEstimate { why });
                }
                nice_floor(fraction * critical.unwrap_or(Real::INFINITY))
            }
        };
        sim.apply_dt(dt, critical, options.substep)?;
        if !options.contact.is_empty() {
            if options.contact.self_contact.is_some() && options.integrator == Integrator::Explicit
            {
                return Err(SimError::SelfContactNeedsImplicit);
            }
            let faces: Vec<[u32; 3]> = sim
                .topology
                .faces()
                .iter()
                .map(|f| f.map(|v| v.0))
                .collect();
            sim.contact = Some(Box::new(crate::contact::ContactModel::new(
                &options.contact,
                &sim.reference.rest_positions,
                &faces,
            )));
            let kappa = sim.contact_kappa();
            if let Some(c) = sim.contact.as_mut() {
                c.set_stiffness(kappa);
            }
            sim.check_contact_start()?;
        }
        sim.evaluate_internal();
        Ok(sim)
    }

    /// The mesh connectivity.
    #[must_use]
    pub fn topology(&self) -> &MeshTopology {
        &self.topology
    }

    /// The rest state: estimators, rest metric and curvature, rest areas and positions.
    #[must_use]
    pub fn reference(&self) -> &ReferenceGeometry {
        &self.reference
    }

    /// The material.
    #[must_use]
    pub fn material(&self) -> &CosseratMaterial {
        &self.material
    }

    /// Positions, velocities, time, step count.
    #[must_use]
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The state, to edit between steps (e.g. initial velocities). The next step re-evaluates
    /// the forces at the positions it finds; pinned vertices are moved to their pin position
    /// at the end of the next step. Nothing else is renewed: to start from another state, use
    /// [`Self::set_initial_state`], which also puts the pins in place and renews the
    /// stable-step estimate there.
    pub fn state_mut(&mut self) -> &mut State {
        // An edited state is not the continuation of the last step (BDF2's history).
        self.history.previous = None;
        self.evaluated = None;
        &mut self.state
    }

    /// The pin groups.
    #[must_use]
    pub fn pins(&self) -> &[PinGroup] {
        &self.pins
    }

    /// The loads.
    #[must_use]
    pub fn loads(&self) -> &[Load] {
        &self.loads
    }

    /// Replaces load `index` (e.g. a gust changing the wind) after checking it as at
    /// construction.
    ///
    /// # Errors
    /// [`SimError::InvalidParameter`] or [`SimError::VertexOutOfRange`] naming
    /// [`Subject::Load`]; the load is then unchanged.
    ///
    /// # Panics
    /// When `index` is not below the number of loads.
    pub fn set_load(&mut self, index: usize, load: Load) -> Result<(), SimError> {
        loads::validate_load(&load, index, self.n_vertices())?;
        self.loads[index] = load;
        Ok(())
    }

    /// Sets the fold barrier of the default (variational) scheme
    /// ([`crate::forces::fold`]; `None` turns it off; on by default with
    /// [`FoldBarrier::default`]). It takes effect at the next evaluation; the Newton solver's
    /// stiffness model is rebuilt for it. A checkpoint does not carry it: set it again on the
    /// simulation a checkpoint is restored into.
    ///
    /// # Errors
    /// [`SimError::InvalidFoldBarrier`] when the parameters are out of range; the barrier is
    /// then unchanged.
    pub fn set_fold_barrier(&mut self, barrier: Option<FoldBarrier>) -> Result<(), SimError> {
        if let Some(b) = barrier.filter(|b| !b.is_valid()) {
            return Err(SimError::InvalidFoldBarrier {
                threshold: b.threshold,
                scale: b.scale,
            });
        }
        self.internal.set_fold_barrier(barrier);
        self.newton = None;
        self.evaluated = None;
        Ok(())
    }

    /// Sets where the default (variational) scheme evaluates the stretching energy
    /// ([`Membrane`]: the P1 faces, the default, or the jet's vertex strains with a share of
    /// the faces; docs/method.md §3.6). It takes effect at the next evaluation; the stable step
    /// is estimated again and the Newton solver's stiffness model rebuilt. A checkpoint does
    /// not carry it: set it again on the simulation a checkpoint is restored into.
    ///
    /// # Errors
    /// [`SimError::InvalidMembrane`] when the share is out of range, or the errors of a time
    /// step that the renewed estimate refuses ([`TimeStep::Fixed`] above it without
    /// sub-stepping); the membrane is then unchanged.
    pub fn set_membrane(&mut self, membrane: Membrane) -> Result<(), SimError> {
        if let Membrane::Jet { faces } = membrane {
            if !membrane.is_valid() {
                return Err(SimError::InvalidMembrane { faces });
            }
        }
        let before = self.internal.membrane();
        self.internal.set_membrane(membrane);
        self.newton = None;
        self.evaluated = None;
        if let Err(e) = self.renew_dt_at_state() {
            self.internal.set_membrane(before);
            self.evaluated = None;
            return Err(e);
        }
        Ok(())
    }

    /// Where the variational scheme evaluates the stretching energy.
    #[must_use]
    pub fn membrane(&self) -> Membrane {
        self.internal.membrane()
    }

    /// The fold barrier in use (`None`: off).
    #[must_use]
    pub fn fold_barrier(&self) -> Option<FoldBarrier> {
        self.internal.fold_barrier()
    }

    /// Sub-steps per step (1 unless sub-stepping is on and dt is above the stable step).
    #[must_use]
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// The stable-step estimate (s); `None` when the stability check was skipped.
    #[must_use]
    pub fn critical_dt(&self) -> Option<Real> {
        self.critical_dt
    }

    /// The per-step geometry of the last evaluation (see [`Self::vertex_geometry`] for one
    /// vertex's values under the default scheme, which stores none).
    #[must_use]
    pub fn geometry(&self) -> &StepGeometry {
        &self.geometry
    }

    /// The internal-force evaluator.
    #[must_use]
    pub fn internal(&self) -> &InternalForces {
        &self.internal
    }

    /// The internal-force evaluator, for its diagnostics (e.g.
    /// [`InternalForces::set_split_timing`]).
    pub fn internal_mut(&mut self) -> &mut InternalForces {
        &mut self.internal
    }

    /// Internal nodal forces of the last evaluation (N), per vertex.
    #[must_use]
    pub fn internal_forces(&self) -> &[Vec3] {
        &self.internal_forces
    }

    /// Lumped masses m_i = μ A_i (kg), per vertex.
    #[must_use]
    pub fn masses(&self) -> &[Real] {
        &self.masses
    }

    /// Turns the per-stage timings of [`StepReport::timings`] on or off (off by default: no
    /// clock is read in the step).
    pub fn set_timing(&mut self, on: bool) {
        self.timing = on;
    }

    /// Number of vertices.
    #[must_use]
    pub fn n_vertices(&self) -> usize {
        self.topology.n_vertices()
    }

    /// The geometry of vertex `i` at the last evaluation (the start of the last step's last
    /// sub-step, or the last [`Self::energies`] call): frame, metric, curvature and jet second
    /// derivatives. The default scheme stores none of these per step; this computes the
    /// vertex's jet estimate from the positions of that evaluation, bitwise what the step
    /// computed (see [`StepGeometry::vertex`]).
    #[must_use]
    pub fn vertex_geometry(&self, i: usize) -> VertexGeometry {
        self.geometry.vertex(&self.reference.estimator, i)
    }

    /// Strains, stresses and energy densities of vertex `i` at the last evaluation (see
    /// [`Self::vertex_geometry`] and [`InternalForces::vertex_stress`]).
    #[must_use]
    pub fn vertex_stress(&self, i: usize) -> VertexStress {
        self.internal
            .vertex_stress(&self.reference, &self.material, &self.geometry, i)
    }

    /// [`Self::vertex_stress`] of every vertex, in index order.
    pub fn vertex_stresses(&self) -> impl Iterator<Item = VertexStress> + '_ {
        (0..self.n_vertices()).map(|i| self.vertex_stress(i))
    }

    /// True when vertex `v` is pinned.
    #[must_use]
    pub fn is_pinned(&self, v: usize) -> bool {
        self.pinned[v].is_some()
    }

    /// Recomputes the geometry and internal forces at the current positions (also refreshing
    /// the per-vertex stresses and energy densities in [`Self::internal`]) and returns the
    /// energies.
    pub fn energies(&mut self) -> Energies {
        let internal = self.evaluate_internal();
        let measured = self.measure(self.gravity_acceleration());
        Energies {
            kinetic: measured.kinetic,
            internal,
            gravity: measured.gravity,
        }
    }

    /// Geometry and internal forces at the current positions into the step's buffers; returns
    /// the internal energy by term. The variational scheme runs geometry and forces in one
    /// sweep (bitwise the same results as the two calls of the paper's path).
    fn evaluate_internal(&mut self) -> InternalEnergy {
        if let Some(e) = self.internal.evaluate_fused(
            &self.reference.estimator,
            &self.reference,
            &self.material,
            &self.state.positions,
            &mut self.geometry,
            &mut self.internal_forces,
        ) {
            return e;
        }
        self.reference
            .estimator
            .update(&self.topology, &self.state.positions, &mut self.geometry);
        self.internal.compute(
            &self.reference,
            &self.material,
            &self.geometry,
            &self.state.positions,
            &mut self.internal_forces,
        )
    }

    /// Advances by `dt` (in `substeps` sub-steps).
    ///
    /// # Errors
    /// [`SimError::NonFinite`], [`SimError::EnergyBlowUp`] or [`SimError::Collapsed`] naming the
    /// step, time, vertex and term; the state is then left at the last good step (never reset to
    /// the initial state) and further calls return [`SimError::Stopped`].
    pub fn step(&mut self) -> Result<StepReport, SimError> {
        if self.guard.failed {
            return Err(SimError::Stopped {
                step: self.state.step,
            });
        }
        self.renew_estimate();
        if self.timing {
            diagnostics::begin();
        }
        let step_start = self.timing.then(Instant::now);
        let mut solve = SolveStats::default();
        let advanced = match self.integrator {
            Integrator::Explicit => self.advance_substepping(),
            _ => self.advance_implicit(&mut solve),
        };
        let mut timings = diagnostics::end();
        let (energies, max_speed, degenerate) = advanced?;
        self.state.step += 1;
        if let Some(start) = step_start {
            let inner = timings.geometry
                + timings.stress
                + timings.membrane
                + timings.divergence
                + timings.contact;
            timings.integration = start.elapsed().saturating_sub(inner);
        }
        Ok(StepReport {
            step: self.state.step,
            time: self.state.time,
            substeps: self.substeps,
            energies,
            max_speed,
            degenerate_vertices: degenerate,
            folded_vertices: self.internal.folded_vertices(),
            timings,
            solve,
            contact: self
                .contact
                .as_ref()
                .map(|c| c.stats(&self.state.positions)),
        })
    }

    /// The integrator.
    #[must_use]
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    /// Static equilibrium at the current time: minimizes E_h − loads with the pins at their
    /// positions at the current time, from the current positions, by Newton's method with load
    /// stepping when needed ([`NewtonOptions`]); velocities are set to zero. Time and step
    /// count are unchanged. Needs the variational scheme.
    ///
    /// # Errors
    /// [`SimError::NewtonFailed`] (the state is then unchanged) or
    /// [`SimError::ImplicitNeedsVariational`].
    pub fn solve_static(&mut self, options: &NewtonOptions) -> Result<StaticReport, SimError> {
        if self.internal.scheme() != ForceScheme::Variational {
            return Err(SimError::ImplicitNeedsVariational {
                integrator: "static",
            });
        }
        self.static_solve_at(options, self.state.time)
    }

    /// One step of the implicit or static integrator: the checks of the start state (as the
    /// explicit step's), the solve, and the energy budget's work terms.
    fn advance_implicit(
        &mut self,
        solve: &mut SolveStats,
    ) -> Result<(Energies, Real, usize), SimError> {
        let (t0, step0) = (self.state.time, self.state.step);
        self.backup_clock = (t0, step0);
        let h = self.dt;
        let t1 = t0 + h;
        let gravity = self.gravity_acceleration();
        // The last step's final evaluation was at these positions (bitwise what a new one gives).
        let internal = match self.evaluated.take() {
            Some(e) => e,
            None => self.evaluate_internal(),
        };
        let degenerate = self.geometry.degenerate.len();
        let measured = self.measure(gravity);
        let energies = Energies {
            kinetic: measured.kinetic,
            internal,
            gravity: measured.gravity,
        };
        self.backup.0.copy_from_slice(&self.state.positions);
        self.backup.1.copy_from_slice(&self.state.velocities);
        if let Err(e) = self.check(step0, t0, &energies, &measured) {
            return Err(self.fail(e));
        }
        // The pins' work through the internal forces at the start (left end of the trapezoid).
        let mut pin_dot = 0.0;
        for i in 0..self.n_vertices() {
            if let Some(target) = self.pin_position(i, t1) {
                pin_dot += self.internal_forces[i].dot(&(target - self.state.positions[i]));
            }
        }
        // The loads as the implicit step takes them: the air's linearized, its drag matrices
        // D_i acting on the end velocity (their work, −D_i v_{n+1} · Δx, below).
        self.assemble_external_linearized(t0, None);
        let external = self.external.clone();
        let drag = self.drag.clone();
        let result = match self.integrator {
            Integrator::Implicit(options) => self.implicit_step(&options, t0, h, 0, solve),
            Integrator::Static(options) => self.static_solve_at(&options, t1).map(|r| {
                *solve = r.stats;
            }),
            Integrator::Explicit => unreachable!("explicit steps are not solved"),
        };
        if let Err(e) = result {
            return Err(self.fail(e));
        }
        self.evaluated = self.newton.as_ref().map(|s| s.last_energy);
        let mut work = 0.0;
        let mut speed2: Real = 0.0;
        for i in 0..self.n_vertices() {
            let (r, v) = (self.state.positions[i], self.state.velocities[i]);
            if !(r.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite())) {
                let vertex = VertexId(i as u32);
                let term = self.term_at(vertex);
                return Err(self.fail(SimError::NonFinite {
                    step: step0,
                    time: t0,
                    vertex,
                    quantity: "position",
                    term,
                }));
            }
            if self.pinned[i].is_none() {
                if let Some(f) = external.get(i) {
                    work += f.dot(&(r - self.backup.0[i]));
                }
                if let Some(d) = drag.get(i) {
                    work -= (d * v).dot(&(r - self.backup.0[i]));
                }
            }
            speed2 = speed2.max(v.norm_squared());
        }
        // Contact forces are loads on the cloth for the energy budget: their work over the
        // step at the end state, F_c(x_{n+1}) · Δx (as backward Euler takes them), which covers
        // moving colliders and friction.
        let start = std::mem::take(&mut self.backup.0);
        work += self.contact_work(&start);
        self.backup.0 = start;
        if let Some(b) = self.guard.budget.as_mut() {
            *b += work - pin_dot;
        }
        self.guard.pending_pin_work = self
            .pins
            .iter()
            .any(PinGroup::moves)
            .then_some((t0, t1, pin_dot));
        self.state.time = t1;
        Ok((energies, speed2.sqrt(), degenerate))
    }

    /// The sub-steps of [`Self::step`]: per sub-step the internal forces, the external loads,
    /// the explicit update (`integrator::explicit`) and the checks (`guard`). Returns the last
    /// sub-step's energies, maximum speed (m/s) and degenerate-vertex count.
    fn advance(&mut self) -> Result<(Energies, Real, usize), SimError> {
        let (t0, step0) = (self.state.time, self.state.step);
        self.backup_clock = (t0, step0);
        let h = self.dt / Real::from(self.substeps);
        let gravity = self.gravity_acceleration();
        let mut last = (Energies::default(), 0.0, 0);
        for s in 0..self.substeps {
            let t = t0 + h * Real::from(s);
            let internal = self.evaluate_internal();
            let degenerate = self.geometry.degenerate.len();
            // The air's drag is taken like the damping, implicit in the new velocity.
            self.assemble_external_linearized(t, None);
            let t1 = t + h;
            // One pass: the measurements at (r_n, v_n), the backup of the step's start state
            // (first sub-step), and the update to (r_n+1, v_n+1). The checks of r_n run after
            // it; if they fail, `fail` restores the backup, so the state is left at the last
            // good step exactly as if they had run first.
            let x_old = self.contact.is_some().then(|| self.state.positions.clone());
            let drag = std::mem::take(&mut self.drag);
            let pass = self.explicit_pass(h, t1, gravity, s == 0, &drag);
            self.drag = drag;
            let response = match x_old {
                Some(x_old) => self.collider_response(&x_old, t1, gravity),
                None => 0.0,
            };
            let energies = Energies {
                kinetic: pass.measured.kinetic,
                internal,
                gravity: pass.measured.gravity,
            };
            if let Err(e) = self.check(step0, t, &energies, &pass.measured) {
                return Err(self.fail(e));
            }
            if let Some((vertex, quantity)) = pass.bad {
                let term = self.term_at(vertex);
                return Err(self.fail(SimError::NonFinite {
                    step: step0,
                    time: t0,
                    vertex,
                    quantity,
                    term,
                }));
            }
            if let Some(b) = self.guard.budget.as_mut() {
                *b += pass.work + response;
            }
            self.guard.pending_pin_work =
                self.pins
                    .iter()
                    .any(PinGroup::moves)
                    .then_some((t, t1, pass.pin_dot));
            self.state.time = t1;
            last = (energies, pass.speed2.sqrt(), degenerate);
        }
        Ok(last)
    }

    /// Maximum distance of any vertex from its rest position (m).
    #[must_use]
    pub fn max_displacement(&self) -> Real {
        self.state
            .positions
            .iter()
            .zip(&self.reference.rest_positions)
            .map(|(p, r)| (p - r).norm())
            .fold(0.0, Real::max)
    }

    /// Bytes held by the simulation's heap buffers (the sum of their `Vec` capacities times the
    /// element sizes): state, rest geometry and fitting operators, per-step geometry, force
    /// evaluator and integrator buffers. The topology is counted from the lengths of its public
    /// slices (faces, one-rings, vertex faces) plus one offset per vertex for each, so that part
    /// is a close lower bound. Pin groups and loads are counted by their vertex lists.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let topo = &self.topology;
        let n = topo.n_vertices();
        let mut ring = 0;
        let mut vf = 0;
        for v in 0..n {
            ring += topo.one_ring(VertexId(v as u32)).len();
            vf += topo.vertex_faces(VertexId(v as u32)).len();
        }
        let topology = std::mem::size_of_val(topo.faces())
            + (ring + vf) * std::mem::size_of::<u32>()
            + 2 * (n + 1) * std::mem::size_of::<u32>();
        let state = vec_bytes(&self.state.positions) + vec_bytes(&self.state.velocities);
        let reference = self.reference.estimator.heap_bytes()
            + self.reference.rest.heap_bytes()
            + vec_bytes(&self.reference.rest_areas)
            + vec_bytes(&self.reference.rest_positions);
        let pins: usize = self
            .pins
            .iter()
            .map(|p| {
                vec_bytes(&p.vertices)
                    + match &p.target {
                        PinTarget::Positions(q) => vec_bytes(q),
                        _ => 0,
                    }
            })
            .sum();
        let loads: usize = self
            .loads
            .iter()
            .map(|l| match l {
                Load::Region { vertices, .. } => vec_bytes(vertices),
                _ => 0,
            })
            .sum();
        topology
            + state
            + reference
            + self.geometry.heap_bytes()
            + self.internal.heap_bytes()
            + vec_bytes(&self.internal_forces)
            + vec_bytes(&self.masses)
            + vec_bytes(&self.pinned)
            + vec_bytes(&self.pin_slots)
            + vec_bytes(&self.external)
            + vec_bytes(&self.drag)
            + vec_bytes(&self.backup.0)
            + vec_bytes(&self.backup.1)
            + pins
            + loads
    }

    /// Which estimator set the simulation uses.
    #[must_use]
    pub fn estimator(&self) -> EstimatorKind {
        self.reference.estimator.options.kind
    }
}
