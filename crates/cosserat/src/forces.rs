//! Internal forces of the Cosserat surface: the energy gradient (default) and the paper's
//! covariant divergence.
//!
//! * [`ForceScheme::Variational`] (default; spec §5.4(d)): the discrete energy
//!   ```text
//!   E_h = Σ_f A_f ½ζ C_f(ε_f, ε_f)  +  Σ_i A_i [ ½ξ C(κ_i, κ_i) + φ C(ε_i, κ_i) ]
//!   ```
//!   and its exact nodal forces F = −∂E_h/∂r. The stretching term lives on faces: ε_f is the
//!   exact constant strain of the P1 (constant-strain) triangle, ½(F_fᵀF_f − I) in an
//!   orthonormal frame of the rest triangle, i.e. a 2-D St-Venant–Kirchhoff membrane with
//!   λ = μ = ζ. The bending and coupling terms live on vertices, with the jet estimates ε_i,
//!   κ_i ("nodal-jet energy"). Why faces for stretching: a membrane energy built from vertex
//!   gradients alone has in-plane hourglass modes (measured: the lowest stiffness eigenvalue of
//!   a fixed 12×12 plate was 3e-4 ζ against 0.1 ζ for the lowest physical mode), because a
//!   centred fitted gradient cannot see a period-2 displacement. The P1 membrane sees it. The
//!   jet part of the force is
//!   ```text
//!   F_j = − Σ_{i : j ∈ S_i ∪ {i}} A_i [ N′^αβ_i c^β_ij a_α(i) − M^αβ_i (d^αβ_ij − Γ^γ_αβ(i) c^γ_ij) a_3(i) ]
//!   ```
//!   with `N′_i = ∂W_i/∂ε_i = φ C[κ_i]` (the vertex part only), `M_i = ξ C[κ_i] + φ C[ε_i]`, and
//!   c_ij, d_ij the jet's first- and second-derivative weights (c_ii = −Σ_j c_ij). It
//!   follows from δε_αβ = sym(a_α · δa_β), δa_3 = −a^γ (a_3 · δa_γ) and δb_αβ =
//!   a_3 · (δr_,αβ − Γ^γ_αβ δa_γ), the discrete analogue of the virtual-work derivation of
//!   spec §1.6. Consequences: energy-consistent forces (checked by finite differences),
//!   symmetric stiffness, exact linear and angular momentum balance, and free edges with no
//!   special treatment (traction-free and M_nn = 0 are natural conditions).
//! * [`ForceScheme::PaperDivergence`] (paper §5.3–5.4, spec §3.9 X-form): per vertex N^αβ =
//!   N′^αβ − b^α_γ M^γβ (eq 28), N^3β = M^βα|_α through the chart-free identity (X2), the force
//!   vectors N^β = N^αβ a_α + N^3β a_3 (eq 26), and the force density N^α|_α through (X1), each
//!   derivative by the LSQ-1 one-ring gradient; the nodal force is the density times the dual
//!   area. Kept for reproduction: it has zero-energy and growing modes near fixed boundaries
//!   (spec §5.1–5.2).
//!
//! Units: nodal forces in N (force per vertex, not densities). Energies in J.

use std::time::Instant;

use crate::constitutive::{
    c_apply, curvature_mixed, membrane_resultant, ConstitutiveStress, EnergyDensity, Strain,
};
use crate::diagnostics::{vec_bytes, StageTimings};
use crate::geometry::stencil::JetOperator;
use crate::geometry::stencil::Lanes;
use crate::geometry::{ReferenceGeometry, RestVertex, StepGeometry, VertexGeometry};
use crate::ids::VertexId;
use crate::kernel::{variational_stress, JetGeom, Moduli, RestV};
use crate::material::CosseratMaterial;
use crate::math::{Contravariant2, Mat3, Point3, Real, Vec2, Vec3};
use crate::mesh::MeshTopology;
use crate::parallel::{par_for_each, par_for_each_pair};
use crate::sweep::{MembraneFace, Source, Sweep, SweepData, CHUNK};

/// How internal forces are assembled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ForceScheme {
    /// Exact negative gradient of the discrete jet energy (default; requires the jet estimators).
    #[default]
    Variational,
    /// The paper's covariant divergence of the stress vectors (for reproduction).
    PaperDivergence,
}

impl ForceScheme {
    /// `"variational"` or `"paper"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Variational => "variational",
            Self::PaperDivergence => "paper",
        }
    }
}

/// Area-weighted totals of the internal energy, by term (J).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InternalEnergy {
    /// Σ A_i ½ζ C(ε, ε).
    pub stretch: Real,
    /// Σ A_i ½ξ C(κ, κ).
    pub bend: Real,
    /// Σ A_i φ C(ε, κ).
    pub coupling: Real,
}

impl InternalEnergy {
    /// stretch + bend + coupling.
    #[must_use]
    pub fn total(&self) -> Real {
        self.stretch + self.bend + self.coupling
    }
}

/// Per-vertex strain and stress of the last evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VertexStress {
    /// ε_αβ, κ_αβ (eq 17).
    pub strain: Strain,
    /// N′^αβ, M^αβ (eq 27).
    pub constitutive: ConstitutiveStress,
    /// N^αβ = N′^αβ − b^α_γ M^γβ (eq 28), not symmetric, first index = component.
    pub membrane: Contravariant2,
    /// N^3β = M^βα|_α (eq 28); computed by the paper's scheme only (zero otherwise).
    pub transverse: Vec2,
    /// W per unit rest area, by term (J/m²).
    pub density: EnergyDensity,
}

/// Internal-force evaluator with its preallocated buffers.
#[derive(Debug, Clone)]
pub struct InternalForces {
    scheme: ForceScheme,
    /// Variational: the sweep's structure (faces, own-entry weights, display areas, reaches).
    sweep: SweepData,
    /// Variational: per vertex `[F_x, F_y, F_z, Σ_{f∋j} E_f/3]` of the last evaluation (see
    /// [`crate::sweep`]), reused every step.
    acc: Vec<Lanes>,
    moments: Vec<Mat3>,
    fluxes: Vec<Mat3>,
    /// Paper scheme: per-vertex strain, stress and energy density of the last evaluation (its
    /// divergence reads them). Empty for the variational scheme, whose per-vertex values are
    /// computed on request ([`Self::vertex_stress`]) instead of stored every step.
    stresses: Vec<VertexStress>,
    /// Per-chunk results of the variational sweep, reused every step.
    summaries: Vec<ChunkSummary>,
    /// Whether the sweep runs in parts on the pool or in one part (timed choice).
    thread_choice: ThreadChoice,
    /// The first vertex (index order) whose area ratio a/A is not above 1e-8, with the ratio, as
    /// found by the last variational sweep; `None` when the last evaluation was not one.
    collapse: Option<Option<(usize, Real)>>,
    /// Variational: run the sweep's kernel and scatter apart (see [`Self::set_split_timing`]).
    split_timing: bool,
}

/// Why an internal-force evaluator cannot be built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ForceSetupError {
    /// The variational scheme differentiates the jet fit; the paper's estimators have none.
    #[error("the variational force scheme needs the jet estimators; use estimator = \"jet\" or force scheme \"paper\"")]
    VariationalNeedsJet,
    /// The paper's divergence needs the LSQ-1 gradient operator.
    #[error("the paper's divergence scheme needs the linear gradient operator")]
    MissingGradient,
}

impl InternalForces {
    /// Prepares the evaluator for a rest state.
    ///
    /// # Errors
    /// [`ForceSetupError`] when the scheme does not fit the estimator set.
    pub fn new(
        topo: &MeshTopology,
        reference: &ReferenceGeometry,
        scheme: ForceScheme,
    ) -> Result<Self, ForceSetupError> {
        let n = topo.n_vertices();
        let sweep = match scheme {
            ForceScheme::Variational => {
                let jet = reference
                    .estimator
                    .jet
                    .as_ref()
                    .ok_or(ForceSetupError::VariationalNeedsJet)?;
                let faces: Vec<MembraneFace> = topo
                    .faces()
                    .iter()
                    .map(|f| {
                        let [p0, p1, p2] = f.map(|v| reference.rest_positions[v.idx()]);
                        let (e1, e2) = (p1 - p0, p2 - p0);
                        // Orthonormal frame of the rest triangle: t along e1, s = n × t.
                        let n = e1.cross(&e2);
                        let t = e1.normalize();
                        let b = n.normalize().cross(&t);
                        let d =
                            crate::math::Mat2::new(e1.dot(&t), e2.dot(&t), e1.dot(&b), e2.dot(&b));
                        MembraneFace {
                            corners: f.map(|v| v.0),
                            rest_inverse: d.try_inverse().unwrap_or_else(crate::math::Mat2::zeros),
                            rest_area: 0.5 * n.norm(),
                        }
                    })
                    .collect();
                SweepData::new(n, jet, faces)
            }
            ForceScheme::PaperDivergence => {
                if reference.estimator.gradient.is_none() {
                    return Err(ForceSetupError::MissingGradient);
                }
                SweepData::default()
            }
        };
        // Each scheme allocates only the buffers it uses.
        let (variational, paper) = match scheme {
            ForceScheme::Variational => (n, 0),
            ForceScheme::PaperDivergence => (0, n),
        };
        Ok(Self {
            scheme,
            sweep,
            acc: vec![[0.0; 4]; variational],
            moments: vec![Mat3::zeros(); paper],
            fluxes: vec![Mat3::zeros(); paper],
            stresses: vec![VertexStress::default(); paper],
            summaries: vec![ChunkSummary::default(); variational.div_ceil(CHUNK)],
            thread_choice: ThreadChoice::default(),
            collapse: None,
            split_timing: false,
        })
    }

    /// The scheme in use.
    #[must_use]
    pub fn scheme(&self) -> ForceScheme {
        self.scheme
    }

    /// A diagnostic for the stage breakdown (`cosserat bench`): when on, the variational sweep
    /// runs the four-vertex kernel (jet geometry, stresses, H) and the scatter of the jet terms
    /// of each 64 sources one after the other and times them apart ([`StageTimings::geometry`]
    /// and [`StageTimings::divergence`]); when off (the default), each source's scatter follows
    /// its batch's kernel and the kernel's time includes it. The results are bitwise the same
    /// either way; the split sweep is a few ns per vertex slower (the two phases no longer
    /// overlap in the core).
    pub fn set_split_timing(&mut self, on: bool) {
        self.split_timing = on;
    }

    /// Strain, stress and energy density of vertex `i` at the last evaluation, whose geometry is
    /// `geometry` (the simulation's [`crate::sim::Simulation::vertex_stress`] passes its own).
    /// The paper scheme stores them; the variational scheme computes them here from the vertex's
    /// geometry with the step's kernel (bitwise the step's values), its displayed stretching
    /// density being the faces' energy shared out to the vertex per barycentric area,
    /// (Σ_{f∋i} E_f/3) / Σ_{f∋i} A_f/3: the A_f-weighted mean of its faces' densities (a
    /// division by the Voronoi area instead would alternate between valence-4 and valence-8
    /// vertices of the paper's grid, where the two areas differ).
    ///
    /// # Panics
    /// When `i` is out of range or no evaluation ran yet.
    #[must_use]
    pub fn vertex_stress(
        &self,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        geometry: &StepGeometry,
        i: usize,
    ) -> VertexStress {
        match self.scheme {
            ForceScheme::PaperDivergence => self.stresses[i],
            ForceScheme::Variational => {
                let g = geometry.vertex(&reference.estimator, i);
                let s = variational_stress(
                    Moduli::of(material),
                    &JetGeom::from_vertex_geometry(&g),
                    &RestV::from_rest(&reference.rest.vertices[i]),
                    reference.rest_areas[i],
                );
                let share = self.acc[i][3];
                s.to_vertex_stress(share / self.sweep.share_areas[i])
            }
        }
    }

    /// The collapse scan of the last variational sweep (see the `collapse` field).
    pub(crate) fn collapse(&self) -> Option<Option<(usize, Real)>> {
        self.collapse
    }

    /// Bytes held by the evaluator's buffers (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let d = &self.sweep;
        vec_bytes(&d.faces)
            + vec_bytes(&d.neg_centre)
            + vec_bytes(&d.share_areas)
            + vec_bytes(&d.reach)
            + vec_bytes(&d.back)
            + vec_bytes(&d.face_reach)
            + vec_bytes(&d.face_back)
            + vec_bytes(&self.acc)
            + vec_bytes(&self.moments)
            + vec_bytes(&self.fluxes)
            + vec_bytes(&self.stresses)
            + vec_bytes(&self.summaries)
    }

    /// Evaluates strains, stresses, energies and the internal nodal forces at `positions`, whose
    /// per-vertex `geometry` must already be updated. `forces` (one entry per vertex,
    /// N) is overwritten. Returns the area-weighted energy by term.
    pub fn compute(
        &mut self,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        geometry: &StepGeometry,
        positions: &[Point3],
        forces: &mut [Vec3],
    ) -> InternalEnergy {
        self.compute_timed(
            reference,
            material,
            geometry,
            positions,
            forces,
            &mut StageTimings::default(),
        )
    }

    /// [`Self::compute`], adding the time of its stages to `timings` (`stress`, `membrane`,
    /// `divergence`).
    pub(crate) fn compute_timed(
        &mut self,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        geometry: &StepGeometry,
        positions: &[Point3],
        forces: &mut [Vec3],
        timings: &mut StageTimings,
    ) -> InternalEnergy {
        let start = Instant::now();
        let rest = &reference.rest.vertices;
        let areas = &reference.rest_areas;
        match self.scheme {
            ForceScheme::Variational => {
                // The sweep with the stored geometry (bitwise the values the step's own
                // estimate gives, see `evaluate_blocked`).
                let jet = reference
                    .estimator
                    .jet
                    .as_ref()
                    .expect("checked in InternalForces::new");
                let threads = crate::parallel::current_threads();
                let parts = if threads > 1 && positions.len() >= PARALLEL_MIN_VERTICES {
                    threads
                } else {
                    1
                };
                let (e, _) = self.sweep_into(
                    jet,
                    reference,
                    material,
                    positions,
                    Source::Stored(&geometry.vertices),
                    parts,
                    forces,
                    timings,
                );
                // (`sweep_into` adds the time of every phase to `timings`.)
                return e;
            }
            ForceScheme::PaperDivergence => {
                // Pass 1: strains, stresses, densities (independent per vertex).
                par_for_each(&mut self.stresses, |i, s| {
                    vertex_stress(material, &geometry.vertices[i], &rest[i], s);
                });
                timings.stress += start.elapsed();
                let start = Instant::now();
                self.paper(reference, geometry, forces);
                timings.divergence += start.elapsed();
            }
        }
        let start = Instant::now();
        let mut e = InternalEnergy::default();
        // Partial sums per chunk of CHUNK vertices, then over the chunks in order.
        for (s, a) in self.stresses.chunks(CHUNK).zip(areas.chunks(CHUNK)) {
            let mut part = InternalEnergy::default();
            for (s, a) in s.iter().zip(a) {
                part.stretch += a * s.density.stretch;
                part.bend += a * s.density.bend;
                part.coupling += a * s.density.coupling;
            }
            e.stretch += part.stretch;
            e.bend += part.bend;
            e.coupling += part.coupling;
        }
        timings.stress += start.elapsed();
        e
    }

    /// Runs the variational sweep ([`crate::sweep`]) in `parts` parts with the geometry from
    /// `source`: forces into `forces`, the accumulators and chunk summaries into the
    /// evaluator's buffers; adds the phase times to `timings` (geometry: jet geometry, stresses
    /// and the scatter of the jet terms; membrane: the faces; divergence: the final assembly;
    /// with several parts, the wall time split in the first part's proportions). Returns the
    /// energies and the first collapsed vertex.
    #[allow(clippy::too_many_arguments)]
    fn sweep_into(
        &mut self,
        jet: &JetOperator,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        positions: &[Point3],
        source: Source<'_>,
        parts: usize,
        forces: &mut [Vec3],
        timings: &mut StageTimings,
    ) -> (InternalEnergy, Option<(usize, Real)>) {
        let start = Instant::now();
        let sweep = Sweep {
            jet,
            data: &self.sweep,
            moduli: Moduli::of(material),
            rest: &reference.rest.vertices,
            areas: &reference.rest_areas,
            positions,
            source,
            split: self.split_timing,
        };
        let p = sweep.run(parts, &mut self.acc, forces, &mut self.summaries);
        let wall = start.elapsed();
        let part0 = p.kernel + p.scatter + p.faces + p.finish;
        let share = |d: std::time::Duration| {
            if parts == 1 || part0.is_zero() {
                d
            } else {
                wall.mul_f64(d.as_secs_f64() / part0.as_secs_f64())
            }
        };
        timings.geometry += share(p.kernel);
        timings.membrane += share(p.faces);
        timings.divergence += share(p.scatter + p.finish);
        let t = Instant::now();
        let mut e = InternalEnergy::default();
        let mut collapse = None;
        for sum in &self.summaries {
            e.stretch += sum.stretch;
            e.bend += sum.bend;
            e.coupling += sum.coupling;
            if collapse.is_none() {
                collapse = sum.collapse;
            }
        }
        timings.stress += t.elapsed();
        (e, collapse)
    }

    /// The geometry update ([`crate::geometry::Estimator::update`]) and [`Self::compute`] of the
    /// variational scheme in one sweep ([`crate::sweep`]): jet geometry, stresses and the
    /// scatter of the jet terms in one pass over the vertices, four per SIMD register, then the
    /// membrane faces; nothing per vertex is stored but the force accumulators. The results are
    /// bitwise those of the two calls, and of any thread count: the sweep runs in one part or
    /// in one part per thread (at least [`PARALLEL_MIN_VERTICES`] vertices, by
    /// [`ThreadChoice`]), with the same results. Returns `None` (and does nothing) for the
    /// paper's scheme or estimator set.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn evaluate_blocked(
        &mut self,
        estimator: &crate::geometry::Estimator,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        positions: &[Point3],
        geometry: &mut StepGeometry,
        forces: &mut [Vec3],
        timings: &mut StageTimings,
    ) -> Option<InternalEnergy> {
        self.collapse = None;
        if self.scheme != ForceScheme::Variational {
            return None;
        }
        let t0 = Instant::now();
        let jet = estimator.jet_prepare(positions, geometry)?;
        let (padded, degenerate) = geometry.jet_parts();
        timings.geometry += t0.elapsed();
        let n = padded.len();
        let threads = crate::parallel::current_threads();
        let parallel =
            threads > 1 && n >= PARALLEL_MIN_VERTICES && self.thread_choice.parallel_next(threads);
        let parts = if parallel { threads } else { 1 };
        let (e, collapse) = self.sweep_into(
            jet,
            reference,
            material,
            positions,
            Source::Padded(padded),
            parts,
            forces,
            timings,
        );
        for (c, sum) in self.summaries.iter().enumerate() {
            if sum.degenerate {
                // Rare: list the chunk's degenerate vertices (the scalar kernel, bitwise the
                // batch's values).
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    if crate::geometry::estimator::jet_geometry_at(jet, padded, i).is_degenerate() {
                        degenerate.push(VertexId(i as u32));
                    }
                }
            }
        }
        self.collapse = Some(collapse);
        if threads > 1 && n >= PARALLEL_MIN_VERTICES {
            self.thread_choice.record(parallel, t0.elapsed());
        }
        Some(e)
    }

    fn paper(
        &mut self,
        reference: &ReferenceGeometry,
        geometry: &StepGeometry,
        forces: &mut [Vec3],
    ) {
        let grad = reference
            .estimator
            .gradient
            .as_ref()
            .expect("checked in InternalForces::new");
        let verts = &geometry.vertices;
        // MM_i = a M aᵀ (3×3, chart-free moment tensor, spec §3.8 X).
        {
            let stresses = &self.stresses;
            par_for_each(&mut self.moments, |i, mm| {
                let t = verts[i].frame.tangents;
                *mm = t * stresses[i].constitutive.bending.0 * t.transpose();
            });
        }
        // N^3β = a^β · Σ_γ [Σ_j c^γ_ij (MM_j − MM_i)] a^γ, then T_i = Σ_β N^β ⊗ a_β.
        {
            let moments = &self.moments;
            let stresses = &mut self.stresses;
            let fluxes = &mut self.fluxes;
            par_for_each_pair(stresses, fluxes, |i, s, flux| {
                let g = &verts[i];
                let dual = g.frame.dual(&g.metric);
                let (nb, w) = grad.stencil(i);
                let mut d = Vec3::zeros();
                let mut dm = [Mat3::zeros(); 2];
                for (j, c) in nb.iter().zip(w) {
                    let diff = moments[j.idx()] - moments[i];
                    dm[0] += diff * c[0];
                    dm[1] += diff * c[1];
                }
                for gam in 0..2 {
                    d += dm[gam] * dual.column(gam);
                }
                let n3 = Vec2::new(dual.column(0).dot(&d), dual.column(1).dot(&d));
                s.transverse = n3;
                let nab = s.membrane.0;
                let a = g.frame.tangents;
                let mut tt = Mat3::zeros();
                for beta in 0..2 {
                    let nvec = a.column(0) * nab[(0, beta)]
                        + a.column(1) * nab[(1, beta)]
                        + g.frame.normal * n3[beta];
                    tt += nvec * a.column(beta).transpose();
                }
                *flux = tt;
            });
        }
        // f_i = Σ_γ [Σ_j c^γ_ij (T_j − T_i)] a^γ(i) (= N^α|_α, identity X1); F_i = f_i A_i.
        let fluxes = &self.fluxes;
        let areas = &reference.rest_areas;
        par_for_each(forces, |i, f| {
            let g = &verts[i];
            let dual = g.frame.dual(&g.metric);
            let (nb, w) = grad.stencil(i);
            let mut dt = [Mat3::zeros(); 2];
            for (j, c) in nb.iter().zip(w) {
                let diff = fluxes[j.idx()] - fluxes[i];
                dt[0] += diff * c[0];
                dt[1] += diff * c[1];
            }
            *f = (dt[0] * dual.column(0) + dt[1] * dual.column(1)) * areas[i];
        });
    }
}

/// Meshes with fewer vertices run the variational sweep in one part on the calling thread,
/// whatever the pool size. Measured with `cosserat bench` on a 2-core machine: at 40×40 and
/// 80×80 (6561 vertices) two parts on two threads were no faster than one (each part is then a
/// few hundred µs or less, comparable to waking the second thread and to the parts' halos),
/// while at 160×160 (25921) they were 1.6× faster.
pub const PARALLEL_MIN_VERTICES: usize = 10_000;

/// The timed choice between running the variational sweep on the thread pool and on the calling
/// thread alone, for meshes of at least [`PARALLEL_MIN_VERTICES`] vertices in a pool of several
/// threads. The results are bitwise the same either way (see
/// [`InternalForces::evaluate_blocked`]), so the choice only affects speed: on a machine whose
/// cores are shared with other work, or whose memory bandwidth one core already saturates, the
/// pool can be slower than one thread, and this keeps "more threads" from ever costing much.
///
/// Protocol: the first [`Self::TRIALS`] sweeps after the pool size changes alternate between
/// the two modes; then the mode with the smaller recorded time runs, each mode's time being the
/// fastest of the last [`Self::KEPT`] sweeps measured in it (other work on the machine only
/// ever makes a sweep slower, so the fastest recent one is the least disturbed); every
/// [`Self::RETRY`] sweeps the other mode runs once, so that a change of conditions is noticed.
#[derive(Debug, Clone, Copy, Default)]
struct ThreadChoice {
    /// The pool size the times belong to (0: none yet).
    threads: usize,
    /// Sweeps since the pool size was last seen to change.
    sweeps: u32,
    /// The last [`Self::KEPT`] sweep times on the pool and on one thread (ring buffers, `None`:
    /// not measured yet), and where each writes next.
    parallel: [Option<std::time::Duration>; ThreadChoice::KEPT],
    serial: [Option<std::time::Duration>; ThreadChoice::KEPT],
    next: (usize, usize),
}

impl ThreadChoice {
    /// Alternating trial sweeps after a change of pool size.
    const TRIALS: u32 = 6;
    /// One sweep in the other mode every this many.
    const RETRY: u32 = 32;
    /// Sweep times kept per mode.
    const KEPT: usize = 3;

    /// Whether the next sweep in a pool of `threads` threads runs in parallel.
    fn parallel_next(&mut self, threads: usize) -> bool {
        if threads != self.threads {
            *self = Self {
                threads,
                ..Self::default()
            };
        }
        let k = self.sweeps;
        self.sweeps = self.sweeps.wrapping_add(1);
        if k < Self::TRIALS {
            return k % 2 == 0;
        }
        let best = |t: &[Option<std::time::Duration>]| t.iter().flatten().min().copied();
        let faster = match (best(&self.parallel), best(&self.serial)) {
            (Some(p), Some(s)) => p <= s,
            _ => true,
        };
        if k % Self::RETRY == 0 {
            !faster
        } else {
            faster
        }
    }

    /// Records the time of a sweep run in parallel or not.
    fn record(&mut self, parallel: bool, t: std::time::Duration) {
        let (ring, next) = if parallel {
            (&mut self.parallel, &mut self.next.0)
        } else {
            (&mut self.serial, &mut self.next.1)
        };
        ring[*next] = Some(t);
        *next = (*next + 1) % Self::KEPT;
    }
}

/// What one chunk of [`CHUNK`] vertices of the variational sweep reports, computed by the part
/// that owns the chunk: the partial energy sums over its vertices in index order (J: Σ A_i W_i
/// of bending and coupling, Σ_j Σ_{f∋j} E_f/3 of stretching), whether any of its vertices is
/// degenerate, and its first vertex whose area ratio a/A is not above 1e-8, with the ratio.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ChunkSummary {
    pub bend: Real,
    pub coupling: Real,
    pub stretch: Real,
    pub degenerate: bool,
    pub collapse: Option<(usize, Real)>,
}

impl ChunkSummary {
    /// Adds vertex i to the summary: whether it is degenerate, its area ratio a/A, and its
    /// rest-area-weighted bending and coupling energies A_i W_i (J). The vertices of a chunk
    /// are added in index order.
    #[inline(always)]
    pub(crate) fn add(
        &mut self,
        i: usize,
        degenerate: bool,
        ratio: Real,
        bend: Real,
        coupling: Real,
    ) {
        self.degenerate |= degenerate;
        // The simulation's collapse check, while the vertex is in registers.
        if self.collapse.is_none() && !(ratio > 1e-8) {
            self.collapse = Some((i, ratio));
        }
        self.bend += bend;
        self.coupling += coupling;
    }
}

impl Moduli {
    /// ζ, ξ, φ of `material`.
    #[inline]
    pub(crate) fn of(material: &CosseratMaterial) -> Self {
        Self {
            zeta: material.stretch,
            xi: material.bend,
            phi: material.coupling,
        }
    }
}

/// Strains, constitutive and membrane resultants and energy densities at one vertex into `s`
/// (its `transverse` set to zero); returns C[κ], which the variational scheme reuses.
#[inline(always)]
fn vertex_stress(
    material: &CosseratMaterial,
    g: &VertexGeometry,
    r: &RestVertex,
    s: &mut VertexStress,
) -> Contravariant2 {
    let strain =
        Strain::from_geometry(&g.metric.lower, &g.curvature, &r.metric.lower, &r.curvature);
    let ai = &r.metric.upper;
    // C[ε] and C[κ] once: N′ = ζC[ε] + φC[κ], M = ξC[κ] + φC[ε], and the densities
    // ½ζ ε:C[ε], ½ξ κ:C[κ], φ ε:C[κ] (the same operations as `constitutive` and
    // `energy_density`).
    let ce = c_apply(ai, &strain.stretch);
    let ck = c_apply(ai, &strain.bend);
    let c = ConstitutiveStress {
        effective_membrane: material.stretch * ce + material.coupling * ck,
        bending: material.bend * ck + material.coupling * ce,
    };
    let b_mixed = curvature_mixed(&g.metric.upper, &g.curvature);
    s.strain = strain;
    s.constitutive = c;
    s.membrane = membrane_resultant(&c.effective_membrane, &b_mixed, &c.bending);
    s.transverse = Vec2::zeros();
    s.density = EnergyDensity {
        stretch: 0.5 * material.stretch * strain.stretch.contract(&ce),
        bend: 0.5 * material.bend * strain.bend.contract(&ck),
        coupling: material.coupling * strain.stretch.contract(&ck),
    };
    ck
}

/// The vertex whose energy density is largest, with the dominant term's name (for blow-up
/// reports): `(vertex, "stretch" | "bend" | "coupling")`.
#[must_use]
pub fn dominant_term(
    stresses: impl IntoIterator<Item = VertexStress>,
) -> Option<(VertexId, &'static str)> {
    let mut best: Option<(usize, Real, EnergyDensity)> = None;
    for (i, s) in stresses.into_iter().enumerate() {
        let d = s.density;
        let mag = d.stretch.abs() + d.bend.abs() + d.coupling.abs();
        let mag = if mag.is_nan() { Real::INFINITY } else { mag };
        if best.is_none_or(|(_, m, _)| mag > m) {
            best = Some((i, mag, d));
        }
    }
    best.map(|(i, _, d)| {
        let term = if !d.stretch.is_finite()
            || (d.stretch.abs() >= d.bend.abs() && d.stretch.abs() >= d.coupling.abs())
        {
            "stretch"
        } else if !d.bend.is_finite() || d.bend.abs() >= d.coupling.abs() {
            "bend"
        } else {
            "coupling"
        };
        (VertexId(i as u32), term)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{EstimatorOptions, JetStencil, MaterialChart};
    use crate::mesh::build::{irregular_square, paper_grid};

    /// The owner-computes sweep gives the same bits for every number of parts (the parts'
    /// boundaries, and with them the halo sources and faces, move with the count), fused or
    /// split, on the paper's grid and on an irregular mesh, deformed so that every term is
    /// non-zero.
    #[test]
    fn the_sweep_is_bitwise_the_same_for_any_number_of_parts() {
        for grid in [true, false] {
            let (lo, hi) = (crate::Vec2::new(0.0, 0.0), crate::Vec2::new(1.0, 1.0));
            let g = if grid {
                paper_grid(30, lo, hi)
            } else {
                irregular_square(30, lo, hi, 5)
            };
            let mesh = crate::Mesh::try_new(g.positions, &g.faces).unwrap();
            let options = EstimatorOptions {
                stencil: JetStencil::TwoRing,
                ..EstimatorOptions::default()
            };
            let chart = MaterialChart::Global(g.material.unwrap());
            let reference =
                ReferenceGeometry::new(&mesh.topology, &mesh.positions, &chart, options).unwrap();
            let mut internal =
                InternalForces::new(&mesh.topology, &reference, ForceScheme::Variational).unwrap();
            let material = CosseratMaterial {
                coupling: 1e-3,
                ..CosseratMaterial::paper_set_a()
            };
            let positions: Vec<Point3> = mesh
                .positions
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    let k = k as Real;
                    Point3::new(
                        1.05 * p.x + 1e-3 * (0.7 * k).sin(),
                        0.98 * p.y,
                        0.1 * (3.0 * p.x).sin() * p.y + 1e-3 * (1.3 * k).cos(),
                    )
                })
                .collect();
            let mut geometry = StepGeometry::default();
            let jet = reference.estimator.jet.as_ref().unwrap();
            let run = |internal: &mut InternalForces, geometry: &mut StepGeometry, parts, split| {
                internal.set_split_timing(split);
                let mut forces = vec![Vec3::zeros(); positions.len()];
                reference.estimator.jet_prepare(&positions, geometry);
                let (e, collapse) = internal.sweep_into(
                    jet,
                    &reference,
                    &material,
                    &positions,
                    Source::Padded(geometry.jet_parts().0),
                    parts,
                    &mut forces,
                    &mut StageTimings::default(),
                );
                let mut bits: Vec<u64> = forces.iter().flatten().map(|c| c.to_bits()).collect();
                bits.extend(internal.acc.iter().map(|x| x[3].to_bits()));
                bits.extend([e.stretch, e.bend, e.coupling].map(Real::to_bits));
                assert!(collapse.is_none());
                assert!(e.stretch > 0.0 && e.bend > 0.0 && e.coupling != 0.0);
                bits
            };
            let one = run(&mut internal, &mut geometry, 1, false);
            for parts in [1, 2, 3, 5, 7, 16] {
                for split in [false, true] {
                    assert!(
                        one == run(&mut internal, &mut geometry, parts, split),
                        "grid={grid}, {parts} parts, split={split}"
                    );
                }
            }
        }
    }
}
