//! Local fitting operators, precomputed once in the material chart (spec §3.2).
//!
//! Every operator is linear in the data: for a vertex i with stencil S_i and material increments
//! dx_ij = x_j − x_i (in i's chart), a derivative is estimated as Σ_j c_ij (f_j − f_i). The
//! weights c_ij depend only on the rest state, so the per-step cost is a weighted sum. Linearity
//! gives exact invariance under rigid motions and exact reproduction of affine (LSQ-1) or
//! quadratic (jet) fields.

use nalgebra::{SMatrix, SVector};

use crate::ids::VertexId;
use crate::math::{Real, Vec2};
use crate::mesh::MeshTopology;

pub use super::dual::HessianRule;

type Mat5 = SMatrix<Real, 5, 5>;
type Vec5 = SVector<Real, 5>;

/// The RMS length h = √(Σ_j |dx_j|² / n) of the `n` increments `dx` (length units; NaN for an
/// empty slice).
pub(super) fn rms_length(dx: &[Vec2]) -> Real {
    (dx.iter().map(|d| d.norm_squared()).sum::<Real>() / dx.len() as Real).sqrt()
}

/// Largest accepted condition number of a jet's normal matrix before the stencil is grown.
pub const MAX_JET_CONDITION: Real = 1e8;

/// Which neighbours a vertex's quadratic fit uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JetStencil {
    /// The one-ring for interior vertices with at least 6 neighbours, otherwise the two-ring
    /// (spec §3.2 "adaptive"). Slightly more accurate for a_αβ and b_αβ on regular meshes, but
    /// noisier on irregular ones: the covariant derivative of M, which differentiates the fitted
    /// curvature once more, stalls at 10–12% on the irregular sphere (n = 40–80).
    Adaptive,
    /// The two-ring for every vertex (spec §3.2). The default: it gives the covariant derivative
    /// within 6% on every irregular test mesh at n = 40–80, and the energy an accurate bending
    /// spectrum (lowest plate eigenvalue 11% below the continuum at 12×12 against 27% with
    /// adaptive stencils).
    #[default]
    TwoRing,
}

/// A compressed (CSR) per-vertex list of neighbours, each with `K` weights, with the weight
/// tables shared between vertices whose stencils are congruent.
///
/// Layout: vertex i's neighbours are `neighbours[offsets[i]..offsets[i + 1]]` (CSR, `u32` ids);
/// its weights are table `tables[i]`, the `offsets[i + 1] − offsets[i]` rows of `weights`
/// starting at `table_starts[tables[i]]`, in the same order as the neighbours. Two vertices share
/// a table when their material increments dx_ij agree entry by entry (same order, same count) to
/// within 2⁻⁴⁰ h ≈ 1e-12 h (h: the RMS increment length; candidates are found through a hash of
/// the increments rounded to 2⁻²⁰ of a power of two near h, see `StencilKey`), so the interior of a regular grid needs one table per distinct pattern
/// instead of one per vertex. The shared weights are those of the first such vertex in index
/// order (deterministic); for the others they are exact for increments within 1e-12 h of theirs,
/// i.e. the fit is that of a rest state moved by at most 1e-12 h, far below the round-off of the
/// rest positions' own construction on a grid.
#[derive(Debug, Clone, Default)]
pub struct Operator<const K: usize> {
    offsets: Vec<u32>,
    neighbours: Vec<VertexId>,
    /// Weight table of each vertex (index into `table_starts`).
    tables: Vec<u32>,
    /// First row of each table in `weights`.
    table_starts: Vec<u32>,
    /// All distinct tables, concatenated.
    weights: Vec<[Real; K]>,
    /// Per vertex, the index of its constant term in `constants`, or `u32::MAX` for none;
    /// empty when no vertex has one (the common case: no clamped edges).
    constant_of: Vec<u32>,
    /// Constant terms c_ik (four lanes per output k: x, y, z, 0) added to the weighted sums,
    /// from the rest positions of a clamped boundary ([`super::dual`]).
    constants: Vec<[Lanes; K]>,
    /// Build-time index of the tables by coarsely quantized increments, with each table's
    /// increments for the exact comparison (both emptied by `finish`).
    index: std::collections::HashMap<StencilKey, Vec<u32>>,
    table_increments: Vec<Vec<Vec2>>,
}

/// The coarsely quantized increments of one stencil, a hash key for finding congruent stencils:
/// the exponent e of the quantum 2^e and round(dx / 2^e) for every component, in stencil order.
/// The quantum is 2⁻²⁰ times the power of two just below the stencil's RMS increment length, so
/// keys are scale-aware exact integers and round-off copies (differences near 1e-14 h) fall in
/// the same cell except with probability ~1e-8 per component (a miss only costs a table).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct StencilKey {
    exponent: i32,
    quantized: Vec<i64>,
}

impl StencilKey {
    /// The key of the increments `dx`; `None` for an empty or non-finite stencil (never shared).
    fn new(dx: &[Vec2]) -> Option<Self> {
        if dx.is_empty() {
            return None;
        }
        let h = rms_length(dx);
        if !(h.is_finite() && h > 0.0) {
            return None;
        }
        let exponent = h.log2().floor() as i32 - 20;
        let quantum = Real::powi(2.0, exponent);
        let quantized = dx
            .iter()
            .flat_map(|d| [d.x, d.y])
            .map(|c| (c / quantum).round() as i64)
            .collect();
        Some(Self {
            exponent,
            quantized,
        })
    }
}

impl<const K: usize> Operator<K> {
    fn with_capacity(n: usize) -> Self {
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0);
        Self {
            offsets,
            neighbours: Vec::new(),
            tables: Vec::with_capacity(n),
            table_starts: Vec::new(),
            weights: Vec::new(),
            constant_of: Vec::new(),
            constants: Vec::new(),
            index: std::collections::HashMap::new(),
            table_increments: Vec::new(),
        }
    }

    /// The first table built for increments within 2⁻⁴⁰ h of `dx` (entry by entry, max norm),
    /// if any.
    fn find_table(&self, dx: &[Vec2]) -> Option<u32> {
        let key = StencilKey::new(dx)?;
        let h = rms_length(dx);
        let tol = h * Real::powi(2.0, -40);
        self.index.get(&key)?.iter().copied().find(|&t| {
            let other = &self.table_increments[t as usize];
            other.len() == dx.len()
                && other
                    .iter()
                    .zip(dx)
                    .all(|(a, b)| (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol)
        })
    }

    /// A table built for increments within 2⁻⁴⁰ h of `dx` whose weights also agree with `w`
    /// to within 2⁻⁴⁰ of the largest weight of each row, if any.
    fn find_table_matching(&self, dx: &[Vec2], w: &[[Real; K]]) -> Option<u32> {
        let key = StencilKey::new(dx)?;
        let h = rms_length(dx);
        let tol = h * Real::powi(2.0, -40);
        let mut scale = [0.0 as Real; K];
        for r in w {
            for k in 0..K {
                scale[k] = scale[k].max(r[k].abs());
            }
        }
        self.index.get(&key)?.iter().copied().find(|&t| {
            let other = &self.table_increments[t as usize];
            let rows = self.table_rows(t as usize);
            other.len() == dx.len()
                && other
                    .iter()
                    .zip(dx)
                    .all(|(a, b)| (a.x - b.x).abs() <= tol && (a.y - b.y).abs() <= tol)
                && rows.iter().zip(w).all(|(a, b)| {
                    (0..K).all(|k| (a[k] - b[k]).abs() <= scale[k] * Real::powi(2.0, -40))
                })
        })
    }

    /// Appends a vertex with neighbours `nb` whose increments `dx` have the weight table
    /// `table` (from [`Self::find_table`]) or, when `None`, the new weights `w`.
    fn push_vertex(
        &mut self,
        nb: Vec<VertexId>,
        dx: &[Vec2],
        table: Option<u32>,
        w: Vec<[Real; K]>,
    ) {
        let table = table.unwrap_or_else(|| {
            debug_assert_eq!(w.len(), nb.len());
            let t = self.table_starts.len() as u32;
            self.table_starts.push(self.weights.len() as u32);
            self.weights.extend(w);
            if let Some(k) = StencilKey::new(dx) {
                self.index.entry(k).or_default().push(t);
            }
            self.table_increments.push(dx.to_vec());
            t
        });
        self.neighbours.extend(nb);
        self.offsets.push(self.neighbours.len() as u32);
        self.tables.push(table);
    }

    /// Drops the build-time index and trims the buffers to their lengths.
    fn finish(mut self) -> Self {
        self.index = std::collections::HashMap::new();
        self.table_increments = Vec::new();
        self.offsets.shrink_to_fit();
        self.neighbours.shrink_to_fit();
        self.tables.shrink_to_fit();
        self.table_starts.shrink_to_fit();
        self.weights.shrink_to_fit();
        self
    }

    /// The stencil of vertex `i`: neighbour ids and their weights c_ij (the centre's weight is
    /// implicitly c_ii = −Σ_j c_ij).
    #[must_use]
    #[inline]
    pub fn stencil(&self, i: usize) -> (&[VertexId], &[[Real; K]]) {
        let (a, b) = (self.offsets[i] as usize, self.offsets[i + 1] as usize);
        let t = self.table_starts[self.tables[i] as usize] as usize;
        (&self.neighbours[a..b], &self.weights[t..t + (b - a)])
    }

    /// The constant term of vertex `i` (per output k, lanes x, y, z, 0; the rest-state value
    /// of a clamped boundary's pieces), if it has one.
    #[must_use]
    #[inline]
    pub fn constant(&self, i: usize) -> Option<&[Lanes; K]> {
        match self.constant_of.get(i) {
            Some(&c) if c != u32::MAX => Some(&self.constants[c as usize]),
            _ => None,
        }
    }

    /// Sets the constant term of vertex `i`.
    fn set_constant(&mut self, i: usize, c: [Lanes; K]) {
        if self.constant_of.is_empty() {
            self.constant_of = vec![u32::MAX; self.n_vertices()];
        }
        self.constant_of[i] = self.constants.len() as u32;
        self.constants.push(c);
    }

    /// The weight table of vertex `i` (an index below [`Self::n_tables`]).
    #[inline]
    pub(crate) fn table(&self, i: usize) -> usize {
        self.tables[i] as usize
    }

    /// Number of distinct weight tables.
    #[must_use]
    pub fn n_tables(&self) -> usize {
        self.table_starts.len()
    }

    /// The rows of table `t` in [`Self::flat_weights`].
    pub(crate) fn table_rows(&self, t: usize) -> &[[Real; K]] {
        let a = self.table_starts[t] as usize;
        let b = self
            .table_starts
            .get(t + 1)
            .map_or(self.weights.len(), |&b| b as usize);
        &self.weights[a..b]
    }

    /// Number of vertices covered.
    #[must_use]
    pub fn n_vertices(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Bytes held by the operator (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        crate::diagnostics::vec_bytes(&self.offsets)
            + crate::diagnostics::vec_bytes(&self.neighbours)
            + crate::diagnostics::vec_bytes(&self.tables)
            + crate::diagnostics::vec_bytes(&self.table_starts)
            + crate::diagnostics::vec_bytes(&self.weights)
            + crate::diagnostics::vec_bytes(&self.constant_of)
            + crate::diagnostics::vec_bytes(&self.constants)
    }

    /// Total number of stencil entries (for memory accounting).
    #[must_use]
    pub fn n_entries(&self) -> usize {
        self.neighbours.len()
    }
}

/// A Cartesian vector padded to four lanes `[x, y, z, 0]`, so that per-lane loops map onto one
/// 256-bit register (AVX) or two 128-bit ones.
pub(crate) type Lanes = [Real; 4];

impl Operator<5> {
    /// The jet sums d_k = Σ_j c_ijk (r_j − r_i), k = 0..5 (`[r_,0, r_,1, r_,00, r_,01, r_,11]`),
    /// from positions padded to four lanes; lane 3 is 0. Each sum is accumulated as two partial
    /// sums, over the even and the odd stencil entries, added at the end: the same operations
    /// in the same order as [`crate::geometry::jet_at`] on 3-vectors, so bitwise equal to it on
    /// the portable path (the AVX + FMA path fuses each multiply-add, see `parallel::has_avx`).
    #[inline]
    pub(crate) fn apply_padded(&self, padded: &[Lanes], i: usize) -> [Lanes; 5] {
        #[cfg(target_arch = "x86_64")]
        if crate::parallel::has_avx() {
            // SAFETY: AVX was detected at run time.
            return unsafe { self.apply_padded_avx(padded, i) };
        }
        self.apply_padded_portable(padded, i)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    unsafe fn apply_padded_avx(&self, padded: &[Lanes], i: usize) -> [Lanes; 5] {
        self.apply_padded_intrinsics(padded, i)
    }

    /// [`Self::apply_padded_portable`] written with 256-bit AVX intrinsics: one register per
    /// sum d_k, with fused multiply-adds (round-off differs from the portable path; see
    /// `parallel::has_avx`).
    /// LLVM's auto-vectorizer only used 128-bit halves for the portable loop.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,fma")]
    #[inline]
    pub(crate) unsafe fn apply_padded_intrinsics(&self, padded: &[Lanes], i: usize) -> [Lanes; 5] {
        use std::arch::x86_64::{
            _mm256_add_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_set1_pd, _mm256_setzero_pd,
            _mm256_storeu_pd, _mm256_sub_pd,
        };
        let (nb, w) = self.stencil(i);
        let ri = _mm256_loadu_pd(padded[i].as_ptr());
        // Two partial sums per k (even and odd entries), as in the portable loop, unrolled by
        // two so that the ten accumulators stay in registers.
        let mut a = [_mm256_setzero_pd(); 5];
        let mut b = [_mm256_setzero_pd(); 5];
        let n = nb.len();
        let mut m = 0;
        while m + 1 < n {
            let e = _mm256_sub_pd(_mm256_loadu_pd(padded[nb[m].idx()].as_ptr()), ri);
            let f = _mm256_sub_pd(_mm256_loadu_pd(padded[nb[m + 1].idx()].as_ptr()), ri);
            let (c, g) = (&w[m], &w[m + 1]);
            for k in 0..5 {
                a[k] = _mm256_fmadd_pd(e, _mm256_set1_pd(c[k]), a[k]);
                b[k] = _mm256_fmadd_pd(f, _mm256_set1_pd(g[k]), b[k]);
            }
            m += 2;
        }
        if m < n {
            let e = _mm256_sub_pd(_mm256_loadu_pd(padded[nb[m].idx()].as_ptr()), ri);
            let c = &w[m];
            for k in 0..5 {
                a[k] = _mm256_fmadd_pd(e, _mm256_set1_pd(c[k]), a[k]);
            }
        }
        let mut out = [[0.0; 4]; 5];
        for k in 0..5 {
            _mm256_storeu_pd(out[k].as_mut_ptr(), _mm256_add_pd(a[k], b[k]));
        }
        self.add_constant(i, &mut out);
        out
    }

    /// Adds vertex `i`'s constant term, if any, to its sums `out` (after the weighted sums,
    /// in the same order on every path).
    #[inline(always)]
    pub(crate) fn add_constant(&self, i: usize, out: &mut [Lanes; 5]) {
        if let Some(c) = self.constant(i) {
            for k in 0..5 {
                for l in 0..4 {
                    out[k][l] += c[k][l];
                }
            }
        }
    }

    #[inline(always)]
    pub(crate) fn apply_padded_portable(&self, padded: &[Lanes], i: usize) -> [Lanes; 5] {
        let (nb, w) = self.stencil(i);
        let ri = padded[i];
        // Two partial sums per k, over the even and the odd entries (halves the length of the
        // add dependency chains), added at the end.
        let mut d = [[[0.0; 4]; 5]; 2];
        for (n, (j, c)) in nb.iter().zip(w).enumerate() {
            let p = &padded[j.idx()];
            let e = [p[0] - ri[0], p[1] - ri[1], p[2] - ri[2], p[3] - ri[3]];
            let d = &mut d[n & 1];
            for k in 0..5 {
                for l in 0..4 {
                    d[k][l] += e[l] * c[k];
                }
            }
        }
        let mut out = [[0.0; 4]; 5];
        for k in 0..5 {
            for l in 0..4 {
                out[k][l] = d[0][k][l] + d[1][k][l];
            }
        }
        self.add_constant(i, &mut out);
        out
    }
}

/// Quadratic least-squares fit ("jet", spec §3.2): weights for
/// `[∂_0 f, ∂_1 f, ∂_00 f, ∂_01 f, ∂_11 f](i) ≈ Σ_j C_ij (f_j − f_i)`, in that order.
pub type JetOperator = Operator<5>;
/// Linear least-squares gradient (LSQ-1, spec §3.2): weights for
/// `[∂_0 f, ∂_1 f](i) ≈ Σ_j c_ij (f_j − f_i)` over the one-ring.
pub type GradientOperator = Operator<2>;

/// Material increments of a vertex's neighbours in its chart.
pub trait ChartIncrements {
    /// dx_ij = x_j − x_i in the chart of vertex i.
    fn dx(&self, i: usize, j: usize) -> Vec2;
}

/// Jet weights for the increments `dx` (one per neighbour), or `None` when fewer than five
/// points or a condition number above [`MAX_JET_CONDITION`].
///
/// Basis row p = [dx⁰, dx¹, ½(dx⁰)², dx⁰dx¹, ½(dx¹)²] scaled column-wise by
/// [1/h, 1/h, 1/h², 1/h², 1/h²] with h the RMS increment length; weights w = 1/|dx|².
#[must_use]
pub fn jet_weights(dx: &[Vec2]) -> Option<Vec<[Real; 5]>> {
    if dx.len() < 5 {
        return None;
    }
    let h = rms_length(dx);
    if !(h.is_finite() && h > 0.0) {
        return None;
    }
    let rows: Vec<(Vec5, Real)> = dx
        .iter()
        .map(|d| {
            let (x, y) = (d.x / h, d.y / h);
            let w = 1.0 / (x * x + y * y);
            (Vec5::new(x, y, 0.5 * x * x, x * y, 0.5 * y * y), w)
        })
        .collect();
    let mut g = Mat5::zeros();
    for (p, w) in &rows {
        g += *p * p.transpose() * *w;
    }
    let eig = g.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > 0.0 && hi / lo <= MAX_JET_CONDITION) {
        return None;
    }
    let chol = g.cholesky()?;
    let unscale = Vec5::new(
        1.0 / h,
        1.0 / h,
        1.0 / (h * h),
        1.0 / (h * h),
        1.0 / (h * h),
    );
    Some(
        rows.iter()
            .map(|(p, w)| {
                let c = chol.solve(&(*p * *w)).component_mul(&unscale);
                [c[0], c[1], c[2], c[3], c[4]]
            })
            .collect(),
    )
}

/// LSQ-1 gradient weights c_ij = G⁻¹ w_ij dx_ij with G = Σ w dx dxᵀ, w = 1/|dx|²; `None` when G
/// is singular (the increments do not span two directions).
#[must_use]
pub fn gradient_weights(dx: &[Vec2]) -> Option<Vec<[Real; 2]>> {
    let mut g = nalgebra::Matrix2::<Real>::zeros();
    for d in dx {
        g += d * d.transpose() / d.norm_squared();
    }
    let ginv = g.try_inverse()?;
    if !(g.determinant() > 1e-12 * g.trace().powi(2)) {
        return None;
    }
    Some(
        dx.iter()
            .map(|d| {
                let c = ginv * d / d.norm_squared();
                [c.x, c.y]
            })
            .collect(),
    )
}

/// Builds the jet operator for every vertex. Stencil growth: adaptive or two-ring start, then
/// grown one ring at a time (up to four rings) while the fit is ill-conditioned.
///
/// # Errors
/// The first vertex whose four-ring fit is still singular, with its stencil size.
pub fn build_jet_operator(
    topo: &MeshTopology,
    chart: &(impl ChartIncrements + Sync),
    stencil: JetStencil,
    hessian: HessianRule,
) -> Result<JetOperator, (VertexId, usize)> {
    match hessian {
        HessianRule::Jet => build_point_jet(topo, chart, stencil),
        HessianRule::DualCell => build_dual_cell(topo, chart, None),
    }
}

/// A clamped boundary for the dual-cell operator: the vertices whose boundary edges are clamped
/// (an edge is clamped when both its ends are) and the rest positions that hold the slope.
#[derive(Debug, Clone, Copy)]
pub struct Clamp<'a> {
    /// Per vertex: in a clamped pin group.
    pub clamped: &'a [bool],
    /// Rest positions R_j (m).
    pub rest: &'a [crate::math::Point3],
}

/// The dual-cell operator ([`super::dual`]): all five rows as cell averages of face fits,
/// over each cell's stencil. Tables are shared between vertices whose increments and weights
/// both agree (see [`Operator`]).
///
/// # Errors
/// The first vertex whose cell has a singular face fit, with its valence.
pub(crate) fn build_dual_cell(
    topo: &MeshTopology,
    chart: &(impl ChartIncrements + Sync),
    clamp: Option<Clamp<'_>>,
) -> Result<JetOperator, (VertexId, usize)> {
    let boundary = super::dual::boundary_edges(topo);
    let clamped_edges: std::collections::HashSet<(u32, u32)> = match clamp {
        Some(c) => boundary
            .iter()
            .copied()
            .filter(|&(a, b)| c.clamped[a as usize] && c.clamped[b as usize])
            .collect(),
        None => std::collections::HashSet::new(),
    };
    let n = topo.n_vertices();
    // The cells are independent: computed in parallel (each into its own slot, so the result
    // does not depend on the threads), then pushed in vertex order.
    let mut cells: Vec<Option<super::dual::Cell>> = (0..n).map(|_| None).collect();
    crate::parallel::par_for_each(&mut cells, |i, cell| {
        *cell =
            super::dual::dual_hessian(topo, |a, b| chart.dx(a, b), &boundary, &clamped_edges, i);
    });
    let mut op = Operator::with_capacity(n);
    let mut constants = Vec::new();
    for (i, cell) in cells.into_iter().enumerate() {
        let v = VertexId(i as u32);
        let cell = cell.ok_or((v, topo.valence(v)))?;
        if let (Some(c), true) = (
            clamp,
            cell.clamped.iter().any(|r| r.iter().any(|&w| w != 0.0)),
        ) {
            // The clamped pieces at the rest positions: Σ_j w_jk (R_j − R_i).
            let mut k5 = [[0.0; 4]; 5];
            for (j, w) in cell.stencil.iter().zip(&cell.clamped) {
                let d = c.rest[j.idx()] - c.rest[i];
                for k in 0..5 {
                    for l in 0..3 {
                        k5[k][l] += w[k] * d[l];
                    }
                }
            }
            constants.push((i, k5));
        }
        let dx: Vec<Vec2> = cell.stencil.iter().map(|j| chart.dx(i, j.idx())).collect();
        let table = op.find_table_matching(&dx, &cell.rows);
        op.push_vertex(cell.stencil, &dx, table, cell.rows);
    }
    for (i, c) in constants {
        op.set_constant(i, c);
    }
    Ok(op.finish())
}

/// The point-jet operator (all five rows from the quadratic fit at the vertex).
fn build_point_jet(
    topo: &MeshTopology,
    chart: &impl ChartIncrements,
    stencil: JetStencil,
) -> Result<JetOperator, (VertexId, usize)> {
    build_operator(
        topo,
        chart,
        |v| match stencil {
            JetStencil::Adaptive if !topo.is_boundary(v) && topo.valence(v) >= 6 => 1,
            _ => 2,
        },
        4,
        jet_weights,
    )
}

/// Builds the LSQ-1 gradient operator over one-rings (two-rings where the one-ring is
/// degenerate).
///
/// # Errors
/// The first vertex whose two-ring gradient fit is singular.
pub fn build_gradient_operator(
    topo: &MeshTopology,
    chart: &impl ChartIncrements,
) -> Result<GradientOperator, (VertexId, usize)> {
    build_operator(topo, chart, |_| 1, 2, gradient_weights)
}

/// The operator with the `K` weights `fit(dx)` per neighbour for every vertex v, in vertex
/// order: v's stencil is its `k`-ring ([`MeshTopology::k_ring`] order) for the first `k` from
/// `first_rings(v)` to `max_rings` whose increments dx_vj (from `chart`) either match a table
/// already built (shared, see [`Operator`]) or have a fit (`fit` returns `Some`).
///
/// # Errors
/// The first vertex without a fit up to `max_rings`, with the size of its largest stencil.
pub(super) fn build_operator<const K: usize>(
    topo: &MeshTopology,
    chart: &impl ChartIncrements,
    first_rings: impl Fn(VertexId) -> usize,
    max_rings: usize,
    fit: impl Fn(&[Vec2]) -> Option<Vec<[Real; K]>>,
) -> Result<Operator<K>, (VertexId, usize)> {
    let n = topo.n_vertices();
    let mut op = Operator::with_capacity(n);
    for i in 0..n {
        let v = VertexId(i as u32);
        let mut found = None;
        let mut last = 0;
        for rings in first_rings(v)..=max_rings {
            let nb = topo.k_ring(v, rings);
            last = nb.len();
            let dx: Vec<Vec2> = nb.iter().map(|j| chart.dx(i, j.idx())).collect();
            // A congruent stencil seen before passed the same fit: share its table.
            if let Some(t) = op.find_table(&dx) {
                found = Some((nb, dx, Some(t), Vec::new()));
                break;
            }
            if let Some(w) = fit(&dx) {
                found = Some((nb, dx, None, w));
                break;
            }
        }
        let (nb, dx, t, w) = found.ok_or((v, last))?;
        op.push_vertex(nb, &dx, t, w);
    }
    Ok(op.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hexagon() -> Vec<Vec2> {
        (0..6)
            .map(|k| {
                let t = k as Real * std::f64::consts::PI / 3.0;
                Vec2::new(t.cos(), t.sin()) * 0.1
            })
            .collect()
    }

    #[test]
    fn jet_reproduces_quadratics_exactly() {
        let dx = hexagon();
        let w = jet_weights(&dx).unwrap();
        // f = 3x − 2y + 0.5·4x² + 1.5xy + 0.5·(−3)y²: derivatives (3, −2, 4, 1.5, −3).
        let f =
            |d: &Vec2| 3.0 * d.x - 2.0 * d.y + 2.0 * d.x * d.x + 1.5 * d.x * d.y - 1.5 * d.y * d.y;
        let mut est = [0.0; 5];
        for (d, c) in dx.iter().zip(&w) {
            for k in 0..5 {
                est[k] += c[k] * f(d);
            }
        }
        let exact = [3.0, -2.0, 4.0, 1.5, -3.0];
        for k in 0..5 {
            assert!(
                (est[k] - exact[k]).abs() < 1e-10,
                "row {k}: {} vs {}",
                est[k],
                exact[k]
            );
        }
    }

    #[test]
    fn jet_refuses_collinear_points() {
        let dx: Vec<Vec2> = (1..8).map(|k| Vec2::new(k as Real, 0.0)).collect();
        assert!(jet_weights(&dx).is_none());
        assert!(jet_weights(&hexagon()[..4]).is_none());
    }

    #[test]
    fn gradient_reproduces_affine_fields() {
        let dx = [
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 2.0),
            Vec2::new(-1.0, -1.0),
        ];
        let w = gradient_weights(&dx).unwrap();
        let f = |d: &Vec2| 0.7 * d.x - 1.3 * d.y;
        let gx: Real = dx.iter().zip(&w).map(|(d, c)| c[0] * f(d)).sum();
        let gy: Real = dx.iter().zip(&w).map(|(d, c)| c[1] * f(d)).sum();
        assert!((gx - 0.7).abs() < 1e-14 && (gy + 1.3).abs() < 1e-14);
    }
}
