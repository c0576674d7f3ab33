//! The variational scheme's force sweep (spec §5.4(d), docs/method.md §3): jet geometry,
//! stresses and the nodal forces F = −∂E_h/∂r in one pass over the vertices and one over the
//! faces, each vertex **scattering** its terms into the forces of its stencil.
//!
//! ```text
//! F_j = − Σ_{i : j ∈ S_i ∪ {i}} Σ_k w_ijk H_k(i)  +  Σ_{f ∋ j} F_f,j
//! ```
//! with H_k(i) = A_i G_k(i) the generalized stresses of [`kernel::variational_stress`],
//! w_ijk the jet weights (w_iik = −Σ_l w_ilk) and F_f,j the P1 membrane force of face f on its
//! corner j.
//!
//! **Order and determinism.** Every F_j is accumulated in one fixed order: the jet terms in
//! increasing source i, then the faces in increasing face index, starting from zero, in a
//! four-lane accumulator `[F_x, F_y, F_z, Σ_{f∋j} E_f / 3]`. For threads, the vertices are cut
//! into contiguous parts, each owned by one task ("owner computes"): a task computes every
//! source and face that reaches one of its vertices (a superset of its own range, so the few
//! sources near a cut are computed by both neighbours, bitwise alike) and adds only into the
//! vertices it owns. Each F_j therefore sees the same terms in the same order for any number
//! of parts, and the results are bitwise identical for any thread count. The energy partial
//! sums are per fixed chunk of [`CHUNK`] vertices, by the chunk's owner.

pub(crate) mod kernel;
mod membrane;
mod scatter;
mod sweep;

#[cfg(test)]
pub(crate) use membrane::membrane_face as membrane_face_forces;

use crate::constitutive::law::{General, Moduli};
use crate::diagnostics::vec_bytes;
use crate::geometry::stencil::{JetOperator, Lanes};
use crate::geometry::{RestVertex, VertexGeometry};
use crate::math::{Mat2, Point3, Real, Vec3};
use std::time::Duration;

/// Vertices per energy partial sum and per unit of the parts' boundaries.
pub(crate) const CHUNK: usize = 64;

/// Vertices per block of the global schedule: block B's sources (vertices B·BLOCK..), then the
/// faces up to the last one incident to a vertex of blocks ≤ B, then block B + 1, and so on,
/// so that the accumulators a block touches are still in cache when its faces add to them.
/// Every part follows the same schedule (restricted to its sources and faces), so the order of
/// the terms of each F_j does not depend on the parts.
const BLOCK: usize = 512;

/// P1 membrane data of one face: its corners, D⁻¹ of the rest edge matrix in an orthonormal
/// frame of the rest triangle, and the rest area (m²).
#[derive(Debug, Clone, Copy)]
pub(crate) struct MembraneFace {
    pub corners: [u32; 3],
    pub rest_inverse: Mat2,
    pub rest_area: Real,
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
    /// Σ k A_i g(ρ_i) of the fold barrier over the chunk's vertices where it acts (J).
    pub fold: Real,
    /// How many of the chunk's vertices the fold barrier acts on.
    pub folded: u32,
    pub degenerate: bool,
    pub collapse: Option<(usize, Real)>,
}

impl ChunkSummary {
    /// Adds vertex i to the summary: whether it is degenerate, its area ratio a/A, its
    /// rest-area-weighted bending and coupling energies A_i W_i (J), its stretching energy
    /// where the vertex energy holds one (the jet membrane, J) and its fold-barrier energy
    /// where the barrier acts (J, [`crate::forces::fold`]). The vertices of a chunk are added in
    /// index order.
    #[inline(always)]
    pub(crate) fn add(
        &mut self,
        i: usize,
        degenerate: bool,
        ratio: Real,
        [bend, coupling]: [Real; 2],
        stretch: Option<Real>,
        fold: Option<Real>,
    ) {
        self.degenerate |= degenerate;
        if let Some(e) = stretch {
            self.stretch += e;
        }
        if let Some(e) = fold {
            self.fold += e;
            self.folded += 1;
        }
        // The simulation's collapse check, while the vertex is in registers.
        if self.collapse.is_none() && !(ratio > 1e-8) {
            self.collapse = Some((i, ratio));
        }
        self.bend += bend;
        self.coupling += coupling;
    }
}

impl MembraneFace {
    /// Face `corners` at the rest positions `rest`: D⁻¹ of its edge matrix in an orthonormal
    /// frame of the rest triangle (t along the first edge, b = n × t; zero for a degenerate
    /// face) and its rest area.
    pub(crate) fn at_rest(corners: [u32; 3], rest: &[Point3]) -> Self {
        let [p0, p1, p2] = corners.map(|v| rest[v as usize]);
        let (e1, e2) = (p1 - p0, p2 - p0);
        let n = e1.cross(&e2);
        let t = e1.normalize();
        let b = n.normalize().cross(&t);
        let d = Mat2::new(e1.dot(&t), e2.dot(&t), e1.dot(&b), e2.dot(&b));
        Self {
            corners,
            rest_inverse: d.try_inverse().unwrap_or_else(Mat2::zeros),
            rest_area: 0.5 * n.norm(),
        }
    }
}

/// The warp `[cos θ, sin θ]` of face `corners` in the orthonormal frame of its rest triangle
/// used by [`MembraneFace::at_rest`] (t along the first edge, b = n × t): the 3-D `warp`
/// projected into the face plane, normalized. `Err(ratio)` (|projection| / |warp|) when below
/// [`crate::material::WARP_TOLERANCE`] or not finite (also for a degenerate face).
pub(crate) fn face_warp(
    corners: [u32; 3],
    rest: &[Point3],
    warp: &Vec3,
) -> Result<[Real; 2], Real> {
    let [p0, p1, p2] = corners.map(|v| rest[v as usize]);
    let (e1, e2) = (p1 - p0, p2 - p0);
    let n = e1.cross(&e2).normalize();
    let t = e1.normalize();
    let b = n.cross(&t);
    let (c, s) = (warp.dot(&t), warp.dot(&b));
    let len = (c * c + s * s).sqrt();
    let ratio = len / warp.norm();
    if !(ratio >= crate::material::WARP_TOLERANCE && ratio.is_finite()) {
        return Err(ratio);
    }
    Ok([c / len, s / len])
}

/// The sweep's structure, precomputed from the rest state.
#[derive(Debug, Clone, Default)]
pub(crate) struct SweepData {
    pub faces: Vec<MembraneFace>,
    /// −Σ_l w_lk per jet weight table: the weights w_iik of a vertex's own entry.
    pub neg_centre: Vec<[Real; 5]>,
    /// Barycentric rest areas Σ_{f∋j} A_f/3 (m²), the divisor of the displayed stretching
    /// density.
    pub share_areas: Vec<Real>,
    /// For every j, the largest source index of any vertex j′ ≤ j (sources of j′: the i with
    /// j′ ∈ S_i ∪ {i}); a prefix maximum.
    pub reach: Vec<u32>,
    /// For every j, the smallest source index of any vertex j′ ≥ j; a suffix minimum.
    pub back: Vec<u32>,
    /// For every j, one past the largest face index incident to any j′ ≤ j (prefix maximum).
    pub face_reach: Vec<u32>,
    /// For every j, the smallest face index incident to any j′ ≥ j (suffix minimum).
    pub face_back: Vec<u32>,
}

impl SweepData {
    /// Bytes held (capacities × element sizes).
    pub(crate) fn heap_bytes(&self) -> usize {
        vec_bytes(&self.faces)
            + vec_bytes(&self.neg_centre)
            + vec_bytes(&self.share_areas)
            + vec_bytes(&self.reach)
            + vec_bytes(&self.back)
            + vec_bytes(&self.face_reach)
            + vec_bytes(&self.face_back)
    }

    /// Builds the structure for the jet operator `jet`, the faces and their rest data.
    pub(crate) fn new(n: usize, jet: &JetOperator, faces: Vec<MembraneFace>) -> Self {
        let neg_centre = (0..jet.n_tables())
            .map(|t| {
                let mut c = [0.0; 5];
                for w in jet.table_rows(t) {
                    for k in 0..5 {
                        c[k] += w[k];
                    }
                }
                c.map(|x| -x)
            })
            .collect();
        // Smallest and largest source of every target (a vertex is its own source).
        let mut lo: Vec<u32> = (0..n as u32).collect();
        let mut hi = lo.clone();
        for i in 0..n {
            for j in jet.stencil(i).0 {
                lo[j.idx()] = lo[j.idx()].min(i as u32);
                hi[j.idx()] = hi[j.idx()].max(i as u32);
            }
        }
        let (mut flo, mut fhi) = (vec![u32::MAX; n], vec![0u32; n]);
        let mut share_areas = vec![0.0; n];
        for (f, face) in faces.iter().enumerate() {
            for c in face.corners {
                let c = c as usize;
                flo[c] = flo[c].min(f as u32);
                fhi[c] = fhi[c].max(f as u32 + 1);
                share_areas[c] += face.rest_area / 3.0;
            }
        }
        let prefix_max = |v: Vec<u32>| {
            let mut m = 0;
            v.into_iter()
                .map(|x| {
                    m = m.max(x);
                    m
                })
                .collect::<Vec<_>>()
        };
        let suffix_min = |mut v: Vec<u32>| {
            let mut m = u32::MAX;
            for x in v.iter_mut().rev() {
                m = m.min(*x);
                *x = m;
            }
            v
        };
        Self {
            faces,
            neg_centre,
            share_areas,
            reach: prefix_max(hi),
            back: suffix_min(lo),
            face_reach: prefix_max(fhi),
            face_back: suffix_min(flo),
        }
    }
}

/// The tensors a sweep evaluates (one instance of the sweep each).
#[derive(Debug, Clone, Copy)]
pub(crate) enum LawChoice {
    /// The paper's isotropic ν = 1/3 law, ζ C, ξ C, φ C (its original arithmetic).
    Paper(Moduli),
    /// General frame tensors (any ν, orthotropic) on the material axes.
    General(General),
}

/// Where the sweep takes each vertex's geometry from.
#[derive(Clone, Copy)]
pub(crate) enum Source<'a> {
    /// Positions padded to four lanes: the jet stencil sums and [`jet_geometry`] (the step).
    Padded(&'a [Lanes]),
    /// Records of a previous `Estimator::update` (the two-call path; bitwise the same values).
    Stored(&'a [VertexGeometry]),
}

/// The read-only inputs of one sweep.
#[derive(Clone, Copy)]
pub(crate) struct Sweep<'a> {
    pub jet: &'a JetOperator,
    pub data: &'a SweepData,
    pub law: LawChoice,
    /// Per vertex `[d^0, d^1, e^0, e^1]`: the material axes in chart components (read by the
    /// general law only; empty for the paper's).
    pub axes: &'a [[Real; 4]],
    /// Per face `[cos θ, sin θ]`: the warp in the face's orthonormal rest frame (general law
    /// only).
    pub face_axes: &'a [[Real; 2]],
    pub rest: &'a [RestVertex],
    pub areas: &'a [Real],
    pub positions: &'a [Point3],
    pub source: Source<'a>,
    /// The fold barrier in effect (`None`: off).
    pub fold: Option<crate::forces::fold::ActiveBarrier>,
    /// Where the stretching energy lives (P1 faces, or mostly the vertex strains).
    pub membrane: crate::forces::Membrane,
    /// Run the kernel and the scatter of each CHUNK of sources one after the other, timed
    /// apart (a diagnostic for the stage breakdown: the same results, a little slower).
    pub split: bool,
}

/// What a sweep (or one part of it) writes: per vertex the accumulators `acc` (four lanes, see
/// above) and the forces (N), per [`CHUNK`] vertices the summaries `sums`.
pub(crate) struct Outputs<'a> {
    pub acc: &'a mut [Lanes],
    pub forces: &'a mut [Vec3],
    pub sums: &'a mut [ChunkSummary],
}

impl<'a> Outputs<'a> {
    /// The outputs of the first `m` vertices (a multiple of [`CHUNK`]) and of the rest.
    fn split_at(self, m: usize) -> (Self, Self) {
        let (acc0, acc1) = self.acc.split_at_mut(m);
        let (forces0, forces1) = self.forces.split_at_mut(m);
        let (sums0, sums1) = self.sums.split_at_mut(m / CHUNK);
        (
            Outputs {
                acc: acc0,
                forces: forces0,
                sums: sums0,
            },
            Outputs {
                acc: acc1,
                forces: forces1,
                sums: sums1,
            },
        )
    }
}

/// The wall time of a part's phases (the first part's, for the stage breakdown).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PhaseTimes {
    /// Jet stencil sums, geometry, stresses, densities and H (the four-vertex kernel); with
    /// the scatter of the jet terms too unless the sweep is split.
    pub kernel: Duration,
    /// The scatter of the jet terms (split sweep only; zero otherwise).
    pub scatter: Duration,
    /// Membrane faces and their scatter.
    pub faces: Duration,
    /// Copy-out of the forces and the energy partial sums.
    pub finish: Duration,
}
