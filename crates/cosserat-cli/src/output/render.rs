//! A small, dependency-light software renderer for figures and animation frames.
//!
//! Plain data in, image out: [`render_mesh`] takes vertex positions (`&[[f64; 3]]`, metres or any
//! consistent unit), triangle faces (`&[[u32; 3]]`, vertex indices), an optional per-vertex scalar field
//! with a [`FieldStyle`], a [`Camera`] and [`RenderOptions`], and returns an [`image::RgbImage`]:
//!
//! - z-buffered triangle rasterization (pixel centres, perspective-correct interpolation);
//! - two-sided Lambert + ambient shading with a headlight-style key light; back faces (seen against the
//!   face winding) get a slightly warmer, darker tint so both sides of a cloth are distinguishable;
//! - per-vertex field values Gouraud-interpolated *as scalars* and then colour-mapped (so a diverging
//!   map never goes muddy across a triangle);
//! - optional hidden-line wireframe, a colour legend on the right (min / mid / max ticks, field name,
//!   count of non-finite values) and an optional title line at the top, in DejaVu Sans
//!   (`render/text.rs`: the `dejavu` crate's TTF, anti-aliased by ab_glyph through plotters).
//!
//! Bad data never panics: non-finite field values are drawn in [`FLAG_COLOR`] (magenta) and counted in
//! [`RenderStats`]; faces with out-of-range indices or non-finite positions are skipped and counted;
//! empty or degenerate input gives a blank image with the title.
//!
//! Output helpers: [`save_png`] (atomic: `name.tmp` in the same directory, `sync_all`, `rename`, then
//! fsync of the directory), [`GifWriter`] (looping animated GIF, atomic on [`GifWriter::finish`]) and
//! [`side_by_side`] (labelled figure panels).
//!
//! Coordinates: world space is right-handed; [`Camera::fit`]'s default view and [`Camera::top`] treat
//! +z as up. Image pixel (0, 0) is the top-left corner, x grows right, y grows down.

pub mod text;

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use image::{Rgb, RgbImage};

pub use text::{draw_text, line_height, text_width};

use super::atomic::{persist, tmp_path, write_atomic};

/// Colour used for non-finite field values (and for `ColorMap::color(NaN)`): magenta.
pub const FLAG_COLOR: [u8; 3] = [255, 0, 255];

// ---------------------------------------------------------------------------------------------------
// Small vector helpers (plain arrays, as the renderer's API takes them; three lines each).

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
/// `a / |a|`, or `None` when `|a|` is zero or not finite.
fn try_normalize(a: V3) -> Option<V3> {
    let n = norm(a);
    (n.is_finite() && n > 0.0).then(|| scale(a, 1.0 / n))
}
fn is_finite3(a: V3) -> bool {
    a.iter().all(|c| c.is_finite())
}

/// Axis-aligned bounding box of the finite points, or `None` when there are none.
fn bounding_box(positions: &[[f64; 3]]) -> Option<(V3, V3)> {
    let mut it = positions.iter().copied().filter(|p| is_finite3(*p));
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| {
        (
            [lo[0].min(p[0]), lo[1].min(p[1]), lo[2].min(p[2])],
            [hi[0].max(p[0]), hi[1].max(p[1]), hi[2].max(p[2])],
        )
    }))
}

// ---------------------------------------------------------------------------------------------------
// Camera

/// How a [`Camera`] maps view space to the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Pinhole perspective. `fov_deg` is the full field of view in degrees across the *shorter* side of
    /// the plot area (so a fitted bounding sphere stays inside for any aspect ratio). Valid range
    /// (0, 180); values outside are clamped to [1, 179].
    Perspective {
        /// Full field of view across the shorter side of the plot area, degrees.
        fov_deg: f64,
    },
    /// Parallel projection. `half_extent` is half the visible world length across the *shorter* side
    /// of the plot area, in world units; non-positive or non-finite values are treated as 1.
    Orthographic {
        /// Half the visible world length across the shorter side of the plot area.
        half_extent: f64,
    },
}

/// A look-at camera: `eye` looks towards `target`, with `up` giving the image's upward direction.
///
/// View basis: forward f = (target − eye)/|·|, right r = f × up / |·|, true up u = r × f. A point p has
/// view coordinates (x, y, z) = ((p − eye)·r, (p − eye)·u, (p − eye)·f), depth z > 0 in front of the eye.
/// When `up` is parallel to f (or zero), +y and then +x are tried as fallbacks so the basis never
/// degenerates; when eye == target the camera looks down −z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye (centre of projection for perspective; a point on the view axis for orthographic).
    pub eye: [f64; 3],
    /// Point the camera looks at; it projects to the centre of the plot area.
    pub target: [f64; 3],
    /// Approximate upward direction of the image (need not be orthogonal to the view direction).
    pub up: [f64; 3],
    /// Perspective or orthographic projection.
    pub projection: Projection,
}

/// The orthonormal view basis of a camera, resolved once per render.
#[derive(Clone, Copy, Debug)]
struct ViewBasis {
    eye: V3,
    right: V3,
    up: V3,
    forward: V3,
}

impl Camera {
    /// Default 3/4 view direction from above (from the target towards the eye), +z up:
    /// (−1, −1.3, 1.1), unnormalized.
    pub const DEFAULT_VIEW_DIR: [f64; 3] = [-1.0, -1.3, 1.1];
    /// Field of view used by [`Camera::fit`], degrees.
    pub const FIT_FOV_DEG: f64 = 30.0;
    /// Margin factor around the fitted bounding sphere / box (1.0 = touching the plot area's edge).
    pub const FIT_MARGIN: f64 = 1.08;

    /// A perspective camera that frames the bounding box of the finite `positions`, looking at its centre
    /// from direction `view_dir` (pointing from the target towards the eye; +z is up).
    ///
    /// The eye sits at distance R·[`Camera::FIT_MARGIN`] / sin(fov/2) from the box centre c, where
    /// R = max |p − c| over the finite points, so the sphere (c, R) holding every point is visible for
    /// any aspect ratio. Degenerate input: with no finite positions the box is the unit cube around the
    /// origin (R = √3/2); a single point uses R = 1; a zero or non-finite `view_dir` falls back to [`Camera::DEFAULT_VIEW_DIR`].
    #[must_use]
    pub fn fit(positions: &[[f64; 3]], view_dir: [f64; 3]) -> Self {
        let (lo, hi) = bounding_box(positions).unwrap_or(([-0.5; 3], [0.5; 3]));
        let centre = scale(add(lo, hi), 0.5);
        let mut radius = positions
            .iter()
            .filter(|p| is_finite3(**p))
            .map(|p| norm(sub(*p, centre)))
            .fold(0.0, f64::max);
        if !(radius.is_finite() && radius > 0.0) {
            radius = 1.0;
        }
        let dir = try_normalize(view_dir)
            .or_else(|| try_normalize(Self::DEFAULT_VIEW_DIR))
            .unwrap_or([0.0, 0.0, 1.0]);
        let half_fov = (Self::FIT_FOV_DEG * 0.5).to_radians();
        let dist = radius * Self::FIT_MARGIN / half_fov.sin();
        Self {
            eye: add(centre, scale(dir, dist)),
            target: centre,
            up: [0.0, 0.0, 1.0],
            projection: Projection::Perspective {
                fov_deg: Self::FIT_FOV_DEG,
            },
        }
    }

    /// [`Camera::fit`] with [`Camera::DEFAULT_VIEW_DIR`].
    #[must_use]
    pub fn fit_default(positions: &[[f64; 3]]) -> Self {
        Self::fit(positions, Self::DEFAULT_VIEW_DIR)
    }

    /// An orthographic camera looking straight down −z at the bounding box of `positions`, +y up in the
    /// image and +x to the right: for flat per-vertex error maps of a sheet in the xy-plane.
    ///
    /// `half_extent` = [`Camera::FIT_MARGIN`] · max(half x-size, half y-size), so the box fits across
    /// the shorter side of the plot area. With no finite positions the unit square around the origin is
    /// framed; a zero-size box uses half-extent 1.
    #[must_use]
    pub fn top(positions: &[[f64; 3]]) -> Self {
        let (lo, hi) = bounding_box(positions).unwrap_or(([-0.5; 3], [0.5; 3]));
        let centre = scale(add(lo, hi), 0.5);
        let mut half = 0.5 * (hi[0] - lo[0]).max(hi[1] - lo[1]);
        if !(half.is_finite() && half > 0.0) {
            half = 1.0;
        }
        let height = (hi[2] - lo[2]).max(half) + 1.0;
        Self {
            eye: [centre[0], centre[1], hi[2] + height],
            target: centre,
            up: [0.0, 1.0, 0.0],
            projection: Projection::Orthographic {
                half_extent: half * Self::FIT_MARGIN,
            },
        }
    }

    fn basis(&self) -> ViewBasis {
        let forward = try_normalize(sub(self.target, self.eye)).unwrap_or([0.0, 0.0, -1.0]);
        let right = [self.up, [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]
            .into_iter()
            .find_map(|up| {
                let r = cross(forward, up);
                // Reject ups (nearly) parallel to the view direction.
                (norm(r) > 1e-9 * norm(up).max(f64::MIN_POSITIVE))
                    .then(|| try_normalize(r))
                    .flatten()
            })
            .unwrap_or([1.0, 0.0, 0.0]);
        let up = cross(right, forward);
        ViewBasis {
            eye: self.eye,
            right,
            up,
            forward,
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Colour maps and field styles

/// A scalar-to-colour map, each a piecewise-linear table of sRGB stops sampled from the reference map.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ColorMap {
    /// Matplotlib's perceptually uniform viridis (dark purple → yellow), 8 stops. For unsigned fields.
    #[default]
    Viridis,
    /// Moreland's diverging cool-warm (blue → light grey → red), 9 stops. For signed fields; pair with
    /// [`FieldStyle::symmetric`] so zero maps to the grey midpoint.
    Coolwarm,
    /// Matplotlib's magma (black → purple → pale yellow), 8 stops. For energies and magnitudes.
    Magma,
}

/// The viridis stops (sRGB), evenly spaced over t ∈ [0, 1].
#[rustfmt::skip]
const VIRIDIS: &[[u8; 3]] = &[
    [68, 1, 84], [70, 51, 126], [54, 92, 141], [39, 127, 142],
    [31, 161, 135], [74, 193, 109], [159, 218, 58], [253, 231, 37],
];
/// The cool-warm stops (sRGB), evenly spaced over t ∈ [0, 1].
#[rustfmt::skip]
const COOLWARM: &[[u8; 3]] = &[
    [59, 76, 192], [98, 130, 234], [141, 176, 254], [184, 208, 249], [221, 221, 221],
    [245, 196, 173], [244, 154, 123], [222, 96, 77], [180, 4, 38],
];
/// The magma stops (sRGB), evenly spaced over t ∈ [0, 1].
#[rustfmt::skip]
const MAGMA: &[[u8; 3]] = &[
    [0, 0, 4], [34, 17, 80], [95, 24, 127], [152, 45, 128],
    [211, 67, 110], [248, 118, 92], [254, 186, 128], [252, 253, 191],
];

impl ColorMap {
    /// The stops of this map, evenly spaced over t ∈ [0, 1].
    #[must_use]
    pub fn stops(&self) -> &'static [[u8; 3]] {
        match self {
            Self::Viridis => VIRIDIS,
            Self::Coolwarm => COOLWARM,
            Self::Magma => MAGMA,
        }
    }

    /// Colour at normalized parameter `t`: linear interpolation between the two nearest stops, rounded
    /// to the nearest integer per channel. `t` is clamped to [0, 1], so `color(0.0)` and `color(1.0)` are
    /// exactly the first and last stops; NaN gives [`FLAG_COLOR`].
    #[must_use]
    pub fn color(&self, t: f64) -> [u8; 3] {
        if t.is_nan() {
            return FLAG_COLOR;
        }
        let stops = self.stops();
        let last = stops.len() - 1;
        let x = t.clamp(0.0, 1.0) * last as f64;
        // Truncation is the intended floor; x ∈ [0, last].
        let i = (x.floor() as usize).min(last - 1);
        let f = x - i as f64;
        let (a, b) = (stops[i], stops[i + 1]);
        std::array::from_fn(|c| {
            let v = f64::from(a[c]) + f * (f64::from(b[c]) - f64::from(a[c]));
            v.round().clamp(0.0, 255.0) as u8
        })
    }
}

/// How a per-vertex scalar field is mapped to colour and labelled in the legend.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldStyle {
    /// Legend caption, e.g. `"metric error |Δa|"`.
    pub name: String,
    /// Value range mapped to t ∈ [0, 1], as (low, high) in the field's units; `None` = automatic from
    /// the finite values (positive finite values when `log`). Values outside are clamped to the ends.
    /// A range with low ≥ high, or non-finite ends, maps every finite value to t = 0.5.
    pub range: Option<(f64, f64)>,
    /// The colour map.
    pub map: ColorMap,
    /// Map log10(v) instead of v: t = (log10 v − log10 low)/(log10 high − log10 low). Values ≤ 0 are
    /// clamped to the low end (not flagged); a range whose low end is ≤ 0 is treated as degenerate.
    pub log: bool,
    /// Widen an automatic range to be symmetric about zero, (−m, m) with m = max |v|, so zero maps to the
    /// centre of a diverging map. Ignored when `range` is given or `log` is set.
    pub symmetric: bool,
}

impl FieldStyle {
    /// A style with automatic range, linear scale, no symmetry.
    #[must_use]
    pub fn new(name: impl Into<String>, map: ColorMap) -> Self {
        Self {
            name: name.into(),
            range: None,
            map,
            log: false,
            symmetric: false,
        }
    }

    /// Sets a fixed range (low, high).
    #[must_use]
    pub fn with_range(mut self, low: f64, high: f64) -> Self {
        self.range = Some((low, high));
        self
    }

    /// Sets the log10 scale.
    #[must_use]
    pub fn with_log(mut self, log: bool) -> Self {
        self.log = log;
        self
    }

    /// The (low, high) range actually used for `values`: the fixed range, or the automatic one. With no
    /// usable values the automatic range is (0, 1), or (1, 10) on a log scale.
    #[must_use]
    pub fn resolved_range(&self, values: &[f64]) -> (f64, f64) {
        if let Some(r) = self.range {
            return r;
        }
        let usable = values
            .iter()
            .copied()
            .filter(|v| v.is_finite() && (!self.log || *v > 0.0));
        let (lo, hi) = usable.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        if lo > hi {
            return if self.log { (1.0, 10.0) } else { (0.0, 1.0) };
        }
        if self.symmetric && !self.log {
            let m = lo.abs().max(hi.abs());
            return (-m, m);
        }
        (lo, hi)
    }

    /// Normalized parameter t ∈ [0, 1] of `value` within `range` (see the field docs); NaN when `value`
    /// is not finite.
    #[must_use]
    pub fn normalize(&self, value: f64, range: (f64, f64)) -> f64 {
        if !value.is_finite() {
            return f64::NAN;
        }
        let (lo, hi) = range;
        let (x, a, b) = if self.log {
            if lo <= 0.0 || hi <= 0.0 {
                return 0.5;
            }
            if value <= 0.0 {
                return 0.0;
            }
            (value.log10(), lo.log10(), hi.log10())
        } else {
            (value, lo, hi)
        };
        if !(a.is_finite() && b.is_finite() && b > a) {
            return 0.5;
        }
        ((x - a) / (b - a)).clamp(0.0, 1.0)
    }

    /// Field value at parameter `t` (inverse of [`FieldStyle::normalize`] for a non-degenerate range).
    fn value_at(&self, t: f64, range: (f64, f64)) -> f64 {
        let (lo, hi) = range;
        if self.log && lo > 0.0 && hi > 0.0 {
            10f64.powf(lo.log10() + t * (hi.log10() - lo.log10()))
        } else {
            lo + t * (hi - lo)
        }
    }
}

/// Formats legend tick values as `1.2e-3`-style scientific notation, using the fewest mantissa digits
/// (1 to 4) that make all labels of distinct values distinct. Exact zero prints as `0`.
#[must_use]
pub fn format_ticks(values: &[f64]) -> Vec<String> {
    let fmt = |v: f64, p: usize| {
        if v == 0.0 {
            "0".to_string()
        } else if v.is_finite() {
            format!("{v:.p$e}")
        } else {
            format!("{v}")
        }
    };
    let mut out = Vec::new();
    for p in 1..=4 {
        out = values.iter().map(|&v| fmt(v, p)).collect();
        let clash = (0..values.len())
            .any(|i| (i + 1..values.len()).any(|j| values[i] != values[j] && out[i] == out[j]));
        if !clash {
            break;
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------------
// Scene decor: the ground and rigid bodies (colliders)

/// A rigid placement: the world point x = R X + c of the body point X, R the rotation of the
/// unit quaternion `rotation` = (x, y, z, w) (w the scalar part; glTF's order), c =
/// `translation` (m, +z up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Unit quaternion (x, y, z, w) of R.
    pub rotation: [f64; 4],
    /// Translation c (m).
    pub translation: [f64; 3],
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// R = I, c = 0.
    pub const IDENTITY: Self = Self {
        rotation: [0.0, 0.0, 0.0, 1.0],
        translation: [0.0; 3],
    };

    /// x = R X + c (m), with R X = X + 2w (q × X) + 2 q × (q × X) for q = (x, y, z) the
    /// quaternion's vector part (exact for a unit quaternion; the renderer takes it as given).
    #[must_use]
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let [qx, qy, qz, w] = self.rotation;
        let q = [qx, qy, qz];
        let t = scale(cross(q, p), 2.0);
        add(add(add(p, scale(t, w)), cross(q, t)), self.translation)
    }
}

/// A rigid body drawn beside the sheet (a collider): a triangle mesh in its body frame, placed
/// in the world by `pose`.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name (the glTF node name).
    pub name: String,
    /// Vertex positions X in the body frame (m); the world positions are `pose.apply(X)`.
    pub positions: Vec<[f64; 3]>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Surface colour (sRGB).
    pub color: [u8; 3],
    /// Body → world placement (the glTF node's translation and rotation).
    pub pose: Pose,
}

impl Body {
    /// The vertex positions in the world, `pose.apply(X)` (m, +z up).
    #[must_use]
    pub fn world_positions(&self) -> Vec<[f64; 3]> {
        self.positions.iter().map(|p| self.pose.apply(*p)).collect()
    }
}

/// What is drawn around the sheet: a horizontal ground plane and rigid bodies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Decor {
    /// Height z₀ (m) of a horizontal ground plane z = z₀ (+z up, gravity along −z), drawn under
    /// the scene with the soft shadow of the sheet and the bodies; `None`: no ground.
    pub ground: Option<f64>,
    /// Rigid bodies, drawn shaded in their own colours and casting shadows on the ground.
    pub bodies: Vec<Body>,
}

impl Decor {
    /// A display floor, no bodies: the ground at z_min − 0.02 · max(extent), just under the
    /// lowest finite point of `points` (extent: the larger side of their bounding box; at
    /// least 10⁻⁶ m). No ground without finite points.
    #[must_use]
    pub fn floor_under(points: &[[f64; 3]]) -> Self {
        let ground = bounding_box(points).map(|(lo, hi)| {
            let extent = (hi[0] - lo[0])
                .max(hi[1] - lo[1])
                .max(hi[2] - lo[2])
                .max(1e-6);
            lo[2] - 0.02 * extent
        });
        Self {
            ground,
            bodies: Vec::new(),
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Options and statistics

/// Image-level options for [`render_mesh`].
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Background colour (sRGB).
    pub background: [u8; 3],
    /// Draw triangle edges (hidden-line: only where the triangle is the front-most surface).
    pub wireframe: bool,
    /// Optional title drawn centred on a line at the top; the plot area starts below it.
    pub title: Option<String>,
    /// Lambert + ambient lighting and back-face tint. `false` draws the unlit colours (field colour or
    /// base colour) exactly, which tests use to check colour-map output pixel by pixel.
    pub shading: bool,
    /// Draw the colour legend on the right when a field is given (it reserves a strip of the width).
    pub legend: bool,
    /// Integer text scale (1 = 13-px text); `None` picks max(1, round(min(width, height)/400)).
    pub font_scale: Option<u32>,
    /// The ground plane and rigid bodies drawn with the sheet (default: none).
    pub decor: Decor,
}

impl Default for RenderOptions {
    /// 640×480, white background, shading and legend on, no wireframe, no title, automatic font scale.
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            background: [255, 255, 255],
            wireframe: false,
            title: None,
            shading: true,
            legend: true,
            font_scale: None,
            decor: Decor::default(),
        }
    }
}

impl RenderOptions {
    /// Default options at the given size.
    #[must_use]
    pub fn sized(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            ..Self::default()
        }
    }

    /// Sets the title.
    #[must_use]
    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    fn text_scale(&self) -> u32 {
        self.font_scale.unwrap_or_else(|| {
            let m = f64::from(self.width.min(self.height));
            ((m / 400.0).round() as u32).max(1)
        })
    }
}

/// What [`render_mesh_with_stats`] drew and what it had to skip.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Faces rasterized (at least partly inside the plot area and in front of the camera).
    pub faces_drawn: usize,
    /// Faces skipped because an index was out of range or a corner position was not finite.
    pub faces_invalid: usize,
    /// Faces skipped because a corner was at or behind the perspective eye plane (no near clipping).
    pub faces_behind_camera: usize,
    /// Faces skipped because their projection has (near) zero area (edge-on or degenerate).
    pub faces_degenerate: usize,
    /// Number of field entries that are NaN or ±∞; those vertices are drawn in [`FLAG_COLOR`].
    pub nonfinite_field_values: usize,
    /// Whether the field's length differed from the vertex count (missing entries count as non-finite).
    pub field_len_mismatch: bool,
    /// Pixels covered by the mesh (and the decor's bodies).
    pub pixels_covered: usize,
    /// Pixels of the decor's ground plane left visible (not covered by the mesh or a body).
    pub ground_pixels: usize,
}

// ---------------------------------------------------------------------------------------------------
// Text and primitive drawing

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && x < i64::from(img.width()) && y < i64::from(img.height()) {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}

fn fill_rect(img: &mut RgbImage, x0: i64, y0: i64, w: i64, h: i64, c: [u8; 3]) {
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            put(img, x, y, c);
        }
    }
}

/// Truncates `text` with a trailing `..` so it fits in `max_width` pixels at `scale`.
fn fit_text(text: &str, max_width: u32, scale: u32) -> String {
    if text_width(text, scale) <= max_width {
        return text.to_string();
    }
    let mut chars: Vec<char> = text.chars().collect();
    while !chars.is_empty() {
        chars.pop();
        let s: String = chars.iter().collect::<String>() + "..";
        if text_width(&s, scale) <= max_width {
            return s;
        }
    }
    String::new()
}

/// Draws the title centred in a strip at the top; returns the strip height (0 without a title).
fn draw_title(img: &mut RgbImage, title: Option<&str>, s: u32, fg: [u8; 3]) -> u32 {
    let Some(title) = title else { return 0 };
    let pad = 3 * s;
    let text = fit_text(title, img.width().saturating_sub(2 * pad), s);
    let x = (i64::from(img.width()) - i64::from(text_width(&text, s))) / 2;
    draw_text(img, x.max(0), i64::from(pad), &text, s, fg);
    line_height(s) + 2 * pad
}

/// A colour that contrasts with `bg`: near-black on light backgrounds, near-white on dark ones.
fn ink_for(bg: [u8; 3]) -> [u8; 3] {
    let luma = 0.299 * f64::from(bg[0]) + 0.587 * f64::from(bg[1]) + 0.114 * f64::from(bg[2]);
    if luma > 128.0 {
        [20, 20, 20]
    } else {
        [235, 235, 235]
    }
}

/// The legend contents, computed before layout so the plot area can be sized around it.
struct Legend {
    name: String,
    map: ColorMap,
    labels: [String; 3],
    nonfinite: usize,
    scale: u32,
}

impl Legend {
    fn bar_width(&self) -> u32 {
        12 * self.scale
    }
    fn pad(&self) -> u32 {
        6 * self.scale
    }
    fn label_width(&self) -> u32 {
        self.labels
            .iter()
            .map(|l| text_width(l, self.scale))
            .max()
            .unwrap_or(0)
    }
    /// Width of the strip reserved on the right of the image.
    fn width(&self) -> u32 {
        let s = self.scale;
        self.pad() + self.bar_width() + 3 * s + 4 * s + self.label_width() + self.pad()
    }

    fn draw(&self, img: &mut RgbImage, top: u32, fg: [u8; 3]) {
        let s = self.scale;
        let (w, h) = (i64::from(img.width()), i64::from(img.height()));
        let lh = i64::from(line_height(s));
        let strip_x = w - i64::from(self.width());
        let bar_x = strip_x + i64::from(self.pad());
        let avail = h - i64::from(top);
        // Bar: 60% of the plot height, centred, leaving room for the caption above and the count below.
        let bar_h = ((avail as f64 * 0.6) as i64)
            .max(4 * lh)
            .min(avail - 3 * lh);
        if bar_h < 2 {
            return;
        }
        let bar_y = i64::from(top) + (avail - bar_h) / 2;
        let bw = i64::from(self.bar_width());
        for dy in 0..bar_h {
            let t = 1.0 - dy as f64 / (bar_h - 1).max(1) as f64;
            fill_rect(img, bar_x, bar_y + dy, bw, 1, self.map.color(t));
        }
        // Frame.
        let frame = [90, 90, 90];
        fill_rect(img, bar_x - 1, bar_y - 1, bw + 2, 1, frame);
        fill_rect(img, bar_x - 1, bar_y + bar_h, bw + 2, 1, frame);
        fill_rect(img, bar_x - 1, bar_y - 1, 1, bar_h + 2, frame);
        fill_rect(img, bar_x + bw, bar_y - 1, 1, bar_h + 2, frame);
        // Ticks and labels: max at the top, mid, min at the bottom.
        let glyph_h = i64::from(line_height(s)) - i64::from(3 * s);
        let tick_x = bar_x + bw + 1;
        let label_x = tick_x + i64::from(3 * s + 4 * s);
        for (k, label) in self.labels.iter().enumerate() {
            let y = bar_y + (bar_h - 1) * (2 - k as i64) / 2;
            fill_rect(img, tick_x, y, i64::from(3 * s), i64::from(s), fg);
            draw_text(img, label_x, y - glyph_h / 2, label, s, fg);
        }
        // Caption above the bar, right-aligned to the image edge if it is wider than the strip.
        let name = fit_text(&self.name, img.width().saturating_sub(2 * self.pad()), s);
        let nw = i64::from(text_width(&name, s));
        let nx = bar_x.min(w - i64::from(self.pad()) - nw).max(0);
        draw_text(img, nx, bar_y - lh - i64::from(2 * s), &name, s, fg);
        if self.nonfinite > 0 {
            let text = format!("non-finite: {}", self.nonfinite);
            let tw = i64::from(text_width(&text, s));
            let tx = bar_x.min(w - i64::from(self.pad()) - tw).max(0);
            draw_text(
                img,
                tx,
                bar_y + bar_h + i64::from(4 * s),
                &text,
                s,
                FLAG_COLOR,
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------------
// Mesh rendering

/// Base (unlit) surface colour when no field is given.
const BASE_COLOR: [f64; 3] = [0.78, 0.80, 0.86];
/// Multiplier applied to the colour of back faces (warmer, darker) when shading is on.
const BACK_TINT: [f64; 3] = [0.95, 0.82, 0.70];
/// Ambient light fraction; the rest is Lambert diffuse from the key light.
const AMBIENT: f64 = 0.30;
/// Wireframe blend: pixel = (1 − a)·surface + a·WIRE_COLOR within half a line width of an edge.
const WIRE_COLOR: [f64; 3] = [0.08, 0.08, 0.10];
const WIRE_ALPHA: f64 = 0.65;

/// Renders a triangle mesh; see [`render_mesh_with_stats`], which also reports what was skipped.
#[must_use]
pub fn render_mesh(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    field: Option<(&[f64], &FieldStyle)>,
    camera: &Camera,
    opts: &RenderOptions,
) -> RgbImage {
    render_mesh_with_stats(positions, faces, field, camera, opts).0
}

/// Renders a triangle mesh with an optional per-vertex scalar field.
///
/// - `positions[v]`: world position of vertex v. `faces[f]`: the three vertex indices of face f; the
///   winding (counter-clockwise seen from the front) decides which side gets the back-face tint.
/// - `field`: `values[v]` is the field at vertex v (any unit), mapped by the [`FieldStyle`]. Values are
///   interpolated as scalars across each face and then colour-mapped. Where the nearest corner of a
///   pixel's face has a non-finite value the pixel is [`FLAG_COLOR`]; otherwise non-finite corners are
///   left out of the interpolation. Missing entries (field shorter than `positions`) count as non-finite.
/// - Layout: an optional title strip at the top; with a field and `opts.legend`, a legend strip on the
///   right; the camera frames the remaining plot area (its centre is `camera.target`).
///
/// Never panics on bad data: invalid faces are skipped and counted in the returned [`RenderStats`]; with
/// no drawable faces the image is the background plus title (and legend).
#[must_use]
pub fn render_mesh_with_stats(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    field: Option<(&[f64], &FieldStyle)>,
    camera: &Camera,
    opts: &RenderOptions,
) -> (RgbImage, RenderStats) {
    let mut stats = RenderStats::default();
    let mut img = RgbImage::from_pixel(opts.width, opts.height, Rgb(opts.background));
    let s = opts.text_scale();
    let fg = ink_for(opts.background);
    let n = positions.len();
    let (vertex_t, legend) = match field {
        Some((values, style)) => field_parameters(values, style, n, opts, &mut stats),
        None => (Vec::new(), None),
    };

    let top = draw_title(&mut img, opts.title.as_deref(), s, fg).min(opts.height);
    let legend_w = legend.as_ref().map_or(0, |l| l.width().min(opts.width / 2));
    if let Some(l) = &legend {
        l.draw(&mut img, top, fg);
    }
    let area = PlotArea {
        x: 0,
        y: top,
        w: opts.width - legend_w,
        h: opts.height - top,
    };
    if area.w == 0 || area.h == 0 || n == 0 || faces.is_empty() {
        if n == 0 {
            stats.faces_invalid = faces.len();
        }
        return (img, stats);
    }

    // The decor's bodies join the mesh as extra faces with a solid colour each (appended, so
    // the sheet's vertex and face indices are unchanged).
    let decor = &opts.decor;
    let (all_pos, all_faces, solids) = with_bodies(positions, faces, &decor.bodies);
    let raster = Rasterizer::new(
        &all_pos,
        &all_faces,
        &vertex_t,
        field.map(|(_, style)| style.map),
        camera,
        area,
        opts,
    );
    let mut zbuf = vec![f64::INFINITY; (opts.width as usize) * (opts.height as usize)];
    let mut ground_depth = Vec::new();
    if let Some(g) = decor.ground.filter(|g| g.is_finite()) {
        ground_depth = draw_ground(
            g,
            &all_pos,
            &all_faces,
            &raster.proj,
            area,
            &mut img,
            &mut zbuf,
        );
    }
    for (k, f) in all_faces.iter().enumerate() {
        let solid = solids.get(k).copied().flatten();
        match raster.setup(f, solid) {
            Ok(face) => {
                stats.faces_drawn += 1;
                raster.fill(&face, &mut img, &mut zbuf);
            }
            Err(Skip::Invalid) => stats.faces_invalid += 1,
            Err(Skip::BehindCamera) => stats.faces_behind_camera += 1,
            Err(Skip::Degenerate) => stats.faces_degenerate += 1,
            Err(Skip::OutsidePlot) => {}
        }
    }
    // A pixel still at its ground depth shows the ground; any other finite depth, a face.
    let on_ground = |k: usize| {
        ground_depth
            .get(k)
            .is_some_and(|g| g.is_finite() && zbuf[k] == *g)
    };
    stats.ground_pixels = (0..zbuf.len()).filter(|&k| on_ground(k)).count();
    stats.pixels_covered = (0..zbuf.len())
        .filter(|&k| zbuf[k].is_finite() && !on_ground(k))
        .count();
    (img, stats)
}

/// The sheet with the `bodies` appended (placed by their poses): positions, faces (body indices shifted past the
/// sheet's vertices; a body face with an index outside its body is made invalid) and the
/// per-face solid colour (linear [0, 1]; `None` for the sheet's faces; empty without bodies).
#[allow(clippy::type_complexity)]
fn with_bodies<'p>(
    positions: &'p [[f64; 3]],
    faces: &'p [[u32; 3]],
    bodies: &[Body],
) -> (
    std::borrow::Cow<'p, [[f64; 3]]>,
    std::borrow::Cow<'p, [[u32; 3]]>,
    Vec<Option<[f64; 3]>>,
) {
    use std::borrow::Cow;
    if bodies.is_empty() {
        return (Cow::Borrowed(positions), Cow::Borrowed(faces), Vec::new());
    }
    let mut pos = positions.to_vec();
    let mut tris = faces.to_vec();
    let mut solid = vec![None; faces.len()];
    for b in bodies {
        let base = pos.len() as u64;
        let n = b.positions.len() as u64;
        pos.extend(b.world_positions());
        let color = srgb_to_unit(b.color);
        for t in &b.triangles {
            // An index outside the body points past every vertex: counted as invalid.
            tris.push(t.map(|i| {
                if u64::from(i) < n {
                    u32::try_from(base + u64::from(i)).unwrap_or(u32::MAX)
                } else {
                    u32::MAX
                }
            }));
            solid.push(Some(color));
        }
    }
    (Cow::Owned(pos), Cow::Owned(tris), solid)
}

/// An sRGB byte triple as the renderer's unit colour c/255 per channel.
fn srgb_to_unit(c: [u8; 3]) -> [f64; 3] {
    c.map(|x| f64::from(x) / 255.0)
}

/// Ground colour (unit sRGB) and the two shades of its checker (multipliers).
const GROUND_COLOR: [f64; 3] = [0.90, 0.89, 0.86];
const GROUND_CHECKER: [f64; 2] = [1.0, 0.955];
/// Darkest shadow: the ground's colour is multiplied by 1 − this where a face lies on it.
const SHADOW_STRENGTH: f64 = 0.55;
/// Direction towards the shadow's light (unnormalized, +z up): overhead, a little from +x +y.
const SHADOW_LIGHT: V3 = [0.25, 0.35, 1.0];
/// Shadow-map cells across the ground square, and the box-blur radius in cells (two passes).
const SHADOW_CELLS: usize = 160;
const SHADOW_BLUR: usize = 3;

/// The ground square: centre (x, y) and half side (m), about the xy bounding box of the finite
/// points, 1.6 × the larger of its half sides and its height (at least 10⁻⁶ m), so the shadow
/// lies on it for any pose.
fn ground_square(points: &[[f64; 3]], g: f64) -> Option<([f64; 2], f64)> {
    let (lo, hi) = bounding_box(points)?;
    let half = (0.5 * (hi[0] - lo[0]))
        .max(0.5 * (hi[1] - lo[1]))
        .max(hi[2] - g)
        .max(1e-6);
    Some(([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])], 1.6 * half))
}

/// The soft shadow of `faces` on the ground z = `g` inside the square (`centre`, `half`):
/// darkness ∈ [0, [`SHADOW_STRENGTH`]] per cell of a [`SHADOW_CELLS`]² map (row-major, x fast).
///
/// Each face with a corner above the ground is projected along [`SHADOW_LIGHT`] onto the ground
/// (p′ = p − ((p_z − g)/l_z) l) and fills the cells whose centres it covers with darkness
/// S (0.35 + 0.65 e^(−h/H)), h its centroid's height above the ground, H = half/2: contact
/// shadows are darkest, high ones faint. The map is then box-blurred twice (radius
/// [`SHADOW_BLUR`] cells) for a soft edge.
fn shadow_map(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    g: f64,
    centre: [f64; 2],
    half: f64,
) -> Vec<f64> {
    let n = SHADOW_CELLS;
    let mut map = vec![0.0f64; n * n];
    let l = try_normalize(SHADOW_LIGHT).unwrap_or([0.0, 0.0, 1.0]);
    let cell = 2.0 * half / n as f64;
    // Ground (x, y) → continuous cell coordinates.
    let to_cell = |p: V3| -> [f64; 2] {
        let t = (p[2] - g) / l[2];
        [
            (p[0] - t * l[0] - (centre[0] - half)) / cell,
            (p[1] - t * l[1] - (centre[1] - half)) / cell,
        ]
    };
    for f in faces {
        let Some(p) = valid_corners(positions, f) else {
            continue;
        };
        if p.iter().all(|q| q[2] < g) {
            continue;
        }
        let h = ((p[0][2] + p[1][2] + p[2][2]) / 3.0 - g).max(0.0);
        let dark = SHADOW_STRENGTH * (0.35 + 0.65 * (-h / (0.5 * half)).exp());
        let c = p.map(to_cell);
        let area =
            (c[1][0] - c[0][0]) * (c[2][1] - c[0][1]) - (c[1][1] - c[0][1]) * (c[2][0] - c[0][0]);
        if !(area.is_finite() && area.abs() > 1e-12) {
            continue;
        }
        let lo = |k: usize| c.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min);
        let hi = |k: usize| c.iter().map(|v| v[k]).fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = (
            (lo(0) - 0.5).ceil().max(0.0),
            (hi(0) - 0.5).floor().min(n as f64 - 1.0),
        );
        let (y0, y1) = (
            (lo(1) - 0.5).ceil().max(0.0),
            (hi(1) - 0.5).floor().min(n as f64 - 1.0),
        );
        if x0 > x1 || y0 > y1 {
            continue;
        }
        for j in y0 as usize..=y1 as usize {
            for i in x0 as usize..=x1 as usize {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let e = |a: [f64; 2], b: [f64; 2]| {
                    (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
                };
                let b = [e(c[1], c[2]), e(c[2], c[0]), e(c[0], c[1])].map(|v| v / area);
                if b.iter().all(|&v| v >= 0.0) {
                    let m = &mut map[j * n + i];
                    *m = m.max(dark);
                }
            }
        }
    }
    for _ in 0..2 {
        map = box_blur(&map, n, SHADOW_BLUR);
    }
    map
}

/// Separable box blur of the n × n row-major `map` with radius `r` cells (the mean over the
/// (2r + 1)² cells around each, clipped at the edges and averaged over those inside).
fn box_blur(map: &[f64], n: usize, r: usize) -> Vec<f64> {
    let pass = |src: &[f64], horizontal: bool| -> Vec<f64> {
        let mut out = vec![0.0; n * n];
        for a in 0..n {
            for b in 0..n {
                let (lo, hi) = (b.saturating_sub(r), (b + r).min(n - 1));
                let sum: f64 = (lo..=hi)
                    .map(|k| {
                        if horizontal {
                            src[a * n + k]
                        } else {
                            src[k * n + a]
                        }
                    })
                    .sum();
                let v = sum / (hi - lo + 1) as f64;
                if horizontal {
                    out[a * n + b] = v;
                } else {
                    out[b * n + a] = v;
                }
            }
        }
        out
    };
    pass(&pass(map, true), false)
}

/// Draws the ground plane z = `g` into the plot area behind everything: per pixel the ray
/// through its centre meets the plane at view depth t (perspective: eye + t (f + x r + y u);
/// orthographic: the pixel's point on the view plane + t f), and inside the ground square
/// ([`ground_square`] of `positions`) the pixel gets [`GROUND_COLOR`] × checker × (1 − shadow)
/// and depth t in `zbuf`. Nothing is drawn when the eye is not above the ground. Returns the
/// ground depth per pixel (∞ where there is no ground).
fn draw_ground(
    g: f64,
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    proj: &Projector,
    area: PlotArea,
    img: &mut RgbImage,
    zbuf: &mut [f64],
) -> Vec<f64> {
    let width = img.width() as usize;
    let mut depth = vec![f64::INFINITY; zbuf.len()];
    let b = &proj.basis;
    let above = if proj.perspective {
        b.eye[2] > g
    } else {
        b.forward[2] < 0.0
    };
    let Some((centre, half)) = ground_square(positions, g).filter(|_| above) else {
        return depth;
    };
    let shadow = shadow_map(positions, faces, g, centre, half);
    let n = SHADOW_CELLS;
    let checker = half / 4.0;
    let (cx, cy, s) = (proj.centre.0, proj.centre.1, proj.scale);
    for py in area.y..area.y + area.h {
        for px in area.x..area.x + area.w {
            let xv = (f64::from(px) + 0.5 - cx) / s;
            let yv = -(f64::from(py) + 0.5 - cy) / s;
            let side = add(scale(b.right, xv), scale(b.up, yv));
            let (origin, dir) = if proj.perspective {
                (b.eye, add(b.forward, side))
            } else {
                (add(b.eye, side), b.forward)
            };
            if dir[2].abs() < 1e-12 {
                continue;
            }
            let t = (g - origin[2]) / dir[2];
            if !(t.is_finite() && t > 0.0) {
                continue;
            }
            let hit = add(origin, scale(dir, t));
            let (u, v) = (
                (hit[0] - centre[0] + half) / (2.0 * half),
                (hit[1] - centre[1] + half) / (2.0 * half),
            );
            if !((0.0..1.0).contains(&u) && (0.0..1.0).contains(&v)) {
                continue;
            }
            let cell =
                ((v * n as f64) as usize).min(n - 1) * n + ((u * n as f64) as usize).min(n - 1);
            let parity = ((hit[0] / checker).floor() + (hit[1] / checker).floor()).rem_euclid(2.0);
            let shade = GROUND_CHECKER[usize::from(parity >= 1.0)] * (1.0 - shadow[cell]);
            let k = py as usize * width + px as usize;
            depth[k] = t;
            zbuf[k] = t;
            let c = GROUND_COLOR.map(|x| (x * shade * 255.0).round().clamp(0.0, 255.0) as u8);
            img.put_pixel(px, py, Rgb(c));
        }
    }
    depth
}

/// The ray (origin, direction; not unit) through the centre of pixel (`px`, `py`) of a
/// `width` × `height` render by `camera` whose plot area is the whole image (no title, no
/// legend): the ray [`draw_ground`] intersects with the ground, for tests that need to know what
/// a pixel shows.
#[cfg(test)]
pub(crate) fn pixel_ray(camera: &Camera, width: u32, height: u32, px: u32, py: u32) -> (V3, V3) {
    let area = PlotArea {
        x: 0,
        y: 0,
        w: width,
        h: height,
    };
    let proj = Projector::new(camera, area);
    let b = &proj.basis;
    let xv = (f64::from(px) + 0.5 - proj.centre.0) / proj.scale;
    let yv = -(f64::from(py) + 0.5 - proj.centre.1) / proj.scale;
    let side = add(scale(b.right, xv), scale(b.up, yv));
    if proj.perspective {
        (b.eye, add(b.forward, side))
    } else {
        (add(b.eye, side), b.forward)
    }
}

/// The field step of [`render_mesh_with_stats`]: the per-vertex parameter t ∈ [0, 1] of
/// `values` under `style` for each of the `n` vertices (NaN = non-finite or missing, drawn in
/// [`FLAG_COLOR`]), and the legend when `opts.legend` is set. Records the length mismatch and the
/// non-finite count in `stats`.
fn field_parameters(
    values: &[f64],
    style: &FieldStyle,
    n: usize,
    opts: &RenderOptions,
    stats: &mut RenderStats,
) -> (Vec<f64>, Option<Legend>) {
    stats.field_len_mismatch = values.len() != n;
    let range = style.resolved_range(values);
    let vertex_t = (0..n)
        .map(|v| style.normalize(values.get(v).copied().unwrap_or(f64::NAN), range))
        .collect();
    stats.nonfinite_field_values =
        values.iter().filter(|v| !v.is_finite()).count() + n.saturating_sub(values.len());
    let legend = opts.legend.then(|| {
        let ticks = [0.0, 0.5, 1.0].map(|t| style.value_at(t, range));
        let labels = format_ticks(&ticks);
        let name = if style.log {
            format!("{} (log)", style.name)
        } else {
            style.name.clone()
        };
        Legend {
            name,
            map: style.map,
            labels: [labels[0].clone(), labels[1].clone(), labels[2].clone()],
            nonfinite: stats.nonfinite_field_values,
            scale: opts.text_scale(),
        }
    });
    (vertex_t, legend)
}

/// The plot area [x, x + w) × [y, y + h) of the image, in pixels: the image less the title and
/// legend strips.
#[derive(Clone, Copy, Debug)]
struct PlotArea {
    x: u32,
    y: u32,
    w: u32,
    h: u32,
}

/// World → pixel projection of one render: view coordinates (x, y, z) = ((p − eye)·r,
/// (p − eye)·u, (p − eye)·f) in the camera's [`ViewBasis`], then pixel (cx + s·x/z, cy − s·y/z)
/// (perspective, s = (half the plot area's shorter side) / tan(fov/2)) or (cx + s·x, cy − s·y)
/// (orthographic, s = half the shorter side / half-extent), with (cx, cy) the plot area's centre.
struct Projector {
    basis: ViewBasis,
    perspective: bool,
    /// s, pixels per world unit at unit depth (perspective) or per world unit (orthographic).
    scale: f64,
    centre: (f64, f64),
    /// Perspective near plane: 10⁻⁶ of the eye–target distance (at least 10⁻¹²), world units.
    near: f64,
}

impl Projector {
    fn new(camera: &Camera, area: PlotArea) -> Self {
        let basis = camera.basis();
        let half_short = 0.5 * f64::from(area.w.min(area.h));
        let centre = (
            f64::from(area.x) + 0.5 * f64::from(area.w),
            f64::from(area.y) + 0.5 * f64::from(area.h),
        );
        let (perspective, scale) = match camera.projection {
            Projection::Perspective { fov_deg } => {
                let f = fov_deg.clamp(1.0, 179.0).to_radians();
                (true, half_short / (0.5 * f).tan())
            }
            Projection::Orthographic { half_extent } => {
                let h = if half_extent.is_finite() && half_extent > 0.0 {
                    half_extent
                } else {
                    1.0
                };
                (false, half_short / h)
            }
        };
        let near = 1e-6 * norm(sub(camera.target, camera.eye)).max(1e-12);
        Self {
            basis,
            perspective,
            scale,
            centre,
            near,
        }
    }

    /// `p` in pixels: (px, py, depth z, weight w = 1/z or 1); `None` at or behind the near plane.
    fn project(&self, p: V3) -> Option<[f64; 4]> {
        let b = &self.basis;
        let (cx, cy, s) = (self.centre.0, self.centre.1, self.scale);
        let d = sub(p, b.eye);
        let (x, y, z) = (dot(d, b.right), dot(d, b.up), dot(d, b.forward));
        if self.perspective {
            if z <= self.near {
                return None;
            }
            Some([cx + s * x / z, cy - s * y / z, z, 1.0 / z])
        } else {
            Some([cx + s * x, cy - s * y, z, 1.0])
        }
    }

    /// Unit direction from a surface point `p` towards the viewer: towards the eye (perspective)
    /// or −forward (orthographic); not normalized for perspective.
    fn to_viewer(&self, p: V3) -> V3 {
        if self.perspective {
            sub(self.basis.eye, p)
        } else {
            scale(self.basis.forward, -1.0)
        }
    }
}

/// Why a face was not rasterized (see [`RenderStats`]).
enum Skip {
    Invalid,
    BehindCamera,
    Degenerate,
    /// Its pixel box misses the plot area (not counted).
    OutsidePlot,
}

/// One face ready to fill: its projected corners and the per-face shading terms.
struct FaceSetup {
    /// Projected corners (px, py, z, w), see [`Projector::project`].
    q: [[f64; 4]; 3],
    /// Twice the signed pixel area, [`edge_fn`]`(q0, q1, q2)`.
    area: f64,
    /// Whether the face normal points towards the viewer.
    front: bool,
    /// +1 for front faces, −1 for back faces: flips normals towards the viewer.
    side: f64,
    /// Unit face normal towards the viewer (−forward when degenerate).
    face_unit: V3,
    /// Pixel length of the edge opposite each corner (for the wireframe distance).
    edge_len: [f64; 3],
    /// Pixel box [x0, x1] × [y0, y1] clipped to the plot area, inclusive.
    bbox: (u32, u32, u32, u32),
    /// Field parameter t at the corners (`None` without a field).
    tv: [Option<f64>; 3],
    /// Area-weighted vertex normals at the corners (zero without shading).
    nv: [V3; 3],
    /// A body's unlit colour (linear in [0, 1]); `None` for the sheet's faces.
    solid: Option<[f64; 3]>,
}

/// The edge function of the pixel-space segment a → b at (x, y): positive on its left, zero on
/// it; (b − a) × ((x, y) − a), pixels².
fn edge_fn(a: [f64; 4], b: [f64; 4], x: f64, y: f64) -> f64 {
    (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
}

/// What the face loop of [`render_mesh_with_stats`] needs, fixed for one render.
struct Rasterizer<'a> {
    positions: &'a [[f64; 3]],
    /// Per-vertex field parameter t (NaN = flagged); empty without a field.
    vertex_t: &'a [f64],
    /// The field's colour map; `None` draws [`BASE_COLOR`].
    map: Option<ColorMap>,
    /// Area-weighted vertex normals Σ (p₁ − p₀) × (p₂ − p₀) over the valid faces (zero without
    /// shading).
    normals: Vec<V3>,
    /// Unit key light direction in world space, from the viewer's side, upper left.
    light: V3,
    proj: Projector,
    area: PlotArea,
    shading: bool,
    wireframe: bool,
    /// Half the wireframe line width, pixels: 0.6 × text scale.
    wire_half: f64,
    width: usize,
    /// [`BASE_COLOR`] × [`BACK_TINT`].
    base_back: [f64; 3],
}

impl<'a> Rasterizer<'a> {
    fn new(
        positions: &'a [[f64; 3]],
        faces: &[[u32; 3]],
        vertex_t: &'a [f64],
        map: Option<ColorMap>,
        camera: &Camera,
        area: PlotArea,
        opts: &RenderOptions,
    ) -> Self {
        let proj = Projector::new(camera, area);
        let mut normals = vec![[0.0; 3]; positions.len()];
        if opts.shading {
            for f in faces {
                if let Some(p) = valid_corners(positions, f) {
                    let fn_ = cross(sub(p[1], p[0]), sub(p[2], p[0]));
                    for &i in f {
                        normals[i as usize] = add(normals[i as usize], fn_);
                    }
                }
            }
        }
        let b = &proj.basis;
        let light = try_normalize(add(
            add(scale(b.forward, -1.0), scale(b.up, 0.55)),
            scale(b.right, -0.35),
        ))
        .unwrap_or([0.0, 0.0, 1.0]);
        Self {
            positions,
            vertex_t,
            map,
            normals,
            light,
            proj,
            area,
            shading: opts.shading,
            wireframe: opts.wireframe,
            wire_half: 0.6 * f64::from(opts.text_scale()),
            width: opts.width as usize,
            base_back: std::array::from_fn(|c| BASE_COLOR[c] * BACK_TINT[c]),
        }
    }

    /// Validates and projects face `f` (drawn in the unlit colour `solid` when given: a body),
    /// or says why it is skipped.
    fn setup(&self, f: &[u32; 3], solid: Option<[f64; 3]>) -> Result<FaceSetup, Skip> {
        let p = valid_corners(self.positions, f).ok_or(Skip::Invalid)?;
        let (Some(q0), Some(q1), Some(q2)) = (
            self.proj.project(p[0]),
            self.proj.project(p[1]),
            self.proj.project(p[2]),
        ) else {
            return Err(Skip::BehindCamera);
        };
        let q = [q0, q1, q2];
        let area = edge_fn(q[0], q[1], q[2][0], q[2][1]);
        if area.is_nan() || area.abs() <= 1e-12 {
            return Err(Skip::Degenerate);
        }
        let face_n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
        let front = dot(face_n, self.proj.to_viewer(p[0])) >= 0.0;
        let side = if front { 1.0 } else { -1.0 };
        let back = scale(self.proj.basis.forward, -1.0);
        let face_unit = try_normalize(scale(face_n, side)).unwrap_or(back);
        let edge_len = [
            norm([q[2][0] - q[1][0], q[2][1] - q[1][1], 0.0]),
            norm([q[0][0] - q[2][0], q[0][1] - q[2][1], 0.0]),
            norm([q[1][0] - q[0][0], q[1][1] - q[0][1], 0.0]),
        ];
        let bbox = self.pixel_box(&q).ok_or(Skip::OutsidePlot)?;
        Ok(FaceSetup {
            q,
            area,
            front,
            side,
            face_unit,
            edge_len,
            bbox,
            tv: f.map(|i| self.vertex_t.get(i as usize).copied()),
            nv: f.map(|i| self.normals[i as usize]),
            solid,
        })
    }

    /// The pixels whose centres (i + 0.5, j + 0.5) may lie in the triangle `q`, clipped to the
    /// plot area; `None` when none do.
    fn pixel_box(&self, q: &[[f64; 4]; 3]) -> Option<(u32, u32, u32, u32)> {
        let a = self.area;
        let min_x = q.iter().map(|v| v[0]).fold(f64::INFINITY, f64::min);
        let max_x = q.iter().map(|v| v[0]).fold(f64::NEG_INFINITY, f64::max);
        let min_y = q.iter().map(|v| v[1]).fold(f64::INFINITY, f64::min);
        let max_y = q.iter().map(|v| v[1]).fold(f64::NEG_INFINITY, f64::max);
        let x0 = (min_x - 0.5).ceil().max(f64::from(a.x));
        let x1 = (max_x - 0.5).floor().min(f64::from(a.x + a.w) - 1.0);
        let y0 = (min_y - 0.5).ceil().max(f64::from(a.y));
        let y1 = (max_y - 0.5).floor().min(f64::from(a.y + a.h) - 1.0);
        (x0 <= x1 && y0 <= y1).then_some((x0 as u32, x1 as u32, y0 as u32, y1 as u32))
    }

    /// Fills the pixels of `face` whose centres lie inside it (barycentrics b_i = e_i / area ≥ 0)
    /// and are strictly nearer than the z-buffer `zbuf` (row-major, image width); on ties the
    /// face drawn first stays.
    fn fill(&self, face: &FaceSetup, img: &mut RgbImage, zbuf: &mut [f64]) {
        let q = &face.q;
        let (x0, x1, y0, y1) = face.bbox;
        for py in y0..=y1 {
            let yc = f64::from(py) + 0.5;
            for px in x0..=x1 {
                let xc = f64::from(px) + 0.5;
                let e = [
                    edge_fn(q[1], q[2], xc, yc),
                    edge_fn(q[2], q[0], xc, yc),
                    edge_fn(q[0], q[1], xc, yc),
                ];
                let b = e.map(|ei| ei / face.area);
                if b.iter().any(|&bi| bi < 0.0) {
                    continue;
                }
                // Perspective-correct weights λ_i = b_i w_i / Σ b_j w_j.
                let bw = [b[0] * q[0][3], b[1] * q[1][3], b[2] * q[2][3]];
                let sum = bw[0] + bw[1] + bw[2];
                if sum.is_nan() || sum <= 0.0 {
                    continue;
                }
                let lam = bw.map(|x| x / sum);
                let z = lam[0] * q[0][2] + lam[1] * q[1][2] + lam[2] * q[2][2];
                let k = py as usize * self.width + px as usize;
                // Strictly nearer wins (NaN depth never does): on ties the first face drawn stays.
                if z.partial_cmp(&zbuf[k]) != Some(std::cmp::Ordering::Less) {
                    continue;
                }
                zbuf[k] = z;
                img.put_pixel(px, py, Rgb(self.pixel_color(face, lam, e)));
            }
        }
    }

    /// The sRGB colour of a pixel of `face` with perspective-correct weights `lam` and edge
    /// values `e` ([`edge_fn`] of the edge opposite each corner, pixels²).
    ///
    /// Unlit colour c (linear in [0, 1] per channel): the field colour ([`field_color`]), or
    /// without a field [`BASE_COLOR`] (× [`BACK_TINT`] for back faces when shading). With
    /// shading, c ← c · (A + (1 − A) max(0, n·l)) · tint, A = [`AMBIENT`], n the interpolated
    /// vertex normal turned to the viewer (the face normal where it points away), l the key
    /// light, tint = [`BACK_TINT`] for back faces with a field. The flag colour stays unlit so
    /// it is unmistakable. Wireframe: within `wire_half` pixels of an edge (|e_i| / edge
    /// length) the colour is blended with [`WIRE_COLOR`] at [`WIRE_ALPHA`]. Returns
    /// round(255 c), clamped.
    fn pixel_color(&self, face: &FaceSetup, lam: [f64; 3], e: [f64; 3]) -> [u8; 3] {
        let front = face.front;
        let mut color = match (face.solid, self.map) {
            (Some(c), _) => Some(c),
            (None, Some(map)) => field_color(face.tv, lam, map),
            (None, None) if front || !self.shading => Some(BASE_COLOR),
            (None, None) => Some(self.base_back),
        };
        if let (Some(c), true) = (&mut color, self.shading) {
            let nv = &face.nv;
            let ni = add(
                add(scale(nv[0], lam[0]), scale(nv[1], lam[1])),
                scale(nv[2], lam[2]),
            );
            let nrm = try_normalize(scale(ni, face.side))
                .filter(|m| dot(*m, face.face_unit) > 0.0)
                .unwrap_or(face.face_unit);
            let intensity = AMBIENT + (1.0 - AMBIENT) * dot(nrm, self.light).max(0.0);
            let tint = if front || self.map.is_none() || face.solid.is_some() {
                [1.0; 3]
            } else {
                BACK_TINT
            };
            *c = std::array::from_fn(|ch| c[ch] * intensity * tint[ch]);
        }
        let mut rgb = color.unwrap_or(FLAG_COLOR.map(|x| f64::from(x) / 255.0));
        if self.wireframe && face.solid.is_none() {
            let d = (0..3)
                .map(|i| e[i].abs() / face.edge_len[i].max(1e-12))
                .fold(f64::INFINITY, f64::min);
            if d < self.wire_half {
                rgb = std::array::from_fn(|ch| {
                    (1.0 - WIRE_ALPHA) * rgb[ch] + WIRE_ALPHA * WIRE_COLOR[ch]
                });
            }
        }
        rgb.map(|x| (x * 255.0).round().clamp(0.0, 255.0) as u8)
    }
}

/// The world positions of face `f`'s corners, or `None` when an index is out of range or a
/// position is not finite.
fn valid_corners(positions: &[[f64; 3]], f: &[u32; 3]) -> Option<[V3; 3]> {
    let idx = f.map(|i| i as usize);
    if idx.iter().any(|&i| i >= positions.len()) {
        return None;
    }
    let p = idx.map(|i| positions[i]);
    p.iter().all(|q| is_finite3(*q)).then_some(p)
}

/// Field colour at a pixel with perspective-correct corner weights `lam` and corner parameters `tv`
/// (`None` or NaN = non-finite or missing). `None` (flag) when the nearest corner is non-finite;
/// otherwise t is interpolated over the finite corners only, renormalizing their weights.
fn field_color(tv: [Option<f64>; 3], lam: [f64; 3], map: ColorMap) -> Option<[f64; 3]> {
    let t = tv.map(|t| t.unwrap_or(f64::NAN));
    let nearest = (0..3)
        .max_by(|&a, &c| lam[a].total_cmp(&lam[c]))
        .unwrap_or(0);
    if t[nearest].is_nan() {
        return None;
    }
    let (acc, wsum) = t
        .iter()
        .zip(lam)
        .filter(|(ti, _)| !ti.is_nan())
        .fold((0.0, 0.0), |(acc, ws), (ti, li)| (acc + li * ti, ws + li));
    Some(map.color(acc / wsum).map(|x| f64::from(x) / 255.0))
}

// ---------------------------------------------------------------------------------------------------
// Composition

/// Composes figure panels left to right with a label above each (e.g. `["paper", "ours"]`).
///
/// Panels are top-aligned on the background colour of the first panel's top-left pixel (white when
/// there are no panels), separated by a gap of 8·s pixels, where s = max(1, round(max height / 400)) is
/// the text scale. Missing labels are blank; extra labels are ignored; over-long labels are truncated
/// to the panel width. An empty `images` gives a 1×1 white image.
#[must_use]
pub fn side_by_side(images: &[RgbImage], labels: &[&str]) -> RgbImage {
    if images.is_empty() {
        return RgbImage::from_pixel(1, 1, Rgb([255, 255, 255]));
    }
    let max_h = images.iter().map(RgbImage::height).max().unwrap_or(0);
    let s = ((f64::from(max_h) / 400.0).round() as u32).max(1);
    let gap = 8 * s;
    let strip = line_height(s) + 4 * s;
    let total_w = images
        .iter()
        .map(RgbImage::width)
        .fold(0u32, u32::saturating_add)
        .saturating_add(gap.saturating_mul(images.len() as u32 + 1));
    let bg = if images[0].width() > 0 && images[0].height() > 0 {
        images[0].get_pixel(0, 0).0
    } else {
        [255, 255, 255]
    };
    let fg = ink_for(bg);
    let mut out = RgbImage::from_pixel(total_w, max_h + strip + gap, Rgb(bg));
    let mut x = gap;
    for (i, panel) in images.iter().enumerate() {
        if let Some(label) = labels.get(i) {
            let text = fit_text(label, panel.width(), s);
            let lx =
                i64::from(x) + (i64::from(panel.width()) - i64::from(text_width(&text, s))) / 2;
            draw_text(&mut out, lx, i64::from(2 * s), &text, s, fg);
        }
        image::imageops::replace(&mut out, panel, i64::from(x), i64::from(strip));
        x += panel.width() + gap;
    }
    out
}

// ---------------------------------------------------------------------------------------------------
// File output (atomic, through [`crate::output::atomic`])

/// Saves `img` as an 8-bit RGB PNG at `path`, atomically (`path.tmp` in the same directory, flush,
/// `sync_all`, rename, directory fsync). The parent directory must exist. Errors name the path; a
/// zero-sized image is an error (PNG cannot hold it).
pub fn save_png(img: &RgbImage, path: impl AsRef<Path>) -> anyhow::Result<()> {
    use image::ImageEncoder;
    let path = path.as_ref();
    if img.width() == 0 || img.height() == 0 {
        bail!(
            "cannot save {}: the image is {}×{} pixels; render with a non-zero width and height",
            path.display(),
            img.width(),
            img.height()
        );
    }
    write_atomic(path, |w| {
        image::codecs::png::PngEncoder::new(w)
            .write_image(
                img.as_raw(),
                img.width(),
                img.height(),
                image::ExtendedColorType::Rgb8,
            )
            .map_err(io::Error::other)
    })
    .with_context(|| {
        format!(
            "saving PNG {} (through {})",
            path.display(),
            tmp_path(path).display()
        )
    })
}

// ---------------------------------------------------------------------------------------------------
// Animated GIF

/// NeuQuant sampling speed of [`GifWriter`]'s per-frame palettes (gif's `Frame::from_rgb_speed`),
/// 1 (best quality) to 30 (fastest): 10, gif's recommended compromise, good for smooth colour maps.
const GIF_NEUQUANT_SPEED: i32 = 10;

/// Writes an animated, infinitely looping GIF, frame by frame, atomically.
///
/// Frames are encoded as they are added into `path.tmp`; [`GifWriter::finish`] flushes, syncs and
/// renames it onto `path`. Dropping the writer without `finish` removes the temporary file and leaves
/// `path` untouched. All frames must have the first frame's size (at most 65535×65535).
pub struct GifWriter {
    path: PathBuf,
    tmp: PathBuf,
    delay_cs: u16,
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    size: (u32, u32),
    frames: usize,
}

impl GifWriter {
    /// A writer for `path` whose frames are shown for `delay_cs` hundredths of a second each (GIF's
    /// unit; browsers treat 0 and 1 as about 10). Nothing is written until the first frame.
    #[must_use]
    pub fn new(path: impl AsRef<Path>, delay_cs: u16) -> Self {
        let path = path.as_ref().to_path_buf();
        Self {
            tmp: tmp_path(&path),
            path,
            delay_cs,
            encoder: None,
            size: (0, 0),
            frames: 0,
        }
    }

    /// Number of frames added so far.
    #[must_use]
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Quantizes and appends one frame. Errors (naming the path) when the frame is empty, larger than
    /// 65535 pixels on a side, or a different size from the first frame, or when writing fails.
    pub fn add_frame(&mut self, img: &RgbImage) -> anyhow::Result<()> {
        let (w, h) = img.dimensions();
        let (Ok(w16), Ok(h16)) = (u16::try_from(w), u16::try_from(h)) else {
            bail!(
                "GIF {}: frame {} is {w}×{h}; GIF frames are at most 65535×65535",
                self.path.display(),
                self.frames
            );
        };
        if w == 0 || h == 0 {
            bail!(
                "GIF {}: frame {} is {w}×{h}; render with a non-zero size",
                self.path.display(),
                self.frames
            );
        }
        if self.encoder.is_none() {
            let file = File::create(&self.tmp)
                .with_context(|| format!("creating {}", self.tmp.display()))?;
            // No global palette: each frame carries its own NeuQuant palette.
            let mut enc = gif::Encoder::new(BufWriter::new(file), w16, h16, &[])
                .with_context(|| format!("starting GIF {}", self.tmp.display()))?;
            enc.set_repeat(gif::Repeat::Infinite)
                .with_context(|| format!("writing GIF header {}", self.tmp.display()))?;
            self.encoder = Some(enc);
            self.size = (w, h);
        } else if self.size != (w, h) {
            bail!(
                "GIF {}: frame {} is {w}×{h} but the first frame was {}×{}; render all frames at one size",
                self.path.display(),
                self.frames,
                self.size.0,
                self.size.1
            );
        }
        let mut frame = gif::Frame::from_rgb_speed(w16, h16, img.as_raw(), GIF_NEUQUANT_SPEED);
        frame.delay = self.delay_cs;
        let enc = self
            .encoder
            .as_mut()
            .context("GIF encoder missing after initialisation")?;
        enc.write_frame(&frame)
            .with_context(|| format!("writing frame {} to {}", self.frames, self.tmp.display()))?;
        self.frames += 1;
        Ok(())
    }

    /// Writes the trailer, syncs and renames the temporary file onto the final path; returns that path.
    /// Errors when no frame was added (the temporary file, if any, is removed).
    pub fn finish(mut self) -> anyhow::Result<PathBuf> {
        let Some(enc) = self.encoder.take() else {
            bail!(
                "GIF {}: no frames were added; call add_frame at least once",
                self.path.display()
            );
        };
        let result = (|| {
            let w = enc
                .into_inner()
                .with_context(|| format!("finishing GIF {}", self.tmp.display()))?;
            persist(w, &self.tmp, &self.path).with_context(|| {
                format!("writing {} to {}", self.tmp.display(), self.path.display())
            })
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result.map(|()| self.path.clone())
    }
}

impl Drop for GifWriter {
    fn drop(&mut self) {
        if self.encoder.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

// ---------------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests;
