//! Scenes: the TOML schema, its validation and resolution into a [`Simulation`], and the
//! registry of built-in scenes.
//!
//! A scene file has the tables `[mesh]` (required), `[material]`, `[[pins]]`, `[[loads]]`,
//! `[time]` and `[output]`; every table rejects unknown keys, and every value is checked, so
//! a mistake is reported with its key path (`material.density: must be > 0, got -1`). The
//! built-in scenes in `builtin/*.toml` are complete, commented examples of the schema; a
//! resolved scene (all defaults filled in, as written to `scene.toml` in a run folder) parses
//! back to the same simulation.
//!
//! # Selection coordinates
//!
//! Pins and region loads select vertices in the sheet's 2-D coordinates (u, v): the material
//! coordinates of generated meshes (for `grid`, `irregular` and `hole`, u ∈ [0, size₀] and
//! v ∈ [0, size₁]; for `disk`, centred at the origin), or a mesh file's texture coordinates
//! when the chart is `uv`; otherwise the rest (x, y). "top" is the largest v, "right" the
//! largest u. Predicates also see the rest position x, y, z and the index i.
//!
//! # Units
//! SI throughout: metres, seconds, kilograms; see [`cosserat::material`] for the moduli.

pub mod predicate;

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

use cosserat::geometry::MaterialChart;
use cosserat::material::CosseratMaterial;
use cosserat::mesh::build;
use cosserat::sim::{Load, PinGroup, PinMotion, SimOptions, Simulation, Subject, TimeStep};
use cosserat::SimError;
use cosserat::{Mesh, Point3, Vec2, Vec3, VertexId};
use serde::{Deserialize, Serialize};

use predicate::{Predicate, Vars};

// ---------------------------------------------------------------------------------------------
// Errors
// ---------------------------------------------------------------------------------------------

/// What kind of scene problem a [`SceneError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// Not valid TOML.
    Syntax,
    /// A key the schema does not have.
    UnknownKey,
    /// A value of the wrong type, out of range, non-finite, or a bad combination.
    Invalid,
    /// The mesh file could not be read or is not a valid mesh.
    MeshFile,
    /// The library refused to build the simulation (e.g. dt above the stable limit).
    Setup,
}

/// A scene that cannot be used, with the key path of the offending value.
///
/// Displays as `PATH: MESSAGE` (or just `MESSAGE` at the top level), e.g.
/// `material.density: must be > 0, got -1`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The kind of problem.
    pub kind: SceneErrorKind,
    /// Key path, e.g. `pins[0].motion.frequency`; empty for the whole file.
    pub path: String,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

fn invalid(path: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError {
        kind: SceneErrorKind::Invalid,
        path: path.into(),
        message: message.into(),
    }
}

// ---------------------------------------------------------------------------------------------
// Schema
// ---------------------------------------------------------------------------------------------

/// A scene file (TOML). Every `Option` left out takes the default documented on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name (default: the built-in's name or the file stem); names the run folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One-line description.
    #[serde(skip_serializing_if = "Option::is_none")]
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
    #[serde(skip_serializing_if = "Option::is_none")]
    pub generator: Option<Generator>,
    /// OBJ or PLY file, relative to the scene file's folder (exclusive with `generator`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Segments per side (grid, irregular, hole) or rings (disk). Default 20; 1..=400.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub segments: Option<u32>,
    /// Side lengths [u, v] in m of grid, irregular and hole sheets. Default [1, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size: Option<[f64; 2]>,
    /// Disc radius (m). Default 0.5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Hole radius (m, for a square of side `size[0]`). Default `0.2 * size[0]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hole_radius: Option<f64>,
    /// Random seed (irregular, hole). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Rest plane of a generated sheet. Default `xy`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane: Option<Plane>,
    /// Translation (m) added to every rest position. Default [0, 0, 0].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 3]>,
    /// Material chart. Default `auto`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chart: Option<ChartKind>,
}

/// Named material constant sets (`material.preset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// (ζ, ξ, φ) = (1e-1, 1e-4, 1e-6), [`CosseratMaterial::paper_set_a`].
    PaperA,
    /// (ζ, ξ, φ) = (1e-2, 1e-5, 1e-7), [`CosseratMaterial::paper_set_b`].
    PaperB,
}

/// `[material]`: a preset and/or explicit constants (explicit values override the preset).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Starting values. Default `paper-a`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// ζ (N/m), > 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stretch: Option<f64>,
    /// ξ (N·m), ≥ 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bend: Option<f64>,
    /// φ (N), |φ| < √(ζξ) or 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coupling: Option<f64>,
    /// μ (kg/m²), > 0. Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// ϱ (kg/(m²·s)), ≥ 0. Default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}

/// How a pin group picks its vertices (`pins[].select`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Selector {
    /// Every boundary vertex.
    Boundary,
    /// The vertices nearest to the named corners of the (u, v) bounding box (`which`).
    Corners,
    /// The vertices on one side of the (u, v) bounding box (`edge`).
    Edge,
    /// Explicit vertex indices (`indices`).
    Indices,
    /// The vertices for which `expr` holds ([`predicate`]).
    Predicate,
    /// Every vertex.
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

/// `[[pins]]`: a vertex selection and its prescribed motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinSpec {
    /// Name in messages. Default `pins[k] (SELECTOR)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The selector.
    pub select: Selector,
    /// Corners, for `select = "corners"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub which: Option<Vec<Corner>>,
    /// Side, for `select = "edge"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge: Option<Side>,
    /// Vertex indices, for `select = "indices"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub indices: Option<Vec<u64>>,
    /// Condition, for `select = "predicate"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub expr: Option<String>,
    /// Motion. Default `{ kind = "fixed" }`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion: Option<MotionSpec>,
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

/// `[[loads]]`, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum LoadSpec {
    /// Body force per unit mass.
    Gravity {
        /// Acceleration (m/s²). Default [0, 0, −9.81].
        #[serde(skip_serializing_if = "Option::is_none")]
        g: Option<[f64; 3]>,
    },
    /// A total force spread over a vertex set in proportion to rest area, for
    /// `start ≤ t < end`. The set is a disc (`center`, `radius` in (u, v)), `indices`, or `expr`.
    Region {
        /// Name in messages.
        #[serde(skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Disc centre in (u, v).
        #[serde(skip_serializing_if = "Option::is_none")]
        center: Option<[f64; 2]>,
        /// Disc radius (m).
        #[serde(skip_serializing_if = "Option::is_none")]
        radius: Option<f64>,
        /// Vertex indices.
        #[serde(skip_serializing_if = "Option::is_none")]
        indices: Option<Vec<u64>>,
        /// Condition ([`predicate`]).
        #[serde(skip_serializing_if = "Option::is_none")]
        expr: Option<String>,
        /// Total force (N).
        force: [f64; 3],
        /// Start time (s), ≥ 0. Default 0.
        #[serde(skip_serializing_if = "Option::is_none")]
        start: Option<f64>,
        /// End time (s), > start. Default: never ends.
        #[serde(skip_serializing_if = "Option::is_none")]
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
        #[serde(skip_serializing_if = "Option::is_none")]
        gust: Option<[f64; 3]>,
        /// Gust frequency f (Hz), ≥ 0. Default 0.5.
        #[serde(skip_serializing_if = "Option::is_none")]
        gust_frequency: Option<f64>,
    },
}

/// `[time]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Step (s), > 0. Default: half the estimated critical step, rounded down to a round
    /// number (`cosserat::sim::NICE_MANTISSAS` × 10^k).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Simulated time (s), > 0. Default 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Sub-step when dt is above the stable estimate instead of refusing. Default false.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub substep: Option<bool>,
    /// Check dt against the stable estimate. Default true. `false` is the documented override
    /// for reproducing unstable runs: the run then blows up, and says so in `summary.json`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stability_check: Option<bool>,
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
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interval: Option<f64>,
    /// Output interval in steps, ≥ 1 (exclusive with `interval`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub every: Option<u64>,
    /// Mesh frames. Default `ply`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frames: Option<FrameFormat>,
    /// PNG frames. Default true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub png: Option<bool>,
    /// Animated GIF. Default true.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gif: Option<bool>,
    /// Colour field. Default `energy`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<Field>,
    /// Fixed colour range [low, high]; default: 0 (or −m) to the 99th percentile m of the
    /// field over the whole run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// Image width (px), 16..=4096. Default 480.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width: Option<u32>,
    /// Image height (px), 16..=4096. Default 360.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height: Option<u32>,
    /// Camera direction. Default `iso`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub view: Option<View>,
    /// Explicit camera direction (from the target towards the eye), overrides `view`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub view_dir: Option<[f64; 3]>,
    /// Refit the camera to every frame (for sheets that travel) instead of framing the whole
    /// run once. Default false.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub follow: Option<bool>,
}

// ---------------------------------------------------------------------------------------------
// Parsing
// ---------------------------------------------------------------------------------------------

/// 1-based (line, column) of byte `offset` in `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn contains(outer: &Range<usize>, inner: &Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end && outer.start < outer.end
}

/// The key path of the deepest key or value whose span contains `span`. The whole tree is
/// searched: a table opened by a `[header]` has a span that does not cover its body.
fn key_path(table: &toml::de::DeTable<'_>, span: &Range<usize>) -> String {
    fn in_table(t: &toml::de::DeTable<'_>, span: &Range<usize>, path: &str) -> Option<String> {
        for (k, v) in t {
            let here = if path.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{path}.{}", k.get_ref())
            };
            if contains(&k.span(), span) {
                return Some(here);
            }
            if let Some(p) = in_value(v, span, &here) {
                return Some(p);
            }
        }
        None
    }
    fn in_value(
        v: &toml::Spanned<toml::de::DeValue<'_>>,
        span: &Range<usize>,
        path: &str,
    ) -> Option<String> {
        let deeper = match v.get_ref() {
            toml::de::DeValue::Table(t) => in_table(t, span, path),
            toml::de::DeValue::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, e)| in_value(e, span, &format!("{path}[{i}]"))),
            _ => None,
        };
        deeper.or_else(|| contains(&v.span(), span).then(|| path.to_string()))
    }
    in_table(table, span, "").unwrap_or_default()
}

/// Parses and schema-checks a scene (types and unknown keys; values are checked by
/// [`SceneFile::resolve`]).
///
/// # Errors
/// [`SceneErrorKind::Syntax`] with line and column, [`SceneErrorKind::UnknownKey`] or
/// [`SceneErrorKind::Invalid`] with the key path.
pub fn parse_scene(text: &str) -> Result<SceneFile, SceneError> {
    let doc = toml::de::DeTable::parse(text).map_err(|e| {
        let at = e.span().map(|s| line_col(text, s.start));
        SceneError {
            kind: SceneErrorKind::Syntax,
            path: String::new(),
            message: match at {
                Some((l, c)) => format!("invalid TOML at line {l}, column {c}: {}", e.message()),
                None => format!("invalid TOML: {}", e.message()),
            },
        }
    })?;
    toml::from_str::<SceneFile>(text).map_err(|e| {
        let mut path = e
            .span()
            .map(|s| key_path(doc.get_ref(), &s))
            .unwrap_or_default();
        let msg = e.message().trim().to_string();
        let at = e
            .span()
            .map(|s| {
                let (l, c) = line_col(text, s.start);
                format!(" (line {l}, column {c})")
            })
            .unwrap_or_default();
        if let Some(rest) = msg.strip_prefix("unknown field `") {
            let key = rest.split('`').next().unwrap_or_default().to_string();
            if !path.ends_with(&key) {
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(&key);
            }
            let expected = rest.split_once(", expected ").map(|x| x.1).unwrap_or("");
            SceneError {
                kind: SceneErrorKind::UnknownKey,
                path,
                message: format!("unknown key `{key}`{at}; expected {expected}"),
            }
        } else {
            SceneError {
                kind: SceneErrorKind::Invalid,
                path,
                message: format!("{msg}{at}"),
            }
        }
    })
}

// ---------------------------------------------------------------------------------------------
// Value checks
// ---------------------------------------------------------------------------------------------

fn finite(path: &str, x: f64) -> Result<f64, SceneError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(path, format!("must be a finite number, got {x}")))
    }
}

fn positive(path: &str, x: f64) -> Result<f64, SceneError> {
    finite(path, x)?;
    if x > 0.0 {
        Ok(x)
    } else {
        Err(invalid(path, format!("must be > 0, got {x}")))
    }
}

fn non_negative(path: &str, x: f64) -> Result<f64, SceneError> {
    finite(path, x)?;
    if x >= 0.0 {
        Ok(x)
    } else {
        Err(invalid(path, format!("must be ≥ 0, got {x}")))
    }
}

fn finite3(path: &str, v: [f64; 3]) -> Result<Vec3, SceneError> {
    for (k, x) in v.iter().enumerate() {
        finite(&format!("{path}[{k}]"), *x)?;
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

// ---------------------------------------------------------------------------------------------
// Resolution
// ---------------------------------------------------------------------------------------------

/// Command-line overrides applied while resolving.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// Run exactly this many steps (sets the duration to steps × dt).
    pub steps: Option<u64>,
    /// Simulated time (s).
    pub duration: Option<f64>,
    /// Time step (s).
    pub dt: Option<f64>,
}

/// What and how often a run writes, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputPlan {
    /// Write a frame every this many steps (and at the last step).
    pub every: u64,
    /// Mesh frame format.
    pub frames: FrameFormat,
    /// PNG frames.
    pub png: bool,
    /// Animated GIF.
    pub gif: bool,
    /// Colour field.
    pub field: Field,
    /// Fixed colour range.
    pub range: Option<[f64; 2]>,
    /// Image size (px).
    pub width: u32,
    /// Image size (px).
    pub height: u32,
    /// Camera direction.
    pub view: View,
    /// Explicit camera direction.
    pub view_dir: Option<[f64; 3]>,
    /// Refit the camera every frame.
    pub follow: bool,
}

/// A gusting wind: `loads[load]` gets velocity `base + amplitude sin(2π frequency t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gust {
    /// Index into [`Simulation::loads`].
    pub load: usize,
    /// Mean wind velocity (m/s).
    pub base: Vec3,
    /// Amplitude (m/s).
    pub amplitude: Vec3,
    /// Frequency (Hz).
    pub frequency: f64,
    /// Drag coefficient.
    pub drag: f64,
}

impl Gust {
    /// The wind load at time `t`.
    #[must_use]
    pub fn load_at(&self, t: f64) -> Load {
        let s = (std::f64::consts::TAU * self.frequency * t).sin();
        Load::Wind {
            velocity: self.base + self.amplitude * s,
            drag: self.drag,
        }
    }
}

/// A scene ready to run.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The scene with every default filled in (written as `scene.toml`).
    pub scene: SceneFile,
    /// Scene name.
    pub name: String,
    /// The simulation at t = 0.
    pub sim: Simulation,
    /// Triangles, for the writers and the renderer.
    pub faces: Vec<[u32; 3]>,
    /// Steps to run.
    pub steps: u64,
    /// Outputs.
    pub output: OutputPlan,
    /// Time-varying winds.
    pub gusts: Vec<Gust>,
}

/// The sheet: mesh, its chart, and the selection coordinates.
struct Sheet {
    mesh: Mesh,
    faces: Vec<[u32; 3]>,
    chart: MaterialChart,
    coords: Vec<Vec2>,
}

impl SceneFile {
    /// Checks every value, fills in every default, builds the mesh, pins, loads and the
    /// [`Simulation`] (which estimates the critical dt), and plans the outputs.
    ///
    /// `base_dir` is the folder that a relative `mesh.file` is read from; `default_name` names
    /// the scene when `name` is not given.
    ///
    /// # Errors
    /// The first problem found, as a [`SceneError`] with its key path.
    pub fn resolve(
        &self,
        base_dir: &Path,
        default_name: &str,
        overrides: &Overrides,
    ) -> Result<Resolved, SceneError> {
        let mut out = self.clone();
        let name = self
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
            || name.starts_with('.')
        {
            return Err(invalid(
                "name",
                format!("`{name}` must be non-empty and use only letters, digits, `-`, `_`, `.` (it names the run folder)"),
            ));
        }
        out.name = Some(name.clone());
        let sheet = resolve_mesh(&mut out.mesh, base_dir)?;
        let material = resolve_material(&mut out.material)?;
        let pins = resolve_pins(&mut out.pins, &sheet)?;
        let (loads, gusts) = resolve_loads(&mut out.loads, &sheet)?;

        // Time.
        let t = &mut out.time;
        let stability_check = t.stability_check.unwrap_or(true);
        let substep = t.substep.unwrap_or(false);
        let dt = match overrides.dt.or(t.dt) {
            Some(dt) => Some(positive("time.dt", dt)?),
            None if !stability_check => {
                return Err(invalid(
                    "time.dt",
                    "required when time.stability_check = false (there is no estimate to derive it from)",
                ))
            }
            None => None,
        };
        let n = sheet.mesh.positions.len();
        // Without a dt, the library picks half the stable estimate, rounded down.
        let options = SimOptions {
            chart: sheet.chart.clone(),
            dt: dt.map_or(TimeStep::Stable { fraction: 0.5 }, TimeStep::Fixed),
            substep,
            skip_stability_check: !stability_check,
            ..SimOptions::default()
        };
        let faces = sheet.faces.clone();
        let sim = Simulation::try_new(sheet.mesh, material, pins, loads, &options)
            .map_err(|e| setup_error(&e))?;
        let dt = sim.dt();
        t.dt = Some(dt);
        t.substep = Some(substep);
        t.stability_check = Some(stability_check);
        let steps = if let Some(s) = overrides.steps {
            if s == 0 {
                return Err(invalid("--steps", "must be ≥ 1"));
            }
            s
        } else {
            let d = match overrides.duration {
                Some(d) => positive("--duration", d)?,
                None => positive("time.duration", t.duration.unwrap_or(2.0))?,
            };
            ((d / dt - 1e-9).ceil() as u64).max(1)
        };
        if steps > 100_000_000 {
            return Err(invalid(
                "time.duration",
                format!("{steps} steps is too many (at most 10^8); raise dt or shorten the run"),
            ));
        }
        let duration = match (overrides.steps, overrides.duration) {
            (Some(s), _) => s as f64 * dt,
            (None, Some(d)) => d,
            (None, None) => t.duration.unwrap_or(2.0),
        };
        t.duration = Some(duration);

        let output = resolve_output(&mut out.output, dt, duration, n)?;
        Ok(Resolved {
            scene: out,
            name,
            sim,
            faces,
            steps,
            output,
            gusts,
        })
    }
}

/// Maps a setup refusal of the library to the scene key it comes from.
fn setup_error(e: &SimError) -> SceneError {
    let path = match e {
        SimError::Mesh(_) | SimError::Reference(_) | SimError::ForceSetup(_) => "mesh",
        SimError::Material(_) => "material",
        SimError::InvalidTimeStep { .. }
        | SimError::TimeStepTooLarge { .. }
        | SimError::NoStableEstimate { .. } => "time.dt",
        SimError::DoublyPinned { .. } => "pins",
        SimError::VertexOutOfRange { subject, .. } | SimError::InvalidParameter { subject, .. } => {
            match subject {
                Subject::PinGroup { .. } => "pins",
                Subject::Load { .. } => "loads",
            }
        }
        _ => "",
    };
    let mut message = e.to_string();
    if matches!(e, SimError::TimeStepTooLarge { .. }) {
        message
            .push_str(" (or set time.substep = true; time.stability_check = false runs it anyway)");
    }
    SceneError {
        kind: SceneErrorKind::Setup,
        path: path.into(),
        message,
    }
}

fn resolve_mesh(m: &mut MeshSpec, base_dir: &Path) -> Result<Sheet, SceneError> {
    let chart_kind = m.chart.unwrap_or(ChartKind::Auto);
    m.chart = Some(chart_kind);
    let origin = finite3("mesh.origin", m.origin.unwrap_or([0.0; 3]))?;
    m.origin = Some(m.origin.unwrap_or([0.0; 3]));
    match (m.generator, &m.file) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                "mesh",
                "give either `generator` or `file`, not both",
            ))
        }
        (None, None) => {
            return Err(invalid(
                "mesh",
                "give `generator` (\"grid\", \"irregular\", \"disk\", \"hole\") or `file` = \"sheet.obj\"",
            ))
        }
        _ => {}
    }
    if let Some(file) = m.file.clone() {
        for (key, set) in [
            ("segments", m.segments.is_some()),
            ("size", m.size.is_some()),
            ("radius", m.radius.is_some()),
            ("hole_radius", m.hole_radius.is_some()),
            ("seed", m.seed.is_some()),
            ("plane", m.plane.is_some()),
        ] {
            if set {
                return Err(invalid(
                    format!("mesh.{key}"),
                    "only applies to generated meshes, not to `file`",
                ));
            }
        }
        let path = base_dir.join(&file);
        if !path.is_file() {
            return Err(SceneError {
                kind: SceneErrorKind::MeshFile,
                path: "mesh.file".into(),
                message: format!(
                    "mesh file `{file}` not found (looked for {}); paths are relative to the scene file's folder",
                    path.display()
                ),
            });
        }
        let loaded = crate::input::load_mesh(&path).map_err(|e| SceneError {
            kind: SceneErrorKind::MeshFile,
            path: "mesh.file".into(),
            message: e.to_string(),
        })?;
        let crate::input::LoadedMesh { mut mesh, uvs, .. } = loaded;
        for p in &mut mesh.positions {
            *p += origin;
        }
        let faces: Vec<[u32; 3]> = mesh
            .topology
            .faces()
            .iter()
            .map(|f| f.map(|v| v.0))
            .collect();
        let uvs = uvs.filter(|u| u.len() == mesh.positions.len());
        let (chart, coords) = match (chart_kind, uvs) {
            (ChartKind::Auto | ChartKind::Uv, Some(uv)) => (MaterialChart::Global(uv.clone()), uv),
            (ChartKind::Uv, None) => {
                return Err(invalid(
                    "mesh.chart",
                    format!("`uv` needs one texture coordinate per vertex, and `{file}` has none; use \"tangent\""),
                ))
            }
            (_, _) => (
                MaterialChart::Tangent { reference_shift: 0 },
                mesh.positions.iter().map(|p| Vec2::new(p.x, p.y)).collect(),
            ),
        };
        return Ok(Sheet {
            mesh,
            faces,
            chart,
            coords,
        });
    }
    let generator = m.generator.unwrap_or(Generator::Grid);
    let segments = m.segments.unwrap_or(20);
    if !(1..=400).contains(&segments) {
        return Err(invalid(
            "mesh.segments",
            format!("must be in 1..=400, got {segments}"),
        ));
    }
    m.segments = Some(segments);
    let seg = segments as usize;
    let plane = m.plane.unwrap_or(Plane::Xy);
    m.plane = Some(plane);
    let seed = m.seed.unwrap_or(1);
    let size = |m: &mut MeshSpec| -> Result<[f64; 2], SceneError> {
        let s = m.size.unwrap_or([1.0, 1.0]);
        positive("mesh.size[0]", s[0])?;
        positive("mesh.size[1]", s[1])?;
        m.size = Some(s);
        Ok(s)
    };
    let unused = |m: &MeshSpec, keys: &[(&str, bool)]| -> Result<(), SceneError> {
        let _ = m;
        for (key, set) in keys {
            if *set {
                return Err(invalid(
                    format!("mesh.{key}"),
                    format!("does not apply to generator `{}`", gen_name(generator)),
                ));
            }
        }
        Ok(())
    };
    let g = match generator {
        Generator::Grid => {
            unused(
                m,
                &[
                    ("radius", m.radius.is_some()),
                    ("hole_radius", m.hole_radius.is_some()),
                    ("seed", m.seed.is_some()),
                ],
            )?;
            let s = size(m)?;
            build::paper_grid(seg, Vec2::zeros(), Vec2::new(s[0], s[1]))
        }
        Generator::Irregular => {
            unused(
                m,
                &[
                    ("radius", m.radius.is_some()),
                    ("hole_radius", m.hole_radius.is_some()),
                ],
            )?;
            if segments < 2 {
                return Err(invalid("mesh.segments", "must be ≥ 2 for `irregular`"));
            }
            let s = size(m)?;
            m.seed = Some(seed);
            build::irregular_square(seg, Vec2::zeros(), Vec2::new(s[0], s[1]), seed)
        }
        Generator::Disk => {
            unused(
                m,
                &[
                    ("size", m.size.is_some()),
                    ("hole_radius", m.hole_radius.is_some()),
                    ("seed", m.seed.is_some()),
                ],
            )?;
            let r = positive("mesh.radius", m.radius.unwrap_or(0.5))?;
            m.radius = Some(r);
            build::disk(seg, r)
        }
        Generator::Hole => {
            unused(m, &[("radius", m.radius.is_some())])?;
            if !(4..=400).contains(&segments) || segments % 2 == 1 {
                return Err(invalid(
                    "mesh.segments",
                    format!("must be even and ≥ 4 for `hole`, got {segments}"),
                ));
            }
            let s = size(m)?;
            let hr = positive("mesh.hole_radius", m.hole_radius.unwrap_or(0.2 * s[0]))?;
            let rel = hr / s[0];
            if !(0.05..=0.4).contains(&rel) {
                return Err(invalid(
                    "mesh.hole_radius",
                    format!(
                        "must be between 0.05 and 0.4 times size[0] = {}, got {hr}",
                        s[0]
                    ),
                ));
            }
            m.hole_radius = Some(hr);
            m.seed = Some(seed);
            let mut g = build::square_with_hole(seg, rel, seed);
            for p in &mut g.positions {
                p.x *= s[0];
                p.y *= s[1];
            }
            if let Some(uv) = &mut g.material {
                for q in uv {
                    q.x *= s[0];
                    q.y *= s[1];
                }
            }
            g
        }
    };
    m.generator = Some(generator);
    let coords = g
        .material
        .clone()
        .unwrap_or_else(|| g.positions.iter().map(|p| Vec2::new(p.x, p.y)).collect());
    let positions: Vec<Point3> = coords
        .iter()
        .map(|c| match plane {
            Plane::Xy => Point3::new(c.x, c.y, 0.0) + origin,
            Plane::Xz => Point3::new(c.x, 0.0, c.y) + origin,
        })
        .collect();
    let mesh = Mesh::try_new(positions, &g.faces).map_err(|e| SceneError {
        kind: SceneErrorKind::Setup,
        path: "mesh".into(),
        message: e.to_string(),
    })?;
    let chart = match chart_kind {
        ChartKind::Tangent => MaterialChart::Tangent { reference_shift: 0 },
        _ => MaterialChart::Global(coords.clone()),
    };
    Ok(Sheet {
        mesh,
        faces: g.faces,
        chart,
        coords,
    })
}

fn gen_name(g: Generator) -> &'static str {
    match g {
        Generator::Grid => "grid",
        Generator::Irregular => "irregular",
        Generator::Disk => "disk",
        Generator::Hole => "hole",
    }
}

fn resolve_material(m: &mut MaterialSpec) -> Result<CosseratMaterial, SceneError> {
    let preset = m.preset.unwrap_or(Preset::PaperA);
    let base = match preset {
        Preset::PaperA => CosseratMaterial::paper_set_a(),
        Preset::PaperB => CosseratMaterial::paper_set_b(),
    };
    let stretch = positive("material.stretch", m.stretch.unwrap_or(base.stretch))?;
    let bend = non_negative("material.bend", m.bend.unwrap_or(base.bend))?;
    let coupling = finite("material.coupling", m.coupling.unwrap_or(base.coupling))?;
    let density = positive("material.density", m.density.unwrap_or(1.0))?;
    let damping = non_negative("material.damping", m.damping.unwrap_or(0.0))?;
    let mat = CosseratMaterial::try_new(stretch, bend, coupling)
        .and_then(|x| x.with_density(density))
        .and_then(|x| x.with_damping(damping))
        .map_err(|e| invalid("material.coupling", e.to_string()))?;
    *m = MaterialSpec {
        preset: Some(preset),
        stretch: Some(stretch),
        bend: Some(bend),
        coupling: Some(coupling),
        density: Some(density),
        damping: Some(damping),
    };
    Ok(mat)
}

/// Vertices selected by a predicate; parse errors name `path`.
fn select_predicate(path: &str, expr: &str, sheet: &Sheet) -> Result<Vec<VertexId>, SceneError> {
    let p = Predicate::parse(expr).map_err(|e| invalid(path, format!("`{expr}`: {e}")))?;
    Ok((0..sheet.coords.len())
        .filter(|&i| {
            let (r, c) = (&sheet.mesh.positions[i], &sheet.coords[i]);
            p.eval(&Vars {
                x: r.x,
                y: r.y,
                z: r.z,
                u: c.x,
                v: c.y,
                i: i as f64,
            })
        })
        .map(|i| VertexId(i as u32))
        .collect())
}

fn select_indices(path: &str, idx: &[u64], n: usize) -> Result<Vec<VertexId>, SceneError> {
    let mut out = Vec::with_capacity(idx.len());
    for (k, &i) in idx.iter().enumerate() {
        if i >= n as u64 {
            return Err(invalid(
                format!("{path}[{k}]"),
                format!("vertex {i} is out of range (the mesh has {n} vertices, 0..{n})"),
            ));
        }
        out.push(VertexId(i as u32));
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

fn bbox(coords: &[Vec2]) -> (Vec2, Vec2) {
    coords.iter().fold(
        (
            Vec2::from_element(f64::INFINITY),
            Vec2::from_element(f64::NEG_INFINITY),
        ),
        |(lo, hi), c| (lo.inf(c), hi.sup(c)),
    )
}

fn resolve_pins(pins: &mut [PinSpec], sheet: &Sheet) -> Result<Vec<PinGroup>, SceneError> {
    let n = sheet.coords.len();
    let (lo, hi) = bbox(&sheet.coords);
    let tol = 1e-6 * (hi - lo).amax().max(1e-300);
    let mut owner: Vec<Option<usize>> = vec![None; n];
    let mut groups = Vec::with_capacity(pins.len());
    for (k, pin) in pins.iter_mut().enumerate() {
        let p = format!("pins[{k}]");
        let only = |key: &str, set: bool, sel: &str| -> Result<(), SceneError> {
            if set {
                Err(invalid(
                    format!("{p}.{key}"),
                    format!("only applies to select = \"{sel}\""),
                ))
            } else {
                Ok(())
            }
        };
        let sel = pin.select;
        if sel != Selector::Corners {
            only("which", pin.which.is_some(), "corners")?;
        }
        if sel != Selector::Edge {
            only("edge", pin.edge.is_some(), "edge")?;
        }
        if sel != Selector::Indices {
            only("indices", pin.indices.is_some(), "indices")?;
        }
        if sel != Selector::Predicate {
            only("expr", pin.expr.is_some(), "predicate")?;
        }
        let need = |key: &str| {
            invalid(
                format!("{p}.{key}"),
                format!("required for select = \"{}\"", selector_name(sel)),
            )
        };
        let (vertices, label) = match sel {
            Selector::All => ((0..n as u32).map(VertexId).collect(), "all".to_string()),
            Selector::Boundary => (
                (0..n as u32)
                    .map(VertexId)
                    .filter(|v| sheet.mesh.topology.is_boundary(*v))
                    .collect(),
                "boundary".to_string(),
            ),
            Selector::Edge => {
                let side = pin.edge.ok_or_else(|| need("edge"))?;
                let on = |c: &Vec2| match side {
                    Side::Top => c.y >= hi.y - tol,
                    Side::Bottom => c.y <= lo.y + tol,
                    Side::Left => c.x <= lo.x + tol,
                    Side::Right => c.x >= hi.x - tol,
                };
                (
                    (0..n)
                        .filter(|&i| on(&sheet.coords[i]))
                        .map(|i| VertexId(i as u32))
                        .collect(),
                    format!("edge {}", side_name(side)),
                )
            }
            Selector::Corners => {
                let which = pin.which.clone().ok_or_else(|| need("which"))?;
                if which.is_empty() {
                    return Err(invalid(format!("{p}.which"), "names no corner"));
                }
                let mut vs = Vec::new();
                for c in &which {
                    let target = match c {
                        Corner::TopLeft => Vec2::new(lo.x, hi.y),
                        Corner::TopRight => hi,
                        Corner::BottomLeft => lo,
                        Corner::BottomRight => Vec2::new(hi.x, lo.y),
                    };
                    let best = (0..n)
                        .min_by(|&a, &b| {
                            (sheet.coords[a] - target)
                                .norm()
                                .total_cmp(&(sheet.coords[b] - target).norm())
                        })
                        .unwrap_or(0);
                    vs.push(VertexId(best as u32));
                }
                vs.sort_unstable();
                vs.dedup();
                let names: Vec<&str> = which.iter().map(|c| corner_name(*c)).collect();
                (vs, format!("corners {}", names.join(", ")))
            }
            Selector::Indices => {
                let idx = pin.indices.clone().ok_or_else(|| need("indices"))?;
                (
                    select_indices(&format!("{p}.indices"), &idx, n)?,
                    "indices".to_string(),
                )
            }
            Selector::Predicate => {
                let expr = pin.expr.clone().ok_or_else(|| need("expr"))?;
                let vs = select_predicate(&format!("{p}.expr"), &expr, sheet)?;
                (vs, format!("predicate `{expr}`"))
            }
        };
        if vertices.is_empty() {
            return Err(invalid(
                format!("{p}.select"),
                format!("`{label}` selects no vertex of the mesh"),
            ));
        }
        for v in &vertices {
            if let Some(first) = owner[v.idx()] {
                return Err(invalid(
                    &p,
                    format!("{v} (selected by `{label}`) is already pinned by pins[{first}]; put every vertex in one pin group"),
                ));
            }
            owner[v.idx()] = Some(k);
        }
        let motion = pin.motion.unwrap_or(MotionSpec::Fixed);
        let mp = format!("{p}.motion");
        let motion = match motion {
            MotionSpec::Fixed => PinMotion::Fixed,
            MotionSpec::Linear { velocity } => PinMotion::Linear {
                velocity: finite3(&format!("{mp}.velocity"), velocity)?,
            },
            MotionSpec::Sinusoidal {
                amplitude,
                frequency,
            } => PinMotion::Sinusoidal {
                amplitude: finite3(&format!("{mp}.amplitude"), amplitude)?,
                frequency: non_negative(&format!("{mp}.frequency"), frequency)?,
            },
            MotionSpec::Rotation {
                center,
                axis,
                angular_velocity,
            } => {
                let axis3 = finite3(&format!("{mp}.axis"), axis)?;
                if axis3.norm() <= 0.0 {
                    return Err(invalid(format!("{mp}.axis"), "must be non-zero"));
                }
                PinMotion::Rotation {
                    center: Point3::from(finite3(&format!("{mp}.center"), center)?),
                    axis: axis3,
                    angular_velocity: finite(&format!("{mp}.angular_velocity"), angular_velocity)?,
                }
            }
        };
        pin.motion = Some(pin.motion.unwrap_or(MotionSpec::Fixed));
        let name = pin.name.clone().unwrap_or_else(|| format!("{p} ({label})"));
        pin.name = Some(name.clone());
        groups.push(PinGroup {
            name,
            vertices,
            motion,
        });
    }
    Ok(groups)
}

fn resolve_loads(
    loads: &mut [LoadSpec],
    sheet: &Sheet,
) -> Result<(Vec<Load>, Vec<Gust>), SceneError> {
    let n = sheet.coords.len();
    let mut out = Vec::with_capacity(loads.len());
    let mut gusts = Vec::new();
    let mut gravity_seen = false;
    for (k, load) in loads.iter_mut().enumerate() {
        let p = format!("loads[{k}]");
        match load {
            LoadSpec::Gravity { g } => {
                if gravity_seen {
                    return Err(invalid(&p, "gravity is given twice; keep one gravity load"));
                }
                gravity_seen = true;
                let acc = finite3(&format!("{p}.g"), g.unwrap_or([0.0, 0.0, -9.81]))?;
                *g = Some(g.unwrap_or([0.0, 0.0, -9.81]));
                out.push(Load::Gravity { acceleration: acc });
            }
            LoadSpec::Region {
                name,
                center,
                radius,
                indices,
                expr,
                force,
                start,
                end,
            } => {
                let given = [
                    center.is_some() || radius.is_some(),
                    indices.is_some(),
                    expr.is_some(),
                ];
                if given.iter().filter(|x| **x).count() != 1 {
                    return Err(invalid(
                        &p,
                        "give exactly one vertex set: `center` + `radius` (a disc in (u, v)), `indices`, or `expr`",
                    ));
                }
                let vertices = if let Some(idx) = indices {
                    select_indices(&format!("{p}.indices"), idx, n)?
                } else if let Some(e) = expr {
                    select_predicate(&format!("{p}.expr"), e, sheet)?
                } else {
                    let c = center
                        .ok_or_else(|| invalid(format!("{p}.center"), "required with `radius`"))?;
                    let r = radius
                        .ok_or_else(|| invalid(format!("{p}.radius"), "required with `center`"))?;
                    finite(&format!("{p}.center[0]"), c[0])?;
                    finite(&format!("{p}.center[1]"), c[1])?;
                    let r = positive(&format!("{p}.radius"), r)?;
                    let c = Vec2::new(c[0], c[1]);
                    (0..n)
                        .filter(|&i| (sheet.coords[i] - c).norm() <= r)
                        .map(|i| VertexId(i as u32))
                        .collect()
                };
                if vertices.is_empty() {
                    return Err(invalid(&p, "the region selects no vertex of the mesh (widen the radius or check the centre against the mesh's (u, v) extent)"));
                }
                let f = finite3(&format!("{p}.force"), *force)?;
                let s = non_negative(&format!("{p}.start"), start.unwrap_or(0.0))?;
                *start = Some(s);
                let e = match end {
                    Some(e) => {
                        let e = finite(&format!("{p}.end"), *e)?;
                        if e <= s {
                            return Err(invalid(
                                format!("{p}.end"),
                                format!("must be after start = {s}, got {e}"),
                            ));
                        }
                        e
                    }
                    None => f64::INFINITY,
                };
                let label = name.clone().unwrap_or_else(|| p.clone());
                *name = Some(label.clone());
                out.push(Load::Region {
                    name: label,
                    vertices,
                    force: f,
                    start: s,
                    end: e,
                });
            }
            LoadSpec::Wind {
                velocity,
                drag,
                gust,
                gust_frequency,
            } => {
                let w = finite3(&format!("{p}.velocity"), *velocity)?;
                let d = non_negative(&format!("{p}.drag"), *drag)?;
                let a = finite3(&format!("{p}.gust"), gust.unwrap_or([0.0; 3]))?;
                let f = non_negative(
                    &format!("{p}.gust_frequency"),
                    gust_frequency.unwrap_or(0.5),
                )?;
                *gust = Some(gust.unwrap_or([0.0; 3]));
                *gust_frequency = Some(f);
                if a.norm() > 0.0 {
                    gusts.push(Gust {
                        load: out.len(),
                        base: w,
                        amplitude: a,
                        frequency: f,
                        drag: d,
                    });
                }
                out.push(Load::Wind {
                    velocity: w,
                    drag: d,
                });
            }
        }
    }
    Ok((out, gusts))
}

fn resolve_output(
    o: &mut OutputSpec,
    dt: f64,
    duration: f64,
    n: usize,
) -> Result<OutputPlan, SceneError> {
    let _ = n;
    let every = match (o.every, o.interval) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                "output",
                "give `interval` (seconds) or `every` (steps), not both",
            ))
        }
        (Some(e), None) => {
            if e == 0 {
                return Err(invalid("output.every", "must be ≥ 1"));
            }
            e
        }
        (None, Some(i)) => ((positive("output.interval", i)? / dt).round() as u64).max(1),
        (None, None) => ((duration / 60.0 / dt).round() as u64).max(1),
    };
    o.every = Some(every);
    o.interval = None;
    let frames = o.frames.unwrap_or(FrameFormat::Ply);
    let png = o.png.unwrap_or(true);
    let gif = o.gif.unwrap_or(true);
    let field = o.field.unwrap_or(Field::Energy);
    let width = o.width.unwrap_or(480);
    let height = o.height.unwrap_or(360);
    for (key, v) in [("width", width), ("height", height)] {
        if !(16..=4096).contains(&v) {
            return Err(invalid(
                format!("output.{key}"),
                format!("must be in 16..=4096 pixels, got {v}"),
            ));
        }
    }
    if let Some(r) = o.range {
        finite("output.range[0]", r[0])?;
        finite("output.range[1]", r[1])?;
        if r[0] >= r[1] {
            return Err(invalid(
                "output.range",
                format!("low must be below high, got [{}, {}]", r[0], r[1]),
            ));
        }
    }
    if let Some(d) = o.view_dir {
        let v = finite3("output.view_dir", d)?;
        if v.norm() <= 0.0 {
            return Err(invalid("output.view_dir", "must be non-zero"));
        }
    }
    let view = o.view.unwrap_or(View::Iso);
    let follow = o.follow.unwrap_or(false);
    *o = OutputSpec {
        interval: None,
        every: Some(every),
        frames: Some(frames),
        png: Some(png),
        gif: Some(gif),
        field: Some(field),
        range: o.range,
        width: Some(width),
        height: Some(height),
        view: Some(view),
        view_dir: o.view_dir,
        follow: Some(follow),
    };
    Ok(OutputPlan {
        every,
        frames,
        png,
        gif,
        field,
        range: o.range,
        width,
        height,
        view,
        view_dir: o.view_dir,
        follow,
    })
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

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Top => "top",
        Side::Bottom => "bottom",
        Side::Left => "left",
        Side::Right => "right",
    }
}

fn corner_name(c: Corner) -> &'static str {
    match c {
        Corner::TopLeft => "top-left",
        Corner::TopRight => "top-right",
        Corner::BottomLeft => "bottom-left",
        Corner::BottomRight => "bottom-right",
    }
}

// ---------------------------------------------------------------------------------------------
// Registry
// ---------------------------------------------------------------------------------------------

/// A built-in scene: its name and embedded TOML (whose `description` is its one-line summary).
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// Name, as given to `cosserat run NAME`.
    pub name: &'static str,
    /// The scene file.
    pub toml: &'static str,
}

impl Builtin {
    /// The scene's `description`, or an empty string.
    #[must_use]
    pub fn about(&self) -> String {
        parse_scene(self.toml)
            .ok()
            .and_then(|s| s.description)
            .unwrap_or_default()
    }
}

macro_rules! builtin {
    ($name:literal) => {
        Builtin {
            name: $name,
            toml: include_str!(concat!("builtin/", $name, ".toml")),
        }
    };
}

/// The built-in scenes, in listing order (numbered from 1).
pub const BUILTINS: &[Builtin] = &[
    builtin!("stretch-release"),
    builtin!("gravity-sag-a"),
    builtin!("gravity-sag-b"),
    builtin!("fig8"),
    builtin!("curtain"),
    builtin!("corner-hang"),
    builtin!("flag"),
    builtin!("free-fall"),
    builtin!("hole"),
    builtin!("shake"),
];

/// Where a scene came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSource {
    /// The scene text.
    pub text: String,
    /// `builtin:NAME` or the file path, for messages.
    pub origin: String,
    /// Folder for relative mesh paths.
    pub base_dir: PathBuf,
    /// Name used when the scene has none.
    pub default_name: String,
}

/// Finds a scene by built-in name, built-in number (1-based) or file path.
///
/// # Errors
/// A message naming the argument, the built-ins and the file error.
pub fn find_scene(arg: &str) -> anyhow::Result<SceneSource> {
    let builtin = BUILTINS.iter().find(|b| b.name == arg).or_else(|| {
        arg.parse::<usize>()
            .ok()
            .and_then(|k| k.checked_sub(1))
            .and_then(|k| BUILTINS.get(k))
    });
    if let Some(b) = builtin {
        return Ok(SceneSource {
            text: b.toml.to_string(),
            origin: format!("builtin:{}", b.name),
            base_dir: PathBuf::from("."),
            default_name: b.name.to_string(),
        });
    }
    let path = Path::new(arg);
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(SceneSource {
            text,
            origin: path.display().to_string(),
            base_dir: path
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            default_name: path
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned()),
        }),
        Err(e) => {
            let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
            anyhow::bail!(
                "`{arg}` is neither a built-in scene ({}, or 1..={}) nor a readable scene file: {e}",
                names.join(", "),
                BUILTINS.len()
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_reach_nested_values() {
        let text = "[mesh]\ngenerator = \"grid\"\n[[pins]]\nselect = \"edge\"\nedge = \"top\"\n[[pins]]\nselect = \"edge\"\nedge = \"middle\"\n";
        let e = parse_scene(text).unwrap_err();
        assert_eq!(e.path, "pins[1].edge", "{e}");
        let e = parse_scene("[mesh]\ngenerator = \"grid\"\nsegmnts = 3\n").unwrap_err();
        assert_eq!(
            (e.kind, e.path.as_str()),
            (SceneErrorKind::UnknownKey, "mesh.segmnts")
        );
    }
}
