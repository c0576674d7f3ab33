//! Estimator validation against exact surfaces (paper §6.1, Fig. 3; spec §6.2).
//!
//! A case meshes the (u, v) rectangle of a [`ParametricSurface`] (the paper's grid or an
//! irregular triangulation), moves every vertex onto the surface, runs an estimator set with
//! (u, v) as the global material chart, and compares a_αβ, b_αβ and Γ^γ_αβ with their closed
//! forms at every vertex. The per-vertex error of a tensor is its largest absolute component
//! error in the (u, v) parametrization.
//!
//! Vertices are split into *boundary* (graph distance ≤ 1 from the mesh boundary: the boundary
//! ring and the first interior ring, where one-sided data enter the stencils) and *interior*
//! (distance ≥ 2). Vertices where the surface is not C² (within 3h of the kink of
//! flat-then-parabola, the reach of a two-ring stencil) are excluded from the statistics and
//! counted.

use crate::analytic::ParametricSurface;
use crate::error::{MeshError, ReferenceError};
use crate::geometry::{EstimatorKind, EstimatorOptions, MaterialChart, ReferenceGeometry};
use crate::math::{Point3, Real, Vec2};
use crate::mesh::build::{irregular_square, paper_grid, GeneratedMesh};
use crate::mesh::MeshTopology;

/// Which flat mesh of the parameter rectangle a case uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshKind {
    /// The paper's n×n grid with alternating diagonals (valence 4 and 8).
    Grid,
    /// An irregular triangulation with valences 3–9 (fixed seed).
    Irregular,
}

impl MeshKind {
    /// `"grid"` or `"irregular"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Irregular => "irregular",
        }
    }
}

/// Seed of the irregular meshes used by validation, so that every run measures the same mesh.
pub const IRREGULAR_SEED: u64 = 2012;

/// A flat mesh of `surface`'s (u, v) rectangle with the vertices moved onto the surface.
/// Returns (uv, positions, faces).
#[must_use]
pub fn surface_mesh(
    surface: &dyn ParametricSurface,
    kind: MeshKind,
    segments: usize,
) -> (Vec<Vec2>, Vec<Point3>, Vec<[u32; 3]>) {
    let (lo, hi) = surface.domain();
    let GeneratedMesh {
        positions, faces, ..
    } = match kind {
        MeshKind::Grid => paper_grid(segments, lo, hi),
        MeshKind::Irregular => irregular_square(segments, lo, hi, IRREGULAR_SEED),
    };
    let uv: Vec<Vec2> = positions.iter().map(|p| Vec2::new(p.x, p.y)).collect();
    let on_surface = uv.iter().map(|x| surface.position(*x)).collect();
    (uv, on_surface, faces)
}

/// Summary statistics of one error field over a vertex class.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorStats {
    /// Largest error.
    pub max: Real,
    /// Mean error.
    pub mean: Real,
    /// Number of vertices in the class.
    pub count: usize,
}

impl ErrorStats {
    fn of(values: impl Iterator<Item = Real>) -> Self {
        let (mut max, mut sum, mut count) = (0.0_f64, 0.0, 0usize);
        for v in values {
            // NaN errors must show up: they poison the max.
            max = if v.is_nan() { Real::NAN } else { max.max(v) };
            sum += v;
            count += 1;
        }
        Self {
            max,
            mean: if count > 0 { sum / count as Real } else { 0.0 },
            count,
        }
    }
}

/// Statistics of one tensor's error: all, interior and boundary vertices.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FieldErrors {
    /// All included vertices.
    pub all: ErrorStats,
    /// Vertices at graph distance ≥ 2 from the boundary.
    pub interior: ErrorStats,
    /// Vertices at graph distance ≤ 1 from the boundary.
    pub boundary: ErrorStats,
}

/// The result of one validation case, with per-vertex error fields.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// Surface name.
    pub surface: &'static str,
    /// Mesh kind.
    pub mesh: MeshKind,
    /// Estimator set.
    pub estimator: EstimatorKind,
    /// Segments per side.
    pub segments: usize,
    /// Material coordinates (u, v) per vertex.
    pub uv: Vec<Vec2>,
    /// Positions on the surface.
    pub positions: Vec<Point3>,
    /// Faces.
    pub faces: Vec<[u32; 3]>,
    /// Per-vertex max component error of a_αβ.
    pub metric_error: Vec<Real>,
    /// Per-vertex max component error of b_αβ.
    pub curvature_error: Vec<Real>,
    /// Per-vertex max component error of Γ^γ_αβ.
    pub christoffel_error: Vec<Real>,
    /// Per-vertex graph distance to the boundary.
    pub boundary_distance: Vec<u32>,
    /// Per-vertex flag: excluded from statistics (near a curvature discontinuity).
    pub excluded: Vec<bool>,
    /// Statistics of `metric_error`.
    pub metric: FieldErrors,
    /// Statistics of `curvature_error`.
    pub curvature: FieldErrors,
    /// Statistics of `christoffel_error`.
    pub christoffel: FieldErrors,
}

/// Why a validation case could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    /// The generated mesh was rejected (a generator bug).
    #[error("generated mesh rejected: {0}")]
    Mesh(#[from] MeshError),
    /// The estimators could not be built.
    #[error("estimators could not be built: {0}")]
    Reference(#[from] ReferenceError),
}

/// Runs one case. See the module doc for the protocol.
///
/// # Errors
/// [`ValidationError`] when the mesh or the estimators cannot be built.
pub fn run_case(
    surface: &dyn ParametricSurface,
    mesh: MeshKind,
    segments: usize,
    options: EstimatorOptions,
) -> Result<CaseResult, ValidationError> {
    let estimator = options.kind;
    let (uv, positions, faces) = surface_mesh(surface, mesh, segments);
    let topo = MeshTopology::from_faces(positions.len(), &faces)?;
    let reference = ReferenceGeometry::new(
        &topo,
        &positions,
        &MaterialChart::Global(uv.clone()),
        options,
    )?;
    let (lo, hi) = surface.domain();
    let h = ((hi.x - lo.x).max(hi.y - lo.y)) / segments as Real;
    let n = positions.len();
    let (mut me, mut ce, mut ge) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut excluded = vec![false; n];
    for i in 0..n {
        let g = &reference.rest.vertices[i];
        let x = uv[i];
        me[i] = g.metric.lower.max_abs_diff(&surface.metric(x));
        ce[i] = g.curvature.max_abs_diff(&surface.curvature(x));
        ge[i] = g
            .christoffel
            .max_abs_diff_second(&surface.christoffel_second(x));
        // The band is widened to 3h (the reach of a two-ring stencil on an irregular mesh) so
        // that no included vertex's stencil straddles the kink.
        excluded[i] = surface.near_singularity(x, 1.5 * h);
    }
    let dist = topo.boundary_distance();
    let stats = |e: &[Real]| {
        let sel = |pred: &dyn Fn(u32) -> bool| {
            ErrorStats::of(
                (0..n)
                    .filter(|&i| !excluded[i] && pred(dist[i]))
                    .map(|i| e[i]),
            )
        };
        FieldErrors {
            all: sel(&|_| true),
            interior: sel(&|d| d >= 2),
            boundary: sel(&|d| d <= 1),
        }
    };
    Ok(CaseResult {
        surface: surface.name(),
        mesh,
        estimator,
        segments,
        metric: stats(&me),
        curvature: stats(&ce),
        christoffel: stats(&ge),
        uv,
        positions,
        faces,
        metric_error: me,
        curvature_error: ce,
        christoffel_error: ge,
        boundary_distance: dist,
        excluded,
    })
}

/// Observed order of convergence log2(e_n / e_2n) between two successive refinements; NaN when
/// either error is zero or not finite (e.g. an estimator that is exact on the surface).
#[must_use]
pub fn observed_order(coarse: Real, fine: Real) -> Real {
    if coarse > 0.0 && fine > 0.0 && coarse.is_finite() && fine.is_finite() {
        (coarse / fine).log2()
    } else {
        Real::NAN
    }
}
