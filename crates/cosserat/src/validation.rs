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
//! (distance ≥ 2). Vertices where the surface is not C² within their stencil (within 3h of the
//! kink of flat-then-parabola, the reach of a two-ring grid stencil, or within the vertex's own
//! jet stencil reach where that is larger: irregular two-rings, cubic three-rings) are excluded
//! from the statistics and counted.

use crate::analytic::ParametricSurface;
use crate::geometry::ReferenceError;
use crate::geometry::{
    EstimatorKind, EstimatorOptions, MaterialChart, ReferenceGeometry, StepGeometry,
};
use crate::math::{Covariant2, Mat2, Point3, Real, Vec2};
use crate::mesh::build::{irregular_square, paper_grid, GeneratedMesh};
use crate::mesh::MeshError;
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
    /// All estimator options of the case (jet degree and stencil included).
    pub options: EstimatorOptions,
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
    // The full estimate at the rest positions (the rest state keeps only A, B and the frame).
    let mut rest = StepGeometry::default();
    reference.estimator.update(&topo, &positions, &mut rest);
    let reach = stencil_reach(&reference, &uv);
    for i in 0..n {
        let g = &rest.vertices[i];
        let x = uv[i];
        me[i] = g.metric.lower.max_abs_diff(&surface.metric(x));
        ce[i] = g.curvature.max_abs_diff(&surface.curvature(x));
        ge[i] = rest
            .christoffel(i)
            .max_abs_diff_second(&surface.christoffel_second(x));
        // The band is at least 3h (the reach of a two-ring stencil on the grid), and at least
        // the vertex's own stencil reach, so that no included vertex's stencil straddles the kink.
        excluded[i] = surface.near_singularity(x, (1.5 * h).max(0.5 * reach[i]));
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
        options,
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

/// Per vertex i, the reach of its jet stencil in the chart, max_j |x_j − x_i| (length units);
/// zeros for the paper's set (whose one-ring reach the fixed bands cover).
fn stencil_reach(reference: &ReferenceGeometry, uv: &[Vec2]) -> Vec<Real> {
    (0..uv.len())
        .map(|i| {
            reference.estimator.jet.as_ref().map_or(0.0, |jet| {
                let (nb, _) = jet.stencil(i);
                nb.iter()
                    .map(|j| (uv[j.idx()] - uv[i]).norm())
                    .fold(0.0, Real::max)
            })
        })
        .collect()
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

/// The curved surfaces of the covariant-derivative comparison (paper §6.3, Fig. 5), by
/// [`crate::analytic::surface_by_name`] name.
pub const COVARIANT_SURFACES: [&str; 5] = [
    "saddle",
    "paraboloid",
    "sphere",
    "torus",
    "flat-then-parabola",
];

/// The covariant derivative M^βα|_γ of the moment tensor on a sheet bent from flat onto a
/// surface (paper §6.3, Fig. 5; spec §6.3), estimated on a mesh and compared with its closed form.
#[derive(Debug, Clone)]
pub struct CovariantCase {
    /// Surface name.
    pub surface: &'static str,
    /// Mesh kind.
    pub mesh: MeshKind,
    /// Estimator set.
    pub estimator: EstimatorKind,
    /// All estimator options of the case (jet degree and stencil included).
    pub options: EstimatorOptions,
    /// Segments per side.
    pub segments: usize,
    /// Positions on the surface.
    pub positions: Vec<Point3>,
    /// Faces.
    pub faces: Vec<[u32; 3]>,
    /// Fig. 5's scalar per vertex: Σ over (β, α, γ) of |M^βα|_γ| (8 terms), estimated.
    pub estimated_sum: Vec<Real>,
    /// The same from the closed forms.
    pub exact_sum: Vec<Real>,
    /// Per-vertex largest component error of M^βα|_γ.
    pub error: Vec<Real>,
    /// Largest component error over deep-interior vertices (≥ [`COVARIANT_INTERIOR_RINGS`]
    /// rings from the boundary, outside a 5h band around the kink) divided by the largest exact
    /// component there; NaN when the exact field vanishes (plane, cylinder).
    pub interior_relative_error: Real,
    /// The same over all included vertices, boundary rings included.
    pub all_relative_error: Real,
    /// Largest relative error of N^3β = M^βα|_α over interior vertices (normalized like
    /// `interior_relative_error`).
    pub transverse_relative_error: Real,
}

/// Rings from the boundary beyond which a vertex counts as deep interior for the covariant
/// derivative: the derivative's stencil reaches two rings out, and each neighbour's curvature fit
/// two more, so from 4 rings on no one-sided boundary fit enters.
pub const COVARIANT_INTERIOR_RINGS: u32 = 4;

/// M^βα = ξ (tr κ δ^βα + 2 κ_βα) for a flat reference (A = I, φ = 0) and κ = −b (eq 27).
fn moment_from_curvature(b: &Covariant2, xi: Real) -> Mat2 {
    let k = -b.0;
    xi * (k.trace() * Mat2::identity() + 2.0 * k)
}

/// M^βα|_γ = ∂_γ M^βα + Γ^β_γλ M^λα + Γ^α_γλ M^βλ (spec §1.3), layout `[γ][(β, α)]`.
fn covariant_of_moment(dm: &[Mat2; 2], m: &Mat2, gamma: &[Mat2; 2]) -> [Mat2; 2] {
    let mut out = *dm;
    for g in 0..2 {
        for b in 0..2 {
            for a in 0..2 {
                let mut s = 0.0;
                for l in 0..2 {
                    s += gamma[b][(g, l)] * m[(l, a)] + gamma[a][(g, l)] * m[(b, l)];
                }
                out[g][(b, a)] += s;
            }
        }
    }
    out
}

/// Runs the covariant-derivative comparison. The reference is the flat (u, v) sheet, the current
/// state the surface; M comes from the estimated curvature with ξ = 1 and φ = 0. The partial
/// derivatives ∂_γ M are estimated with the estimator set's own first-derivative weights (the
/// jet's, or the paper's LSQ-1 one-ring gradient), and the Christoffel terms use its own Γ; the
/// closed form differences the exact M with a 1e-4 central step.
///
/// # Errors
/// [`ValidationError`] when the mesh or the estimators cannot be built.
pub fn covariant_case(
    surface: &dyn ParametricSurface,
    mesh: MeshKind,
    segments: usize,
    options: EstimatorOptions,
) -> Result<CovariantCase, ValidationError> {
    let (uv, positions, faces) = surface_mesh(surface, mesh, segments);
    let topo = MeshTopology::from_faces(positions.len(), &faces)?;
    let flat: Vec<Point3> = uv.iter().map(|x| Point3::new(x.x, x.y, 0.0)).collect();
    let reference =
        ReferenceGeometry::new(&topo, &flat, &MaterialChart::Global(uv.clone()), options)?;
    let mut geom = crate::geometry::StepGeometry::default();
    reference.estimator.update(&topo, &positions, &mut geom);
    let n = positions.len();
    let moments: Vec<Mat2> = geom
        .vertices
        .iter()
        .zip(&reference.rest.vertices)
        .map(|(g, r)| moment_from_curvature(&(g.curvature - r.curvature), 1.0))
        .collect();
    let (lo, hi) = surface.domain();
    let h = ((hi.x - lo.x).max(hi.y - lo.y)) / segments as Real;
    let dist = topo.boundary_distance();
    // Reach of the composed fits: vertex i's derivative stencil, plus each neighbour's
    // curvature stencil.
    let reach = stencil_reach(&reference, &uv);
    let composed: Vec<Real> = (0..n)
        .map(|i| {
            reference.estimator.jet.as_ref().map_or(0.0, |jet| {
                let (nb, _) = jet.stencil(i);
                nb.iter()
                    .map(|j| (uv[j.idx()] - uv[i]).norm() + reach[j.idx()])
                    .fold(reach[i], Real::max)
            })
        })
        .collect();
    let exact_moment = |x: Vec2| moment_from_curvature(&surface.curvature(x), 1.0);
    let mut est_sum = vec![0.0; n];
    let mut ex_sum = vec![0.0; n];
    let mut err = vec![0.0; n];
    let (mut int_err, mut int_scale, mut all_err, mut all_scale) =
        (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    let (mut n3_err, mut n3_scale) = (0.0_f64, 0.0_f64);
    for i in 0..n {
        // ∂_γ M at vertex i from the estimator's own first-derivative weights.
        let mut dm = [Mat2::zeros(); 2];
        match (&reference.estimator.jet, &reference.estimator.gradient) {
            (Some(jet), _) if options.kind == EstimatorKind::Jet => {
                let (nb, w) = jet.stencil(i);
                for (j, c) in nb.iter().zip(w) {
                    let d = moments[j.idx()] - moments[i];
                    dm[0] += d * c[0];
                    dm[1] += d * c[1];
                }
            }
            (_, Some(grad)) => {
                let (nb, w) = grad.stencil(i);
                for (j, c) in nb.iter().zip(w) {
                    let d = moments[j.idx()] - moments[i];
                    dm[0] += d * c[0];
                    dm[1] += d * c[1];
                }
            }
            _ => {}
        }
        let est = covariant_of_moment(&dm, &moments[i], &geom.christoffel(i).second_kind);
        let x = uv[i];
        let step = 1e-4;
        let dmx = [
            (exact_moment(x + Vec2::new(step, 0.0)) - exact_moment(x - Vec2::new(step, 0.0)))
                / (2.0 * step),
            (exact_moment(x + Vec2::new(0.0, step)) - exact_moment(x - Vec2::new(0.0, step)))
                / (2.0 * step),
        ];
        let ex = covariant_of_moment(&dmx, &exact_moment(x), &surface.christoffel_second(x));
        est_sum[i] = est[0].abs().sum() + est[1].abs().sum();
        ex_sum[i] = ex[0].abs().sum() + ex[1].abs().sum();
        err[i] = (est[0] - ex[0]).amax().max((est[1] - ex[1]).amax());
        // Two fits are composed here (curvature, then its derivative), so the kink band and the
        // boundary rings are twice as wide as for the estimators themselves (at least 5h, and at
        // least the composed stencils' reach).
        if surface.near_singularity(x, (2.5 * h).max(0.5 * composed[i])) {
            continue;
        }
        let scale = ex[0].amax().max(ex[1].amax());
        // N^3β = M^βα|_α: β is the row, the contraction runs over α = γ.
        let n3 =
            |t: &[Mat2; 2]| Vec2::new(t[0][(0, 0)] + t[1][(0, 1)], t[0][(1, 0)] + t[1][(1, 1)]);
        all_err = all_err.max(err[i]);
        all_scale = all_scale.max(scale);
        if dist[i] >= COVARIANT_INTERIOR_RINGS {
            int_err = int_err.max(err[i]);
            int_scale = int_scale.max(scale);
            n3_err = n3_err.max((n3(&est) - n3(&ex)).amax());
            n3_scale = n3_scale.max(n3(&ex).amax());
        }
    }
    // A field that vanishes identically (plane, cylinder: uniform bending) has no relative error;
    // its exact values are then finite-difference noise far below the moments' own scale.
    let m_scale = uv
        .iter()
        .map(|x| exact_moment(*x).amax())
        .fold(0.0, Real::max);
    let rel = |e: Real, s: Real| if s > 1e-6 * m_scale { e / s } else { Real::NAN };
    Ok(CovariantCase {
        surface: surface.name(),
        mesh,
        estimator: options.kind,
        options,
        segments,
        positions,
        faces,
        estimated_sum: est_sum,
        exact_sum: ex_sum,
        error: err,
        interior_relative_error: rel(int_err, int_scale),
        all_relative_error: rel(all_err, all_scale),
        transverse_relative_error: rel(n3_err, n3_scale),
    })
}

/// Per-vertex energy densities of a flat sheet deformed onto a surface (paper §6.2, Fig. 4).
#[derive(Debug, Clone)]
pub struct EnergyCase {
    /// Surface name.
    pub surface: &'static str,
    /// Positions on the surface.
    pub positions: Vec<Point3>,
    /// Faces.
    pub faces: Vec<[u32; 3]>,
    /// Stretching energy density ½ζC(ε, ε) per vertex (J/m², per unit rest area).
    pub stretch: Vec<Real>,
    /// Bending energy density ½ξC(κ, κ) per vertex.
    pub bend: Vec<Real>,
    /// Coupling energy density φC(ε, κ) per vertex.
    pub coupling: Vec<Real>,
    /// Total energies by term (J).
    pub totals: crate::forces::InternalEnergy,
}

/// Deforms the flat (u, v) sheet onto `surface` by moving its vertices (no forces, as the paper
/// does) and evaluates the energy densities with the default variational scheme and `material`.
///
/// # Errors
/// [`ValidationError`] when the mesh or the estimators cannot be built.
pub fn energy_case(
    surface: &dyn ParametricSurface,
    mesh: MeshKind,
    segments: usize,
    material: &crate::material::CosseratMaterial,
) -> Result<EnergyCase, ValidationError> {
    let (uv, positions, faces) = surface_mesh(surface, mesh, segments);
    let topo = MeshTopology::from_faces(positions.len(), &faces)?;
    let flat: Vec<Point3> = uv.iter().map(|x| Point3::new(x.x, x.y, 0.0)).collect();
    let reference = ReferenceGeometry::new(
        &topo,
        &flat,
        &MaterialChart::Global(uv),
        EstimatorOptions::default(),
    )?;
    let mut forces = crate::forces::InternalForces::new(
        &topo,
        &reference,
        crate::forces::ForceScheme::Variational,
    )
    .expect("the default estimators are jets");
    let mut geom = crate::geometry::StepGeometry::default();
    reference.estimator.update(&topo, &positions, &mut geom);
    let mut f = vec![crate::math::Vec3::zeros(); positions.len()];
    let totals = forces.compute(&reference, material, &geom, &positions, &mut f);
    let stresses: Vec<_> = (0..positions.len())
        .map(|i| forces.vertex_stress(&reference, material, &geom, i))
        .collect();
    let d = |g: fn(&crate::constitutive::EnergyDensity) -> Real| {
        stresses.iter().map(|s| g(&s.density)).collect::<Vec<_>>()
    };
    Ok(EnergyCase {
        surface: surface.name(),
        stretch: d(|e| e.stretch),
        bend: d(|e| e.bend),
        coupling: d(|e| e.coupling),
        positions,
        faces,
        totals,
    })
}
