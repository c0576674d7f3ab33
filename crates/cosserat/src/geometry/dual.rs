//! The dual-cell Hessian: second derivatives r_,αβ as the cell average of a discrete divergence
//! theorem (docs/method.md §3), the rows 2–4 of the jet operator under
//! [`HessianRule::DualCell`].
//!
//! For vertex i with dual cell C_i (area A_i),
//!
//! ```text
//! r_,αβ(i) = (1/A_i) ∮_{∂C_i} r_,α ν_β ds        (symmetrized in α, β)
//! ```
//!
//! with ν the outward unit normal of the cell in the chart. The cell is the mixed Voronoi cell
//! of Meyer et al. (the one whose area weights the vertex energies, `reference::
//! mixed_voronoi_areas`): within face f it is the polygon x_i, m_ij, p_f, m_ik with m the edge
//! midpoints and p_f the circumcentre of f (the midpoint of the edge opposite the obtuse corner
//! when f is obtuse), plus the half edges x_i m_ij on the mesh boundary. On each straight
//! piece of ∂C_i the gradient r_,α is taken at the piece's midpoint from one quadratic
//! least-squares fit per face (over the one-rings of its three corners), so that
//!
//! * the rule is **exact for quadratic fields** on any mesh (the fit reproduces them, their
//!   gradient is linear, the midpoint rule integrates a linear function exactly on a segment,
//!   and ∮ ∇u ⊗ ν = ∫ ∇∇u over the closed polygon), and
//! * the **weighted column sums telescope**: the piece between cells i and j inside face f is
//!   evaluated with the same fit (face f's) from both sides with opposite normals, so
//!   Σ_i A_i r_,αβ(i) reduces to the mesh-boundary pieces. A uniform moment M^αβ therefore
//!   gives zero nodal force away from the boundary: the bending patch test.
//!
//! The point jet (rows 2–4 of the quadratic fit at the vertex) has the first property but not
//! the second, which is why it failed the patch test at O(Dκ) (docs/method.md §3).

use std::collections::{HashMap, HashSet};

use crate::ids::VertexId;
use crate::math::{Real, Vec2};
use crate::mesh::MeshTopology;

/// Which rule gives the second derivatives r_,αβ (rows 2–4 of the jet operator).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HessianRule {
    /// The quadratic fit's own second derivatives at the vertex (the point jet). Exact on
    /// quadratics, but its area-weighted column sums do not vanish: it fails the bending patch
    /// test at O(Dκ) and its plate converges to a limit ≈ 2.4 % too soft.
    Jet,
    /// The dual-cell average (1/A_i) ∮ r_,α ν_β ds of face-fit gradients: exact on quadratics
    /// and telescoping, so it passes the bending patch test (the default).
    #[default]
    DualCell,
}

impl HessianRule {
    /// Name used in tables and scene files: `"jet"` or `"dual-cell"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Jet => "jet",
            Self::DualCell => "dual-cell",
        }
    }
}

/// The boundary edges of a mesh, as (smaller id, larger id) pairs.
pub(crate) fn boundary_edges(topo: &MeshTopology) -> HashSet<(u32, u32)> {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for f in topo.faces() {
        for k in 0..3 {
            let (a, b) = (f[k].0, f[(k + 1) % 3].0);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    count
        .into_iter()
        .filter(|&(_, c)| c == 1)
        .map(|(e, _)| e)
        .collect()
}

/// The quadratic of face f that interpolates its three corners and fits its other points by
/// least squares: u(x) = Σ_c u_c λ_c(x) + Σ_e γ_e q_e(x), with λ_c the barycentric coordinates
/// of the face (affine, dimensionless) and q_e = λ_a λ_b the three quadratic bubbles of its
/// edges e = (a, b), which vanish at the corners. Every quadratic is of this form, so the fit
/// reproduces quadratics exactly; interpolating the corners keeps the face's P1 part, which is
/// what lets the cell operator see a field that alternates between sub-lattices (a plain
/// least-squares quadratic over the neighbourhood smoothed such a mode away and left it nearly
/// without bending stiffness: docs/method.md §3).
///
/// Stored per point j (in the order given): u(x) = Σ_j φ_j(x) u_j with
/// φ_j = Σ_c a_jc λ_c + Σ_e b_je q_e.
struct FaceFit {
    /// λ_c(x) = l0_c + l1_c · x (chart coordinates).
    lambda: [(Real, Vec2); 3],
    /// Per point: (a_j, b_j).
    coeffs: Vec<([Real; 3], [Real; 3])>,
}

/// Largest accepted condition number of a face fit's bubble normal matrix before its points are
/// grown from the corners' one-rings to their two-rings.
const MAX_FACE_CONDITION: Real = 1e10;

/// The edges (a, b) of the bubbles q_e = λ_a λ_b.
const BUBBLES: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

impl FaceFit {
    /// The fit of the face with corner positions `corners` (chart) over the points `y`, of which
    /// `corner_of[j]` says which corner point j is (`None`: a fitted neighbour, weight
    /// 1/(1 + |y − g|²/h²) with g the face centroid and h the RMS distance of the neighbours to
    /// it). `None` when fewer than three neighbours, a degenerate face, or a bubble normal
    /// matrix with a condition number above [`MAX_FACE_CONDITION`].
    fn new(corners: [Vec2; 3], y: &[Vec2], corner_of: &[Option<usize>]) -> Option<Self> {
        let (e1, e2) = (corners[1] - corners[0], corners[2] - corners[0]);
        let det = e1.perp(&e2);
        if !(det.abs() > 0.0) {
            return None;
        }
        // [λ_1, λ_2] = D⁻¹ (x − x_0) with D = [e1 e2]: the rows of D⁻¹ are ∇λ_1, ∇λ_2.
        let g1 = Vec2::new(e2.y, -e2.x) / det; // ∇λ_1
        let g2 = Vec2::new(-e1.y, e1.x) / det; // ∇λ_2
        let l1 = (-g1.dot(&corners[0]), g1);
        let l2 = (-g2.dot(&corners[0]), g2);
        let lambda = [(1.0 - l1.0 - l2.0, -g1 - g2), l1, l2];
        let eval = |x: Vec2| lambda.map(|(c, g)| c + g.dot(&x));
        let q = |l: [Real; 3]| BUBBLES.map(|(a, b)| l[a] * l[b]);
        let centroid = (corners[0] + corners[1] + corners[2]) / 3.0;
        let others: Vec<usize> = (0..y.len()).filter(|&j| corner_of[j].is_none()).collect();
        if others.len() < 3 {
            return None;
        }
        let h2 = others
            .iter()
            .map(|&j| (y[j] - centroid).norm_squared())
            .sum::<Real>()
            / others.len() as Real;
        let mut gm = nalgebra::Matrix3::<Real>::zeros();
        let rows: Vec<(usize, [Real; 3], nalgebra::Vector3<Real>, Real)> = others
            .iter()
            .map(|&j| {
                let l = eval(y[j]);
                let qv = nalgebra::Vector3::from(q(l));
                let w = 1.0 / (1.0 + (y[j] - centroid).norm_squared() / h2);
                (j, l, qv, w)
            })
            .collect();
        for (_, _, qv, w) in &rows {
            gm += qv * qv.transpose() * *w;
        }
        let eig = gm.symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if !(lo > 0.0 && hi / lo <= MAX_FACE_CONDITION) {
            return None;
        }
        let gi = gm.try_inverse()?;
        let mut coeffs = vec![([0.0; 3], [0.0; 3]); y.len()];
        for (j, c) in corner_of.iter().enumerate() {
            if let Some(c) = c {
                coeffs[j].0[*c] = 1.0;
            }
        }
        // γ = Σ_j R_j (u_j − Σ_c λ_c(y_j) u_c), R_j = G⁻¹ w_j q(y_j).
        let corner_index: [Option<usize>; 3] =
            std::array::from_fn(|c| corner_of.iter().position(|&k| k == Some(c)));
        for (j, l, qv, w) in &rows {
            let r = gi * qv * *w;
            for e in 0..3 {
                coeffs[*j].1[e] += r[e];
                for c in 0..3 {
                    let k = corner_index[c]?;
                    coeffs[k].1[e] -= r[e] * l[c];
                }
            }
        }
        Some(Self { lambda, coeffs })
    }

    /// λ_c(x) and ∇λ_c.
    fn lambdas(&self, x: Vec2) -> ([Real; 3], [Vec2; 3]) {
        (
            self.lambda.map(|(c, g)| c + g.dot(&x)),
            self.lambda.map(|(_, g)| g),
        )
    }

    /// Value weights at chart point `x`: u(x) = Σ_j w_j u_j.
    fn value_at(&self, x: Vec2) -> impl Iterator<Item = Real> + '_ {
        let (l, _) = self.lambdas(x);
        let q = BUBBLES.map(|(a, b)| l[a] * l[b]);
        self.coeffs.iter().map(move |(a, b)| {
            (a[0] * l[0] + a[1] * l[1] + a[2] * l[2]) + (b[0] * q[0] + b[1] * q[1] + b[2] * q[2])
        })
    }

    /// Gradient weights at chart point `x`: (∂_0u(x), ∂_1u(x)) = Σ_j w_j u_j.
    fn gradient_at(&self, x: Vec2) -> impl Iterator<Item = [Real; 2]> + '_ {
        let (l, g) = self.lambdas(x);
        let dq = BUBBLES.map(|(a, b)| g[b] * l[a] + g[a] * l[b]);
        self.coeffs.iter().map(move |(a, b)| {
            let v = (g[0] * a[0] + g[1] * a[1] + g[2] * a[2])
                + (dq[0] * b[0] + dq[1] * b[1] + dq[2] * b[2]);
            [v.x, v.y]
        })
    }
}

/// The dual point p_f of a triangle with corners `p`: its circumcentre, or the midpoint of the
/// edge opposite an obtuse corner (the mixed Voronoi convention).
fn dual_point(p: [Vec2; 3]) -> Vec2 {
    for k in 0..3 {
        let (a, b) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
        if a.dot(&b) < 0.0 {
            return 0.5 * (p[(k + 1) % 3] + p[(k + 2) % 3]);
        }
    }
    let (b, c) = (p[1] - p[0], p[2] - p[0]);
    let d = 2.0 * (b.x * c.y - b.y * c.x);
    let (bb, cc) = (b.norm_squared(), c.norm_squared());
    p[0] + Vec2::new(c.y * bb - b.y * cc, b.x * cc - c.x * bb) / d
}

/// The left normal (−y, x) of a chart vector.
fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// The dual-cell operator of one vertex: see [`dual_hessian`].
pub(crate) struct Cell {
    /// The stencil (excluding the vertex itself).
    pub stencil: Vec<VertexId>,
    /// Weights of `[∂_0, ∂_1, ∂_00, ∂_01, ∂_11]` per stencil vertex (acting on f_j − f_i).
    pub rows: Vec<[Real; 5]>,
    /// The part of the weights that comes from clamped boundary pieces, kept apart (the
    /// operator evaluates it at the rest positions); zero without clamped edges.
    pub clamped: Vec<[Real; 5]>,
}

/// The dual-cell operator of vertex `i` in its chart (`dx(i, j)`: the chart increment
/// x_j − x_i in i's chart, as `ChartIncrements::dx`): the weights of
/// `[∂_0, ∂_1, ∂_00, ∂_01, ∂_11]` (cell averages (1/A)∮ u ν_α ds and (1/A)∮ ∂_αu ν_β ds)
/// for each vertex of the returned stencil (excluding i; the weights act on f_j − f_i), and
/// the chart area A of the cell (chart units²). `None` when a face fit is singular even over its
/// corners' two-rings.
pub(crate) fn dual_hessian(
    topo: &MeshTopology,
    dx: impl Fn(usize, usize) -> Vec2,
    boundary: &HashSet<(u32, u32)>,
    clamped: &HashSet<(u32, u32)>,
    i: usize,
) -> Option<Cell> {
    let v = VertexId(i as u32);
    let x = |j: VertexId| dx(i, j.idx());
    // Accumulated weights per vertex (including i) of ∮ u ν_α ds (α = 0, 1) and of
    // ∮ ∂_α u ν_β ds (αβ = 00, 01, 10, 11).
    let mut acc: HashMap<u32, [Real; 6]> = HashMap::new();
    // The same for the pieces on clamped boundary edges.
    let mut acc_clamped: HashMap<u32, [Real; 6]> = HashMap::new();
    let mut order: Vec<VertexId> = Vec::new();
    let mut area = 0.0;
    let key = |a: VertexId, b: VertexId| (a.0.min(b.0), a.0.max(b.0));
    let is_boundary_edge = |a: VertexId, b: VertexId| boundary.contains(&key(a, b));
    for &f in topo.vertex_faces(v) {
        let corners = topo.faces()[f.idx()];
        // Rotate so that corners[0] = i.
        let r = corners.iter().position(|&c| c == v)?;
        let (j, k) = (corners[(r + 1) % 3], corners[(r + 2) % 3]);
        let (pi, pj, pk) = (Vec2::zeros(), x(j), x(k));
        let pf = dual_point([pi, pj, pk]);
        let (mij, mik) = (0.5 * (pi + pj), 0.5 * (pi + pk));
        // Shoelace area of the polygon x_i, m_ij, p_f, m_ik (counter-clockwise when the face is).
        let poly = [pi, mij, pf, mik];
        let mut a2 = 0.0;
        for q in 0..4 {
            let (s, t) = (poly[q], poly[(q + 1) % 4]);
            a2 += s.x * t.y - s.y * t.x;
        }
        area += 0.5 * a2 * (pj - pi).perp(&(pk - pi)).signum();
        // The fit of face f over its corners' one-rings (two-rings if singular).
        let mut pts: Vec<VertexId> = Vec::new();
        let fit = (1..=2).find_map(|rings| {
            let mut seen = HashSet::new();
            pts.clear();
            for c in corners {
                // The one-ring is a slice of the topology; the two-ring (rare: a fit that is
                // singular over the one-rings) is collected.
                let ring: std::borrow::Cow<'_, [VertexId]> = if rings == 1 {
                    topo.one_ring(c).into()
                } else {
                    topo.k_ring(c, rings).into()
                };
                for &u in std::iter::once(&c).chain(ring.iter()) {
                    if seen.insert(u) {
                        pts.push(u);
                    }
                }
            }
            let y: Vec<Vec2> = pts.iter().map(|&u| x(u)).collect();
            let corner_of: Vec<Option<usize>> = pts
                .iter()
                .map(|u| corners.iter().position(|c| c == u))
                .collect();
            FaceFit::new(corners.map(x), &y, &corner_of)
        })?;
        // The pieces of ∂C_i in f: start, end and a vector pointing out of the cell.
        // A mesh-boundary half edge's outside is away from the face's centroid g.
        let g = (pi + pj + pk) / 3.0;
        // The last entry: the piece lies on a clamped boundary edge.
        let mut pieces: Vec<(Vec2, Vec2, Vec2, bool)> = vec![
            (mij, pf, pj - 0.5 * (mij + pf), false),
            (pf, mik, pk - 0.5 * (pf + mik), false),
        ];
        if is_boundary_edge(v, j) {
            pieces.push((pi, mij, 0.5 * mij - g, clamped.contains(&key(v, j))));
        }
        if is_boundary_edge(v, k) {
            pieces.push((pi, mik, 0.5 * mik - g, clamped.contains(&key(v, k))));
        }
        for (s, t, out, held) in pieces {
            let mut n = perp(t - s);
            if n.dot(&out) < 0.0 {
                n = -n;
            }
            if n.norm_squared() == 0.0 {
                continue;
            }
            let mid = 0.5 * (s + t);
            // Simpson's rule integrates the quadratic fit exactly along the piece; the
            // midpoint rule its linear gradient.
            let values = fit
                .value_at(s)
                .zip(fit.value_at(mid))
                .zip(fit.value_at(t))
                .map(|((a, b), c)| (a + 4.0 * b + c) / 6.0);
            for ((&u, g), val) in pts.iter().zip(fit.gradient_at(mid)).zip(values) {
                if let std::collections::hash_map::Entry::Vacant(e) = acc.entry(u.0) {
                    order.push(u);
                    e.insert([0.0; 6]);
                }
                let e = if held {
                    acc_clamped.entry(u.0).or_insert([0.0; 6])
                } else {
                    acc.get_mut(&u.0).expect("inserted above")
                };
                e[0] += val * n.x;
                e[1] += val * n.y;
                e[2] += g[0] * n.x;
                e[3] += g[0] * n.y;
                e[4] += g[1] * n.x;
                e[5] += g[1] * n.y;
            }
        }
    }
    if !(area > 0.0) {
        return None;
    }
    let stencil: Vec<VertexId> = order.into_iter().filter(|&u| u != v).collect();
    let rows_of = |e: [Real; 6]| {
        [
            e[0] / area,
            e[1] / area,
            e[2] / area,
            0.5 * (e[3] + e[4]) / area,
            e[5] / area,
        ]
    };
    let rows = stencil.iter().map(|u| rows_of(acc[&u.0])).collect();
    let clamped = stencil
        .iter()
        .map(|u| rows_of(acc_clamped.get(&u.0).copied().unwrap_or([0.0; 6])))
        .collect();
    Some(Cell {
        stencil,
        rows,
        clamped,
    })
}
