//! The web crate natively: the hash, the mouse drag, material changes and the typed errors.
//! (Its scenes against the CLI's: `crates/cosserat-cli/src/scenes/web_mirror.rs`; against the
//! browser: `web/test.sh`.)

use cosserat::material::presets;
use cosserat::{Point3, Real};
use cosserat_web::scenes::{self, MaterialChoice};
use cosserat_web::{positions_hash, Core, WebError, FIELDS};

fn bits(c: &Core) -> Vec<u64> {
    c.sim()
        .state()
        .positions
        .iter()
        .flat_map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}

/// FNV-1a 64 reference values computed independently (Python, `struct.pack('<3d', ...)`).
#[test]
fn hash_is_fnv1a_of_the_little_endian_bits() {
    assert_eq!(positions_hash(&[]), 0xcbf2_9ce4_8422_2325);
    assert_eq!(positions_hash(&[Point3::origin()]), 0x81d2_3fd7_003c_2305);
    assert_eq!(
        positions_hash(&[Point3::new(1.0, -0.0, 0.5)]),
        0x731d_93a9_70fa_8a35
    );
}

/// Vertex (u, v) = (0.25, 0.5) of the scene's grid of `seg` segments.
fn vertex_at(seg: usize) -> usize {
    (seg / 2) * (seg + 1) + seg / 4
}

#[test]
fn a_drag_pulls_the_grabbed_vertex_to_the_target_and_release_stops_it() {
    let seg = 24;
    let v = vertex_at(seg);
    let mut free = Core::new("stretch-release", None).unwrap();
    let mut dragged = free.clone();
    let rest = dragged.sim().state().positions[v];
    assert!((rest - Point3::new(0.25, 0.5, 0.0)).norm() < 1e-12);
    // Down, against the centre pull (which lifts this vertex by about 10 cm in 400 steps).
    let target = rest + cosserat::Vec3::new(0.0, 0.0, -0.1);
    assert!(dragged.grab(v, target).unwrap());
    assert!(dragged.dragging());
    free.step(400).unwrap();
    dragged.step(400).unwrap();
    let z = |c: &Core| c.sim().state().positions[v].z;
    // The spring closes most of the gap: within 2 cm of the target 10 cm below the sheet,
    // while the drag-free run goes up.
    assert!(
        (z(&dragged) + 0.1).abs() < 0.02,
        "dragged z = {}, drag-free z = {}",
        z(&dragged),
        z(&free)
    );
    assert!(z(&free) > 0.0, "drag-free z = {}", z(&free));
    // Released: the drag load is dormant again, and both runs now step alike (the dragged one
    // from its own state): the same number of steps, no drag force.
    dragged.release().unwrap();
    assert!(!dragged.dragging());
    assert_eq!(
        dragged.sim().loads().last(),
        Some(&scenes::dormant_drag()),
        "the drag load is dormant after release"
    );
}

#[test]
fn grabbing_a_pinned_vertex_or_out_of_range_or_a_non_finite_target_is_refused() {
    let mut c = Core::new("stretch-release", None).unwrap();
    assert!(c.sim().is_pinned(0));
    assert!(!c.grab(0, Point3::origin()).unwrap());
    assert!(!c.dragging());
    let n = c.sim().n_vertices();
    assert!(matches!(
        c.grab(n, Point3::origin()),
        Err(WebError::Vertex { index, n: m }) if index == n && m == n
    ));
    assert!(matches!(
        c.grab(vertex_at(24), Point3::new(0.0, Real::NAN, 0.0)),
        Err(WebError::Target { .. })
    ));
    assert!(matches!(
        c.drag_to(Point3::new(Real::INFINITY, 0.0, 0.0)),
        Err(WebError::Target { .. })
    ));
}

/// A material change rebuilds the simulation and copies the state in: with the same material
/// the run goes on bitwise as if nothing had happened.
#[test]
fn setting_the_same_material_keeps_the_run_bitwise() {
    let mut a = Core::new("curtain", Some(12)).unwrap();
    let mut b = a.clone();
    a.step(20).unwrap();
    b.step(10).unwrap();
    let m = b.material();
    b.set_material(m).unwrap();
    b.step(10).unwrap();
    assert_eq!(a.sim().state().step, b.sim().state().step);
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn a_fabric_preset_runs_and_unknown_names_are_typed_errors() {
    let mut c = Core::new("curtain", Some(12)).unwrap();
    let name = presets::FABRICS[0].name.to_string();
    c.set_material(MaterialChoice::Preset {
        name: name.clone(),
        damping: 0.2,
    })
    .unwrap();
    assert_eq!(c.sim().material().density, presets::FABRICS[0].density);
    assert_eq!(c.sim().material().damping, 0.2);
    c.step(5).unwrap();
    assert_eq!(c.sim().state().step, 5);
    let bad = c.set_material(MaterialChoice::Preset {
        name: "tweed".into(),
        damping: 0.0,
    });
    assert!(matches!(bad, Err(WebError::UnknownPreset { ref name, .. }) if name == "tweed"));
    // The failed change left the run as it was.
    assert_eq!(c.sim().state().step, 5);
    let neg = c.set_material(MaterialChoice::Isotropic {
        stretch: -1.0,
        bend: 1e-5,
        coupling: 0.0,
        density: 0.1,
        damping: 0.0,
    });
    assert!(matches!(neg, Err(WebError::Material(_))), "{neg:?}");
    assert!(matches!(
        Core::new("sail", None),
        Err(WebError::UnknownScene { ref name, .. }) if name == "sail"
    ));
    assert!(matches!(
        Core::new("flag", Some(1)),
        Err(WebError::Segments { segments: 1 })
    ));
}

#[test]
fn fields_have_one_value_per_vertex_and_start_at_rest() {
    let c = Core::new("stretch-release", Some(8)).unwrap();
    let n = c.sim().n_vertices();
    // At rest: no speed, no displacement, a flat sheet at z = 0 (exactly); energy densities of
    // round-off strains only: W ≤ ζ ε² with ε ≤ 1e-14 (ζ = 0.1 N/m), measured about 1e-33 J/m².
    let zeta = c.sim().material().stretch;
    for f in FIELDS {
        let v = c.field(f).unwrap();
        assert_eq!(v.len(), n, "{f}");
        let bound = if ["energy", "stretch", "bend"].contains(&f) {
            zeta * 1e-28
        } else {
            0.0
        };
        assert!(v.iter().all(|x| x.abs() <= bound), "{f}: {v:?}");
    }
    assert!(matches!(
        c.field("colour"),
        Err(WebError::UnknownField { .. })
    ));
}
