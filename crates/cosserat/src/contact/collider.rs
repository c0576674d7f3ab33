//! Rigid colliders: shapes in a body frame, a pose at t = 0, a prescribed motion, and the signed
//! distance of a point to the surface at time t.
//!
//! Conventions: z is up (gravity along −z). A shape is defined in its body frame; the world
//! point x of body point X at time t is x = R(t) X + c(t) with the pose (R, c) of
//! [`Collider::pose_at`]. Signed distance d > 0 outside, < 0 inside (m); the normal is ∇d
//! (unit, pointing out of the body).

use super::intersect::self_intersections;
use super::trimesh::MeshIndex;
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
    /// The query structure of a [`Shape::Mesh`] (BVH, pseudo-normals), built from `shape` on
    /// the first query and kept: replace the collider rather than edit a mesh `shape` after
    /// querying it. Empty for the other shapes; compares equal always.
    pub mesh_index: MeshCache,
}

/// The lazily built [`MeshIndex`] of a mesh collider (shared between clones).
#[derive(Clone, Default)]
pub struct MeshCache(std::sync::Arc<std::sync::OnceLock<MeshIndex>>);

impl std::fmt::Debug for MeshCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let built = self.0.get().is_some();
        write!(f, "MeshCache {{ built: {built} }}")
    }
}

impl PartialEq for MeshCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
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

/// A collider (or contact option) that cannot be used. `index` is the collider's position in
/// [`super::ContactOptions::colliders`] (0-based); vertex and triangle numbers are 0-based.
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
    /// A friction coefficient is negative or not finite.
    #[error("{subject}: {what} friction coefficient = {value} must be finite and ≥ 0")]
    BadFriction {
        /// "collider N" or "self-contact".
        subject: String,
        /// "static" or "kinetic".
        what: &'static str,
        /// The value given.
        value: Real,
    },
    /// The pose or the motion has a non-finite number.
    #[error("collider {index}: the {what} is not finite")]
    NonFinite {
        /// Collider index.
        index: usize,
        /// "pose", "velocity", "angular velocity", "keyframe K".
        what: String,
    },
    /// Keyframe times not strictly increasing.
    #[error(
        "collider {index}: keyframe {key} at t = {time} s does not come after keyframe {} at \
         t = {previous} s; list keyframes in strictly increasing time",
        key - 1
    )]
    KeyframesOutOfOrder {
        /// Collider index.
        index: usize,
        /// The offending key (0-based).
        key: usize,
        /// Its time (s).
        time: Real,
        /// The previous key's time (s).
        previous: Real,
    },
    /// An empty keyframe list.
    #[error("collider {index}: keyframed motion without keyframes; give at least one")]
    NoKeyframes {
        /// Collider index.
        index: usize,
    },
    /// A mesh without triangles.
    #[error("collider {index}: the mesh has no triangles")]
    EmptyMesh {
        /// Collider index.
        index: usize,
    },
    /// A triangle names a vertex that does not exist, or the same vertex twice.
    #[error("collider {index}: triangle {triangle} has vertex indices {vertices:?} (mesh of {count} vertices); each corner must be a distinct existing vertex")]
    BadTriangle {
        /// Collider index.
        index: usize,
        /// Triangle number.
        triangle: usize,
        /// Its vertex indices.
        vertices: [u32; 3],
        /// Number of vertices.
        count: usize,
    },
    /// A vertex position is not finite.
    #[error("collider {index}: vertex {vertex} is not finite")]
    NonFiniteVertex {
        /// Collider index.
        index: usize,
        /// Vertex number.
        vertex: usize,
    },
    /// A triangle of zero area (its normal is undefined).
    #[error("collider {index}: triangle {triangle} has zero area; remove it or fix its vertices")]
    DegenerateTriangle {
        /// Collider index.
        index: usize,
        /// Triangle number.
        triangle: usize,
    },
    /// An edge used by one triangle only: the mesh is open, inside and outside are undefined.
    #[error(
        "collider {index}: the mesh is open: edge ({}, {}) of triangle {triangle} has no \
         neighbour; close the surface (a collider mesh must bound a solid)",
        edge[0], edge[1]
    )]
    OpenMesh {
        /// Collider index.
        index: usize,
        /// The boundary edge's vertices.
        edge: [u32; 2],
        /// The triangle holding it.
        triangle: usize,
    },
    /// An edge shared by more than two triangles.
    #[error(
        "collider {index}: the mesh is non-manifold: edge ({}, {}) is shared by {count} \
         triangles; each edge must join exactly two",
        edge[0], edge[1]
    )]
    NonManifold {
        /// Collider index.
        index: usize,
        /// The edge's vertices.
        edge: [u32; 2],
        /// Number of triangles sharing it.
        count: usize,
    },
    /// Two triangles run along a shared edge in the same direction.
    #[error(
        "collider {index}: triangles {} and {} are oriented inconsistently (both run edge \
         {} → {}); orient every triangle counter-clockwise seen from outside",
        triangles[0], triangles[1], edge[0], edge[1]
    )]
    InconsistentOrientation {
        /// Collider index.
        index: usize,
        /// The directed edge both use.
        edge: [u32; 2],
        /// The two triangles.
        triangles: [usize; 2],
    },
    /// Closed and consistent but enclosing a negative volume: the normals point inwards.
    #[error(
        "collider {index}: the mesh is inverted (signed volume {volume:e} m³ < 0, normals point \
         inwards); flip the triangle orientation (swap two corners of every triangle)"
    )]
    Inverted {
        /// Collider index.
        index: usize,
        /// The signed volume (m³).
        volume: Real,
    },
    /// The self-contact thickness is not positive or not finite.
    #[error("self-contact: thickness = {value} m must be positive and finite")]
    BadSelfThickness {
        /// The value given.
        value: Real,
    },
    /// Two triangles that share no vertex intersect (exact test).
    #[error(
        "collider {index}: the mesh intersects itself: triangles {} and {} cross; a collider \
         mesh must bound a solid without self-intersections",
        triangles.0, triangles.1
    )]
    SelfIntersecting {
        /// Collider index.
        index: usize,
        /// The first intersecting pair (sorted).
        triangles: (u32, u32),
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
            mesh_index: MeshCache::default(),
        }
    }

    /// Checks the collider (`index` names it in errors): dimensions and thickness positive and
    /// finite, friction finite and ≥ 0, pose and motion finite, keyframes in strictly increasing
    /// time; for a mesh: indices in range, finite vertices, no zero-area triangle, closed (every
    /// edge in two triangles), manifold, consistently oriented, positive signed volume and free
    /// of self-intersections between triangles that share no vertex (the exact test of
    /// [`super::intersect`]).
    pub fn validate(&self, index: usize) -> Result<(), ColliderError> {
        let positive = |what: &'static str, value: Real| {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(ColliderError::BadDimension { index, what, value })
            }
        };
        positive("thickness", self.thickness)?;
        check_friction(&format!("collider {index}"), &self.friction)?;
        let finite_pose = |p: &Isometry3<Real>| {
            p.translation.vector.iter().all(|v| v.is_finite())
                && p.rotation.coords.iter().all(|v| v.is_finite())
        };
        if !finite_pose(&self.pose) {
            return Err(ColliderError::NonFinite {
                index,
                what: "pose".into(),
            });
        }
        match &self.motion {
            Motion::Static => {}
            Motion::Rigid {
                velocity,
                angular_velocity,
            } => {
                for (what, v) in [
                    ("velocity", velocity),
                    ("angular velocity", angular_velocity),
                ] {
                    if !v.iter().all(|c| c.is_finite()) {
                        return Err(ColliderError::NonFinite {
                            index,
                            what: what.into(),
                        });
                    }
                }
            }
            Motion::Keyframes(keys) => {
                if keys.is_empty() {
                    return Err(ColliderError::NoKeyframes { index });
                }
                for (k, key) in keys.iter().enumerate() {
                    if !key.time.is_finite() || !finite_pose(&key.pose) {
                        return Err(ColliderError::NonFinite {
                            index,
                            what: format!("keyframe {k}"),
                        });
                    }
                    if k > 0 && !(key.time > keys[k - 1].time) {
                        return Err(ColliderError::KeyframesOutOfOrder {
                            index,
                            key: k,
                            time: key.time,
                            previous: keys[k - 1].time,
                        });
                    }
                }
            }
        }
        match &self.shape {
            Shape::Plane => Ok(()),
            Shape::Sphere { radius } => positive("radius", *radius),
            Shape::Box { half_extents } => {
                positive("half_extents.x", half_extents.x)?;
                positive("half_extents.y", half_extents.y)?;
                positive("half_extents.z", half_extents.z)
            }
            Shape::Capsule {
                radius,
                half_length,
            } => {
                positive("radius", *radius)?;
                if *half_length >= 0.0 && half_length.is_finite() {
                    Ok(())
                } else {
                    Err(ColliderError::BadDimension {
                        index,
                        what: "half_length",
                        value: *half_length,
                    })
                }
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => {
                positive("radius", *radius)?;
                positive("half_length", *half_length)
            }
            Shape::Mesh {
                positions,
                triangles,
            } => validate_mesh(index, positions, triangles),
        }
    }

    /// A closed, outward-oriented triangulation of the surface at time t (s), in world
    /// coordinates (m), for drawing and export: `segments` (≥ 3) divisions around round shapes
    /// (and rows of the plane's patch); a [`Shape::Plane`] becomes the square patch of half side
    /// `plane_half_size` (m) about the body origin, its only open surface; a [`Shape::Mesh`] is
    /// its own triangles.
    pub fn tessellate(
        &self,
        t: Real,
        segments: usize,
        plane_half_size: Real,
    ) -> (Vec<Point3>, Vec<[u32; 3]>) {
        let n = segments.max(3);
        let (p, f) = match &self.shape {
            Shape::Plane => {
                let l = plane_half_size;
                let mut p = Vec::new();
                for j in 0..=n {
                    for i in 0..=n {
                        let (u, v) = (i as Real / n as Real, j as Real / n as Real);
                        p.push(Point3::new(l * (2.0 * u - 1.0), l * (2.0 * v - 1.0), 0.0));
                    }
                }
                let mut f = Vec::new();
                let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
                for j in 0..n {
                    for i in 0..n {
                        f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                        f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                    }
                }
                (p, f)
            }
            Shape::Sphere { radius } => {
                let half = std::f64::consts::FRAC_PI_2;
                revolve(n, &arc(*radius, 0.0, -half, half, n.div_ceil(2)))
            }
            Shape::Capsule {
                radius,
                half_length,
            } => {
                // Lower hemisphere up to its equator, then the upper from its equator (the same
                // ring once when the axis has zero length).
                let half = std::f64::consts::FRAC_PI_2;
                let q = n.div_ceil(4);
                let mut prof = arc(*radius, -half_length, -half, 0.0, q);
                let upper = arc(*radius, *half_length, 0.0, half, q);
                let skip = usize::from(*half_length == 0.0);
                prof.extend(upper.into_iter().skip(skip));
                revolve(n, &prof)
            }
            Shape::Cylinder {
                radius,
                half_length,
            } => revolve(
                n,
                &[
                    (0.0, -half_length),
                    (*radius, -half_length),
                    (*radius, *half_length),
                    (0.0, *half_length),
                ],
            ),
            Shape::Box { half_extents: h } => {
                let p: Vec<Point3> = (0..8)
                    .map(|k| {
                        let s = |bit: usize| if k & bit != 0 { 1.0 } else { -1.0 };
                        Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
                    })
                    .collect();
                // Corner k has bit 1 = +x, 2 = +y, 4 = +z; two triangles per face, outward.
                let quads = [
                    [0, 2, 3, 1],
                    [4, 5, 7, 6],
                    [0, 1, 5, 4],
                    [2, 6, 7, 3],
                    [0, 4, 6, 2],
                    [1, 3, 7, 5],
                ];
                let f = quads
                    .iter()
                    .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
                    .collect();
                (p, f)
            }
            Shape::Mesh {
                positions,
                triangles,
            } => (positions.clone(), triangles.clone()),
        };
        let pose = self.pose_at(t);
        (p.iter().map(|x| pose.transform_point(x)).collect(), f)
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
        let (distance, n_local, c_local) = match &self.shape {
            Shape::Mesh {
                positions,
                triangles,
            } => self
                .mesh_index
                .0
                .get_or_init(|| MeshIndex::new(positions, triangles))
                .proximity(&local),
            shape => body_proximity(shape, &local),
        };
        Proximity {
            distance,
            normal: pose.transform_vector(&n_local),
            closest: pose.transform_point(&c_local),
        }
    }

    /// The velocity (m/s) at time t (s) of the body point now at world point `x` (m):
    /// v(x) = v_c + ω × (x − c(t)) with the origin's velocity v_c and the angular velocity ω
    /// (world axes) of the motion. Exact for [`Motion::Rigid`]; for [`Motion::Keyframes`] the
    /// constant velocities of the segment [t_k, t_k+1) holding t (translation slope, rotation
    /// log(R_k+1 R_kᵀ)/(t_k+1 − t_k), as the slerp moves), zero before the first key and from the
    /// last key on.
    pub fn velocity_at(&self, x: &Point3, t: Real) -> Vec3 {
        let (v, w) = match &self.motion {
            Motion::Static => return Vec3::zeros(),
            Motion::Rigid {
                velocity,
                angular_velocity,
            } => (*velocity, *angular_velocity),
            Motion::Keyframes(keys) => {
                match keys.windows(2).find(|k| k[0].time <= t && t < k[1].time) {
                    Some(k) => {
                        let span = k[1].time - k[0].time;
                        let v =
                            (k[1].pose.translation.vector - k[0].pose.translation.vector) / span;
                        let q0 = k[0].pose.rotation;
                        // The slerp's path: from q0 towards ±q1, whichever is nearer.
                        let q1 = if q0.coords.dot(&k[1].pose.rotation.coords) < 0.0 {
                            UnitQuaternion::new_unchecked(-k[1].pose.rotation.into_inner())
                        } else {
                            k[1].pose.rotation
                        };
                        let rel = q1 * q0.inverse();
                        (v, rel.scaled_axis() / span)
                    }
                    None => return Vec3::zeros(),
                }
            }
        };
        let c = self.pose_at(t).translation.vector;
        v + w.cross(&(x.coords - c))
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
        Shape::Capsule {
            radius,
            half_length,
        } => {
            // The nearest axis point, then a sphere about it.
            let a = Point3::new(0.0, 0.0, x.z.clamp(-half_length, *half_length));
            let r = x - a;
            let len = r.norm();
            let n = if len > 0.0 { r / len } else { Vec3::x() };
            (len - radius, n, a + n * *radius)
        }
        Shape::Cylinder {
            radius,
            half_length,
        } => cylinder_proximity(*radius, *half_length, x),
        Shape::Mesh {
            positions,
            triangles,
        } => MeshIndex::new(positions, triangles).proximity(x),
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

/// The exact signed distance to the solid cylinder X² + Y² ≤ r², |Z| ≤ h: outside the rim's
/// torus-like corner region it is the distance to the rim circle, next to the side the radial
/// gap, next to a cap the axial gap; inside, the nearer of side and cap.
fn cylinder_proximity(r: Real, h: Real, x: &Point3) -> (Real, Vec3, Point3) {
    let rho = x.x.hypot(x.y);
    // Radial unit vector (any one on the axis).
    let e = if rho > 0.0 {
        Vec3::new(x.x / rho, x.y / rho, 0.0)
    } else {
        Vec3::x()
    };
    let sz = if x.z >= 0.0 { 1.0 } else { -1.0 };
    let (dr, dz) = (rho - r, x.z.abs() - h);
    if dr > 0.0 && dz > 0.0 {
        let d = dr.hypot(dz);
        let n = (e * dr + Vec3::z() * (sz * dz)) / d;
        (d, n, Point3::from(e * r + Vec3::z() * (sz * h)))
    } else if dr > 0.0 || (dz <= 0.0 && dr >= dz) {
        // Side (outside next to it, or inside nearer to it than to a cap).
        (dr, e, Point3::new(e.x * r, e.y * r, x.z))
    } else {
        (dz, Vec3::z() * sz, Point3::new(x.x, x.y, sz * h))
    }
}

/// Checks a friction pair (finite, ≥ 0); `subject` names its owner in the error.
pub(crate) fn check_friction(subject: &str, f: &super::Friction) -> Result<(), ColliderError> {
    for (what, value) in [
        ("static", f.static_coefficient),
        ("kinetic", f.kinetic_coefficient),
    ] {
        if !(value >= 0.0 && value.is_finite()) {
            return Err(ColliderError::BadFriction {
                subject: subject.to_string(),
                what,
                value,
            });
        }
    }
    Ok(())
}

/// The checks of a mesh collider, in the order of [`Collider::validate`]'s list.
fn validate_mesh(
    index: usize,
    positions: &[Point3],
    triangles: &[[u32; 3]],
) -> Result<(), ColliderError> {
    if triangles.is_empty() {
        return Err(ColliderError::EmptyMesh { index });
    }
    if let Some(vertex) = positions
        .iter()
        .position(|p| !p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(ColliderError::NonFiniteVertex { index, vertex });
    }
    let count = positions.len();
    for (triangle, t) in triangles.iter().enumerate() {
        if t.iter().any(|&v| v as usize >= count) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            return Err(ColliderError::BadTriangle {
                index,
                triangle,
                vertices: *t,
                count,
            });
        }
        let p = t.map(|v| positions[v as usize]);
        if (p[1] - p[0]).cross(&(p[2] - p[0])).norm_squared() == 0.0 {
            return Err(ColliderError::DegenerateTriangle { index, triangle });
        }
    }
    // Undirected edge → the triangles using it and the direction each runs it in.
    let mut edges: std::collections::BTreeMap<(u32, u32), Vec<(usize, bool)>> =
        std::collections::BTreeMap::new();
    for (triangle, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push((triangle, a < b));
        }
    }
    for (&(a, b), users) in &edges {
        match users.len() {
            1 => {
                return Err(ColliderError::OpenMesh {
                    index,
                    edge: [a, b],
                    triangle: users[0].0,
                })
            }
            2 => {
                if users[0].1 == users[1].1 {
                    let edge = if users[0].1 { [a, b] } else { [b, a] };
                    return Err(ColliderError::InconsistentOrientation {
                        index,
                        edge,
                        triangles: [users[0].0, users[1].0],
                    });
                }
            }
            count => {
                return Err(ColliderError::NonManifold {
                    index,
                    edge: [a, b],
                    count,
                })
            }
        }
    }
    let volume: Real = triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| positions[v as usize].coords);
            p[0].dot(&p[1].cross(&p[2])) / 6.0
        })
        .sum();
    if !(volume > 0.0) {
        return Err(ColliderError::Inverted { index, volume });
    }
    if let Some(&pair) = self_intersections(positions, triangles).first() {
        return Err(ColliderError::SelfIntersecting {
            index,
            triangles: pair,
        });
    }
    Ok(())
}

/// Profile points (ρ, z) of the arc of radius r about (0, z0) from polar angle φ0 to φ1
/// (φ = 0 at the equator, ±π/2 at the poles, where ρ is set to exactly 0), `steps` + 1 points.
fn arc(r: Real, z0: Real, phi0: Real, phi1: Real, steps: usize) -> Vec<(Real, Real)> {
    let half = std::f64::consts::FRAC_PI_2;
    (0..=steps)
        .map(|k| {
            let phi = phi0 + (phi1 - phi0) * k as Real / steps as Real;
            let rho = if phi.abs() == half {
                0.0
            } else {
                r * phi.cos()
            };
            (rho, z0 + r * phi.sin())
        })
        .collect()
}

/// The surface of revolution about z of a profile (ρ, z) from bottom to top, n around; profile
/// points with ρ = 0 (poles) become single vertices. Outward oriented.
fn revolve(n: usize, profile: &[(Real, Real)]) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    // Per profile point, the vertex ids of its ring (one id repeated for a pole).
    let mut rings: Vec<Vec<u32>> = Vec::new();
    for &(rho, z) in profile {
        if rho == 0.0 {
            p.push(Point3::new(0.0, 0.0, z));
            rings.push(vec![(p.len() - 1) as u32; n]);
        } else {
            let start = p.len() as u32;
            for i in 0..n {
                let a = std::f64::consts::TAU * i as Real / n as Real;
                p.push(Point3::new(rho * a.cos(), rho * a.sin(), z));
            }
            rings.push((start..start + n as u32).collect());
        }
    }
    let mut f = Vec::new();
    for w in rings.windows(2) {
        let (lo, hi) = (&w[0], &w[1]);
        for i in 0..n {
            let j = (i + 1) % n;
            // Counter-clockwise about z seen from outside: lo[i] → lo[j] → hi[j].
            if lo[i] != lo[j] {
                f.push([lo[i], lo[j], hi[j]]);
            }
            if hi[i] != hi[j] {
                f.push([lo[i], hi[j], hi[i]]);
            }
        }
    }
    (p, f)
}
