//! Newton's method on a potential G(x) = ½ Σ_i s_i |x_i − x̂_i|² + E_h(x) − Σ_i f_i · x_i over the
//! free vertices (pinned ones eliminated: held at their targets), for the implicit step (s_i =
//! m_i/h² + c_i/h, the incremental potential of backward Euler or BDF2) and the static solve
//! (s_i = 0). The Hessian model is the PSD K̃ of [`crate::forces::hessian`] plus diag(s_i);
//! the direction solves (diag(s) + K̃) d = −∇G by the chosen [`LinearSolver`]; a backtracking
//! line search on G (Armijo, c = 10⁻⁴, halving, at most [`MAX_HALVINGS`] times) accepts it, and
//! a full step along which G proved nearly linear (the model stiffer than G) is doubled while G
//! decreases, at most [`MAX_EXPANSIONS`] times.
//!
//! **Convergence test** (stated in [`NewtonOptions`]): converged when the relative residual
//! ‖∇G‖ / f_ref ≤ `tolerance`, or when the last accepted update moved no vertex by more than
//! `step_tolerance` × the mean rest edge length ℓ. ‖·‖ is the Euclidean norm over the free
//! vertices' nodal forces (N); f_ref = max(‖∇G(x⁰)‖, ‖f‖) with x⁰ the initial guess and f the
//! applied loads (gravity m_i g and the other external forces), so that an unloaded problem
//! is measured against its initial imbalance. Where that imbalance is round-off (a sheet at
//! rest under no load), no line search can decrease G: a full Newton step within
//! `step_tolerance` × ℓ then ends the solve at its start by the step test instead of failing.

use crate::forces::hessian::{BendingBlocks, Hessian, StressStiffness};
use crate::forces::InternalEnergy;
use crate::geometry::stencil::JetOperator;
use crate::linalg::{pcg, BlockMatrix, BlockPattern, Cholesky, FactorError, Precision};
use crate::math::{Mat3, Point3, Real, Vec3};

use super::super::Simulation;

/// Backtracking halvings of the line search before it gives up.
pub const MAX_HALVINGS: u32 = 12;

/// Doublings of a full Newton step that met a nearly linear potential (see `newton_iterate`).
pub const MAX_EXPANSIONS: u32 = 4;

/// A curvilinear step (full stress model, past buckling) accepted at α below this fraction of
/// its start (six halvings) is followed by the straight search along the Newton direction,
/// which is kept where it lowers G further (`newton_iterate`). On the jet membrane's shear
/// case (γ = 0.05, 1.4 cm grid) the solve took 173 iterations without it, 91 with it, the same
/// minimum (λ, crossings, amplitude, angle to four digits); after every halving (1/2 here)
/// 117 iterations to another minimum, after three (1/8) 129 (docs/method.md §5.3).
pub const SHORT_CURVILINEAR: Real = 1.0 / 64.0;

/// Inverse iterations of [`negative_curvature`] per indefinite model.
const NEGATIVE_CURVATURE_ITERATIONS: usize = 6;

/// The membrane-Cholesky preconditioner is kept (across Newton iterations and steps) until a
/// solve needs more than this many CG iterations, or dt changes; then it is refactored at the
/// current state.
pub const REFACTOR_ITERATIONS: usize = 4;

/// How the Newton direction is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearSolver {
    /// Sparse Cholesky (faer) of the whole model diag(s) + K̃, bending blocks included (a
    /// four-ring pattern): one exact solve per iteration. Robust; its factorization dominates
    /// on large meshes.
    Direct,
    /// Conjugate gradients on diag(s) + K̃ (matrix-free), preconditioned by the sparse
    /// Cholesky of the whole model made at an earlier iterate (refactored when a solve needs
    /// more than [`REFACTOR_ITERATIONS`] CG iterations or dt changes).
    LaggedDirect,
    /// Conjugate gradients on diag(s) + K̃ (matrix-free), preconditioned by the sparse
    /// Cholesky of diag(s) + membrane + the bending lumped onto the membrane's one-ring pattern
    /// ([`BendingBlocks::Lumped`]), made at an
    /// earlier iterate and refactored as for [`Self::LaggedDirect`].
    MembraneCholesky,
    /// Conjugate gradients on diag(s) + K̃, preconditioned by its 3×3 diagonal blocks.
    BlockJacobi,
}

impl LinearSolver {
    /// The name used in scene files and reports.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Direct => "direct",
            Self::LaggedDirect => "lagged-direct",
            Self::MembraneCholesky => "membrane-cholesky",
            Self::BlockJacobi => "block-jacobi",
        }
    }
}

/// Options of the Newton solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Relative residual ‖∇G‖ / f_ref below which the iteration has converged (see the module
    /// docs).
    pub tolerance: Real,
    /// Largest vertex update, as a fraction of the mean rest edge length, below which the
    /// iteration has converged.
    pub step_tolerance: Real,
    /// Newton iterations before giving up.
    pub max_iterations: u32,
    /// The linear solver of each direction.
    pub linear: LinearSolver,
    /// CG: iterations per direction before using the last iterate.
    pub max_linear_iterations: u32,
    /// CG: the largest relative residual η_max of a direction's solve (default 0.01). CG stops
    /// at ‖b − Ad‖ ≤ η ‖b‖ with η = min(η_max, √r), r the relative Newton residual (an
    /// Eisenstat–Walker-like forcing term: superlinear convergence near the solution). Ignored
    /// by the `direct` solver. The Euclidean residual is dominated by the membrane's stiff
    /// in-plane components, so a loose η leaves the soft (bending, out-of-plane) part of the
    /// direction less resolved and can cost Newton iterations (docs/performance.md).
    pub linear_tolerance: Real,
    /// The membrane's geometric term in the model K̃ (default
    /// [`StressStiffness::PositivePart`]; [`StressStiffness::Full`] for buckled and wrinkled
    /// static states, with the `direct` solver).
    pub stress: StressStiffness,
}

impl Default for NewtonOptions {
    /// The static solve's defaults: relative residual 1e-8, step 1e-9 ℓ, 50 iterations, the
    /// `lagged-direct` solver (the first direction is solved with a fresh factor in one CG
    /// iteration; the later ones reuse it while it preconditions well: the 64-segment `ss-plate`
    /// solve takes 3 factorizations with `direct`, 1 with `lagged-direct`, same answer; `cosserat
    /// bench --integrator static`).
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            step_tolerance: 1e-9,
            max_iterations: 50,
            linear: LinearSolver::LaggedDirect,
            max_linear_iterations: 200,
            linear_tolerance: 0.01,
            stress: StressStiffness::PositivePart,
        }
    }
}

impl NewtonOptions {
    /// The implicit step's defaults (docs/method.md §5.1): relative residual 1e-4 (the
    /// solver's error then stays below 1 % of backward Euler's own at dt = 1/60 s), step
    /// 1e-7 ℓ, 50 iterations, `membrane-cholesky` PCG with at most 200 CG iterations to a
    /// relative residual of at most 0.01 (on the 81×81 cotton curtain of `cosserat bench
    /// --integrator implicit`, 1e-4 took 3.1 Newton and 23 CG iterations per step against 4.3
    /// and 35, in about the same time, but the `hole` scene's Newton solve then stalls at its
    /// eighth step: docs/performance.md).
    #[must_use]
    pub fn implicit() -> Self {
        Self {
            tolerance: 1e-4,
            step_tolerance: 1e-7,
            linear: LinearSolver::MembraneCholesky,
            ..Self::default()
        }
    }
}

/// What one Newton solve did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NewtonReport {
    /// Newton iterations (directions computed).
    pub iterations: u32,
    /// Linear iterations summed over the directions (1 per direction for the direct solver).
    pub linear_iterations: u32,
    /// Potential evaluations (each one force sweep), line-search trials included.
    pub evaluations: u32,
    /// Relative residual after each accepted iterate, the initial guess first.
    pub residuals: Vec<Real>,
    /// Which test stopped it: `"residual"` or `"step"`.
    pub criterion: &'static str,
}

impl NewtonReport {
    /// The final relative residual.
    #[must_use]
    pub fn residual(&self) -> Real {
        self.residuals.last().copied().unwrap_or(0.0)
    }
}

/// Why a Newton solve stopped without converging.
#[derive(Debug, Clone, PartialEq)]
pub(in crate::sim) struct NewtonFailure {
    pub report: NewtonReport,
    pub reason: &'static str,
}

/// The potential's data besides E_h: per vertex the inertia weight s_i (kg/s²), the anchor x̂_i
/// of the quadratic term, a second weight d_i (kg/s², the damping c_i/h) with its anchor x̃_i,
/// the applied force f_i (N), and the air's drag B_i = D_i/h (kg/s², a symmetric PSD 3×3 per
/// vertex, `super::super::air`) on the same anchor: the term ½ (x_i − x̃_i)ᵀ B_i (x_i − x̃_i),
/// i.e. the force −D_i v_{n+1,i}. `drag` is empty without an air load.
pub(in crate::sim) struct Potential<'a> {
    pub inertia: &'a [Real],
    pub anchor: &'a [Point3],
    pub damping: &'a [Real],
    pub damping_anchor: &'a [Point3],
    pub force: &'a [Vec3],
    pub drag: &'a [Mat3],
}

/// The solver's reusable state: the stiffness model, patterns, matrices and factorizations. A
/// clone keeps the model and drops the factorizations (remade on first use).
#[derive(Debug, Clone)]
pub(in crate::sim) struct NewtonState {
    hessian: Hessian,
    /// The dual-cell operator (a copy: the force sweep borrows the simulation's).
    jet: JetOperator,
    /// Patterns and their symbolic analyses, made on first use.
    full: Factor,
    membrane: Factor,
    /// Membrane Cholesky: refactor at the next direction (the last solve needed more than
    /// [`REFACTOR_ITERATIONS`] CG iterations).
    refresh: bool,
    /// Membrane Cholesky: Σ s_i of the factored matrix (a change of dt forces a refactor).
    factored_for: Real,
    /// Membrane Cholesky: the Levenberg–Marquardt shift of the factored matrix.
    shift: Real,
    /// Factorizations made (diagnostics).
    pub refactorizations: u32,
    /// The internal energy of the last accepted iterate (where the force buffers were last
    /// evaluated on success).
    pub last_energy: InternalEnergy,
    /// Mean rest edge length ℓ (m).
    edge: Real,
    fixed: Vec<bool>,
    gradient: Vec<Vec3>,
    direction: Vec<Vec3>,
    start: Vec<Point3>,
    work: Vec<Vec3>,
    /// The full stress model past buckling: a unit direction v of negative curvature of the
    /// potential (free vertices only) and its curvature vᵀ(diag(s) + K̃)v (N/m), when the
    /// last direction's model needed a shift.
    negative: Option<(Vec<Vec3>, Real)>,
    /// What the lagged factorizations of `full` and `membrane` were made from (for
    /// checkpoints: [`Simulation::restore`] rebuilds them bitwise).
    full_source: Option<FactorSource>,
    membrane_source: Option<FactorSource>,
}

/// The Newton solver's state that the next steps depend on (in a
/// [`super::super::Checkpoint`]).
#[derive(Debug, Clone, PartialEq)]
pub(in crate::sim) struct NewtonRecord {
    /// Refactor at the next direction.
    pub refresh: bool,
    /// Σ s_i of the factored matrix (kg/s²).
    pub factored_for: Real,
    /// Factorizations made so far.
    pub refactorizations: u32,
    /// The sources of the full and the membrane factorizations, when factored.
    pub full: Option<FactorSource>,
    /// See `full`.
    pub membrane: Option<FactorSource>,
}

/// What a lagged factorization was made from: the positions its stiffness model K̃ was
/// assembled at (m), the diagonal s_i = inertia + damping per vertex (kg/s²) added to it, and
/// the contact's diagonal blocks added before that (their state at the factorization is not
/// recoverable from the positions alone: the active set and the barrier stiffness depend on
/// the run's history). Assembling and factoring again from these gives the same factor bit for
/// bit.
#[derive(Debug, Clone, PartialEq)]
pub(in crate::sim) struct FactorSource {
    /// Positions of the assembly (m), one per vertex.
    pub positions: Vec<Point3>,
    /// s_i (kg/s²), one per vertex.
    pub diagonal: Vec<Real>,
    /// The contact's diagonal 3×3 blocks (N/m) in the order they were added, with their vertex
    /// (empty without contact).
    pub contact: Vec<(u32, Mat3)>,
}

/// A pattern with its matrix and sparse factorization, made on first use. A clone is empty (the
/// factorization is not cloned; its owner remakes it on demand).
#[derive(Debug, Default)]
struct Factor(Option<(BlockPattern, BlockMatrix, Cholesky)>);

impl Clone for Factor {
    fn clone(&self) -> Self {
        Self(None)
    }
}

impl NewtonState {
    pub(in crate::sim) fn new(sim: &Simulation) -> Self {
        let hessian = Hessian::new(&sim.reference, &sim.material, &sim.internal);
        let n = sim.n_vertices();
        // ℓ: the mean over the faces' edges (an interior edge counted from both faces).
        let (mut sum, mut count) = (0.0, 0usize);
        for f in sim.topology.faces() {
            for k in 0..3 {
                let (a, b) = (f[k].idx(), f[(k + 1) % 3].idx());
                sum += (sim.reference.rest_positions[a] - sim.reference.rest_positions[b]).norm();
                count += 1;
            }
        }
        Self {
            hessian,
            jet: sim
                .reference
                .estimator
                .jet
                .clone()
                .expect("the implicit integrators need the jet operator"),
            full: Factor::default(),
            membrane: Factor::default(),
            refresh: false,
            factored_for: 0.0,
            shift: 0.0,
            refactorizations: 0,
            last_energy: InternalEnergy::default(),
            edge: if count > 0 { sum / count as Real } else { 1.0 },
            fixed: sim.pinned.iter().map(Option::is_some).collect(),
            gradient: vec![Vec3::zeros(); n],
            direction: vec![Vec3::zeros(); n],
            start: vec![Point3::origin(); n],
            work: vec![Vec3::zeros(); n],
            negative: None,
            full_source: None,
            membrane_source: None,
        }
    }

    /// The state the next steps depend on (for [`Simulation::checkpoint`]): the refactor flag,
    /// the factored signature, the count, and the sources of the factorizations held.
    pub(in crate::sim) fn record(&self) -> NewtonRecord {
        let held = |f: &Factor, s: &Option<FactorSource>| {
            f.0.as_ref()
                .filter(|(_, _, c)| c.is_factored())
                .and(s.clone())
        };
        NewtonRecord {
            refresh: self.refresh,
            factored_for: self.factored_for,
            refactorizations: self.refactorizations,
            full: held(&self.full, &self.full_source),
            membrane: held(&self.membrane, &self.membrane_source),
        }
    }
}

fn norm(v: &[Vec3], fixed: &[bool]) -> Real {
    v.iter()
        .zip(fixed)
        .filter(|(_, f)| !**f)
        .map(|(x, _)| x.norm_squared())
        .sum::<Real>()
        .sqrt()
}

impl Simulation {
    /// One trial point of a search: the internal energy at the current positions, then G and
    /// its gradient (into `gradient`) and the gradient's norm over the free vertices; counts
    /// the evaluation. Returns (energy, G, ‖∇G‖).
    fn trial_potential(
        &mut self,
        p: &Potential<'_>,
        fixed: &[bool],
        gradient: &mut [Vec3],
        report: &mut NewtonReport,
    ) -> (InternalEnergy, Real, Real) {
        let energy = self.evaluate_internal();
        report.evaluations += 1;
        let g = self.potential_at(p, fixed, energy.total(), gradient);
        (energy, g, norm(gradient, fixed))
    }

    /// G(x) − E_h(x) and ∇G at the current positions, after an evaluation of the internal
    /// forces there (E_h and F_int = −∇E_h in the step's buffers). Returns (E_h + the rest of
    /// G); the gradient goes to `gradient` (zero at pinned vertices).
    fn potential_at(
        &mut self,
        p: &Potential<'_>,
        fixed: &[bool],
        internal: Real,
        gradient: &mut [Vec3],
    ) -> Real {
        let mut g_rest = 0.0;
        for i in 0..gradient.len() {
            if fixed[i] {
                gradient[i] = Vec3::zeros();
                continue;
            }
            let x = self.state.positions[i];
            let dx = x - p.anchor[i];
            let dd = x - p.damping_anchor[i];
            g_rest += 0.5 * p.inertia[i] * dx.norm_squared()
                + 0.5 * p.damping[i] * dd.norm_squared()
                - p.force[i].dot(&x.coords);
            gradient[i] =
                dx * p.inertia[i] + dd * p.damping[i] - p.force[i] - self.internal_forces[i];
            if let Some(b) = p.drag.get(i) {
                let bd = b * dd;
                g_rest += 0.5 * dd.dot(&bd);
                gradient[i] += bd;
            }
        }
        let contact = match self.contact.as_mut() {
            Some(c) => c.energy_gradient(&self.state.positions, fixed, gradient),
            None => 0.0,
        };
        internal + g_rest + contact
    }

    /// Minimizes the potential `p` by Newton's method from the current positions (pinned
    /// vertices must already be at their targets). On success the positions hold the solution
    /// and the internal forces are those at it.
    pub(in crate::sim) fn newton_solve(
        &mut self,
        state: &mut NewtonState,
        p: &Potential<'_>,
        options: &NewtonOptions,
    ) -> Result<NewtonReport, NewtonFailure> {
        let mut report = NewtonReport::default();
        let fixed = std::mem::take(&mut state.fixed);
        let result = self.newton_loop(state, p, options, &fixed, &mut report);
        state.fixed = fixed;
        match result {
            Ok(()) => Ok(report),
            Err(reason) => Err(NewtonFailure { report, reason }),
        }
    }

    fn newton_loop(
        &mut self,
        state: &mut NewtonState,
        p: &Potential<'_>,
        options: &NewtonOptions,
        fixed: &[bool],
        report: &mut NewtonReport,
    ) -> Result<(), &'static str> {
        let jet = std::mem::take(&mut state.jet);
        let result = self.newton_iterate(state, &jet, p, options, fixed, report);
        state.jet = jet;
        result
    }

    fn newton_iterate(
        &mut self,
        state: &mut NewtonState,
        jet: &JetOperator,
        p: &Potential<'_>,
        options: &NewtonOptions,
        fixed: &[bool],
        report: &mut NewtonReport,
    ) -> Result<(), &'static str> {
        let energy = self.evaluate_internal();
        state.last_energy = energy;
        let internal = energy.total();
        report.evaluations += 1;
        let mut g_val = self.potential_at(p, fixed, internal, &mut state.gradient);
        let load = norm(p.force, fixed);
        let mut g_norm = norm(&state.gradient, fixed);
        let f_ref = g_norm.max(load).max(Real::MIN_POSITIVE);
        report.residuals.push(g_norm / f_ref);
        if !g_val.is_finite() || !g_norm.is_finite() {
            return Err("the potential is not finite at the initial guess");
        }
        // The full stress model accepts only a minimum: an iterate whose model needed no shift
        // (positive definite), so that a solve does not stop at the unstable flat state of a
        // sheet past buckling.
        let full = options.stress == StressStiffness::Full;
        let minimum = |state: &NewtonState, report: &NewtonReport| {
            !full || (report.iterations > 0 && state.shift == 0.0)
        };
        loop {
            if g_norm / f_ref <= options.tolerance && minimum(state, report) {
                report.criterion = "residual";
                return Ok(());
            }
            if report.iterations >= options.max_iterations {
                return Err("the iteration limit was reached");
            }
            report.iterations += 1;
            // The model at x and the direction.
            state.hessian.set_stress(options.stress);
            state.hessian.update(jet, &self.state.positions);
            report.linear_iterations +=
                self.direction(state, jet, p, options, fixed, g_norm / f_ref)?;
            let slope: Real = state
                .gradient
                .iter()
                .zip(&state.direction)
                .map(|(g, d)| g.dot(d))
                .sum();
            if !(slope < 0.0) {
                // Not a descent direction (numerical trouble): steepest descent instead.
                for (d, g) in state.direction.iter_mut().zip(&state.gradient) {
                    *d = -g;
                }
            }
            let slope: Real = state
                .gradient
                .iter()
                .zip(&state.direction)
                .map(|(g, d)| g.dot(d))
                .sum();
            state.start.copy_from_slice(&self.state.positions);
            // Past buckling (the full stress model needed a shift): the curvilinear search of
            // Moré & Sorensen, x(α) = x + α² d + α w along the direction w = ±ℓ v/‖v‖_∞ of
            // negative curvature (ℓ the mean rest edge, the sign that descends), accepted when
            // G(x(α)) ≤ G + 10⁻⁴ α² (∇G·d + ½ wᵀK̃w): it leaves a saddle (the flat state of a
            // sheet that must wrinkle) in a few iterations instead of growing the unstable mode
            // by a fixed factor per iteration. Without contact only (CCD bounds straight steps).
            let curve = match (state.negative.take(), self.contact.is_none()) {
                (Some((mut v, c)), true) => {
                    let vmax = v.iter().fold(0.0, |m: Real, x| m.max(x.amax()));
                    let gv: Real = state.gradient.iter().zip(&v).map(|(g, x)| g.dot(x)).sum();
                    let scale = if gv > 0.0 { -state.edge } else { state.edge } / vmax;
                    v.iter_mut().for_each(|x| *x *= scale);
                    Some((v, c * scale * scale))
                }
                _ => None,
            };
            // Contact: start from the fraction of the direction that CCD finds safe.
            let mut alpha = match self.contact.as_mut() {
                Some(c) => c.max_step(&state.start, &state.direction),
                None => 1.0,
            };
            if !(alpha > 0.0) {
                return Err("continuous collision detection allows no step along the direction");
            }
            // The fold barrier (forces::fold): no vertex cell may jump across its singularity
            // between two trial points (straight steps; the curvilinear one runs without
            // contact, on resolved wrinkles).
            if let (Some(fb), None) = (self.internal.active_fold(&self.material), &curve) {
                let rest = &self.reference.rest.vertices;
                alpha = alpha.min(crate::forces::fold::max_step(
                    jet,
                    &fb,
                    |i| rest[i].metric.det,
                    &state.start,
                    &state.direction,
                ));
            }
            let mut accepted = false;
            let (g_start, alpha_start) = (g_val, alpha);
            let internal_start = state.last_energy.total();
            // A stationary point (relative residual within the tolerance) whose negative
            // curvature releases no energy beyond round-off (10× the Armijo slack) along the
            // curvilinear path is a minimum as far as this arithmetic can tell: the start is
            // kept and the solve ends there.
            let stationary = curve.is_some() && g_norm / f_ref <= options.tolerance;
            let halvings = if curve.is_some() {
                2 * MAX_HALVINGS
            } else {
                MAX_HALVINGS
            };
            for _ in 0..=halvings {
                let decrease = match &curve {
                    Some((w, curvature)) => {
                        let a2 = alpha * alpha;
                        for i in 0..self.state.positions.len() {
                            self.state.positions[i] =
                                state.start[i] + state.direction[i] * a2 + w[i] * alpha;
                        }
                        a2 * (slope + 0.5 * curvature)
                    }
                    None => {
                        for i in 0..self.state.positions.len() {
                            self.state.positions[i] = state.start[i] + state.direction[i] * alpha;
                        }
                        alpha * slope
                    }
                };
                let (energy, g_new, n_new) =
                    self.trial_potential(p, fixed, &mut state.work, report);
                let internal = energy.total();
                // Armijo, with a round-off allowance on the energy difference.
                let slack = 1e-13 * (g_val.abs() + internal.abs());
                if g_new.is_finite()
                    && n_new.is_finite()
                    && (g_new <= g_val + 1e-4 * decrease + slack)
                {
                    if stationary && g_new > g_val - 10.0 * slack {
                        self.state.positions.copy_from_slice(&state.start);
                        self.evaluate_internal();
                        report.residuals.push(g_norm / f_ref);
                        report.criterion = "residual";
                        return Ok(());
                    }
                    g_val = g_new;
                    g_norm = n_new;
                    state.last_energy = energy;
                    std::mem::swap(&mut state.gradient, &mut state.work);
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            // A curvilinear step that released no more than round-off (10× the Armijo
            // allowance at the start) away from a stationary point made no progress: the
            // negative curvature is too weak for its path, whose higher-order terms rise faster
            // than it releases, and the search shrank α until only round-off passed. The
            // straight search along d (a descent direction: the shifted model is positive
            // definite) is tried then, and kept where it lowers G.
            let round_off = 1e-12 * (g_start.abs() + internal_start.abs());
            // So is one that had to shrink α below [`SHORT_CURVILINEAR`] of its start: the
            // negative curvature is too weak for the path's scale ℓ (a nearly neutral mode of a
            // wrinkled state), and the straight search, tried as well, is kept where it lowers G
            // further.
            let short = accepted && alpha < SHORT_CURVILINEAR * alpha_start;
            if curve.is_some()
                && !stationary
                && (!accepted || g_start - g_val <= round_off || short)
            {
                let g_candidate = if accepted { g_val } else { g_start };
                let mut a = alpha_start;
                let mut straight = false;
                for _ in 0..=MAX_HALVINGS {
                    for i in 0..self.state.positions.len() {
                        self.state.positions[i] = state.start[i] + state.direction[i] * a;
                    }
                    let (energy, g_new, n_new) =
                        self.trial_potential(p, fixed, &mut state.work, report);
                    let slack = 1e-13 * (g_start.abs() + energy.total().abs());
                    if g_new.is_finite()
                        && n_new.is_finite()
                        && g_new <= g_start + 1e-4 * a * slope + slack
                        && g_new < g_candidate
                    {
                        g_val = g_new;
                        g_norm = n_new;
                        state.last_energy = energy;
                        std::mem::swap(&mut state.gradient, &mut state.work);
                        straight = true;
                        accepted = true;
                        break;
                    }
                    a *= 0.5;
                }
                if straight {
                    alpha = a;
                } else {
                    // Back to the curvilinear point x(α) (recomputed as the search computed
                    // it; its forces in the buffers again), or to the start when neither
                    // search was accepted.
                    match (&curve, accepted) {
                        (Some((w, _)), true) => {
                            let a2 = alpha * alpha;
                            for i in 0..self.state.positions.len() {
                                self.state.positions[i] =
                                    state.start[i] + state.direction[i] * a2 + w[i] * alpha;
                            }
                        }
                        _ => self.state.positions.copy_from_slice(&state.start),
                    }
                    state.last_energy = self.evaluate_internal();
                    report.evaluations += 1;
                }
            }
            // Expansion: a full straight step that released at least 3/4 of the linear
            // prediction −∇G·d (an exact quadratic model releases 1/2) met a potential nearly
            // linear along d, where the model K̃ is stiffer than G (the positive part of a
            // compressive stress: a sheet buckling within the step). The step is then doubled
            // while G keeps decreasing (Armijo from the start), at most MAX_EXPANSIONS times,
            // each doubling only where the fold barrier's bound and CCD allow all of it; the
            // first doubling that does not decrease G is undone.
            if accepted
                && curve.is_none()
                && alpha == 1.0
                && alpha_start == 1.0
                && g_start - g_val >= 0.75 * (-slope)
            {
                let fold = self.internal.active_fold(&self.material);
                let mut a = 1.0;
                for _ in 0..MAX_EXPANSIONS {
                    let trial = 2.0 * a;
                    if fold.is_some() || self.contact.is_some() {
                        // The longer step must be as safe as the line search's: the fold
                        // barrier's bound and continuous collision detection allow all of it.
                        // The scaled step in `work`, which the evaluation below overwrites.
                        for (w, d) in state.work.iter_mut().zip(&state.direction) {
                            *w = d * trial;
                        }
                        let scaled = &state.work;
                        if let Some(fb) = &fold {
                            let rest = &self.reference.rest.vertices;
                            let cap = crate::forces::fold::max_step(
                                jet,
                                fb,
                                |i| rest[i].metric.det,
                                &state.start,
                                scaled,
                            );
                            if cap < 1.0 {
                                break;
                            }
                        }
                        if let Some(c) = self.contact.as_mut() {
                            if c.max_step(&state.start, scaled) < 1.0 {
                                break;
                            }
                        }
                    }
                    for i in 0..self.state.positions.len() {
                        self.state.positions[i] = state.start[i] + state.direction[i] * trial;
                    }
                    let (energy, g_new, n_new) =
                        self.trial_potential(p, fixed, &mut state.work, report);
                    if g_new.is_finite()
                        && n_new.is_finite()
                        && g_new < g_val
                        && g_new <= g_start + 1e-4 * trial * slope
                    {
                        g_val = g_new;
                        g_norm = n_new;
                        state.last_energy = energy;
                        std::mem::swap(&mut state.gradient, &mut state.work);
                        a = trial;
                        continue;
                    }
                    // Back to the last accepted point (its forces in the buffers again).
                    for i in 0..self.state.positions.len() {
                        self.state.positions[i] = state.start[i] + state.direction[i] * a;
                    }
                    self.evaluate_internal();
                    report.evaluations += 1;
                    break;
                }
            }
            // The full Newton step's size (not the line search's fraction of it: a short step
            // after a hard line search says nothing about convergence).
            let moved = state
                .direction
                .iter()
                .zip(fixed)
                .filter(|(_, f)| !**f)
                .map(|(d, _)| d.norm())
                .fold(0.0, Real::max);
            if !accepted {
                self.state.positions.copy_from_slice(&state.start);
                self.evaluate_internal();
                // Nothing left to descend: the gradient is round-off (a sheet at rest under no
                // load, whose relative residual is round-off over round-off), and so is the
                // Newton step. The start is the solution by the step test.
                if moved <= options.step_tolerance * state.edge && minimum(state, report) {
                    report.residuals.push(g_norm / f_ref);
                    report.criterion = "step";
                    return Ok(());
                }
                return Err("the line search found no decrease of the potential");
            }
            report.residuals.push(g_norm / f_ref);
            if g_norm / f_ref <= options.tolerance && minimum(state, report) {
                report.criterion = "residual";
                return Ok(());
            }
            if moved <= options.step_tolerance * state.edge && minimum(state, report) {
                report.criterion = "step";
                return Ok(());
            }
        }
    }

    /// The Newton direction d of (diag(s) + K̃) d = −∇G into `state.direction`; returns the
    /// linear iterations.
    fn direction(
        &mut self,
        state: &mut NewtonState,
        jet: &JetOperator,
        p: &Potential<'_>,
        options: &NewtonOptions,
        fixed: &[bool],
        relative: Real,
    ) -> Result<u32, &'static str> {
        let n = self.n_vertices();
        // s_i: the isotropic diagonal (the signature of a factor: a change of dt refactors).
        let diag = |i: usize| p.inertia[i] + p.damping[i];
        let neg: Vec<Vec3> = state.gradient.iter().map(|g| -g).collect();
        // Inexact Newton: the CG tolerance η = min(η_max, √r) for the relative residual r
        // (Eisenstat–Walker-like; superlinear convergence near the solution).
        let forcing = relative.sqrt().min(options.linear_tolerance).max(1e-10);
        let kind = options.linear;
        if options.stress == StressStiffness::Full && kind != LinearSolver::Direct {
            return Err("the full stress model (an indefinite K̃) needs the direct linear solver");
        }
        let full = matches!(kind, LinearSolver::Direct | LinearSolver::LaggedDirect);
        let slot = if full {
            &mut state.full.0
        } else {
            &mut state.membrane.0
        };
        if slot.is_none() {
            let pattern = if full {
                state.hessian.full_pattern(jet)
            } else {
                state.hessian.membrane_pattern(jet)
            };
            let m = BlockMatrix::zeros(&pattern);
            let c = Cholesky::analyse_with(&pattern, factor_precision(full))
                .map_err(|_| "the sparse analysis failed")?;
            *slot = Some((pattern, m, c));
        }
        let (pattern, m, chol) = slot.as_mut().expect("made above");
        let signature: Real = (0..n).map(diag).sum();
        let jacobi = kind == LinearSolver::BlockJacobi;
        let lagged = matches!(
            kind,
            LinearSolver::LaggedDirect | LinearSolver::MembraneCholesky
        );
        // The air's drag B_i in the factor: a lagged factor takes its isotropic part tr(B_i)/3
        // into the diagonal it records (a factor is remade from positions and that diagonal,
        // and is kept across steps whose drag differs); the others take B_i exactly.
        let iso = |i: usize| p.drag.get(i).map_or(0.0, |b| b.trace() / 3.0);
        let factor_diag = |i: usize| if lagged { diag(i) + iso(i) } else { diag(i) };
        let refresh =
            !lagged || !chol.is_factored() || state.refresh || state.factored_for != signature;
        if refresh {
            let mut contact_blocks = Vec::new();
            if let Some(c) = self.contact.as_deref() {
                c.diagonal_blocks(&self.state.positions, |i, b| {
                    contact_blocks.push((i as u32, b));
                });
            }
            m.clear();
            let bending = if full {
                BendingBlocks::Full
            } else {
                BendingBlocks::Lumped
            };
            state.hessian.assemble_add(jet, pattern, bending, m);
            for (i, b) in &contact_blocks {
                add_block(pattern, m, *i as usize, b);
            }
            if lagged {
                let source = FactorSource {
                    positions: self.state.positions.clone(),
                    diagonal: (0..n).map(factor_diag).collect(),
                    contact: contact_blocks,
                };
                if full {
                    state.full_source = Some(source);
                } else {
                    state.membrane_source = Some(source);
                }
            }
            if !lagged {
                for (i, b) in p.drag.iter().enumerate() {
                    if !fixed[i] {
                        add_block(pattern, m, i, b);
                    }
                }
            }
            state.shift = if jacobi {
                add_diagonal(pattern, m, fixed, &factor_diag, n);
                0.0
            } else {
                factor_regularized(
                    pattern,
                    m,
                    chol,
                    fixed,
                    &factor_diag,
                    n,
                    (options.stress == StressStiffness::Full).then_some(state.shift),
                )?
            };
            state.factored_for = signature;
            state.refresh = false;
            state.refactorizations += 1;
        }
        let shift = state.shift;
        let contact = self.contact.as_deref();
        if kind == LinearSolver::Direct && contact.is_none() {
            state.direction.copy_from_slice(&neg);
            chol.solve_in_place(&mut state.direction);
            for (d, f) in state.direction.iter_mut().zip(fixed) {
                if *f {
                    *d = Vec3::zeros();
                }
            }
            state.negative = None;
            if options.stress == StressStiffness::Full && shift > 0.0 {
                state.negative =
                    negative_curvature(pattern, m, chol, fixed, &state.direction, shift);
            }
            return Ok(1);
        }
        let jacobi = jacobi.then(|| m.inverse_diagonal(pattern));
        let positions = &self.state.positions;
        let hessian = &state.hessian;
        let mut out = std::mem::take(&mut state.direction);
        let rep = pcg(
            &neg,
            &mut out,
            forcing,
            options.max_linear_iterations as usize,
            |x, y| {
                for i in 0..n {
                    y[i] = if fixed[i] {
                        Vec3::zeros()
                    } else {
                        x[i] * (diag(i) + shift)
                    };
                }
                for (i, b) in p.drag.iter().enumerate() {
                    if !fixed[i] {
                        y[i] += b * x[i];
                    }
                }
                hessian.apply_add(jet, x, y);
                if let Some(c) = contact {
                    c.hessian_apply(positions, x, fixed, y);
                }
                for i in 0..n {
                    if fixed[i] {
                        y[i] = Vec3::zeros();
                    }
                }
            },
            |r, z| match &jacobi {
                Some(inv) => {
                    for i in 0..n {
                        z[i] = if fixed[i] {
                            Vec3::zeros()
                        } else {
                            inv[i] * r[i]
                        };
                    }
                }
                None => {
                    z.copy_from_slice(r);
                    chol.solve_in_place(z);
                    for i in 0..n {
                        if fixed[i] {
                            z[i] = Vec3::zeros();
                        }
                    }
                }
            },
        );
        state.direction = out;
        if rep.iterations > REFACTOR_ITERATIONS {
            state.refresh = true;
        }
        Ok(rep.iterations as u32)
    }
}

impl Simulation {
    /// Puts the checkpointed solver state `record` into the fresh `state` (made by
    /// [`NewtonState::new`] for this simulation): the flags and counts, and each lagged
    /// factorization assembled at its source positions with its source diagonal and factored,
    /// exactly as [`Self::direction`] made it, with the integrator's stress model `stress`.
    pub(in crate::sim) fn rebuild_factors(
        &self,
        state: &mut NewtonState,
        record: &NewtonRecord,
        stress: StressStiffness,
    ) {
        let n = self.n_vertices();
        let jet = std::mem::take(&mut state.jet);
        for (full, source) in [(true, &record.full), (false, &record.membrane)] {
            let Some(source) = source else { continue };
            let pattern = if full {
                state.hessian.full_pattern(&jet)
            } else {
                state.hessian.membrane_pattern(&jet)
            };
            let mut m = BlockMatrix::zeros(&pattern);
            let Ok(mut chol) = Cholesky::analyse_with(&pattern, factor_precision(full)) else {
                // The stopped run's analysis of the same pattern succeeded; if this one does
                // not, the factor is remade at the next direction (as after a clone).
                continue;
            };
            state.hessian.set_stress(stress);
            state.hessian.update(&jet, &source.positions);
            let bending = if full {
                BendingBlocks::Full
            } else {
                BendingBlocks::Lumped
            };
            state.hessian.assemble_add(&jet, &pattern, bending, &mut m);
            for (i, b) in &source.contact {
                add_block(&pattern, &mut m, *i as usize, b);
            }
            let diag = |i: usize| source.diagonal[i];
            if let Ok(shift) =
                factor_regularized(&pattern, &mut m, &mut chol, &state.fixed, &diag, n, None)
            {
                state.shift = shift;
            }
            if full {
                state.full = Factor(Some((pattern, m, chol)));
                state.full_source = Some(source.clone());
            } else {
                state.membrane = Factor(Some((pattern, m, chol)));
                state.membrane_source = Some(source.clone());
            }
        }
        state.jet = jet;
        state.refresh = record.refresh;
        state.factored_for = record.factored_for;
        state.refactorizations = record.refactorizations;
    }
}

/// The arithmetic of a factorization: the whole model's (`full`) in f64, since it is the
/// `direct` solver's exact solve (`lagged-direct` shares the slot); the membrane model's, which
/// only preconditions conjugate gradients, in f32 (on the 81×81 cotton curtain its triangular
/// solves took 1.5 ms against 2.0 ms in f64, with CG iteration counts within 1.5 %).
fn factor_precision(full: bool) -> Precision {
    if full {
        Precision::Double
    } else {
        Precision::Single
    }
}

/// Adds diag(s_i) to the free vertices' diagonal blocks of `m`, eliminates the fixed ones and
/// factors; when the model is not positive definite (a static problem with a free rigid motion,
/// or the full stress model past buckling), retries with a Levenberg–Marquardt shift λ I (N/m,
/// added to the free diagonal): for [`StressStiffness::PositivePart`] (`full_after` = `None`)
/// λ = 10⁻⁸ × the mean diagonal, ×100 per retry, at most four retries; for
/// [`StressStiffness::Full`] (`full_after` = `Some(previous)`, the last shift that worked) from
/// a quarter of `previous`, ×4 per retry, at most 39 retries. Returns λ (0 without a shift).
fn factor_regularized(
    pattern: &BlockPattern,
    m: &mut BlockMatrix,
    chol: &mut Cholesky,
    fixed: &[bool],
    diag: &dyn Fn(usize) -> Real,
    n: usize,
    full_after: Option<Real>,
) -> Result<Real, &'static str> {
    add_diagonal(pattern, m, fixed, diag, n);
    let mean: Real = (0..n)
        .map(|i| {
            let b = &m.blocks[pattern.diagonal_slot(i)];
            (b[0][0] + b[1][1] + b[2][2]) / 3.0
        })
        .sum::<Real>()
        / n.max(1) as Real;
    // The PSD model needs a shift only when it is singular: 0, then 10⁻⁸, 10⁻⁶, 10⁻⁴, 10⁻² of
    // the mean diagonal. The full stress model is indefinite past buckling: it starts at a
    // quarter of the last shift that worked and grows fourfold, so that the shift stays within
    // a factor of four of the smallest one that makes the matrix positive definite (a Newton
    // step then grows the unstable modes by at least 4/3; the negative-curvature steps of
    // `newton_iterate` do the rest).
    let (mut shift, attempts, growth) = match full_after {
        None => (0.0, 5, 99.0),
        Some(previous) => {
            let start = 0.25 * previous;
            (if start < 1e-8 * mean { 0.0 } else { start }, 40, 3.0)
        }
    };
    add_shift(pattern, m, fixed, n, shift);
    for _ in 0..attempts {
        match chol.factor(pattern, m) {
            Ok(()) => return Ok(shift),
            Err(FactorError::Failed) => return Err("the sparse factorization failed"),
            Err(FactorError::NotPositiveDefinite) => {
                let add = if shift < 1e-8 * mean {
                    1e-8 * mean - shift
                } else {
                    growth * shift
                };
                shift += add;
                add_shift(pattern, m, fixed, n, add);
            }
        }
    }
    Err("the stiffness model is singular (is the sheet held anywhere?)")
}

/// Inverse iterations for the model's most negative curvature, with the factor `chol` of the
/// shifted model A = diag(s) + K̃ + λ I held in `m` (`shift` = λ > 0, N/m): from the Newton
/// direction `start` (which (K̃ + λI)⁻¹ already tilts towards the most unstable mode),
/// [`NEGATIVE_CURVATURE_ITERATIONS`] times v ← A⁻¹v / ‖A⁻¹v‖ over the free vertices. Returns
/// v and its curvature c = vᵀAv − λ (N/m, the Rayleigh quotient of the unshifted model) when
/// c < 0, else `None`.
fn negative_curvature(
    pattern: &BlockPattern,
    m: &BlockMatrix,
    chol: &mut Cholesky,
    fixed: &[bool],
    start: &[Vec3],
    shift: Real,
) -> Option<(Vec<Vec3>, Real)> {
    let mut v = start.to_vec();
    let unit = |v: &mut [Vec3]| {
        for (x, f) in v.iter_mut().zip(fixed) {
            if *f {
                *x = Vec3::zeros();
            }
        }
        let n = norm(v, fixed);
        if n > 0.0 && n.is_finite() {
            v.iter_mut().for_each(|x| *x /= n);
            true
        } else {
            false
        }
    };
    if !unit(&mut v) {
        return None;
    }
    for _ in 0..NEGATIVE_CURVATURE_ITERATIONS {
        chol.solve_in_place(&mut v);
        if !unit(&mut v) {
            return None;
        }
    }
    let mut av = vec![Vec3::zeros(); v.len()];
    m.apply(pattern, &v, &mut av);
    let c: Real = v
        .iter()
        .zip(&av)
        .zip(fixed)
        .filter(|(_, f)| !**f)
        .map(|((x, y), _)| x.dot(y))
        .sum::<Real>()
        - shift;
    (c < 0.0).then_some((v, c))
}

/// Adds `add` (N/m) to the free vertices' diagonal entries of `m`.
fn add_shift(pattern: &BlockPattern, m: &mut BlockMatrix, fixed: &[bool], n: usize, add: Real) {
    if add == 0.0 {
        return;
    }
    for i in 0..n {
        if !fixed[i] {
            let b = &mut m.blocks[pattern.diagonal_slot(i)];
            for k in 0..3 {
                b[k][k] += add;
            }
        }
    }
}

/// Adds the 3×3 block `b` (N/m) to vertex `i`'s diagonal block of `m`.
fn add_block(pattern: &BlockPattern, m: &mut BlockMatrix, i: usize, b: &Mat3) {
    let block = &mut m.blocks[pattern.diagonal_slot(i)];
    for r in 0..3 {
        for k in 0..3 {
            block[r][k] += b[(r, k)];
        }
    }
}

/// Adds diag(s_i) to the free vertices' diagonal blocks of `m` and eliminates the fixed ones.
fn add_diagonal(
    pattern: &BlockPattern,
    m: &mut BlockMatrix,
    fixed: &[bool],
    diag: &dyn Fn(usize) -> Real,
    n: usize,
) {
    for i in 0..n {
        if !fixed[i] {
            let b = &mut m.blocks[pattern.diagonal_slot(i)];
            let s = diag(i);
            for k in 0..3 {
                b[k][k] += s;
            }
        }
    }
    m.eliminate(pattern, fixed);
}
