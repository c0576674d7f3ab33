//! Property tests over mutated inputs, one per parser (OBJ, PLY, scene TOML, predicates and
//! expressions): for any input the parser returns a value or a typed error, never panics
//! (proptest fails the test on a panic), and its error text is non-empty. Each runs
//! [`CASES`] inputs, seeded valid inputs with random byte edits, truncations and splices, so a
//! CI run covers 4 × [`CASES`] ≥ 10⁴ inputs in a few seconds. (proptest rather than
//! `cargo fuzz`: it runs in `cargo test` on stable, bounded and reproducible.)

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::Config;

use crate::input::{obj, parse_bytes, ply, Format};
use crate::scenes::parse_scene;
use crate::scenes::predicate::{Expr, Predicate};

/// Inputs per parser.
const CASES: u32 = 10_000;

const OBJ_SEED: &str = "# a square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\ng sheet\ns off\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";

const PLY_ASCII_SEED: &str = "ply\nformat ascii 1.0\ncomment square\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty float u\nproperty float v\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n3 0 1 2\n3 0 2 3\n";

fn ply_binary_seed() -> Vec<u8> {
    let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\nelement face 2\nproperty list uchar uint vertex_indices\nend_header\n".to_vec();
    for p in [
        [0.0f64, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ] {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for f in [[0u32, 1, 2], [0, 2, 3]] {
        b.push(3);
        for i in f {
            b.extend_from_slice(&i.to_le_bytes());
        }
    }
    b
}

const SCENE_SEED: &str = "name = \"s\"\ndescription = \"d\"\n[mesh]\ngenerator = \"grid\"\nsegments = 4\n[material]\nstretch = 10.0\nbend = 1e-5\n[[pins]]\nselect = \"predicate\"\nexpr = \"y > 0.9 && x < 0.5\"\n[[pins]]\nselect = \"corners\"\nwhich = [\"bottom-left\"]\nmotion = { kind = \"linear\", velocity = [0.0, 0.0, 0.1] }\n[[loads]]\nkind = \"gravity\"\n[[probes]]\nname = \"c\"\npoint = [0.5, 0.5]\n[time]\ndt = 0.001\nduration = 0.1\nsubstep = true\n[output]\nevery = 10\nframes = \"obj\"\ncheckpoint_interval = 5\n";

const PREDICATE_SEEDS: [&str; 4] = [
    "x < 0.1 && !(y >= 0.5 || z == 0)",
    "hypot(x - 0.5, y - 0.5) <= 0.25",
    "min(abs(x), sqrt(y)) * 2 + -z > 1e-3",
    "0.01 * x * (1 - x) + sin(u) / cos(v)",
];

/// One edit of a byte string: overwrite, insert, delete, or truncate at a position (taken
/// modulo the current length).
#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
    /// Copies a span of the input elsewhere (deep nesting, repeated lines).
    Splice(usize, usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    // Bytes the formats care about, and any byte.
    let byte = prop_oneof![
        any::<u8>(),
        prop::sample::select(b" \n\t/#-+.eE0123456789()[]{}=\",!&|<>xyvf".to_vec()),
    ];
    prop_oneof![
        4 => (any::<usize>(), byte.clone()).prop_map(|(i, b)| Edit::Set(i, b)),
        3 => (any::<usize>(), byte).prop_map(|(i, b)| Edit::Insert(i, b)),
        2 => any::<usize>().prop_map(Edit::Delete),
        1 => any::<usize>().prop_map(Edit::Truncate),
        1 => (any::<usize>(), 1..64usize, any::<usize>()).prop_map(|(a, n, b)| Edit::Splice(a, n, b)),
    ]
}

fn mutate(seed: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for e in edits {
        let n = v.len().max(1);
        match *e {
            Edit::Set(i, b) if !v.is_empty() => v[i % n] = b,
            Edit::Insert(i, b) => v.insert(i % (v.len() + 1), b),
            Edit::Delete(i) if !v.is_empty() => {
                v.remove(i % n);
            }
            Edit::Truncate(i) => v.truncate(i % (v.len() + 1)),
            Edit::Splice(a, len, b) if !v.is_empty() => {
                let a = a % n;
                let span: Vec<u8> = v[a..(a + len).min(v.len())].to_vec();
                let at = b % (v.len() + 1);
                v.splice(at..at, span);
            }
            _ => {}
        }
    }
    v
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    prop::collection::vec(edit(), 0..12)
}

/// Parses a mesh file's bytes, and validates the topology of what parses (as `load_mesh`).
fn load(bytes: &[u8], format: Format) {
    let file = Path::new("fuzz");
    match parse_bytes(bytes, format, file) {
        Ok(raw) => {
            if let Err(e) = cosserat::Mesh::try_new(raw.positions, &raw.faces) {
                assert!(!e.to_string().is_empty());
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

proptest! {
    #![proptest_config(Config { cases: CASES, failure_persistence: None, ..Config::default() })]

    #[test]
    fn obj_parser_never_panics(e in edits()) {
        let bytes = mutate(OBJ_SEED.as_bytes(), &e);
        load(&bytes, Format::Obj);
        let _ = obj::parse(&bytes, Path::new("fuzz.obj"));
    }

    #[test]
    fn ply_parser_never_panics(e in edits(), binary in any::<bool>()) {
        let seed = if binary { ply_binary_seed() } else { PLY_ASCII_SEED.as_bytes().to_vec() };
        let bytes = mutate(&seed, &e);
        load(&bytes, Format::Ply);
        let _ = ply::parse(&bytes, Path::new("fuzz.ply"));
    }

    #[test]
    fn scene_parser_never_panics(e in edits()) {
        let bytes = mutate(SCENE_SEED.as_bytes(), &e);
        let text = String::from_utf8_lossy(&bytes);
        if let Err(err) = parse_scene(&text) {
            prop_assert!(!err.to_string().is_empty());
        }
    }

    #[test]
    fn predicate_parser_never_panics(e in edits(), k in 0..PREDICATE_SEEDS.len(), x in -2.0..2.0f64) {
        let bytes = mutate(PREDICATE_SEEDS[k].as_bytes(), &e);
        let text = String::from_utf8_lossy(&bytes);
        let vars = crate::scenes::predicate::Vars { x, y: 0.5, z: -x, u: 0.25, v: 0.75, i: 3.0 };
        match Predicate::parse(&text) {
            Ok(p) => { let _ = p.eval(&vars); }
            Err(err) => prop_assert!(err.column >= 1 && !err.message.is_empty()),
        }
        if let Ok(ex) = Expr::parse(&text) {
            let _ = ex.eval(&vars);
        }
    }
}
