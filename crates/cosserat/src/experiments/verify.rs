//! The cases of `cosserat verify`: the classical checks of the verification guide (§3) run at
//! several resolutions, each row with its reference, measured value, error, observed order and
//! the verdict of a stated gate.
//!
//! Every case goes through the library's public discretization (rest geometry, estimator update,
//! [`crate::forces::InternalForces`]) and computes its reference from a formula, never from a
//! stored measurement, so a change of the discretization shows here as it is. Static cases use
//! the linear static solver of [`super`] (conjugate gradients on K w = b, K = −∂F_z/∂z, to a
//! relative residual of 1e-10), and report its residual.
//!
//! Units: lengths in m, forces in N, moduli ζ (N/m), ξ (N·m), D = 3ξ (N·m), loads q (N/m²).
//! Resolution `n`: segments per side of the unit square (h = 1/n), or rings of the unit disk
//! (radius 1, ring spacing h = 1/n).
//!
//! Mesh kinds: `grid` ([`paper_grid`], valence 4 and 8), `irregular` ([`irregular_square`], seed
//! 11, valence 3–9), `disk` ([`disk`], rings on circles, valence 6).

use super::solver::{Discretization, CG_TOLERANCE};
use super::{cantilever_strip, nearest_vertex, simply_supported_plate, StaticResult};
use crate::geometry::EstimatorOptions;
use crate::material::CosseratMaterial;
use crate::math::{Point3, Real, Vec2, Vec3};
use crate::mesh::build::{disk, irregular_square, paper_grid, GeneratedMesh};

/// How a row's error is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// (measured − reference) / reference.
    Relative,
    /// measured − reference (the reference is 0).
    Absolute,
}

impl ErrorKind {
    /// `"relative"` or `"absolute"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Relative => "relative",
            Self::Absolute => "absolute",
        }
    }
}

/// The pass rule of a case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gate {
    /// |error| ≤ tolerance at every row.
    EveryRow(Real),
    /// |error| ≤ tolerance at the finest resolution of each mesh kind.
    FinestBelow(Real),
    /// |error| falls strictly from each resolution to the next, per mesh kind.
    Decreasing,
    /// The observed order against the previous resolution is at least p, per mesh kind.
    OrderAtLeast(Real),
}

impl Gate {
    /// The rule in words.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Self::EveryRow(t) => format!("|error| <= {t:e} at every row"),
            Self::FinestBelow(t) => format!("|error| <= {t:e} at the finest n of each mesh"),
            Self::Decreasing => "|error| decreasing under refinement on each mesh".to_string(),
            Self::OrderAtLeast(p) => format!("observed order >= {p} on each mesh"),
        }
    }

    /// The tolerance, where the rule has one.
    #[must_use]
    pub fn tolerance(&self) -> Option<Real> {
        match self {
            Self::EveryRow(t) | Self::FinestBelow(t) | Self::OrderAtLeast(t) => Some(*t),
            Self::Decreasing => None,
        }
    }

    /// A short name: `every_row`, `finest_below` or `decreasing`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::EveryRow(_) => "every_row",
            Self::FinestBelow(_) => "finest_below",
            Self::Decreasing => "decreasing",
            Self::OrderAtLeast(_) => "order_at_least",
        }
    }
}

/// One resolution of one mesh kind.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Mesh kind: `grid`, `irregular` or `disk`.
    pub mesh: &'static str,
    /// Resolution (segments per side, or rings of the disk).
    pub n: usize,
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Reference value (the case's quantity, in its units).
    pub reference: Real,
    /// Measured value.
    pub measured: Real,
    /// Signed error, relative or absolute ([`Case::error_kind`]).
    pub error: Real,
    /// Observed order p = ln(|e_prev|/|e|) / ln(n/n_prev) against the previous row of the same
    /// mesh (log₂(e_n/e_2n) for a doubling); `None` for the first row or a zero error.
    pub order: Option<Real>,
    /// Final relative residual of the static solve, for static cases.
    pub residual: Option<Real>,
    /// Conjugate-gradient iterations of the static solve, for static cases.
    pub iterations: Option<usize>,
    /// The gate's verdict on this row; `None` where the gate does not judge it.
    pub pass: Option<bool>,
}

/// A verification case: its rows and its gate.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Identifier (the guide's §3 number where it has one, e.g. `A1`, `A13-xx`).
    pub id: &'static str,
    /// What is checked.
    pub title: &'static str,
    /// The measured quantity and its units.
    pub quantity: &'static str,
    /// Setup notes (clamps, normalisations, references).
    pub note: &'static str,
    /// How the error is measured.
    pub error_kind: ErrorKind,
    /// The pass rule.
    pub gate: Gate,
    /// The rows, grouped by mesh kind, coarse to fine.
    pub rows: Vec<Row>,
    /// Whether every judged row passes.
    pub pass: bool,
    /// Wall time of the case (s), set by [`run_all_with`] (0 when the case ran alone).
    pub wall_s: Real,
}

/// A measurement before the case's bookkeeping: mesh, n, vertices, reference, measured,
/// optional (residual, iterations).
struct Sample {
    mesh: &'static str,
    n: usize,
    vertices: usize,
    reference: Real,
    measured: Real,
    solve: Option<(Real, usize)>,
}

impl Sample {
    fn from_static(mesh: &'static str, n: usize, r: &StaticResult) -> Self {
        Self {
            mesh,
            n,
            vertices: r.vertices,
            reference: r.reference,
            measured: r.deflection,
            solve: Some((r.residual, r.iterations)),
        }
    }
}

/// Observed order between errors `e0` at resolution `n0` and `e1` at `n1`:
/// p = ln(|e0|/|e1|) / ln(n1/n0) (dimensionless); `None` when an error is 0 or not finite.
#[must_use]
pub fn observed_order(e0: Real, n0: usize, e1: Real, n1: usize) -> Option<Real> {
    let p = (e0.abs() / e1.abs()).ln() / (n1 as Real / n0 as Real).ln();
    p.is_finite().then_some(p)
}

/// Builds a case from its samples: errors, orders and the gate's verdicts.
fn finish(
    head: (&'static str, &'static str, &'static str, &'static str),
    error_kind: ErrorKind,
    gate: Gate,
    samples: Vec<Sample>,
) -> Case {
    let (id, title, quantity, note) = head;
    let mut rows: Vec<Row> = Vec::with_capacity(samples.len());
    for s in samples {
        let error = match error_kind {
            ErrorKind::Relative => s.measured / s.reference - 1.0,
            ErrorKind::Absolute => s.measured - s.reference,
        };
        let prev = rows.last().filter(|r| r.mesh == s.mesh);
        let order = prev.and_then(|p| observed_order(p.error, p.n, error, s.n));
        let pass = match gate {
            Gate::EveryRow(t) => Some(error.abs() <= t),
            Gate::FinestBelow(_) => None,
            Gate::Decreasing => {
                Some(error.is_finite() && prev.is_none_or(|p| error.abs() < p.error.abs()))
            }
            Gate::OrderAtLeast(p) => order.map(|o| o >= p),
        };
        rows.push(Row {
            mesh: s.mesh,
            n: s.n,
            vertices: s.vertices,
            reference: s.reference,
            measured: s.measured,
            error,
            order,
            residual: s.solve.map(|x| x.0),
            iterations: s.solve.map(|x| x.1),
            pass,
        });
    }
    if let Gate::FinestBelow(t) = gate {
        for i in 0..rows.len() {
            let last = rows.get(i + 1).is_none_or(|next| next.mesh != rows[i].mesh);
            if last {
                rows[i].pass = Some(rows[i].error.abs() <= t);
            }
        }
    }
    // A static solve that stopped above its tolerance fails its row.
    for r in &mut rows {
        if r.residual.is_some_and(|res| !(res <= 10.0 * CG_TOLERANCE)) {
            r.pass = Some(false);
        }
    }
    let pass = rows.iter().all(|r| r.pass != Some(false)) && !rows.is_empty();
    Case {
        id,
        title,
        quantity,
        note,
        error_kind,
        gate,
        rows,
        pass,
        wall_s: 0.0,
    }
}

/// The resolutions of a full or a quick (CI-sized) run of every case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Levels {
    /// Patch tests (A13).
    pub patch: Vec<usize>,
    /// Rest, rigid-motion and membrane patches (A10, A11).
    pub membrane: Vec<usize>,
    /// Plates, membranes and cantilevers (static solves).
    pub plates: Vec<usize>,
    /// The simply supported square A1 (the finest level is its gate's).
    pub a1: Vec<usize>,
    /// The plate's fundamental frequency (six static solves per level).
    pub vibration: Vec<usize>,
}

impl Levels {
    /// The full run: patch tests at 16, 32, 64; plates at 8–64; A1 at 8–128.
    #[must_use]
    pub fn full() -> Self {
        Self {
            patch: vec![16, 32, 64],
            membrane: vec![8, 16, 32],
            plates: vec![8, 16, 32, 64],
            a1: vec![8, 16, 32, 64, 128],
            vibration: vec![8, 16, 32, 64],
        }
    }

    /// The quick run (a few seconds in release): patch tests at 16, A1 at 16, 32 (its gate is at
    /// the finest level), everything else at 8, 16.
    #[must_use]
    pub fn quick() -> Self {
        Self {
            patch: vec![16],
            membrane: vec![8, 16],
            plates: vec![8, 16],
            a1: vec![16, 32],
            vibration: vec![16, 32],
        }
    }
}

/// Every case at the given levels, in the order `cosserat verify` prints them.
#[must_use]
pub fn run_all(levels: &Levels) -> Vec<Case> {
    run_all_with(levels, |_| {})
}

/// [`run_all`], calling `on_case` with each case as soon as it is done (for progressive output).
pub fn run_all_with(levels: &Levels, mut on_case: impl FnMut(&Case)) -> Vec<Case> {
    let fields = [PatchField::Xx, PatchField::Iso, PatchField::Xy];
    let mut runs: Vec<Box<dyn Fn() -> Case + '_>> = Vec::new();
    for coupling in [false, true] {
        for f in fields {
            runs.push(Box::new(move || bending_patch(f, coupling, &levels.patch)));
        }
    }
    runs.push(Box::new(|| rest_patch(&levels.membrane)));
    runs.push(Box::new(|| rigid_patch(&levels.membrane)));
    runs.push(Box::new(|| membrane_patch(&levels.membrane)));
    runs.push(Box::new(|| ss_square_uniform(&levels.a1)));
    runs.push(Box::new(|| ss_square_point(&levels.plates)));
    runs.push(Box::new(|| ss_square_frequency(&levels.vibration)));
    runs.push(Box::new(|| ss_disk_uniform(&levels.plates)));
    runs.push(Box::new(|| clamped_square_uniform(&levels.plates)));
    runs.push(Box::new(|| clamped_disk_uniform(&levels.plates)));
    runs.push(Box::new(|| clamped_square_feature(&levels.plates)));
    runs.push(Box::new(|| clamped_disk_feature(&levels.plates)));
    runs.push(Box::new(|| cantilever(true, &levels.plates)));
    runs.push(Box::new(|| cantilever(false, &levels.plates)));
    runs.push(Box::new(|| cylindrical_bend(&levels.plates)));
    runs.push(Box::new(|| pretensioned_membrane(&levels.plates)));
    runs.iter()
        .map(|run| {
            let start = web_time::Instant::now();
            let mut c = run();
            c.wall_s = start.elapsed().as_secs_f64();
            on_case(&c);
            c
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Meshes
// ---------------------------------------------------------------------------------------------

/// A flat mesh kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Grid,
    Irregular,
    Disk,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Irregular => "irregular",
            Self::Disk => "disk",
        }
    }

    /// The unit square [0, 1]² (grid, irregular) with n segments, or the unit disk with n rings.
    fn unit(self, n: usize) -> GeneratedMesh {
        match self {
            Self::Disk => disk(n, 1.0),
            _ => self.square(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0)),
        }
    }

    /// The square [lo, hi] with n segments (the disk kind is not a square).
    fn square(self, n: usize, lo: Vec2, hi: Vec2) -> GeneratedMesh {
        match self {
            Self::Irregular => irregular_square(n, lo, hi, 11),
            _ => paper_grid(n, lo, hi),
        }
    }
}

/// The midpoint of the bounding box of `positions` (m).
fn centre(positions: &[Point3]) -> Point3 {
    let mut lo = Vec3::repeat(Real::INFINITY);
    let mut hi = Vec3::repeat(Real::NEG_INFINITY);
    for p in positions {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    Point3::from((lo + hi) / 2.0)
}

// ---------------------------------------------------------------------------------------------
// A13: bending patch tests
// ---------------------------------------------------------------------------------------------

/// An exact quadratic deflection of the bending patch test (κ in 1/m).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchField {
    /// w = ½κx'² (cylindrical).
    Xx,
    /// w = ½κ(x'² + y'²) (spherical).
    Iso,
    /// w = κx'y' (twist).
    Xy,
}

impl PatchField {
    /// w (m) at frame coordinates (x', y') (m) for curvature κ (1/m).
    fn w(self, kappa: Real, x: Real, y: Real) -> Real {
        match self {
            Self::Xx => 0.5 * kappa * x * x,
            Self::Iso => 0.5 * kappa * (x * x + y * y),
            Self::Xy => kappa * x * y,
        }
    }
}

/// The curvature of the patch fields, κ = 1e-6 1/m (linear regime: strains O(κ²)).
pub const PATCH_KAPPA: Real = 1e-6;

/// The in-plane angles of the patch fields' frames (rad): the mesh axes and 30°.
const PATCH_ANGLES: [Real; 2] = [0.0, std::f64::consts::PI / 6.0];

/// A13 bending patch test: the exact quadratic `field` (κ = [`PATCH_KAPPA`]) about the mesh
/// centre, in the mesh axes and rotated by 30°, on a flat mesh with chart (u, v). Measured: max
/// |F_i| / (D κ) over the vertices ≥ 3 rings from the boundary
/// ([`crate::mesh::MeshTopology::boundary_distance`]) and over both frames (1/m: F nodal forces
/// in N, D = 3ξ; the normalisation). Uniform curvature has div div M = 0, so the
/// reference is 0.
///
/// F is the **linear** response, the odd part ½(F(w) − F(−w)) of the forces at the fields ±w:
/// it removes the O(κ²) remainder of the geometrically nonlinear model (an in-plane force of
/// order D κ² from the rotation of the normal, a few 1e-2 D κ² on irregular meshes, which is a
/// consistent O(h) quadrature error of that term, not an inconsistency) and leaves the linear
/// operator applied to the field up to O(κ³).
///
/// * `coupling = false`: ζ = 1e-6 N/m (membrane off), ξ = 1 N·m, φ = 0.
/// * `coupling = true`: ζ = 1 N/m, ξ = 1 N·m, φ = 0.5 N (stretch–bend coupling on: the uniform
///   curvature gives the uniform in-plane stress N′ = φ C(κ), whose divergence is zero too).
///
/// Gate ≤ 1e-8 on every row. Meshes: grid, irregular, disk.
#[must_use]
pub fn bending_patch(field: PatchField, coupling: bool, levels: &[usize]) -> Case {
    let material = if coupling {
        CosseratMaterial::try_new(1.0, 1.0, 0.5)
    } else {
        CosseratMaterial::try_new(1e-6, 1.0, 0.0)
    }
    .expect("valid material");
    let d = material.bending_stiffness();
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular, Kind::Disk] {
        for &n in levels {
            let mesh = kind.unit(n);
            let mut disc = Discretization::new(&mesh, EstimatorOptions::default());
            let dist = disc.topo.boundary_distance();
            let c = centre(&mesh.positions);
            let mut worst: Real = 0.0;
            for theta in PATCH_ANGLES {
                let (s, co) = theta.sin_cos();
                let at = |sign: Real| -> Vec<Point3> {
                    mesh.positions
                        .iter()
                        .map(|p| {
                            let (dx, dy) = (p.x - c.x, p.y - c.y);
                            let (u, v) = (co * dx + s * dy, -s * dx + co * dy);
                            Point3::new(p.x, p.y, sign * field.w(PATCH_KAPPA, u, v))
                        })
                        .collect()
                };
                let fp = disc.forces_at(&material, &at(1.0)).0.to_vec();
                let fm = disc.forces_at(&material, &at(-1.0)).0;
                for ((a, b), &di) in fp.iter().zip(fm.iter()).zip(&dist) {
                    if di >= 3 {
                        worst = worst.max(0.5 * (a - b).norm() / (d * PATCH_KAPPA));
                    }
                }
            }
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: mesh.positions.len(),
                reference: 0.0,
                measured: worst,
                solve: None,
            });
        }
    }
    let quantity = "max |F|/(Dκ), linear part, at vertices ≥ 3 rings from the boundary (1/m)";
    let bend = "κ = 1e-6, ζ = 1e-6, ξ = 1, φ = 0, chart (u,v); all vertices on the field";
    let couple = "κ = 1e-6, ζ = 1, ξ = 1, φ = 0.5 (coupling on), chart (u,v)";
    let head = match (field, coupling) {
        (PatchField::Xx, false) => ("A13-xx", "bending patch test, w = ½κx² (0° and 30°)", bend),
        (PatchField::Iso, false) => ("A13-iso", "bending patch test, w = ½κ(x²+y²)", bend),
        (PatchField::Xy, false) => ("A13-xy", "bending patch test, w = κxy (0° and 30°)", bend),
        (PatchField::Xx, true) => (
            "A13φ-xx",
            "coupling patch test, w = ½κx² (0° and 30°)",
            couple,
        ),
        (PatchField::Iso, true) => ("A13φ-iso", "coupling patch test, w = ½κ(x²+y²)", couple),
        (PatchField::Xy, true) => (
            "A13φ-xy",
            "coupling patch test, w = κxy (0° and 30°)",
            couple,
        ),
    };
    finish(
        (head.0, head.1, quantity, head.2),
        ErrorKind::Absolute,
        Gate::EveryRow(1e-8),
        samples,
    )
}

// ---------------------------------------------------------------------------------------------
// A10, A11: rest, rigid motion, constant strain
// ---------------------------------------------------------------------------------------------

/// The material of A10 and A11: ζ = 1 N/m, ξ = 0.01 N·m, φ = 0.
fn membrane_material() -> CosseratMaterial {
    CosseratMaterial::try_new(1.0, 0.01, 0.0).expect("valid material")
}

/// Max |F_i| / (ζ h) (dimensionless, h = 1/n m) over the vertices with `read(i)`, at the
/// positions `map(X_i)`, for the grid and irregular unit squares.
fn force_patch(
    levels: &[usize],
    map: impl Fn(Point3, Point3) -> Point3,
    min_distance: u32,
    strain: Real,
) -> Vec<Sample> {
    let material = membrane_material();
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let mesh = kind.unit(n);
            let mut disc = Discretization::new(&mesh, EstimatorOptions::default());
            let dist = disc.topo.boundary_distance();
            let c = centre(&mesh.positions);
            let x: Vec<Point3> = mesh.positions.iter().map(|&p| map(p, c)).collect();
            let (f, _) = disc.forces_at(&material, &x);
            let scale = material.stretch * strain / n as Real;
            let worst = f
                .iter()
                .zip(&dist)
                .filter(|(_, &d)| d >= min_distance)
                .map(|(fi, _)| fi.norm() / scale)
                .fold(0.0, Real::max);
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: mesh.positions.len(),
                reference: 0.0,
                measured: worst,
                solve: None,
            });
        }
    }
    samples
}

/// A10 rest patch: the flat rest state of the grid and irregular unit squares (ζ = 1, ξ = 0.01,
/// φ = 0). Measured: max |F_i| / (ζ h) over all vertices (dimensionless, h = 1/n). Gate ≤ 1e-12
/// (verification guide §7).
#[must_use]
pub fn rest_patch(levels: &[usize]) -> Case {
    let samples = force_patch(levels, |p, _| p, 0, 1.0);
    finish(
        (
            "A10-rest",
            "zero force at rest",
            "max |F|/(ζh) over all vertices",
            "flat rest state; ζ = 1, ξ = 0.01, φ = 0; h = 1/n",
        ),
        ErrorKind::Absolute,
        Gate::EveryRow(1e-12),
        samples,
    )
}

/// A10 rigid-motion patch: the rest state rotated by 0.7 rad about (1, 2, 3)/√14 and moved by
/// (0.3, −0.2, 0.5) m. Measured: max |F_i| / (ζ h) over all vertices. Gate ≤ 1e-10.
#[must_use]
pub fn rigid_patch(levels: &[usize]) -> Case {
    let rot = nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vec3::new(1.0, 2.0, 3.0)),
        0.7,
    );
    let t = Vec3::new(0.3, -0.2, 0.5);
    let samples = force_patch(levels, |p, _| rot * p + t, 0, 1.0);
    finish(
        (
            "A10-rigid",
            "zero force after a rigid motion",
            "max |F|/(ζh) over all vertices",
            "rotation 0.7 rad about (1,2,3), translation (0.3,-0.2,0.5); h = 1/n",
        ),
        ErrorKind::Absolute,
        Gate::EveryRow(1e-10),
        samples,
    )
}

/// The strain of the A11 patch, x = (1 + e) X about the centre.
const PATCH_STRAIN: Real = 1e-3;

/// A11 constant-strain membrane patch: x = (1 + e)(X − c) + c with e = 1e-3 on every vertex
/// (boundary fixed there). A uniform N^αβ has zero divergence, so every interior force
/// vanishes. Measured: max |F_i| / (ζ e h) over vertices off the boundary (dimensionless).
/// Gate ≤ 1e-10.
#[must_use]
pub fn membrane_patch(levels: &[usize]) -> Case {
    let s = 1.0 + PATCH_STRAIN;
    let samples = force_patch(levels, |p, c| c + (p - c) * s, 1, PATCH_STRAIN);
    finish(
        (
            "A11",
            "constant-strain membrane patch",
            "max |F|/(ζeh) at interior vertices",
            "x = (1+e)X, e = 1e-3, boundary on the field; h = 1/n",
        ),
        ErrorKind::Absolute,
        Gate::EveryRow(1e-10),
        samples,
    )
}

// ---------------------------------------------------------------------------------------------
// Plates (static solves)
// ---------------------------------------------------------------------------------------------

/// The plate material: ζ = 1 N/m, ξ = 1 N·m (D = 3 N·m), φ = 0 (as the A1 benchmark).
fn plate_material() -> CosseratMaterial {
    CosseratMaterial::try_new(1.0, 1.0, 0.0).expect("valid material")
}

/// The load of a static plate case.
#[derive(Debug, Clone, Copy)]
enum Load {
    /// Uniform q (N/m²), lumped as q A_i on the free vertices.
    Uniform(Real),
    /// A nodal force P (N) at the probe vertex.
    Point(Real),
}

/// Solves the linear plate problem on `mesh` with the vertices at boundary distance
/// `< fixed_rings` fixed (and clamped, holding the rest slope on their boundary edges, when
/// `clamp`), under `load`, and reads the deflection (m) at the vertex nearest `probe`:
/// (vertices, deflection, residual, iterations, probe vertex position).
fn plate_solve(
    mesh: &GeneratedMesh,
    fixed_rings: u32,
    clamp: bool,
    load: Load,
    probe: Point3,
) -> (usize, Real, Real, usize, Point3) {
    let material = plate_material();
    let n = mesh.positions.len();
    let topo = crate::mesh::MeshTopology::from_faces(n, &mesh.faces).expect("generated mesh");
    let free: Vec<bool> = topo
        .boundary_distance()
        .iter()
        .map(|&d| d >= fixed_rings)
        .collect();
    let clamped: Vec<bool> = if clamp {
        free.iter().map(|f| !f).collect()
    } else {
        Vec::new()
    };
    let mut disc = Discretization::with_clamp(mesh, EstimatorOptions::default(), &clamped);
    let c = nearest_vertex(&mesh.positions, probe);
    let b: Vec<Real> = match load {
        Load::Uniform(q) => disc.reference.rest_areas.iter().map(|a| q * a).collect(),
        Load::Point(p) => (0..n).map(|i| if i == c { p } else { 0.0 }).collect(),
    };
    let s = disc.solve_z(&material, &mesh.positions, &free, &b);
    (n, s.w[c], s.residual, s.iterations, mesh.positions[c])
}

/// A1: the simply supported unit square under uniform load q = 1 N/m² (boundary ring fixed),
/// centre deflection against the Navier series (0.0040624 q a⁴/D at the centre; at the probe
/// vertex on the irregular mesh), grid and irregular ([`simply_supported_plate`]). Gate
/// ≤ 0.5 % at the finest n (n = 64 or 128 in the full run).
#[must_use]
pub fn ss_square_uniform(levels: &[usize]) -> Case {
    let mut samples = Vec::new();
    for (kind, irregular) in [(Kind::Grid, false), (Kind::Irregular, true)] {
        for &n in levels {
            let r = simply_supported_plate(n, irregular);
            samples.push(Sample::from_static(kind.name(), n, &r));
        }
    }
    finish(
        (
            "A1",
            "SS square plate, uniform load",
            "centre deflection w0 (m), q = 1, D = 3, a = 1",
            "boundary ring fixed; reference Navier series (w0 = 0.0040624 q a^4/D)",
        ),
        ErrorKind::Relative,
        Gate::FinestBelow(0.005),
        samples,
    )
}

/// A2: the simply supported unit square under a central point load P = 1 N (a nodal force at
/// the vertex nearest the centre), deflection there against w₀ = 0.01160 P a²/D (Timoshenko &
/// Woinowsky-Krieger, Table 23). Gate: error decreasing.
#[must_use]
pub fn ss_square_point(levels: &[usize]) -> Case {
    let d = plate_material().bending_stiffness();
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let n = n + n % 2;
            let mesh = kind.unit(n);
            let (v, w, res, it, _) = plate_solve(
                &mesh,
                1,
                false,
                Load::Point(1.0),
                Point3::new(0.5, 0.5, 0.0),
            );
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: v,
                reference: 0.01160 / d,
                measured: w,
                solve: Some((res, it)),
            });
        }
    }
    finish(
        (
            "A2",
            "SS square plate, central point load",
            "deflection under the load (m), P = 1, D = 3, a = 1",
            "boundary ring fixed; reference w0 = 0.01160 P a^2/D",
        ),
        ErrorKind::Relative,
        Gate::Decreasing,
        samples,
    )
}

/// The simply supported disk of radius a = 1 m under uniform q = 1 N/m² (boundary ring fixed),
/// centre deflection against w₀ = (5 + ν)/(1 + ν) · q a⁴/(64 D) with the model's ν = 1/3
/// (Timoshenko & Woinowsky-Krieger §15). Gate: error decreasing.
#[must_use]
pub fn ss_disk_uniform(levels: &[usize]) -> Case {
    let m = plate_material();
    let nu = m.poisson();
    let reference = (5.0 + nu) / (1.0 + nu) / (64.0 * m.bending_stiffness());
    let mut samples = Vec::new();
    for &n in levels {
        let mesh = Kind::Disk.unit(n);
        let (v, w, res, it, _) = plate_solve(&mesh, 1, false, Load::Uniform(1.0), Point3::origin());
        samples.push(Sample {
            mesh: "disk",
            n,
            vertices: v,
            reference,
            measured: w,
            solve: Some((res, it)),
        });
    }
    finish(
        (
            "SSdisk",
            "SS disk, uniform load",
            "centre deflection (m), q = 1, D = 3, a = 1",
            "boundary ring fixed; reference (5+nu)/(1+nu) q a^4/(64D), nu = 1/3",
        ),
        ErrorKind::Relative,
        Gate::Decreasing,
        samples,
    )
}

/// Centre deflection coefficient of the clamped square plate under uniform load,
/// w₀ = α q a⁴/D (Timoshenko & Woinowsky-Krieger, Table 35).
const CLAMPED_SQUARE_ALPHA: Real = 0.001_265_32;

/// The clamped unit square under uniform q = 1 N/m², clamped by the ghost-ring trick: the mesh
/// spans [−h, 1 + h]² with n + 2 segments and its outer two rings (x = −h, 0 and 1, 1 + h) are
/// fixed. Centre deflection against w₀ = 0.00126532 q a⁴/D (Timoshenko & Woinowsky-Krieger,
/// Table 35). Gate: error decreasing.
#[must_use]
pub fn clamped_square_uniform(levels: &[usize]) -> Case {
    let d = plate_material().bending_stiffness();
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let h = 1.0 / n as Real;
            let mesh = kind.square(n + 2, Vec2::new(-h, -h), Vec2::new(1.0 + h, 1.0 + h));
            let (v, w, res, it, _) = plate_solve(
                &mesh,
                2,
                false,
                Load::Uniform(1.0),
                Point3::new(0.5, 0.5, 0.0),
            );
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: v,
                reference: CLAMPED_SQUARE_ALPHA / d,
                measured: w,
                solve: Some((res, it)),
            });
        }
    }
    finish(
        (
            "CLsquare",
            "clamped square plate, uniform load",
            "centre deflection (m), q = 1, D = 3, a = 1",
            "ghost-ring clamp: mesh over [-h,1+h]^2, outer two rings fixed; ref 0.00126532 q a^4/D",
        ),
        ErrorKind::Relative,
        Gate::Decreasing,
        samples,
    )
}

/// Plate vibration: the fundamental angular frequency of the simply supported unit square
/// (boundary ring fixed, μ = 1 kg/m², lumped masses μ A_i) against ω₁ = 2π² √(D/(μ a⁴))
/// (Leissa; D = 3ξ, ξ = 1: 34.19 rad/s), grid and irregular. ω₁² is the smallest eigenvalue of
/// M⁻¹K, found by six steps of inverse iteration x ← K⁻¹ M x (each a static solve; the next
/// symmetric mode is 6.25× higher, so six steps leave ≈ 2e-5 of it in x and ≈ 1e-9 in λ) with the Rayleigh quotient
/// yᵀ M x / yᵀ M y. Gate: ≤ 0.5 % at the finest n.
#[must_use]
pub fn ss_square_frequency(levels: &[usize]) -> Case {
    let material = plate_material();
    let d = material.bending_stiffness();
    let reference = 2.0 * std::f64::consts::PI.powi(2) * d.sqrt();
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let mesh = kind.unit(n);
            let mut disc = Discretization::new(&mesh, EstimatorOptions::default());
            let free: Vec<bool> = disc
                .topo
                .boundary_distance()
                .iter()
                .map(|&d| d > 0)
                .collect();
            let m: Vec<Real> = disc.reference.rest_areas.to_vec();
            let mut x: Vec<Real> = free.iter().map(|&f| if f { 1.0 } else { 0.0 }).collect();
            let (mut lambda, mut last) = (0.0, (0.0, 0));
            for _ in 0..6 {
                let b: Vec<Real> = x.iter().zip(&m).map(|(x, m)| x * m).collect();
                let s = disc.solve_z(&material, &mesh.positions, &free, &b);
                let ymx: Real = s.w.iter().zip(&b).map(|(y, b)| y * b).sum();
                let ymy: Real = s.w.iter().zip(&m).map(|(y, m)| y * y * m).sum();
                lambda = ymx / ymy;
                let norm = ymy.sqrt();
                x = s.w.iter().map(|y| y / norm).collect();
                last = (s.residual, s.iterations);
            }
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: mesh.positions.len(),
                reference,
                measured: lambda.sqrt(),
                solve: Some(last),
            });
        }
    }
    finish(
        (
            "VIBss",
            "SS square plate, fundamental frequency",
            "omega_1 (rad/s), D = 3, mu = 1, a = 1",
            "boundary ring fixed, lumped masses; inverse iteration; ref 2 pi^2 sqrt(D/(mu a^4))",
        ),
        ErrorKind::Relative,
        Gate::FinestBelow(5e-3),
        samples,
    )
}

/// The clamped square plate through the clamp feature ([`crate::sim::PinGroup::clamp`]): the
/// unit square with its boundary ring fixed and clamped (the boundary pieces of the dual cells
/// hold the rest slope), uniform q = 1 N/m², centre deflection against Timoshenko's
/// 0.00126532 q a⁴/D. Gate: observed order ≥ 1.
#[must_use]
pub fn clamped_square_feature(levels: &[usize]) -> Case {
    let d = plate_material().bending_stiffness();
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let mesh = kind.unit(n);
            let (v, w, res, it, _) = plate_solve(
                &mesh,
                1,
                true,
                Load::Uniform(1.0),
                Point3::new(0.5, 0.5, 0.0),
            );
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: v,
                reference: CLAMPED_SQUARE_ALPHA / d,
                measured: w,
                solve: Some((res, it)),
            });
        }
    }
    finish(
        (
            "CLsquare-c",
            "clamped square plate (clamp = true), uniform load",
            "centre deflection (m), q = 1, D = 3, a = 1",
            "boundary ring fixed and clamped (rest slope held); ref 0.00126532 q a^4/D",
        ),
        ErrorKind::Relative,
        Gate::OrderAtLeast(1.0),
        samples,
    )
}

/// The clamped disk through the clamp feature: the unit disk with its boundary ring fixed and
/// clamped, uniform q = 1 N/m², centre deflection against q a⁴/(64 D). Gate: order ≥ 1.
#[must_use]
pub fn clamped_disk_feature(levels: &[usize]) -> Case {
    let d = plate_material().bending_stiffness();
    let mut samples = Vec::new();
    for &n in levels {
        let mesh = disk(n, 1.0);
        let (v, w, res, it, _) = plate_solve(&mesh, 1, true, Load::Uniform(1.0), Point3::origin());
        samples.push(Sample {
            mesh: "disk",
            n,
            vertices: v,
            reference: 1.0 / (64.0 * d),
            measured: w,
            solve: Some((res, it)),
        });
    }
    finish(
        (
            "CLdisk-c",
            "clamped disk (clamp = true), uniform load",
            "centre deflection (m), q = 1, D = 3, a = 1",
            "boundary ring fixed and clamped (rest slope held); ref q a^4/(64D)",
        ),
        ErrorKind::Relative,
        Gate::OrderAtLeast(1.0),
        samples,
    )
}

/// The clamped disk of radius a = 1 m under uniform q = 1 N/m², clamped by the ghost-ring trick:
/// a disk of radius a + h with n + 1 rings (spacing h = 1/n), its outer two rings fixed. Centre
/// deflection against w₀ = q a⁴/(64 D). Gate: error decreasing.
#[must_use]
pub fn clamped_disk_uniform(levels: &[usize]) -> Case {
    let d = plate_material().bending_stiffness();
    let mut samples = Vec::new();
    for &n in levels {
        let mesh = disk(n + 1, 1.0 + 1.0 / n as Real);
        let (v, w, res, it, _) = plate_solve(&mesh, 2, false, Load::Uniform(1.0), Point3::origin());
        samples.push(Sample {
            mesh: "disk",
            n,
            vertices: v,
            reference: 1.0 / (64.0 * d),
            measured: w,
            solve: Some((res, it)),
        });
    }
    finish(
        (
            "CLdisk",
            "clamped disk, uniform load",
            "centre deflection (m), q = 1, D = 3, a = 1",
            "ghost-ring clamp: disk of radius a+h, outer two rings fixed; ref q a^4/(64D)",
        ),
        ErrorKind::Relative,
        Gate::Decreasing,
        samples,
    )
}

/// The cantilever strip of span L = 1 m under its own weight ([`cantilever_strip`]), tip
/// deflection at mid-width: `wide` (width 4L) against the cylindrical-bending value q L⁴/(8D),
/// narrow (width L/4) against the beam value 9/8 of it (ν = 1/3). Grid. Gate: error decreasing
/// (wide); |error| ≤ 5 % at the finest n (narrow, whose reference is approximate).
#[must_use]
pub fn cantilever(wide: bool, levels: &[usize]) -> Case {
    let (width, factor) = if wide { (4.0, 1.0) } else { (0.25, 9.0 / 8.0) };
    let mut samples = Vec::new();
    for &n in levels {
        let r = cantilever_strip(n, width, false);
        let mut s = Sample::from_static("grid", n, &r);
        s.reference *= factor;
        samples.push(s);
    }
    let head = if wide {
        (
            "CANTwide",
            "cantilever strip, width 4L, own weight",
            "tip deflection at mid-width (m), q = 1, D = 3, L = 1",
            "root row and ghost row x = -h fixed; ref cylindrical bending q L^4/(8D)",
        )
    } else {
        (
            "CANTnarrow",
            "cantilever strip, width L/4, own weight",
            "tip deflection at mid-width (m), q = 1, D = 3, L = 1",
            "root row and ghost row x = -h fixed; ref beam q L^4/(8D(1-nu^2)) = 9/8 q L^4/(8D)",
        )
    };
    // The beam value holds as width/L → 0; at width L/4 it is itself uncertain at the percent
    // level (the full run crosses it between n = 32 and 64), so the narrow strip is gated by a
    // band at the finest n, not by a monotone error.
    let gate = if wide {
        Gate::Decreasing
    } else {
        Gate::FinestBelow(0.05)
    };
    finish(head, ErrorKind::Relative, gate, samples)
}

/// The cylindrical (isometric) bend: the flat unit square rolled onto a cylinder of radius
/// R = 0.8 m about the y axis, r = (R sin(x/R), y, R(1 − cos(x/R))), with ζ = 2 N/m,
/// ξ = 0.01 N·m. Measured: the bending energy E_bend (J) against ½ D / R² × area (area 1 m²;
/// κ = 1/R, W = ½ D κ² for a uniaxial bend at ν = 1/3's D, docs/method.md §1). Gate: error
/// decreasing.
#[must_use]
pub fn cylindrical_bend(levels: &[usize]) -> Case {
    let m = CosseratMaterial::try_new(2.0, 0.01, 0.0).expect("valid material");
    let r = 0.8;
    let reference = 0.5 * m.bending_stiffness() / (r * r);
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let mesh = kind.unit(n);
            let mut disc = Discretization::new(&mesh, EstimatorOptions::default());
            let x: Vec<Point3> = mesh
                .positions
                .iter()
                .map(|p| Point3::new(r * (p.x / r).sin(), p.y, r * (1.0 - (p.x / r).cos())))
                .collect();
            let (_, e) = disc.forces_at(&m, &x);
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: mesh.positions.len(),
                reference,
                measured: e.bend,
                solve: None,
            });
        }
    }
    finish(
        (
            "CYLbend",
            "isometric cylindrical bend energy",
            "bending energy (J), R = 0.8, D = 0.03, area 1",
            "unit square rolled onto a cylinder; ref 1/2 D/R^2 x area",
        ),
        ErrorKind::Relative,
        Gate::Decreasing,
        samples,
    )
}

/// Series solution of T∇²w = −q on the square [0, a]² with w = 0 on its edges, at (x, y), for
/// q = T = a = 1 (dimensionless; w = value × q a²/T):
/// w = (16/π⁴) Σ_{m,n odd} sin(mπx) sin(nπy) / (m n (m² + n²)); 0.0736714 at the centre.
#[must_use]
pub fn membrane_square_deflection(x: Real, y: Real) -> Real {
    let pi = std::f64::consts::PI;
    let mut s = 0.0;
    for m in (1..800).step_by(2) {
        for k in (1..800).step_by(2) {
            let (m, k) = (m as Real, k as Real);
            s += (m * pi * x).sin() * (k * pi * y).sin() / (m * k * (m * m + k * k));
        }
    }
    16.0 / pi.powi(4) * s
}

/// The equibiaxial stretch of the A6 membrane, x = s X.
const MEMBRANE_STRETCH: Real = 1.01;

/// A6: the pre-tensioned square membrane. The unit square (ζ = 1 N/m, ξ = 1e-8 N·m, so that
/// D π²/(a² T) ≈ 7e-6) is stretched to x = s X, s = 1.01 (current side a = s), boundary fixed,
/// and loaded by q = 1 N/m² per current area (nodal q s² A_i); the linear static solve gives the
/// centre deflection, against w₀ = 0.0736714 q a²/T (series at the probe vertex). T is measured,
/// not assumed: the total x force on the right edge's vertices in the stretched flat state is
/// −T a for a uniform tension (N/m per current length). Gate ≤ 2 % at the finest n.
#[must_use]
pub fn pretensioned_membrane(levels: &[usize]) -> Case {
    let material = CosseratMaterial::try_new(1.0, 1e-8, 0.0).expect("valid material");
    let s = MEMBRANE_STRETCH;
    let mut samples = Vec::new();
    for kind in [Kind::Grid, Kind::Irregular] {
        for &n in levels {
            let mesh = kind.unit(n);
            let mut disc = Discretization::new(&mesh, EstimatorOptions::default());
            let base: Vec<Point3> = mesh
                .positions
                .iter()
                .map(|p| Point3::from(p.coords * s))
                .collect();
            let (f, _) = disc.forces_at(&material, &base);
            let pull: Real = mesh
                .positions
                .iter()
                .zip(f)
                .filter(|(p, _)| p.x > 1.0 - 1e-9)
                .map(|(_, fi)| fi.x)
                .sum();
            let tension = -pull / s;
            let free: Vec<bool> = disc
                .topo
                .boundary_distance()
                .iter()
                .map(|&d| d > 0)
                .collect();
            let b: Vec<Real> = disc
                .reference
                .rest_areas
                .iter()
                .map(|a| a * s * s)
                .collect();
            let sol = disc.solve_z(&material, &base, &free, &b);
            let c = nearest_vertex(&mesh.positions, Point3::new(0.5, 0.5, 0.0));
            let p = mesh.positions[c];
            samples.push(Sample {
                mesh: kind.name(),
                n,
                vertices: mesh.positions.len(),
                reference: membrane_square_deflection(p.x, p.y) * s * s / tension,
                measured: sol.w[c],
                solve: Some((sol.residual, sol.iterations)),
            });
        }
    }
    finish(
        (
            "A6",
            "pre-tensioned square membrane, uniform load",
            "centre deflection (m), q = 1 per current area, T measured",
            "x = 1.01 X, boundary fixed, xi = 1e-8; T from the edge reaction; ref 0.0736714 q a^2/T",
        ),
        ErrorKind::Relative,
        Gate::FinestBelow(0.02),
        samples,
    )
}
