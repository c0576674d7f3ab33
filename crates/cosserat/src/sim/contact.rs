//! The simulation's side of contact ([`crate::contact`]): the start-state check, the barrier
//! stiffness of a solve, the feasible initial guess of an implicit step, and the explicit
//! integrator's collider response.
//!
//! What each integrator guarantees:
//! - **implicit / static**: every iterate Newton accepts keeps every collider gap d − t and every
//!   non-adjacent point–triangle and edge–edge distance above its thickness: the barrier is
//!   infinite at a zero gap and every line search starts from the CCD-safe fraction of the
//!   direction ([`crate::contact::ContactModel::max_step`]). Collider faces and edges are not
//!   tested against cloth faces: a sharp collider edge thinner than a cloth triangle can pass
//!   between its vertices.
//! - **explicit**: colliders only, per vertex: a vertex that would end a sub-step within a
//!   collider's thickness (its path tested by conservative advancement, so thin bodies are not
//!   tunnelled) is put back on the thickness layer and its velocity relative to the collider
//!   loses its normal approach; the tangential part obeys Coulomb's law (sticks when
//!   |v_t| ≤ μ_s |Δv_n|, else loses μ_k |Δv_n|). No self-contact.

use crate::contact::{ccd, Violation};
use crate::ids::VertexId;
use crate::math::{Point3, Real, Vec3};

use super::{SimError, Simulation};

impl Simulation {
    /// Refuses a state that violates a contact (at the current time).
    pub(in crate::sim) fn check_contact_start(&mut self) -> Result<(), SimError> {
        let time = self.state.time;
        let Some(model) = self.contact.as_mut() else {
            return Ok(());
        };
        model.prepare(time);
        match model.violation(&self.state.positions) {
            None => Ok(()),
            Some(Violation::Collider {
                vertex,
                collider,
                gap,
            }) => Err(SimError::StartsInCollider {
                vertex: VertexId(vertex),
                collider,
                gap,
            }),
            Some(Violation::SelfPair {
                kind,
                vertices: v,
                distance,
                thickness,
            }) => {
                let (first, second) = match kind {
                    ccd::PairKind::PointTriangle => (
                        format!("vertex {}", v[0]),
                        format!("triangle ({}, {}, {})", v[1], v[2], v[3]),
                    ),
                    ccd::PairKind::EdgeEdge => (
                        format!("edge {}–{}", v[0], v[1]),
                        format!("edge {}–{}", v[2], v[3]),
                    ),
                };
                Err(SimError::StartsInSelfContact {
                    first,
                    second,
                    distance,
                    thickness,
                })
            }
        }
    }

    /// The barrier stiffness κ (N/m), fixed for the simulation: the mean over the free vertices
    /// of m_i/h² + c_i/h (the inertia and damping weights of a step of the nominal dt; 0 for
    /// static solves) plus the stretch stiffness ζ, so that the barrier's curvature at half the
    /// activation gap (≈ 6.4 κ) is of the order of the diagonal of the rest of the Newton
    /// matrix.
    pub(in crate::sim) fn contact_kappa(&self) -> Real {
        let h = self.dt;
        let dynamic = matches!(self.integrator, super::Integrator::Implicit(_));
        let (mut sum, mut count) = (0.0, 0usize);
        for i in 0..self.masses.len() {
            if self.pinned[i].is_none() {
                if dynamic {
                    sum += self.masses[i] / (h * h)
                        + self.material.damping * self.reference.rest_areas[i] / h;
                }
                count += 1;
            }
        }
        sum / count.max(1) as Real + self.material.stretch
    }

    /// Whether the contact barrier is in the solved potential (implicit and static integrators).
    pub(in crate::sim) fn contact_has_barrier(&self) -> bool {
        self.contact.is_some() && self.integrator != super::Integrator::Explicit
    }

    /// Re-evaluates the contact terms at the current positions and time (their active set, as
    /// the last solve left it; a restored checkpoint calls it).
    pub(in crate::sim) fn contact_refresh(&mut self) {
        if !self.contact_has_barrier() {
            return;
        }
        let fixed: Vec<bool> = self.pinned.iter().map(Option::is_some).collect();
        let time = self.state.time;
        let model = self.contact.as_mut().expect("checked");
        model.prepare(time);
        let mut scratch = vec![Vec3::zeros(); fixed.len()];
        model.energy_gradient(&self.state.positions, &fixed, &mut scratch);
    }

    /// The work (J) of the contact forces F_c = −∇C at the current positions over the
    /// displacement from `start` (free vertices; 0 for the explicit integrator, whose response
    /// accounts for itself).
    pub(in crate::sim) fn contact_work(&mut self, start: &[Point3]) -> Real {
        if !self.contact_has_barrier() {
            return 0.0;
        }
        let fixed: Vec<bool> = self.pinned.iter().map(Option::is_some).collect();
        let model = self.contact.as_mut().expect("checked");
        let mut gradient = vec![Vec3::zeros(); fixed.len()];
        model.energy_gradient(&self.state.positions, &fixed, &mut gradient);
        gradient
            .iter()
            .zip(&self.state.positions)
            .zip(start)
            .map(|((g, x), x0)| -g.dot(&(x - x0)))
            .sum()
    }

    /// Sets up contact for a solve at time `t1` and moves the free vertices of the current
    /// positions toward `guess` as far as is safe: first out of colliders that moved into
    /// them, then the CCD-safe fraction of the way to `guess` (pins go to their targets in
    /// `guess` regardless). Returns that fraction (1 without contact).
    pub(in crate::sim) fn contact_start(&mut self, t1: Real, guess: &[Point3]) -> Real {
        let fixed: Vec<bool> = self.pinned.iter().map(Option::is_some).collect();
        let Some(model) = self.contact.as_mut() else {
            self.state.positions.copy_from_slice(guess);
            return 1.0;
        };
        model.prepare(t1);
        let x = &mut self.state.positions;
        model.push_out(x, &fixed);
        let dx: Vec<Vec3> = x
            .iter()
            .zip(guess)
            .zip(&fixed)
            .map(|((a, b), f)| if *f { Vec3::zeros() } else { b - a })
            .collect();
        let alpha = model.max_step(x, &dx);
        for i in 0..x.len() {
            x[i] = if fixed[i] {
                guess[i]
            } else {
                x[i] + dx[i] * alpha
            };
        }
        alpha
    }

    /// The explicit integrator's collider response after a sub-step from `x_old` (positions at
    /// the sub-step's start) ending at t1 under gravity g; returns the work it did on the free
    /// part (J: the change of ½ m v² − m g · x it made), for the energy budget.
    pub(in crate::sim) fn collider_response(
        &mut self,
        x_old: &[Point3],
        t1: Real,
        gravity: Vec3,
    ) -> Real {
        let Some(model) = self.contact.as_ref() else {
            return 0.0;
        };
        let start = crate::diagnostics::clock();
        let mut work = 0.0;
        for col in &model.options().colliders {
            for i in 0..self.state.positions.len() {
                if self.pinned[i].is_some() {
                    continue;
                }
                let x1 = self.state.positions[i];
                let q = col.proximity(&x1, t1);
                let gap = |p: &Point3| col.proximity(p, t1).distance - col.thickness;
                let dx = x1 - x_old[i];
                // Reached along the path (thin bodies): the safe fraction of the move.
                let alpha = if gap(&x_old[i]) > 0.0 {
                    ccd::point_toi(&x_old[i], &dx, gap)
                } else {
                    1.0
                };
                if alpha >= 1.0 && q.distance > col.thickness {
                    continue;
                }
                let p = if alpha < 1.0 {
                    col.proximity(&(x_old[i] + dx * alpha), t1)
                } else {
                    q
                };
                let n = p.normal;
                let m = self.masses[i];
                let (x_before, v_before) = (self.state.positions[i], self.state.velocities[i]);
                self.state.positions[i] = p.closest + n * col.thickness;
                let vc = col.velocity_at(&p.closest, t1);
                let v = self.state.velocities[i] - vc;
                let vn = v.dot(&n);
                if vn < 0.0 {
                    let vt = v - n * vn;
                    let dvn = -vn;
                    let speed = vt.norm();
                    let f = col.friction;
                    let vt = if speed <= f.static_coefficient * dvn {
                        Vec3::zeros()
                    } else {
                        vt * (1.0 - f.kinetic_coefficient * dvn / speed).max(0.0)
                    };
                    self.state.velocities[i] = vc + vt;
                }
                let (x_after, v_after) = (self.state.positions[i], self.state.velocities[i]);
                work += 0.5 * m * (v_after.norm_squared() - v_before.norm_squared())
                    - m * gravity.dot(&(x_after - x_before));
            }
        }
        crate::diagnostics::record(crate::diagnostics::Stage::Contact, start);
        work
    }
}
