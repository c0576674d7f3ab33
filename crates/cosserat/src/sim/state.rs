//! The simulation state: positions r, velocities v, time, step count.

use crate::ids::VertexId;
use crate::math::{Point3, Real, Vec3};

/// Positions, velocities and time.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// r_i (m).
    pub positions: Vec<Point3>,
    /// v_i = dr_i/dt (m/s).
    pub velocities: Vec<Vec3>,
    /// Simulated time (s).
    pub time: Real,
    /// Completed steps.
    pub step: u64,
}

impl State {
    /// The first vertex with a non-finite position or velocity.
    #[must_use]
    pub fn first_non_finite(&self) -> Option<(VertexId, &'static str)> {
        for (i, (p, v)) in self.positions.iter().zip(&self.velocities).enumerate() {
            if !p.iter().all(|c| c.is_finite()) {
                return Some((VertexId(i as u32), "position"));
            }
            if !v.iter().all(|c| c.is_finite()) {
                return Some((VertexId(i as u32), "velocity"));
            }
        }
        None
    }
}
