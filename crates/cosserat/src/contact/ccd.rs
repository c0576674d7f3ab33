//! Continuous collision detection: the largest fraction α ∈ (0, 1] of a linear motion
//! x + α Δx over which a pair's gap stays positive.
//!
//! Additive CCD (Li, Kaufman, Jiang, *Codimensional Incremental Potential Contact*, 2021, §4):
//! conservative advancement on the distance d between the primitives. Removing the mean
//! displacement, l = max_k |Δx_k| over the first primitive + max over the second bounds the rate
//! at which d can shrink, so advancing by (d − t)/l never passes through the thickness t. The
//! iteration stops once the gap d − t falls below s (d₀ − t) (s = [`SEPARATION`]), so the
//! returned α leaves at least that fraction of the starting gap: never a touching state.

use crate::math::{Point3, Real, Vec3};

use super::distance::{edge_edge, point_triangle};

/// The fraction s of the starting gap that CCD keeps.
pub const SEPARATION: Real = 0.1;

/// Iterations after which the advancement gives up and returns the fraction reached (which is
/// still safe).
const MAX_ITERATIONS: u32 = 256;

/// Which pair of primitives: the four vertices' layout of [`super::distance`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairKind {
    /// Point (x₀) against triangle (x₁, x₂, x₃).
    PointTriangle,
    /// Edge (x₀, x₁) against edge (x₂, x₃).
    EdgeEdge,
}

fn distance(kind: PairKind, x: &[Point3; 4]) -> Real {
    match kind {
        PairKind::PointTriangle => point_triangle(&x[0], &x[1], &x[2], &x[3]).distance,
        PairKind::EdgeEdge => edge_edge(&x[0], &x[1], &x[2], &x[3]).distance,
    }
}

/// Additive CCD of a pair moving from `x` by `dx` with thickness t (m): the safe fraction
/// α ∈ [0, 1] (1 when the gap never falls below s(d₀ − t)). `x` must start with d₀ > t.
pub fn pair_toi(kind: PairKind, x: &[Point3; 4], dx: &[Vec3; 4], t: Real) -> Real {
    let mean = (dx[0] + dx[1] + dx[2] + dx[3]) / 4.0;
    let rel = dx.map(|d| d - mean);
    let split = match kind {
        PairKind::PointTriangle => 1,
        PairKind::EdgeEdge => 2,
    };
    let max = |r: &[Vec3]| r.iter().map(|v| v.norm()).fold(0.0, Real::max);
    let l = max(&rel[..split]) + max(&rel[split..]);
    if l <= 0.0 {
        return 1.0;
    }
    let mut y = *x;
    let d0 = distance(kind, &y);
    let target = SEPARATION * (d0 - t);
    let mut alpha = 0.0;
    let mut step = (1.0 - SEPARATION) * (d0 - t) / l;
    for _ in 0..MAX_ITERATIONS {
        if alpha + step >= 1.0 {
            // The rest of the motion cannot close the gap to the target.
            return 1.0;
        }
        for k in 0..4 {
            y[k] += rel[k] * step;
        }
        let d = distance(kind, &y);
        // The first advance lands at ≥ s (d₀ − t) by construction (up to round-off): keep it.
        if alpha > 0.0 && d - t < target {
            return alpha;
        }
        alpha += step;
        step = 0.9 * (d - t) / l;
    }
    alpha
}

/// Conservative advancement of one point moving from x by Δx against a signed distance
/// function `gap` (gap(x) = d(x) − t, 1-Lipschitz): the safe fraction α ∈ [0, 1].
pub fn point_toi(x: &Point3, dx: &Vec3, gap: impl Fn(&Point3) -> Real) -> Real {
    let l = dx.norm();
    if l <= 0.0 {
        return 1.0;
    }
    let g0 = gap(x);
    let target = SEPARATION * g0;
    let mut alpha = 0.0;
    let mut step = (1.0 - SEPARATION) * g0 / l;
    for _ in 0..MAX_ITERATIONS {
        if alpha + step >= 1.0 {
            // Check the end point too: beyond it the motion stops.
            let g = gap(&(x + dx));
            if g >= target {
                return 1.0;
            }
            step = 0.5 * (1.0 - alpha);
        }
        let g = gap(&(x + dx * (alpha + step)));
        if alpha > 0.0 && g < target {
            return alpha;
        }
        alpha += step;
        step = 0.9 * g / l;
    }
    alpha
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_thrown_through_a_triangle_stops_before_it() {
        let tri = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let x = [Point3::new(0.2, 0.2, 0.5), tri[0], tri[1], tri[2]];
        let dx = [
            Vec3::new(0.0, 0.0, -10.0),
            Vec3::zeros(),
            Vec3::zeros(),
            Vec3::zeros(),
        ];
        let t = 1e-3;
        let a = pair_toi(PairKind::PointTriangle, &x, &dx, t);
        // The gap at α is positive and below the start; exact crossing at α = 0.05.
        let z = 0.5 - 10.0 * a;
        assert!(z > t && z - t >= SEPARATION * (0.5 - t) * 0.999, "z = {z}");
        assert!(a < 0.05 && a > 0.04, "α = {a}");
        // Moving away: the whole step.
        let away = [
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::zeros(),
            Vec3::zeros(),
            Vec3::zeros(),
        ];
        assert_eq!(pair_toi(PairKind::PointTriangle, &x, &away, t), 1.0);
    }

    #[test]
    fn crossing_edges_stop_short_and_parallel_motion_is_free() {
        let x = [
            Point3::new(-1.0, 0.0, 0.1),
            Point3::new(1.0, 0.0, 0.1),
            Point3::new(0.0, -1.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let down = Vec3::new(0.0, 0.0, -1.0);
        let dx = [down, down, Vec3::zeros(), Vec3::zeros()];
        let a = pair_toi(PairKind::EdgeEdge, &x, &dx, 0.0);
        assert!(a < 0.1 && a > 0.08, "α = {a}");
        let side = Vec3::new(0.0, 0.0, 0.0);
        assert_eq!(
            pair_toi(PairKind::EdgeEdge, &x, &[side; 4], 0.0),
            1.0,
            "no motion"
        );
    }

    #[test]
    fn a_point_does_not_tunnel_through_a_thin_slab() {
        // Slab |z| ≤ 0.5 mm, thickness 0.1 mm; the point jumps 1 m across it.
        let gap = |p: &Point3| p.z.abs() - 0.5e-3 - 1e-4;
        let x = Point3::new(0.0, 0.0, 0.5);
        let a = point_toi(&x, &Vec3::new(0.0, 0.0, -1.0), gap);
        let z = 0.5 - a;
        assert!(z > 0.6e-3, "z = {z}");
        // The first advance covers (1 − s) of the starting gap g₀ = 0.4994 m; the next one would
        // end below s g₀, so it stops there.
        let g0 = 0.5 - 0.6e-3;
        assert!((a - (1.0 - SEPARATION) * g0).abs() < 1e-12, "α = {a}");
    }
}
