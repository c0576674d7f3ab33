//! Integration tests: mesh topology validation, one-rings, boundary loops, generators, quality.

use std::collections::BTreeSet;

use cosserat::mesh::build::{
    cylinder, disk, icosphere, irregular_square, paper_grid, torus, GeneratedMesh,
};
use cosserat::mesh::quality::{face_areas, face_min_angles, quality, valence_histogram};
use cosserat::mesh::{check_positions, Mesh, MeshTopology};
use cosserat::{FaceId, MeshError, Point3, Vec2, Vec3, VertexId};

fn v(i: u32) -> VertexId {
    VertexId(i)
}
fn vs(ids: &[u32]) -> Vec<VertexId> {
    ids.iter().map(|&i| VertexId(i)).collect()
}
fn fs(ids: &[u32]) -> Vec<FaceId> {
    ids.iter().map(|&i| FaceId(i)).collect()
}
fn unit_square() -> (Vec2, Vec2) {
    (Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0))
}

/// The error of `from_faces`, which must fail.
fn topo_err(n: usize, faces: &[[u32; 3]]) -> MeshError {
    MeshTopology::from_faces(n, faces).expect_err("mesh must be rejected")
}

/// `from_faces(n, faces)` fails with exactly `want`, and its message names every one of `parts`.
fn assert_rejected(n: usize, faces: &[[u32; 3]], want: MeshError, parts: &[&str]) {
    let e = topo_err(n, faces);
    assert_eq!(e, want);
    assert_names(&e, parts);
}

fn assert_names(err: &MeshError, parts: &[&str]) {
    let msg = err.to_string();
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} should contain {p:?}");
    }
}

/// Square (0,0) (1,0) (1,1) (0,1) as two triangles.
const SQUARE: [[u32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

/// Hexagonal fan around vertex 0, faces deliberately out of angular order.
const HEX: [[u32; 3]; 6] = [
    [0, 3, 4],
    [0, 1, 2],
    [0, 2, 3],
    [0, 4, 5],
    [0, 5, 6],
    [0, 6, 1],
];

// ----- rejection classes -------------------------------------------------------------------

#[test]
fn rejects_empty_mesh() {
    assert_eq!(
        topo_err(0, &[]),
        MeshError::Empty {
            n_vertices: 0,
            n_faces: 0
        }
    );
    assert_rejected(
        3,
        &[],
        MeshError::Empty {
            n_vertices: 3,
            n_faces: 0,
        },
        &["3 vertices", "0 faces"],
    );
}

#[test]
fn rejects_out_of_range_index() {
    assert_rejected(
        4,
        &[[0, 1, 2], [2, 1, 5]],
        MeshError::IndexOutOfRange {
            face: FaceId(1),
            index: 5,
            n_vertices: 4,
        },
        &["face 1", "vertex index 5", "4 vertices"],
    );
}

#[test]
fn rejects_repeated_index() {
    assert_rejected(
        4,
        &[[0, 1, 2], [3, 3, 1]],
        MeshError::RepeatedIndex {
            face: FaceId(1),
            corners: [v(3), v(3), v(1)],
        },
        &["face 1"],
    );
}

#[test]
fn rejects_duplicate_face_in_any_order() {
    // Face 2 is face 0 with reversed winding: same vertex set.
    assert_rejected(
        4,
        &[[0, 1, 2], [0, 2, 3], [2, 1, 0]],
        MeshError::DuplicateFace {
            face: FaceId(2),
            first: FaceId(0),
            corners: [v(2), v(1), v(0)],
        },
        &["face 2", "face 0"],
    );
}

#[test]
fn rejects_non_manifold_edge() {
    assert_rejected(
        5,
        &[[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        MeshError::NonManifoldEdge {
            edge: [v(0), v(1)],
            faces: fs(&[0, 1, 2]),
        },
        &["edge [v0, v1]", "3 faces"],
    );
}

#[test]
fn rejects_inconsistent_orientation() {
    assert_rejected(
        4,
        &[[0, 1, 2], [0, 1, 3]],
        MeshError::InconsistentOrientation {
            edge: [v(0), v(1)],
            first: FaceId(0),
            second: FaceId(1),
        },
        &["face 0", "face 1", "[v0, v1]"],
    );
}

#[test]
fn rejects_bow_tie_vertex() {
    assert_rejected(
        5,
        &[[0, 1, 2], [0, 3, 4]],
        MeshError::NonManifoldVertex {
            vertex: v(0),
            fans: 2,
        },
        &["vertex 0", "2 separate fans"],
    );
}

#[test]
fn rejects_vertex_with_closed_and_open_fan() {
    // A closed hexagonal fan around 0 plus a dangling triangle at 0.
    let mut faces = HEX.to_vec();
    faces.push([0, 7, 8]);
    let e = topo_err(9, &faces);
    assert_eq!(
        e,
        MeshError::NonManifoldVertex {
            vertex: v(0),
            fans: 2
        }
    );
}

#[test]
fn rejects_vertex_on_two_boundary_loops() {
    // A connected 2×2 union-jack grid with two non-adjacent faces around the centre removed:
    // the centre then lies on two boundary loops (two fans).
    let g = paper_grid(2, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let topo = MeshTopology::from_faces(9, &g.faces).unwrap();
    let fan = topo.vertex_faces(v(4)).to_vec();
    assert_eq!(fan.len(), 8);
    let keep: Vec<[u32; 3]> = g
        .faces
        .iter()
        .enumerate()
        .filter(|&(f, _)| f as u32 != fan[0].0 && f as u32 != fan[4].0)
        .map(|(_, &t)| t)
        .collect();
    assert_rejected(
        9,
        &keep,
        MeshError::NonManifoldVertex {
            vertex: v(4),
            fans: 2,
        },
        &["vertex 4"],
    );
}

#[test]
fn rejects_unreferenced_vertex() {
    assert_rejected(
        5,
        &SQUARE,
        MeshError::UnreferencedVertex { vertex: v(4) },
        &["vertex 4"],
    );
}

fn square_positions() -> Vec<Point3> {
    vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(1.0, 1.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
    ]
}

#[test]
fn rejects_position_count() {
    let topo = MeshTopology::from_faces(4, &SQUARE).unwrap();
    let e = check_positions(&topo, &square_positions()[..3]).unwrap_err();
    assert_eq!(
        e,
        MeshError::PositionCount {
            positions: 3,
            vertices: 4
        }
    );
    assert_names(&e, &["3 positions", "4 vertices"]);
}

#[test]
fn rejects_non_finite_coordinate() {
    let mut p = square_positions();
    p[2].y = f64::NAN;
    p[3].z = f64::INFINITY;
    let e = Mesh::try_new(p, &SQUARE).unwrap_err();
    match e {
        MeshError::NonFiniteCoordinate {
            vertex,
            axis,
            value,
        } => {
            assert_eq!((vertex, axis), (v(2), 1));
            assert!(value.is_nan());
        }
        other => panic!("unexpected {other:?}"),
    }
    assert_names(&e, &["vertex 2", "axis 1"]);
    // "1e400" overflows to infinity when parsed.
    let mut p = square_positions();
    p[3].x = "1e400".parse().unwrap();
    let e = Mesh::try_new(p, &SQUARE).unwrap_err();
    assert_eq!(
        e,
        MeshError::NonFiniteCoordinate {
            vertex: v(3),
            axis: 0,
            value: f64::INFINITY
        }
    );
}

#[test]
fn rejects_degenerate_triangles() {
    // Vertex 3 on the diagonal 0–2: face 1 is collinear.
    let mut p = square_positions();
    p[3] = Point3::new(0.5, 0.5, 0.0);
    let e = Mesh::try_new(p, &SQUARE).unwrap_err();
    match &e {
        MeshError::DegenerateTriangle {
            face,
            area,
            longest_edge,
            ..
        } => {
            assert_eq!(*face, FaceId(1));
            assert!(area.abs() < 1e-15);
            assert!((longest_edge - 2f64.sqrt()).abs() < 1e-15);
        }
        other => panic!("unexpected {other:?}"),
    }
    assert_names(&e, &["face 1", "degenerate"]);

    // A zero-length edge: vertex 3 on top of vertex 2.
    let mut p = square_positions();
    p[3] = p[2];
    let e = Mesh::try_new(p, &SQUARE).unwrap_err();
    assert!(matches!(
        e,
        MeshError::DegenerateTriangle {
            face: FaceId(1),
            ..
        }
    ));

    // All three corners coincide (no longest edge to compare with).
    let p = vec![Point3::new(1.0, 2.0, 3.0); 3];
    let e = Mesh::try_new(p, &[[0, 1, 2]]).unwrap_err();
    assert_eq!(
        e,
        MeshError::DegenerateTriangle {
            face: FaceId(0),
            area: 0.0,
            longest_edge: 0.0,
            ratio: 0.0
        }
    );

    // A thin but acceptable sliver (2A / l² = 1e-9) passes.
    let p = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.5, 1e-9, 0.0),
    ];
    assert!(Mesh::try_new(p, &[[0, 1, 2]]).is_ok());
}

#[test]
fn first_violation_in_face_order() {
    // Two duplicate pairs: (2 duplicates 0) is met before (3 duplicates 1).
    let faces = [[0, 1, 2], [1, 3, 2], [0, 1, 2], [2, 3, 1]];
    assert_eq!(
        topo_err(4, &faces),
        MeshError::DuplicateFace {
            face: FaceId(2),
            first: FaceId(0),
            corners: [v(0), v(1), v(2)]
        }
    );
}

// ----- one-rings, fans, boundary, components -----------------------------------------------

#[test]
fn square_one_rings_and_fans() {
    let t = MeshTopology::from_faces(4, &SQUARE).unwrap();
    assert_eq!((t.n_vertices(), t.n_faces(), t.n_edges()), (4, 2, 5));
    assert_eq!(t.one_ring(v(0)), vs(&[1, 2, 3]).as_slice());
    assert_eq!(t.vertex_faces(v(0)), fs(&[0, 1]).as_slice());
    assert_eq!(t.one_ring(v(1)), vs(&[2, 0]).as_slice());
    assert_eq!(t.vertex_faces(v(1)), fs(&[0]).as_slice());
    assert_eq!(t.one_ring(v(2)), vs(&[3, 0, 1]).as_slice());
    assert_eq!(t.vertex_faces(v(2)), fs(&[1, 0]).as_slice());
    assert_eq!(t.one_ring(v(3)), vs(&[0, 2]).as_slice());
    assert_eq!(t.valence(v(2)), 3);
    assert!((0..4).all(|i| t.is_boundary(v(i))));
    assert_eq!(t.boundary_loops(), &[vs(&[0, 1, 2, 3])]);
    assert_eq!(t.euler_characteristic(), 1);
}

#[test]
fn hexagon_one_rings_fans_and_rings() {
    let t = MeshTopology::from_faces(7, &HEX).unwrap();
    // Interior vertex: starts in its lowest face (face 0 = (0, 3, 4)), counter-clockwise.
    assert_eq!(t.one_ring(v(0)), vs(&[3, 4, 5, 6, 1, 2]).as_slice());
    assert_eq!(t.vertex_faces(v(0)), fs(&[0, 3, 4, 5, 1, 2]).as_slice());
    assert!(!t.is_boundary(v(0)));
    // Boundary vertices: from the neighbour across the leaving boundary edge to the one across
    // the entering boundary edge.
    assert_eq!(t.one_ring(v(1)), vs(&[2, 0, 6]).as_slice());
    assert_eq!(t.vertex_faces(v(1)), fs(&[1, 5]).as_slice());
    assert_eq!(t.one_ring(v(2)), vs(&[3, 0, 1]).as_slice());
    assert_eq!(t.one_ring(v(6)), vs(&[1, 0, 5]).as_slice());
    assert_eq!(t.boundary_loops(), &[vs(&[1, 2, 3, 4, 5, 6])]);
    assert_eq!(t.n_edges(), 12);
    assert_eq!(t.euler_characteristic(), 1);
    assert_eq!(t.k_ring(v(1), 0), vec![]);
    assert_eq!(t.k_ring(v(1), 1), vs(&[2, 0, 6]));
    assert_eq!(t.k_ring(v(1), 2), vs(&[2, 0, 6, 3, 4, 5]));
    assert_eq!(t.k_ring(v(1), 5), vs(&[2, 0, 6, 3, 4, 5]));
    assert_eq!(t.boundary_distance(), vec![1, 0, 0, 0, 0, 0, 0]);
}

/// Every fan entry k is a face with corners (v, ring[k], ring[k+1]) in cyclic order, and every
/// face around v appears exactly once.
fn assert_fans_consistent(t: &MeshTopology) {
    for i in 0..t.n_vertices() as u32 {
        let (ring, fan) = (t.one_ring(v(i)), t.vertex_faces(v(i)));
        let expect_len = fan.len() + usize::from(t.is_boundary(v(i)));
        assert_eq!(ring.len(), expect_len, "vertex {i}");
        for (k, f) in fan.iter().enumerate() {
            let face = t.faces()[f.idx()];
            let want = [v(i), ring[k], ring[(k + 1) % ring.len()]];
            let rotations = [
                face,
                [face[1], face[2], face[0]],
                [face[2], face[0], face[1]],
            ];
            assert!(
                rotations.contains(&want),
                "vertex {i} fan {k}: {face:?} vs {want:?}"
            );
        }
        let distinct: BTreeSet<_> = fan.iter().collect();
        assert_eq!(distinct.len(), fan.len());
    }
    let total: usize = (0..t.n_vertices() as u32)
        .map(|i| t.vertex_faces(v(i)).len())
        .sum();
    assert_eq!(total, 3 * t.n_faces());
}

#[test]
fn fans_consistent_on_generated_meshes() {
    let (lo, hi) = unit_square();
    for g in [
        paper_grid(5, lo, hi),
        irregular_square(10, lo, hi, 7),
        disk(4, 1.0),
        icosphere(2, 1.0),
        cylinder(8, 3, 1.0, 2.0),
        torus(8, 5, 2.0, 0.5),
    ] {
        let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        assert_fans_consistent(&t);
    }
}

#[test]
fn grid_boundary_loops() {
    let (lo, hi) = unit_square();
    for n in [1, 4, 7] {
        let g = paper_grid(n, lo, hi);
        let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        let loops = t.boundary_loops();
        assert_eq!(loops.len(), 1);
        let l = &loops[0];
        assert_eq!(l.len(), 4 * n);
        // Starts at the corner (0, 0) and runs along the bottom edge, then up the right edge.
        let stride = (n + 1) as u32;
        assert_eq!(&l[..=n], vs(&(0..=n as u32).collect::<Vec<_>>()).as_slice());
        assert_eq!(l[n + 1], v(n as u32 + stride));
        // Surface on the left: the loop is counter-clockwise, signed area = +1.
        let signed: f64 = (0..l.len())
            .map(|k| {
                let (p, q) = (
                    g.positions[l[k].idx()],
                    g.positions[l[(k + 1) % l.len()].idx()],
                );
                0.5 * (p.x * q.y - q.x * p.y)
            })
            .sum();
        assert!((signed - 1.0).abs() < 1e-12, "n = {n}: {signed}");
        let n_boundary = (0..t.n_vertices() as u32)
            .filter(|&i| t.is_boundary(v(i)))
            .count();
        assert_eq!(n_boundary, 4 * n);
    }
}

#[test]
fn cylinder_boundary_loops() {
    let g = cylinder(6, 2, 1.0, 1.0);
    let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
    assert_eq!(
        t.boundary_loops(),
        &[vs(&[0, 1, 2, 3, 4, 5]), vs(&[12, 17, 16, 15, 14, 13])]
    );
}

#[test]
fn euler_characteristics() {
    let (lo, hi) = unit_square();
    let chi = |g: &GeneratedMesh| {
        MeshTopology::from_faces(g.positions.len(), &g.faces)
            .unwrap()
            .euler_characteristic()
    };
    assert_eq!(chi(&paper_grid(6, lo, hi)), 1);
    assert_eq!(chi(&irregular_square(12, lo, hi, 3)), 1);
    assert_eq!(chi(&disk(5, 1.0)), 1);
    assert_eq!(chi(&icosphere(0, 1.0)), 2);
    assert_eq!(chi(&icosphere(3, 1.0)), 2);
    assert_eq!(chi(&torus(12, 6, 2.0, 0.5)), 0);
    assert_eq!(chi(&cylinder(10, 4, 1.0, 3.0)), 0);
}

#[test]
fn components_of_disjoint_triangles() {
    // Listed second-first: components are still numbered by lowest vertex id.
    let t = MeshTopology::from_faces(6, &[[3, 4, 5], [0, 1, 2]]).unwrap();
    assert_eq!(t.n_components(), 2);
    assert_eq!(t.vertex_components(), &[0, 0, 0, 1, 1, 1]);
    assert_eq!(t.boundary_loops(), &[vs(&[0, 1, 2]), vs(&[3, 4, 5])]);
    assert_eq!(t.euler_characteristic(), 2);
    let closed = icosphere(1, 1.0);
    let t = MeshTopology::from_faces(closed.positions.len(), &closed.faces).unwrap();
    assert_eq!(t.n_components(), 1);
    assert!(t.boundary_loops().is_empty());
    assert!(t.boundary_distance().iter().all(|&d| d == u32::MAX));
}

#[test]
fn grid_boundary_distance_and_k_ring() {
    let n = 6;
    let g = paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
    let d = t.boundary_distance();
    for j in 0..=n {
        for i in 0..=n {
            let want = i.min(j).min(n - i).min(n - j) as u32;
            assert_eq!(d[j * (n + 1) + i], want, "vertex ({i}, {j})");
        }
    }
    // Vertex (2, 2) (valence 8): its 2-ring is the 5×5 block around it minus itself.
    let c = v(2 * 7 + 2);
    let two = t.k_ring(c, 2);
    assert_eq!(two.len(), 24);
    assert_eq!(&two[..8], t.one_ring(c));
    // Vertex (3, 2) (valence 4, all four neighbours of valence 8): the 5×3 block x 1..=5,
    // y 1..=3, plus x 2..=4 on rows 0 and 4, minus itself.
    let two = t.k_ring(v(2 * 7 + 3), 2);
    assert_eq!(two.len(), 15 + 3 + 3 - 1);
    assert_eq!(&two[..4], t.one_ring(v(2 * 7 + 3)));
}

// ----- valences -----------------------------------------------------------------------------

#[test]
fn paper_grid_valences() {
    let (lo, hi) = unit_square();
    for n in [2, 5, 8] {
        let g = paper_grid(n, lo, hi);
        let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        let h = valence_histogram(&t);
        let keys: Vec<usize> = h.interior.keys().copied().collect();
        if n == 2 {
            assert_eq!(keys, vec![8]);
        } else {
            assert_eq!(keys, vec![4, 8], "n = {n}");
        }
        let n_interior: usize = h.interior.values().sum();
        assert_eq!(n_interior, (n - 1) * (n - 1));
        // (i + j) even interior vertices have valence 8.
        let even = (1..n)
            .flat_map(|j| (1..n).map(move |i| (i, j)))
            .filter(|(i, j)| (i + j) % 2 == 0)
            .count();
        assert_eq!(h.interior[&8], even);
        assert_eq!(h.boundary.values().sum::<usize>(), 4 * n);
    }
}

#[test]
fn irregular_square_valences_span_3_to_9() {
    let (lo, hi) = unit_square();
    for n in [10, 20, 40] {
        for seed in [1, 2, 12345] {
            let g = irregular_square(n, lo, hi, seed);
            let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
            let h = valence_histogram(&t);
            assert_eq!(h.range(), Some((3, 9)), "n = {n} seed {seed}: {h:?}");
            // Both extremes occur in the interior too.
            assert_eq!(
                h.interior.keys().next(),
                Some(&3),
                "n = {n} seed {seed}: {h:?}"
            );
            assert_eq!(
                h.interior.keys().last(),
                Some(&9),
                "n = {n} seed {seed}: {h:?}"
            );
            let q = quality(&t, &g.positions);
            assert!(
                q.min_angle_deg >= 20.0,
                "n = {n} seed {seed}: min angle {}",
                q.min_angle_deg
            );
        }
    }
}

#[test]
fn irregular_square_valences_over_many_seeds() {
    // The smallest sizes are the hardest to place both kinds of edited sites on.
    let (lo, hi) = unit_square();
    for n in 10..=13 {
        for seed in 100..125 {
            let g = irregular_square(n, lo, hi, seed);
            let mesh = Mesh::try_new(g.positions, &g.faces).unwrap();
            let h = valence_histogram(&mesh.topology);
            assert_eq!(h.range(), Some((3, 9)), "n = {n} seed {seed}: {h:?}");
            assert_eq!(h.interior.keys().next(), Some(&3), "n = {n} seed {seed}");
            assert_eq!(h.interior.keys().last(), Some(&9), "n = {n} seed {seed}");
            let q = quality(&mesh.topology, &mesh.positions);
            assert!(
                q.min_angle_deg >= 20.0,
                "n = {n} seed {seed}: {}",
                q.min_angle_deg
            );
        }
    }
}

#[test]
fn irregular_square_is_deterministic_and_seeded() {
    let (lo, hi) = (Vec2::new(-1.0, 0.0), Vec2::new(1.0, 2.0));
    let a = irregular_square(12, lo, hi, 42);
    let b = irregular_square(12, lo, hi, 42);
    let c = irregular_square(12, lo, hi, 43);
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.faces, b.faces);
    assert_ne!(a.positions, c.positions);
    assert_ne!(a.faces, c.faces);
}

#[test]
fn irregular_square_boundary_is_evenly_spaced() {
    let n = 10;
    let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(2.0, 1.0));
    let g = irregular_square(n, lo, hi, 9);
    let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
    let l = &t.boundary_loops()[0];
    assert_eq!(t.boundary_loops().len(), 1);
    assert_eq!(l.len(), 4 * n);
    for k in 0..l.len() {
        let (p, q) = (
            g.positions[l[k].idx()],
            g.positions[l[(k + 1) % l.len()].idx()],
        );
        let len = (q - p).norm();
        let side = if (p.y - q.y).abs() < 1e-12 { 0.2 } else { 0.1 };
        assert!((len - side).abs() < 1e-12, "edge {k}: {len}");
    }
    // Corners included.
    for c in [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]] {
        assert!(g.positions.iter().any(|p| p.x == c[0] && p.y == c[1]));
    }
    // Most interior vertices keep their jitter (within ±0.25 h per axis of the grid point);
    // those moved for quality stay within about one spacing of it.
    let (hx, hy) = (0.2, 0.1);
    let mut kept = 0;
    for j in 1..n {
        for i in 1..n {
            let p = g.positions[j * (n + 1) + i];
            let d = ((p.x - i as f64 * hx) / hx)
                .abs()
                .max(((p.y - j as f64 * hy) / hy).abs());
            assert!(d < 1.5, "vertex ({i}, {j}) moved {d} h");
            kept += usize::from(d <= 0.25);
        }
    }
    assert!(
        kept * 10 >= 6 * (n - 1) * (n - 1),
        "{kept} of {}",
        (n - 1) * (n - 1)
    );
    // All inside the rectangle, in the plane.
    assert!(g
        .positions
        .iter()
        .all(|p| (0.0..=2.0).contains(&p.x) && (0.0..=1.0).contains(&p.y) && p.z == 0.0));
    let m = g.material.as_ref().unwrap();
    assert!(m
        .iter()
        .zip(&g.positions)
        .all(|(u, p)| u.x == p.x && u.y == p.y));
}

// ----- generators: validity and orientation -------------------------------------------------

fn face_normal(g: &GeneratedMesh, f: [u32; 3]) -> (Vec3, Vec3) {
    let [a, b, c] = f.map(|i| g.positions[i as usize]);
    let n = (b - a).cross(&(c - a));
    let centroid = (a.coords + b.coords + c.coords) / 3.0;
    (n, centroid)
}

#[test]
fn flat_generators_are_valid_and_ccw() {
    let (lo, hi) = (Vec2::new(-0.5, 1.0), Vec2::new(1.5, 2.0));
    for g in [
        paper_grid(1, lo, hi),
        paper_grid(9, lo, hi),
        irregular_square(2, lo, hi, 0),
        irregular_square(5, lo, hi, 0),
        irregular_square(16, lo, hi, 99),
        disk(1, 1.0),
        disk(6, 2.5),
    ] {
        let mesh = Mesh::try_new(g.positions.clone(), &g.faces).unwrap();
        assert_eq!(mesh.topology.n_components(), 1);
        assert_eq!(mesh.topology.boundary_loops().len(), 1);
        for &f in &g.faces {
            let (n, _) = face_normal(&g, f);
            assert!(n.z > 0.0 && n.x == 0.0 && n.y == 0.0, "{f:?}: {n:?}");
        }
        assert_eq!(g.material.as_ref().map(Vec::len), Some(g.positions.len()));
    }
}

#[test]
fn closed_and_curved_generators_are_valid_and_outward() {
    for (g, closed) in [
        (icosphere(0, 1.0), true),
        (icosphere(2, 3.0), true),
        (torus(16, 8, 2.0, 0.5), true),
        (torus(3, 3, 1.0, 0.4), true),
        (cylinder(3, 1, 1.0, 1.0), false),
        (cylinder(12, 5, 0.5, 2.0), false),
    ] {
        let mesh = Mesh::try_new(g.positions.clone(), &g.faces).unwrap();
        assert_eq!(mesh.topology.n_components(), 1);
        assert_eq!(mesh.topology.boundary_loops().is_empty(), closed);
        assert!(g.material.is_none());
        // Flux of the position field through the surface: 3 × enclosed volume > 0.
        let flux: f64 = g
            .faces
            .iter()
            .map(|&f| {
                let (n, c) = face_normal(&g, f);
                n.dot(&c)
            })
            .sum();
        assert!(flux > 0.0);
    }
}

#[test]
fn each_face_points_outward() {
    let s = icosphere(2, 2.0);
    assert!(s.faces.iter().all(|&f| {
        let (n, c) = face_normal(&s, f);
        n.dot(&c) > 0.0
    }));
    for p in &s.positions {
        assert!((p.coords.norm() - 2.0).abs() < 1e-12);
    }
    let cy = cylinder(10, 3, 1.0, 2.0);
    assert!(cy.faces.iter().all(|&f| {
        let (n, c) = face_normal(&cy, f);
        n.dot(&Vec3::new(c.x, c.y, 0.0)) > 0.0
    }));
    // Torus: away from the tube's core circle (radius 2 in the plane z = 0).
    let (major, t) = (2.0, torus(12, 8, 2.0, 0.5));
    assert!(t.faces.iter().all(|&f| {
        let (n, c) = face_normal(&t, f);
        let rho = (c.x * c.x + c.y * c.y).sqrt();
        let core = Vec3::new(major * c.x / rho, major * c.y / rho, 0.0);
        n.dot(&(c - core)) > 0.0
    }));
}

#[test]
fn generator_counts_and_valences() {
    for s in 0..4usize {
        let g = icosphere(s, 1.0);
        assert_eq!(g.positions.len(), 10 * 4usize.pow(s as u32) + 2);
        assert_eq!(g.faces.len(), 20 * 4usize.pow(s as u32));
        let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        let h = valence_histogram(&t);
        let mut want = std::collections::BTreeMap::from([(5, 12)]);
        if s > 0 {
            want.insert(6, g.positions.len() - 12);
        }
        assert_eq!(h.interior, want);
    }
    let d = disk(4, 1.0);
    assert_eq!((d.positions.len(), d.faces.len()), (1 + 3 * 4 * 5, 6 * 16));
    let t = MeshTopology::from_faces(d.positions.len(), &d.faces).unwrap();
    assert_eq!(t.valence(v(0)), 6);
    let h = valence_histogram(&t);
    assert_eq!(h.interior, std::collections::BTreeMap::from([(6, 37)]));
    // The 6 boundary vertices on the sector seams have 2 faces, the other 18 have 3.
    assert_eq!(
        h.boundary,
        std::collections::BTreeMap::from([(3, 6), (4, 18)])
    );
    assert!((quality(&t, &d.positions).min_angle_deg - 30.0).abs() < 1e-9);
    assert_eq!(t.boundary_loops()[0].len(), 24);
    for p in &d.positions[d.positions.len() - 24..] {
        assert!((p.coords.norm() - 1.0).abs() < 1e-12);
    }
    let c = cylinder(7, 3, 1.0, 1.0);
    assert_eq!((c.positions.len(), c.faces.len()), (28, 42));
    let tor = torus(7, 4, 2.0, 0.5);
    assert_eq!((tor.positions.len(), tor.faces.len()), (28, 56));
    let t = MeshTopology::from_faces(28, &tor.faces).unwrap();
    assert!((0..28).all(|i| t.valence(v(i)) == 6));
}

// ----- quality ------------------------------------------------------------------------------

#[test]
fn paper_grid_quality() {
    let (lo, hi) = unit_square();
    let g = paper_grid(4, lo, hi);
    let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
    let q = quality(&t, &g.positions);
    assert!(
        (q.min_angle_deg - 45.0).abs() < 1e-12,
        "{}",
        q.min_angle_deg
    );
    assert!((q.max_angle_deg - 90.0).abs() < 1e-12);
    assert_eq!(q.worst_face, FaceId(0));
    // Right isosceles triangle: l_max·perimeter/(4√3 A) = (√2 + 1)/√3.
    let aspect = (2f64.sqrt() + 1.0) / 3f64.sqrt();
    assert!((q.max_aspect - aspect).abs() < 1e-12);
    assert!((q.min_area - 1.0 / 32.0).abs() < 1e-15 && (q.max_area - 1.0 / 32.0).abs() < 1e-15);
    assert!((q.min_edge - 0.25).abs() < 1e-15);
    assert!((q.max_edge - 0.25 * 2f64.sqrt()).abs() < 1e-15);
    // 40 axis edges of 1/4 and 16 diagonals of √2/4.
    assert_eq!(t.n_edges(), 56);
    let mean = (40.0 * 0.25 + 16.0 * 0.25 * 2f64.sqrt()) / 56.0;
    assert!((q.mean_edge - mean).abs() < 1e-14);
    let areas = face_areas(&g.positions, &t);
    assert_eq!(areas.len(), 32);
    assert!((areas.iter().sum::<f64>() - 1.0).abs() < 1e-14);
    let angles = face_min_angles(&g.positions, &t);
    assert!(angles
        .iter()
        .all(|a| (a - std::f64::consts::FRAC_PI_4).abs() < 1e-14));
}

#[test]
fn quality_finds_the_worst_face() {
    // Face 1 is a thin triangle with a 1/100 height: smallest angle atan(0.02).
    let p = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.5, 0.8, 0.0),
        Point3::new(0.5, -0.01, 0.0),
    ];
    let faces = [[0, 1, 2], [0, 3, 1]];
    let mesh = Mesh::try_new(p, &faces).unwrap();
    let q = quality(&mesh.topology, &mesh.positions);
    assert_eq!(q.worst_face, FaceId(1));
    assert_eq!(q.worst_aspect_face, FaceId(1));
    assert!((q.min_angle_deg - 0.02f64.atan().to_degrees()).abs() < 1e-10);
}

#[test]
fn report_irregular_square_quality() {
    // Not a benchmark: prints the measured figures (run with --nocapture) and pins loose bounds.
    let (lo, hi) = unit_square();
    for n in [10, 20, 40] {
        let g = irregular_square(n, lo, hi, 1);
        let t = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        let q = quality(&t, &g.positions);
        let h = valence_histogram(&t);
        println!(
            "irregular_square n={n}: min angle {:.2} deg, max aspect {:.3}, interior {:?}, boundary {:?}",
            q.min_angle_deg, q.max_aspect, h.interior, h.boundary
        );
        assert!(q.max_aspect < 4.0);
    }
}

#[test]
#[ignore = "10^6 vertices: run with --ignored to check construction at scale"]
fn million_vertex_grid_builds() {
    let n = 999; // 1000 × 1000 = 10^6 vertices, about 2·10^6 faces
    let g = paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let mesh = Mesh::try_new(g.positions, &g.faces).unwrap();
    let t = &mesh.topology;
    assert_eq!(t.n_vertices(), 1_000_000);
    assert_eq!(t.euler_characteristic(), 1);
    assert_eq!(t.boundary_loops()[0].len(), 4 * n);
    assert_eq!(t.boundary_distance()[500 * 1000 + 500], 499);
}
