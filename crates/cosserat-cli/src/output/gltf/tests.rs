//! The GLB read back by the `gltf` crate's reader: frame k's positions (base + target k − 1)
//! equal the run's frame k to f32, the animation's key times are the frame times, the decor's
//! body and ground are there.

use super::*;
use crate::output::render::{Body, ColorMap, Pose};

/// A 3 × 3-vertex sheet (8 triangles) in the xy-plane, and `frames` poses of it: frame k lifted
/// by z = 0.1 k x y and moved by 0.05 k along x.
fn sheet(frames: usize) -> (Vec<[u32; 3]>, Vec<Vec<[f64; 3]>>) {
    let mut tris = Vec::new();
    for j in 0..2u32 {
        for i in 0..2u32 {
            let a = j * 3 + i;
            tris.push([a, a + 1, a + 4]);
            tris.push([a, a + 4, a + 3]);
        }
    }
    let poses = (0..frames)
        .map(|k| {
            let k = k as f64;
            (0..9)
                .map(|v| {
                    let (x, y) = (f64::from(v % 3) * 0.5, f64::from(v / 3) * 0.5);
                    [x + 0.05 * k, y, 0.1 * k * x * y]
                })
                .collect()
        })
        .collect();
    (tris, poses)
}

/// An octahedron (8 outward faces) of radius `r` about its body origin, placed at `c`: the
/// test's sphere body.
fn octahedron(c: [f64; 3], r: f64) -> Body {
    let positions = vec![
        [r, 0.0, 0.0],
        [-r, 0.0, 0.0],
        [0.0, r, 0.0],
        [0.0, -r, 0.0],
        [0.0, 0.0, r],
        [0.0, 0.0, -r],
    ];
    let triangles = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    Body {
        name: "ball".into(),
        positions,
        triangles,
        color: [200, 60, 40],
        pose: Pose {
            translation: c,
            ..Pose::IDENTITY
        },
    }
}

/// The positions of every morph "frame" of the first primitive of `mesh`: base, then base +
/// each target's delta, in glTF axes.
fn frames_of(mesh: &::gltf::Mesh<'_>, blob: &[u8]) -> Vec<Vec<[f32; 3]>> {
    let prim = mesh.primitives().next().expect("a primitive");
    let reader = prim.reader(|_| Some(blob));
    let base: Vec<[f32; 3]> = reader.read_positions().expect("POSITION").collect();
    let mut out = vec![base.clone()];
    for (p, _, _) in reader.read_morph_targets() {
        let d: Vec<[f32; 3]> = p.expect("POSITION deltas").collect();
        out.push(
            base.iter()
                .zip(&d)
                .map(|(b, d)| [b[0] + d[0], b[1] + d[1], b[2] + d[2]])
                .collect(),
        );
    }
    out
}

#[test]
fn frames_read_back_equal_the_run_to_f32() {
    let (tris, poses) = sheet(4);
    let field: Vec<Vec<f64>> = (0..4)
        .map(|k| (0..9).map(|v| f64::from(v) * k as f64).collect())
        .collect();
    let frames: Vec<Frame<'_>> = poses
        .iter()
        .zip(&field)
        .enumerate()
        .map(|(k, (p, f))| Frame {
            time: 0.25 * k as f64,
            positions: p,
            field: Some(f),
        })
        .collect();
    let style = FieldStyle::new("f", ColorMap::Viridis).with_range(0.0, 24.0);
    let decor = Decor::default();
    let bytes = glb_bytes(&Animation {
        name: "sheet",
        faces: &tris,
        frames: &frames,
        style: Some(&style),
        decor: &decor,
        body_poses: &[],
    })
    .unwrap();
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(bytes.len() % 4, 0);
    let g = ::gltf::Gltf::from_slice(&bytes).expect("the gltf crate reads it");
    let blob = g.blob.as_deref().expect("BIN chunk");
    let mesh = g.meshes().next().unwrap();
    let got = frames_of(&mesh, blob);
    assert_eq!(got.len(), 4);
    for (k, pose) in poses.iter().enumerate() {
        for (v, p) in pose.iter().enumerate() {
            let want = to_gltf_axes(*p);
            for c in 0..3 {
                // base + delta in f32: within one rounding of the f32 sum.
                let tol = 2.0 * f32::EPSILON * want[c].abs().max(1.0);
                assert!(
                    (got[k][v][c] - want[c]).abs() <= tol,
                    "frame {k} vertex {v} axis {c}: {} vs {}",
                    got[k][v][c],
                    want[c]
                );
            }
        }
    }
    // Frame 0 is the base exactly, and y-up: the project's z is glTF's y.
    assert_eq!(got[0][8], [1.0, 0.0, -1.0]);
    assert_eq!(got[3][8][1], (0.1 * 3.0 * 1.0 * 1.0) as f32);
    // Normals: unit, +y (the project's +z) for the flat frame 0.
    let prim = mesh.primitives().next().unwrap();
    let reader = prim.reader(|_| Some(blob));
    for n in reader.read_normals().unwrap() {
        assert_eq!(n, [0.0, 1.0, 0.0]);
    }
    // COLOR_0: the last frame's field (0..24 over 0..24 = the whole map): vertex 0 is the
    // first viridis stop, vertex 8 the last, in linear RGB.
    let colors: Vec<[f32; 4]> = reader.read_colors(0).unwrap().into_rgba_f32().collect();
    assert_eq!(
        colors[0][..3],
        ColorMap::Viridis.color(0.0).map(srgb_to_linear)
    );
    assert_eq!(
        colors[8][..3],
        ColorMap::Viridis.color(1.0).map(srgb_to_linear)
    );
    // The animation: key times = frame times, weights one-hot at frame k (k ≥ 1).
    let anim = g.animations().next().expect("an animation");
    let ch = anim.channels().next().unwrap();
    assert_eq!(ch.target().node().index(), 0);
    let r = ch.reader(|_| Some(blob));
    let times: Vec<f32> = r.read_inputs().unwrap().collect();
    assert_eq!(times, vec![0.0, 0.25, 0.5, 0.75]);
    let ::gltf::animation::util::ReadOutputs::MorphTargetWeights(w) = r.read_outputs().unwrap()
    else {
        panic!("weights channel")
    };
    let w: Vec<f32> = w.into_f32().collect();
    assert_eq!(w, vec![0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.]);
}

#[test]
fn decor_body_and_ground_are_written() {
    let (tris, poses) = sheet(3);
    let frames: Vec<Frame<'_>> = poses
        .iter()
        .enumerate()
        .map(|(k, p)| Frame {
            time: 0.1 * k as f64,
            positions: p,
            field: None,
        })
        .collect();
    let ball = octahedron([0.5, 0.5, -0.3], 0.25);
    // The ball rises by 0.1 per frame and turns about z by 0.3 rad per frame.
    let moving: Vec<Pose> = (0..3)
        .map(|k| {
            let a = 0.15 * k as f64;
            Pose {
                rotation: [0.0, 0.0, a.sin(), a.cos()],
                translation: [0.5, 0.5, -0.3 + 0.1 * k as f64],
            }
        })
        .collect();
    let decor = Decor {
        ground: Some(-0.6),
        bodies: vec![ball.clone()],
    };
    let bytes = glb_bytes(&Animation {
        name: "sheet",
        faces: &tris,
        frames: &frames,
        style: None,
        decor: &decor,
        body_poses: std::slice::from_ref(&moving),
    })
    .unwrap();
    let g = ::gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = g.blob.as_deref().unwrap();
    let names: Vec<&str> = g.nodes().filter_map(|n| n.name()).collect();
    assert_eq!(names, ["sheet", "ball", "ground"]);
    let ball_node = g.nodes().nth(1).unwrap();
    let ball_mesh = ball_node.mesh().unwrap();
    // The mesh is the body frame's, once; the node is placed at frame 0's pose.
    let got = frames_of(&ball_mesh, blob);
    assert_eq!(got.len(), 1);
    for (v, p) in ball.positions.iter().enumerate() {
        assert_eq!(got[0][v], to_gltf_axes(*p), "vertex {v}");
    }
    let (t, r, _) = ball_node.transform().decomposed();
    assert_eq!(t, to_gltf_axes(moving[0].translation));
    assert_eq!(r, quaternion_to_gltf_axes(moving[0].rotation));
    // The ball's channels: translation and rotation at the frame times, each key the pose.
    let anim = g.animations().next().unwrap();
    let mut seen = 0;
    for ch in anim.channels().filter(|c| c.target().node().index() == 1) {
        let rd = ch.reader(|_| Some(blob));
        let times: Vec<f32> = rd.read_inputs().unwrap().collect();
        assert_eq!(times, [0.0, 0.1, 0.2].map(|t: f64| t as f32));
        match rd.read_outputs().unwrap() {
            ::gltf::animation::util::ReadOutputs::Translations(it) => {
                let keys: Vec<[f32; 3]> = it.collect();
                let want: Vec<[f32; 3]> =
                    moving.iter().map(|p| to_gltf_axes(p.translation)).collect();
                assert_eq!(keys, want);
                seen += 1;
            }
            ::gltf::animation::util::ReadOutputs::Rotations(it) => {
                let keys: Vec<[f32; 4]> = it.into_f32().collect();
                let want: Vec<[f32; 4]> = moving
                    .iter()
                    .map(|p| quaternion_to_gltf_axes(p.rotation))
                    .collect();
                assert_eq!(keys, want);
                // About the project's z = glTF's y: the quaternion's y part.
                assert!((keys[2][1] - (0.3f64).sin() as f32).abs() < 1e-7);
                seen += 1;
            }
            _ => panic!("a body channel other than translation or rotation"),
        }
    }
    assert_eq!(seen, 2);
    // Three channels (sheet weights, ball translation and rotation) on one input; the ground
    // is flat at glTF y = −0.6.
    assert_eq!(g.animations().next().unwrap().channels().count(), 3);
    let ground = g.nodes().nth(2).unwrap().mesh().unwrap();
    let gp = &frames_of(&ground, blob)[0];
    assert_eq!(gp.len(), 4);
    assert!(gp.iter().all(|p| p[1] == -0.6f32));
    // Colour: the ball's material is its sRGB colour in linear RGB.
    let m = ball_mesh.primitives().next().unwrap().material();
    let f = m.pbr_metallic_roughness().base_color_factor();
    assert_eq!(f[..3], [200u8, 60, 40].map(srgb_to_linear));
    assert!(m.double_sided());

    // A constant body is placed by its own pose, without a channel.
    let bytes = glb_bytes(&Animation {
        name: "sheet",
        faces: &tris,
        frames: &frames,
        style: None,
        decor: &decor,
        body_poses: &[],
    })
    .unwrap();
    let g = ::gltf::Gltf::from_slice(&bytes).unwrap();
    let ball_node = g.nodes().nth(1).unwrap();
    assert_eq!(ball_node.transform().decomposed().0, [0.5, -0.3, -0.5]);
    assert_eq!(g.animations().next().unwrap().channels().count(), 1);
}

#[test]
fn bad_input_is_a_typed_error() {
    let (tris, mut poses) = sheet(2);
    poses[1][4][2] = f64::NAN;
    let frames: Vec<Frame<'_>> = poses
        .iter()
        .enumerate()
        .map(|(k, p)| Frame {
            time: k as f64,
            positions: p,
            field: None,
        })
        .collect();
    let decor = Decor::default();
    let anim = |frames: &[Frame<'_>]| {
        glb_bytes(&Animation {
            name: "s",
            faces: &tris,
            frames,
            style: None,
            decor: &decor,
            body_poses: &[],
        })
    };
    let e = anim(&frames).unwrap_err();
    assert!(matches!(e, GltfError::NonFinite { vertex: 4, .. }), "{e}");
    assert!(e.to_string().contains("frame 1"), "{e}");
    let same_time = [
        frames[0],
        Frame {
            time: 0.0,
            ..frames[0]
        },
    ];
    assert!(matches!(
        anim(&same_time).unwrap_err(),
        GltfError::TimeOrder { frame: 1, .. }
    ));
    assert!(matches!(anim(&[]).unwrap_err(), GltfError::NoFrames));
}

/// Every frame of the first mesh of a GLB, read by the `gltf` crate and turned back to the
/// project's +z-up axes ((x, y, z)_glTF → (x, −z, y)), with its triangles.
pub(crate) fn read_back(bytes: &[u8]) -> (Vec<Vec<[f64; 3]>>, Vec<[u32; 3]>) {
    let g = ::gltf::Gltf::from_slice(bytes).expect("a GLB");
    let blob = g.blob.as_deref().expect("BIN chunk");
    let mesh = g.meshes().next().expect("a mesh");
    let frames = frames_of(&mesh, blob)
        .into_iter()
        .map(|f| {
            f.iter()
                .map(|p| [f64::from(p[0]), -f64::from(p[2]), f64::from(p[1])])
                .collect()
        })
        .collect();
    let prim = mesh.primitives().next().unwrap();
    let idx: Vec<u32> = prim
        .reader(|_| Some(blob))
        .read_indices()
        .unwrap()
        .into_u32()
        .collect();
    (frames, idx.chunks(3).map(|t| [t[0], t[1], t[2]]).collect())
}

#[test]
fn a_frame_read_back_renders_like_the_original() {
    use crate::output::render::{render_mesh_with_stats, Camera, RenderOptions};
    // A 13 × 13 sheet with a bump that grows over 3 frames.
    let n = 12u32;
    let mut tris = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let a = j * (n + 1) + i;
            tris.push([a, a + 1, a + n + 2]);
            tris.push([a, a + n + 2, a + n + 1]);
        }
    }
    let poses: Vec<Vec<[f64; 3]>> = (0..3)
        .map(|k| {
            (0..(n + 1) * (n + 1))
                .map(|v| {
                    let (x, y) = (
                        f64::from(v % (n + 1)) / f64::from(n),
                        f64::from(v / (n + 1)) / f64::from(n),
                    );
                    let r2 = (x - 0.5).powi(2) + (y - 0.5).powi(2);
                    [x, y, 0.2 * k as f64 * (-r2 / 0.04).exp()]
                })
                .collect()
        })
        .collect();
    let frames: Vec<Frame<'_>> = poses
        .iter()
        .enumerate()
        .map(|(k, p)| Frame {
            time: 0.5 * k as f64,
            positions: p,
            field: None,
        })
        .collect();
    let decor = Decor::default();
    let bytes = glb_bytes(&Animation {
        name: "bump",
        faces: &tris,
        frames: &frames,
        style: None,
        decor: &decor,
        body_poses: &[],
    })
    .unwrap();
    let (back, back_tris) = read_back(&bytes);
    assert_eq!(back_tris, tris);
    let cam = Camera::fit_default(&poses[2]);
    let opts = RenderOptions::sized(240, 180);
    let (a, sa) = render_mesh_with_stats(&poses[2], &tris, None, &cam, &opts);
    let (b, sb) = render_mesh_with_stats(&back[2], &back_tris, None, &cam, &opts);
    assert_eq!(sa.faces_drawn, sb.faces_drawn);
    // f32 rounding may move an edge pixel or shift a shade by one level, no more.
    let differ = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 1))
        .count();
    assert!(differ * 1000 <= a.len() / 3, "{differ} pixels differ");
}
