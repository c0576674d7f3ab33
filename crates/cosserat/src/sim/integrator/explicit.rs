//! Explicit symplectic Euler with implicit damping (paper eq 29 with the damping term of eq 1;
//! spec §3.11, D9, D10). Per sub-step of size h, for every free vertex i with lumped mass
//! m_i = μ A_i (kg) and damping c_i = ϱ A_i (kg/s):
//! ```text
//! v_i ← (m_i v_i + h (F_i^int + m_i g + F_i^ext)) / (m_i + h c_i)   (damping implicit)
//! r_i ← r_i + h v_i                                                  (uses the NEW velocity)
//! ```
//! With an air load (`super::super::air`) its drag is implicit too, like the damping: F^ext
//! holds D_i w_i and the air's −D_i v_i acts on the new velocity,
//! v_i ← ((m_i + h c_i) I + h D_i)⁻¹ (m_i v_i + h (F_i^int + m_i g + F_i^ext)), with the drag
//! matrix D_i (kg/s, symmetric PSD) of the sub-step's start: the air cannot destabilise the
//! step, however light the cloth or strong the wind.
//! Pinned vertices are put at their pin position at the sub-step's end
//! ([`Simulation::pin_position`]).

use crate::ids::VertexId;
use crate::math::{Mat3, Real, Vec3};

use super::super::guard::Measured;
use super::super::Simulation;

/// What one pass of the update finds, besides the new state.
pub(in crate::sim) struct Pass {
    /// The measurements at the sub-step's start state (r_n, v_n).
    pub measured: Measured,
    /// Work of the non-conservative loads on the free part and of the pins through the
    /// internal forces over the sub-step (J), left end of the pins' trapezoid rule.
    pub work: Real,
    /// Σ_pins F_int(t_n) · Δr (J), the pins' left-end term kept for the trapezoid rule.
    pub pin_dot: Real,
    /// max |v_{n+1}|² (m²/s²).
    pub speed2: Real,
    /// The first vertex whose new position or velocity is not finite.
    pub bad: Option<(VertexId, &'static str)>,
}

impl Simulation {
    /// One pass over the vertices: the measurements at (r_n, v_n) (as `measure`), the backup of
    /// the step's start state (when `backup`, the first sub-step), and the update to
    /// (r_{n+1}, v_{n+1}) at time `t1` with sub-step `h` (s) under gravity `gravity` (m/s²)
    /// and the stored internal and external forces (N), with the air's drag matrices `drag`
    /// (kg/s per vertex; empty without an air load) implicit in the new velocity.
    pub(in crate::sim) fn explicit_pass(
        &mut self,
        h: Real,
        t1: Real,
        gravity: Vec3,
        backup: bool,
        drag: &[Mat3],
    ) -> Pass {
        let has_external = !self.external.is_empty();
        let mut measured = Measured::default();
        let mut work = 0.0;
        let mut pin_dot = 0.0;
        let mut speed2: Real = 0.0;
        let mut bad = None;
        let damping = self.material.damping;
        for i in 0..self.state.positions.len() {
            let pin = self.pin_position(i, t1);
            let r = &mut self.state.positions[i];
            let v = &mut self.state.velocities[i];
            let f = self.internal_forces[i];
            let m = self.masses[i];
            let free = self.pinned[i].is_none();
            measured.add(i, m, (r, v), &f, gravity, free);
            if backup {
                self.backup.0[i] = *r;
                self.backup.1[i] = *v;
            }
            match pin {
                Some(target) => {
                    // Work the pin does on the free part through the internal forces.
                    let d = f.dot(&(target - *r));
                    work -= d;
                    pin_dot += d;
                    *v = (target - *r) / h;
                    *r = target;
                }
                None => {
                    let c = damping * self.reference.rest_areas[i];
                    let ext = if has_external {
                        self.external[i]
                    } else {
                        Vec3::zeros()
                    };
                    let momentum = *v * m + (f + (gravity * m + ext)) * h;
                    // Work of the non-conservative loads (gravity has its potential).
                    let load = match drag.get(i) {
                        None => {
                            *v = momentum / (m + h * c);
                            ext
                        }
                        Some(d) => {
                            let a = Mat3::identity() * (m + h * c) + d * h;
                            // a is symmetric positive definite (m > 0, D PSD); a failed
                            // factor means non-finite input, reported by the check below.
                            *v = a
                                .cholesky()
                                .map_or(Vec3::repeat(Real::NAN), |l| l.solve(&momentum));
                            ext - d * *v
                        }
                    };
                    let dr = *v * h;
                    *r += dr;
                    work += load.dot(&dr);
                }
            }
            let v2 = v.norm_squared();
            speed2 = speed2.max(v2);
            if bad.is_none() {
                if !r.iter().all(|c| c.is_finite()) {
                    bad = Some((VertexId(i as u32), "position"));
                } else if !v2.is_finite() {
                    bad = Some((VertexId(i as u32), "velocity"));
                }
            }
        }
        Pass {
            measured,
            work,
            pin_dot,
            speed2,
            bad,
        }
    }
}
