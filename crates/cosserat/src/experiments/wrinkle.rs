//! Wrinkles of a thin clamped sheet, measured (issue #15): tension wrinkling (a rectangle
//! stretched between its clamped short edges, Cerda & Mahadevan 2003) and shear wrinkling (a
//! rectangle sheared between its clamped long edges, Wong & Pellegrino 2006), solved as static
//! equilibria, with the wavelength, count, amplitude, angle and up–down asymmetry of the
//! wrinkles and the scaling laws they are compared with.
//!
//! **Setup** ([`WrinkleCase`]): the flat sheet `[0, L] × [0, W]` (m) on the paper's grid or an
//! irregular mesh with edges of about `edge` (m); the paper's isotropic law (ν = 1/3) with
//! stretching ζ (N/m), bending ξ = ζ t²/12 (N·m, so that the effective thickness
//! h_eff = √(12ξ/ζ) is the given `thickness` t) and coupling φ = r √(ζξ) (N; |r| < 1 is the
//! admissible range φ² < ζξ). Both clamped edges are pinned vertex rows with the slope held
//! ([`PinGroup::clamp`]); one is moved by a translation: along x by εL ([`Loading::Stretch`],
//! edges x = 0 and x = L) or along x by γW ([`Loading::Shear`], edges y = 0 and y = W). The
//! initial guess is the affine map of the load (x = X(1 + ε) or x = X + γY) plus a seeded
//! out-of-plane perturbation z = a t ρ_i s(X) (ρ_i uniform in [−½, ½] from SplitMix64(seed),
//! a = `perturbation`, s = sin(πX/L) or sin(πY/W), zero on the clamps). The static solve
//! ([`Simulation::solve_static`]) uses the exact membrane Hessian
//! ([`StressStiffness::Full`]) with the direct solver, and is accepted only where the model is
//! positive definite: a minimum, not the unstable flat state.
//!
//! **Measures** ([`Wrinkles`]): z is sampled along a material line through the sheet's centre
//! (the line X = L/2 across the width for tension; for shear the line through the centre across
//! the crests) by linear interpolation in the rest triangles. Zero crossings whose lobes on both
//! sides reach 5 % of the line's maximum |z| give the wavelength λ = 2 (s_last − s_first)/(n − 1)
//! over the n crossings; amplitude = max |z| on the line; asymmetry = (max z + min z) /
//! (max z − min z) (0 for wrinkles symmetric up and down). The crest angle comes from the
//! structure tensor Σ ∇z ∇zᵀ of z over the central half of the sheet: the crests run across its
//! dominant eigenvector.
//!
//! **References** ([`WrinkleCase::cerda_mahadevan`]): λ_CM = (2π L t)^½ / (3(1 − ν²) ε)^¼ for
//! tension; for shear the same balance along the tension rays (45°, length ℓ = √2 W between the
//! clamps, principal strain ε₁ = γ/2), λ_s = (2π ℓ t)^½ / (3(1 − ν²) ε₁)^¼ (this module's
//! estimate, in the spirit of Wong & Pellegrino's Part II; their experiments (Part I) find the
//! pattern nearly unchanged as the shear grows).

use crate::forces::Membrane;
use crate::material::CosseratMaterial;
use crate::math::{Point3, Real, Vec2, Vec3};
use crate::mesh::build::{irregular_rect, paper_grid_rect, GeneratedMesh};
use crate::mesh::Mesh;
use crate::rng::SplitMix64;
use crate::sim::{
    Integrator, LinearSolver, NewtonOptions, PinGroup, PinTarget, SimError, SimOptions, Simulation,
    StressStiffness, TimeStep,
};
use crate::VertexId;

/// Poisson ratio of the paper's isotropic law (docs/method.md, engineering constants).
pub const POISSON: Real = crate::material::POISSON;

/// How the sheet is loaded (dimensionless).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Loading {
    /// The edge x = L moved by εL along x; the edge x = 0 held.
    Stretch {
        /// Nominal strain ε = ΔL / L.
        strain: Real,
    },
    /// The edge y = W moved by γW along x; the edge y = 0 held.
    Shear {
        /// Shear γ = δ / W.
        shear: Real,
    },
}

impl Loading {
    /// `"stretch"` or `"shear"` (the [`Sweep::loading`] names).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Stretch { .. } => "stretch",
            Self::Shear { .. } => "shear",
        }
    }
}

/// The mesh of the sheet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SheetMesh {
    /// The paper's alternating-diagonal grid ([`paper_grid_rect`]).
    Grid,
    /// The irregular triangulation ([`irregular_rect`]) with this seed.
    Irregular(u64),
}

impl SheetMesh {
    /// `"grid"` or `"irregular"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Grid => "grid",
            Self::Irregular(_) => "irregular",
        }
    }
}

/// One wrinkling problem (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrinkleCase {
    /// L (m): the length along x.
    pub length: Real,
    /// W (m): the width along y.
    pub width: Real,
    /// The load.
    pub loading: Loading,
    /// t = h_eff (m): sets ξ = ζ t² / 12.
    pub thickness: Real,
    /// ζ (N/m).
    pub stretch: Real,
    /// r = φ / √(ζξ), in (−1, 1).
    pub coupling: Real,
    /// ν, the isotropic Poisson ratio ([`CosseratMaterial::with_poisson`]; h_eff = √(12ξ/ζ)
    /// for every ν).
    pub poisson: Real,
    /// The mesh.
    pub mesh: SheetMesh,
    /// Target edge length (m): ⌈L/edge⌉ × ⌈W/edge⌉ segments.
    pub edge: Real,
    /// a: the perturbation's amplitude as a fraction of t.
    pub perturbation: Real,
    /// Seed of the perturbation.
    pub seed: u64,
    /// Where the stretching energy is evaluated ([`Membrane`]; the standard plan's is the P1
    /// faces').
    pub membrane: Membrane,
}

impl WrinkleCase {
    /// ξ = ζ t² / 12 (N·m).
    #[must_use]
    pub fn bend(&self) -> Real {
        self.stretch * self.thickness * self.thickness / 12.0
    }

    /// φ = r √(ζξ) (N).
    #[must_use]
    pub fn phi(&self) -> Real {
        self.coupling * (self.stretch * self.bend()).sqrt()
    }

    /// The scaling-law wavelength (m) of the module docs: λ_CM for tension, λ_s for shear.
    #[must_use]
    pub fn cerda_mahadevan(&self) -> Real {
        let nu2 = 1.0 - self.poisson * self.poisson;
        let (l, e) = match self.loading {
            Loading::Stretch { strain } => (self.length, strain),
            Loading::Shear { shear } => (2.0_f64.sqrt() * self.width, 0.5 * shear),
        };
        (2.0 * std::f64::consts::PI * l * self.thickness).sqrt() / (3.0 * nu2 * e).powf(0.25)
    }

    /// Segments along x and y.
    #[must_use]
    pub fn segments(&self) -> (usize, usize) {
        let n = |s: Real| ((s / self.edge).ceil() as usize).max(2);
        (n(self.length), n(self.width))
    }

    fn generate(&self) -> GeneratedMesh {
        let (nx, ny) = self.segments();
        let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(self.length, self.width));
        match self.mesh {
            SheetMesh::Grid => paper_grid_rect(nx, ny, lo, hi),
            SheetMesh::Irregular(seed) => irregular_rect(nx, ny, lo, hi, seed),
        }
    }
}

/// The measured wrinkles of one solved case (lengths in m).
#[derive(Debug, Clone, PartialEq)]
pub struct Wrinkles {
    /// Vertices of the mesh.
    pub vertices: usize,
    /// Mean rest edge length (m).
    pub mean_edge: Real,
    /// λ (m); NaN with fewer than two zero crossings, or without wrinkles (the amplitude is
    /// not ten times the perturbation's bound a t / 2: the flat state is the minimum).
    pub wavelength: Real,
    /// Zero crossings on the measuring line.
    pub crossings: usize,
    /// max |z| on the measuring line (m).
    pub amplitude: Real,
    /// (max z + min z) / (max z − min z) on the line (dimensionless).
    pub asymmetry: Real,
    /// Angle of the crests to the x axis (degrees, in (−90, 90]).
    pub angle_deg: Real,
    /// The scaling-law wavelength (m) ([`WrinkleCase::cerda_mahadevan`]).
    pub reference: Real,
    /// L_w (m), tension only: the length of the wrinkled zone along the stretch, as a
    /// half-sine envelope's, from the extent where the rms of z across the width exceeds 10 %
    /// of its peak ([`zone_length`]; NaN for shear or without wrinkles).
    pub zone_length: Real,
    /// L_w (m) from the 50 % extent instead: equal to [`Self::zone_length`] (to a strip) where
    /// the envelope is a half-sine.
    pub zone_length_half: Real,
    /// λ_CM with the wrinkled zone's length L_w in place of L (m): λ_CM (L_w / L)^½
    /// (NaN where [`Self::zone_length`] is).
    pub zone_reference: Real,
    /// E_h at the equilibrium (J): the internal energy of the solved sheet (no loads act, so it
    /// is the potential the static solve minimised). On one mesh it ranks the minima that
    /// different starts (seeds, solver paths) reach: the lower one is the more stable pattern.
    pub energy: Real,
    /// Newton iterations of the solve.
    pub iterations: u32,
    /// Final relative residual of the solve.
    pub residual: Real,
    /// The measuring line: (s, z) samples (m), s the arc length along it.
    pub profile: Vec<[Real; 2]>,
}

impl Wrinkles {
    /// λ / λ_reference.
    #[must_use]
    pub fn ratio(&self) -> Real {
        self.wavelength / self.reference
    }

    /// Edges per wavelength: λ / mean edge.
    #[must_use]
    pub fn edges_per_wavelength(&self) -> Real {
        self.wavelength / self.mean_edge
    }
}

/// A solved case: its wrinkles and the sheet.
#[derive(Debug, Clone, PartialEq)]
pub struct Solved {
    /// The measures.
    pub wrinkles: Wrinkles,
    /// The equilibrium positions (m), per vertex.
    pub positions: Vec<Point3>,
    /// The mesh's triangles (vertex indices).
    pub faces: Vec<[u32; 3]>,
}

/// Solves `case` and measures its wrinkles; returns them with the solved sheet.
///
/// # Errors
/// The simulation's set-up or solve error ([`SimError::NewtonFailed`] when the solve does not
/// reach a minimum (relative residual 10⁻⁶, positive definite model) within 400 iterations).
pub fn solve(case: &WrinkleCase) -> Result<Solved, SimError> {
    let g = case.generate();
    let rest = g.positions.clone();
    let faces = g.faces.clone();
    let nv = rest.len();
    let (l, w) = (case.length, case.width);
    let tol = 1e-9 * l.max(w);
    let row = |pred: &dyn Fn(&Point3) -> bool| -> Vec<VertexId> {
        (0..nv)
            .filter(|&v| pred(&rest[v]))
            .map(|v| VertexId(v as u32))
            .collect()
    };
    let (held, moved, offset) = match case.loading {
        Loading::Stretch { strain } => (
            row(&|p| p.x.abs() < tol),
            row(&|p| (p.x - l).abs() < tol),
            Vec3::new(strain * l, 0.0, 0.0),
        ),
        Loading::Shear { shear } => (
            row(&|p| p.y.abs() < tol),
            row(&|p| (p.y - w).abs() < tol),
            Vec3::new(shear * w, 0.0, 0.0),
        ),
    };
    let pins = vec![
        PinGroup {
            name: "held edge".into(),
            vertices: held,
            clamp: true,
            ..Default::default()
        },
        PinGroup {
            name: "moved edge".into(),
            vertices: moved,
            clamp: true,
            target: PinTarget::Map {
                center: Point3::origin(),
                scale: Vec3::new(1.0, 1.0, 1.0),
                offset,
            },
            ..Default::default()
        },
    ];
    let material = CosseratMaterial::try_new(case.stretch, case.bend(), case.phi())?
        .with_poisson(case.poisson)?;
    let newton = NewtonOptions {
        tolerance: 1e-6,
        // 400, not the 200 of before: the jet membrane's shear at γ = 0.1 (1.4 cm edges)
        // reaches its minimum at iteration 211, still lowering G all the way.
        max_iterations: 400,
        linear: LinearSolver::Direct,
        stress: StressStiffness::Full,
        ..NewtonOptions::default()
    };
    let options = SimOptions {
        integrator: Integrator::Static(newton),
        dt: TimeStep::Fixed(1.0),
        ..SimOptions::default()
    };
    let mesh = Mesh::try_new(g.positions, &g.faces)?;
    let mut sim = Simulation::try_new(mesh, material, pins, Vec::new(), &options)?;
    sim.set_membrane(case.membrane)?;
    let mut rng = SplitMix64(case.seed);
    for (p, x) in sim.state_mut().positions.iter_mut().zip(&rest) {
        let noise = rng.unit() - 0.5;
        let (mapped, bump) = match case.loading {
            Loading::Stretch { strain } => {
                (x.x * (1.0 + strain), (std::f64::consts::PI * x.x / l).sin())
            }
            Loading::Shear { shear } => (x.x + shear * x.y, (std::f64::consts::PI * x.y / w).sin()),
        };
        *p = Point3::new(
            mapped,
            x.y,
            case.perturbation * case.thickness * noise * bump,
        );
    }
    let report = sim.solve_static(&newton)?;
    let energy = sim.energies().internal.total();
    let positions = sim.state().positions.clone();
    let field = Field::new(&rest, &faces, &positions);
    let angle = field.crest_angle(l, w);
    // The measuring line: across the crests, through the centre.
    let (start, dir, len) = match case.loading {
        Loading::Stretch { .. } => (Vec2::new(0.5 * l, 0.0), Vec2::new(0.0, 1.0), w),
        Loading::Shear { .. } => {
            let a = (angle + 90.0).to_radians();
            let d = Vec2::new(a.cos(), a.sin());
            let c = Vec2::new(0.5 * l, 0.5 * w);
            // The longest chord through the centre along d inside the rectangle.
            let reach = |c: Real, d: Real, hi: Real| {
                if d.abs() < 1e-12 {
                    Real::INFINITY
                } else {
                    ((if d > 0.0 { hi } else { 0.0 }) - c) / d
                }
            };
            let s = reach(c.x, d.x, l).min(reach(c.y, d.y, w));
            (c - d * s, d, 2.0 * s)
        }
    };
    let samples = 801;
    let profile: Vec<[Real; 2]> = (0..samples)
        .filter_map(|k| {
            let s = len * k as Real / (samples - 1) as Real;
            field.z_at(start + dir * s).map(|z| [s, z])
        })
        .collect();
    let mut line = measure_line(&profile);
    // No wrinkles: the perturbation (|z| ≤ a t / 2) did not grow tenfold; crossings of a
    // decayed perturbation are not a wavelength.
    if !(line.amplitude > 5.0 * case.perturbation * case.thickness) {
        line.wavelength = Real::NAN;
        line.crossings = 0;
    }
    let zone = |level| match case.loading {
        Loading::Stretch { .. } if line.wavelength.is_finite() => {
            zone_length(&rest, &positions, l, case.segments().0, level)
        }
        _ => Real::NAN,
    };
    let (zone_length, zone_length_half) = (zone(0.1), zone(0.5));
    let mean_edge = {
        let (mut sum, mut count) = (0.0, 0usize);
        for f in &faces {
            for k in 0..3 {
                sum += (rest[f[k] as usize] - rest[f[(k + 1) % 3] as usize]).norm();
                count += 1;
            }
        }
        sum / count.max(1) as Real
    };
    Ok(Solved {
        wrinkles: Wrinkles {
            vertices: nv,
            mean_edge,
            wavelength: line.wavelength,
            crossings: line.crossings,
            amplitude: line.amplitude,
            asymmetry: line.asymmetry,
            angle_deg: angle,
            reference: case.cerda_mahadevan(),
            zone_length,
            zone_length_half,
            zone_reference: case.cerda_mahadevan() * (zone_length / l).sqrt(),
            energy,
            iterations: report.stats.newton_iterations,
            residual: report.stats.residual,
            profile,
        },
        positions,
        faces,
    })
}

/// L_w (m): the length of the wrinkled zone of a sheet stretched along X, as the length of
/// the half-sine envelope A sin(π(X − X₀)/L_w) that Cerda & Mahadevan's balance assumes (with
/// L_w = L). The rest sheet `rest` (flat, X in [0, `length`]) is cut into `columns` equal strips
/// across the width; per strip the rms of z over its vertices at `positions`. A half-sine
/// exceeds the fraction `level` of its peak over (1 − (2/π) asin `level`) of its length, so
/// L_w = (the extent of the strips whose rms exceeds `level` × the largest) / (1 − (2/π) asin
/// `level`) (0 without any z; `level` in (0, 1)). Two levels agreeing (10 % and 50 %) says the
/// envelope is a half-sine.
#[must_use]
pub fn zone_length(
    rest: &[Point3],
    positions: &[Point3],
    length: Real,
    columns: usize,
    level: Real,
) -> Real {
    let columns = columns.max(1);
    let mut sum = vec![0.0; columns];
    let mut count = vec![0usize; columns];
    for (r, p) in rest.iter().zip(positions) {
        let k = ((r.x / length) * columns as Real).floor();
        let k = k.clamp(0.0, (columns - 1) as Real) as usize;
        sum[k] += p.z * p.z;
        count[k] += 1;
    }
    let rms: Vec<Real> = sum
        .iter()
        .zip(&count)
        .map(|(s, &n)| if n > 0 { (s / n as Real).sqrt() } else { 0.0 })
        .collect();
    let top = rms.iter().copied().fold(0.0, Real::max);
    if !(top > 0.0) {
        return 0.0;
    }
    let on: Vec<usize> = (0..columns).filter(|&k| rms[k] > level * top).collect();
    let covered = 1.0 - 2.0 / std::f64::consts::PI * level.asin();
    match (on.first(), on.last()) {
        (Some(a), Some(b)) => (b - a + 1) as Real * length / columns as Real / covered,
        _ => 0.0,
    }
}

/// What [`measure_line`] finds on a profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineMeasure {
    /// λ (m), NaN with fewer than two crossings.
    pub wavelength: Real,
    /// Zero crossings counted.
    pub crossings: usize,
    /// max |z| (m).
    pub amplitude: Real,
    /// (max z + min z) / (max z − min z).
    pub asymmetry: Real,
}

/// The wavelength, crossings, amplitude and asymmetry of the samples `(s, z)` (m, s
/// increasing) as in the module docs: the crossings of z = 0 (linearly interpolated) whose
/// lobes on both sides reach 5 % of the maximum |z|.
#[must_use]
pub fn measure_line(profile: &[[Real; 2]]) -> LineMeasure {
    let amplitude = profile.iter().map(|p| p[1].abs()).fold(0.0, Real::max);
    let (hi, lo) = profile.iter().fold((Real::MIN, Real::MAX), |(h, l), p| {
        (h.max(p[1]), l.min(p[1]))
    });
    // Every sign change (linearly interpolated), with the peak |z| of the lobe before it.
    let mut all = Vec::new();
    let mut peaks = Vec::new();
    let mut peak: Real = 0.0;
    for pair in profile.windows(2) {
        let ([s0, z0], [s1, z1]) = (pair[0], pair[1]);
        peak = peak.max(z0.abs());
        if z0 * z1 < 0.0 {
            all.push(s0 + (s1 - s0) * z0 / (z0 - z1));
            peaks.push(peak);
            peak = 0.0;
        }
    }
    if let Some(last) = profile.last() {
        peaks.push(peak.max(last[1].abs()));
    }
    // A crossing counts when the lobes on both sides reach 5 % of the maximum.
    let zeros: Vec<Real> = all
        .iter()
        .enumerate()
        .filter(|&(k, _)| peaks[k].min(peaks[k + 1]) > 0.05 * amplitude)
        .map(|(_, &z)| z)
        .collect();
    let n = zeros.len();
    LineMeasure {
        wavelength: if n >= 2 {
            2.0 * (zeros[n - 1] - zeros[0]) / (n - 1) as Real
        } else {
            Real::NAN
        },
        crossings: n,
        amplitude,
        asymmetry: if hi > lo { (hi + lo) / (hi - lo) } else { 0.0 },
    }
}

/// z of the solved sheet as a function of the material point (X, Y): linear in each rest
/// triangle (the rest sheet is flat in z = 0), found through a bucket grid.
struct Field<'a> {
    rest: &'a [Point3],
    faces: &'a [[u32; 3]],
    z: Vec<Real>,
    lo: Vec2,
    cell: Real,
    dims: (usize, usize),
    buckets: Vec<Vec<u32>>,
}

impl<'a> Field<'a> {
    fn new(rest: &'a [Point3], faces: &'a [[u32; 3]], positions: &[Point3]) -> Self {
        let (mut lo, mut hi) = (
            Vec2::new(Real::MAX, Real::MAX),
            Vec2::new(Real::MIN, Real::MIN),
        );
        for p in rest {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
        let cell = ((hi.x - lo.x) * (hi.y - lo.y) / faces.len().max(1) as Real)
            .sqrt()
            .max(1e-12)
            * 2.0;
        let dims = (
            ((hi.x - lo.x) / cell) as usize + 1,
            ((hi.y - lo.y) / cell) as usize + 1,
        );
        let mut buckets = vec![Vec::new(); dims.0 * dims.1];
        for (f, tri) in faces.iter().enumerate() {
            let ps = tri.map(|v| rest[v as usize]);
            let bx = |x: Real| (((x - lo.x) / cell) as usize).min(dims.0 - 1);
            let by = |y: Real| (((y - lo.y) / cell) as usize).min(dims.1 - 1);
            let (x0, x1) = (
                bx(ps.iter().map(|p| p.x).fold(Real::MAX, Real::min)),
                bx(ps.iter().map(|p| p.x).fold(Real::MIN, Real::max)),
            );
            let (y0, y1) = (
                by(ps.iter().map(|p| p.y).fold(Real::MAX, Real::min)),
                by(ps.iter().map(|p| p.y).fold(Real::MIN, Real::max)),
            );
            for j in y0..=y1 {
                for i in x0..=x1 {
                    buckets[j * dims.0 + i].push(f as u32);
                }
            }
        }
        Self {
            rest,
            faces,
            z: positions.iter().map(|p| p.z).collect(),
            lo,
            cell,
            dims,
            buckets,
        }
    }

    /// z (m) at the material point `q`, or `None` outside the sheet.
    fn z_at(&self, q: Vec2) -> Option<Real> {
        let i = ((q.x - self.lo.x) / self.cell).floor();
        let j = ((q.y - self.lo.y) / self.cell).floor();
        if i < 0.0 || j < 0.0 {
            return None;
        }
        let (i, j) = (
            (i as usize).min(self.dims.0 - 1),
            (j as usize).min(self.dims.1 - 1),
        );
        for &f in &self.buckets[j * self.dims.0 + i] {
            let t = self.faces[f as usize];
            let [a, b, c] = t.map(|v| self.rest[v as usize]);
            let det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            let l1 = ((q.x - a.x) * (c.y - a.y) - (c.x - a.x) * (q.y - a.y)) / det;
            let l2 = ((b.x - a.x) * (q.y - a.y) - (q.x - a.x) * (b.y - a.y)) / det;
            let l0 = 1.0 - l1 - l2;
            let eps = -1e-9;
            if l0 >= eps && l1 >= eps && l2 >= eps {
                let [za, zb, zc] = t.map(|v| self.z[v as usize]);
                return Some(l0 * za + l1 * zb + l2 * zc);
            }
        }
        None
    }

    /// The crest angle (degrees, to the x axis, in (−90, 90]): perpendicular to the dominant
    /// eigenvector of Σ ∇z ∇zᵀ over the central half `[L/4, 3L/4] × [W/4, 3W/4]`, ∇z by
    /// central differences on a 101 × 101 sample grid.
    fn crest_angle(&self, l: Real, w: Real) -> Real {
        let n = 101;
        let (dx, dy) = (0.5 * l / (n - 1) as Real, 0.5 * w / (n - 1) as Real);
        let at = |i: usize, j: usize| {
            self.z_at(Vec2::new(
                0.25 * l + dx * i as Real,
                0.25 * w + dy * j as Real,
            ))
        };
        let (mut jxx, mut jxy, mut jyy) = (0.0, 0.0, 0.0);
        for j in 1..n - 1 {
            for i in 1..n - 1 {
                if let (Some(e), Some(wv), Some(nn), Some(s)) =
                    (at(i + 1, j), at(i - 1, j), at(i, j + 1), at(i, j - 1))
                {
                    let gx = (e - wv) / (2.0 * dx);
                    let gy = (nn - s) / (2.0 * dy);
                    jxx += gx * gx;
                    jxy += gx * gy;
                    jyy += gy * gy;
                }
            }
        }
        // Dominant eigenvector angle θ_g = ½ atan2(2 Jxy, Jxx − Jyy); crests at θ_g + 90°.
        let theta = 0.5 * (2.0 * jxy).atan2(jxx - jyy).to_degrees() + 90.0;
        if theta > 90.0 {
            theta - 180.0
        } else {
            theta
        }
    }
}

/// A power law y = c xᵖ fitted by least squares on (ln x, ln y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerFit {
    /// p.
    pub exponent: Real,
    /// c.
    pub prefactor: Real,
    /// Coefficient of determination of the log–log fit.
    pub r2: Real,
}

/// The least-squares power law through the points `(x, y)` (all > 0; at least two distinct x).
#[must_use]
pub fn power_fit(points: &[(Real, Real)]) -> PowerFit {
    let n = points.len() as Real;
    let lx: Vec<Real> = points.iter().map(|p| p.0.ln()).collect();
    let ly: Vec<Real> = points.iter().map(|p| p.1.ln()).collect();
    let mx = lx.iter().sum::<Real>() / n;
    let my = ly.iter().sum::<Real>() / n;
    let sxx: Real = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    let sxy: Real = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let syy: Real = ly.iter().map(|y| (y - my) * (y - my)).sum();
    let p = sxy / sxx;
    PowerFit {
        exponent: p,
        prefactor: (my - p * mx).exp(),
        r2: if syy > 0.0 {
            sxy * sxy / (sxx * syy)
        } else {
            1.0
        },
    }
}

/// One sweep of the study: a parameter varied about the base case.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Short name (`"strain"`, `"length"`, `"thickness"`, `"coupling"`, `"mesh"`, ...).
    pub name: &'static str,
    /// The loading kind: `"stretch"` or `"shear"`.
    pub loading: &'static str,
    /// The parameter's value per point (its unit is the sweep's: ε, γ, L in m, t in m, r).
    pub points: Vec<(Real, WrinkleCase, Result<Wrinkles, String>)>,
}

/// The cases of the study: the sweeps of issue #15 about a base case.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPlan {
    /// Base tension case.
    pub stretch: WrinkleCase,
    /// Base shear case.
    pub shear: WrinkleCase,
    /// ε values of the strain sweep.
    pub strains: Vec<Real>,
    /// L values (m) of the length sweep, at the base case's aspect ratio (W ∝ L): at a fixed
    /// W the middle's compression fades as L/W grows (L = 1.4 m and 2 m at W = 0.4 m, ε = 0.1
    /// stay flat, a positive definite minimum).
    pub lengths: Vec<Real>,
    /// t values (m) of the thickness sweep.
    pub thicknesses: Vec<Real>,
    /// γ values of the shear sweep.
    pub shears: Vec<Real>,
    /// r = φ/√(ζξ) values of the coupling sweeps (both loadings).
    pub couplings: Vec<Real>,
    /// Irregular-mesh seeds compared with the grid at the base cases.
    pub irregular_seeds: Vec<u64>,
    /// Edge lengths (m) of the resolution sweep: the base tension case on the grid and on the
    /// first irregular seed's mesh.
    pub resolutions: Vec<Real>,
}

impl StudyPlan {
    /// The study as documented in docs/method.md: L = 1 m, W = 0.4 m, t = 0.4 mm (W/t = 1000),
    /// ζ = 1 N/m, ε = 0.1, edges of `edge` m; shear of the same sheet between its long edges
    /// at γ = 0.05, edges of 1.4 `edge`.
    #[must_use]
    pub fn standard(edge: Real) -> Self {
        let stretch = WrinkleCase {
            length: 1.0,
            width: 0.4,
            loading: Loading::Stretch { strain: 0.1 },
            thickness: 4e-4,
            stretch: 1.0,
            coupling: 0.0,
            poisson: POISSON,
            mesh: SheetMesh::Grid,
            edge,
            perturbation: 0.01,
            seed: 1,
            membrane: Membrane::Faces,
        };
        // The shear cases at 1.4× the edge: at 1 cm edges their solves need more than 200
        // Newton iterations (γ = 0.025 ended at a relative residual of 4.4).
        let shear = WrinkleCase {
            loading: Loading::Shear { shear: 0.05 },
            edge: 1.4 * edge,
            ..stretch
        };
        Self {
            stretch,
            shear,
            strains: vec![0.07, 0.1, 0.14, 0.2],
            lengths: vec![0.7, 1.0, 1.4],
            thicknesses: vec![2.8e-4, 4e-4, 5.6e-4],
            shears: vec![0.025, 0.05, 0.1],
            couplings: vec![-0.8, -0.4, 0.0, 0.4, 0.8],
            irregular_seeds: vec![1],
            resolutions: vec![0.02, 0.014, 0.01, 0.007],
        }
    }

    /// The sweeps' cases, in order: (sweep name, loading name, parameter, case).
    #[must_use]
    pub fn cases(&self) -> Vec<(&'static str, &'static str, Real, WrinkleCase)> {
        let mut out = Vec::new();
        let s = self.stretch;
        for &e in &self.strains {
            let c = WrinkleCase {
                loading: Loading::Stretch { strain: e },
                ..s
            };
            out.push(("strain", "stretch", e, c));
        }
        for &l in &self.lengths {
            let c = WrinkleCase {
                length: l,
                width: s.width * l / s.length,
                ..s
            };
            out.push(("length", "stretch", l, c));
        }
        for &t in &self.thicknesses {
            out.push(("thickness", "stretch", t, WrinkleCase { thickness: t, ..s }));
        }
        for &r in &self.couplings {
            out.push(("coupling", "stretch", r, WrinkleCase { coupling: r, ..s }));
        }
        for &seed in &self.irregular_seeds {
            let c = WrinkleCase {
                mesh: SheetMesh::Irregular(seed),
                ..s
            };
            out.push(("mesh", "stretch", seed as Real, c));
        }
        for &e in &self.resolutions {
            out.push(("resolution", "stretch", e, WrinkleCase { edge: e, ..s }));
            if let Some(&seed) = self.irregular_seeds.first() {
                let c = WrinkleCase {
                    edge: e,
                    mesh: SheetMesh::Irregular(seed),
                    ..s
                };
                out.push(("resolution-irregular", "stretch", e, c));
            }
        }
        let h = self.shear;
        for &g in &self.shears {
            let c = WrinkleCase {
                loading: Loading::Shear { shear: g },
                ..h
            };
            out.push(("shear", "shear", g, c));
        }
        for &r in &self.couplings {
            out.push(("coupling", "shear", r, WrinkleCase { coupling: r, ..h }));
        }
        for &seed in &self.irregular_seeds {
            let c = WrinkleCase {
                mesh: SheetMesh::Irregular(seed),
                ..h
            };
            out.push(("mesh", "shear", seed as Real, c));
        }
        out
    }
}

/// The far-from-threshold study: the strain sweep of the base tension case repeated at
/// several bendabilities W/t, each case on a mesh sized for its own wavelength. Near the
/// wrinkling threshold (the standard plan's W/t = 1000) the wrinkles fill only a central zone
/// of the sheet, whose length L_w ([`Wrinkles::zone_length`]) shrinks as ε grows; the
/// Cerda–Mahadevan balance assumes wrinkles along the whole length L (docs/method.md §5.3).
#[derive(Debug, Clone, PartialEq)]
pub struct BendabilityPlan {
    /// The base tension case; each case replaces its thickness, strain, mesh and edge.
    pub base: WrinkleCase,
    /// t values (m) (at W = 0.4 m, t = 0.4, 0.2, 0.1 mm are W/t = 1000, 2000, 4000).
    pub thicknesses: Vec<Real>,
    /// ε values of each strain sweep.
    pub strains: Vec<Real>,
    /// The meshes of every sweep.
    pub meshes: Vec<SheetMesh>,
    /// Edges per λ_CM: each case's edge is λ_CM / `edges_per_reference` (m); 11 gives ≥ 8
    /// edges per measured λ, which lies at 0.72–0.82 λ_CM.
    pub edges_per_reference: Real,
}

impl BendabilityPlan {
    /// W/t = 1000, 2000, 4000 (t = 0.4, 0.2, 0.1 mm) at ε = 0.05, 0.07, 0.1, 0.14, 0.2 on the
    /// grid, 11 edges per λ_CM, the standard base case otherwise (L = 1 m, W = 0.4 m, ζ = 1 N/m,
    /// r = 0) with the stretching energy of `membrane`.
    #[must_use]
    pub fn standard(membrane: Membrane) -> Self {
        Self {
            base: WrinkleCase {
                membrane,
                ..StudyPlan::standard(0.01).stretch
            },
            thicknesses: vec![4e-4, 2e-4, 1e-4],
            strains: vec![0.05, 0.07, 0.1, 0.14, 0.2],
            meshes: vec![SheetMesh::Grid],
            edges_per_reference: 11.0,
        }
    }

    /// The cases, thickness by thickness, then mesh, then strain: (`"bendability"`,
    /// `"stretch"`, ε, case).
    #[must_use]
    pub fn cases(&self) -> Vec<(&'static str, &'static str, Real, WrinkleCase)> {
        let mut out = Vec::new();
        for &thickness in &self.thicknesses {
            for &mesh in &self.meshes {
                for &strain in &self.strains {
                    let mut c = WrinkleCase {
                        thickness,
                        mesh,
                        loading: Loading::Stretch { strain },
                        ..self.base
                    };
                    c.edge = c.cerda_mahadevan() / self.edges_per_reference;
                    out.push(("bendability", "stretch", strain, c));
                }
            }
        }
        out
    }
}

/// The multistability study: one case solved from several seeded starts (the perturbation's
/// seed, [`WrinkleCase::seed`]) on the grid and on an irregular mesh at each of several edges.
/// A wrinkled sheet has many minima (patterns of neighbouring wrinkle counts whose energies
/// differ by 10⁻⁵–10⁻¹² of E_h, docs/method.md §5.3); which one a solve reaches depends on its
/// start and path. Comparing the lowest-energy minimum of each mesh, instead of whichever one a
/// single start reached, separates the mesh's effect on λ from that choice.
#[derive(Debug, Clone, PartialEq)]
pub struct StartsPlan {
    /// The case; each solve replaces its edge, mesh and seed.
    pub base: WrinkleCase,
    /// Mesh edges (m), the case's own (no 1.4 factor).
    pub edges: Vec<Real>,
    /// The perturbation seeds of the starts.
    pub seeds: Vec<u64>,
    /// The seed of the irregular mesh ([`SheetMesh::Irregular`]).
    pub irregular_seed: u64,
}

impl StartsPlan {
    /// The shear case of [`StudyPlan::standard`] (γ = 0.05) with the stretching energy of
    /// `membrane`, at edges of 1.0 and 0.7 cm (6–7 and 9–10 edges per λ with the jet membrane),
    /// from seeds 1, 2, 3, the irregular mesh of seed 1.
    #[must_use]
    pub fn shear(membrane: Membrane) -> Self {
        Self {
            base: WrinkleCase {
                membrane,
                ..StudyPlan::standard(0.01).shear
            },
            edges: vec![0.01, 0.007],
            seeds: vec![1, 2, 3],
            irregular_seed: 1,
        }
    }

    /// The cases, edge by edge, grid then irregular, then seed: (`"starts"`, the loading's
    /// name, the edge in m, case).
    #[must_use]
    pub fn cases(&self) -> Vec<(&'static str, &'static str, Real, WrinkleCase)> {
        let loading = self.base.loading.name();
        let mut out = Vec::new();
        for &edge in &self.edges {
            for mesh in [SheetMesh::Grid, SheetMesh::Irregular(self.irregular_seed)] {
                for &seed in &self.seeds {
                    let c = WrinkleCase {
                        edge,
                        mesh,
                        seed,
                        ..self.base
                    };
                    out.push(("starts", loading, edge, c));
                }
            }
        }
        out
    }
}

/// The index of the solved result of least [`Wrinkles::energy`] among `results` (failed
/// solves and non-finite energies skipped; the first of equal ones); `None` if none solved.
#[must_use]
pub fn lowest_energy<'a, E: 'a>(
    results: impl IntoIterator<Item = &'a Result<Wrinkles, E>>,
) -> Option<usize> {
    let mut best: Option<(usize, Real)> = None;
    for (k, r) in results.into_iter().enumerate() {
        if let Ok(w) = r {
            if w.energy.is_finite() && best.is_none_or(|(_, e)| w.energy < e) {
                best = Some((k, w.energy));
            }
        }
    }
    best.map(|(k, _)| k)
}

/// Runs every case of `plan` ([`StudyPlan::cases`]) and groups them into sweeps; `progress`
/// sees each case and its result as it comes.
pub fn study(
    plan: &StudyPlan,
    progress: impl FnMut(&str, &str, Real, &WrinkleCase, &Result<Wrinkles, String>),
) -> Vec<Sweep> {
    study_cases(plan.cases(), progress)
}

/// Runs `cases` ((sweep name, loading name, parameter, case), e.g. [`StudyPlan::cases`] or
/// [`BendabilityPlan::cases`]) in order and groups them into sweeps by name and loading;
/// `progress` sees each case and its result as it comes.
pub fn study_cases(
    cases: Vec<(&'static str, &'static str, Real, WrinkleCase)>,
    mut progress: impl FnMut(&str, &str, Real, &WrinkleCase, &Result<Wrinkles, String>),
) -> Vec<Sweep> {
    let mut sweeps: Vec<Sweep> = Vec::new();
    for (name, loading, value, case) in cases {
        let result = solve(&case).map(|r| r.wrinkles).map_err(|e| e.to_string());
        progress(name, loading, value, &case, &result);
        match sweeps
            .iter_mut()
            .find(|s| s.name == name && s.loading == loading)
        {
            Some(s) => s.points.push((value, case, result)),
            None => sweeps.push(Sweep {
                name,
                loading,
                points: vec![(value, case, result)],
            }),
        }
    }
    sweeps
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The least energy among solved results, failures and NaN skipped.
    #[test]
    fn lowest_energy_picks_the_least_solved_energy() {
        let w = |energy: Real| Wrinkles {
            vertices: 0,
            mean_edge: 0.0,
            wavelength: 0.0,
            crossings: 0,
            amplitude: 0.0,
            asymmetry: 0.0,
            angle_deg: 0.0,
            reference: 0.0,
            zone_length: 0.0,
            zone_length_half: 0.0,
            zone_reference: 0.0,
            energy,
            iterations: 0,
            residual: 0.0,
            profile: Vec::new(),
        };
        let r: Vec<Result<Wrinkles, String>> = vec![
            Ok(w(3.0)),
            Err("failed".into()),
            Ok(w(Real::NAN)),
            Ok(w(2.0)),
            Ok(w(2.0)),
            Ok(w(2.5)),
        ];
        assert_eq!(lowest_energy(&r), Some(3));
        assert_eq!(lowest_energy(&r[..3]), Some(0));
        assert_eq!(lowest_energy(&r[1..3]), None);
    }

    /// The starts plan: every edge, both meshes, every seed, the rest of the case kept.
    #[test]
    fn the_starts_plan_covers_edges_meshes_and_seeds() {
        let p = StartsPlan::shear(Membrane::Faces);
        let c = p.cases();
        assert_eq!(c.len(), 2 * 2 * 3);
        assert!(c.iter().all(|(n, l, _, k)| *n == "starts"
            && *l == "shear"
            && k.loading == p.base.loading
            && k.thickness == p.base.thickness));
        assert_eq!(
            (c[0].2, c[0].3.mesh, c[0].3.seed),
            (0.01, SheetMesh::Grid, 1)
        );
        assert_eq!(
            (c[5].2, c[5].3.mesh, c[5].3.seed),
            (0.01, SheetMesh::Irregular(1), 3)
        );
        assert_eq!(
            (c[6].2, c[6].3.mesh, c[6].3.edge),
            (0.007, SheetMesh::Grid, 0.007)
        );
    }

    /// A sampled sine of wavelength 0.1 gives λ = 0.1, amplitude 1, asymmetry 0.
    #[test]
    fn measure_line_reads_a_sine() {
        let p: Vec<[Real; 2]> = (0..=1000)
            .map(|k| {
                let s = 0.4 * k as Real / 1000.0;
                [s, (2.0 * std::f64::consts::PI * (s - 0.013) / 0.1).sin()]
            })
            .collect();
        let m = measure_line(&p);
        assert!((m.wavelength - 0.1).abs() < 1e-5, "{m:?}");
        assert_eq!(m.crossings, 8);
        assert!((m.amplitude - 1.0).abs() < 1e-3);
        assert!(m.asymmetry.abs() < 1e-3);
        // A shifted sine: (max + min)/(max − min) = 0.25 / 1.
        let q: Vec<[Real; 2]> = p.iter().map(|&[s, z]| [s, z + 0.25]).collect();
        assert!((measure_line(&q).asymmetry - 0.25).abs() < 1e-3);
    }

    /// A sheet wrinkled under the half-sine envelope z = sin(π(X − 0.3)/0.4) sin 40πY over
    /// X ∈ (0.3, 0.7) of L = 1 (0 elsewhere) has L_w = 0.4 from both levels, to two of the
    /// 400 strips. A flat sheet has L_w = 0.
    #[test]
    fn zone_length_recovers_a_half_sine_envelope() {
        let pi = std::f64::consts::PI;
        let rest: Vec<Point3> = (0..=800)
            .flat_map(|i| {
                (0..=40).map(move |j| Point3::new(i as Real / 800.0, j as Real / 100.0, 0.0))
            })
            .collect();
        let wrinkled: Vec<Point3> = rest
            .iter()
            .map(|p| {
                let z = if p.x > 0.3 && p.x < 0.7 {
                    (pi * (p.x - 0.3) / 0.4).sin() * (40.0 * pi * p.y).sin()
                } else {
                    0.0
                };
                Point3::new(p.x, p.y, z)
            })
            .collect();
        for level in [0.1, 0.5] {
            let lw = zone_length(&rest, &wrinkled, 1.0, 400, level);
            assert!((lw - 0.4).abs() < 2.0 / 400.0, "level {level}: {lw}");
        }
        assert_eq!(zone_length(&rest, &rest, 1.0, 400, 0.1), 0.0);
    }

    /// The fit recovers an exact power law.
    #[test]
    fn power_fit_recovers_a_power_law() {
        let pts: Vec<(Real, Real)> = [0.05, 0.1, 0.2, 0.4]
            .iter()
            .map(|&x: &Real| (x, 0.3 * x.powf(-0.25)))
            .collect();
        let f = power_fit(&pts);
        assert!((f.exponent + 0.25).abs() < 1e-12);
        assert!((f.prefactor - 0.3).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
    }

    /// λ_CM of the module docs at L = 1, t = 4·10⁻⁴, ε = 0.1, ν = 1/3: (2π·4·10⁻⁴)^½ /
    /// (3·(8/9)·0.1)^¼ = 0.0697630…
    #[test]
    fn cerda_mahadevan_value() {
        let case = StudyPlan::standard(0.01).stretch;
        let want =
            (2.0 * std::f64::consts::PI * 4e-4).sqrt() / (3.0 * 8.0 / 9.0 * 0.1_f64).powf(0.25);
        assert!((case.cerda_mahadevan() - want).abs() < 1e-15);
        assert!((want - 0.069_763).abs() < 1e-6);
    }
}
