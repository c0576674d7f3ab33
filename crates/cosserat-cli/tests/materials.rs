//! `cosserat materials` and the `[material]` keys of the general laws: the preset list (text and
//! JSON), `material.preset = "denim"` with overrides, and the typed refusals with key paths.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn cosserat(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosserat"))
        .current_dir(dir)
        .args(args)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("the cosserat binary runs")
}

const SCENE: &str = r#"name = "fabric"
[mesh]
generator = "grid"
segments = 4
[material]
MATERIAL
[[pins]]
select = "edge"
edge = "top"
[time]
dt = 1e-4
duration = 0.002
stability_check = false
[output]
every = 10
frames = "ply"
png = false
gif = false
"#;

fn scene(material: &str) -> String {
    SCENE.replace("MATERIAL", material)
}

#[test]
fn materials_lists_the_presets_with_si_values_and_sources() {
    let tmp = tempfile::tempdir().unwrap();
    let o = cosserat(tmp.path(), &["materials", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let list: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<&str> = list.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "paper-a",
            "paper-b",
            "denim",
            "cotton",
            "silk",
            "polyester",
            "wool",
            "jersey",
            "cotton-plain-f2",
            "wool-plain-f22",
            "stretch-twill-f5",
            "stretch-twill-f6",
            "blend-twill-f1",
            "stretch-twill-f13",
            "stretch-twill-f16",
            "stretch-plain-f7",
            "stretch-plain-f9",
            "stretch-twill-f8",
            "wool-plain-f21",
            "wool-plain-f20",
            "stretch-twill-f14",
            "stretch-twill-f15"
        ]
    );
    for p in &list[2..] {
        assert_eq!(p["kind"], "orthotropic");
        for k in ["tensile_warp", "tensile_weft"] {
            let e = p[k].as_f64().unwrap();
            assert!((1e2..=1e4).contains(&e), "{}: {k} = {e}", p["name"]);
        }
        let mu = p["density"].as_f64().unwrap();
        assert!((0.05..=0.5).contains(&mu));
        assert!(p["source"].as_str().unwrap().len() > 40);
        // ζ is Φ's shear component, the shear stiffness.
        assert_eq!(p["zeta"], p["shear"]);
        assert_eq!(p["zeta"], p["stretch_tensor"]["shear"]);
    }
    // Denim from Kumari & Khurana (2016), Table 5, sample A: LT 0.712, EMT 5.515 %,
    // B 0.172 gf·cm²/cm, G 2.180 gf/(cm·deg).
    let d = &list[2];
    let e = 0.712 * 500.0 * 0.980_665 / 0.055_15;
    assert!((d["tensile_warp"].as_f64().unwrap() / e - 1.0).abs() < 1e-9);
    assert!((d["bend_warp"].as_f64().unwrap() / (0.172 * 9.806_65e-5) - 1.0).abs() < 1e-12);
    assert!(
        (d["shear"].as_f64().unwrap() / (2.180 * 0.980_665 * 180.0 / std::f64::consts::PI) - 1.0)
            .abs()
            < 1e-12
    );
    assert!(d["source"].as_str().unwrap().contains("Kumari"));
    assert!(d["measured_drape"].is_null());
    // Büyükaslan (2018), Table 3.1, Fabric 8: E100 1.615 % warp, B 23.126 µN·m warp, DC 0.774.
    let f8 = list
        .iter()
        .find(|p| p["name"] == "stretch-twill-f8")
        .unwrap();
    assert!((f8["tensile_warp"].as_f64().unwrap() / (98.0665 / 0.01615) - 1.0).abs() < 1e-12);
    assert!((f8["bend_warp"].as_f64().unwrap() / 23.126e-6 - 1.0).abs() < 1e-12);
    assert_eq!(f8["measured_drape"]["coefficient"], 0.774);
    assert_eq!(f8["measured_drape"]["specimen_diameter"], 0.36);
    // Paper set A: Eh = 8ζ/3, ν = 1/3, G = ζ, D = 3ξ.
    let a = &list[0];
    assert!((a["tensile_warp"].as_f64().unwrap() - 0.8 / 3.0).abs() < 1e-15);
    assert_eq!(a["poisson"].as_f64().unwrap(), 1.0 / 3.0);
    // The text table names every preset and its source.
    let o = cosserat(tmp.path(), &["materials"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for n in names {
        assert!(text.contains(n), "{n} missing:\n{text}");
    }
    assert!(
        text.contains("source: Kumari, A. & Khurana, K. (2016)"),
        "{text}"
    );
}

#[test]
fn a_fabric_preset_runs_with_overrides_and_writes_its_resolved_keys() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(
        dir.join("denim.toml"),
        scene("preset = \"denim\"\ntensile_weft = 3000.0\nwarp = [0.0, 1.0, 0.0]"),
    )
    .unwrap();
    let o = cosserat(dir, &["run", "denim.toml", "--out", "out", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resolved = std::fs::read_to_string(dir.join("out/scene.toml")).unwrap();
    for key in [
        "preset = \"denim\"",
        "tensile_weft = 3000.0",
        "density = 0.35",
        "warp = [",
        "bend_poisson = 0.3",
    ] {
        assert!(resolved.contains(key), "`{key}` missing from\n{resolved}");
    }
    assert!(!resolved.contains("\nstretch ="), "{resolved}");
    // The resolved scene runs again to the same result.
    let o = cosserat(dir, &["run", "out/scene.toml", "--out", "again", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = |p: &str| -> Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(p).join("summary.json")).unwrap())
            .unwrap()
    };
    assert_eq!(s("out")["final_energy"], s("again")["final_energy"]);
    // An isotropic scene with another Poisson ratio runs too.
    std::fs::write(dir.join("nu.toml"), scene("poisson = 0.2")).unwrap();
    let o = cosserat(dir, &["run", "nu.toml", "--out", "nu", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resolved = std::fs::read_to_string(dir.join("nu/scene.toml")).unwrap();
    assert!(resolved.contains("poisson = 0.2"), "{resolved}");
}

#[test]
fn bad_material_keys_are_refused_with_file_key_and_value() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let cases = [
        (
            "preset = \"velvet\"",
            "bad.toml: material.preset: unknown preset `velvet`; the presets are paper-a, paper-b, denim, cotton, silk, polyester, wool, jersey",
        ),
        ("poisson = 1.0", "bad.toml: material.poisson: material Poisson ratio ν = 1 must be in (-1, 1)"),
        ("poisson = nan", "bad.toml: material.poisson: must be a finite number, got NaN"),
        ("preset = \"silk\"\nstretch = 3.0", "bad.toml: material.stretch: does not apply to an orthotropic material"),
        ("tensile_warp = 300.0", "bad.toml: material.tensile_weft: required for an orthotropic material"),
        ("preset = \"silk\"\nshear = -1.0", "bad.toml: material.shear: must be > 0, got -1"),
        ("preset = \"silk\"\ntensile_weft = inf", "bad.toml: material.tensile_weft: must be a finite number"),
        ("preset = \"silk\"\npoisson = 0.99\ntensile_weft = 1e4", "bad.toml: material.poisson: warp Poisson ratio 0.99 too large for the stiffnesses"),
        ("preset = \"silk\"\nwarp = [0.0, 0.0, 1.0]", "bad.toml: material.warp: material warp direction is normal to the rest sheet at vertex 0"),
        ("preset = \"silk\"\ncoupling = 1.0", "bad.toml: material.coupling: material coupling tensor Θ: not positive definite"),
    ];
    for (material, want) in cases {
        std::fs::write(dir.join("bad.toml"), scene(material)).unwrap();
        let o = cosserat(dir, &["run", "bad.toml", "--out", "bad", "-q", "--force"]);
        assert!(!o.status.success(), "accepted: {material}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{material}: want `{want}`, got\n{err}");
    }
}

/// The chord angle (rad) and the tip (x, z)/l of the elastica of a clamped cantilever under its
/// own uniform weight with a = q l³/B: θ″ = −a (1 − s) cos θ on s ∈ [0, 1], θ(0) = 0,
/// θ′(1) = 0 (θ the downward slope), by RK4 and bisection on θ′(0).
fn elastica(a: f64) -> (f64, f64, f64) {
    let shoot = |k0: f64| {
        let n = 4000;
        let h = 1.0 / f64::from(n);
        let (mut th, mut w, mut x, mut z) = (0.0_f64, k0, 0.0, 0.0);
        let f = |s: f64, th: f64, w: f64| (w, -a * (1.0 - s) * th.cos());
        for i in 0..n {
            let s = f64::from(i) * h;
            let k1 = f(s, th, w);
            let k2 = f(s + h / 2.0, th + h / 2.0 * k1.0, w + h / 2.0 * k1.1);
            let k3 = f(s + h / 2.0, th + h / 2.0 * k2.0, w + h / 2.0 * k2.1);
            let k4 = f(s + h, th + h * k3.0, w + h * k3.1);
            let mid = th + h / 2.0 * w;
            x += h * mid.cos();
            z += h * mid.sin();
            th += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
            w += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        }
        (w, x, z)
    };
    let (mut lo, mut hi) = (0.0, a);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if shoot(mid).0 > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let (_, x, z) = shoot(0.5 * (lo + hi));
    (z.atan2(x), x, z)
}

#[test]
fn a_measured_preset_passes_the_shirley_bending_length_test_that_measured_it() {
    // Büyükaslan (2018) measured B = μ g c³ with the Shirley tester (BS 3356): a strip pushed
    // over the edge until its tip touches a 41.5° slope, at overhang l = 2c. The program's
    // static solve of that strip (clamped, 2.5 cm wide, warp or weft along it) must droop to
    // the elastica's chord angle at l = 2c (41.49°), so the preset's B reaches the model in
    // the units and the sense the test meant.
    let tmp = tempfile::tempdir().unwrap();
    let o = cosserat(tmp.path(), &["materials", "--json"]);
    let list: Vec<Value> = serde_json::from_slice(&o.stdout).unwrap();
    let f6 = list
        .iter()
        .find(|p| p["name"] == "stretch-twill-f6")
        .unwrap();
    let mu = f6["density"].as_f64().unwrap();
    let (angle, _, _) = elastica(8.0);
    assert!(
        (angle.to_degrees() - 41.49).abs() < 0.01,
        "{}",
        angle.to_degrees()
    );
    for (key, warp) in [
        ("bend_warp", "[1.0, 0.0, 0.0]"),
        ("bend_weft", "[0.0, 1.0, 0.0]"),
    ] {
        let b = f6[key].as_f64().unwrap();
        let c = (b / (mu * 9.81)).cbrt();
        let l = 2.0 * c;
        let text = format!(
            "name = \"shirley\"\n[mesh]\ngenerator = \"grid\"\nsegments = 24\nsize = [{l}, 0.025]\n\
             [material]\npreset = \"stretch-twill-f6\"\nwarp = {warp}\n\
             [[pins]]\nselect = \"edge\"\nedge = \"left\"\nclamp = true\n\
             [[loads]]\nkind = \"gravity\"\n\
             [[probes]]\nname = \"tip\"\npoint = [{l}, 0.0125]\n\
             [time]\nintegrator = \"static\"\n[output]\npng = false\n"
        );
        std::fs::write(tmp.path().join("shirley.toml"), text).unwrap();
        let o = cosserat(
            tmp.path(),
            &["solve", "shirley.toml", "--out", "s", "--force"],
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: Value =
            serde_json::from_slice(&std::fs::read(tmp.path().join("s/summary.json")).unwrap())
                .unwrap();
        let d = &s["probes"][0]["final_displacement"];
        let (dx, dz) = (d[0].as_f64().unwrap(), d[2].as_f64().unwrap());
        let (x, z) = (l + dx, -dz);
        let (exact, ex, ez) = elastica((l / c).powi(3));
        let got = z.atan2(x);
        // Measured (warp): 41.56° at 24 segments, 41.53° at 48, against 41.37° for this l/c;
        // the 2-D strip is about 1 % softer than the 1-D elastica (its anticlastic relief
        // through ν_b = 0.3). B 5 % too stiff moves it to 40.38° (measured), out of bounds.
        assert!(
            (got - exact).to_degrees().abs() < 0.3,
            "{key}: chord angle {:.3}° against the elastica's {:.3}°",
            got.to_degrees(),
            exact.to_degrees()
        );
        assert!((z / l - ez).abs() < 0.01 * ez && (x / l - ex).abs() < 0.01 * ex);
    }
}

/// A reader that has closed the pipe before the listing is written (`cosserat materials |
/// head -0`) ends the program silently by SIGPIPE, as it ends `cat`: no panic, no backtrace on
/// stderr.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_listing_silently() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    // The read end is closed before the program starts, so its first write meets a closed pipe.
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_cosserat"))
        .args(["materials"])
        .env("RUST_BACKTRACE", "1")
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .expect("the cosserat binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "stderr: {stderr}");
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "{:?}", out.status);
}
