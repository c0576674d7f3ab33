//! The colliders drawn: a sphere collider's colour where the sphere projects and nowhere else
//! (at rest and moving), the +z plane as the ground, and a framing that keeps the cloth large.

use super::*;
use crate::output::render::{pixel_ray, render_mesh, Camera, RenderOptions};
use cosserat::math::Vec3;
use nalgebra::{Translation3, UnitQuaternion};

/// A flat (n + 1)² grid sheet over [x0, x0 + size] × [y0, y0 + size] at height z.
fn sheet(n: u32, x0: f64, y0: f64, size: f64, z: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let mut pos = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
            pos.push([x0 + size * u, y0 + size * v, z]);
        }
    }
    let mut faces = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            faces.push([a, a + 1, a + n + 2]);
            faces.push([a, a + n + 2, a + n + 1]);
        }
    }
    (pos, faces)
}

/// Whether `rgb` is a shade of `body` (each channel the body's times one intensity, to the
/// rounding of a byte at the darkest shade drawn).
fn is_shade_of(rgb: [u8; 3], body: [u8; 3]) -> bool {
    let k = f64::from(rgb[0]) / f64::from(body[0]);
    k > 0.05 && (0..3).all(|c| (f64::from(rgb[c]) - k * f64::from(body[c])).abs() <= 2.5)
}

/// Distance (m) from `c` to the ray (o, d), and the ray parameter of the closest point.
fn ray_distance(o: [f64; 3], d: [f64; 3], c: [f64; 3]) -> (f64, f64) {
    let dd: f64 = d.iter().map(|x| x * x).sum();
    let oc: [f64; 3] = std::array::from_fn(|k| c[k] - o[k]);
    let t = oc.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>() / dd;
    let q: [f64; 3] = std::array::from_fn(|k| o[k] + t * d[k] - c[k]);
    (q.iter().map(|x| x * x).sum::<f64>().sqrt(), t)
}

#[test]
fn a_sphere_collider_is_drawn_where_it_projects_and_nowhere_else() {
    // A 1 m cloth lying beside a 25 cm ball (resting on the ground plane z = 0) that rolls
    // along +y at 0.5 m/s.
    let (cloth, faces) = sheet(4, 0.35, -0.5, 1.0, 0.05);
    let (c0, r, v) = ([0.0, 0.0, 0.3], 0.25, [0.0, 0.5, 0.0]);
    let mut ball = Collider::new(
        Shape::Sphere { radius: r },
        Isometry3::translation(c0[0], c0[1], c0[2]),
        0.002,
    );
    ball.motion = Motion::Rigid {
        velocity: Vec3::new(v[0], v[1], v[2]),
        angular_velocity: Vec3::zeros(),
    };
    let ground = Collider::new(Shape::Plane, Isometry3::identity(), 0.002);
    let bodies = SceneBodies::new(&[ball, ground], &cloth);
    assert_eq!(bodies.ground(), Some(0.0));
    let times = [0.0, 0.4];
    let cam = Camera::fit_default(&bodies.framing(&cloth, &times));
    let (w, h) = (160u32, 120u32);
    let color = shape_color(&Shape::Sphere { radius: 1.0 });
    for t in times {
        let decor = bodies.decor_at(t, bodies.ground());
        assert_eq!(decor.bodies.len(), 1, "the plane is the ground, not a body");
        let centre = [c0[0] + v[0] * t, c0[1] + v[1] * t, c0[2] + v[2] * t];
        assert_eq!(decor.bodies[0].pose.translation, centre);
        let opts = RenderOptions {
            legend: false,
            decor,
            ..RenderOptions::sized(w, h)
        };
        let img = render_mesh(&cloth, &faces, None, &cam, &opts);
        let (mut inside, mut outside) = (0, 0);
        for py in 0..h {
            for px in 0..w {
                let (o, d) = pixel_ray(&cam, w, h, px, py);
                let (dist, along) = ray_distance(o, d, centre);
                // The cloth's plane z = 0.05 hit inside the sheet before the ball: not the ball's.
                let tc = (0.05 - o[2]) / d[2];
                let hit: [f64; 3] = std::array::from_fn(|k| o[k] + tc * d[k]);
                let on_cloth =
                    tc > 0.0 && (0.35..=1.35).contains(&hit[0]) && (-0.5..=0.5).contains(&hit[1]);
                let shade = is_shade_of(img.get_pixel(px, py).0, color);
                if dist < 0.97 * r && !(on_cloth && tc < along) {
                    assert!(
                        shade,
                        "t = {t}: pixel ({px}, {py}) on the ball is {:?}",
                        img.get_pixel(px, py).0
                    );
                    inside += 1;
                } else if dist > 1.03 * r {
                    assert!(
                        !shade,
                        "t = {t}: pixel ({px}, {py}) off the ball is {:?}",
                        img.get_pixel(px, py).0
                    );
                    outside += 1;
                }
            }
        }
        // The ball fills a real part of the picture, and most of it is elsewhere.
        assert!(inside > 600, "t = {t}: {inside} ball pixels");
        assert!(outside > 10 * inside, "t = {t}: {outside} other pixels");
    }
}

#[test]
fn framing_keeps_the_cloth_large_and_poses_follow_the_motion() {
    // A 30 cm disc-sized cloth on a 0.5 m pedestal, beside a tilted plane (a patch body).
    let (cloth, _) = sheet(2, -0.15, -0.15, 0.3, 0.002);
    let pedestal = Collider::new(
        Shape::Cylinder {
            radius: 0.09,
            half_length: 0.25,
        },
        Isometry3::translation(0.0, 0.0, -0.25),
        0.002,
    );
    let tilted = Collider::new(
        Shape::Plane,
        Isometry3::from_parts(
            Translation3::new(0.0, 0.0, -1.0),
            UnitQuaternion::from_scaled_axis(Vec3::new(0.3, 0.0, 0.0)),
        ),
        0.002,
    );
    let mut keyed = pedestal.clone();
    keyed.motion = Motion::Keyframes(vec![
        cosserat::contact::Keyframe {
            time: 0.0,
            pose: pedestal.pose,
        },
        cosserat::contact::Keyframe {
            time: 1.0,
            pose: Isometry3::translation(0.0, 0.0, -0.5),
        },
    ]);
    let bodies = SceneBodies::new(&[pedestal, tilted, keyed], &cloth);
    assert_eq!(bodies.ground(), None, "a tilted plane is no ground");
    let decor = bodies.decor_at(0.0, None);
    assert_eq!(decor.bodies.len(), 3);
    assert_eq!(decor.bodies[1].color, shape_color(&Shape::Plane));
    // The patch reaches past the cloth: half side = 1 m to the cloth's centre + 1.5 × its
    // half-diagonal.
    let half = decor.bodies[1]
        .positions
        .iter()
        .map(|p| p[0].abs())
        .fold(0.0, f64::max);
    let want = 1.002 + 1.5 * 0.15f64.hypot(0.15);
    assert!((half - want).abs() < 1e-3, "{half} vs {want}");
    // Framed: the cloth and the bodies' vertices within 0.15 m of the cloth's box only.
    let framed = bodies.framing(&cloth, &[0.0, 1.0]);
    let (lo, hi) = bounds(&framed).unwrap();
    assert!(lo[2] >= 0.002 - 0.15 - 1e-12 && hi[2] <= 0.002 + 0.15 + 1e-12);
    assert!(lo[0] >= -0.3 - 1e-12 && hi[0] <= 0.3 + 1e-12);
    // The pedestal's top rim (z = 0) is in it.
    assert!(framed.iter().any(|p| p[2] == 0.0 && p[0] == 0.09));
    // Poses: static bodies none, the keyed one at each time (halfway: halfway down).
    let poses = bodies.poses(&[0.0, 0.5, 1.0]);
    assert!(poses[0].is_empty() && poses[1].is_empty());
    let z: Vec<f64> = poses[2].iter().map(|p| p.translation[2]).collect();
    assert_eq!(z, [-0.25, -0.375, -0.5]);
}
