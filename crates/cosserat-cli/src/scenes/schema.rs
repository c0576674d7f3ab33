//! The scene schema: the serde types of what a user writes in a scene file (TOML).
//!
//! Every `Option` left out takes the default documented on it; [`super::resolve`] fills the
//! defaults in. Every table rejects unknown keys. `None` fields are not written: the TOML
//! serializer skips them.

use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, value::MapAccessDeserializer, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

#[cfg(doc)]
use cosserat::{
    geometry::MaterialChart, material::CosseratMaterial, mesh::build, sim::Load, sim::PinMotion,
};

#[cfg(doc)]
use super::predicate;

/// A scene file (TOML). Every `Option` left out takes the default documented on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name (default: the built-in's name or the file stem); names the run folder.
    pub name: Option<String>,
    /// One-line description.
    pub description: Option<String>,
    /// The sheet.
    pub mesh: MeshSpec,
    /// Material constants.
    #[serde(default)]
    pub material: MaterialSpec,
    /// Pinned vertex groups (default: none, a free sheet).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pins: Vec<PinSpec>,
    /// External loads (default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
    /// Probe points reported per frame in `metrics.csv` and in `summary.json` (default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<ProbeSpec>,
    /// The state at t = 0 (default: at rest, at the rest positions, pins at their targets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialSpec>,
    /// Rigid bodies the cloth meets (default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub colliders: Vec<ColliderSpec>,
    /// Self-contact of the cloth (default: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactSpec>,
    /// The drape test's measures (drape coefficient, folds) in `summary.json` (default: not
    /// measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drape: Option<DrapeSpec>,
    /// Time stepping.
    #[serde(default)]
    pub time: TimeSpec,
    /// What the run writes.
    #[serde(default)]
    pub output: OutputSpec,
}

/// Mesh generators (`mesh.generator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Generator {
    /// The paper's "union jack" grid, `segments` per side ([`build::paper_grid`]).
    Grid,
    /// Irregular valence 3–9 ([`build::irregular_square`]).
    Irregular,
    /// Hexagonal disc with `segments` rings ([`build::disk`]).
    Disk,
    /// Irregular disc at the resolution of `disk` with `segments` rings: the same vertex count
    /// and boundary circle, interior points jittered, Delaunay, valences 4–8
    /// ([`build::irregular_disk`]).
    IrregularDisk,
    /// Irregular square with a circular hole ([`build::square_with_hole`]).
    Hole,
}

/// Which plane a generated sheet lies in at rest (`mesh.plane`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Plane {
    /// (u, v) → (u, v, 0): horizontal (default).
    Xy,
    /// (u, v) → (u, 0, v): vertical, v up.
    Xz,
}

/// Material chart choice (`mesh.chart`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChartKind {
    /// `uv` when the mesh has one (u, v) per vertex (generators; files with texture
    /// coordinates), else `tangent` (default).
    Auto,
    /// [`MaterialChart::Global`] from the (u, v) coordinates.
    Uv,
    /// [`MaterialChart::Tangent`] charts of the rest shape.
    Tangent,
}

/// `[mesh]`: a generator or a file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Generator (exclusive with `file`).
    pub generator: Option<Generator>,
    /// OBJ or PLY file, relative to the scene file's folder (exclusive with `generator`).
    pub file: Option<String>,
    /// Segments per side (grid, irregular, hole) or rings (disk, irregular-disk: ≥ 2). Default
    /// 20; 1..=400. For grid and irregular: the segments along u.
    pub segments: Option<u32>,
    /// Segments along v of a grid or irregular sheet, 1..=400. Default `segments` (so that a
    /// `size = [1.0, 0.4]` sheet has square cells with `segments = 100, segments_v = 40`).
    pub segments_v: Option<u32>,
    /// Side lengths [u, v] in m of grid, irregular and hole sheets. Default [1, 1].
    pub size: Option<[f64; 2]>,
    /// Disc radius (m, disk and irregular-disk). Default 0.5.
    pub radius: Option<f64>,
    /// Hole radius (m, for a square of side `size[0]`). Default `0.2 * size[0]`.
    pub hole_radius: Option<f64>,
    /// Random seed (irregular, hole, irregular-disk). Default 1.
    pub seed: Option<u64>,
    /// Rest plane of a generated sheet. Default `xy`.
    pub plane: Option<Plane>,
    /// Translation (m) added to every rest position. Default [0, 0, 0].
    pub origin: Option<[f64; 3]>,
    /// Material chart. Default `auto`.
    pub chart: Option<ChartKind>,
}

/// `[material]`: a preset and/or explicit constants (explicit values override the preset).
///
/// Two kinds of material:
///
/// - **isotropic** (presets `paper-a`, `paper-b`, the default `paper-a`): `stretch` ζ, `bend`
///   ξ, `coupling` φ and the Poisson ratio `poisson` ν (default 1/3, the paper's law; any
///   −1 < ν < 1 uses ζ C_ν, ξ C_ν, φ C_ν with C_ν = (2ν/(1−ν)) A⊗A + 2 sym, so that μ_s = ζ,
///   Eh = 2(1+ν)ζ, D = 2ξ/(1−ν); see `cosserat::material`);
/// - **orthotropic** (a fabric preset, `cosserat materials` lists them, or any of the keys
///   `warp`, `tensile_warp`, `tensile_weft`, `shear`, `bend_warp`, `bend_weft`,
///   `bend_poisson`): warp and weft tensile stiffness, `poisson` = the warp Poisson ratio
///   ν_de, in-plane `shear` stiffness, warp and weft bending rigidity, `bend_poisson` (cross
///   term ν_b √(B_d B_e) and Huber twist (1−ν_b)√(B_d B_e)/2), `coupling` φ (Θ = φ C, the
///   paper's shape), along the 3-D `warp` direction projected into the rest sheet. `stretch`
///   and `bend` do not apply. Without a fabric preset, `tensile_warp`, `tensile_weft`,
///   `shear`, `bend_warp` and `bend_weft` are required.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Starting values: `paper-a` ((ζ, ξ, φ) = (1e-1, 1e-4, 1e-6),
    /// [`CosseratMaterial::paper_set_a`]), `paper-b` ((1e-2, 1e-5, 1e-7)) or a fabric
    /// (`denim`, `cotton`, `silk`, `polyester`, `wool`, `jersey`; `cosserat materials`).
    /// Default `paper-a`.
    pub preset: Option<String>,
    /// ζ (N/m), > 0. Isotropic only.
    pub stretch: Option<f64>,
    /// ξ (N·m), ≥ 0. Isotropic only.
    pub bend: Option<f64>,
    /// φ (N), |φ| < √(ζξ) or 0 (orthotropic: Θ = φ C, positive definite with Φ, Ψ).
    pub coupling: Option<f64>,
    /// ν, −1 < ν < 1: the isotropic Poisson ratio (default 1/3), or the warp Poisson ratio
    /// ν_de = −ε_weft/ε_warp under uniaxial warp stress of an orthotropic material (default:
    /// the fabric preset's, else 1/3).
    pub poisson: Option<f64>,
    /// Orthotropic: the warp direction `[x, y, z]` (any length > 0; default `[1, 0, 0]`),
    /// projected into the rest tangent plane at every vertex and face (refused where it is
    /// normal to the sheet).
    pub warp: Option<[f64; 3]>,
    /// Orthotropic: warp tensile stiffness E_d (N/m, uniaxial stress), > 0.
    pub tensile_warp: Option<f64>,
    /// Orthotropic: weft tensile stiffness E_e (N/m), > 0.
    pub tensile_weft: Option<f64>,
    /// Orthotropic: in-plane shear stiffness G (N/m, N^de = G γ), > 0.
    pub shear: Option<f64>,
    /// Orthotropic: warp bending rigidity B_d (N·m, cylindrical bend along the warp), > 0.
    pub bend_warp: Option<f64>,
    /// Orthotropic: weft bending rigidity B_e (N·m), > 0.
    pub bend_weft: Option<f64>,
    /// Orthotropic: the bending Poisson ratio ν_b (default: the preset's, else `poisson`).
    pub bend_poisson: Option<f64>,
    /// μ (kg/m²), > 0. Default 1 (a fabric preset: its areal density).
    pub density: Option<f64>,
    /// ϱ (kg/(m²·s)), ≥ 0. Default 0.
    pub damping: Option<f64>,
    /// The fold barrier (docs/method.md §3.5): keeps a vertex's cell from folding flat where
    /// the cloth folds tighter than the mesh resolves (it acts only there). Default `true`;
    /// `false` gives the model without it, where such a fold ends the run with "surface
    /// collapsed".
    pub fold_barrier: Option<bool>,
    /// Where the stretching energy is evaluated (docs/method.md §3.6): `"faces"` (the P1
    /// constant-strain faces, the default) or `"jet"` (the vertex strains of the jet, which
    /// do not lock on folds and wrinkles of unaligned meshes).
    pub membrane: Option<String>,
    /// With `membrane = "jet"`: the share β of the stretching stiffness left on the P1 faces,
    /// 0 ≤ β < 1 (default 0).
    pub membrane_faces: Option<f64>,
}

/// `[[pins]]`: a vertex selection, its target, the ramp to it, and its prescribed motion.
///
/// Where a pinned vertex with rest position p₀ is at time t: its anchor
/// a(t) = p₀ + ρ(t) (q − p₀) moved by the motion, p(t) = motion(a(t), t), with q its `target`
/// (default p₀) and ρ the `ramp` (default: none, ρ = 1 from t = 0, so the vertex starts at q).
///
/// In TOML the selection is tagged by `select` and takes that selector's keys in the same table:
/// `select = "edge"` with `edge = "top"`, `select = "corners"` with `which = [...]`, and so on
/// (see [`Selection`]). A key of another selector is an unknown key, a missing one is required.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(into = "PinToml")]
pub struct PinSpec {
    /// Name in messages. Default `pins[k] (SELECTION)`.
    pub name: Option<String>,
    /// The vertices.
    pub select: Selection,
    /// Motion. Default `{ kind = "fixed" }`.
    pub motion: Option<MotionSpec>,
    /// Clamp: also hold the sheet's slope along the group's boundary edges (both ends in the
    /// group), e.g. `select = "boundary"` with `clamp = true` for a clamped plate. Default
    /// false (a pinned edge turns freely: simply supported). Not with a `rotation` motion, nor
    /// with a target that is not a translation (a `scale` other than 1, a `file` that reshapes).
    pub clamp: Option<bool>,
    /// Where the group is held, instead of its rest positions ([`TargetSpec`]), e.g.
    /// `target = { scale = [1.05, 1.05, 1.0] }` (pre-stretch about the sheet's centre). Default:
    /// the rest positions.
    pub target: Option<TargetSpec>,
    /// The ramp from the rest positions to `target` ([`RampSpec`]), e.g.
    /// `ramp = { duration = 0.5 }`. Default: none, the group is at its target from t = 0.
    pub ramp: Option<RampSpec>,
}

/// `pins[].target`: the target q (m) of each vertex of the group, from its rest position p₀.
///
/// Either a map, q = c + S (p₀ − c) + d with S = diag(`scale`), c = `center`, d = `offset`
/// (each key optional), or `file`: a mesh file of the sheet in another shape, q = that file's
/// position of the vertex. Not both.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// Per-axis scale factors [S_x, S_y, S_z] (dimensionless), each > 0. Default [1, 1, 1].
    pub scale: Option<[f64; 3]>,
    /// Centre c of the scaling (m). Default: the centre of the sheet's rest bounding box.
    pub center: Option<[f64; 3]>,
    /// Offset d (m), added after the scaling. Default [0, 0, 0].
    pub offset: Option<[f64; 3]>,
    /// OBJ or PLY file (relative to the scene file's folder) with the sheet's vertices and
    /// faces in the same order as the scene's mesh (e.g. a frame `frames/*.ply` of a run of
    /// this scene); positions in m, in the simulation's frame (`mesh.origin` is not added).
    pub file: Option<String>,
}

/// The shape of a ramp (`pins[].ramp.shape`), ρ(τ) with τ = t / duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RampShapeSpec {
    /// ρ = τ (a velocity jump at both ends).
    Linear,
    /// ρ = 3τ² − 2τ³ (zero velocity at both ends; default).
    Smoothstep,
}

/// `pins[].ramp`: move from the rest positions to the target over `duration` seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RampSpec {
    /// Ramp time (s), > 0.
    pub duration: f64,
    /// Shape. Default `smoothstep`.
    pub shape: Option<RampShapeSpec>,
}

/// `[initial]`: the state at t = 0 (positions and velocities of the free vertices; pinned
/// vertices start at their pin position with their pin's velocity whatever is given here).
///
/// Positions from one of: `file` (a mesh file of the sheet in another shape), `position` (one
/// expression per coordinate), or the map r = c + S (X − c) + d of the rest position X
/// (`scale`, `center`, `offset`; default the identity). Velocities
/// v = `velocity` + `angular_velocity` × (r − c). The stable step is estimated at this state.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// OBJ or PLY file (relative to the scene file's folder) with the same vertex count and the
    /// same faces, in the same order, as the scene's sheet (e.g. a frame `frames/*.ply` of an
    /// earlier run); positions in m, in the simulation's frame (`mesh.origin` is not added).
    pub file: Option<String>,
    /// Per-coordinate expressions `[x′, y′, z′]` (m) of the rest position `x y z` (m), the
    /// selection coordinates `u v` and the index `i` ([`super::predicate::Expr`]), e.g.
    /// `["x", "y", "0.01 * x * (1 - x)"]`.
    pub position: Option<[String; 3]>,
    /// Per-axis scale factors [S_x, S_y, S_z] (dimensionless), each > 0. Default [1, 1, 1].
    pub scale: Option<[f64; 3]>,
    /// Centre c (m) of the scaling and of the angular velocity. Default: the centre of the
    /// sheet's rest bounding box.
    pub center: Option<[f64; 3]>,
    /// Offset d (m), added after the scaling. Default [0, 0, 0].
    pub offset: Option<[f64; 3]>,
    /// Uniform velocity (m/s). Default [0, 0, 0].
    pub velocity: Option<[f64; 3]>,
    /// Angular velocity vector ω (rad/s) about `center`, added as ω × (r − c). Default
    /// [0, 0, 0].
    pub angular_velocity: Option<[f64; 3]>,
}

/// How a pin group picks its vertices (`pins[].select` and the keys of that selector).
#[derive(Debug, Clone, PartialEq)]
pub enum Selection {
    /// `select = "boundary"`: every boundary vertex.
    Boundary,
    /// `select = "corners"`: the vertices nearest to the named corners of the (u, v) bounding
    /// box.
    Corners {
        /// `which`: the corners, at least one.
        which: Vec<Corner>,
    },
    /// `select = "edge"`: the vertices on one side of the (u, v) bounding box.
    Edge {
        /// `edge`: the side.
        edge: Side,
    },
    /// `select = "indices"`: explicit vertex indices.
    Indices {
        /// `indices`: 0-based vertex indices.
        indices: Vec<u64>,
    },
    /// `select = "predicate"`: the vertices for which `expr` holds ([`predicate`]).
    Predicate {
        /// `expr`: the condition.
        expr: String,
    },
    /// `select = "all"`: every vertex.
    All,
}

/// Corners of the (u, v) bounding box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Corner {
    /// (u_min, v_max).
    TopLeft,
    /// (u_max, v_max).
    TopRight,
    /// (u_min, v_min).
    BottomLeft,
    /// (u_max, v_min).
    BottomRight,
}

/// Sides of the (u, v) bounding box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// v = v_max.
    Top,
    /// v = v_min.
    Bottom,
    /// u = u_min.
    Left,
    /// u = u_max.
    Right,
}

/// The tag of a [`Selection`] (`pins[].select`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum Selector {
    Boundary,
    Corners,
    Edge,
    Indices,
    Predicate,
    All,
}

/// The TOML table of a [`PinSpec`]: every key of every selector, as written.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PinToml {
    name: Option<String>,
    select: Selector,
    which: Option<Vec<Corner>>,
    edge: Option<Side>,
    indices: Option<Vec<u64>>,
    expr: Option<String>,
    motion: Option<MotionSpec>,
    clamp: Option<bool>,
    target: Option<TargetSpec>,
    ramp: Option<RampSpec>,
}

impl From<PinSpec> for PinToml {
    fn from(p: PinSpec) -> Self {
        let mut t = PinToml {
            name: p.name,
            select: Selector::All,
            which: None,
            edge: None,
            indices: None,
            expr: None,
            motion: p.motion,
            clamp: p.clamp,
            target: p.target,
            ramp: p.ramp,
        };
        t.select = match p.select {
            Selection::Boundary => Selector::Boundary,
            Selection::All => Selector::All,
            Selection::Corners { which } => {
                t.which = Some(which);
                Selector::Corners
            }
            Selection::Edge { edge } => {
                t.edge = Some(edge);
                Selector::Edge
            }
            Selection::Indices { indices } => {
                t.indices = Some(indices);
                Selector::Indices
            }
            Selection::Predicate { expr } => {
                t.expr = Some(expr);
                Selector::Predicate
            }
        };
        t
    }
}

impl<'de> FromTable<'de> for PinSpec {
    type Table = PinToml;

    fn from_table<E: de::Error>(t: PinToml) -> Result<Self, E> {
        let given = [
            ("which", t.which.is_some()),
            ("edge", t.edge.is_some()),
            ("indices", t.indices.is_some()),
            ("expr", t.expr.is_some()),
        ];
        let (select, key) = match t.select {
            Selector::Boundary => (Some(Selection::Boundary), None),
            Selector::All => (Some(Selection::All), None),
            Selector::Corners => (
                t.which.map(|which| Selection::Corners { which }),
                Some("which"),
            ),
            Selector::Edge => (t.edge.map(|edge| Selection::Edge { edge }), Some("edge")),
            Selector::Indices => (
                t.indices.map(|indices| Selection::Indices { indices }),
                Some("indices"),
            ),
            Selector::Predicate => (
                t.expr.map(|expr| Selection::Predicate { expr }),
                Some("expr"),
            ),
        };
        let kind = format!("select = \"{}\"", selector_name(t.select));
        let takes: Vec<&str> = ["name", "select"]
            .into_iter()
            .chain(key)
            .chain(["motion", "clamp", "target", "ramp"])
            .collect();
        only_keys(&kind, &takes, &given)?;
        let select = select.ok_or_else(|| required(key.unwrap_or_default(), &kind))?;
        Ok(PinSpec {
            name: t.name,
            select,
            motion: t.motion,
            clamp: t.clamp,
            target: t.target,
            ramp: t.ramp,
        })
    }
}

impl<'de> Deserialize<'de> for PinSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        deserialize_table(d)
    }
}

fn selector_name(s: Selector) -> &'static str {
    match s {
        Selector::Boundary => "boundary",
        Selector::Corners => "corners",
        Selector::Edge => "edge",
        Selector::Indices => "indices",
        Selector::Predicate => "predicate",
        Selector::All => "all",
    }
}

/// `pins[].motion`, tagged by `kind`; positions are relative to each vertex's rest position
/// p₀ ([`PinMotion`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MotionSpec {
    /// p(t) = p₀.
    Fixed,
    /// p(t) = p₀ + v t.
    Linear {
        /// v (m/s).
        velocity: [f64; 3],
    },
    /// p(t) = p₀ + A sin(2π f t).
    Sinusoidal {
        /// A (m).
        amplitude: [f64; 3],
        /// f (Hz), ≥ 0.
        frequency: f64,
    },
    /// Rotation about `center` and `axis` at ω rad/s.
    Rotation {
        /// Centre (m).
        center: [f64; 3],
        /// Axis, non-zero.
        axis: [f64; 3],
        /// ω (rad/s).
        angular_velocity: f64,
    },
}

/// `colliders[].shape`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ColliderShapeKind {
    /// The half-space below the plane through `center` with normal R ẑ (a ground).
    Plane,
    /// A ball (`radius`).
    Sphere,
    /// A box (`half_extents` or `size`).
    Box,
    /// A capsule along the body z axis (`radius`, `half_length` or `height`).
    Capsule,
    /// A solid cylinder along the body z axis, a disc when thin (`radius`, `half_length` or
    /// `height`).
    Cylinder,
    /// A closed triangle mesh from an OBJ or PLY `file`.
    Mesh,
}

/// A rotation (degrees): `{ axis = [x, y, z], angle = deg }` or `{ euler = [rx, ry, rz] }`
/// (rotation about x, then y, then z, fixed axes).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotationSpec {
    /// Rotation axis (non-zero; with `angle`).
    pub axis: Option<[f64; 3]>,
    /// Angle about `axis` (degrees).
    pub angle: Option<f64>,
    /// Euler angles (degrees) about x, y, z, applied in that order about the fixed axes.
    pub euler: Option<[f64; 3]>,
}

/// `colliders[].keyframes[]`: the pose at a time (translation interpolated linearly, rotation
/// by slerp; held before the first and after the last key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KeyframeSpec {
    /// Time (s), strictly increasing along the list.
    pub time: f64,
    /// Body origin (m). Default: the collider's `center`.
    pub position: Option<[f64; 3]>,
    /// Rotation. Default: the collider's `rotation`.
    pub rotation: Option<RotationSpec>,
}

/// `[[colliders]]`: a rigid body (shapes in their body frame, placed by `center` and
/// `rotation`; z is up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ColliderSpec {
    /// The shape.
    pub shape: ColliderShapeKind,
    /// `mesh`: OBJ or PLY file, relative to the scene file's folder; closed, outward-oriented,
    /// not self-intersecting.
    pub file: Option<String>,
    /// Body origin at t = 0 (m; alias `position`). Default [0, 0, 0].
    #[serde(alias = "position")]
    pub center: Option<[f64; 3]>,
    /// Body rotation at t = 0. Default none.
    pub rotation: Option<RotationSpec>,
    /// `sphere`, `capsule`, `cylinder`: radius (m, > 0).
    pub radius: Option<f64>,
    /// `box`: half extents (m, > 0; exclusive with `size`).
    pub half_extents: Option<[f64; 3]>,
    /// `box`: full extents (m, > 0; exclusive with `half_extents`).
    pub size: Option<[f64; 3]>,
    /// `capsule`, `cylinder`: half the axis length (m; > 0 for a cylinder, ≥ 0 for a capsule;
    /// exclusive with `height`).
    pub half_length: Option<f64>,
    /// `capsule`, `cylinder`: the axis length 2 × `half_length` (m; for a capsule without its
    /// caps).
    pub height: Option<f64>,
    /// `mesh`: uniform scale applied to the file's coordinates. Default 1.
    pub scale: Option<f64>,
    /// Contact thickness (m, > 0): the distance the cloth keeps from the surface. Default
    /// 0.002.
    pub thickness: Option<f64>,
    /// Coulomb friction μ for both the static and the kinetic coefficient (≥ 0; exclusive with
    /// `static_friction`/`kinetic_friction`). Default 0.
    pub friction: Option<f64>,
    /// Static friction μ_s (≥ 0). Default `kinetic_friction`, else 0.
    pub static_friction: Option<f64>,
    /// Kinetic friction μ_k (≥ 0). Default `static_friction`, else 0.
    pub kinetic_friction: Option<f64>,
    /// Constant velocity of the body origin (m/s). Default none (static).
    pub velocity: Option<[f64; 3]>,
    /// Constant angular velocity about the body origin (rad/s, world axes). Default none.
    pub angular_velocity: Option<[f64; 3]>,
    /// Keyframed poses (exclusive with `velocity`/`angular_velocity`).
    pub keyframes: Option<Vec<KeyframeSpec>>,
}

/// `[contact]`: the cloth's contact with itself.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// Self-contact on (`self = true`). Default false.
    #[serde(rename = "self")]
    pub self_contact: Option<bool>,
    /// Self-contact thickness (m, > 0). Default 0.002.
    pub thickness: Option<f64>,
    /// Friction μ between layers (both coefficients; exclusive with the two below). Default 0.
    pub friction: Option<f64>,
    /// Static friction μ_s between layers. Default `kinetic_friction`, else 0.
    pub static_friction: Option<f64>,
    /// Kinetic friction μ_k between layers. Default `static_friction`, else 0.
    pub kinetic_friction: Option<f64>,
}

/// `[drape]`: measure the drape coefficient DC = (A_s − A_d)/(A_D − A_d) and the folds of the
/// final state (`cosserat::experiments::drape`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrapeSpec {
    /// Pedestal radius R_d (m, > 0); A_d = π R_d².
    pub pedestal_radius: f64,
    /// Pedestal centre (x, y) (m). Default [0, 0].
    pub center: Option<[f64; 2]>,
    /// Specimen area A_D (m²). Default: the sheet's rest area.
    pub specimen_area: Option<f64>,
    /// Raster cell (m, > 0). Default R_D/1000 with R_D = √(A_D/π).
    pub cell: Option<f64>,
    /// Smoothing of r(θ): Gaussian standard deviation (degrees, ≥ 0). Default 3.
    pub smoothing: Option<f64>,
    /// Minimum prominence of a fold (m, ≥ 0). Default R_D/150.
    pub prominence: Option<f64>,
}

/// `[[loads]]`, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LoadSpec {
    /// Body force per unit mass.
    Gravity {
        /// Acceleration (m/s²). Default [0, 0, −9.81].
        g: Option<[f64; 3]>,
        /// Ramp time T (s, > 0): gravity grows as g ρ(t/T), ρ(τ) = 3τ² − 2τ³, from 0 at t = 0
        /// to g at t = T (a slow, quasi-static settling instead of a drop). Runs only: a
        /// static solve takes the full g. Default: none, the full g from t = 0.
        ramp: Option<f64>,
    },
    /// A total force spread over a vertex set in proportion to rest area, for
    /// `start ≤ t < end`. The set is a disc (`center`, `radius` in (u, v)), `indices`, or `expr`.
    Region {
        /// Name in messages.
        name: Option<String>,
        /// Disc centre in (u, v).
        center: Option<[f64; 2]>,
        /// Disc radius (m).
        radius: Option<f64>,
        /// Vertex indices.
        indices: Option<Vec<u64>>,
        /// Condition ([`predicate`]).
        expr: Option<String>,
        /// Total force (N).
        force: [f64; 3],
        /// Start time (s), ≥ 0. Default 0.
        start: Option<f64>,
        /// End time (s), > start. Default: never ends.
        end: Option<f64>,
    },
    /// Drag of the sheet's normal motion relative to a wind ([`Load::Wind`]), optionally
    /// gusting: w(t) = w + g sin(2π f t).
    Wind {
        /// w (m/s).
        velocity: [f64; 3],
        /// Drag coefficient k (kg/(m² s)), ≥ 0.
        drag: f64,
        /// Gust amplitude vector g (m/s). Default [0, 0, 0] (steady).
        gust: Option<[f64; 3]>,
        /// Gust frequency f (Hz), ≥ 0. Default 0.5.
        gust_frequency: Option<f64>,
    },
    /// The aerodynamic forces of a wind field ([`cosserat::sim::Air`]): pressure (drag and
    /// lift) and skin friction, quadratic in the relative velocity, in a wind that may gust
    /// (a gust travelling downstream with the mean wind) and be turbulent (modes frozen into
    /// the mean flow).
    Air {
        /// Mean wind velocity U (m/s). Default [0, 0, 0] (still air).
        velocity: Option<[f64; 3]>,
        /// Gust amplitude vector g (m/s): U + g sin(2π f t) at the origin, arriving
        /// downstream with the wind. Default [0, 0, 0].
        gust: Option<[f64; 3]>,
        /// Gust frequency f (Hz), ≥ 0. Default 0.5.
        gust_frequency: Option<f64>,
        /// Turbulence intensity (rms of one velocity component over |U|), ≥ 0. Default 0.
        turbulence: Option<f64>,
        /// Size of the energetic eddies ℓ (m, > 0): wavelengths from 4ℓ to ℓ/4. Default 0.5.
        turbulence_scale: Option<f64>,
        /// Number of turbulent modes, 1–256. Default 24.
        turbulence_modes: Option<u64>,
        /// Seed of the turbulent modes. Default 1.
        seed: Option<u64>,
        /// Air density ρ (kg/m³), ≥ 0. Default 1.2.
        density: Option<f64>,
        /// Normal-force coefficient C_N, ≥ 0. Default 1.17 (a square plate broadside to the
        /// flow, Hoerner 1965).
        normal: Option<f64>,
        /// Skin-friction coefficient C_f of both faces together, ≥ 0. Default 0.01.
        friction: Option<f64>,
    },
}

/// `[[probes]]`: a named point of the sheet whose displacement a run reports.
///
/// Exactly one of `point`, `position` and `vertex` places it; it is resolved once, at rest, to
/// one vertex (the nearest one for `point` and `position`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    /// Name, unique among the probes; letters, digits, `_` and `-` only (it is part of the
    /// `metrics.csv` column names `probe_NAME_x`, `_y`, `_z`).
    pub name: String,
    /// Selection coordinates (u, v) (see [`super`], "Selection coordinates"): the nearest vertex.
    pub point: Option<[f64; 2]>,
    /// Rest position (x, y, z) in m: the nearest rest vertex.
    pub position: Option<[f64; 3]>,
    /// 0-based vertex index.
    pub vertex: Option<u64>,
}

/// `time.until_rest`: stop the run early once the sheet is at rest (dynamic relaxation).
///
/// Checked at every output frame after the first step: the run stops when the relative force
/// residual ‖F_int + F_ext‖ / ‖F_ext‖ over the free vertices is below `residual` **and** the
/// largest free-vertex speed is below `speed`. `time.duration` stays the upper limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UntilRestSpec {
    /// Relative force residual threshold (dimensionless; the absolute ‖F_int‖ in N for an
    /// unloaded sheet), > 0. Default 1e-6.
    pub residual: Option<f64>,
    /// Speed threshold (m/s), > 0. Default 1e-8.
    pub speed: Option<f64>,
}

/// How each step advances the state (`time.integrator`; [`cosserat::sim::Integrator`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Symplectic Euler with implicit damping (the paper's eq 29), limited by the stable dt
    /// (default).
    Explicit,
    /// An implicit scheme (`time.scheme`): one Newton solve of the incremental potential per
    /// step, any dt.
    Implicit,
    /// Quasi-static: each step is the static equilibrium at that step's end time (loads and
    /// pin motions at that time); velocities are zero.
    Static,
}

impl IntegratorKind {
    /// The name written in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Explicit => "explicit",
            Self::Implicit => "implicit",
            Self::Static => "static",
        }
    }
}

/// The implicit schemes (`time.scheme`; [`cosserat::sim::ImplicitScheme`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SchemeKind {
    /// Backward Euler: first order, dissipative (default).
    BackwardEuler,
    /// BDF2: second order, much less numerical damping (its first step is backward Euler).
    Bdf2,
}

/// The linear solver of each Newton direction (`time.newton.linear`;
/// [`cosserat::sim::LinearSolver`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LinearKind {
    /// Sparse Cholesky of the whole stiffness model, every iteration (the default under
    /// `stress = "full"`).
    Direct,
    /// Conjugate gradients preconditioned by an earlier iterate's Cholesky of the whole model
    /// (static default).
    LaggedDirect,
    /// Conjugate gradients preconditioned by an earlier iterate's Cholesky of the membrane part
    /// (implicit default).
    MembraneCholesky,
    /// Conjugate gradients preconditioned by the 3×3 diagonal blocks.
    BlockJacobi,
}

/// `[time.newton]`: the Newton solver of the implicit and static integrators
/// ([`cosserat::sim::NewtonOptions`]; defaults: `NewtonOptions::implicit()` for implicit steps,
/// `NewtonOptions::default()` for static solves; docs/method.md §5.1 has the measurements).
///
/// A solve has converged when the relative residual ‖∇G‖ / f_ref ≤ `tolerance`, or when the
/// last accepted update moved no vertex by more than `step_tolerance` × the mean rest edge
/// length.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewtonSpec {
    /// Relative residual tolerance, > 0. Default 1e-4 (implicit), 1e-8 (static).
    pub tolerance: Option<f64>,
    /// Step tolerance (fraction of the mean rest edge length), ≥ 0 (0: residual test only).
    /// Default 1e-7 (implicit), 1e-9 (static).
    pub step_tolerance: Option<f64>,
    /// Newton iterations per solve before it fails, ≥ 1. Default 50.
    pub max_iterations: Option<u32>,
    /// Linear solver. Default `membrane-cholesky` (implicit), `lagged-direct` (static; `direct`
    /// with `stress = "full"`).
    pub linear: Option<LinearKind>,
    /// CG iterations per direction (all but `direct`), ≥ 1. Default 200.
    pub max_linear_iterations: Option<u32>,
    /// The largest relative residual of a direction's CG solve (all but `direct`), in (0, 1):
    /// CG stops at min(this, √(relative Newton residual)). Default 0.01.
    pub linear_tolerance: Option<f64>,
    /// The membrane's stress stiffness in the Newton model. Default `positive-part`.
    pub stress: Option<StressKind>,
}

/// The membrane stress stiffness of the Newton model (`time.newton.stress`;
/// [`cosserat::sim::StressStiffness`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StressKind {
    /// The positive part of each face's stress (positive semi-definite; every linear solver).
    PositivePart,
    /// The exact geometric stiffness, compression included (indefinite past buckling; needs
    /// `linear = "direct"`): static solves that must find wrinkles or buckles converge
    /// quadratically and stop only at a minimum.
    Full,
}

/// `[time]`.
///
/// The keys of one integrator are refused with another: `substep` and `stability_check` are
/// explicit-only; `scheme` and `adaptive` implicit-only; `[time.newton]` implicit and static.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// How each step advances the state. Default `explicit`.
    pub integrator: Option<IntegratorKind>,
    /// Step (s), > 0. Default (explicit): half the estimated critical step, rounded down to a
    /// round number (`cosserat::sim::NICE_MANTISSAS` × 10^k;
    /// [`cosserat::sim::TimeStep::Stable`]); implicit and static (no stability limit, no
    /// estimate): 1/60 s.
    pub dt: Option<f64>,
    /// Simulated time (s), > 0. Default 2.
    pub duration: Option<f64>,
    /// Explicit only: sub-step when dt is above the stable estimate instead of refusing.
    /// Default false.
    pub substep: Option<bool>,
    /// Explicit only: check dt against the stable estimate. Default true. `false` is the
    /// documented override for reproducing unstable runs: the run then blows up, and says so
    /// in `summary.json`.
    pub stability_check: Option<bool>,
    /// Implicit only: the scheme. Default `backward-euler`.
    pub scheme: Option<SchemeKind>,
    /// Implicit only: retry a step whose Newton solve fails as two half steps (recursively,
    /// at most `cosserat::sim::MAX_STEP_HALVINGS` levels). Default false.
    pub adaptive: Option<bool>,
    /// Implicit and static: the Newton solver ([`NewtonSpec`]).
    pub newton: Option<NewtonSpec>,
    /// Stop early at rest, e.g. `until_rest = { residual = 1e-6, speed = 1e-8 }`
    /// ([`UntilRestSpec`]). Default: off, the run lasts `duration`.
    pub until_rest: Option<UntilRestSpec>,
}

/// Per-frame mesh file format (`output.frames`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrameFormat {
    /// Positions only.
    Obj,
    /// Binary PLY with per-vertex fields (default).
    Ply,
    /// No mesh frames.
    None,
}

/// Per-vertex field (`output.field`, PNG colours).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Field {
    /// Total energy density W (J/m², default).
    Energy,
    /// Stretch energy density.
    Stretch,
    /// Bend energy density.
    Bend,
    /// Coupling energy density.
    Coupling,
    /// Smaller principal curvature (1/m).
    K1,
    /// Larger principal curvature (1/m).
    K2,
    /// Mean curvature H = (k1 + k2)/2 (1/m).
    Mean,
    /// Speed |v| (m/s).
    Speed,
    /// Distance from rest (m).
    Displacement,
    /// Plain shaded surface.
    None,
}

/// Camera direction (`output.view`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum View {
    /// 3/4 view from above (default).
    Iso,
    /// Straight down −z, orthographic.
    Top,
    /// From −y, slightly above.
    Front,
    /// From +x, slightly above.
    Side,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output interval in simulated seconds (exclusive with `every`). Default duration/60.
    pub interval: Option<f64>,
    /// Output interval in steps, ≥ 1 (exclusive with `interval`).
    pub every: Option<u64>,
    /// Mesh frames. Default `ply`.
    pub frames: Option<FrameFormat>,
    /// PNG frames. Default true.
    pub png: Option<bool>,
    /// Animated GIF. Default true.
    pub gif: Option<bool>,
    /// `animation.glb`: the run as glTF 2.0 (the sheet with one morph target per frame, a
    /// weights animation, `COLOR_0` of `field`; +z up written as glTF's +y up). Default true.
    pub gltf: Option<bool>,
    /// Draw the triangle edges over the PNG frames and the GIF. Default false.
    pub wireframe: Option<bool>,
    /// Colour field. Default `energy`.
    pub field: Option<Field>,
    /// Fixed colour range [low, high]; default: 0 (or −m) to the 99th percentile m of the
    /// field over the whole run.
    pub range: Option<[f64; 2]>,
    /// Image width (px), 16..=4096. Default 480.
    pub width: Option<u32>,
    /// Image height (px), 16..=4096. Default 360.
    pub height: Option<u32>,
    /// Camera direction. Default `iso`.
    pub view: Option<View>,
    /// Explicit camera direction (from the target towards the eye), overrides `view`.
    pub view_dir: Option<[f64; 3]>,
    /// Refit the camera to every frame (for sheets that travel) instead of framing the whole
    /// run once. Default false.
    pub follow: Option<bool>,
    /// Write `checkpoint.bin` (what `cosserat run --resume DIR` continues from) after every
    /// this many steps; 0 turns checkpoints off. Default: `every` (a checkpoint at every
    /// output frame).
    pub checkpoint_interval: Option<u64>,
}

// ---------------------------------------------------------------------------------------------
// Tables whose kind decides their keys
// ---------------------------------------------------------------------------------------------

/// A schema type read from a flat TOML table ([`FromTable::Table`], every key of every kind)
/// and then checked: the keys the chosen kind does not take are unknown, the ones it needs are
/// required.
trait FromTable<'de>: Sized {
    /// The table as written.
    type Table: Deserialize<'de>;
    /// The checked value; errors from [`only_keys`] and [`required`].
    fn from_table<E: de::Error>(table: Self::Table) -> Result<Self, E>;
}

/// Deserializes a [`FromTable`] type. The check runs inside the table's own visit, so that its
/// errors carry the table's span (and so its key path), and the table's values keep theirs.
fn deserialize_table<'de, T: FromTable<'de>, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    struct TableVisitor<T>(PhantomData<T>);
    impl<'de, T: FromTable<'de>> Visitor<'de> for TableVisitor<T> {
        type Value = T;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("a table")
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::from_table(T::Table::deserialize(MapAccessDeserializer::new(map))?)
        }
    }
    d.deserialize_map(TableVisitor(PhantomData))
}

/// Refuses every `given` key that is set but not in `takes` (the keys of `kind`), as serde's
/// unknown-field error (which [`super::parse_scene`] reports at the key's path).
fn only_keys<E: de::Error>(kind: &str, takes: &[&str], given: &[(&str, bool)]) -> Result<(), E> {
    match given.iter().find(|(key, set)| *set && !takes.contains(key)) {
        Some((key, _)) => {
            let keys: Vec<String> = takes.iter().map(|k| format!("`{k}`")).collect();
            Err(E::custom(format_args!(
                "unknown field `{key}`, expected {} (the keys of {kind})",
                keys.join(", ")
            )))
        }
        None => Ok(()),
    }
}

/// Key `key` is missing for `kind`, as serde's missing-field error (which
/// [`super::parse_scene`] reports at the key's path).
fn required<E: de::Error>(key: &str, kind: &str) -> E {
    E::custom(format_args!("missing field `{key}`, required for {kind}"))
}
