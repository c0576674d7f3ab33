//! What a run watches besides the frames: the probe points (`[[probes]]`) and the rest test of
//! `time.until_rest` (dynamic relaxation's stop).

use cosserat::sim::Simulation;

use crate::scenes::resolve::{Probe, UntilRest};

/// The displacements of the probe points: per output frame, and the largest |d| over every
/// completed step.
pub(super) struct ProbeTracker {
    /// The probes, in scene order.
    pub(super) probes: Vec<Probe>,
    /// Per output frame, per probe: the displacement d = r − R from rest (m).
    pub(super) frames: Vec<Vec<[f64; 3]>>,
    /// Per probe: the largest |d| (m) seen so far and the time (s) it was seen at.
    pub(super) peak: Vec<(f64, f64)>,
}

impl ProbeTracker {
    /// A tracker of `probes`, before frame 0.
    pub(super) fn new(probes: Vec<Probe>) -> Self {
        let peak = vec![(0.0, 0.0); probes.len()];
        Self {
            probes,
            frames: Vec::new(),
            peak,
        }
    }

    /// The displacement d = r − R (m) of probe `k` in the current state of `sim`.
    fn displacement(&self, sim: &Simulation, k: usize) -> [f64; 3] {
        let p = &self.probes[k];
        let d = sim.state().positions[p.vertex] - p.rest;
        [d.x, d.y, d.z]
    }

    /// Raises each probe's peak |d| to the current state's (after a step, and at frame 0).
    pub(super) fn track(&mut self, sim: &Simulation) {
        for k in 0..self.probes.len() {
            let [x, y, z] = self.displacement(sim, k);
            let norm = (x * x + y * y + z * z).sqrt();
            if norm > self.peak[k].0 {
                self.peak[k] = (norm, sim.state().time);
            }
        }
    }

    /// Records the current state's displacements as the next output frame's.
    pub(super) fn record_frame(&mut self, sim: &Simulation) {
        let row = (0..self.probes.len())
            .map(|k| self.displacement(sim, k))
            .collect();
        self.frames.push(row);
        self.track(sim);
    }

    /// The probes' `metrics.csv` column names, `probe_NAME` per probe (the writer appends
    /// `_x`, `_y`, `_z`).
    pub(super) fn column_names(&self) -> Vec<String> {
        self.probes
            .iter()
            .map(|p| format!("probe_{}", p.name))
            .collect()
    }

    /// The `summary.json` array: per probe its name, vertex, rest position (m), final
    /// displacement vector (m, the last frame's) and the largest |d| (m) with its time (s).
    pub(super) fn summary(&self, sim: &Simulation) -> serde_json::Value {
        let list: Vec<serde_json::Value> = self
            .probes
            .iter()
            .enumerate()
            .map(|(k, p)| {
                serde_json::json!({
                    "name": p.name,
                    "vertex": p.vertex,
                    "rest_position": [p.rest.x, p.rest.y, p.rest.z],
                    "final_displacement": self.displacement(sim, k),
                    "max_displacement": self.peak[k].0,
                    "max_displacement_time": self.peak[k].1,
                })
            })
            .collect();
        serde_json::Value::Array(list)
    }

    /// One console line per probe.
    pub(super) fn text(&self, sim: &Simulation) -> String {
        let mut s = String::new();
        for (k, p) in self.probes.iter().enumerate() {
            let [x, y, z] = self.displacement(sim, k);
            s.push_str(&format!(
                "\n  probe {} (vertex {}): final displacement ({x:.4e}, {y:.4e}, {z:.4e}) m; max |d| {:.4e} m at t = {:.4} s",
                p.name, p.vertex, self.peak[k].0, self.peak[k].1
            ));
        }
        s
    }
}

/// The rest test of `time.until_rest` and its last result.
pub(super) struct RestWatch {
    /// The thresholds.
    pub(super) until: UntilRest,
    /// The last check: (time (s), relative residual, largest free-vertex speed (m/s)).
    pub(super) last: Option<(f64, f64, f64)>,
    /// Whether the last check found the sheet at rest (the run then stopped there).
    pub(super) relaxed: bool,
}

impl RestWatch {
    /// A watch with thresholds `until`, before any check.
    pub(super) fn new(until: UntilRest) -> Self {
        Self {
            until,
            last: None,
            relaxed: false,
        }
    }

    /// Checks the current state ([`Simulation::force_residual`], one force evaluation that
    /// leaves the trajectory unchanged); true when it is at rest: relative residual below
    /// `until.residual` and free-vertex speed below `until.speed`.
    pub(super) fn check(&mut self, sim: &mut Simulation) -> bool {
        let r = sim.force_residual();
        let rel = r.relative();
        self.last = Some((sim.state().time, rel, r.max_speed));
        self.relaxed = rel < self.until.residual && r.max_speed < self.until.speed;
        self.relaxed
    }

    /// The `summary.json` keys: `relaxed`, `relaxed_time` (null unless relaxed), `residual`
    /// (the last relative residual), `residual_time`, `residual_max_speed` and the thresholds.
    pub(super) fn summary(&self) -> serde_json::Value {
        let (time, residual, speed) = match self.last {
            Some((t, r, v)) => (Some(t), Some(r), Some(v)),
            None => (None, None, None),
        };
        serde_json::json!({
            "relaxed": self.relaxed,
            "relaxed_time": if self.relaxed { time } else { None },
            "residual": residual,
            "residual_time": time,
            "residual_max_speed": speed,
            "residual_threshold": self.until.residual,
            "speed_threshold": self.until.speed,
        })
    }

    /// The console line.
    pub(super) fn text(&self) -> String {
        match (self.relaxed, self.last) {
            (true, Some((t, r, v))) => format!(
                "\n  at rest at t = {t:.4} s: residual {r:.3e} < {:.1e}, max speed {v:.3e} < {:.1e} m/s",
                self.until.residual, self.until.speed
            ),
            (false, Some((t, r, v))) => format!(
                "\n  not at rest by the end: last check at t = {t:.4} s, residual {r:.3e} (needs < {:.1e}), max speed {v:.3e} m/s (needs < {:.1e})",
                self.until.residual, self.until.speed
            ),
            (_, None) => "\n  not at rest: never checked (no step completed)".into(),
        }
    }
}
