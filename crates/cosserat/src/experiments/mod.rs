//! Static benchmarks of the discretization against plate theory (verification guide §3).
//!
//! Both solve the linearized problem at the flat rest state, K w = q, for the out-of-plane
//! displacement w of the free vertices, with K = −∂F/∂r applied matrix-free by central
//! directional differences of the internal forces and the system solved by conjugate gradients
//! (K is symmetric positive definite for the variational scheme). At the flat state the in-plane
//! and out-of-plane motions decouple, so only the z components take part.
//!
//! * [`simply_supported_plate`] (A1): a square plate of side a under uniform load q with only the
//!   boundary vertex ring fixed, which is a simply supported edge for the variational scheme
//!   (M_nn = 0 is natural). Reference w₀ = 0.0040624 q a⁴/D (Navier series), D = 3ξ.
//! * [`cantilever_strip`]: a strip of span L clamped at its root by fixing the root row and a
//!   ghost row at x = −h, all other edges free, under its own weight. Reference for cylindrical
//!   bending w_tip = q L⁴/(8D); a narrow strip follows the beam value 9/8 of that (ν = 1/3).
//! * [`verify`]: the cases of `cosserat verify` (patch tests, plates, membrane, cantilever) at
//!   several resolutions, with errors, observed orders and gates.

pub mod drape;
mod solver;
pub mod verify;
pub mod wrinkle;

use self::solver::Discretization;
use crate::geometry::{EstimatorKind, EstimatorOptions, HessianRule};
use crate::material::CosseratMaterial;
use crate::math::{Point3, Real, Vec2};
use crate::mesh::build::{irregular_square, paper_grid, GeneratedMesh};
use crate::mesh::MeshTopology;

/// Navier-series coefficient of the centre deflection of a simply supported square plate under
/// uniform load: w₀ = α q a⁴ / D.
pub const SS_PLATE_ALPHA: Real = 0.004_062_4;

/// The result of a static linear benchmark.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticResult {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Measured deflection (m), positive along the load.
    pub deflection: Real,
    /// Reference deflection (m).
    pub reference: Real,
    /// deflection / reference − 1.
    pub relative_error: Real,
    /// Conjugate-gradient iterations used.
    pub iterations: usize,
    /// Final relative residual ‖q − K w‖ / ‖q‖.
    pub residual: Real,
}

/// Solves K w = q on the free z degrees of freedom by conjugate gradients with a matrix-free K
/// (see [`solver`]), for a uniform load `load_per_area` (N/m²) lumped as q A_i.
fn solve_bending(
    mesh: &GeneratedMesh,
    material: &CosseratMaterial,
    free: &[bool],
    load_per_area: Real,
    options: EstimatorOptions,
) -> (Vec<Real>, usize, Real) {
    let mut disc = Discretization::new(mesh, options);
    let b: Vec<Real> = disc
        .reference
        .rest_areas
        .iter()
        .map(|a| load_per_area * a)
        .collect();
    let s = disc.solve_z(material, &mesh.positions, free, &b);
    (s.w, s.iterations, s.residual)
}

/// A1: centre deflection of the simply supported unit square (a = 1) under a uniform load q = 1
/// with ξ = 1 (D = 3), ζ = 1, φ = 0, on the paper's grid (`irregular = false`, `n` even so the
/// centre is a vertex) or the irregular mesh (the deflection is then read at the vertex nearest
/// the centre and compared with the Navier series there).
#[must_use]
pub fn simply_supported_plate(n: usize, irregular: bool) -> StaticResult {
    simply_supported_plate_with(n, irregular, HessianRule::default())
}

/// [`simply_supported_plate`] with the second-derivative rule `hessian` (to compare the point
/// jet with the default dual-cell operator).
#[must_use]
pub fn simply_supported_plate_with(
    n: usize,
    irregular: bool,
    hessian: HessianRule,
) -> StaticResult {
    let material = CosseratMaterial::try_new(1.0, 1.0, 0.0).expect("valid material");
    let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let mesh = if irregular {
        irregular_square(n, lo, hi, 11)
    } else {
        paper_grid(n, lo, hi)
    };
    let topo = MeshTopology::from_faces(mesh.positions.len(), &mesh.faces).expect("valid");
    let free: Vec<bool> = topo.boundary_distance().iter().map(|&d| d > 0).collect();
    let options = EstimatorOptions {
        hessian,
        ..EstimatorOptions::default()
    };
    let (w, iterations, residual) = solve_bending(&mesh, &material, &free, 1.0, options);
    let c = nearest_vertex(&mesh.positions, Point3::new(0.5, 0.5, 0.0));
    let d = material.bending_stiffness();
    let p = mesh.positions[c];
    let reference = navier_ss_deflection(p.x, p.y) / d;
    StaticResult::at_vertex(&w, c, reference, iterations, residual)
}

impl StaticResult {
    /// The result at vertex `c` of the solution `w` (m) against `reference` (m), with the
    /// solver's iteration count and relative residual.
    fn at_vertex(w: &[Real], c: usize, reference: Real, iterations: usize, residual: Real) -> Self {
        Self {
            vertices: w.len(),
            deflection: w[c],
            reference,
            relative_error: w[c] / reference - 1.0,
            iterations,
            residual,
        }
    }
}

/// The index of the vertex nearest `target` (the first of equals; 0 for no vertices).
fn nearest_vertex(positions: &[Point3], target: Point3) -> usize {
    (0..positions.len())
        .min_by(|&a, &b| {
            (positions[a] - target)
                .norm()
                .total_cmp(&(positions[b] - target).norm())
        })
        .unwrap_or(0)
}

/// Navier double-sine series of the unit simply supported square under unit load, at (x, y),
/// for D = 1: w = (16/π⁶) Σ_{m,n odd} sin(mπx) sin(nπy) / (m n (m² + n²)²).
#[must_use]
pub fn navier_ss_deflection(x: Real, y: Real) -> Real {
    let pi = std::f64::consts::PI;
    let mut s = 0.0;
    for m in (1..200).step_by(2) {
        for k in (1..200).step_by(2) {
            let (m, k) = (m as Real, k as Real);
            s += (m * pi * x).sin() * (k * pi * y).sin() / (m * k * (m * m + k * k).powi(2));
        }
    }
    16.0 / pi.powi(6) * s
}

/// Cantilever strip of span L = 1 and width `width` (in units of L) under its own weight
/// (q = 1, ξ = 1, ζ = 1, φ = 0), `n` segments along the span: the tip deflection at mid-width
/// against the cylindrical-bending value q L⁴/(8D).
#[must_use]
pub fn cantilever_strip(n: usize, width: Real, irregular: bool) -> StaticResult {
    let material = CosseratMaterial::try_new(1.0, 1.0, 0.0).expect("valid material");
    let h = 1.0 / n as Real;
    let m = ((width / h).round() as usize).max(2);
    // The mesh spans x ∈ [−h, 1] so that the root row x = 0 and the ghost row x = −h clamp it.
    let lo = Vec2::new(-h, 0.0);
    let hi = Vec2::new(1.0, m as Real * h);
    let mesh = if irregular {
        irregular_square(n + 1, lo, hi, 5)
    } else {
        crate::mesh::build::paper_grid_rect(n + 1, m, lo, hi)
    };
    let free: Vec<bool> = mesh.positions.iter().map(|p| p.x > 1e-9).collect();
    let (w, iterations, residual) = solve_bending(
        &mesh,
        &material,
        &free,
        1.0,
        EstimatorOptions {
            kind: EstimatorKind::Jet,
            ..EstimatorOptions::default()
        },
    );
    let c = nearest_vertex(&mesh.positions, Point3::new(1.0, 0.5 * hi.y, 0.0));
    let reference = 1.0 / (8.0 * material.bending_stiffness());
    StaticResult::at_vertex(&w, c, reference, iterations, residual)
}
