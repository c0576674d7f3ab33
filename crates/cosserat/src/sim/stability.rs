//! The explicit step's stability limit (spec §5.5): dt < 2/ω_max with ω_max² = λ_max(M⁻¹K),
//! found by power iteration with matrix-free directional differences of the forces; the time
//! step choice ([`TimeStep`]), its checks, and sub-stepping with a renewed estimate.

use crate::math::{Point3, Real, Vec3};

use super::error::SimError;
use super::Simulation;

/// How [`Simulation::try_new`] sets the time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// This dt (s), checked against the stable estimate (refused above 0.9 × the estimate,
    /// unless sub-stepping is on).
    Fixed(Real),
    /// `fraction` (in (0, 1]) of the estimated critical step, rounded down to a round number
    /// m × 10^k s with m in {1, 1.5, 2, 2.5, 3, 4, 5, 6, 8} (so that output intervals divide
    /// it); needs the stability check.
    Stable {
        /// Fraction of the critical step.
        fraction: Real,
    },
}

/// Mantissas of automatic time steps.
pub const NICE_MANTISSAS: [Real; 9] = [1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0];

/// Largest of {1, 1.5, 2, 2.5, 3, 4, 5, 6, 8} × 10^k that is ≤ x (x > 0, s).
pub(super) fn nice_floor(x: Real) -> Real {
    let k = x.log10().floor() as i32;
    // Parse the decimal text so the result is the double nearest to m × 10^k (m * 10^k in
    // floating point can be one ulp off, 3e-4 → 3.0000000000000003e-4).
    let value = |m: Real| {
        format!("{m}e{k}")
            .parse::<Real>()
            .unwrap_or(m * 10f64.powi(k))
    };
    NICE_MANTISSAS
        .into_iter()
        .rev()
        .map(value)
        .find(|v| *v <= x * (1.0 + 1e-12))
        .unwrap_or_else(|| value(1.0))
}

/// Steps between two renewals of the stable-step estimate when sub-stepping is on.
pub const RECHECK_INTERVAL: u64 = 100;

/// Power iterations of a renewal (warm-started from the last dominant mode).
pub(super) const RECHECK_ITERATIONS: usize = 12;

/// Retries of a failed sub-stepped explicit step, each with a renewed estimate and at least
/// twice the sub-steps ([`Simulation::advance_substepping`]).
pub(super) const SUBSTEP_RETRIES: u32 = 4;

/// Safety factor on the estimated critical step: sub-steps are at most `SAFETY × dt_crit`.
pub(super) const SAFETY: Real = 0.9;

/// Preallocated buffers of the stable-step renewal (present only with sub-stepping on).
#[derive(Debug, Clone)]
pub(super) struct Renewal {
    /// The last dominant mode of M⁻¹K (warm start of the next renewal).
    pub(super) mode: Vec<Vec3>,
    base: Vec<Point3>,
    plus: Vec<Vec3>,
    image: Vec<Vec3>,
}

impl Renewal {
    /// Buffers for the vertices of `pinned`, the mode set to a deterministic pseudo-random start
    /// vector over the free degrees of freedom (zero at pinned vertices).
    pub(super) fn new(pinned: &[Option<u32>]) -> Self {
        let n = pinned.len();
        let mode = pinned
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if p.is_some() {
                    Vec3::zeros()
                } else {
                    let s = (i as Real + 1.0) * 0.618_033_988_75;
                    Vec3::new((s * 12.9898).sin(), (s * 78.233).sin(), (s * 37.719).sin())
                }
            })
            .collect();
        Self {
            mode,
            base: vec![Point3::origin(); n],
            plus: vec![Vec3::zeros(); n],
            image: vec![Vec3::zeros(); n],
        }
    }
}

/// Sub-steps needed for `dt` against a critical step: ⌈dt / (SAFETY × critical)⌉, at least 1.
pub(super) fn substeps_for(dt: Real, critical: Real) -> u32 {
    let k = (dt / (SAFETY * critical)).ceil();
    if k.is_finite() && k >= 1.0 {
        k.min(f64::from(u32::MAX)) as u32
    } else {
        1
    }
}

impl Simulation {
    /// The time step of `step`: checked against the stable estimate `critical` (when known),
    /// the sub-step count set from it when `substep` is on.
    pub(super) fn apply_dt(
        &mut self,
        dt: Real,
        critical: Option<Real>,
        substep: bool,
    ) -> Result<(), SimError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SimError::InvalidTimeStep { dt });
        }
        if let Some(critical) = critical {
            let safe = SAFETY * critical;
            if substep {
                self.substeps = substeps_for(dt, critical);
            } else if dt > safe {
                return Err(SimError::TimeStepTooLarge { dt, critical, safe });
            }
        }
        self.dt = dt;
        Ok(())
    }

    /// The dt that `step` will use (s).
    #[must_use]
    pub fn dt(&self) -> Real {
        self.dt
    }

    /// Sets the time step, checked against the stable estimate as at construction (refused
    /// above 0.9 × the estimate unless sub-stepping is on, which then recomputes the sub-step
    /// count).
    ///
    /// # Errors
    /// [`SimError::InvalidTimeStep`] or [`SimError::TimeStepTooLarge`]; the step is then
    /// unchanged.
    pub fn set_dt(&mut self, dt: Real) -> Result<(), SimError> {
        let substep = self.renewal.is_some();
        self.apply_dt(dt, self.critical_dt, substep)
    }

    /// The explicit step; with sub-stepping on, a step that blows up (energy or non-finite
    /// values: the sheet stiffened since the last renewal) is retried from its start state
    /// with the estimate renewed there and at least twice the sub-steps, up to
    /// [`SUBSTEP_RETRIES`] times (so up to 16× the sub-steps). A run that does not blow up
    /// takes exactly the steps it took before.
    pub(super) fn advance_substepping(
        &mut self,
    ) -> Result<(super::Energies, Real, usize), SimError> {
        if self.renewal.is_none() {
            return self.advance();
        }
        let guard = self.guard.clone();
        let t0 = self.state.time;
        let mut tries = 0;
        loop {
            match self.advance() {
                Err(SimError::EnergyBlowUp { .. } | SimError::NonFinite { .. })
                    if tries < SUBSTEP_RETRIES =>
                {
                    // `fail` put the start state back; undo its stop and the budget's changes.
                    tries += 1;
                    self.guard = guard.clone();
                    self.state.time = t0;
                    if let Some(mut buffers) = self.renewal.take() {
                        let critical = self.power_iteration(&mut buffers, RECHECK_ITERATIONS);
                        self.critical_dt = Some(critical);
                        self.substeps =
                            substeps_for(self.dt, critical).max(self.substeps.saturating_mul(2));
                        self.renewal = Some(buffers);
                    }
                }
                other => return other,
            }
        }
    }

    /// Renews the stable-step estimate every [`RECHECK_INTERVAL`] steps when sub-stepping is on
    /// (a stretched or folded sheet can be stiffer than at rest), and the sub-step count with it.
    pub(super) fn renew_estimate(&mut self) {
        if self.state.step > 0 && self.state.step % RECHECK_INTERVAL == 0 {
            if let Some(mut buffers) = self.renewal.take() {
                let critical = self.power_iteration(&mut buffers, RECHECK_ITERATIONS);
                self.critical_dt = Some(critical);
                self.substeps = substeps_for(self.dt, critical);
                self.renewal = Some(buffers);
            }
        }
    }

    /// Estimates the critical explicit step 2/ω_max, with ω_max² = λ_max(M⁻¹K) at the current
    /// state (K = −∂F/∂r over the free degrees of freedom), by `iterations` power iterations with
    /// central directional differences of the internal forces. Deterministic (fixed start
    /// vector). The current state is restored afterwards.
    pub fn estimate_critical_dt(&mut self, iterations: usize) -> Real {
        let mut buffers = Renewal::new(&self.pinned);
        self.power_iteration(&mut buffers, iterations)
    }

    /// [`Self::estimate_critical_dt`] from the start vector `b.mode` (left holding the last
    /// iterate), in the preallocated buffers `b`.
    pub(super) fn power_iteration(&mut self, b: &mut Renewal, iterations: usize) -> Real {
        let n = self.n_vertices();
        b.base.copy_from_slice(&self.state.positions);
        let scale = self
            .reference
            .rest_areas
            .iter()
            .map(|a| a.sqrt())
            .sum::<Real>()
            / n as Real;
        let eps = 1e-6 * scale;
        let mut lambda = 0.0;
        for _ in 0..iterations {
            let norm = b.mode.iter().map(|v| v.norm_squared()).sum::<Real>().sqrt();
            if !(norm > 0.0) {
                break;
            }
            b.mode.iter_mut().for_each(|v| *v /= norm);
            for i in 0..n {
                self.state.positions[i] = b.base[i] + b.mode[i] * eps;
            }
            self.evaluate_internal();
            b.plus.copy_from_slice(&self.internal_forces);
            for i in 0..n {
                self.state.positions[i] = b.base[i] - b.mode[i] * eps;
            }
            self.evaluate_internal();
            // y = M⁻¹ K x = −M⁻¹ (F(+) − F(−)) / 2ε
            for i in 0..n {
                b.image[i] = if self.pinned[i].is_some() {
                    Vec3::zeros()
                } else {
                    -(b.plus[i] - self.internal_forces[i]) / (2.0 * eps * self.masses[i])
                };
            }
            // Rayleigh quotient in the mass inner product: λ ≈ xᵀ M y / xᵀ M x (M-symmetric
            // for the variational scheme); fall back to |y| for the non-symmetric scheme.
            let num: Real = (0..n)
                .map(|i| self.masses[i] * b.mode[i].dot(&b.image[i]))
                .sum();
            let den: Real = (0..n)
                .map(|i| self.masses[i] * b.mode[i].norm_squared())
                .sum();
            let ynorm = b
                .image
                .iter()
                .map(|v| v.norm_squared())
                .sum::<Real>()
                .sqrt();
            lambda = (num / den).abs().max(ynorm);
            std::mem::swap(&mut b.mode, &mut b.image);
        }
        self.state.positions.copy_from_slice(&b.base);
        self.evaluate_internal();
        if lambda > 0.0 && lambda.is_finite() {
            2.0 / lambda.sqrt()
        } else {
            Real::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_floor_picks_a_round_step() {
        assert_eq!(nice_floor(0.0123), 0.01);
        assert_eq!(nice_floor(0.0234), 0.02);
        assert_eq!(nice_floor(3.7e-4), 3.0e-4);
        assert_eq!(nice_floor(7.0e-4), 6.0e-4);
        assert_eq!(nice_floor(9.99e-4), 8.0e-4);
        assert_eq!(nice_floor(5.0e-4), 5.0e-4);
    }
}
