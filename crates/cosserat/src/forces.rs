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
use crate::kernel::{jet_geometry, variational_stress, JetGeom, Moduli, RestV};
use crate::material::CosseratMaterial;
use crate::math::{Contravariant2, Mat3, Point3, Real, Vec2, Vec3};
use crate::mesh::MeshTopology;
use crate::parallel::{par_chunks, par_chunks_out, par_for_each, par_for_each_pair};
use crate::simd::{Batch4, P4};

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

/// Transposed jet stencils: for every vertex j, the (i, e) pairs with j ∈ S_i, in increasing
/// i, where e is the index of the entry (i → j) in the jet operator's flat weight array, so that
/// forces can be gathered in a fixed order (identical for any thread count) without a second
/// copy of the weights.
#[derive(Debug, Clone, Default)]
struct Transpose {
    offsets: Vec<u32>,
    /// The source vertex i of each entry (j ∈ S_i), in increasing i for each j.
    sources: Vec<u32>,
    /// The position of j in S_i for each entry: its weights are the jet's flat row
    /// `weight_first[i] + slot`.
    slots: Vec<u16>,
    /// The first row of each vertex's weight table in the jet's flat weights.
    weight_first: Vec<u32>,
    /// Σ_l w_jl per weight table of the jet operator (= −c_jj for every vertex j using it).
    centre: Vec<[Real; 5]>,
    /// One past the largest source vertex and weight row of the entries (checked against the
    /// buffers once per gather, see [`GatherContext::check`]).
    source_end: (usize, usize),
}

/// P1 membrane data of one face: its corners, D⁻¹ of the rest edge matrix in an orthonormal
/// frame of the rest triangle, and the rest area.
#[derive(Debug, Clone, Copy)]
struct MembraneFace {
    corners: [u32; 3],
    rest_inverse: crate::math::Mat2,
    rest_area: Real,
}

/// Internal-force evaluator with its preallocated buffers.
#[derive(Debug, Clone)]
pub struct InternalForces {
    scheme: ForceScheme,
    transpose: Transpose,
    faces: Vec<MembraneFace>,
    /// CSR of (face, corner) per vertex, for a fixed-order gather of face forces.
    vertex_face_offsets: Vec<u32>,
    /// The faces of each vertex (CSR by `vertex_face_offsets`, increasing face index) and
    /// the vertex's corner in each.
    vertex_faces: Vec<u32>,
    vertex_corners: Vec<u8>,
    /// Per-face membrane nodal forces (corners 1 and 2; corner 0 is minus their sum) and
    /// energy, reused every step.
    face_forces: Vec<FaceForce>,
    /// Per-vertex generalized stresses H_k = A_i G_k (variational) in three four-lane rows,
    /// reused every step: see [`Generalized`].
    generalized: Vec<Generalized>,
    moments: Vec<Mat3>,
    fluxes: Vec<Mat3>,
    /// Paper scheme: per-vertex strain, stress and energy density of the last evaluation (its
    /// divergence reads them). Empty for the variational scheme, whose per-vertex values are
    /// computed on request ([`Self::vertex_stress`]) instead of stored every step.
    stresses: Vec<VertexStress>,
    /// Variational: for every j, the largest vertex index whose H_k the forces of vertices
    /// 0..=j read (a prefix maximum, so non-decreasing): the forces of j can be gathered once
    /// H is known for all vertices up to `reach[j]`.
    reach: Vec<u32>,
    /// Variational: for every j, one past the largest face index that the forces of vertices
    /// 0..=j read (a prefix maximum).
    face_reach: Vec<u32>,
    /// Per-chunk results of the blocked sweep's fused pass (variational), reused every step.
    summaries: Vec<ChunkSummary>,
    /// Whether the blocked sweep runs on the pool or on the calling thread (timed choice).
    thread_choice: ThreadChoice,
    /// The first vertex (index order) whose area ratio a/A is not above 1e-8, with the ratio, as
    /// found by the last blocked sweep; `None` when the last evaluation was not blocked.
    collapse: Option<Option<(usize, Real)>>,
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
    /// A jet stencil has more entries than the transposed stencils index (65 536).
    #[error("the jet stencil of vertex {vertex} has {entries} entries, more than 65536; the mesh has a vertex of extreme valence — refine or remesh around it")]
    StencilTooLarge {
        /// The vertex.
        vertex: VertexId,
        /// Its stencil size.
        entries: usize,
    },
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
        let transpose = match scheme {
            ForceScheme::Variational => {
                let jet = reference
                    .estimator
                    .jet
                    .as_ref()
                    .ok_or(ForceSetupError::VariationalNeedsJet)?;
                let mut counts = vec![0u32; n + 1];
                for i in 0..n {
                    for j in jet.stencil(i).0 {
                        counts[j.idx() + 1] += 1;
                    }
                }
                for k in 0..n {
                    counts[k + 1] += counts[k];
                }
                let mut fill = counts.clone();
                let mut sources = vec![0u32; counts[n] as usize];
                let mut slots = vec![0u16; counts[n] as usize];
                for i in 0..n {
                    let (nb, _) = jet.stencil(i);
                    for (e, j) in nb.iter().enumerate() {
                        let slot = &mut fill[j.idx()];
                        sources[*slot as usize] = i as u32;
                        slots[*slot as usize] =
                            u16::try_from(e).map_err(|_| ForceSetupError::StencilTooLarge {
                                vertex: VertexId(i as u32),
                                entries: nb.len(),
                            })?;
                        *slot += 1;
                    }
                }
                let weight_first: Vec<u32> =
                    (0..n).map(|i| jet.weight_range(i).start as u32).collect();
                // Σ_l w_jlk per weight table (shared by the vertices sharing the table).
                let centre = (0..jet.n_tables())
                    .map(|t| {
                        let mut c = [0.0; 5];
                        for w in jet.table_rows(t) {
                            for k in 0..5 {
                                c[k] += w[k];
                            }
                        }
                        c
                    })
                    .collect();
                let source_end = sources.iter().zip(&slots).fold((0, 0), |(a, b), (&i, &e)| {
                    let row = weight_first[i as usize] as usize + e as usize;
                    (a.max(i as usize + 1), b.max(row + 1))
                });
                Transpose {
                    offsets: counts,
                    sources,
                    slots,
                    weight_first,
                    centre,
                    source_end,
                }
            }
            ForceScheme::PaperDivergence => {
                if reference.estimator.gradient.is_none() {
                    return Err(ForceSetupError::MissingGradient);
                }
                Transpose::default()
            }
        };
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
                let d = crate::math::Mat2::new(e1.dot(&t), e2.dot(&t), e1.dot(&b), e2.dot(&b));
                MembraneFace {
                    corners: f.map(|v| v.0),
                    rest_inverse: d.try_inverse().unwrap_or_else(crate::math::Mat2::zeros),
                    rest_area: 0.5 * n.norm(),
                }
            })
            .collect();
        let mut vertex_face_offsets = vec![0u32; n + 1];
        for f in &faces {
            for c in f.corners {
                vertex_face_offsets[c as usize + 1] += 1;
            }
        }
        for k in 0..n {
            vertex_face_offsets[k + 1] += vertex_face_offsets[k];
        }
        let mut fill = vertex_face_offsets.clone();
        let mut vertex_faces = vec![0u32; vertex_face_offsets[n] as usize];
        let mut vertex_corners = vec![0u8; vertex_face_offsets[n] as usize];
        for (fi, f) in faces.iter().enumerate() {
            for (k, c) in f.corners.iter().enumerate() {
                let slot = &mut fill[*c as usize];
                vertex_faces[*slot as usize] = fi as u32;
                vertex_corners[*slot as usize] = k as u8;
                *slot += 1;
            }
        }
        let mut reach = Vec::new();
        if scheme == ForceScheme::Variational {
            reach.reserve_exact(n);
            let mut m = 0u32;
            for j in 0..n {
                let sources = &transpose.sources
                    [transpose.offsets[j] as usize..transpose.offsets[j + 1] as usize];
                m = sources.iter().fold(m.max(j as u32), |m, i| m.max(*i));
                reach.push(m);
            }
        }
        let mut face_reach = Vec::new();
        if scheme == ForceScheme::Variational {
            face_reach.reserve_exact(n);
            let mut m = 0u32;
            for j in 0..n {
                let incident = &vertex_faces
                    [vertex_face_offsets[j] as usize..vertex_face_offsets[j + 1] as usize];
                m = incident.iter().fold(m, |m, f| m.max(f + 1));
                face_reach.push(m);
            }
        }
        Ok(Self {
            reach,
            face_reach,
            collapse: None,
            thread_choice: ThreadChoice::default(),
            summaries: match scheme {
                ForceScheme::Variational => vec![ChunkSummary::default(); n.div_ceil(CHUNK)],
                ForceScheme::PaperDivergence => Vec::new(),
            },
            face_forces: vec![([Vec3::zeros(); 2], 0.0); faces.len()],
            faces,
            vertex_face_offsets,
            vertex_faces,
            vertex_corners,
            scheme,
            transpose,
            // Each scheme allocates only the buffers it uses.
            generalized: match scheme {
                ForceScheme::Variational => vec![[[0.0; 4]; 3]; n],
                ForceScheme::PaperDivergence => Vec::new(),
            },
            moments: match scheme {
                ForceScheme::Variational => Vec::new(),
                ForceScheme::PaperDivergence => vec![Mat3::zeros(); n],
            },
            fluxes: match scheme {
                ForceScheme::Variational => Vec::new(),
                ForceScheme::PaperDivergence => vec![Mat3::zeros(); n],
            },
            stresses: match scheme {
                ForceScheme::Variational => Vec::new(),
                ForceScheme::PaperDivergence => vec![VertexStress::default(); n],
            },
        })
    }

    /// The scheme in use.
    #[must_use]
    pub fn scheme(&self) -> ForceScheme {
        self.scheme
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
                // Σ_{f∋i} E_f/3 and Σ_{f∋i} A_f/3, in the vertex's face order.
                let incident = &self.vertex_faces[self.vertex_face_offsets[i] as usize
                    ..self.vertex_face_offsets[i + 1] as usize];
                let (mut w, mut area) = (0.0, 0.0);
                for f in incident {
                    w += self.face_forces[*f as usize].1;
                    area += self.faces[*f as usize].rest_area / 3.0;
                }
                s.to_vertex_stress((w / 3.0) / area)
            }
        }
    }

    /// The collapse scan of the last blocked sweep (see the `collapse` field).
    pub(crate) fn collapse(&self) -> Option<Option<(usize, Real)>> {
        self.collapse
    }

    /// Bytes held by the evaluator's buffers (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let t = &self.transpose;
        vec_bytes(&t.offsets)
            + vec_bytes(&t.sources)
            + vec_bytes(&t.slots)
            + vec_bytes(&t.weight_first)
            + vec_bytes(&t.centre)
            + vec_bytes(&self.faces)
            + vec_bytes(&self.vertex_face_offsets)
            + vec_bytes(&self.vertex_faces)
            + vec_bytes(&self.vertex_corners)
            + vec_bytes(&self.face_forces)
            + vec_bytes(&self.generalized)
            + vec_bytes(&self.moments)
            + vec_bytes(&self.fluxes)
            + vec_bytes(&self.stresses)
            + vec_bytes(&self.reach)
            + vec_bytes(&self.face_reach)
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
                // Pass 1: the generalized stresses H_k(i) = A_i G_k(i), with ∂W_i/∂r_j =
                // Σ_k G_k w_ijk (independent per vertex), and per chunk of CHUNK vertices the
                // bending and coupling energy partial sums (the blocked sweep's order).
                let m = Moduli::of(material);
                par_chunks_out(
                    &mut self.generalized,
                    &mut self.summaries,
                    (CHUNK, 1),
                    |first, hs| {
                        let mut sum = ChunkSummary::default();
                        for (k, h) in hs.iter_mut().enumerate() {
                            let i = first + k;
                            let g = JetGeom::from_vertex_geometry(&geometry.vertices[i]);
                            let r = RestV::from_rest(&rest[i]);
                            let s = variational_stress(m, &g, &r, areas[i]);
                            *h = s.h;
                            sum.bend += areas[i] * s.density[1];
                            sum.coupling += areas[i] * s.density[2];
                        }
                        sum
                    },
                );
                timings.stress += start.elapsed();
                self.variational(reference, material, positions, forces, timings);
                let start = Instant::now();
                let mut e = InternalEnergy::default();
                for sum in &self.summaries {
                    e.bend += sum.bend;
                    e.coupling += sum.coupling;
                }
                e.stretch = self.face_forces.iter().map(|(_, w)| w).sum();
                timings.stress += start.elapsed();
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

    fn variational(
        &mut self,
        reference: &ReferenceGeometry,
        material: &CosseratMaterial,
        positions: &[Point3],
        forces: &mut [Vec3],
        timings: &mut StageTimings,
    ) {
        let start = Instant::now();
        self.membrane(material, positions);
        let mid = Instant::now();
        timings.membrane += mid - start;
        let ctx = GatherContext {
            jet: reference
                .estimator
                .jet
                .as_ref()
                .expect("checked in InternalForces::new"),
            h: &self.generalized,
            transpose: &self.transpose,
            face_forces: &self.face_forces,
            vertex_face_offsets: &self.vertex_face_offsets,
            vertex_faces: &self.vertex_faces,
            vertex_corners: &self.vertex_corners,
        };
        ctx.check();
        par_for_each(forces, |j, f| *f = ctx.at(j));
        timings.divergence += mid.elapsed();
    }

    /// Pass 2: P1 membrane per face: F = [x1−x0, x2−x0] D⁻¹, ε = ½(FᵀF − I),
    /// S = ζ(tr ε I + 2ε) (= N′, second Piola), nodal forces −A_f F S D⁻ᵀ.
    fn membrane(&mut self, material: &CosseratMaterial, positions: &[Point3]) {
        self.membrane_range(material, positions, 0..self.faces.len(), MIN_FACES_PER_TASK);
    }

    /// [`Self::membrane`] for the faces in `range`, in parallel tasks of `min_len` faces at
    /// least.
    fn membrane_range(
        &mut self,
        material: &CosseratMaterial,
        positions: &[Point3],
        range: std::ops::Range<usize>,
        min_len: usize,
    ) {
        let zeta = material.stretch;
        let faces = &self.faces[range.clone()];
        // Chunks of FACE_CHUNK faces, each one loop compiled for AVX where the CPU has it.
        let min_chunks = min_len.div_ceil(FACE_CHUNK);
        par_chunks(
            &mut self.face_forces[range],
            (FACE_CHUNK, min_chunks),
            |first, out| membrane_chunk(zeta, &faces[first..first + out.len()], positions, out),
        );
    }

    /// The geometry update ([`crate::geometry::Estimator::update`]) and [`Self::compute`] of the
    /// variational scheme in one sweep over blocks of consecutive vertices, so that each block's
    /// per-vertex data is written once and reused from cache by the gather: per block, one fused
    /// pass over chunks of [`CHUNK`] vertices (jet geometry, stresses and H_k, and the chunk's
    /// [`ChunkSummary`]), the membrane faces the next gather reads, then the forces of every
    /// vertex whose sources are all done. Every value is computed by the same function of the
    /// same inputs as in the two-call path, so the results are bitwise identical to it, and to
    /// any thread count: the sweep runs on the pool or on the calling thread (below
    /// [`PARALLEL_MIN_VERTICES`], else by [`ThreadChoice`]) with the same results.
    /// Returns `None` (and does nothing) for the paper's scheme or estimator set.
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
        let mut collapse = None;
        let jet = estimator.jet_prepare(positions, geometry)?;
        let (padded, degenerate) = geometry.jet_parts();
        timings.geometry += t0.elapsed();
        let n = padded.len();
        let rest = &reference.rest.vertices;
        let areas = &reference.rest_areas;
        // Small meshes run the sweep on one thread (see PARALLEL_MIN_VERTICES); the results do
        // not depend on it (nor on the block size: every value is a per-vertex function, and
        // the energy sums are chunked at fixed CHUNK boundaries).
        let threads = crate::parallel::current_threads();
        let parallel =
            threads > 1 && n >= PARALLEL_MIN_VERTICES && self.thread_choice.parallel_next(threads);
        let (block, min_chunks, min_faces, min_gather) = if parallel {
            (BLOCK * threads, 4, MIN_FACES_PER_TASK, 4)
        } else {
            (BLOCK, usize::MAX, usize::MAX, usize::MAX)
        };
        let mut e = InternalEnergy::default();
        let (mut lo, mut ready, mut faces_done) = (0, 0, 0);
        while lo < n {
            let hi = (lo + block).min(n);
            let a = Instant::now();
            // Fused per-vertex pass, four vertices per SIMD register: jet geometry, strains,
            // stresses, densities and H_k, kept in registers (the same kernels as the two-call
            // path, so bitwise equal to it), then per chunk of CHUNK vertices the degeneracy
            // and collapse scans and the energy partial sums, by the thread that computed the
            // chunk (see `ChunkSummary`). Only H_k is stored.
            let pass = VertexPass {
                jet,
                padded,
                moduli: Moduli::of(material),
                rest,
                areas,
            };
            par_chunks_out(
                &mut self.generalized[lo..hi],
                &mut self.summaries[lo / CHUNK..hi.div_ceil(CHUNK)],
                (CHUNK, min_chunks),
                |first, hs| pass.chunk(lo + first, hs),
            );
            let b = Instant::now();
            timings.geometry += b - a;
            for (c, sum) in self.summaries[lo / CHUNK..hi.div_ceil(CHUNK)]
                .iter()
                .enumerate()
            {
                e.bend += sum.bend;
                e.coupling += sum.coupling;
                if sum.degenerate {
                    // Rare: list the chunk's degenerate vertices (the scalar kernel, bitwise
                    // the batch's values).
                    let first = lo + c * CHUNK;
                    let last = (first + CHUNK).min(hi);
                    for i in first..last {
                        if jet_geometry_at(jet, padded, i).is_degenerate() {
                            degenerate.push(VertexId(i as u32));
                        }
                    }
                }
                if collapse.is_none() {
                    collapse = sum.collapse;
                }
            }
            let c = Instant::now();
            timings.stress += c - b;
            let next = if hi == n {
                n
            } else {
                self.reach.partition_point(|&m| (m as usize) < hi)
            };
            if next > ready {
                // The faces these forces read, just before the gather (still in cache).
                let faces_needed = self.face_reach[next - 1] as usize;
                if faces_needed > faces_done {
                    let m = Instant::now();
                    self.membrane_range(material, positions, faces_done..faces_needed, min_faces);
                    timings.membrane += m.elapsed();
                    faces_done = faces_needed;
                }
                let g = Instant::now();
                let ctx = GatherContext {
                    jet,
                    h: &self.generalized,
                    transpose: &self.transpose,
                    face_forces: &self.face_forces,
                    vertex_face_offsets: &self.vertex_face_offsets,
                    vertex_faces: &self.vertex_faces,
                    vertex_corners: &self.vertex_corners,
                };
                ctx.check();
                let base = ready;
                par_chunks(&mut forces[ready..next], (CHUNK, min_gather), |k, fs| {
                    ctx.chunk(base + k, fs);
                });
                ready = next;
                timings.divergence += g.elapsed();
            }
            lo = hi;
        }
        if faces_done < self.faces.len() {
            // Faces no vertex reads (none in a valid mesh); computed for their energy.
            let m = Instant::now();
            self.membrane_range(material, positions, faces_done..self.faces.len(), min_faces);
            timings.membrane += m.elapsed();
        }
        let start = Instant::now();
        e.stretch = self.face_forces.iter().map(|(_, w)| w).sum();
        timings.stress += start.elapsed();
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

/// Vertices per block of [`InternalForces::evaluate_blocked`] and thread: small enough that a
/// block's per-vertex geometry, stresses and H (about 0.7 kB per vertex) and the rows the
/// gather reaches stay in a core's L2 cache. A multiple of [`CHUNK`].
const BLOCK: usize = 512;

/// Meshes with fewer vertices run the blocked sweep on the calling thread alone, whatever the
/// pool size. Measured with `cosserat bench` on a 2-core machine: at 80×80 (6561 vertices) two
/// threads were no faster than one (and at 40×40 slower: each parallel region is then a few
/// tens of µs, comparable to waking the second thread and moving the block's data between the
/// cores' caches), while at 160×160 (25921) they were 1.3–1.5× faster.
pub const PARALLEL_MIN_VERTICES: usize = 10_000;

/// The timed choice between running the blocked sweep on the thread pool and on the calling
/// thread alone, for meshes of at least [`PARALLEL_MIN_VERTICES`] vertices in a pool of several
/// threads. The results are bitwise the same either way (see
/// [`InternalForces::evaluate_blocked`]), so the choice only affects speed: on a machine whose
/// cores are shared with other work, or whose memory bandwidth one core already saturates, the
/// pool can be slower than one thread, and this keeps "more threads" from ever costing much.
///
/// Protocol: the first [`Self::TRIALS`] sweeps after the pool size changes alternate between
/// the two modes; then the mode with the smaller recorded time runs, each mode's time being the
/// most recent one measured in it; every [`Self::RETRY`] sweeps the other mode runs once, so
/// that a change of conditions is noticed.
#[derive(Debug, Clone, Copy, Default)]
struct ThreadChoice {
    /// The pool size the times belong to (0: none yet).
    threads: usize,
    /// Sweeps since the pool size was last seen to change.
    sweeps: u32,
    /// Latest sweep time on the pool and on one thread (`None`: not measured yet).
    parallel: Option<std::time::Duration>,
    serial: Option<std::time::Duration>,
}

impl ThreadChoice {
    /// Alternating trial sweeps after a change of pool size.
    const TRIALS: u32 = 4;
    /// One sweep in the other mode every this many.
    const RETRY: u32 = 32;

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
        let faster = match (self.parallel, self.serial) {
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
        if parallel {
            self.parallel = Some(t);
        } else {
            self.serial = Some(t);
        }
    }
}

/// Membrane faces per parallel task at least: about 13 ns per face, so ≈ 13 µs per task.
const MIN_FACES_PER_TASK: usize = 1024;

/// Vertices per chunk of the fused pass: the unit of parallel work (four chunks at least per
/// task) and of the energy partial sums. Fixed, so that the sums' order, and with it every bit
/// of the energies, is the same for any thread count.
const CHUNK: usize = 64;

/// What one chunk of the fused pass reports, computed by the thread that computed the chunk (so
/// the scans read cache-hot data): the partial energy sums Σ A_i W_i over its vertices in index
/// order (J), whether any of its vertices is degenerate, and its first vertex whose area ratio
/// a/A is not above 1e-8, with the ratio.
#[derive(Debug, Clone, Copy, Default)]
struct ChunkSummary {
    bend: Real,
    coupling: Real,
    degenerate: bool,
    collapse: Option<(usize, Real)>,
}

impl ChunkSummary {
    /// Adds vertex i to the summary: whether it is degenerate, its area ratio a/A, and its
    /// rest-area-weighted bending and coupling energies A_i W_i (J). The vertices of a chunk
    /// are added in index order.
    #[inline(always)]
    fn add(&mut self, i: usize, degenerate: bool, ratio: Real, bend: Real, coupling: Real) {
        self.degenerate |= degenerate;
        // The simulation's collapse check, while the vertex is in registers.
        if self.collapse.is_none() && !(ratio > 1e-8) {
            self.collapse = Some((i, ratio));
        }
        self.bend += bend;
        self.coupling += coupling;
    }
}

/// The generalized stresses H_k(i) = A_i G_k(i) of one vertex (variational scheme), with
/// ∂W_i/∂r_j = Σ_k G_k w_ijk, packed into three four-lane rows (96 bytes instead of five padded
/// 3-vectors): H_2, H_3, H_4 are all multiples of the normal a_3, so only their scalar factors
/// are stored, in the otherwise unused fourth lanes.
///
/// `[[H_0, s_2], [H_1, s_3], [a_3, s_4]]` with H_k = s_k a_3 for k = 2, 3, 4; units N·m (H_0,
/// H_1: N′ and M times area, per unit of the first-derivative weights, 1/m) and N·m² (s_k).
/// Computed by [`crate::kernel::variational_stress`].
type Generalized = [Lanes; 3];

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

/// The jet geometry of vertex `i` from positions padded to four lanes: the stencil sums of the
/// step (AVX + FMA where the CPU has them) and the scalar [`jet_geometry`], bitwise equal to
/// the lane of a four-vertex batch that computed vertex `i`.
#[inline]
pub(crate) fn jet_geometry_at(jet: &JetOperator, padded: &[Lanes], i: usize) -> JetGeom<Real> {
    let d = jet.apply_padded(padded, i);
    jet_geometry::<Real>(&d.map(|v| [v[0], v[1], v[2]]))
}

/// Faces per chunk of the membrane loop.
const FACE_CHUNK: usize = 128;

/// The P1 membrane on every face of `faces` into `out` (equal lengths): per face, the nodal
/// forces at corners 1 and 2 (N; the force at corner 0 is −(F_1 + F_2), formed by the gather)
/// and the face's stretching energy A_f ½ζ C(ε, ε) (J).
///
/// F = [x_1 − x_0, x_2 − x_0] D⁻¹ (3×2, columns = deformed images of the rest triangle's
/// orthonormal axes), ε = ½(FᵀF − I) (symmetric 2×2, dimensionless), S = ζ(tr ε I + 2ε) (second
/// Piola stress, N/m), nodal forces −A_f F S D⁻ᵀ (column c = corner c + 1). Written out per
/// component (about 90 flops) with the rest data D⁻¹ and A_f precomputed per face
/// ([`membrane_face_portable`]); the loop is compiled for AVX where the CPU has it, with the
/// face in AVX intrinsics (bitwise the same either way). A degenerate rest face has D⁻¹ = 0 and
/// gives zero force and energy.
fn membrane_chunk(zeta: Real, faces: &[MembraneFace], positions: &[Point3], out: &mut [FaceForce]) {
    #[cfg(target_arch = "x86_64")]
    if crate::parallel::has_avx() {
        // SAFETY: AVX was detected at run time.
        return unsafe { membrane_chunk_avx(zeta, faces, positions, out) };
    }
    for (o, face) in out.iter_mut().zip(faces) {
        *o = membrane_face_portable(zeta, face, positions);
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
unsafe fn membrane_chunk_avx(
    zeta: Real,
    faces: &[MembraneFace],
    positions: &[Point3],
    out: &mut [FaceForce],
) {
    for (o, face) in out.iter_mut().zip(faces) {
        *o = membrane_face_avx(zeta, face, positions);
    }
}

/// The strain-to-energy part of the membrane face (see [`membrane_chunk`]) shared by both paths: from the metric
/// entries c_αβ = f_α · f_β of FᵀF, the stress S = ζ(tr ε I + 2ε) as (S_00, S_01, S_11) and the
/// energy density ½ζ(tr² ε + 2|ε|²) (J/m²).
#[inline(always)]
fn membrane_stress(zeta: Real, c00: Real, c01: Real, c11: Real) -> ([Real; 3], Real) {
    let e00 = 0.5 * (c00 - 1.0);
    let e01 = 0.5 * c01;
    let e11 = 0.5 * (c11 - 1.0);
    let tr = e00 + e11;
    let stress = [
        zeta * (tr + 2.0 * e00),
        zeta * (2.0 * e01),
        zeta * (tr + 2.0 * e11),
    ];
    let density = 0.5 * zeta * (tr * tr + 2.0 * (e00 * e00 + 2.0 * (e01 * e01) + e11 * e11));
    (stress, density)
}

/// (a_x b_x + a_y b_y) + a_z b_z, the summation order both membrane paths use.
#[inline(always)]
fn dot3(a: &[Real; 4], b: &[Real; 4]) -> Real {
    (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]
}

#[inline(always)]
fn membrane_face_portable(zeta: Real, face: &MembraneFace, positions: &[Point3]) -> FaceForce {
    let [p0, p1, p2] = face.corners.map(|c| positions[c as usize]);
    let d = &face.rest_inverse;
    let (d00, d01, d10, d11) = (d[(0, 0)], d[(0, 1)], d[(1, 0)], d[(1, 1)]);
    let mut e1 = [0.0; 4];
    let mut e2 = [0.0; 4];
    for l in 0..3 {
        e1[l] = p1[l] - p0[l];
        e2[l] = p2[l] - p0[l];
    }
    // Columns of the deformation gradient F = [e1, e2] D⁻¹.
    let (mut f0, mut f1) = ([0.0; 4], [0.0; 4]);
    for l in 0..4 {
        f0[l] = e1[l] * d00 + e2[l] * d10;
        f1[l] = e1[l] * d01 + e2[l] * d11;
    }
    let ([s00, s01, s11], w) =
        membrane_stress(zeta, dot3(&f0, &f0), dot3(&f0, &f1), dot3(&f1, &f1));
    // P = F S (column c = f0 S_0c + f1 S_1c), then −A_f P D⁻ᵀ (column c = −A_f (q0 D⁻¹_c0 +
    // q1 D⁻¹_c1)).
    let na = -face.rest_area;
    let (mut h1, mut h2) = (Vec3::zeros(), Vec3::zeros());
    for l in 0..3 {
        let q0 = f0[l] * s00 + f1[l] * s01;
        let q1 = f0[l] * s01 + f1[l] * s11;
        h1[l] = (q0 * d00 + q1 * d01) * na;
        h2[l] = (q0 * d10 + q1 * d11) * na;
    }
    ([h1, h2], face.rest_area * w)
}

/// [`membrane_face_portable`] in 256-bit AVX intrinsics (lanes x, y, z, 0): the same operations
/// per lane in the same order, so bitwise equal.
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
#[inline]
unsafe fn membrane_face_avx(zeta: Real, face: &MembraneFace, positions: &[Point3]) -> FaceForce {
    use std::arch::x86_64::{
        _mm256_add_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_set_pd, _mm256_storeu_pd,
        _mm256_sub_pd,
    };
    let [p0, p1, p2] = face
        .corners
        .map(|c| positions[c as usize])
        .map(|p| _mm256_set_pd(0.0, p.z, p.y, p.x));
    let d = &face.rest_inverse;
    let (d00, d01, d10, d11) = (
        _mm256_set1_pd(d[(0, 0)]),
        _mm256_set1_pd(d[(0, 1)]),
        _mm256_set1_pd(d[(1, 0)]),
        _mm256_set1_pd(d[(1, 1)]),
    );
    let (e1, e2) = (_mm256_sub_pd(p1, p0), _mm256_sub_pd(p2, p0));
    let f0 = _mm256_add_pd(_mm256_mul_pd(e1, d00), _mm256_mul_pd(e2, d10));
    let f1 = _mm256_add_pd(_mm256_mul_pd(e1, d01), _mm256_mul_pd(e2, d11));
    let (mut a0, mut a1) = ([0.0; 4], [0.0; 4]);
    _mm256_storeu_pd(a0.as_mut_ptr(), f0);
    _mm256_storeu_pd(a1.as_mut_ptr(), f1);
    let ([s00, s01, s11], w) =
        membrane_stress(zeta, dot3(&a0, &a0), dot3(&a0, &a1), dot3(&a1, &a1));
    let (s00, s01, s11) = (
        _mm256_set1_pd(s00),
        _mm256_set1_pd(s01),
        _mm256_set1_pd(s11),
    );
    let q0 = _mm256_add_pd(_mm256_mul_pd(f0, s00), _mm256_mul_pd(f1, s01));
    let q1 = _mm256_add_pd(_mm256_mul_pd(f0, s01), _mm256_mul_pd(f1, s11));
    let na = _mm256_set1_pd(-face.rest_area);
    let h1 = _mm256_mul_pd(
        _mm256_add_pd(_mm256_mul_pd(q0, d00), _mm256_mul_pd(q1, d01)),
        na,
    );
    let h2 = _mm256_mul_pd(
        _mm256_add_pd(_mm256_mul_pd(q0, d10), _mm256_mul_pd(q1, d11)),
        na,
    );
    let (mut o1, mut o2) = ([0.0; 4], [0.0; 4]);
    _mm256_storeu_pd(o1.as_mut_ptr(), h1);
    _mm256_storeu_pd(o2.as_mut_ptr(), h2);
    (
        [
            Vec3::new(o1[0], o1[1], o1[2]),
            Vec3::new(o2[0], o2[1], o2[2]),
        ],
        face.rest_area * w,
    )
}

/// Membrane result of one face: nodal forces at corners 1 and 2 (N) and the energy (J), see
/// [`membrane_face`].
type FaceForce = ([Vec3; 2], Real);

/// The read-only inputs of the fused per-vertex pass of the blocked sweep.
struct VertexPass<'a> {
    jet: &'a JetOperator,
    padded: &'a [Lanes],
    moduli: Moduli,
    rest: &'a [RestVertex],
    areas: &'a [Real],
}

impl VertexPass<'_> {
    /// The fused pass for the vertices `first..first + hs.len()`, four at a time in SIMD lanes:
    /// for each vertex i, the jet stencil sums, then [`jet_geometry`] and
    /// [`variational_stress`] on the batch (lane-wise, bitwise equal to the scalar kernels), the
    /// generalized stresses into `hs`. The loop is compiled for AVX + FMA where the CPU has
    /// them (the stencil sums then fuse their multiply-adds: round-off differs from the
    /// portable path, see `parallel::has_avx`).
    ///
    /// Returns the chunk's [`ChunkSummary`], accumulated vertex by vertex in index order.
    fn chunk(&self, first: usize, hs: &mut [Generalized]) -> ChunkSummary {
        #[cfg(target_arch = "x86_64")]
        if crate::parallel::has_avx() {
            // SAFETY: AVX and FMA were detected at run time.
            return unsafe { self.chunk_avx(first, hs) };
        }
        self.chunk_lanes::<P4>(first, hs, |i| {
            self.jet.apply_padded_portable(self.padded, i)
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    unsafe fn chunk_avx(&self, first: usize, hs: &mut [Generalized]) -> ChunkSummary {
        self.chunk_lanes::<crate::simd::A4>(first, hs, |i| {
            // SAFETY: this function runs only where AVX and FMA were detected.
            unsafe { self.jet.apply_padded_intrinsics(self.padded, i) }
        })
    }

    /// [`Self::chunk`] with lane type `V` and stencil sums `sums(i)` (lanes x, y, z, 0);
    /// inlined into the AVX-compiled caller. A last batch of fewer than four vertices repeats
    /// its last vertex in the spare lanes, whose results are discarded.
    #[inline(always)]
    fn chunk_lanes<V: Batch4>(
        &self,
        first: usize,
        hs: &mut [Generalized],
        sums: impl Fn(usize) -> [Lanes; 5],
    ) -> ChunkSummary {
        let n = hs.len();
        let mut sum = ChunkSummary::default();
        let mut k = 0;
        while k < n {
            let mut idx = [0; 4];
            for (l, i) in idx.iter_mut().enumerate() {
                *i = first + (k + l).min(n - 1);
            }
            let d4 = [sums(idx[0]), sums(idx[1]), sums(idx[2]), sums(idx[3])];
            let mut d = [[V::splat(0.0); 3]; 5];
            for (q, dq) in d.iter_mut().enumerate() {
                for (c, x) in dq.iter_mut().enumerate() {
                    *x = V::from_lanes([d4[0][q][c], d4[1][q][c], d4[2][q][c], d4[3][q][c]]);
                }
            }
            let g = jet_geometry(&d);
            let rest = [
                &self.rest[idx[0]],
                &self.rest[idx[1]],
                &self.rest[idx[2]],
                &self.rest[idx[3]],
            ];
            let mut r = RestV {
                a: [V::splat(0.0); 3],
                ai: [V::splat(0.0); 3],
                b: [V::splat(0.0); 3],
            };
            for (c, (row, col)) in [(0, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                let lanes = |m: &dyn Fn(&RestVertex) -> Real| {
                    V::from_lanes([m(rest[0]), m(rest[1]), m(rest[2]), m(rest[3])])
                };
                r.a[c] = lanes(&|v| v.metric.lower.0[(row, col)]);
                r.ai[c] = lanes(&|v| v.metric.upper.0[(row, col)]);
                r.b[c] = lanes(&|v| v.curvature.0[(row, col)]);
            }
            let area = V::from_lanes([
                self.areas[idx[0]],
                self.areas[idx[1]],
                self.areas[idx[2]],
                self.areas[idx[3]],
            ]);
            let s = variational_stress(self.moduli, &g, &r, area);
            let mut h = [[[0.0; 4]; 4]; 3];
            for q in 0..3 {
                for c in 0..4 {
                    h[q][c] = s.h[q][c].to_lanes();
                }
            }
            let det = g.det.to_lanes();
            let (b, nrm) = (
                [g.b[0].to_lanes(), g.b[1].to_lanes(), g.b[2].to_lanes()],
                [g.n[0].to_lanes(), g.n[1].to_lanes(), g.n[2].to_lanes()],
            );
            let bend = (area * s.density[1]).to_lanes();
            let coupling = (area * s.density[2]).to_lanes();
            for l in 0..(n - k).min(4) {
                let out = &mut hs[k + l];
                for q in 0..3 {
                    for c in 0..4 {
                        out[q][c] = h[q][c][l];
                    }
                }
                let finite = |x: &[[Real; 4]; 3]| x.iter().all(|c| c[l].is_finite());
                let degenerate = !(det[l] > 0.0 && finite(&b) && finite(&nrm));
                let ratio = det[l] / rest[l].metric.det;
                sum.add(first + k + l, degenerate, ratio, bend[l], coupling[l]);
            }
            k += 4;
        }
        sum
    }
}

/// The read-only inputs of the gather (pass 3 of the variational scheme).
struct GatherContext<'a> {
    jet: &'a crate::geometry::stencil::JetOperator,
    h: &'a [Generalized],
    transpose: &'a Transpose,
    face_forces: &'a [FaceForce],
    vertex_face_offsets: &'a [u32],
    vertex_faces: &'a [u32],
    vertex_corners: &'a [u8],
}

impl GatherContext<'_> {
    /// Checks that every source vertex and weight row of the transposed stencils lies inside
    /// `h` and the jet's weights (true when the evaluator was built for this reference; the AVX
    /// gather relies on it to skip per-entry bounds checks).
    ///
    /// # Panics
    /// When the reference geometry is not the one the evaluator was built for.
    fn check(&self) {
        let (i, e) = self.transpose.source_end;
        assert!(
            i <= self.h.len()
                && i <= self.transpose.weight_first.len()
                && e <= self.jet.flat_weights().len(),
            "InternalForces used with another reference geometry than the one it was built for"
        );
    }

    /// F_j = Σ_{f∋j} F_f,j − Σ_{i: j∈S_i} Σ_k H_k(i) w_ijk + Σ_k H_k(j) Σ_l w_jlk (N) for the
    /// vertices `first..first + fs.len()` into `fs`, in one loop compiled for AVX + FMA where
    /// the CPU has them (with fused multiply-adds there, see `parallel::has_avx`).
    fn chunk(&self, first: usize, fs: &mut [Vec3]) {
        #[cfg(target_arch = "x86_64")]
        if crate::parallel::has_avx() {
            // SAFETY: AVX was detected at run time.
            return unsafe { self.chunk_avx(first, fs) };
        }
        for (k, f) in fs.iter_mut().enumerate() {
            *f = self.at_portable(first + k);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    unsafe fn chunk_avx(&self, first: usize, fs: &mut [Vec3]) {
        for (k, f) in fs.iter_mut().enumerate() {
            *f = self.at_avx(first + k);
        }
    }

    /// The force of vertex j ([`Self::chunk`] for one vertex).
    #[inline]
    fn at(&self, j: usize) -> Vec3 {
        #[cfg(target_arch = "x86_64")]
        if crate::parallel::has_avx() {
            // SAFETY: AVX was detected at run time.
            return unsafe { self.at_avx(j) };
        }
        self.at_portable(j)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    #[inline]
    unsafe fn at_avx(&self, j: usize) -> Vec3 {
        let acc = faces_force(
            self.vertex_face_offsets,
            (self.vertex_faces, self.vertex_corners),
            self.face_forces,
            j,
        );
        let t = self.transpose;
        let range = t.offsets[j] as usize..t.offsets[j + 1] as usize;
        let acc = gather_avx(
            [acc.x, acc.y, acc.z, 0.0],
            (&t.sources[range.clone()], &t.slots[range], &t.weight_first),
            self.h,
            self.jet.flat_weights(),
            &t.centre[self.jet.table(j)],
            j,
        );
        Vec3::new(acc[0], acc[1], acc[2])
    }

    #[inline(always)]
    fn at_portable(&self, j: usize) -> Vec3 {
        let acc = faces_force(
            self.vertex_face_offsets,
            (self.vertex_faces, self.vertex_corners),
            self.face_forces,
            j,
        );
        let t = self.transpose;
        let range = t.offsets[j] as usize..t.offsets[j + 1] as usize;
        let acc = gather_portable(
            [acc.x, acc.y, acc.z, 0.0],
            (&t.sources[range.clone()], &t.slots[range], &t.weight_first),
            self.h,
            self.jet.flat_weights(),
            &t.centre[self.jet.table(j)],
            j,
        );
        Vec3::new(acc[0], acc[1], acc[2])
    }
}

/// Σ_{f∋j} F_f,j (N), the membrane force of vertex j, in the fixed order of its face list.
#[inline(always)]
fn faces_force(
    offsets: &[u32],
    (faces, corners): (&[u32], &[u8]),
    face_forces: &[FaceForce],
    j: usize,
) -> Vec3 {
    let mut acc = Vec3::zeros();
    let range = offsets[j] as usize..offsets[j + 1] as usize;
    for (face, corner) in faces[range.clone()].iter().zip(&corners[range]) {
        let ([f1, f2], _) = &face_forces[*face as usize];
        // Indexed, not branched on: the corner pattern defeats the branch predictor.
        acc += [-(f1 + f2), *f1, *f2][*corner as usize];
    }
    acc
}

/// The jet part of the gather at vertex j, starting from `acc`:
/// `acc − Σ_k [Σ_{(i, e) ∈ sources} H_k(i) w_ek − H_k(j) centre_k]`, per lane, in a fixed order
/// (inlined into [`GatherContext::at`], which is compiled for AVX where the CPU has it).
/// [`gather_portable`] in 256-bit AVX intrinsics: the same operations per lane in the same
/// order, except that each multiply-add of the source terms is fused (one rounding instead of
/// two), so equal to it up to round-off (see `parallel::has_avx`).
///
/// # Safety
/// The CPU must support AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
#[inline]
unsafe fn gather_avx(
    acc: Lanes,
    (sources, slots, first): (&[u32], &[u16], &[u32]),
    h: &[Generalized],
    weights: &[[Real; 5]],
    centre: &[Real; 5],
    j: usize,
) -> Lanes {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_set1_pd,
        _mm256_setzero_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
    };
    let neg = _mm256_set1_pd(-0.0);
    let hj = &h[j];
    let tj = hj[0][3] * centre[2] + hj[1][3] * centre[3] + hj[2][3] * centre[4];
    let row = |r: &Lanes| _mm256_loadu_pd(r.as_ptr());
    // Odd sources (and the centre) in `a`, even ones in `b`; unrolled by two so that the six
    // accumulators stay in registers.
    let mut a0 = _mm256_xor_pd(_mm256_mul_pd(row(&hj[0]), _mm256_set1_pd(centre[0])), neg);
    let mut a1 = _mm256_xor_pd(_mm256_mul_pd(row(&hj[1]), _mm256_set1_pd(centre[1])), neg);
    let mut a2 = _mm256_xor_pd(_mm256_mul_pd(row(&hj[2]), _mm256_set1_pd(tj)), neg);
    let (mut b0, mut b1, mut b2) = (
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
        _mm256_setzero_pd(),
    );
    // acc_r += H_r(i) w_r (fused multiply-add), r = 0, 1, 2 (row 2 with its scalar t).
    let term = |i: u32, e: u16, acc: [__m256d; 3]| {
        // SAFETY: every source lies inside `h` and `first`, every row inside `weights`
        // (`GatherContext::check`, called before every gather).
        let (hi, w) = unsafe {
            let row = *first.get_unchecked(i as usize) as usize + e as usize;
            (h.get_unchecked(i as usize), weights.get_unchecked(row))
        };
        // t = s_2 w_2 + s_3 w_3 + s_4 w_4 in all lanes (broadcast loads, no shuffles).
        let b = |x: &Real| _mm256_set1_pd(*x);
        let t = _mm256_fmadd_pd(
            b(&hi[2][3]),
            b(&w[4]),
            _mm256_fmadd_pd(b(&hi[1][3]), b(&w[3]), _mm256_mul_pd(b(&hi[0][3]), b(&w[2]))),
        );
        [
            _mm256_fmadd_pd(row(&hi[0]), b(&w[0]), acc[0]),
            _mm256_fmadd_pd(row(&hi[1]), b(&w[1]), acc[1]),
            _mm256_fmadd_pd(row(&hi[2]), t, acc[2]),
        ]
    };
    let n = sources.len().min(slots.len());
    let mut m = 0;
    while m + 1 < n {
        [b0, b1, b2] = term(sources[m], slots[m], [b0, b1, b2]);
        [a0, a1, a2] = term(sources[m + 1], slots[m + 1], [a0, a1, a2]);
        m += 2;
    }
    if m < n {
        [b0, b1, b2] = term(sources[m], slots[m], [b0, b1, b2]);
    }
    let (p0, p1, p2) = (
        _mm256_add_pd(a0, b0),
        _mm256_add_pd(a1, b1),
        _mm256_add_pd(a2, b2),
    );
    let sum = _mm256_add_pd(_mm256_add_pd(p0, p1), p2);
    let out = _mm256_sub_pd(_mm256_loadu_pd(acc.as_ptr()), sum);
    let mut o = [0.0; 4];
    _mm256_storeu_pd(o.as_mut_ptr(), out);
    [o[0], o[1], o[2], acc[3]]
}

#[inline(always)]
fn gather_portable(
    acc: Lanes,
    (sources, slots, first): (&[u32], &[u16], &[u32]),
    h: &[Generalized],
    weights: &[[Real; 5]],
    centre: &[Real; 5],
    j: usize,
) -> Lanes {
    // Three partial sums (independent dependency chains): the two tangential rows
    // part_β = Σ_i H_β(i) w_ijβ − H_β(j) Σ_l w_jlβ, and the normal one
    // part_n = Σ_i a_3(i) t_i − a_3(j) t_j with t_i = Σ_{k≥2} s_k(i) w_ijk (t_j with the centre
    // sums), which is Σ_{k≥2} of the same terms since H_k = s_k a_3. Lane 3 of the sums carries
    // the scalars along and is discarded.
    // Each row is summed as two partial sums (the centre term and the odd sources; the even
    // sources), added at the end: shorter add dependency chains.
    let hj = &h[j];
    let tj = hj[0][3] * centre[2] + hj[1][3] * centre[3] + hj[2][3] * centre[4];
    let mut part = [[[0.0; 4]; 3]; 2];
    for l in 0..4 {
        part[0][0][l] = -(hj[0][l] * centre[0]);
        part[0][1][l] = -(hj[1][l] * centre[1]);
        part[0][2][l] = -(hj[2][l] * tj);
    }
    for (n, (i, e)) in sources.iter().zip(slots).enumerate() {
        let hi = &h[*i as usize];
        let w = &weights[first[*i as usize] as usize + *e as usize];
        let t = hi[0][3] * w[2] + hi[1][3] * w[3] + hi[2][3] * w[4];
        let part = &mut part[(n & 1) ^ 1];
        for l in 0..4 {
            part[0][l] += hi[0][l] * w[0];
            part[1][l] += hi[1][l] * w[1];
            part[2][l] += hi[2][l] * t;
        }
    }
    let mut out = acc;
    for l in 0..3 {
        let r = [0, 1, 2].map(|r| part[0][r][l] + part[1][r][l]);
        out[l] -= (r[0] + r[1]) + r[2];
    }
    out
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
