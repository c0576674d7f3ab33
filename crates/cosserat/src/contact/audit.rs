//! Checks independent of the contact solver: exact triangle–triangle intersection between
//! non-adjacent cloth triangles, and the clearance of cloth vertices to the colliders.
//!
//! * [`self_intersections`] (from [`super::intersect`]): every pair of cloth triangles that share
//!   no vertex and intersect, by an exact test with its own broad phase;
//! * [`clearance`]: per vertex and collider the signed distance of [`Collider::proximity`] (an
//!   analytic or BVH query of the rigid shape, not the solver's), summarised.

pub use super::intersect::{self_intersections, triangles_intersect};

use super::collider::Collider;
use crate::math::{Point3, Real};

/// How far the cloth's vertices are from the colliders at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// min over vertices i and colliders c of d_c(x_i) − thickness_c (m): ≥ 0 when every vertex
    /// keeps its collider's contact thickness, < 0 inside the thickness layer; +∞ without
    /// colliders or vertices.
    pub min_gap: Real,
    /// The minimum signed distance d_c(x_i) itself (m, +∞ without colliders).
    pub min_distance: Real,
    /// The vertex and collider of `min_gap` (`None` without colliders or vertices).
    pub closest: Option<(usize, usize)>,
    /// Vertices with d_c(x_i) < 0 for some collider (inside a body).
    pub penetrating: usize,
    /// Vertices with d_c(x_i) < thickness_c for some collider (inside the contact layer;
    /// includes the penetrating ones).
    pub within_thickness: usize,
}

/// The clearance of the cloth `positions` (m) to `colliders` at time t (s); a non-finite
/// position counts as penetrating and makes `min_gap` NaN.
pub fn clearance(positions: &[Point3], colliders: &[Collider], t: Real) -> Clearance {
    let mut out = Clearance {
        min_gap: Real::INFINITY,
        min_distance: Real::INFINITY,
        closest: None,
        penetrating: 0,
        within_thickness: 0,
    };
    if colliders.is_empty() {
        return out;
    }
    for (i, x) in positions.iter().enumerate() {
        let mut inside = false;
        let mut layer = false;
        for (c, col) in colliders.iter().enumerate() {
            let d = col.proximity(x, t).distance;
            let gap = d - col.thickness;
            if !(d >= 0.0) {
                inside = true;
            }
            if !(gap >= 0.0) {
                layer = true;
            }
            // NaN sticks once seen.
            if !out.min_gap.is_nan() && !(gap >= out.min_gap) {
                out.min_gap = gap;
                out.closest = Some((i, c));
            }
            if !out.min_distance.is_nan() && !(d >= out.min_distance) {
                out.min_distance = d;
            }
        }
        out.penetrating += usize::from(inside);
        out.within_thickness += usize::from(layer);
    }
    out
}
