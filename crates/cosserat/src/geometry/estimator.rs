//! The two per-vertex estimator sets and the per-step geometry buffers.
//!
//! * [`EstimatorKind::Jet`] (default): a quadratic least-squares fit of positions in material
//!   coordinates (spec §3.2–3.6 R). One pass gives a_α = r_,α, r_,αβ, the normal
//!   a_3 = a_0 × a_1/|a_0 × a_1| (eq 13), the metric, b_αβ = a_3 · r_,αβ (eq 10) and
//!   Γ^γ_αβ = a^γ · r_,αβ. Exact on quadratic patches; O(h²) in regular interiors, O(h) at
//!   boundaries and on irregular meshes. With [`EstimatorOptions::order`] =
//!   [`JetOrder::Cubic`] the fit is cubic over three rings ([`super::cubic`]): the same outputs
//!   and operator layout, b_αβ at O(h²) on irregular meshes too.
//! * [`EstimatorKind::Paper`]: the paper as written (§5.1–5.2): a_α from two reference-neighbour
//!   edges, Max-weighted vertex normal, a_α rotated into the plane normal to it, metric from the
//!   rotated a_α, Christoffel symbols by LSQ-1 finite differences of the metric over the
//!   one-ring, and b_αβ by the Batagelo–Wu least squares on normal variation in {t, b, n},
//!   converted to the a_α basis. Kept for reproduction and comparison; it does not converge at
//!   boundaries or on irregular meshes (spec §5.1, §5.3).

use super::jet::{arr3, entries, sym, vec3, JetGeom};
use crate::ids::VertexId;
use crate::math::{Contravariant2, Covariant2, Mat2, Mat3x2, Point3, Real, Vec2, Vec3};
use crate::mesh::MeshTopology;

use super::christoffel::Christoffel;
use super::cubic::{build_cubic_jet_operator, JetOrder};
use super::curvature::{
    batagelo_wu, ring_samples, shape_operator_to_covariant, vertex_normals_max, LocalFrame,
};
use super::error::ReferenceError;
use super::frame::{minimal_rotation, Frame};
use super::metric::Metric;
use super::stencil::{
    build_dual_cell, build_gradient_operator, build_jet_operator, ChartIncrements, Clamp,
    GradientOperator, HessianRule, JetOperator, JetStencil, Lanes,
};
use crate::diagnostics::{self, vec_bytes, Stage};
use crate::parallel::par_for_each;

/// Which estimator set computes the per-vertex geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EstimatorKind {
    /// Quadratic least-squares fits in material coordinates (the default; measures best).
    #[default]
    Jet,
    /// The paper's estimators (§5.1–5.2), for reproduction.
    Paper,
}

impl EstimatorKind {
    /// Name used in tables and JSON: `"jet"` or `"paper"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Jet => "jet",
            Self::Paper => "paper",
        }
    }
}

/// Options of an [`Estimator`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EstimatorOptions {
    /// The estimator set (default [`EstimatorKind::Jet`]).
    pub kind: EstimatorKind,
    /// Jet stencil rule (default [`JetStencil::TwoRing`]); ignored by the paper's set and by
    /// cubic jets.
    pub stencil: JetStencil,
    /// Degree of the jet fit (default [`JetOrder::Quadratic`]; [`JetOrder::Cubic`]: three-ring
    /// cubic fits, O(h²) curvature on irregular meshes, see [`super::cubic`]) of the point
    /// jet; ignored by the paper's set and by the dual-cell operator (its face fits are
    /// quadratic).
    pub order: JetOrder,
    /// Shifts every arbitrary "reference edge" choice by this many one-ring positions: the
    /// Batagelo–Wu frame edge t (§5.2) and the first of the paper's two a_α edges (§5.1).
    /// Default 0. Invariants must not depend on it (tested).
    pub reference_shift: usize,
    /// The jet set's operator: the point jet of degree `order` ([`HessianRule::Jet`]), or the
    /// dual-cell operator (default [`HessianRule::DualCell`], which passes the bending patch
    /// test; docs/method.md §3); ignored by the paper's set.
    pub hessian: HessianRule,
}

impl EstimatorOptions {
    /// Name of the estimator set in tables and JSON: `"paper"`, `"dual-cell"`, `"jet"`
    /// (quadratic point jet) or `"jet3"` (cubic point jet).
    #[must_use]
    pub fn label(&self) -> &'static str {
        match (self.kind, self.hessian, self.order) {
            (EstimatorKind::Paper, _, _) => "paper",
            (EstimatorKind::Jet, HessianRule::DualCell, _) => "dual-cell",
            (EstimatorKind::Jet, HessianRule::Jet, JetOrder::Quadratic) => "jet",
            (EstimatorKind::Jet, HessianRule::Jet, JetOrder::Cubic) => "jet3",
        }
    }
}

/// Everything estimated at one vertex.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VertexGeometry {
    /// Convected basis a_α and normal a_3.
    pub frame: Frame,
    /// a_αβ, a^αβ, a.
    pub metric: Metric,
    /// b_αβ, covariant, in the a_α basis (b = a_3 · r_,αβ; sphere with outward normal: −a/R).
    pub curvature: Covariant2,
    /// Jet second derivatives `[r_,00, r_,01, r_,11]` (zero for the paper's set). The jet set's
    /// Christoffel symbols are Γ_αβγ = a_γ · r_,αβ from these ([`StepGeometry::christoffel`]).
    pub hessian: [Vec3; 3],
}

/// Per-step geometry of every vertex, refilled by [`Estimator::update`] into the same buffers
/// (`StepGeometry::default()` is empty; the first update sizes them, later ones reuse them).
///
/// The simulation's default scheme (jet estimators, variational forces) does not store the
/// per-vertex records: its fused sweep keeps only the padded positions, and
/// [`Self::vertex`] computes a vertex's record from them on request, bitwise equal to what the
/// sweep computed.
#[derive(Debug, Clone, Default)]
pub struct StepGeometry {
    /// One entry per vertex, indexed by [`VertexId`], after [`Estimator::update`]; empty after
    /// the simulation's fused sweep (use [`Self::vertex`]).
    pub vertices: Vec<VertexGeometry>,
    /// Vertices whose estimate was degenerate in the last update (singular normal or
    /// Batagelo–Wu system, folded frame); their values are NaN or the fallback documented on the
    /// estimator, and the list is sorted.
    pub degenerate: Vec<VertexId>,
    normals: Vec<Vec3>,
    /// Positions padded to four lanes (jet set; sized on first use).
    padded: Vec<Lanes>,
    /// Snapshot of the metrics (paper set; sized on first use).
    metrics: Vec<Metric>,
    /// Christoffel symbols by LSQ-1 differences of the metric (paper set only; sized on first
    /// use). Empty for the jet set, whose symbols follow from the stored derivatives.
    christoffel: Vec<Christoffel>,
}

impl StepGeometry {
    /// The geometry of vertex `i` at the last update: the stored record after
    /// [`Estimator::update`], or, after the simulation's fused sweep (which stores none), the
    /// jet estimate from the positions of that sweep (bitwise what the sweep computed).
    ///
    /// # Panics
    /// When `i` is out of range or no update ran yet.
    #[must_use]
    pub fn vertex(&self, estimator: &Estimator, i: usize) -> VertexGeometry {
        match (self.vertices.get(i), &estimator.jet) {
            (Some(g), _) => *g,
            (None, Some(jet)) if !self.padded.is_empty() => {
                jet_geometry_at(jet, &self.padded, i).to_vertex_geometry()
            }
            _ => panic!("StepGeometry::vertex({i}): no geometry computed for this vertex"),
        }
    }

    /// The unit normal a_3 of vertex `i` at the last update ([`Self::vertex`]'s, without the
    /// rest of the record).
    ///
    /// # Panics
    /// As [`Self::vertex`].
    #[must_use]
    pub fn normal(&self, estimator: &Estimator, i: usize) -> Vec3 {
        match (self.vertices.get(i), &estimator.jet) {
            (Some(g), _) => g.frame.normal,
            (None, Some(jet)) if !self.padded.is_empty() => {
                let n = jet_geometry_at(jet, &self.padded, i).n;
                Vec3::new(n[0], n[1], n[2])
            }
            _ => panic!("StepGeometry::normal({i}): no geometry computed for this vertex"),
        }
    }

    /// Γ_αβγ and Γ^γ_αβ (spec §3.5) at vertex `i`: the paper set's LSQ-1 estimate of the last
    /// update, or for the jet set Γ_αβγ = a_γ · r_,αβ, Γ^γ_αβ = a^γδ Γ_αβδ from the tangents,
    /// metric and second derivatives the last update stored (a pure function of them, computed
    /// on each call).
    ///
    /// # Panics
    /// When the records were not stored (after the simulation's sweep; see [`Self::vertex`]).
    #[must_use]
    pub fn christoffel(&self, i: usize) -> Christoffel {
        match self.christoffel.get(i) {
            Some(c) => *c,
            None => {
                let g = self.vertices.get(i).unwrap_or_else(|| {
                    panic!(
                        "StepGeometry::christoffel({i}): no stored record (the simulation's sweep \
                         stores none); use Christoffel::from_second_derivatives on \
                         Simulation::vertex_geometry({i})"
                    )
                });
                Christoffel::from_second_derivatives(&g.frame.tangents, &g.metric, &g.hessian)
            }
        }
    }

    /// Bytes held by the buffers (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        vec_bytes(&self.vertices)
            + vec_bytes(&self.degenerate)
            + vec_bytes(&self.normals)
            + vec_bytes(&self.padded)
            + vec_bytes(&self.metrics)
            + vec_bytes(&self.christoffel)
    }
}

/// The paper's two reference-neighbour edges per vertex (§5.1):
/// a = [r_j0 − r_i, r_j1 − r_i] · D⁻¹ with D = [dx_ij0, dx_ij1].
#[derive(Debug, Clone)]
pub struct ReferenceEdges {
    /// (j0, j1) per vertex.
    pub neighbours: Vec<[VertexId; 2]>,
    /// D⁻¹ per vertex.
    pub inverse: Vec<Mat2>,
    /// The Batagelo–Wu frame edge neighbour per vertex (§5.2).
    pub frame_edge: Vec<VertexId>,
}

/// Precomputed fitting operators of one estimator set (depends only on the rest state).
#[derive(Debug, Clone)]
pub struct Estimator {
    /// The options it was built with.
    pub options: EstimatorOptions,
    /// Jet weights (jet set only).
    pub jet: Option<JetOperator>,
    /// LSQ-1 one-ring gradient weights (the paper's Christoffel symbols and its force assembly;
    /// built for both sets).
    pub gradient: Option<GradientOperator>,
    /// The paper's reference edges (paper set only).
    pub edges: Option<ReferenceEdges>,
}

fn singular(what: &'static str) -> impl Fn((VertexId, usize)) -> ReferenceError {
    move |(vertex, stencil)| ReferenceError::SingularFit {
        vertex,
        what,
        stencil,
    }
}

impl Estimator {
    /// Bytes held by the fitting operators (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        let edges = self.edges.as_ref().map_or(0, |e| {
            vec_bytes(&e.neighbours) + vec_bytes(&e.inverse) + vec_bytes(&e.frame_edge)
        });
        self.jet.as_ref().map_or(0, JetOperator::heap_bytes)
            + self
                .gradient
                .as_ref()
                .map_or(0, GradientOperator::heap_bytes)
            + edges
    }

    /// Builds the operators for `options` from the topology and the chart increments.
    pub(crate) fn new(
        topo: &MeshTopology,
        chart: &(impl ChartIncrements + Sync),
        options: EstimatorOptions,
        clamp: Option<Clamp<'_>>,
    ) -> Result<Self, ReferenceError> {
        if clamp.is_some_and(|c| c.clamped.iter().any(|&x| x))
            && !(options.kind == EstimatorKind::Jet && options.hessian == HessianRule::DualCell)
        {
            return Err(ReferenceError::ClampUnsupported {
                estimator: options.label(),
            });
        }
        match options.kind {
            EstimatorKind::Jet => Ok(Self {
                options,
                jet: Some(match (options.hessian, options.order) {
                    (HessianRule::DualCell, _) => build_dual_cell(topo, chart, clamp)
                        .map_err(singular("dual-cell face fit"))?,
                    (HessianRule::Jet, JetOrder::Quadratic) => {
                        build_jet_operator(topo, chart, options.stencil, HessianRule::Jet)
                            .map_err(singular("quadratic jet"))?
                    }
                    (HessianRule::Jet, JetOrder::Cubic) => {
                        build_cubic_jet_operator(topo, chart).map_err(singular("cubic jet"))?
                    }
                }),
                gradient: Some(
                    build_gradient_operator(topo, chart).map_err(singular("linear gradient"))?,
                ),
                edges: None,
            }),
            EstimatorKind::Paper => Ok(Self {
                options,
                jet: None,
                gradient: Some(
                    build_gradient_operator(topo, chart).map_err(singular("linear gradient"))?,
                ),
                edges: Some(reference_edges(topo, chart, options.reference_shift)?),
            }),
        }
    }

    /// Recomputes the geometry of every vertex at `positions` into `out`, in a fixed order.
    /// Timed stages (when the simulation's timing is on): `geometry`, and `frames`,
    /// `christoffel` for the paper's set.
    pub fn update(&self, topo: &MeshTopology, positions: &[Point3], out: &mut StepGeometry) {
        let start = diagnostics::clock();
        let n = topo.n_vertices();
        out.vertices.resize(n, VertexGeometry::default());
        out.degenerate.clear();
        match self.options.kind {
            EstimatorKind::Jet => {
                let jet = self
                    .jet
                    .as_ref()
                    .expect("jet operator built for the jet set");
                // The bulk path: the same sums as `jet_at` (bitwise without AVX + FMA, see
                // `parallel::has_avx`), from positions padded to
                // four lanes.
                out.padded.resize(n, [0.0; 4]);
                for (q, p) in out.padded.iter_mut().zip(positions) {
                    *q = [p.x, p.y, p.z, 0.0];
                }
                let padded = &out.padded;
                par_for_each(&mut out.vertices, |i, g| {
                    *g = jet_geometry_at(jet, padded, i).to_vertex_geometry();
                });
            }
            EstimatorKind::Paper => self.update_paper(topo, positions, out),
        }
        for (i, g) in out.vertices.iter().enumerate() {
            if is_degenerate(g) {
                out.degenerate.push(VertexId(i as u32));
            }
        }
        diagnostics::record(Stage::Geometry, start);
    }

    /// Jet set, for the variational sweep: empties `out`'s stored records (the sweep stores
    /// none), clears its degenerate list and fills its padded positions; then
    /// [`jet_geometry_at`] gives each vertex's geometry exactly as [`Self::update`] does. Returns the jet operator, `None` for the paper's set.
    pub(crate) fn jet_prepare(
        &self,
        positions: &[Point3],
        out: &mut StepGeometry,
    ) -> Option<&JetOperator> {
        let jet = self
            .jet
            .as_ref()
            .filter(|_| self.options.kind == EstimatorKind::Jet)?;
        let n = positions.len();
        // The sweep stores no per-vertex records (see `StepGeometry::vertex`).
        if !out.vertices.is_empty() {
            out.vertices = Vec::new();
        }
        out.degenerate.clear();
        out.padded.resize(n, [0.0; 4]);
        for (q, p) in out.padded.iter_mut().zip(positions) {
            *q = [p.x, p.y, p.z, 0.0];
        }
        Some(jet)
    }

    fn update_paper(&self, topo: &MeshTopology, positions: &[Point3], out: &mut StepGeometry) {
        let start = diagnostics::clock();
        let edges = self.edges.as_ref().expect("edges built for the paper set");
        let grad = self
            .gradient
            .as_ref()
            .expect("gradient built for the paper set");
        let n = topo.n_vertices();
        out.normals.resize(n, Vec3::zeros());
        out.metrics.resize(n, Metric::default());
        // Pass 1: Max-weighted vertex normals (face scatter).
        vertex_normals_max(topo, positions, &mut out.normals);
        let normals = &out.normals;
        // Pass 2: reference-edge tangents rotated into the normal plane, metric.
        par_for_each(&mut out.vertices, |i, g| {
            let [j0, j1] = edges.neighbours[i];
            let e = Mat3x2::from_columns(&[
                positions[j0.idx()] - positions[i],
                positions[j1.idx()] - positions[i],
            ]);
            let a = e * edges.inverse[i];
            let n = normals[i];
            let m = a.column(0).cross(&a.column(1));
            let tangents = match minimal_rotation(&m.normalize(), &n) {
                Some(rot) => rot * a,
                None => Mat3x2::from_element(Real::NAN),
            };
            g.frame = Frame {
                tangents,
                normal: n,
            };
            g.metric = g.frame.metric_or_nan();
            g.hessian = [Vec3::zeros(); 3];
        });
        diagnostics::record(Stage::Frames, start);
        let mid = diagnostics::clock();
        // Pass 3: Christoffel symbols from LSQ-1 differences of the metric; Batagelo–Wu b_αβ.
        for (m, g) in out.metrics.iter_mut().zip(&out.vertices) {
            *m = g.metric;
        }
        let snapshot = &out.metrics;
        out.christoffel
            .resize(out.vertices.len(), Christoffel::default());
        par_for_each(&mut out.christoffel, |i, gam| {
            let (nb, w) = grad.stencil(i);
            let mut dm = [Mat2::zeros(); 2];
            for (j, c) in nb.iter().zip(w) {
                let d = snapshot[j.idx()].lower.0 - snapshot[i].lower.0;
                dm[0] += d * c[0];
                dm[1] += d * c[1];
            }
            *gam = Christoffel::from_metric_derivatives(&dm, &snapshot[i]);
        });
        par_for_each(&mut out.vertices, |i, g| {
            let v = VertexId(i as u32);
            let n = normals[i];
            let f = edges.frame_edge[i];
            g.curvature = LocalFrame::from_edge(&n, &(positions[f.idx()] - positions[i]))
                .and_then(|frame| {
                    let s = batagelo_wu(
                        &frame,
                        &positions[i],
                        &n,
                        ring_samples(topo, positions, normals, v),
                    )?;
                    Some(shape_operator_to_covariant(&frame, &g.frame.tangents, &s))
                })
                .unwrap_or(Covariant2(Mat2::from_element(Real::NAN)));
        });
        diagnostics::record(Stage::Christoffel, mid);
    }
}

impl StepGeometry {
    /// The padded positions, the per-vertex geometry and the degenerate list, borrowed apart (for
    /// the variational sweep after [`Estimator::jet_prepare`]).
    pub(crate) fn jet_parts(&mut self) -> (&[Lanes], &mut Vec<VertexId>) {
        (&self.padded, &mut self.degenerate)
    }
}

/// True when a vertex's estimate is degenerate: a ≤ 0 (or NaN), or a non-finite curvature or
/// normal.
#[inline]
pub(crate) fn is_degenerate(g: &VertexGeometry) -> bool {
    !(g.metric.det > 0.0
        && g.curvature.0.iter().all(|c| c.is_finite())
        && g.frame.normal.iter().all(|c| c.is_finite()))
}

/// The jet geometry of vertex `i` from positions padded to four lanes: the stencil sums of the
/// step (AVX + FMA where the CPU has them, see `parallel::has_avx`; bitwise [`jet_at`]'s sums
/// without them) and the scalar [`super::jet::jet_geometry`], bitwise equal to the lane of a
/// four-vertex batch of the simulation's sweep that computed vertex `i`.
#[inline]
pub(crate) fn jet_geometry_at(jet: &JetOperator, padded: &[Lanes], i: usize) -> JetGeom<Real> {
    let d = jet.apply_padded(padded, i);
    super::jet::jet_geometry::<Real>(&d.map(|v| [v[0], v[1], v[2]]))
}

/// The jet estimate at vertex `i` (the immediate counterpart of [`Estimator::update`]).
///
/// a_α and r_,αβ from the weights, a_3 = a_0 × a_1/|·| (NaN when the tangents are parallel),
/// a_αβ, b_αβ = a_3 · r_,αβ, Γ^γ_αβ = a^γ · r_,αβ.
#[must_use]
pub fn jet_at(jet: &JetOperator, positions: &[Point3], i: usize) -> VertexGeometry {
    let (nb, w) = jet.stencil(i);
    let ri = positions[i];
    // Partial sums over the even and the odd entries (the bulk path's order).
    let mut d = [[Vec3::zeros(); 5]; 2];
    for (n, (j, c)) in nb.iter().zip(w).enumerate() {
        let e = positions[j.idx()] - ri;
        for k in 0..5 {
            d[n & 1][k] += e * c[k];
        }
    }
    let mut d: [Vec3; 5] = std::array::from_fn(|k| d[0][k] + d[1][k]);
    if let Some(c) = jet.constant(i) {
        for k in 0..5 {
            d[k] += Vec3::new(c[k][0], c[k][1], c[k][2]);
        }
    }
    super::jet::jet_geometry::<Real>(&d.map(|v| [v.x, v.y, v.z])).to_vertex_geometry()
}

fn reference_edges(
    topo: &MeshTopology,
    chart: &impl ChartIncrements,
    shift: usize,
) -> Result<ReferenceEdges, ReferenceError> {
    let n = topo.n_vertices();
    let mut out = ReferenceEdges {
        neighbours: Vec::with_capacity(n),
        inverse: Vec::with_capacity(n),
        frame_edge: Vec::with_capacity(n),
    };
    for i in 0..n {
        let v = VertexId(i as u32);
        let ring = topo.one_ring(v);
        let dx: Vec<Vec2> = ring.iter().map(|j| chart.dx(i, j.idx())).collect();
        // j0: the neighbour most aligned with +x^0 (the grid's "east"), or ring[shift] when the
        // choice is shifted; j1: the neighbour most orthogonal to j0, ties towards +x^1.
        let k0 = if shift == 0 {
            (0..ring.len())
                .max_by(|&a, &b| {
                    let ca = dx[a].x / dx[a].norm();
                    let cb = dx[b].x / dx[b].norm();
                    ca.total_cmp(&cb).then(b.cmp(&a))
                })
                .unwrap_or(0)
        } else {
            shift % ring.len()
        };
        let u0 = dx[k0] / dx[k0].norm();
        let k1 = (0..ring.len()).filter(|&k| k != k0).max_by(|&a, &b| {
            let score = |k: usize| {
                let u = dx[k] / dx[k].norm();
                let s = (u0.x * u.y - u0.y * u.x).abs();
                (s * 1e9).round() * 4.0 + u.y
            };
            score(a).total_cmp(&score(b)).then(b.cmp(&a))
        });
        let Some(k1) = k1 else {
            return Err(ReferenceError::SingularFit {
                vertex: v,
                what: "reference edges",
                stencil: ring.len(),
            });
        };
        let d = Mat2::from_columns(&[dx[k0], dx[k1]]);
        let inv = d
            .try_inverse()
            .filter(|_| d.determinant().abs() > 1e-9 * dx[k0].norm() * dx[k1].norm());
        let Some(inv) = inv else {
            return Err(ReferenceError::SingularFit {
                vertex: v,
                what: "reference edges",
                stencil: ring.len(),
            });
        };
        out.neighbours.push([ring[k0], ring[k1]]);
        out.inverse.push(inv);
        out.frame_edge.push(ring[shift % ring.len()]);
    }
    Ok(out)
}

/// Conversions between the lane kernel's layout and the public per-vertex record.
impl JetGeom<f64> {
    /// As the public per-vertex record (symmetric tensors stored in full).
    pub(crate) fn to_vertex_geometry(self) -> VertexGeometry {
        VertexGeometry {
            frame: Frame {
                tangents: Mat3x2::from_columns(&[vec3(&self.t[0]), vec3(&self.t[1])]),
                normal: vec3(&self.n),
            },
            metric: Metric {
                lower: Covariant2(sym(&self.a)),
                upper: Contravariant2(sym(&self.au)),
                det: self.det,
            },
            curvature: Covariant2(sym(&self.b)),
            hessian: self.h.map(|x| vec3(&x)),
        }
    }

    /// From the public per-vertex record of a jet estimate (whose tensors are symmetric).
    pub(crate) fn from_vertex_geometry(g: &VertexGeometry) -> Self {
        let t = &g.frame.tangents;
        Self {
            t: [0, 1].map(|c| [t[(0, c)], t[(1, c)], t[(2, c)]]),
            n: arr3(&g.frame.normal),
            a: entries(&g.metric.lower.0),
            au: entries(&g.metric.upper.0),
            det: g.metric.det,
            b: entries(&g.curvature.0),
            h: g.hessian.map(|x| arr3(&x)),
        }
    }
}
