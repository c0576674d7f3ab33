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

use std::time::Instant;

use crate::diagnostics::{vec_bytes, StageTimings};
use crate::error::SimError;
use crate::forces::{dominant_term, ForceScheme, InternalEnergy, InternalForces, VertexStress};
use crate::geometry::{
    EstimatorKind, EstimatorOptions, MaterialChart, ReferenceGeometry, StepGeometry, VertexGeometry,
};
use crate::ids::VertexId;
use crate::material::CosseratMaterial;
use crate::math::{Point3, Real, Vec3};
use crate::mesh::Mesh;
use crate::mesh::MeshTopology;

/// Positions, velocities and time.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// r_i (m).
    pub positions: Vec<Point3>,
    /// v_i = dr_i/dt (m/s).
    pub velocities: Vec<Vec3>,
    /// Simulated time (s).
    pub time: Real,
    /// Completed steps.
    pub step: u64,
}

impl State {
    /// The first vertex with a non-finite position or velocity.
    #[must_use]
    pub fn first_non_finite(&self) -> Option<(VertexId, &'static str)> {
        for (i, (p, v)) in self.positions.iter().zip(&self.velocities).enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Some((VertexId(i as u32), "position"));
            }
            if !v.iter().all(|c| c.is_finite()) {
                return Some((VertexId(i as u32), "velocity"));
            }
        }
        None
    }
}

/// A prescribed motion of a pin group, as a function of time t (s) applied to each vertex's
/// anchor position p₀ (its position at t = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PinMotion {
    /// p(t) = p₀.
    Fixed,
    /// p(t) = p₀ + v t.
    Linear {
        /// Velocity (m/s).
        velocity: Vec3,
    },
    /// p(t) = p₀ + A sin(2π f t).
    Sinusoidal {
        /// Amplitude vector A (m).
        amplitude: Vec3,
        /// Frequency f (Hz).
        frequency: Real,
    },
    /// p(t) = c + Rot(axis, ω t)(p₀ − c).
    Rotation {
        /// Centre c of the rotation.
        center: Point3,
        /// Rotation axis (normalized on use).
        axis: Vec3,
        /// Angular velocity ω (rad/s).
        angular_velocity: Real,
    },
}

impl PinMotion {
    /// The position at time t of a vertex anchored at p₀.
    #[must_use]
    pub fn position(&self, anchor: &Point3, t: Real) -> Point3 {
        match *self {
            Self::Fixed => *anchor,
            Self::Linear { velocity } => anchor + velocity * t,
            Self::Sinusoidal {
                amplitude,
                frequency,
            } => anchor + amplitude * (std::f64::consts::TAU * frequency * t).sin(),
            Self::Rotation {
                center,
                axis,
                angular_velocity,
            } => {
                let rot = nalgebra::Rotation3::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    angular_velocity * t,
                );
                center + rot * (anchor - center)
            }
        }
    }

    fn validate(&self, what: &str) -> Result<(), SimError> {
        let finite = match *self {
            Self::Fixed => true,
            Self::Linear { velocity } => velocity.iter().all(|c| c.is_finite()),
            Self::Sinusoidal {
                amplitude,
                frequency,
            } => amplitude.iter().all(|c| c.is_finite()) && frequency.is_finite(),
            Self::Rotation {
                center,
                axis,
                angular_velocity,
            } => {
                center.iter().all(|c| c.is_finite())
                    && axis.iter().all(|c| c.is_finite())
                    && angular_velocity.is_finite()
                    && axis.norm() > 0.0
            }
        };
        if finite {
            Ok(())
        } else {
            Err(SimError::InvalidParameter {
                what: what.to_string(),
                why: "pin motion parameters must be finite (and a rotation axis non-zero)".into(),
            })
        }
    }
}

/// A set of vertices that follow one prescribed motion.
#[derive(Debug, Clone, PartialEq)]
pub struct PinGroup {
    /// Name used in messages (e.g. `"top corners"`).
    pub name: String,
    /// The pinned vertices.
    pub vertices: Vec<VertexId>,
    /// Their motion.
    pub motion: PinMotion,
}

/// An external load.
#[derive(Debug, Clone, PartialEq)]
pub enum Load {
    /// Body force per unit mass F (eq 1), e.g. gravity (0, 0, −9.81): nodal force m_i g.
    Gravity {
        /// Acceleration g (m/s²).
        acceleration: Vec3,
    },
    /// A total force spread over a vertex set in proportion to rest area, active for
    /// `start ≤ t < end` (the paper's pull at the centre, then release).
    Region {
        /// Name used in messages.
        name: String,
        /// Loaded vertices.
        vertices: Vec<VertexId>,
        /// Total force (N).
        force: Vec3,
        /// Start time (s).
        start: Real,
        /// End time (s); may be infinite.
        end: Real,
    },
    /// Aerodynamic drag on the sheet's normal motion relative to a wind (a flag):
    /// F_i = k A_i ((w − v_i) · n_i) n_i, with n_i the current vertex normal.
    Wind {
        /// Wind velocity w (m/s).
        velocity: Vec3,
        /// Drag coefficient k (kg/(m² s)).
        drag: Real,
    },
}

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
    /// Time step (s).
    pub dt: Real,
    /// Sub-step when dt is above the stable estimate instead of refusing it (default false).
    /// The estimate is then also renewed every [`RECHECK_INTERVAL`] steps at the current state
    /// (a stretched or folded sheet can be stiffer than at rest), and the sub-step count follows
    /// it, up or down.
    pub substep: bool,
    /// Skip the stable-step check entirely (for reproducing unstable runs; default false).
    pub skip_stability_check: bool,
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
            dt: 1e-3,
            substep: false,
            skip_stability_check: false,
        }
    }
}

/// What [`Simulation::measure`] finds in one pass at the start of a sub-step: kinetic energy
/// and gravity potential of all vertices and of the free ones (J), and the first vertex whose
/// internal force is not finite.
#[derive(Debug, Clone, Copy, Default)]
struct Measured {
    kinetic: Real,
    gravity: Real,
    free_kinetic: Real,
    free_gravity: Real,
    bad_force: Option<usize>,
}

impl Measured {
    /// Adds vertex i (mass m, position and velocity `(r, v)`, internal force `f`, free unless
    /// pinned) under gravity acceleration `g`, in index order.
    #[inline(always)]
    fn add(&mut self, i: usize, m: Real, (r, v): (&Point3, &Vec3), f: &Vec3, g: Vec3, free: bool) {
        let k = 0.5 * m * v.norm_squared();
        let p = -(m * g.dot(&r.coords));
        self.kinetic += k;
        self.gravity += p;
        if free {
            self.free_kinetic += k;
            self.free_gravity += p;
        }
        if self.bad_force.is_none() && !f.iter().all(|c| c.is_finite()) {
            self.bad_force = Some(i);
        }
    }
}

/// Steps between two renewals of the stable-step estimate when sub-stepping is on.
pub const RECHECK_INTERVAL: u64 = 100;

/// Power iterations of a renewal (warm-started from the last dominant mode).
const RECHECK_ITERATIONS: usize = 12;

/// Safety factor on the estimated critical step: sub-steps are at most `SAFETY × dt_crit`.
const SAFETY: Real = 0.9;

/// Preallocated buffers of the stable-step renewal (present only with sub-stepping on).
#[derive(Debug, Clone)]
struct Renewal {
    /// The last dominant mode of M⁻¹K (warm start of the next renewal).
    mode: Vec<Vec3>,
    base: Vec<Point3>,
    plus: Vec<Vec3>,
    image: Vec<Vec3>,
}

impl Renewal {
    /// Buffers for the vertices of `pinned`, the mode set to a deterministic pseudo-random start
    /// vector over the free degrees of freedom (zero at pinned vertices).
    fn new(pinned: &[Option<u32>]) -> Self {
        let n = pinned.len();
        let mode = pinned
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if p.is_some() {
                    Vec3::zeros()
                } else {
                    let s = (i as Real + 1.0) * 0.618_033_988_75;
                    Vec3::new((s * 12.9898).sin(), (s * 78.233).sin(), (s * 37.719).sin())
                }
            })
            .collect();
        Self {
            mode,
            base: vec![Point3::origin(); n],
            plus: vec![Vec3::zeros(); n],
            image: vec![Vec3::zeros(); n],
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
    /// Wall-clock time of each stage, summed over the sub-steps.
    pub timings: StageTimings,
}

/// A simulation: every piece of state in `pub` fields, so callers can borrow what they need
/// (the topology, the rest state, the current geometry) while the bundle owns the buffers.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Connectivity.
    pub topology: MeshTopology,
    /// Rest state and fitting operators.
    pub reference: ReferenceGeometry,
    /// Material.
    pub material: CosseratMaterial,
    /// Current state.
    pub state: State,
    /// Pin groups.
    pub pins: Vec<PinGroup>,
    /// Loads.
    pub loads: Vec<Load>,
    /// The requested step (s).
    pub dt: Real,
    /// Sub-steps per step (1 unless sub-stepping was needed).
    pub substeps: u32,
    /// Critical dt estimated at setup (s), `None` when the check was skipped.
    pub critical_dt: Option<Real>,
    /// Geometry at the current positions (refilled every step).
    pub geometry: StepGeometry,
    /// Internal-force evaluator (stresses and energy densities of the last evaluation).
    pub internal: InternalForces,
    /// Internal nodal forces of the last evaluation (N).
    pub internal_forces: Vec<Vec3>,
    /// Lumped masses m_i = μ A_i (kg).
    pub masses: Vec<Real>,
    pinned: Vec<Option<u32>>,
    /// Non-gravity external nodal forces (N): empty while every load is gravity (sized by the
    /// first step that has another load).
    external: Vec<Vec3>,
    backup: (Vec<Point3>, Vec<Vec3>),
    /// Energy budget of the blow-up check: the free part's mechanical energy at the first step plus
    /// the work supplied since by non-conservative loads and by the pins (`None` before the first
    /// step, so that velocities set by hand after construction are counted).
    budget: Option<Real>,
    /// The last sub-step's pin interval (t_a, t_b) and Σ_pins F_int(t_a)·Δr, whose work entered
    /// the budget at the left end; the next check completes it to the trapezoid rule with the
    /// forces at t_b (so that the budget is second-order accurate in the step).
    pending_pin_work: Option<(Real, Real, Real)>,
    renewal: Option<Box<Renewal>>,
    /// The free part's gravity potential at the first step (the datum of the budget).
    gravity_datum: Option<Real>,
    peak_energy_scale: Real,
    failed: bool,
}

impl Simulation {
    /// Builds a simulation at rest at the mesh's positions (which are the rest shape).
    ///
    /// # Errors
    /// Mesh, rest-state, material or force-scheme errors; invalid pins or loads; a dt that is
    /// not positive, or above the stable estimate without `substep`.
    pub fn try_new(
        mesh: Mesh,
        material: CosseratMaterial,
        pins: Vec<PinGroup>,
        loads: Vec<Load>,
        options: &SimOptions,
    ) -> Result<Self, SimError> {
        material.validate()?;
        if !(options.dt > 0.0 && options.dt.is_finite()) {
            return Err(SimError::InvalidTimeStep { dt: options.dt });
        }
        let Mesh {
            positions,
            topology,
        } = mesh;
        let n = topology.n_vertices();
        let mut reference =
            ReferenceGeometry::new(&topology, &positions, &options.chart, options.estimator)?;
        if options.scheme == ForceScheme::Variational && reference.estimator.jet.is_some() {
            // Jets with variational forces never read the LSQ-1 operator (the paper's
            // Christoffel symbols and divergence): drop it.
            reference.estimator.gradient = None;
        }
        let internal = InternalForces::new(&topology, &reference, options.scheme)?;
        let mut pinned = vec![None; n];
        for (g, group) in pins.iter().enumerate() {
            group
                .motion
                .validate(&format!("pin group `{}`", group.name))?;
            for v in &group.vertices {
                if v.idx() >= n {
                    return Err(SimError::VertexOutOfRange {
                        what: format!("pin group `{}`", group.name),
                        index: v.idx(),
                        n_vertices: n,
                    });
                }
                if let Some(first) = pinned[v.idx()] {
                    return Err(SimError::DoublyPinned {
                        vertex: *v,
                        first: first as usize,
                        second: g,
                    });
                }
                pinned[v.idx()] = Some(g as u32);
            }
        }
        for load in &loads {
            validate_load(load, n)?;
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
            backup: (positions.clone(), vec![Vec3::zeros(); n]),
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
            dt: options.dt,
            substeps: 1,
            critical_dt: None,
            internal,
            masses,
            pinned,
            budget: None,
            pending_pin_work: None,
            renewal: None,
            gravity_datum: None,
            peak_energy_scale: 0.0,
            failed: false,
        };
        if !options.skip_stability_check {
            let mut buffers = Renewal::new(&sim.pinned);
            let critical = sim.power_iteration(&mut buffers, 40);
            sim.critical_dt = Some(critical);
            let safe = SAFETY * critical;
            if options.substep {
                sim.substeps = substeps_for(options.dt, critical);
                sim.renewal = Some(Box::new(buffers));
            } else if options.dt > safe {
                return Err(SimError::TimeStepTooLarge {
                    dt: options.dt,
                    critical,
                    safe,
                });
            }
        }
        sim.evaluate_internal();
        Ok(sim)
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

    fn evaluate_internal(&mut self) -> InternalEnergy {
        self.evaluate_internal_timed(&mut StageTimings::default())
    }

    fn evaluate_internal_timed(&mut self, timings: &mut StageTimings) -> InternalEnergy {
        // The variational scheme runs geometry and forces in one sweep (bitwise the
        // same results as the two calls below).
        if let Some(e) = self.internal.evaluate_blocked(
            &self.reference.estimator,
            &self.reference,
            &self.material,
            &self.state.positions,
            &mut self.geometry,
            &mut self.internal_forces,
            timings,
        ) {
            return e;
        }
        self.reference.estimator.update_timed(
            &self.topology,
            &self.state.positions,
            &mut self.geometry,
            timings,
        );
        self.internal.compute_timed(
            &self.reference,
            &self.material,
            &self.geometry,
            &self.state.positions,
            &mut self.internal_forces,
            timings,
        )
    }

    /// One pass over the vertices for the step's checks and energies (see [`Measured`]), with
    /// gravity acceleration `g`.
    fn measure(&self, g: Vec3) -> Measured {
        let mut out = Measured::default();
        for i in 0..self.masses.len() {
            out.add(
                i,
                self.masses[i],
                (&self.state.positions[i], &self.state.velocities[i]),
                &self.internal_forces[i],
                g,
                self.pinned[i].is_none(),
            );
        }
        out
    }

    /// The sum of the gravity loads' accelerations.
    fn gravity_acceleration(&self) -> Vec3 {
        self.loads
            .iter()
            .filter_map(|l| match l {
                Load::Gravity { acceleration } => Some(*acceleration),
                _ => None,
            })
            .sum()
    }

    /// The non-gravity external nodal forces at time t and the current state into
    /// `self.external` (N); gravity, m_i g, is added in the update itself. Nothing to do (the
    /// buffer stays empty, or is emptied) when every load is gravity.
    fn assemble_external(&mut self, t: Real) {
        if self.loads.iter().all(|l| matches!(l, Load::Gravity { .. })) {
            self.external.clear();
            return;
        }
        // Sized once (the loads are public: one may be added after construction).
        self.external.resize(self.masses.len(), Vec3::zeros());
        let ext = &mut self.external;
        ext.iter_mut().for_each(|f| *f = Vec3::zeros());
        for load in &self.loads {
            match load {
                Load::Gravity { .. } => {}
                Load::Region {
                    vertices,
                    force,
                    start,
                    end,
                    ..
                } => {
                    if t >= *start && t < *end {
                        let total: Real = vertices
                            .iter()
                            .map(|v| self.reference.rest_areas[v.idx()])
                            .sum();
                        for v in vertices {
                            ext[v.idx()] += force * (self.reference.rest_areas[v.idx()] / total);
                        }
                    }
                }
                Load::Wind { velocity, drag } => {
                    for (i, f) in ext.iter_mut().enumerate() {
                        let n = self.geometry.normal(&self.reference.estimator, i);
                        let rel = (velocity - self.state.velocities[i]).dot(&n);
                        if rel.is_finite() {
                            *f += n * (drag * self.reference.rest_areas[i] * rel);
                        }
                    }
                }
            }
        }
    }

    /// Advances by `dt` (in `substeps` sub-steps).
    ///
    /// # Errors
    /// [`SimError::NonFinite`], [`SimError::EnergyBlowUp`] or [`SimError::Collapsed`] naming the
    /// step, time, vertex and term; the state is then left at the last good step (never reset to
    /// the initial state) and further calls return [`SimError::Stopped`].
    pub fn step(&mut self) -> Result<StepReport, SimError> {
        if self.failed {
            return Err(SimError::Stopped {
                step: self.state.step,
            });
        }
        if self.state.step > 0 && self.state.step % RECHECK_INTERVAL == 0 {
            if let Some(mut buffers) = self.renewal.take() {
                let critical = self.power_iteration(&mut buffers, RECHECK_ITERATIONS);
                self.critical_dt = Some(critical);
                self.substeps = substeps_for(self.dt, critical);
                self.renewal = Some(buffers);
            }
        }
        let (t0, step0) = (self.state.time, self.state.step);
        let h = self.dt / Real::from(self.substeps);
        let mut energies = Energies::default();
        let mut degenerate = 0;
        let mut max_speed = 0.0;
        let mut timings = StageTimings::default();
        let step_start = Instant::now();
        let gravity = self.gravity_acceleration();
        for s in 0..self.substeps {
            let t = t0 + h * Real::from(s);
            let internal = self.evaluate_internal_timed(&mut timings);
            degenerate = self.geometry.degenerate.len();
            self.assemble_external(t);
            let has_external = !self.external.is_empty();
            let t1 = t + h;
            // One pass: the measurements at (r_n, v_n) (as `measure`), the backup of the
            // step's start state (first sub-step), and the update to (r_n+1, v_n+1). The checks
            // of r_n run after it; if they fail, `fail` restores the backup, so the state is
            // left at the last good step exactly as if they had run first.
            let mut measured = Measured::default();
            let backup = s == 0;
            let mut work = 0.0;
            let mut pin_dot = 0.0;
            let mut speed2: Real = 0.0;
            let mut bad = None;
            let damping = self.material.damping;
            for i in 0..self.state.positions.len() {
                let r = &mut self.state.positions[i];
                let v = &mut self.state.velocities[i];
                let f = self.internal_forces[i];
                let m = self.masses[i];
                let free = self.pinned[i].is_none();
                measured.add(i, m, (r, v), &f, gravity, free);
                if backup {
                    self.backup.0[i] = *r;
                    self.backup.1[i] = *v;
                }
                match self.pinned[i] {
                    Some(g) => {
                        let target = self.pins[g as usize]
                            .motion
                            .position(&self.reference.rest_positions[i], t1);
                        // Work the pin does on the free part through the internal forces.
                        let d = f.dot(&(target - *r));
                        work -= d;
                        pin_dot += d;
                        *v = (target - *r) / h;
                        *r = target;
                    }
                    None => {
                        let c = damping * self.reference.rest_areas[i];
                        let ext = if has_external {
                            self.external[i]
                        } else {
                            Vec3::zeros()
                        };
                        *v = (*v * m + (f + (gravity * m + ext)) * h) / (m + h * c);
                        let dr = *v * h;
                        *r += dr;
                        // Work of the non-conservative loads (gravity has its potential).
                        work += ext.dot(&dr);
                    }
                }
                let v2 = v.norm_squared();
                speed2 = speed2.max(v2);
                if bad.is_none() {
                    if !r.iter().all(|c| c.is_finite()) {
                        bad = Some((VertexId(i as u32), "position"));
                    } else if !v2.is_finite() {
                        bad = Some((VertexId(i as u32), "velocity"));
                    }
                }
            }
            energies = Energies {
                kinetic: measured.kinetic,
                internal,
                gravity: measured.gravity,
            };
            if let Err(e) = self.check(step0, t, &energies, &measured) {
                return Err(self.fail(e));
            }
            max_speed = speed2.sqrt();
            if let Some((vertex, quantity)) = bad {
                let term = self.term_at(vertex);
                return Err(self.fail(SimError::NonFinite {
                    step: step0,
                    time: t0,
                    vertex,
                    quantity,
                    term,
                }));
            }
            if let Some(b) = self.budget.as_mut() {
                *b += work;
            }
            self.pending_pin_work = self
                .pins
                .iter()
                .any(|p| !matches!(p.motion, PinMotion::Fixed))
                .then_some((t, t1, pin_dot));
            self.state.time = t1;
        }
        self.state.step += 1;
        let inner = timings.geometry + timings.stress + timings.membrane + timings.divergence;
        timings.integration = step_start.elapsed().saturating_sub(inner);
        Ok(StepReport {
            step: self.state.step,
            time: self.state.time,
            substeps: self.substeps,
            energies,
            max_speed,
            degenerate_vertices: degenerate,
            timings,
        })
    }

    fn term_at(&self, vertex: VertexId) -> &'static str {
        let stress = self.vertex_stress(vertex.idx());
        let d = &stress.density;
        if !self
            .external
            .get(vertex.idx())
            .is_none_or(|f| f.iter().all(|c| c.is_finite()))
        {
            "external"
        } else if !d.stretch.is_finite() {
            "stretch"
        } else if !d.bend.is_finite() {
            "bend"
        } else if !d.coupling.is_finite() {
            "coupling"
        } else {
            dominant_term([stress]).map_or("stretch", |(_, t)| t)
        }
    }

    /// Checks the state at the start of a sub-step: finite forces, no collapse, no energy
    /// blow-up.
    fn check(
        &mut self,
        step: u64,
        time: Real,
        e: &Energies,
        measured: &Measured,
    ) -> Result<(), SimError> {
        if let Some(i) = measured.bad_force {
            let vertex = VertexId(i as u32);
            return Err(SimError::NonFinite {
                step,
                time,
                vertex,
                quantity: "force",
                term: self.term_at(vertex),
            });
        }
        // The variational sweep already scanned for collapse; otherwise scan here (same rule).
        let collapsed = self.internal.collapse().unwrap_or_else(|| {
            self.geometry
                .vertices
                .iter()
                .zip(&self.reference.rest.vertices)
                .map(|(g, r)| g.metric.det / r.metric.det)
                .enumerate()
                .find(|(_, ratio)| !(*ratio > 1e-8))
        });
        if let Some((i, ratio)) = collapsed {
            return Err(SimError::Collapsed {
                step,
                time,
                vertex: VertexId(i as u32),
                ratio,
            });
        }
        // The free part's mechanical energy: the pins' own kinetic and potential energy are the
        // driver's business, their work on the free part enters the budget.
        let (kinetic, gravity) = (measured.free_kinetic, measured.free_gravity);
        if let (Some((ta, tb, old)), Some(b)) = (self.pending_pin_work.take(), self.budget.as_mut())
        {
            // Trapezoid rule for the pins' work over [t_a, t_b]: −½ Σ (F(t_a) + F(t_b))·Δr.
            let mut new = 0.0;
            for (i, g) in self.pinned.iter().enumerate() {
                if let Some(g) = g {
                    let m = &self.pins[*g as usize].motion;
                    let p0 = &self.reference.rest_positions[i];
                    let d = m.position(p0, tb) - m.position(p0, ta);
                    new += self.internal_forces[i].dot(&d);
                }
            }
            *b -= 0.5 * (new - old);
        }
        // Gravity potential relative to the first step's (its datum is arbitrary).
        let gravity = gravity - *self.gravity_datum.get_or_insert(gravity);
        let total = kinetic + e.internal.total() + gravity;
        if !total.is_finite() {
            // An energy that overflowed (finite positions, forces of huge magnitude): report
            // it as non-finite, naming the vertex with the largest energy density.
            let (vertex, term) =
                dominant_term(self.vertex_stresses()).unwrap_or((VertexId(0), "stretch"));
            return Err(SimError::NonFinite {
                step,
                time,
                vertex,
                quantity: "energy",
                term,
            });
        }
        let budget = *self.budget.get_or_insert(total);
        // Symplectic Euler's energy is not conserved but oscillates, by up to a factor
        // 1/(1 − (ω h/2)²) for a mode of frequency ω (about 5 for the stiffest mode at
        // 0.9 dt_crit). The slack is therefore the largest energy scale seen *before* this step
        // (so that a runaway cannot widen its own tolerance): a run-away, which grows
        // geometrically, passes it within a few steps; a stable run stays below it.
        let slack = self.peak_energy_scale.max(budget.abs()) + 1e-300;
        let scale = kinetic.max(e.internal.total().abs()).max(gravity.abs());
        self.peak_energy_scale = self.peak_energy_scale.max(scale);
        if total > budget + slack {
            let (vertex, term) =
                dominant_term(self.vertex_stresses()).unwrap_or((VertexId(0), "stretch"));
            return Err(SimError::EnergyBlowUp {
                step,
                time,
                vertex,
                term,
                energy: total,
                budget,
            });
        }
        Ok(())
    }

    fn fail(&mut self, e: SimError) -> SimError {
        self.state.positions.copy_from_slice(&self.backup.0);
        self.state.velocities.copy_from_slice(&self.backup.1);
        self.failed = true;
        e
    }

    /// Estimates the critical explicit step 2/ω_max, with ω_max² = λ_max(M⁻¹K) at the current
    /// state (K = −∂F/∂r over the free degrees of freedom), by `iterations` power iterations with
    /// central directional differences of the internal forces. Deterministic (fixed start
    /// vector). The current state is restored afterwards.
    pub fn estimate_critical_dt(&mut self, iterations: usize) -> Real {
        let mut buffers = Renewal::new(&self.pinned);
        self.power_iteration(&mut buffers, iterations)
    }

    /// [`Self::estimate_critical_dt`] from the start vector `b.mode` (left holding the last
    /// iterate), in the preallocated buffers `b`.
    fn power_iteration(&mut self, b: &mut Renewal, iterations: usize) -> Real {
        let n = self.n_vertices();
        b.base.copy_from_slice(&self.state.positions);
        let scale = self
            .reference
            .rest_areas
            .iter()
            .map(|a| a.sqrt())
            .sum::<Real>()
            / n as Real;
        let eps = 1e-6 * scale;
        let mut lambda = 0.0;
        for _ in 0..iterations {
            let norm = b.mode.iter().map(|v| v.norm_squared()).sum::<Real>().sqrt();
            if !(norm > 0.0) {
                break;
            }
            b.mode.iter_mut().for_each(|v| *v /= norm);
            for i in 0..n {
                self.state.positions[i] = b.base[i] + b.mode[i] * eps;
            }
            self.evaluate_internal();
            b.plus.copy_from_slice(&self.internal_forces);
            for i in 0..n {
                self.state.positions[i] = b.base[i] - b.mode[i] * eps;
            }
            self.evaluate_internal();
            // y = M⁻¹ K x = −M⁻¹ (F(+) − F(−)) / 2ε
            for i in 0..n {
                b.image[i] = if self.pinned[i].is_some() {
                    Vec3::zeros()
                } else {
                    -(b.plus[i] - self.internal_forces[i]) / (2.0 * eps * self.masses[i])
                };
            }
            // Rayleigh quotient in the mass inner product: λ ≈ xᵀ M y / xᵀ M x (M-symmetric
            // for the variational scheme); fall back to |y| for the non-symmetric scheme.
            let num: Real = (0..n)
                .map(|i| self.masses[i] * b.mode[i].dot(&b.image[i]))
                .sum();
            let den: Real = (0..n)
                .map(|i| self.masses[i] * b.mode[i].norm_squared())
                .sum();
            let ynorm = b
                .image
                .iter()
                .map(|v| v.norm_squared())
                .sum::<Real>()
                .sqrt();
            lambda = (num / den).abs().max(ynorm);
            std::mem::swap(&mut b.mode, &mut b.image);
        }
        self.state.positions.copy_from_slice(&b.base);
        self.evaluate_internal();
        if lambda > 0.0 && lambda.is_finite() {
            2.0 / lambda.sqrt()
        } else {
            Real::INFINITY
        }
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
        let pins: usize = self.pins.iter().map(|p| vec_bytes(&p.vertices)).sum();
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
            + vec_bytes(&self.external)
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

/// Sub-steps needed for `dt` against a critical step: ⌈dt / (SAFETY × critical)⌉, at least 1.
fn substeps_for(dt: Real, critical: Real) -> u32 {
    let k = (dt / (SAFETY * critical)).ceil();
    if k.is_finite() && k >= 1.0 {
        k.min(f64::from(u32::MAX)) as u32
    } else {
        1
    }
}

fn validate_load(load: &Load, n: usize) -> Result<(), SimError> {
    let bad = |what: &str, why: &str| {
        Err(SimError::InvalidParameter {
            what: what.to_string(),
            why: why.to_string(),
        })
    };
    match load {
        Load::Gravity { acceleration } => {
            if !acceleration.iter().all(|c| c.is_finite()) {
                return bad("gravity", "acceleration must be finite");
            }
        }
        Load::Region {
            name,
            vertices,
            force,
            start,
            end,
        } => {
            let what = format!("region load `{name}`");
            if vertices.is_empty() {
                return bad(&what, "selects no vertex");
            }
            if let Some(v) = vertices.iter().find(|v| v.idx() >= n) {
                return Err(SimError::VertexOutOfRange {
                    what,
                    index: v.idx(),
                    n_vertices: n,
                });
            }
            if !force.iter().all(|c| c.is_finite()) || !start.is_finite() || end.is_nan() {
                return bad(
                    &what,
                    "force and start must be finite, end finite or infinite",
                );
            }
            if end < start {
                return bad(&what, "end time is before start time");
            }
        }
        Load::Wind { velocity, drag } => {
            if !(velocity.iter().all(|c| c.is_finite()) && drag.is_finite() && *drag >= 0.0) {
                return bad("wind", "velocity must be finite and drag ≥ 0");
            }
        }
    }
    Ok(())
}
