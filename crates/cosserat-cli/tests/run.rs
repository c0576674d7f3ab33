//! `cosserat run` and `cosserat scenes`, through the built binary on tiny scenes in temporary
//! folders: the run folder's files and their consistency, rigid free fall against the exact
//! symplectic-Euler trajectory, a blow-up that stops cleanly, and the CLI's scene rejections.

mod common;

use std::path::{Path, PathBuf};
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

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write_scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Writes the scene `text` to `dir/file` and runs `cosserat run file ARGS…` in `dir`.
fn run_scene_text(dir: &Path, file: &str, text: &str, args: &[&str]) -> Output {
    write_scene(dir, file, text);
    cosserat(dir, &[&["run", file], args].concat())
}

/// Runs the scene `text` (as `bad.toml`, into `never`) and asserts that it is refused with an
/// error containing `want`.
fn refused(dir: &Path, text: &str, want: &str) {
    let o = run_scene_text(dir, "bad.toml", text, &["--out", "never", "-q"]);
    assert!(!o.status.success(), "accepted:\n{text}");
    assert!(
        stderr(&o).contains(want),
        "want `{want}`, got {}",
        stderr(&o)
    );
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn metrics(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The vertex properties of a binary little-endian PLY whose vertex properties are all
/// `double`, by name.
fn ply_vertex_doubles(ply: &[u8]) -> std::collections::HashMap<String, Vec<f64>> {
    let end = ply
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("a PLY header")
        + 11;
    let header = String::from_utf8_lossy(&ply[..end]).into_owned();
    let mut count = 0usize;
    let mut names = Vec::new();
    let mut in_vertex = false;
    for line in header.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.as_slice() {
            ["element", "vertex", n] => {
                count = n.parse().unwrap();
                in_vertex = true;
            }
            ["element", ..] => in_vertex = false,
            ["property", "double", name] if in_vertex => names.push((*name).to_string()),
            ["property", ..] if in_vertex => panic!("non-double vertex property: {line}"),
            _ => {}
        }
    }
    let mut out: std::collections::HashMap<String, Vec<f64>> =
        names.iter().map(|n| (n.clone(), Vec::new())).collect();
    let body = &ply[end..];
    for i in 0..count {
        for (k, name) in names.iter().enumerate() {
            let at = 8 * (i * names.len() + k);
            let x = f64::from_le_bytes(body[at..at + 8].try_into().unwrap());
            out.get_mut(name).unwrap().push(x);
        }
    }
    out
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("summary.{key} is not a number: {v}"))
}

const TINY: &str = r#"name = "tiny"
[mesh]
generator = "grid"
segments = 4
[material]
density = 0.1
damping = 0.5
[[pins]]
select = "boundary"
[[loads]]
kind = "region"
center = [0.5, 0.5]
radius = 0.3
force = [0.0, 0.0, 0.02]
[time]
dt = 1e-3
duration = 0.05
[output]
every = 10
width = 64
height = 48
"#;

#[test]
fn tiny_run_writes_every_file_consistently() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = run_scene_text(dir, "tiny.toml", TINY, &["--out", "out"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    check_tiny_files(&out);
    check_tiny_glb(&out);
    let s = summary(&out);
    check_tiny_summary(&s);
    check_tiny_metrics(&out, &s);
    check_tiny_scene_reruns(dir, &out, &s);
}

/// Frames 0, 10, …, 50 of the tiny run in every format (PLY with the per-vertex fields, the
/// rest state exact in frame 0; PNG; the GIF), and no temporary file left behind.
fn check_tiny_files(out: &Path) {
    for k in 0..6 {
        let ply = std::fs::read(out.join(format!("frames/frame_{k:05}.ply"))).unwrap();
        let head = String::from_utf8_lossy(&ply[..ply.len().min(600)]).into_owned();
        assert!(
            head.starts_with("ply\nformat binary_little_endian 1.0"),
            "{head}"
        );
        assert!(head.contains("element vertex 25\n"), "{head}");
        for p in [
            "energy",
            "stretch",
            "bend",
            "coupling",
            "k1",
            "k2",
            "speed",
            "displacement",
        ] {
            assert!(
                head.contains(&format!("property double {p}\n")),
                "{p}: {head}"
            );
        }
        if k == 0 {
            // Frame 0 is the flat rest state in its own (u, v) chart: a_αβ = δ_αβ, b = ε = κ =
            // N′ = M = 0, normal +z, exactly.
            let v = ply_vertex_doubles(&ply);
            for (name, want) in [
                ("a00", 1.0),
                ("a01", 0.0),
                ("a11", 1.0),
                ("b00", 0.0),
                ("b11", 0.0),
                ("eps00", 0.0),
                ("eps01", 0.0),
                ("kap11", 0.0),
                ("nprime00", 0.0),
                ("m11", 0.0),
                ("nx", 0.0),
                ("nz", 1.0),
            ] {
                let col = &v[name];
                assert_eq!(col.len(), 25, "{name}");
                for x in col {
                    assert!((x - want).abs() < 1e-12, "{name} = {x}, want {want}");
                }
            }
        }
        let png = std::fs::read(out.join(format!("png/frame_{k:05}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
    assert!(!out.join("frames/frame_00006.ply").exists());
    assert!(!out.join("png/frame_00006.png").exists());
    let gif = std::fs::read(out.join("animation.gif")).unwrap();
    assert_eq!(&gif[..6], b"GIF89a");
    // No temporary files left behind.
    for sub in ["", "frames", "png"] {
        for e in std::fs::read_dir(out.join(sub)).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.ends_with(".tmp"), "{name}");
        }
    }
}

/// The tiny run's `animation.glb`, read back by the `gltf` crate: frame k (base + morph target
/// k − 1) is the PLY frame k to f32 in glTF's +y-up axes ((x, y, z) → (x, z, −y)), and the
/// animation's key times are the frame times of `metrics.csv`.
fn check_tiny_glb(out: &Path) {
    let bytes = std::fs::read(out.join("animation.glb")).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).expect("a valid GLB");
    let blob = g.blob.as_deref().expect("a BIN chunk");
    let prim = g.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|_| Some(blob));
    let base: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
    let deltas: Vec<Vec<[f32; 3]>> = reader
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().collect())
        .collect();
    assert_eq!(deltas.len(), 5);
    for k in 0..6 {
        let ply = std::fs::read(out.join(format!("frames/frame_{k:05}.ply"))).unwrap();
        let v = ply_vertex_doubles(&ply);
        for i in 0..25 {
            let want = [v["x"][i] as f32, v["z"][i] as f32, -v["y"][i] as f32];
            let got: [f32; 3] = std::array::from_fn(|c| {
                base[i][c] + if k == 0 { 0.0 } else { deltas[k - 1][i][c] }
            });
            for c in 0..3 {
                let tol = 2.0 * f32::EPSILON * want[c].abs().max(1.0);
                assert!(
                    (got[c] - want[c]).abs() <= tol,
                    "frame {k} vertex {i}: {got:?} vs {want:?}"
                );
            }
        }
    }
    let (header, rows) = metrics(out);
    let t = header.iter().position(|h| h == "time").unwrap();
    let channel = g.animations().next().unwrap().channels().next().unwrap();
    let times: Vec<f32> = channel
        .reader(|_| Some(blob))
        .read_inputs()
        .unwrap()
        .collect();
    let want: Vec<f32> = rows.iter().map(|r| (r[t] - rows[0][t]) as f32).collect();
    assert_eq!(times, want);
}

/// The tiny run's `summary.json`: counts, time step, and energies that add up.
fn check_tiny_summary(s: &Value) {
    assert_eq!(s["status"], "ok");
    assert_eq!(s["scene"], "tiny");
    assert_eq!(s["steps"], 50);
    assert_eq!(s["requested_steps"], 50);
    assert_eq!((0.05 / num(s, "dt")).round(), 50.0);
    assert!((num(s, "time") - 0.05).abs() < 1e-12);
    assert_eq!(num(s, "dt"), 1e-3);
    assert_eq!(s["substeps"], 1);
    assert!(num(s, "critical_dt") * 0.9 >= 1e-3);
    assert_eq!(
        (s["vertices"].as_u64(), s["faces"].as_u64()),
        (Some(25), Some(32))
    );
    assert_eq!(s["pinned_vertices"], 16);
    assert_eq!(
        (s["frames"].as_u64(), s["png_frames"].as_u64()),
        (Some(6), Some(6))
    );
    assert_eq!(s["gif"], true);
    let (peak_d, final_d) = (num(s, "peak_displacement"), num(s, "final_displacement"));
    assert!(final_d > 1e-4 && peak_d >= final_d, "{peak_d} {final_d}");
    let e = &s["final_energy"];
    let internal = num(e, "stretch") + num(e, "bend") + num(e, "coupling");
    assert!((num(e, "internal") - internal).abs() <= 1e-15 * internal.abs().max(1e-300));
    let total = num(e, "kinetic") + internal + num(e, "gravity");
    assert!((num(e, "total") - total).abs() <= 1e-12 * total.abs().max(1e-12));
    assert!(num(s, "peak_kinetic_energy") >= num(s, "final_kinetic_energy"));
    assert!(num(s, "final_kinetic_energy") > 0.0 && internal > 0.0);
    assert!(num(s, "wall_seconds") > 0.0);
}

/// The tiny run's `metrics.csv`: header, one row per frame, totals that add up, at rest in
/// frame 0, the last row matching the summary.
fn check_tiny_metrics(out: &Path, s: &Value) {
    let (header, rows) = metrics(out);
    assert_eq!(
        header.join(","),
        "frame,step,time,kinetic,stretch,bend,coupling,gravity,total,max_displacement,max_speed"
    );
    assert_eq!(rows.len(), 6);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!((r[0], r[1]), (k as f64, 10.0 * k as f64));
        assert!((r[2] - 0.01 * k as f64).abs() < 1e-12);
        assert!((r[8] - (r[3] + r[4] + r[5] + r[6] + r[7])).abs() <= 1e-12 * r[8].abs().max(1e-12));
    }
    assert!(
        rows[0][3..].iter().all(|x| x.abs() < 1e-20),
        "frame 0 is at rest: {:?}",
        rows[0]
    );
    let last = &rows[5];
    assert_eq!(last[3], num(s, "final_kinetic_energy"));
    assert_eq!(last[9], num(s, "final_displacement"));
}

/// The tiny run's `scene.toml` is the complete resolved scene and runs again to the same
/// result; the non-empty run folder is refused without `--force` and reused with it.
fn check_tiny_scene_reruns(dir: &Path, out: &Path, s: &Value) {
    // scene.toml is the complete resolved scene: running it again gives the same run.
    let scene = std::fs::read_to_string(out.join("scene.toml")).unwrap();
    for key in [
        "dt = 0.001",
        "duration = 0.05",
        "every = 10",
        "stability_check = true",
        "damping = 0.5",
        "preset = \"paper-a\"",
        "frames = \"ply\"",
        "end",
    ] {
        if key == "end" {
            assert!(
                !scene.contains("\nend ="),
                "an open-ended load has no `end`:\n{scene}"
            );
        } else {
            assert!(scene.contains(key), "`{key}` missing from\n{scene}");
        }
    }
    let o = cosserat(dir, &["run", "out/scene.toml", "--out", "again", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s2 = summary(&dir.join("again"));
    assert_eq!(s2["steps"], s["steps"]);
    assert_eq!(s2["final_displacement"], s["final_displacement"]);
    assert_eq!(s2["final_energy"], s["final_energy"]);

    // A non-empty run folder is refused without --force, and reused with it.
    let o = cosserat(dir, &["run", "tiny.toml", "--out", "out"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("not empty") && err.contains("--force"),
        "{err}"
    );
    let o = cosserat(dir, &["run", "tiny.toml", "--out", "out", "--force", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(summary(out)["final_energy"], s["final_energy"]);
}

#[test]
fn obj_frames_include_the_last_step_and_steps_override_duration() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let text = TINY.replace("width = 64", "frames = \"obj\"\npng = false\ngif = false");
    let o = run_scene_text(dir, "t.toml", &text, &["--out", "o", "--steps", "25", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("o");
    let s = summary(&out);
    assert_eq!(
        (s["steps"].as_u64(), s["frames"].as_u64()),
        (Some(25), Some(4))
    );
    assert!((num(&s, "time") - 0.025).abs() < 1e-12);
    let (_, rows) = metrics(&out);
    let steps: Vec<f64> = rows.iter().map(|r| r[1]).collect();
    assert_eq!(steps, [0.0, 10.0, 20.0, 25.0]);
    for k in 0..4 {
        let obj = std::fs::read_to_string(out.join(format!("frames/frame_{k:05}.obj"))).unwrap();
        assert_eq!(obj.lines().filter(|l| l.starts_with("v ")).count(), 25);
        assert_eq!(obj.lines().filter(|l| l.starts_with("f ")).count(), 32);
    }
    assert!(!out.join("frames/frame_00004.obj").exists());
    assert!(!out.join("animation.gif").exists());
    assert_eq!(s["png_frames"], 0);
    assert_eq!(s["gif"], false);
}

#[test]
fn free_fall_is_a_rigid_translation() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let text = r#"
[mesh]
generator = "irregular"
segments = 4
[material]
stretch = 10.0
bend = 1e-5
coupling = 0.0
density = 0.1
[[loads]]
kind = "gravity"
g = [0.0, 0.0, -9.81]
[time]
dt = 1e-3
duration = 0.4
[output]
every = 100
frames = "none"
png = false
gif = false
"#;
    let o = run_scene_text(dir, "fall.toml", text, &["--out", "f", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.join("f"));
    let (g, h, n) = (9.81, 1e-3, 400.0);
    let t = h * n;
    let d = num(&s, "final_displacement");
    // Continuous ½ g t² within 1%; symplectic Euler's exact ½ g h² n (n + 1) to rounding.
    assert!((d / (0.5 * g * t * t) - 1.0).abs() < 0.01, "{d}");
    let exact = 0.5 * g * h * h * n * (n + 1.0);
    assert!((d - exact).abs() < 1e-9 * exact, "{d} vs {exact}");
    assert_eq!(num(&s, "peak_displacement"), d);
    let e = &s["final_energy"];
    let ke = num(e, "kinetic");
    // KE = ½ M (g t)², M = μ × area = 0.1 kg.
    assert!((ke - 0.5 * 0.1 * (g * t).powi(2)).abs() < 1e-9 * ke, "{ke}");
    assert!(num(e, "internal").abs() < 1e-12 * ke, "{e}");
    // Mechanical energy drift of symplectic Euler under a constant force: −½ M g² h t.
    let drift = -0.5 * 0.1 * g * g * h * t;
    assert!((num(e, "total") - drift).abs() < 1e-6 * drift.abs(), "{e}");
    let (_, rows) = metrics(&dir.join("f"));
    assert_eq!(rows.len(), 5);
    for r in &rows {
        assert!(
            (r[4] + r[5] + r[6]).abs() <= 1e-12 * r[3].max(1e-300) + 1e-30,
            "{r:?}"
        );
    }
}

#[test]
fn a_blow_up_stops_cleanly_and_exits_nonzero() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // dt = 0.2 s is ~50× the stable step of this stiff, light sheet; the documented override
    // `stability_check = false` lets it run anyway.
    let text = r#"
[mesh]
generator = "grid"
segments = 6
[material]
density = 1e-3
[[pins]]
select = "boundary"
[[loads]]
kind = "gravity"
[time]
dt = 0.2
duration = 10.0
stability_check = false
[output]
every = 1
frames = "obj"
width = 32
height = 32
"#;
    let o = run_scene_text(dir, "boom.toml", text, &["--out", "b", "-q"]);
    assert!(!o.status.success(), "the run should fail");
    let err = stderr(&o);
    assert!(
        err.contains("the run stopped") && err.contains("step"),
        "{err}"
    );
    let out = dir.join("b");
    let s = summary(&out);
    let status = s["status"].as_str().unwrap();
    assert!(
        ["non-finite", "blow-up", "blew up", "collapsed"]
            .iter()
            .any(|w| status.contains(w)),
        "{status}"
    );
    assert!(err.contains(status), "stderr names the same error");
    let done = s["steps"].as_u64().unwrap();
    assert!(done < 50, "{done} steps");
    // One frame per good state: the start and each completed step (every = 1), except a
    // state whose energy overflowed, which is refused.
    let frames = s["frames"].as_u64().unwrap();
    assert!(
        frames == done + 1 || frames == done,
        "{frames} frames, {done} steps"
    );
    // Every frame written is finite; none is written for the failed step.
    for k in 0..frames {
        let obj = std::fs::read_to_string(out.join(format!("frames/frame_{k:05}.obj"))).unwrap();
        for l in obj.lines().filter(|l| l.starts_with("v ")) {
            for x in l[2..].split_whitespace() {
                assert!(x.parse::<f64>().unwrap().is_finite(), "frame {k}: {l}");
            }
        }
    }
    assert!(!out.join(format!("frames/frame_{frames:05}.obj")).exists());
    let (_, rows) = metrics(&out);
    assert_eq!(rows.len() as u64, frames);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    assert!(out.join("animation.gif").is_file());
    assert!(num(&s, "final_displacement").is_finite());

    // With the check on (the default), the same dt is refused before anything is written.
    let checked = text.replace("stability_check = false", "");
    let o = run_scene_text(dir, "checked.toml", &checked, &["--out", "c"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("time.dt: time step dt = 2.000e-1 exceeds the stable limit"),
        "{err}"
    );
    assert!(!dir.join("c").exists());
    // So is a --dt override above it.
    let o = cosserat(dir, &["run", "checked.toml", "--out", "c", "--dt", "0.05"]);
    assert!(
        !o.status.success() && stderr(&o).contains("time.dt"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_scenes_are_refused_with_the_key_path() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let base = "[mesh]\ngenerator = \"grid\"\nsegments = 4\n";
    let cases = [
        (
            format!("{base}[material]\ndensty = 1.0\n"),
            "material.densty: unknown key `densty`",
        ),
        (
            format!("{base}[material]\ndensity = nan\n"),
            "material.density: must be a finite number, got NaN",
        ),
        (
            format!("{base}[material]\ndensity = -1.0\n"),
            "material.density: must be > 0, got -1",
        ),
        (
            format!("{base}[time]\nduration = inf\n"),
            "time.duration: must be a finite number, got inf",
        ),
        (
            "[mesh]\nfile = \"missing.obj\"\n".into(),
            "mesh.file: mesh file `missing.obj` not found",
        ),
        (
            format!("{base}[[pins]]\nselect = \"edge\"\nedge = \"middle\"\n"),
            "pins[0].edge: unknown variant `middle`",
        ),
        (
            format!("{base}[[pins]]\nselect = \"predicate\"\nexpr = \"x <\"\n"),
            "pins[0].expr: `x <`: column 4",
        ),
    ];
    for (k, (text, want)) in cases.iter().enumerate() {
        let name = format!("bad{k}.toml");
        let o = run_scene_text(dir, &name, text, &["--out", "never"]);
        assert!(!o.status.success(), "{text}");
        let err = stderr(&o);
        assert!(
            err.contains(&format!("bad{k}.toml: {want}")),
            "want `{want}`, got:\n{err}"
        );
    }
    assert!(!dir.join("never").exists());
    let o = cosserat(dir, &["run", "no-such-scene"]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("`no-such-scene` is neither a built-in scene"),
        "{}",
        stderr(&o)
    );
    let o = run_scene_text(
        dir,
        "tiny.toml",
        TINY,
        &["--duration", "nan", "--out", "never"],
    );
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("tiny.toml: --duration: must be a finite number, got NaN"),
        "{err}"
    );
    let o = cosserat(dir, &["run", "tiny.toml", "--dt=-1", "--out", "never"]);
    assert!(
        stderr(&o).contains("time.dt: must be > 0, got -1"),
        "{}",
        stderr(&o)
    );
    assert!(!dir.join("never").exists());
}

#[test]
fn scenes_lists_every_builtin() {
    let tmp = tempfile::tempdir().unwrap();
    let o = cosserat(tmp.path(), &["scenes", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let list: Value = serde_json::from_slice(&o.stdout).unwrap();
    let list = list.as_array().unwrap();
    let names: Vec<&str> = list.iter().map(|e| e["name"].as_str().unwrap()).collect();
    assert_eq!(names, common::names::BUILTIN_SCENES);
    for (k, e) in list.iter().enumerate() {
        assert_eq!(e["number"].as_u64(), Some(k as u64 + 1));
        assert!(e["description"].as_str().unwrap().len() > 20, "{e}");
    }
    let o = cosserat(tmp.path(), &["scenes"]);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    for (k, n) in names.iter().enumerate() {
        assert!(text.contains(&format!("{:>2}  {n}", k + 1)), "{text}");
    }
    let o = cosserat(tmp.path(), &["scenes", "--show", "curtain"]);
    let shown = String::from_utf8_lossy(&o.stdout).into_owned();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scenes/builtin/curtain.toml");
    assert_eq!(shown, std::fs::read_to_string(file).unwrap());
}

#[test]
fn a_builtin_runs_by_number_into_runs_name() {
    let tmp = tempfile::tempdir().unwrap();
    // Built-in 8 is free-fall; two steps are enough to exercise the default run folder.
    let o = cosserat(tmp.path(), &["run", "8", "--steps", "2", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&tmp.path().join("runs/free-fall"));
    assert_eq!(
        (s["status"].as_str(), s["steps"].as_u64()),
        (Some("ok"), Some(2))
    );
    assert_eq!(s["source"], "builtin:free-fall");
}

/// Issue #5's settling check on the built-in hanging scenes, run in full as a user runs them
/// (frames and pictures off to save time): damped, they come to rest with the final kinetic
/// energy below 1e-6 of its peak, and their free edges carry no crease (a fold closed into a
/// one-vertex crease shows as |κ| ≳ 1e3 1/m; a smoothly hanging cloth stays below 1e2 1/m at
/// these resolutions); the mesh resolves the scene (no warning).
#[test]
fn hanging_scenes_settle_without_creases() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["curtain", "corner-hang"] {
        let builtin = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("src/scenes/builtin")
            .join(format!("{name}.toml"));
        let text = std::fs::read_to_string(builtin).unwrap()
            + "frames = \"none\"\npng = false\ngif = false\n";
        let scene = write_scene(tmp.path(), &format!("{name}.toml"), &text);
        let out = tmp.path().join(name);
        let o = cosserat(
            tmp.path(),
            &[
                "run",
                scene.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "-q",
            ],
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let s = summary(&out);
        assert_eq!(s["status"], "ok", "{name}");
        let ratio = num(&s, "final_kinetic_energy") / num(&s, "peak_kinetic_energy");
        assert!(ratio <= 1e-6, "{name}: kinetic energy ratio {ratio:e}");
        assert!(num(&s, "peak_kinetic_energy") > 1e-3, "{name}: it moved");
        let k = &s["final_curvature"];
        let (kb, ki) = (num(k, "boundary_max"), num(k, "interior_max"));
        assert!(kb.is_finite() && kb < 100.0, "{name}: boundary |κ| {kb}");
        assert!(ki.is_finite() && ki < 100.0, "{name}: interior |κ| {ki}");
        assert_eq!(s["warnings"], serde_json::json!([]), "{name}");
    }
}

/// A small plate in the ss-plate family (4 × 4 grid, boundary pinned, uniform gravity load,
/// about critically damped): it relaxes to rest in a few hundred steps. `{UNTIL}` is replaced by
/// the `[time]` keys under test.
const PLATE: &str = r#"name = "plate"
[mesh]
generator = "grid"
segments = 4
[material]
stretch = 100.0
bend = 1.0
coupling = 0.0
density = 1.0
damping = 68.4
[[pins]]
select = "boundary"
[[loads]]
kind = "gravity"
g = [0.0, 0.0, -0.01]
[[probes]]
name = "centre"
point = [0.5, 0.5]
[[probes]]
name = "pinned_corner"
vertex = 0
[time]
{UNTIL}
[output]
every = 5
frames = "obj"
png = false
gif = false
"#;

fn plate(until: &str) -> String {
    PLATE.replace("{UNTIL}", until)
}

/// The probes' columns come after the fixed ones; the pinned probe never moves; the centre
/// probe's last row, the last OBJ frame and summary.json agree exactly, and its peak is at least
/// its final |d|.
#[test]
fn probes_are_reported_per_frame_and_in_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = run_scene_text(
        dir,
        "plate.toml",
        &plate("duration = 0.3"),
        &["--out", "out"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    let (header, rows) = metrics(&out);
    let fixed =
        "frame,step,time,kinetic,stretch,bend,coupling,gravity,total,max_displacement,max_speed";
    let probe_cols = "probe_centre_x,probe_centre_y,probe_centre_z,probe_pinned_corner_x,probe_pinned_corner_y,probe_pinned_corner_z";
    assert_eq!(header.join(","), format!("{fixed},{probe_cols}"));
    let s = summary(&out);
    assert_eq!(s["relaxed"], Value::Null, "no until_rest: {s}");
    let probes = s["probes"].as_array().unwrap();
    assert_eq!(probes.len(), 2);
    let (centre, corner) = (&probes[0], &probes[1]);
    assert_eq!(centre["name"], "centre");
    assert_eq!(centre["rest_position"], serde_json::json!([0.5, 0.5, 0.0]));
    assert_eq!(corner["vertex"], 0);
    for row in &rows {
        assert_eq!(
            &row[14..17],
            &[0.0, 0.0, 0.0],
            "pinned probe moved: {row:?}"
        );
    }
    assert_eq!(num(corner, "max_displacement"), 0.0);
    let last = rows.last().unwrap();
    let fin: Vec<f64> = (0..3)
        .map(|c| centre["final_displacement"][c].as_f64().unwrap())
        .collect();
    assert_eq!(&last[11..14], fin.as_slice());
    assert!(fin[2] < 0.0, "the load pushes −z: {fin:?}");
    let norm = fin.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(num(centre, "max_displacement") >= norm);
    // The last OBJ frame holds the same vertex position.
    let frame = out.join(format!("frames/frame_{:05}.obj", rows.len() - 1));
    let obj = std::fs::read_to_string(frame).unwrap();
    let v = centre["vertex"].as_u64().unwrap() as usize;
    let line = obj.lines().filter(|l| l.starts_with("v ")).nth(v).unwrap();
    let p: Vec<f64> = line[2..]
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let rest = [0.5, 0.5, 0.0];
    for c in 0..3 {
        assert_eq!(p[c] - rest[c], fin[c], "component {c}: {line}");
    }
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("probe centre (vertex "), "{text}");
}

/// `time.until_rest` stops the damped plate early, at rest by both tests, with exactly the
/// frames of the same run without the stop; too short a run is not at rest but still succeeds.
#[test]
fn until_rest_stops_a_damped_plate_early_with_unchanged_frames() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let until = "duration = 5.0\nuntil_rest = { residual = 1e-6, speed = 1e-8 }";
    let o = run_scene_text(dir, "rest.toml", &plate(until), &["--out", "rest"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.join("rest"));
    assert_eq!(s["status"], "ok");
    assert_eq!(s["relaxed"], true, "{s}");
    let steps = s["steps"].as_u64().unwrap();
    assert!(steps < s["requested_steps"].as_u64().unwrap(), "{s}");
    assert!(
        num(&s, "residual") < 1e-6 && num(&s, "residual_max_speed") < 1e-8,
        "{s}"
    );
    assert_eq!(num(&s, "relaxed_time"), num(&s, "time"));
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(text.contains("at rest at t = "), "{text}");
    // The same scene without the stop, run for as many steps: bitwise the same frames.
    let steps_arg = steps.to_string();
    let o = run_scene_text(
        dir,
        "free.toml",
        &plate("duration = 5.0"),
        &["--out", "free", "--steps", &steps_arg],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |d: &str| std::fs::read_to_string(dir.join(d).join("metrics.csv")).unwrap();
    assert_eq!(read("rest"), read("free"));
    let last = format!("frames/frame_{:05}.obj", s["frames"].as_u64().unwrap() - 1);
    let frame = |d: &str| std::fs::read(dir.join(d).join(&last)).unwrap();
    assert_eq!(frame("rest"), frame("free"));
    // Not at rest by the duration: still a success, with the last residual.
    let short = "duration = 0.05\nuntil_rest = { residual = 1e-6 }";
    let o = run_scene_text(dir, "short.toml", &plate(short), &["--out", "short"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.join("short"));
    assert_eq!(
        (s["status"].as_str(), s["relaxed"].as_bool()),
        (Some("ok"), Some(false)),
        "{s}"
    );
    assert!(
        num(&s, "residual") > 1e-6 && s["relaxed_time"].is_null(),
        "{s}"
    );
    assert_eq!(s["steps"], s["requested_steps"]);
}

/// The built-in ss-plate runs (a few steps of it): its centre probe sits at the plate's centre
/// and the run says it is not at rest yet.
#[test]
fn ss_plate_builtin_runs_a_few_steps() {
    let tmp = tempfile::tempdir().unwrap();
    let o = cosserat(
        tmp.path(),
        &["run", "ss-plate", "--steps", "3", "-q", "--out", "out"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&tmp.path().join("out"));
    assert_eq!(
        (s["status"].as_str(), s["steps"].as_u64()),
        (Some("ok"), Some(3))
    );
    assert_eq!(s["probes"][0]["name"], "centre");
    assert_eq!(
        s["probes"][0]["rest_position"],
        serde_json::json!([0.5, 0.5, 0.0])
    );
    assert_eq!(s["relaxed"], false);
    assert!(s["residual"].as_f64().unwrap() > 0.0, "{s}");
}

/// A unit square (8×8 grid, ζ = 1 N/m, φ = 0) whose boundary is pinned at 1.05 X about its
/// centre; `{START}` is either a ramp or an initial state.
const PRESTRETCH: &str = r#"name = "prestretch-check"
[mesh]
generator = "grid"
segments = 8
[material]
stretch = 1.0
bend = 1e-4
coupling = 0.0
density = 1.0
damping = 8.0
[[pins]]
select = "boundary"
target = { scale = [1.05, 1.05, 1.0] }
{START}
[[probes]]
name = "quarter"
point = [0.25, 0.25]
[time]
duration = 40.0
until_rest = { residual = 1e-10, speed = 1e-9 }
[output]
every = 50
png = false
gif = false
"#;

/// The pre-stretched membrane through the CLI: relaxed from rest with the frame ramped out, or
/// started at s·X, it ends in the homogeneous state: stretch energy 4ζe²·(1 m²), the quarter
/// probe displaced by (s − 1)(X − c), and N′ = 4ζe δ at every interior vertex of the last
/// frame (e = ½(s² − 1); the ν = 1/3 law N′^αβ = ζ(A^αβ A^γδ + 2 A^αγ A^βδ) ε_γδ).
#[test]
fn a_prestretched_membrane_relaxes_to_the_analytic_prestress_through_the_cli() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let s = 1.05_f64;
    let e = 0.5 * (s * s - 1.0);
    let starts = [
        ("ramp", "ramp = { duration = 0.2 }", 1e-8),
        ("start", "[initial]\nscale = [1.05, 1.05, 1.0]", 1e-12),
    ];
    for (out, start, tol) in starts {
        let text = PRESTRETCH.replace("{START}", start);
        let o = run_scene_text(dir, &format!("{out}.toml"), &text, &["--out", out]);
        assert!(o.status.success(), "{}", stderr(&o));
        let sm = summary(&dir.join(out));
        assert_eq!(
            (sm["status"].as_str(), sm["relaxed"].as_bool()),
            (Some("ok"), Some(true)),
            "{sm}"
        );
        let stretch = sm["final_energy"]["stretch"].as_f64().unwrap();
        let want = 4.0 * e * e;
        assert!(
            ((stretch - want) / want).abs() < tol,
            "{out}: stretch energy {stretch} vs {want}"
        );
        let d = &sm["probes"][0]["final_displacement"];
        for (c, w) in [(0, -0.25 * (s - 1.0)), (1, -0.25 * (s - 1.0)), (2, 0.0)] {
            let got = d[c].as_f64().unwrap();
            assert!(
                (got - w).abs() < tol,
                "{out}: probe displacement[{c}] = {got}, want {w}"
            );
        }
        let frames = sm["frames"].as_u64().unwrap();
        let ply = std::fs::read(
            dir.join(out)
                .join(format!("frames/frame_{:05}.ply", frames - 1)),
        )
        .unwrap();
        let f = ply_vertex_doubles(&ply);
        let mut worst: f64 = 0.0;
        for j in 1..8 {
            for i in 1..8 {
                let v = j * 9 + i;
                for (name, w) in [
                    ("nprime00", 4.0 * e),
                    ("nprime01", 0.0),
                    ("nprime11", 4.0 * e),
                ] {
                    worst = worst.max((f[name][v] - w).abs() / (4.0 * e));
                }
            }
        }
        println!(
            "{out}: {} steps, residual {:.2e} N, max rel. N' error {worst:.2e}",
            sm["steps"],
            num(&sm, "residual")
        );
        assert!(worst < tol, "{out}: N' error {worst:e}");
    }
}

/// The scene `text` (TOML) with its `[time]` replaced by `time` and its `[output]` by a cheap
/// one (no frames, PNGs or GIF; a row every step).
fn with_time(text: &str, time: toml::Table) -> String {
    let mut t: toml::Table = toml::from_str(text).unwrap();
    t.insert("time".into(), toml::Value::Table(time));
    let output: toml::Table =
        toml::from_str("every = 1\nframes = \"none\"\npng = false\ngif = false\n").unwrap();
    t.insert("output".into(), toml::Value::Table(output));
    toml::to_string(&t).unwrap()
}

/// Every built-in scene runs implicitly (backward Euler, the implicit defaults: tolerance
/// 1e-4, `membrane-cholesky`) at dt = 1/60 s for 0.25 s (15 steps) with status ok, finite
/// energies and every step's Newton solve converged (a failed solve would stop the run with
/// `NewtonFailed`). The three real-scale scenes (60 and 100 segments) run here at 40 segments
/// to keep the test cheap; at full size they are run by hand (README).
#[test]
fn every_builtin_runs_implicitly_at_one_sixtieth() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let time: toml::Table =
        toml::from_str("integrator = \"implicit\"\ndt = 0.016666666666666666\nduration = 0.25\n")
            .unwrap();
    let (mut report, mut failures) = (Vec::new(), Vec::new());
    for name in common::names::BUILTIN_SCENES {
        // The contact scenes cost seconds to minutes per simulated second even shortened (their
        // first steps, where the cloth meets a body or folds, take the most Newton iterations),
        // too much for CI: they are run by hand to the end (docs/contact.md), resolved and
        // refused when they start in intersection by tests/scenes.rs, and a small Cusick drape
        // runs in `a_small_cusick_drape_runs_clear_on_the_regular_and_the_irregular_disc`.
        if common::names::CONTACT_SCENES.contains(&name) {
            continue;
        }
        // The static wrinkling scenes are one equilibrium each, not a motion: their own test is
        // `the_wrinkle_scenes_wrinkle`.
        if common::names::STATIC_SCENES.contains(&name) {
            continue;
        }
        let show = cosserat(dir, &["scenes", "--show", name]);
        assert!(show.status.success(), "{}", stderr(&show));
        let mut text = with_time(&String::from_utf8_lossy(&show.stdout), time.clone());
        if ["curtain-cotton", "flag-polyester", "corner-hang-denim"].contains(&name) {
            let mut t: toml::Table = toml::from_str(&text).unwrap();
            t["mesh"]
                .as_table_mut()
                .unwrap()
                .insert("segments".into(), toml::Value::Integer(40));
            text = toml::to_string(&t).unwrap();
        }
        let file = format!("{name}.toml");
        let out = format!("out-{name}");
        let o = run_scene_text(dir, &file, &text, &["--out", &out, "-q"]);
        let s = summary(&dir.join(&out));
        if !o.status.success() || s["status"] != "ok" {
            failures.push(format!("{name}: {}", s["status"]));
            continue;
        }
        assert_eq!(s["integrator"], "implicit", "{name}");
        assert_eq!(s["scheme"], "backward-euler", "{name}");
        assert_eq!(s["linear_solver"], "membrane-cholesky", "{name}");
        assert_eq!(s["steps"], 15, "{name}");
        for (k, v) in s["final_energy"].as_object().unwrap() {
            assert!(
                v.as_f64().unwrap().is_finite(),
                "{name}: final_energy.{k} = {v}"
            );
        }
        let solver = &s["solver"];
        let tol = num(&s["newton"], "tolerance");
        let worst = num(solver, "worst_residual");
        assert!(worst.is_finite(), "{name}: {solver}");
        // Converged: residual ≤ tolerance, or stopped by the step test (counted).
        let by_step = solver["steps_converged_by_step_test"].as_u64().unwrap();
        assert!(worst <= tol || by_step > 0, "{name}: {solver}");
        assert_eq!(solver["halvings"], 0, "{name}");
        assert_eq!(solver["steps"], 15, "{name}");
        assert!(num(solver, "newton_iterations") >= 1.0, "{name}: {solver}");
        // metrics.csv: one row per step with the solver columns summing to the totals.
        let (header, rows) = metrics(&dir.join(&out));
        let col = |c: &str| header.iter().position(|h| h == c).unwrap();
        assert_eq!(rows.len(), 16, "{name}");
        let newton: f64 = rows.iter().map(|r| r[col("newton_iterations")]).sum();
        assert_eq!(newton, num(solver, "newton_iterations"), "{name}");
        assert!(rows.iter().flatten().all(|x| x.is_finite()), "{name}");
        report.push(format!(
            "{name}: {:.2} Newton/step, worst residual {worst:.2e}, {by_step} by step test",
            num(solver, "newton_iterations_per_step")
        ));
    }
    eprintln!("{}", report.join("\n"));
    assert!(failures.is_empty(), "failed:\n{}", failures.join("\n"));
}

const PLATE_IMPLICIT: &str = r#"name = "pi"
[mesh]
generator = "grid"
segments = 6
[material]
stretch = 10.0
bend = 1e-3
density = 0.1
[[pins]]
select = "boundary"
[[loads]]
kind = "gravity"
[[probes]]
name = "centre"
point = [0.5, 0.5]
[output]
every = 2
frames = "obj"
width = 32
height = 32
"#;

/// An implicit run's solver columns, summary totals and console line; a Newton failure ends
/// the run like other step errors (status, non-zero exit, earlier frames kept, none after).
#[test]
fn implicit_runs_report_the_solver_and_a_newton_failure_stops_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let text = format!(
        "{PLATE_IMPLICIT}[time]\nintegrator = \"implicit\"\nscheme = \"bdf2\"\ndt = 0.01\nduration = 0.06\n"
    );
    let o = run_scene_text(dir, "pi.toml", &text, &["--out", "ok"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("solver: implicit bdf2, membrane-cholesky:"),
        "{stdout}"
    );
    let s = summary(&dir.join("ok"));
    assert_eq!(
        (&s["status"], &s["integrator"], &s["scheme"], &s["adaptive"]),
        (
            &"ok".into(),
            &"implicit".into(),
            &"bdf2".into(),
            &false.into()
        )
    );
    assert!(s["critical_dt"].is_null());
    let solver = &s["solver"];
    assert_eq!(solver["steps"], 6);
    let (header, rows) = metrics(&dir.join("ok"));
    let fixed =
        "frame,step,time,kinetic,stretch,bend,coupling,gravity,total,max_displacement,max_speed";
    assert_eq!(
        header.join(","),
        format!("{fixed},solver_steps,newton_iterations,linear_iterations,force_evaluations,max_residual,halvings,load_steps,probe_centre_x,probe_centre_y,probe_centre_z")
    );
    assert_eq!(rows.len(), 4);
    let col = |c: &str| header.iter().position(|h| h == c).unwrap();
    assert_eq!(rows[0][col("solver_steps")], 0.0);
    assert!(rows[1..].iter().all(|r| r[col("solver_steps")] == 2.0));
    for (c, key) in [
        ("newton_iterations", "newton_iterations"),
        ("linear_iterations", "linear_iterations"),
        ("force_evaluations", "force_evaluations"),
    ] {
        let sum: f64 = rows.iter().map(|r| r[col(c)]).sum();
        assert_eq!(sum, num(solver, key), "{c}");
        assert!(sum >= 6.0, "{c}: {sum}");
    }
    let worst = rows
        .iter()
        .map(|r| r[col("max_residual")])
        .fold(0.0, f64::max);
    assert_eq!(worst, num(solver, "worst_residual"));
    // The plate sags under gravity.
    assert!(rows[3][col("probe_centre_z")] < 0.0);
    // An explicit run has no solver columns and a null solver.
    let explicit = format!("{PLATE_IMPLICIT}[time]\ndt = 1e-3\nduration = 0.004\n");
    let o = run_scene_text(dir, "pe.toml", &explicit, &["--out", "ex", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, _) = metrics(&dir.join("ex"));
    assert!(
        !header.iter().any(|h| h == "newton_iterations"),
        "{header:?}"
    );
    let s = summary(&dir.join("ex"));
    assert_eq!(
        (&s["integrator"], &s["solver"]),
        (&"explicit".into(), &Value::Null)
    );

    // One Newton iteration allowed with a residual tolerance no iterate meets: step 0 fails.
    let failing = format!(
        "{PLATE_IMPLICIT}[time]\nintegrator = \"implicit\"\ndt = 0.05\nduration = 0.5\n[time.newton]\nmax_iterations = 1\ntolerance = 1e-14\nstep_tolerance = 0.0\n"
    );
    let o = run_scene_text(dir, "pf.toml", &failing, &["--out", "fail", "-q"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    let s = summary(&dir.join("fail"));
    let status = s["status"].as_str().unwrap();
    assert!(
        status.contains("step 0 ")
            && status.contains("did not converge after 1 iterations")
            && status.contains("relative residual")
            && status.contains("time.adaptive = true"),
        "{status}"
    );
    assert!(
        err.contains("the run stopped") && err.contains(status),
        "{err}"
    );
    assert_eq!(s["steps"], 0);
    assert_eq!(s["frames"], 1);
    let (_, rows) = metrics(&dir.join("fail"));
    assert_eq!(rows.len(), 1);
    assert!(rows.iter().flatten().all(|x| x.is_finite()));
    assert!(dir.join("fail/frames/frame_00000.obj").is_file());
    assert!(!dir.join("fail/frames/frame_00001.obj").exists());
    // Adaptive halving does not rescue a one-iteration limit either, but it tries: halvings.
    let adaptive = failing.replace("dt = 0.05", "dt = 0.05\nadaptive = true");
    let o = run_scene_text(dir, "pa.toml", &adaptive, &["--out", "ad", "-q"]);
    assert!(!o.status.success());
    assert!(summary(&dir.join("ad"))["status"]
        .as_str()
        .unwrap()
        .contains("did not converge"));
}

/// `cosserat solve`: the static equilibrium at t = 0 into a run folder, and
/// `integrator = "static"` in `cosserat run` as a quasi-static sequence reaching the same state.
#[test]
fn solve_writes_the_static_equilibrium_and_static_runs_match_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    write_scene(dir, "plate.toml", PLATE_IMPLICIT);
    let o = cosserat(dir, &["solve", "plate.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("pi: ok")
            && stdout.contains("Newton iterations")
            && stdout.contains("probe centre"),
        "{stdout}"
    );
    let out = dir.join("runs/pi-static");
    for f in [
        "scene.toml",
        "summary.json",
        "metrics.csv",
        "frames/frame_00000.obj",
        "png/frame_00000.png",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert!(!out.join("frames/frame_00001.obj").exists());
    let s = summary(&out);
    assert_eq!(
        (&s["status"], &s["command"]),
        (&"ok".into(), &"solve".into())
    );
    assert_eq!(s["linear_solver"], "lagged-direct"); // the static default
    assert_eq!(s["converged"], true);
    let residuals: Vec<f64> = s["residuals"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_f64().unwrap())
        .collect();
    assert_eq!(residuals.len() as f64, num(&s, "iterations") + 1.0, "{s}");
    let tol = num(&s["newton"], "tolerance");
    assert!(
        *residuals.last().unwrap() <= tol || s["criterion"] == "step",
        "{s}"
    );
    assert!(num(&s, "load_steps") >= 1.0 && num(&s, "wall_seconds") >= 0.0);
    let w = s["probes"][0]["final_displacement"][2].as_f64().unwrap();
    assert!(w < 0.0, "{s}");
    assert!(num(&s["final_energy"], "total") < num(&s["initial_energy"], "total"));
    // The folder is not overwritten without --force.
    let o = cosserat(dir, &["solve", "plate.toml", "-q"]);
    assert!(!o.status.success() && stderr(&o).contains("--force"));
    // A quasi-static run: every step the equilibrium at its time (fixed loads: the same state).
    let text =
        format!("{PLATE_IMPLICIT}[time]\nintegrator = \"static\"\ndt = 0.1\nduration = 0.2\n");
    let o = run_scene_text(dir, "ps.toml", &text, &["--out", "qs", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let q = summary(&dir.join("qs"));
    assert_eq!(
        (&q["status"], &q["integrator"]),
        (&"ok".into(), &"static".into())
    );
    assert!(num(&q["solver"], "load_steps") >= 2.0);
    let wq = q["probes"][0]["final_displacement"][2].as_f64().unwrap();
    assert!((wq - w).abs() <= 1e-4 * w.abs(), "{wq} vs {w}");
    assert_eq!(num(&q, "final_max_speed"), 0.0);
}

/// `cosserat bench --integrator static --json --sizes 16,32 --steps 1`: both solvers at both
/// sizes reach the same plate (centre deflections equal to 1e-6 relative), the deflection is
/// within 1 % of Navier's series and its error falls by about 4× from 16 to 32 segments
/// (second order), and `lagged-direct` factors once per solve where `direct` factors per
/// iteration.
#[test]
fn static_bench_both_solvers_reach_the_navier_plate() {
    let tmp = tempfile::tempdir().unwrap();
    let o = cosserat(
        tmp.path(),
        &[
            "bench",
            "--integrator",
            "static",
            "--json",
            "--sizes",
            "16,32",
            "--steps",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["static"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "{v}");
    let linear: Vec<&str> = rows.iter().map(|r| r["linear"].as_str().unwrap()).collect();
    assert_eq!(
        linear,
        ["direct", "lagged-direct", "direct", "lagged-direct"]
    );
    for pair in rows.chunks(2) {
        let (a, b) = (
            num(&pair[0], "centre_deflection"),
            num(&pair[1], "centre_deflection"),
        );
        assert!(a > 0.0 && (a - b).abs() <= 1e-6 * a, "{a} vs {b}");
        assert_eq!(num(&pair[0], "newton"), num(&pair[0], "linear_iterations"));
        assert!(num(&pair[1], "solve_s") > 0.0 && num(&pair[1], "residual") < 1e-6);
    }
    let (e16, e32) = (num(&rows[0], "navier_error"), num(&rows[2], "navier_error"));
    assert!(e16 > 0.0 && e16 < 0.01, "{e16}");
    let order = (e16 / e32).log2();
    assert!((1.7..2.3).contains(&order), "order {order} ({e16}, {e32})");
}

/// `cosserat bench --integrator implicit --quick --json`: rows for both integrators with real
/// numbers.
#[test]
fn implicit_bench_quick_has_rows_and_iterations() {
    let tmp = tempfile::tempdir().unwrap();
    let bench = |threads: &str, extra: &[&str]| -> Vec<Value> {
        let mut args = vec![
            "bench",
            "--integrator",
            "implicit",
            "--quick",
            "--json",
            "--threads",
            threads,
        ];
        args.extend_from_slice(extra);
        let o = cosserat(tmp.path(), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: Value = serde_json::from_slice(&o.stdout).unwrap();
        v["implicit"].as_array().unwrap().clone()
    };
    let rows = bench("2", &[]);
    // 1 size × 1 fabric × 2 thread counts × (explicit + 1 rate).
    assert_eq!(rows.len(), 4, "{rows:?}");
    for r in &rows {
        assert_eq!(r["fabric"], "cotton");
        assert_eq!(r["vertices"], 81);
        for k in ["ms_per_step", "wall_per_simulated_second", "dt"] {
            let x = num(r, k);
            assert!(x.is_finite() && x > 0.0, "{k}: {r}");
        }
        if r["integrator"] == "implicit" {
            assert!((num(r, "dt") - 1.0 / 60.0).abs() < 1e-15);
            assert!(
                num(r, "newton_per_step") > 0.0 && num(r, "linear_per_step") > 0.0,
                "{r}"
            );
            let x = num(r, "speedup_vs_explicit");
            assert!(x.is_finite() && x > 0.0, "{r}");
        } else {
            assert_eq!(r["integrator"], "explicit");
            assert!(num(r, "dt") < 1.0 / 60.0 && num(r, "critical_dt") > num(r, "dt"));
            assert!(r["speedup_vs_explicit"].is_null());
        }
    }
    let threads: Vec<u64> = rows
        .iter()
        .map(|r| r["threads"].as_u64().unwrap())
        .collect();
    assert_eq!(threads, [1, 1, 2, 2]);
    assert!(rows
        .iter()
        .all(|r| r["measured_wall_per_simulated_second"].is_null()));
    // --whole-second: the implicit row times all 60 steps of one simulated second; their sum
    // is at least 30 × their median (half of them are at least the median).
    let rows = bench("1", &["--whole-second"]);
    assert_eq!(rows.len(), 2, "{rows:?}");
    let r = &rows[1];
    assert_eq!(r["integrator"], "implicit");
    assert_eq!(r["steps"], 60, "{r}");
    let measured = num(r, "measured_wall_per_simulated_second");
    assert!(
        measured.is_finite() && measured >= 30.0 * num(r, "ms_per_step") * 1e-3,
        "{r}"
    );
    assert!(rows[0]["measured_wall_per_simulated_second"].is_null());
}

/// A run with colliders, self-contact and `[drape]` audits every step into `contact.csv` and
/// `summary.json`: a flat square above a sphere (a few explicit steps, falling freely), then the
/// shadow of that square: DC = 1 within its stated error, and four folds (its corners).
#[test]
fn contact_runs_audit_every_step_and_measure_the_drape() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let text = r#"name = "audit"
[mesh]
generator = "grid"
segments = 8
[material]
stretch = 10.0
bend = 1e-4
density = 0.1
[[loads]]
kind = "gravity"
[[colliders]]
shape = "sphere"
center = [0.5, 0.5, -1.0]
radius = 0.5
[contact]
self = true
[drape]
pedestal_radius = 0.1
center = [0.5, 0.5]
[time]
dt = 0.0005
duration = 0.002
integrator = "implicit"
[output]
every = 1
frames = "none"
png = false
gif = false
"#;
    let o = run_scene_text(dir, "audit.toml", text, &["--out", "out", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&dir.join("out"));
    let c = &s["contact"];
    assert_eq!(c["colliders"], 1);
    assert_eq!(c["self_contact"], true);
    assert_eq!(c["audited_states"], 5, "{c}");
    assert_eq!(c["max_self_intersections"], 0);
    assert_eq!(c["max_penetrating_vertices"], 0);
    assert!(c["first_intersection"].is_null());
    // The nearest vertex is the centre, 0.5 m above the ball at t = 0, then falling.
    let min = num(c, "min_clearance");
    assert!(min < 0.5 - 0.002 && min > 0.49, "{c}");
    let csv = std::fs::read_to_string(dir.join("out/contact.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 6);
    let first: Vec<f64> = rows[1].split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(first[2], 0.0);
    assert!((first[3] - 0.498).abs() < 1e-12, "{}", rows[1]);
    let d = &s["drape"];
    let (dc, err) = (num(d, "coefficient"), num(d, "coefficient_error"));
    assert!((dc - 1.0).abs() <= err && err < 0.01, "{d}");
    assert_eq!(d["folds"], 4, "{d}");
    assert!((num(d, "specimen_area") - 1.0).abs() < 1e-12);
}

/// A moving collider in the pictures and in `animation.glb`: the sphere's node holds its
/// body-frame mesh (every vertex at its radius) and translation and rotation channels at the
/// frame times whose last key is the collider's pose at the last frame's time, c₀ + v t; the
/// PNG frames show it (shades of the sphere colour, which the same run without the collider
/// does not have).
#[test]
fn a_moving_collider_is_drawn_and_animated_in_the_gltf() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let scene = |collider: &str| {
        format!(
            r#"name = "moving"
[mesh]
generator = "grid"
segments = 4
[material]
density = 0.1
damping = 0.5
[[pins]]
select = "boundary"
{collider}
[time]
dt = 1e-3
duration = 0.02
[output]
every = 10
width = 96
height = 72
frames = "none"
gif = false
"#
        )
    };
    let sphere = r#"[[colliders]]
shape = "sphere"
center = [0.5, 0.5, -0.5]
radius = 0.3
velocity = [2.0, 0.0, -1.0]"#;
    let o = run_scene_text(dir, "moving.toml", &scene(sphere), &["--out", "out", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_scene_text(dir, "still.toml", &scene(""), &["--out", "bare", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = dir.join("out");
    let bytes = std::fs::read(out.join("animation.glb")).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).expect("a valid GLB");
    let blob = g.blob.as_deref().unwrap();
    let node = g
        .nodes()
        .find(|n| n.name() == Some("collider 0 (sphere)"))
        .expect("the sphere's node");
    let prim = node.mesh().unwrap().primitives().next().unwrap();
    for p in prim.reader(|_| Some(blob)).read_positions().unwrap() {
        let r = p.iter().map(|c| f64::from(*c).powi(2)).sum::<f64>().sqrt();
        assert!((r - 0.3).abs() < 1e-6, "body-frame vertex at radius {r}");
    }
    let (header, rows) = metrics(&out);
    let t = header.iter().position(|h| h == "time").unwrap();
    let last = rows.last().unwrap()[t];
    assert_eq!(rows.len(), 3);
    let anim = g.animations().next().unwrap();
    let mut seen = 0;
    for ch in anim
        .channels()
        .filter(|c| c.target().node().index() == node.index())
    {
        let rd = ch.reader(|_| Some(blob));
        let times: Vec<f32> = rd.read_inputs().unwrap().collect();
        assert_eq!(*times.last().unwrap(), last as f32);
        match rd.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Translations(it) => {
                let keys: Vec<[f32; 3]> = it.collect();
                // c(t) = c₀ + v t in the project's axes, written as glTF's (x, z, −y).
                let c = [0.5 + 2.0 * last, 0.5, -0.5 - 1.0 * last];
                assert_eq!(keys.len(), 3);
                assert_eq!(keys[2], [c[0] as f32, c[2] as f32, -c[1] as f32]);
                assert_eq!(keys[0], [0.5, -0.5, -0.5]);
                seen += 1;
            }
            gltf::animation::util::ReadOutputs::Rotations(it) => {
                let keys: Vec<[f32; 4]> = it.into_f32().collect();
                assert!(keys.iter().all(|q| *q == [0.0, 0.0, 0.0, 1.0]), "{keys:?}");
                seen += 1;
            }
            _ => panic!("unexpected channel on the sphere"),
        }
    }
    assert_eq!(seen, 2);
    // The pictures: shades of the sphere's colour with it, none without.
    let sphere_pixels = |folder: &str| {
        let img = image::open(dir.join(folder).join("png/frame_00002.png"))
            .unwrap()
            .to_rgb8();
        img.pixels()
            .filter(|p| {
                let k = f64::from(p.0[0]) / 204.0;
                k > 0.1
                    && (f64::from(p.0[1]) - 92.0 * k).abs() <= 2.5
                    && (f64::from(p.0[2]) - 64.0 * k).abs() <= 2.5
            })
            .count()
    };
    // The ball is under the sheet (its top 20 cm below), half hidden by the sheet and half
    // under the display floor: 92 of the 96 × 72 pixels show it when this test was written.
    let (with, without) = (sphere_pixels("out"), sphere_pixels("bare"));
    assert!(with > 40 && without == 0, "{with} vs {without}");
}

/// A small Cusick drape (the `cusick` scene's pedestal, clamp and contact on a 6-ring disc of
/// 15 cm, 0.2 s implicit at dt = 1/60) on the regular `disk` and on `irregular-disk` of the same
/// resolution: both have the same vertex count, run every step without an intersection or a
/// penetration, keep their clearance, and end partly draped (0 < DC < 1, the shadow smaller
/// than the specimen and larger than the pedestal).
#[test]
fn a_small_cusick_drape_runs_clear_on_the_regular_and_the_irregular_disc() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let show = cosserat(dir, &["scenes", "--show", "cusick"]);
    assert!(show.status.success(), "{}", stderr(&show));
    let base = String::from_utf8_lossy(&show.stdout).to_string();
    let mut vertices = Vec::new();
    for generator in ["disk", "irregular-disk"] {
        let mut t: toml::Table = toml::from_str(&base).unwrap();
        let mesh = t["mesh"].as_table_mut().unwrap();
        mesh.insert("generator".into(), toml::Value::String(generator.into()));
        mesh.insert("segments".into(), toml::Value::Integer(6));
        let time = t["time"].as_table_mut().unwrap();
        time.insert("duration".into(), toml::Value::Float(0.2));
        let output: toml::Table = toml::from_str(
            "every = 5\nframes = \"none\"\npng = false\ngif = false\ngltf = false\n",
        )
        .unwrap();
        t.insert("output".into(), toml::Value::Table(output));
        let text = toml::to_string(&t).unwrap();
        let out = format!("out-{generator}");
        let o = run_scene_text(
            dir,
            &format!("{generator}.toml"),
            &text,
            &["--out", &out, "-q"],
        );
        assert!(o.status.success(), "{generator}: {}", stderr(&o));
        let s = summary(&dir.join(&out));
        assert_eq!(s["status"], "ok", "{generator}");
        assert_eq!(s["steps"], 12, "{generator}");
        vertices.push(s["vertices"].clone());
        let c = &s["contact"];
        assert_eq!(c["audited_states"], 13, "{generator}: {c}");
        assert_eq!(c["max_self_intersections"], 0, "{generator}: {c}");
        assert_eq!(c["max_penetrating_vertices"], 0, "{generator}: {c}");
        assert!(num(c, "min_clearance") > 0.0, "{generator}: {c}");
        let d = &s["drape"];
        let dc = num(d, "coefficient");
        assert!(
            dc > 0.0 && dc < 1.0 - num(d, "coefficient_error"),
            "{generator}: {d}"
        );
        let shadow = num(d, "shadow_area");
        assert!(
            shadow < num(d, "specimen_area") && shadow > num(d, "pedestal_area"),
            "{d}"
        );
    }
    assert_eq!(vertices[0], vertices[1]);
    assert_eq!(vertices[0], 1 + 3 * 6 * 7);
}

/// `[[loads]] kind = "gravity", ramp = T`: a free sheet translates rigidly under a uniform
/// body force, so every vertex follows the integrator's own recurrence for the ramped
/// acceleration g ρ(t_k/T), set at each step's start t_k (ρ(τ) = 3τ² − 2τ³, then 1):
/// v_{k+1} = v_k + h g ρ(t_k/T), x_{k+1} = x_k + h v_{k+1}, for the explicit and the implicit
/// integrator. The sheet starts 1 m up, so that each change of gravity changes its potential
/// at rest (the energy guard counts that as the load's work, not as a blow-up). A static solve
/// takes the full gravity.
#[test]
fn a_gravity_ramp_brings_gravity_on_smoothly_and_a_static_solve_takes_it_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let (h, ramp, steps) = (1e-3, 0.05, 80u32);
    let rho = |t: f64| {
        let tau = (t / ramp).clamp(0.0, 1.0);
        tau * tau * (3.0 - 2.0 * tau)
    };
    let (mut x, mut v) = (0.0_f64, 0.0_f64);
    for k in 0..steps {
        v += h * -9.81 * rho(f64::from(k) * h);
        x += h * v;
    }
    let full = -9.81 * h * h * f64::from(steps * (steps + 1) / 2);
    for integrator in ["explicit", "implicit"] {
        let check = if integrator == "explicit" {
            "stability_check = false\n"
        } else {
            ""
        };
        let text = format!(
            "name = \"ramp\"\n[mesh]\ngenerator = \"grid\"\nsegments = 4\norigin = [0.0, 0.0, 1.0]\n\
             [material]\nstretch = 10.0\nbend = 1e-5\ndensity = 0.1\n\
             [[loads]]\nkind = \"gravity\"\nramp = {ramp}\n\
             [[probes]]\nname = \"c\"\npoint = [0.5, 0.5]\n\
             [time]\nintegrator = \"{integrator}\"\ndt = {h}\n{check}\
             [output]\nframes = \"none\"\npng = false\ngif = false\ngltf = false\n"
        );
        let out = format!("out-{integrator}");
        let steps = steps.to_string();
        let o = run_scene_text(
            dir,
            "ramp.toml",
            &text,
            &["--out", &out, "-q", "--steps", &steps],
        );
        assert!(o.status.success(), "{integrator}: {}", stderr(&o));
        let s = summary(&dir.join(&out));
        assert_eq!(s["status"], "ok");
        let z = s["probes"][0]["final_displacement"][2].as_f64().unwrap();
        // Explicit: round-off; implicit: its Newton tolerance (1e-4 of the residual).
        let tol = if integrator == "explicit" { 1e-9 } else { 1e-5 };
        assert!(
            (z - x).abs() <= tol * x.abs(),
            "{integrator}: {z} against {x}"
        );
        assert!(
            z > 0.5 * full,
            "the ramp has to hold the fall back: {z} against {full}"
        );
    }
    // `cosserat solve` of a pinned sheet: the same equilibrium with and without the ramp.
    let mut centre = Vec::new();
    for ramp in ["", "ramp = 0.5\n"] {
        let text = format!(
            "name = \"sag\"\n[mesh]\ngenerator = \"grid\"\nsegments = 8\n\
             [material]\nstretch = 10.0\nbend = 1e-3\ndensity = 0.1\n\
             [[pins]]\nselect = \"boundary\"\n\
             [[loads]]\nkind = \"gravity\"\n{ramp}\
             [[probes]]\nname = \"c\"\npoint = [0.5, 0.5]\n\
             [time]\nintegrator = \"static\"\n[output]\npng = false\n"
        );
        std::fs::write(dir.join("sag.toml"), text).unwrap();
        let o = cosserat(dir, &["solve", "sag.toml", "--out", "sag", "--force"]);
        assert!(o.status.success(), "{}", stderr(&o));
        centre.push(summary(&dir.join("sag"))["probes"][0]["final_displacement"][2].clone());
    }
    assert!(centre[0].as_f64().unwrap() < -1e-4);
    assert_eq!(centre[0], centre[1]);
}

/// A drape of a fabric preset that carries a measured Cusick drape coefficient (Büyükaslan
/// 2018: 36 cm specimens on an 18 cm disc) reports it under `drape.measured`, with the
/// difference only when the scene's specimen and disc are the measured ones, and not at all
/// once a constant of the fabric is overridden.
#[test]
fn a_drape_of_a_measured_fabric_reports_the_measured_coefficient_beside_its_own() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let show = cosserat(dir, &["scenes", "--show", "cusick"]);
    let base = String::from_utf8_lossy(&show.stdout).to_string();
    let cases = [
        ("measured", 0.18, None),
        ("smaller", 0.15, None),
        ("stiffer", 0.18, Some(2.0e-6)),
    ];
    for (name, radius, bend) in cases {
        let mut t: toml::Table = toml::from_str(&base).unwrap();
        let mesh = t["mesh"].as_table_mut().unwrap();
        mesh.insert("segments".into(), toml::Value::Integer(6));
        mesh.insert("radius".into(), toml::Value::Float(radius));
        let material = t["material"].as_table_mut().unwrap();
        material.insert(
            "preset".into(),
            toml::Value::String("cotton-plain-f2".into()),
        );
        if let Some(b) = bend {
            material.insert("bend_warp".into(), toml::Value::Float(b));
        }
        let output: toml::Table =
            toml::from_str("frames = \"none\"\npng = false\ngif = false\ngltf = false\n").unwrap();
        t.insert("output".into(), toml::Value::Table(output));
        let out = format!("out-{name}");
        let o = run_scene_text(
            dir,
            &format!("{name}.toml"),
            &toml::to_string(&t).unwrap(),
            &["--out", &out, "-q", "--steps", "1"],
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let d = &summary(&dir.join(&out))["drape"];
        let m = &d["measured"];
        match name {
            "measured" => {
                assert_eq!(m["preset"], "cotton-plain-f2", "{d}");
                assert_eq!(m["coefficient"], 0.344);
                assert_eq!(m["same_geometry"], true);
                assert_eq!(num(m, "difference"), num(d, "coefficient") - 0.344);
            }
            "smaller" => {
                assert_eq!(m["same_geometry"], false, "{d}");
                assert!(m["difference"].is_null());
            }
            _ => assert!(m.is_null(), "{d}"),
        }
    }
}

/// The static wrinkling scenes (issue #15), at a coarser mesh (h = 2 cm, 1071 vertices): the
/// one static solve converges to a minimum (relative residual ≤ 1e-6), and the seeded
/// perturbation (|z| ≤ 2 µm) has grown into wrinkles: max |z| over 100× the perturbation, and in
/// `wrinkle-stretch` the material line X = L/2 across the width crosses z = 0 at least 4 times
/// between lobes of 5 % of its largest |z|.
#[test]
fn the_wrinkle_scenes_wrinkle() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    for name in common::names::STATIC_SCENES {
        let show = cosserat(dir, &["scenes", "--show", name]);
        assert!(show.status.success(), "{}", stderr(&show));
        let mut t: toml::Table = toml::from_str(&String::from_utf8_lossy(&show.stdout)).unwrap();
        let mesh = t["mesh"].as_table_mut().unwrap();
        mesh.insert("segments".into(), toml::Value::Integer(50));
        mesh.insert("segments_v".into(), toml::Value::Integer(20));
        let out = format!("out-{name}");
        let o = run_scene_text(
            dir,
            &format!("{name}.toml"),
            &toml::to_string(&t).unwrap(),
            &["--out", &out, "-q"],
        );
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let s = summary(&dir.join(&out));
        assert_eq!(s["status"], "ok", "{name}");
        assert_eq!(s["integrator"], "static", "{name}");
        let worst = num(&s["solver"], "worst_residual");
        assert!(worst <= 1e-6, "{name}: {}", s["solver"]);
        let ply = std::fs::read(dir.join(&out).join("frames/frame_00001.ply")).unwrap();
        let v = ply_vertex_doubles(&ply);
        let (x, y, z) = (&v["x"], &v["y"], &v["z"]);
        let zmax = z.iter().fold(0.0_f64, |m, z| m.max(z.abs()));
        assert!(zmax > 100.0 * 2e-6, "{name}: max |z| = {zmax:e}");
        if name == "wrinkle-stretch" {
            // The rest column X = 0.5 sits at x ≈ 0.55 after the 10 % stretch; its neighbours
            // (X = 0.48, 0.52) at about 0.528 and 0.572.
            let mut column: Vec<(f64, f64)> = (0..x.len())
                .filter(|&i| (x[i] - 0.55).abs() < 0.011)
                .map(|i| (y[i], z[i]))
                .collect();
            assert_eq!(column.len(), 21, "{name}");
            column.sort_by(|a, b| a.0.total_cmp(&b.0));
            let cmax = column.iter().fold(0.0_f64, |m, p| m.max(p.1.abs()));
            let signs: Vec<f64> = column
                .iter()
                .filter(|p| p.1.abs() >= 0.05 * cmax)
                .map(|p| p.1.signum())
                .collect();
            let crossings = signs.windows(2).filter(|w| w[0] != w[1]).count();
            assert!(crossings >= 4, "{name}: {crossings} crossings, {column:?}");
        }
    }
}

/// The fold barrier in a scene (`[material] fold_barrier`, docs/method.md §3.5): an 8 × 8
/// sheet that starts folded by 150° along x = 1/2 (x ↦ 1/2 + (x − 1/2) cos 150°, z = (x − 1/2)
/// sin 150° beyond it; its cells there at det a/det A ≈ 0.07 < ρ₀ = 1/4), one implicit step. By default the barrier is on, written out resolved, acts on the
/// fold's 9 vertices and has a positive energy in `final_energy.fold`; with `fold_barrier =
/// false` it is off, acts nowhere and its energy is 0.
#[test]
fn the_fold_barrier_acts_on_a_folded_sheet_unless_the_scene_turns_it_off() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let scene = |extra: &str| {
        format!(
            "[mesh]\ngenerator = \"grid\"\nsegments = 8\n[material]\nstretch = 1.0\nbend = 0.01\n{extra}\
             [initial]\nposition = [\"x - 1.8660254037844386 * max(x - 0.5, 0)\", \"y\", \
             \"0.5 * max(x - 0.5, 0)\"]\n\
             [time]\nintegrator = \"implicit\"\ndt = 0.001\nduration = 0.001\n\
             [output]\nevery = 1\nframes = \"none\"\npng = false\ngif = false\n"
        )
    };
    let on = run_scene_text(dir, "on.toml", &scene(""), &["--out", "on", "-q"]);
    assert!(on.status.success(), "{}", stderr(&on));
    let s = summary(&dir.join("on"));
    assert_eq!(s["status"], "ok");
    assert_eq!(s["fold_barrier"]["on"], true);
    assert_eq!(
        s["fold_barrier"]["max_vertices"], 9,
        "{}",
        s["fold_barrier"]
    );
    assert!(num(&s["final_energy"], "fold") > 0.0);
    let resolved = std::fs::read_to_string(dir.join("on/scene.toml")).unwrap();
    assert!(resolved.contains("fold_barrier = true"), "{resolved}");
    let off = run_scene_text(
        dir,
        "off.toml",
        &scene("fold_barrier = false\n"),
        &["--out", "off", "-q"],
    );
    assert!(off.status.success(), "{}", stderr(&off));
    let s = summary(&dir.join("off"));
    assert_eq!(s["fold_barrier"]["on"], false);
    assert_eq!(s["fold_barrier"]["max_vertices"], 0);
    assert_eq!(num(&s["final_energy"], "fold"), 0.0);
}

/// The jet membrane in a scene (`[material] membrane = "jet"`, `membrane_faces`,
/// docs/method.md §3.6): a free 8 × 8 sheet started uniformly stretched (x ↦ 1.1 x,
/// y ↦ 0.95 y) has after one step of 1 ns the stretching energy of the P1 faces' run (both
/// exact, A W(ε), for any face share), summary.json names the rule and its share, the
/// resolved scene.toml keeps the keys, and bad values are refused with their key path.
#[test]
fn a_scene_chooses_the_jet_membrane_and_bad_membrane_keys_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let scene = |extra: &str| {
        format!(
            "[mesh]\ngenerator = \"grid\"\nsegments = 8\n[material]\nstretch = 2.0\nbend = 0.001\n{extra}\
             [initial]\nposition = [\"1.1 * x\", \"0.95 * y\", \"0\"]\n\
             [time]\ndt = 1e-9\nduration = 1e-9\n\
             [output]\nevery = 1\nframes = \"none\"\npng = false\ngif = false\n"
        )
    };
    let mut stretch = Vec::new();
    for (name, extra, rule, share) in [
        ("faces", "", "faces", 1.0),
        ("jet", "membrane = \"jet\"\n", "jet", 0.0),
        (
            "half",
            "membrane = \"jet\"\nmembrane_faces = 0.5\n",
            "jet",
            0.5,
        ),
    ] {
        let o = run_scene_text(
            dir,
            &format!("{name}.toml"),
            &scene(extra),
            &["--out", name, "-q"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let s = summary(&dir.join(name));
        assert_eq!(s["status"], "ok");
        assert_eq!(s["membrane"]["rule"], rule, "{}", s["membrane"]);
        assert_eq!(num(&s["membrane"], "faces"), share);
        stretch.push(num(&s["final_energy"], "stretch"));
        let resolved = std::fs::read_to_string(dir.join(name).join("scene.toml")).unwrap();
        if rule == "jet" {
            assert!(resolved.contains("membrane = \"jet\""), "{resolved}");
        }
    }
    // ε = diag(0.105, −0.04875), W = ½ζ(tr² ε + 2 ε:ε), area 1.
    let (e00, e11): (f64, f64) = (0.105, -0.04875);
    let w = (e00 + e11).powi(2) + 2.0 * (e00 * e00 + e11 * e11);
    for e in &stretch {
        assert!((e / w - 1.0).abs() < 1e-9, "{stretch:?} vs {w}");
    }
    for (extra, want) in [
        (
            "membrane = \"p2\"\n",
            "material.membrane: unknown membrane \"p2\"",
        ),
        (
            "membrane = \"jet\"\nmembrane_faces = 1.0\n",
            "material.membrane_faces: 1 is outside [0, 1)",
        ),
        (
            "membrane_faces = 0.1\n",
            "material.membrane_faces: applies only with membrane = \"jet\"",
        ),
        (
            "membrane = \"jet\"\nmembrane_faces = nan\n",
            "material.membrane_faces: must be a finite number, got NaN",
        ),
    ] {
        refused(dir, &scene(extra), want);
    }
    assert!(!dir.join("never").exists());
}

/// `kind = "air"`: a free sheet (1 m², μ = 1 kg/m²) falling in still air ends at the flat
/// plate's terminal speed √(2μg/(ρC_N)) (final_max_speed, and ½Mv² as the kinetic energy); the
/// resolved scene writes the air's defaults; bad air keys are refused with their key path.
#[test]
fn a_sheet_falls_at_the_terminal_speed_in_air_and_bad_air_keys_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let scene = |air: &str| {
        format!(
            "[mesh]\ngenerator = \"grid\"\nsegments = 6\n[material]\nstretch = 2.0\nbend = 0.001\ndensity = 1.0\n\
             [[loads]]\nkind = \"gravity\"\n[[loads]]\nkind = \"air\"\n{air}\
             [time]\nintegrator = \"implicit\"\ndt = 0.016666666666666666\nduration = 6.0\n\
             [time.newton]\ntolerance = 1e-10\n\
             [output]\nevery = 60\nframes = \"none\"\npng = false\ngif = false\n"
        )
    };
    let o = run_scene_text(dir, "fall.toml", &scene(""), &["--out", "fall", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.join("fall"));
    assert_eq!(s["status"], "ok");
    let vt = (2.0 * 1.0 * 9.81 / (1.2 * 1.17_f64)).sqrt();
    let v = num(&s, "final_max_speed");
    assert!((v / vt - 1.0).abs() < 1e-7, "{v} vs {vt}");
    let ke = num(&s, "final_kinetic_energy");
    assert!((ke / (0.5 * vt * vt) - 1.0).abs() < 1e-6, "{ke}");
    let resolved = std::fs::read_to_string(dir.join("fall").join("scene.toml")).unwrap();
    for key in [
        "density = 1.2",
        "normal = 1.17",
        "friction = 0.01",
        "turbulence_modes = 24",
    ] {
        assert!(resolved.contains(key), "`{key}` not in {resolved}");
    }
    for (air, want) in [
        (
            "turbulence = 0.1\n",
            "loads[1].turbulence: turbulence is carried by the mean wind",
        ),
        (
            "velocity = [5.0, 0.0, 0.0]\nturbulence = 0.1\nturbulence_modes = 0\n",
            "loads[1].turbulence_modes: 0 modes: give 1 to 256",
        ),
        ("density = -1.0\n", "loads[1].density"),
        (
            "normal = nan\n",
            "loads[1].normal: must be a finite number, got NaN",
        ),
        ("velocity = [inf, 0.0, 0.0]\n", "loads[1].velocity"),
        (
            "drag = 0.3\n",
            "loads[1].drag: unknown key `drag` (line 12, column 1)",
        ),
    ] {
        refused(dir, &scene(air), want);
    }
    assert!(!dir.join("never").exists());
}

/// `cosserat wrinkles --starts --quick --membrane jet` (the shear case on 2 cm edges, grid and
/// irregular mesh, seeds 1 and 2): every start reaches a wrinkled minimum (relative residual
/// ≤ 1e-6, amplitude over 10× the perturbation's 2 µm, crests within 5° of 45°); the CSV has one
/// row per start; the summary names, per mesh, the start of least E_h, and its λ apart is the
/// two λ's ratio. The minima of one mesh differ in E_h by less than 0.1 % (neighbouring
/// patterns of one sheet), and the two meshes' energies agree within 3 %. A bad `--edges` is
/// refused with the flag and the range named, and `--edge` beside `--starts` is refused.
#[test]
fn wrinkles_starts_ranks_the_minima_of_each_mesh_by_energy() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let o = cosserat(
        dir,
        &[
            "wrinkles",
            "--starts",
            "--quick",
            "--membrane",
            "jet",
            "--json",
            "--out",
            "st",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let starts = v["starts"].as_array().unwrap();
    assert_eq!(starts.len(), 4, "{v}");
    let csv = std::fs::read_to_string(dir.join("st/starts.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    let mut energy = std::collections::BTreeMap::<(String, u64), f64>::new();
    for s in starts {
        let r = &s["result"];
        assert!(num(r, "residual") <= 1e-6, "{s}");
        assert!(num(r, "amplitude_m") > 10.0 * 2e-6, "{s}");
        assert!((num(r, "angle_deg") - 45.0).abs() < 5.0, "{s}");
        let e = num(r, "energy_j");
        assert!(e.is_finite() && e > 0.0, "{s}");
        let mesh = s["mesh"].as_str().unwrap().to_string();
        energy.insert((mesh, s["seed"].as_u64().unwrap()), e);
    }
    let lowest = &v["lowest"].as_array().unwrap()[0];
    assert_eq!(num(lowest, "edge_m"), 0.02);
    let mut least = Vec::new();
    for mesh in ["grid", "irregular"] {
        let of: Vec<(u64, f64)> = energy
            .iter()
            .filter(|((m, _), _)| m == mesh)
            .map(|((_, s), e)| (*s, *e))
            .collect();
        let (seed, e) = of
            .iter()
            .copied()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        assert_eq!(
            lowest[mesh]["seed"].as_u64(),
            Some(seed),
            "{mesh}: {lowest}"
        );
        assert_eq!(num(&lowest[mesh], "energy_j"), e, "{mesh}");
        let spread = of.iter().map(|x| x.1).fold(0.0_f64, f64::max) / e - 1.0;
        assert!(spread < 1e-3, "{mesh}: energies {of:?}");
        least.push((num(&lowest[mesh], "wavelength_m"), e));
    }
    let apart = num(lowest, "wavelength_apart");
    assert!(
        (apart - (least[1].0 / least[0].0 - 1.0)).abs() < 1e-12,
        "{lowest}"
    );
    assert!((least[1].1 / least[0].1 - 1.0).abs() < 0.03, "{least:?}");
    let bad = cosserat(
        dir,
        &["wrinkles", "--starts", "--edges", "0.5", "--out", "bad"],
    );
    assert!(!bad.status.success());
    let err = stderr(&bad);
    assert!(err.contains("--edges 0.5") && err.contains("0.1"), "{err}");
    // `--edge` (the study's) does not apply to the starts: refused, not ignored.
    let both = cosserat(
        dir,
        &["wrinkles", "--starts", "--edge", "0.01", "--out", "both"],
    );
    assert!(!both.status.success());
    let err = stderr(&both);
    assert!(err.contains("--edge") && err.contains("--starts"), "{err}");
    assert!(!dir.join("both").exists());
}
