//! Exact triangle–triangle intersection and the self-intersections of a triangle soup.
//!
//! Independent of the contact solver (its own predicates and broad phase), so that it can audit
//! it. Every decision is a sign of Shewchuk's adaptive exact `orient3d`/`orient2d` (the `robust`
//! crate) on the input coordinates, never a rounded intermediate point, so the answer is exact
//! for the given f64 positions: touching (a shared point, a vertex on a face, coplanar overlap)
//! counts as intersecting.
//!
//! The test: two closed triangles intersect iff an edge of one meets the other (closed) triangle.
//! (If they are not coplanar their intersection is an interval of the planes' common line whose
//! end points lie on edges; if coplanar, either the boundaries cross or one contains a vertex of
//! the other, whose edges then meet it.) Segment–triangle is decided by the two orientations of
//! the end points against the triangle's plane and, when it crosses, the three orientations of
//! the line against the edges; a segment in the plane is decided in the exact 2-D projection that
//! drops a coordinate (chosen so that the projection is one-to-one, which `orient2d` checks).

use crate::math::{Point3, Real};
use robust::{orient2d, orient3d, Coord, Coord3D};

fn c3(p: &Point3) -> Coord3D<Real> {
    Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// Sign (−1, 0, 1) of the exact orientation of d against the plane through a, b, c.
fn o3(a: &Point3, b: &Point3, c: &Point3, d: &Point3) -> i8 {
    sign(orient3d(c3(a), c3(b), c3(c), c3(d)))
}

fn sign(v: Real) -> i8 {
    if v > 0.0 {
        1
    } else if v < 0.0 {
        -1
    } else {
        0
    }
}

/// A point projected on the two coordinates other than `drop` (exact: a copy of two of them).
fn p2(p: &Point3, drop: usize) -> [Real; 2] {
    match drop {
        0 => [p.y, p.z],
        1 => [p.z, p.x],
        _ => [p.x, p.y],
    }
}

fn o2(a: [Real; 2], b: [Real; 2], c: [Real; 2]) -> i8 {
    let k = |p: [Real; 2]| Coord { x: p[0], y: p[1] };
    sign(orient2d(k(a), k(b), k(c)))
}

/// Whether c, known collinear with a and b, lies in the closed box of a and b.
fn between(a: [Real; 2], b: [Real; 2], c: [Real; 2]) -> bool {
    (0..2).all(|k| a[k].min(b[k]) <= c[k] && c[k] <= a[k].max(b[k]))
}

/// Closed 2-D segments p1p2 and q1q2 meet (exact).
fn segments_meet_2d(p1: [Real; 2], p2: [Real; 2], q1: [Real; 2], q2: [Real; 2]) -> bool {
    let d1 = o2(q1, q2, p1);
    let d2 = o2(q1, q2, p2);
    let d3 = o2(p1, p2, q1);
    let d4 = o2(p1, p2, q2);
    if d1 * d2 < 0 && d3 * d4 < 0 {
        return true;
    }
    (d1 == 0 && between(q1, q2, p1))
        || (d2 == 0 && between(q1, q2, p2))
        || (d3 == 0 && between(p1, p2, q1))
        || (d4 == 0 && between(p1, p2, q2))
}

/// Closed segment pq meets the closed triangle t, all five points coplanar (exact).
fn coplanar_segment_triangle(p: &Point3, q: &Point3, t: &[Point3; 3]) -> bool {
    // A projection is one-to-one on the common plane iff some triple of the points stays
    // non-collinear in it (a plane projects either bijectively or onto a line).
    let triples = [
        [&t[0], &t[1], &t[2]],
        [p, q, &t[0]],
        [p, q, &t[1]],
        [p, q, &t[2]],
    ];
    let drop = (0..3).rev().find(|&k| {
        triples
            .iter()
            .any(|tr| o2(p2(tr[0], k), p2(tr[1], k), p2(tr[2], k)) != 0)
    });
    let Some(k) = drop else {
        // All five points on one line: overlap of the intervals along a coordinate that
        // varies along it (the projection on it is monotone).
        let pts = [p, q, &t[0], &t[1], &t[2]];
        let axis = (0..3)
            .max_by(|&i, &j| {
                let span = |a: usize| {
                    let (lo, hi) = pts.iter().fold((Real::MAX, Real::MIN), |(lo, hi), v| {
                        (lo.min(v[a]), hi.max(v[a]))
                    });
                    hi - lo
                };
                span(i).total_cmp(&span(j))
            })
            .unwrap_or(0);
        let (slo, shi) = (p[axis].min(q[axis]), p[axis].max(q[axis]));
        let tlo = t.iter().map(|v| v[axis]).fold(Real::MAX, Real::min);
        let thi = t.iter().map(|v| v[axis]).fold(Real::MIN, Real::max);
        return slo <= thi && tlo <= shi;
    };
    let (a, b, c) = (p2(&t[0], k), p2(&t[1], k), p2(&t[2], k));
    let (pp, qq) = (p2(p, k), p2(q, k));
    if segments_meet_2d(pp, qq, a, b) || segments_meet_2d(pp, qq, b, c) {
        return true;
    }
    if segments_meet_2d(pp, qq, c, a) {
        return true;
    }
    // Entirely inside (only possible for a non-degenerate triangle).
    let s = o2(a, b, c);
    s != 0 && o2(a, b, pp) * s >= 0 && o2(b, c, pp) * s >= 0 && o2(c, a, pp) * s >= 0
}

/// Whether the closed segment pq meets the closed triangle t (exact).
pub fn segment_meets_triangle(p: &Point3, q: &Point3, t: &[Point3; 3]) -> bool {
    let sp = o3(&t[0], &t[1], &t[2], p);
    let sq = o3(&t[0], &t[1], &t[2], q);
    if sp * sq > 0 {
        return false;
    }
    if sp == 0 && sq == 0 {
        return coplanar_segment_triangle(p, q, t);
    }
    // The segment crosses (or touches) the plane at one point; the line pq passes through the
    // closed triangle iff it passes on the same side of (or through) all three edges.
    let s1 = o3(p, q, &t[0], &t[1]);
    let s2 = o3(p, q, &t[1], &t[2]);
    let s3 = o3(p, q, &t[2], &t[0]);
    let pos = s1 > 0 || s2 > 0 || s3 > 0;
    let neg = s1 < 0 || s2 < 0 || s3 < 0;
    !(pos && neg)
}

/// Whether the three points are exactly collinear (a triangle of zero area).
fn collinear(t: &[Point3; 3]) -> bool {
    (0..3).all(|k| o2(p2(&t[0], k), p2(&t[1], k), p2(&t[2], k)) == 0)
}

/// Whether the closed segments pq and rs meet (exact).
fn segments_meet_3d(p: &Point3, q: &Point3, r: &Point3, s: &Point3) -> bool {
    o3(p, q, r, s) == 0 && coplanar_segment_triangle(p, q, &[*r, *s, *s])
}

/// Whether the closed triangles `a` and `b` share at least one point (exact; touching counts).
///
/// A triangle of zero area (collinear corners) is the union of its edges and is tested as such.
pub fn triangles_intersect(a: &[Point3; 3], b: &[Point3; 3]) -> bool {
    let edges = |t: &[Point3; 3]| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])];
    match (collinear(a), collinear(b)) {
        (false, false) => {}
        (true, false) => {
            return edges(a)
                .iter()
                .any(|(p, q)| segment_meets_triangle(p, q, b))
        }
        (false, true) => {
            return edges(b)
                .iter()
                .any(|(p, q)| segment_meets_triangle(p, q, a))
        }
        (true, true) => {
            return edges(a)
                .iter()
                .any(|(p, q)| edges(b).iter().any(|(r, s)| segments_meet_3d(p, q, r, s)))
        }
    }
    // Quick exact reject: one triangle strictly on one side of the other's plane.
    let sb: [i8; 3] = std::array::from_fn(|k| o3(&a[0], &a[1], &a[2], &b[k]));
    if sb.iter().all(|&s| s > 0) || sb.iter().all(|&s| s < 0) {
        return false;
    }
    let sa: [i8; 3] = std::array::from_fn(|k| o3(&b[0], &b[1], &b[2], &a[k]));
    if sa.iter().all(|&s| s > 0) || sa.iter().all(|&s| s < 0) {
        return false;
    }
    (0..3).any(|k| segment_meets_triangle(&a[k], &a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_meets_triangle(&b[k], &b[(k + 1) % 3], a))
}

/// Axis-aligned box of a triangle: (min, max) per coordinate.
fn bounds(t: &[Point3; 3]) -> ([Real; 3], [Real; 3]) {
    let mut lo = [Real::MAX; 3];
    let mut hi = [Real::MIN; 3];
    for v in t {
        for k in 0..3 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo, hi)
}

/// Every pair (i, j), i < j, of triangles that share no vertex index and intersect (exact,
/// [`triangles_intersect`]), sorted.
///
/// `positions` (m) are indexed by the `faces`' vertex indices; triangles sharing a vertex or an
/// edge are adjacent and never reported. Broad phase: sort and sweep of the triangles' bounding
/// boxes along the coordinate with the largest spread of box centres, then the full box test;
/// deterministic (no hashing, no threads). Indices must be in range (the caller validates).
pub fn self_intersections(positions: &[Point3], faces: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let tris: Vec<[Point3; 3]> = faces
        .iter()
        .map(|f| f.map(|v| positions[v as usize]))
        .collect();
    let boxes: Vec<([Real; 3], [Real; 3])> = tris.iter().map(bounds).collect();
    if boxes.is_empty() {
        return Vec::new();
    }
    let axis = (0..3)
        .max_by(|&i, &j| {
            let spread = |a: usize| {
                let (lo, hi) = boxes.iter().fold((Real::MAX, Real::MIN), |(lo, hi), b| {
                    let c = b.0[a] + b.1[a];
                    (lo.min(c), hi.max(c))
                });
                hi - lo
            };
            spread(i).total_cmp(&spread(j))
        })
        .unwrap_or(0);
    let mut order: Vec<u32> = (0..faces.len() as u32).collect();
    order.sort_by(|&i, &j| {
        boxes[i as usize].0[axis]
            .total_cmp(&boxes[j as usize].0[axis])
            .then(i.cmp(&j))
    });
    let mut out = Vec::new();
    for (n, &i) in order.iter().enumerate() {
        let (lo_i, hi_i) = boxes[i as usize];
        for &j in &order[n + 1..] {
            let (lo_j, hi_j) = boxes[j as usize];
            if lo_j[axis] > hi_i[axis] {
                break;
            }
            if (0..3).any(|k| lo_j[k] > hi_i[k] || lo_i[k] > hi_j[k]) {
                continue;
            }
            let (fi, fj) = (faces[i as usize], faces[j as usize]);
            if fi.iter().any(|v| fj.contains(v)) {
                continue;
            }
            if triangles_intersect(&tris[i as usize], &tris[j as usize]) {
                out.push((i.min(j), i.max(j)));
            }
        }
    }
    out.sort_unstable();
    out
}
