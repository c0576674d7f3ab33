//! Stanford PLY parser: `ascii`, `binary_little_endian` and `binary_big_endian`, version 1.0.
//!
//! # Why not `ply-rs-bw`
//!
//! `ply-rs-bw` 4.0.1 caps its preallocation, but it was not used here because:
//!
//! - its errors are `std::io::Error` strings with no element index or byte offset, so the
//!   [`LoadError`] contract (file, offset, element, fix) could not be met without re-parsing;
//! - it decodes every element into a generic property map, costing far more memory per
//!   vertex than the 24 bytes of a position, and it does not check
//!   `declared × min_bytes_per_element ≤ bytes_remaining` across all elements before
//!   allocating;
//! - it has no notion of finite coordinates or triangle-only faces, which would need a second
//!   pass with no position information left to report.
//!
//! The subset needed (a header, fixed-size scalars and length-prefixed lists) is small; the
//! parser below reads the whole file from memory with bounds-checked slices only.
//!
//! # What is read
//!
//! - element `vertex` with scalar properties `x y z` (any numeric type) and optionally a
//!   texture pair `u v`, `s t`, `texture_u texture_v` or `texture_s texture_t`;
//! - element `face` with an integer list property `vertex_indices` (or `vertex_index`) of
//!   length exactly 3, 0-based indices `< n_vertices`;
//! - every other element and property is decoded (so its size is checked) and ignored, with a
//!   note in [`RawMesh::notes`].
//!
//! # Hostile-input defences
//!
//! Element counts are parsed as `u64` and capped at [`MAX_ELEMENTS`]; then, for every element
//! in order, `count × min_bytes` (the smallest encoding of one entry: each scalar's size, each
//! list's length prefix, three indices for the face list; in ASCII two bytes per value) is
//! checked against the bytes that remain, in `u128`, before any buffer is reserved. List
//! lengths are checked for sign and against the remaining data before they are used. In ASCII,
//! integers are range-checked against their declared type.

use std::path::Path;

use cosserat::{Point3, Vec2};

use super::{
    check_real, check_size, clip, lines, parse_real, text_line, At, Element, LoadError, RawMesh,
    RealError, MAX_ELEMENTS,
};

/// A PLY scalar type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Self::F32 | Self::F64)
    }

    /// Inclusive range of an integer type.
    fn int_range(self) -> (i64, i64) {
        match self {
            Self::I8 => (i8::MIN.into(), i8::MAX.into()),
            Self::U8 => (0, u8::MAX.into()),
            Self::I16 => (i16::MIN.into(), i16::MAX.into()),
            Self::U16 => (0, u16::MAX.into()),
            Self::I32 => (i32::MIN.into(), i32::MAX.into()),
            Self::U32 => (0, u32::MAX.into()),
            Self::F32 | Self::F64 => (i64::MIN, i64::MAX),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Prop {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct ElementDef {
    name: String,
    count: u64,
    props: Vec<Prop>,
    line: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

impl Encoding {
    fn name(self) -> &'static str {
        match self {
            Self::Ascii => "ascii",
            Self::BinaryLe => "binary_little_endian",
            Self::BinaryBe => "binary_big_endian",
        }
    }
}

/// What a property is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Ignored,
    /// Position axis 0..3.
    Coord(usize),
    /// Texture axis 0..2.
    Uv(usize),
    /// The face's index list.
    Indices,
    /// Extra vertex property `k` of [`parse_with`].
    Extra(usize),
}

struct Header {
    encoding: Encoding,
    elements: Vec<ElementDef>,
    body_start: usize,
    /// Number of header lines (the body's first line is `header_lines + 1`).
    header_lines: u64,
}

/// The PLY encoding named by the `format` line, if the header has one; no validation.
#[must_use]
pub fn encoding_name(bytes: &[u8]) -> Option<&'static str> {
    for (_, _, line) in lines(bytes).take(64) {
        let text = std::str::from_utf8(line).ok()?;
        let mut t = text.split_ascii_whitespace();
        if t.next() == Some("format") {
            let name = t.next();
            return [Encoding::Ascii, Encoding::BinaryLe, Encoding::BinaryBe]
                .into_iter()
                .find(|e| name == Some(e.name()))
                .map(Encoding::name);
        }
        if text.trim() == "end_header" {
            break;
        }
    }
    None
}

/// Parses a PLY file held in memory. `file` only names the source in errors.
///
/// # Errors
/// The first problem found, naming `file`, the line (header and ASCII body) or byte offset
/// (binary body) and the element: [`LoadError::Empty`], [`LoadError::BadMagic`],
/// [`LoadError::UnknownFormat`], [`LoadError::MissingEndHeader`],
/// [`LoadError::MissingProperty`], [`LoadError::CountTooLarge`],
/// [`LoadError::CountExceedsData`], [`LoadError::Truncated`], [`LoadError::BadListLength`],
/// [`LoadError::NonTriangle`], [`LoadError::IndexOutOfRange`], [`LoadError::NonFinite`],
/// [`LoadError::Underflow`], [`LoadError::Syntax`], [`LoadError::InvalidUtf8`],
/// [`LoadError::LineTooLong`], [`LoadError::TrailingData`], [`LoadError::Unsupported`],
/// [`LoadError::OutOfMemory`], [`LoadError::TooLarge`].
pub fn parse(bytes: &[u8], file: &Path) -> Result<RawMesh, LoadError> {
    parse_with(bytes, file, &[]).map(|(mesh, _)| mesh)
}

/// [`parse`], also returning the values of the named scalar `vertex` properties (one `Vec`
/// per name, in vertex order, converted to `f64` exactly; not checked for finiteness).
///
/// # Errors
/// As [`parse`], plus [`LoadError::MissingProperty`] when a named property is absent, is a
/// list, or is a coordinate or texture property.
pub fn parse_with(
    bytes: &[u8],
    file: &Path,
    extra: &[&str],
) -> Result<(RawMesh, Vec<Vec<f64>>), LoadError> {
    check_size(file, bytes.len() as u64)?;
    if bytes.is_empty() {
        return Err(LoadError::Empty {
            file: file.to_path_buf(),
            n_vertices: 0,
            n_faces: 0,
        });
    }
    let header = parse_header(bytes, file)?;
    let mut body = Body::new(&header, file, bytes.len() - header.body_start, extra)?;
    match header.encoding {
        Encoding::Ascii => body.read_ascii(&header, bytes)?,
        Encoding::BinaryLe => body.read_binary(&header, bytes, false)?,
        Encoding::BinaryBe => body.read_binary(&header, bytes, true)?,
    }
    let extras = std::mem::take(&mut body.extras);
    Ok((body.finish(&header)?, extras))
}

fn syntax(file: &Path, at: At, element: Option<Element>, found: &str, expected: &str) -> LoadError {
    LoadError::Syntax {
        file: file.to_path_buf(),
        at,
        element,
        found: clip(found),
        expected: expected.to_owned(),
    }
}

fn parse_header(bytes: &[u8], file: &Path) -> Result<Header, LoadError> {
    let mut encoding = None;
    let mut elements: Vec<ElementDef> = Vec::new();
    for (number, start, raw) in lines(bytes) {
        let at = At::Line(number);
        if number == 1 {
            if raw.trim_ascii_end() != b"ply" {
                return Err(LoadError::BadMagic {
                    file: file.to_path_buf(),
                });
            }
            continue;
        }
        let text = text_line(file, number, raw)?;
        let tokens: Vec<&str> = text.split_ascii_whitespace().take(8).collect();
        let Some(&keyword) = tokens.first() else {
            return Err(syntax(file, at, None, text, "a PLY header line"));
        };
        match keyword {
            "comment" | "obj_info" => {}
            "format" => {
                let enc = match tokens.as_slice() {
                    [_, "ascii", "1.0"] => Encoding::Ascii,
                    [_, "binary_little_endian", "1.0"] => Encoding::BinaryLe,
                    [_, "binary_big_endian", "1.0"] => Encoding::BinaryBe,
                    _ => {
                        return Err(LoadError::UnknownFormat {
                            file: file.to_path_buf(),
                            at,
                            found: clip(text),
                        })
                    }
                };
                if encoding.replace(enc).is_some() {
                    return Err(syntax(file, at, None, text, "a single `format` line"));
                }
            }
            "element" => {
                let [_, name, count] = tokens.as_slice() else {
                    return Err(syntax(file, at, None, text, "`element NAME COUNT`"));
                };
                let count: u64 = match count.parse::<u64>() {
                    Ok(c) if c <= MAX_ELEMENTS => c,
                    Err(e) if *e.kind() != std::num::IntErrorKind::PosOverflow => {
                        return Err(syntax(
                            file,
                            at,
                            None,
                            count,
                            "a non-negative element count",
                        ))
                    }
                    // Above the cap, or beyond u64.
                    _ => {
                        return Err(LoadError::CountTooLarge {
                            file: file.to_path_buf(),
                            at,
                            element: clip(name),
                            declared: clip(count),
                            limit: MAX_ELEMENTS,
                        })
                    }
                };
                if elements.iter().any(|e| e.name == *name) {
                    return Err(syntax(
                        file,
                        at,
                        None,
                        name,
                        "a new element name (each element once)",
                    ));
                }
                check_has_props(file, elements.last())?;
                elements.push(ElementDef {
                    name: (*name).to_owned(),
                    count,
                    props: Vec::new(),
                    line: number,
                });
            }
            "property" => {
                property_line(file, at, text, &tokens, &mut elements)?;
            }
            "end_header" => {
                if tokens.len() != 1 {
                    return Err(syntax(
                        file,
                        at,
                        None,
                        text,
                        "`end_header` alone on its line",
                    ));
                }
                check_has_props(file, elements.last())?;
                let Some(encoding) = encoding else {
                    return Err(LoadError::UnknownFormat {
                        file: file.to_path_buf(),
                        at,
                        found: "(no format line)".to_owned(),
                    });
                };
                let body_start = bytes[start..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(bytes.len(), |i| start + i + 1);
                return Ok(Header {
                    encoding,
                    elements,
                    body_start,
                    header_lines: number,
                });
            }
            _ => {
                return Err(syntax(
                    file,
                    at,
                    None,
                    keyword,
                    "a PLY header keyword (format, element, property, comment, end_header)",
                ))
            }
        }
    }
    Err(LoadError::MissingEndHeader {
        file: file.to_path_buf(),
    })
}

/// A `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME` header line (`text`,
/// split into `tokens`), added to the last of `elements`.
fn property_line(
    file: &Path,
    at: At,
    text: &str,
    tokens: &[&str],
    elements: &mut [ElementDef],
) -> Result<(), LoadError> {
    let Some(element) = elements.last_mut() else {
        return Err(syntax(
            file,
            at,
            None,
            text,
            "an `element` line before any `property`",
        ));
    };
    let bad_type = |t: &str| {
        syntax(
            file,
            at,
            None,
            t,
            "a PLY type (char uchar short ushort int uint float double, or int8 … float64)",
        )
    };
    let (kind, name) = match tokens {
        [_, "list", count, item, name] => {
            let count = Scalar::from_name(count).ok_or_else(|| bad_type(count))?;
            let item = Scalar::from_name(item).ok_or_else(|| bad_type(item))?;
            if !count.is_int() {
                return Err(syntax(file, at, None, text, "an integer list-length type"));
            }
            (Kind::List { count, item }, *name)
        }
        [_, t, name] if *t != "list" => (
            Kind::Scalar(Scalar::from_name(t).ok_or_else(|| bad_type(t))?),
            *name,
        ),
        _ => {
            return Err(syntax(
                file,
                at,
                None,
                text,
                "`property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME`",
            ))
        }
    };
    if element.props.iter().any(|p| p.name == name) {
        return Err(syntax(
            file,
            at,
            None,
            name,
            "a new property name (each property once per element)",
        ));
    }
    if element.props.len() >= 1024 {
        return Err(syntax(
            file,
            at,
            None,
            name,
            "at most 1024 properties per element",
        ));
    }
    element.props.push(Prop {
        name: name.to_owned(),
        kind,
    });
    Ok(())
}

fn check_has_props(file: &Path, element: Option<&ElementDef>) -> Result<(), LoadError> {
    match element {
        Some(e) if e.props.is_empty() => Err(syntax(
            file,
            At::Line(e.line),
            None,
            &format!("element {} without properties", e.name),
            "at least one property per element",
        )),
        _ => Ok(()),
    }
}

/// A decoded scalar.
#[derive(Debug, Clone, Copy)]
enum Num {
    Int(i64),
    F32(f32),
    F64(f64),
}

/// Bounds-checked big- or little-endian reader over the binary body.
struct Bin<'a> {
    data: &'a [u8],
    pos: usize,
    be: bool,
}

impl Bin<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let end = self.pos.checked_add(N)?;
        let b: [u8; N] = self.data.get(self.pos..end)?.try_into().ok()?;
        self.pos = end;
        Some(b)
    }

    fn scalar(&mut self, s: Scalar) -> Option<Num> {
        macro_rules! rd {
            ($t:ty, $n:expr) => {{
                let b = self.take::<$n>()?;
                if self.be {
                    <$t>::from_be_bytes(b)
                } else {
                    <$t>::from_le_bytes(b)
                }
            }};
        }
        Some(match s {
            Scalar::I8 => Num::Int(rd!(i8, 1).into()),
            Scalar::U8 => Num::Int(rd!(u8, 1).into()),
            Scalar::I16 => Num::Int(rd!(i16, 2).into()),
            Scalar::U16 => Num::Int(rd!(u16, 2).into()),
            Scalar::I32 => Num::Int(rd!(i32, 4).into()),
            Scalar::U32 => Num::Int(rd!(u32, 4).into()),
            Scalar::F32 => Num::F32(rd!(f32, 4)),
            Scalar::F64 => Num::F64(rd!(f64, 8)),
        })
    }
}

/// The [`Role`] of every property of every element, and the positions of the `vertex` and
/// `face` elements and whether the vertices carry a texture pair; `extra` names the vertex
/// properties to return as [`Role::Extra`].
fn assign_roles(header: &Header, file: &Path, extra: &[&str]) -> Result<Roles, LoadError> {
    let missing = |what: String| LoadError::MissingProperty {
        file: file.to_path_buf(),
        what,
    };
    let find = |name: &str| header.elements.iter().position(|e| e.name == name);
    let vertex_element = find("vertex").ok_or_else(|| missing("element `vertex`".into()))?;
    let face_element = find("face").ok_or_else(|| missing("element `face`".into()))?;
    let mut roles: Vec<Vec<Role>> = header
        .elements
        .iter()
        .map(|e| vec![Role::Ignored; e.props.len()])
        .collect();

    let scalar_prop = |element: usize, name: &str| -> Result<Option<usize>, LoadError> {
        let e = &header.elements[element];
        match e.props.iter().position(|p| p.name == name) {
            Some(i) if matches!(e.props[i].kind, Kind::Scalar(_)) => Ok(Some(i)),
            Some(_) => Err(LoadError::Unsupported {
                file: file.to_path_buf(),
                at: At::Line(e.line),
                what: format!("list-valued property `{name}` of element `{}`", e.name),
                hint: "coordinates must be scalar properties",
            }),
            None => Ok(None),
        }
    };
    for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
        let i = scalar_prop(vertex_element, name)?
            .ok_or_else(|| missing(format!("property `{name}` of element `vertex`")))?;
        roles[vertex_element][i] = Role::Coord(axis);
    }
    let mut has_uv = false;
    for (u, v) in [
        ("u", "v"),
        ("s", "t"),
        ("texture_u", "texture_v"),
        ("texture_s", "texture_t"),
    ] {
        if let (Some(iu), Some(iv)) = (
            scalar_prop(vertex_element, u)?,
            scalar_prop(vertex_element, v)?,
        ) {
            roles[vertex_element][iu] = Role::Uv(0);
            roles[vertex_element][iv] = Role::Uv(1);
            has_uv = true;
            break;
        }
    }
    for (k, name) in extra.iter().enumerate() {
        match scalar_prop(vertex_element, name)? {
            Some(i) if roles[vertex_element][i] == Role::Ignored => {
                roles[vertex_element][i] = Role::Extra(k);
            }
            _ => {
                return Err(missing(format!(
                    "extra scalar property `{name}` of element `vertex` (absent, or a coordinate)"
                )))
            }
        }
    }
    let fe = &header.elements[face_element];
    let Some(fi) = fe
        .props
        .iter()
        .position(|p| p.name == "vertex_indices" || p.name == "vertex_index")
    else {
        return Err(missing(
            "list property `vertex_indices` of element `face`".into(),
        ));
    };
    match fe.props[fi].kind {
        Kind::List { item, .. } if item.is_int() => roles[face_element][fi] = Role::Indices,
        _ => {
            return Err(missing(
                "an integer list property `vertex_indices` of element `face` (found a scalar or a float list)".into(),
            ))
        }
    }
    Ok(Roles {
        roles,
        vertex_element,
        face_element,
        has_uv,
    })
}

/// What [`assign_roles`] found.
struct Roles {
    /// Per element, per property.
    roles: Vec<Vec<Role>>,
    /// Position of element `vertex` in the header.
    vertex_element: usize,
    /// Position of element `face` in the header.
    face_element: usize,
    /// Whether the vertices carry a texture pair.
    has_uv: bool,
}

/// Checks `declared × min_bytes ≤ remaining` for every element in order, in `u128`, before
/// anything is allocated; `min_bytes` is the smallest encoding of one entry (each scalar's
/// size, each list's length prefix, three indices for the face list; in ASCII two bytes per
/// value).
fn check_counts(
    header: &Header,
    roles: &[Vec<Role>],
    file: &Path,
    remaining: usize,
) -> Result<(), LoadError> {
    // declared × min_bytes ≤ remaining, before allocating anything.
    let ascii = header.encoding == Encoding::Ascii;
    let mut left = remaining as u128;
    for (e, element_roles) in header.elements.iter().zip(roles) {
        let min_each: u64 = e
            .props
            .iter()
            .zip(element_roles)
            .map(|(p, r)| {
                let (values, bytes) = match (p.kind, r) {
                    (Kind::Scalar(s), _) => (1, s.size()),
                    (Kind::List { count, item }, Role::Indices) => {
                        (4, count.size() + 3 * item.size())
                    }
                    (Kind::List { count, .. }, _) => (1, count.size()),
                };
                // ASCII: each value is at least one character plus one separator.
                if ascii {
                    2 * values
                } else {
                    bytes as u64
                }
            })
            .sum();
        let need = u128::from(e.count) * u128::from(min_each);
        if need > left {
            return Err(LoadError::CountExceedsData {
                file: file.to_path_buf(),
                at: At::Line(e.line),
                element: e.name.clone(),
                declared: e.count,
                min_bytes_each: min_each,
                remaining: left as u64,
            });
        }
        left -= need;
    }
    Ok(())
}

/// Decoded output and the roles of the vertex and face properties.
struct Body<'a> {
    file: &'a Path,
    vertex_element: usize,
    face_element: usize,
    roles: Vec<Vec<Role>>,
    n_vertices: u64,
    positions: Vec<Point3>,
    faces: Vec<[u32; 3]>,
    uvs: Option<Vec<Vec2>>,
    extras: Vec<Vec<f64>>,
    /// Current vertex being assembled.
    pos: [f64; 3],
    uv: [f64; 2],
    /// The current face's corners.
    tri: [u32; 3],
}

impl<'a> Body<'a> {
    /// Assigns roles, checks every declared count against the remaining bytes and reserves the
    /// output buffers.
    fn new(
        header: &Header,
        file: &'a Path,
        remaining: usize,
        extra: &[&str],
    ) -> Result<Self, LoadError> {
        let Roles {
            roles,
            vertex_element,
            face_element,
            has_uv,
        } = assign_roles(header, file, extra)?;
        check_counts(header, &roles, file, remaining)?;
        let n_vertices = header.elements[vertex_element].count;
        let n_faces = header.elements[face_element].count;
        let oom = |what, count| LoadError::OutOfMemory {
            file: file.to_path_buf(),
            what,
            count,
        };
        let mut positions = Vec::new();
        positions
            .try_reserve_exact(n_vertices as usize)
            .map_err(|_| oom("vertices", n_vertices))?;
        let mut faces = Vec::new();
        faces
            .try_reserve_exact(n_faces as usize)
            .map_err(|_| oom("faces", n_faces))?;
        let mut extras = Vec::new();
        for _ in extra {
            let mut v = Vec::new();
            v.try_reserve_exact(n_vertices as usize)
                .map_err(|_| oom("property values", n_vertices))?;
            extras.push(v);
        }
        let uvs = if has_uv {
            let mut uvs = Vec::new();
            uvs.try_reserve_exact(n_vertices as usize)
                .map_err(|_| oom("texture coordinates", n_vertices))?;
            Some(uvs)
        } else {
            None
        };
        Ok(Self {
            file,
            vertex_element,
            face_element,
            roles,
            n_vertices,
            positions,
            faces,
            uvs,
            extras,
            pos: [0.0; 3],
            uv: [0.0; 2],
            tri: [0; 3],
        })
    }

    /// Entry `index` of header element `e`, for messages.
    fn element(&self, header: &Header, e: usize, index: u64) -> Element {
        element_of(header, [self.vertex_element, self.face_element], e, index)
    }

    /// Stores a coordinate or texture value after the finiteness check; `text` is the ASCII
    /// token (for the underflow test and the message), `None` in binary.
    fn store(
        &mut self,
        role: Role,
        index: u64,
        at: At,
        num: Num,
        text: Option<&str>,
    ) -> Result<(), LoadError> {
        let (element, axis) = match role {
            Role::Coord(a) => (Element::Vertex(index), a),
            Role::Uv(a) => (Element::TexCoord(index), a),
            Role::Extra(k) => {
                self.extras[k].push(match num {
                    Num::Int(i) => i as f64,
                    Num::F32(x) => f64::from(x),
                    Num::F64(x) => x,
                });
                return Ok(());
            }
            Role::Ignored | Role::Indices => return Ok(()),
        };
        let checked = match (num, text) {
            (Num::Int(i), _) => Ok(i as f64),
            // ASCII coordinates are read from the text at f64 precision, whatever the type.
            (_, Some(t)) => parse_real(t),
            // A subnormal f32 becomes a normal f64, so test it in its own width.
            (Num::F32(x), None) if x.is_subnormal() => Err(RealError::Underflow),
            (Num::F32(x), None) => check_real(f64::from(x), || false),
            (Num::F64(x), None) => check_real(x, || false),
        };
        let value = checked.map_err(|e| {
            let token = text.map_or_else(
                || match num {
                    Num::Int(i) => i.to_string(),
                    Num::F32(x) => format!("{x:e}"),
                    Num::F64(x) => format!("{x:e}"),
                },
                clip,
            );
            let file = self.file.to_path_buf();
            match e {
                RealError::NonFinite => LoadError::NonFinite {
                    file,
                    at,
                    element: element.clone(),
                    axis,
                    token,
                },
                RealError::Underflow => LoadError::Underflow {
                    file,
                    at,
                    element: element.clone(),
                    axis,
                    token,
                },
                RealError::Garbage => {
                    syntax(self.file, at, Some(element.clone()), &token, "a number")
                }
            }
        })?;
        match role {
            Role::Coord(a) => self.pos[a] = value,
            _ => self.uv[axis] = value,
        }
        Ok(())
    }

    /// Checks one face corner index and stores it.
    fn corner(
        &mut self,
        face: u64,
        c: usize,
        index: i64,
        at: At,
        text: &str,
    ) -> Result<(), LoadError> {
        if index < 0 || index as u64 >= self.n_vertices {
            return Err(LoadError::IndexOutOfRange {
                file: self.file.to_path_buf(),
                at,
                face,
                kind: "vertex",
                index: clip(text),
                count: self.n_vertices,
            });
        }
        // n_vertices ≤ MAX_ELEMENTS < 2^32, so the index fits.
        self.tri[c] = index as u32;
        Ok(())
    }

    /// Checks a face list length: negative → [`LoadError::BadListLength`], ≠ 3 →
    /// [`LoadError::NonTriangle`].
    fn face_len(&self, face: u64, n: i64, at: At) -> Result<(), LoadError> {
        if n < 0 {
            Err(LoadError::BadListLength {
                file: self.file.to_path_buf(),
                at,
                element: Element::Face(face),
                len: n.to_string(),
            })
        } else if n != 3 {
            Err(LoadError::NonTriangle {
                file: self.file.to_path_buf(),
                at,
                face,
                corners: n,
            })
        } else {
            Ok(())
        }
    }

    /// Appends the assembled vertex or face after an entry of element `e` is complete.
    fn end_entry(&mut self, e: usize) {
        if e == self.vertex_element {
            self.positions
                .push(Point3::new(self.pos[0], self.pos[1], self.pos[2]));
            if let Some(uvs) = &mut self.uvs {
                uvs.push(Vec2::new(self.uv[0], self.uv[1]));
            }
        } else if e == self.face_element {
            self.faces.push(self.tri);
        }
    }

    fn read_binary(&mut self, header: &Header, bytes: &[u8], be: bool) -> Result<(), LoadError> {
        let mut cur = Bin {
            data: bytes,
            pos: header.body_start,
            be,
        };
        let file = self.file;
        let ids = [self.vertex_element, self.face_element];
        for (e, def) in header.elements.iter().enumerate() {
            for index in 0..def.count {
                for (p, prop) in def.props.iter().enumerate() {
                    let role = self.roles[e][p];
                    let at = At::Byte(cur.pos as u64);
                    let truncated = |what: String| LoadError::Truncated {
                        file: file.to_path_buf(),
                        at,
                        element: element_of(header, ids, e, index),
                        expected: what,
                    };
                    match prop.kind {
                        Kind::Scalar(s) => {
                            let num = cur.scalar(s).ok_or_else(|| {
                                truncated(format!("property `{}` ({} bytes)", prop.name, s.size()))
                            })?;
                            self.store(role, index, at, num, None)?;
                        }
                        Kind::List { count, item } => {
                            let Some(Num::Int(n)) = cur.scalar(count) else {
                                return Err(truncated(format!(
                                    "the length of list `{}`",
                                    prop.name
                                )));
                            };
                            if role == Role::Indices {
                                self.face_len(index, n, at)?;
                                for c in 0..3 {
                                    let at = At::Byte(cur.pos as u64);
                                    let idx = match cur.scalar(item) {
                                        Some(Num::Int(i)) => i,
                                        _ => {
                                            return Err(LoadError::Truncated {
                                                file: self.file.to_path_buf(),
                                                at,
                                                element: Element::Face(index),
                                                expected: format!("corner {c} of `{}`", prop.name),
                                            })
                                        }
                                    };
                                    self.corner(index, c, idx, at, &idx.to_string())?;
                                }
                            } else {
                                // Skip the list; its length must be non-negative and fit.
                                let left = (bytes.len() - cur.pos) as u128;
                                if n < 0 || (n as u128) * (item.size() as u128) > left {
                                    return Err(LoadError::BadListLength {
                                        file: self.file.to_path_buf(),
                                        at,
                                        element: self.element(header, e, index),
                                        len: n.to_string(),
                                    });
                                }
                                cur.pos += n as usize * item.size();
                            }
                        }
                    }
                }
                self.end_entry(e);
            }
        }
        if cur.pos < bytes.len() {
            return Err(LoadError::TrailingData {
                file: self.file.to_path_buf(),
                at: At::Byte(cur.pos as u64),
                bytes: (bytes.len() - cur.pos) as u64,
            });
        }
        Ok(())
    }

    fn read_ascii(&mut self, header: &Header, bytes: &[u8]) -> Result<(), LoadError> {
        let file = self.file;
        let ids = [self.vertex_element, self.face_element];
        let body = &bytes[header.body_start..];
        let mut body_lines = lines(body)
            .map(|(n, _, l)| (n + header.header_lines, l))
            .filter(|(_, l)| !l.trim_ascii().is_empty());
        let mut last_line = header.header_lines;
        for (e, def) in header.elements.iter().enumerate() {
            for index in 0..def.count {
                let element = || element_of(header, ids, e, index);
                let Some((number, raw)) = body_lines.next() else {
                    return Err(LoadError::Truncated {
                        file: file.to_path_buf(),
                        at: At::Line(last_line + 1),
                        element: element(),
                        expected: format!(
                            "a line with the {} values of `{}`",
                            def.props.len(),
                            def.name
                        ),
                    });
                };
                last_line = number;
                let at = At::Line(number);
                let text = text_line(file, number, raw)?;
                let mut tokens = text.split_ascii_whitespace();
                for (p, prop) in def.props.iter().enumerate() {
                    let role = self.roles[e][p];
                    let too_few = || {
                        syntax(
                            file,
                            at,
                            Some(element()),
                            text,
                            &format!("a value for property `{}`", prop.name),
                        )
                    };
                    match prop.kind {
                        Kind::Scalar(s) => {
                            let tok = tokens.next().ok_or_else(too_few)?;
                            let num = ascii_scalar(s, tok).ok_or_else(|| {
                                syntax(
                                    file,
                                    at,
                                    Some(element()),
                                    tok,
                                    &format!("a {s:?} value for property `{}`", prop.name),
                                )
                            })?;
                            self.store(role, index, at, num, Some(tok))?;
                        }
                        Kind::List { count, item } => {
                            let tok = tokens.next().ok_or_else(too_few)?;
                            let n = match tok.parse::<i64>() {
                                Ok(n) if (0..=count.int_range().1).contains(&n) => n,
                                // Negative, or too large for the length type.
                                Ok(_) => {
                                    return Err(LoadError::BadListLength {
                                        file: file.to_path_buf(),
                                        at,
                                        element: element(),
                                        len: clip(tok),
                                    })
                                }
                                Err(_) => {
                                    return Err(syntax(
                                        file,
                                        at,
                                        Some(element()),
                                        tok,
                                        "an integer list length",
                                    ))
                                }
                            };
                            if role == Role::Indices {
                                self.face_len(index, n, at)?;
                                for c in 0..3 {
                                    let tok = tokens.next().ok_or_else(too_few)?;
                                    let idx = match tok.parse::<i64>() {
                                        Ok(i) => i,
                                        Err(e)
                                            if matches!(
                                                e.kind(),
                                                std::num::IntErrorKind::PosOverflow
                                                    | std::num::IntErrorKind::NegOverflow
                                            ) =>
                                        {
                                            i64::MAX
                                        }
                                        Err(_) => {
                                            return Err(syntax(
                                                file,
                                                at,
                                                Some(Element::Face(index)),
                                                tok,
                                                "an integer vertex index",
                                            ))
                                        }
                                    };
                                    self.corner(index, c, idx, at, tok)?;
                                }
                            } else {
                                for _ in 0..n {
                                    let Some(tok) = tokens.next() else {
                                        return Err(LoadError::BadListLength {
                                            file: file.to_path_buf(),
                                            at,
                                            element: element(),
                                            len: n.to_string(),
                                        });
                                    };
                                    ascii_scalar(item, tok).ok_or_else(|| {
                                        syntax(
                                            file,
                                            at,
                                            Some(element()),
                                            tok,
                                            &format!("a {item:?} list item"),
                                        )
                                    })?;
                                }
                            }
                        }
                    }
                }
                if let Some(extra) = tokens.next() {
                    return Err(syntax(
                        file,
                        at,
                        Some(element()),
                        extra,
                        &format!("end of line after the values of `{}`", def.name),
                    ));
                }
                self.end_entry(e);
            }
        }
        if let Some((number, raw)) = body_lines.next() {
            let offset = raw.as_ptr() as usize - bytes.as_ptr() as usize;
            return Err(LoadError::TrailingData {
                file: file.to_path_buf(),
                at: At::Line(number),
                bytes: (bytes.len() - offset) as u64,
            });
        }
        Ok(())
    }

    fn finish(self, header: &Header) -> Result<RawMesh, LoadError> {
        if self.positions.is_empty() || self.faces.is_empty() {
            return Err(LoadError::Empty {
                file: self.file.to_path_buf(),
                n_vertices: self.positions.len() as u64,
                n_faces: self.faces.len() as u64,
            });
        }
        let mut notes = Vec::new();
        for (e, def) in header.elements.iter().enumerate() {
            if e != self.vertex_element && e != self.face_element {
                notes.push(format!(
                    "PLY element `{}` ({} entries) ignored",
                    def.name, def.count
                ));
                continue;
            }
            let ignored: Vec<&str> = def
                .props
                .iter()
                .zip(&self.roles[e])
                .filter(|(_, r)| **r == Role::Ignored)
                .map(|(p, _)| p.name.as_str())
                .collect();
            if !ignored.is_empty() {
                notes.push(format!(
                    "PLY `{}` properties ignored: {}",
                    def.name,
                    ignored.join(" ")
                ));
            }
        }
        Ok(RawMesh {
            positions: self.positions,
            faces: self.faces,
            uvs: self.uvs,
            notes,
        })
    }
}

/// Entry `index` of header element `e`; `ids` are the vertex and face element positions.
fn element_of(header: &Header, ids: [usize; 2], e: usize, index: u64) -> Element {
    if e == ids[0] {
        Element::Vertex(index)
    } else if e == ids[1] {
        Element::Face(index)
    } else {
        Element::Other {
            name: header.elements[e].name.clone(),
            index,
        }
    }
}

/// Parses an ASCII scalar of type `s`: integers as `i64` in the type's range, floats at their
/// declared width (NaN is accepted here; coordinates are checked by [`Body::store`]).
fn ascii_scalar(s: Scalar, tok: &str) -> Option<Num> {
    match s {
        Scalar::F32 => tok.parse::<f32>().ok().map(Num::F32),
        Scalar::F64 => tok.parse::<f64>().ok().map(Num::F64),
        _ => {
            let i: i64 = tok.parse().ok()?;
            let (lo, hi) = s.int_range();
            (lo..=hi).contains(&i).then_some(Num::Int(i))
        }
    }
}
