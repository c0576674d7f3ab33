//! Mesh generators: the paper's grid, an irregular square, a disc, an icosphere, a cylinder and a
//! torus. All produce counter-clockwise faces (normal `+z` for the flat ones, outward for the
//! closed ones).
//!
//! Every generator returns a mesh that passes [`super::Mesh::try_new`]. Parameters below their
//! documented minimum are raised to it (e.g. `paper_grid(0, ..)` builds the 1×1 grid), so the
//! generators never fail and never panic.

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::math::{Point3, Real, Vec2};
use crate::rng::SplitMix64;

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

impl GeneratedMesh {
    /// A flat mesh from 2-D points (z = 0, material coordinates = (x, y)).
    fn flat(points: Vec<[Real; 2]>, faces: Vec<[u32; 3]>) -> Self {
        Self {
            positions: points
                .iter()
                .map(|p| Point3::new(p[0], p[1], 0.0))
                .collect(),
            material: Some(points.iter().map(|p| Vec2::new(p[0], p[1])).collect()),
            faces,
        }
    }
}

/// The paper's n×n-segment grid over the rectangle `[lo, hi]` with alternating diagonals
/// ("union jack": interior valence 4 and 8).
///
/// Vertex `(i, j)`, `0 ≤ i, j ≤ n`, has index `j·(n+1) + i` and position
/// `(lo.x + (hi.x−lo.x)·i/n, lo.y + (hi.y−lo.y)·j/n, 0)`; its material coordinates equal its
/// (x, y). Cell `(i, j)` is split along the diagonal `(i,j)–(i+1,j+1)` when `i + j` is even and
/// along `(i+1,j)–(i,j+1)` otherwise. `n ≥ 1`.
///
/// Faces are listed cell by cell (row `j` outer, column `i` inner), two per cell: faces `2c` and
/// `2c + 1` for cell `c = j·n + i`. Interior vertices with `i + j` even have valence 8, the others
/// 4. `lo` should be below and left of `hi` for the `+z` normal (otherwise the triangles are
/// clockwise, or degenerate when a side has zero length).
///
/// ```
/// use cosserat::mesh::build::paper_grid;
/// use cosserat::Vec2;
/// let g = paper_grid(2, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
/// assert_eq!((g.positions.len(), g.faces.len()), (9, 8));
/// assert_eq!(g.faces[0], [0, 1, 4]);
/// ```
#[must_use]
pub fn paper_grid(n: usize, lo: Vec2, hi: Vec2) -> GeneratedMesh {
    paper_grid_rect(n, n, lo, hi)
}

/// The paper's alternating-diagonal grid over the rectangle `[lo, hi]` with `nx` segments along
/// x and `ny` along y. Vertex `(i, j)` has index `j·(nx+1) + i`; cell `(i, j)` is split as in
/// [`paper_grid`] (which is the case `nx = ny`). `nx, ny ≥ 1`.
#[must_use]
pub fn paper_grid_rect(nx: usize, ny: usize, lo: Vec2, hi: Vec2) -> GeneratedMesh {
    let (nx, ny) = (nx.max(1), ny.max(1));
    let mut points = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            points.push(grid_point(lo, hi, [nx, ny], i, j));
        }
    }
    let faces = grid_faces(nx, ny, rect_grid_id(nx), |i, j| (i + j) % 2 == 0);
    GeneratedMesh::flat(points, faces)
}

/// Point `(i, j)` of the grid with `n = [nx, ny]` segments over `[lo, hi]`:
/// `(lo.x + (hi.x − lo.x)·i/nx, lo.y + (hi.y − lo.y)·j/ny)`.
fn grid_point(lo: Vec2, hi: Vec2, n: [usize; 2], i: usize, j: usize) -> [Real; 2] {
    [
        lo.x + (hi.x - lo.x) * i as Real / n[0] as Real,
        lo.y + (hi.y - lo.y) * j as Real / n[1] as Real,
    ]
}

/// The vertex ids `(i, j) ↦ j·(nx + 1) + i` of a rectangular grid with `nx` segments along x.
fn rect_grid_id(nx: usize) -> impl Fn(usize, usize) -> u32 {
    move |i, j| (j * (nx + 1) + i) as u32
}

/// The two counter-clockwise triangles of the counter-clockwise quad `[a, b, c, d]`, split
/// along `a–c` (`[a, b, c]`, `[a, c, d]`) when `main_diagonal`, else along `b–d`
/// (`[a, b, d]`, `[b, c, d]`).
fn split_quad([a, b, c, d]: [u32; 4], main_diagonal: bool) -> [[u32; 3]; 2] {
    if main_diagonal {
        [[a, b, c], [a, c, d]]
    } else {
        [[a, b, d], [b, c, d]]
    }
}

/// The faces of a grid of `cols × rows` quads, row `j` outer and column `i` inner, two per quad:
/// quad `(i, j)` has the corners `id(i, j), id(i+1, j), id(i+1, j+1), id(i, j+1)` (counter-
/// clockwise when `i` runs along the first and `j` along the second tangent of the surface) and
/// is split by [`split_quad`], along its `(i, j)–(i+1, j+1)` diagonal when
/// `main_diagonal(i, j)`. `id` may wrap indices around for periodic grids (cylinder, torus);
/// `main_diagonal` is called once per quad, in face order.
fn grid_faces(
    cols: usize,
    rows: usize,
    id: impl Fn(usize, usize) -> u32,
    mut main_diagonal: impl FnMut(usize, usize) -> bool,
) -> Vec<[u32; 3]> {
    let mut faces = Vec::with_capacity(2 * cols * rows);
    for j in 0..rows {
        for i in 0..cols {
            let quad = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            faces.extend(split_quad(quad, main_diagonal(i, j)));
        }
    }
    faces
}

// ---------------------------------------------------------------------------------------------
// Irregular square
// ---------------------------------------------------------------------------------------------

/// No neighbouring face (boundary edge).
const NONE: u32 = u32::MAX;

/// Twice the signed area of `(p, q, r)`: > 0 when counter-clockwise.
fn orient(p: [Real; 2], q: [Real; 2], r: [Real; 2]) -> Real {
    (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
}

/// Smallest corner angle (radians) of the 2-D triangle `(p, q, r)`; negative when it is
/// clockwise or degenerate, so that "larger is better" holds for all inputs.
fn min_angle_2d(p: [Real; 2], q: [Real; 2], r: [Real; 2]) -> Real {
    if orient(p, q, r) <= 0.0 {
        return -1.0;
    }
    let pts = [p, q, r];
    (0..3)
        .map(|k| {
            let o = pts[k];
            let (u, w) = (pts[(k + 1) % 3], pts[(k + 2) % 3]);
            let (ux, uy, wx, wy) = (u[0] - o[0], u[1] - o[1], w[0] - o[0], w[1] - o[1]);
            (ux * wy - uy * wx).atan2(ux * wx + uy * wy)
        })
        .fold(Real::INFINITY, Real::min)
}

/// A planar triangulation under edit: counter-clockwise faces with face adjacency, for edge
/// flips and vertex moves. Edge `k` of face `f` runs `faces[f][k] → faces[f][(k + 1) % 3]` and
/// `adj[f][k]` is the face on its other side ([`NONE`] on the boundary).
#[derive(Clone)]
struct FlipMesh {
    pos: Vec<[Real; 2]>,
    faces: Vec<[u32; 3]>,
    adj: Vec<[u32; 3]>,
    /// One face containing each vertex.
    vface: Vec<u32>,
    valence: Vec<u32>,
    /// Boundary vertices never move and keep their boundary edges.
    fixed: Vec<bool>,
}

impl FlipMesh {
    fn new(pos: Vec<[Real; 2]>, faces: Vec<[u32; 3]>, fixed: Vec<bool>) -> Self {
        let n = pos.len();
        let mut edge_face: HashMap<(u32, u32), (u32, usize)> = HashMap::new();
        for (f, t) in faces.iter().enumerate() {
            for k in 0..3 {
                edge_face.insert((t[k], t[(k + 1) % 3]), (f as u32, k));
            }
        }
        let mut adj = vec![[NONE; 3]; faces.len()];
        let mut vface = vec![NONE; n];
        let mut valence = vec![0u32; n];
        for (f, t) in faces.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                vface[a as usize] = f as u32;
                match edge_face.get(&(b, a)) {
                    Some(&(g, _)) => {
                        adj[f][k] = g;
                        if a < b {
                            valence[a as usize] += 1;
                            valence[b as usize] += 1;
                        }
                    }
                    None => {
                        valence[a as usize] += 1;
                        valence[b as usize] += 1;
                    }
                }
            }
        }
        Self {
            pos,
            faces,
            adj,
            vface,
            valence,
            fixed,
        }
    }

    /// Corner index of vertex `v` in face `f`.
    fn corner(&self, f: u32, v: u32) -> usize {
        let t = self.faces[f as usize];
        (0..3).find(|&k| t[k] == v).expect("vertex belongs to face")
    }

    /// The faces around an interior vertex in counter-clockwise order, as `(face, corner)`.
    fn fan(&self, v: u32) -> Vec<(u32, usize)> {
        let start = self.vface[v as usize];
        let mut out = Vec::new();
        let mut f = start;
        loop {
            let k = self.corner(f, v);
            out.push((f, k));
            // Counter-clockwise: across the edge entering v (edge (k + 2) % 3).
            f = self.adj[f as usize][(k + 2) % 3];
            if f == start || f == NONE || out.len() > 64 {
                return out;
            }
        }
    }

    /// The neighbours of an interior vertex, counter-clockwise.
    fn ring(&self, v: u32) -> Vec<u32> {
        self.fan(v)
            .iter()
            .map(|&(f, k)| self.faces[f as usize][(k + 1) % 3])
            .collect()
    }

    /// The two faces that replace edge `k` of face `f` if it is flipped, `(c, a, d)` and
    /// `(d, b, c)` for `f = (a, b, c)` and its neighbour `(b, a, d)`; `None` on the boundary.
    fn flip_result(&self, f: u32, k: usize) -> Option<([u32; 3], [u32; 3])> {
        let g = self.adj[f as usize][k];
        if g == NONE {
            return None;
        }
        let t = self.faces[f as usize];
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let m = self.corner(g, b);
        let d = self.faces[g as usize][(m + 2) % 3];
        Some(([c, a, d], [d, b, c]))
    }

    /// Smallest angle of the two faces a flip of edge `(f, k)` would create (negative if one is
    /// inverted, i.e. the quad is not convex).
    fn flip_quality(&self, f: u32, k: usize) -> Option<Real> {
        let (p, q) = self.flip_result(f, k)?;
        let ang = |t: [u32; 3]| {
            min_angle_2d(
                self.pos[t[0] as usize],
                self.pos[t[1] as usize],
                self.pos[t[2] as usize],
            )
        };
        Some(ang(p).min(ang(q)))
    }

    /// Flips edge `k` of face `f` (which must be interior and have a convex quad).
    fn flip(&mut self, f: u32, k: usize) {
        let g = self.adj[f as usize][k];
        let t = self.faces[f as usize];
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let m = self.corner(g, b);
        let u = self.faces[g as usize];
        let d = u[(m + 2) % 3];
        let f_bc = self.adj[f as usize][(k + 1) % 3];
        let f_ca = self.adj[f as usize][(k + 2) % 3];
        let g_ad = self.adj[g as usize][(m + 1) % 3];
        let g_db = self.adj[g as usize][(m + 2) % 3];
        self.faces[f as usize] = [c, a, d];
        self.adj[f as usize] = [f_ca, g_ad, g];
        self.faces[g as usize] = [d, b, c];
        self.adj[g as usize] = [g_db, f_bc, f];
        // The outer neighbours that changed sides: g_ad now borders f, f_bc borders g.
        self.repoint(g_ad, g, f);
        self.repoint(f_bc, f, g);
        self.valence[a as usize] -= 1;
        self.valence[b as usize] -= 1;
        self.valence[c as usize] += 1;
        self.valence[d as usize] += 1;
        self.vface[a as usize] = f;
        self.vface[c as usize] = f;
        self.vface[d as usize] = f;
        self.vface[b as usize] = g;
    }

    fn repoint(&mut self, face: u32, from: u32, to: u32) {
        if face != NONE {
            for e in &mut self.adj[face as usize] {
                if *e == from {
                    *e = to;
                }
            }
        }
    }

    /// True when `d` is a neighbour of interior vertex `v`.
    fn adjacent(&self, v: u32, d: u32) -> bool {
        self.fan(v)
            .iter()
            .any(|&(f, _)| self.faces[f as usize].contains(&d))
    }

    /// Lawson's algorithm: flip every interior edge whose opposite angles sum to more than π
    /// until none is left. The result is the Delaunay triangulation of the points (for points
    /// in general position), which maximizes the minimum angle over all triangulations.
    fn make_delaunay(&mut self) {
        let eps = 1e-12;
        loop {
            let mut flipped = false;
            for f in 0..self.faces.len() as u32 {
                for k in 0..3 {
                    let g = self.adj[f as usize][k];
                    if g == NONE || g < f {
                        continue;
                    }
                    let t = self.faces[f as usize];
                    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                    let d = self.faces[g as usize][(self.corner(g, b) + 2) % 3];
                    let at = |x: u32, y: u32, z: u32| {
                        let (o, p, q) = (
                            self.pos[x as usize],
                            self.pos[y as usize],
                            self.pos[z as usize],
                        );
                        let (ux, uy, wx, wy) = (p[0] - o[0], p[1] - o[1], q[0] - o[0], q[1] - o[1]);
                        (ux * wy - uy * wx).atan2(ux * wx + uy * wy)
                    };
                    // Angles at c (in f) and at d (in g) facing the edge (a, b).
                    if at(c, a, b) + at(d, b, a) > PI + eps {
                        self.flip(f, k);
                        flipped = true;
                        break;
                    }
                }
            }
            if !flipped {
                return;
            }
        }
    }

    /// Smallest angle over the faces `fan` of a vertex moved to `p` (negative if inverted).
    fn fan_quality_at(&self, fan: &[(u32, usize)], p: [Real; 2]) -> Real {
        fan.iter()
            .map(|&(f, k)| {
                let t = self.faces[f as usize];
                let q = self.pos[t[(k + 1) % 3] as usize];
                let r = self.pos[t[(k + 2) % 3] as usize];
                min_angle_2d(p, q, r)
            })
            .fold(Real::INFINITY, Real::min)
    }

    /// Three sweeps over the faces: the corners of every face with an angle below `min_angle`
    /// (radians) are moved by [`Self::optimize_vertex`] with initial step `step`. Each move can
    /// only raise the smallest angle of the vertex's faces.
    fn repair_small_angles(&mut self, min_angle: Real, step: Real) {
        for _ in 0..3 {
            for f in 0..self.faces.len() {
                let t = self.faces[f];
                let p = t.map(|u| self.pos[u as usize]);
                if min_angle_2d(p[0], p[1], p[2]) < min_angle {
                    for u in t {
                        self.optimize_vertex(u, step);
                    }
                }
            }
        }
    }

    /// Moves interior vertex `v` to locally maximize the smallest angle of its faces, by a
    /// compass (pattern) search with step starting at `step0` and halving down to `step0/64`.
    fn optimize_vertex(&mut self, v: u32, step0: Real) {
        if self.fixed[v as usize] {
            return;
        }
        let fan = self.fan(v);
        let mut p = self.pos[v as usize];
        let mut best = self.fan_quality_at(&fan, p);
        let mut step = step0;
        let dirs = [
            (1.0, 0.0),
            (0.0, 1.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (0.707, 0.707),
            (-0.707, 0.707),
            (-0.707, -0.707),
            (0.707, -0.707),
        ];
        while step > step0 / 64.0 {
            let mut improved = false;
            for (dx, dy) in dirs {
                let cand = [p[0] + step * dx, p[1] + step * dy];
                let qc = self.fan_quality_at(&fan, cand);
                if qc > best + 1e-12 {
                    best = qc;
                    p = cand;
                    improved = true;
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        self.pos[v as usize] = p;
    }

    /// Smallest angle over all faces (radians).
    fn min_angle(&self) -> Real {
        self.faces
            .iter()
            .map(|t| {
                min_angle_2d(
                    self.pos[t[0] as usize],
                    self.pos[t[1] as usize],
                    self.pos[t[2] as usize],
                )
            })
            .fold(Real::INFINITY, Real::min)
    }

    /// Smallest angle over the faces touching `v` or its neighbours.
    fn local_min_angle(&self, v: u32) -> Real {
        let mut verts = self.ring(v);
        verts.push(v);
        let mut q = Real::INFINITY;
        for &u in &verts {
            let fan: Vec<(u32, usize)> = if self.fixed[u as usize] {
                // Boundary vertex: collect its faces by scanning its ring's faces is not
                // possible with `fan`; use all faces containing it (rare, only near edges).
                (0..self.faces.len() as u32)
                    .filter_map(|f| {
                        let t = self.faces[f as usize];
                        (0..3).find(|&k| t[k] == u).map(|k| (f, k))
                    })
                    .collect()
            } else {
                self.fan(u)
            };
            q = q.min(self.fan_quality_at(&fan, self.pos[u as usize]));
        }
        q
    }
}

/// Tuning of [`irregular_square`]'s valence editing.
mod irregular {
    /// Smallest angle a flip may create before vertex moves repair it (degrees).
    pub const FLIP_MIN_ANGLE_DEG: f64 = 2.0;
    /// An edited site is kept only if every face near it ends with at least this angle (degrees).
    pub const SITE_MIN_ANGLE_DEG: f64 = 20.0;
    /// Valence a lowered site ends with.
    pub const MIN_VALENCE: u32 = 3;
    /// Valence a raised site ends with.
    pub const MAX_VALENCE: u32 = 9;
    /// One edited site per this many interior vertices (at least two sites).
    pub const VERTICES_PER_SITE: usize = 12;
}

/// An irregular triangulation of the rectangle `[lo, hi]` with about `n` segments per side and
/// vertex valences from 3 to 9, deterministic from `seed`. Material coordinates equal (x, y).
///
/// Construction (all steps driven by a SplitMix64 generator seeded with `seed`):
/// 1. Points: `4n` boundary vertices evenly spaced along the rectangle's sides (corners
///    included, spacing `h = (hi − lo)/n` per side), and the `(n−1)²` interior grid points each
///    jittered uniformly by up to ±0.25 h per axis. Vertex `(i, j)` of the grid has index
///    `j·(n+1) + i`, as in [`paper_grid`] (only its position differs).
/// 2. Connectivity: each grid cell split along a random diagonal, then Lawson edge flips to
///    the Delaunay triangulation (interior valences about 4–8).
/// 3. Each corner gets two triangles (valence 3) when the Delaunay step left it with one.
/// 4. Valence editing: at randomly chosen interior sites (at least two grid steps from the
///    boundary and three from each other), edge flips raise the site's valence to 9 or lower
///    it to 3, the two kinds kept balanced, one site per 12 interior vertices; no other vertex
///    leaves 3..=9 (the flipped-edge ends keep at least 4 neighbours, the new-edge ends at
///    most 8). After each flip the site, and at the end its neighbours, are moved (compass
///    search) to maximize their smallest angle. A site whose nearby faces end with an angle
///    below 20° is undone.
/// 5. The interior corners of any face still below 20° are moved (same compass search) to
///    raise the smallest angle around them; everywhere else the jitter of step 1 is kept
///    (about three quarters of the interior vertices; moved ones end within about one spacing
///    of their grid point).
///
/// For `n ≥ 10` the result has interior vertices of valence 3 and of valence 9, all valences
/// (interior and boundary) within 3..=9, and a minimum angle of 20° or a little more (measured:
/// 20.05° worst over 1500 meshes, n = 10…30); smaller `n` has fewer or no edited sites. All
/// triangles are counter-clockwise (normal `+z`) when `lo < hi` componentwise (`lo == hi` on an
/// axis gives a degenerate mesh that [`super::check_positions`] rejects). `n` is raised to at
/// least 2. Cost: about O(n²) with a large constant (n = 80 in a fraction of a second).
#[must_use]
pub fn irregular_square(n: usize, lo: Vec2, hi: Vec2, seed: u64) -> GeneratedMesh {
    irregular_rect(n, n, lo, hi, seed)
}

/// [`irregular_square`] with `nx` segments along x and `ny` along y (both raised to at least
/// 2): the same construction on the `(nx+1) × (ny+1)` grid numbering (vertex `(i, j)` =
/// `j·(nx+1) + i`), one edited site per 12 interior vertices. `irregular_rect(n, n, ..)` is
/// [`irregular_square`]`(n, ..)` exactly. For a rectangle with `nx : ny` close to its side
/// ratio the cells stay near square.
#[must_use]
pub fn irregular_rect(nx: usize, ny: usize, lo: Vec2, hi: Vec2, seed: u64) -> GeneratedMesh {
    use irregular::SITE_MIN_ANGLE_DEG;
    let (nx, ny) = (nx.max(2), ny.max(2));
    let stride = nx + 1;
    let mut rng = SplitMix64(seed);
    let h = [(hi.x - lo.x) / nx as Real, (hi.y - lo.y) / ny as Real];
    let hmin = h[0].abs().min(h[1].abs());

    // 1. Points: boundary on the grid, interior jittered.
    let mut points = Vec::with_capacity(stride * (ny + 1));
    let mut fixed = Vec::with_capacity(stride * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            let mut p = grid_point(lo, hi, [nx, ny], i, j);
            let on_boundary = i == 0 || j == 0 || i == nx || j == ny;
            if !on_boundary {
                p[0] += 0.25 * h[0] * rng.symmetric();
                p[1] += 0.25 * h[1] * rng.symmetric();
            }
            points.push(p);
            fixed.push(on_boundary);
        }
    }

    // 2. Random diagonals, then Delaunay. A jittered cell (corners moved < h/4 per axis)
    //    stays strictly convex, so either diagonal gives two counter-clockwise triangles.
    let faces = grid_faces(nx, ny, rect_grid_id(nx), |_, _| rng.unit() < 0.5);
    let mut mesh = FlipMesh::new(points, faces, fixed);
    mesh.make_delaunay();

    // 3. A corner with a single triangle (valence 2) gets its opposite edge flipped.
    for &(i, j) in &[(0, 0), (nx, 0), (nx, ny), (0, ny)] {
        let c = (j * stride + i) as u32;
        if mesh.valence[c as usize] == 2 {
            let f = mesh.vface[c as usize];
            let k = (mesh.corner(f, c) + 1) % 3;
            if mesh.flip_quality(f, k).is_some_and(|q| q > 0.0) {
                mesh.flip(f, k);
            }
        }
    }

    // 4. Valence editing at random sites.
    let step = 0.25 * hmin;
    edit_valences(&mut mesh, nx, ny, &mut rng, step);

    // 5. Repair: the vertices of any face left with an angle below 20° (from the jittered
    //    Delaunay step or from neighbouring edits) are moved to raise the smallest angle of
    //    their faces. Each move can only raise that minimum, so the global minimum never drops.
    mesh.repair_small_angles(SITE_MIN_ANGLE_DEG.to_radians(), step);
    debug_assert!(
        mesh.min_angle() > 0.0,
        "all triangles stay counter-clockwise"
    );

    GeneratedMesh::flat(mesh.pos, mesh.faces)
}

/// Step 4 of [`irregular_rect`] on its `(nx+1) × (ny+1)` grid numbering (vertex `(i, j)` =
/// `j·(nx+1) + i`): the candidate sites `2 ≤ i ≤ nx − 2`, `2 ≤ j ≤ ny − 2` in random order
/// (Fisher–Yates shuffle driven by `rng`), each edited by [`try_edit_site`] until
/// `max(2, (nx−1)(ny−1)/12)` sites are made. The kind
/// that is behind is tried (raise first when level), and a made site blocks the sites within
/// two grid steps. `step` is the initial compass-search step (length units).
fn edit_valences(mesh: &mut FlipMesh, nx: usize, ny: usize, rng: &mut SplitMix64, step: Real) {
    use irregular::VERTICES_PER_SITE;
    let stride = nx + 1;
    let mut order: Vec<(usize, usize)> = (2..ny.saturating_sub(1))
        .flat_map(|j| (2..nx.saturating_sub(1)).map(move |i| (i, j)))
        .collect();
    for k in (1..order.len()).rev() {
        let r = rng.below(k + 1);
        order.swap(k, r);
    }
    let n_sites = ((nx - 1) * (ny - 1) / VERTICES_PER_SITE).max(2);
    let mut blocked = vec![false; stride * (ny + 1)];
    let (mut made_high, mut made_low) = (0usize, 0usize);
    for &(i, j) in &order {
        if made_high + made_low >= n_sites {
            break;
        }
        let v = (j * stride + i) as u32;
        if blocked[v as usize] {
            continue;
        }
        // Keep the two kinds balanced: the kind that is behind, or either (raise first) when
        // they are level, so that a hard-to-place kind is not crowded out by the other.
        let kinds: &[bool] = match made_high.cmp(&made_low) {
            std::cmp::Ordering::Less => &[true],
            std::cmp::Ordering::Greater => &[false],
            std::cmp::Ordering::Equal => &[true, false],
        };
        for &raise in kinds {
            if try_edit_site(mesh, v, raise, step) {
                if raise {
                    made_high += 1;
                } else {
                    made_low += 1;
                }
                // Keep sites at least three grid steps apart so that their edits (which
                // reach the second ring) barely interact.
                for jj in j.saturating_sub(2)..=(j + 2).min(ny) {
                    for ii in i.saturating_sub(2)..=(i + 2).min(nx) {
                        blocked[jj * stride + ii] = true;
                    }
                }
                break;
            }
        }
    }
}

/// Raises (`raise`) the valence of interior vertex `v` to `MAX_VALENCE` or lowers it to
/// `MIN_VALENCE` ([`raise_valence`], [`lower_valence`], flips no worse than
/// `FLIP_MIN_ANGLE_DEG`), then moves `v` and its ring three times (compass search from `step`).
/// Keeps the edit and returns true when every face near `v` ends with at least
/// `SITE_MIN_ANGLE_DEG`; otherwise restores the mesh and returns false.
fn try_edit_site(mesh: &mut FlipMesh, v: u32, raise: bool, step: Real) -> bool {
    use irregular::*;
    let saved = mesh.clone();
    let flip_min = FLIP_MIN_ANGLE_DEG.to_radians();
    let ok = if raise {
        raise_valence(mesh, v, MAX_VALENCE, flip_min, step)
    } else {
        lower_valence(mesh, v, MIN_VALENCE, flip_min, step)
    };
    if ok {
        for _ in 0..3 {
            mesh.optimize_vertex(v, step);
            for u in mesh.ring(v) {
                mesh.optimize_vertex(u, step);
            }
        }
    }
    if ok && mesh.local_min_angle(v) >= SITE_MIN_ANGLE_DEG.to_radians() {
        return true;
    }
    *mesh = saved;
    false
}

/// Raises the valence of interior vertex `v` to `target` by flipping edges opposite it, each
/// time the flip whose new faces have the largest smallest angle (at least `min_angle`). A flip
/// of edge (a, b) opposite v gives v the far vertex d of the neighbouring face as a neighbour
/// and costs a and b one neighbour each; a and b keep at least 4 (interior) or 3 (boundary)
/// neighbours, d at most `target − 1`. After each flip v is moved to its best position (compass
/// search with initial `step`). Returns false when `target` cannot be reached.
fn raise_valence(mesh: &mut FlipMesh, v: u32, target: u32, min_angle: Real, step: Real) -> bool {
    let reached = |valence: u32| valence >= target;
    flip_around_until(mesh, v, min_angle, step, reached, |mesh, f, k| {
        let e = (k + 1) % 3; // the edge opposite v
        let (_, g_new) = mesh.flip_result(f, e)?;
        let t = mesh.faces[f as usize];
        let (a, b) = (t[(k + 1) % 3], t[(k + 2) % 3]);
        let d = g_new[0];
        let keeps = |u: u32| {
            let floor = if mesh.fixed[u as usize] { 3 } else { 4 };
            mesh.valence[u as usize] > floor
        };
        if !keeps(a) || !keeps(b) || mesh.valence[d as usize] + 1 >= target {
            return None;
        }
        (!mesh.adjacent(v, d)).then_some(e)
    })
}

/// Lowers the valence of interior vertex `v` to `target` by flipping edges (v, w) into the
/// opposite diagonal (a, b), each time the flip with the best new faces (smallest angle at
/// least `min_angle`). w keeps at least 4 (interior) or 3 (boundary) neighbours, a and b at most
/// 8. After each flip v is moved to its best position (compass search with initial `step`).
/// Returns false when `target` cannot be reached.
fn lower_valence(mesh: &mut FlipMesh, v: u32, target: u32, min_angle: Real, step: Real) -> bool {
    let reached = |valence: u32| valence <= target;
    flip_around_until(mesh, v, min_angle, step, reached, |mesh, f, k| {
        let e = k; // the edge leaving v: (v, w)
        let (f_new, g_new) = mesh.flip_result(f, e)?;
        let w = mesh.faces[f as usize][(k + 1) % 3];
        let (a, b) = (f_new[0], g_new[0]); // the new diagonal's ends
        let floor = if mesh.fixed[w as usize] { 3 } else { 4 };
        let blocked = mesh.valence[w as usize] <= floor
            || mesh.valence[a as usize] >= 8
            || mesh.valence[b as usize] >= 8;
        (!blocked).then_some(e)
    })
}

/// The flip loop of [`raise_valence`] and [`lower_valence`]: until `reached(valence of v)`,
/// flips the best candidate edge around interior vertex `v` and moves `v` to its best position
/// (compass search with initial `step`). The candidates are the edges `edge(mesh, f, k)` offers
/// for the corners `(f, k)` of v's fan ([`FlipMesh::fan`] order); the best is the first with the
/// largest [`FlipMesh::flip_quality`], which must be at least `min_angle` (radians). Returns
/// false when no candidate is left before `reached`.
fn flip_around_until(
    mesh: &mut FlipMesh,
    v: u32,
    min_angle: Real,
    step: Real,
    reached: impl Fn(u32) -> bool,
    edge: impl Fn(&FlipMesh, u32, usize) -> Option<usize>,
) -> bool {
    while !reached(mesh.valence[v as usize]) {
        let mut best: Option<(Real, u32, usize)> = None;
        for (f, k) in mesh.fan(v) {
            let Some(e) = edge(mesh, f, k) else {
                continue;
            };
            let Some(q) = mesh.flip_quality(f, e) else {
                continue;
            };
            if q >= min_angle && best.is_none_or(|(bq, _, _)| q > bq) {
                best = Some((q, f, e));
            }
        }
        let Some((_, f, e)) = best else {
            return false;
        };
        mesh.flip(f, e);
        // Re-centre v among its new neighbours so that the next flip has a convex quad.
        mesh.optimize_vertex(v, step);
    }
    true
}

// ---------------------------------------------------------------------------------------------
// Disc, icosphere, cylinder, torus
// ---------------------------------------------------------------------------------------------

/// A disc of the given radius in the plane z = 0, centred at the origin, with `rings`
/// concentric rings of vertices around the centre vertex. Material coordinates equal (x, y).
///
/// Vertex 0 is the centre; ring `r` (1 ≤ r ≤ rings) has `6r` vertices at radius
/// `radius · r / rings`, the `m`-th at angle `2π m / (6r)`, numbered consecutively after ring
/// `r − 1`. Neighbouring rings are zipped together by angle (exact integer comparison, ties
/// advance the outer ring), which gives the hexagonal triangulation: every interior vertex has
/// valence 6, the smallest angle is 30° (60° for `rings = 1`). `1 + 3·rings·(rings+1)` vertices
/// and `6·rings²` faces.
/// `rings ≥ 1` (0 is raised to 1).
#[must_use]
pub fn disk(rings: usize, radius: Real) -> GeneratedMesh {
    let rings = rings.max(1);
    let mut points = vec![[0.0, 0.0]];
    let ring_start = |r: usize| if r == 0 { 0 } else { 1 + 3 * r * (r - 1) };
    let ring_len = |r: usize| if r == 0 { 1 } else { 6 * r };
    for r in 1..=rings {
        let rho = radius * r as Real / rings as Real;
        for m in 0..6 * r {
            let theta = 2.0 * PI * m as Real / (6 * r) as Real;
            points.push([rho * theta.cos(), rho * theta.sin()]);
        }
    }
    let mut faces = Vec::with_capacity(6 * rings * rings);
    for r in 1..=rings {
        let (s_in, n_in) = (ring_start(r - 1), ring_len(r - 1));
        let (s_out, n_out) = (ring_start(r), ring_len(r));
        let inner = |i: usize| (s_in + i % n_in) as u32;
        let outer = |j: usize| (s_out + j % n_out) as u32;
        if r == 1 {
            for j in 0..n_out {
                faces.push([0, outer(j), outer(j + 1)]);
            }
            continue;
        }
        // Zip: advance along whichever ring has the next vertex at the smaller angle; the
        // angles (i+1)/n_in and (j+1)/n_out are compared exactly in integers. Ties advance
        // the outer ring first.
        let (mut i, mut j) = (0usize, 0usize);
        while i < n_in || j < n_out {
            let advance_outer = j < n_out && (i == n_in || (j + 1) * n_in <= (i + 1) * n_out);
            if advance_outer {
                faces.push([inner(i), outer(j), outer(j + 1)]);
                j += 1;
            } else {
                faces.push([inner(i), outer(j), inner(i + 1)]);
                i += 1;
            }
        }
    }
    GeneratedMesh::flat(points, faces)
}

/// An irregular disc of the given radius in the plane z = 0, centred at the origin, at the
/// resolution of [`disk`]`(rings, radius)`: the same number of vertices
/// (`1 + 3·rings·(rings+1)`), the same boundary and about the same edge length
/// h = `radius / rings` (m), but no ring structure inside. Material coordinates equal (x, y).
///
/// Built as follows (seeded by `seed`, deterministic):
///
/// 1. Points: those of [`disk`] (same numbering: vertex 0 the centre, then ring by ring). The
///    `6·rings` boundary vertices stay exactly on the circle at angles `2π m / (6·rings)` (bit
///    for bit the disk's); every interior vertex is moved by up to ±0.5 h radially and ±0.5 h
///    tangentially (uniform; the centre by up to ±0.5 h in x and y).
/// 2. Connectivity: the Delaunay triangulation of those points. The boundary vertices lie on a
///    circle, so they are the convex hull and the boundary polygon of the Delaunay
///    triangulation: no constrained Delaunay (and so no crate for it, such as `spade`) is
///    needed, and the project's own Lawson flips ([`irregular_square`]'s) do it. The points are
///    moved from the regular disc to their jittered places in increments (1/8 of the way, halved
///    when one would invert a face), each followed by Lawson flips, so every intermediate
///    triangulation stays counter-clockwise.
/// 3. Interior valences above 8 or below 4 (a few after the Delaunay step) are brought into
///    4..=8 by edge flips, then the interior corners of any face with an
///    angle below 20° are moved (compass search, as in [`irregular_square`]) to raise the
///    smallest angle of their faces.
///
/// The result (checked by the unit tests for rings 2, 3, 8 and 15, seeds 1…20, and rings 30,
/// seed 1): one boundary loop of the `6·rings` circle vertices, Euler characteristic 1, interior
/// valences 4…8 with about 60 % of them not 6 (for `rings ≥ 8`), smallest angle ≥ 20° (measured
/// 20.00° worst), and area that of the inscribed `6·rings`-gon, πR² − O(h²). The shortest edges
/// are shorter than the disk's (measured 0.29 h at rings = 30, seed 1; the disk's is h) and the
/// closest vertex–triangle pairs that share no vertex 0.21 h apart (the disk's 0.5 h): a contact
/// thickness must stay below that. `rings ≥ 2` (smaller values are raised to 2).
/// Counter-clockwise faces (normal `+z`).
#[must_use]
pub fn irregular_disk(rings: usize, radius: Real, seed: u64) -> GeneratedMesh {
    irregular_disk_jittered(rings, radius, seed, DISK_JITTER)
}

/// [`irregular_disk`] with the largest jitter `jitter` (per direction, in units of h).
fn irregular_disk_jittered(rings: usize, radius: Real, seed: u64, jitter: Real) -> GeneratedMesh {
    let rings = rings.max(2);
    let regular = disk(rings, radius);
    let base: Vec<[Real; 2]> = regular.positions.iter().map(|p| [p.x, p.y]).collect();
    let n = base.len();
    let n_boundary = 6 * rings;
    let fixed: Vec<bool> = (0..n).map(|i| i >= n - n_boundary).collect();
    let h = radius / rings as Real;
    let mut rng = SplitMix64(seed);
    // 1. The jitter of each interior vertex (radial and tangential, or x and y at the centre).
    let jitter: Vec<[Real; 2]> = base
        .iter()
        .zip(&fixed)
        .map(|(p, &on_boundary)| {
            if on_boundary {
                return [0.0, 0.0];
            }
            let (a, b) = (jitter * h * rng.symmetric(), jitter * h * rng.symmetric());
            let rho = p[0].hypot(p[1]);
            if rho == 0.0 {
                [a, b]
            } else {
                let (c, s) = (p[0] / rho, p[1] / rho);
                [a * c - b * s, a * s + b * c]
            }
        })
        .collect();
    // 2. From the regular disc to the jittered points, in increments that keep every face
    //    counter-clockwise (an increment that would invert one is halved), with Lawson flips
    //    after each.
    let mut mesh = FlipMesh::new(base.clone(), regular.faces, fixed);
    mesh.make_delaunay();
    let mut done: Real = 0.0;
    let mut inc: Real = 0.125;
    while done < 1.0 {
        let next = (done + inc).min(1.0);
        let saved = mesh.pos.clone();
        for (i, p) in mesh.pos.iter_mut().enumerate() {
            *p = [
                base[i][0] + next * jitter[i][0],
                base[i][1] + next * jitter[i][1],
            ];
        }
        if mesh.min_angle() > 0.0 {
            mesh.make_delaunay();
            done = next;
        } else {
            mesh.pos = saved;
            inc *= 0.5;
            if inc < 1e-6 {
                // Not reached in practice (increments of 1/8 suffice); keep the last valid
                // positions rather than loop forever.
                break;
            }
        }
    }
    // 3. Interior valences into 4..=8, then angle repair.
    bound_valences(&mut mesh, DISK_VALENCE, 0.25 * h);
    mesh.repair_small_angles(irregular::SITE_MIN_ANGLE_DEG.to_radians(), 0.25 * h);
    debug_assert!(
        mesh.min_angle() > 0.0,
        "all triangles stay counter-clockwise"
    );
    GeneratedMesh::flat(mesh.pos, mesh.faces)
}

/// Largest jitter of an interior vertex of [`irregular_disk`], per direction, in units of the
/// ring spacing h.
const DISK_JITTER: Real = 0.5;

/// The interior valences [`irregular_disk`] keeps (the Delaunay step leaves a few 3s and 9s).
const DISK_VALENCE: (u32, u32) = (4, 8);

/// Brings every interior vertex's valence into `lo..=hi` by edge flips (a few passes; the
/// Delaunay triangulation of jittered points has a handful outside): a vertex above `hi` flips
/// an edge (v, w) into the opposite diagonal (a, b), w keeping at least `lo` (interior) or 3
/// (boundary) neighbours and a, b staying at most `hi`; a vertex below `lo` flips the edge (a, b)
/// opposite it, a and b keeping at least `lo` (3 on the boundary) and the far vertex d staying
/// at most `hi`. Each flip is the best-angled candidate (at least `FLIP_MIN_ANGLE_DEG`) and
/// is followed by a compass-search move of v from `step` (m); the angle repair comes after.
/// A vertex with no admissible flip is left as it is (the caller's tests measure the result).
fn bound_valences(mesh: &mut FlipMesh, (lo, hi): (u32, u32), step: Real) {
    let flip_min = irregular::FLIP_MIN_ANGLE_DEG.to_radians();
    let floor = |mesh: &FlipMesh, u: u32| if mesh.fixed[u as usize] { 3 } else { lo };
    for _ in 0..3 {
        for v in 0..mesh.pos.len() as u32 {
            if mesh.fixed[v as usize] {
                continue;
            }
            if mesh.valence[v as usize] > hi {
                flip_around_until(
                    mesh,
                    v,
                    flip_min,
                    step,
                    |d| d <= hi,
                    |mesh, f, k| {
                        let (f_new, g_new) = mesh.flip_result(f, k)?;
                        let w = mesh.faces[f as usize][(k + 1) % 3];
                        let (a, b) = (f_new[0], g_new[0]);
                        let ok = mesh.valence[w as usize] > floor(mesh, w)
                            && mesh.valence[a as usize] < hi
                            && mesh.valence[b as usize] < hi;
                        ok.then_some(k)
                    },
                );
            } else if mesh.valence[v as usize] < lo {
                flip_around_until(
                    mesh,
                    v,
                    flip_min,
                    step,
                    |d| d >= lo,
                    |mesh, f, k| {
                        let e = (k + 1) % 3;
                        let (_, g_new) = mesh.flip_result(f, e)?;
                        let t = mesh.faces[f as usize];
                        let (a, b, d) = (t[(k + 1) % 3], t[(k + 2) % 3], g_new[0]);
                        let ok = mesh.valence[a as usize] > floor(mesh, a)
                            && mesh.valence[b as usize] > floor(mesh, b)
                            && mesh.valence[d as usize] < hi
                            && !mesh.adjacent(v, d);
                        ok.then_some(e)
                    },
                );
            }
        }
    }
}

/// An icosphere: the icosahedron subdivided `subdivisions` times, projected to the sphere of
/// the given radius centred at the origin. Outward normals; no material chart.
///
/// Each subdivision splits every triangle into four at its edge midpoints (projected to the
/// sphere), so the mesh has `10·4^s + 2` vertices and `20·4^s` faces; the 12 icosahedron
/// vertices keep valence 5, all others have 6. The first 12 vertices are the icosahedron's,
/// `(±1, ±φ, 0)`, `(0, ±1, ±φ)`, `(±φ, 0, ±1)` scaled to `radius` (φ the golden ratio).
#[must_use]
pub fn icosphere(subdivisions: usize, radius: Real) -> GeneratedMesh {
    let t = (1.0 + 5.0_f64.sqrt()) / 2.0;
    let mut pts: Vec<[Real; 3]> = vec![
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let unit = |p: [Real; 3]| {
        let l = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        [p[0] / l, p[1] / l, p[2] / l]
    };
    for p in &mut pts {
        *p = unit(*p);
    }
    for _ in 0..subdivisions {
        let mut midpoint: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(4 * faces.len());
        for f in &faces {
            let mut mid = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                mid[k] = *midpoint.entry(key).or_insert_with(|| {
                    let (p, q) = (pts[a as usize], pts[b as usize]);
                    pts.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                    (pts.len() - 1) as u32
                });
            }
            // Corner triangles then the middle one, all keeping the parent's winding.
            next.push([f[0], mid[0], mid[2]]);
            next.push([f[1], mid[1], mid[0]]);
            next.push([f[2], mid[2], mid[1]]);
            next.push([mid[0], mid[1], mid[2]]);
        }
        faces = next;
    }
    GeneratedMesh {
        positions: pts
            .iter()
            .map(|p| Point3::new(radius * p[0], radius * p[1], radius * p[2]))
            .collect(),
        material: None,
        faces,
    }
}

/// An open cylinder of the given radius and height about the z axis (z from 0 to height), with
/// `around` segments around and `along` segments along. Outward normals; no material chart.
///
/// Vertex `(k, l)` (`0 ≤ k < around`, `0 ≤ l ≤ along`) has index `l·around + k` and position
/// `(radius cos θ_k, radius sin θ_k, height · l / along)` with `θ_k = 2π k / around`. Each quad
/// is split along its `(k, l)–(k+1, l+1)` diagonal. Two boundary loops (z = 0 and z = height);
/// Euler characteristic 0. `around ≥ 3`, `along ≥ 1` (smaller values are raised).
#[must_use]
pub fn cylinder(around: usize, along: usize, radius: Real, height: Real) -> GeneratedMesh {
    let (around, along) = (around.max(3), along.max(1));
    let mut positions = Vec::with_capacity(around * (along + 1));
    for l in 0..=along {
        let z = height * l as Real / along as Real;
        for k in 0..around {
            let theta = 2.0 * PI * k as Real / around as Real;
            positions.push(Point3::new(radius * theta.cos(), radius * theta.sin(), z));
        }
    }
    // Going +θ then +z: e_θ × e_z points outward.
    let id = |k: usize, l: usize| (l * around + k % around) as u32;
    let faces = grid_faces(around, along, id, |_, _| true);
    GeneratedMesh {
        positions,
        material: None,
        faces,
    }
}

/// A torus about the z axis with major radius `major` and tube radius `minor`, `around`
/// segments around the axis and `tube` around the tube. Outward normals; no material chart.
///
/// Vertex `(i, j)` (`0 ≤ i < around`, `0 ≤ j < tube`) has index `j·around + i` and position
/// `((R + r cos v_j) cos u_i, (R + r cos v_j) sin u_i, r sin v_j)` with `u_i = 2π i/around`,
/// `v_j = 2π j/tube`, `R = major`, `r = minor`. Each quad is split along its
/// `(i, j)–(i+1, j+1)` diagonal. Closed, Euler characteristic 0. `around ≥ 3`, `tube ≥ 3`
/// (smaller values are raised); `major > minor > 0` for an embedded torus.
#[must_use]
pub fn torus(around: usize, tube: usize, major: Real, minor: Real) -> GeneratedMesh {
    let (around, tube) = (around.max(3), tube.max(3));
    let mut positions = Vec::with_capacity(around * tube);
    for j in 0..tube {
        let v = 2.0 * PI * j as Real / tube as Real;
        for i in 0..around {
            let u = 2.0 * PI * i as Real / around as Real;
            let rho = major + minor * v.cos();
            positions.push(Point3::new(rho * u.cos(), rho * u.sin(), minor * v.sin()));
        }
    }
    // Going +u then +v: r_u × r_v points away from the tube's core circle.
    let id = |i: usize, j: usize| ((j % tube) * around + i % around) as u32;
    let faces = grid_faces(around, tube, id, |_, _| true);
    GeneratedMesh {
        positions,
        material: None,
        faces,
    }
}

// ---------------------------------------------------------------------------------------------
// Square with a hole
// ---------------------------------------------------------------------------------------------

/// An irregular triangulation of the unit square `[0, 1]²` with a circular hole of radius
/// `hole_radius` centred at (0.5, 0.5), deterministic from `seed`. Material coordinates equal
/// (x, y); counter-clockwise faces (normal `+z`).
///
/// Construction:
/// 1. Outer boundary: `m = 4n` vertices evenly spaced along the square's perimeter (spacing
///    `1/n`), starting at (1, 0.5) and going counter-clockwise, so the corners are vertices
///    (`n` is raised to an even number ≥ 4). Hole boundary: `m` vertices at angles
///    `2π j / m` on the circle (vertex j of the hole faces vertex j of the square).
/// 2. `k` rings in between, ring l at parameter `s_l = (q^l − 1)/(q^k − 1)` on the segment
///    from hole vertex j to square vertex j, `q = (0.55/r)^{1/k}` and
///    `k = round(ln(0.55/r) / ln(1 + 2π/m))` (at least 1): a log-polar grading that keeps the
///    cells roughly square from the hole (tangential spacing 2πr/m) to the outside.
/// 3. Interior ring vertices jittered by up to ±0.2 of the local spacing (radially and
///    tangentially), each cell split along a random diagonal, then Lawson flips to the
///    Delaunay triangulation (interior valences about 4–8), then vertex moves raising any angle
///    below 20°.
///
/// Vertex numbering: ring l (0 = hole, k = square) vertex j has index `l·m + j`. `hole_radius`
/// is clamped to [0.05, 0.4] (NaN gives 0.2). `(k + 1)·m` vertices, `2km` faces, two boundary
/// loops, Euler characteristic 0.
///
/// ```
/// use cosserat::mesh::build::square_with_hole;
/// let g = square_with_hole(8, 0.2, 1);
/// assert_eq!(g.positions.len() % 32, 0);
/// let mesh = cosserat::Mesh::try_new(g.positions, &g.faces).unwrap();
/// assert_eq!(mesh.topology.boundary_loops().len(), 2);
/// ```
#[must_use]
pub fn square_with_hole(n: usize, hole_radius: Real, seed: u64) -> GeneratedMesh {
    let n = n.max(4).div_ceil(2) * 2;
    let m = 4 * n;
    let r = if hole_radius.is_nan() {
        0.2
    } else {
        hole_radius.clamp(0.05, 0.4)
    };
    let mut rng = SplitMix64(seed);
    // Square perimeter point at arc-length fraction j/m from (1, 0.5), counter-clockwise.
    let square = |j: usize| -> [Real; 2] {
        let t = (j % m) as Real / n as Real; // perimeter length travelled, in units of 1
        let t = (t + 0.5) % 4.0; // from (1, 0): right edge upwards starts at (1, 0)
        match t {
            t if t < 1.0 => [1.0, t],
            t if t < 2.0 => [2.0 - t, 1.0],
            t if t < 3.0 => [0.0, 3.0 - t],
            t => [t - 3.0, 0.0],
        }
    };
    let circle = |j: usize| -> [Real; 2] {
        let th = 2.0 * PI * j as Real / m as Real;
        [0.5 + r * th.cos(), 0.5 + r * th.sin()]
    };
    let ratio: Real = 0.55 / r;
    let k = ((ratio.ln() / (1.0 + 2.0 * PI / m as Real).ln()).round() as usize).max(1);
    let q = ratio.powf(1.0 / k as Real);
    let s = |l: usize| (q.powi(l as i32) - 1.0) / (q.powi(k as i32) - 1.0);
    let at = |l: usize, j: usize| {
        let (c, p, sl) = (circle(j), square(j), s(l));
        [c[0] + sl * (p[0] - c[0]), c[1] + sl * (p[1] - c[1])]
    };
    let mut points = Vec::with_capacity((k + 1) * m);
    let mut fixed = Vec::with_capacity((k + 1) * m);
    for l in 0..=k {
        for j in 0..m {
            let mut p = at(l, j);
            let boundary = l == 0 || l == k;
            if !boundary {
                // Local spacings: radial to the next ring, tangential to the next vertex.
                let (pr, pt) = (at(l + 1, j), at(l, j + 1));
                let dr = [pr[0] - p[0], pr[1] - p[1]];
                let dt = [pt[0] - p[0], pt[1] - p[1]];
                let (a, b) = (0.2 * rng.symmetric(), 0.2 * rng.symmetric());
                p = [p[0] + a * dr[0] + b * dt[0], p[1] + a * dr[1] + b * dt[1]];
            }
            points.push(p);
            fixed.push(boundary);
        }
    }
    let id = |l: usize, j: usize| (l * m + j % m) as u32;
    let mut faces = Vec::with_capacity(2 * k * m);
    for l in 0..k {
        for j in 0..m {
            // Outward then counter-clockwise: e_r × e_θ = +z.
            let quad = [id(l, j), id(l + 1, j), id(l + 1, j + 1), id(l, j + 1)];
            faces.extend(split_quad(quad, rng.unit() < 0.5));
        }
    }
    let mut mesh = FlipMesh::new(points, faces, fixed);
    mesh.make_delaunay();
    let step = 0.25 * 2.0 * PI * r / m as Real;
    let site_min = irregular::SITE_MIN_ANGLE_DEG.to_radians();
    mesh.repair_small_angles(site_min, step);
    debug_assert!(
        mesh.min_angle() > 0.0,
        "all triangles stay counter-clockwise"
    );
    GeneratedMesh::flat(mesh.pos, mesh.faces)
}

#[cfg(test)]
mod square_with_hole_tests {
    use super::*;
    use crate::mesh::Mesh;

    #[test]
    fn square_with_hole_is_a_valid_annulus_with_a_round_hole() {
        for (n, r, seed) in [(8, 0.2, 1), (16, 0.2, 7), (24, 0.3, 3), (5, 0.1, 9)] {
            let g = square_with_hole(n, r, seed);
            let n_even = n.max(4).div_ceil(2) * 2;
            let m = 4 * n_even;
            assert_eq!(g.positions.len() % m, 0, "n={n}");
            let k = g.positions.len() / m - 1;
            assert_eq!(g.faces.len(), 2 * k * m, "n={n}");
            let uv = g.material.clone().expect("flat generator has a chart");
            for (p, u) in g.positions.iter().zip(&uv) {
                assert_eq!((p.x, p.y, p.z), (u.x, u.y, 0.0));
            }
            // Hole ring on the circle, outer ring on the square, interior strictly between.
            for (i, p) in g.positions.iter().enumerate() {
                let rho = ((p.x - 0.5).powi(2) + (p.y - 0.5).powi(2)).sqrt();
                let on_square = p.x == 0.0 || p.y == 0.0 || p.x == 1.0 || p.y == 1.0;
                if i < m {
                    assert!((rho - r).abs() < 1e-12, "hole vertex {i} at radius {rho}");
                } else if i >= k * m {
                    assert!(on_square, "outer vertex {i} at {p:?}");
                } else {
                    assert!(rho > r && !on_square && (0.0..1.0).contains(&p.x), "{i}");
                }
            }
            for c in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
                assert!(g.positions.iter().any(|p| p.x == c[0] && p.y == c[1]));
            }
            let faces = g.faces.clone();
            let mesh = Mesh::try_new(g.positions, &faces).expect("valid mesh");
            let topo = &mesh.topology;
            assert_eq!(topo.boundary_loops().len(), 2);
            assert_eq!(topo.euler_characteristic(), 0);
            assert_eq!(topo.n_components(), 1);
            let q = crate::mesh::quality::quality(topo, &mesh.positions);
            assert!(
                q.min_angle_deg > 15.0,
                "n={n}: min angle {}",
                q.min_angle_deg
            );
            // Area = 1 − π r² up to the polygonal hole (inscribed 4n-gon).
            let area: Real = crate::mesh::quality::face_areas(&mesh.positions, topo)
                .iter()
                .sum();
            let polygon = 0.5 * m as Real * r * r * (2.0 * PI / m as Real).sin();
            assert!((area - (1.0 - polygon)).abs() < 1e-12, "area {area}");
        }
        // Irregular: more than two interior valences, deterministic in the seed.
        let g = square_with_hole(16, 0.2, 7);
        let mesh = Mesh::try_new(g.positions.clone(), &g.faces).unwrap();
        let hist = crate::mesh::quality::valence_histogram(&mesh.topology);
        assert!(hist.interior.len() >= 3, "{:?}", hist.interior);
        assert_eq!(square_with_hole(16, 0.2, 7).positions, g.positions);
        assert_ne!(square_with_hole(16, 0.2, 8).positions, g.positions);
    }
}

#[cfg(test)]
mod irregular_disk_tests {
    use super::*;
    use crate::mesh::quality::{face_areas, quality, valence_histogram};
    use crate::mesh::Mesh;

    /// The properties the generator's docs state, per mesh: counts, boundary on the circle,
    /// interior strictly inside, one boundary loop of the `6·rings` circle vertices, Euler
    /// characteristic 1, smallest angle ≥ 20°, interior valences within 4..=8 with more than
    /// half of them not 6, area = the inscribed `6·rings`-gon. Returns (area, min angle, share of
    /// interior vertices with valence ≠ 6).
    fn check(rings: usize, radius: Real, seed: u64) -> (Real, Real, Real) {
        let g = irregular_disk(rings, radius, seed);
        let n = 1 + 3 * rings * (rings + 1);
        let nb = 6 * rings;
        assert_eq!(g.positions.len(), n, "rings={rings} seed={seed}");
        assert_eq!(
            g.faces.len(),
            6 * rings * rings,
            "rings={rings} seed={seed}"
        );
        let uv = g.material.clone().expect("flat generator has a chart");
        let regular = disk(rings, radius);
        for (i, (p, u)) in g.positions.iter().zip(&uv).enumerate() {
            assert_eq!((p.x, p.y, p.z), (u.x, u.y, 0.0));
            let rho = p.x.hypot(p.y);
            if i >= n - nb {
                // Boundary: the regular disc's own circle vertices, bit for bit.
                assert_eq!(*p, regular.positions[i], "boundary vertex {i}");
                assert!(
                    (rho - radius).abs() <= 1e-15 * radius,
                    "vertex {i} at {rho}"
                );
            } else {
                assert!(rho < radius, "vertex {i} at {rho}");
            }
        }
        let faces = g.faces.clone();
        let mesh = Mesh::try_new(g.positions, &faces).expect("valid mesh");
        let topo = &mesh.topology;
        assert_eq!(topo.euler_characteristic(), 1, "rings={rings} seed={seed}");
        assert_eq!(topo.n_components(), 1);
        let loops = topo.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), nb);
        assert!(loops[0].iter().all(|v| v.0 as usize >= n - nb));
        let q = quality(topo, &mesh.positions);
        assert!(
            q.min_angle_deg >= 20.0,
            "rings={rings} seed={seed}: min angle {}",
            q.min_angle_deg
        );
        let hist = valence_histogram(topo);
        let lo = *hist.interior.keys().min().unwrap();
        let hi = *hist.interior.keys().max().unwrap();
        assert!(
            (4..=8).contains(&lo) && (4..=8).contains(&hi),
            "rings={rings} seed={seed}: interior valences {:?}",
            hist.interior
        );
        let interior: usize = hist.interior.values().sum();
        let not_six = interior - hist.interior.get(&6).copied().unwrap_or(0);
        let share = not_six as Real / interior as Real;
        let area: Real = face_areas(&mesh.positions, topo).iter().sum();
        let polygon = 0.5 * nb as Real * radius * radius * (2.0 * PI / nb as Real).sin();
        assert!(
            (area - polygon).abs() <= 1e-12 * polygon,
            "rings={rings} seed={seed}: area {area} vs polygon {polygon}"
        );
        (area, q.min_angle_deg, share)
    }

    #[test]
    fn irregular_disk_has_the_stated_properties() {
        for rings in [2, 3, 8, 15] {
            for seed in 1..=20 {
                let (_, _, share) = check(rings, 0.15, seed);
                if rings >= 8 {
                    assert!(share > 0.5, "rings={rings} seed={seed}: share {share}");
                }
            }
        }
        // The cusick scene's resolution, one seed (the test profile is optimised).
        let (_, _, share) = check(30, 0.15, 1);
        assert!(share > 0.5, "share {share}");
    }

    #[test]
    fn irregular_disk_area_converges_to_the_circle_at_second_order() {
        // The inscribed 6r-gon misses πR² by πR²(1 − sin(2π/6r)·6r/2π) ≈ (2π³/3)R²/(6r)²:
        // halving h (doubling r) divides the error by 4.
        let radius = 0.15;
        let err = |rings: usize| (PI * radius * radius - check(rings, radius, 3).0).abs();
        let (e1, e2) = (err(8), err(16));
        let order = (e1 / e2).log2();
        assert!((order - 2.0).abs() < 0.01, "order {order} ({e1}, {e2})");
    }

    #[test]
    fn irregular_disk_is_seeded_and_irregular() {
        let a = irregular_disk(10, 0.5, 4);
        assert_eq!(irregular_disk(10, 0.5, 4).positions, a.positions);
        assert_eq!(irregular_disk(10, 0.5, 4).faces, a.faces);
        assert_ne!(irregular_disk(10, 0.5, 5).positions, a.positions);
        // Not the regular disc: interior vertices moved, connectivity changed.
        let r = disk(10, 0.5);
        assert_ne!(a.faces, r.faces);
        let moved = a
            .positions
            .iter()
            .zip(&r.positions)
            .filter(|(p, q)| (*p - *q).norm() > 1e-3 * 0.05)
            .count();
        assert!(moved > (a.positions.len() - 60) * 9 / 10, "moved {moved}");
    }
}
