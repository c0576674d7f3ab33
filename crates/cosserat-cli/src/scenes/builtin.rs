//! The built-in scenes: `builtin/*.toml`, embedded, and finding a scene by name, number or path.

use std::path::{Path, PathBuf};

use super::parse::parse_scene;

/// A built-in scene: its name and embedded TOML (whose `description` is its one-line summary).
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    /// Name, as given to `cosserat run NAME`.
    pub name: &'static str,
    /// The scene file.
    pub toml: &'static str,
}

impl Builtin {
    /// The scene's `description`, or an empty string.
    #[must_use]
    pub fn about(&self) -> String {
        parse_scene(self.toml)
            .ok()
            .and_then(|s| s.description)
            .unwrap_or_default()
    }
}

macro_rules! builtin {
    ($name:literal) => {
        Builtin {
            name: $name,
            toml: include_str!(concat!("builtin/", $name, ".toml")),
        }
    };
}

/// The built-in scenes, in listing order (numbered from 1).
pub const BUILTINS: &[Builtin] = &[
    builtin!("stretch-release"),
    builtin!("gravity-sag-a"),
    builtin!("gravity-sag-b"),
    builtin!("fig8"),
    builtin!("curtain"),
    builtin!("corner-hang"),
    builtin!("flag"),
    builtin!("free-fall"),
    builtin!("hole"),
    builtin!("shake"),
    builtin!("ss-plate"),
    builtin!("prestretch"),
    builtin!("curtain-cotton"),
    builtin!("flag-polyester"),
    builtin!("drape-sphere"),
    builtin!("tablecloth"),
    builtin!("cusick"),
    builtin!("pile"),
    builtin!("twist"),
    builtin!("curtain-push"),
    builtin!("throw"),
    builtin!("cusick-irregular"),
    builtin!("wrinkle-stretch"),
    builtin!("wrinkle-shear"),
    builtin!("corner-hang-denim"),
];

/// Where a scene came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSource {
    /// The scene text.
    pub text: String,
    /// `builtin:NAME` or the file path, for messages.
    pub origin: String,
    /// Folder for relative mesh paths.
    pub base_dir: PathBuf,
    /// Name used when the scene has none.
    pub default_name: String,
}

/// Finds a scene by built-in name, built-in number (1-based) or file path.
///
/// # Errors
/// A message naming the argument, the built-ins and the file error.
pub fn find_scene(arg: &str) -> anyhow::Result<SceneSource> {
    let builtin = BUILTINS.iter().find(|b| b.name == arg).or_else(|| {
        arg.parse::<usize>()
            .ok()
            .and_then(|k| k.checked_sub(1))
            .and_then(|k| BUILTINS.get(k))
    });
    if let Some(b) = builtin {
        return Ok(SceneSource {
            text: b.toml.to_string(),
            origin: format!("builtin:{}", b.name),
            base_dir: PathBuf::from("."),
            default_name: b.name.to_string(),
        });
    }
    let path = Path::new(arg);
    match std::fs::read_to_string(path) {
        Ok(text) => Ok(SceneSource {
            text,
            origin: path.display().to_string(),
            base_dir: path
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from("."), Path::to_path_buf),
            default_name: path
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned()),
        }),
        Err(e) => {
            let names: Vec<&str> = BUILTINS.iter().map(|b| b.name).collect();
            anyhow::bail!(
                "`{arg}` is neither a built-in scene ({}, or 1..={}) nor a readable scene file: {e}",
                names.join(", "),
                BUILTINS.len()
            )
        }
    }
}
