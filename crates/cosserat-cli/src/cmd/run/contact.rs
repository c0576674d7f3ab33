//! The contact audit of a run: after every step, the sheet's self-intersections (exact
//! triangle–triangle test over the pairs that share no vertex) and its clearance to the
//! colliders, both from `cosserat::contact::audit` (independent of the contact solver); at the
//! end, the drape measures of `[drape]`. Written to `contact.csv` (one row per step, and one for
//! t = 0) and to `summary.json` under `contact` and `drape`.

use std::fmt::Write as _;

use cosserat::contact::audit::{clearance, self_intersections};
use cosserat::experiments::drape::drape;
use cosserat::sim::Simulation;

use crate::output::run_folder::RunFolder;
use crate::scenes::resolve::ContactPlan;

/// One audited state.
#[derive(Debug, Clone, Copy)]
struct Row {
    step: u64,
    time: f64,
    intersections: usize,
    min_clearance: f64,
    min_distance: f64,
    penetrating: usize,
    within_thickness: usize,
}

/// The audit of a run with contact ([`ContactPlan`]).
#[derive(Debug)]
pub struct ContactTrack {
    plan: ContactPlan,
    faces: Vec<[u32; 3]>,
    rows: Vec<Row>,
    /// The first intersecting pair seen: (step, triangle a, triangle b).
    first_pair: Option<(u64, u32, u32)>,
}

impl ContactTrack {
    /// The audit of `plan` on a sheet of `faces`, with the state of `sim` at t = 0 audited.
    pub fn new(plan: ContactPlan, faces: &[[u32; 3]], sim: &Simulation) -> Self {
        let mut t = Self {
            plan,
            faces: faces.to_vec(),
            rows: Vec::new(),
            first_pair: None,
        };
        t.after_step(sim);
        t
    }

    /// The scene's colliders (scene order).
    pub fn colliders(&self) -> &[cosserat::contact::Collider] {
        &self.plan.options.colliders
    }

    /// Audits the current state of `sim`.
    pub fn after_step(&mut self, sim: &Simulation) {
        let s = sim.state();
        let pairs = self_intersections(&s.positions, &self.faces);
        if let (None, Some(&(a, b))) = (self.first_pair, pairs.first()) {
            self.first_pair = Some((s.step, a, b));
        }
        let c = clearance(&s.positions, &self.plan.options.colliders, s.time);
        self.rows.push(Row {
            step: s.step,
            time: s.time,
            intersections: pairs.len(),
            min_clearance: c.min_gap,
            min_distance: c.min_distance,
            penetrating: c.penetrating,
            within_thickness: c.within_thickness,
        });
    }

    /// The audit so far as words, for a run checkpoint: every row and the first intersecting
    /// pair (a resumed run continues the audit from the start, not from its checkpoint).
    pub(super) fn save(&self, w: &mut super::resume::RunWords) {
        w.word(self.rows.len() as u64);
        for r in &self.rows {
            w.word(r.step);
            w.real(r.time);
            w.word(r.intersections as u64);
            w.real(r.min_clearance);
            w.real(r.min_distance);
            w.word(r.penetrating as u64);
            w.word(r.within_thickness as u64);
        }
        w.flag(self.first_pair.is_some());
        if let Some((step, a, b)) = self.first_pair {
            w.word(step);
            w.word(u64::from(a));
            w.word(u64::from(b));
        }
    }

    /// Reads [`Self::save`]'s words, replacing the rows and the first pair.
    pub(super) fn load(&mut self, r: &mut super::resume::WordReader<'_>) -> anyhow::Result<()> {
        let n = r.count()?;
        let mut rows = Vec::with_capacity(n);
        for _ in 0..n {
            rows.push(Row {
                step: r.word()?,
                time: r.real()?,
                intersections: usize::try_from(r.word()?)?,
                min_clearance: r.real()?,
                min_distance: r.real()?,
                penetrating: usize::try_from(r.word()?)?,
                within_thickness: usize::try_from(r.word()?)?,
            });
        }
        self.rows = rows;
        self.first_pair = if r.flag()? {
            Some((
                r.word()?,
                u32::try_from(r.word()?)?,
                u32::try_from(r.word()?)?,
            ))
        } else {
            None
        };
        Ok(())
    }

    /// `contact.csv`: one row per audited state.
    pub fn write_csv(&self, folder: &RunFolder) -> anyhow::Result<()> {
        let mut text = String::from(
            "step,time,self_intersections,min_clearance,min_distance,penetrating_vertices,vertices_within_thickness\n",
        );
        for r in &self.rows {
            let _ = writeln!(
                text,
                "{},{:e},{},{:e},{:e},{},{}",
                r.step,
                r.time,
                r.intersections,
                r.min_clearance,
                r.min_distance,
                r.penetrating,
                r.within_thickness
            );
        }
        folder.write_text("contact.csv", &text).map(|_| ())
    }

    /// Warnings for the run: any intersection or penetration seen.
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if let Some((step, a, b)) = self.first_pair {
            w.push(format!(
                "contact: triangles {a} and {b} of the sheet intersect after step {step} (max {} intersecting pairs in one step; contact.csv)",
                self.rows.iter().map(|r| r.intersections).max().unwrap_or(0)
            ));
        }
        if let Some(r) = self.rows.iter().find(|r| r.penetrating > 0) {
            w.push(format!(
                "contact: {} vertices inside a collider after step {} (contact.csv)",
                r.penetrating, r.step
            ));
        }
        w
    }

    /// The `summary.json` keys `contact` (worst over every audited state: self-intersecting
    /// pairs, clearance = min signed distance − thickness (m; `null` without colliders),
    /// penetrating vertices, vertices within the thickness) and, with `[drape]`, `drape` of the
    /// final state of `sim`.
    pub fn summary(&self, sim: &Simulation) -> serde_json::Map<String, serde_json::Value> {
        let finite = |x: f64| x.is_finite().then_some(x);
        let min = |f: fn(&Row) -> f64| {
            self.rows.iter().map(f).fold(f64::INFINITY, |a, b| {
                if b.is_nan() || a.is_nan() {
                    f64::NAN
                } else {
                    a.min(b)
                }
            })
        };
        let max = |f: fn(&Row) -> usize| self.rows.iter().map(f).max().unwrap_or(0);
        let o = &self.plan.options;
        let mut out = serde_json::Map::new();
        out.insert(
            "contact".into(),
            serde_json::json!({
                "colliders": o.colliders.len(),
                "self_contact": o.self_contact.is_some(),
                "self_thickness": o.self_contact.as_ref().map(|s| s.thickness),
                "audited_states": self.rows.len(),
                "max_self_intersections": max(|r| r.intersections),
                "first_intersection": self.first_pair.map(|(s, a, b)| serde_json::json!({"step": s, "triangles": [a, b]})),
                "min_clearance": finite(min(|r| r.min_clearance)),
                "min_distance": finite(min(|r| r.min_distance)),
                "max_penetrating_vertices": max(|r| r.penetrating),
                "max_vertices_within_thickness": max(|r| r.within_thickness),
            }),
        );
        if let Some(opts) = &self.plan.drape {
            let d = drape(&sim.state().positions, &self.faces, opts);
            out.insert(
                "drape".into(),
                match d {
                    Ok(d) => serde_json::json!({
                        "coefficient": d.coefficient,
                        "coefficient_error": d.coefficient_error,
                        "folds": d.folds,
                        "shadow_area": d.shadow_area,
                        "area_error": d.area_error,
                        "specimen_area": opts.specimen_area,
                        "pedestal_area": opts.pedestal_area,
                        "cell": opts.cell,
                        "smoothing_degrees": opts.smoothing.to_degrees(),
                        "prominence": opts.prominence,
                        "measured": self.plan.measured.map(|m| serde_json::json!({
                            "preset": m.preset,
                            "coefficient": m.drape.coefficient,
                            "specimen_diameter": m.drape.specimen_diameter,
                            "disc_diameter": m.drape.disc_diameter,
                            "same_geometry": m.same_geometry,
                            "difference": m.same_geometry.then_some(d.coefficient - m.drape.coefficient),
                        })),
                    }),
                    Err(e) => serde_json::json!({ "error": e.to_string() }),
                },
            );
        }
        out
    }
}
