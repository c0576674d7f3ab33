//! [`SceneError`]: a scene that cannot be used, with the key path of the offending value.

use std::fmt;

/// What kind of scene problem a [`SceneError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// Not valid TOML.
    Syntax,
    /// A key the schema does not have (or that the chosen kind, e.g. `select = "edge"`, does
    /// not take).
    UnknownKey,
    /// A value of the wrong type, out of range, non-finite, missing, or a bad combination.
    Invalid,
    /// The mesh file could not be read or is not a valid mesh.
    MeshFile,
    /// The library refused to build the simulation (e.g. dt above the stable limit).
    Setup,
}

/// A scene that cannot be used, with the key path of the offending value.
///
/// Displays as `PATH: MESSAGE` (or just `MESSAGE` at the top level), e.g.
/// `material.density: must be > 0, got -1`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The kind of problem.
    pub kind: SceneErrorKind,
    /// Key path, e.g. `pins[0].motion.frequency`; empty for the whole file.
    pub path: String,
    /// What is wrong and how to fix it.
    pub message: String,
}

impl SceneError {
    /// A [`SceneError`] of `kind` at key `path`.
    pub(crate) fn new(
        kind: SceneErrorKind,
        path: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self {
            kind,
            path: path.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.path, self.message)
        }
    }
}

impl std::error::Error for SceneError {}

/// A [`SceneErrorKind::Invalid`] value at key `path`.
pub(crate) fn invalid(path: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::new(SceneErrorKind::Invalid, path, message)
}
