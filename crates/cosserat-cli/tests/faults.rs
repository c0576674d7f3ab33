//! The faults of the reliability sweep (issue 14), one regression test each, through the
//! built binary: a blow-up's summary describes the last good state, meshes that cannot be
//! simulated are named so by `inspect` and by `run` with the right cause, invisible bytes are
//! shown escaped, a folder or device given as a mesh is said to be one, and pins holding every
//! vertex are blamed on the pins.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn cosserat(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosserat"))
        .current_dir(dir)
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .env("RUST_LIB_BACKTRACE", "0")
        .output()
        .expect("the cosserat binary runs")
}

fn text(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr)
}

/// A grid OBJ of n×n vertices over [0, s]².
fn grid_obj(n: usize, s: f64) -> String {
    let mut t = String::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f64 / (n - 1) as f64 * s, j as f64 / (n - 1) as f64 * s);
            t += &format!("v {x:e} {y:e} 0\n");
        }
    }
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = j * n + i + 1;
            t += &format!(
                "f {a} {} {}\nf {a} {} {}\n",
                a + 1,
                a + n + 1,
                a + n + 1,
                a + n
            );
        }
    }
    t
}

const OCTAHEDRON: &str = "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\nf 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";

fn mesh_scene(file: &str) -> String {
    format!("name = \"m\"\n[mesh]\nfile = \"{file}\"\n[[pins]]\nselect = \"indices\"\nindices = [0]\n[time]\nduration = 0.01\n[output]\npng = false\ngif = false\n")
}

#[test]
fn blow_up_summary_describes_the_last_good_state() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "name = \"g\"\n[mesh]\ngenerator = \"grid\"\nsegments = 6\n[[pins]]\nselect = \"corners\"\nwhich = [\"top-left\", \"top-right\"]\n[[loads]]\nkind = \"gravity\"\ng = [0.0, 0.0, -1e12]\n[time]\ndt = 0.002\nduration = 0.02\n[output]\nevery = 1\npng = false\ngif = false\n";
    std::fs::write(dir.path().join("g.toml"), scene).unwrap();
    let o = cosserat(dir.path(), &["run", "g.toml", "--out", "r", "-q"]);
    assert!(!o.status.success());
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("r/summary.json")).unwrap())
            .unwrap();
    let csv = std::fs::read_to_string(dir.path().join("r/metrics.csv")).unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    // The last row, the summary's final values and its step count describe one state, and
    // it is a sane one (not the 10^6 m of the state the check rejected).
    assert_eq!(s["steps"].as_f64().unwrap(), last[1]);
    assert_eq!(s["time"].as_f64().unwrap(), last[2]);
    assert_eq!(s["final_displacement"].as_f64().unwrap(), last[9]);
    assert!(
        s["final_displacement"].as_f64().unwrap() < 1.0,
        "{}",
        s["final_displacement"]
    );
    assert!(
        s["peak_displacement"].as_f64().unwrap() < 1.0,
        "{}",
        s["peak_displacement"]
    );
    let frames = std::fs::read_dir(dir.path().join("r/frames"))
        .unwrap()
        .count();
    assert_eq!(frames, csv.lines().count() - 1);
    let status = s["status"].as_str().unwrap();
    assert!(
        status.contains("not the cause") && !status.contains("supplied budget"),
        "{status}"
    );
}

#[test]
fn inspect_and_run_name_why_a_mesh_cannot_be_simulated() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("big.obj"), grid_obj(5, 1e200)).unwrap();
    std::fs::write(d.join("tiny.obj"), grid_obj(5, 1e-160)).unwrap();
    std::fs::write(d.join("oct.obj"), OCTAHEDRON).unwrap();
    std::fs::write(d.join("ok.obj"), grid_obj(5, 1.0)).unwrap();
    for (file, cause) in [
        ("big.obj", "overflow"),
        ("tiny.obj", "underflow"),
        ("oct.obj", "too coarse"),
    ] {
        let o = cosserat(d, &["inspect", file]);
        let t = text(&o);
        assert!(
            t.contains("CANNOT be simulated") && t.contains(cause),
            "{file}: {t}"
        );
        std::fs::write(d.join("s.toml"), mesh_scene(file)).unwrap();
        let o = cosserat(d, &["run", "s.toml", "--out", "r", "--force", "-q"]);
        let t = text(&o);
        assert!(!o.status.success() && t.contains(cause), "{file}: {t}");
        assert!(!t.contains("collinear or coincident"), "{file}: {t}");
    }
    let t = text(&cosserat(d, &["inspect", "ok.obj"]));
    assert!(t.contains("can be simulated"), "{t}");
}

#[test]
fn bom_and_nul_bytes_are_shown_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("bom.obj"),
        b"\xef\xbb\xbfv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(
        d.join("nul.obj"),
        b"v 0 0 0\nv 1\x00 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let t = text(&cosserat(d, &["inspect", "bom.obj"]));
    assert!(t.contains("`\\u{feff}v`") && !t.contains('\u{feff}'), "{t}");
    let t = text(&cosserat(d, &["inspect", "nul.obj"]));
    assert!(t.contains("`1\\u{0}`") && !t.contains('\0'), "{t}");
}

#[test]
fn folder_or_device_as_a_mesh_is_named_so() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("sheet.obj")).unwrap();
    let t = text(&cosserat(d, &["inspect", "sheet.obj"]));
    assert!(t.contains("is a folder") && !t.contains("not found"), "{t}");
    std::fs::write(d.join("s.toml"), mesh_scene("sheet.obj")).unwrap();
    let t = text(&cosserat(d, &["run", "s.toml", "--out", "r", "-q"]));
    assert!(t.contains("is a folder") && !t.contains("not found"), "{t}");
    if Path::new("/dev/zero").exists() {
        let t = text(&cosserat(d, &["inspect", "/dev/zero"]));
        assert!(t.contains("not a regular file"), "{t}");
    }
}

#[test]
fn pins_holding_every_vertex_are_blamed_on_the_pins() {
    let dir = tempfile::tempdir().unwrap();
    let scene = "name = \"a\"\n[mesh]\ngenerator = \"grid\"\nsegments = 4\n[[pins]]\nselect = \"all\"\n[time]\nduration = 0.01\n";
    std::fs::write(dir.path().join("a.toml"), scene).unwrap();
    let t = text(&cosserat(
        dir.path(),
        &["run", "a.toml", "--out", "r", "-q"],
    ));
    assert!(
        t.contains("pins[0].select") && t.contains("nothing is left to move"),
        "{t}"
    );
    assert!(!t.contains("time.dt"), "{t}");
}
