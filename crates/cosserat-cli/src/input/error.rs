//! [`LoadError`]: why a mesh file was rejected, with the file, the place in it (line for text,
//! byte offset for binary data), the element and a one-line fix.

use std::fmt;
use std::path::PathBuf;

use cosserat::MeshError;

/// A place in a file: a 1-based line for text, a 0-based byte offset for binary payloads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum At {
    /// 1-based line number (OBJ, PLY header, ASCII PLY body).
    Line(u64),
    /// 0-based byte offset from the start of the file (binary PLY body).
    Byte(u64),
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            At::Line(n) => write!(f, "line {n}"),
            At::Byte(n) => write!(f, "byte offset {n}"),
        }
    }
}

/// The file element an error is about. Indices are 0-based, in file order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Element {
    /// A vertex (OBJ `v` line, PLY `vertex` element).
    Vertex(u64),
    /// A face (OBJ `f` line, PLY `face` element).
    Face(u64),
    /// An OBJ `vt` line.
    TexCoord(u64),
    /// An OBJ `vn` line.
    Normal(u64),
    /// Any other PLY element, by name.
    Other {
        /// The PLY element name.
        name: String,
        /// Its 0-based index.
        index: u64,
    },
}

impl fmt::Display for Element {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Element::Vertex(i) => write!(f, "vertex {i}"),
            Element::Face(i) => write!(f, "face {i}"),
            Element::TexCoord(i) => write!(f, "texture coordinate {i}"),
            Element::Normal(i) => write!(f, "normal {i}"),
            Element::Other { name, index } => write!(f, "element `{name}` {index}"),
        }
    }
}

/// "vertex 3: " or "" — the optional element prefix of [`LoadError::Syntax`].
fn prefix(e: &Option<Element>) -> String {
    e.as_ref().map(|e| format!("{e}: ")).unwrap_or_default()
}

/// A mesh file rejected by [`crate::input::load_mesh`] or one of the format parsers.
///
/// Every variant names the file; parse errors also give the line or byte offset, the element and
/// a fix. Tests match on the variant, never on the message text.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be opened or read.
    ///
    /// # How to fix
    /// Check the path and its permissions.
    #[error("cannot read {}: {source}", .file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The file is larger than the loader accepts ([`crate::input::MAX_FILE_BYTES`]).
    ///
    /// # How to fix
    /// Decimate the mesh; the simulator is not meant for meshes of this size.
    #[error("{}: file is {bytes} bytes, over the limit of {limit} bytes; decimate the mesh", .file.display())]
    TooLarge {
        /// The file.
        file: PathBuf,
        /// Its size from the file metadata.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
    /// The extension is neither `.obj` nor `.ply` (any case).
    ///
    /// # How to fix
    /// Convert the mesh to OBJ or PLY, or rename it if the extension is wrong.
    #[error("{}: unknown mesh format `{extension}`; give an .obj or .ply file", .file.display())]
    UnknownExtension {
        /// The file.
        file: PathBuf,
        /// The extension found (empty when there is none).
        extension: String,
    },
    /// The file holds no vertices or no faces (this includes a 0-byte file).
    ///
    /// # How to fix
    /// Export at least one triangle.
    #[error("{}: empty mesh: {n_vertices} vertices and {n_faces} faces; give at least one triangle", .file.display())]
    Empty {
        /// The file.
        file: PathBuf,
        /// Vertices read.
        n_vertices: u64,
        /// Faces read.
        n_faces: u64,
    },
    /// A text line (OBJ, PLY header, ASCII PLY body) is not valid UTF-8.
    ///
    /// # How to fix
    /// The file is corrupt or binary; re-export it as plain text.
    #[error("{}: {at}: invalid UTF-8 (the file is corrupt or not a text mesh); re-export it", .file.display())]
    InvalidUtf8 {
        /// The file.
        file: PathBuf,
        /// The line.
        at: At,
    },
    /// A text line is longer than [`crate::input::MAX_LINE_BYTES`].
    ///
    /// # How to fix
    /// The file is corrupt, or lacks newlines; re-export it.
    #[error("{}: {at}: line is {len} bytes long, over the limit of {limit}; the file is corrupt or lacks newlines", .file.display())]
    LineTooLong {
        /// The file.
        file: PathBuf,
        /// The line.
        at: At,
        /// Its length in bytes.
        len: u64,
        /// The limit.
        limit: u64,
    },
    /// A token is not what the format requires there (a garbage number, an unknown keyword, a
    /// wrong number of values).
    ///
    /// # How to fix
    /// Edit the named line, or re-export the file.
    #[error("{}: {at}: {}expected {expected}, found `{}`; fix that line or re-export the file", .file.display(), prefix(.element), shown(.found))]
    Syntax {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The element being read, if any.
        element: Option<Element>,
        /// The offending text (truncated to 40 characters).
        found: String,
        /// What was expected.
        expected: String,
    },
    /// A coordinate is NaN or infinite, including overflow such as `1e400`.
    ///
    /// # How to fix
    /// Give finite coordinates.
    #[error("{}: {at}: {element} has a non-finite coordinate `{}` (axis {axis}); give finite coordinates (1e400 overflows to infinity)", .file.display(), shown(.token))]
    NonFinite {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The vertex (or texture coordinate).
        element: Element,
        /// Axis 0, 1 or 2 (u, v for texture coordinates).
        axis: usize,
        /// The value as written (text) or decoded (binary).
        token: String,
    },
    /// A coordinate is subnormal, or a nonzero literal such as `1e-400` underflowed to zero.
    ///
    /// # How to fix
    /// Rescale the mesh (e.g. to metres) or write the value as an exact 0.
    #[error("{}: {at}: {element} coordinate `{}` (axis {axis}) underflows to a subnormal or zero; rescale the mesh or write an exact 0", .file.display(), shown(.token))]
    Underflow {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The vertex (or texture coordinate).
        element: Element,
        /// Axis.
        axis: usize,
        /// The value as written (text) or decoded (binary).
        token: String,
    },
    /// A face does not have exactly three corners.
    ///
    /// # How to fix
    /// Triangulate the mesh before export (e.g. Blender's "Triangulate Faces").
    #[error("{}: {at}: face {face} has {corners} corners, only triangles are supported; triangulate the mesh before export", .file.display())]
    NonTriangle {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The face (0-based).
        face: u64,
        /// Its corner count as given.
        corners: i64,
    },
    /// A face refers to a vertex (or OBJ texture coordinate or normal) that does not exist,
    /// including OBJ index 0 and negative indices that point before the first element.
    ///
    /// # How to fix
    /// Fix or remove the face, or add the missing element.
    #[error("{}: {at}: face {face} refers to {kind} index {index}, which does not exist ({count} defined); fix or remove the face, or add the missing {kind}", .file.display())]
    IndexOutOfRange {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The face (0-based).
        face: u64,
        /// "vertex", "texture coordinate" or "normal".
        kind: &'static str,
        /// The index as written in the file (OBJ: 1-based or negative relative; PLY: 0-based).
        index: String,
        /// How many of that kind exist (for OBJ negative indices: at that line).
        count: u64,
    },
    /// A statement or property the loader does not support (OBJ lines, points, curves; PLY
    /// list-valued coordinates).
    ///
    /// # How to fix
    /// See the hint in the message.
    #[error("{}: {at}: unsupported {what}; {hint}", .file.display())]
    Unsupported {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// What was found.
        what: String,
        /// How to fix it.
        hint: &'static str,
    },
    /// A `.ply` file that does not start with the line `ply`.
    ///
    /// # How to fix
    /// The file is not a PLY file; check the extension.
    #[error("{}: line 1: not a PLY file (the first line must be `ply`); check the file type", .file.display())]
    BadMagic {
        /// The file.
        file: PathBuf,
    },
    /// A missing or unknown PLY `format` line.
    ///
    /// # How to fix
    /// Use `format ascii 1.0`, `format binary_little_endian 1.0` or `format binary_big_endian 1.0`.
    #[error("{}: {at}: unknown PLY format `{found}`; use `format ascii 1.0`, `format binary_little_endian 1.0` or `format binary_big_endian 1.0`", .file.display())]
    UnknownFormat {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The line found.
        found: String,
    },
    /// The PLY header has no `end_header` line.
    ///
    /// # How to fix
    /// The file is truncated inside its header; re-export it.
    #[error("{}: PLY header has no `end_header` line (file truncated inside the header); re-export it", .file.display())]
    MissingEndHeader {
        /// The file.
        file: PathBuf,
    },
    /// A required PLY element or property is absent (`vertex` with `x y z`; `face` with a
    /// `vertex_indices` list), or has the wrong kind.
    ///
    /// # How to fix
    /// Export with vertex positions and face indices.
    #[error("{}: PLY header lacks {what}; export vertex positions (x, y, z) and faces (list vertex_indices)", .file.display())]
    MissingProperty {
        /// The file.
        file: PathBuf,
        /// What is missing, e.g. "property `z` of element `vertex`".
        what: String,
    },
    /// A declared element count exceeds the loader's cap ([`crate::input::MAX_ELEMENTS`]) or
    /// does not fit in 64 bits.
    ///
    /// # How to fix
    /// The header is corrupt, or the mesh is far too large; decimate it.
    #[error("{}: {at}: element `{element}` declares {declared} entries, over the limit of {limit}; the header is corrupt or the mesh too large", .file.display())]
    CountTooLarge {
        /// The file.
        file: PathBuf,
        /// The header line.
        at: At,
        /// The element name.
        element: String,
        /// The count as written.
        declared: String,
        /// The cap.
        limit: u64,
    },
    /// A declared element count needs more bytes than remain in the file, checked before any
    /// allocation.
    ///
    /// # How to fix
    /// The file is truncated or its header is wrong; re-export it.
    #[error("{}: {at}: element `{element}` declares {declared} entries of at least {min_bytes_each} bytes, but only {remaining} bytes remain; the file is truncated or its header wrong", .file.display())]
    CountExceedsData {
        /// The file.
        file: PathBuf,
        /// The header line.
        at: At,
        /// The element name.
        element: String,
        /// The declared count.
        declared: u64,
        /// The smallest possible size of one entry.
        min_bytes_each: u64,
        /// Bytes left after the elements before it.
        remaining: u64,
    },
    /// The data ends inside an element.
    ///
    /// # How to fix
    /// The file is truncated; re-export it.
    #[error("{}: {at}: file ends inside {element}: {expected}; the file is truncated, re-export it", .file.display())]
    Truncated {
        /// The file.
        file: PathBuf,
        /// Where the data ended.
        at: At,
        /// The element being read.
        element: Element,
        /// What was still expected.
        expected: String,
    },
    /// A PLY list length is negative or larger than the data can hold.
    ///
    /// # How to fix
    /// The file is corrupt; re-export it.
    #[error("{}: {at}: {element} has list length {len}, which is negative or exceeds the data; the file is corrupt, re-export it", .file.display())]
    BadListLength {
        /// The file.
        file: PathBuf,
        /// Where.
        at: At,
        /// The element.
        element: Element,
        /// The length as read.
        len: String,
    },
    /// Data follows the last declared PLY element.
    ///
    /// # How to fix
    /// The header counts are too small or the file is corrupt; re-export it.
    #[error("{}: {at}: {bytes} bytes of unexpected data after the last element; the header counts are wrong, re-export the file", .file.display())]
    TrailingData {
        /// The file.
        file: PathBuf,
        /// Where the extra data starts.
        at: At,
        /// How many bytes follow.
        bytes: u64,
    },
    /// Memory for the declared element count could not be reserved.
    ///
    /// # How to fix
    /// Decimate the mesh or use a machine with more memory.
    #[error("{}: cannot reserve memory for {count} {what}; decimate the mesh", .file.display())]
    OutOfMemory {
        /// The file.
        file: PathBuf,
        /// "vertices" or "faces".
        what: &'static str,
        /// The count.
        count: u64,
    },
    /// The file parsed, but the library rejected the mesh (topology or geometry).
    ///
    /// # How to fix
    /// See the [`MeshError`] variant: it names the element and the fix.
    #[error("{}: invalid mesh: {source}", .file.display())]
    Mesh {
        /// The file.
        file: PathBuf,
        /// The library's error.
        source: MeshError,
    },
}

/// `text` as a message shows it: control characters (NUL, escapes) and invisible format
/// characters (a UTF-8 byte-order mark U+FEFF, zero-width spaces, direction marks) written as
/// `\u{..}` escapes, so that a token made of them does not look empty or garble the terminal.
#[must_use]
pub fn shown(text: &str) -> String {
    let invisible = |c: char| {
        c.is_control()
            || matches!(c, '\u{feff}' | '\u{200b}'..='\u{200f}' | '\u{2028}'..='\u{202e}' | '\u{2060}'..='\u{2064}')
    };
    if !text.chars().any(invisible) {
        return text.to_string();
    }
    text.chars()
        .map(|c| {
            if invisible(c) {
                c.escape_unicode().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}
