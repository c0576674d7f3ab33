//! Cost accounting of a simulation step: wall-clock time per stage and the bytes held by the
//! simulation's buffers.
//!
//! Timing is one hook, off by default: [`crate::sim::Simulation::set_timing`] turns it on, and
//! the step then records each stage with `clock` / `record` into a per-thread accumulator
//! (`begin` … `end`), about a dozen clock reads per step, never per vertex. The numerics
//! take no timing arguments: `Estimator::update` and `InternalForces::compute` are the same
//! functions timed or not, and with timing off no clock is read.

use std::cell::Cell;
use std::time::Duration;
// `web_time::Instant` is std's on native targets and reads `performance.now()` on
// wasm32-unknown-unknown, where `std::time::Instant::now` panics (the web build).
use web_time::Instant;

/// A stage of the step (the fields of [`StageTimings`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stage {
    /// [`StageTimings::geometry`].
    Geometry,
    /// [`StageTimings::frames`].
    Frames,
    /// [`StageTimings::christoffel`].
    Christoffel,
    /// [`StageTimings::stress`].
    Stress,
    /// [`StageTimings::membrane`].
    Membrane,
    /// [`StageTimings::divergence`].
    Divergence,
    /// [`StageTimings::contact`].
    Contact,
}

thread_local! {
    /// The stage times being recorded on this thread (`None`: timing off).
    static RECORDING: Cell<Option<StageTimings>> = const { Cell::new(None) };
}

/// Starts recording stage times on the calling thread (the thread that calls the step; the
/// parallel sweep reports its parts' times back to it).
pub(crate) fn begin() {
    RECORDING.set(Some(StageTimings::default()));
}

/// Stops recording and returns what was recorded since [`begin`] (zero if it was not called).
pub(crate) fn end() -> StageTimings {
    RECORDING.take().unwrap_or_default()
}

/// The start of a stage: the current instant while recording, `None` (no clock read) otherwise.
#[inline]
pub(crate) fn clock() -> Option<Instant> {
    let on = RECORDING.get().is_some();
    on.then(Instant::now)
}

/// Adds the time since `start` (from [`clock`]) to `stage`; nothing when `start` is `None`.
#[inline]
pub(crate) fn record(stage: Stage, start: Option<Instant>) {
    if let Some(t) = start {
        record_duration(stage, t.elapsed());
    }
}

/// Adds `d` to `stage` while recording (for times measured elsewhere, e.g. by the sweep's
/// parts on other threads).
pub(crate) fn record_duration(stage: Stage, d: Duration) {
    if let Some(mut t) = RECORDING.get() {
        *t.slot(stage) += d;
        RECORDING.set(Some(t));
    }
}

/// Wall-clock time of each stage of [`crate::sim::Simulation::step`], summed over its sub-steps.
///
/// The stages follow the data flow of paper Fig. 1. Which fields are filled depends on the
/// estimator set and the force scheme:
///
/// * the jet estimator computes frames, metric, curvature and Christoffel symbols in **one fused
///   pass** per vertex (one read of the stencil); its whole cost is in [`Self::geometry`] and the
///   four parts are zero. The criterion benches (`cargo bench -p cosserat`) time the four parts
///   separately on the same data.
/// * the paper's estimator runs separate passes: [`Self::frames`] (Max-weighted normals, rotated
///   reference-edge tangents and the metric), [`Self::christoffel`] (LSQ-1 differences of the
///   metric together with the Batagelo–Wu curvature, which share the pass) and
///   [`Self::geometry`] is their sum plus the degeneracy scan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StageTimings {
    /// The whole geometry update (`Estimator::update`): frames a_α, a_3, metric a_αβ,
    /// Christoffel symbols Γ^γ_αβ, curvature b_αβ and the degeneracy scan.
    pub geometry: Duration,
    /// Paper set only: normals, tangents and metric (zero for the jet set, see above).
    pub frames: Duration,
    /// Paper set only: Christoffel symbols and curvature (zero for the jet set, see above).
    pub christoffel: Duration,
    /// Strains ε, κ, constitutive resultants N′, M, N and energy densities per vertex. In the
    /// variational scheme's sweep (the simulation's default path) the per-vertex part runs in
    /// the four-vertex kernel with the jet geometry and is counted in [`Self::geometry`]; this
    /// field then holds only the energy sums.
    pub stress: Duration,
    /// Variational scheme only: the P1 membrane per face and its energy shared out to vertices.
    pub membrane: Duration,
    /// Nodal forces: the scatter of the jet terms into the forces and their final assembly
    /// (variational; the scatter runs fused with the kernel and is counted in
    /// [`Self::geometry`] unless the sweep is split for timing, see
    /// `InternalForces::set_split_timing`), or the paper's covariant divergence N^α|_α.
    pub divergence: Duration,
    /// Everything else in the step: energy sums, checks, external loads, the symplectic Euler
    /// update with pins, and the end-of-step finiteness scan.
    pub integration: Duration,
    /// Contact ([`crate::contact`]): barrier and friction terms with their broad phase, the
    /// contact Hessian products, continuous collision detection, and the explicit collider
    /// response.
    pub contact: Duration,
}

impl StageTimings {
    fn slot(&mut self, stage: Stage) -> &mut Duration {
        match stage {
            Stage::Geometry => &mut self.geometry,
            Stage::Frames => &mut self.frames,
            Stage::Christoffel => &mut self.christoffel,
            Stage::Stress => &mut self.stress,
            Stage::Membrane => &mut self.membrane,
            Stage::Divergence => &mut self.divergence,
            Stage::Contact => &mut self.contact,
        }
    }

    /// The whole step: geometry + stress + membrane + divergence + contact + integration (the
    /// parts of the geometry are inside [`Self::geometry`] and not added again).
    #[must_use]
    pub fn total(&self) -> Duration {
        self.geometry
            + self.stress
            + self.membrane
            + self.divergence
            + self.contact
            + self.integration
    }

    /// Adds `other` field by field (to accumulate sub-steps).
    pub fn accumulate(&mut self, other: &Self) {
        self.geometry += other.geometry;
        self.frames += other.frames;
        self.christoffel += other.christoffel;
        self.stress += other.stress;
        self.membrane += other.membrane;
        self.divergence += other.divergence;
        self.integration += other.integration;
        self.contact += other.contact;
    }
}

/// Heap bytes of a `Vec`'s buffer (capacity × element size).
#[must_use]
pub(crate) fn vec_bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// Why [`with_threads`] could not build its pool.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("cannot build a pool of {threads} threads: {reason}; try a smaller --threads")]
pub struct ThreadPoolError {
    /// The requested thread count.
    pub threads: usize,
    /// The runtime's message.
    pub reason: String,
}

/// Runs `f` with the library's data-parallel loops on a dedicated pool of `threads` threads
/// (rayon's `ThreadPool::install`). Results do not depend on the count: every loop writes its own
/// elements and every reduction runs in a fixed order. Without the `parallel` feature `f` runs
/// on the calling thread.
///
/// # Errors
/// [`ThreadPoolError`] when `threads` is 0 or the pool cannot be created.
pub fn with_threads<R: Send>(
    threads: usize,
    f: impl FnOnce() -> R + Send,
) -> Result<R, ThreadPoolError> {
    if threads == 0 {
        return Err(ThreadPoolError {
            threads,
            reason: "at least one thread is needed".into(),
        });
    }
    #[cfg(feature = "parallel")]
    {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| ThreadPoolError {
                threads,
                reason: e.to_string(),
            })?;
        Ok(pool.install(f))
    }
    #[cfg(not(feature = "parallel"))]
    {
        Ok(f())
    }
}
