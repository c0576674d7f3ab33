//! Mesh generators: the paper's grid, an irregular square, a disc, an icosphere, a cylinder and a
//! torus. All produce counter-clockwise faces (normal `+z` for the flat ones, outward for the
//! closed ones).

use crate::math::{Point3, Real, Vec2};

/// A generated triangle mesh with its material (convected) coordinates when it has a global chart.
#[derive(Debug, Clone)]
pub struct GeneratedMesh {
    /// Vertex positions.
    pub positions: Vec<Point3>,
    /// Material coordinates (x^0, x^1) per vertex for meshes with a global chart (the flat
    /// generators: these are the (u, v) of the rectangle or disc); `None` for closed or periodic
    /// meshes (icosphere, cylinder, torus), whose charts are per-vertex tangent charts.
    pub material: Option<Vec<Vec2>>,
    /// Counter-clockwise triangles, 0-based.
    pub faces: Vec<[u32; 3]>,
}

/// The paper's n×n-segment grid over the rectangle `[lo, hi]` with alternating diagonals
/// ("union jack": interior valence 4 and 8).
///
/// Vertex `(i, j)`, `0 ≤ i, j ≤ n`, has index `j·(n+1) + i` and position
/// `(lo.x + (hi.x−lo.x)·i/n, lo.y + (hi.y−lo.y)·j/n, 0)`; its material coordinates equal its
/// (x, y). Cell `(i, j)` is split along the diagonal `(i,j)–(i+1,j+1)` when `i + j` is even and
/// along `(i+1,j)–(i,j+1)` otherwise. `n ≥ 1`.
#[must_use]
pub fn paper_grid(n: usize, lo: Vec2, hi: Vec2) -> GeneratedMesh {
    let _ = (n, lo, hi);
    todo!()
}

/// An irregular triangulation of the rectangle `[lo, hi]` with about `n` segments per side and
/// vertex valences from 3 to 9, deterministic from `seed`. Material coordinates equal (x, y).
#[must_use]
pub fn irregular_square(n: usize, lo: Vec2, hi: Vec2, seed: u64) -> GeneratedMesh {
    let _ = (n, lo, hi, seed);
    todo!()
}

/// A disc of the given radius in the plane z = 0, centred at the origin, with `rings`
/// concentric rings of vertices around the centre vertex. Material coordinates equal (x, y).
#[must_use]
pub fn disk(rings: usize, radius: Real) -> GeneratedMesh {
    let _ = (rings, radius);
    todo!()
}

/// An icosphere: the icosahedron subdivided `subdivisions` times, projected to the sphere of
/// the given radius centred at the origin. Outward normals; no material chart.
#[must_use]
pub fn icosphere(subdivisions: usize, radius: Real) -> GeneratedMesh {
    let _ = (subdivisions, radius);
    todo!()
}

/// An open cylinder of the given radius and height about the z axis (z from 0 to height), with
/// `around` segments around and `along` segments along. Outward normals; no material chart.
#[must_use]
pub fn cylinder(around: usize, along: usize, radius: Real, height: Real) -> GeneratedMesh {
    let _ = (around, along, radius, height);
    todo!()
}

/// A torus about the z axis with major radius `major` and tube radius `minor`, `around`
/// segments around the axis and `tube` around the tube. Outward normals; no material chart.
#[must_use]
pub fn torus(around: usize, tube: usize, major: Real, minor: Real) -> GeneratedMesh {
    let _ = (around, tube, major, minor);
    todo!()
}
