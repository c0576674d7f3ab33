//! Signed distance to a closed triangle mesh: a bounding-volume hierarchy over the triangles for
//! the closest point, and angle-weighted pseudo-normals (Bærentzen & Aanæs 2005) for the sign.
//!
//! Why our own code: the query is one closest-point descent plus a sign from the closest
//! feature's pseudo-normal (~200 lines). The kept crate that has it (`parry3d`'s `TriMesh`) pins
//! its own nalgebra version and brings a large dependency tree for this one function, and its
//! sign convention and feature handling would still need wrapping; the BVH here is a plain
//! median-split tree, deterministic and allocation-free per query.
//!
//! Conventions: body frame, m; triangles counter-clockwise seen from outside (outward normals);
//! signed distance d > 0 outside, < 0 inside; the mesh must be closed, manifold, consistently
//! oriented and free of self-intersections ([`super::Collider::validate`] checks it), else the
//! sign is meaningless.

use crate::math::{Point3, Real, Vec3};
use std::collections::HashMap;

/// Which feature of a triangle holds the closest point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Feature {
    /// Corner k.
    Vertex(usize),
    /// Edge from corner k to corner k + 1 (mod 3).
    Edge(usize),
    /// The interior.
    Face,
}

#[derive(Debug, Clone)]
struct Node {
    lo: Vec3,
    hi: Vec3,
    /// Leaf: the range `start..start + count` of `order`; inner: `count == 0` and the children
    /// are `start` and `start + 1`.
    start: u32,
    count: u32,
}

/// The query structure of a triangle mesh (built once per collider).
#[derive(Debug, Clone)]
pub struct MeshIndex {
    positions: Vec<Point3>,
    triangles: Vec<[u32; 3]>,
    /// Unit face normals.
    face_normals: Vec<Vec3>,
    /// Angle-weighted vertex pseudo-normals (not normalised: only their sign against x − c is
    /// used).
    vertex_normals: Vec<Vec3>,
    /// Per triangle, the edge pseudo-normals (sum of the two adjacent face normals), edge k from
    /// corner k to k + 1.
    edge_normals: Vec<[Vec3; 3]>,
    nodes: Vec<Node>,
    /// Triangle indices in leaf order.
    order: Vec<u32>,
}

const LEAF: usize = 4;

impl MeshIndex {
    /// Builds the index of a mesh whose indices are in range and triangles non-degenerate.
    pub fn new(positions: &[Point3], triangles: &[[u32; 3]]) -> Self {
        let p = |v: u32| positions[v as usize];
        let mut face_normals = Vec::with_capacity(triangles.len());
        let mut vertex_normals = vec![Vec3::zeros(); positions.len()];
        let mut edge_sum: HashMap<(u32, u32), Vec3> = HashMap::new();
        for t in triangles {
            let n = (p(t[1]) - p(t[0])).cross(&(p(t[2]) - p(t[0])));
            let n = n / n.norm();
            face_normals.push(n);
            for k in 0..3 {
                let (a, b, c) = (p(t[k]), p(t[(k + 1) % 3]), p(t[(k + 2) % 3]));
                let (u, w) = ((b - a).normalize(), (c - a).normalize());
                let angle = u.dot(&w).clamp(-1.0, 1.0).acos();
                vertex_normals[t[k] as usize] += n * angle;
                let key = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                *edge_sum.entry(key).or_insert_with(Vec3::zeros) += n;
            }
        }
        let edge_normals = triangles
            .iter()
            .map(|t| {
                std::array::from_fn(|k| {
                    let key = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
                    edge_sum[&key]
                })
            })
            .collect();
        let mut index = Self {
            positions: positions.to_vec(),
            triangles: triangles.to_vec(),
            face_normals,
            vertex_normals,
            edge_normals,
            nodes: Vec::new(),
            order: (0..triangles.len() as u32).collect(),
        };
        index.build();
        index
    }

    fn tri(&self, f: u32) -> [Point3; 3] {
        self.triangles[f as usize].map(|v| self.positions[v as usize])
    }

    fn build(&mut self) {
        let centroids: Vec<Vec3> = (0..self.triangles.len() as u32)
            .map(|f| {
                let t = self.tri(f);
                (t[0].coords + t[1].coords + t[2].coords) / 3.0
            })
            .collect();
        self.nodes.push(Node {
            lo: Vec3::zeros(),
            hi: Vec3::zeros(),
            start: 0,
            count: self.order.len() as u32,
        });
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let (start, count) = (self.nodes[n].start as usize, self.nodes[n].count as usize);
            let range = start..start + count;
            let (mut lo, mut hi) = (Vec3::repeat(Real::MAX), Vec3::repeat(Real::MIN));
            let (mut clo, mut chi) = (lo, hi);
            for &f in &self.order[range.clone()] {
                for v in self.tri(f) {
                    lo = lo.inf(&v.coords);
                    hi = hi.sup(&v.coords);
                }
                clo = clo.inf(&centroids[f as usize]);
                chi = chi.sup(&centroids[f as usize]);
            }
            self.nodes[n].lo = lo;
            self.nodes[n].hi = hi;
            if count <= LEAF {
                continue;
            }
            let axis = (chi - clo).imax();
            let slice = &mut self.order[range];
            let mid = count / 2;
            slice.select_nth_unstable_by(mid, |&a, &b| {
                centroids[a as usize][axis]
                    .total_cmp(&centroids[b as usize][axis])
                    .then(a.cmp(&b))
            });
            let first = self.nodes.len() as u32;
            self.nodes.push(Node {
                lo,
                hi,
                start: start as u32,
                count: mid as u32,
            });
            self.nodes.push(Node {
                lo,
                hi,
                start: (start + mid) as u32,
                count: (count - mid) as u32,
            });
            self.nodes[n].start = first;
            self.nodes[n].count = 0;
            stack.push(first as usize);
            stack.push(first as usize + 1);
        }
    }

    /// Squared distance from x to a node's box.
    fn box_distance2(node: &Node, x: &Vec3) -> Real {
        let d = (node.lo - x).sup(&Vec3::zeros()).sup(&(x - node.hi));
        d.norm_squared()
    }

    /// Signed distance d (m, > 0 outside), unit outward normal ∇d and closest point of body
    /// point x.
    pub fn proximity(&self, x: &Point3) -> (Real, Vec3, Point3) {
        let mut best = (Real::INFINITY, 0u32, Point3::origin(), Feature::Face);
        let mut stack = vec![0usize];
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n];
            if Self::box_distance2(node, &x.coords) >= best.0 {
                continue;
            }
            if node.count == 0 {
                let (a, b) = (node.start as usize, node.start as usize + 1);
                let (da, db) = (
                    Self::box_distance2(&self.nodes[a], &x.coords),
                    Self::box_distance2(&self.nodes[b], &x.coords),
                );
                // Nearer child popped first.
                if da <= db {
                    stack.push(b);
                    stack.push(a);
                } else {
                    stack.push(a);
                    stack.push(b);
                }
                continue;
            }
            for &f in &self.order[node.start as usize..(node.start + node.count) as usize] {
                let (c, feature) = closest_on_triangle(x, &self.tri(f));
                let d2 = (x - c).norm_squared();
                if d2 < best.0 || (d2 == best.0 && f < best.1) {
                    best = (d2, f, c, feature);
                }
            }
        }
        let (d2, f, c, feature) = best;
        let t = self.triangles[f as usize];
        let pseudo = match feature {
            Feature::Face => self.face_normals[f as usize],
            Feature::Edge(k) => self.edge_normals[f as usize][k],
            Feature::Vertex(k) => self.vertex_normals[t[k] as usize],
        };
        let r = x - c;
        let dist = d2.sqrt();
        let outside = r.dot(&pseudo) >= 0.0;
        if dist > 0.0 {
            let n = r / dist;
            if outside {
                (dist, n, c)
            } else {
                (-dist, -n, c)
            }
        } else {
            (0.0, pseudo.normalize(), c)
        }
    }
}

/// The closest point of the closed triangle t to x, and the feature that holds it (Ericson,
/// Real-Time Collision Detection §5.1.5, by Voronoi regions).
fn closest_on_triangle(x: &Point3, t: &[Point3; 3]) -> (Point3, Feature) {
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, ac, ap) = (b - a, c - a, x - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = x - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0));
    }
    let cp = x - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (a + ab * v + ac * w, Feature::Face)
}

/// The closest point of a triangle (for tests and brute-force references).
pub fn closest_point_on_triangle(x: &Point3, t: &[Point3; 3]) -> Point3 {
    closest_on_triangle(x, t).0
}
