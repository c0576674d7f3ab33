//! Checkpoints: everything the next steps of a [`Simulation`] depend on, so that a run restored
//! from one ([`Simulation::restore`]) continues bitwise as the run that was never stopped.
//!
//! A checkpoint holds the state (r, v, t, step count), the time step and its sub-steps, the
//! stable-step estimate and the renewal's warm-start mode (sub-stepping), the blow-up guard's
//! energy budget, BDF2's previous state, and the Newton solver's lagged factorization — not the
//! factor itself but what rebuilds it exactly: the positions its stiffness model was assembled
//! at, the contact's diagonal blocks and the diagonal (inertia + damping, kg/s² per vertex)
//! added to it; the restore assembles
//! and factors it again (the same arithmetic, so the same factor bit for bit). The evaluation
//! buffers (geometry, internal forces) are recomputed at the restored positions, which gives the
//! same values the stopped run held there.
//!
//! Not in a checkpoint: what the simulation was built from (mesh, material, pins, loads,
//! options). Restore into a simulation built from the same inputs; loads changed with
//! [`Simulation::set_load`] (gusts) must be set again by the caller, as before every step.
//!
//! [`Checkpoint::encode`] gives a flat list of 64-bit words (every real as its IEEE-754 bits,
//! so nothing is rounded) and [`Checkpoint::decode`] reads it back; the file around it is the
//! front end's business.

use crate::forces::InternalEnergy;
use crate::math::{Mat3, Point3, Real, Vec3};

use super::integrator::newton::{FactorSource, NewtonRecord};
use super::{Integrator, Simulation};

/// First word of an encoded checkpoint ("COSSCKP3" in ASCII; "COSSCKP2" before the contact
/// blocks of the factor sources, still read, as sources without contact; 1 before the budget's
/// gravity).
const MAGIC: u64 = u64::from_be_bytes(*b"COSSCKP3");

/// The previous format's first word: the same words but for the factor sources' contact blocks.
const MAGIC_WITHOUT_CONTACT_BLOCKS: u64 = u64::from_be_bytes(*b"COSSCKP2");

/// Why a checkpoint cannot be decoded or restored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CheckpointError {
    /// The words are not a checkpoint of this version, or end early / carry extra words.
    #[error("not a cosserat checkpoint (or a damaged one): {why}")]
    Malformed {
        /// What did not fit.
        why: &'static str,
    },
    /// The checkpoint is of another simulation (vertex count or integrator differ).
    #[error("the checkpoint does not belong to this simulation: {why}")]
    Mismatch {
        /// What differs, with both values.
        why: String,
    },
}

/// Everything the next steps of a simulation depend on (module docs). Made by
/// [`Simulation::checkpoint`], applied by [`Simulation::restore`].
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    pub(in crate::sim) integrator: u64,
    pub(in crate::sim) positions: Vec<Point3>,
    pub(in crate::sim) velocities: Vec<Vec3>,
    pub(in crate::sim) time: Real,
    pub(in crate::sim) step: u64,
    pub(in crate::sim) dt: Real,
    pub(in crate::sim) substeps: u32,
    pub(in crate::sim) critical_dt: Option<Real>,
    pub(in crate::sim) renewal_mode: Option<Vec<Vec3>>,
    pub(in crate::sim) budget: Option<Real>,
    pub(in crate::sim) pending_pin_work: Option<(Real, Real, Real)>,
    pub(in crate::sim) gravity_datum: Option<Real>,
    pub(in crate::sim) budget_gravity: Option<Vec3>,
    pub(in crate::sim) peak_energy_scale: Real,
    pub(in crate::sim) failed: bool,
    pub(in crate::sim) previous: Option<(Vec<Point3>, Vec<Vec3>, Real)>,
    pub(in crate::sim) newton: Option<NewtonRecord>,
    /// Whether the force buffers held an evaluation at the current positions (implicit runs).
    pub(in crate::sim) evaluated: bool,
    /// Contact: per vertex whether it slid during the last step (the lagged friction's choice
    /// of μ_s or μ_k); empty without contact.
    pub(in crate::sim) sliding: Vec<bool>,
}

fn integrator_tag(i: &Integrator) -> u64 {
    match i {
        Integrator::Explicit => 0,
        Integrator::Implicit(_) => 1,
        Integrator::Static(_) => 2,
    }
}

impl Checkpoint {
    /// Completed steps at the checkpoint.
    #[must_use]
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Simulated time at the checkpoint (s).
    #[must_use]
    pub fn time(&self) -> Real {
        self.time
    }

    /// Number of vertices of the simulation it was taken from.
    #[must_use]
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// The checkpoint as 64-bit words: a magic word, then every field in a fixed order, reals as
    /// their IEEE-754 bits ([`f64::to_bits`]), options as a 0/1 word before their value, lists
    /// after their length. [`Self::decode`] reads it back exactly.
    #[must_use]
    pub fn encode(&self) -> Vec<u64> {
        let mut w = Words(Vec::with_capacity(16 + 12 * self.positions.len()));
        w.0.push(MAGIC);
        w.0.push(self.integrator);
        w.points(&self.positions);
        w.vecs(&self.velocities);
        w.real(self.time);
        w.0.push(self.step);
        w.real(self.dt);
        w.0.push(u64::from(self.substeps));
        w.opt_real(self.critical_dt);
        w.flag(self.renewal_mode.is_some());
        if let Some(m) = &self.renewal_mode {
            w.vecs(m);
        }
        w.opt_real(self.budget);
        w.flag(self.pending_pin_work.is_some());
        if let Some((a, b, c)) = self.pending_pin_work {
            w.real(a);
            w.real(b);
            w.real(c);
        }
        w.opt_real(self.gravity_datum);
        w.flag(self.budget_gravity.is_some());
        if let Some(g) = self.budget_gravity {
            w.vecs(&[g]);
        }
        w.real(self.peak_energy_scale);
        w.flag(self.failed);
        w.flag(self.previous.is_some());
        if let Some((x, v, h)) = &self.previous {
            w.points(x);
            w.vecs(v);
            w.real(*h);
        }
        w.flag(self.newton.is_some());
        if let Some(n) = &self.newton {
            w.flag(n.refresh);
            w.real(n.factored_for);
            w.0.push(u64::from(n.refactorizations));
            for f in [&n.full, &n.membrane] {
                w.flag(f.is_some());
                if let Some(f) = f {
                    w.points(&f.positions);
                    w.reals(&f.diagonal);
                    w.0.push(f.contact.len() as u64);
                    for (i, b) in &f.contact {
                        w.0.push(u64::from(*i));
                        w.0.extend(b.iter().map(|x| x.to_bits()));
                    }
                }
            }
        }
        w.flag(self.evaluated);
        let sliding: Vec<Real> = self
            .sliding
            .iter()
            .map(|&b| if b { 1.0 } else { 0.0 })
            .collect();
        w.reals(&sliding);
        w.0
    }

    /// Reads the words of [`Self::encode`].
    ///
    /// # Errors
    /// [`CheckpointError::Malformed`] when the words are not a complete checkpoint (wrong magic
    /// word, a list longer than the rest, a flag that is not 0 or 1, extra words).
    pub fn decode(words: &[u64]) -> Result<Self, CheckpointError> {
        let mut r = Reader { words, at: 0 };
        let with_contact_blocks = match r.word()? {
            MAGIC => true,
            MAGIC_WITHOUT_CONTACT_BLOCKS => false,
            _ => {
                return Err(CheckpointError::Malformed {
                    why: "the first word is not the checkpoint magic",
                })
            }
        };
        let integrator = r.word()?;
        let positions = r.points()?;
        let velocities = r.vecs()?;
        let time = r.real()?;
        let step = r.word()?;
        let dt = r.real()?;
        let substeps = u32::try_from(r.word()?).map_err(|_| CheckpointError::Malformed {
            why: "the sub-step count does not fit 32 bits",
        })?;
        let critical_dt = r.opt_real()?;
        let renewal_mode = if r.flag()? { Some(r.vecs()?) } else { None };
        let budget = r.opt_real()?;
        let pending_pin_work = if r.flag()? {
            Some((r.real()?, r.real()?, r.real()?))
        } else {
            None
        };
        let gravity_datum = r.opt_real()?;
        let budget_gravity = if r.flag()? {
            let g = r.vecs()?;
            if g.len() != 1 {
                return Err(CheckpointError::Malformed {
                    why: "the budget's gravity is not one vector",
                });
            }
            Some(g[0])
        } else {
            None
        };
        let peak_energy_scale = r.real()?;
        let failed = r.flag()?;
        let previous = if r.flag()? {
            Some((r.points()?, r.vecs()?, r.real()?))
        } else {
            None
        };
        let newton = if r.flag()? {
            let refresh = r.flag()?;
            let factored_for = r.real()?;
            let refactorizations =
                u32::try_from(r.word()?).map_err(|_| CheckpointError::Malformed {
                    why: "the factorization count does not fit 32 bits",
                })?;
            let mut sources = [None, None];
            for s in &mut sources {
                if r.flag()? {
                    let positions = r.points()?;
                    let diagonal = r.reals()?;
                    let count = if with_contact_blocks { r.len(10)? } else { 0 };
                    let mut contact = Vec::with_capacity(count);
                    for _ in 0..count {
                        let i =
                            u32::try_from(r.word()?).map_err(|_| CheckpointError::Malformed {
                                why: "a contact block's vertex does not fit 32 bits",
                            })?;
                        let mut b = [0.0; 9];
                        for x in &mut b {
                            *x = Real::from_bits(r.word()?);
                        }
                        contact.push((i, Mat3::from_column_slice(&b)));
                    }
                    *s = Some(FactorSource {
                        positions,
                        diagonal,
                        contact,
                    });
                }
            }
            let [full, membrane] = sources;
            Some(NewtonRecord {
                refresh,
                factored_for,
                refactorizations,
                full,
                membrane,
            })
        } else {
            None
        };
        let evaluated = r.flag()?;
        let sliding = r.reals()?.into_iter().map(|x| x == 1.0).collect();
        if r.at != words.len() {
            return Err(CheckpointError::Malformed {
                why: "words follow the end of the checkpoint",
            });
        }
        Ok(Self {
            integrator,
            positions,
            velocities,
            time,
            step,
            dt,
            substeps,
            critical_dt,
            renewal_mode,
            budget,
            pending_pin_work,
            gravity_datum,
            budget_gravity,
            peak_energy_scale,
            failed,
            previous,
            newton,
            evaluated,
            sliding,
        })
    }
}

struct Words(Vec<u64>);

impl Words {
    fn real(&mut self, x: Real) {
        self.0.push(x.to_bits());
    }
    fn flag(&mut self, b: bool) {
        self.0.push(u64::from(b));
    }
    fn opt_real(&mut self, x: Option<Real>) {
        self.flag(x.is_some());
        if let Some(x) = x {
            self.real(x);
        }
    }
    fn reals(&mut self, xs: &[Real]) {
        self.0.push(xs.len() as u64);
        self.0.extend(xs.iter().map(|x| x.to_bits()));
    }
    fn points(&mut self, xs: &[Point3]) {
        self.0.push(xs.len() as u64);
        for p in xs {
            self.0.extend(p.coords.iter().map(|x| x.to_bits()));
        }
    }
    fn vecs(&mut self, xs: &[Vec3]) {
        self.0.push(xs.len() as u64);
        for v in xs {
            self.0.extend(v.iter().map(|x| x.to_bits()));
        }
    }
}

struct Reader<'a> {
    words: &'a [u64],
    at: usize,
}

impl Reader<'_> {
    fn word(&mut self) -> Result<u64, CheckpointError> {
        let w = self.words.get(self.at).ok_or(CheckpointError::Malformed {
            why: "the words end early",
        })?;
        self.at += 1;
        Ok(*w)
    }
    fn real(&mut self) -> Result<Real, CheckpointError> {
        self.word().map(Real::from_bits)
    }
    fn flag(&mut self) -> Result<bool, CheckpointError> {
        match self.word()? {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(CheckpointError::Malformed {
                why: "a flag word is neither 0 nor 1",
            }),
        }
    }
    fn opt_real(&mut self) -> Result<Option<Real>, CheckpointError> {
        Ok(if self.flag()? {
            Some(self.real()?)
        } else {
            None
        })
    }
    /// A list length whose `width` words per entry fit in what is left.
    fn len(&mut self, width: usize) -> Result<usize, CheckpointError> {
        let n = self.word()?;
        let left = (self.words.len() - self.at) / width;
        usize::try_from(n)
            .ok()
            .filter(|n| *n <= left)
            .ok_or(CheckpointError::Malformed {
                why: "a list is longer than the words left",
            })
    }
    fn reals(&mut self) -> Result<Vec<Real>, CheckpointError> {
        let n = self.len(1)?;
        (0..n).map(|_| self.real()).collect()
    }
    fn triple(&mut self) -> Result<[Real; 3], CheckpointError> {
        Ok([self.real()?, self.real()?, self.real()?])
    }
    fn points(&mut self) -> Result<Vec<Point3>, CheckpointError> {
        let n = self.len(3)?;
        (0..n)
            .map(|_| self.triple().map(|[x, y, z]| Point3::new(x, y, z)))
            .collect()
    }
    fn vecs(&mut self) -> Result<Vec<Vec3>, CheckpointError> {
        let n = self.len(3)?;
        (0..n)
            .map(|_| self.triple().map(|[x, y, z]| Vec3::new(x, y, z)))
            .collect()
    }
}

fn mismatch(why: String) -> CheckpointError {
    CheckpointError::Mismatch { why }
}

impl Simulation {
    /// A checkpoint of the current state and of everything the next steps depend on (module
    /// docs). Take it between steps.
    #[must_use]
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            integrator: integrator_tag(&self.integrator),
            positions: self.state.positions.clone(),
            velocities: self.state.velocities.clone(),
            time: self.state.time,
            step: self.state.step,
            dt: self.dt,
            substeps: self.substeps,
            critical_dt: self.critical_dt,
            renewal_mode: self.renewal.as_ref().map(|r| r.mode.clone()),
            budget: self.guard.budget,
            pending_pin_work: self.guard.pending_pin_work,
            gravity_datum: self.guard.gravity_datum,
            budget_gravity: self.guard.budget_gravity,
            peak_energy_scale: self.guard.peak_energy_scale,
            failed: self.guard.failed,
            previous: self.history.previous.clone(),
            newton: self.newton.as_ref().map(|n| n.record()),
            evaluated: self.evaluated.is_some(),
            sliding: self
                .contact
                .as_ref()
                .map_or_else(Vec::new, |c| c.sliding().to_vec()),
        }
    }

    /// Puts the simulation in the state of `c`, taken from a simulation built from the same
    /// mesh, material, pins, loads and options: the next steps are then bitwise those that
    /// followed the checkpoint. The geometry and force buffers are re-evaluated at the restored
    /// positions, and a lagged Newton factorization is rebuilt where it was made.
    ///
    /// # Errors
    /// [`CheckpointError::Mismatch`] when `c` has another vertex count, integrator or
    /// sub-stepping setting, or holds a non-finite position, velocity, time or dt; the
    /// simulation is then unchanged.
    pub fn restore(&mut self, c: &Checkpoint) -> Result<(), CheckpointError> {
        let n = self.n_vertices();
        let tag = integrator_tag(&self.integrator);
        if c.integrator != tag {
            return Err(mismatch(format!(
                "integrator {} here, integrator tag {} in the checkpoint",
                self.integrator.name(),
                c.integrator
            )));
        }
        let lists = [
            c.positions.len(),
            c.velocities.len(),
            c.renewal_mode.as_ref().map_or(n, Vec::len),
            c.previous.as_ref().map_or(n, |p| p.0.len()),
            c.previous.as_ref().map_or(n, |p| p.1.len()),
        ];
        if let Some(bad) = lists.iter().find(|l| **l != n) {
            return Err(mismatch(format!(
                "{n} vertices here, {bad} in the checkpoint"
            )));
        }
        if c.renewal_mode.is_some() != self.renewal.is_some() {
            return Err(mismatch(
                "time.substep differs between the checkpoint and this simulation".into(),
            ));
        }
        let finite = c
            .positions
            .iter()
            .map(|p| p.coords)
            .chain(c.velocities.iter().copied())
            .all(|v| v.iter().all(|x| x.is_finite()))
            && c.time.is_finite()
            && c.dt > 0.0
            && c.dt.is_finite()
            && c.substeps >= 1;
        if !finite {
            return Err(mismatch(
                "the checkpoint holds a non-finite position, velocity, time or dt".into(),
            ));
        }
        for source in c
            .newton
            .iter()
            .flat_map(|r| [&r.full, &r.membrane])
            .flatten()
        {
            if source.positions.len() != n || source.diagonal.len() != n {
                return Err(mismatch(format!(
                    "{n} vertices here, a Newton factorization of {} in the checkpoint",
                    source.positions.len()
                )));
            }
        }
        self.state.positions.clone_from(&c.positions);
        self.state.velocities.clone_from(&c.velocities);
        self.state.time = c.time;
        self.state.step = c.step;
        self.dt = c.dt;
        self.substeps = c.substeps;
        self.critical_dt = c.critical_dt;
        if let (Some(r), Some(m)) = (self.renewal.as_mut(), &c.renewal_mode) {
            r.mode.clone_from(m);
        }
        self.guard.budget = c.budget;
        self.guard.pending_pin_work = c.pending_pin_work;
        self.guard.gravity_datum = c.gravity_datum;
        self.guard.budget_gravity = c.budget_gravity;
        self.guard.peak_energy_scale = c.peak_energy_scale;
        self.guard.failed = c.failed;
        self.history.previous.clone_from(&c.previous);
        self.newton = None;
        if let Some(record) = &c.newton {
            let mut state = Box::new(super::integrator::newton::NewtonState::new(self));
            let stress = match &self.integrator {
                Integrator::Implicit(o) => o.newton.stress,
                Integrator::Static(o) => o.stress,
                Integrator::Explicit => crate::forces::hessian::StressStiffness::PositivePart,
            };
            self.rebuild_factors(&mut state, record, stress);
            self.newton = Some(state);
        }
        if let Some(model) = self.contact.as_mut() {
            if c.sliding.len() == n {
                model.set_sliding(&c.sliding);
            }
        }
        self.contact_refresh();
        let energy: InternalEnergy = self.evaluate_internal();
        self.evaluated = c.evaluated.then_some(energy);
        Ok(())
    }
}
