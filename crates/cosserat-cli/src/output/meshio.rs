//! Mesh writers: OBJ (positions, optional per-vertex texture coordinates) and PLY (ASCII or
//! binary, with named per-vertex scalar and 3-vector properties).
//!
//! Every writer validates all of its input first (finite values, matching lengths, indices in
//! range, property names) and refuses bad input with a [`WriteError`]; nothing non-finite is
//! ever written. The file is then written atomically ([`super::atomic::write_atomic`]).
//!
//! Round-trip guarantee: with `f64` output, ASCII numbers are written in Rust's shortest
//! round-trip form (`{}`, or `{:e}` outside `1e-5 ≤ |x| < 1e16`), so reading them back gives
//! the same bits; binary output is bit-exact by construction.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use cosserat::{Point3, Real, Vec2, Vec3};

use super::atomic::write_atomic;

/// Why a mesh was not written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// Creating, writing, syncing or renaming the file failed.
    ///
    /// # How to fix
    /// Check that the directory exists and is writable, and that the disk is not full.
    #[error("cannot write {}: {source}", .file.display())]
    Io {
        /// The target file.
        file: PathBuf,
        /// The operating-system error.
        source: io::Error,
    },
    /// A value to be written is NaN or infinite (or overflows `f32` when `f32` output was
    /// asked for).
    ///
    /// # How to fix
    /// The data is corrupt upstream (a diverged simulation, a failed estimate); find where it
    /// became non-finite instead of writing it.
    #[error("{}: refusing to write non-finite {what} {value} at vertex {vertex}; the data is corrupt upstream", .file.display())]
    NonFinite {
        /// The target file.
        file: PathBuf,
        /// Which quantity, e.g. "position axis 1" or "property `k1`".
        what: String,
        /// The vertex index.
        vertex: usize,
        /// The value.
        value: Real,
    },
    /// A per-vertex array does not have one entry per vertex.
    ///
    /// # How to fix
    /// Pass one value per vertex.
    #[error("{}: {what} has {found} entries for {expected} vertices; give one per vertex", .file.display())]
    Length {
        /// The target file.
        file: PathBuf,
        /// Which array.
        what: String,
        /// The vertex count.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A face refers to a vertex index `≥ n_vertices`.
    ///
    /// # How to fix
    /// Fix the face array; indices are 0-based.
    #[error("{}: face {face} refers to vertex {index}, but there are {n_vertices} vertices", .file.display())]
    IndexOutOfRange {
        /// The target file.
        file: PathBuf,
        /// The face.
        face: usize,
        /// The offending index.
        index: u32,
        /// Vertex count.
        n_vertices: usize,
    },
    /// A PLY property name is empty, has whitespace or non-ASCII characters, is too long, or
    /// repeats another property (including `x y z` and the expanded `name_x …`).
    ///
    /// # How to fix
    /// Use a unique ASCII identifier such as `k1` or `error_metric`.
    #[error("{}: bad PLY property name `{name}`: {reason}", .file.display())]
    BadName {
        /// The target file.
        file: PathBuf,
        /// The name.
        name: String,
        /// Why it is refused.
        reason: &'static str,
    },
}

/// PLY encodings the writer can produce.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyEncoding {
    /// `format ascii 1.0`: readable, about 3× larger.
    Ascii,
    /// `format binary_little_endian 1.0` (default).
    #[default]
    BinaryLittleEndian,
    /// `format binary_big_endian 1.0`.
    BinaryBigEndian,
}

/// Floating-point width of written PLY values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyFloat {
    /// `float` (4 bytes); values are rounded to nearest `f32`.
    F32,
    /// `double` (8 bytes), exact (default).
    #[default]
    F64,
}

/// Options of [`write_ply`]. The default is binary little-endian with `double` everywhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlyOptions {
    /// The encoding (default [`PlyEncoding::BinaryLittleEndian`]).
    pub encoding: PlyEncoding,
    /// Type of `x y z` (default [`PlyFloat::F64`]).
    pub position_type: PlyFloat,
    /// Type of the extra per-vertex properties (default [`PlyFloat::F64`]).
    pub property_type: PlyFloat,
}

/// Shortest decimal text that parses back to exactly `x` (finite `x`).
#[must_use]
pub fn format_real(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> WriteError + '_ {
    move |source| WriteError::Io {
        file: path.to_path_buf(),
        source,
    }
}

fn check_positions(path: &Path, positions: &[Point3]) -> Result<(), WriteError> {
    for (vertex, p) in positions.iter().enumerate() {
        for axis in 0..3 {
            if !p[axis].is_finite() {
                return Err(WriteError::NonFinite {
                    file: path.to_path_buf(),
                    what: format!("position axis {axis}"),
                    vertex,
                    value: p[axis],
                });
            }
        }
    }
    Ok(())
}

fn check_faces(path: &Path, faces: &[[u32; 3]], n_vertices: usize) -> Result<(), WriteError> {
    for (face, f) in faces.iter().enumerate() {
        if let Some(&index) = f.iter().find(|&&i| i as usize >= n_vertices) {
            return Err(WriteError::IndexOutOfRange {
                file: path.to_path_buf(),
                face,
                index,
                n_vertices,
            });
        }
    }
    Ok(())
}

fn check_len(path: &Path, what: String, expected: usize, found: usize) -> Result<(), WriteError> {
    if expected == found {
        Ok(())
    } else {
        Err(WriteError::Length {
            file: path.to_path_buf(),
            what,
            expected,
            found,
        })
    }
}

/// Writes a Wavefront OBJ: `v x y z` lines, then `vt u v` lines when `uvs` is given, then
/// `f a b c` (or `f a/a b/b c/c` with texture coordinates), 1-based, in the given order and
/// winding. Atomic ([`write_atomic`]).
///
/// # Errors
/// [`WriteError::Length`] when `uvs` does not have one entry per vertex,
/// [`WriteError::NonFinite`] for a NaN or infinite position or texture coordinate,
/// [`WriteError::IndexOutOfRange`] for a bad face, [`WriteError::Io`].
pub fn write_obj(
    path: &Path,
    positions: &[Point3],
    faces: &[[u32; 3]],
    uvs: Option<&[Vec2]>,
) -> Result<(), WriteError> {
    check_positions(path, positions)?;
    check_faces(path, faces, positions.len())?;
    if let Some(uvs) = uvs {
        check_len(path, "uvs".into(), positions.len(), uvs.len())?;
        for (vertex, uv) in uvs.iter().enumerate() {
            if let Some(axis) = (0..2).find(|&a| !uv[a].is_finite()) {
                return Err(WriteError::NonFinite {
                    file: path.to_path_buf(),
                    what: format!("texture coordinate axis {axis}"),
                    vertex,
                    value: uv[axis],
                });
            }
        }
    }
    write_atomic(path, |w| {
        writeln!(
            w,
            "# cosserat mesh: {} vertices, {} faces",
            positions.len(),
            faces.len()
        )?;
        for p in positions {
            writeln!(
                w,
                "v {} {} {}",
                format_real(p.x),
                format_real(p.y),
                format_real(p.z)
            )?;
        }
        if let Some(uvs) = uvs {
            for uv in uvs {
                writeln!(w, "vt {} {}", format_real(uv.x), format_real(uv.y))?;
            }
        }
        for f in faces {
            let [a, b, c] = f.map(|i| u64::from(i) + 1);
            if uvs.is_some() {
                writeln!(w, "f {a}/{a} {b}/{b} {c}/{c}")?;
            } else {
                writeln!(w, "f {a} {b} {c}")?;
            }
        }
        Ok(())
    })
    .map_err(io_err(path))
}

/// One column of per-vertex PLY data after expansion of vectors into components.
struct Column<'a> {
    name: String,
    values: ColumnData<'a>,
}

enum ColumnData<'a> {
    Scalar(&'a [f64]),
    Component(&'a [Vec3], usize),
}

impl ColumnData<'_> {
    fn get(&self, i: usize) -> f64 {
        match self {
            ColumnData::Scalar(v) => v[i],
            ColumnData::Component(v, a) => v[i][*a],
        }
    }
}

/// Writes a PLY mesh with per-vertex properties.
///
/// Vertex element: `x y z` (type [`PlyOptions::position_type`]), then each entry of
/// `scalar_props` as one property `name`, then each entry of `vector_props` as three
/// properties `name_x name_y name_z` — except a vector named `normal`, written as the PLY
/// convention `nx ny nz` — all of type [`PlyOptions::property_type`]. Face element:
/// `property list uchar int vertex_indices`, 0-based, in the given order and winding.
/// Atomic ([`write_atomic`]).
///
/// Typical scalar names: `k1`, `k2` (principal curvatures, 1/m), `H` (mean curvature), `K`
/// (Gaussian curvature, 1/m²), `error_metric`.
///
/// # Errors
/// [`WriteError::Length`] for a property without one value per vertex (or more than
/// `i32::MAX` vertices), [`WriteError::NonFinite`] for any NaN or infinite value (or one that
/// overflows `f32` when `f32` output is asked for), [`WriteError::BadName`],
/// [`WriteError::IndexOutOfRange`], [`WriteError::Io`].
pub fn write_ply(
    path: &Path,
    positions: &[Point3],
    faces: &[[u32; 3]],
    scalar_props: &[(&str, &[f64])],
    vector_props: &[(&str, &[Vec3])],
    options: &PlyOptions,
) -> Result<(), WriteError> {
    let n = positions.len();
    check_len(
        path,
        "vertex count (PLY `int` indices)".into(),
        n.min(i32::MAX as usize),
        n,
    )?;
    check_positions(path, positions)?;
    check_faces(path, faces, n)?;
    if options.position_type == PlyFloat::F32 {
        check_f32(path, "position", n, |i, a| positions[i][a], 3)?;
    }

    let mut columns: Vec<Column<'_>> = Vec::new();
    for &(name, values) in scalar_props {
        check_len(path, format!("property `{name}`"), n, values.len())?;
        columns.push(Column {
            name: name.to_owned(),
            values: ColumnData::Scalar(values),
        });
    }
    for &(name, values) in vector_props {
        check_len(path, format!("property `{name}`"), n, values.len())?;
        check_name(path, name)?;
        for (a, suffix) in ["x", "y", "z"].into_iter().enumerate() {
            let component = if name == "normal" {
                format!("n{suffix}")
            } else {
                format!("{name}_{suffix}")
            };
            columns.push(Column {
                name: component,
                values: ColumnData::Component(values, a),
            });
        }
    }
    let mut seen: Vec<&str> = vec!["x", "y", "z"];
    for c in &columns {
        check_name(path, &c.name)?;
        if seen.contains(&c.name.as_str()) {
            return Err(WriteError::BadName {
                file: path.to_path_buf(),
                name: c.name.clone(),
                reason:
                    "used twice (x, y, z are the positions; vectors expand to NAME_x NAME_y NAME_z)",
            });
        }
        seen.push(&c.name);
        for i in 0..n {
            let v = c.values.get(i);
            let f32_overflow = options.property_type == PlyFloat::F32 && !(v as f32).is_finite();
            if !v.is_finite() || f32_overflow {
                return Err(WriteError::NonFinite {
                    file: path.to_path_buf(),
                    what: format!(
                        "property `{}`{}",
                        c.name,
                        if f32_overflow { " (overflows f32)" } else { "" }
                    ),
                    vertex: i,
                    value: v,
                });
            }
        }
    }

    let type_name = |t: PlyFloat| match t {
        PlyFloat::F32 => "float",
        PlyFloat::F64 => "double",
    };
    let mut header = String::from("ply\n");
    header.push_str(match options.encoding {
        PlyEncoding::Ascii => "format ascii 1.0\n",
        PlyEncoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
        PlyEncoding::BinaryBigEndian => "format binary_big_endian 1.0\n",
    });
    header.push_str("comment written by cosserat\n");
    header.push_str(&format!("element vertex {n}\n"));
    for axis in ["x", "y", "z"] {
        header.push_str(&format!(
            "property {} {axis}\n",
            type_name(options.position_type)
        ));
    }
    for c in &columns {
        header.push_str(&format!(
            "property {} {}\n",
            type_name(options.property_type),
            c.name
        ));
    }
    header.push_str(&format!("element face {}\n", faces.len()));
    header.push_str("property list uchar int vertex_indices\nend_header\n");

    write_atomic(path, |w| {
        w.write_all(header.as_bytes())?;
        let mut out = ValueWriter {
            w,
            encoding: options.encoding,
        };
        for (i, p) in positions.iter().enumerate() {
            for a in 0..3 {
                out.real(p[a], options.position_type, a == 0)?;
            }
            for c in &columns {
                out.real(c.values.get(i), options.property_type, false)?;
            }
            out.end_line()?;
        }
        for f in faces {
            out.face(f)?;
        }
        Ok(())
    })
    .map_err(io_err(path))
}

fn check_f32(
    path: &Path,
    what: &str,
    n: usize,
    get: impl Fn(usize, usize) -> f64,
    dims: usize,
) -> Result<(), WriteError> {
    for i in 0..n {
        for a in 0..dims {
            let v = get(i, a);
            if !(v as f32).is_finite() {
                return Err(WriteError::NonFinite {
                    file: path.to_path_buf(),
                    what: format!("{what} axis {a} (overflows f32)"),
                    vertex: i,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

fn check_name(path: &Path, name: &str) -> Result<(), WriteError> {
    let reason = if name.is_empty() {
        Some("empty")
    } else if name.len() > 64 {
        Some("longer than 64 characters")
    } else if !name.bytes().all(|b| b.is_ascii_graphic()) {
        Some("only printable ASCII without spaces is allowed")
    } else {
        None
    };
    match reason {
        Some(reason) => Err(WriteError::BadName {
            file: path.to_path_buf(),
            name: name.to_owned(),
            reason,
        }),
        None => Ok(()),
    }
}

/// Writes PLY body values in one encoding.
struct ValueWriter<'w> {
    w: &'w mut dyn Write,
    encoding: PlyEncoding,
}

impl ValueWriter<'_> {
    fn real(&mut self, x: f64, t: PlyFloat, first: bool) -> io::Result<()> {
        let be = self.encoding == PlyEncoding::BinaryBigEndian;
        match (self.encoding, t) {
            (PlyEncoding::Ascii, PlyFloat::F64) => {
                write!(self.w, "{}{}", if first { "" } else { " " }, format_real(x))
            }
            (PlyEncoding::Ascii, PlyFloat::F32) => {
                // Shortest text for the f32 value: reading it as f32 gives the same bits.
                write!(self.w, "{}{}", if first { "" } else { " " }, x as f32)
            }
            (_, PlyFloat::F64) => {
                self.w
                    .write_all(&if be { x.to_be_bytes() } else { x.to_le_bytes() })
            }
            (_, PlyFloat::F32) => {
                let y = x as f32;
                self.w
                    .write_all(&if be { y.to_be_bytes() } else { y.to_le_bytes() })
            }
        }
    }

    fn end_line(&mut self) -> io::Result<()> {
        if self.encoding == PlyEncoding::Ascii {
            self.w.write_all(b"\n")?;
        }
        Ok(())
    }

    fn face(&mut self, f: &[u32; 3]) -> io::Result<()> {
        match self.encoding {
            PlyEncoding::Ascii => writeln!(self.w, "3 {} {} {}", f[0], f[1], f[2]),
            enc => {
                self.w.write_all(&[3u8])?;
                for &i in f {
                    // Checked: every index < n_vertices ≤ i32::MAX.
                    let i = i as i32;
                    self.w.write_all(&if enc == PlyEncoding::BinaryBigEndian {
                        i.to_be_bytes()
                    } else {
                        i.to_le_bytes()
                    })?;
                }
                Ok(())
            }
        }
    }
}
