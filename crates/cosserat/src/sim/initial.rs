//! The initial state: pinned vertices at their t = 0 positions ([`Simulation::try_new`]), and a
//! state given before the first step ([`Simulation::set_initial_state`]), with the stable-step
//! estimate and dt renewed at it.

use crate::ids::VertexId;
use crate::math::{Point3, Vec3};

use super::error::SimError;
use super::stability::{nice_floor, Renewal};
use super::{Simulation, TimeStep};

impl Simulation {
    /// Moves the vertices of every group whose target is not the rest position to their pin
    /// position at the current time (velocities untouched). Groups with the rest target are left
    /// alone, so that a simulation without targets starts bitwise at its mesh's positions.
    pub(super) fn place_targeted_pins(&mut self) {
        let t = self.state.time;
        for i in 0..self.n_vertices() {
            let Some(g) = self.pinned[i] else { continue };
            if self.pins[g as usize].target.is_rest() {
                continue;
            }
            if let Some(p) = self.pin_position(i, t) {
                self.state.positions[i] = p;
            }
        }
    }

    /// Sets the state the first step starts from: `positions` (m) and `velocities` (m/s), one
    /// per vertex in vertex order, at the current time (0). Pinned vertices are then put at
    /// their pin position [`Self::pin_position`]`(i, 0)` with the pin's velocity
    /// [`Self::pin_velocity`]`(i, 0)`, whatever was given for them.
    ///
    /// What the first step then sees, by design:
    /// - forces: the step evaluates them at the positions it finds (and this call evaluates
    ///   them once, so that [`Self::internal_forces`], [`Self::vertex_stress`] and
    ///   [`Self::force_residual`] describe the new state at once);
    /// - the stable step: when the stability check is on, the estimate
    ///   ([`Self::critical_dt`]) is renewed **at the new state** (40 power iterations, as at
    ///   construction: a pre-stretched sheet is stiffer than at rest); a dt chosen as
    ///   [`TimeStep::Stable`] is re-chosen from it, a [`TimeStep::Fixed`] dt is checked
    ///   against it (or the sub-step count renewed when sub-stepping is on);
    /// - the energy budget of the blow-up guard starts at the first step from the state it finds
    ///   (so the initial elastic and kinetic energy are part of it).
    ///
    /// # Errors
    /// [`SimError::AlreadyStarted`] after the first step; [`SimError::InitialStateSize`],
    /// [`SimError::InitialStateNonFinite`]; [`SimError::TimeStepTooLarge`] when a fixed dt is
    /// above the estimate at the new state (without sub-stepping), or
    /// [`SimError::NoStableEstimate`] when a [`TimeStep::Stable`] dt finds none. On error the
    /// simulation is unchanged.
    pub fn set_initial_state(
        &mut self,
        positions: Vec<Point3>,
        velocities: Vec<Vec3>,
    ) -> Result<(), SimError> {
        let n = self.n_vertices();
        if self.state.step > 0 || self.guard.budget.is_some() {
            return Err(SimError::AlreadyStarted {
                step: self.state.step,
            });
        }
        for (quantity, len) in [
            ("positions", positions.len()),
            ("velocities", velocities.len()),
        ] {
            if len != n {
                return Err(SimError::InitialStateSize {
                    quantity,
                    len,
                    n_vertices: n,
                });
            }
        }
        for (i, (p, v)) in positions.iter().zip(&velocities).enumerate() {
            let bad = if !p.iter().all(|c| c.is_finite()) {
                Some("position")
            } else if !v.iter().all(|c| c.is_finite()) {
                Some("velocity")
            } else {
                None
            };
            if let Some(quantity) = bad {
                return Err(SimError::InitialStateNonFinite {
                    vertex: VertexId(i as u32),
                    quantity,
                });
            }
        }
        let old = (
            std::mem::replace(&mut self.state.positions, positions),
            std::mem::replace(&mut self.state.velocities, velocities),
        );
        // Not the continuation of an implicit step (BDF2's history, the reused evaluation).
        self.evaluated = None;
        self.history.previous = None;
        let t = self.state.time;
        for i in 0..n {
            if let (Some(p), Some(v)) = (self.pin_position(i, t), self.pin_velocity(i, t)) {
                self.state.positions[i] = p;
                self.state.velocities[i] = v;
            }
        }
        if let Err(e) = self
            .check_contact_start()
            .and_then(|()| self.renew_dt_at_state())
        {
            self.state.positions = old.0;
            self.state.velocities = old.1;
            // dt, sub-steps, estimate and renewal buffers are only written on success.
            self.evaluate_internal();
            return Err(e);
        }
        self.evaluate_internal();
        Ok(())
    }

    /// The stable-step estimate (when the check is on) at the current state, as at
    /// construction, and dt re-chosen ([`TimeStep::Stable`]) or re-checked from it. On error
    /// nothing but the step's force buffers has changed.
    pub(super) fn renew_dt_at_state(&mut self) -> Result<(), SimError> {
        if self.critical_dt.is_none() {
            return Ok(());
        }
        let mut buffers = Renewal::new(&self.pinned);
        let critical = self.power_iteration(&mut buffers, 40);
        let dt = match self.time_step {
            TimeStep::Fixed(dt) => dt,
            TimeStep::Stable { fraction } => {
                if !critical.is_finite() {
                    return Err(SimError::NoStableEstimate {
                        why: "the sheet has no stiffness to estimate it from",
                    });
                }
                nice_floor(fraction * critical)
            }
        };
        let substep = self.renewal.is_some();
        self.apply_dt(dt, Some(critical), substep)?;
        self.critical_dt = Some(critical);
        if substep {
            self.renewal = Some(Box::new(buffers));
        }
        Ok(())
    }
}
