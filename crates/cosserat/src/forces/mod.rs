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
//!   The sweep is `variational` (crate-private): its per-vertex kernel (`variational::kernel`), the scatter
//!   (`variational::scatter`), the P1 faces (`variational::membrane`) and the schedule that
//!   makes the results bitwise the same for any thread count (`variational::sweep`).
//! * [`ForceScheme::PaperDivergence`] (`paper`; paper §5.3–5.4, spec §3.9 X-form): per vertex N^αβ =
//!   N′^αβ − b^α_γ M^γβ (eq 28), N^3β = M^βα|_α through the chart-free identity (X2), the force
//!   vectors N^β = N^αβ a_α + N^3β a_3 (eq 26), and the force density N^α|_α through (X1), each
//!   derivative by the LSQ-1 one-ring gradient; the nodal force is the density times the dual
//!   area. Kept for reproduction: it has zero-energy and growing modes near fixed boundaries
//!   (spec §5.1–5.2).
//!
//! Units: nodal forces in N (force per vertex, not densities). Energies in J.

pub mod fold;
pub mod hessian;
mod paper;
mod threads;
pub(crate) mod variational;

use crate::constitutive::law::{General, Moduli, RestV};
use crate::diagnostics::{self, vec_bytes, Stage};
use crate::geometry::stencil::{JetOperator, Lanes};
use crate::geometry::{Estimator, ReferenceGeometry, StepGeometry};
use crate::ids::FaceId;
use crate::ids::VertexId;
use crate::material::{CosseratMaterial, MaterialError, WarpSite};
use crate::math::{Point3, Real, Vec3};
use crate::mesh::MeshTopology;

use crate::constitutive::EnergyDensity;
pub use crate::constitutive::VertexStress;

use paper::PaperBuffers;
use threads::ThreadChoice;
use variational::kernel::variational_stress;
use variational::{
    ChunkSummary, LawChoice, MembraneFace, Outputs, Source, Sweep, SweepData, CHUNK,
};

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

/// Where the variational scheme's stretching energy ½Φ(ε, ε) is evaluated (docs/method.md
/// §3.6).
///
/// The P1 faces lock: a smooth near-isometric deformation (a wrinkle, a drape fold) has in a
/// constant-strain triangle whose corners do not lie along its contour lines a spurious strain
/// of first order in the edge length h, which a membrane-stiff sheet pays for at ζ h² against
/// a bending gain at ξ. The jet's vertex strains ε_i = ½(a_αβ − A_αβ), with a_α the dual-cell
/// averages (1/A_i)∮ r ν_α ds of the face fits (rows 0–1 of the default operator), are exact
/// on quadratic fields (at the cell's centroid), so that error is of higher order; their
/// weighted column sums telescope, so a uniform stress gives no force away from the boundary;
/// and the face fits interpolate their corners, so no in-plane mode but the rigid ones is
/// free of energy (tests/it/membrane.rs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Membrane {
    /// E_s = Σ_f A_f ½Φ(ε_f, ε_f) on the P1 faces (the default; the scheme of §3).
    #[default]
    Faces,
    /// E_s = (1 − β) Σ_i A_i ½Φ(ε_i, ε_i) + β Σ_f A_f ½Φ(ε_f, ε_f): the vertex strains of the
    /// jet with the rest areas A_i, and the share `faces` = β of the P1 faces (0 ≤ β < 1).
    Jet {
        /// β, the P1 faces' share of Φ (dimensionless, 0 ≤ β < 1; 0: the vertex strains
        /// alone).
        faces: Real,
    },
}

impl Membrane {
    /// Whether the parameters are admissible (`Jet`: 0 ≤ β < 1).
    #[must_use]
    pub fn is_valid(&self) -> bool {
        match *self {
            Self::Faces => true,
            Self::Jet { faces } => (0.0..1.0).contains(&faces),
        }
    }

    /// `"faces"` or `"jet"`.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Faces => "faces",
            Self::Jet { .. } => "jet",
        }
    }

    /// The P1 faces' share β of Φ (1 for [`Membrane::Faces`]).
    #[must_use]
    pub fn face_share(&self) -> Real {
        match *self {
            Self::Faces => 1.0,
            Self::Jet { faces } => faces,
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
    /// Σ_i k A_i g(ρ_i), the fold barrier ([`fold`]) over the vertices where it acts (0 where
    /// no vertex cell is folded, and always with the paper's scheme).
    pub fold: Real,
}

impl InternalEnergy {
    /// stretch + bend + coupling (+ fold, where the fold barrier acts).
    #[must_use]
    pub fn total(&self) -> Real {
        let e = self.stretch + self.bend + self.coupling;
        if self.fold != 0.0 {
            e + self.fold
        } else {
            e
        }
    }
}

/// Internal-force evaluator with its preallocated buffers.
#[derive(Debug, Clone)]
pub struct InternalForces {
    scheme: ForceScheme,
    /// Variational: the sweep's structure (faces, own-entry weights, display areas, reaches).
    sweep: SweepData,
    /// Variational: per vertex `[F_x, F_y, F_z, Σ_{f∋j} E_f/3]` of the last evaluation (see
    /// [`variational`]), reused every step.
    acc: Vec<Lanes>,
    /// Per-chunk results of the variational sweep, reused every step.
    summaries: Vec<ChunkSummary>,
    /// Whether the sweep runs in parts on the pool or in one part (timed choice).
    thread_choice: ThreadChoice,
    /// The first vertex (index order) whose area ratio a/A is not above 1e-8, with the ratio, as
    /// found by the last variational sweep; `None` when the last evaluation was not one.
    collapse: Option<Option<(usize, Real)>>,
    /// Variational: run the sweep's kernel and scatter apart (see [`Self::set_split_timing`]).
    split_timing: bool,
    /// Variational: the fold barrier ([`fold`]; default on, `None` = off).
    fold: Option<fold::FoldBarrier>,
    /// How many vertices the fold barrier acted on at the last variational evaluation.
    folded: usize,
    /// Variational: where the stretching energy is evaluated (default the P1 faces).
    membrane: Membrane,
    /// Paper scheme: its stored per-vertex stresses and divergence buffers (empty for the
    /// variational scheme, whose per-vertex values are computed on request,
    /// [`Self::vertex_stress`]).
    paper: PaperBuffers,
    /// General law (variational): per vertex the material axes `[d^0, d^1, e^0, e^1]`, per face
    /// the warp `[cos θ, sin θ]` in its rest frame, and the warp they were built for
    /// (`Some(None)`: the charts' own axes of an isotropic law; `None`: not built).
    axes: Vec<[Real; 4]>,
    face_axes: Vec<[Real; 2]>,
    axes_for: Option<Option<Vec3>>,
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
    /// The paper's divergence scheme implements the paper's isotropic ν = 1/3 law only.
    #[error("the paper's force scheme supports only the paper's isotropic law (ν = 1/3, no orthotropy); use the variational scheme for other materials")]
    PaperNeedsPaperLaw,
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
        // Each scheme allocates only the buffers it uses.
        let (sweep, variational, paper) = match scheme {
            ForceScheme::Variational => {
                let jet = reference
                    .estimator
                    .jet
                    .as_ref()
                    .ok_or(ForceSetupError::VariationalNeedsJet)?;
                let faces = topo
                    .faces()
                    .iter()
                    .map(|f| MembraneFace::at_rest(f.map(|v| v.0), &reference.rest_positions))
                    .collect();
                (SweepData::new(n, jet, faces), n, PaperBuffers::default())
            }
            ForceScheme::PaperDivergence => {
                if reference.estimator.gradient.is_none() {
                    return Err(ForceSetupError::MissingGradient);
                }
                (SweepData::default(), 0, PaperBuffers::new(n))
            }
        };
        Ok(Self {
            scheme,
            sweep,
            acc: vec![[0.0; 4]; variational],
            summaries: vec![ChunkSummary::default(); variational.div_ceil(CHUNK)],
            thread_choice: ThreadChoice::default(),
            collapse: None,
            split_timing: false,
            fold: Some(fold::FoldBarrier::default()),
            folded: 0,
            membrane: Membrane::Faces,
            paper,
            axes: Vec::new(),
            face_axes: Vec::new(),
            axes_for: None,
        })
    }

    /// Prepares the evaluator for `material` (call it before evaluating a material that is not
    /// the paper's law; [`crate::sim::Simulation`] does): for the general law of the
    /// variational scheme, the material axes of every vertex
    /// ([`crate::constitutive::axes::vertex_axes`]) and the warp of every P1 face in its rest
    /// frame. Nothing to do for the paper's law, or when already prepared for this warp.
    ///
    /// # Errors
    /// [`MaterialError::DegenerateWarp`] naming the first vertex, then the first face, where the
    /// warp is (nearly) normal to the rest sheet.
    pub fn set_material(
        &mut self,
        topo: &MeshTopology,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
    ) -> Result<(), MaterialError> {
        let key = material.orthotropy.map(|o| o.warp);
        if material.is_paper_law()
            || self.scheme != ForceScheme::Variational
            || self.axes_for == Some(key)
        {
            return Ok(());
        }
        let axes = crate::constitutive::axes::vertex_axes(topo, reference, key.as_ref())?;
        self.axes = axes.iter().map(|a| a.to_array()).collect();
        self.face_axes = match &key {
            None => vec![[1.0, 0.0]; self.sweep.faces.len()],
            Some(w) => self
                .sweep
                .faces
                .iter()
                .enumerate()
                .map(|(f, face)| {
                    variational::face_warp(face.corners, &reference.rest_positions, w).map_err(
                        |ratio| MaterialError::DegenerateWarp {
                            site: WarpSite::Face(FaceId(f as u32)),
                            ratio,
                        },
                    )
                })
                .collect::<Result<_, _>>()?,
        };
        self.axes_for = Some(key);
        Ok(())
    }

    /// The tensors of `material` for the sweep.
    ///
    /// # Panics
    /// For a general material that [`Self::set_material`] has not prepared.
    fn law_choice(&self, material: &CosseratMaterial) -> LawChoice {
        if material.is_paper_law() {
            return LawChoice::Paper(Moduli::of(material));
        }
        assert!(
            self.axes_for == Some(material.orthotropy.map(|o| o.warp)),
            "InternalForces: call set_material for a material other than the paper's law"
        );
        LawChoice::General(General::of(material))
    }

    /// The material axes `[d^0, d^1, e^0, e^1]` of vertex `i` (contravariant chart components)
    /// of the last [`Self::set_material`] for a general material; `None` for the paper's law or
    /// before.
    #[must_use]
    pub fn material_axes(&self, i: usize) -> Option<[Real; 4]> {
        self.axes.get(i).copied()
    }

    /// The scheme in use.
    #[must_use]
    pub fn scheme(&self) -> ForceScheme {
        self.scheme
    }

    /// A diagnostic for the stage breakdown (`cosserat bench`): when on, the variational sweep
    /// runs the four-vertex kernel (jet geometry, stresses, H) and the scatter of the jet terms
    /// of each 64 sources one after the other and times them apart (the `geometry` and
    /// `divergence` stages of [`crate::diagnostics::StageTimings`]); when off (the default),
    /// each source's scatter follows its batch's kernel and the kernel's time includes it. The
    /// results are bitwise the same either way; the split sweep is a few ns per vertex slower
    /// (the two phases no longer overlap in the core).
    pub fn set_split_timing(&mut self, on: bool) {
        self.split_timing = on;
    }

    /// Sets the fold barrier of the variational scheme ([`fold`]; `None` turns it off). The
    /// default is [`fold::FoldBarrier::default`]. The paper's scheme has none.
    ///
    /// # Panics
    /// When the parameters are not admissible ([`fold::FoldBarrier::is_valid`]).
    pub fn set_fold_barrier(&mut self, barrier: Option<fold::FoldBarrier>) {
        assert!(
            barrier.is_none_or(|b| b.is_valid()),
            "fold barrier: need 0 < threshold < 1 and 0 < scale"
        );
        self.fold = barrier;
    }

    /// Sets where the variational scheme evaluates the stretching energy ([`Membrane`]; the
    /// default is [`Membrane::Faces`]). The paper's scheme ignores it.
    ///
    /// # Panics
    /// When the parameters are not admissible ([`Membrane::is_valid`]).
    pub fn set_membrane(&mut self, membrane: Membrane) {
        assert!(membrane.is_valid(), "jet membrane: need 0 ≤ β < 1");
        self.membrane = membrane;
    }

    /// Where the variational scheme evaluates the stretching energy.
    #[must_use]
    pub fn membrane(&self) -> Membrane {
        self.membrane
    }

    /// The fold barrier of the variational scheme (`None`: off).
    #[must_use]
    pub fn fold_barrier(&self) -> Option<fold::FoldBarrier> {
        self.fold
    }

    /// The barrier in effect for `material` (k = scale × ζ).
    pub(crate) fn active_fold(&self, material: &CosseratMaterial) -> Option<fold::ActiveBarrier> {
        match self.scheme {
            ForceScheme::Variational => self
                .fold
                .map(|b| fold::ActiveBarrier::new(&b, material.stretch)),
            ForceScheme::PaperDivergence => None,
        }
    }

    /// How many vertices the fold barrier acted on (ρ < ρ₀) at the last variational
    /// evaluation.
    #[must_use]
    pub fn folded_vertices(&self) -> usize {
        self.folded
    }

    /// Strain, stress and energy density of vertex `i` at the last evaluation, whose geometry is
    /// `geometry` (the simulation's [`crate::sim::Simulation::vertex_stress`] passes its own).
    /// The paper scheme stores them; the variational scheme computes them here from the vertex's
    /// geometry with the step's kernel (bitwise the step's values), its displayed stretching
    /// density being the faces' energy shared out to the vertex per barycentric area,
    /// (Σ_{f∋i} E_f/3) / Σ_{f∋i} A_f/3: the A_f-weighted mean of its faces' densities (a
    /// division by the Voronoi area instead would alternate between valence-4 and valence-8
    /// vertices of the paper's grid, where the two areas differ). With the jet membrane the
    /// vertex's own share (1 − β)½Φ(ε_i, ε_i) is added to that of its faces.
    ///
    /// # Panics
    /// When `i` is out of range or no evaluation ran yet, or for a general material not
    /// prepared by [`Self::set_material`].
    #[must_use]
    pub fn vertex_stress(
        &self,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        geometry: &StepGeometry,
        i: usize,
    ) -> VertexStress {
        match self.scheme {
            ForceScheme::PaperDivergence => self.paper.stresses()[i],
            ForceScheme::Variational => {
                let g = geometry.vertex(&reference.estimator, i);
                let (g, r, area) = (
                    crate::geometry::jet::JetGeom::from_vertex_geometry(&g),
                    RestV::from_rest(&reference.rest.vertices[i]),
                    reference.rest_areas[i],
                );
                let s = match self.law_choice(material) {
                    LawChoice::Paper(m) => variational_stress(m, &g, &r, &[0.0; 4], area, false),
                    LawChoice::General(t) => {
                        variational_stress(t, &g, &r, &self.axes[i], area, false)
                    }
                };
                let density = match self.membrane {
                    Membrane::Faces => self.acc[i][3] / self.sweep.share_areas[i],
                    Membrane::Jet { faces } => {
                        (1.0 - faces) * s.law.density[0]
                            + self.acc[i][3] / self.sweep.share_areas[i]
                    }
                };
                s.law.to_vertex_stress(density)
            }
        }
    }

    /// Per face `[cos θ, sin θ]` of the warp in the face's rest frame (general law; empty for
    /// the paper's law).
    pub(crate) fn face_axes(&self) -> &[[Real; 2]] {
        &self.face_axes
    }

    /// The P1 membrane faces of the variational scheme (empty for the paper's).
    pub(crate) fn membrane_faces(&self) -> &[variational::MembraneFace] {
        &self.sweep.faces
    }

    /// The collapse scan of the last variational sweep (see the `collapse` field).
    pub(crate) fn collapse(&self) -> Option<Option<(usize, Real)>> {
        self.collapse
    }

    /// Bytes held by the evaluator's buffers (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.sweep.heap_bytes()
            + vec_bytes(&self.acc)
            + self.paper.heap_bytes()
            + vec_bytes(&self.summaries)
    }

    /// Evaluates strains, stresses, energies and the internal nodal forces at `positions`, whose
    /// per-vertex `geometry` must already be updated ([`Estimator::update`]). `forces` (one
    /// entry per vertex, N) is overwritten. Returns the area-weighted energy by term. Timed
    /// stages (when the simulation's timing is on): `stress`, `membrane`, `divergence`.
    ///
    /// # Panics
    /// For a material other than the paper's law not prepared by [`Self::set_material`], or
    /// with the paper's scheme.
    pub fn compute(
        &mut self,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        geometry: &StepGeometry,
        positions: &[Point3],
        forces: &mut [Vec3],
    ) -> InternalEnergy {
        match self.scheme {
            ForceScheme::Variational => {
                // The sweep with the stored geometry (bitwise the values the step's own
                // estimate gives, see `evaluate_fused`).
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
                let source = Source::Stored(&geometry.vertices);
                let (e, _) =
                    self.sweep_into(jet, reference, material, positions, source, parts, forces);
                e
            }
            ForceScheme::PaperDivergence => {
                assert!(
                    material.is_paper_law(),
                    "the paper's force scheme supports only the paper's law"
                );
                self.paper.compute(reference, material, geometry, forces)
            }
        }
    }

    /// Runs the variational sweep (`variational`) in `parts` parts with the geometry from
    /// `source`: forces into `forces`, the accumulators and chunk summaries into the
    /// evaluator's buffers. Records the phase times (geometry: jet geometry, stresses and the
    /// scatter of the jet terms; membrane: the faces; divergence: the final assembly; with
    /// several parts, the wall time split in the first part's proportions). Returns the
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
    ) -> (InternalEnergy, Option<(usize, Real)>) {
        let start = diagnostics::clock();
        let law = self.law_choice(material);
        let sweep = Sweep {
            jet,
            data: &self.sweep,
            law,
            axes: &self.axes,
            face_axes: &self.face_axes,
            rest: &reference.rest.vertices,
            areas: &reference.rest_areas,
            positions,
            source,
            split: self.split_timing,
            fold: self.active_fold(material),
            membrane: self.membrane,
        };
        let out = Outputs {
            acc: &mut self.acc,
            forces,
            sums: &mut self.summaries,
        };
        let p = sweep.run(parts, out);
        if let Some(start) = start {
            let wall = start.elapsed();
            let part0 = p.kernel + p.scatter + p.faces + p.finish;
            let share = |d: std::time::Duration| {
                if parts == 1 || part0.is_zero() {
                    d
                } else {
                    wall.mul_f64(d.as_secs_f64() / part0.as_secs_f64())
                }
            };
            diagnostics::record_duration(Stage::Geometry, share(p.kernel));
            diagnostics::record_duration(Stage::Membrane, share(p.faces));
            diagnostics::record_duration(Stage::Divergence, share(p.scatter + p.finish));
        }
        let t = diagnostics::clock();
        let mut e = InternalEnergy::default();
        let mut collapse = None;
        let mut folded = 0;
        for sum in &self.summaries {
            e.stretch += sum.stretch;
            e.bend += sum.bend;
            e.coupling += sum.coupling;
            e.fold += sum.fold;
            folded += sum.folded as usize;
            if collapse.is_none() {
                collapse = sum.collapse;
            }
        }
        self.folded = folded;
        diagnostics::record(Stage::Stress, t);
        (e, collapse)
    }

    /// The geometry update ([`Estimator::update`]) and [`Self::compute`] of the variational
    /// scheme in one sweep (`variational`): jet geometry, stresses and the scatter of the jet
    /// terms in one pass over the vertices, four per SIMD register, then the membrane faces;
    /// nothing per vertex is stored but the force accumulators. The results are bitwise those
    /// of the two calls, and of any thread count: the sweep runs in one part or in one part per
    /// thread (at least [`PARALLEL_MIN_VERTICES`] vertices, by a timed choice), with the same
    /// results. Returns `None` (and does nothing) for the paper's scheme or estimator set.
    pub(crate) fn evaluate_fused(
        &mut self,
        estimator: &Estimator,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        positions: &[Point3],
        geometry: &mut StepGeometry,
        forces: &mut [Vec3],
    ) -> Option<InternalEnergy> {
        self.collapse = None;
        if self.scheme != ForceScheme::Variational {
            return None;
        }
        // The thread choice is timed always (it is a speed decision, not a diagnostic).
        let t0 = web_time::Instant::now();
        let jet = estimator.jet_prepare(positions, geometry)?;
        let (padded, degenerate) = geometry.jet_parts();
        diagnostics::record_duration(Stage::Geometry, t0.elapsed());
        let n = padded.len();
        let threads = crate::parallel::current_threads();
        let parallel =
            threads > 1 && n >= PARALLEL_MIN_VERTICES && self.thread_choice.parallel_next(threads);
        let parts = if parallel { threads } else { 1 };
        let source = Source::Padded(padded);
        let (e, collapse) =
            self.sweep_into(jet, reference, material, positions, source, parts, forces);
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
}

/// Meshes with fewer vertices run the variational sweep in one part on the calling thread,
/// whatever the pool size. Measured with `cosserat bench` on a 2-core machine: at 40×40 and
/// 80×80 (6561 vertices) two parts on two threads were no faster than one (each part is then a
/// few hundred µs or less, comparable to waking the second thread and to the parts' halos),
/// while at 160×160 (25921) they were 1.6× faster.
pub const PARALLEL_MIN_VERTICES: usize = 10_000;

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
