//! Wavefront OBJ parser: `v`, `vt`, `vn` and triangular `f` statements.
//!
//! # Why not `tobj`
//!
//! `tobj` 4.0.5 was evaluated with `LoadOptions { triangulate: false, single_index: … }` and
//! rejected for this loader, because:
//!
//! - it renumbers vertices per model in order of first use by a face, so unreferenced vertices
//!   vanish (hiding [`cosserat::MeshError::UnreferencedVertex`]), `o`/`g` groups split one mesh
//!   into several, and a written mesh does not read back in the same order;
//! - with `single_index: true` a vertex with two texture coordinates is duplicated, which cuts
//!   the surface open along UV seams;
//! - its errors (`FaceVertexOutOfBounds`, …) carry no line number or face index;
//! - it accepts `nan`, `inf` and `1e400` as coordinates;
//! - its index arithmetic (`vt * 2 + 1`, `pos_sz as isize + x`) can overflow, which panics in a
//!   build with overflow checks, for input such as `f 1/-9223372036854775807 2 3`.
//!
//! The format subset read here is small enough that a direct parser is shorter than the
//! pre-scan needed to make `tobj` safe. Every line is checked as it is read, so errors carry
//! the line number.
//!
//! # What is read
//!
//! - `v x y z` (an optional `w` or `r g b` after it is parsed and ignored);
//! - `vt u [v [w]]` (missing `v` is 0), `vn x y z` (checked, not used);
//! - `f a b c` with corners `v`, `v/vt`, `v//vn` or `v/vt/vn`: 1-based, or negative relative to
//!   the elements defined so far (`-1` is the last). Positive indices may refer forward; they
//!   are checked against the final count.
//! - ignored: comments, `o`, `g`, `s`, `mg`, `usemtl`, `mtllib` and other display attributes.
//! - refused with [`LoadError::Unsupported`]: `l`, `p`, `vp` and free-form curve/surface
//!   statements; any other keyword is a [`LoadError::Syntax`] error.
//!
//! Texture coordinates become [`RawMesh::uvs`] only when they are per vertex: as many `vt` as
//! `v` lines and every corner that names a `vt` names the same index as its `v`. Otherwise they
//! are dropped and a note says so.

use std::num::IntErrorKind;
use std::path::Path;

use cosserat::{Point3, Vec2};

use super::{
    check_size, clip, lines, parse_real, text_line, At, Element, LoadError, RawMesh, RealError,
    MAX_ELEMENTS,
};

/// Statements that only affect display or grouping: read and ignored.
const IGNORED: &[&str] = &[
    "o",
    "g",
    "s",
    "mg",
    "usemtl",
    "mtllib",
    "usemap",
    "maplib",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "shadow_obj",
    "trace_obj",
];

/// Statements for geometry other than triangles: refused.
const UNSUPPORTED: &[&str] = &[
    "l", "p", "vp", "curv", "curv2", "surf", "cstype", "deg", "bmat", "step", "parm", "trim",
    "hole", "scrv", "sp", "end", "con", "call", "csh",
];

/// A forward (positive) index waiting for the final count, with where it was seen.
#[derive(Clone, Copy)]
struct Pending {
    /// 0-based resolved index.
    index: u64,
    face: u64,
    line: u64,
}

/// A statement of up to three numbers (`v`, `vt`, `vn`).
struct Vector {
    keyword: &'static str,
    element: fn(u64) -> Element,
    /// Allowed numbers of values.
    counts: &'static [usize],
    /// How many leading values get the finiteness/underflow check.
    checked: usize,
    expected: &'static str,
}

const VERTEX: Vector = Vector {
    keyword: "v",
    element: Element::Vertex,
    counts: &[3, 4, 6],
    checked: 3,
    expected: "`v x y z` with 3 finite numbers (optionally w or r g b)",
};

const TEXCOORD: Vector = Vector {
    keyword: "vt",
    element: Element::TexCoord,
    counts: &[1, 2, 3],
    checked: 2,
    expected: "`vt u v` with 1 to 3 finite numbers",
};

const NORMAL: Vector = Vector {
    keyword: "vn",
    element: Element::Normal,
    counts: &[3],
    checked: 3,
    expected: "`vn x y z` with 3 finite numbers",
};

/// Index kinds of a face corner: vertex, texture coordinate, normal.
const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];

struct Parser<'a> {
    file: &'a Path,
    positions: Vec<Point3>,
    uvs: Vec<Vec2>,
    n_normals: u64,
    faces: Vec<[u32; 3]>,
    /// Largest forward index seen per kind (vertex, vt, vn).
    pending: [Option<Pending>; 3],
    /// False once a corner names a `vt` different from its `v`.
    uv_per_vertex: bool,
    /// Number of corners naming a `vt`.
    uv_corners: u64,
}

/// Parses OBJ text. `file` only names the source in errors.
///
/// # Errors
/// The first problem found, as a [`LoadError`] naming `file`, the 1-based line and the
/// element: [`LoadError::Empty`], [`LoadError::InvalidUtf8`], [`LoadError::LineTooLong`],
/// [`LoadError::Syntax`], [`LoadError::NonFinite`], [`LoadError::Underflow`],
/// [`LoadError::NonTriangle`], [`LoadError::IndexOutOfRange`], [`LoadError::Unsupported`],
/// [`LoadError::CountTooLarge`], [`LoadError::OutOfMemory`], [`LoadError::TooLarge`].
pub fn parse(bytes: &[u8], file: &Path) -> Result<RawMesh, LoadError> {
    check_size(file, bytes.len() as u64)?;
    let mut p = Parser {
        file,
        positions: Vec::new(),
        uvs: Vec::new(),
        n_normals: 0,
        faces: Vec::new(),
        pending: [None; 3],
        uv_per_vertex: true,
        uv_corners: 0,
    };
    for (number, _, line) in lines(bytes) {
        p.line(number, line)?;
    }
    p.finish()
}

impl Parser<'_> {
    fn syntax(
        &self,
        line: u64,
        element: Option<Element>,
        found: &str,
        expected: &str,
    ) -> LoadError {
        LoadError::Syntax {
            file: self.file.to_path_buf(),
            at: At::Line(line),
            element,
            found: clip(found),
            expected: expected.to_owned(),
        }
    }

    fn line(&mut self, number: u64, raw: &[u8]) -> Result<(), LoadError> {
        let text = text_line(self.file, number, raw)?;
        let text = text.split('#').next().unwrap_or("");
        let mut tokens = text.split_ascii_whitespace();
        let Some(keyword) = tokens.next() else {
            return Ok(());
        };
        match keyword {
            "v" => {
                let i = self.positions.len() as u64;
                let [x, y, z] = self.vector(number, &VERTEX, i, tokens)?;
                self.positions.push(Point3::new(x, y, z));
                Ok(())
            }
            "vt" => {
                let i = self.uvs.len() as u64;
                let [u, v, _] = self.vector(number, &TEXCOORD, i, tokens)?;
                self.uvs.push(Vec2::new(u, v));
                Ok(())
            }
            "vn" => {
                self.vector(number, &NORMAL, self.n_normals, tokens)?;
                self.n_normals += 1;
                Ok(())
            }
            "f" => self.face(number, tokens),
            k if IGNORED.contains(&k) => Ok(()),
            k if UNSUPPORTED.contains(&k) => Err(LoadError::Unsupported {
                file: self.file.to_path_buf(),
                at: At::Line(number),
                what: format!(
                    "OBJ statement `{k}` (only points, triangles and texture coordinates are read)"
                ),
                hint: "remove it, or export a triangle mesh only",
            }),
            k => Err(self.syntax(
                number,
                None,
                k,
                "an OBJ statement (v, vt, vn, f, o, g, s, usemtl, mtllib, #)",
            )),
        }
    }

    /// Parses `n_min..=n_max` numbers (allowed counts listed in `counts`); the first `checked`
    /// get the finiteness/underflow check, the rest only a syntax check.
    fn numbers<'t>(
        &self,
        number: u64,
        element: Element,
        tokens: impl Iterator<Item = &'t str>,
        counts: &[usize],
        checked: usize,
        expected: &str,
    ) -> Result<[f64; 3], LoadError> {
        let mut out = [0.0; 3];
        let mut n = 0usize;
        for tok in tokens {
            if n >= *counts.last().unwrap_or(&0) {
                return Err(self.syntax(number, Some(element), tok, expected));
            }
            match parse_real(tok) {
                Ok(x) => {
                    if n < 3 {
                        out[n] = x;
                    }
                }
                Err(RealError::Garbage) => {
                    return Err(self.syntax(number, Some(element), tok, expected));
                }
                Err(e) if n < checked => {
                    let (file, at, axis, token) =
                        (self.file.to_path_buf(), At::Line(number), n, tok.to_owned());
                    return Err(match e {
                        RealError::NonFinite => LoadError::NonFinite {
                            file,
                            at,
                            element,
                            axis,
                            token,
                        },
                        _ => LoadError::Underflow {
                            file,
                            at,
                            element,
                            axis,
                            token,
                        },
                    });
                }
                // Unused trailing values (w, colour) only need to be numbers.
                Err(_) => {}
            }
            n += 1;
        }
        if !counts.contains(&n) {
            return Err(self.syntax(number, Some(element), &format!("{n} values"), expected));
        }
        Ok(out)
    }

    fn check_count(&self, number: u64, what: &str, count: usize) -> Result<(), LoadError> {
        if count as u64 >= MAX_ELEMENTS {
            return Err(LoadError::CountTooLarge {
                file: self.file.to_path_buf(),
                at: At::Line(number),
                element: what.to_owned(),
                declared: format!("more than {}", count),
                limit: MAX_ELEMENTS,
            });
        }
        Ok(())
    }

    /// Reads a `v`, `vt` or `vn` statement: `statement.counts` numbers of which the first
    /// `statement.checked` must be finite; `index` is its 0-based index among its kind.
    fn vector<'t>(
        &self,
        number: u64,
        statement: &Vector,
        index: u64,
        tokens: impl Iterator<Item = &'t str>,
    ) -> Result<[f64; 3], LoadError> {
        self.check_count(number, statement.keyword, index as usize)?;
        self.numbers(
            number,
            (statement.element)(index),
            tokens,
            statement.counts,
            statement.checked,
            statement.expected,
        )
    }

    /// Resolves one index of kind `k` (0 = v, 1 = vt, 2 = vn) to 0-based.
    fn resolve(&mut self, number: u64, face: u64, k: usize, tok: &str) -> Result<u64, LoadError> {
        let count = match k {
            0 => self.positions.len() as u64,
            1 => self.uvs.len() as u64,
            _ => self.n_normals,
        };
        let out_of_range = |count| LoadError::IndexOutOfRange {
            file: self.file.to_path_buf(),
            at: At::Line(number),
            face,
            kind: KINDS[k],
            index: clip(tok),
            count,
        };
        let idx: i64 = match tok.parse::<i64>() {
            Ok(i) => i,
            Err(e) => {
                return Err(match e.kind() {
                    IntErrorKind::PosOverflow | IntErrorKind::NegOverflow => out_of_range(count),
                    _ => self.syntax(
                        number,
                        Some(Element::Face(face)),
                        tok,
                        "an integer index (1-based, or negative relative)",
                    ),
                })
            }
        };
        if idx > 0 {
            let i = (idx - 1) as u64;
            // No file may hold more than MAX_ELEMENTS elements, so a larger index can never
            // become valid; refuse it now (this also keeps every index within u32).
            if i >= MAX_ELEMENTS {
                return Err(out_of_range(count));
            }
            if i >= count {
                let slot = &mut self.pending[k];
                if slot.is_none_or(|p| i > p.index) {
                    *slot = Some(Pending {
                        index: i,
                        face,
                        line: number,
                    });
                }
            }
            Ok(i)
        } else if idx < 0 && idx.unsigned_abs() <= count {
            Ok(count - idx.unsigned_abs())
        } else {
            // 0 (OBJ is 1-based) or a relative index before the first element.
            Err(out_of_range(count))
        }
    }

    fn face<'t>(
        &mut self,
        number: u64,
        tokens: impl Iterator<Item = &'t str>,
    ) -> Result<(), LoadError> {
        let face = self.faces.len() as u64;
        self.check_count(number, "f", self.faces.len())?;
        let corners: Vec<&str> = tokens.collect();
        if corners.len() != 3 {
            return Err(LoadError::NonTriangle {
                file: self.file.to_path_buf(),
                at: At::Line(number),
                face,
                corners: corners.len() as i64,
            });
        }
        let mut tri = [0u32; 3];
        for (c, corner) in corners.iter().enumerate() {
            let parts: Vec<&str> = corner.splitn(4, '/').collect();
            if parts.len() > 3 || parts[0].is_empty() {
                return Err(self.syntax(
                    number,
                    Some(Element::Face(face)),
                    corner,
                    "a face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`",
                ));
            }
            let v = self.resolve(number, face, 0, parts[0])?;
            tri[c] = v as u32;
            if let Some(t) = parts.get(1).filter(|t| !t.is_empty()) {
                let vt = self.resolve(number, face, 1, t)?;
                self.uv_corners += 1;
                if vt != v {
                    self.uv_per_vertex = false;
                }
            }
            if let Some(n) = parts.get(2) {
                if n.is_empty() {
                    return Err(self.syntax(
                        number,
                        Some(Element::Face(face)),
                        corner,
                        "a normal index after the second `/`",
                    ));
                }
                self.resolve(number, face, 2, n)?;
            }
        }
        if self.faces.len() == self.faces.capacity()
            && self.faces.try_reserve(self.faces.len().max(16)).is_err()
        {
            return Err(LoadError::OutOfMemory {
                file: self.file.to_path_buf(),
                what: "faces",
                count: face + 1,
            });
        }
        self.faces.push(tri);
        Ok(())
    }

    fn finish(self) -> Result<RawMesh, LoadError> {
        let counts = [
            self.positions.len() as u64,
            self.uvs.len() as u64,
            self.n_normals,
        ];
        for k in 0..3 {
            if let Some(p) = self.pending[k] {
                if p.index >= counts[k] {
                    return Err(LoadError::IndexOutOfRange {
                        file: self.file.to_path_buf(),
                        at: At::Line(p.line),
                        face: p.face,
                        kind: KINDS[k],
                        index: (p.index + 1).to_string(),
                        count: counts[k],
                    });
                }
            }
        }
        if self.positions.is_empty() || self.faces.is_empty() {
            return Err(LoadError::Empty {
                file: self.file.to_path_buf(),
                n_vertices: counts[0],
                n_faces: self.faces.len() as u64,
            });
        }
        let mut notes = Vec::new();
        let uvs = if self.uvs.is_empty() {
            None
        } else if self.uv_per_vertex && self.uvs.len() == self.positions.len() {
            Some(self.uvs)
        } else {
            notes.push(format!(
                "{} texture coordinates (vt) ignored: not one per vertex ({} vertices; {} face corners name a vt, {})",
                counts[1],
                counts[0],
                self.uv_corners,
                if self.uv_per_vertex { "all equal to their v" } else { "some different from their v" }
            ));
            None
        };
        if self.n_normals > 0 {
            notes.push(format!(
                "{} vertex normals (vn) ignored: normals are recomputed",
                self.n_normals
            ));
        }
        Ok(RawMesh {
            positions: self.positions,
            faces: self.faces,
            uvs,
            notes,
        })
    }
}
