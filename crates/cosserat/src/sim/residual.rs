//! The static force balance of the current state: the stop test of dynamic relaxation.
//!
//! Dynamic relaxation runs the damped dynamics until the sheet is at rest; "at rest" means both
//! that the sheet has stopped (max |v| small) and that it is in equilibrium (the nodal forces
//! balance). The second is measured here as the force residual over the free vertices,
//! ‖F_int + F_ext‖ against ‖F_ext‖ (damping, which vanishes at rest, is left out).

use crate::math::{Real, Vec3};

use super::Simulation;

/// The force balance of one state over the free (unpinned) vertices ([`Simulation::force_residual`]).
///
/// Norms are Euclidean over all free vertices' nodal force vectors (3 components each), in N.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForceResidual {
    /// ‖F_int + F_ext‖: the out-of-balance force (N); 0 in exact equilibrium.
    pub residual: Real,
    /// ‖F_ext‖: the applied load (N), gravity m_i g included; 0 for an unloaded sheet.
    pub load: Real,
    /// Largest speed |v_i| of a free vertex (m/s).
    pub max_speed: Real,
}

impl ForceResidual {
    /// The relative residual ‖F_int + F_ext‖ / ‖F_ext‖ (dimensionless); for an unloaded sheet
    /// (‖F_ext‖ = 0) the absolute ‖F_int‖ in N instead, so that it still tends to 0 at rest.
    #[must_use]
    pub fn relative(&self) -> Real {
        if self.load > 0.0 {
            self.residual / self.load
        } else {
            self.residual
        }
    }
}

impl Simulation {
    /// The static force balance at the current positions, velocities and time: recomputes the
    /// geometry and internal forces (as [`Self::energies`] does) and the external loads of the
    /// step (gravity m_i g, region loads active at the current time, wind drag at the current
    /// velocities), then sums over the free vertices. Pinned vertices are left out: their
    /// reactions balance whatever acts on them.
    ///
    /// Cost: one force evaluation. It changes nothing a later [`Self::step`] reads (the step
    /// recomputes every buffer it touches from the state), so calling it between steps leaves
    /// the trajectory bitwise unchanged. Never fails; a non-finite state gives non-finite norms.
    pub fn force_residual(&mut self) -> ForceResidual {
        self.evaluate_internal();
        self.assemble_external(self.state.time);
        let gravity = self.gravity_acceleration();
        let (mut r2, mut l2, mut speed2) = (0.0, 0.0, 0.0_f64);
        for (i, f_int) in self.internal_forces.iter().enumerate() {
            if self.pinned[i].is_some() {
                continue;
            }
            let mut f_ext: Vec3 = gravity * self.masses[i];
            if let Some(e) = self.external.get(i) {
                f_ext += e;
            }
            r2 += (f_int + f_ext).norm_squared();
            l2 += f_ext.norm_squared();
            speed2 = speed2.max(self.state.velocities[i].norm_squared());
        }
        ForceResidual {
            residual: r2.sqrt(),
            load: l2.sqrt(),
            max_speed: speed2.sqrt(),
        }
    }
}
