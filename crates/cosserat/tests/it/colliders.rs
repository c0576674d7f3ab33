//! Colliders (signed distance, motion, validation, tessellation) and the contact audit (exact
//! triangle–triangle intersection, self-intersections, clearance).

use cosserat::contact::audit::{clearance, self_intersections, triangles_intersect};
use cosserat::contact::trimesh::closest_point_on_triangle;
use cosserat::contact::{
    Collider, ColliderError, ContactOptions, Friction, Keyframe, Motion, SelfContact, Shape,
};
use cosserat::mesh::build::{icosphere, paper_grid};
use cosserat::rng::SplitMix64;
use cosserat::{Point3, Real, Vec2, Vec3};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use proptest::prelude::*;

fn pose(t: [Real; 3], axis_angle: [Real; 3]) -> Isometry3<Real> {
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_scaled_axis(Vec3::new(axis_angle[0], axis_angle[1], axis_angle[2])),
    )
}

fn uniform(rng: &mut SplitMix64, lo: Real, hi: Real) -> Real {
    lo + (hi - lo) * rng.unit()
}

fn random_point(rng: &mut SplitMix64, half: Real) -> Point3 {
    Point3::new(
        uniform(rng, -half, half),
        uniform(rng, -half, half),
        uniform(rng, -half, half),
    )
}

/// Inside test and surface samples (body frame) of the analytic solids, independent of the
/// collider code.
struct Reference {
    inside: fn(&Point3) -> bool,
    on_surface: fn(&Point3) -> Real,
    samples: Vec<Point3>,
}

const R: Real = 0.3;
const H: Real = 0.2;

fn capsule_reference() -> Reference {
    let mut samples = Vec::new();
    let n = 120;
    for i in 0..n {
        let a = std::f64::consts::TAU * i as Real / n as Real;
        for j in 0..=n {
            // Side, then the two hemispheres.
            let z = -H + 2.0 * H * j as Real / n as Real;
            samples.push(Point3::new(R * a.cos(), R * a.sin(), z));
            let phi = std::f64::consts::FRAC_PI_2 * j as Real / n as Real;
            for s in [-1.0, 1.0] {
                samples.push(Point3::new(
                    R * phi.cos() * a.cos(),
                    R * phi.cos() * a.sin(),
                    s * (H + R * phi.sin()),
                ));
            }
        }
    }
    Reference {
        inside: |x| {
            let a = Point3::new(0.0, 0.0, x.z.clamp(-H, H));
            (x - a).norm() < R
        },
        on_surface: |x| {
            let a = Point3::new(0.0, 0.0, x.z.clamp(-H, H));
            ((x - a).norm() - R).abs()
        },
        samples,
    }
}

fn cylinder_reference() -> Reference {
    let mut samples = Vec::new();
    let n = 160;
    for i in 0..n {
        let a = std::f64::consts::TAU * i as Real / n as Real;
        for j in 0..=n {
            let z = -H + 2.0 * H * j as Real / n as Real;
            samples.push(Point3::new(R * a.cos(), R * a.sin(), z));
            let rho = R * j as Real / n as Real;
            for s in [-1.0, 1.0] {
                samples.push(Point3::new(rho * a.cos(), rho * a.sin(), s * H));
            }
        }
    }
    Reference {
        inside: |x| x.x.hypot(x.y) < R && x.z.abs() < H,
        on_surface: |x| {
            let rho = x.x.hypot(x.y);
            let side = if x.z.abs() <= H + 1e-12 {
                (rho - R).abs()
            } else {
                Real::MAX
            };
            let cap = if rho <= R + 1e-12 {
                (x.z.abs() - H).abs()
            } else {
                Real::MAX
            };
            side.min(cap)
        },
        samples,
    }
}

/// Signed distance against the brute-force minimum over dense surface samples, the closest
/// point on the surface, the sign from the inside test, and |∇d| = 1 (central differences) equal
/// to the returned normal — at random points inside, outside and near edges, under a pose.
fn check_shape(shape: Shape, reference: Reference, spacing: Real) {
    let p = pose([0.1, -0.2, 0.3], [0.3, -0.5, 0.2]);
    let c = Collider::new(shape, p, 0.01);
    let mut rng = SplitMix64(7);
    for k in 0..400 {
        // Every fourth point near the rim/edge circle z = ±H, ρ = R.
        let local = if k % 4 == 0 {
            let a = uniform(&mut rng, 0.0, std::f64::consts::TAU);
            let (dr, dz) = (
                uniform(&mut rng, -0.05, 0.05),
                uniform(&mut rng, -0.05, 0.05),
            );
            Point3::new((R + dr) * a.cos(), (R + dr) * a.sin(), H + dz)
        } else {
            random_point(&mut rng, 0.7)
        };
        let x = p.transform_point(&local);
        let q = c.proximity(&x, 0.0);
        let brute = reference
            .samples
            .iter()
            .map(|s| (local - s).norm())
            .fold(Real::MAX, Real::min);
        // The true distance is at most any sample's, and at most the spacing below the best.
        assert!(
            q.distance.abs() <= brute + 1e-12 && q.distance.abs() >= brute - spacing,
            "point {local}: |d| = {}, brute force {brute}",
            q.distance.abs()
        );
        assert_eq!(
            q.distance < 0.0,
            (reference.inside)(&local),
            "sign at {local}"
        );
        let cl = p.inverse_transform_point(&q.closest);
        assert!(
            (reference.on_surface)(&cl) < 1e-12,
            "closest {cl} off the surface"
        );
        assert!(((x - q.closest).norm() - q.distance.abs()).abs() < 1e-12);
        let h = 1e-6;
        let grad = Vec3::from_fn(|i, _| {
            let mut e = Vec3::zeros();
            e[i] = h;
            (c.proximity(&(x + e), 0.0).distance - c.proximity(&(x - e), 0.0).distance) / (2.0 * h)
        });
        assert!((grad.norm() - 1.0).abs() < 1e-6, "|∇d| = {}", grad.norm());
        assert!(
            (grad - q.normal).norm() < 1e-6,
            "∇d {grad} vs normal {}",
            q.normal
        );
    }
}

#[test]
fn capsule_signed_distance_is_exact() {
    check_shape(
        Shape::Capsule {
            radius: R,
            half_length: H,
        },
        capsule_reference(),
        0.02,
    );
}

#[test]
fn cylinder_signed_distance_is_exact_at_sides_caps_and_rims() {
    check_shape(
        Shape::Cylinder {
            radius: R,
            half_length: H,
        },
        cylinder_reference(),
        0.02,
    );
}

#[test]
fn thin_disc_signed_distance() {
    // A 1 mm disc: above the face the distance is the height above it, beyond the rim the
    // distance to the rim circle.
    let c = Collider::new(
        Shape::Cylinder {
            radius: 0.15,
            half_length: 0.0005,
        },
        Isometry3::identity(),
        0.001,
    );
    let q = c.proximity(&Point3::new(0.05, 0.02, 0.1), 0.0);
    assert!((q.distance - 0.0995).abs() < 1e-15 && q.normal == Vec3::z());
    let q = c.proximity(&Point3::new(0.19, 0.0, 0.03), 0.0);
    assert!((q.distance - (0.04f64).hypot(0.0295)).abs() < 1e-15);
    let q = c.proximity(&Point3::new(0.0, 0.0, 0.0001), 0.0);
    assert!((q.distance + 0.0004).abs() < 1e-15 && q.normal == Vec3::z());
}

#[test]
fn mesh_of_a_box_matches_the_box() {
    // The box's own 12-triangle tessellation as a mesh collider: the same signed distance,
    // normal and closest point as the analytic box everywhere (inside, outside, near edges and
    // corners), under a pose.
    let p = pose([0.2, 0.1, -0.1], [0.4, 0.1, -0.3]);
    let b = Collider::new(
        Shape::Box {
            half_extents: Vec3::new(0.3, 0.2, 0.1),
        },
        p,
        0.01,
    );
    let (pos, tri) =
        Collider::new(b.shape.clone(), Isometry3::identity(), 0.01).tessellate(0.0, 8, 1.0);
    let m = Collider::new(
        Shape::Mesh {
            positions: pos,
            triangles: tri,
        },
        p,
        0.01,
    );
    m.validate(0).unwrap();
    let mut rng = SplitMix64(3);
    for _ in 0..2000 {
        let x = p.transform_point(&random_point(&mut rng, 0.5));
        let (qb, qm) = (b.proximity(&x, 0.0), m.proximity(&x, 0.0));
        assert!((qb.distance - qm.distance).abs() < 1e-12, "{qb:?} {qm:?}");
        assert!((qb.closest - qm.closest).norm() < 1e-12);
        if qb.distance > 0.0 {
            assert!((qb.normal - qm.normal).norm() < 1e-9);
        }
    }
}

/// The generalised winding number of a closed mesh at x (1 inside, 0 outside): the solid angles
/// of the triangles (Van Oosterom–Strackee) over 4π.
fn winding_number(pos: &[Point3], tri: &[[u32; 3]], x: &Point3) -> Real {
    tri.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| pos[v as usize] - x);
            let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
            let num = a.dot(&b.cross(&c));
            let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
            2.0 * num.atan2(den)
        })
        .sum::<Real>()
        / (4.0 * std::f64::consts::PI)
}

#[test]
fn mesh_signed_distance_against_brute_force_and_winding_number() {
    let g = icosphere(2, 0.25);
    let p = pose([0.0, 0.1, 0.2], [0.1, 0.2, 0.3]);
    let c = Collider::new(
        Shape::Mesh {
            positions: g.positions.clone(),
            triangles: g.faces.clone(),
        },
        p,
        0.01,
    );
    c.validate(0).unwrap();
    let mut rng = SplitMix64(11);
    for k in 0..600 {
        // Half the points within 2 cm of the surface.
        let local = if k % 2 == 0 {
            let d = random_point(&mut rng, 1.0).coords.normalize();
            Point3::from(d * uniform(&mut rng, 0.23, 0.27))
        } else {
            random_point(&mut rng, 0.5)
        };
        let q = c.proximity(&p.transform_point(&local), 0.0);
        let brute = g
            .faces
            .iter()
            .map(|t| {
                let tr = t.map(|v| g.positions[v as usize]);
                (local - closest_point_on_triangle(&local, &tr)).norm()
            })
            .fold(Real::MAX, Real::min);
        assert!((q.distance.abs() - brute).abs() < 1e-12);
        let w = winding_number(&g.positions, &g.faces, &local);
        assert!((w - w.round()).abs() < 1e-9 && (w.round() == 0.0 || w.round() == 1.0));
        assert_eq!(q.distance < 0.0, w > 0.5, "sign at {local}: winding {w}");
        let h = 1e-6;
        let x = p.transform_point(&local);
        let grad = Vec3::from_fn(|i, _| {
            let mut e = Vec3::zeros();
            e[i] = h;
            (c.proximity(&(x + e), 0.0).distance - c.proximity(&(x - e), 0.0).distance) / (2.0 * h)
        });
        assert!((grad.norm() - 1.0).abs() < 1e-6 && (grad - q.normal).norm() < 1e-6);
    }
}

#[test]
fn rigid_velocity_is_exact_and_matches_the_pose() {
    let mut c = Collider::new(
        Shape::Sphere { radius: 0.1 },
        pose([0.1, 0.2, 0.3], [0.2, 0.0, 0.1]),
        0.01,
    );
    let (v, w) = (Vec3::new(0.5, -1.0, 0.25), Vec3::new(0.3, 2.0, -1.0));
    c.motion = Motion::Rigid {
        velocity: v,
        angular_velocity: w,
    };
    let body = Point3::new(0.05, -0.02, 0.07);
    for t in [0.0, 0.37, 1.5] {
        let x = c.pose_at(t).transform_point(&body);
        let centre = c.pose_at(t).translation.vector;
        let vel = c.velocity_at(&x, t);
        assert_eq!(vel, v + w.cross(&(x.coords - centre)));
        assert!((centre - (Vec3::new(0.1, 0.2, 0.3) + v * t)).norm() < 1e-15);
        let h = 1e-5;
        let fd = (c.pose_at(t + h).transform_point(&body)
            - c.pose_at(t - h).transform_point(&body))
            / (2.0 * h);
        assert!((fd - vel).norm() < 1e-8, "t = {t}: {fd} vs {vel}");
        // A point of the surface keeps its signed distance 0 as the body moves.
        let s = c.pose_at(t).transform_point(&Point3::new(0.1, 0.0, 0.0));
        assert!(c.proximity(&s, t).distance.abs() < 1e-15);
    }
    assert_eq!(
        Collider::new(Shape::Plane, Isometry3::identity(), 0.01).velocity_at(&body, 1.0),
        Vec3::zeros()
    );
}

#[test]
fn keyframes_interpolate_and_their_velocity_is_the_slope() {
    let k0 = pose([0.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
    let k1 = pose([1.0, 0.0, 0.5], [0.0, 0.0, 1.0]);
    let k2 = pose([1.0, 2.0, 0.5], [0.0, 0.0, 1.0]);
    let mut c = Collider::new(Shape::Sphere { radius: 0.1 }, k0, 0.01);
    c.motion = Motion::Keyframes(vec![
        Keyframe {
            time: 1.0,
            pose: k0,
        },
        Keyframe {
            time: 2.0,
            pose: k1,
        },
        Keyframe {
            time: 4.0,
            pose: k2,
        },
    ]);
    assert_eq!(c.pose_at(0.0), k0);
    assert_eq!(c.pose_at(9.0), k2);
    let mid = c.pose_at(1.5);
    assert!((mid.translation.vector - Vec3::new(0.5, 0.0, 0.25)).norm() < 1e-15);
    assert!((mid.rotation.angle() - 0.5).abs() < 1e-14);
    let q = c.pose_at(3.0);
    assert!((q.translation.vector - Vec3::new(1.0, 1.0, 0.5)).norm() < 1e-15);
    let body = Point3::new(0.1, 0.05, 0.0);
    for t in [1.2, 1.7, 2.5, 3.9] {
        let x = c.pose_at(t).transform_point(&body);
        let h = 1e-6;
        let fd = (c.pose_at(t + h).transform_point(&body)
            - c.pose_at(t - h).transform_point(&body))
            / (2.0 * h);
        assert!((fd - c.velocity_at(&x, t)).norm() < 1e-8, "t = {t}");
    }
    assert_eq!(c.velocity_at(&body, 0.5), Vec3::zeros());
    assert_eq!(c.velocity_at(&body, 4.0), Vec3::zeros());
}

fn err(c: &Collider) -> ColliderError {
    c.validate(2).unwrap_err()
}

#[test]
fn validation_names_the_problem() {
    let id = Isometry3::identity();
    let e = err(&Collider::new(Shape::Sphere { radius: -1.0 }, id, 0.01));
    assert!(matches!(
        e,
        ColliderError::BadDimension {
            index: 2,
            what: "radius",
            ..
        }
    ));
    let e = err(&Collider::new(Shape::Plane, id, Real::NAN));
    assert!(matches!(
        e,
        ColliderError::BadDimension {
            what: "thickness",
            ..
        }
    ));
    let mut c = Collider::new(Shape::Plane, id, 0.01);
    c.friction.kinetic_coefficient = -0.1;
    assert!(matches!(
        err(&c),
        ColliderError::BadFriction {
            what: "kinetic",
            ..
        }
    ));
    c.friction = Friction::NONE;
    c.motion = Motion::Keyframes(vec![
        Keyframe {
            time: 1.0,
            pose: id,
        },
        Keyframe {
            time: 1.0,
            pose: id,
        },
    ]);
    let e = err(&c);
    assert!(matches!(
        e,
        ColliderError::KeyframesOutOfOrder { key: 1, .. }
    ));
    assert!(e.to_string().contains("strictly increasing"));
    c.motion = Motion::Rigid {
        velocity: Vec3::new(Real::INFINITY, 0.0, 0.0),
        angular_velocity: Vec3::zeros(),
    };
    assert!(matches!(err(&c), ColliderError::NonFinite { .. }));

    let g = icosphere(1, 0.2);
    let mesh = |positions: Vec<Point3>, triangles: Vec<[u32; 3]>| {
        Collider::new(
            Shape::Mesh {
                positions,
                triangles,
            },
            id,
            0.01,
        )
    };
    mesh(g.positions.clone(), g.faces.clone())
        .validate(0)
        .unwrap();
    // Open: one triangle removed; the error names a boundary edge of a neighbour.
    let mut open = g.faces.clone();
    let gone = open.remove(0);
    match err(&mesh(g.positions.clone(), open)) {
        ColliderError::OpenMesh { edge, .. } => {
            assert!(
                edge.iter().all(|v| gone.contains(v)),
                "{edge:?} of {gone:?}"
            )
        }
        e => panic!("{e}"),
    }
    // Inverted: every triangle flipped.
    let flipped: Vec<[u32; 3]> = g.faces.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let e = err(&mesh(g.positions.clone(), flipped));
    assert!(matches!(e, ColliderError::Inverted { volume, .. } if volume < 0.0));
    assert!(e.to_string().contains("flip the triangle orientation"));
    // One triangle flipped: inconsistent.
    let mut one = g.faces.clone();
    one[3].swap(1, 2);
    assert!(matches!(
        err(&mesh(g.positions.clone(), one)),
        ColliderError::InconsistentOrientation { .. }
    ));
    // Self-intersecting: two spheres overlapping in one mesh.
    let n = g.positions.len() as u32;
    let mut pos = g.positions.clone();
    pos.extend(g.positions.iter().map(|p| p + Vec3::new(0.1, 0.0, 0.0)));
    let mut tri = g.faces.clone();
    tri.extend(g.faces.iter().map(|t| t.map(|v| v + n)));
    match err(&mesh(pos.clone(), tri.clone())) {
        ColliderError::SelfIntersecting {
            triangles: (a, b), ..
        } => {
            assert!((a as usize) < g.faces.len() && (b as usize) >= g.faces.len());
            let ta = tri[a as usize].map(|v| pos[v as usize]);
            let tb = tri[b as usize].map(|v| pos[v as usize]);
            assert!(triangles_intersect(&ta, &tb));
        }
        e => panic!("{e}"),
    }
    // Non-manifold: a third triangle on an edge.
    let mut nm = g.faces.clone();
    let t = g.faces[0];
    let mut p2 = g.positions.clone();
    p2.push(Point3::new(0.0, 0.0, 0.0));
    nm.push([t[0], t[1], n]);
    assert!(matches!(
        err(&mesh(p2, nm)),
        ColliderError::NonManifold { count: 3, .. }
    ));
    let mut bad = g.faces.clone();
    bad[0][0] = 10_000;
    assert!(matches!(
        err(&mesh(g.positions.clone(), bad)),
        ColliderError::BadTriangle { .. }
    ));

    let opts = ContactOptions {
        colliders: vec![Collider::new(Shape::Plane, id, 0.01)],
        self_contact: Some(SelfContact {
            thickness: 0.0,
            friction: Friction::NONE,
        }),
    };
    assert!(matches!(
        opts.validate(),
        Err(ColliderError::BadSelfThickness { .. })
    ));
}

/// Volume of a closed triangulation (m³).
fn volume(p: &[Point3], f: &[[u32; 3]]) -> Real {
    f.iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize].coords);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

#[test]
fn tessellations_are_closed_outward_on_the_surface_and_converge_in_volume() {
    let pi = std::f64::consts::PI;
    let shapes = [
        (Shape::Sphere { radius: R }, 4.0 / 3.0 * pi * R.powi(3)),
        (
            Shape::Capsule {
                radius: R,
                half_length: H,
            },
            4.0 / 3.0 * pi * R.powi(3) + pi * R * R * 2.0 * H,
        ),
        (
            Shape::Capsule {
                radius: R,
                half_length: 0.0,
            },
            4.0 / 3.0 * pi * R.powi(3),
        ),
        (
            Shape::Cylinder {
                radius: R,
                half_length: H,
            },
            pi * R * R * 2.0 * H,
        ),
        (
            Shape::Box {
                half_extents: Vec3::new(0.1, 0.2, 0.3),
            },
            0.2 * 0.4 * 0.6,
        ),
    ];
    let p = pose([0.3, 0.0, -0.2], [0.0, 0.7, 0.2]);
    for (shape, exact) in shapes {
        let c = Collider::new(shape.clone(), p, 0.01);
        let mut errors = Vec::new();
        for n in [16, 64] {
            let (pos, tri) = c.tessellate(0.0, n, 1.0);
            for x in &pos {
                assert!(c.proximity(x, 0.0).distance.abs() < 1e-12, "{shape:?}: {x}");
            }
            let body: Vec<Point3> = pos.iter().map(|x| p.inverse_transform_point(x)).collect();
            Collider::new(
                Shape::Mesh {
                    positions: body.clone(),
                    triangles: tri.clone(),
                },
                Isometry3::identity(),
                0.01,
            )
            .validate(0)
            .unwrap_or_else(|e| panic!("{shape:?} at {n}: {e}"));
            errors.push((volume(&body, &tri) - exact).abs() / exact);
        }
        // Inscribed polygons: the error falls ~ 1/n² (×16 from 16 to 64 segments); a box is exact.
        assert!(
            errors[1] < 0.01 && (errors[1] < errors[0] / 8.0 || errors[0] < 1e-14),
            "{shape:?}: {errors:?}"
        );
    }
    let (pos, tri) =
        Collider::new(Shape::Plane, Isometry3::identity(), 0.01).tessellate(0.0, 4, 2.0);
    assert_eq!((pos.len(), tri.len()), (25, 32));
    assert!(pos
        .iter()
        .all(|x| x.z == 0.0 && x.x.abs() <= 2.0 && x.y.abs() <= 2.0));
}

fn p(x: Real, y: Real, z: Real) -> Point3 {
    Point3::new(x, y, z)
}

#[test]
fn triangle_pairs_known_configurations() {
    let t = [p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0), p(0.0, 1.0, 0.0)];
    // Piercing.
    assert!(triangles_intersect(
        &t,
        &[p(0.2, 0.2, -1.0), p(0.3, 0.2, 1.0), p(0.2, 0.3, 1.0)]
    ));
    // Above, parallel: no.
    assert!(!triangles_intersect(
        &t,
        &[
            p(0.0, 0.0, 1e-300),
            p(1.0, 0.0, 1e-300),
            p(0.0, 1.0, 1e-300)
        ]
    ));
    // Crossing the plane beside the triangle: no.
    assert!(!triangles_intersect(
        &t,
        &[p(0.6, 0.6, -1.0), p(0.7, 0.6, 1.0), p(0.6, 0.7, 1.0)]
    ));
    // Touching: a vertex exactly on the face, an edge on an edge.
    assert!(triangles_intersect(
        &t,
        &[p(0.25, 0.25, 0.0), p(0.3, 0.2, 1.0), p(0.2, 0.3, 1.0)]
    ));
    assert!(triangles_intersect(
        &t,
        &[p(0.5, 0.5, 0.0), p(1.0, 1.0, 0.0), p(1.0, 1.0, 1.0)]
    ));
    // Just short of touching by one ulp: no.
    let below = 0.5f64.next_down();
    assert!(!triangles_intersect(
        &t,
        &[p(0.5, 0.5 + 1e-9, 0.0), p(1.0, 1.0, 0.0), p(1.0, 1.0, 1.0)]
    ));
    assert!(!triangles_intersect(
        &t,
        &[
            p(below, 0.5 + 1e-9, 0.0),
            p(1.0, 1.0, 0.0),
            p(1.0, 1.0, 1.0)
        ]
    ));
    // Coplanar: overlapping, one inside the other, disjoint, sharing a vertex point.
    assert!(triangles_intersect(
        &t,
        &[p(0.5, -0.5, 0.0), p(0.5, 0.5, 0.0), p(-0.5, 0.5, 0.0)]
    ));
    assert!(triangles_intersect(
        &t,
        &[p(0.1, 0.1, 0.0), p(0.2, 0.1, 0.0), p(0.1, 0.2, 0.0)]
    ));
    assert!(!triangles_intersect(
        &t,
        &[p(0.6, 0.6, 0.0), p(1.6, 0.6, 0.0), p(0.6, 1.6, 0.0)]
    ));
    assert!(triangles_intersect(
        &t,
        &[p(1.0, 0.0, 0.0), p(2.0, 0.0, 0.0), p(1.0, 1.0, 0.0)]
    ));
    // Coplanar, tilted and off the axes (not representable planes are avoided: a plane through
    // integer points).
    let tilt = [p(0.0, 0.0, 0.0), p(2.0, 0.0, 2.0), p(0.0, 2.0, 2.0)];
    assert!(triangles_intersect(
        &tilt,
        &[p(1.0, 0.0, 1.0), p(1.0, 1.0, 2.0), p(3.0, 0.0, 3.0)]
    ));
    assert!(!triangles_intersect(
        &tilt,
        &[p(2.0, 1.0, 3.0), p(3.0, 1.0, 4.0), p(2.0, 2.0, 4.0)]
    ));
    // Degenerate (collinear) triangle crossing the face, and beside it.
    assert!(triangles_intersect(
        &t,
        &[p(0.2, 0.2, -1.0), p(0.2, 0.2, 0.0), p(0.2, 0.2, 1.0)]
    ));
    assert!(!triangles_intersect(
        &t,
        &[p(0.7, 0.7, -1.0), p(0.7, 0.7, 0.0), p(0.7, 0.7, 1.0)]
    ));
}

/// Separating-axis reference in floating point (independent of the exact code): the face
/// normals and the nine edge cross products; disjoint iff some axis separates the projections.
fn sat_intersect(a: &[Point3; 3], b: &[Point3; 3]) -> Option<bool> {
    let edges = |t: &[Point3; 3]| [t[1] - t[0], t[2] - t[1], t[0] - t[2]];
    let mut axes = vec![
        edges(a)[0].cross(&edges(a)[1]),
        edges(b)[0].cross(&edges(b)[1]),
    ];
    for ea in edges(a) {
        for eb in edges(b) {
            axes.push(ea.cross(&eb));
        }
    }
    let mut margin = Real::MAX;
    for ax in axes {
        let n = ax.norm();
        if n < 1e-9 {
            continue;
        }
        let ax = ax / n;
        let (lo_a, hi_a) = a
            .iter()
            .map(|v| v.coords.dot(&ax))
            .fold((Real::MAX, Real::MIN), |(l, h), d| (l.min(d), h.max(d)));
        let (lo_b, hi_b) = b
            .iter()
            .map(|v| v.coords.dot(&ax))
            .fold((Real::MAX, Real::MIN), |(l, h), d| (l.min(d), h.max(d)));
        let gap = (lo_b - hi_a).max(lo_a - hi_b);
        if gap > 1e-9 {
            return Some(false);
        }
        margin = margin.min(gap.abs());
    }
    // Too close to call in floating point: skip.
    (margin > 1e-9).then_some(true)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]
    #[test]
    fn exact_test_agrees_with_separating_axes(c in proptest::array::uniform18(-1.0f64..1.0)) {
        let a = [p(c[0], c[1], c[2]), p(c[3], c[4], c[5]), p(c[6], c[7], c[8])];
        let b = [p(c[9], c[10], c[11]), p(c[12], c[13], c[14]), p(c[15], c[16], c[17])];
        if let Some(reference) = sat_intersect(&a, &b) {
            prop_assert_eq!(triangles_intersect(&a, &b), reference);
            prop_assert_eq!(triangles_intersect(&b, &a), reference);
        }
    }

    #[test]
    fn self_intersections_agree_with_all_pairs(seed in 0u64..1000) {
        let mut rng = SplitMix64(seed);
        let pos: Vec<Point3> = (0..30).map(|_| random_point(&mut rng, 1.0)).collect();
        let faces: Vec<[u32; 3]> = (0..25)
            .map(|_| {
                let mut f = [0u32; 3];
                f[0] = rng.below(30) as u32;
                f[1] = (f[0] + 1 + rng.below(29) as u32) % 30;
                loop {
                    f[2] = rng.below(30) as u32;
                    if f[2] != f[0] && f[2] != f[1] { break; }
                }
                f
            })
            .collect();
        let mut slow = Vec::new();
        for i in 0..faces.len() {
            for j in i + 1..faces.len() {
                if faces[i].iter().any(|v| faces[j].contains(v)) { continue; }
                let ti = faces[i].map(|v| pos[v as usize]);
                let tj = faces[j].map(|v| pos[v as usize]);
                if triangles_intersect(&ti, &tj) { slow.push((i as u32, j as u32)); }
            }
        }
        prop_assert_eq!(self_intersections(&pos, &faces), slow);
    }
}

#[test]
fn flat_grid_has_none_and_a_grid_folded_through_itself_has_some() {
    let g = paper_grid(12, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    assert!(self_intersections(&g.positions, &g.faces).is_empty());
    // Fold the right half back over the left, tilted about y = 0.5 so that it passes through
    // the left half along the line y = 0.5.
    let folded: Vec<Point3> = g
        .positions
        .iter()
        .map(|q| {
            if q.x <= 0.5 {
                *q
            } else {
                let s = q.x - 0.5;
                p(0.5 - s, q.y, s * (q.y - 0.5))
            }
        })
        .collect();
    let pairs = self_intersections(&folded, &g.faces);
    assert!(!pairs.is_empty());
    // Only triangles on opposite halves cross, and each reported pair really intersects.
    for &(a, b) in &pairs {
        let ta = g.faces[a as usize].map(|v| folded[v as usize]);
        let tb = g.faces[b as usize].map(|v| folded[v as usize]);
        assert!(triangles_intersect(&ta, &tb));
        let side = |f: u32| {
            g.faces[f as usize]
                .iter()
                .all(|&v| g.positions[v as usize].x <= 0.5)
        };
        assert_ne!(side(a), side(b));
    }
    // The same fold lifted clear of the left half: none.
    let lifted: Vec<Point3> = g
        .positions
        .iter()
        .map(|q| {
            if q.x <= 0.5 {
                *q
            } else {
                let s = q.x - 0.5;
                p(0.5 - s * 0.99, q.y, s)
            }
        })
        .collect();
    assert!(self_intersections(&lifted, &g.faces).is_empty());
}

#[test]
fn clearance_to_a_sphere_and_the_ground() {
    let mut ground = Collider::new(Shape::Plane, Isometry3::identity(), 0.01);
    ground.friction = Friction {
        static_coefficient: 0.5,
        kinetic_coefficient: 0.4,
    };
    let ball = Collider::new(
        Shape::Sphere { radius: 0.5 },
        pose([0.0, 0.0, 1.0], [0.0; 3]),
        0.02,
    );
    let pts = vec![
        p(0.0, 0.0, 1.505),  // 5 mm outside the ball: inside its 2 cm layer
        p(3.0, 0.0, 0.5),    // clear of both
        p(3.0, 1.0, -0.001), // 1 mm under the ground
    ];
    let c = clearance(&pts, &[ground, ball], 0.0);
    assert_eq!(c.penetrating, 1);
    assert_eq!(c.within_thickness, 2);
    // The ball's 2 cm layer entered by 1.5 cm beats the ground's 1 cm layer entered by 1.1 cm.
    assert!((c.min_gap - (0.005 - 0.02)).abs() < 1e-12, "{c:?}");
    assert!((c.min_distance + 0.001).abs() < 1e-15);
    assert_eq!(c.closest, Some((0, 1)));
    let none = clearance(&pts, &[], 0.0);
    assert_eq!((none.min_gap, none.penetrating), (Real::INFINITY, 0));
}

mod drape {
    use super::*;
    use cosserat::experiments::drape::{count_peaks, drape, DrapeOptions};
    use cosserat::mesh::build::disk;

    const RD: Real = 0.15;
    const RP: Real = 0.09;

    fn rest_area(p: &[Point3], f: &[[u32; 3]]) -> Real {
        f.iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| p[v as usize]);
                (b - a).cross(&(c - a)).norm() / 2.0
            })
            .sum()
    }

    #[test]
    fn drape_of_a_flat_disc_is_one() {
        let g = disk(30, RD);
        let mut o = DrapeOptions::for_radii(RD, RP);
        o.specimen_area = rest_area(&g.positions, &g.faces);
        let d = drape(&g.positions, &g.faces, &o).unwrap();
        assert!(
            (d.coefficient - 1.0).abs() <= d.coefficient_error,
            "{} ± {}",
            d.coefficient,
            d.coefficient_error
        );
        assert!(d.coefficient_error < 0.01, "{}", d.coefficient_error);
        assert_eq!(d.folds, 0, "a flat disc has no folds");
    }

    #[test]
    fn drape_of_a_sheet_hanging_straight_down_is_zero() {
        // Ring 18 of 30 lies at the pedestal radius: outside it the disc hangs vertically.
        let g = disk(30, RD);
        let hung: Vec<Point3> = g
            .positions
            .iter()
            .map(|p| {
                let rho = p.x.hypot(p.y);
                if rho <= RP + 1e-12 {
                    *p
                } else {
                    Point3::new(p.x / rho * RP, p.y / rho * RP, -(rho - RP))
                }
            })
            .collect();
        let mut o = DrapeOptions::for_radii(RD, RP);
        o.specimen_area = rest_area(&g.positions, &g.faces);
        // The pedestal disc as the mesh sees it: the 108-gon of ring 18.
        let n = 108.0;
        o.pedestal_area = 0.5 * n * RP * RP * (std::f64::consts::TAU / n).sin();
        let d = drape(&hung, &g.faces, &o).unwrap();
        assert!(
            d.coefficient.abs() <= d.coefficient_error,
            "{} ± {}",
            d.coefficient,
            d.coefficient_error
        );
    }

    #[test]
    fn drape_counts_the_lobes_of_an_exact_shadow() {
        // A fan over r(θ) = R0 + a cos(kθ): area π R0² + π a²/2, k folds.
        let (r0, a) = (0.12, 0.02);
        for k in [3usize, 5, 6, 8, 11] {
            let m = 2000;
            let mut p = vec![Point3::origin()];
            let mut f = Vec::new();
            for i in 0..m {
                let th = std::f64::consts::TAU * i as Real / m as Real;
                let r = r0 + a * (k as Real * th).cos();
                p.push(Point3::new(r * th.cos(), r * th.sin(), 0.0));
                f.push([0, 1 + i as u32, 1 + ((i + 1) % m) as u32]);
            }
            let d = drape(&p, &f, &DrapeOptions::for_radii(RD, RP)).unwrap();
            assert_eq!(d.folds, k);
            let pi = std::f64::consts::PI;
            let exact = pi * r0 * r0 + pi * a * a / 2.0;
            assert!(
                (d.shadow_area - exact).abs() <= d.area_error,
                "k = {k}: {} vs {exact}",
                d.shadow_area
            );
        }
    }

    #[test]
    fn drape_peaks_respect_prominence_and_plateaus() {
        let s = [0.0, 1.0, 1.0, 0.0, 0.5, 0.45, 0.5, 0.0];
        assert_eq!(count_peaks(&s, 0.1), 2);
        assert_eq!(count_peaks(&s, 0.01), 3);
        assert_eq!(count_peaks(&[1.0; 10], 0.0), 0);
        let mut o = DrapeOptions::for_radii(RD, RP);
        o.cell = -1.0;
        assert!(drape(&[], &[], &o).is_err());
        let o = DrapeOptions::for_radii(RD, RP);
        assert!(drape(&[Point3::new(Real::NAN, 0.0, 0.0)], &[], &o).is_err());
    }
}
