//! The variational scheme's force sweep (spec §5.4(d), docs/method.md §3): jet geometry,
//! stresses and the nodal forces F = −∂E_h/∂r in one pass over the vertices and one over the
//! faces, each vertex **scattering** its terms into the forces of its stencil.
//!
//! ```text
//! F_j = − Σ_{i : j ∈ S_i ∪ {i}} Σ_k w_ijk H_k(i)  +  Σ_{f ∋ j} F_f,j
//! ```
//! with H_k(i) = A_i G_k(i) the generalized stresses of [`crate::kernel::variational_stress`],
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

use crate::forces::ChunkSummary;
use crate::geometry::stencil::{JetOperator, Lanes};
use crate::geometry::{RestVertex, VertexGeometry};
use crate::kernel::{jet_geometry, variational_stress, JetGeom, Moduli, RestV};
use crate::math::{Mat2, Point3, Real, Vec3};
use crate::simd::{Batch4, P4};
use std::time::{Duration, Instant};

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
    pub moduli: Moduli,
    pub rest: &'a [RestVertex],
    pub areas: &'a [Real],
    pub positions: &'a [Point3],
    pub source: Source<'a>,
    /// Run the kernel and the scatter of each CHUNK of sources one after the other, timed
    /// apart (a diagnostic for the stage breakdown: the same results, a little slower).
    pub split: bool,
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

impl Sweep<'_> {
    /// The first vertex of part `k` of `parts` (a multiple of [`CHUNK`]; part `parts` ends at n).
    fn bound(n: usize, k: usize, parts: usize) -> usize {
        if k >= parts {
            n
        } else {
            ((n * k / parts) / CHUNK * CHUNK).min(n)
        }
    }

    /// Runs the sweep in `parts` parts (1: on the calling thread; more: in parallel tasks):
    /// `acc` (four lanes per vertex, see the module doc), `forces` (N) and the chunk summaries
    /// `sums` (one per [`CHUNK`] vertices) are overwritten. Returns the phase times of part 0.
    pub(crate) fn run(
        &self,
        parts: usize,
        acc: &mut [Lanes],
        forces: &mut [Vec3],
        sums: &mut [ChunkSummary],
    ) -> PhaseTimes {
        let n = acc.len();
        debug_assert!(forces.len() == n && sums.len() == n.div_ceil(CHUNK));
        let mut t = PhaseTimes::default();
        self.parts(0, parts.max(1), parts.max(1), acc, forces, sums, &mut t);
        t
    }

    /// Parts `k0..k1` of `parts`, whose vertices `acc`, `forces` and chunks `sums` are, split
    /// in halves joined in parallel.
    #[allow(clippy::too_many_arguments)]
    fn parts(
        &self,
        k0: usize,
        k1: usize,
        parts: usize,
        acc: &mut [Lanes],
        forces: &mut [Vec3],
        sums: &mut [ChunkSummary],
        t: &mut PhaseTimes,
    ) {
        let n = self.positions.len();
        if k1 - k0 == 1 {
            let (a, b) = (Self::bound(n, k0, parts), Self::bound(n, k1, parts));
            let times = self.part(a, b, acc, forces, sums);
            if k0 == 0 {
                *t = times;
            }
            return;
        }
        let mid = (k0 + k1) / 2;
        let (a, m) = (Self::bound(n, k0, parts), Self::bound(n, mid, parts));
        let (acc0, acc1) = acc.split_at_mut(m - a);
        let (f0, f1) = forces.split_at_mut(m - a);
        let (s0, s1) = sums.split_at_mut((m - a) / CHUNK);
        let mut t1 = PhaseTimes::default();
        crate::parallel::join(
            || self.parts(k0, mid, parts, acc0, f0, s0, t),
            || self.parts(mid, k1, parts, acc1, f1, s1, &mut t1),
        );
    }

    /// One part: the vertices `a..b` it owns, whose accumulators, forces and chunk summaries
    /// are `acc`, `forces`, `sums`.
    fn part(
        &self,
        a: usize,
        b: usize,
        acc: &mut [Lanes],
        forces: &mut [Vec3],
        sums: &mut [ChunkSummary],
    ) -> PhaseTimes {
        if a >= b {
            return PhaseTimes::default();
        }
        #[cfg(target_arch = "x86_64")]
        if crate::parallel::has_avx() {
            // SAFETY: AVX and FMA were detected at run time.
            return unsafe { self.part_avx(a, b, acc, forces, sums) };
        }
        self.part_lanes::<P4>(a, b, acc, forces, sums, |p, i| {
            self.jet.apply_padded_portable(p, i)
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    unsafe fn part_avx(
        &self,
        a: usize,
        b: usize,
        acc: &mut [Lanes],
        forces: &mut [Vec3],
        sums: &mut [ChunkSummary],
    ) -> PhaseTimes {
        self.part_lanes::<crate::simd::A4>(a, b, acc, forces, sums, |p, i| {
            // SAFETY: this function runs only where AVX and FMA were detected.
            unsafe { self.jet.apply_padded_intrinsics(p, i) }
        })
    }

    /// [`Self::part`] with lane type `V` (four vertices per batch in the vertex pass; one
    /// 3-vector plus a scalar per register in the scatter) and the stencil sums
    /// `stencil_sums(padded, i)` (lanes x, y, z, 0) for a [`Source::Padded`] sweep.
    #[inline(always)]
    fn part_lanes<V: Batch4>(
        &self,
        a: usize,
        b: usize,
        acc: &mut [Lanes],
        forces: &mut [Vec3],
        sums: &mut [ChunkSummary],
        stencil_sums: impl Fn(&[Lanes], usize) -> [Lanes; 5],
    ) -> PhaseTimes {
        let t0 = Instant::now();
        let d = self.data;
        let len = b - a;
        for x in acc.iter_mut() {
            *x = [0.0; 4];
        }
        for s in sums.iter_mut() {
            *s = ChunkSummary::default();
        }
        let first_chunk = a / CHUNK;
        // Sources: every vertex whose terms reach a vertex of a..b.
        let (s0, s1) = (d.back[a] as usize, d.reach[b - 1] as usize + 1);
        // Faces: every face with a corner in a..b, in increasing index, interleaved with the
        // sources by the global block schedule (see BLOCK).
        let zeta = self.moduli.zeta;
        let (f0, f1) = (d.face_back[a] as usize, d.face_reach[b - 1] as usize);
        let n = self.positions.len();
        let face_block = |blk: usize| {
            if blk == 0 {
                0
            } else if blk * BLOCK >= n {
                d.faces.len()
            } else {
                d.face_reach[blk * BLOCK - 1] as usize
            }
        };
        let mut fdone = f0;
        let mut face_time = Duration::ZERO;
        macro_rules! faces_to {
            ($end:expr) => {
                let end = ($end).min(f1);
                if end > fdone {
                    let t = Instant::now();
                    faces_into::<V>(zeta, &d.faces[fdone..end], self.positions, a, acc);
                    fdone = end;
                    face_time += t.elapsed();
                }
            };
        }
        let mut k = s0;
        faces_to!(face_block(s0 / BLOCK));
        // The block's generalized stresses in split mode (see `Sweep::split`).
        let mut hbuf = [[[0.0; 4]; 3]; CHUNK];
        let (mut kernel_time, mut scatter_time) = (Duration::ZERO, Duration::ZERO);
        while k < s1 {
            let blk = k / BLOCK;
            let block_end = ((blk + 1) * BLOCK).min(s1);
            if self.split {
                // Sub-blocks of CHUNK sources: the kernel into `hbuf`, then their scatter.
                while k < block_end {
                    let hi = ((k / CHUNK + 1) * CHUNK).min(block_end);
                    let tk = Instant::now();
                    self.kernel_range::<V>(k, hi, (a, len), sums, &stencil_sums, |i, hr| {
                        hbuf[i - k] = *hr;
                    });
                    let ts = Instant::now();
                    kernel_time += ts - tk;
                    for (i, hr) in (k..hi).zip(&hbuf) {
                        self.scatter::<V>(i, hr, a, acc);
                    }
                    scatter_time += ts.elapsed();
                    k = hi;
                }
            } else {
                // Each source's scatter right after its batch's kernel (the two overlap in
                // the core: measured faster than the split).
                self.kernel_range::<V>(k, block_end, (a, len), sums, &stencil_sums, |i, hr| {
                    self.scatter::<V>(i, hr, a, acc);
                });
                k = block_end;
            }
            faces_to!(face_block(blk + 1));
        }
        // The faces after the last block's (their sources, beyond s1, reach no vertex here).
        if f1 > fdone {
            let t = Instant::now();
            faces_into::<V>(zeta, &d.faces[fdone..f1], self.positions, a, acc);
            face_time += t.elapsed();
        }
        let t2 = Instant::now();
        for (m, (f, x)) in forces.iter_mut().zip(acc.iter()).enumerate() {
            *f = Vec3::new(x[0], x[1], x[2]);
            sums[(a + m) / CHUNK - first_chunk].stretch += x[3];
        }
        PhaseTimes {
            kernel: (t2 - t0).saturating_sub(face_time + scatter_time),
            scatter: scatter_time,
            faces: face_time,
            finish: t2.elapsed(),
        }
    }

    /// The four-vertex kernel for the sources `k0..k1` (batches of four in index order): for
    /// each source i in index order, its chunk summary if the part `own = (a, len)` owns it,
    /// then `sink(i, H(i))` with H(i) in the layout `[[H_0, s_2], [H_1, s_3], [a_3, s_4]]`.
    #[inline(always)]
    fn kernel_range<V: Batch4>(
        &self,
        k0: usize,
        k1: usize,
        (a, len): (usize, usize),
        sums: &mut [ChunkSummary],
        stencil_sums: &impl Fn(&[Lanes], usize) -> [Lanes; 5],
        mut sink: impl FnMut(usize, &[Lanes; 3]),
    ) {
        let owned = |j: usize| j.wrapping_sub(a) < len;
        let first_chunk = a / CHUNK;
        let hi = k1;
        let mut k = k0;
        while k < hi {
            let mut idx = [0; 4];
            for (l, i) in idx.iter_mut().enumerate() {
                *i = (k + l).min(hi - 1);
            }
            let g: JetGeom<V> = match self.source {
                Source::Padded(p) => {
                    let d4 = [
                        stencil_sums(p, idx[0]),
                        stencil_sums(p, idx[1]),
                        stencil_sums(p, idx[2]),
                        stencil_sums(p, idx[3]),
                    ];
                    let mut dv = [[V::splat(0.0); 3]; 5];
                    for (q, dq) in dv.iter_mut().enumerate() {
                        let [x, y, z, _] = V::transpose4([d4[0][q], d4[1][q], d4[2][q], d4[3][q]]);
                        *dq = [x, y, z];
                    }
                    jet_geometry(&dv)
                }
                Source::Stored(stored) => {
                    let gs = [
                        JetGeom::from_vertex_geometry(&stored[idx[0]]),
                        JetGeom::from_vertex_geometry(&stored[idx[1]]),
                        JetGeom::from_vertex_geometry(&stored[idx[2]]),
                        JetGeom::from_vertex_geometry(&stored[idx[3]]),
                    ];
                    JetGeom::from_scalar_lanes(&gs)
                }
            };
            let rest = [
                &self.rest[idx[0]],
                &self.rest[idx[1]],
                &self.rest[idx[2]],
                &self.rest[idx[3]],
            ];
            let rv = RestV::<Real>::from_rest;
            let r = RestV::from_scalar_lanes(&[rv(rest[0]), rv(rest[1]), rv(rest[2]), rv(rest[3])]);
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
            let (bb, nrm) = (
                [g.b[0].to_lanes(), g.b[1].to_lanes(), g.b[2].to_lanes()],
                [g.n[0].to_lanes(), g.n[1].to_lanes(), g.n[2].to_lanes()],
            );
            let bend = (area * s.density[1]).to_lanes();
            let coupling = (area * s.density[2]).to_lanes();
            for l in 0..(hi - k).min(4) {
                let i = idx[l];
                if owned(i) {
                    let finite = |x: &[[Real; 4]; 3]| x.iter().all(|c| c[l].is_finite());
                    let degenerate = !(det[l] > 0.0 && finite(&bb) && finite(&nrm));
                    let ratio = det[l] / rest[l].metric.det;
                    sums[i / CHUNK - first_chunk].add(i, degenerate, ratio, bend[l], coupling[l]);
                }
                sink(
                    i,
                    &[
                        [h[0][0][l], h[0][1][l], h[0][2][l], h[0][3][l]],
                        [h[1][0][l], h[1][1][l], h[1][2][l], h[1][3][l]],
                        [h[2][0][l], h[2][1][l], h[2][2][l], h[2][3][l]],
                    ],
                );
            }
            k += 4;
        }
    }

    /// The jet terms of source i with generalized stresses `hr`: acc_j −= Σ_k w_ijk H_k(i) for
    /// every j ∈ S_i ∪ {i} among the part's vertices `a..a + acc.len()` (lane 3 untouched).
    #[inline(always)]
    fn scatter<V: Batch4>(&self, i: usize, hr: &[Lanes; 3], a: usize, acc: &mut [Lanes]) {
        let len = acc.len();
        // H_0, H_1 and H_k = s_k a_3 (k = 2, 3, 4), lanes x, y, z, 0.
        let a3 = V::from_lanes(hr[2]).with_lane3(0.0);
        let hv = [
            V::from_lanes(hr[0]).with_lane3(0.0),
            V::from_lanes(hr[1]).with_lane3(0.0),
            a3 * V::splat(hr[0][3]),
            a3 * V::splat(hr[1][3]),
            a3 * V::splat(hr[2][3]),
        ];
        let (nb, w) = self.jet.stencil(i);
        for (j, w) in nb.iter().zip(w) {
            let j = j.idx().wrapping_sub(a);
            if j < len {
                let x = &mut acc[j];
                *x = (V::from_lanes(*x) - jet_term(&hv, w)).to_lanes();
            }
        }
        let j = i.wrapping_sub(a);
        if j < len {
            let w = &self.data.neg_centre[self.jet.table(i)];
            let x = &mut acc[j];
            *x = (V::from_lanes(*x) - jet_term(&hv, w)).to_lanes();
        }
    }
}

/// The P1 membrane of `faces` added, in face order, to the accumulators `acc` of the vertices
/// `a..a + acc.len()` among their corners: force lanes x, y, z and the energy share E_f/3 in
/// lane 3. Four faces at a time, one per lane, with the operations of [`membrane_face`] per
/// component (so bitwise its values); a last batch of fewer faces repeats its last face in the
/// spare lanes, whose results are discarded.
#[inline(always)]
fn faces_into<V: Batch4>(
    zeta: Real,
    faces: &[MembraneFace],
    positions: &[Point3],
    a: usize,
    acc: &mut [Lanes],
) {
    let len = acc.len();
    let n = faces.len();
    let (half, one, two, z) = (V::splat(0.5), V::splat(1.0), V::splat(2.0), V::splat(zeta));
    let mut k = 0;
    while k < n {
        let f = [
            &faces[k],
            &faces[(k + 1).min(n - 1)],
            &faces[(k + 2).min(n - 1)],
            &faces[(k + 3).min(n - 1)],
        ];
        macro_rules! lanes {
            ($($field:tt)+) => {
                V::from_lanes([f[0].$($field)+, f[1].$($field)+, f[2].$($field)+, f[3].$($field)+])
            };
        }
        let (p0, p1, p2) = (
            corner_lanes::<V>(positions, &f, 0),
            corner_lanes::<V>(positions, &f, 1),
            corner_lanes::<V>(positions, &f, 2),
        );
        let d00 = lanes!(rest_inverse[(0, 0)]);
        let d01 = lanes!(rest_inverse[(0, 1)]);
        let d10 = lanes!(rest_inverse[(1, 0)]);
        let d11 = lanes!(rest_inverse[(1, 1)]);
        let area = lanes!(rest_area);
        let mut f0 = [z; 3];
        let mut f1 = [z; 3];
        for c in 0..3 {
            let (e1, e2) = (p1[c] - p0[c], p2[c] - p0[c]);
            f0[c] = e1 * d00 + e2 * d10;
            f1[c] = e1 * d01 + e2 * d11;
        }
        let (c00, c01, c11) = (dot3v(&f0, &f0), dot3v(&f0, &f1), dot3v(&f1, &f1));
        // membrane_stress, per lane.
        let e00 = half * (c00 - one);
        let e01 = half * c01;
        let e11 = half * (c11 - one);
        let tr = e00 + e11;
        let (s00, s01, s11) = (z * (tr + two * e00), z * (two * e01), z * (tr + two * e11));
        let w = half * z * (tr * tr + two * (e00 * e00 + two * (e01 * e01) + e11 * e11));
        let na = -area;
        let mut g = [[z; 3]; 3];
        for c in 0..3 {
            let q0 = f0[c] * s00 + f1[c] * s01;
            let q1 = f0[c] * s01 + f1[c] * s11;
            g[1][c] = (q0 * d00 + q1 * d01) * na;
            g[2][c] = (q0 * d10 + q1 * d11) * na;
            g[0][c] = -(g[1][c] + g[2][c]);
        }
        let share = ((area * w) / V::splat(3.0)).to_lanes();
        let g = [
            [g[0][0].to_lanes(), g[0][1].to_lanes(), g[0][2].to_lanes()],
            [g[1][0].to_lanes(), g[1][1].to_lanes(), g[1][2].to_lanes()],
            [g[2][0].to_lanes(), g[2][1].to_lanes(), g[2][2].to_lanes()],
        ];
        for l in 0..(n - k).min(4) {
            for (c, gc) in f[l].corners.iter().zip(&g) {
                let j = (*c as usize).wrapping_sub(a);
                if j < len {
                    let x = &mut acc[j];
                    let add = V::from_lanes([gc[0][l], gc[1][l], gc[2][l], share[l]]);
                    *x = (V::from_lanes(*x) + add).to_lanes();
                }
            }
        }
        k += 4;
    }
}

/// Corner `c`'s position of the four faces `f`, components x, y, z, one face per lane.
#[inline(always)]
fn corner_lanes<V: Batch4>(positions: &[Point3], f: &[&MembraneFace; 4], c: usize) -> [V; 3] {
    let p = [
        &positions[f[0].corners[c] as usize],
        &positions[f[1].corners[c] as usize],
        &positions[f[2].corners[c] as usize],
        &positions[f[3].corners[c] as usize],
    ];
    [
        V::from_lanes([p[0].x, p[1].x, p[2].x, p[3].x]),
        V::from_lanes([p[0].y, p[1].y, p[2].y, p[3].y]),
        V::from_lanes([p[0].z, p[1].z, p[2].z, p[3].z]),
    ]
}

/// (x_0 y_0 + x_1 y_1) + x_2 y_2, per lane.
#[inline(always)]
fn dot3v<V: Batch4>(x: &[V; 3], y: &[V; 3]) -> V {
    (x[0] * y[0] + x[1] * y[1]) + x[2] * y[2]
}

/// Σ_k w_k H_k of one source vertex for the weights `w` of one of its stencil entries:
/// `w_0 H_0 + (w_1 H_1 + (w_2 H_2 + (w_3 H_3 + w_4 H_4)))` with `hv` = [H_0, …, H_4] (lanes
/// x, y, z, 0). Fused multiply-adds where the lane type has them (AVX + FMA).
#[inline(always)]
fn jet_term<V: Batch4>(hv: &[V; 5], w: &[Real; 5]) -> V {
    let [h0, h1, h2, h3, h4] = *hv;
    let t = h3.mul_add(V::splat(w[3]), h4 * V::splat(w[4]));
    h0.mul_add(
        V::splat(w[0]),
        h1.mul_add(V::splat(w[1]), h2.mul_add(V::splat(w[2]), t)),
    )
}

/// The P1 membrane on one face (spec §5.4(d)): the nodal forces at corners 1 and 2 (N, lanes
/// x, y, z, 0; the force at corner 0 is −(F_1 + F_2)) and the face's stretching energy
/// A_f ½ζ C(ε, ε) (J).
///
/// F = [x_1 − x_0, x_2 − x_0] D⁻¹ (3×2, columns = deformed images of the rest triangle's
/// orthonormal axes), ε = ½(FᵀF − I) (symmetric 2×2, dimensionless), S = ζ(tr ε I + 2ε) (second
/// Piola stress, N/m), nodal forces −A_f F S D⁻ᵀ (column c = corner c + 1). A degenerate rest
/// face has D⁻¹ = 0 and gives zero force and energy. Only `+ − ×`: the same bits in every lane
/// type.
#[cfg(test)]
pub(crate) fn membrane_face<V: Batch4>(
    zeta: Real,
    face: &MembraneFace,
    positions: &[Point3],
) -> (V, V, Real) {
    let [c0, c1, c2] = face.corners;
    let (p0, p1, p2) = (
        &positions[c0 as usize],
        &positions[c1 as usize],
        &positions[c2 as usize],
    );
    let p = [
        V::from_lanes([p0.x, p0.y, p0.z, 0.0]),
        V::from_lanes([p1.x, p1.y, p1.z, 0.0]),
        V::from_lanes([p2.x, p2.y, p2.z, 0.0]),
    ];
    let m = &face.rest_inverse;
    let (d00, d01, d10, d11) = (
        V::splat(m[(0, 0)]),
        V::splat(m[(0, 1)]),
        V::splat(m[(1, 0)]),
        V::splat(m[(1, 1)]),
    );
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let f0 = e1 * d00 + e2 * d10;
    let f1 = e1 * d01 + e2 * d11;
    let (a0, a1) = (f0.to_lanes(), f1.to_lanes());
    let ([s00, s01, s11], w) =
        membrane_stress(zeta, dot3(&a0, &a0), dot3(&a0, &a1), dot3(&a1, &a1));
    let (s00, s01, s11) = (V::splat(s00), V::splat(s01), V::splat(s11));
    let q0 = f0 * s00 + f1 * s01;
    let q1 = f0 * s01 + f1 * s11;
    let na = V::splat(-face.rest_area);
    let h1 = (q0 * d00 + q1 * d01) * na;
    let h2 = (q0 * d10 + q1 * d11) * na;
    (h1, h2, face.rest_area * w)
}

/// (a_x b_x + a_y b_y) + a_z b_z.
#[cfg(test)]
fn dot3(a: &[Real; 4], b: &[Real; 4]) -> Real {
    (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]
}

/// The strain-to-energy part of the membrane face: from the entries c_αβ = f_α · f_β of FᵀF,
/// the stress S = ζ(tr ε I + 2ε) as (S_00, S_01, S_11) (N/m) and the energy density
/// ½ζ(tr² ε + 2|ε|²) (J/m²).
#[cfg(test)]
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The four-face batches of `faces_into` give bitwise the per-face values of
    /// [`membrane_face`] (forces of the three corners, energy share), faces added in order,
    /// including a last batch of fewer than four faces.
    #[test]
    fn face_batches_equal_the_per_face_membrane_bitwise() {
        let positions: Vec<Point3> = (0..9)
            .map(|k| {
                let k = k as Real;
                Point3::new((0.7 * k).sin(), (1.3 * k).cos(), 0.1 * k)
            })
            .collect();
        let faces: Vec<MembraneFace> = (0..7)
            .map(|f| MembraneFace {
                corners: [f as u32, f as u32 + 1, f as u32 + 2],
                rest_inverse: Mat2::new(1.0 + 0.1 * f as Real, 0.2, -0.3, 0.9),
                rest_area: 0.01 * (f + 1) as Real,
            })
            .collect();
        let zeta = 3.7;
        let mut batched = vec![[0.0; 4]; 9];
        faces_into::<P4>(zeta, &faces, &positions, 0, &mut batched);
        let mut single = vec![[0.0; 4]; 9];
        for face in &faces {
            let (g1, g2, energy) = membrane_face::<P4>(zeta, face, &positions);
            let g0 = -(g1 + g2);
            for (c, g) in face.corners.iter().zip([g0, g1, g2]) {
                let x = &mut single[*c as usize];
                *x = (P4(*x) + g.with_lane3(energy / 3.0)).0;
            }
        }
        let bits = |v: &[Lanes]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&batched), bits(&single));
        assert!(batched.iter().all(|x| x[3] > 0.0));
    }
}
