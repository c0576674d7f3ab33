//! The rest state, computed once with the same estimators as every step (spec §3.1).
//!
//! Evaluating the estimators on the rest positions (instead of using analytic values) makes the
//! rest state exactly stress-free: the discretization error cancels in a − A and b − B.

use super::error::ReferenceError;
use crate::ids::VertexId;
use crate::math::{Covariant2, Point3, Real};
use crate::mesh::MeshTopology;

use super::chart::{MaterialChart, ResolvedChart};
use super::estimator::{Estimator, EstimatorOptions, StepGeometry, VertexGeometry};
use super::metric::Metric;
use super::stencil::Clamp;

/// The rest value of one vertex's geometry: the part of [`VertexGeometry`] the stresses read
/// (104 bytes: no frame, no second derivatives; the full rest estimate is
/// [`crate::geometry::Estimator::update`] at the rest positions).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RestVertex {
    /// A_αβ, A^αβ, A (covariant, contravariant, determinant; m² per unit chart area squared).
    pub metric: Metric,
    /// B_αβ, covariant, in the A_α basis (1/m; sphere with outward normal: −A/R).
    pub curvature: Covariant2,
}

impl From<&VertexGeometry> for RestVertex {
    fn from(g: &VertexGeometry) -> Self {
        Self {
            metric: g.metric,
            curvature: g.curvature,
        }
    }
}

/// The rest geometry of every vertex, computed once by the step estimators.
#[derive(Debug, Clone, Default)]
pub struct RestGeometry {
    /// One entry per vertex, indexed by [`VertexId`].
    pub vertices: Vec<RestVertex>,
    /// Vertices whose rest estimate was degenerate (sorted); see [`StepGeometry::degenerate`].
    pub degenerate: Vec<VertexId>,
}

impl RestGeometry {
    /// Bytes held by the buffers (capacities × element sizes).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        crate::diagnostics::vec_bytes(&self.vertices)
            + crate::diagnostics::vec_bytes(&self.degenerate)
    }
}

/// Rest geometry: the fitting operators, the rest A_αβ, B_αβ and the lumped areas.
#[derive(Debug, Clone)]
pub struct ReferenceGeometry {
    /// The estimator set and its precomputed operators.
    pub estimator: Estimator,
    /// The geometry of the rest positions (A_αβ = `rest.vertices[i].metric`, B_αβ =
    /// `rest.vertices[i].curvature`), reduced to what the rest state needs ([`RestVertex`]).
    pub rest: RestGeometry,
    /// Dual area of each vertex at rest, A_i (units: length²): the mixed Voronoi area of Meyer et
    /// al. (2003) — the Voronoi cell within each non-obtuse triangle, and A_f/2 or A_f/4 of an
    /// obtuse one — so that Σ A_i is the rest area exactly. The lumped mass is μ A_i and A_i
    /// weights the vertex energies. Why not barycentric areas A_f/3: on the paper's grid they
    /// alternate between 2h²/3 (valence 4) and 4h²/3 (valence 8), while the forces of a smooth
    /// field do not, so a smooth load gave accelerations alternating by a factor 2 from vertex
    /// to vertex; the Voronoi areas are h² at every vertex of that grid.
    pub rest_areas: Vec<Real>,
    /// Rest positions R_i.
    pub rest_positions: Vec<Point3>,
}

impl ReferenceGeometry {
    /// Builds the operators in the given material chart and evaluates the rest geometry.
    ///
    /// # Errors
    /// [`ReferenceError`] naming the vertex: chart length or non-finite chart, singular fits,
    /// or a non-positive rest metric determinant.
    pub fn new(
        topo: &MeshTopology,
        rest_positions: &[Point3],
        chart: &MaterialChart,
        options: EstimatorOptions,
    ) -> Result<Self, ReferenceError> {
        Self::with_clamp(topo, rest_positions, chart, options, &[])
    }

    /// [`Self::new`] with clamped boundary edges: `clamped[i]` marks the vertices of clamped
    /// pin groups (empty: none). A boundary edge with both ends clamped holds the rest slope
    /// (its boundary pieces are evaluated at the rest positions, docs/method.md §3).
    ///
    /// # Errors
    /// As [`Self::new`], and [`ReferenceError::ClampUnsupported`] when a vertex is clamped
    /// and the options are not the dual-cell operator.
    pub fn with_clamp(
        topo: &MeshTopology,
        rest_positions: &[Point3],
        chart: &MaterialChart,
        options: EstimatorOptions,
        clamped: &[bool],
    ) -> Result<Self, ReferenceError> {
        if let MaterialChart::Global(x) = chart {
            if x.len() != topo.n_vertices() {
                return Err(ReferenceError::ChartLength {
                    given: x.len(),
                    vertices: topo.n_vertices(),
                });
            }
            if let Some(i) = x.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
                return Err(ReferenceError::NonFiniteChart {
                    vertex: VertexId(i as u32),
                });
            }
        }
        let resolved = ResolvedChart::new(chart, topo, rest_positions).map_err(|vertex| {
            ReferenceError::SingularFit {
                vertex,
                what: "tangent chart",
                stencil: topo.valence(vertex),
            }
        })?;
        let clamp = (!clamped.is_empty()).then_some(Clamp {
            clamped,
            rest: rest_positions,
        });
        let estimator = Estimator::new(topo, &resolved, options, clamp)?;
        let mut full = StepGeometry::default();
        estimator.update(topo, rest_positions, &mut full);
        let rest = RestGeometry {
            vertices: full.vertices.iter().map(RestVertex::from).collect(),
            degenerate: full.degenerate,
        };
        for (i, g) in rest.vertices.iter().enumerate() {
            if !(g.metric.det > 0.0) {
                return Err(ReferenceError::DegenerateRestMetric {
                    vertex: VertexId(i as u32),
                    det: g.metric.det,
                });
            }
        }
        let rest_areas = mixed_voronoi_areas(topo, rest_positions);
        Ok(Self {
            estimator,
            rest,
            rest_areas,
            rest_positions: rest_positions.to_vec(),
        })
    }

    /// A_αβ (with A^αβ and A) at vertex `v`: the rest metric.
    #[must_use]
    pub fn rest_metric(&self, v: usize) -> &Metric {
        &self.rest.vertices[v].metric
    }

    /// B_αβ at vertex `v`: the rest curvature, covariant.
    #[must_use]
    pub fn rest_curvature(&self, v: usize) -> &Covariant2 {
        &self.rest.vertices[v].curvature
    }
}

/// Mixed Voronoi vertex areas (Meyer, Desbrun, Schröder & Barr 2003): for a non-obtuse triangle,
/// corner i receives (|e_ij|² cot γ_k + |e_ik|² cot γ_j)/8; for an obtuse triangle the obtuse
/// corner receives A_f/2 and the others A_f/4. The areas sum to the mesh area.
#[must_use]
pub fn mixed_voronoi_areas(topo: &MeshTopology, positions: &[Point3]) -> Vec<Real> {
    let mut areas = vec![0.0; topo.n_vertices()];
    for f in topo.faces() {
        let p = f.map(|v| positions[v.idx()]);
        let area = 0.5 * (p[1] - p[0]).cross(&(p[2] - p[0])).norm();
        // Squared edge lengths opposite each corner and the corner cosines' signs.
        let e = |a: usize, b: usize| (p[b] - p[a]).norm_squared();
        let dot = |k: usize| (p[(k + 1) % 3] - p[k]).dot(&(p[(k + 2) % 3] - p[k]));
        let obtuse = (0..3).find(|&k| dot(k) < 0.0);
        for k in 0..3 {
            let (i, j, l) = (k, (k + 1) % 3, (k + 2) % 3);
            let a = match obtuse {
                Some(o) if o == k => area / 2.0,
                Some(_) => area / 4.0,
                None => {
                    // cot of the angle at corner c = (edge·edge)/(2A).
                    let cot = |c: usize| dot(c) / (2.0 * area);
                    (e(i, j) * cot(l) + e(i, l) * cot(j)) / 8.0
                }
            };
            areas[f[i].idx()] += a;
        }
    }
    areas
}
