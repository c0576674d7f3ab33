//! End-to-end tests of `cosserat inspect` through the built binary.
//!
//! The bad-input tests fail in the parser and pass on their own. The good-mesh tests (marked
//! "needs the mesh layer") go through `cosserat::Mesh::try_new` and the topology queries, so
//! they pass once `cosserat::mesh` is implemented.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn inspect(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosserat"))
        .arg("inspect")
        .args(args)
        .output()
        .expect("run cosserat")
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Writes `text` to the file `name` in a fresh temporary directory and runs `cosserat inspect`
/// on it.
fn inspect_text(name: &str, text: &str) -> Output {
    let dir = tempfile::tempdir().unwrap();
    inspect(&[&write(dir.path(), name, text)])
}

/// The stderr of a run that must have failed.
fn failed(o: &Output) -> String {
    assert!(!o.status.success(), "{}", stdout(o));
    stderr(o)
}

/// The stdout of a run that must have succeeded.
fn succeeded(o: &Output) -> String {
    assert!(o.status.success(), "{}", stderr(o));
    stdout(o)
}

/// The value column of the line starting with `key`.
fn field(out: &str, key: &str) -> String {
    out.lines()
        .find_map(|l| l.strip_prefix(key))
        .unwrap_or_else(|| panic!("no `{key}` in:\n{out}"))
        .trim()
        .to_owned()
}

#[test]
fn bad_obj_fails_with_file_line_and_element() {
    let o = inspect_text("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n");
    let err = failed(&o);
    assert!(err.contains("bad.obj"), "{err}");
    assert!(err.contains("line 3"), "{err}");
    assert!(err.contains("vertex 2"), "{err}");
    assert!(err.contains("non-finite"), "{err}");
    assert!(stdout(&o).is_empty());
}

#[test]
fn bad_ply_and_bad_paths_fail() {
    let dir = tempfile::tempdir().unwrap();
    let err = failed(&inspect_text(
        "h.PLY",
        "ply\nformat ascii 1.0\nelement vertex 1099511627776\n",
    ));
    assert!(
        err.contains("h.PLY") && err.contains("line 3") && err.contains("1099511627776"),
        "{err}"
    );

    let err = failed(&inspect(&[dir
        .path()
        .join("missing.obj")
        .to_str()
        .unwrap()]));
    assert!(err.contains("missing.obj"), "{err}");

    let err = failed(&inspect_text("m.stl", "solid"));
    assert!(err.contains("unknown mesh format `stl`"), "{err}");
}

/// Needs the mesh layer. Right isosceles triangle: one boundary loop of 3, χ = 1, min angle 45°.
#[test]
fn single_triangle_summary() {
    let out = succeeded(&inspect_text(
        "t.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    ));
    assert_eq!(field(&out, "vertices"), "3");
    assert_eq!(field(&out, "faces"), "1");
    assert_eq!(field(&out, "edges"), "3");
    assert_eq!(field(&out, "components"), "1");
    assert_eq!(field(&out, "euler"), "1 (V - E + F)");
    assert_eq!(field(&out, "boundary loops"), "1 (vertices: 3)");
    assert_eq!(field(&out, "valence interior"), "none");
    assert_eq!(field(&out, "valence boundary"), "2:3");
    assert_eq!(
        field(&out, "min angle"),
        "45.000 deg at face 0 (vertices 0 1 2)"
    );
    assert_eq!(field(&out, "texture coords"), "none");
}

/// Needs the mesh layer. Closed tetrahedron (outward winding) in ASCII PLY: χ = 2, no boundary,
/// four interior vertices of valence 3; every face angle of the regular tetrahedron is 60°.
#[test]
fn tetrahedron_summary() {
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n1 1 1\n1 -1 -1\n-1 1 -1\n-1 -1 1\n3 0 1 2\n3 0 3 1\n3 0 2 3\n3 1 3 2\n";
    let out = succeeded(&inspect_text("tet.ply", text));
    assert!(field(&out, "file").ends_with("(PLY (ascii))"), "{out}");
    assert_eq!(field(&out, "edges"), "6");
    assert_eq!(field(&out, "euler"), "2 (V - E + F)");
    assert_eq!(field(&out, "boundary loops"), "0 (closed)");
    assert_eq!(field(&out, "valence interior"), "3:4");
    assert_eq!(field(&out, "valence boundary"), "none");
    assert!(field(&out, "min angle").starts_with("60.000 deg"), "{out}");
}

/// Needs the mesh layer. 3×3-vertex grid with one diagonal per cell (all from the lower-left
/// corner) plus a separate triangle: two components, two boundary loops (8 and 3), one interior
/// vertex of valence 6, per-vertex uvs.
#[test]
fn grid_with_island_summary() {
    let mut text = String::new();
    for j in 0..3 {
        for i in 0..3 {
            text += &format!(
                "v {i} {j} 0\nvt {} {}\n",
                f64::from(i) / 2.0,
                f64::from(j) / 2.0
            );
        }
    }
    for j in 0..2 {
        for i in 0..2 {
            let a = j * 3 + i + 1;
            text += &format!(
                "f {a}/{a} {}/{} {}/{}\nf {a}/{a} {}/{} {}/{}\n",
                a + 1,
                a + 1,
                a + 4,
                a + 4,
                a + 4,
                a + 4,
                a + 3,
                a + 3
            );
        }
    }
    text += "v 5 0 0\nvt 0 0\nv 6 0 0\nvt 0 0\nv 5 1 0\nvt 0 0\nf 10/10 11/11 12/12\n";
    let out = succeeded(&inspect_text("g.obj", &text));
    assert_eq!(field(&out, "vertices"), "12");
    assert_eq!(field(&out, "faces"), "9");
    assert_eq!(field(&out, "edges"), "19");
    assert_eq!(field(&out, "components"), "2");
    assert_eq!(field(&out, "euler"), "2 (V - E + F)");
    let loops = field(&out, "boundary loops");
    assert!(
        loops == "2 (vertices: 8 3)" || loops == "2 (vertices: 3 8)",
        "{loops}"
    );
    assert_eq!(field(&out, "valence interior"), "6:1");
    // Boundary valences: corners v0, v8 (on a diagonal) 3; corners v2, v6 2; edge midpoints
    // v1 v3 v5 v7 4; the island's three corners 2.
    assert_eq!(field(&out, "valence boundary"), "2:5 3:2 4:4");
    assert!(field(&out, "min angle").starts_with("45.000 deg"), "{out}");
    assert_eq!(field(&out, "texture coords"), "per vertex");
}

/// Needs the mesh layer. Three faces on one edge: the library's MeshError, wrapped with the file.
#[test]
fn non_manifold_mesh_fails_with_mesh_error() {
    let err = failed(&inspect_text(
        "nm.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n",
    ));
    assert!(
        err.contains("nm.obj") && err.contains("invalid mesh"),
        "{err}"
    );
    // Two of three faces on one edge must traverse it the same way, so the library may report
    // either the non-manifold edge or the orientation clash first.
    assert!(
        err.contains("shared by 3 faces") || err.contains("inconsistent orientation"),
        "{err}"
    );
}

/// Needs the mesh layer. `--geometry` is accepted by clap and refused until it is wired.
#[test]
fn geometry_flag_writes_curvatures_of_a_sphere() {
    // A latitude-longitude cap of the sphere of radius 2, without texture coordinates, so the
    // estimators use per-vertex tangent charts.
    let dir = tempfile::tempdir().unwrap();
    let mut obj = String::new();
    let n = 24usize;
    let idx = |i: usize, j: usize| j * (n + 1) + i + 1;
    for j in 0..=n {
        for i in 0..=n {
            let (lon, lat) = (
                -0.6 + 1.2 * i as f64 / n as f64,
                -0.6 + 1.2 * j as f64 / n as f64,
            );
            obj += &format!(
                "v {} {} {}\n",
                2.0 * lat.cos() * lon.cos(),
                2.0 * lat.cos() * lon.sin(),
                2.0 * lat.sin()
            );
        }
    }
    for j in 0..n {
        for i in 0..n {
            obj += &format!(
                "f {} {} {}\nf {} {} {}\n",
                idx(i, j),
                idx(i + 1, j),
                idx(i + 1, j + 1),
                idx(i, j),
                idx(i + 1, j + 1),
                idx(i, j + 1)
            );
        }
    }
    let f = write(dir.path(), "cap.obj", &obj);
    let out = dir.path().join("geom.ply");
    let o = inspect(&[&f, "--geometry", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(600)]).to_string();
    for p in [
        "property double k1",
        "property double H",
        "property double nx",
        "property double d1_x",
    ] {
        assert!(header.contains(p), "missing {p} in {header}");
    }
    // The centre vertex of the cap: outward normal (1, 0, 0), k1 = k2 = H = -1/R, K = 1/R².
    let (mesh, props) =
        common::input::ply::parse_with(&bytes, &out, &["k1", "k2", "H", "K", "nx"]).unwrap();
    let c = (n / 2) * (n + 1) + n / 2;
    assert!((mesh.positions[c].x - 2.0).abs() < 1e-12);
    assert!((props[0][c] + 0.5).abs() < 2e-3, "k1 {}", props[0][c]);
    assert!((props[1][c] + 0.5).abs() < 2e-3, "k2 {}", props[1][c]);
    assert!((props[2][c] + 0.5).abs() < 2e-3, "H {}", props[2][c]);
    assert!((props[3][c] - 0.25).abs() < 2e-3, "K {}", props[3][c]);
    assert!((props[4][c] - 1.0).abs() < 1e-6, "nx {}", props[4][c]);
}
