//! Connectivity: construction with validation, ordered one-rings, boundary loops, components.
//!
//! Construction is sort based and runs in O(F log F) time and O(F) memory for F faces: the
//! half-edges are sorted by their undirected key, which pairs every interior half-edge with its
//! twin, finds boundary half-edges (no twin), non-manifold edges (groups of more than two) and
//! orientation conflicts (a pair traversing the edge the same way). The faces around every vertex
//! are then walked counter-clockwise through the twins, which yields the ordered one-ring, the
//! vertex fan and the fan count used to reject bow-tie vertices.
//!
//! Half-edge convention used below: corner `k` of face `f` has index `h = 3f + k`, and the same
//! index names the half-edge that leaves that corner, `faces[f][k] → faces[f][(k + 1) % 3]`.

use std::collections::{HashSet, VecDeque};

use super::MeshError;
use crate::ids::{FaceId, VertexId};
use crate::math::Point3;

/// Marker for "no twin half-edge" (a boundary half-edge).
const NO_TWIN: u32 = u32::MAX;

/// Relative area threshold of [`check_positions`]: a triangle with
/// `2A < DEGENERATE_RATIO · l_max²` is rejected.
const DEGENERATE_RATIO: f64 = 1e-12;

/// Validated, immutable connectivity of a consistently oriented 2-manifold triangle mesh
/// (with or without boundary, any number of components, any vertex valence).
///
/// Per-vertex one-rings and vertex fans are stored in compressed (CSR) arrays: the entries of
/// vertex `v` are `rings[ring_offsets[v]..ring_offsets[v + 1]]`, and likewise for fans.
#[derive(Debug, Clone)]
pub struct MeshTopology {
    n_vertices: usize,
    faces: Vec<[VertexId; 3]>,
    /// Number of undirected edges.
    n_edges: usize,
    /// CSR offsets into `rings`, length `n_vertices + 1`.
    ring_offsets: Vec<usize>,
    /// Concatenated ordered one-rings.
    rings: Vec<VertexId>,
    /// CSR offsets into `fans`, length `n_vertices + 1`.
    fan_offsets: Vec<usize>,
    /// Concatenated vertex fans, in one-ring order.
    fans: Vec<FaceId>,
    /// Per-vertex boundary flag.
    boundary: Vec<bool>,
    /// Boundary loops, surface on the left.
    boundary_loops: Vec<Vec<VertexId>>,
    /// Component index per vertex.
    components: Vec<u32>,
    /// Number of components.
    n_components: usize,
}

/// Sorted corners of a face: the key of its vertex set.
fn sorted3(mut t: [u32; 3]) -> [u32; 3] {
    t.sort_unstable();
    t
}

/// The half-edge that ends at corner `h` (it leaves the previous corner of the same face).
#[inline]
fn prev_halfedge(h: usize) -> usize {
    3 * (h / 3) + (h % 3 + 2) % 3
}

impl MeshTopology {
    /// Builds and validates the connectivity of `faces` over `n_vertices` vertices.
    ///
    /// Faces are 0-based index triples; counter-clockwise winding (seen from the side the
    /// normal points to) defines the orientation. Checks, each with its own [`MeshError`]
    /// variant naming the element: empty mesh, out-of-range index, repeated index within a
    /// face, duplicate face, non-manifold edge (> 2 faces), inconsistent orientation (a
    /// directed edge used twice), non-manifold (bow-tie) vertex, unreferenced vertex.
    ///
    /// The checks run in that order, class by class. Within a class the violation reported is
    /// the first in face order (for edge and duplicate checks: the one whose offending face has
    /// the lowest id) or in vertex order (vertex checks). A vertex on two boundary loops is a
    /// bow-tie too (its faces form two fans). Runs in O(F log F) time.
    ///
    /// # Errors
    /// The first violation found.
    ///
    /// # Example
    /// ```
    /// use cosserat::mesh::MeshTopology;
    /// use cosserat::VertexId;
    /// // Two triangles forming the unit square (0,0) (1,0) (1,1) (0,1).
    /// let topo = MeshTopology::from_faces(4, &[[0, 1, 2], [0, 2, 3]]).unwrap();
    /// assert_eq!(topo.n_edges(), 5);
    /// assert_eq!(topo.one_ring(VertexId(0)), &[VertexId(1), VertexId(2), VertexId(3)]);
    /// assert_eq!(topo.boundary_loops().len(), 1);
    /// assert!(MeshTopology::from_faces(4, &[[0, 1, 2], [0, 2, 2]]).is_err());
    /// ```
    pub fn from_faces(n_vertices: usize, faces: &[[u32; 3]]) -> Result<Self, MeshError> {
        if n_vertices == 0 || faces.is_empty() {
            return Err(MeshError::Empty {
                n_vertices,
                n_faces: faces.len(),
            });
        }
        check_face_indices(n_vertices, faces)?;
        check_duplicate_faces(faces)?;
        let (twin, n_edges) = pair_halfedges(faces)?;
        let corners = VertexCorners::new(n_vertices, faces);
        let fans = walk_fans(faces, &twin, &corners)?;
        drop(corners);
        let boundary_loops = boundary_loops(&fans.boundary, &fans.boundary_next);
        let mut topo = Self {
            n_vertices,
            faces: faces.iter().map(|t| t.map(VertexId)).collect(),
            n_edges,
            ring_offsets: fans.ring_offsets,
            rings: fans.rings,
            fan_offsets: fans.fan_offsets,
            fans: fans.fans,
            boundary: fans.boundary,
            boundary_loops,
            components: Vec::new(),
            n_components: 0,
        };
        let (components, n_components) = topo.label_components();
        topo.components = components;
        topo.n_components = n_components;
        Ok(topo)
    }

    /// Step 7 of [`Self::from_faces`]: the component index of every vertex, by breadth-first
    /// search over the one-rings from each not yet labelled vertex in id order, and the number
    /// of components.
    fn label_components(&self) -> (Vec<u32>, usize) {
        let mut components = vec![u32::MAX; self.n_vertices];
        let mut queue = VecDeque::new();
        let mut n_components = 0u32;
        for seed in 0..self.n_vertices {
            if components[seed] != u32::MAX {
                continue;
            }
            components[seed] = n_components;
            queue.push_back(seed);
            while let Some(u) = queue.pop_front() {
                for &w in self.one_ring(VertexId(u as u32)) {
                    if components[w.idx()] == u32::MAX {
                        components[w.idx()] = n_components;
                        queue.push_back(w.idx());
                    }
                }
            }
            n_components += 1;
        }
        (components, n_components as usize)
    }

    /// Number of vertices.
    #[must_use]
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of faces.
    #[must_use]
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// The faces, as given (0-based corners, counter-clockwise).
    #[must_use]
    pub fn faces(&self) -> &[[VertexId; 3]] {
        &self.faces
    }

    /// Number of undirected edges.
    #[must_use]
    pub fn n_edges(&self) -> usize {
        self.n_edges
    }

    /// The one-ring of `v`: its neighbours in counter-clockwise order about the normal.
    ///
    /// Consecutive entries `(ring[k], ring[k+1])` form a face with `v`, i.e. face
    /// `(v, ring[k], ring[k+1])` up to rotation; for an interior vertex this wraps around
    /// (`ring[len-1], ring[0]`). For a boundary vertex the ring starts at the neighbour across
    /// the boundary edge that leaves `v` and ends at the neighbour across the boundary edge that
    /// enters `v`, so it has `faces + 1` entries.
    ///
    /// For an interior vertex the ring starts in the lowest-numbered face around `v`, at the
    /// corner that follows `v` in that face.
    ///
    /// # Panics
    /// If `v` is not a vertex of the mesh (`v.idx() >= n_vertices`).
    #[must_use]
    pub fn one_ring(&self, v: VertexId) -> &[VertexId] {
        &self.rings[self.ring_offsets[v.idx()]..self.ring_offsets[v.idx() + 1]]
    }

    /// The faces around `v`, in the order of [`Self::one_ring`]: entry k is the face with
    /// corners `v, ring[k], ring[k+1]`.
    ///
    /// # Panics
    /// If `v` is not a vertex of the mesh.
    #[must_use]
    pub fn vertex_faces(&self, v: VertexId) -> &[FaceId] {
        &self.fans[self.fan_offsets[v.idx()]..self.fan_offsets[v.idx() + 1]]
    }

    /// Number of neighbours of `v`.
    #[must_use]
    pub fn valence(&self, v: VertexId) -> usize {
        self.one_ring(v).len()
    }

    /// True when `v` lies on a boundary loop.
    ///
    /// # Panics
    /// If `v` is not a vertex of the mesh.
    #[must_use]
    pub fn is_boundary(&self, v: VertexId) -> bool {
        self.boundary[v.idx()]
    }

    /// The boundary loops, each a closed cycle of vertices (first vertex not repeated) ordered so
    /// that the surface lies to the left when walking along the loop with the normal up.
    ///
    /// Each loop starts at its lowest vertex id; loops are listed in order of that vertex.
    /// Consecutive entries (and last → first) are the boundary edges, in the direction their
    /// face traverses them.
    #[must_use]
    pub fn boundary_loops(&self) -> &[Vec<VertexId>] {
        &self.boundary_loops
    }

    /// Component index of every vertex (0-based, numbered in order of the lowest vertex id).
    #[must_use]
    pub fn vertex_components(&self) -> &[u32] {
        &self.components
    }

    /// Number of connected components.
    #[must_use]
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    /// Euler characteristic χ = V − E + F (2 for a sphere, 0 for a torus, 1 for a disc).
    #[must_use]
    pub fn euler_characteristic(&self) -> i64 {
        self.n_vertices as i64 - self.n_edges() as i64 + self.n_faces() as i64
    }

    /// All vertices within `k` edges of `v`, excluding `v` itself, deterministic order: the
    /// one-ring in [`Self::one_ring`] order, then each further ring in order of discovery.
    ///
    /// "Order of discovery": ring `d + 1` lists, for each vertex of ring `d` in its order, the
    /// not yet listed vertices of that vertex's one-ring in one-ring order. `k = 0` gives an
    /// empty list.
    ///
    /// # Panics
    /// If `v` is not a vertex of the mesh.
    #[must_use]
    pub fn k_ring(&self, v: VertexId, k: usize) -> Vec<VertexId> {
        let mut out = Vec::new();
        if k == 0 {
            return out;
        }
        let mut seen: HashSet<VertexId> = HashSet::new();
        seen.insert(v);
        let mut frontier = vec![v];
        for _ in 0..k {
            let first_new = out.len();
            for &u in &frontier {
                for &w in self.one_ring(u) {
                    if seen.insert(w) {
                        out.push(w);
                    }
                }
            }
            if out.len() == first_new {
                break;
            }
            frontier = out[first_new..].to_vec();
        }
        out
    }

    /// Graph distance (in edges) of every vertex from the nearest boundary vertex; 0 on the
    /// boundary, `u32::MAX` for vertices of closed components.
    #[must_use]
    pub fn boundary_distance(&self) -> Vec<u32> {
        let mut dist = vec![u32::MAX; self.n_vertices];
        let mut queue = VecDeque::new();
        for (v, d) in dist.iter_mut().enumerate() {
            if self.boundary[v] {
                *d = 0;
                queue.push_back(v);
            }
        }
        while let Some(u) = queue.pop_front() {
            for &w in self.one_ring(VertexId(u as u32)) {
                if dist[w.idx()] == u32::MAX {
                    dist[w.idx()] = dist[u] + 1;
                    queue.push_back(w.idx());
                }
            }
        }
        dist
    }
}

/// The vertex half-edge `h` leaves (corner `h % 3` of face `h / 3`).
#[inline]
fn half_from(faces: &[[u32; 3]], h: usize) -> u32 {
    faces[h / 3][h % 3]
}

/// The vertex half-edge `h` enters (the corner after `h % 3` in face `h / 3`).
#[inline]
fn half_to(faces: &[[u32; 3]], h: usize) -> u32 {
    faces[h / 3][(h % 3 + 1) % 3]
}

/// Step 1 of [`MeshTopology::from_faces`], per face in face order: every index below
/// `n_vertices` ([`MeshError::IndexOutOfRange`]), three distinct corners
/// ([`MeshError::RepeatedIndex`]).
fn check_face_indices(n_vertices: usize, faces: &[[u32; 3]]) -> Result<(), MeshError> {
    for (f, face) in faces.iter().enumerate() {
        let face_id = FaceId(f as u32);
        if let Some(&bad) = face.iter().find(|&&i| i as usize >= n_vertices) {
            return Err(MeshError::IndexOutOfRange {
                face: face_id,
                index: i64::from(bad),
                n_vertices,
            });
        }
        if face[0] == face[1] || face[1] == face[2] || face[0] == face[2] {
            return Err(MeshError::RepeatedIndex {
                face: face_id,
                corners: face.map(VertexId),
            });
        }
    }
    Ok(())
}

/// Step 2 of [`MeshTopology::from_faces`]: no two faces with the same vertex set
/// ([`MeshError::DuplicateFace`] for the later copy with the lowest id). Sorts the sorted
/// triples; equal neighbours share a vertex set.
fn check_duplicate_faces(faces: &[[u32; 3]]) -> Result<(), MeshError> {
    let mut keys: Vec<([u32; 3], u32)> = faces
        .iter()
        .enumerate()
        .map(|(f, &t)| (sorted3(t), f as u32))
        .collect();
    keys.sort_unstable();
    // Report the later copy with the lowest id (the first duplicate met in face order).
    // Ids ascend within a group, so that copy is a group's second entry and its window
    // partner is the group's first face.
    let duplicate = keys
        .windows(2)
        .filter(|w| w[0].0 == w[1].0)
        .map(|w| (w[1].1, w[0].1))
        .min();
    match duplicate {
        Some((face, first)) => Err(MeshError::DuplicateFace {
            face: FaceId(face),
            first: FaceId(first),
            corners: faces[face as usize].map(VertexId),
        }),
        None => Ok(()),
    }
}

/// Step 3 of [`MeshTopology::from_faces`]: the half-edges grouped by undirected edge. Returns
/// the twin of every half-edge ([`NO_TWIN`] on the boundary) and the number of undirected
/// edges, or the non-manifold edge ([`MeshError::NonManifoldEdge`], > 2 faces) whose third face
/// has the lowest id, else the orientation conflict ([`MeshError::InconsistentOrientation`], a
/// directed edge used twice) whose second face has the lowest id.
fn pair_halfedges(faces: &[[u32; 3]]) -> Result<(Vec<u32>, usize), MeshError> {
    let n_half = 3 * faces.len();
    // (undirected key lo << 32 | hi, half-edge), sorted: each edge's half-edges are adjacent.
    let mut by_edge: Vec<(u64, u32)> = (0..n_half)
        .map(|h| {
            let (a, b) = (half_from(faces, h), half_to(faces, h));
            let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
            (key, h as u32)
        })
        .collect();
    by_edge.sort_unstable();

    let mut twin = vec![NO_TWIN; n_half];
    let mut n_edges = 0usize;
    // (lowest offending face id, edge group start, group end) per class.
    let mut non_manifold: Option<(u32, usize, usize)> = None;
    let mut misoriented: Option<(u32, usize)> = None;
    let mut start = 0;
    while start < n_half {
        let key = by_edge[start].0;
        let mut end = start + 1;
        while end < n_half && by_edge[end].0 == key {
            end += 1;
        }
        n_edges += 1;
        let group = &by_edge[start..end];
        match group.len() {
            1 => {}
            2 => {
                let (h0, h1) = (group[0].1 as usize, group[1].1 as usize);
                if half_from(faces, h0) == half_from(faces, h1) {
                    let second = (h1 / 3) as u32;
                    if misoriented.is_none_or(|(s, _)| second < s) {
                        misoriented = Some((second, start));
                    }
                } else {
                    twin[h0] = h1 as u32;
                    twin[h1] = h0 as u32;
                }
            }
            _ => {
                // The face that made the edge non-manifold: the third in face order.
                let third = group[2].1 / 3;
                if non_manifold.is_none_or(|(t, _, _)| third < t) {
                    non_manifold = Some((third, start, end));
                }
            }
        }
        start = end;
    }
    if let Some((_, s, e)) = non_manifold {
        let h = by_edge[s].1 as usize;
        let (a, b) = (half_from(faces, h), half_to(faces, h));
        return Err(MeshError::NonManifoldEdge {
            edge: [VertexId(a.min(b)), VertexId(a.max(b))],
            faces: by_edge[s..e].iter().map(|&(_, h)| FaceId(h / 3)).collect(),
        });
    }
    if let Some((_, s)) = misoriented {
        let (h0, h1) = (by_edge[s].1 as usize, by_edge[s + 1].1 as usize);
        return Err(MeshError::InconsistentOrientation {
            edge: [VertexId(half_from(faces, h0)), VertexId(half_to(faces, h0))],
            first: FaceId((h0 / 3) as u32),
            second: FaceId((h1 / 3) as u32),
        });
    }
    Ok((twin, n_edges))
}

/// Step 4 of [`MeshTopology::from_faces`]: the corners (half-edge ids `3f + k`) of every
/// vertex, in face order, as CSR: vertex `v`'s are `corners[offsets[v]..offsets[v + 1]]`.
struct VertexCorners {
    offsets: Vec<usize>,
    corners: Vec<u32>,
}

impl VertexCorners {
    fn new(n_vertices: usize, faces: &[[u32; 3]]) -> Self {
        let n_half = 3 * faces.len();
        let mut offsets = vec![0usize; n_vertices + 1];
        for face in faces {
            for &v in face {
                offsets[v as usize + 1] += 1;
            }
        }
        for v in 0..n_vertices {
            offsets[v + 1] += offsets[v];
        }
        let mut corners = vec![0u32; n_half];
        let mut fill = offsets.clone();
        for h in 0..n_half {
            let v = half_from(faces, h) as usize;
            corners[fill[v]] = h as u32;
            fill[v] += 1;
        }
        Self { offsets, corners }
    }

    fn n_vertices(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The corners of vertex `v`, in face order.
    fn of(&self, v: usize) -> &[u32] {
        &self.corners[self.offsets[v]..self.offsets[v + 1]]
    }
}

/// The result of step 5 of [`MeshTopology::from_faces`]: the CSR one-rings and fans (layout of
/// [`MeshTopology`]), the boundary flags and, for each boundary vertex, the next vertex along
/// its boundary loop (the end of the boundary half-edge leaving it; `u32::MAX` elsewhere).
struct Fans {
    ring_offsets: Vec<usize>,
    rings: Vec<VertexId>,
    fan_offsets: Vec<usize>,
    fans: Vec<FaceId>,
    boundary: Vec<bool>,
    boundary_next: Vec<u32>,
}

impl Fans {
    fn with_capacity(n_vertices: usize, n_half: usize) -> Self {
        let mut ring_offsets = Vec::with_capacity(n_vertices + 1);
        let mut fan_offsets = Vec::with_capacity(n_vertices + 1);
        ring_offsets.push(0);
        fan_offsets.push(0);
        Self {
            ring_offsets,
            rings: Vec::with_capacity(n_half + n_vertices / 8),
            fan_offsets,
            fans: Vec::with_capacity(n_half),
            boundary: vec![false; n_vertices],
            boundary_next: vec![u32::MAX; n_vertices],
        }
    }

    /// Ends the current vertex's ring and fan (CSR offsets).
    fn close_vertex(&mut self) {
        self.ring_offsets.push(self.rings.len());
        self.fan_offsets.push(self.fans.len());
    }

    /// Walks the fan from corner `start` counter-clockwise, appending its faces and ring
    /// vertices and marking its corners `visited`: corner (f, k) is followed by the corner at
    /// the same vertex across the edge entering it, twin(prev(h)). An open fan's ring is closed
    /// by the neighbour across the boundary edge entering the vertex. Returns the number of
    /// corners walked.
    fn walk(
        &mut self,
        faces: &[[u32; 3]],
        twin: &[u32],
        visited: &mut [bool],
        start: usize,
    ) -> usize {
        let fan_begin = self.fans.len();
        let mut h = start;
        loop {
            visited[h] = true;
            self.fans.push(FaceId((h / 3) as u32));
            self.rings.push(VertexId(half_to(faces, h)));
            let across = twin[prev_halfedge(h)];
            if across == NO_TWIN || across as usize == start {
                if across == NO_TWIN {
                    // Close a boundary ring at the neighbour across the entering edge.
                    self.rings
                        .push(VertexId(half_from(faces, prev_halfedge(h))));
                }
                break;
            }
            h = across as usize;
        }
        self.fans.len() - fan_begin
    }
}

/// Step 5 of [`MeshTopology::from_faces`]: walks the faces around every vertex in id order
/// ([`Fans::walk`]), from its boundary corner if it has one. Fails with
/// [`MeshError::NonManifoldVertex`] at the first vertex whose corners form more than one fan,
/// else with [`MeshError::UnreferencedVertex`] for the lowest vertex without faces.
fn walk_fans(faces: &[[u32; 3]], twin: &[u32], corners: &VertexCorners) -> Result<Fans, MeshError> {
    let n_vertices = corners.n_vertices();
    let n_half = 3 * faces.len();
    let mut visited = vec![false; n_half];
    let mut out = Fans::with_capacity(n_vertices, n_half);
    let mut unreferenced: Option<u32> = None;
    for v in 0..n_vertices {
        let mine = corners.of(v);
        if mine.is_empty() {
            unreferenced.get_or_insert(v as u32);
            out.close_vertex();
            continue;
        }
        // Fan starts: corners whose leaving half-edge is a boundary half-edge.
        let mut starts = mine.iter().filter(|&&h| twin[h as usize] == NO_TWIN);
        let first_start = starts.next().copied();
        let n_open = usize::from(first_start.is_some()) + starts.count();
        let start = first_start.unwrap_or(mine[0]) as usize;

        let ring_begin = out.rings.len();
        let walked = out.walk(faces, twin, &mut visited, start);
        if walked != mine.len() || n_open > 1 {
            return Err(MeshError::NonManifoldVertex {
                vertex: VertexId(v as u32),
                fans: count_fans(mine, start, n_open, twin, &mut visited),
            });
        }
        if n_open == 1 {
            out.boundary[v] = true;
            out.boundary_next[v] = half_to(faces, start);
        }
        debug_assert_eq!(out.rings.len() - ring_begin, walked + n_open);
        out.close_vertex();
    }
    match unreferenced {
        Some(v) => Err(MeshError::UnreferencedVertex {
            vertex: VertexId(v),
        }),
        None => Ok(out),
    }
}

/// The number of fans formed by a bow-tie vertex's corners `mine`, after the fan from `start`
/// was walked: the `n_open` open ones start at boundary corners (walked here to mark their
/// corners `visited`), the remaining unvisited corners form closed fans.
fn count_fans(
    mine: &[u32],
    start: usize,
    n_open: usize,
    twin: &[u32],
    visited: &mut [bool],
) -> usize {
    let mut n_fans = n_open;
    for &c in mine {
        if twin[c as usize] == NO_TWIN && c as usize != start {
            let mut h = c as usize;
            loop {
                visited[h] = true;
                let across = twin[prev_halfedge(h)];
                if across == NO_TWIN {
                    break;
                }
                h = across as usize;
            }
        }
    }
    for &c in mine {
        if !visited[c as usize] {
            n_fans += 1;
            let first = c as usize;
            let mut h = first;
            loop {
                visited[h] = true;
                let across = twin[prev_halfedge(h)] as usize;
                if across == first {
                    break;
                }
                h = across;
            }
        }
    }
    n_fans
}

/// Step 6 of [`MeshTopology::from_faces`]: the boundary loops, each started at its lowest
/// vertex and followed through `boundary_next`, loops in order of that vertex.
fn boundary_loops(boundary: &[bool], boundary_next: &[u32]) -> Vec<Vec<VertexId>> {
    let mut on_loop = vec![false; boundary.len()];
    let mut loops = Vec::new();
    for v in 0..boundary.len() {
        if boundary[v] && !on_loop[v] {
            let mut cycle = Vec::new();
            let mut w = v;
            while !on_loop[w] {
                on_loop[w] = true;
                cycle.push(VertexId(w as u32));
                w = boundary_next[w] as usize;
            }
            debug_assert_eq!(w, v, "boundary walk must close at its start");
            loops.push(cycle);
        }
    }
    loops
}

/// The body of [`super::check_positions`] (documented there).
pub(super) fn check_positions(
    topology: &MeshTopology,
    positions: &[Point3],
) -> Result<(), MeshError> {
    if positions.len() != topology.n_vertices() {
        return Err(MeshError::PositionCount {
            positions: positions.len(),
            vertices: topology.n_vertices(),
        });
    }
    for (v, p) in positions.iter().enumerate() {
        if let Some(axis) = (0..3).find(|&a| !p[a].is_finite()) {
            return Err(MeshError::NonFiniteCoordinate {
                vertex: VertexId(v as u32),
                axis,
                value: p[axis],
            });
        }
    }
    for (f, face) in topology.faces().iter().enumerate() {
        let [a, b, c] = face.map(|v| positions[v.idx()]);
        let (e0, e1, e2) = (b - a, c - b, a - c);
        let l2max = e0
            .norm_squared()
            .max(e1.norm_squared())
            .max(e2.norm_squared());
        let twice_area = e0.cross(&(c - a)).norm();
        // Written so that a NaN area (overflowed coordinates) also counts as degenerate;
        // `l2max > 0` rejects three coincident corners, where both sides are 0.
        let well_shaped = twice_area >= DEGENERATE_RATIO * l2max && l2max > 0.0;
        if !well_shaped {
            let longest_edge = l2max.sqrt();
            let ratio = if l2max > 0.0 { twice_area / l2max } else { 0.0 };
            return Err(MeshError::DegenerateTriangle {
                face: FaceId(f as u32),
                area: 0.5 * twice_area,
                longest_edge,
                ratio,
            });
        }
    }
    Ok(())
}
