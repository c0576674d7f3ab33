//! Mesh file loaders: Wavefront OBJ and PLY (ASCII, binary little- and big-endian).
//!
//! The loaders reject bad input and explain it; they never repair silently. Each
//! [`LoadError`] names the file, the line (text) or byte offset (binary), the element and a fix.
//! Defences against hostile files:
//!
//! - the file size is checked from metadata before reading ([`MAX_FILE_BYTES`]);
//! - every declared count is capped ([`MAX_ELEMENTS`]) and checked against the bytes that
//!   remain (`declared × min_bytes_per_element ≤ bytes_remaining`) **before** anything is
//!   allocated, and buffers are then sized with `try_reserve`;
//! - numbers are parsed with `Result`, never `unwrap`; NaN, infinities, overflow (`1e400`),
//!   subnormals and underflow to zero (`1e-400`) are rejected for coordinates;
//! - face indices are range-checked after resolving OBJ's 1-based and negative relative forms,
//!   before any conversion to `u32`.
//!
//! The parsers ([`obj::parse`], [`ply::parse`]) work on bytes and return a [`RawMesh`] without
//! topology checks; [`load_mesh`] reads the file, parses it and validates the result with
//! [`cosserat::Mesh::try_new`].

pub mod error;
pub mod obj;
pub mod ply;

use std::path::{Path, PathBuf};

use cosserat::{Mesh, Point3, Vec2};

pub use error::{At, Element, LoadError};

/// Largest file accepted, from metadata, before reading: 2 GiB.
pub const MAX_FILE_BYTES: u64 = 2 << 30;
/// Largest vertex or face count accepted (per element, declared or parsed): 10⁸.
pub const MAX_ELEMENTS: u64 = 100_000_000;
/// Longest text line accepted: 1 MiB (a genuine OBJ or PLY line is under 200 bytes).
pub const MAX_LINE_BYTES: u64 = 1 << 20;

/// The file formats [`load_mesh`] understands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ (`.obj`).
    Obj,
    /// Stanford PLY (`.ply`), any of the three encodings.
    Ply,
}

impl Format {
    /// The format named by the file extension, case-insensitive.
    ///
    /// # Errors
    /// [`LoadError::UnknownExtension`] for anything but `.obj` and `.ply`.
    pub fn from_path(path: &Path) -> Result<Self, LoadError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().into_owned())
            .unwrap_or_default();
        match ext.to_ascii_lowercase().as_str() {
            "obj" => Ok(Format::Obj),
            "ply" => Ok(Format::Ply),
            _ => Err(LoadError::UnknownExtension {
                file: path.to_path_buf(),
                extension: ext,
            }),
        }
    }
}

/// A parsed mesh before topology validation: what a file says, nothing checked but syntax,
/// finiteness, triangle faces and index ranges.
#[derive(Debug, Clone, PartialEq)]
pub struct RawMesh {
    /// Vertex positions, in file order.
    pub positions: Vec<Point3>,
    /// Triangles as 0-based vertex indices, in file order, all `< positions.len()`.
    pub faces: Vec<[u32; 3]>,
    /// Per-vertex texture coordinates (u, v), when the file gives exactly one per vertex
    /// (OBJ: as many `vt` as `v` lines and every face corner uses `i/i`; PLY: `u v`, `s t` or
    /// `texture_u texture_v` vertex properties).
    pub uvs: Option<Vec<Vec2>>,
    /// Things the loader read but did not use, one line each (e.g. face-varying OBJ texture
    /// coordinates, ignored PLY properties). Empty when everything was used.
    pub notes: Vec<String>,
}

/// A loaded and validated mesh.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The file it came from.
    pub file: PathBuf,
    /// Its format.
    pub format: Format,
    /// The PLY encoding (`ascii`, `binary_little_endian`, `binary_big_endian`); `None` for OBJ.
    pub encoding: Option<&'static str>,
    /// Positions and validated topology.
    pub mesh: Mesh,
    /// Per-vertex texture coordinates, see [`RawMesh::uvs`].
    pub uvs: Option<Vec<Vec2>>,
    /// See [`RawMesh::notes`].
    pub notes: Vec<String>,
}

/// Reads a file into memory after checking its size against [`MAX_FILE_BYTES`].
///
/// # Errors
/// [`LoadError::Io`] or [`LoadError::TooLarge`].
pub fn read_file(path: &Path) -> Result<Vec<u8>, LoadError> {
    let io = |source| LoadError::Io {
        file: path.to_path_buf(),
        source,
    };
    let meta = regular_file(path)?;
    check_size(path, meta.len())?;
    std::fs::read(path).map_err(io)
}

/// The metadata of `path` when it is a regular file; a folder (which cannot be read) or a
/// device, pipe or socket (`/dev/zero` would be read without end) is a [`LoadError::Io`] that
/// says so, not a "not found".
///
/// # Errors
/// [`LoadError::Io`].
pub fn regular_file(path: &Path) -> Result<std::fs::Metadata, LoadError> {
    let io = |source| LoadError::Io {
        file: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "it is a folder, not a mesh file; give an .obj or .ply file"
        } else {
            "it is not a regular file (a device, pipe or socket); give an .obj or .ply file"
        };
        return Err(io(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            what,
        )));
    }
    Ok(meta)
}

/// Rejects sizes over [`MAX_FILE_BYTES`] with [`LoadError::TooLarge`].
///
/// # Errors
/// [`LoadError::TooLarge`].
pub fn check_size(path: &Path, bytes: u64) -> Result<(), LoadError> {
    if bytes > MAX_FILE_BYTES {
        return Err(LoadError::TooLarge {
            file: path.to_path_buf(),
            bytes,
            limit: MAX_FILE_BYTES,
        });
    }
    Ok(())
}

/// Parses `bytes` as `format`; `file` only names the source in errors.
///
/// # Errors
/// Any parse [`LoadError`] of [`obj::parse`] or [`ply::parse`].
pub fn parse_bytes(bytes: &[u8], format: Format, file: &Path) -> Result<RawMesh, LoadError> {
    match format {
        Format::Obj => obj::parse(bytes, file),
        Format::Ply => ply::parse(bytes, file),
    }
}

/// Loads an `.obj` or `.ply` file (extension case-insensitive) and validates it as a
/// [`cosserat::Mesh`].
///
/// # Errors
/// Any parse [`LoadError`], or [`LoadError::Mesh`] wrapping the library's [`cosserat::MeshError`]
/// (non-manifold, degenerate, unreferenced vertex, …) with the file name.
pub fn load_mesh(path: &Path) -> Result<LoadedMesh, LoadError> {
    if path.exists() {
        // A folder or device is named so before its (missing) extension is blamed.
        regular_file(path)?;
    }
    let format = Format::from_path(path)?;
    let bytes = read_file(path)?;
    let encoding = match format {
        Format::Obj => None,
        Format::Ply => ply::encoding_name(&bytes),
    };
    let raw = parse_bytes(&bytes, format, path)?;
    drop(bytes);
    let mesh = Mesh::try_new(raw.positions, &raw.faces).map_err(|source| LoadError::Mesh {
        file: path.to_path_buf(),
        source,
    })?;
    Ok(LoadedMesh {
        file: path.to_path_buf(),
        format,
        encoding,
        mesh,
        uvs: raw.uvs,
        notes: raw.notes,
    })
}

/// Why a numeric token was refused by [`parse_real`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RealError {
    /// Not a number at all.
    Garbage,
    /// NaN or infinite (including overflow such as `1e400`).
    NonFinite,
    /// Subnormal, or a nonzero literal that rounded to zero (`1e-400`).
    Underflow,
}

/// Parses a decimal floating-point token as a finite, normal-or-zero `f64`.
///
/// Rust's parser accepts `nan`, `inf` and `infinity` (any case) and rounds `1e400` to infinity
/// and `1e-400` to zero; all of these are refused here, as are subnormal results.
pub(crate) fn parse_real(tok: &str) -> Result<f64, RealError> {
    let x: f64 = tok.parse().map_err(|_| RealError::Garbage)?;
    check_real(x, || mantissa_nonzero(tok))
}

/// The finiteness and underflow check of [`parse_real`] for an already-decoded value;
/// `nonzero_literal` says whether the source had a nonzero mantissa (only asked when `x == 0`).
pub(crate) fn check_real(x: f64, nonzero_literal: impl FnOnce() -> bool) -> Result<f64, RealError> {
    if !x.is_finite() {
        Err(RealError::NonFinite)
    } else if x.is_subnormal() || (x == 0.0 && nonzero_literal()) {
        Err(RealError::Underflow)
    } else {
        Ok(x)
    }
}

/// True when the mantissa (the part before `e`/`E`) of a decimal token has a nonzero digit.
fn mantissa_nonzero(tok: &str) -> bool {
    tok.bytes()
        .take_while(|&b| b != b'e' && b != b'E')
        .any(|b| (b'1'..=b'9').contains(&b))
}

/// Line `number` of `file` as text, refused when over [`MAX_LINE_BYTES`] or not UTF-8.
///
/// # Errors
/// [`LoadError::LineTooLong`] or [`LoadError::InvalidUtf8`].
pub(crate) fn text_line<'a>(file: &Path, number: u64, raw: &'a [u8]) -> Result<&'a str, LoadError> {
    let at = At::Line(number);
    if raw.len() as u64 > MAX_LINE_BYTES {
        return Err(LoadError::LineTooLong {
            file: file.to_path_buf(),
            at,
            len: raw.len() as u64,
            limit: MAX_LINE_BYTES,
        });
    }
    std::str::from_utf8(raw).map_err(|_| LoadError::InvalidUtf8 {
        file: file.to_path_buf(),
        at,
    })
}

/// A token cut to at most 40 characters for error messages.
pub(crate) fn clip(tok: &str) -> String {
    let mut s: String = tok.chars().take(40).collect();
    if s.len() < tok.len() {
        s.push('…');
    }
    s
}

/// Splits `bytes` into lines (on `\n`, dropping a trailing `\r`), with their 1-based numbers
/// and the byte offset of each line start.
pub(crate) fn lines(bytes: &[u8]) -> impl Iterator<Item = (u64, usize, &[u8])> {
    let mut start = 0usize;
    let mut number = 0u64;
    std::iter::from_fn(move || {
        if start >= bytes.len() {
            return None;
        }
        let rest = &bytes[start..];
        let (line, next) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&rest[..i], start + i + 1),
            None => (rest, bytes.len()),
        };
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        let at = start;
        start = next;
        number += 1;
        Some((number, at, line))
    })
}

/// Edge lengths (m) a mesh may have for the simulation's arithmetic: the fits sum fourth
/// powers of lengths, which overflow past about 1e77 m and lose all precision (subnormal)
/// below about 1e-77 m; this keeps a wide margin inside both.
pub const LENGTH_RANGE: (f64, f64) = (1e-60, 1e60);

/// Whether `mesh` can be simulated as it stands, and why not: every edge length in
/// [`LENGTH_RANGE`] (coordinates scaled by 1e200 pass the loader, but their squared lengths
/// overflow), and the rest state of the run's default estimators (two-ring jets, dual-cell
/// operator, tangent charts) can be built — a vertex whose fit is singular with few stencil
/// points is reported as a mesh too coarse there (a closed octahedron has 4 neighbours per
/// vertex), not as coincident coordinates.
///
/// # Errors
/// The reason, naming the edge or vertex and the fix.
pub fn simulation_check(mesh: &Mesh) -> Result<(), String> {
    scale_check(mesh)?;
    let options = cosserat::sim::SimOptions::default();
    match cosserat::geometry::ReferenceGeometry::new(
        &mesh.topology,
        &mesh.positions,
        &options.chart,
        options.estimator,
    ) {
        Ok(_) => Ok(()),
        Err(e) => Err(explain_reference_error(mesh, &e)),
    }
}

/// The edge-length check of [`simulation_check`] alone (cheap: one pass over the faces).
///
/// # Errors
/// The shortest or longest edge out of [`LENGTH_RANGE`], with its vertices and the fix.
pub fn scale_check(mesh: &Mesh) -> Result<(), String> {
    let (lo, hi) = LENGTH_RANGE;
    for f in mesh.topology.faces() {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let d = mesh.positions[b.idx()] - mesh.positions[a.idx()];
            // The largest component: the length without squaring (no overflow here).
            let m = d.amax();
            if m > hi || !m.is_finite() {
                return Err(format!(
                    "edge {a}–{b} is about {m:.1e} m long: lengths above {hi:.0e} m overflow the simulation's squared and fourth-power sums; the coordinates are in metres — rescale the mesh"
                ));
            }
            if m < lo && m > 0.0 {
                return Err(format!(
                    "edge {a}–{b} is about {m:.1e} m long: lengths below {lo:.0e} m underflow the simulation's squared and fourth-power sums; the coordinates are in metres — rescale the mesh"
                ));
            }
        }
    }
    Ok(())
}

/// A rest-state error as a cause the user can act on: a singular fit with few stencil points
/// is a mesh too coarse at that vertex.
#[must_use]
pub fn explain_reference_error(mesh: &Mesh, e: &cosserat::geometry::ReferenceError) -> String {
    if let cosserat::geometry::ReferenceError::SingularFit {
        vertex,
        what,
        stencil,
    } = e
    {
        let ring = mesh.topology.one_ring(*vertex).len();
        if *stencil <= 6 {
            return format!(
                "{vertex}: the {what} has only {stencil} stencil points ({vertex} has {ring} neighbours), too few for the quadratic fit the bending energy needs: the mesh is too coarse there (a closed octahedron, or a vertex with few neighbours and no second ring) — refine the mesh"
            );
        }
    }
    e.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_real_refuses_non_finite_and_underflow() {
        assert_eq!(parse_real("1.5"), Ok(1.5));
        assert_eq!(parse_real("-0"), Ok(-0.0));
        assert_eq!(parse_real("0.000e5"), Ok(0.0));
        assert_eq!(parse_real("1e-300"), Ok(1e-300));
        for t in ["nan", "NaN", "inf", "-Infinity", "1e400", "-1e400"] {
            assert_eq!(parse_real(t), Err(RealError::NonFinite), "{t}");
        }
        for t in ["1e-400", "-1e-400", "1e-310", "4.9e-324"] {
            assert_eq!(parse_real(t), Err(RealError::Underflow), "{t}");
        }
        for t in ["", "1.2.3", "0x10", "1,5", "abc", "1e", "\0"] {
            assert_eq!(parse_real(t), Err(RealError::Garbage), "{t:?}");
        }
    }

    #[test]
    fn lines_strip_cr_and_count_from_one() {
        let v: Vec<_> = lines(b"a\r\nbb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, 0, &b"a"[..]),
                (2, 3, &b"bb"[..]),
                (3, 6, &b""[..]),
                (4, 7, &b"c"[..])
            ]
        );
    }

    #[test]
    fn extension_is_case_insensitive() {
        assert_eq!(
            Format::from_path(Path::new("a/B.OBJ")).unwrap(),
            Format::Obj
        );
        assert_eq!(Format::from_path(Path::new("x.Ply")).unwrap(), Format::Ply);
        assert!(matches!(
            Format::from_path(Path::new("x.stl")),
            Err(LoadError::UnknownExtension { .. })
        ));
        assert!(matches!(
            Format::from_path(Path::new("noext")),
            Err(LoadError::UnknownExtension { .. })
        ));
    }
}
