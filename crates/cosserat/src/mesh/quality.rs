//! Mesh quality measures: triangle areas, angles, the worst triangle, valence histograms.
//!
//! These are diagnostics, not validation: [`super::check_positions`] rejects degenerate
//! triangles, these functions report how good the accepted ones are (the verification guide's
//! item 22: report the worst triangle and its index; item 25: valences outside the tested range).
//! Every function here is infallible and expects positions that passed
//! [`super::check_positions`] for the same topology; a degenerate triangle gives angles of 0 and
//! an infinite aspect ratio rather than a panic.

use std::collections::BTreeMap;

use crate::ids::{FaceId, VertexId};
use crate::math::{Point3, Real};

use super::MeshTopology;

/// The three corner angles of triangle `(a, b, c)` in radians, in corner order: entry k is the
/// interior angle at corner k. Each is in `[0, π]`; a corner on a zero-length edge gets 0.
#[must_use]
pub fn triangle_angles(a: &Point3, b: &Point3, c: &Point3) -> [Real; 3] {
    let corners = [a, b, c];
    std::array::from_fn(|k| {
        let p = corners[k];
        let u = corners[(k + 1) % 3] - p;
        let w = corners[(k + 2) % 3] - p;
        // atan2(|u × w|, u · w) is accurate for angles near 0 and π, unlike acos.
        let s = u.cross(&w).norm();
        let cdot = u.dot(&w);
        if s == 0.0 && cdot == 0.0 {
            0.0
        } else {
            s.atan2(cdot)
        }
    })
}

/// Area A_f = ½ |(x_1 − x_0) × (x_2 − x_0)| of every face, indexed by [`FaceId`] (units: length²).
///
/// Always ≥ 0 (unsigned); a degenerate face gives 0.
///
/// # Panics
/// If `positions` has fewer entries than the topology has vertices.
#[must_use]
pub fn face_areas(positions: &[Point3], topo: &MeshTopology) -> Vec<Real> {
    topo.faces()
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| positions[v.idx()]);
            0.5 * (b - a).cross(&(c - a)).norm()
        })
        .collect()
}

/// The smallest corner angle of every face in radians, indexed by [`FaceId`]; in `[0, π/3]`
/// (π/3 exactly for an equilateral triangle).
///
/// # Panics
/// If `positions` has fewer entries than the topology has vertices.
#[must_use]
pub fn face_min_angles(positions: &[Point3], topo: &MeshTopology) -> Vec<Real> {
    topo.faces()
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|v| positions[v.idx()]);
            let t = triangle_angles(&a, &b, &c);
            t[0].min(t[1]).min(t[2])
        })
        .collect()
}

/// Aspect ratio of triangle `(a, b, c)`: `l_max · (l_0 + l_1 + l_2) / (4√3 · A)`, i.e. the
/// longest edge over `2√3` times the inradius. Dimensionless, 1 for an equilateral triangle,
/// larger for worse shapes; `+∞` for a degenerate triangle (A = 0).
#[must_use]
pub fn triangle_aspect(a: &Point3, b: &Point3, c: &Point3) -> Real {
    let l = [(b - a).norm(), (c - b).norm(), (a - c).norm()];
    let area = 0.5 * (b - a).cross(&(c - a)).norm();
    let lmax = l[0].max(l[1]).max(l[2]);
    if area > 0.0 {
        lmax * (l[0] + l[1] + l[2]) / (4.0 * Real::sqrt(3.0) * area)
    } else {
        Real::INFINITY
    }
}

/// Summary quality of a mesh, from [`quality`].
#[derive(Debug, Clone, PartialEq)]
pub struct MeshQuality {
    /// Smallest corner angle over all faces, in degrees (60 for an all-equilateral mesh).
    pub min_angle_deg: Real,
    /// The face holding [`Self::min_angle_deg`] (lowest id on ties).
    pub worst_face: FaceId,
    /// Largest corner angle over all faces, in degrees.
    pub max_angle_deg: Real,
    /// Largest [`triangle_aspect`] over all faces (1 = equilateral).
    pub max_aspect: Real,
    /// The face holding [`Self::max_aspect`] (lowest id on ties).
    pub worst_aspect_face: FaceId,
    /// Smallest face area (length²).
    pub min_area: Real,
    /// Largest face area (length²).
    pub max_area: Real,
    /// Shortest edge length (length), each undirected edge counted once.
    pub min_edge: Real,
    /// Longest edge length (length).
    pub max_edge: Real,
    /// Mean edge length over the undirected edges (length).
    pub mean_edge: Real,
}

/// Computes [`MeshQuality`] of `positions` on `topo` in one pass over the faces.
///
/// Edges are visited through the faces; an interior edge is counted once (from the face in
/// which it runs from the lower to the higher vertex id, or from its only face on the boundary).
///
/// # Panics
/// If `positions` has fewer entries than the topology has vertices.
#[must_use]
pub fn quality(topo: &MeshTopology, positions: &[Point3]) -> MeshQuality {
    let mut q = MeshQuality {
        min_angle_deg: Real::INFINITY,
        worst_face: FaceId(0),
        max_angle_deg: 0.0,
        max_aspect: 0.0,
        worst_aspect_face: FaceId(0),
        min_area: Real::INFINITY,
        max_area: 0.0,
        min_edge: Real::INFINITY,
        max_edge: 0.0,
        mean_edge: 0.0,
    };
    let mut edge_sum = 0.0;
    let mut n_edges = 0usize;
    for (f, face) in topo.faces().iter().enumerate() {
        let [a, b, c] = face.map(|v| positions[v.idx()]);
        let t = triangle_angles(&a, &b, &c);
        let lo = t[0].min(t[1]).min(t[2]).to_degrees();
        let hi = t[0].max(t[1]).max(t[2]).to_degrees();
        if lo < q.min_angle_deg {
            q.min_angle_deg = lo;
            q.worst_face = FaceId(f as u32);
        }
        q.max_angle_deg = q.max_angle_deg.max(hi);
        let aspect = triangle_aspect(&a, &b, &c);
        if aspect > q.max_aspect {
            q.max_aspect = aspect;
            q.worst_aspect_face = FaceId(f as u32);
        }
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        q.min_area = q.min_area.min(area);
        q.max_area = q.max_area.max(area);
        for k in 0..3 {
            let (u, w) = (face[k], face[(k + 1) % 3]);
            // Count an interior edge once: from the face where it runs low → high id. A
            // boundary edge (no face traverses it the other way) is counted by its only face.
            if u < w || is_boundary_edge(topo, u, w) {
                let l = (positions[w.idx()] - positions[u.idx()]).norm();
                q.min_edge = q.min_edge.min(l);
                q.max_edge = q.max_edge.max(l);
                edge_sum += l;
                n_edges += 1;
            }
        }
    }
    q.mean_edge = if n_edges > 0 {
        edge_sum / n_edges as Real
    } else {
        0.0
    };
    q
}

/// True when the directed edge `u → w` (taken from a face) has no face on its other side: `w`
/// is the first entry of `u`'s one-ring and `u` is on the boundary.
fn is_boundary_edge(topo: &MeshTopology, u: VertexId, w: VertexId) -> bool {
    topo.is_boundary(u) && topo.one_ring(u).first() == Some(&w)
}

/// Vertex counts per valence (number of neighbours, [`MeshTopology::valence`]), split into
/// interior and boundary vertices.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ValenceHistogram {
    /// valence → number of interior vertices with that valence.
    pub interior: BTreeMap<usize, usize>,
    /// valence → number of boundary vertices with that valence (a boundary vertex with `m`
    /// faces has valence `m + 1`).
    pub boundary: BTreeMap<usize, usize>,
}

impl ValenceHistogram {
    /// Smallest and largest valence over all vertices, `None` for an empty histogram.
    #[must_use]
    pub fn range(&self) -> Option<(usize, usize)> {
        let keys = self.interior.keys().chain(self.boundary.keys());
        let lo = keys.clone().min()?;
        let hi = keys.max()?;
        Some((*lo, *hi))
    }

    /// Total count per valence, interior and boundary together.
    #[must_use]
    pub fn total(&self) -> BTreeMap<usize, usize> {
        let mut t = self.interior.clone();
        for (&k, &n) in &self.boundary {
            *t.entry(k).or_insert(0) += n;
        }
        t
    }
}

/// The valence histogram of `topo`, interior and boundary vertices counted separately.
#[must_use]
pub fn valence_histogram(topo: &MeshTopology) -> ValenceHistogram {
    let mut h = ValenceHistogram::default();
    for v in 0..topo.n_vertices() {
        let v = VertexId(v as u32);
        let map = if topo.is_boundary(v) {
            &mut h.boundary
        } else {
            &mut h.interior
        };
        *map.entry(topo.valence(v)).or_insert(0) += 1;
    }
    h
}
