//! The rest state, computed once with the same estimators as every step (spec §3.1).
//!
//! Evaluating the estimators on the rest positions (instead of using analytic values) makes the
//! rest state exactly stress-free: the discretization error cancels in a − A and b − B.

use crate::error::ReferenceError;
use crate::ids::VertexId;
use crate::math::{Covariant2, Point3, Real};
use crate::mesh::MeshTopology;

use super::chart::{MaterialChart, ResolvedChart};
use super::estimator::{Estimator, EstimatorOptions, StepGeometry};
use super::metric::Metric;

/// Rest geometry: the fitting operators, the rest A_αβ, B_αβ and the lumped areas.
#[derive(Debug, Clone)]
pub struct ReferenceGeometry {
    /// The estimator set and its precomputed operators.
    pub estimator: Estimator,
    /// The geometry of the rest positions (A_αβ = `rest.vertices[i].metric`, B_αβ =
    /// `rest.vertices[i].curvature`).
    pub rest: StepGeometry,
    /// Barycentric dual area of each vertex at rest, A_i = Σ_{f∋i} A_f/3 (units: length²). The
    /// lumped mass is μ A_i.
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
        let estimator = Estimator::new(topo, &resolved, options)?;
        let mut rest = StepGeometry::new(topo.n_vertices());
        estimator.update(topo, rest_positions, &mut rest);
        for (i, g) in rest.vertices.iter().enumerate() {
            if !(g.metric.det > 0.0) {
                return Err(ReferenceError::DegenerateRestMetric {
                    vertex: VertexId(i as u32),
                    det: g.metric.det,
                });
            }
        }
        let mut rest_areas = vec![0.0; topo.n_vertices()];
        for f in topo.faces() {
            let [a, b, c] = f.map(|v| rest_positions[v.idx()]);
            let area = 0.5 * (b - a).cross(&(c - a)).norm();
            for v in f {
                rest_areas[v.idx()] += area / 3.0;
            }
        }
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
