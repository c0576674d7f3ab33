//! `[[probes]]` → [`Probe`]s: each probe resolved once, at rest, to one vertex of the sheet.

use cosserat::{Point3, Vec2};

use super::error::{finite, invalid, SceneError};
use super::schema::ProbeSpec;
use super::sheet::Sheet;

/// A probe resolved to a vertex.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// The probe's name (letters, digits, `_`, `-`).
    pub name: String,
    /// The vertex it follows (0-based).
    pub vertex: usize,
    /// That vertex's rest position (m).
    pub rest: Point3,
}

/// Checks `[[probes]]` and resolves each to a vertex of `sheet`: unique names that fit a CSV
/// column name, exactly one of `point`, `position`, `vertex`, finite coordinates, an index
/// in range. Ties in distance go to the lowest vertex index.
pub(super) fn resolve_probes(
    probes: &[ProbeSpec],
    sheet: &Sheet,
) -> Result<Vec<Probe>, SceneError> {
    let mut out: Vec<Probe> = Vec::with_capacity(probes.len());
    let n = sheet.coords.len();
    for (k, p) in probes.iter().enumerate() {
        let at = format!("probes[{k}]");
        probe_name(&format!("{at}.name"), &p.name)?;
        if let Some(first) = out.iter().position(|q| q.name == p.name) {
            return Err(invalid(
                format!("{at}.name"),
                format!(
                    "`{}` is already the name of probes[{first}]; give every probe its own name",
                    p.name
                ),
            ));
        }
        let vertex = match (p.point, p.position, p.vertex) {
            (Some(uv), None, None) => {
                let u = finite(&format!("{at}.point[0]"), uv[0])?;
                let v = finite(&format!("{at}.point[1]"), uv[1])?;
                let target = Vec2::new(u, v);
                nearest(sheet.coords.iter().map(|c| (c - target).norm_squared()))
            }
            (None, Some(xyz), None) => {
                for (c, x) in xyz.iter().enumerate() {
                    finite(&format!("{at}.position[{c}]"), *x)?;
                }
                let target = Point3::new(xyz[0], xyz[1], xyz[2]);
                nearest(
                    sheet
                        .mesh
                        .positions
                        .iter()
                        .map(|r| (r - target).norm_squared()),
                )
            }
            (None, None, Some(i)) => {
                if i >= n as u64 {
                    return Err(invalid(
                        format!("{at}.vertex"),
                        format!("vertex {i} is not in the mesh (it has {n} vertices, 0..={}); use an index below {n}, or `point = [u, v]`", n.saturating_sub(1)),
                    ));
                }
                Some(i as usize)
            }
            (point, position, vertex) => {
                let given: Vec<&str> = [
                    ("point", point.is_some()),
                    ("position", position.is_some()),
                    ("vertex", vertex.is_some()),
                ]
                .into_iter()
                .filter_map(|(key, set)| set.then_some(key))
                .collect();
                let why = if given.is_empty() {
                    "none is given".to_string()
                } else {
                    format!("`{}` are all given", given.join("` and `"))
                };
                return Err(invalid(
                    &at,
                    format!("give exactly one of `point = [u, v]`, `position = [x, y, z]` or `vertex = INDEX`; {why}"),
                ));
            }
        };
        let vertex = vertex.ok_or_else(|| invalid(&at, "the mesh has no vertex"))?;
        out.push(Probe {
            name: p.name.clone(),
            vertex,
            rest: sheet.mesh.positions[vertex],
        });
    }
    Ok(out)
}

/// The index of the smallest of `distances` (the first of equals); `None` when empty.
fn nearest(distances: impl Iterator<Item = f64>) -> Option<usize> {
    distances
        .enumerate()
        .fold(None, |best: Option<(usize, f64)>, (i, d)| match best {
            Some((_, b)) if b <= d => best,
            _ => Some((i, d)),
        })
        .map(|(i, _)| i)
}

/// `name`, if it can be part of a CSV column name (`probe_NAME_x`): non-empty, letters, digits,
/// `_` and `-`, at most 64 characters.
fn probe_name(path: &str, name: &str) -> Result<(), SceneError> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(invalid(
            path,
            format!("`{name}` must be 1 to 64 letters, digits, `_` or `-` (it names the metrics.csv columns probe_NAME_x, _y, _z); rename it, e.g. `centre`"),
        ))
    }
}
