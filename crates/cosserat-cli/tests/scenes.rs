//! Scene files: schema rejections with their key paths, vertex selections on a known grid,
//! and every built-in scene parsing, resolving, and round-tripping through its resolved TOML.
//!
//! The CLI has no library target, so the scene module (and the loader it uses for mesh files)
//! is compiled into this test binary directly.
#![allow(dead_code, unused_imports)]

#[path = "../src/input/mod.rs"]
mod input;
#[path = "common/names.rs"]
mod names;
#[path = "../src/scenes/mod.rs"]
mod scenes;

use std::path::Path;

use scenes::error::SceneErrorKind;
use scenes::{parse_scene, Overrides, BUILTINS};

/// Parses and resolves `text`; the error's `PATH: MESSAGE` text.
fn reject(text: &str) -> (SceneErrorKind, String, String) {
    let r = parse_scene(text).and_then(|s| s.resolve(Path::new("."), "t", &Overrides::default()));
    match r {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => (e.kind, e.path.clone(), e.to_string()),
    }
}

/// Asserts that each scene text is rejected with a message starting with its `PATH: MESSAGE`.
fn expect_rejections(cases: &[(String, &str)]) {
    for (text, want) in cases {
        let (_, _, msg) = reject(text);
        assert!(msg.starts_with(want), "want `{want}`, got `{msg}`");
    }
}

const GRID: &str = "[mesh]\ngenerator = \"grid\"\nsegments = 4\n";

#[test]
fn unknown_keys_are_rejected_with_their_path() {
    let cases = [
        (format!("{GRID}[material]\ndensty = 1.0\n"), "material.densty"),
        (format!("{GRID}colour = 3\n"), "mesh.colour"),
        ("naem = \"x\"\n[mesh]\ngenerator = \"grid\"\n".to_string(), "naem"),
        (
            format!("{GRID}[[pins]]\nselect = \"edge\"\nedge = \"top\"\n[[pins]]\nselect = \"edge\"\nedge = \"left\"\nmotion = {{ kind = \"sinusoidal\", amplitude = [0, 0, 1], frequency = 1.0, phase = 2.0 }}\n"),
            "pins[1].motion.phase",
        ),
        (format!("{GRID}[[loads]]\nkind = \"gravity\"\nacceleration = [0, 0, -1]\n"), "loads[0].acceleration"),
        (format!("{GRID}[output]\nfps = 3\n"), "output.fps"),
    ];
    for (text, path) in cases {
        let (kind, p, msg) = reject(&text);
        assert_eq!(kind, SceneErrorKind::UnknownKey, "{msg}");
        assert_eq!(p, path, "{msg}");
        let key = path.rsplit('.').next().unwrap();
        assert!(
            msg.contains(&format!("unknown key `{key}`")) && msg.contains("expected"),
            "{msg}"
        );
    }
}

#[test]
fn non_finite_and_out_of_range_values_name_their_key() {
    let cases = [
        (format!("{GRID}[material]\ndensity = nan\n"), "material.density: must be a finite number, got NaN"),
        (format!("{GRID}[material]\ndensity = -1.0\n"), "material.density: must be > 0, got -1"),
        (format!("{GRID}[material]\ndamping = -inf\n"), "material.damping: must be a finite number, got -inf"),
        (format!("{GRID}[material]\nstretch = 0.0\n"), "material.stretch: must be > 0, got 0"),
        (format!("{GRID}[material]\ncoupling = 0.5\n"), "material.coupling: "),
        (format!("{GRID}[time]\ndt = inf\n"), "time.dt: must be a finite number, got inf"),
        (format!("{GRID}[time]\nduration = -2.0\n"), "time.duration: must be > 0, got -2"),
        (format!("{GRID}size = [1.0, nan]\n"), "mesh.size[1]: must be a finite number, got NaN"),
        (format!("{GRID}[[loads]]\nkind = \"region\"\ncenter = [0.5, 0.5]\nradius = 0.3\nforce = [0.0, nan, 0.0]\n"), "loads[0].force[1]: must be a finite number"),
        (format!("{GRID}[[loads]]\nkind = \"wind\"\nvelocity = [1, 0, 0]\ndrag = -0.1\n"), "loads[0].drag: must be ≥ 0, got -0.1"),
        (format!("{GRID}[[pins]]\nselect = \"boundary\"\nmotion = {{ kind = \"linear\", velocity = [0, inf, 0] }}\n"), "pins[0].motion.velocity[1]: must be a finite number, got inf"),
        (format!("{GRID}[output]\nwidth = 2\n"), "output.width: must be in 16..=4096"),
        (format!("{GRID}[output]\nevery = 2\ninterval = 0.1\n"), "output: give `interval`"),
        ("[mesh]\ngenerator = \"grid\"\nsegments = -3\n".to_string(), "mesh.segments: invalid value: integer `-3`"),
        ("[mesh]\ngenerator = \"grid\"\nsegments = 0\n".to_string(), "mesh.segments: must be in 1..=400, got 0"),
        ("[mesh]\ngenerator = \"sphere\"\n".to_string(), "mesh.generator: unknown variant `sphere`"),
        ("[mesh]\ngenerator = \"grid\"\nradius = 2.0\n".to_string(), "mesh.radius: does not apply to generator `grid`"),
        (format!("{GRID}[time]\nstability_check = false\n"), "time.dt: required when time.stability_check = false"),
    ];
    expect_rejections(&cases);
}

#[test]
fn a_bad_material_bend_is_reported_under_material_bend() {
    // bend = 0 makes the preset's coupling φ = 1e-6 indefinite: the key written is `bend`.
    for text in ["bend = 0.0", "bend = -1.0", "bend = nan"] {
        let (kind, path, msg) = reject(&format!("{GRID}[material]\n{text}\n"));
        assert_eq!(
            (kind, path.as_str()),
            (SceneErrorKind::Invalid, "material.bend"),
            "{msg}"
        );
    }
    // An explicit coupling is still blamed on itself.
    let (_, path, msg) = reject(&format!("{GRID}[material]\nbend = 0.0\ncoupling = 1e-3\n"));
    assert_eq!(path, "material.coupling", "{msg}");
}

#[test]
fn mesh_files_are_checked() {
    let (kind, path, msg) = reject("[mesh]\nfile = \"no/such/sheet.obj\"\n");
    assert_eq!(
        (kind, path.as_str()),
        (SceneErrorKind::MeshFile, "mesh.file")
    );
    assert!(msg.contains("`no/such/sheet.obj` not found"), "{msg}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap();
    // A 5 × 5-segment grid, bent into a quarter cylinder of radius 1 (so no (u, v) chart).
    let mut obj = String::new();
    for j in 0..6 {
        for i in 0..6 {
            let a = std::f64::consts::FRAC_PI_2 * f64::from(i) / 5.0;
            obj += &format!("v {} {} {}\n", a.sin(), f64::from(j) / 5.0, 1.0 - a.cos());
        }
    }
    for j in 0..5 {
        for i in 0..5 {
            let v = |i: u32, j: u32| j * 6 + i + 1;
            obj += &format!("f {} {} {}\n", v(i, j), v(i + 1, j), v(i + 1, j + 1));
            obj += &format!("f {} {} {}\n", v(i, j), v(i + 1, j + 1), v(i, j + 1));
        }
    }
    std::fs::write(dir.path().join("ok.obj"), obj).unwrap();
    let s = parse_scene("[mesh]\nfile = \"bad.obj\"\n").unwrap();
    let e = s
        .resolve(dir.path(), "t", &Overrides::default())
        .unwrap_err();
    assert_eq!(
        (e.kind, e.path.as_str()),
        (SceneErrorKind::MeshFile, "mesh.file")
    );
    assert!(e.message.contains("bad.obj"), "{e}");
    // A valid file without texture coordinates resolves with tangent charts; `uv` is refused.
    let s = parse_scene("[mesh]\nfile = \"ok.obj\"\n[time]\ndt = 1e-4\n").unwrap();
    let r = s.resolve(dir.path(), "t", &Overrides::default()).unwrap();
    assert_eq!(r.sim.n_vertices(), 36);
    assert_eq!(r.scene.mesh.chart, Some(scenes::schema::ChartKind::Auto));
    let s = parse_scene("[mesh]\nfile = \"ok.obj\"\nchart = \"uv\"\n").unwrap();
    let e = s
        .resolve(dir.path(), "t", &Overrides::default())
        .unwrap_err();
    assert_eq!(e.path, "mesh.chart", "{e}");
}

#[test]
fn bad_pin_selections_name_the_selector() {
    let cases = [
        (format!("{GRID}[[pins]]\nselect = \"middle\"\n"), "pins[0].select: unknown variant `middle`"),
        (format!("{GRID}[[pins]]\nselect = \"edge\"\n"), "pins[0].edge: required for select = \"edge\""),
        (format!("{GRID}[[pins]]\nselect = \"corners\"\n"), "pins[0].which: required for select = \"corners\""),
        (format!("{GRID}[[pins]]\nselect = \"edge\"\nedge = \"top\"\nwhich = [\"top-left\"]\n"), "pins[0].which: unknown key `which`"),
        (format!("{GRID}[[pins]]\nselect = \"predicate\"\nexpr = \"x < 0.1 && q > 1\"\n"), "pins[0].expr: `x < 0.1 && q > 1`: column 12: unknown name `q`"),
        (format!("{GRID}[[pins]]\nselect = \"predicate\"\nexpr = \"x < -5\"\n"), "pins[0].select: `predicate `x < -5`` selects no vertex"),
        (format!("{GRID}[[pins]]\nselect = \"indices\"\nindices = [0, 3, 99]\n"), "pins[0].indices[2]: vertex 99 is out of range (the mesh has 25 vertices"),
        (format!("{GRID}[[pins]]\nselect = \"boundary\"\n[[pins]]\nselect = \"corners\"\nwhich = [\"top-left\"]\n"), "pins[1]: vertex 20 (selected by `corners top-left`) is already pinned by pins[0]"),
        (format!("{GRID}[[pins]]\nselect = \"boundary\"\nmotion = {{ kind = \"rotation\", center = [0, 0, 0], axis = [0, 0, 0], angular_velocity = 1.0 }}\n"), "pins[0].motion.axis: must be non-zero"),
        (format!("{GRID}[[pins]]\nselect = \"boundary\"\nclamp = true\nmotion = {{ kind = \"rotation\", center = [0, 0, 0], axis = [0, 0, 1], angular_velocity = 1.0 }}\n"), "pins[0].clamp: a clamped group holds its rest slope and cannot rotate"),
        (format!("{GRID}[[pins]]\nselect = \"boundary\"\nclamp = 1\n"), "pins[0].clamp: invalid type"),
    ];
    expect_rejections(&cases);
}

/// `clamp = true` reaches the library's pin group; the default is false, written out in the
/// resolved scene.
#[test]
fn clamp_is_resolved_onto_the_pin_group() {
    let resolve = |extra: &str| {
        parse_scene(&format!("{GRID}[[pins]]\nselect = \"boundary\"\n{extra}"))
            .unwrap()
            .resolve(Path::new("."), "t", &Overrides::default())
            .unwrap()
    };
    assert!(resolve("clamp = true\n").sim.pins()[0].clamp);
    let r = resolve("");
    assert!(!r.sim.pins()[0].clamp);
    assert_eq!(r.scene.pins[0].clamp, Some(false));
}

#[test]
fn selections_pick_the_expected_vertices_of_a_4x4_grid() {
    // Vertex (i, j) of the 4×4 grid is j·5 + i at (i/4, j/4).
    let text = format!(
        "{GRID}[[pins]]\nselect = \"corners\"\nwhich = [\"top-left\", \"bottom-right\"]\n\
         [[pins]]\nselect = \"predicate\"\nexpr = \"u > 0.6 && v > 0.3 && v < 0.8\"\n\
         [[pins]]\nselect = \"predicate\"\nexpr = \"u < 0.3 && v < 0.3\"\n\
         [[pins]]\nselect = \"indices\"\nindices = [12, 12, 7]\n\
         [[loads]]\nkind = \"region\"\ncenter = [0.5, 0.75]\nradius = 0.26\nforce = [0, 0, 1]\nend = 1.0\n"
    );
    let r = parse_scene(&text)
        .unwrap()
        .resolve(Path::new("."), "t", &Overrides::default())
        .unwrap();
    let ids = |k: usize| -> Vec<u32> { r.sim.pins()[k].vertices.iter().map(|v| v.0).collect() };
    assert_eq!(ids(0), vec![4, 20]);
    assert_eq!(ids(1), vec![13, 14, 18, 19]);
    assert_eq!(ids(2), vec![0, 1, 5, 6]);
    assert_eq!(ids(3), vec![7, 12]);
    match &r.sim.loads()[0] {
        cosserat::sim::Load::Region { vertices, end, .. } => {
            let v: Vec<u32> = vertices.iter().map(|v| v.0).collect();
            assert_eq!(v, vec![12, 16, 17, 18, 22]);
            assert_eq!(*end, 1.0);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        r.sim.pins()[0].name,
        "pins[0] (corners top-left, bottom-right)"
    );
    let r = parse_scene(&format!(
        "{GRID}[[pins]]\nselect = \"edge\"\nedge = \"right\"\n"
    ))
    .unwrap()
    .resolve(Path::new("."), "t", &Overrides::default())
    .unwrap();
    let v: Vec<u32> = r.sim.pins()[0].vertices.iter().map(|v| v.0).collect();
    assert_eq!(v, vec![4, 9, 14, 19, 24]);
    assert_eq!(r.sim.pins()[0].name, "pins[0] (edge right)");
}

#[test]
fn defaults_are_filled_in_and_steps_follow_duration_over_dt() {
    let r = parse_scene(&format!("{GRID}[time]\ndt = 1e-3\nduration = 0.25\n"))
        .unwrap()
        .resolve(Path::new("."), "tiny", &Overrides::default())
        .unwrap();
    assert_eq!(r.steps, 250);
    assert_eq!(r.name, "tiny");
    let s = &r.scene;
    assert_eq!(s.material.density, Some(1.0));
    assert_eq!(s.material.damping, Some(0.0));
    assert_eq!(s.material.stretch, Some(0.1));
    assert_eq!(s.output.every, Some(4)); // round(0.25 / 60 / 1e-3)
    assert_eq!(s.output.width, Some(480));
    assert_eq!(s.time.stability_check, Some(true));
    // Overrides.
    let o = Overrides {
        steps: Some(7),
        ..Overrides::default()
    };
    let r2 = parse_scene(&format!("{GRID}[time]\ndt = 1e-3\n"))
        .unwrap()
        .resolve(Path::new("."), "t", &o)
        .unwrap();
    assert_eq!(r2.steps, 7);
    assert!((r2.scene.time.duration.unwrap() - 7e-3).abs() < 1e-15);
    // dt left out: half the critical estimate, rounded down to a round number.
    let r3 = parse_scene(GRID)
        .unwrap()
        .resolve(Path::new("."), "t", &Overrides::default())
        .unwrap();
    let (dt, crit) = (r3.sim.dt(), r3.sim.critical_dt().unwrap());
    assert!(
        dt <= 0.5 * crit && dt > 0.5 / 1.5 * crit,
        "dt {dt}, critical {crit}"
    );
    let mantissa = dt / 10f64.powf(dt.log10().floor());
    assert!(
        cosserat::sim::NICE_MANTISSAS
            .iter()
            .any(|m| (mantissa - m).abs() < 1e-9),
        "{dt}"
    );
    // A dt above the stable estimate is refused at time.dt unless sub-stepping.
    let text = format!("{GRID}[material]\ndensity = 1e-4\n[time]\ndt = 0.5\n");
    let (kind, path, msg) = reject(&text);
    assert_eq!((kind, path.as_str()), (SceneErrorKind::Setup, "time.dt"));
    assert!(msg.contains("exceeds the stable limit"), "{msg}");
    let r4 = parse_scene(&format!("{text}substep = true\n"))
        .unwrap()
        .resolve(Path::new("."), "t", &Overrides::default())
        .unwrap();
    assert!(r4.sim.substeps() > 1);
}

#[test]
fn every_builtin_parses_resolves_and_round_trips() {
    let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
    assert_eq!(names, names::BUILTIN_SCENES);
    for b in BUILTINS {
        let s = parse_scene(b.toml).unwrap_or_else(|e| panic!("{}: {e}", b.name));
        assert_eq!(s.name.as_deref(), Some(b.name));
        assert!(!b.about().is_empty(), "{} has no description", b.name);
        let r = s
            .resolve(Path::new("."), b.name, &Overrides::default())
            .unwrap_or_else(|e| panic!("{}: {e}", b.name));
        if names::STATIC_SCENES.contains(&b.name) {
            // One static solve (the equilibrium of the loaded sheet).
            assert_eq!(r.steps, 1, "{}", b.name);
            assert_eq!(r.sim.integrator().name(), "static", "{}", b.name);
        } else {
            assert!(r.steps >= 100, "{}: {} steps", b.name, r.steps);
        }
        match r.sim.critical_dt() {
            Some(critical) => assert!(r.sim.dt() <= 0.9 * critical, "{}", b.name),
            // The implicit and static scenes have no stability limit (and no estimate).
            None => assert!(
                ["implicit", "static"].contains(&r.sim.integrator().name()),
                "{}",
                b.name
            ),
        }
        // The resolved scene (scene.toml of a run) parses back to itself and the same run.
        let text = toml::to_string(&r.scene).unwrap();
        let again = parse_scene(&text).unwrap_or_else(|e| panic!("{}: {e}\n{text}", b.name));
        assert_eq!(again, r.scene, "{}", b.name);
        let r2 = again
            .resolve(Path::new("."), "other", &Overrides::default())
            .unwrap();
        assert_eq!(
            (r2.steps, r2.sim.dt(), &r2.name),
            (r.steps, r.sim.dt(), &r.name)
        );
        assert_eq!(r2.sim.n_vertices(), r.sim.n_vertices());
    }
    // Fig. 7: a and b differ only in the moduli (same density, damping, gravity, mesh).
    let a = parse_scene(BUILTINS[1].toml).unwrap();
    let b = parse_scene(BUILTINS[2].toml).unwrap();
    assert_eq!(
        (a.mesh.clone(), a.loads.clone(), a.time.clone()),
        (b.mesh.clone(), b.loads.clone(), b.time.clone())
    );
    assert_eq!(
        (a.material.density, a.material.damping),
        (b.material.density, b.material.damping)
    );
    assert_eq!(
        (a.material.preset.as_deref(), b.material.preset.as_deref()),
        (Some("paper-a"), Some("paper-b"))
    );
}

#[test]
fn syntax_errors_give_line_and_column() {
    let e = parse_scene("[mesh]\ngenerator = \"grid\nsegments = 3\n").unwrap_err();
    assert_eq!(e.kind, SceneErrorKind::Syntax);
    assert!(e.message.contains("line 2"), "{e}");
}

/// `[[probes]]` on the 4 × 4 unit grid: `point` (u, v) and `position` (x, y, z) go to the
/// nearest vertex, `vertex` to itself; the resolved scene keeps them as written and round-trips.
#[test]
fn probes_resolve_to_the_nearest_vertex() {
    let text = format!(
        "{GRID}[[probes]]\nname = \"centre\"\npoint = [0.49, 0.52]\n[[probes]]\nname = \"v-3\"\nvertex = 3\n[[probes]]\nname = \"far_corner\"\nposition = [1.2, 1.1, 0.3]\n[time]\nuntil_rest = {{ residual = 1e-5 }}\n"
    );
    let s = parse_scene(&text).unwrap();
    let r = s
        .resolve(Path::new("."), "t", &Overrides::default())
        .unwrap();
    let names: Vec<&str> = r.probes.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["centre", "v-3", "far_corner"]);
    let rest = &r.sim.reference().rest_positions;
    assert_eq!(r.probes[0].rest, cosserat::Point3::new(0.5, 0.5, 0.0));
    assert_eq!(r.probes[1].vertex, 3);
    assert_eq!(r.probes[1].rest, rest[3]);
    assert_eq!(r.probes[2].rest, cosserat::Point3::new(1.0, 1.0, 0.0));
    for p in &r.probes {
        assert_eq!(rest[p.vertex], p.rest, "{}", p.name);
    }
    let until = r.until_rest.unwrap();
    assert_eq!((until.residual, until.speed), (1e-5, 1e-8));
    let again = parse_scene(&toml::to_string(&r.scene).unwrap()).unwrap();
    assert_eq!(again, r.scene);
    assert_eq!(again.probes, s.probes);
    // Without either, neither is there.
    let plain = parse_scene(GRID)
        .unwrap()
        .resolve(Path::new("."), "t", &Overrides::default())
        .unwrap();
    assert!(plain.probes.is_empty() && plain.until_rest.is_none());
}

#[test]
fn bad_probes_and_until_rest_name_their_key() {
    let probe = |body: &str| format!("{GRID}[[probes]]\n{body}\n");
    let cases = [
        (probe("name = \"a\"\nvertex = 999"), "probes[0].vertex: vertex 999 is not in the mesh (it has 25 vertices, 0..=24); use an index below 25"),
        (probe("name = \"a\"\nvertex = 1\n[[probes]]\nname = \"a\"\nvertex = 2"), "probes[1].name: `a` is already the name of probes[0]"),
        (probe("name = \"a\"\npoint = [0.5, 0.5]\nvertex = 2"), "probes[0]: give exactly one of `point = [u, v]`, `position = [x, y, z]` or `vertex = INDEX`; `point` and `vertex` are all given"),
        (probe("name = \"a\""), "probes[0]: give exactly one of"),
        (probe("name = \"a\"\npoint = [nan, 0.5]"), "probes[0].point[0]: must be a finite number, got NaN"),
        (probe("name = \"a\"\nposition = [0, 0, inf]"), "probes[0].position[2]: must be a finite number, got inf"),
        (probe("name = \"a,b\"\nvertex = 0"), "probes[0].name: `a,b` must be 1 to 64 letters, digits"),
        (probe("name = \"\"\nvertex = 0"), "probes[0].name: `` must be"),
        (probe("name = \"a\"\nvertex = -1"), "probes[0].vertex: invalid value: integer `-1`"),
        (probe("vertex = 0"), "probes[0].name: required"),
        (format!("{GRID}[time]\nuntil_rest = {{ residual = -1e-6 }}\n"), "time.until_rest.residual: must be > 0, got -0.000001"),
        (format!("{GRID}[time]\nuntil_rest = {{ speed = nan }}\n"), "time.until_rest.speed: must be a finite number, got NaN"),
    ];
    expect_rejections(&cases);
    for (text, path) in [
        (probe("name = \"a\"\npont = [0.5, 0.5]"), "probes[0].pont"),
        (
            format!("{GRID}[time]\nuntil_rest = {{ resid = 1e-6 }}\n"),
            "time.until_rest.resid",
        ),
    ] {
        let (kind, p, msg) = reject(&text);
        assert_eq!(
            (kind, p.as_str()),
            (SceneErrorKind::UnknownKey, path),
            "{msg}"
        );
    }
}

/// Resolves `text` from `dir`.
fn resolve_in(dir: &Path, text: &str) -> scenes::Resolved {
    parse_scene(text)
        .unwrap()
        .resolve(dir, "t", &Overrides::default())
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// `pins[].target` and `pins[].ramp` reach the library's pin group with their defaults filled
/// in (centre: the sheet's bounding-box centre; shape: smoothstep); without a ramp the pins start
/// at their target.
#[test]
fn pin_targets_and_ramps_resolve_onto_the_pin_group() {
    use cosserat::sim::{PinRamp, PinTarget, RampShape};
    use cosserat::{Point3, Vec3};
    let r = resolve_in(
        Path::new("."),
        &format!("{GRID}[[pins]]\nselect = \"boundary\"\ntarget = {{ scale = [1.05, 1.05, 1.0] }}\nramp = {{ duration = 0.5 }}\n"),
    );
    let g = &r.sim.pins()[0];
    assert_eq!(
        g.target,
        PinTarget::Map {
            center: Point3::new(0.5, 0.5, 0.0),
            scale: Vec3::new(1.05, 1.05, 1.0),
            offset: Vec3::zeros()
        }
    );
    assert_eq!(
        g.ramp,
        Some(PinRamp {
            duration: 0.5,
            shape: RampShape::Smoothstep
        })
    );
    let t = r.scene.pins[0].target.as_ref().unwrap();
    assert_eq!(
        (t.center, t.offset),
        (Some([0.5, 0.5, 0.0]), Some([0.0; 3]))
    );
    // With a ramp the sheet starts at rest; at the end of it vertex 0 is at 0.5 + 1.05 (0 − 0.5).
    assert_eq!(r.sim.state().positions[0], Point3::origin());
    let end = r.sim.pin_position(0, 0.5).unwrap();
    assert_eq!(end, Point3::new(0.5 - 1.05 * 0.5, 0.5 - 1.05 * 0.5, 0.0));
    // Without a ramp: at the target from t = 0 (an offset handle, here the two top corners).
    let r = resolve_in(
        Path::new("."),
        &format!("{GRID}[[pins]]\nselect = \"corners\"\nwhich = [\"top-left\", \"top-right\"]\ntarget = {{ offset = [0.0, 0.1, 0.2] }}\n"),
    );
    assert_eq!(r.sim.state().positions[20], Point3::new(0.0, 1.1, 0.2));
    assert_eq!(r.sim.state().positions[24], Point3::new(1.0, 1.1, 0.2));
    assert_eq!(r.sim.state().positions[12], Point3::new(0.5, 0.5, 0.0));
}

/// The 4×4 grid of [`GRID`] as an OBJ file, each rest position moved by `f`, with the first
/// `n_vertices` vertices and faces in the generator's order (reversed when `flip`).
fn grid_obj(f: impl Fn([f64; 3]) -> [f64; 3], n_vertices: usize, flip: bool) -> String {
    let g = cosserat::mesh::build::paper_grid(
        4,
        cosserat::Vec2::new(0.0, 0.0),
        cosserat::Vec2::new(1.0, 1.0),
    );
    let mut obj = String::new();
    for p in g.positions.iter().take(n_vertices) {
        let q = f([p.x, p.y, p.z]);
        obj += &format!("v {:e} {:e} {:e}\n", q[0], q[1], q[2]);
    }
    for t in &g.faces {
        let t = if flip { [t[0], t[2], t[1]] } else { *t };
        if t.iter().all(|&v| (v as usize) < n_vertices) {
            obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
        }
    }
    obj
}

/// `[initial]` from the map, from expressions and from a file: the free vertices start where
/// it says, with `velocity + angular_velocity × (r − center)`; pinned vertices at their pin
/// position with the pin's velocity.
#[test]
fn initial_states_resolve_from_a_map_expressions_and_a_file() {
    use cosserat::{Point3, Vec3};
    let pins = "[[pins]]\nselect = \"corners\"\nwhich = [\"bottom-left\"]\n";
    let r = resolve_in(
        Path::new("."),
        &format!("{GRID}{pins}[initial]\nscale = [2.0, 1.0, 1.0]\noffset = [0.0, 0.0, 0.5]\nvelocity = [0.0, 0.0, 1.0]\nangular_velocity = [0.0, 0.0, 2.0]\n"),
    );
    let st = r.sim.state();
    // Vertex 24 at rest (1, 1, 0): r = (0.5 + 2·0.5, 1, 0.5); v = (0, 0, 1) + 2 ẑ × (1, 0.5, 0.5).
    assert_eq!(st.positions[24], Point3::new(1.5, 1.0, 0.5));
    assert_eq!(st.velocities[24], Vec3::new(-1.0, 2.0, 1.0));
    assert_eq!(st.positions[0], Point3::origin(), "pinned: at its pin");
    assert_eq!(st.velocities[0], Vec3::zeros());
    let init = r.scene.initial.as_ref().unwrap();
    assert_eq!(init.center, Some([0.5, 0.5, 0.0]));
    // The resolved scene parses back to the same start.
    let again = resolve_in(Path::new("."), &toml::to_string(&r.scene).unwrap());
    assert_eq!(again.sim.state(), r.sim.state());
    assert_eq!(again.sim.dt(), r.sim.dt());

    let r = resolve_in(
        Path::new("."),
        &format!("{GRID}[initial]\nposition = [\"x\", \"y\", \"0.1 * x * (1 - x)\"]\n"),
    );
    let z = r.sim.state().positions[7].z; // (0.5, 0.25)
    assert_eq!(z, 0.1 * 0.5 * (1.0 - 0.5));

    let dir = tempfile::tempdir().unwrap();
    let lift = |p: [f64; 3]| [p[0], p[1], 0.01 * p[0] * p[1]];
    std::fs::write(dir.path().join("start.obj"), grid_obj(lift, 25, false)).unwrap();
    let r = resolve_in(
        dir.path(),
        &format!("{GRID}[initial]\nfile = \"start.obj\"\n"),
    );
    let p = r.sim.state().positions[18]; // (0.75, 0.75)
    assert!(
        (p - Point3::new(0.75, 0.75, 0.01 * 0.75 * 0.75)).norm() < 1e-15,
        "{p}"
    );
    // The same file as a pin target: the group's vertices take its positions.
    let r = resolve_in(
        dir.path(),
        &format!("{GRID}[[pins]]\nselect = \"edge\"\nedge = \"top\"\ntarget = {{ file = \"start.obj\" }}\n"),
    );
    let p = r.sim.state().positions[24];
    assert!((p - Point3::new(1.0, 1.0, 0.01)).norm() < 1e-15, "{p}");
}

/// Bad targets, ramps and initial states are refused with their key path, the file, what differs
/// and a fix.
#[test]
fn bad_targets_and_initial_states_name_their_key() {
    let pin = "[[pins]]\nselect = \"boundary\"\n";
    let cases = [
        (format!("{GRID}{pin}target = {{ scale = [inf, 1, 1] }}\n"), "pins[0].target.scale[0]: must be a finite number, got inf"),
        (format!("{GRID}{pin}target = {{ scale = [1, 0, 1] }}\n"), "pins[0].target.scale[1]: must be > 0, got 0"),
        (format!("{GRID}{pin}target = {{ offset = [0, nan, 0] }}\n"), "pins[0].target.offset[1]: must be a finite number, got NaN"),
        (format!("{GRID}{pin}target = {{ scale = [1, 1, 1], file = \"a.obj\" }}\n"), "pins[0].target.scale: give either `file` or the map"),
        (format!("{GRID}{pin}target = {{ scale = [1, 1, 1], shift = 1 }}\n"), "pins[0].target.shift: unknown key `shift`"),
        (format!("{GRID}{pin}ramp = {{ duration = -1 }}\n"), "pins[0].ramp.duration: must be > 0, got -1"),
        (format!("{GRID}{pin}ramp = {{ duration = 1, shape = \"cubic\" }}\n"), "pins[0].ramp.shape: unknown variant `cubic`"),
        (format!("{GRID}{pin}clamp = true\ntarget = {{ scale = [1.05, 1.05, 1] }}\n"), "pins[0].clamp: pin group `pins[0] (boundary)` is clamped and its target is not a translation"),
        (format!("{GRID}[initial]\nscale = [1, inf, 1]\n"), "initial.scale[1]: must be a finite number, got inf"),
        (format!("{GRID}[initial]\nvelocity = [0, 0, nan]\n"), "initial.velocity[2]: must be a finite number, got NaN"),
        (format!("{GRID}[initial]\nangular_velocity = [-inf, 0, 0]\n"), "initial.angular_velocity[0]: must be a finite number, got -inf"),
        (format!("{GRID}[initial]\nfile = \"a.obj\"\nscale = [1, 1, 1]\n"), "initial.scale: give one of `file`, `position` or the map"),
        (format!("{GRID}[initial]\nposition = [\"x\", \"y\", \"z < 1\"]\n"), "initial.position[2]: `z < 1`: column 1: the expression is a condition"),
        (format!("{GRID}[initial]\nposition = [\"x\", \"sqrt(y - 0.5)\", \"z\"]\n"), "initial.position[1]: `sqrt(y - 0.5)` is NaN at vertex 0"),
        (format!("{GRID}[initial]\nfile = \"missing.obj\"\n"), "initial.file: mesh file `missing.obj` not found"),
    ];
    expect_rejections(&cases);
    // Files that are not the sheet in another shape.
    let dir = tempfile::tempdir().unwrap();
    let same = |p: [f64; 3]| p;
    std::fs::write(dir.path().join("short.obj"), grid_obj(same, 24, false)).unwrap();
    std::fs::write(dir.path().join("flipped.obj"), grid_obj(same, 25, true)).unwrap();
    for (file, key, want) in [
        ("short.obj", "initial.file", "`short.obj` has 24 vertices, the scene's sheet has 25; it must be this scene's sheet in another shape"),
        ("flipped.obj", "initial.file", "face 0 (0-based) of `flipped.obj` has vertices"),
        ("short.obj", "pins[0].target.file", "`short.obj` has 24 vertices"),
    ] {
        let text = if key == "initial.file" {
            format!("{GRID}[initial]\nfile = \"{file}\"\n")
        } else {
            format!("{GRID}{pin}target = {{ file = \"{file}\" }}\n")
        };
        let e = parse_scene(&text)
            .unwrap()
            .resolve(dir.path(), "t", &Overrides::default())
            .unwrap_err();
        assert_eq!((e.kind, e.path.as_str()), (SceneErrorKind::MeshFile, key), "{e}");
        assert!(e.message.starts_with(want), "want `{want}`, got `{e}`");
    }
}

/// `time.integrator` and the keys of one integrator only: refused with another, with the key
/// path and a fix; defaults filled in (implicit and static dt 1/60 s, no stable estimate).
#[test]
fn integrator_keys_are_checked_and_defaulted() {
    use cosserat::sim::{ImplicitScheme, Integrator, LinearSolver, NewtonOptions};
    let cases = [
        (format!("{GRID}[time]\nintegrator = \"implicit\"\nsubstep = true\n"), "time.substep: applies only to integrator = \"explicit\", not to integrator = \"implicit\"; remove it"),
        (format!("{GRID}[time]\nintegrator = \"static\"\nstability_check = false\n"), "time.stability_check: applies only to integrator = \"explicit\""),
        (format!("{GRID}[time]\nscheme = \"bdf2\"\n"), "time.scheme: applies only to integrator = \"implicit\", not to integrator = \"explicit\"; remove it, or set integrator = \"implicit\""),
        (format!("{GRID}[time]\nintegrator = \"static\"\nadaptive = true\n"), "time.adaptive: applies only to integrator = \"implicit\", not to integrator = \"static\""),
        (format!("{GRID}[time]\n[time.newton]\ntolerance = 1e-8\n"), "time.newton: applies only to integrator = \"implicit\" or \"static\""),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\ntolerance = nan\n"), "time.newton.tolerance: must be a finite number, got NaN"),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\ntolerance = 0.0\n"), "time.newton.tolerance: must be > 0, got 0"),
        (format!("{GRID}[time]\nintegrator = \"static\"\n[time.newton]\nstep_tolerance = -inf\n"), "time.newton.step_tolerance: must be a finite number, got -inf"),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\nmax_iterations = 0\n"), "time.newton.max_iterations: must be ≥ 1"),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\nmax_linear_iterations = 0\n"), "time.newton.max_linear_iterations: must be ≥ 1"),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\nlinear_tolerance = 1.5\n"), "time.newton.linear_tolerance: must be in (0, 1) (got 1.5); the default is 0.01"),
        (format!("{GRID}[time]\nintegrator = \"static\"\n[time.newton]\nlinear_tolerance = 0.0\n"), "time.newton.linear_tolerance: must be in (0, 1) (got 0)"),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\ndt = -0.1\n"), "time.dt: must be > 0, got -0.1"),
        (format!("{GRID}[time]\nintegrator = \"leapfrog\"\n"), "time.integrator: unknown variant `leapfrog`"),
        (format!("{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\nlinear = \"lu\"\n"), "time.newton.linear: unknown variant `lu`"),
    ];
    expect_rejections(&cases);
    let (kind, path, _) = reject(&format!(
        "{GRID}[time]\nintegrator = \"implicit\"\n[time.newton]\ntolerence = 1e-6\n"
    ));
    assert_eq!(
        (kind, path.as_str()),
        (SceneErrorKind::UnknownKey, "time.newton.tolerence")
    );
    // Implicit without dt: 1/60 s, no stable estimate, every default written back.
    let r = parse_scene(&format!(
        "{GRID}[time]\nintegrator = \"implicit\"\nscheme = \"bdf2\"\nduration = 0.5\n[time.newton]\nlinear = \"block-jacobi\"\n"
    ))
    .unwrap()
    .resolve(Path::new("."), "t", &Overrides::default())
    .unwrap();
    assert_eq!(r.sim.dt(), 1.0 / 60.0);
    assert_eq!(r.sim.critical_dt(), None);
    assert_eq!(r.steps, 30);
    let Integrator::Implicit(o) = *r.sim.integrator() else {
        panic!("{:?}", r.sim.integrator())
    };
    assert_eq!(o.scheme, ImplicitScheme::Bdf2);
    assert!(!o.adaptive);
    let d = NewtonOptions::implicit();
    assert_eq!(
        o.newton,
        NewtonOptions {
            linear: LinearSolver::BlockJacobi,
            ..d
        }
    );
    let t = &r.scene.time;
    assert_eq!((t.substep, t.stability_check), (None, None));
    assert_eq!(t.newton.unwrap().tolerance, Some(d.tolerance));
    // The resolved scene round-trips.
    let text = toml::to_string(&r.scene).unwrap();
    assert_eq!(parse_scene(&text).unwrap(), r.scene, "{text}");
    // Static: its Newton options; explicit stays the default with no solver keys written.
    let r = parse_scene(&format!(
        "{GRID}[time]\nintegrator = \"static\"\ndt = 0.1\n"
    ))
    .unwrap()
    .resolve(Path::new("."), "t", &Overrides::default())
    .unwrap();
    assert_eq!(
        *r.sim.integrator(),
        Integrator::Static(NewtonOptions::default())
    );
    let r = parse_scene(GRID)
        .unwrap()
        .resolve(Path::new("."), "t", &Overrides::default())
        .unwrap();
    assert_eq!(*r.sim.integrator(), Integrator::Explicit);
    let t = &r.scene.time;
    assert_eq!((t.scheme, t.adaptive, t.newton), (None, None, None));
}

/// `[[colliders]]` and `[contact]` keys reach the library's contact options, with their
/// defaults filled in (thickness 2 mm, friction 0) and the resolved scene round-tripping.
#[test]
fn colliders_and_contact_resolve_onto_the_contact_options() {
    use cosserat::contact::{Motion, Shape};
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // A unit cube, outward triangles.
    let cube = "v -1 -1 -1\nv 1 -1 -1\nv -1 1 -1\nv 1 1 -1\nv -1 -1 1\nv 1 -1 1\nv -1 1 1\nv 1 1 1\n\
                f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\nf 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
    std::fs::write(dir.join("cube.obj"), cube).unwrap();
    let text = format!(
        "{GRID}origin = [0.0, 0.0, 3.0]\n\
         [[colliders]]\nshape = \"sphere\"\ncenter = [0.5, 0.5, 1.0]\nradius = 0.25\nfriction = 0.3\n\
         [[colliders]]\nshape = \"box\"\nsize = [2.0, 1.0, 0.002]\nrotation = {{ axis = [0.0, 0.0, 1.0], angle = 90.0 }}\nstatic_friction = 0.5\nkinetic_friction = 0.4\nthickness = 0.001\n\
         [[colliders]]\nshape = \"capsule\"\nradius = 0.1\nheight = 0.6\nposition = [5.0, 0.0, 0.0]\nvelocity = [1.0, 0.0, 0.0]\n\
         [[colliders]]\nshape = \"cylinder\"\nradius = 0.1\nhalf_length = 0.01\ncenter = [-5.0, 0.0, 0.0]\n\
         keyframes = [{{ time = 0.0 }}, {{ time = 1.0, position = [-5.0, 0.0, 1.0], rotation = {{ euler = [0.0, 90.0, 0.0] }} }}]\n\
         [[colliders]]\nshape = \"mesh\"\nfile = \"cube.obj\"\nscale = 0.5\ncenter = [0.0, 5.0, 0.0]\n\
         [[colliders]]\nshape = \"plane\"\n\
         [contact]\nself = true\nfriction = 0.2\n[time]\nintegrator = \"implicit\"\n"
    );
    let r = resolve_in(dir, &text);
    let plan = r.contact.as_ref().expect("a contact plan");
    let c = &plan.options.colliders;
    assert_eq!(c.len(), 6);
    assert_eq!(c[0].shape, Shape::Sphere { radius: 0.25 });
    assert_eq!(c[0].thickness, 0.002);
    assert_eq!(c[0].friction.kinetic_coefficient, 0.3);
    assert_eq!(c[1].friction.static_coefficient, 0.5);
    assert_eq!(c[1].friction.kinetic_coefficient, 0.4);
    // The box's x half extent (1 m) is along world y after the 90° turn about z.
    let q = c[1].proximity(&cosserat::Point3::new(0.0, 1.5, 0.0), 0.0);
    assert!((q.distance - 0.5).abs() < 1e-12, "{q:?}");
    assert!(matches!(c[2].shape, Shape::Capsule { half_length, .. } if half_length == 0.3));
    assert!(matches!(c[2].motion, Motion::Rigid { .. }));
    match &c[3].motion {
        Motion::Keyframes(k) => {
            assert_eq!(k.len(), 2);
            assert_eq!(k[0].pose, c[3].pose);
            assert!((k[1].pose.translation.vector.z - 1.0).abs() < 1e-15);
        }
        m => panic!("{m:?}"),
    }
    // The cube at half scale: a point 1 m above its centre is 0.5 m from it.
    let q = c[4].proximity(&cosserat::Point3::new(0.0, 5.0, 1.0), 0.0);
    assert!((q.distance - 0.5).abs() < 1e-12, "{q:?}");
    assert_eq!(c[5].shape, Shape::Plane);
    let s = plan.options.self_contact.as_ref().unwrap();
    assert_eq!((s.thickness, s.friction.static_coefficient), (0.002, 0.2));
    // The resolved scene parses back to the same options.
    let again = toml::to_string(&r.scene).unwrap();
    let r2 = resolve_in(dir, &again);
    assert_eq!(r2.contact.unwrap().options, plan.options);
}

#[test]
fn bad_colliders_name_their_key_and_the_fix() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let col = |body: &str| format!("{GRID}origin = [0.0, 0.0, 3.0]\n[[colliders]]\n{body}\n");
    expect_rejections(&[
        (
            col("shape = \"sphere\"\nradius = -1.0"),
            "colliders[0].radius: must be > 0",
        ),
        (col("shape = \"sphere\""), "colliders[0].radius: missing"),
        (
            col("shape = \"sphere\"\nradius = 1.0\nsize = [1.0, 1.0, 1.0]"),
            "colliders[0].size: does not apply",
        ),
        (
            col("shape = \"sphere\"\nradius = 1.0\ncolour = 3"),
            "colliders[0]",
        ),
        (
            col("shape = \"box\"\nhalf_extents = [1.0, 0.0, 1.0]"),
            "colliders[0].half_extents[1]: must be > 0",
        ),
        (
            col("shape = \"plane\"\nfriction = 0.2\nstatic_friction = 0.3"),
            "colliders[0].friction: give either",
        ),
        (
            col("shape = \"plane\"\nkinetic_friction = -0.3"),
            "colliders[0].kinetic_friction: must be ≥ 0",
        ),
        (
            col("shape = \"plane\"\nthickness = 0.0"),
            "colliders[0].thickness: must be > 0",
        ),
        (
            col("shape = \"plane\"\nrotation = { angle = 3.0 }"),
            "colliders[0].rotation: give either",
        ),
        (
            col("shape = \"plane\"\nkeyframes = [{ time = 1.0 }, { time = 0.5 }]"),
            "colliders[0].keyframes[1].time: 0.5 s does not come after",
        ),
        (col("shape = \"mesh\""), "colliders[0].file: missing"),
        (
            format!("{GRID}[contact]\nself = true\nthickness = -1.0\n"),
            "contact.thickness: must be > 0",
        ),
    ]);
    let (_, path, msg) = reject(&col("shape = \"sphere\"\nradius = 1.0\ncolour = 3"));
    assert!(
        path == "colliders[0].colour" && msg.contains("unknown key `colour`"),
        "{path}: {msg}"
    );
    // Mesh files: open, inverted.
    let tet = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let open = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n";
    let inverted = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n";
    for (name, body) in [
        ("tet.obj", tet),
        ("open.obj", open),
        ("inverted.obj", inverted),
    ] {
        std::fs::write(dir.join(name), body).unwrap();
    }
    let with = |file: &str| {
        parse_scene(&col(&format!(
            "shape = \"mesh\"\nfile = \"{file}\"\ncenter = [5.0, 5.0, 5.0]"
        )))
        .unwrap()
        .resolve(dir, "t", &Overrides::default())
    };
    assert!(with("tet.obj").is_ok());
    let e = with("open.obj").unwrap_err();
    assert_eq!(
        (e.kind, e.path.as_str()),
        (SceneErrorKind::MeshFile, "colliders[0].file")
    );
    assert!(
        e.message.contains("open.obj") && e.message.contains("is open: edge ("),
        "{e}"
    );
    let e = with("inverted.obj").unwrap_err();
    assert!(e.message.contains("flip the triangle orientation"), "{e}");
    let e = with("missing.obj").unwrap_err();
    assert!(e.message.contains("not found"), "{e}");
}

/// A scene that starts in intersection is refused with the pair named; one that starts inside
/// a collider's thickness with the vertex named.
#[test]
fn a_start_in_intersection_or_inside_a_collider_is_refused() {
    // The right half folded back over the left and tilted through it along v = 0.5.
    let fold = format!(
        "{GRID}[initial]\nposition = [\"0.5 - abs(x - 0.5)\", \"y\", \"max(0, x - 0.5) * (y - 0.5) * 2\"]\n[contact]\nself = true\n[time]\nintegrator = \"implicit\"\n"
    );
    let (kind, path, msg) = reject(&fold);
    assert_eq!((kind, path.as_str()), (SceneErrorKind::Invalid, "mesh"));
    assert!(
        msg.contains("starts in self-intersection: triangles"),
        "{msg}"
    );
    let inside = format!(
        "{GRID}[[colliders]]\nshape = \"sphere\"\ncenter = [0.5, 0.5, 0.0]\nradius = 0.1\n"
    );
    let (_, path, msg) = reject(&inside);
    assert_eq!(path, "colliders[0]");
    assert!(
        msg.contains("vertex") && msg.contains("inside the contact thickness"),
        "{msg}"
    );
    // The same sheet clear of the sphere resolves.
    let clear = format!(
        "{GRID}[[colliders]]\nshape = \"sphere\"\ncenter = [0.5, 0.5, -0.5]\nradius = 0.1\n"
    );
    assert!(parse_scene(&clear)
        .unwrap()
        .resolve(Path::new("."), "t", &Overrides::default())
        .is_ok());
}
