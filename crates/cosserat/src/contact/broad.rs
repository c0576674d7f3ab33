//! Broad phase: a uniform grid of axis-aligned boxes (a spatial hash).
//!
//! Kept here rather than taken from a crate: the queries need swept, inflated boxes of
//! primitives that change every Newton iterate, results in a deterministic order (sorted ids)
//! whatever the hashing, and nothing else a BVH crate would bring.

use std::collections::HashMap;

use crate::math::{Point3, Real};

/// An axis-aligned box [lo, hi] (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub lo: Point3,
    /// Upper corner.
    pub hi: Point3,
}

impl Aabb {
    /// The box of points, grown by `margin` (m) on every side.
    pub fn of(points: &[Point3], margin: Real) -> Self {
        let mut lo = points[0];
        let mut hi = points[0];
        for p in &points[1..] {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        for k in 0..3 {
            lo[k] -= margin;
            hi[k] += margin;
        }
        Self { lo, hi }
    }

    /// Whether two boxes overlap (closed).
    pub fn overlaps(&self, o: &Aabb) -> bool {
        (0..3).all(|k| self.lo[k] <= o.hi[k] && o.lo[k] <= self.hi[k])
    }

    /// The largest side (m).
    pub fn extent(&self) -> Real {
        (0..3).map(|k| self.hi[k] - self.lo[k]).fold(0.0, Real::max)
    }
}

/// Boxes binned into cubic cells of side `cell` (m).
#[derive(Debug, Clone)]
pub struct Grid {
    cell: Real,
    bins: HashMap<[i64; 3], Vec<u32>>,
    /// Boxes spanning more than [`MAX_CELLS`] cells, tested by every query.
    oversized: Vec<u32>,
    boxes: Vec<Aabb>,
}

/// The most cells one box is binned into, or one query visits, before a linear scan is cheaper.
const MAX_CELLS: i64 = 4096;

fn cells(lo: &[i64; 3], hi: &[i64; 3]) -> i64 {
    (0..3)
        .map(|k| (hi[k] - lo[k] + 1).max(1))
        .fold(1i64, i64::saturating_mul)
}

impl Grid {
    /// A grid of the boxes (id = index) with cells of about the mean box size, at least
    /// `min_cell` (m).
    pub fn new(boxes: Vec<Aabb>, min_cell: Real) -> Self {
        let mean = boxes.iter().map(Aabb::extent).sum::<Real>() / boxes.len().max(1) as Real;
        let cell = mean.max(min_cell).max(1e-12);
        let mut bins: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut oversized = Vec::new();
        for (id, b) in boxes.iter().enumerate() {
            let (lo, hi) = (Self::key(cell, &b.lo), Self::key(cell, &b.hi));
            if cells(&lo, &hi) > MAX_CELLS {
                oversized.push(id as u32);
                continue;
            }
            for i in lo[0]..=hi[0] {
                for j in lo[1]..=hi[1] {
                    for k in lo[2]..=hi[2] {
                        bins.entry([i, j, k]).or_default().push(id as u32);
                    }
                }
            }
        }
        Self {
            cell,
            bins,
            oversized,
            boxes,
        }
    }

    fn key(cell: Real, p: &Point3) -> [i64; 3] {
        [0, 1, 2].map(|k| (p[k] / cell).floor() as i64)
    }

    /// The ids of the boxes overlapping `q`, sorted, each once, into `out` (cleared first).
    pub fn query(&self, q: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        let (lo, hi) = (Self::key(self.cell, &q.lo), Self::key(self.cell, &q.hi));
        if cells(&lo, &hi) > MAX_CELLS {
            out.extend(
                (0..self.boxes.len() as u32).filter(|&id| self.boxes[id as usize].overlaps(q)),
            );
            return;
        }
        out.extend(
            self.oversized
                .iter()
                .filter(|&&id| self.boxes[id as usize].overlaps(q)),
        );
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    if let Some(ids) = self.bins.get(&[i, j, k]) {
                        out.extend(
                            ids.iter()
                                .filter(|&&id| self.boxes[id as usize].overlaps(q)),
                        );
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }
}
