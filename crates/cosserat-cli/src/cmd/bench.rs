//! `cosserat bench`: time per simulation step on the paper's grid and an irregular mesh, with a
//! per-stage breakdown, single-thread and all-thread figures, memory per vertex, and the paper's
//! Table 1 beside our times.
//!
//! The scene is the paper's performance scene (§6.4.1): a unit square with its boundary fixed,
//! the paper's material set A (ζ, ξ, φ) = (1e-1, 1e-4, 1e-6), density 1, gravity and a pull on
//! the central region. Each case builds the simulation once, then for each thread count runs
//! `--warmup` steps and `--steps` timed steps inside a rayon pool of that size; the reported time
//! is the median over the timed steps (each step timed on its own), with the fastest step beside it.

use std::time::{Duration, Instant};

use anyhow::Context;
use cosserat::diagnostics::{with_threads, StageTimings};
use cosserat::forces::ForceScheme;
use cosserat::geometry::{
    EstimatorKind, EstimatorOptions, HessianRule, JetOrder, JetStencil, MaterialChart,
};
use cosserat::material::{CosseratMaterial, FrameTensor, Orthotropy, POISSON};
use cosserat::mesh::build::{irregular_square, paper_grid, GeneratedMesh};
use cosserat::mesh::Mesh;
use cosserat::sim::{Load, PinGroup, PinMotion, SimOptions, Simulation, TimeStep};
use cosserat::{Real, Vec2, Vec3, VertexId};
use serde::Serialize;

/// The paper's Table 1: single-threaded step time (ms) on an Intel i5-2500K, by segments.
pub const PAPER_TABLE_1: [(usize, f64); 3] = [(20, 7.52), (40, 24.97), (80, 70.87)];

mod contact;
mod implicit;
mod statics;

pub use implicit::ImplicitCase;

/// Arguments of `cosserat bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// What to time: `explicit` (the paper's performance scene, per-stage breakdown),
    /// `implicit` (the implicit integrator on a hanging curtain beside the explicit one at its
    /// stable dt, per simulated second), `contact` (contact on vs off) or `static` (the static
    /// solve of `ss-plate`).
    #[arg(long, default_value = "explicit")]
    pub integrator: BenchIntegrator,
    /// Grid sizes (segments per side) [default: 20,40,80,160,320; implicit: 80,160; contact:
    /// 30,60; static: 32,64,128].
    #[arg(long, value_delimiter = ',')]
    pub sizes: Option<Vec<usize>>,
    /// Implicit bench: fabrics (names of `cosserat materials`' presets).
    #[arg(long, value_delimiter = ',', default_value = "cotton,denim")]
    pub fabrics: Vec<String>,
    /// Implicit bench: steps per simulated second of the implicit integrator (dt = 1/rate s).
    #[arg(long, value_delimiter = ',', default_value = "60,240")]
    pub rates: Vec<f64>,
    /// Implicit bench: the CI-sized run (8 segments, cotton, dt = 1/60 s, 2 timed steps
    /// unless --steps).
    #[arg(long)]
    pub quick: bool,
    /// Implicit bench: time every step of one simulated second from rest (1/dt steps, the
    /// first one's sparse analysis included) instead of extrapolating from the median of
    /// `--steps`; the wall time is then measured, and `--steps` is ignored for the implicit
    /// rows (the explicit rows stay extrapolated: their steps cost the same).
    #[arg(long)]
    pub whole_second: bool,
    /// Segments per side of the irregular mesh (0: skip it).
    #[arg(long, default_value_t = 80)]
    pub irregular: usize,
    /// Thread count of the all-thread figure (default: all available cores). Every case is
    /// also run on one thread.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Timed steps per case and thread count (the median is reported) [default: 20; implicit:
    /// 4, the explicit rows beside them at least 20; static: timed solves, 5].
    #[arg(long)]
    pub steps: Option<usize>,
    /// Untimed warm-up steps before the timed ones.
    #[arg(long, default_value_t = 3)]
    pub warmup: usize,
    /// Estimators and forces: `variational` (jet estimator, variational forces; the default
    /// simulation options) or `paper` (the paper's estimators and its divergence scheme).
    #[arg(long, default_value = "variational")]
    pub scheme: SchemeArg,
    /// Jet stencil rule (variational scheme only).
    #[arg(long, default_value = "two-ring")]
    pub stencil: StencilArg,
    /// Operator (variational scheme only): `dual-cell` (the default simulation options),
    /// `quadratic` (point jets) or `cubic` (three-ring cubic point jets; `--stencil` is then
    /// ignored).
    #[arg(long, default_value = "dual-cell")]
    pub jet: JetArg,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Time the general constitutive law instead of the paper's: the same material set A as
    /// orthotropic frame tensors with its isotropic values (warp along x), so the same
    /// stiffness and dt, through the general tensors (variational scheme only).
    #[arg(long)]
    pub general_law: bool,
}

/// The integrator `cosserat bench` times.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchIntegrator {
    /// The explicit step on the paper's performance scene (stages, memory, Table 1).
    Explicit,
    /// The implicit integrator on a hanging curtain, beside the explicit one.
    Implicit,
    /// Contact on vs off: a sheet dropped on a sphere and the ground (implicit, 1/60 s).
    Contact,
    /// The static solve of the `ss-plate` scene, `direct` against `lagged-direct`.
    Static,
}

/// Estimator set and force scheme on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SchemeArg {
    /// Jet estimator and the variational forces (the default simulation options).
    Variational,
    /// The paper's estimators (§5.1–5.2) and its covariant divergence (§5.3–5.4).
    Paper,
}

/// The jet stencil rule on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum StencilArg {
    /// Two-ring everywhere (the default simulation options).
    TwoRing,
    /// One-ring where it has ≥ 6 neighbours, else two-ring.
    Adaptive,
}

/// The jet set's operator on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum JetArg {
    /// The dual-cell operator (the default simulation options).
    DualCell,
    /// Quadratic point jets.
    Quadratic,
    /// Cubic point jets over three rings.
    Cubic,
}

impl JetArg {
    /// The library's point-jet degree (quadratic for the dual-cell operator, which ignores it).
    #[must_use]
    pub fn order(self) -> JetOrder {
        match self {
            Self::DualCell | Self::Quadratic => JetOrder::Quadratic,
            Self::Cubic => JetOrder::Cubic,
        }
    }

    /// The library's operator rule.
    #[must_use]
    pub fn hessian(self) -> HessianRule {
        match self {
            Self::DualCell => HessianRule::DualCell,
            Self::Quadratic | Self::Cubic => HessianRule::Jet,
        }
    }

    /// Name in the table and JSON: `"dual-cell"`, `"quadratic"` or `"cubic"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::DualCell => "dual-cell",
            Self::Quadratic => "quadratic",
            Self::Cubic => "cubic",
        }
    }
}

/// Per-stage cost, ns per vertex per step (medians over the timed steps).
#[derive(Serialize, Debug, Clone, Copy, Default)]
pub struct StagesJson {
    /// Whole geometry update (frames, metric, Christoffel, curvature); variational scheme: the
    /// four-vertex kernel (jet geometry, stresses, H), its share of the fused pass.
    pub geometry: f64,
    /// Paper set only: normals, tangents and metric.
    pub frames: f64,
    /// Paper set only: Christoffel symbols and curvature.
    pub christoffel: f64,
    /// Strains, stresses, energy densities (variational scheme: the energy sums; the rest is in
    /// the kernel).
    pub stress: f64,
    /// P1 membrane faces (variational scheme).
    pub membrane: f64,
    /// Nodal forces: the scatter of the jet terms (its share of the fused pass) and the final
    /// assembly, or the paper's divergence.
    pub divergence: f64,
    /// Energies, checks, loads, symplectic Euler update.
    pub integration: f64,
}

/// One case of the `--json` output.
#[derive(Serialize, Debug, Clone)]
pub struct CaseJson {
    /// Segments per side.
    pub segments: usize,
    /// `"grid"` or `"irregular"`.
    pub mesh: &'static str,
    /// `"variational"` or `"paper"`.
    pub scheme: &'static str,
    /// Jet degree, `"quadratic"` or `"cubic"` (variational scheme).
    pub jet: &'static str,
    /// Mean stencil entries per vertex of the jet operator (variational scheme; 0 otherwise).
    pub stencil_per_vertex: f64,
    /// Vertices.
    pub vertices: usize,
    /// Rayon threads.
    pub threads: usize,
    /// Median wall time of one step (ms).
    pub ms_per_step: f64,
    /// Fastest timed step (ms): less sensitive to other load on the machine than the median.
    pub min_ms_per_step: f64,
    /// ms_per_step / vertices, in ns.
    pub ns_per_vertex_step: f64,
    /// min_ms_per_step / vertices, in ns.
    pub min_ns_per_vertex_step: f64,
    /// Per-stage medians, ns per vertex per step.
    pub stages: StagesJson,
    /// Heap bytes of the simulation's buffers per vertex.
    pub bytes_per_vertex: f64,
    /// Process peak resident set (VmHWM) after this case, bytes (`null` where unavailable).
    pub peak_rss_bytes: Option<u64>,
    /// The paper's Table 1 time for this grid size (ms; single thread, i5-2500K), if any.
    pub paper_ms_per_step: Option<f64>,
}

/// The whole `--json` output.
#[derive(Serialize, Debug)]
pub struct BenchJson {
    /// All cases, in run order.
    pub cases: Vec<CaseJson>,
}

/// The process's peak resident set size from `/proc/self/status` (VmHWM), in bytes.
#[must_use]
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// Builds the benchmark scene on a generated mesh.
///
/// # Errors
/// Mesh or simulation setup errors.
pub fn build_scene(
    g: GeneratedMesh,
    scheme: SchemeArg,
    stencil: StencilArg,
    jet: JetArg,
    dt: Real,
    general_law: bool,
) -> anyhow::Result<Simulation> {
    let chart = MaterialChart::Global(g.material.clone().context("flat mesh has a chart")?);
    let mesh = Mesh::try_new(g.positions, &g.faces)?;
    let topo = &mesh.topology;
    let n = topo.n_vertices();
    let boundary: Vec<VertexId> = (0..n as u32)
        .map(VertexId)
        .filter(|v| topo.is_boundary(*v))
        .collect();
    let centre: Vec<VertexId> = (0..n)
        .filter(|&i| {
            let p = mesh.positions[i];
            (p.x - 0.5).abs() <= 0.1 && (p.y - 0.5).abs() <= 0.1
        })
        .map(|i| VertexId(i as u32))
        .collect();
    let mut loads = vec![Load::Gravity {
        acceleration: Vec3::new(0.0, 0.0, -9.81e-3),
    }];
    if !centre.is_empty() {
        loads.push(Load::Region {
            name: "centre pull".into(),
            vertices: centre,
            force: Vec3::new(0.0, 0.0, 1e-3),
            start: 0.0,
            end: Real::INFINITY,
        });
    }
    let pins = vec![PinGroup {
        name: "boundary".into(),
        vertices: boundary,
        motion: PinMotion::Fixed,
        clamp: false,
        ..PinGroup::default()
    }];
    let (kind, scheme) = match scheme {
        SchemeArg::Variational => (EstimatorKind::Jet, ForceScheme::Variational),
        SchemeArg::Paper => (EstimatorKind::Paper, ForceScheme::PaperDivergence),
    };
    let options = SimOptions {
        chart,
        estimator: EstimatorOptions {
            kind,
            stencil: match stencil {
                StencilArg::TwoRing => JetStencil::TwoRing,
                StencilArg::Adaptive => JetStencil::Adaptive,
            },
            order: jet.order(),
            reference_shift: 0,
            hessian: jet.hessian(),
        },
        scheme,
        dt: TimeStep::Fixed(dt),
        substep: false,
        skip_stability_check: true,
        integrator: Default::default(),
        contact: Default::default(),
    };
    let a = CosseratMaterial::paper_set_a();
    let material = if general_law {
        let iso = |s: Real| FrameTensor::isotropic(s, POISSON);
        CosseratMaterial::orthotropic(Orthotropy {
            warp: Vec3::x(),
            stretch: iso(a.stretch),
            bend: iso(a.bend),
            coupling: iso(a.coupling),
        })?
    } else {
        a
    };
    Ok(Simulation::try_new(mesh, material, pins, loads, &options)?)
}

fn generate(mesh: &'static str, n: usize) -> GeneratedMesh {
    let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    if mesh == "grid" {
        paper_grid(n, lo, hi)
    } else {
        irregular_square(n, lo, hi, 7)
    }
}

/// A step size safely below the explicit limit at `n` segments: the paper's 2e-4, or half the
/// critical step estimated at 20 segments scaled by (20/n)² (bending, the stiffest term at fine
/// resolution, scales with h²), whichever is smaller.
fn pick_dt(args: &BenchArgs, mesh: &'static str, n: usize) -> anyhow::Result<Real> {
    let mut probe = build_scene(
        generate(mesh, 20),
        args.scheme,
        args.stencil,
        args.jet,
        1e-6,
        args.general_law,
    )?;
    let crit = probe.estimate_critical_dt(40);
    let scale = (20.0 / n as Real).min(1.0).powi(2);
    Ok((0.5 * crit * scale).min(2e-4))
}

fn run_case(
    args: &BenchArgs,
    mesh: &'static str,
    n: usize,
    threads: &[usize],
) -> anyhow::Result<Vec<CaseJson>> {
    let steps = args.steps.unwrap_or(20);
    let dt = pick_dt(args, mesh, n)?;
    let mut sim = build_scene(
        generate(mesh, n),
        args.scheme,
        args.stencil,
        args.jet,
        dt,
        args.general_law,
    )
    .with_context(|| format!("{mesh} {n}"))?;
    let nv = sim.n_vertices();
    let stencil_per_vertex = sim
        .reference()
        .estimator
        .jet
        .as_ref()
        .map_or(0.0, |j| j.n_entries() as f64 / nv as f64);
    // The stage breakdown needs the step's timings (the library's timing hook, off by default).
    sim.set_timing(true);
    let mut out = Vec::new();
    for &t in threads {
        let samples: Vec<(Duration, StageTimings)> = with_threads(t, || {
            for _ in 0..args.warmup {
                sim.step()?;
            }
            let mut samples = Vec::with_capacity(steps);
            for _ in 0..steps {
                let start = Instant::now();
                let report = sim.step()?;
                samples.push((start.elapsed(), report.timings));
            }
            Ok::<_, cosserat::SimError>(samples)
        })??;
        // The variational sweep fuses the jet kernel with the scatter of its forces: as many
        // steps again with the two timed apart give the proportions to divide that time by.
        let split: Vec<StageTimings> = if args.scheme == SchemeArg::Variational {
            sim.internal_mut().set_split_timing(true);
            let split = with_threads(t, || {
                (0..steps)
                    .map(|_| sim.step().map(|r| r.timings))
                    .collect::<Result<Vec<_>, _>>()
            });
            sim.internal_mut().set_split_timing(false);
            split??
        } else {
            Vec::new()
        };
        let per_vertex = |f: &dyn Fn(&(Duration, StageTimings)) -> Duration| {
            median(samples.iter().map(|s| f(s).as_secs_f64()).collect()) * 1e9 / nv as f64
        };
        let ms = median(samples.iter().map(|s| s.0.as_secs_f64()).collect()) * 1e3;
        let (mut geometry, mut divergence) = (
            per_vertex(&|s| s.1.geometry),
            per_vertex(&|s| s.1.divergence),
        );
        if !split.is_empty() {
            // Fused: geometry = kernel + scatter, divergence = assembly. Split: geometry =
            // kernel, divergence = scatter + assembly.
            let med = |f: &dyn Fn(&StageTimings) -> Duration| {
                median(split.iter().map(|s| f(s).as_secs_f64()).collect()) * 1e9 / nv as f64
            };
            let (kernel, scatter) = (med(&|s| s.geometry), med(&|s| s.divergence) - divergence);
            if kernel > 0.0 && scatter > 0.0 {
                let fused = geometry;
                geometry = fused * kernel / (kernel + scatter);
                divergence += fused - geometry;
            }
        }
        let min_ms = samples
            .iter()
            .map(|s| s.0.as_secs_f64())
            .fold(f64::INFINITY, f64::min)
            * 1e3;
        out.push(CaseJson {
            segments: n,
            mesh,
            scheme: match args.scheme {
                SchemeArg::Variational => "variational",
                SchemeArg::Paper => "paper",
            },
            jet: args.jet.name(),
            stencil_per_vertex,
            vertices: nv,
            threads: t,
            ms_per_step: ms,
            min_ms_per_step: min_ms,
            ns_per_vertex_step: ms * 1e6 / nv as f64,
            min_ns_per_vertex_step: min_ms * 1e6 / nv as f64,
            stages: StagesJson {
                geometry,
                frames: per_vertex(&|s| s.1.frames),
                christoffel: per_vertex(&|s| s.1.christoffel),
                stress: per_vertex(&|s| s.1.stress),
                membrane: per_vertex(&|s| s.1.membrane),
                divergence,
                integration: per_vertex(&|s| s.1.integration),
            },
            bytes_per_vertex: sim.heap_bytes() as f64 / nv as f64,
            peak_rss_bytes: peak_rss_bytes(),
            paper_ms_per_step: (mesh == "grid")
                .then(|| PAPER_TABLE_1.iter().find(|(s, _)| *s == n).map(|p| p.1))
                .flatten(),
        });
    }
    Ok(out)
}

/// Runs every case: the grid sizes in order, then the irregular mesh; each on one thread and
/// on the all-thread count.
///
/// # Errors
/// Invalid options, setup errors, or a simulation failure during the timed steps.
pub fn run_all(args: &BenchArgs) -> anyhow::Result<Vec<CaseJson>> {
    anyhow::ensure!(args.steps.unwrap_or(20) >= 1, "--steps must be at least 1");
    let sizes = sizes(args, &[20, 40, 80, 160, 320])?;
    let threads = thread_counts(args)?;
    let mut cases = Vec::new();
    for &n in &sizes {
        cases.extend(run_case(args, "grid", n, &threads)?);
    }
    if args.irregular > 0 {
        anyhow::ensure!(args.irregular >= 2, "--irregular must be 0 or at least 2");
        cases.extend(run_case(args, "irregular", args.irregular, &threads)?);
    }
    Ok(cases)
}

/// `--sizes`, or `default`; each at least 2 segments.
fn sizes(args: &BenchArgs, default: &[usize]) -> anyhow::Result<Vec<usize>> {
    let sizes = args.sizes.clone().unwrap_or_else(|| default.to_vec());
    anyhow::ensure!(
        sizes.iter().all(|&n| n >= 2),
        "--sizes must be at least 2 segments"
    );
    Ok(sizes)
}

/// One thread, and the all-thread count (`--threads`, default every available core) when it
/// is more.
fn thread_counts(args: &BenchArgs) -> anyhow::Result<Vec<usize>> {
    let all = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    anyhow::ensure!(all >= 1, "--threads must be at least 1");
    Ok(if all == 1 { vec![1] } else { vec![1, all] })
}

/// The implicit bench (`--integrator implicit`): see the `implicit` module.
///
/// # Errors
/// Invalid options, setup errors, or a failed step.
pub fn run_implicit_all(args: &BenchArgs) -> anyhow::Result<Vec<ImplicitCase>> {
    let default: &[usize] = if args.quick { &[8] } else { &[80, 160] };
    let sizes = sizes(args, default)?;
    let threads = thread_counts(args)?;
    implicit::run_implicit(args, &sizes, &threads)
}

/// Prints the table.
pub fn print_table(cases: &[CaseJson]) {
    println!("cosserat bench: median (and fastest) time per step; stage columns: medians in ns per vertex per step.");
    println!("geom = frames + metric + Christoffel + curvature; stress = strains, resultants, densities; div = nodal");
    println!("forces; memb = P1 membrane faces; integ = loads, checks, update. Variational scheme: jet geometry,");
    println!("stresses and H run in one four-vertex kernel (geom; stress = energy sums only) fused with the scatter of");
    println!("its forces (div); the fused time is divided in the proportions of as many steps run with the two apart.");
    println!("paper = Table 1 of the paper (1 thread, i5-2500K).\n");
    println!(
        "{:<9} {:>4} {:>7} {:>3} | {:>9} {:>8} {:>8} | {:>7} {:>7} {:>7} {:>7} {:>7} | {:>8} {:>8} | {:>8} {:>7}",
        "mesh", "n", "verts", "thr", "ms/step", "ns/v", "min ns/v", "geom", "stress", "memb", "div", "integ",
        "B/vert", "peakRSS", "paper ms", "x"
    );
    for c in cases {
        let s = &c.stages;
        let paper = c
            .paper_ms_per_step
            .map_or_else(|| "-".to_string(), |p| format!("{p:.2}"));
        let speedup = c
            .paper_ms_per_step
            .map_or_else(|| "-".to_string(), |p| format!("{:.0}", p / c.ms_per_step));
        let rss = c
            .peak_rss_bytes
            .map_or_else(|| "-".to_string(), |b| format!("{:.0}M", b as f64 / 1e6));
        println!(
            "{:<9} {:>4} {:>7} {:>3} | {:>9.3} {:>8.1} {:>8.1} | {:>7.1} {:>7.1} {:>7.1} {:>7.1} {:>7.1} | {:>8.0} {:>8} | {:>8} {:>7}",
            c.mesh, c.segments, c.vertices, c.threads, c.ms_per_step, c.ns_per_vertex_step, c.min_ns_per_vertex_step,
            s.geometry, s.stress, s.membrane, s.divergence, s.integration,
            c.bytes_per_vertex, rss, paper, speedup
        );
    }
}

/// `cosserat bench`.
///
/// # Errors
/// See [`run_all`].
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    match args.integrator {
        BenchIntegrator::Contact => {
            let default: &[usize] = if args.quick { &[10] } else { &[30, 60] };
            let (sizes, threads) = (sizes(args, default)?, thread_counts(args)?);
            let cases = contact::run_contact(args, &sizes, &threads)?;
            report(args.json, "contact", &cases, contact::print_contact)
        }
        BenchIntegrator::Static => {
            let default: &[usize] = if args.quick { &[16] } else { &[32, 64, 128] };
            let cases = statics::run_static(args, &sizes(args, default)?)?;
            report(args.json, "static", &cases, statics::print_static)
        }
        BenchIntegrator::Implicit => {
            let cases = run_implicit_all(args)?;
            report(args.json, "implicit", &cases, implicit::print_implicit)
        }
        BenchIntegrator::Explicit => {
            let cases = run_all(args)?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&BenchJson { cases })?);
            } else {
                print_table(&cases);
            }
            Ok(())
        }
    }
}

/// Prints `cases` as `{ "key": [...] }` JSON (`--json`) or as `print`'s table.
fn report<T: serde::Serialize>(
    json: bool,
    key: &str,
    cases: &[T],
    print: fn(&[T]),
) -> anyhow::Result<()> {
    if json {
        let doc = serde_json::json!({ key: cases });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print(cases);
    }
    Ok(())
}
