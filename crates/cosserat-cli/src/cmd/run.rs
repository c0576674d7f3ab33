//! `cosserat run SCENE`: resolve a scene (built-in name or number, or a TOML file), run it,
//! and write a run folder ([`crate::output::run_folder`]).
//!
//! The loop: frame 0 is written at t = 0, then after every `output.every` steps and after the
//! last step. At each frame the state's energies are re-evaluated (so the per-vertex energy
//! densities, curvatures and the `metrics.csv` row all describe exactly the written positions).
//! Peak displacement and peak kinetic energy are tracked every step. When a step fails (a
//! [`cosserat::SimError`]: non-finite values, energy blow-up, collapse, a Newton solve of the
//! implicit or static integrator that did not converge), the library keeps the
//! last good state; the run stops there, writes no frame of the failed step, still writes the
//! PNGs, GIF, `metrics.csv` and `summary.json` (status = the error text), and exits non-zero.
//!
//! Results are streamed: `metrics.csv` and `summary.json` (status `"running"`) are rewritten
//! (atomically) at every frame, so a killed run keeps its history up to the last frame; both
//! are final before the pictures are rendered (status `"rendering"`). Every
//! `output.checkpoint_interval` steps (default: at every frame) the run writes
//! `checkpoint.bin` ([`resume`]); `cosserat run --resume DIR` continues from it and ends
//! bitwise as the run that was never stopped. The folder is locked while a run writes it
//! ([`crate::output::run_folder::FolderLock`]).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use cosserat::geometry::principal_at;
use cosserat::mesh::quality::quality;
use cosserat::sim::{Energies, Integrator, NewtonOptions, Simulation};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::output::bodies::SceneBodies;
use crate::output::gltf;
use crate::output::meshio::{write_obj, write_ply, PlyOptions};
use crate::output::plot::{save_line_plot, PlotOptions, Series};
use crate::output::render::{
    render_mesh, save_png, Camera, ColorMap, Decor, FieldStyle, GifWriter, RenderOptions,
};
use crate::output::run_folder::{
    history, metrics_csv, MetricsRow, RunFolder, SolverRow, CHECKPOINT_FILE, SNAPSHOT_FILE,
};
use crate::scenes::resolve::TimedLoad;
use crate::scenes::{
    find_scene, parse_scene, Field, FrameFormat, OutputPlan, Overrides, Resolved, View,
};

mod contact;
mod resume;
pub mod solve;
mod watch;

use resume::{RunWords, SnapshotLog, WordReader};
use watch::{ProbeTracker, RestWatch};

/// Arguments of `cosserat run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Built-in scene name or number (see `cosserat scenes`), or a scene file (.toml).
    #[arg(required_unless_present = "resume")]
    pub scene: Option<String>,
    /// Continue the interrupted run in DIR from its last checkpoint (`checkpoint.bin`): it ends
    /// bitwise as the run that was never interrupted.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out", "force", "steps", "duration", "dt"])]
    pub resume: Option<PathBuf>,
    /// Run folder [default: `runs/SCENE-NAME`].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Overwrite the files of a previous run in a non-empty run folder.
    #[arg(long)]
    pub force: bool,
    /// Run exactly N steps (overrides time.duration).
    #[arg(long, value_name = "N", conflicts_with = "duration")]
    pub steps: Option<u64>,
    /// Simulated time in seconds (overrides time.duration).
    #[arg(long, value_name = "T")]
    pub duration: Option<f64>,
    /// Time step in seconds (overrides time.dt; still checked against the stable estimate
    /// unless the scene sets time.stability_check = false).
    #[arg(long, value_name = "DT")]
    pub dt: Option<f64>,
    /// No progress bar and no summary on stdout (errors still go to stderr).
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `cosserat run`.
///
/// # Errors
/// A scene that does not parse or resolve (with its key path), a run folder that cannot be
/// used, a failed step (after the run folder has been completed), or an I/O error.
pub fn run(args: &RunArgs) -> Result<()> {
    let overrides = Overrides {
        steps: args.steps,
        duration: args.duration,
        dt: args.dt,
    };
    let show = !args.quiet && std::io::stdout().is_terminal();
    let (report, folder, origin) = match (&args.resume, &args.scene) {
        (Some(dir), _) => resume_run(dir, show)?,
        (None, Some(scene)) => run_scene(scene, args.out.clone(), args.force, &overrides, show)?,
        (None, None) => bail!("give a scene, or --resume DIR"),
    };
    if !args.quiet {
        println!("{}", report.text);
    }
    match report.error {
        None => Ok(()),
        Some(e) => Err(anyhow!(
            "{origin}: the run stopped: {e}\n(results up to the last good step are in {})",
            folder.root.display()
        )),
    }
}

/// Finds `scene` (a built-in name or number, or a TOML file), resolves it with `overrides`,
/// prepares its run folder (`out`, default `runs/NAME`; `force` as [`RunFolder::prepare`]),
/// writes the resolved `scene.toml` and runs it ([`execute`], with a progress bar when
/// `progress`). Returns the report, the folder and the scene's origin (for messages).
///
/// # Errors
/// A scene that does not parse or resolve (with its key path), a run folder that cannot be
/// used, or an I/O error; a failed step is in [`RunReport::error`] instead.
pub fn run_scene(
    scene: &str,
    out: Option<PathBuf>,
    force: bool,
    overrides: &Overrides,
    progress: bool,
) -> Result<(RunReport, RunFolder, String)> {
    let src = find_scene(scene)?;
    let parsed = parse_scene(&src.text).map_err(|e| anyhow!("{}: {e}", src.origin))?;
    let resolved = parsed
        .resolve(&src.base_dir, &src.default_name, overrides)
        .map_err(|e| anyhow!("{}: {e}", src.origin))?;
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join(&resolved.name));
    let folder = RunFolder::prepare(&out, force)?;
    let header = format!(
        "# Resolved scene `{}` (from {}): every default filled in.\n# Re-run it with `cosserat run {}`.\n",
        resolved.name,
        src.origin,
        folder.root.join("scene.toml").display()
    );
    let body = toml::to_string(&resolved.scene).context("serializing the resolved scene")?;
    let scene_text = header + &body;
    folder.write_text("scene.toml", &scene_text)?;
    let context = RunContext {
        scene_text: &scene_text,
        base_dir: &src.base_dir,
        default_name: &src.default_name,
    };
    let report = execute(resolved, &folder, &src.origin, progress, &context, None)?;
    Ok((report, folder, src.origin))
}

/// What a checkpoint needs besides the state to be resumed: the `scene.toml` text (its
/// fingerprint), and the folder mesh files are read from and the default name, which the
/// resumed run resolves `scene.toml` with.
pub struct RunContext<'a> {
    /// The text of the folder's `scene.toml`.
    pub scene_text: &'a str,
    /// The folder relative mesh and shape files are read from.
    pub base_dir: &'a Path,
    /// The scene's name when it sets none.
    pub default_name: &'a str,
}

/// `cosserat run --resume DIR`: reopens the folder (its lock), reads `scene.toml` and
/// `checkpoint.bin`, resolves the scene as the stopped run did, restores the simulation and
/// the recorder, and runs on ([`execute`]).
///
/// # Errors
/// No such run folder, one another run holds, one without a checkpoint (with why: finished,
/// checkpoints off, killed before the first), a damaged checkpoint or one of another scene.
pub fn resume_run(dir: &Path, progress: bool) -> Result<(RunReport, RunFolder, String)> {
    let (folder, stale) = RunFolder::reopen(dir)?;
    if let (Some(s), true) = (&stale, progress) {
        eprintln!(
            "resuming {}: the stopped run ({s}) left a stale lock, taken over",
            dir.display()
        );
    }
    let scene_path = dir.join("scene.toml");
    let scene_text = std::fs::read_to_string(&scene_path).with_context(|| {
        format!(
            "{} is not a run folder: cannot read {}",
            dir.display(),
            scene_path.display()
        )
    })?;
    let ckpt = dir.join(CHECKPOINT_FILE);
    if !ckpt.is_file() {
        let status = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v.get("status").and_then(|s| s.as_str()).map(String::from));
        match status.as_deref() {
            Some(s) if s != "running" && s != "rendering" => {
                // A finished run removes its checkpoint, then its snapshot log: a run killed
                // between the two leaves the log, which nothing reads any more.
                let log = dir.join(SNAPSHOT_FILE);
                if log.is_file() {
                    std::fs::remove_file(&log)
                        .with_context(|| format!("removing {}", log.display()))?;
                }
                bail!(
                    "the run in {} has finished (status: {s}); there is nothing to resume",
                    dir.display()
                )
            }
            _ => bail!(
                "{} holds no {CHECKPOINT_FILE}: the run was stopped before its first checkpoint, or ran with output.checkpoint_interval = 0; rerun the scene with --force",
                dir.display()
            ),
        }
    }
    let (run_words, sim_words) = resume::decode_file(&ckpt, &scene_text)?;
    let mut r = WordReader::new(&run_words);
    let base_dir = PathBuf::from(r.text()?);
    let default_name = r.text()?;
    let origin = r.text()?;
    let parsed = parse_scene(&scene_text).map_err(|e| anyhow!("{}: {e}", scene_path.display()))?;
    let mut resolved = parsed
        .resolve(&base_dir, &default_name, &Overrides::default())
        .map_err(|e| anyhow!("{}: {e}", scene_path.display()))?;
    let checkpoint = cosserat::sim::Checkpoint::decode(&sim_words)
        .map_err(|e| anyhow!("{}: {e}", ckpt.display()))?;
    resolved
        .sim
        .restore(&checkpoint)
        .map_err(|e| anyhow!("{}: {e}", ckpt.display()))?;
    let context = RunContext {
        scene_text: &scene_text,
        base_dir: &base_dir,
        default_name: &default_name,
    };
    let rest: Vec<u64> = run_words[r.position()..].to_vec();
    let report = execute(resolved, &folder, &origin, progress, &context, Some(&rest))?;
    Ok((report, folder, origin))
}

/// What [`execute`] did.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// The failure that stopped the run, if any.
    pub error: Option<String>,
    /// A few human-readable lines.
    pub text: String,
    /// The `metrics.csv` rows, one per output frame.
    pub rows: Vec<MetricsRow>,
    /// The `summary.json` object.
    pub summary: serde_json::Value,
}

/// Largest and mean |κ| = max(|κ₁|, |κ₂|) (1/m) of the estimated principal curvatures over the
/// free boundary vertices and over the free interior vertices of one frame (pinned vertices
/// excluded): the check that free edges do not crumple or carry spurious curvature.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct CurvatureStats {
    boundary_max: f64,
    boundary_mean: f64,
    interior_max: f64,
    interior_mean: f64,
}

/// Per-vertex fields of one frame, all finite.
struct Fields {
    energy: Vec<f64>,
    stretch: Vec<f64>,
    bend: Vec<f64>,
    coupling: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    speed: Vec<f64>,
    displacement: Vec<f64>,
}

/// What the renderer needs of one frame.
struct Snapshot {
    time: f64,
    positions: Vec<[f64; 3]>,
    field: Vec<f64>,
}

/// Accumulates frames and metrics while the simulation runs.
struct Recorder<'a> {
    folder: &'a RunFolder,
    faces: &'a [[u32; 3]],
    frames: FrameFormat,
    field: Field,
    keep_snapshots: bool,
    rows: Vec<MetricsRow>,
    snapshots: Vec<Snapshot>,
    /// Non-finite field values replaced by 0 (degenerate geometry estimates).
    sanitized: usize,
    peak_kinetic: f64,
    /// Curvature statistics of the last captured frame.
    curvature: CurvatureStats,
    /// Mean rest edge length h (m).
    edge: f64,
    /// The largest |κ| h over the free vertices of all frames, with its vertex and time.
    worst_crease: (f64, usize, f64),
    /// The probe points' displacements.
    probes: ProbeTracker,
    /// Implicit and static runs: the Newton solves since the last row and the totals of the
    /// rows written.
    solver: Option<SolverTrack>,
    /// The snapshots appended to `snapshots.bin` (runs with checkpoints and pictures).
    log: Option<SnapshotLog>,
    /// Scenes with contact: the audit after every step ([`contact::ContactTrack`]).
    contact: Option<contact::ContactTrack>,
}

/// The Newton solves of an implicit or static run ([`Recorder::solver`]).
#[derive(Debug, Clone, Copy, Default)]
struct SolverTrack {
    /// The steps since the last captured row.
    since: SolverRow,
    /// The steps of the rows captured so far.
    total: SolverRow,
    /// Steps whose solve stopped on the step test (final residual above the tolerance).
    step_criterion_steps: u64,
}

impl SolverTrack {
    /// Every completed step's solves: the captured rows' and those since the last row.
    fn all(&self) -> SolverRow {
        let mut t = self.total;
        t.merge(&self.since);
        t
    }
}

/// The Newton options of an implicit or static integrator.
fn newton_options(i: &Integrator) -> Option<&NewtonOptions> {
    match i {
        Integrator::Explicit => None,
        Integrator::Implicit(o) => Some(&o.newton),
        Integrator::Static(o) => Some(o),
    }
}

/// The `summary.json` keys of the integrator: `integrator`, `scheme` and `adaptive` (implicit),
/// `linear_solver`, the Newton options, and the `solver` totals of `track` (null for explicit
/// runs).
fn integrator_summary(sim: &Simulation, track: Option<&SolverTrack>) -> serde_json::Value {
    let i = sim.integrator();
    let (scheme, adaptive) = match i {
        Integrator::Implicit(o) => (Some(o.scheme.name()), Some(o.adaptive)),
        _ => (None, None),
    };
    let newton = newton_options(i);
    let solver = track.map(|t| {
        let a = t.all();
        let per = |x: u64| {
            if a.steps > 0 {
                x as f64 / a.steps as f64
            } else {
                0.0
            }
        };
        serde_json::json!({
            "steps": a.steps,
            "newton_iterations": a.newton_iterations,
            "linear_iterations": a.linear_iterations,
            "force_evaluations": a.evaluations,
            "halvings": a.halvings,
            "load_steps": a.load_steps,
            "worst_residual": a.max_residual,
            "newton_iterations_per_step": per(a.newton_iterations),
            "linear_iterations_per_step": per(a.linear_iterations),
            "steps_converged_by_step_test": t.step_criterion_steps,
        })
    });
    serde_json::json!({
        "integrator": i.name(),
        "scheme": scheme,
        "adaptive": adaptive,
        "linear_solver": newton.map(|n| n.linear.name()),
        "newton": newton.map(|n| serde_json::json!({
            "tolerance": n.tolerance,
            "step_tolerance": n.step_tolerance,
            "max_iterations": n.max_iterations,
            "max_linear_iterations": n.max_linear_iterations,
        })),
        "solver": solver,
    })
}

/// The console line of the solver totals (implicit and static runs).
fn solver_text(sim: &Simulation, track: &SolverTrack) -> String {
    let a = track.all();
    let i = sim.integrator();
    let scheme = match i {
        Integrator::Implicit(o) => format!(" {}", o.scheme.name()),
        _ => String::new(),
    };
    let linear = newton_options(i).map_or("", |n| n.linear.name());
    let steps = a.steps.max(1) as f64;
    format!(
        "\n  solver: {}{scheme}, {linear}: {} Newton iterations ({:.2} per step), {} linear iterations ({:.1} per step), {} force evaluations, {} halvings, {} load steps; worst residual {:.3e}",
        i.name(),
        a.newton_iterations,
        a.newton_iterations as f64 / steps,
        a.linear_iterations,
        a.linear_iterations as f64 / steps,
        a.evaluations,
        a.halvings,
        a.load_steps,
        a.max_residual,
    )
}

/// The first energy term that is not finite.
fn non_finite_term(e: &Energies) -> Option<&'static str> {
    [
        ("kinetic", e.kinetic),
        ("stretch", e.internal.stretch),
        ("bend", e.internal.bend),
        ("coupling", e.internal.coupling),
        ("gravity", e.gravity),
    ]
    .into_iter()
    .find(|(_, v)| !v.is_finite())
    .map(|(t, _)| t)
}

fn clean(v: f64, count: &mut usize) -> f64 {
    if v.is_finite() {
        v
    } else {
        *count += 1;
        0.0
    }
}

/// PLY property names of the per-vertex tensor fields, in the (u, v) material chart, three
/// components (00, 01, 11) of each symmetric tensor: the metric a_αβ and curvature b_αβ
/// (covariant; b_αβ = a_3 · r_,αβ, 1/m for unit chart scale), the strains ε_αβ = ½(a_αβ − A_αβ)
/// and κ_αβ = −(b_αβ − B_αβ) (eq 17, covariant), and the stresses N′^αβ (N/m) and M^αβ (N),
/// contravariant (eq 27).
const TENSOR_NAMES: [&str; 18] = [
    "a00", "a01", "a11", "b00", "b01", "b11", "eps00", "eps01", "eps11", "kap00", "kap01", "kap11",
    "nprime00", "nprime01", "nprime11", "m00", "m01", "m11",
];

/// Per-vertex tensor fields of the last evaluation, in [`TENSOR_NAMES`] order, and the unit
/// normals a_3; non-finite values (degenerate vertices) are written as 0 and counted.
struct TensorFields {
    components: Vec<Vec<f64>>,
    normals: Vec<cosserat::Vec3>,
}

fn tensor_fields(sim: &Simulation, sanitized: &mut usize) -> TensorFields {
    let n = sim.n_vertices();
    let mut components = vec![Vec::with_capacity(n); TENSOR_NAMES.len()];
    let mut normals = Vec::with_capacity(n);
    for i in 0..n {
        let g = &sim.vertex_geometry(i);
        let st = &sim.vertex_stress(i);
        let tensors = [
            g.metric.lower.0,
            g.curvature.0,
            st.strain.stretch.0,
            st.strain.bend.0,
            st.constitutive.effective_membrane.0,
            st.constitutive.bending.0,
        ];
        for (k, m) in tensors.iter().enumerate() {
            for (c, (r, col)) in [(0, 0), (0, 1), (1, 1)].into_iter().enumerate() {
                components[3 * k + c].push(clean(m[(r, col)], sanitized));
            }
        }
        let nrm = g.frame.normal;
        normals.push(if nrm.iter().all(|c| c.is_finite()) {
            nrm
        } else {
            *sanitized += 1;
            cosserat::Vec3::zeros()
        });
    }
    TensorFields {
        components,
        normals,
    }
}

impl Fields {
    /// The fields of the simulation's last evaluation, one entry per vertex: the energy
    /// densities W = W_stretch + W_bend + W_coupling and its three terms (J/m²), the estimated
    /// principal curvatures κ₁, κ₂ (1/m), the speed |v| (m/s) and the displacement |r − R| (m).
    /// Non-finite values (degenerate geometry estimates) are written as 0 and counted in
    /// `sanitized`.
    fn of(sim: &Simulation, sanitized: &mut usize) -> Self {
        let n = sim.n_vertices();
        let mut f = Fields {
            energy: Vec::with_capacity(n),
            stretch: Vec::with_capacity(n),
            bend: Vec::with_capacity(n),
            coupling: Vec::with_capacity(n),
            k1: Vec::with_capacity(n),
            k2: Vec::with_capacity(n),
            speed: Vec::with_capacity(n),
            displacement: Vec::with_capacity(n),
        };
        let s = sanitized;
        for i in 0..n {
            let st = sim.vertex_stress(i);
            let d = st.density;
            f.energy.push(clean(d.total(), s));
            f.stretch.push(clean(d.stretch, s));
            f.bend.push(clean(d.bend, s));
            f.coupling.push(clean(d.coupling, s));
            let g = &sim.vertex_geometry(i);
            let k = principal_at(&g.frame.tangents, &g.metric, &g.curvature);
            f.k1.push(clean(k.k1, s));
            f.k2.push(clean(k.k2, s));
            f.speed.push(clean(sim.state().velocities[i].norm(), s));
            f.displacement.push(clean(
                (sim.state().positions[i] - sim.reference().rest_positions[i]).norm(),
                s,
            ));
        }
        f
    }

    /// The per-vertex values of `field` (mean curvature H = (κ₁ + κ₂)/2, 1/m; empty for
    /// [`Field::None`]), for the PNG frames.
    fn into_field(self, field: Field) -> Vec<f64> {
        match field {
            Field::Energy => self.energy,
            Field::Stretch => self.stretch,
            Field::Bend => self.bend,
            Field::Coupling => self.coupling,
            Field::K1 => self.k1,
            Field::K2 => self.k2,
            Field::Mean => self
                .k1
                .iter()
                .zip(&self.k2)
                .map(|(a, b)| 0.5 * (a + b))
                .collect(),
            Field::Speed => self.speed,
            Field::Displacement => self.displacement,
            Field::None => Vec::new(),
        }
    }
}

/// The `metrics.csv` row of frame `index`: the state's step and time (s), its energies `e`
/// (J) and the largest displacement (m) and speed (m/s) of `f`.
fn metrics_row(index: usize, sim: &Simulation, e: &Energies, f: &Fields) -> MetricsRow {
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    MetricsRow {
        frame: index,
        step: sim.state().step,
        time: sim.state().time,
        kinetic: e.kinetic,
        stretch: e.internal.stretch,
        bend: e.internal.bend,
        coupling: e.internal.coupling,
        gravity: e.gravity,
        total: e.total(),
        max_displacement: max(&f.displacement),
        max_speed: max(&f.speed),
        solver: None,
    }
}

impl<'a> Recorder<'a> {
    /// A recorder for a run of `sim` into `folder` as `plan` says, before frame 0.
    fn new(
        folder: &'a RunFolder,
        faces: &'a [[u32; 3]],
        plan: &OutputPlan,
        sim: &Simulation,
        probes: ProbeTracker,
    ) -> Self {
        Recorder {
            folder,
            faces,
            frames: plan.frames,
            field: plan.field,
            keep_snapshots: plan.png || plan.gif || plan.gltf,
            rows: Vec::new(),
            snapshots: Vec::new(),
            sanitized: 0,
            peak_kinetic: 0.0,
            curvature: CurvatureStats::default(),
            edge: quality(sim.topology(), &sim.reference().rest_positions).mean_edge,
            worst_crease: (0.0, 0, 0.0),
            probes,
            solver: (*sim.integrator() != Integrator::Explicit).then(SolverTrack::default),
            log: None,
            contact: None,
        }
    }
}

fn save_solver_row(w: &mut RunWords, r: &SolverRow) {
    for x in [
        r.steps,
        r.newton_iterations,
        r.linear_iterations,
        r.evaluations,
        r.halvings,
        r.load_steps,
    ] {
        w.word(x);
    }
    w.real(r.max_residual);
}

fn load_solver_row(r: &mut WordReader<'_>) -> Result<SolverRow> {
    Ok(SolverRow {
        steps: r.word()?,
        newton_iterations: r.word()?,
        linear_iterations: r.word()?,
        evaluations: r.word()?,
        halvings: r.word()?,
        load_steps: r.word()?,
        max_residual: r.real()?,
    })
}

impl Recorder<'_> {
    /// The recorder's history as words (rows, peaks, curvature, probes, solver totals, the
    /// snapshot log's extent), for a checkpoint.
    fn save(&self, w: &mut RunWords) {
        w.word(self.rows.len() as u64);
        for row in &self.rows {
            w.word(row.frame as u64);
            w.word(row.step);
            for x in [
                row.time,
                row.kinetic,
                row.stretch,
                row.bend,
                row.coupling,
                row.gravity,
                row.total,
                row.max_displacement,
                row.max_speed,
            ] {
                w.real(x);
            }
            w.flag(row.solver.is_some());
            if let Some(sr) = &row.solver {
                save_solver_row(w, sr);
            }
        }
        w.word(self.sanitized as u64);
        w.real(self.peak_kinetic);
        let c = &self.curvature;
        for x in [
            c.boundary_max,
            c.boundary_mean,
            c.interior_max,
            c.interior_mean,
        ] {
            w.real(x);
        }
        w.real(self.worst_crease.0);
        w.word(self.worst_crease.1 as u64);
        w.real(self.worst_crease.2);
        w.word(self.probes.frames.len() as u64);
        for f in &self.probes.frames {
            w.word(f.len() as u64);
            for d in f {
                d.iter().for_each(|x| w.real(*x));
            }
        }
        w.word(self.probes.peak.len() as u64);
        for (a, b) in &self.probes.peak {
            w.real(*a);
            w.real(*b);
        }
        w.flag(self.solver.is_some());
        if let Some(t) = &self.solver {
            save_solver_row(w, &t.since);
            save_solver_row(w, &t.total);
            w.word(t.step_criterion_steps);
        }
        w.word(self.log.as_ref().map_or(0, |l| l.count));
        w.word(self.log.as_ref().map_or(0, |l| l.bytes));
        w.word(self.snapshots.len() as u64);
        w.flag(self.contact.is_some());
        if let Some(c) = &self.contact {
            c.save(w);
        }
    }

    /// Reads [`Self::save`]'s words into a fresh recorder; reopens the snapshot log (when
    /// this run keeps one) and reads its frames back.
    fn load(&mut self, r: &mut WordReader<'_>, logged: bool) -> Result<()> {
        let n = r.count()?;
        self.rows.clear();
        for _ in 0..n {
            let frame = usize::try_from(r.word()?)?;
            let step = r.word()?;
            let mut v = [0.0; 9];
            for x in &mut v {
                *x = r.real()?;
            }
            let solver = if r.flag()? {
                Some(load_solver_row(r)?)
            } else {
                None
            };
            self.rows.push(MetricsRow {
                frame,
                step,
                time: v[0],
                kinetic: v[1],
                stretch: v[2],
                bend: v[3],
                coupling: v[4],
                gravity: v[5],
                total: v[6],
                max_displacement: v[7],
                max_speed: v[8],
                solver,
            });
        }
        self.sanitized = usize::try_from(r.word()?)?;
        self.peak_kinetic = r.real()?;
        self.curvature = CurvatureStats {
            boundary_max: r.real()?,
            boundary_mean: r.real()?,
            interior_max: r.real()?,
            interior_mean: r.real()?,
        };
        self.worst_crease = (r.real()?, usize::try_from(r.word()?)?, r.real()?);
        let frames = r.count()?;
        self.probes.frames.clear();
        for _ in 0..frames {
            let k = r.count()?;
            let mut f = Vec::with_capacity(k);
            for _ in 0..k {
                f.push([r.real()?, r.real()?, r.real()?]);
            }
            self.probes.frames.push(f);
        }
        let peaks = r.count()?;
        if peaks != self.probes.peak.len() {
            bail!(
                "the checkpoint has {peaks} probes, the scene {}",
                self.probes.peak.len()
            );
        }
        for p in &mut self.probes.peak {
            *p = (r.real()?, r.real()?);
        }
        if r.flag()? != self.solver.is_some() {
            bail!("the checkpoint's integrator is not the scene's");
        }
        if let Some(t) = self.solver.as_mut() {
            t.since = load_solver_row(r)?;
            t.total = load_solver_row(r)?;
            t.step_criterion_steps = r.word()?;
        }
        let (count, bytes, kept) = (r.word()?, r.word()?, r.word()?);
        if self.keep_snapshots && logged {
            let path = self.folder.root.join(SNAPSHOT_FILE);
            let (log, frames) = SnapshotLog::reopen(&path, count, bytes)?;
            if frames.len() as u64 != kept {
                bail!(
                    "{} holds {} frames, its checkpoint {kept}",
                    path.display(),
                    frames.len()
                );
            }
            self.snapshots = frames
                .into_iter()
                .map(|(time, positions, field)| Snapshot {
                    time,
                    positions,
                    field,
                })
                .collect();
            self.log = Some(log);
        } else if self.keep_snapshots && kept > 0 {
            bail!("the checkpoint's snapshots were not logged; rerun the scene with --force");
        }
        if r.flag()? != self.contact.is_some() {
            bail!("the checkpoint's contact audit does not match the scene's contact");
        }
        if let Some(c) = self.contact.as_mut() {
            c.load(r)?;
        }
        Ok(())
    }
}

impl Recorder<'_> {
    /// Evaluates the current state, writes its mesh frame and records its metrics row. A
    /// state whose energy is not finite (finite positions, overflowing energy: a blow-up the
    /// step did not flag) is refused before anything is written.
    fn capture(&mut self, sim: &mut Simulation) -> Result<Energies> {
        let e = sim.energies();
        if let Some(term) = non_finite_term(&e) {
            bail!(
                "step {} (t = {:.6e}): non-finite {term} energy; the run blew up — lower dt or the loads",
                sim.state().step,
                sim.state().time
            );
        }
        let f = Fields::of(sim, &mut self.sanitized);
        self.track_curvature(sim, &f);
        let index = self.rows.len();
        self.write_frame(sim, index, &f)?;
        let mut row = metrics_row(index, sim, &e, &f);
        row.solver = self.solver.as_mut().map(|s| {
            let since = std::mem::take(&mut s.since);
            s.total.merge(&since);
            since
        });
        self.rows.push(row);
        self.probes.record_frame(sim);
        self.peak_kinetic = self.peak_kinetic.max(e.kinetic);
        if self.keep_snapshots {
            let snap = Snapshot {
                time: sim.state().time,
                positions: sim
                    .state()
                    .positions
                    .iter()
                    .map(|p| [p.x, p.y, p.z])
                    .collect(),
                field: f.into_field(self.field),
            };
            if let Some(log) = self.log.as_mut() {
                log.append(snap.time, &snap.positions, &snap.field)?;
            }
            self.snapshots.push(snap);
        }
        Ok(e)
    }

    /// Sets [`Recorder::curvature`] to the |κ| = max(|κ₁|, |κ₂|) statistics (1/m) of the free
    /// boundary and free interior vertices of `f`, and raises [`Recorder::worst_crease`] where
    /// a free vertex has a larger |κ| h.
    fn track_curvature(&mut self, sim: &Simulation, f: &Fields) {
        let (mut bmax, mut bsum, mut bn, mut imax, mut isum, mut inn) =
            (0.0_f64, 0.0, 0, 0.0_f64, 0.0, 0);
        for i in 0..sim.n_vertices() {
            if sim.is_pinned(i) {
                continue;
            }
            let k = f.k1[i].abs().max(f.k2[i].abs());
            if k * self.edge > self.worst_crease.0 {
                self.worst_crease = (k * self.edge, i, sim.state().time);
            }
            if sim
                .topology()
                .is_boundary(cosserat::ids::VertexId(i as u32))
            {
                bmax = bmax.max(k);
                bsum += k;
                bn += 1;
            } else {
                imax = imax.max(k);
                isum += k;
                inn += 1;
            }
        }
        self.curvature = CurvatureStats {
            boundary_max: bmax,
            boundary_mean: if bn > 0 { bsum / bn as f64 } else { 0.0 },
            interior_max: imax,
            interior_mean: if inn > 0 { isum / inn as f64 } else { 0.0 },
        };
    }

    /// Writes mesh frame `index` in the run's frame format: OBJ positions, or binary PLY with
    /// the fields `f`, the [`TENSOR_NAMES`] tensors and the unit normals.
    fn write_frame(&mut self, sim: &Simulation, index: usize, f: &Fields) -> Result<()> {
        match self.frames {
            FrameFormat::None => {}
            FrameFormat::Obj => {
                write_obj(
                    &self.folder.frame_path(index, "obj"),
                    &sim.state().positions,
                    self.faces,
                    None,
                )?;
            }
            FrameFormat::Ply => {
                let t = tensor_fields(sim, &mut self.sanitized);
                let mut scalars: Vec<(&str, &[f64])> = vec![
                    ("energy", &f.energy),
                    ("stretch", &f.stretch),
                    ("bend", &f.bend),
                    ("coupling", &f.coupling),
                    ("k1", &f.k1),
                    ("k2", &f.k2),
                    ("speed", &f.speed),
                    ("displacement", &f.displacement),
                ];
                for (name, values) in TENSOR_NAMES.iter().zip(&t.components) {
                    scalars.push((name, values));
                }
                write_ply(
                    &self.folder.frame_path(index, "ply"),
                    &sim.state().positions,
                    self.faces,
                    &scalars,
                    &[("normal", &t.normals)],
                    &PlyOptions::default(),
                )?;
            }
        }
        Ok(())
    }
}

/// Colour style of a field, with its range over the whole run: 0 (or −m for signed fields)
/// to the 99th percentile m of the (absolute) values, unless fixed in the scene; energy
/// densities on a log scale from 10⁻⁴ m to m.
fn field_style(field: Field, snaps: &[Snapshot], fixed: Option<[f64; 2]>) -> Option<FieldStyle> {
    let (caption, map, signed, log) = match field {
        Field::None => return None,
        Field::Energy => ("energy density W (J/m2)", ColorMap::Magma, false, true),
        Field::Stretch => (
            "stretch energy density (J/m2)",
            ColorMap::Magma,
            false,
            true,
        ),
        Field::Bend => ("bend energy density (J/m2)", ColorMap::Magma, false, true),
        Field::Coupling => (
            "coupling energy density (J/m2)",
            ColorMap::Coolwarm,
            true,
            false,
        ),
        Field::K1 => (
            "principal curvature k1 (1/m)",
            ColorMap::Coolwarm,
            true,
            false,
        ),
        Field::K2 => (
            "principal curvature k2 (1/m)",
            ColorMap::Coolwarm,
            true,
            false,
        ),
        Field::Mean => ("mean curvature H (1/m)", ColorMap::Coolwarm, true, false),
        Field::Speed => ("speed (m/s)", ColorMap::Viridis, false, false),
        Field::Displacement => ("displacement (m)", ColorMap::Viridis, false, false),
    };
    let style = FieldStyle::new(caption, map);
    if let Some([lo, hi]) = fixed {
        return Some(style.with_range(lo, hi));
    }
    let mut all: Vec<f64> = snaps
        .iter()
        .flat_map(|s| s.field.iter().map(|v| v.abs()))
        .collect();
    all.sort_by(f64::total_cmp);
    let m = if all.is_empty() {
        0.0
    } else {
        all[((all.len() - 1) as f64 * 0.99) as usize]
    };
    let m = if m > 0.0 {
        m
    } else {
        all.last().copied().unwrap_or(0.0)
    };
    let m = if m > 0.0 { m } else { 1.0 };
    Some(if signed {
        style.with_range(-m, m)
    } else if log {
        // Energy densities span decades (concentrated at pins and loads): four of them.
        style.with_range(1e-4 * m, m).with_log(true)
    } else {
        style.with_range(0.0, m)
    })
}

fn camera(view: View, view_dir: Option<[f64; 3]>, points: &[[f64; 3]]) -> Camera {
    if let Some(d) = view_dir {
        return Camera::fit(points, d);
    }
    match view {
        View::Iso => Camera::fit_default(points),
        View::Top => Camera::top(points),
        View::Front => Camera::fit(points, [0.0, -1.0, 0.35]),
        View::Side => Camera::fit(points, [1.0, 0.0, 0.35]),
    }
}

/// Every finite position of every snapshot (subsampled to at most about 200 000 points): the
/// camera then frames the whole run once, so the animation does not jump.
fn all_points(snaps: &[Snapshot]) -> Vec<[f64; 3]> {
    let total: usize = snaps.iter().map(|s| s.positions.len()).sum();
    let stride = total / 200_000 + 1;
    snaps
        .iter()
        .flat_map(|s| s.positions.iter().step_by(stride))
        .filter(|p| p.iter().all(|c| c.is_finite()))
        .copied()
        .collect()
}

/// The ground drawn: none seen from straight above (`from_top`); else the scene's ground plane
/// (a static +z plane collider) or, without one, a display floor just under the lowest framed
/// point (not a collider: for depth).
fn ground_of(from_top: bool, bodies: &SceneBodies, framed: &[[f64; 3]]) -> Option<f64> {
    if from_top {
        None
    } else {
        bodies
            .ground()
            .or_else(|| Decor::floor_under(framed).ground)
    }
}

/// Renders the PNG frames and the GIF, the colliders in `bodies` drawn at each frame's time;
/// returns the number of PNGs written.
fn render_all(
    resolved_name: &str,
    plan: &OutputPlan,
    dt: f64,
    faces: &[[u32; 3]],
    snaps: &[Snapshot],
    folder: &RunFolder,
    bodies: &SceneBodies,
) -> Result<usize> {
    let style = field_style(plan.field, snaps, plan.range);
    let times: Vec<f64> = snaps.iter().map(|s| s.time).collect();
    let fixed_points = bodies.framing(&all_points(snaps), &times);
    let fixed_cam = camera(plan.view, plan.view_dir, &fixed_points);
    let delay = ((100.0 * plan.every as f64 * dt).round() as u16).clamp(3, 50);
    let mut gif = plan.gif.then(|| GifWriter::new(folder.gif_path(), delay));
    let mut pngs = 0;
    let ground = ground_of(
        plan.view == View::Top && plan.view_dir.is_none(),
        bodies,
        &fixed_points,
    );
    for (k, s) in snaps.iter().enumerate() {
        let cam = if plan.follow {
            camera(
                plan.view,
                plan.view_dir,
                &bodies.framing(&s.positions, &[s.time]),
            )
        } else {
            fixed_cam
        };
        let mut opts = RenderOptions::sized(plan.width, plan.height)
            .with_title(format!("{resolved_name}   t = {:.3} s", s.time));
        opts.wireframe = plan.wireframe;
        opts.decor = bodies.decor_at(s.time, ground);
        let field = style.as_ref().map(|st| (s.field.as_slice(), st));
        let img = render_mesh(&s.positions, faces, field, &cam, &opts);
        if plan.png {
            save_png(&img, folder.png_path(k))?;
            pngs += 1;
        }
        if let Some(g) = gif.as_mut() {
            g.add_frame(&img)?;
        }
    }
    if let Some(g) = gif {
        if g.frame_count() > 0 {
            g.finish()?;
        }
    }
    Ok(pngs)
}

/// How the step loop of [`execute`] ended.
#[derive(Debug, Clone, Default)]
struct StepLoop {
    /// The failure that stopped it, if any.
    error: Option<String>,
    /// Steps completed.
    done: u64,
    /// Largest displacement from rest over all completed steps (m).
    peak_displacement: f64,
    /// Most degenerate vertices reported by one step.
    max_degenerate: usize,
    /// Most vertices the fold barrier acted on in one step.
    max_folded: usize,
    /// The loop has ended (all steps, a failure, or the rest test): a resumed run only renders.
    ended: bool,
}

impl StepLoop {
    fn save(&self, w: &mut RunWords) {
        w.flag(self.error.is_some());
        if let Some(e) = &self.error {
            w.text(e);
        }
        w.word(self.done);
        w.real(self.peak_displacement);
        w.word(self.max_degenerate as u64);
        w.word(self.max_folded as u64);
        w.flag(self.ended);
    }

    fn load(r: &mut WordReader<'_>) -> Result<Self> {
        let error = if r.flag()? { Some(r.text()?) } else { None };
        Ok(Self {
            error,
            done: r.word()?,
            peak_displacement: r.real()?,
            max_degenerate: usize::try_from(r.word()?)?,
            max_folded: usize::try_from(r.word()?)?,
            ended: r.flag()?,
        })
    }
}

fn save_rest(rest: Option<&RestWatch>, w: &mut RunWords) {
    w.flag(rest.is_some());
    if let Some(rw) = rest {
        w.flag(rw.last.is_some());
        if let Some((a, b, c)) = rw.last {
            w.real(a);
            w.real(b);
            w.real(c);
        }
        w.flag(rw.relaxed);
    }
}

fn load_rest(rest: Option<&mut RestWatch>, r: &mut WordReader<'_>) -> Result<()> {
    if r.flag()? != rest.is_some() {
        bail!("the checkpoint's time.until_rest is not the scene's");
    }
    if let Some(rw) = rest {
        rw.last = if r.flag()? {
            Some((r.real()?, r.real()?, r.real()?))
        } else {
            None
        };
        rw.relaxed = r.flag()?;
    }
    Ok(())
}

/// The fixed facts of a run and what its streamed files need: names for `summary.json`, the
/// clock, the checkpoint interval and the resume context.
struct Live<'r> {
    name: &'r str,
    description: Option<&'r str>,
    origin: &'r str,
    steps: u64,
    faces: usize,
    start: Instant,
    /// Step-loop wall time (s) of the sessions before a resume.
    wall_before: f64,
    checkpoint_interval: u64,
    context: &'r RunContext<'r>,
}

impl Live<'_> {
    fn wall(&self) -> f64 {
        self.wall_before + self.start.elapsed().as_secs_f64()
    }

    /// Rewrites `metrics.csv` (atomically) from the rows so far.
    fn write_metrics(&self, rec: &Recorder<'_>) -> Result<()> {
        let probe_columns = rec.probes.column_names();
        rec.folder.write_text(
            "metrics.csv",
            &metrics_csv(&rec.rows, &probe_columns, &rec.probes.frames),
        )?;
        Ok(())
    }

    /// Rewrites `metrics.csv` and `summary.json` (atomically) for the current state, with
    /// `status` (`running`, `rendering`); `e` holds the current state's energies.
    fn write_progress(
        &self,
        sim: &Simulation,
        rec: &Recorder<'_>,
        run: &StepLoop,
        rest: Option<&RestWatch>,
        e: &Energies,
        status: &str,
    ) -> Result<()> {
        self.write_metrics(rec)?;
        let outcome = Outcome {
            name: self.name,
            description: self.description,
            origin: self.origin,
            requested_steps: self.steps,
            faces: self.faces,
            run: run.clone(),
            final_e: *e,
            final_displacement: sim.max_displacement(),
            final_speed: max_speed(sim),
            pngs: 0,
            gif: false,
            warnings: crease_warnings(rec),
            wall: self.wall(),
            render_wall: 0.0,
            rest,
        };
        let mut summary = outcome.summary(sim, rec);
        if let Some(obj) = summary.as_object_mut() {
            obj.insert("status".into(), status.into());
            obj.insert("error".into(), run.error.clone().into());
        }
        rec.folder.write_text(
            "summary.json",
            &(serde_json::to_string_pretty(&summary)? + "\n"),
        )?;
        Ok(())
    }

    /// Writes `checkpoint.bin` (atomically) after syncing the snapshot log.
    fn write_checkpoint(
        &self,
        sim: &Simulation,
        rec: &mut Recorder<'_>,
        run: &StepLoop,
        rest: Option<&RestWatch>,
    ) -> Result<()> {
        if let Some(log) = rec.log.as_mut() {
            log.sync()?;
        }
        let mut w = RunWords::default();
        let base = std::fs::canonicalize(self.context.base_dir)
            .unwrap_or_else(|_| self.context.base_dir.to_path_buf());
        w.text(&base.to_string_lossy());
        w.text(self.context.default_name);
        w.text(self.origin);
        run.save(&mut w);
        save_rest(rest, &mut w);
        w.real(self.wall());
        rec.save(&mut w);
        let bytes = resume::encode_file(self.context.scene_text, &w.0, &sim.checkpoint().encode());
        rec.folder.write_bytes(CHECKPOINT_FILE, &bytes)?;
        Ok(())
    }
}

/// The largest vertex speed (m/s) of the current state.
fn max_speed(sim: &Simulation) -> f64 {
    sim.state()
        .velocities
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max)
}

/// Sets each timed load (gusts, gravity ramps) to its value at the current time
/// ([`Simulation::set_load`], which validates it); the error names the time.
fn set_timed_loads(sim: &mut Simulation, timed: &[TimedLoad]) -> std::result::Result<(), String> {
    for g in timed {
        let time = sim.state().time;
        sim.set_load(g.load, g.load_at(time))
            .map_err(|e| format!("timed load {} at t = {time:.6e}: {e}", g.load))?;
    }
    Ok(())
}

/// The gravity ramps among `timed` (set before frame 0 too, so that its energies have the
/// ramp's gravity at t = 0).
fn ramps(timed: &[TimedLoad]) -> Vec<TimedLoad> {
    timed
        .iter()
        .filter(|t| t.is_gravity_ramp())
        .copied()
        .collect()
}

/// The progress bar of a run of `steps` steps on stdout, or a hidden one without `progress`.
fn progress_bar(progress: bool, steps: u64) -> ProgressBar {
    let pb = if progress {
        ProgressBar::with_draw_target(Some(steps), ProgressDrawTarget::stdout())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps  {per_sec}  {msg}  ETA {eta}",
    ) {
        pb.set_style(style);
    }
    pb
}

/// Captures frame 0 (unless resumed), then runs up to `steps` steps (each after setting the
/// timed loads for the current time), capturing a frame after every `every` steps and after the
/// last one; after each capture `metrics.csv` and `summary.json` (status `running`) are
/// rewritten, and every `live.checkpoint_interval` steps `checkpoint.bin`. Stops at the first
/// failed step, non-finite step energy or failed capture (a state whose energy overflows is
/// rejected: the simulation returns to the step's start, [`Simulation::reject_step`]), or, with
/// `rest`, at the first captured frame after a step that passes its rest test (checked after
/// the capture, so the frames up to there are those of the run without it). `out` is the loop
/// so far (a fresh one, or a resumed run's).
#[allow(clippy::too_many_arguments)]
fn step_loop(
    sim: &mut Simulation,
    rec: &mut Recorder<'_>,
    timed: &[TimedLoad],
    (steps, every): (u64, u64),
    mut rest: Option<&mut RestWatch>,
    pb: &ProgressBar,
    live: &Live<'_>,
    mut out: StepLoop,
) -> StepLoop {
    let checkpoints = live.checkpoint_interval;
    if out.ended {
        return out;
    }
    if rec.rows.is_empty() {
        if let Err(e) = set_timed_loads(sim, &ramps(timed)) {
            out.error = Some(e);
            return out;
        }
        match rec.capture(sim) {
            Ok(e) => {
                let r = live
                    .write_progress(sim, rec, &out, rest.as_deref(), &e, "running")
                    .and_then(|()| {
                        if checkpoints > 0 {
                            live.write_checkpoint(sim, rec, &out, rest.as_deref())
                        } else {
                            Ok(())
                        }
                    });
                if let Err(e) = r {
                    out.error = Some(format!("writing the run folder: {e:#}"));
                }
            }
            Err(e) => out.error = Some(format!("writing frame 0: {e:#}")),
        }
    } else if let Err(e) = live.write_metrics(rec) {
        // Resumed: the rows after the checkpoint are dropped (they are made again).
        out.error = Some(format!("writing the run folder: {e:#}"));
    }
    pb.set_position(out.done);
    // The state before the last completed step, with the loop's and the recorder's counts then:
    // a step whose *result* fails the next step's start checks (the library checks a state
    // when it starts the step from it) is undone to here, so that the run ends at its last
    // good state.
    let mut previous: Option<(cosserat::sim::Checkpoint, Undo)> = None;
    while out.error.is_none() && out.done < steps {
        if let Err(e) = set_timed_loads(sim, timed) {
            out.error = Some(e);
            break;
        }
        let before = (
            out.clone(),
            rec.peak_kinetic,
            rec.probes.peak.clone(),
            rec.solver,
        );
        let undo_here = (sim.checkpoint(), (before.clone(), rec.rows.len()));
        match sim.step() {
            Ok(rep) => {
                if let Some(term) = non_finite_term(&rep.energies) {
                    out.error = Some(format!(
                        "step {} (t = {:.6e}): non-finite {term} energy; the run blew up — lower dt or the loads",
                        rep.step - 1,
                        rep.time - sim.dt()
                    ));
                    break;
                }
                out.done += 1;
                rec.peak_kinetic = rec.peak_kinetic.max(rep.energies.kinetic);
                out.max_degenerate = out.max_degenerate.max(rep.degenerate_vertices);
                out.max_folded = out.max_folded.max(rep.folded_vertices);
                out.peak_displacement = out.peak_displacement.max(sim.max_displacement());
                rec.probes.track(sim);
                if let Some(c) = rec.contact.as_mut() {
                    c.after_step(sim);
                }
                if let Some(s) = rec.solver.as_mut() {
                    s.since.add(&rep.solve);
                    let tolerance = newton_options(sim.integrator()).map_or(0.0, |n| n.tolerance);
                    if rep.solve.residual > tolerance {
                        s.step_criterion_steps += 1;
                    }
                }
            }
            Err(e) => {
                let start_state_failed = matches!(
                    e,
                    cosserat::SimError::EnergyBlowUp { step, .. }
                        | cosserat::SimError::NonFinite { step, .. }
                        | cosserat::SimError::Collapsed { step, .. }
                        if step == sim.state().step
                );
                if let (true, Some((c, undo))) = (start_state_failed, previous.take()) {
                    undo_last_step(sim, rec, &mut out, &c, undo);
                }
                let mut text = e.to_string();
                if matches!(e, cosserat::SimError::NewtonFailed { .. }) {
                    text.push_str(" (scene keys: time.dt, time.adaptive = true, time.newton.max_iterations, time.newton.tolerance, time.newton.linear)");
                }
                out.error = Some(text);
                break;
            }
        }
        if out.done % every == 0 || out.done == steps {
            match rec.capture(sim) {
                Err(e) => {
                    if sim
                        .state()
                        .positions
                        .iter()
                        .all(|p| p.iter().all(|c| c.is_finite()))
                        && e.to_string().contains("non-finite")
                    {
                        // The step's state is not usable: back to its start, and the peaks
                        // and counts of before it.
                        sim.reject_step();
                        let (run, kinetic, peaks, solver) = before;
                        out = run;
                        rec.peak_kinetic = kinetic;
                        rec.probes.peak = peaks;
                        rec.solver = solver;
                    }
                    out.error = Some(format!("frame {}: {e:#}", rec.rows.len()));
                }
                Ok(e) => {
                    if let Err(e) =
                        live.write_progress(sim, rec, &out, rest.as_deref(), &e, "running")
                    {
                        out.error = Some(format!("writing the run folder: {e:#}"));
                    } else if rest.as_deref_mut().is_some_and(|r| r.check(sim)) {
                        pb.inc(1);
                        break;
                    }
                }
            }
        }
        previous = out.error.is_none().then_some(undo_here);
        if out.error.is_none() && checkpoints > 0 && out.done % checkpoints == 0 {
            if let Err(e) = live.write_checkpoint(sim, rec, &out, rest.as_deref()) {
                out.error = Some(format!("writing the checkpoint: {e:#}"));
            }
        }
        pb.inc(1);
        if out.done % 32 == 0 {
            pb.set_message(format!("t = {:.3} s", sim.state().time));
        }
    }
    out.ended = true;
    if checkpoints > 0 {
        if let Err(e) = live.write_checkpoint(sim, rec, &out, rest.as_deref()) {
            out.error
                .get_or_insert_with(|| format!("writing the checkpoint: {e:#}"));
        }
    }
    out
}

/// What [`undo_last_step`] puts back: the loop, peak kinetic energy, probe peaks and solver
/// counts before the step, and the number of rows then.
type Undo = ((StepLoop, f64, Vec<(f64, f64)>, Option<SolverTrack>), usize);

/// Undoes the last completed step (its result failed the checks when the next step started
/// from it): the simulation is restored from `c` (taken before that step) and stopped there,
/// and the loop's counts, the peaks, and a frame that step captured (row, probe values,
/// snapshot, frame file) are dropped.
fn undo_last_step(
    sim: &mut Simulation,
    rec: &mut Recorder<'_>,
    out: &mut StepLoop,
    c: &cosserat::sim::Checkpoint,
    ((run, kinetic, peaks, solver), rows): Undo,
) {
    // The loop stops at once: the restored simulation takes no further step.
    if sim.restore(c).is_err() {
        return;
    }
    *out = run;
    rec.peak_kinetic = kinetic;
    rec.probes.peak = peaks;
    rec.solver = solver;
    while rec.rows.len() > rows {
        let k = rec.rows.len() - 1;
        rec.rows.pop();
        rec.probes.frames.truncate(k);
        rec.snapshots.truncate(k);
        for ext in ["ply", "obj"] {
            let _ = std::fs::remove_file(rec.folder.frame_path(k, ext));
        }
    }
}

/// The colliders of the run's scene as drawable bodies ([`SceneBodies`]; none without contact),
/// the plane patches sized to the recorded frames.
fn scene_bodies(rec: &Recorder<'_>) -> SceneBodies {
    rec.contact.as_ref().map_or_else(SceneBodies::default, |c| {
        SceneBodies::new(c.colliders(), &all_points(&rec.snapshots))
    })
}

/// The PNG frames, the GIF and the metric plots of a finished run, when `plan` asks for
/// pictures; returns the number of PNG frames written. The first failure goes to `error`
/// unless it already holds one.
fn render_outputs(
    name: &str,
    plan: &OutputPlan,
    dt: f64,
    faces: &[[u32; 3]],
    rec: &Recorder<'_>,
    error: &mut Option<String>,
) -> usize {
    if !(plan.png || plan.gif) {
        return 0;
    }
    let mut pngs = 0;
    let bodies = scene_bodies(rec);
    match render_all(name, plan, dt, faces, &rec.snapshots, rec.folder, &bodies) {
        Ok(n) => pngs = n,
        Err(e) => {
            error.get_or_insert_with(|| format!("rendering: {e:#}"));
        }
    }
    if let Err(e) = plot_metrics(name, &rec.rows, rec.folder) {
        error.get_or_insert_with(|| format!("plotting metrics: {e:#}"));
    }
    pngs
}

/// `animation.glb` of the recorded frames when `plan.gltf` (colour: the PNGs' field style);
/// the first failure goes to `error` unless it already holds one.
fn write_gltf(
    name: &str,
    plan: &OutputPlan,
    faces: &[[u32; 3]],
    rec: &Recorder<'_>,
    error: &mut Option<String>,
) {
    if !plan.gltf || rec.snapshots.is_empty() {
        return;
    }
    let style = field_style(plan.field, &rec.snapshots, plan.range);
    let frames: Vec<gltf::Frame<'_>> = rec
        .snapshots
        .iter()
        .map(|s| gltf::Frame {
            time: s.time,
            positions: &s.positions,
            field: style.is_some().then_some(s.field.as_slice()),
        })
        .collect();
    let bodies = scene_bodies(rec);
    let times: Vec<f64> = rec.snapshots.iter().map(|s| s.time).collect();
    let framed = bodies.framing(&all_points(&rec.snapshots), &times);
    // The glTF has a ground whatever the pictures' view (a viewer orbits).
    let decor = bodies.decor_at(times[0], ground_of(false, &bodies, &framed));
    let anim = gltf::Animation {
        name,
        faces,
        frames: &frames,
        style: style.as_ref(),
        decor: &decor,
        body_poses: &bodies.poses(&times),
    };
    if let Err(e) = gltf::write_glb(&rec.folder.root.join("animation.glb"), &anim) {
        error.get_or_insert_with(|| format!("{e:#}"));
    }
}

/// The warnings of a run: a radius of curvature below a tenth of the mean edge length h
/// (|κ| h > 10 at a free vertex) is a fold closed into a crease at one vertex, which the mesh
/// cannot represent (too coarse for the bending stiffness).
fn crease_warnings(rec: &Recorder<'_>) -> Vec<String> {
    let mut warnings = Vec::new();
    let (kh, v, t) = rec.worst_crease;
    if kh > 10.0 {
        warnings.push(format!(
            "crease: at t = {t:.3} s vertex {v} has |kappa| = {:.3e} 1/m, a radius of curvature of {:.1e} mean edge lengths (h = {:.3e} m): a fold narrower than the mesh can represent; refine the mesh or raise material.bend",
            kh / rec.edge,
            1.0 / kh,
            rec.edge
        ));
    }
    warnings
}

/// Everything `summary.json` and the report text say about a finished run.
struct Outcome<'r> {
    name: &'r str,
    description: Option<&'r str>,
    origin: &'r str,
    requested_steps: u64,
    faces: usize,
    run: StepLoop,
    /// Energies of the final state (J).
    final_e: Energies,
    /// Largest displacement from rest of the final state (m).
    final_displacement: f64,
    /// Largest vertex speed of the final state (m/s).
    final_speed: f64,
    pngs: usize,
    gif: bool,
    warnings: Vec<String>,
    /// Wall time of the step loop (s).
    wall: f64,
    /// Wall time of the pictures and plots (s).
    render_wall: f64,
    /// The rest test of `time.until_rest`, if set.
    rest: Option<&'r RestWatch>,
}

impl Outcome<'_> {
    /// The `summary.json` object.
    fn summary(&self, sim: &Simulation, rec: &Recorder<'_>) -> serde_json::Value {
        let (run, final_e, wall) = (&self.run, &self.final_e, self.wall);
        let ratio = (rec.peak_kinetic > 0.0).then(|| final_e.kinetic / rec.peak_kinetic);
        let mut summary = serde_json::json!({
            "status": run.error.clone().unwrap_or_else(|| "ok".into()),
            "scene": self.name,
            "description": self.description,
            "source": self.origin,
            "steps": run.done,
            "requested_steps": self.requested_steps,
            "time": sim.state().time,
            "dt": sim.dt(),
            "substeps": sim.substeps(),
            "critical_dt": sim.critical_dt(),
            "vertices": sim.n_vertices(),
            "faces": self.faces,
            "pinned_vertices": sim.pins().iter().map(|g| g.vertices.len()).sum::<usize>(),
            "frames": rec.rows.len(),
            "png_frames": self.pngs,
            "gif": self.gif,
            "peak_displacement": run.peak_displacement,
            "final_displacement": self.final_displacement,
            "peak_kinetic_energy": rec.peak_kinetic,
            "final_kinetic_energy": final_e.kinetic,
            "kinetic_energy_ratio": ratio,
            "final_max_speed": self.final_speed,
            "final_energy": {
                "kinetic": final_e.kinetic,
                "stretch": final_e.internal.stretch,
                "bend": final_e.internal.bend,
                "coupling": final_e.internal.coupling,
                "fold": final_e.internal.fold,
                "internal": final_e.internal.total(),
                "gravity": final_e.gravity,
                "total": final_e.total(),
            },
            "final_curvature": {
                "boundary_max": rec.curvature.boundary_max,
                "boundary_mean": rec.curvature.boundary_mean,
                "interior_max": rec.curvature.interior_max,
                "interior_mean": rec.curvature.interior_mean,
            },
            "warnings": self.warnings,
            "max_degenerate_vertices": run.max_degenerate,
            "fold_barrier": {
                "on": sim.fold_barrier().is_some(),
                "max_vertices": run.max_folded,
            },
            "membrane": {
                "rule": sim.membrane().name(),
                "faces": sim.membrane().face_share(),
            },
            "sanitized_field_values": rec.sanitized,
            "wall_seconds": wall,
            "render_seconds": self.render_wall,
            "steps_per_second": if wall > 0.0 { run.done as f64 / wall } else { 0.0 },
            "probes": rec.probes.summary(sim),
            "relaxed": null,
        });
        if let (Some(obj), serde_json::Value::Object(keys)) = (
            summary.as_object_mut(),
            integrator_summary(sim, rec.solver.as_ref()),
        ) {
            obj.extend(keys);
        }
        if let (Some(c), Some(obj)) = (&rec.contact, summary.as_object_mut()) {
            obj.extend(c.summary(sim));
        }
        if let (Some(rest), Some(obj)) = (&self.rest, summary.as_object_mut()) {
            if let Some(keys) = rest.summary().as_object() {
                obj.extend(keys.clone());
            }
        }
        summary
    }

    /// The few human-readable lines of [`RunReport::text`].
    fn text(&self, sim: &Simulation, rec: &Recorder<'_>) -> String {
        let (run, wall) = (&self.run, self.wall);
        let status = run.error.as_deref().unwrap_or("ok");
        let text = format!(
            "{}: {status}\n  {} of {} steps (t = {:.4} s, dt = {:.3e}, critical dt ≈ {}) in {wall:.2} s ({:.0} steps/s), {} vertices\n  displacement: peak {:.4} m, final {:.4} m; kinetic energy: peak {:.3e} J, final {:.3e} J\n  wrote {} ({} frames)",
            self.name,
            run.done,
            self.requested_steps,
            sim.state().time,
            sim.dt(),
            sim.critical_dt().map_or_else(
                || match sim.integrator() {
                    Integrator::Explicit => "unchecked".into(),
                    i => format!("none ({}: no stability limit)", i.name()),
                },
                |c| format!("{c:.3e}")
            ),
            run.done as f64 / wall.max(1e-9),
            sim.n_vertices(),
            run.peak_displacement,
            self.final_displacement,
            rec.peak_kinetic,
            self.final_e.kinetic,
            rec.folder.root.display(),
            rec.rows.len(),
        );
        let text = text
            + &rec
                .solver
                .as_ref()
                .map(|t| solver_text(sim, t))
                .unwrap_or_default()
            + &self.rest.map(RestWatch::text).unwrap_or_default()
            + &rec.probes.text(sim);
        self.warnings
            .iter()
            .fold(text, |acc, w| acc + "\n  warning: " + w)
    }
}

/// Runs a resolved scene into `folder` (scene.toml already written, its text in `context`):
/// frames, PNGs, GIF, metrics.csv and summary.json, streamed and checkpointed as the module
/// docs say. `resume` holds the run words of a checkpoint ([`resume_run`], the simulation
/// already restored): the recorder and the loop continue from them. Returns `Err` only when
/// the run folder itself cannot be written at the end; a failed step is reported in
/// [`RunReport::error`]. At the end `checkpoint.bin` and `snapshots.bin` are removed.
///
/// # Errors
/// Writing `metrics.csv` or `summary.json` failed, or the resume words do not fit the scene.
pub fn execute(
    resolved: Resolved,
    folder: &RunFolder,
    origin: &str,
    progress: bool,
    context: &RunContext<'_>,
    resume: Option<&[u64]>,
) -> Result<RunReport> {
    let Resolved {
        scene,
        name,
        mut sim,
        faces,
        steps,
        output: plan,
        timed,
        probes,
        until_rest,
        contact,
    } = resolved;
    if plan.frames != FrameFormat::None {
        folder.subdir("frames")?;
    }
    if plan.png {
        folder.subdir("png")?;
    }
    let mut rec = Recorder::new(folder, &faces, &plan, &sim, ProbeTracker::new(probes));
    let logged = plan.checkpoint_interval > 0 && rec.keep_snapshots;
    rec.contact = contact.map(|p| contact::ContactTrack::new(p, &faces, &sim));
    let mut rest = until_rest.map(RestWatch::new);
    let mut run = StepLoop::default();
    let mut wall_before = 0.0;
    if let Some(words) = resume {
        let mut r = WordReader::new(words);
        run = StepLoop::load(&mut r)?;
        load_rest(rest.as_mut(), &mut r)?;
        wall_before = r.real()?;
        rec.load(&mut r, logged)?;
        r.finish()?;
    } else if logged {
        rec.log = Some(SnapshotLog::create(&folder.root.join(SNAPSHOT_FILE))?);
    }
    let live = Live {
        name: &name,
        description: scene.description.as_deref(),
        origin,
        steps,
        faces: faces.len(),
        start: Instant::now(),
        wall_before,
        checkpoint_interval: plan.checkpoint_interval,
        context,
    };
    let pb = progress_bar(progress, steps);
    let mut run = step_loop(
        &mut sim,
        &mut rec,
        &timed,
        (steps, plan.every),
        rest.as_mut(),
        &pb,
        &live,
        run,
    );
    pb.finish_and_clear();
    let wall = live.wall();
    let final_e = sim.energies();
    rec.peak_kinetic = rec.peak_kinetic.max(final_e.kinetic);
    // The results are final before the pictures: a kill while rendering loses none of them.
    live.write_progress(&sim, &rec, &run, rest.as_ref(), &final_e, "rendering")?;
    let final_displacement = sim.max_displacement();
    let final_speed = max_speed(&sim);
    let render_start = Instant::now();
    let pngs = render_outputs(&name, &plan, sim.dt(), &faces, &rec, &mut run.error);
    write_gltf(&name, &plan, &faces, &rec, &mut run.error);
    let render_wall = render_start.elapsed().as_secs_f64();
    live.write_metrics(&rec)?;
    let mut warnings = crease_warnings(&rec);
    if let Some(c) = &rec.contact {
        c.write_csv(folder)?;
        warnings.extend(c.warnings());
    }
    if progress {
        for w in &warnings {
            eprintln!("warning: {w}");
        }
    }
    let outcome = Outcome {
        name: &name,
        description: scene.description.as_deref(),
        origin,
        requested_steps: steps,
        faces: faces.len(),
        run,
        final_e,
        final_displacement,
        final_speed,
        pngs,
        gif: plan.gif && folder.gif_path().is_file(),
        warnings,
        wall,
        render_wall,
        rest: rest.as_ref(),
    };
    let summary = outcome.summary(&sim, &rec);
    folder.write_text(
        "summary.json",
        &(serde_json::to_string_pretty(&summary)? + "\n"),
    )?;
    drop(rec.log.take());
    for f in [CHECKPOINT_FILE, SNAPSHOT_FILE] {
        let p = folder.root.join(f);
        if p.is_file() {
            std::fs::remove_file(&p).with_context(|| format!("removing {}", p.display()))?;
        }
    }
    let text = outcome.text(&sim, &rec);
    Ok(RunReport {
        error: outcome.run.error,
        text,
        rows: rec.rows,
        summary,
    })
}

/// `energy.png` (kinetic, stretching, bending and |coupling| energy against time, log scale) and
/// `displacement.png` (largest displacement from rest against time) from the metrics rows.
fn plot_metrics(name: &str, rows: &[MetricsRow], folder: &RunFolder) -> Result<()> {
    let (kin, st, be, co) = (
        history(rows, |r| r.kinetic),
        history(rows, |r| r.stretch),
        history(rows, |r| r.bend),
        history(rows, |r| r.coupling.abs()),
    );
    let title = format!("{name}: energies");
    save_line_plot(
        &folder.root.join("energy.png"),
        &[
            Series::new("kinetic", &kin, [31, 119, 180]),
            Series::new("stretch", &st, [214, 39, 40]),
            Series::new("bend", &be, [44, 160, 44]),
            Series::new("|coupling|", &co, [148, 103, 189]),
        ],
        &PlotOptions::new(&title, "time (s)", "energy (J)", (640, 400)).with_log_y(true),
    )?;
    let disp = history(rows, |r| r.max_displacement);
    let title = format!("{name}: largest displacement from rest");
    save_line_plot(
        &folder.root.join("displacement.png"),
        &[Series::new("max |r - R|", &disp, [31, 119, 180])],
        &PlotOptions::new(&title, "time (s)", "displacement (m)", (640, 400)),
    )
}
