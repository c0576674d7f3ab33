//! Material (convected) charts: where the coordinate increments dx_ij come from (spec §3.1).

use crate::ids::VertexId;
use crate::math::{Point3, Vec2, Vec3};
use crate::mesh::MeshTopology;

use super::curvature::vertex_normals_max;
use super::stencil::ChartIncrements;

/// The material coordinates x^α in which a_α = ∂r/∂x^α is measured.
#[derive(Debug, Clone, PartialEq)]
pub enum MaterialChart {
    /// (G) A global 2-D chart: one (u, v) per vertex, e.g. the flat pattern, UV coordinates, or
    /// the parameter domain of an analytic surface. dx_ij = X_j − X_i. Recommended for cloth.
    Global(Vec<Vec2>),
    /// (L) Per-vertex tangent charts of the rest shape: at vertex i, T_0 is the rest edge to its
    /// reference neighbour (one-ring entry `reference_shift mod valence`) projected into the
    /// plane normal to the rest Max normal N_i, T_1 = N_i × T_0, and
    /// dx_ij = (T_0 · (R_j − R_i), T_1 · (R_j − R_i)). For curved rest shapes without a
    /// parametrization. Invariants do not depend on the reference neighbour.
    Tangent {
        /// Which one-ring neighbour defines T_0 (0 = the first, in one-ring order).
        reference_shift: usize,
    },
}

/// A chart resolved against a rest shape: produces dx_ij.
#[derive(Debug, Clone)]
pub(crate) enum ResolvedChart<'a> {
    Global(&'a [Vec2]),
    Tangent {
        rest: &'a [Point3],
        axes: Vec<(Vec3, Vec3)>,
    },
}

impl<'a> ResolvedChart<'a> {
    /// Resolves `chart`; `None` at the first vertex whose tangent frame is degenerate.
    pub(crate) fn new(
        chart: &'a MaterialChart,
        topo: &MeshTopology,
        rest: &'a [Point3],
    ) -> Result<Self, VertexId> {
        match chart {
            MaterialChart::Global(x) => Ok(Self::Global(x)),
            MaterialChart::Tangent { reference_shift } => {
                let mut normals = vec![Vec3::zeros(); rest.len()];
                vertex_normals_max(topo, rest, &mut normals);
                let mut axes = Vec::with_capacity(rest.len());
                for (i, n) in normals.iter().enumerate() {
                    let v = VertexId(i as u32);
                    let ring = topo.one_ring(v);
                    let j0 = ring[reference_shift % ring.len()];
                    let e = rest[j0.idx()] - rest[i];
                    let p = e - n * n.dot(&e);
                    let len = p.norm();
                    if !(len > 1e-12 * e.norm()) || !n.iter().all(|c| c.is_finite()) {
                        return Err(v);
                    }
                    let t0 = p / len;
                    axes.push((t0, n.cross(&t0)));
                }
                Ok(Self::Tangent { rest, axes })
            }
        }
    }
}

impl ChartIncrements for ResolvedChart<'_> {
    fn dx(&self, i: usize, j: usize) -> Vec2 {
        match self {
            Self::Global(x) => x[j] - x[i],
            Self::Tangent { rest, axes } => {
                let e = rest[j] - rest[i];
                Vec2::new(axes[i].0.dot(&e), axes[i].1.dot(&e))
            }
        }
    }
}
