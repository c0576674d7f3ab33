//! A scene's colliders as things to draw: the renderer's and the glTF's [`Decor`].
//!
//! Each collider becomes a [`Body`]: its surface tessellated in its body frame by the library's
//! [`Collider::tessellate`] (with the collider's pose set to the identity and no motion, so the
//! triangles are exactly the body-frame ones), coloured by its shape ([`shape_color`]) and
//! placed by [`Collider::pose_at`] at each frame's time ([`SceneBodies::decor_at`],
//! [`SceneBodies::poses`]). A static [`Shape::Plane`] whose outward normal is +z is the ground
//! z = z₀ instead (the highest such plane; a lower one lies under it, hidden, and is not drawn);
//! any other plane becomes a square patch about its body origin, large enough to reach past
//! the cloth. [`SceneBodies::framing`] gives the points a camera should frame: the cloth and
//! the parts of the bodies near it (so a large body, a long pedestal or a plane patch does not
//! shrink the cloth to a dot).

use cosserat::contact::{Collider, Motion, Shape};
use nalgebra::Isometry3;

use super::render::{Body, Decor, Pose};

/// Divisions around round shapes (and rows of a plane patch) when a collider is drawn.
pub const SEGMENTS: usize = 48;

/// How far past the cloth's bounding box a body's vertices count for the framing: this factor
/// times the box's largest side (m per m).
pub const FRAMING_MARGIN: f64 = 0.5;

/// The sRGB colour a collider of `shape` is drawn in: sphere terracotta, box wood, capsule teal,
/// cylinder slate blue, mesh sage, plane patch stone grey (none of them a colour of the field
/// maps' ends or the cloth's grey-blue).
#[must_use]
pub fn shape_color(shape: &Shape) -> [u8; 3] {
    match shape {
        Shape::Sphere { .. } => [204, 92, 64],
        Shape::Box { .. } => [168, 120, 76],
        Shape::Capsule { .. } => [64, 150, 146],
        Shape::Cylinder { .. } => [108, 122, 170],
        Shape::Mesh { .. } => [138, 160, 108],
        Shape::Plane => [176, 170, 160],
    }
}

/// The short name of a shape, for the body's (glTF node's) name.
fn shape_name(shape: &Shape) -> &'static str {
    match shape {
        Shape::Sphere { .. } => "sphere",
        Shape::Box { .. } => "box",
        Shape::Capsule { .. } => "capsule",
        Shape::Cylinder { .. } => "cylinder",
        Shape::Mesh { .. } => "mesh",
        Shape::Plane => "plane",
    }
}

/// A pose (R, c) as the renderer's [`Pose`]: the unit quaternion (x, y, z, w) of R and c (m).
#[must_use]
pub fn pose_of(iso: &Isometry3<f64>) -> Pose {
    let q = iso.rotation.coords;
    let c = iso.translation.vector;
    Pose {
        rotation: [q.x, q.y, q.z, q.w],
        translation: [c.x, c.y, c.z],
    }
}

/// One drawn collider.
#[derive(Clone, Debug)]
struct Drawn {
    collider: Collider,
    /// The body in its body frame, posed at t = 0.
    body: Body,
}

/// The colliders of a scene, ready to be drawn at any time (see the module docs).
#[derive(Clone, Debug, Default)]
pub struct SceneBodies {
    /// Height z₀ (m) of the ground plane from a static +z plane collider, if any.
    ground: Option<f64>,
    drawn: Vec<Drawn>,
}

/// The axis-aligned bounding box (lo, hi) of the finite points, `None` without any.
fn bounds(points: &[[f64; 3]]) -> Option<([f64; 3], [f64; 3])> {
    let mut it = points.iter().filter(|p| p.iter().all(|c| c.is_finite()));
    let first = *it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| {
        (
            std::array::from_fn(|k| lo[k].min(p[k])),
            std::array::from_fn(|k| hi[k].max(p[k])),
        )
    }))
}

impl SceneBodies {
    /// The bodies of `colliders` (scene order) for a cloth whose positions over the run are
    /// `cloth` (m; any finite subset: they size a plane patch).
    #[must_use]
    pub fn new(colliders: &[Collider], cloth: &[[f64; 3]]) -> Self {
        let (lo, hi) = bounds(cloth).unwrap_or(([-0.5; 3], [0.5; 3]));
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let radius = (0..3)
            .map(|k| 0.5 * (hi[k] - lo[k]))
            .map(|h| h * h)
            .sum::<f64>()
            .sqrt()
            .max(1e-3);
        // A static plane with outward normal R e_z = +z (to rounding) is the ground.
        let ground_height = |c: &Collider| -> Option<f64> {
            let n = c.pose.rotation * nalgebra::Vector3::z();
            (matches!(c.shape, Shape::Plane)
                && matches!(c.motion, Motion::Static)
                && (n.z - 1.0).abs() <= 1e-9)
                .then_some(c.pose.translation.vector.z)
        };
        let ground = colliders
            .iter()
            .filter_map(ground_height)
            .filter(|g| g.is_finite())
            .reduce(f64::max);
        let mut drawn = Vec::new();
        for (i, c) in colliders.iter().enumerate() {
            if ground_height(c).is_some() {
                continue;
            }
            // The patch of a plane reaches from its body origin past the whole cloth.
            let o = c.pose.translation.vector;
            let to_cloth =
                ((o.x - centre[0]).powi(2) + (o.y - centre[1]).powi(2) + (o.z - centre[2]).powi(2))
                    .sqrt();
            let half = to_cloth + 1.5 * radius;
            let mut local = c.clone();
            local.pose = Isometry3::identity();
            local.motion = Motion::Static;
            let (p, triangles) = local.tessellate(0.0, SEGMENTS, half);
            drawn.push(Drawn {
                collider: c.clone(),
                body: Body {
                    name: format!("collider {i} ({})", shape_name(&c.shape)),
                    positions: p.iter().map(|x| [x.x, x.y, x.z]).collect(),
                    triangles,
                    color: shape_color(&c.shape),
                    pose: pose_of(&c.pose_at(0.0)),
                },
            });
        }
        Self { ground, drawn }
    }

    /// The ground height z₀ (m) of a static +z plane collider, if the scene has one.
    #[must_use]
    pub fn ground(&self) -> Option<f64> {
        self.ground
    }

    /// The decor at time t (s): every body placed at its pose at t, and `ground` (m) as the
    /// ground height (the caller's choice: [`SceneBodies::ground`], a display floor, or none).
    #[must_use]
    pub fn decor_at(&self, t: f64, ground: Option<f64>) -> Decor {
        Decor {
            ground,
            bodies: self
                .drawn
                .iter()
                .map(|d| Body {
                    pose: pose_of(&d.collider.pose_at(t)),
                    ..d.body.clone()
                })
                .collect(),
        }
    }

    /// Per body (the order of [`SceneBodies::decor_at`]'s bodies): its pose at each of `times`
    /// (s) when it moves, empty when it is static (the glTF then writes it once).
    #[must_use]
    pub fn poses(&self, times: &[f64]) -> Vec<Vec<Pose>> {
        self.drawn
            .iter()
            .map(|d| match d.collider.motion {
                Motion::Static => Vec::new(),
                _ => times
                    .iter()
                    .map(|&t| pose_of(&d.collider.pose_at(t)))
                    .collect(),
            })
            .collect()
    }

    /// The points a camera should frame: the finite `cloth` points and the body vertices (world,
    /// at each of `times`, s; at most 16 of them, evenly picked, for moving bodies) that lie in
    /// the cloth's bounding box grown by [`FRAMING_MARGIN`] × its largest side on every side.
    /// Vertices farther out (the foot of a long pedestal, the rim of a plane patch) are left
    /// out: the camera clips them rather than shrinking the cloth.
    #[must_use]
    pub fn framing(&self, cloth: &[[f64; 3]], times: &[f64]) -> Vec<[f64; 3]> {
        let mut out: Vec<[f64; 3]> = cloth
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .copied()
            .collect();
        let Some((lo, hi)) = bounds(cloth) else {
            return out;
        };
        let side = (0..3).map(|k| hi[k] - lo[k]).fold(1e-3, f64::max);
        let m = FRAMING_MARGIN * side;
        let inside = |p: &[f64; 3]| (0..3).all(|k| p[k] >= lo[k] - m && p[k] <= hi[k] + m);
        let stride = times.len().div_ceil(16).max(1);
        let picked: Vec<f64> = if times.is_empty() {
            vec![0.0]
        } else {
            times
                .iter()
                .step_by(stride)
                .chain(times.last())
                .copied()
                .collect()
        };
        for d in &self.drawn {
            let at: &[f64] = match d.collider.motion {
                Motion::Static => &picked[..1],
                _ => &picked,
            };
            for &t in at {
                let pose = pose_of(&d.collider.pose_at(t));
                out.extend(
                    d.body
                        .positions
                        .iter()
                        .map(|x| pose.apply(*x))
                        .filter(|p| inside(p)),
                );
            }
        }
        out
    }
}

#[cfg(test)]
mod tests;
