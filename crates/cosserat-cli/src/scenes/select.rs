//! Vertex selections of pins and region loads, in the sheet's (u, v) coordinates ([`super`],
//! "Selection coordinates").

use cosserat::{Vec2, VertexId};

use super::error::{invalid, SceneError};
use super::predicate::{Predicate, Vars};
use super::resolve::{finite, positive};
use super::schema::{Corner, Selection, Side};
use super::sheet::Sheet;

/// The vertices `i` in `0..n` for which `keep(i)` holds, in index order.
fn vertices_where(n: usize, keep: impl FnMut(&usize) -> bool) -> Vec<VertexId> {
    (0..n).filter(keep).map(|i| VertexId(i as u32)).collect()
}

/// Vertices selected by a predicate; parse errors name `path`.
fn select_predicate(path: &str, expr: &str, sheet: &Sheet) -> Result<Vec<VertexId>, SceneError> {
    let p = Predicate::parse(expr).map_err(|e| invalid(path, format!("`{expr}`: {e}")))?;
    Ok(vertices_where(sheet.coords.len(), |&i| {
        let (r, c) = (&sheet.mesh.positions[i], &sheet.coords[i]);
        p.eval(&Vars {
            x: r.x,
            y: r.y,
            z: r.z,
            u: c.x,
            v: c.y,
            i: i as f64,
        })
    }))
}

/// The vertices `idx` (sorted, without repeats); an index out of `0..n` is refused at
/// `path[k]`.
fn select_indices(path: &str, idx: &[u64], n: usize) -> Result<Vec<VertexId>, SceneError> {
    let mut out = Vec::with_capacity(idx.len());
    for (k, &i) in idx.iter().enumerate() {
        if i >= n as u64 {
            return Err(invalid(
                format!("{path}[{k}]"),
                format!("vertex {i} is out of range (the mesh has {n} vertices, 0..{n})"),
            ));
        }
        out.push(VertexId(i as u32));
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// (lower, upper) corners of the bounding box of `coords`.
fn bbox(coords: &[Vec2]) -> (Vec2, Vec2) {
    coords.iter().fold(
        (
            Vec2::from_element(f64::INFINITY),
            Vec2::from_element(f64::NEG_INFINITY),
        ),
        |(lo, hi), c| (lo.inf(c), hi.sup(c)),
    )
}

fn side_name(s: Side) -> &'static str {
    match s {
        Side::Top => "top",
        Side::Bottom => "bottom",
        Side::Left => "left",
        Side::Right => "right",
    }
}

fn corner_name(c: Corner) -> &'static str {
    match c {
        Corner::TopLeft => "top-left",
        Corner::TopRight => "top-right",
        Corner::BottomLeft => "bottom-left",
        Corner::BottomRight => "bottom-right",
    }
}

/// The vertices of pin selection `sel` at key path `p` (`pins[k]`), and its label for
/// messages (`edge top`, `corners top-left, top-right`, …). May be empty.
pub(super) fn pin_vertices(
    p: &str,
    sel: &Selection,
    sheet: &Sheet,
) -> Result<(Vec<VertexId>, String), SceneError> {
    let n = sheet.coords.len();
    let (lo, hi) = bbox(&sheet.coords);
    let tol = 1e-6 * (hi - lo).amax().max(1e-300);
    Ok(match sel {
        Selection::All => (vertices_where(n, |_| true), "all".to_string()),
        Selection::Boundary => (
            vertices_where(n, |&i| sheet.mesh.topology.is_boundary(VertexId(i as u32))),
            "boundary".to_string(),
        ),
        Selection::Edge { edge } => {
            let on = |c: &Vec2| match edge {
                Side::Top => c.y >= hi.y - tol,
                Side::Bottom => c.y <= lo.y + tol,
                Side::Left => c.x <= lo.x + tol,
                Side::Right => c.x >= hi.x - tol,
            };
            (
                vertices_where(n, |&i| on(&sheet.coords[i])),
                format!("edge {}", side_name(*edge)),
            )
        }
        Selection::Corners { which } => {
            if which.is_empty() {
                return Err(invalid(format!("{p}.which"), "names no corner"));
            }
            let mut vs: Vec<VertexId> = which
                .iter()
                .map(|c| {
                    let target = match c {
                        Corner::TopLeft => Vec2::new(lo.x, hi.y),
                        Corner::TopRight => hi,
                        Corner::BottomLeft => lo,
                        Corner::BottomRight => Vec2::new(hi.x, lo.y),
                    };
                    let dist = |a: usize| (sheet.coords[a] - target).norm();
                    let best = (0..n).min_by(|&a, &b| dist(a).total_cmp(&dist(b)));
                    VertexId(best.unwrap_or(0) as u32)
                })
                .collect();
            vs.sort_unstable();
            vs.dedup();
            let names: Vec<&str> = which.iter().map(|c| corner_name(*c)).collect();
            (vs, format!("corners {}", names.join(", ")))
        }
        Selection::Indices { indices } => (
            select_indices(&format!("{p}.indices"), indices, n)?,
            "indices".to_string(),
        ),
        Selection::Predicate { expr } => (
            select_predicate(&format!("{p}.expr"), expr, sheet)?,
            format!("predicate `{expr}`"),
        ),
    })
}

/// The vertices of a region load at key path `p` (`loads[k]`): exactly one of the disc
/// |(u, v) − `center`| ≤ `radius` (m), `indices`, or `expr`. May be empty.
pub(super) fn region_vertices(
    p: &str,
    disc: (Option<[f64; 2]>, Option<f64>),
    indices: Option<&[u64]>,
    expr: Option<&str>,
    sheet: &Sheet,
) -> Result<Vec<VertexId>, SceneError> {
    let n = sheet.coords.len();
    let (center, radius) = disc;
    let given = [
        center.is_some() || radius.is_some(),
        indices.is_some(),
        expr.is_some(),
    ];
    if given.iter().filter(|x| **x).count() != 1 {
        return Err(invalid(
            p,
            "give exactly one vertex set: `center` + `radius` (a disc in (u, v)), `indices`, or `expr`",
        ));
    }
    if let Some(idx) = indices {
        return select_indices(&format!("{p}.indices"), idx, n);
    }
    if let Some(e) = expr {
        return select_predicate(&format!("{p}.expr"), e, sheet);
    }
    let c = center.ok_or_else(|| invalid(format!("{p}.center"), "required with `radius`"))?;
    let r = radius.ok_or_else(|| invalid(format!("{p}.radius"), "required with `center`"))?;
    finite(&format!("{p}.center[0]"), c[0])?;
    finite(&format!("{p}.center[1]"), c[1])?;
    let r = positive(&format!("{p}.radius"), r)?;
    let c = Vec2::new(c[0], c[1]);
    Ok(vertices_where(n, |&i| (sheet.coords[i] - c).norm() <= r))
}
