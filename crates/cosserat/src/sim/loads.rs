//! External loads: gravity (a body force per unit mass), region forces, wind drag, the
//! aerodynamic forces of a wind field (`super::air`); their validation and their nodal forces.

use crate::ids::VertexId;
use crate::math::{Mat3, Real, Vec3};

use super::air::Air;

use super::error::{SimError, Subject};
use super::Simulation;

/// An external load.
#[derive(Debug, Clone, PartialEq)]
pub enum Load {
    /// Body force per unit mass F (eq 1), e.g. gravity (0, 0, −9.81): nodal force m_i g.
    Gravity {
        /// Acceleration g (m/s²).
        acceleration: Vec3,
    },
    /// A total force spread over a vertex set in proportion to rest area, active for
    /// `start ≤ t < end` (the paper's pull at the centre, then release).
    Region {
        /// Name used in messages.
        name: String,
        /// Loaded vertices.
        vertices: Vec<VertexId>,
        /// Total force (N).
        force: Vec3,
        /// Start time (s).
        start: Real,
        /// End time (s); may be infinite.
        end: Real,
    },
    /// Aerodynamic drag on the sheet's normal motion relative to a wind (a flag):
    /// F_i = k A_i ((w − v_i) · n_i) n_i, with n_i the current vertex normal.
    Wind {
        /// Wind velocity w (m/s).
        velocity: Vec3,
        /// Drag coefficient k (kg/(m² s)).
        drag: Real,
    },
    /// The aerodynamic forces of a wind field w(x, t) (`super::air`, eq. there):
    /// f_i = ½ ρ A_i (C_N |u| (u·n_i) n_i + C_f |u_t| u_t), u = w(x_i, t) − v_i, quadratic in
    /// the relative velocity, with pressure (drag and lift) and skin friction. Both integrators
    /// take it linearly implicit in the velocity (the drag matrix at the step's start applied
    /// to the end velocity); the static solve at zero velocity, as a dead load.
    Air(Air),
}

/// Checks load number `index` of a simulation of `n` vertices: finite parameters, vertex
/// indices in range, a non-empty region, start ≤ end.
pub(super) fn validate_load(load: &Load, index: usize, n: usize) -> Result<(), SimError> {
    let subject = || Subject::Load { index };
    let bad = |what: &str, why: &str| {
        Err(SimError::InvalidParameter {
            subject: subject(),
            why: format!("{what}: {why}"),
        })
    };
    match load {
        Load::Gravity { acceleration } => {
            if !acceleration.iter().all(|c| c.is_finite()) {
                return bad("gravity", "acceleration must be finite");
            }
        }
        Load::Region {
            name,
            vertices,
            force,
            start,
            end,
        } => {
            let what = format!("region load `{name}`");
            if vertices.is_empty() {
                return bad(&what, "selects no vertex");
            }
            if let Some(v) = vertices.iter().find(|v| v.idx() >= n) {
                return Err(SimError::VertexOutOfRange {
                    subject: subject(),
                    index: v.idx(),
                    n_vertices: n,
                });
            }
            if !force.iter().all(|c| c.is_finite()) || !start.is_finite() || end.is_nan() {
                return bad(
                    &what,
                    "force and start must be finite, end finite or infinite",
                );
            }
            if end < start {
                return bad(&what, "end time is before start time");
            }
        }
        Load::Wind { velocity, drag } => {
            if !(velocity.iter().all(|c| c.is_finite()) && drag.is_finite() && *drag >= 0.0) {
                return bad("wind", "velocity must be finite and drag ≥ 0");
            }
        }
        Load::Air(air) => {
            if !air.is_admissible() {
                return bad(
                    "air",
                    "the wind field must be finite, the density and the coefficients finite and ≥ 0",
                );
            }
        }
    }
    Ok(())
}

impl Simulation {
    /// The sum of the gravity loads' accelerations.
    pub(super) fn gravity_acceleration(&self) -> Vec3 {
        self.loads
            .iter()
            .filter_map(|l| match l {
                Load::Gravity { acceleration } => Some(*acceleration),
                _ => None,
            })
            .sum()
    }

    /// The non-gravity external nodal forces at time t and the current state into
    /// `self.external` (N); gravity, m_i g, is added in the update itself. Nothing to do (the
    /// buffer stays empty, or is emptied) when every load is gravity.
    pub(super) fn assemble_external(&mut self, t: Real) {
        self.assemble_external_with(t, None);
    }

    /// As [`Self::assemble_external`], but the aerodynamic loads ([`Load::Air`]) linearized as
    /// the integrators take them (`super::air`): into `self.external` goes D_i w_i, and into
    /// `self.drag` the drag matrices D_i (kg/s, per vertex, summed over the air loads), to act
    /// on the new velocity: f_i = D_i (w_i − v_{n+1,i}). D_i is made from the relative velocity
    /// w_i − v*_i, with v* = `predicted` when given (BDF2's extrapolation of the end velocity)
    /// and the current velocities otherwise. `self.drag` is left empty without an air load.
    pub(super) fn assemble_external_linearized(&mut self, t: Real, predicted: Option<&[Vec3]>) {
        self.drag.clear();
        self.assemble_external_with(t, Some(predicted));
    }

    /// The assembly; `linear` = `Some(predicted)` linearizes the air loads into `self.drag`.
    fn assemble_external_with(&mut self, t: Real, linear: Option<Option<&[Vec3]>>) {
        if self.loads.iter().all(|l| matches!(l, Load::Gravity { .. })) {
            self.external.clear();
            return;
        }
        // Sized once (the loads are public: one may be added after construction).
        self.external.resize(self.masses.len(), Vec3::zeros());
        let ext = &mut self.external;
        ext.iter_mut().for_each(|f| *f = Vec3::zeros());
        for load in &self.loads {
            match load {
                Load::Gravity { .. } => {}
                Load::Region {
                    vertices,
                    force,
                    start,
                    end,
                    ..
                } => {
                    if t >= *start && t < *end {
                        let total: Real = vertices
                            .iter()
                            .map(|v| self.reference.rest_areas[v.idx()])
                            .sum();
                        for v in vertices {
                            ext[v.idx()] += force * (self.reference.rest_areas[v.idx()] / total);
                        }
                    }
                }
                Load::Wind { velocity, drag } => {
                    for (i, f) in ext.iter_mut().enumerate() {
                        let n = self.geometry.normal(&self.reference.estimator, i);
                        let rel = (velocity - self.state.velocities[i]).dot(&n);
                        if rel.is_finite() {
                            *f += n * (drag * self.reference.rest_areas[i] * rel);
                        }
                    }
                }
                Load::Air(air) => {
                    if linear.is_some() {
                        self.drag.resize(ext.len(), Mat3::zeros());
                    }
                    for (i, f) in ext.iter_mut().enumerate() {
                        let n = self.geometry.normal(&self.reference.estimator, i);
                        let x = self.state.positions[i].coords;
                        let w = air.wind.velocity(&x, t);
                        let area = self.reference.rest_areas[i];
                        let (force, matrix) = match linear {
                            Some(predicted) => {
                                let v = predicted.map_or(self.state.velocities[i], |p| p[i]);
                                let m = air.drag_matrix(area, &n, &(w - v));
                                (m * w, Some(m))
                            }
                            None => {
                                let u = w - self.state.velocities[i];
                                (air.force(area, &n, &u), None)
                            }
                        };
                        // A cell without a normal (degenerate) or with a non-finite velocity
                        // gets no air load, as with the wind drag.
                        if force.iter().all(|c| c.is_finite()) {
                            *f += force;
                            if let Some(m) = matrix {
                                self.drag[i] += m;
                            }
                        }
                    }
                }
            }
        }
    }
}
