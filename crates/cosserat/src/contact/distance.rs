//! Unsigned distances between mesh primitives, by closest points, with the weights that give
//! their gradients.
//!
//! For a distance d = |Σ_k w_k x_k| between the closest points of two primitives (w_k the
//! barycentric weights, + on the first primitive, − on the second), the envelope theorem gives
//! ∂d/∂x_k = w_k u with u the unit vector from the second closest point to the first (the
//! weights are held at their optimum). [`Closest`] carries d, u and the w_k of the (up to four)
//! vertices, in the order of the call's arguments. Lengths in m.

use crate::math::{Point3, Real, Vec3};

/// Closest points of two primitives: distance, direction and the vertex weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// The distance d ≥ 0 (m).
    pub distance: Real,
    /// Unit vector from the second primitive's closest point to the first's (any unit vector
    /// when d = 0).
    pub direction: Vec3,
    /// Weights w_k of the vertices (order of the arguments): ∂d/∂x_k = w_k · direction.
    pub weights: [Real; 4],
}

/// Barycentric coordinates (of a, b, c) of the point of triangle abc nearest to p (Ericson,
/// *Real-Time Collision Detection* §5.1.5: the Voronoi regions of vertices, edges and face).
pub fn closest_on_triangle(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> [Real; 3] {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    [1.0 - v - w, v, w]
}

/// Parameters (s, t) ∈ [0, 1]² of the closest points p0 + s(p1 − p0) and q0 + t(q1 − q0) of
/// two segments (Ericson §5.1.9; degenerate segments treated as points).
pub fn closest_on_segments(p0: &Point3, p1: &Point3, q0: &Point3, q1: &Point3) -> (Real, Real) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let tiny = 1e-300;
    if a <= tiny && e <= tiny {
        return (0.0, 0.0);
    }
    if a <= tiny {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= tiny {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    // Parallel segments (denom ≈ 0): any s, take 0.
    let mut s = if denom > 1e-14 * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

fn closest(diff: Vec3, weights: [Real; 4]) -> Closest {
    let distance = diff.norm();
    let direction = if distance > 0.0 {
        diff / distance
    } else {
        Vec3::z()
    };
    Closest {
        distance,
        direction,
        weights,
    }
}

/// Point p against triangle abc: d = |p − (αa + βb + γc)|, weights (1, −α, −β, −γ).
pub fn point_triangle(p: &Point3, a: &Point3, b: &Point3, c: &Point3) -> Closest {
    let [u, v, w] = closest_on_triangle(p, a, b, c);
    let q = a.coords * u + b.coords * v + c.coords * w;
    closest(p.coords - q, [1.0, -u, -v, -w])
}

/// Segment p0p1 against segment q0q1: weights (1 − s, s, −(1 − t), −t).
pub fn edge_edge(p0: &Point3, p1: &Point3, q0: &Point3, q1: &Point3) -> Closest {
    let (s, t) = closest_on_segments(p0, p1, q0, q1);
    let a = p0.coords * (1.0 - s) + p1.coords * s;
    let b = q0.coords * (1.0 - t) + q1.coords * t;
    closest(a - b, [1.0 - s, s, -(1.0 - t), -t])
}
