//! Rigid colliders: shapes in a body frame, a pose at t = 0, a prescribed motion, and the signed
//! distance of a point to the surface at time t.
//!
//! Conventions: z is up (gravity along −z). A shape is defined in its body frame; the world
//! point x of body point X at time t is x = R(t) X + c(t) with the pose (R, c) of
//! [`Collider::pose_at`]. Signed distance d > 0 outside, < 0 inside (m); the normal is ∇d
//! (unit, pointing out of the body).

use crate::math::{Point3, Real, Vec3};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// The shape of a collider in its body frame (m).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The half-space z ≤ 0 of the body frame (an infinite ground when the pose is the identity).
    Plane,
    /// A ball of this radius about the body origin.
    Sphere {
        /// Radius r (m, > 0).
        radius: Real,
    },
    /// A box |X_k| ≤ h_k about the body origin.
    Box {
        /// Half extents (h_x, h_y, h_z) (m, each > 0).
        half_extents: Vec3,
    },
    /// A capsule: the points within `radius` of the segment from (0, 0, −half_length) to
    /// (0, 0, half_length).
    Capsule {
        /// Radius r (m, > 0).
        radius: Real,
        /// Half length of the axis segment (m, ≥ 0).
        half_length: Real,
    },
    /// A solid cylinder about the body z axis, |Z| ≤ half_length, X² + Y² ≤ radius² (a disc
    /// when thin).
    Cylinder {
        /// Radius r (m, > 0).
        radius: Real,
        /// Half height (m, > 0).
        half_length: Real,
    },
    /// A closed, oriented (outward normals), non-self-intersecting triangle mesh.
    Mesh {
        /// Vertex positions in the body frame (m).
        positions: Vec<Point3>,
        /// Triangles, counter-clockwise seen from outside.
        triangles: Vec<[u32; 3]>,
    },
}

/// One key of a keyframed motion: the pose at a time.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframe {
    /// Time (s).
    pub time: Real,
    /// The pose at that time.
    pub pose: Isometry3<Real>,
}

/// How a collider moves (its pose at t = 0 is [`Collider::pose`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Motion {
    /// At rest.
    #[default]
    Static,
    /// Rigid motion with constant velocity v (m/s) of the body origin and constant angular
    /// velocity ω (rad/s, world axes) about the body origin.
    Rigid {
        /// Linear velocity v (m/s).
        velocity: Vec3,
        /// Angular velocity ω (rad/s).
        angular_velocity: Vec3,
    },
    /// Piecewise-linear keyframes (translation linear, rotation slerp), held constant before
    /// the first key and after the last; keys in increasing time.
    Keyframes(Vec<Keyframe>),
}

/// A rigid body the cloth meets.
#[derive(Debug, Clone, PartialEq)]
pub struct Collider {
    /// The shape in the body frame.
    pub shape: Shape,
    /// The pose at t = 0 (body → world).
    pub pose: Isometry3<Real>,
    /// The prescribed motion.
    pub motion: Motion,
    /// Contact thickness (m, > 0): cloth vertices keep at least this distance from the surface.
    pub thickness: Real,
    /// Friction between the cloth and this body.
    pub friction: super::Friction,
}

/// The closest-point query of a point against a collider at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// Signed distance d (m): > 0 outside, < 0 inside.
    pub distance: Real,
    /// Unit outward normal ∇d at the query point (world frame).
    pub normal: Vec3,
    /// The closest surface point (world frame, m).
    pub closest: Point3,
}

/// A collider that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ColliderError {
    /// A dimension is not positive or not finite.
    #[error("collider {index}: {what} = {value} must be positive and finite")]
    BadDimension {
        /// Collider index.
        index: usize,
        /// Which dimension.
        what: &'static str,
        /// The value given.
        value: Real,
    },
}

impl Collider {
    /// A static collider at `pose` with thickness and no friction.
    pub fn new(shape: Shape, pose: Isometry3<Real>, thickness: Real) -> Self {
        Self {
            shape,
            pose,
            motion: Motion::Static,
            thickness,
            friction: super::Friction::NONE,
        }
    }

    /// The pose (R(t), c(t)) at time t (s).
    pub fn pose_at(&self, t: Real) -> Isometry3<Real> {
        match &self.motion {
            Motion::Static => self.pose,
            Motion::Rigid {
                velocity,
                angular_velocity,
            } => {
                let rot = UnitQuaternion::from_scaled_axis(angular_velocity * t);
                Isometry3::from_parts(
                    Translation3::from(self.pose.translation.vector + velocity * t),
                    rot * self.pose.rotation,
                )
            }
            Motion::Keyframes(keys) => keyframe_pose(keys, t).unwrap_or(self.pose),
        }
    }

    /// Signed distance, normal and closest point of world point `x` at time t (s).
    pub fn proximity(&self, x: &Point3, t: Real) -> Proximity {
        let pose = self.pose_at(t);
        let local = pose.inverse_transform_point(x);
        let (distance, n_local, c_local) = body_proximity(&self.shape, &local);
        Proximity {
            distance,
            normal: pose.transform_vector(&n_local),
            closest: pose.transform_point(&c_local),
        }
    }

    /// The velocity (m/s) at time t of the body point now at world point `x`.
    pub fn velocity_at(&self, x: &Point3, t: Real) -> Vec3 {
        // Central difference of the pose over ±1 µs: exact for rigid motion, the keyframes'
        // slope between keys.
        let dt = 1e-6;
        let (a, b) = (self.pose_at(t - dt), self.pose_at(t + dt));
        let p = self.pose_at(t).inverse_transform_point(x);
        (b.transform_point(&p) - a.transform_point(&p)) / (2.0 * dt)
    }
}

fn keyframe_pose(keys: &[Keyframe], t: Real) -> Option<Isometry3<Real>> {
    let first = keys.first()?;
    if t <= first.time {
        return Some(first.pose);
    }
    for w in keys.windows(2) {
        if t <= w[1].time {
            let s = (t - w[0].time) / (w[1].time - w[0].time);
            return Some(w[0].pose.lerp_slerp(&w[1].pose, s));
        }
    }
    keys.last().map(|k| k.pose)
}

/// Signed distance, unit normal and closest point in the body frame.
fn body_proximity(shape: &Shape, x: &Point3) -> (Real, Vec3, Point3) {
    match shape {
        Shape::Plane => (x.z, Vec3::z(), Point3::new(x.x, x.y, 0.0)),
        Shape::Sphere { radius } => {
            let r = x.coords.norm();
            let n = if r > 0.0 { x.coords / r } else { Vec3::z() };
            (r - radius, n, Point3::from(n * *radius))
        }
        Shape::Box { half_extents } => box_proximity(half_extents, x),
        Shape::Capsule { .. } | Shape::Cylinder { .. } | Shape::Mesh { .. } => {
            todo!("capsule, cylinder and mesh colliders")
        }
    }
}

/// The exact signed distance to the box |X_k| ≤ h_k.
fn box_proximity(h: &Vec3, x: &Point3) -> (Real, Vec3, Point3) {
    let q = Vec3::new(x.x.abs() - h.x, x.y.abs() - h.y, x.z.abs() - h.z);
    let sign = Vec3::new(x.x.signum(), x.y.signum(), x.z.signum());
    if q.x > 0.0 || q.y > 0.0 || q.z > 0.0 {
        let outside = q.map(|v| v.max(0.0));
        let d = outside.norm();
        let n = outside.component_mul(&sign) / d;
        (d, n, x - n * d)
    } else {
        // Inside: the nearest face.
        let k = if q.x >= q.y && q.x >= q.z {
            0
        } else if q.y >= q.z {
            1
        } else {
            2
        };
        let mut n = Vec3::zeros();
        n[k] = sign[k];
        let mut c = *x;
        c[k] = sign[k] * h[k];
        (q[k], n, c)
    }
}
