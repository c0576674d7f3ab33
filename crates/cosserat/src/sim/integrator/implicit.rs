//! Implicit time steps and static equilibrium on the exact discrete energy E_h (the
//! variational scheme), each a minimization solved by [`super::newton`].
//!
//! **Backward Euler** (first order): x_{n+1} minimizes the incremental potential
//! ```text
//! G(x) = Σ_i [ m_i |x_i − x̂_i|² / (2h²) + c_i |x_i − x_n,i|² / (2h) − (m_i g + f_i) · x_i ] + E_h(x),
//! x̂ = x_n + h v_n,          v_{n+1} = (x_{n+1} − x_n) / h,
//! ```
//! whose stationarity is m (v_{n+1} − v_n)/h = F_int(x_{n+1}) + m g + f − c v_{n+1}: the damping
//! c_i = ϱ A_i and the internal forces implicit, the external forces f (region loads, wind) taken
//! at the step's start state. The air's forces (`super::super::air`) are linearly implicit:
//! f_i = D_i (w_i − v_{n+1,i}) with the drag matrix D_i and the wind w_i at the start state, the
//! term ½ (x_i − x_n,i)ᵀ (D_i/h) (x_i − x_n,i) − D_i w_i · x_i in G (with BDF2's h′ and x̃).
//!
//! **BDF2** (second order, less dissipative): with h′ = 2h/3, x̃ = (4x_n − x_{n−1})/3 and
//! x̂ = x̃ + h′(4v_n − v_{n−1})/3 the same potential with h′ in place of h and x̃ as the damping
//! anchor; v_{n+1} = (x_{n+1} − x̃)/h′. Its first step is a backward Euler step.
//!
//! **Static**: x minimizes E_h(x) − Σ (m_i g + f_i) · x_i (no inertia); the velocities are set
//! to zero (the air's forces are those on the sheet at rest, at the start positions). When
//! Newton fails from the start state, the loads and the pins' displacements are applied in
//! increments (load stepping: 2, 4, … 64 equal increments, each solved from the last).
//!
//! Pins: eliminated (their vertices held at the pin position of the step's end time).

use crate::math::{Mat3, Point3, Real, Vec3};

use super::super::{SimError, Simulation};
use super::newton::{NewtonFailure, NewtonOptions, NewtonReport, NewtonState, Potential};

/// The implicit schemes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImplicitScheme {
    /// Backward Euler: first order, dissipative (an undamped mode of frequency ω loses the
    /// fraction 1 − 1/(1 + (ωh)²) of its energy per step).
    #[default]
    BackwardEuler,
    /// BDF2: second order, much less numerical damping at resolved frequencies.
    Bdf2,
}

impl ImplicitScheme {
    /// The name used in scene files and reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::BackwardEuler => "backward-euler",
            Self::Bdf2 => "bdf2",
        }
    }
}

/// Options of the implicit integrator. The default: backward Euler, Newton to a relative
/// residual of 1e-4 ([`NewtonOptions::implicit`]), no adaptive halving.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImplicitOptions {
    /// The scheme.
    pub scheme: ImplicitScheme,
    /// The Newton solver of each step.
    pub newton: NewtonOptions,
    /// On a failed Newton solve, retry the step as two half steps (recursively, at most
    /// [`MAX_STEP_HALVINGS`] levels) instead of failing at once.
    pub adaptive: bool,
}

impl Default for ImplicitOptions {
    fn default() -> Self {
        Self {
            scheme: ImplicitScheme::BackwardEuler,
            newton: NewtonOptions::implicit(),
            adaptive: false,
        }
    }
}

/// Deepest halving of an adaptive implicit step (a step is split into at most 2⁴ = 16 parts).
pub const MAX_STEP_HALVINGS: u32 = 4;

/// How each step advances the state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Integrator {
    /// Symplectic Euler with implicit damping (the paper's eq 29); limited by the stable dt.
    #[default]
    Explicit,
    /// An implicit scheme: one Newton solve per step; any dt.
    Implicit(ImplicitOptions),
    /// Static equilibrium at each step's end time (loads and pins at that time); velocities 0.
    Static(NewtonOptions),
}

impl Integrator {
    /// The name used in scene files and reports.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Explicit => "explicit",
            Self::Implicit(_) => "implicit",
            Self::Static(_) => "static",
        }
    }
}

/// What the Newton solves of one step did (summed over its sub-steps and retries).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SolveStats {
    /// Newton iterations.
    pub newton_iterations: u32,
    /// Linear (CG or direct) iterations.
    pub linear_iterations: u32,
    /// Force-sweep evaluations.
    pub evaluations: u32,
    /// The largest final relative residual of the step's solves.
    pub residual: Real,
    /// Failed solves that were retried as two half steps (adaptive stepping).
    pub halvings: u32,
    /// Load increments of a static solve (1 when the full load converged directly).
    pub load_steps: u32,
}

impl SolveStats {
    /// A converged solve: its work and its final residual.
    fn add(&mut self, r: &NewtonReport) {
        self.add_work(r);
        self.residual = self.residual.max(r.residual());
    }

    /// A failed attempt that was retried: its work only.
    fn add_work(&mut self, r: &NewtonReport) {
        self.newton_iterations += r.iterations;
        self.linear_iterations += r.linear_iterations;
        self.evaluations += r.evaluations;
    }
}

/// The static solve's report ([`Simulation::solve_static`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StaticReport {
    /// Totals.
    pub stats: SolveStats,
    /// Relative residual after each Newton iterate of the last load increment.
    pub residuals: Vec<Real>,
    /// The stopping test of the last solve (`"residual"` or `"step"`).
    pub criterion: &'static str,
}

/// The state before an implicit step (for BDF2 and for restoring on failure).
#[derive(Debug, Clone, Default)]
pub(in crate::sim) struct History {
    /// x_{n−1}, v_{n−1} and the step h that followed them (BDF2), when the last step was
    /// implicit.
    pub previous: Option<(Vec<Point3>, Vec<Vec3>, Real)>,
}

impl Simulation {
    fn newton_state(&mut self) -> Box<NewtonState> {
        match self.newton.take() {
            Some(s) => s,
            None => Box::new(NewtonState::new(self)),
        }
    }

    fn failure_error(&self, f: &NewtonFailure, time: Real) -> SimError {
        SimError::NewtonFailed {
            step: self.state.step,
            time,
            iterations: f.report.iterations,
            residual: f.report.residual(),
            reason: f.reason,
        }
    }

    /// One implicit step of size h from t0 (positions and velocities of the state at t0),
    /// adaptive halving included. The state is left at t0 + h on success, at t0 on failure.
    pub(in crate::sim) fn implicit_step(
        &mut self,
        options: &ImplicitOptions,
        t0: Real,
        h: Real,
        depth: u32,
        stats: &mut SolveStats,
    ) -> Result<(), SimError> {
        let x0 = self.state.positions.clone();
        let v0 = self.state.velocities.clone();
        let previous = self.history.previous.take();
        match self.implicit_substep(options, t0, h, previous.as_ref(), stats) {
            Ok(()) => {
                self.history.previous = Some((x0, v0, h));
                Ok(())
            }
            Err(f) => {
                // The failed attempt's work counts too.
                stats.add_work(&f.report);
                self.state.positions.copy_from_slice(&x0);
                self.state.velocities.copy_from_slice(&v0);
                self.history.previous = previous;
                if options.adaptive && depth < MAX_STEP_HALVINGS {
                    stats.halvings += 1;
                    // Two half steps, backward Euler for the first (the history has another dt).
                    self.history.previous = None;
                    self.implicit_step(options, t0, 0.5 * h, depth + 1, stats)?;
                    self.implicit_step(options, t0 + 0.5 * h, 0.5 * h, depth + 1, stats)
                } else {
                    self.evaluate_internal();
                    Err(self.failure_error(&f, t0))
                }
            }
        }
    }

    fn implicit_substep(
        &mut self,
        options: &ImplicitOptions,
        t0: Real,
        h: Real,
        previous: Option<&(Vec<Point3>, Vec<Vec3>, Real)>,
        stats: &mut SolveStats,
    ) -> Result<(), NewtonFailure> {
        let n = self.n_vertices();
        let t1 = t0 + h;
        // BDF2 when the last step was implicit with the same h (the history is dropped on a dt
        // change and after halving).
        let previous = previous.filter(|p| p.2 == h);
        let bdf2 = options.scheme == ImplicitScheme::Bdf2 && previous.is_some();
        // Loads at the start state; the air's drag D_i there, to act on the end velocity. BDF2
        // makes D_i from the extrapolated end velocity 2v_n − v_{n−1} (a drag lagged by a step
        // would make it first order).
        let predicted: Option<Vec<Vec3>> = match (bdf2, previous) {
            (true, Some((_, vp, _))) => Some(
                self.state
                    .velocities
                    .iter()
                    .zip(vp)
                    .map(|(v, p)| v * 2.0 - p)
                    .collect(),
            ),
            _ => None,
        };
        self.assemble_external_linearized(t0, predicted.as_deref());
        let g = self.gravity_acceleration();
        let damping = self.material.damping;
        let x_n = self.state.positions.clone();
        let v_n = self.state.velocities.clone();
        let he = if bdf2 { 2.0 * h / 3.0 } else { h };
        let mut anchor = vec![Point3::origin(); n];
        let mut damping_anchor = vec![Point3::origin(); n];
        for i in 0..n {
            if let (true, Some((xp, vp, _))) = (bdf2, previous) {
                let xt = Point3::from((x_n[i].coords * 4.0 - xp[i].coords) / 3.0);
                damping_anchor[i] = xt;
                anchor[i] = xt + (v_n[i] * 4.0 - vp[i]) * (he / 3.0);
            } else {
                damping_anchor[i] = x_n[i];
                anchor[i] = x_n[i] + v_n[i] * h;
            }
        }
        let inertia: Vec<Real> = self.masses.iter().map(|m| m / (he * he)).collect();
        let damp: Vec<Real> = self
            .reference
            .rest_areas
            .iter()
            .map(|a| damping * a / he)
            .collect();
        let force: Vec<Vec3> = (0..n)
            .map(|i| g * self.masses[i] + self.external.get(i).copied().unwrap_or_else(Vec3::zeros))
            .collect();
        let drag: Vec<Mat3> = self.drag.iter().map(|d| d / he).collect();
        // Initial guess x̂; pins at their end-of-step positions. With contact: the CCD-safe
        // fraction of the way from x_n to x̂, and the friction lagged at x_n.
        let guess: Vec<Point3> = (0..n)
            .map(|i| self.pin_position(i, t1).unwrap_or(anchor[i]))
            .collect();
        if self.contact.is_some() {
            self.contact_start(t1, &guess);
            let fixed: Vec<bool> = self.pinned.iter().map(Option::is_some).collect();
            if let Some(c) = self.contact.as_mut() {
                c.lag_friction(&x_n, &v_n, h, &fixed);
            }
        } else {
            self.state.positions.copy_from_slice(&guess);
        }
        let potential = Potential {
            inertia: &inertia,
            anchor: &anchor,
            damping: &damp,
            damping_anchor: &damping_anchor,
            force: &force,
            drag: &drag,
        };
        let mut state = self.newton_state();
        let result = self.newton_solve(&mut state, &potential, &options.newton);
        self.newton = Some(state);
        let report = result?;
        stats.add(&report);
        for i in 0..n {
            self.state.velocities[i] = (self.state.positions[i] - damping_anchor[i]) / he;
            if self.pinned[i].is_some() {
                self.state.velocities[i] = (self.state.positions[i] - x_n[i]) / h;
            }
        }
        Ok(())
    }

    /// Static equilibrium at time `t` (pins and loads at t) from the current positions, with
    /// load stepping when the full load fails; velocities set to zero. The state is unchanged
    /// on failure.
    pub(in crate::sim) fn static_solve_at(
        &mut self,
        options: &NewtonOptions,
        t: Real,
    ) -> Result<StaticReport, SimError> {
        let n = self.n_vertices();
        let x0 = self.state.positions.clone();
        let v0 = self.state.velocities.clone();
        self.state
            .velocities
            .iter_mut()
            .for_each(|v| *v = Vec3::zeros());
        self.assemble_external(t);
        let g = self.gravity_acceleration();
        let full: Vec<Vec3> = (0..n)
            .map(|i| g * self.masses[i] + self.external.get(i).copied().unwrap_or_else(Vec3::zeros))
            .collect();
        let targets: Vec<Option<Point3>> = (0..n).map(|i| self.pin_position(i, t)).collect();
        let zeros = vec![0.0; n];
        let mut stats = SolveStats::default();
        let mut last_failure = None;
        let mut increments = 1u32;
        while increments <= 64 {
            self.state.positions.copy_from_slice(&x0);
            let mut ok = true;
            let mut last = NewtonReport::default();
            for k in 1..=increments {
                let lambda = Real::from(k) / Real::from(increments);
                let force: Vec<Vec3> = full.iter().map(|f| f * lambda).collect();
                for i in 0..n {
                    if let Some(target) = targets[i] {
                        self.state.positions[i] = x0[i] + (target - x0[i]) * lambda;
                    }
                }
                let anchor = self.state.positions.clone();
                if self.contact.is_some() {
                    self.contact_start(t, &anchor);
                    if let Some(c) = self.contact.as_mut() {
                        c.clear_friction();
                    }
                }
                let anchor = self.state.positions.clone();
                let potential = Potential {
                    inertia: &zeros,
                    anchor: &anchor,
                    damping: &zeros,
                    damping_anchor: &anchor,
                    force: &force,
                    drag: &[],
                };
                let mut state = self.newton_state();
                let result = self.newton_solve(&mut state, &potential, options);
                self.newton = Some(state);
                match result {
                    Ok(r) => {
                        stats.add(&r);
                        last = r;
                    }
                    Err(f) => {
                        stats.add_work(&f.report);
                        last_failure = Some(f);
                        ok = false;
                        break;
                    }
                }
            }
            if ok {
                stats.load_steps = increments;
                return Ok(StaticReport {
                    stats,
                    residuals: last.residuals,
                    criterion: last.criterion,
                });
            }
            increments *= 2;
        }
        self.state.positions.copy_from_slice(&x0);
        self.state.velocities.copy_from_slice(&v0);
        self.evaluate_internal();
        let f = last_failure.expect("a failure");
        Err(self.failure_error(&f, t))
    }
}
