//! The page's built-in scenes, built from the library's public API.
//!
//! Each scene mirrors the CLI's built-in TOML of the same name
//! (`crates/cosserat-cli/src/scenes/builtin/NAME.toml`) as `cosserat run NAME` resolves it: the
//! same generator and chart (`MaterialChart::Global` of the generator's (u, v), the CLI's
//! `chart = "auto"`), material, pins, loads and time step (`TimeStep::Stable { fraction: 0.5 }`,
//! the CLI's default). The CLI crate's test `scenes::web_mirror` checks that the mirror of
//! `stretch-release` steps bit for bit like the CLI's own simulation. The web crate keeps its
//! own copy instead of parsing the TOML because the CLI's scene parser lives in a binary crate
//! (and pulls serde/toml into the wasm module for four fixed scenes).
//!
//! The page may change the mesh resolution and the material; the defaults are the TOML's.

use cosserat::geometry::MaterialChart;
use cosserat::material::{presets, CosseratMaterial};
use cosserat::mesh::build::{self, GeneratedMesh};
use cosserat::sim::{Load, PinGroup, PinMotion, PinTarget, SimOptions, Simulation, TimeStep};
use cosserat::{Mesh, Point3, Real, Vec2, Vec3, VertexId};

use crate::WebError;

/// The scenes, in the page's order: name and one-line description.
pub const SCENES: [(&str, &str); 4] = [
    (
        "stretch-release",
        "Paper Fig. 6: boundary fixed, a central disc pulled out of plane for 1.5 s, then released",
    ),
    (
        "curtain",
        "A cloth held by its two top corners, released from horizontal under gravity",
    ),
    (
        "flag",
        "A flag pinned along its left edge in a gusting wind (no gravity)",
    ),
    (
        "corner-hang",
        "A cloth held by a small pinch at one corner, released from horizontal under gravity",
    ),
];

/// The material of a scene: isotropic (the paper's law with ζ, ξ, φ) or a fabric preset of
/// [`presets::FABRICS`] (orthotropic, warp along x), with a density and a damping.
#[derive(Debug, Clone, PartialEq)]
pub enum MaterialChoice {
    /// ζ (N/m), ξ (N·m), φ (N), density μ (kg/m²), damping ϱ (kg/(m² s)).
    Isotropic {
        /// ζ, stretch modulus (N/m), > 0.
        stretch: Real,
        /// ξ, bend modulus (N·m), ≥ 0.
        bend: Real,
        /// φ, coupling modulus (N).
        coupling: Real,
        /// μ, areal density (kg/m²), > 0.
        density: Real,
        /// ϱ, damping (kg/(m² s)), ≥ 0.
        damping: Real,
    },
    /// A fabric preset by name, its own density, warp along +x, this damping (kg/(m² s)).
    Preset {
        /// [`presets::FabricPreset::name`].
        name: String,
        /// ϱ, damping (kg/(m² s)), ≥ 0.
        damping: Real,
    },
}

impl MaterialChoice {
    /// The library material.
    ///
    /// # Errors
    /// [`WebError::UnknownPreset`] for a preset name not in [`presets::FABRICS`];
    /// [`WebError::Material`] for moduli, density or damping the library rejects (non-finite,
    /// ζ ≤ 0, ...).
    pub fn material(&self) -> Result<CosseratMaterial, WebError> {
        match self {
            Self::Isotropic {
                stretch,
                bend,
                coupling,
                density,
                damping,
            } => Ok(CosseratMaterial::try_new(*stretch, *bend, *coupling)
                .and_then(|m| m.with_density(*density))
                .and_then(|m| m.with_damping(*damping))?),
            Self::Preset { name, damping } => {
                let p = presets::find(name).ok_or_else(|| WebError::UnknownPreset {
                    name: name.clone(),
                    known: presets::FABRICS.iter().map(|p| p.name).collect(),
                })?;
                Ok(p.material(Vec3::x())?.with_damping(*damping)?)
            }
        }
    }
}

/// A scene's default: segments, material.
#[must_use]
pub fn defaults(name: &str) -> Option<(usize, MaterialChoice)> {
    let iso = |stretch, bend, coupling, density, damping| MaterialChoice::Isotropic {
        stretch,
        bend,
        coupling,
        density,
        damping,
    };
    let a = CosseratMaterial::paper_set_a();
    Some(match name {
        // stretch-release.toml: preset paper-a, density 0.01, damping 0.05.
        "stretch-release" => (24, iso(a.stretch, a.bend, a.coupling, 0.01, 0.05)),
        // curtain.toml: 10 N/m, 1e-5 N m, 0, 0.1 kg/m², 0.4.
        "curtain" => (24, iso(10.0, 1e-5, 0.0, 0.1, 0.4)),
        // flag.toml: 10, 1e-4, 0, 0.1, 0.1.
        "flag" => (36, iso(10.0, 1e-4, 0.0, 0.1, 0.1)),
        // corner-hang.toml: 40 segments; 10, 1e-4, 0, 0.1, 0.4.
        "corner-hang" => (40, iso(10.0, 1e-4, 0.0, 0.1, 0.4)),
        _ => return None,
    })
}

/// A time-varying wind load (the CLI's `Gust`): `loads[load]` is a wind of velocity
/// `base + amplitude · sin(2π frequency t)` (m/s) and drag `drag` (kg/(m² s)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gust {
    /// Index of the wind among the simulation's loads.
    pub load: usize,
    /// Mean wind velocity (m/s).
    pub base: Vec3,
    /// Crosswind amplitude (m/s).
    pub amplitude: Vec3,
    /// Frequency (Hz).
    pub frequency: Real,
    /// Drag coefficient (kg/(m² s)).
    pub drag: Real,
}

impl Gust {
    /// The wind at time `t` (s).
    #[must_use]
    pub fn load_at(&self, t: Real) -> Load {
        let s = (std::f64::consts::TAU * self.frequency * t).sin();
        Load::Wind {
            velocity: self.base + self.amplitude * s,
            drag: self.drag,
        }
    }
}

/// A scene ready to step.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The simulation at t = 0.
    pub sim: Simulation,
    /// Triangles (vertex indices, counter-clockwise in (u, v)).
    pub faces: Vec<[u32; 3]>,
    /// Time-varying winds.
    pub gusts: Vec<Gust>,
    /// Index of the drag load (a dormant [`Load::Region`] until the mouse pulls).
    pub drag_load: usize,
}

/// Which plane the generated (u, v) sheet lies in (the CLI's `mesh.plane`).
#[derive(Clone, Copy)]
enum Plane {
    /// (u, v) → (x, y, 0).
    Xy,
    /// (u, v) → (x, 0, z).
    Xz,
}

/// A laid-out sheet: mesh, triangles, (u, v) of each vertex (m).
type Sheet = (Mesh, Vec<[u32; 3]>, Vec<Vec2>);

/// The (u, v) coordinates of `g` laid into `plane` (the CLI's `sheet::place`, origin 0), the
/// mesh and its global chart.
fn place(g: GeneratedMesh, plane: Plane) -> Result<Sheet, WebError> {
    let coords = g
        .material
        .clone()
        .unwrap_or_else(|| g.positions.iter().map(|p| Vec2::new(p.x, p.y)).collect());
    let positions: Vec<Point3> = coords
        .iter()
        .map(|c| match plane {
            Plane::Xy => Point3::new(c.x, c.y, 0.0),
            Plane::Xz => Point3::new(c.x, 0.0, c.y),
        })
        .collect();
    let mesh = Mesh::try_new(positions, &g.faces)?;
    Ok((mesh, g.faces, coords))
}

/// The vertices with `keep(i, (u, v))`.
fn select(coords: &[Vec2], keep: impl Fn(usize, &Vec2) -> bool) -> Vec<VertexId> {
    (0..coords.len())
        .filter(|&i| keep(i, &coords[i]))
        .map(|i| VertexId(i as u32))
        .collect()
}

/// The vertex nearest to (u, v) = `target` (the CLI's `corners` selection).
fn nearest(coords: &[Vec2], target: Vec2) -> VertexId {
    let dist = |a: usize| (coords[a] - target).norm();
    let best = (0..coords.len()).min_by(|&a, &b| dist(a).total_cmp(&dist(b)));
    VertexId(best.unwrap_or(0) as u32)
}

/// A fixed pin group at rest.
fn fixed(name: &str, vertices: Vec<VertexId>) -> PinGroup {
    PinGroup {
        name: name.to_string(),
        vertices,
        motion: PinMotion::Fixed,
        clamp: false,
        target: PinTarget::Rest,
        ramp: None,
    }
}

/// Builds scene `name` with `segments` grid segments (None: the scene's own) and `material`
/// (None: the scene's own).
///
/// # Errors
/// [`WebError::UnknownScene`] for a name not in [`SCENES`]; [`WebError::Segments`] outside
/// 2..=80; the library's mesh, material and setup errors.
pub fn build(
    name: &str,
    segments: Option<usize>,
    material: Option<&MaterialChoice>,
) -> Result<Scene, WebError> {
    let Some((default_segments, default_material)) = defaults(name) else {
        return Err(WebError::UnknownScene {
            name: name.to_string(),
            known: SCENES.iter().map(|s| s.0).collect(),
        });
    };
    let seg = segments.unwrap_or(default_segments);
    if !(2..=80).contains(&seg) {
        return Err(WebError::Segments { segments: seg });
    }
    let material = material.unwrap_or(&default_material).material()?;
    let (size, plane) = match name {
        "flag" => (Vec2::new(1.5, 1.0), Plane::Xz),
        _ => (Vec2::new(1.0, 1.0), Plane::Xy),
    };
    let (mesh, faces, coords) = place(build::paper_grid(seg, Vec2::zeros(), size), plane)?;
    // Selections on (u, v) as the CLI's `select.rs` makes them (bbox = [0, size]).
    let tol = 1e-6 * size.amax();
    let (pins, mut loads, gusts) = match name {
        "stretch-release" => {
            let boundary = select(&coords, |i, _| {
                mesh.topology.is_boundary(VertexId(i as u32))
            });
            let c = Vec2::new(0.5, 0.5);
            let disc = select(&coords, |_, q| (q - c).norm() <= 0.1);
            (
                vec![fixed("pins[0] (boundary)", boundary)],
                vec![Load::Region {
                    name: "loads[0]".into(),
                    vertices: disc,
                    force: Vec3::new(0.0, 0.0, 0.03),
                    start: 0.0,
                    end: 1.5,
                }],
                vec![],
            )
        }
        "curtain" => {
            let mut v = vec![
                nearest(&coords, Vec2::new(0.0, size.y)),
                nearest(&coords, size),
            ];
            v.sort_unstable();
            v.dedup();
            (
                vec![fixed("pins[0] (corners top-left, top-right)", v)],
                vec![Load::Gravity {
                    acceleration: Vec3::new(0.0, 0.0, -9.81),
                }],
                vec![],
            )
        }
        "corner-hang" => (
            // expr = "hypot(u, v - 1) < 0.09": a 9 cm pinch at the top-left corner.
            vec![fixed(
                "pins[0] (predicate `hypot(u, v - 1) < 0.09`)",
                select(&coords, |_, q| q.x.hypot(q.y - 1.0) < 0.09),
            )],
            vec![Load::Gravity {
                acceleration: Vec3::new(0.0, 0.0, -9.81),
            }],
            vec![],
        ),
        _ => {
            // flag
            let left = select(&coords, |_, q| q.x <= tol);
            let gust = Gust {
                load: 0,
                base: Vec3::new(6.0, 0.5, 0.0),
                amplitude: Vec3::new(0.0, 2.0, 0.0),
                frequency: 1.5,
                drag: 0.3,
            };
            (
                vec![fixed("pins[0] (edge left)", left)],
                vec![Load::Wind {
                    velocity: gust.base,
                    drag: gust.drag,
                }],
                vec![gust],
            )
        }
    };
    let drag_load = loads.len();
    loads.push(dormant_drag());
    let options = SimOptions {
        chart: MaterialChart::Global(coords),
        dt: TimeStep::Stable { fraction: 0.5 },
        ..SimOptions::default()
    };
    let sim = Simulation::try_new(mesh, material, pins, loads, &options)?;
    Ok(Scene {
        sim,
        faces,
        gusts,
        drag_load,
    })
}

/// The drag load while nothing is dragged: a region load on vertex 0 with zero force and the
/// empty time window [0, 0), which the step skips (it adds nothing, not even +0.0).
#[must_use]
pub fn dormant_drag() -> Load {
    Load::Region {
        name: "mouse drag".into(),
        vertices: vec![VertexId(0)],
        force: Vec3::zeros(),
        start: 0.0,
        end: 0.0,
    }
}
