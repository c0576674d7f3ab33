//! The timed choice of one or several parts for the variational sweep (speed only: the
//! results are bitwise the same either way).

/// The timed choice between running the variational sweep on the thread pool and on the calling
/// thread alone, for meshes of at least [`super::PARALLEL_MIN_VERTICES`] vertices in a pool of several
/// threads. The results are bitwise the same either way (see
/// [`super::InternalForces::evaluate_fused`]), so the choice only affects speed: on a machine whose
/// cores are shared with other work, or whose memory bandwidth one core already saturates, the
/// pool can be slower than one thread, and this keeps "more threads" from ever costing much.
///
/// Protocol: the first [`Self::TRIALS`] sweeps after the pool size changes alternate between
/// the two modes; then the mode with the smaller recorded time runs, each mode's time being the
/// fastest of the last [`Self::KEPT`] sweeps measured in it (other work on the machine only
/// ever makes a sweep slower, so the fastest recent one is the least disturbed); every
/// [`Self::RETRY`] sweeps the other mode runs once, so that a change of conditions is noticed.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ThreadChoice {
    /// The pool size the times belong to (0: none yet).
    threads: usize,
    /// Sweeps since the pool size was last seen to change.
    sweeps: u32,
    /// The last [`Self::KEPT`] sweep times on the pool and on one thread (ring buffers, `None`:
    /// not measured yet), and where each writes next.
    parallel: [Option<std::time::Duration>; ThreadChoice::KEPT],
    serial: [Option<std::time::Duration>; ThreadChoice::KEPT],
    next: (usize, usize),
}

impl ThreadChoice {
    /// Alternating trial sweeps after a change of pool size.
    const TRIALS: u32 = 6;
    /// One sweep in the other mode every this many.
    const RETRY: u32 = 32;
    /// Sweep times kept per mode.
    const KEPT: usize = 3;

    /// Whether the next sweep in a pool of `threads` threads runs in parallel.
    pub(super) fn parallel_next(&mut self, threads: usize) -> bool {
        if threads != self.threads {
            *self = Self {
                threads,
                ..Self::default()
            };
        }
        let k = self.sweeps;
        self.sweeps = self.sweeps.wrapping_add(1);
        if k < Self::TRIALS {
            return k % 2 == 0;
        }
        let best = |t: &[Option<std::time::Duration>]| t.iter().flatten().min().copied();
        let faster = match (best(&self.parallel), best(&self.serial)) {
            (Some(p), Some(s)) => p <= s,
            _ => true,
        };
        if k % Self::RETRY == 0 {
            !faster
        } else {
            faster
        }
    }

    /// Records the time of a sweep run in parallel or not.
    pub(super) fn record(&mut self, parallel: bool, t: std::time::Duration) {
        let (ring, next) = if parallel {
            (&mut self.parallel, &mut self.next.0)
        } else {
            (&mut self.serial, &mut self.next.1)
        };
        ring[*next] = Some(t);
        *next = (*next + 1) % Self::KEPT;
    }
}
