//! The sweep's schedule: parts for threads (owner computes), blocks of sources, the four-vertex
//! kernel over each block and the interleaved faces (see the module above for why every F_j
//! receives its terms in one fixed order).

use std::time::Duration;
use web_time::Instant;

use super::kernel::variational_stress;
use super::membrane::faces_into;
use super::ChunkSummary;
use super::{LawChoice, Outputs, PhaseTimes, Source, Sweep, BLOCK, CHUNK};
use crate::constitutive::law::{RestV, Tensors};
use crate::forces::Membrane;
use crate::geometry::jet::{jet_geometry, JetGeom};
use crate::geometry::stencil::Lanes;
use crate::math::{Real, Vec3};
use crate::simd::{Batch4, P4};

/// The laws of one sweep instance: the vertex kernel's (`vertex`, with the stretching term in
/// the vertex energy when `stretch`) and the P1 faces' (`face`).
#[derive(Clone, Copy)]
struct Laws<T> {
    vertex: T,
    face: T,
    stretch: bool,
}

impl<T: Tensors> Laws<T> {
    /// All of Φ on the faces, the vertex energy without stretching (the default membrane).
    fn faces(t: T) -> Self {
        Self {
            vertex: t,
            face: t,
            stretch: false,
        }
    }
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
    pub(crate) fn run(&self, parts: usize, out: Outputs<'_>) -> PhaseTimes {
        let n = out.acc.len();
        debug_assert!(out.forces.len() == n && out.sums.len() == n.div_ceil(CHUNK));
        let mut t = PhaseTimes::default();
        self.parts(0, parts.max(1), parts.max(1), out, &mut t);
        t
    }

    /// Parts `k0..k1` of `parts`, whose vertices' outputs are `out`, split in halves joined
    /// in parallel.
    fn parts(&self, k0: usize, k1: usize, parts: usize, out: Outputs<'_>, t: &mut PhaseTimes) {
        let n = self.positions.len();
        if k1 - k0 == 1 {
            let (a, b) = (Self::bound(n, k0, parts), Self::bound(n, k1, parts));
            let times = self.part(a, b, out);
            if k0 == 0 {
                *t = times;
            }
            return;
        }
        let mid = (k0 + k1) / 2;
        let (a, m) = (Self::bound(n, k0, parts), Self::bound(n, mid, parts));
        let (out0, out1) = out.split_at(m - a);
        let mut t1 = PhaseTimes::default();
        crate::parallel::join(
            || self.parts(k0, mid, parts, out0, t),
            || self.parts(mid, k1, parts, out1, &mut t1),
        );
    }

    /// One part: the vertices `a..b` it owns, whose outputs are `out`. The law is chosen here,
    /// once per part: each choice is its own instance of the sweep (the paper's law keeps its
    /// arithmetic and reads no material axes).
    fn part(&self, a: usize, b: usize, out: Outputs<'_>) -> PhaseTimes {
        if a >= b {
            return PhaseTimes::default();
        }
        match self.law {
            LawChoice::Paper(m) => self.part_split(m, a, b, out),
            LawChoice::General(g) => self.part_split(g, a, b, out),
        }
    }

    /// [`Self::part`] with the tensors `t`, split between the vertices and the faces by the
    /// membrane rule: the faces carry all of Φ ([`Membrane::Faces`]), or the share β of it and
    /// the vertex strains the rest ([`Membrane::Jet`]).
    fn part_split<T: Tensors>(&self, t: T, a: usize, b: usize, out: Outputs<'_>) -> PhaseTimes {
        match self.membrane {
            Membrane::Faces => self.part_law(Laws::faces(t), a, b, out),
            Membrane::Jet { faces } => self.part_law(
                Laws {
                    vertex: t.with_stretch_scaled(1.0 - faces),
                    face: t.with_stretch_scaled(faces),
                    stretch: true,
                },
                a,
                b,
                out,
            ),
        }
    }

    /// [`Self::part`] with the laws `t`: AVX lanes where detected, else portable ones.
    fn part_law<T: Tensors>(&self, t: Laws<T>, a: usize, b: usize, out: Outputs<'_>) -> PhaseTimes {
        #[cfg(target_arch = "x86_64")]
        if crate::parallel::has_avx() {
            // SAFETY: AVX and FMA were detected at run time.
            return unsafe { self.part_avx(t, a, b, out) };
        }
        self.part_lanes::<P4, T>(t, a, b, out, |p, i| self.jet.apply_padded_portable(p, i))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    unsafe fn part_avx<T: Tensors>(
        &self,
        t: Laws<T>,
        a: usize,
        b: usize,
        out: Outputs<'_>,
    ) -> PhaseTimes {
        self.part_lanes::<crate::simd::A4, T>(t, a, b, out, |p, i| {
            // SAFETY: this function runs only where AVX and FMA were detected.
            unsafe { self.jet.apply_padded_intrinsics(p, i) }
        })
    }

    /// [`Self::part`] with lane type `V` (four vertices per batch in the vertex pass; one
    /// 3-vector plus a scalar per register in the scatter) and the stencil sums
    /// `stencil_sums(padded, i)` (lanes x, y, z, 0) for a [`Source::Padded`] sweep.
    #[inline(always)]
    fn part_lanes<V: Batch4, T: Tensors>(
        &self,
        laws: Laws<T>,
        a: usize,
        b: usize,
        out: Outputs<'_>,
        stencil_sums: impl Fn(&[Lanes], usize) -> [Lanes; 5],
    ) -> PhaseTimes {
        let t0 = Instant::now();
        let Outputs { acc, forces, sums } = out;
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
                    let axes = if T::AXES {
                        &self.face_axes[fdone..end]
                    } else {
                        &[]
                    };
                    faces_into::<V, T>(
                        laws.face,
                        &d.faces[fdone..end],
                        axes,
                        self.positions,
                        a,
                        acc,
                    );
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
                    self.kernel_range::<V, T>(
                        laws,
                        k,
                        hi,
                        (a, len),
                        sums,
                        &stencil_sums,
                        |i, hr| {
                            hbuf[i - k] = *hr;
                        },
                    );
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
                self.kernel_range::<V, T>(
                    laws,
                    k,
                    block_end,
                    (a, len),
                    sums,
                    &stencil_sums,
                    |i, hr| {
                        self.scatter::<V>(i, hr, a, acc);
                    },
                );
                k = block_end;
            }
            faces_to!(face_block(blk + 1));
        }
        // The faces after the last block's (their sources, beyond s1, reach no vertex here).
        if f1 > fdone {
            let t = Instant::now();
            let axes = if T::AXES {
                &self.face_axes[fdone..f1]
            } else {
                &[]
            };
            faces_into::<V, T>(laws.face, &d.faces[fdone..f1], axes, self.positions, a, acc);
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
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn kernel_range<V: Batch4, T: Tensors>(
        &self,
        laws: Laws<T>,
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
            let ax = if T::AXES {
                let x = [
                    &self.axes[idx[0]],
                    &self.axes[idx[1]],
                    &self.axes[idx[2]],
                    &self.axes[idx[3]],
                ];
                [0, 1, 2, 3].map(|c| V::from_lanes([x[0][c], x[1][c], x[2][c], x[3][c]]))
            } else {
                [V::splat(0.0); 4]
            };
            let s = variational_stress(laws.vertex, &g, &r, &ax, area, laws.stretch);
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
            let bend = (area * s.law.density[1]).to_lanes();
            let coupling = (area * s.law.density[2]).to_lanes();
            let stretch = laws.stretch.then(|| (area * s.law.density[0]).to_lanes());
            let count = (hi - k).min(4);
            // The fold barrier (forces::fold), per lane where it acts: its gradient into H_0,
            // H_1 (of every source, owned or not: it reaches the owned vertices through the
            // scatter), its energy into the owner's summary. Nothing is added elsewhere.
            let mut fold = [None; 4];
            if let Some(fb) = &self.fold {
                if (0..count).any(|l| fb.acts(det[l] / rest[l].metric.det)) {
                    let t = g.t.map(|tc| tc.map(|c| c.to_lanes()));
                    let a = g.a.map(|c| c.to_lanes());
                    for l in 0..count {
                        let rd = rest[l].metric.det;
                        if fb.acts(det[l] / rd) {
                            let tl = t.map(|tc| tc.map(|c| c[l]));
                            let (e, grad) =
                                fb.vertex(self.areas[idx[l]], rd, &tl, &a.map(|c| c[l]));
                            for c in 0..3 {
                                h[0][c][l] += grad[0][c];
                                h[1][c][l] += grad[1][c];
                            }
                            fold[l] = Some(e);
                        }
                    }
                }
            }
            for l in 0..count {
                let i = idx[l];
                if owned(i) {
                    let finite = |x: &[[Real; 4]; 3]| x.iter().all(|c| c[l].is_finite());
                    let degenerate = !(det[l] > 0.0 && finite(&bb) && finite(&nrm));
                    let ratio = det[l] / rest[l].metric.det;
                    sums[i / CHUNK - first_chunk].add(
                        i,
                        degenerate,
                        ratio,
                        [bend[l], coupling[l]],
                        stretch.map(|e| e[l]),
                        fold[l],
                    );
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
}
