//! Mesh file I/O: the curated corpus of malformed files, round trips through the writers and
//! hand-made fixtures, writer refusals, atomic writes, and the seeded mutation test.
//!
//! None of these tests needs the library's mesh topology: they call the byte parsers, which
//! return a `RawMesh` before `Mesh::try_new`.

mod common;

use std::panic;
use std::path::Path;

use common::atomic::{tmp_path, write_atomic};
use common::input::{self, obj, ply, LoadError, RawMesh, MAX_ELEMENTS};
use common::meshio::{write_obj, write_ply, PlyEncoding, PlyFloat, PlyOptions, WriteError};
use common::{bin_header, bin_triangle, variant, Bytes, Rng};
use cosserat::rng::SplitMix64;
use cosserat::{Point3, Vec2, Vec3};

// ---------------------------------------------------------------------------------------
// Curated corpus
// ---------------------------------------------------------------------------------------

/// One malformed file: its bytes, the expected variant and substrings the message must
/// contain (file, line or offset, element).
struct Case {
    name: &'static str,
    file: &'static str,
    bytes: Vec<u8>,
    variant: &'static str,
    needles: Vec<String>,
}

fn case(
    name: &'static str,
    file: &'static str,
    bytes: impl Into<Vec<u8>>,
    variant: &'static str,
    needles: &[&str],
) -> Case {
    Case {
        name,
        file,
        bytes: bytes.into(),
        variant,
        needles: needles.iter().map(|s| (*s).to_owned()).collect(),
    }
}

const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

fn ascii_ply(vertex_lines: &str, face_lines: &str, n_v: usize, n_f: usize) -> String {
    format!(
        "ply\nformat ascii 1.0\nelement vertex {n_v}\nproperty float x\nproperty float y\nproperty float z\nelement face {n_f}\nproperty list uchar int vertex_indices\nend_header\n{vertex_lines}{face_lines}"
    )
}

/// The ASCII PLY body starts at line 10.
fn ascii_tri_with(v1: &str) -> String {
    ascii_ply(
        &format!("0.0 0.0 0.0\n{v1}\n0.0 1.0 0.0\n"),
        "3 0 1 2\n",
        3,
        1,
    )
}

/// The OBJ corpus: [`obj_vertex_cases`], [`obj_face_cases`], then [`obj_other_cases`].
fn obj_cases() -> Vec<Case> {
    let mut cases = obj_vertex_cases();
    cases.extend(obj_face_cases());
    cases.extend(obj_other_cases());
    cases
}

/// Empty files and bad `v` lines.
fn obj_vertex_cases() -> Vec<Case> {
    vec![
        case(
            "obj empty file",
            "e.obj",
            "",
            "Empty",
            &["e.obj", "0 vertices and 0 faces"],
        ),
        case(
            "obj only comments",
            "c.obj",
            "# nothing\n\n# here\n",
            "Empty",
            &["c.obj", "0 vertices"],
        ),
        case(
            "obj vertices without faces",
            "nf.obj",
            TRI,
            "Empty",
            &["3 vertices and 0 faces"],
        ),
        case(
            "obj nan",
            "a.obj",
            "v 0 0 0\nv nan 0 0\n",
            "NonFinite",
            &["a.obj", "line 2", "vertex 1", "`nan`", "axis 0"],
        ),
        case(
            "obj inf",
            "a.obj",
            "v 0 inf 0\n",
            "NonFinite",
            &["line 1", "vertex 0", "axis 1"],
        ),
        case(
            "obj Infinity",
            "a.obj",
            "v 0 0 -Infinity\n",
            "NonFinite",
            &["line 1", "axis 2"],
        ),
        case(
            "obj 1e400",
            "a.obj",
            "v 1e400 0 0\n",
            "NonFinite",
            &["line 1", "`1e400`"],
        ),
        case(
            "obj -1e400",
            "a.obj",
            "v 0 -1e400 0\n",
            "NonFinite",
            &["`-1e400`", "axis 1"],
        ),
        case(
            "obj 1e-400 underflow",
            "a.obj",
            "v 0 0 0\nv 1 0 0\nv 1e-400 1 0\n",
            "Underflow",
            &["line 3", "vertex 2", "`1e-400`"],
        ),
        case(
            "obj subnormal",
            "a.obj",
            "v 1e-310 0 0\n",
            "Underflow",
            &["line 1", "vertex 0"],
        ),
        case(
            "obj two coordinates",
            "a.obj",
            "v 0 0\n",
            "Syntax",
            &["line 1", "vertex 0", "2 values"],
        ),
        case(
            "obj garbage coordinate",
            "a.obj",
            "v 0 0 0\nv 0 0 abc\n",
            "Syntax",
            &["line 2", "vertex 1", "`abc`"],
        ),
        case(
            "obj too many coordinates",
            "a.obj",
            "v 0 0 0 0 0 0 0\n",
            "Syntax",
            &["line 1", "vertex 0", "`0`"],
        ),
    ]
}

/// Bad `f` lines.
fn obj_face_cases() -> Vec<Case> {
    vec![
        case(
            "obj quad",
            "q.obj",
            format!("{TRI}v 1 1 0\nf 1 2 4 3\n"),
            "NonTriangle",
            &["line 5", "face 0", "4 corners"],
        ),
        case(
            "obj two-corner face",
            "a.obj",
            format!("{TRI}f 1 2 3\nf 1 2\n"),
            "NonTriangle",
            &["line 5", "face 1", "2 corners"],
        ),
        case(
            "obj f 999999//1",
            "a.obj",
            format!("{TRI}vn 0 0 1\nf 999999//1 1//1 2//1\n"),
            "IndexOutOfRange",
            &["line 5", "face 0", "vertex index 999999"],
        ),
        case(
            "obj f -100 -100 -100",
            "a.obj",
            format!("{TRI}f -100 -100 -100\n"),
            "IndexOutOfRange",
            &["line 4", "face 0", "index -100", "3 defined"],
        ),
        case(
            "obj index 0",
            "a.obj",
            format!("{TRI}f 0 1 2\n"),
            "IndexOutOfRange",
            &["line 4", "index 0"],
        ),
        case(
            "obj index 2^63",
            "a.obj",
            format!("{TRI}f 1 2 9223372036854775808\n"),
            "IndexOutOfRange",
            &["line 4", "9223372036854775808"],
        ),
        case(
            "obj index -2^63",
            "a.obj",
            format!("{TRI}f 1 2 -9223372036854775808\n"),
            "IndexOutOfRange",
            &["line 4", "-9223372036854775808"],
        ),
        case(
            "obj index 2^40",
            "a.obj",
            format!("{TRI}f 1 2 1099511627776\n"),
            "IndexOutOfRange",
            &["line 4", "1099511627776"],
        ),
        case(
            "obj forward index past the end",
            "a.obj",
            format!("{TRI}f 1 2 3\nf 1 2 5\n"),
            "IndexOutOfRange",
            &["line 5", "face 1", "index 5", "3 defined"],
        ),
        case(
            "obj garbage index",
            "a.obj",
            format!("{TRI}f 1 2 x\n"),
            "Syntax",
            &["line 4", "face 0", "`x`"],
        ),
        case(
            "obj tobj overflow crasher vt",
            "a.obj",
            format!("{TRI}vt 0 0\nf 1/-9223372036854775807 2 3\n"),
            "IndexOutOfRange",
            &["line 5", "texture coordinate index"],
        ),
        case(
            "obj normal index out of range",
            "a.obj",
            format!("{TRI}vn 0 0 1\nf 1//5 2//1 3//1\n"),
            "IndexOutOfRange",
            &["line 5", "normal index 5"],
        ),
        case(
            "obj empty normal index",
            "a.obj",
            format!("{TRI}f 1/1/ 2 3\n"),
            "Syntax",
            &["line 4", "face 0"],
        ),
        case(
            "obj four-part corner",
            "a.obj",
            format!("{TRI}f 1/1/1/1 2 3\n"),
            "Syntax",
            &["line 4", "`1/1/1/1`"],
        ),
    ]
}

/// Bad bytes and statements, an over-long line, and bad `vt` / `vn` lines.
fn obj_other_cases() -> Vec<Case> {
    let long = format!("{TRI}# {}\nf 1 2 3\n", "x".repeat(1 << 21));
    vec![
        case(
            "obj invalid utf-8",
            "u.obj",
            b"v 0 0 0\nv 0 0 \xff\n".to_vec(),
            "InvalidUtf8",
            &["u.obj", "line 2"],
        ),
        case(
            "obj NUL byte",
            "a.obj",
            b"v 0 0 0\x00\n".to_vec(),
            "Syntax",
            &["line 1", "vertex 0"],
        ),
        case(
            "obj unknown statement",
            "a.obj",
            "v 0 0 0\nxyz 1 2\n",
            "Syntax",
            &["line 2", "`xyz`"],
        ),
        case(
            "obj polyline",
            "a.obj",
            format!("{TRI}l 1 2\n"),
            "Unsupported",
            &["line 4", "`l`"],
        ),
        case(
            "obj line over 1 MiB",
            "a.obj",
            long,
            "LineTooLong",
            &["line 4", "2097154 bytes"],
        ),
        case(
            "obj vt nan",
            "a.obj",
            format!("{TRI}vt 0 nan\n"),
            "NonFinite",
            &["line 4", "texture coordinate 0", "axis 1"],
        ),
        case(
            "obj vn garbage",
            "a.obj",
            format!("{TRI}vn 0 0 z\n"),
            "Syntax",
            &["line 4", "normal 0", "`z`"],
        ),
    ]
}

fn ply_cases() -> Vec<Case> {
    let le = false;
    let be = true;
    let hdr = |n_v: u64, n_f: u64| bin_header(le, n_v, n_f);
    let h_len = hdr(3, 1).len();
    let verts = |b: Bytes| {
        let mut b = b;
        for p in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for x in p {
                b = b.f64(x);
            }
        }
        b
    };
    let tri = bin_triangle(le);
    // Offsets in the standard triangle: vertex i axis a at h + 24 i + 8 a; face count at
    // h + 72, corner c at h + 73 + 4 c.
    let nan_at_v1y = {
        let mut b = tri.clone();
        b[h_len + 24 + 8..h_len + 24 + 16].copy_from_slice(&f64::NAN.to_le_bytes());
        b
    };
    let sub_at_v2z = {
        let mut b = tri.clone();
        b[h_len + 48 + 16..h_len + 48 + 24].copy_from_slice(&1e-310f64.to_le_bytes());
        b
    };
    let f32_header = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n";
    let f32_tri = |x1: f32, last: u32| {
        Bytes::new(f32_header, be)
            .f32(0.0)
            .f32(0.0)
            .f32(0.0)
            .f32(x1)
            .f32(0.0)
            .f32(0.0)
            .f32(0.0)
            .f32(1.0)
            .f32(0.0)
            .u8(3)
            .u32(0)
            .u32(1)
            .u32(last)
            .done()
    };
    let f32_h = f32_header.len();
    let char_count_header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list char int vertex_indices\nend_header\n";
    let uint_count_header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
    let junk_list_header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nproperty list uchar uchar junk\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    // Vertices with a skipped `junk` list of the given lengths; the list bytes are written
    // only when `write_junk`; then `tail`.
    let junk_list = |lens: [u8; 3], write_junk: bool, tail: &[u8]| {
        let mut b = Bytes::new(junk_list_header, le);
        for (i, p) in [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
            .iter()
            .enumerate()
        {
            for &x in p {
                b = b.f64(x);
            }
            b = b.u8(lens[i]);
            if write_junk {
                b = b.raw(&vec![7u8; lens[i] as usize]);
            }
        }
        b.raw(tail).done()
    };
    let j_h = junk_list_header.len();
    let uint_list_face_header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nelement extra 1\nproperty list uint int values\nend_header\n";
    let minimal = |body: &str| format!("ply\nformat ascii 1.0\n{body}end_header\n");
    let v_o = |i: usize, a: usize| (h_len + 24 * i + 8 * a).to_string();

    vec![
        case("ply empty file", "e.ply", "", "Empty", &["e.ply"]),
        case("ply bad magic", "m.ply", "plx\nformat ascii 1.0\nend_header\n", "BadMagic", &["m.ply", "line 1"]),
        case("ply no end_header", "h.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n", "MissingEndHeader", &["h.ply", "end_header"]),
        case("ply format version 2.0", "a.ply", minimal("format ascii 2.0\n").replacen("format ascii 1.0\n", "", 1), "UnknownFormat", &["line 2", "ascii 2.0"]),
        case("ply unknown format", "a.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n", "UnknownFormat", &["line 2", "binary_middle_endian"]),
        case("ply no format line", "a.ply", "ply\nelement vertex 1\nproperty float x\nend_header\n", "UnknownFormat", &["line 4", "no format line"]),
        case("ply count 2^64-1", "a.ply", hdr(u64::MAX, 1), "CountTooLarge", &["line 3", "`vertex`", "18446744073709551615"]),
        case("ply count 2^64 overflows u64", "a.ply", hdr(1, 1).replace("vertex 1", "vertex 18446744073709551616"), "CountTooLarge", &["line 3", "18446744073709551616"]),
        case("ply count 2^40", "a.ply", hdr(1 << 40, 1), "CountTooLarge", &["line 3", "1099511627776"]),
        case("ply face count 2^40", "a.ply", hdr(3, 1 << 40), "CountTooLarge", &["line 7", "`face`"]),
        case("ply count over remaining bytes", "a.ply", verts(Bytes::new(&hdr(1000, 1), le)).done(), "CountExceedsData", &["line 3", "`vertex`", "1000 entries of at least 24 bytes", "only 72 bytes"]),
        case("ply face count over remaining bytes", "a.ply", verts(Bytes::new(&hdr(3, 10), le)).u8(3).done(), "CountExceedsData", &["line 7", "`face`", "at least 13 bytes", "only 1 bytes"]),
        case("ply ascii count over remaining bytes", "a.ply", ascii_ply("0 0 0\n", "", 99_999_999, 1), "CountExceedsData", &["line 3", "99999999 entries"]),
        case("ply negative count", "a.ply", minimal("element vertex -1\n"), "Syntax", &["line 3", "`-1`", "non-negative element count"]),
        case("ply garbage count", "a.ply", minimal("element vertex 3x\n"), "Syntax", &["line 3", "`3x`"]),
        case("ply missing z", "a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0\n3 0 0 0\n", "MissingProperty", &["property `z` of element `vertex`"]),
        case("ply missing face element", "a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n", "MissingProperty", &["element `face`"]),
        case("ply scalar vertex_indices", "a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty int vertex_indices\nend_header\n0 0 0\n0\n", "MissingProperty", &["integer list property `vertex_indices`"]),
        case("ply float index list", "a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n3 0 0 0\n", "MissingProperty", &["vertex_indices"]),
        case("ply unknown type", "a.ply", minimal("element vertex 1\nproperty quad x\n"), "Syntax", &["line 4", "`quad`"]),
        case("ply property before element", "a.ply", minimal("property float x\n"), "Syntax", &["line 3", "`element` line before"]),
        case("ply list-valued x", "a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1 0 0 0\n3 0 0 0\n", "Unsupported", &["line 3", "list-valued property `x`"]),
        case("ply duplicate element", "a.ply", minimal("element vertex 1\nproperty float x\nelement vertex 1\n"), "Syntax", &["line 5", "`vertex`"]),
        case("ply duplicate property", "a.ply", minimal("element vertex 1\nproperty float x\nproperty double x\n"), "Syntax", &["line 5", "`x`"]),
        case("ply element without properties", "a.ply", minimal("element vertex 1\nelement face 1\nproperty list uchar int vertex_indices\n"), "Syntax", &["line 3", "without properties"]),
        case("ply invalid utf-8 in header", "a.ply", b"ply\nformat ascii 1.0\ncomment \xc3\x28\nend_header\n".to_vec(), "InvalidUtf8", &["line 3"]),
        case("ply binary nan", "b.ply", nan_at_v1y, "NonFinite", &["b.ply", &format!("byte offset {}", v_o(1, 1)), "vertex 1", "axis 1"]),
        case("ply binary subnormal f64", "b.ply", sub_at_v2z, "Underflow", &[&format!("byte offset {}", v_o(2, 2)), "vertex 2", "axis 2"]),
        case("ply binary BE f32 inf", "b.ply", f32_tri(f32::INFINITY, 2), "NonFinite", &[&format!("byte offset {}", f32_h + 12), "vertex 1", "axis 0"]),
        case("ply binary BE f32 subnormal", "b.ply", f32_tri(1e-40, 2), "Underflow", &[&format!("byte offset {}", f32_h + 12), "vertex 1"]),
        case("ply binary BE index 2^32-1", "b.ply", f32_tri(1.0, u32::MAX), "IndexOutOfRange", &[&format!("byte offset {}", f32_h + 36 + 1 + 8), "face 0", "index 4294967295", "3 defined"]),
        case("ply binary negative index", "b.ply", verts(Bytes::new(&hdr(3, 1), le)).u8(3).i32(0).i32(-1).i32(2).done(), "IndexOutOfRange", &[&format!("byte offset {}", h_len + 77), "face 0", "index -1"]),
        case("ply binary negative list length", "b.ply", verts(Bytes::new(char_count_header, le)).u8(0xFF).i32(0).i32(1).i32(2).done(), "BadListLength", &[&format!("byte offset {}", char_count_header.len() + 72), "face 0", "length -1"]),
        case("ply binary list length 2^31", "b.ply", verts(Bytes::new(uint_count_header, le)).u32(1 << 31).i32(0).i32(1).i32(2).done(), "NonTriangle", &["face 0", "2147483648 corners"]),
        case("ply binary quad", "b.ply", verts(Bytes::new(&hdr(3, 1), le)).u8(4).i32(0).i32(1).i32(2).i32(0).done(), "NonTriangle", &[&format!("byte offset {}", h_len + 72), "face 0", "4 corners"]),
        case("ply binary other list 2^31", "b.ply", verts(Bytes::new(uint_list_face_header, le)).u8(3).i32(0).i32(1).i32(2).u32(1 << 31).done(), "BadListLength", &["element `extra` 0", "2147483648"]),
        // 88 bytes pass the up-front size check (3 × 25 + 13), but vertex 1's 12 list bytes
        // leave only the face's length byte: the data ends at corner 0 (byte j_h + 88).
        case("ply binary truncated after a skipped list", "b.ply", junk_list([0, 12, 0], true, &[3]), "Truncated", &[&format!("byte offset {}", j_h + 88), "face 0", "corner 0"]),
        case("ply binary list longer than the data", "b.ply", junk_list([0, 40, 0], false, &[3; 13]), "BadListLength", &[&format!("byte offset {}", j_h + 49), "vertex 1", "length 40"]),
        case("ply binary trailing data", "b.ply", [tri.clone(), b"\0\0".to_vec()].concat(), "TrailingData", &[&format!("byte offset {}", tri.len()), "2 bytes"]),
        case("ply binary missing end of face", "b.ply", verts(Bytes::new(&hdr(3, 1), le)).u8(3).i32(0).i32(1).done(), "CountExceedsData", &["`face`", "only 9 bytes"]),
        case("ply ascii garbage", "a.ply", ascii_tri_with("1 0 zz"), "Syntax", &["line 11", "vertex 1", "`zz`"]),
        case("ply ascii nan", "a.ply", ascii_tri_with("nan 0 0"), "NonFinite", &["line 11", "vertex 1", "`nan`"]),
        case("ply ascii 1e400", "a.ply", ascii_tri_with("1 1e400 0"), "NonFinite", &["line 11", "axis 1", "`1e400`"]),
        case("ply ascii -1e400", "a.ply", ascii_tri_with("1 0 -1e400"), "NonFinite", &["line 11", "axis 2"]),
        case("ply ascii 1e-400", "a.ply", ascii_tri_with("1e-400 0 0"), "Underflow", &["line 11", "vertex 1"]),
        case("ply ascii index -1", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "3 0 -1 2\n", 3, 1), "IndexOutOfRange", &["line 13", "face 0", "index -1"]),
        case("ply ascii index 3", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "3 0 1 3\n", 3, 1), "IndexOutOfRange", &["line 13", "index 3", "3 defined"]),
        case("ply ascii index overflow", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "3 0 1 99999999999999999999\n", 3, 1), "IndexOutOfRange", &["line 13", "99999999999999999999"]),
        case("ply ascii negative list length", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "-3 0 1 2\n", 3, 1), "BadListLength", &["line 13", "face 0", "-3"]),
        case("ply ascii list length over uchar", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "300 0 1 2\n", 3, 1), "BadListLength", &["line 13", "300"]),
        case("ply ascii quad", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "4 0 1 2 0\n", 3, 1), "NonTriangle", &["line 13", "4 corners"]),
        case("ply ascii extra token", "a.ply", ascii_tri_with("1 0 0 7"), "Syntax", &["line 11", "vertex 1", "`7`"]),
        case("ply ascii missing value", "a.ply", ascii_tri_with("1 0"), "Syntax", &["line 11", "vertex 1", "property `z`"]),
        case("ply ascii truncated records", "a.ply", ascii_ply("0.000000 0.000000 0.000000\n1.000000 0.000000 0.000000\n", "", 3, 1), "Truncated", &["line 12", "vertex 2"]),
        case("ply ascii trailing line", "a.ply", ascii_ply("0 0 0\n1 0 0\n0 1 0\n", "3 0 1 2\n3 0 1 2\n", 3, 1), "TrailingData", &["line 14", "8 bytes"]),
        case("ply ascii invalid utf-8", "a.ply", [ascii_ply("0 0 0\n", "", 3, 1).into_bytes(), b"1 \xff 0\n0 1 0\n3 0 1 2\n".to_vec()].concat(), "InvalidUtf8", &["line 11"]),
        case("ply no vertices", "a.ply", ascii_ply("", "", 0, 0), "Empty", &["0 vertices and 0 faces"]),
    ]
}

#[test]
fn curated_corpus_gives_the_exact_error_variant_and_location() {
    let cases: Vec<Case> = obj_cases().into_iter().chain(ply_cases()).collect();
    let mut failures = Vec::new();
    let mut panics = 0;
    for c in &cases {
        let path = Path::new(c.file);
        let format = input::Format::from_path(path).unwrap();
        let bytes = c.bytes.clone();
        let result = panic::catch_unwind(|| input::parse_bytes(&bytes, format, path));
        let Ok(result) = result else {
            panics += 1;
            failures.push(format!("{}: PANIC", c.name));
            continue;
        };
        match result {
            Ok(_) => failures.push(format!("{}: accepted, expected {}", c.name, c.variant)),
            Err(e) => {
                let msg = e.to_string();
                if variant(&e) != c.variant {
                    failures.push(format!(
                        "{}: got {} ({msg}), expected {}",
                        c.name,
                        variant(&e),
                        c.variant
                    ));
                }
                if !msg.contains(c.file) {
                    failures.push(format!("{}: message does not name the file: {msg}", c.name));
                }
                for n in &c.needles {
                    if !msg.contains(n.as_str()) {
                        failures.push(format!("{}: message lacks `{n}`: {msg}", c.name));
                    }
                }
            }
        }
    }
    println!(
        "n_malformed_cases = {}, n_failures = {}, n_panics = {panics}",
        cases.len(),
        failures.len()
    );
    assert!(cases.len() >= 80, "corpus shrank to {}", cases.len());
    assert!(
        failures.is_empty(),
        "{} corpus failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn error_fields_name_the_element() {
    let p = Path::new("f.obj");
    match obj::parse(format!("{TRI}f 1 2 3\nf 3 2 1 1\n").as_bytes(), p) {
        Err(LoadError::NonTriangle {
            at: input::At::Line(5),
            face: 1,
            corners: 4,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match obj::parse(b"v 0 0 0\nv 0 1e400 0\n", p) {
        Err(LoadError::NonFinite {
            at: input::At::Line(2),
            element: input::Element::Vertex(1),
            axis: 1,
            token,
            ..
        }) => {
            assert_eq!(token, "1e400");
        }
        other => panic!("{other:?}"),
    }
    // Relative index -4 with 3 vertices defined points before the first vertex.
    match obj::parse(format!("{TRI}f -1 -2 -4\n").as_bytes(), p) {
        Err(LoadError::IndexOutOfRange {
            face: 0,
            kind: "vertex",
            index,
            count: 3,
            ..
        }) => assert_eq!(index, "-4"),
        other => panic!("{other:?}"),
    }
    let h = bin_header(false, 3, 1).len() as u64;
    let mut b = bin_triangle(false);
    let at = h as usize + 73 + 8;
    b[at..at + 4].copy_from_slice(&7i32.to_le_bytes());
    match ply::parse(&b, Path::new("t.ply")) {
        Err(LoadError::IndexOutOfRange {
            at: input::At::Byte(o),
            face: 0,
            index,
            count: 3,
            ..
        }) => {
            assert_eq!(o, h + 81);
            assert_eq!(index, "7");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn files_over_two_gib_are_refused_from_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.ply");
    let f = std::fs::File::create(&path).unwrap();
    // Sparse: no data is written or read.
    f.set_len(input::MAX_FILE_BYTES + 1).unwrap();
    match input::read_file(&path) {
        Err(LoadError::TooLarge { bytes, limit, .. }) => {
            assert_eq!(bytes, (2 << 30) + 1);
            assert_eq!(limit, 2 << 30);
        }
        other => panic!("{:?}", other.map(|v| v.len())),
    }
    assert!(matches!(
        input::load_mesh(&path),
        Err(LoadError::TooLarge { .. })
    ));
    assert!(matches!(
        input::load_mesh(&dir.path().join("none.obj")),
        Err(LoadError::Io { .. })
    ));
    assert!(matches!(
        input::load_mesh(&dir.path().join("m.stl")),
        Err(LoadError::UnknownExtension { .. })
    ));
}

/// The texture coordinates (0, 0), (1, 0), (0, 1) of the fixtures' unit triangle.
fn unit_triangle_uvs() -> Vec<Vec2> {
    vec![Vec2::new(0., 0.), Vec2::new(1., 0.), Vec2::new(0., 1.)]
}

#[test]
fn obj_negative_indices_forward_references_and_uvs() {
    let p = Path::new("ok.obj");
    let text = "# header\nv 0 0 0\nv 1 0 0\nvt 0 0\nvt 1 0\no sheet\ng part\nf 1/1 2/2 3/3\nv 0 1 0\nvt 0 1\ns off\nusemtl red\nf -3/-3 -1/-1 -2/-2\n";
    let m = obj::parse(text.as_bytes(), p).unwrap();
    assert_eq!(
        m.positions,
        vec![
            Point3::new(0., 0., 0.),
            Point3::new(1., 0., 0.),
            Point3::new(0., 1., 0.)
        ]
    );
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 1]]);
    assert_eq!(m.uvs, Some(unit_triangle_uvs()));
    assert!(m.notes.is_empty(), "{:?}", m.notes);

    // Face-varying texture coordinates are dropped with a note.
    let fv = obj::parse(
        format!("{TRI}vt 0 0\nvt 1 0\nvt 0 1\nf 1/2 2/1 3/3\n").as_bytes(),
        p,
    )
    .unwrap();
    assert_eq!(fv.uvs, None);
    assert_eq!(fv.notes.len(), 1);
    assert!(
        fv.notes[0].contains("3 texture coordinates (vt) ignored"),
        "{}",
        fv.notes[0]
    );

    // v with w, or with a colour, is accepted; CRLF line ends too.
    let w = obj::parse(
        b"v 0 0 0 1\r\nv 1 0 0 0.5 0.5 0.5\r\nv 0 1 0\r\nf 1 2 3\r\n",
        p,
    )
    .unwrap();
    assert_eq!(w.positions[1], Point3::new(1., 0., 0.));
    assert_eq!(w.faces, vec![[0, 1, 2]]);
}

#[test]
fn ply_notes_list_ignored_elements_and_properties() {
    let text = "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty float s\nproperty float t\nelement face 1\nproperty list uchar int vertex_indices\nproperty uchar flags\nelement edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n0 0 0 255 0 0\n1 0 0 0 1 0\n0 1 0 10 0 1\n3 0 1 2 9\n\n0 1\n";
    let m = ply::parse(text.as_bytes(), Path::new("n.ply")).unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2]]);
    assert_eq!(m.uvs, Some(unit_triangle_uvs()));
    assert_eq!(
        m.notes,
        vec![
            "PLY `vertex` properties ignored: red".to_owned(),
            "PLY `face` properties ignored: flags".to_owned(),
            "PLY element `edge` (1 entries) ignored".to_owned(),
        ]
    );
}

// ---------------------------------------------------------------------------------------
// Round trips
// ---------------------------------------------------------------------------------------

/// A 3×3-vertex grid with awkward values: -0, 1/3, 1e-7, 1e20, 0.1 + 0.2.
fn sample() -> (Vec<Point3>, Vec<[u32; 3]>, Vec<Vec2>) {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    for j in 0..3 {
        for i in 0..3 {
            let (u, v) = (f64::from(i) / 3.0, f64::from(j) * 0.1 + 0.2);
            positions.push(Point3::new(
                u,
                v,
                if (i + j) % 2 == 0 {
                    -0.0
                } else {
                    1e-7 * f64::from(i + 1)
                },
            ));
            uvs.push(Vec2::new(u, v * 1e20));
        }
    }
    positions[4].z = 1e20;
    let mut faces = Vec::new();
    for j in 0..2u32 {
        for i in 0..2u32 {
            let a = j * 3 + i;
            faces.push([a, a + 1, a + 4]);
            faces.push([a, a + 4, a + 3]);
        }
    }
    (positions, faces, uvs)
}

fn bits3(p: &[Point3]) -> Vec<[u64; 3]> {
    p.iter()
        .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
        .collect()
}
fn bits2(p: &[Vec2]) -> Vec<[u64; 2]> {
    p.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
}
fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn obj_round_trip_is_bit_exact() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, faces, uvs) = sample();
    for with_uvs in [false, true] {
        let path = dir.path().join(format!("m{with_uvs}.obj"));
        write_obj(&path, &positions, &faces, with_uvs.then_some(&uvs[..])).unwrap();
        assert!(!tmp_path(&path).exists());
        let back: RawMesh = obj::parse(&input::read_file(&path).unwrap(), &path).unwrap();
        assert_eq!(bits3(&back.positions), bits3(&positions));
        assert_eq!(back.faces, faces);
        assert_eq!(
            back.uvs.as_deref().map(bits2),
            with_uvs.then(|| bits2(&uvs))
        );
        assert!(back.notes.is_empty());
    }
}

#[test]
fn ply_round_trip_is_bit_exact_in_all_encodings() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, faces, _) = sample();
    let k1: Vec<f64> = (0..9).map(|i| f64::from(i) * 0.7 - 2.1).collect();
    let h: Vec<f64> = (0..9).map(|i| 1.0 / (f64::from(i) + 3.0)).collect();
    let normals: Vec<Vec3> = (0..9)
        .map(|i| Vec3::new(0.0, f64::from(i).sin(), 1.0).normalize())
        .collect();
    let grad: Vec<Vec3> = (0..9)
        .map(|i| Vec3::new(f64::from(i), -1e-300, 1e300))
        .collect();
    for encoding in [
        PlyEncoding::Ascii,
        PlyEncoding::BinaryLittleEndian,
        PlyEncoding::BinaryBigEndian,
    ] {
        let path = dir.path().join(format!("{encoding:?}.ply"));
        let options = PlyOptions {
            encoding,
            ..PlyOptions::default()
        };
        write_ply(
            &path,
            &positions,
            &faces,
            &[("k1", &k1), ("H", &h)],
            &[("normal", &normals), ("grad", &grad)],
            &options,
        )
        .unwrap();
        let bytes = input::read_file(&path).unwrap();
        let names = ["k1", "H", "nx", "ny", "nz", "grad_x", "grad_y", "grad_z"];
        let (back, props) = ply::parse_with(&bytes, &path, &names).unwrap();
        assert_eq!(bits3(&back.positions), bits3(&positions), "{encoding:?}");
        assert_eq!(back.faces, faces, "{encoding:?}");
        assert_eq!(back.uvs, None);
        assert_eq!(bits(&props[0]), bits(&k1), "{encoding:?}");
        assert_eq!(bits(&props[1]), bits(&h), "{encoding:?}");
        for a in 0..3 {
            let n: Vec<f64> = normals.iter().map(|n| n[a]).collect();
            let g: Vec<f64> = grad.iter().map(|g| g[a]).collect();
            assert_eq!(bits(&props[2 + a]), bits(&n), "{encoding:?} axis {a}");
            assert_eq!(bits(&props[5 + a]), bits(&g), "{encoding:?} axis {a}");
        }
        let name = match encoding {
            PlyEncoding::Ascii => "ascii",
            PlyEncoding::BinaryLittleEndian => "binary_little_endian",
            PlyEncoding::BinaryBigEndian => "binary_big_endian",
        };
        assert_eq!(ply::encoding_name(&bytes), Some(name));
    }
}

#[test]
fn ply_f32_output_rounds_to_nearest_f32() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, faces, _) = sample();
    let e: Vec<f64> = (0..9).map(|i| 0.1 * f64::from(i) + 1e-9).collect();
    for encoding in [PlyEncoding::Ascii, PlyEncoding::BinaryLittleEndian] {
        let path = dir.path().join(format!("f32{encoding:?}.ply"));
        let options = PlyOptions {
            encoding,
            position_type: PlyFloat::F32,
            property_type: PlyFloat::F32,
        };
        write_ply(
            &path,
            &positions,
            &faces,
            &[("error_metric", &e)],
            &[],
            &options,
        )
        .unwrap();
        let bytes = input::read_file(&path).unwrap();
        let (back, props) = ply::parse_with(&bytes, &path, &["error_metric"]).unwrap();
        let want: Vec<f64> = e.iter().map(|&x| f64::from(x as f32)).collect();
        assert_eq!(bits(&props[0]), bits(&want), "{encoding:?}");
        for (p, q) in back.positions.iter().zip(&positions) {
            for a in 0..3 {
                assert_eq!(p[a] as f32, q[a] as f32, "{encoding:?}");
            }
        }
        assert_eq!(back.faces, faces);
    }
}

/// Big-endian fixture written byte by byte (not by our writer): float positions, `uint8`
/// count, `int32` indices, an ignored `ushort` property; two triangles of a unit square.
#[test]
fn hand_made_big_endian_fixture_reads_exactly() {
    let header = "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty ushort flags\nelement face 2\nproperty list uint8 int32 vertex_indices\nend_header\n";
    let mut b = Bytes::new(header, true);
    let pts = [
        [0.0f32, 0.0, 0.5],
        [1.0, 0.0, -0.25],
        [1.0, 1.0, 3.0e-3],
        [0.0, 1.0, 1.0e10],
    ];
    for p in pts {
        b = b.f32(p[0]).f32(p[1]).f32(p[2]).u16(0xBEEF);
    }
    let bytes = b
        .u8(3)
        .i32(0)
        .i32(1)
        .i32(2)
        .u8(3)
        .i32(0)
        .i32(2)
        .i32(3)
        .done();
    // Spot-check the encoding by hand: 1.0f32 is 3F 80 00 00 in big-endian.
    let h = header.len();
    assert_eq!(&bytes[h + 14..h + 18], &[0x3F, 0x80, 0x00, 0x00]);
    let m = ply::parse(&bytes, Path::new("be.ply")).unwrap();
    let want: Vec<Point3> = pts
        .iter()
        .map(|p| Point3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
        .collect();
    assert_eq!(bits3(&m.positions), bits3(&want));
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(
        m.notes,
        vec!["PLY `vertex` properties ignored: flags".to_owned()]
    );

    // The same mesh with integer coordinates (short) and uint indices, little-endian.
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty short x\nproperty short y\nproperty short z\nelement face 2\nproperty list ushort uint vertex_indices\nend_header\n";
    let mut b = Bytes::new(header, false);
    for p in [[0i16, 0, -7], [1, 0, 0], [1, 1, 0], [0, 1, 32767]] {
        b = b.i16(p[0]).i16(p[1]).i16(p[2]);
    }
    let bytes = b
        .u16(3)
        .u32(0)
        .u32(1)
        .u32(2)
        .u16(3)
        .u32(0)
        .u32(2)
        .u32(3)
        .done();
    let m = ply::parse(&bytes, Path::new("le.ply")).unwrap();
    assert_eq!(m.positions[0], Point3::new(0., 0., -7.));
    assert_eq!(m.positions[3], Point3::new(0., 1., 32767.));
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3]]);
}

// ---------------------------------------------------------------------------------------
// Writer refusals and atomicity
// ---------------------------------------------------------------------------------------

#[test]
fn writers_refuse_bad_data_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let (mut positions, faces, uvs) = sample();
    let o = PlyOptions::default();
    let k = vec![0.0; 9];
    let path = dir.path().join("bad.ply");
    let obj_path = dir.path().join("bad.obj");

    let mut bad_k = k.clone();
    bad_k[5] = f64::INFINITY;
    match write_ply(&path, &positions, &faces, &[("K", &bad_k)], &[], &o) {
        Err(WriteError::NonFinite {
            vertex: 5, what, ..
        }) => assert_eq!(what, "property `K`"),
        other => panic!("{other:?}"),
    }
    let big = vec![1e300; 9];
    let f32o = PlyOptions {
        property_type: PlyFloat::F32,
        ..o
    };
    assert!(matches!(
        write_ply(&path, &positions, &faces, &[("k2", &big)], &[], &f32o),
        Err(WriteError::NonFinite { vertex: 0, .. })
    ));
    assert!(matches!(
        write_ply(&path, &positions, &faces, &[("k1", &k[..8])], &[], &o),
        Err(WriteError::Length {
            expected: 9,
            found: 8,
            ..
        })
    ));
    assert!(matches!(
        write_ply(&path, &positions, &faces, &[("a b", &k)], &[], &o),
        Err(WriteError::BadName { .. })
    ));
    assert!(matches!(
        write_ply(&path, &positions, &faces, &[("x", &k)], &[], &o),
        Err(WriteError::BadName { .. })
    ));
    let v = vec![Vec3::zeros(); 9];
    assert!(matches!(
        write_ply(&path, &positions, &faces, &[("n_x", &k)], &[("n", &v)], &o),
        Err(WriteError::BadName { .. })
    ));
    assert!(matches!(
        write_ply(&path, &positions, &[[0, 1, 9]], &[], &[], &o),
        Err(WriteError::IndexOutOfRange {
            face: 0,
            index: 9,
            n_vertices: 9,
            ..
        })
    ));
    let mut bad_uvs = uvs.clone();
    bad_uvs[2].y = f64::NAN;
    assert!(matches!(
        write_obj(&obj_path, &positions, &faces, Some(&bad_uvs)),
        Err(WriteError::NonFinite { vertex: 2, .. })
    ));
    assert!(matches!(
        write_obj(&obj_path, &positions, &faces, Some(&uvs[..3])),
        Err(WriteError::Length { .. })
    ));
    positions[7].y = f64::NAN;
    match write_obj(&obj_path, &positions, &faces, None) {
        Err(e @ WriteError::NonFinite { vertex: 7, .. }) => {
            assert!(e.to_string().contains("position axis 1"), "{e}")
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        write_ply(&path, &positions, &faces, &[], &[], &o),
        Err(WriteError::NonFinite { vertex: 7, .. })
    ));
    // Nothing was created, not even a temporary.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn atomic_write_replaces_whole_files_and_cleans_up_on_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.obj");
    std::fs::write(&path, "old").unwrap();
    // A failing writer leaves the old file and no temporary.
    let err = write_atomic(&path, |w| {
        w.write_all(b"partial")?;
        Err(std::io::Error::other("boom"))
    });
    assert_eq!(err.unwrap_err().to_string(), "boom");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
    assert!(!tmp_path(&path).exists());
    assert_eq!(tmp_path(&path), dir.path().join("out.obj.tmp"));
    // A successful one replaces it.
    write_atomic(&path, |w| w.write_all(b"new")).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
    assert!(!tmp_path(&path).exists());
    // A missing directory is an I/O error naming the file.
    let (p, f, _) = sample();
    match write_obj(&dir.path().join("no/such/dir/m.obj"), &p, &f, None) {
        Err(e @ WriteError::Io { .. }) => assert!(e.to_string().contains("m.obj"), "{e}"),
        other => panic!("{other:?}"),
    }
}

// ---------------------------------------------------------------------------------------
// Seeded mutation
// ---------------------------------------------------------------------------------------

const REPLACEMENTS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e400",
    "-1e400",
    "1e-400",
    "-1",
    "-0",
    "0",
    "9223372036854775808",
    "18446744073709551615",
    "1099511627776",
    "2147483648",
    "3",
    "4",
    "x",
    "",
];

/// Byte ranges of ASCII number-like tokens (digits, signs, `.`, `e`) in `bytes`.
fn numeric_tokens(bytes: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() || bytes[i] == b'-' {
            let s = i;
            while i < bytes.len()
                && (bytes[i].is_ascii_alphanumeric() || b"+-.".contains(&bytes[i]))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(seed: &[u8], rng: &mut Rng, text: bool) -> Vec<u8> {
    let mut b = seed.to_vec();
    let rounds = 1 + rng.below(3);
    for _ in 0..rounds {
        if b.is_empty() {
            break;
        }
        match rng.below(if text { 7 } else { 6 }) {
            // Byte flip.
            0 => {
                let i = rng.below(b.len());
                b[i] ^= 1 << rng.below(8);
            }
            // Random byte.
            1 => {
                let i = rng.below(b.len());
                b[i] = rng.next_u64() as u8;
            }
            // Truncation.
            2 => {
                let n = rng.below(b.len());
                b.truncate(n);
            }
            // Count inflation: the digits after "element X " or a random 4-byte word set huge.
            3 => {
                let hay = String::from_utf8_lossy(&b).into_owned();
                if let Some(pos) = hay.find("element ") {
                    let rest = &hay[pos..];
                    if let Some(line_end) = rest.find('\n') {
                        let line = &rest[..line_end];
                        if let Some(sp) = line.rfind(' ') {
                            let new = [
                                "18446744073709551615",
                                "1099511627776",
                                "99999999",
                                "4294967296",
                                "-1",
                                "7",
                            ][rng.below(6)];
                            let s = pos + sp + 1;
                            let e = pos + line_end;
                            if e <= b.len() && s <= e {
                                b.splice(s..e, new.bytes());
                            }
                        }
                    }
                } else {
                    let i = rng.below(b.len());
                    let v = [0xFFu8, 0xFF, 0xFF, 0x7F];
                    for (k, x) in v.iter().enumerate() {
                        if i + k < b.len() {
                            b[i + k] = *x;
                        }
                    }
                }
            }
            // Delete a range.
            4 => {
                let s = rng.below(b.len());
                let e = (s + 1 + rng.below(16)).min(b.len());
                b.drain(s..e);
            }
            // Duplicate a range (repeated lines, extra records).
            5 => {
                let s = rng.below(b.len());
                let e = (s + 1 + rng.below(32)).min(b.len());
                let chunk = b[s..e].to_vec();
                b.splice(e..e, chunk);
            }
            // Numeric token replaced by a hostile value.
            _ => {
                let toks = numeric_tokens(&b);
                if !toks.is_empty() {
                    let (s, e) = toks[rng.below(toks.len())];
                    let r = REPLACEMENTS[rng.below(REPLACEMENTS.len())];
                    b.splice(s..e, r.bytes());
                }
            }
        }
    }
    b
}

/// The property every accepted input must have: indices in range, coordinates finite,
/// one uv per vertex, counts under the cap.
fn check_raw(m: &RawMesh) -> Result<(), String> {
    let n = m.positions.len();
    if n == 0 || m.faces.is_empty() || n as u64 > MAX_ELEMENTS {
        return Err(format!("bad counts {n} {}", m.faces.len()));
    }
    if let Some(f) = m.faces.iter().find(|f| f.iter().any(|&i| i as usize >= n)) {
        return Err(format!("face {f:?} out of range for {n} vertices"));
    }
    if m.positions
        .iter()
        .any(|p| !p.coords.iter().all(|x| x.is_finite() && !x.is_subnormal()))
    {
        return Err("non-finite position accepted".into());
    }
    if let Some(uv) = &m.uvs {
        if uv.len() != n || uv.iter().any(|u| !u.iter().all(|x| x.is_finite())) {
            return Err("bad uvs accepted".into());
        }
    }
    Ok(())
}

#[test]
fn seeded_mutation_never_panics_and_accepts_only_valid_raw_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let (positions, faces, uvs) = sample();
    let k: Vec<f64> = (0..9).map(f64::from).collect();
    let mut seeds: Vec<(&str, Vec<u8>, bool)> = Vec::new();
    let p = dir.path().join("s.obj");
    write_obj(&p, &positions, &faces, Some(&uvs)).unwrap();
    seeds.push(("s.obj", std::fs::read(&p).unwrap(), true));
    seeds.push((
        "n.obj",
        format!("{TRI}vt 0 0\nvn 0 0 1\nf -3/1/1 -2//1 -1\n").into_bytes(),
        true,
    ));
    for (name, encoding) in [
        ("a.ply", PlyEncoding::Ascii),
        ("le.ply", PlyEncoding::BinaryLittleEndian),
        ("be.ply", PlyEncoding::BinaryBigEndian),
    ] {
        let p = dir.path().join(name);
        let o = PlyOptions {
            encoding,
            property_type: PlyFloat::F32,
            ..PlyOptions::default()
        };
        write_ply(&p, &positions, &faces, &[("k", &k)], &[], &o).unwrap();
        seeds.push((
            name,
            std::fs::read(&p).unwrap(),
            encoding == PlyEncoding::Ascii,
        ));
    }
    // Every seed parses.
    for (name, bytes, _) in &seeds {
        let path = Path::new(name);
        let raw = input::parse_bytes(bytes, input::Format::from_path(path).unwrap(), path).unwrap();
        check_raw(&raw).unwrap();
    }

    let per_seed = 2000;
    let mut rng = Rng(SplitMix64(0x0C05_5E7A_7F11_E5A5));
    let (mut accepted, mut rejected, mut panics) = (0usize, 0usize, 0usize);
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    let mut failures = Vec::new();
    for (s, (name, bytes, text)) in seeds.iter().enumerate() {
        let path = Path::new(name);
        let format = input::Format::from_path(path).unwrap();
        for case in 0..per_seed {
            let m = mutate(bytes, &mut rng, *text);
            match panic::catch_unwind(|| input::parse_bytes(&m, format, path)) {
                Err(_) => {
                    panics += 1;
                    let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
                        .join(format!("mutant_{s}_{case}_{name}"));
                    let _ = std::fs::write(&out, &m);
                    failures.push(format!(
                        "seed {s} ({name}) case {case}: panic; input saved to {}",
                        out.display()
                    ));
                }
                Ok(Ok(raw)) => {
                    accepted += 1;
                    if let Err(e) = check_raw(&raw) {
                        failures.push(format!("seed {s} ({name}) case {case}: {e}"));
                    }
                }
                Ok(Err(e)) => {
                    rejected += 1;
                    *kinds.entry(variant(&e)).or_default() += 1;
                    let msg = e.to_string();
                    if !msg.contains(*name) {
                        failures.push(format!(
                            "seed {s} case {case}: message lacks file name: {msg}"
                        ));
                    }
                }
            }
        }
    }
    println!(
        "fuzz_inputs = {}, accepted = {accepted}, rejected = {rejected}, panics = {panics}",
        seeds.len() * per_seed
    );
    println!("rejections by kind: {kinds:?}");
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert_eq!(accepted + rejected, seeds.len() * per_seed);
    // The mutators must actually reach the parsers' error paths.
    for kind in [
        "Syntax",
        "NonFinite",
        "IndexOutOfRange",
        "CountExceedsData",
        "CountTooLarge",
        "TrailingData",
    ] {
        assert!(
            kinds.get(kind).copied().unwrap_or(0) > 0,
            "no {kind} rejections: {kinds:?}"
        );
    }
}
