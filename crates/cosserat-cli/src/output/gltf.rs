//! glTF 2.0 export of a run: `animation.glb`, for Blender (File ▸ Import ▸ glTF 2.0), three.js,
//! or any glTF viewer.
//!
//! Layout (one binary `.glb`, one buffer):
//! - the sheet: one mesh whose base attributes are frame 0 (`POSITION`, unit `NORMAL`, and with
//!   a field `COLOR_0`), with one morph target per later frame k ≥ 1 holding the deltas
//!   `POSITION_k − POSITION_0` and `NORMAL_k − NORMAL_0`; an animation drives the node's morph
//!   weights, one-hot at frame k's time (frame 0: all zero), LINEAR between frames, so a viewer
//!   plays the run at its simulated speed and blends linearly between output frames;
//! - `COLOR_0` (linear RGB) is the field's colour map at the *last* frame (core glTF morphs only
//!   positions, normals and tangents, so a per-frame colour cannot be animated);
//! - each [`Body`](super::render::Body) of the [`Decor`]: a node of its own holding the body's
//!   mesh in its body frame, placed by the node's translation and rotation (the body's
//!   [`Pose`]); a body with a pose per frame gets translation and rotation channels (LINEAR:
//!   glTF interpolates the rotation by slerp) at the frame times; the ground (`Decor::ground`)
//!   as a square under the scene;
//! - double-sided materials (metallic 0, roughness 0.9).
//!
//! Axes: this project is +z up (gravity along −z); glTF is +y up. Every point (x, y, z) is
//! written as (x, z, −y) (a rotation by −90° about x, so handedness is kept), and Blender's
//! importer turns it back to (x, y, z): the sheet stands as it does in the simulation. A
//! rotation quaternion (x, y, z, w) becomes (x, z, −y, w) (its axis turned the same way).
//!
//! The document is built with `gltf-json` (re-exported as `gltf::json`) and framed into the GLB
//! container (header, JSON chunk padded with spaces, BIN chunk padded with zeros) by
//! `gltf::binary::Glb`; nothing of the format is written by hand here but the data layout.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use ::gltf::json;
use anyhow::Context;
use json::validation::{Checked::Valid, USize64};
use thiserror::Error;

use super::atomic::write_atomic_bytes;
use super::render::{Decor, FieldStyle, Pose};

/// One output frame of the sheet.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// Simulated time (s).
    pub time: f64,
    /// Vertex positions (m, +z up), one per vertex of the sheet.
    pub positions: &'a [[f64; 3]],
    /// The colour field at the vertices (any unit), when the run colours one.
    pub field: Option<&'a [f64]>,
}

/// What [`glb_bytes`] writes.
#[derive(Clone, Copy, Debug)]
pub struct Animation<'a> {
    /// Scene name (the glTF scene, node and animation names).
    pub name: &'a str,
    /// The sheet's triangles (vertex indices, counter-clockwise from the front).
    pub faces: &'a [[u32; 3]],
    /// The frames, in strictly increasing time.
    pub frames: &'a [Frame<'a>],
    /// The field's colour style with its range fixed; `None`: no `COLOR_0`.
    pub style: Option<&'a FieldStyle>,
    /// The ground and the bodies (each placed by its `pose` when it has no per-frame poses).
    pub decor: &'a Decor,
    /// Per body of `decor.bodies` (same order): its pose at every frame, or empty for a body
    /// that does not move. Missing entries count as empty.
    pub body_poses: &'a [Vec<Pose>],
}

/// Why an animation cannot be written.
#[derive(Debug, Error)]
pub enum GltfError {
    /// No frame to write.
    #[error("glTF export: the run has no frame; write at least frame 0")]
    NoFrames,
    /// A frame or body has the wrong number of vertices.
    #[error("glTF export: {what} has {got} vertices, expected {expected}")]
    VertexCount {
        /// Which frame or body.
        what: String,
        /// Its vertex count.
        got: usize,
        /// The expected count.
        expected: usize,
    },
    /// A body has poses but not one per frame.
    #[error("glTF export: body `{body}` has {got} poses for {frames} frames; give one per frame or none")]
    PoseCount {
        /// The body's name.
        body: String,
        /// Its number of poses.
        got: usize,
        /// The number of frames.
        frames: usize,
    },
    /// A non-finite or out-of-f32-range number (a position, or a body's pose).
    #[error("glTF export: {what}, vertex {vertex}: {value} is not a finite f32 coordinate; the frame is not written as good")]
    NonFinite {
        /// Which frame or body.
        what: String,
        /// The vertex.
        vertex: usize,
        /// The value.
        value: f64,
    },
    /// A triangle index outside the mesh.
    #[error("glTF export: {what}, triangle {triangle}: index {index} is not below the vertex count {count}")]
    BadIndex {
        /// The sheet or a body.
        what: String,
        /// The triangle.
        triangle: usize,
        /// The index.
        index: u32,
        /// The vertex count.
        count: usize,
    },
    /// Frame times that do not increase (as f32 seconds).
    #[error("glTF export: frame {frame} at t = {time} s is not after frame {} (t = {previous} s); animation key times must increase strictly", frame - 1)]
    TimeOrder {
        /// The frame.
        frame: usize,
        /// Its time (s).
        time: f64,
        /// The previous frame's time (s).
        previous: f64,
    },
    /// Serialising the JSON or the GLB failed.
    #[error("glTF export: encoding failed: {0}")]
    Encode(String),
}

/// The project's (x, y, z), +z up, as glTF's +y-up (x, z, −y), in f32.
#[must_use]
pub fn to_gltf_axes(p: [f64; 3]) -> [f32; 3] {
    [p[0] as f32, p[2] as f32, -p[1] as f32]
}

/// The project's rotation quaternion (x, y, z, w), +z up, in glTF's +y-up axes: (x, z, −y, w)
/// (the rotation's axis turned like a point by [`to_gltf_axes`], its angle kept), renormalised
/// in f64 before rounding to f32 (the validator wants unit quaternions).
#[must_use]
pub fn quaternion_to_gltf_axes(q: [f64; 4]) -> [f32; 4] {
    let len = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    let q = q.map(|c| c / len);
    [q[0] as f32, q[2] as f32, -q[1] as f32, q[3] as f32]
}

/// A body's pose in glTF axes: (translation, rotation), checked finite in f32 (a zero or
/// non-finite quaternion is refused).
fn checked_pose(what: &str, pose: &Pose) -> Result<([f32; 3], [f32; 4]), GltfError> {
    let t = to_gltf_axes(pose.translation);
    let r = quaternion_to_gltf_axes(pose.rotation);
    let bad = pose
        .translation
        .iter()
        .chain(&pose.rotation)
        .copied()
        .find(|c| !c.is_finite())
        .or_else(|| (!t.iter().chain(&r).all(|c| c.is_finite())).then_some(f64::NAN));
    match bad {
        Some(value) => Err(GltfError::NonFinite {
            what: format!("{what} (its pose)"),
            vertex: 0,
            value,
        }),
        None => Ok((t, r)),
    }
}

/// The sRGB byte `c` as linear intensity in [0, 1] (IEC 61966-2-1: c/12.92 below 0.04045,
/// else ((c + 0.055)/1.055)^2.4 with c = byte/255), as glTF's colours are linear.
#[must_use]
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f64::from(c) / 255.0;
    (if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }) as f32
}

/// Checked positions of `what` in glTF axes: `expected` vertices, each finite in f32.
fn checked(what: &str, p: &[[f64; 3]], expected: usize) -> Result<Vec<[f32; 3]>, GltfError> {
    if p.len() != expected {
        return Err(GltfError::VertexCount {
            what: what.to_string(),
            got: p.len(),
            expected,
        });
    }
    p.iter()
        .enumerate()
        .map(|(v, q)| {
            let g = to_gltf_axes(*q);
            match q.iter().zip(g).find(|(_, f)| !f.is_finite()) {
                Some((value, _)) => Err(GltfError::NonFinite {
                    what: what.to_string(),
                    vertex: v,
                    value: *value,
                }),
                None => Ok(g),
            }
        })
        .collect()
}

/// Unit area-weighted vertex normals n_v = Σ (p₁ − p₀) × (p₂ − p₀) / |·| over the faces at v
/// (the same convention as the renderer: counter-clockwise faces point towards the viewer);
/// a vertex without a non-degenerate face gets glTF's +y (the project's +z).
fn vertex_normals(p: &[[f32; 3]], tris: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let mut n = vec![[0.0f64; 3]; p.len()];
    for t in tris {
        let [a, b, c] = t.map(|i| p[i as usize].map(f64::from));
        let (u, w) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let x = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        for &i in t {
            for k in 0..3 {
                n[i as usize][k] += x[k];
            }
        }
    }
    n.iter()
        .map(|v| {
            let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if len.is_finite() && len > 0.0 {
                v.map(|c| (c / len) as f32)
            } else {
                [0.0, 1.0, 0.0]
            }
        })
        .collect()
}

/// The accumulating document and its binary chunk.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    /// Appends `bytes` as a buffer view (at a 4-byte aligned offset) for `target`.
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// An f32 accessor of `ty` (`width` components per element) over `data`, with its exact
    /// component-wise min and max when `bounds` (glTF requires them on `POSITION` and on
    /// animation inputs).
    fn floats(
        &mut self,
        data: &[f32],
        width: usize,
        ty: json::accessor::Type,
        bounds: bool,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, target);
        let (min, max) = if bounds {
            let col = |k: usize| data.iter().skip(k).step_by(width).copied();
            let lo: Vec<json::Value> = (0..width)
                .map(|k| json::Value::from(col(k).fold(f32::INFINITY, f32::min)))
                .collect();
            let hi: Vec<json::Value> = (0..width)
                .map(|k| json::Value::from(col(k).fold(f32::NEG_INFINITY, f32::max)))
                .collect();
            (Some(json::Value::from(lo)), Some(json::Value::from(hi)))
        } else {
            (None, None)
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(data.len() / width),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn vec3(&mut self, data: &[[f32; 3]], bounds: bool) -> json::Index<json::Accessor> {
        let flat: Vec<f32> = data.iter().flatten().copied().collect();
        let target = Some(json::buffer::Target::ArrayBuffer);
        self.floats(&flat, 3, json::accessor::Type::Vec3, bounds, target)
    }

    fn indices(&mut self, tris: &[[u32; 3]]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = tris
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(json::buffer::Target::ElementArrayBuffer));
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(tris.len() * 3),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::U32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(json::accessor::Type::Scalar),
            min: None,
            max: None,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A double-sided material of linear base colour `rgb`.
    fn material(&mut self, name: &str, rgb: [f32; 3]) -> json::Index<json::Material> {
        self.root.push(json::Material {
            name: Some(name.to_string()),
            double_sided: true,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([
                    rgb[0], rgb[1], rgb[2], 1.0,
                ]),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.9),
                ..Default::default()
            },
            ..Default::default()
        })
    }

    /// A mesh node `name` of triangles `tris` posed at `poses[0]` with a morph target per later
    /// pose (position and normal deltas), optional per-vertex linear `colors`; returns the node
    /// and the number of morph targets.
    fn morphing_mesh(
        &mut self,
        name: &str,
        tris: &[[u32; 3]],
        poses: &[Vec<[f32; 3]>],
        colors: Option<&[[f32; 3]]>,
        material: json::Index<json::Material>,
    ) -> (json::Index<json::Node>, usize) {
        let normals: Vec<Vec<[f32; 3]>> = poses.iter().map(|p| vertex_normals(p, tris)).collect();
        let mut attributes = BTreeMap::new();
        let position = self.vec3(&poses[0], true);
        attributes.insert(Valid(json::mesh::Semantic::Positions), position);
        let normal = self.vec3(&normals[0], false);
        attributes.insert(Valid(json::mesh::Semantic::Normals), normal);
        if let Some(c) = colors {
            let color = self.vec3(c, false);
            attributes.insert(Valid(json::mesh::Semantic::Colors(0)), color);
        }
        let delta = |a: &[[f32; 3]], b: &[[f32; 3]]| -> Vec<[f32; 3]> {
            a.iter()
                .zip(b)
                .map(|(p, q)| [p[0] - q[0], p[1] - q[1], p[2] - q[2]])
                .collect()
        };
        let targets: Vec<json::mesh::MorphTarget> = (1..poses.len())
            .map(|k| json::mesh::MorphTarget {
                positions: Some(self.vec3(&delta(&poses[k], &poses[0]), true)),
                normals: Some(self.vec3(&delta(&normals[k], &normals[0]), false)),
                tangents: None,
            })
            .collect();
        let count = targets.len();
        let indices = self.indices(tris);
        let mesh = self.root.push(json::Mesh {
            extensions: None,
            extras: Default::default(),
            name: Some(name.to_string()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: (count > 0).then_some(targets),
            }],
            weights: (count > 0).then(|| vec![0.0; count]),
        });
        let node = self.root.push(json::Node {
            mesh: Some(mesh),
            name: Some(name.to_string()),
            ..Default::default()
        });
        (node, count)
    }
}

/// Checked triangles of `what` over `count` vertices.
fn checked_tris(what: &str, tris: &[[u32; 3]], count: usize) -> Result<(), GltfError> {
    for (t, tri) in tris.iter().enumerate() {
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= count) {
            return Err(GltfError::BadIndex {
                what: what.to_string(),
                triangle: t,
                index: i,
                count,
            });
        }
    }
    Ok(())
}

/// The `.glb` bytes of `anim` (see the module docs for the layout).
///
/// # Errors
/// [`GltfError`]: no frames, a frame or pose of the wrong size, a non-finite position, a bad
/// triangle index, frame times not strictly increasing (as f32), or an encoding failure.
pub fn glb_bytes(anim: &Animation<'_>) -> Result<Vec<u8>, GltfError> {
    let first = anim.frames.first().ok_or(GltfError::NoFrames)?;
    let n = first.positions.len();
    checked_tris("the sheet", anim.faces, n)?;
    let poses: Vec<Vec<[f32; 3]>> = anim
        .frames
        .iter()
        .enumerate()
        .map(|(k, f)| checked(&format!("frame {k}"), f.positions, n))
        .collect::<Result<_, _>>()?;
    let times: Vec<f32> = anim
        .frames
        .iter()
        .map(|f| (f.time - first.time) as f32)
        .collect();
    for k in 1..times.len() {
        if times[k] <= times[k - 1] {
            return Err(GltfError::TimeOrder {
                frame: k,
                time: anim.frames[k].time,
                previous: anim.frames[k - 1].time,
            });
        }
    }
    let mut b = Builder {
        root: json::Root {
            asset: json::Asset {
                generator: Some(format!("cosserat {}", env!("CARGO_PKG_VERSION"))),
                ..Default::default()
            },
            ..Default::default()
        },
        bin: Vec::new(),
    };
    let colors: Option<Vec<[f32; 3]>> = anim.style.and_then(|style| {
        let last = anim.frames.last()?.field?;
        let range = style.resolved_range(last);
        Some(
            (0..n)
                .map(|v| {
                    let t = style.normalize(last.get(v).copied().unwrap_or(f64::NAN), range);
                    style.map.color(t).map(srgb_to_linear)
                })
                .collect(),
        )
    });
    let cloth_color = if colors.is_some() {
        [1.0; 3]
    } else {
        [199, 204, 219].map(srgb_to_linear)
    };
    let cloth_material = b.material("cloth", cloth_color);
    let (cloth, targets) = b.morphing_mesh(
        anim.name,
        anim.faces,
        &poses,
        colors.as_deref(),
        cloth_material,
    );
    let mut nodes = vec![cloth];
    let animated = [(cloth, targets)];
    // Every point of every frame, for the ground square.
    let mut extent: Vec<[f64; 3]> = anim
        .frames
        .iter()
        .flat_map(|f| f.positions.iter().copied())
        .collect();
    let mut tracks = Vec::new();
    for (i, body) in anim.decor.bodies.iter().enumerate() {
        let m = body.positions.len();
        let what = format!("body `{}`", body.name);
        checked_tris(&what, &body.triangles, m)?;
        let local = checked(&what, &body.positions, m)?;
        let frames = anim.body_poses.get(i).map_or(&[][..], Vec::as_slice);
        if !frames.is_empty() && frames.len() != anim.frames.len() {
            return Err(GltfError::PoseCount {
                body: body.name.clone(),
                got: frames.len(),
                frames: anim.frames.len(),
            });
        }
        let poses: Vec<([f32; 3], [f32; 4])> = if frames.is_empty() {
            vec![checked_pose(&what, &body.pose)?]
        } else {
            frames
                .iter()
                .enumerate()
                .map(|(k, p)| checked_pose(&format!("{what} at frame {k}"), p))
                .collect::<Result<_, _>>()?
        };
        let placed: Vec<Pose> = if frames.is_empty() {
            vec![body.pose]
        } else {
            frames.to_vec()
        };
        extent.extend(
            placed
                .iter()
                .flat_map(|p| body.positions.iter().map(move |x| p.apply(*x))),
        );
        let material = b.material(&body.name, body.color.map(srgb_to_linear));
        let (node, _) = b.morphing_mesh(&body.name, &body.triangles, &[local], None, material);
        let n = &mut b.root.nodes[node.value()];
        n.translation = Some(poses[0].0);
        n.rotation = Some(json::scene::UnitQuaternion(poses[0].1));
        nodes.push(node);
        if poses.len() > 1 {
            tracks.push((node, poses));
        }
    }
    if let Some(g) = anim.decor.ground.filter(|g| g.is_finite()) {
        nodes.push(ground(&mut b, g, &extent)?);
    }
    let channels_wanted = animated.iter().any(|(_, t)| *t > 0) || !tracks.is_empty();
    if channels_wanted {
        let input = b.floats(&times, 1, json::accessor::Type::Scalar, true, None);
        let mut samplers = Vec::new();
        let mut channels = Vec::new();
        let mut channel = |node, output, path| {
            samplers.push(json::animation::Sampler {
                extensions: None,
                extras: Default::default(),
                input,
                interpolation: Valid(json::animation::Interpolation::Linear),
                output,
            });
            channels.push(json::animation::Channel {
                sampler: json::Index::new(samplers.len() as u32 - 1),
                target: json::animation::Target {
                    extensions: None,
                    extras: Default::default(),
                    node,
                    path: Valid(path),
                },
                extensions: None,
                extras: Default::default(),
            });
        };
        for (node, t) in animated.into_iter().filter(|(_, t)| *t > 0) {
            // Key k: target k − 1 at weight 1 (frame 0: all weights 0).
            let weights: Vec<f32> = (0..times.len())
                .flat_map(|k| (0..t).map(move |j| if j + 1 == k { 1.0 } else { 0.0 }))
                .collect();
            let output = b.floats(&weights, 1, json::accessor::Type::Scalar, false, None);
            channel(node, output, json::animation::Property::MorphTargetWeights);
        }
        for (node, poses) in &tracks {
            let t: Vec<f32> = poses.iter().flat_map(|p| p.0).collect();
            let output = b.floats(&t, 3, json::accessor::Type::Vec3, false, None);
            channel(*node, output, json::animation::Property::Translation);
            let r: Vec<f32> = poses.iter().flat_map(|p| p.1).collect();
            let output = b.floats(&r, 4, json::accessor::Type::Vec4, false, None);
            channel(*node, output, json::animation::Property::Rotation);
        }
        b.root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels,
            name: Some(anim.name.to_string()),
            samplers,
        });
    }
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some(anim.name.to_string()),
        nodes,
    });
    b.root.scene = Some(scene);
    while b.bin.len() % 4 != 0 {
        b.bin.push(0);
    }
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let text = b
        .root
        .to_vec()
        .map_err(|e| GltfError::Encode(e.to_string()))?;
    let glb = ::gltf::binary::Glb {
        header: ::gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            // Filled in by `to_vec`.
            length: 0,
        },
        json: Cow::Owned(text),
        bin: Some(Cow::Owned(b.bin)),
    };
    glb.to_vec().map_err(|e| GltfError::Encode(e.to_string()))
}

/// The ground z = `g` as a grey square node under the finite points of `extent` (the sheet and
/// bodies at every frame): centred on their xy bounding box, half side 1.6 × the larger of its
/// half sides and the height above the ground (at least 1 mm); normal +z.
fn ground(
    b: &mut Builder,
    g: f64,
    extent: &[[f64; 3]],
) -> Result<json::Index<json::Node>, GltfError> {
    let finite: Vec<&[f64; 3]> = extent
        .iter()
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .collect();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &finite {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let (c, half) = if finite.is_empty() {
        ([0.0, 0.0], 1.0)
    } else {
        let half = (0.5 * (hi[0] - lo[0]))
            .max(0.5 * (hi[1] - lo[1]))
            .max(hi[2] - g)
            .max(1e-3);
        ([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])], 1.6 * half)
    };
    let corners = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
        .map(|[u, v]| [c[0] + u * half, c[1] + v * half, g]);
    let pose = checked("the ground", &corners, 4)?;
    let material = b.material("ground", [0.62, 0.60, 0.57]);
    Ok(
        b.morphing_mesh("ground", &[[0, 1, 2], [0, 2, 3]], &[pose], None, material)
            .0,
    )
}

/// Writes [`glb_bytes`]`(anim)` to `path` atomically.
///
/// # Errors
/// The animation cannot be encoded ([`GltfError`]) or the file cannot be written.
pub fn write_glb(path: &Path, anim: &Animation<'_>) -> anyhow::Result<()> {
    let bytes = glb_bytes(anim).with_context(|| format!("writing {}", path.display()))?;
    write_atomic_bytes(path, &bytes).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests;
