//! `[mesh]` → [`Sheet`]: the generated or loaded mesh, its material chart and the (u, v)
//! selection coordinates of its vertices.

use std::path::Path;

use cosserat::geometry::MaterialChart;
use cosserat::mesh::build::{self, GeneratedMesh};
use cosserat::{Mesh, Point3, Vec2, Vec3};

use super::error::{finite3, invalid, positive, SceneError, SceneErrorKind};
use super::schema::{ChartKind, Generator, MeshSpec, Plane};

/// The sheet: mesh, its chart, and the selection coordinates.
pub(super) struct Sheet {
    /// Rest positions (m) and topology.
    pub(super) mesh: Mesh,
    /// Triangles, for the writers and the renderer.
    pub(super) faces: Vec<[u32; 3]>,
    /// The material chart.
    pub(super) chart: MaterialChart,
    /// (u, v) of each vertex (m), in vertex order ([`super`], "Selection coordinates").
    pub(super) coords: Vec<Vec2>,
}

/// Checks `[mesh]`, fills in its defaults and builds the [`Sheet`]; a relative `mesh.file` is
/// read from `base_dir`.
pub(super) fn resolve_mesh(m: &mut MeshSpec, base_dir: &Path) -> Result<Sheet, SceneError> {
    let chart_kind = *m.chart.get_or_insert(ChartKind::Auto);
    let origin = finite3("mesh.origin", *m.origin.get_or_insert([0.0; 3]))?;
    match (m.generator, m.file.clone()) {
        (Some(_), Some(_)) => Err(invalid(
            "mesh",
            "give either `generator` or `file`, not both",
        )),
        (None, None) => Err(invalid(
            "mesh",
            "give `generator` (\"grid\", \"irregular\", \"disk\", \"hole\") or `file` = \"sheet.obj\"",
        )),
        (None, Some(file)) => file_sheet(m, &file, base_dir, origin, chart_kind),
        (Some(generator), None) => {
            let g = generate(m, generator)?;
            let plane = *m.plane.get_or_insert(Plane::Xy);
            place(g, plane, origin, chart_kind)
        }
    }
}

/// A sheet read from mesh file `file` (relative to `base_dir`), translated by `origin`.
fn file_sheet(
    m: &MeshSpec,
    file: &str,
    base_dir: &Path,
    origin: Vec3,
    chart_kind: ChartKind,
) -> Result<Sheet, SceneError> {
    for (key, set) in [
        ("segments", m.segments.is_some()),
        ("segments_v", m.segments_v.is_some()),
        ("size", m.size.is_some()),
        ("radius", m.radius.is_some()),
        ("hole_radius", m.hole_radius.is_some()),
        ("seed", m.seed.is_some()),
        ("plane", m.plane.is_some()),
    ] {
        if set {
            return Err(invalid(
                format!("mesh.{key}"),
                "only applies to generated meshes, not to `file`",
            ));
        }
    }
    let path = base_dir.join(file);
    let mesh_file =
        |message: String| SceneError::new(SceneErrorKind::MeshFile, "mesh.file", message);
    if path.is_dir() {
        return Err(mesh_file(format!(
            "mesh file `{file}` is a folder ({}), not a mesh file; give an .obj or .ply file",
            path.display()
        )));
    }
    if path.exists() && !path.is_file() {
        return Err(mesh_file(format!(
            "mesh file `{file}` is not a regular file ({}: a device, pipe or socket); give an .obj or .ply file",
            path.display()
        )));
    }
    if !path.is_file() {
        return Err(mesh_file(format!(
            "mesh file `{file}` not found (looked for {}); paths are relative to the scene file's folder",
            path.display()
        )));
    }
    let loaded = crate::input::load_mesh(&path).map_err(|e| mesh_file(e.to_string()))?;
    crate::input::scale_check(&loaded.mesh)
        .map_err(|why| mesh_file(format!("{}: {why}", path.display())))?;
    let crate::input::LoadedMesh { mut mesh, uvs, .. } = loaded;
    for p in &mut mesh.positions {
        *p += origin;
    }
    let faces: Vec<[u32; 3]> = mesh
        .topology
        .faces()
        .iter()
        .map(|f| f.map(|v| v.0))
        .collect();
    let uvs = uvs.filter(|u| u.len() == mesh.positions.len());
    let (chart, coords) = match (chart_kind, uvs) {
        (ChartKind::Auto | ChartKind::Uv, Some(uv)) => (MaterialChart::Global(uv.clone()), uv),
        (ChartKind::Uv, None) => {
            return Err(invalid(
                "mesh.chart",
                format!("`uv` needs one texture coordinate per vertex, and `{file}` has none; use \"tangent\""),
            ))
        }
        (_, _) => (
            MaterialChart::Tangent { reference_shift: 0 },
            mesh.positions.iter().map(|p| Vec2::new(p.x, p.y)).collect(),
        ),
    };
    Ok(Sheet {
        mesh,
        faces,
        chart,
        coords,
    })
}

/// The name of `g` in `mesh.generator`.
fn gen_name(g: Generator) -> &'static str {
    match g {
        Generator::Grid => "grid",
        Generator::Irregular => "irregular",
        Generator::Disk => "disk",
        Generator::IrregularDisk => "irregular-disk",
        Generator::Hole => "hole",
    }
}

/// Checks the keys of `generator`, fills in its defaults and generates the mesh in (u, v).
fn generate(m: &mut MeshSpec, generator: Generator) -> Result<GeneratedMesh, SceneError> {
    let segments = *m.segments.get_or_insert(20);
    if !(1..=400).contains(&segments) {
        return Err(invalid(
            "mesh.segments",
            format!("must be in 1..=400, got {segments}"),
        ));
    }
    let seg = segments as usize;
    let unused = |keys: &[(&str, bool)]| -> Result<(), SceneError> {
        match keys.iter().find(|(_, set)| *set) {
            Some((key, _)) => Err(invalid(
                format!("mesh.{key}"),
                format!("does not apply to generator `{}`", gen_name(generator)),
            )),
            None => Ok(()),
        }
    };
    let (radius, hole_radius) = (m.radius.is_some(), m.hole_radius.is_some());
    let (size, seed, seg_v) = (m.size.is_some(), m.seed.is_some(), m.segments_v.is_some());
    match generator {
        Generator::Grid => unused(&[
            ("radius", radius),
            ("hole_radius", hole_radius),
            ("seed", seed),
        ])?,
        Generator::Irregular => unused(&[("radius", radius), ("hole_radius", hole_radius)])?,
        Generator::Disk => unused(&[
            ("size", size),
            ("hole_radius", hole_radius),
            ("seed", seed),
            ("segments_v", seg_v),
        ])?,
        Generator::IrregularDisk => unused(&[
            ("size", size),
            ("hole_radius", hole_radius),
            ("segments_v", seg_v),
        ])?,
        Generator::Hole => unused(&[("radius", radius), ("segments_v", seg_v)])?,
    }
    Ok(match generator {
        Generator::Grid => {
            let s = sheet_size(m)?;
            let seg_v = segments_v(m, segments)?;
            build::paper_grid_rect(seg, seg_v, Vec2::zeros(), Vec2::new(s[0], s[1]))
        }
        Generator::Irregular => {
            if segments < 2 {
                return Err(invalid("mesh.segments", "must be ≥ 2 for `irregular`"));
            }
            let s = sheet_size(m)?;
            let seg_v = segments_v(m, segments)?;
            if seg_v < 2 {
                return Err(invalid("mesh.segments_v", "must be ≥ 2 for `irregular`"));
            }
            let seed = *m.seed.get_or_insert(1);
            build::irregular_rect(seg, seg_v, Vec2::zeros(), Vec2::new(s[0], s[1]), seed)
        }
        Generator::Disk => {
            let r = positive("mesh.radius", m.radius.unwrap_or(0.5))?;
            m.radius = Some(r);
            build::disk(seg, r)
        }
        Generator::IrregularDisk => {
            if segments < 2 {
                return Err(invalid("mesh.segments", "must be ≥ 2 for `irregular-disk`"));
            }
            let r = positive("mesh.radius", m.radius.unwrap_or(0.5))?;
            m.radius = Some(r);
            let seed = *m.seed.get_or_insert(1);
            build::irregular_disk(seg, r, seed)
        }
        Generator::Hole => holed_square(m, segments)?,
    })
}

/// `mesh.size` [u, v] (m), default [1, 1], each > 0.
fn sheet_size(m: &mut MeshSpec) -> Result<[f64; 2], SceneError> {
    let s = m.size.unwrap_or([1.0, 1.0]);
    positive("mesh.size[0]", s[0])?;
    positive("mesh.size[1]", s[1])?;
    m.size = Some(s);
    Ok(s)
}

/// The `hole` generator: a unit irregular square with a hole of radius `hole_radius / size[0]`,
/// scaled to `size` (positions and (u, v) alike).
/// `mesh.segments_v` (default `segments`), checked to lie in 1..=400.
fn segments_v(m: &mut MeshSpec, segments: u32) -> Result<usize, SceneError> {
    let n = *m.segments_v.get_or_insert(segments);
    if !(1..=400).contains(&n) {
        return Err(invalid(
            "mesh.segments_v",
            format!("must be in 1..=400, got {n}"),
        ));
    }
    Ok(n as usize)
}

fn holed_square(m: &mut MeshSpec, segments: u32) -> Result<GeneratedMesh, SceneError> {
    if !(4..=400).contains(&segments) || segments % 2 == 1 {
        return Err(invalid(
            "mesh.segments",
            format!("must be even and ≥ 4 for `hole`, got {segments}"),
        ));
    }
    let s = sheet_size(m)?;
    let hr = positive("mesh.hole_radius", m.hole_radius.unwrap_or(0.2 * s[0]))?;
    let rel = hr / s[0];
    if !(0.05..=0.4).contains(&rel) {
        return Err(invalid(
            "mesh.hole_radius",
            format!(
                "must be between 0.05 and 0.4 times size[0] = {}, got {hr}",
                s[0]
            ),
        ));
    }
    m.hole_radius = Some(hr);
    let seed = *m.seed.get_or_insert(1);
    let mut g = build::square_with_hole(segments as usize, rel, seed);
    for p in &mut g.positions {
        p.x *= s[0];
        p.y *= s[1];
    }
    if let Some(uv) = &mut g.material {
        for q in uv {
            q.x *= s[0];
            q.y *= s[1];
        }
    }
    Ok(g)
}

/// Lays the generated (u, v) sheet `g` into `plane`, translated by `origin`, with its chart.
fn place(
    g: GeneratedMesh,
    plane: Plane,
    origin: Vec3,
    chart_kind: ChartKind,
) -> Result<Sheet, SceneError> {
    let coords = g
        .material
        .clone()
        .unwrap_or_else(|| g.positions.iter().map(|p| Vec2::new(p.x, p.y)).collect());
    let positions: Vec<Point3> = coords
        .iter()
        .map(|c| match plane {
            Plane::Xy => Point3::new(c.x, c.y, 0.0) + origin,
            Plane::Xz => Point3::new(c.x, 0.0, c.y) + origin,
        })
        .collect();
    let mesh = Mesh::try_new(positions, &g.faces)
        .map_err(|e| SceneError::new(SceneErrorKind::Setup, "mesh", e.to_string()))?;
    let chart = match chart_kind {
        ChartKind::Tangent => MaterialChart::Tangent { reference_shift: 0 },
        _ => MaterialChart::Global(coords.clone()),
    };
    Ok(Sheet {
        mesh,
        faces: g.faces,
        chart,
        coords,
    })
}
