//! `cosserat bench --integrator implicit`: wall seconds per simulated second of the implicit
//! integrator (backward Euler, Newton with the implicit defaults: tolerance 1e-4, the
//! `membrane-cholesky` linear solver) on a hanging curtain,
//! beside the explicit integrator at its own stable dt on the same scene.
//!
//! The scene: a 1 m square sheet in the vertical (x, z) plane, its top edge pinned, under
//! gravity and a 3 m/s draught across it (drag 0.5 kg/(m² s)), from rest; the paper's grid with `n` segments per side ((n + 1)² vertices). For each
//! size, fabric ([`bench_fabric`]) and thread count, the explicit integrator runs at 0.9 × its
//! estimated critical step rounded down to a round number (the largest step the library
//! accepts), and the implicit one at each `--rates` dt = 1/rate s. Each case runs untimed
//! warm-up steps (one for the implicit integrator: it makes the sparse analysis), then
//! `--steps` timed steps; wall seconds per simulated second are **extrapolated** from the
//! median step time: median × (1 / dt). With `--whole-second` the implicit rows instead time
//! every step of one simulated second from rest, and report their sum as well. The figure of merit is the ratio explicit / implicit.

use std::time::Instant;

use anyhow::Context;
use cosserat::diagnostics::with_threads;
use cosserat::geometry::MaterialChart;
use cosserat::material::presets;
use cosserat::material::CosseratMaterial;
use cosserat::mesh::build::paper_grid;
use cosserat::mesh::Mesh;
use cosserat::sim::{
    ImplicitOptions, Integrator, Load, PinGroup, PinMotion, SimOptions, Simulation, TimeStep,
};
use cosserat::{Point3, Real, Vec2, Vec3, VertexId};
use serde::Serialize;

use super::{median, BenchArgs};

/// The fabric of `--fabrics NAME`: the preset `NAME` of `cosserat materials`
/// ([`presets::find`]), warp along the sheet's x axis, with damping ϱ = 0.01 kg/(m²·s) (the
/// presets carry none).
///
/// # Errors
/// An unknown name (the known ones in the message).
pub fn bench_fabric(name: &str) -> anyhow::Result<CosseratMaterial> {
    let Some(preset) = presets::find(name) else {
        let names: Vec<&str> = presets::FABRICS.iter().map(|f| f.name).collect();
        anyhow::bail!(
            "unknown fabric `{name}`; the presets are {}",
            names.join(", ")
        );
    };
    Ok(preset.material(Vec3::x())?.with_damping(0.01)?)
}

/// One row of the implicit bench.
#[derive(Serialize, Debug, Clone)]
pub struct ImplicitCase {
    /// The fabric's name.
    pub fabric: String,
    /// Segments per side.
    pub segments: usize,
    /// Vertices.
    pub vertices: usize,
    /// Rayon threads.
    pub threads: usize,
    /// `"explicit"` or `"implicit"`.
    pub integrator: &'static str,
    /// Step (s): the explicit one at 0.9 × its critical estimate (round number), the implicit
    /// one 1/rate.
    pub dt: f64,
    /// The explicit integrator's critical dt estimate (s; explicit rows).
    pub critical_dt: Option<f64>,
    /// Timed steps.
    pub steps: usize,
    /// Median wall time of one step (ms).
    pub ms_per_step: f64,
    /// Wall seconds per simulated second, extrapolated: median step time / dt.
    pub wall_per_simulated_second: f64,
    /// With `--whole-second` (implicit rows): the wall seconds of all the steps of one
    /// simulated second from rest, measured (the sum of their times).
    pub measured_wall_per_simulated_second: Option<f64>,
    /// Mean Newton iterations per timed step (0 for explicit).
    pub newton_per_step: f64,
    /// Mean linear iterations per timed step (0 for explicit).
    pub linear_per_step: f64,
    /// Mean force evaluations per timed step (1 for explicit).
    pub evaluations_per_step: f64,
    /// The largest final Newton residual of the timed steps (0 for explicit).
    pub max_residual: f64,
    /// Explicit rows: `null`. Implicit rows: the explicit row's wall per simulated second
    /// divided by this row's (same fabric, size and threads): > 1 when implicit is faster.
    pub speedup_vs_explicit: Option<f64>,
}

/// The hanging curtain with `n` segments per side, `material`, `integrator` and `dt`.
///
/// # Errors
/// Mesh or simulation setup errors.
pub fn curtain(
    n: usize,
    material: CosseratMaterial,
    integrator: Integrator,
    dt: TimeStep,
) -> anyhow::Result<Simulation> {
    let g = paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let uv = g.material.context("a flat grid has a chart")?;
    let positions: Vec<Point3> = uv.iter().map(|c| Point3::new(c.x, 0.0, c.y)).collect();
    let top: Vec<VertexId> = (0..uv.len())
        .filter(|&i| uv[i].y >= 1.0 - 1e-9)
        .map(|i| VertexId(i as u32))
        .collect();
    let mesh = Mesh::try_new(positions, &g.faces)?;
    let options = SimOptions {
        chart: MaterialChart::Global(uv),
        dt,
        integrator,
        ..SimOptions::default()
    };
    Ok(Simulation::try_new(
        mesh,
        material,
        vec![PinGroup {
            name: "top edge".into(),
            vertices: top,
            motion: PinMotion::Fixed,
            clamp: false,
            ..PinGroup::default()
        }],
        vec![
            Load::Gravity {
                acceleration: Vec3::new(0.0, 0.0, -9.81),
            },
            // A 3 m/s draught across the sheet: it billows and sways (a curtain hanging still
            // in its own plane barely moves, and its steps would measure nothing).
            Load::Wind {
                velocity: Vec3::new(0.0, 3.0, 0.0),
                drag: 0.5,
            },
        ],
        &options,
    )?)
}

/// Per timed step: (wall seconds, Newton iterations, linear iterations, evaluations,
/// residual).
type Sample = (f64, u32, u32, u32, f64);

fn time_steps(
    sim: &mut Simulation,
    threads: usize,
    warmup: usize,
    steps: usize,
) -> anyhow::Result<Vec<Sample>> {
    Ok(with_threads(threads, || {
        for _ in 0..warmup {
            sim.step()?;
        }
        let mut out = Vec::with_capacity(steps);
        for _ in 0..steps {
            let start = Instant::now();
            let r = sim.step()?;
            let s = r.solve;
            out.push((
                start.elapsed().as_secs_f64(),
                s.newton_iterations,
                s.linear_iterations,
                s.evaluations.max(1),
                s.residual,
            ));
        }
        Ok::<_, cosserat::SimError>(out)
    })??)
}

fn case(
    fabric: &str,
    n: usize,
    sim: &Simulation,
    threads: usize,
    samples: &[Sample],
    integrator: &'static str,
    speedup: Option<f64>,
) -> ImplicitCase {
    let k = samples.len().max(1) as f64;
    let mean = |f: &dyn Fn(&Sample) -> f64| samples.iter().map(f).sum::<f64>() / k;
    let ms = median(samples.iter().map(|s| s.0).collect()) * 1e3;
    ImplicitCase {
        fabric: fabric.to_string(),
        segments: n,
        vertices: sim.n_vertices(),
        threads,
        integrator,
        dt: sim.dt(),
        critical_dt: sim.critical_dt(),
        steps: samples.len(),
        ms_per_step: ms,
        wall_per_simulated_second: ms * 1e-3 / sim.dt(),
        measured_wall_per_simulated_second: None,
        newton_per_step: mean(&|s| f64::from(s.1)),
        linear_per_step: mean(&|s| f64::from(s.2)),
        evaluations_per_step: mean(&|s| f64::from(s.3)),
        max_residual: samples.iter().map(|s| s.4).fold(0.0, f64::max),
        speedup_vs_explicit: speedup,
    }
}

/// The implicit bench's cases, in run order: per size, fabric and thread count the explicit
/// row, then one implicit row per rate.
///
/// # Errors
/// Invalid options, setup errors, or a failed step (a Newton failure names its step).
pub fn run_implicit(
    args: &BenchArgs,
    sizes: &[usize],
    threads: &[usize],
) -> anyhow::Result<Vec<ImplicitCase>> {
    let (fabrics, rates, steps) = if args.quick {
        (
            vec!["cotton".to_string()],
            vec![60.0],
            args.steps.unwrap_or(2),
        )
    } else {
        (
            args.fabrics.clone(),
            args.rates.clone(),
            args.steps.unwrap_or(4),
        )
    };
    anyhow::ensure!(steps >= 1, "--steps must be at least 1");
    anyhow::ensure!(
        rates.iter().all(|r| r.is_finite() && *r > 0.0),
        "--rates must be positive (steps per simulated second)"
    );
    let mut out = Vec::new();
    for &n in sizes {
        for fabric in &fabrics {
            let material = bench_fabric(fabric)?;
            for &t in threads {
                eprintln!("bench: {fabric} {n}x{n}, {t} thread(s): explicit …");
                let mut explicit = curtain(
                    n,
                    material,
                    Integrator::Explicit,
                    TimeStep::Stable { fraction: 0.9 },
                )
                .with_context(|| format!("explicit curtain {fabric} {n}"))?;
                // At least 20 explicit steps: they are cheap, and the median needs a few.
                let samples = time_steps(&mut explicit, t, args.warmup, steps.max(20))?;
                let e = case(fabric, n, &explicit, t, &samples, "explicit", None);
                let explicit_wall = e.wall_per_simulated_second;
                out.push(e);
                for &rate in &rates {
                    eprintln!("bench: {fabric} {n}x{n}, {t} thread(s): implicit dt = 1/{rate} s …");
                    let mut sim = curtain(
                        n,
                        material,
                        Integrator::Implicit(ImplicitOptions::default()),
                        TimeStep::Fixed(1.0 / rate as Real),
                    )
                    .with_context(|| format!("implicit curtain {fabric} {n}"))?;
                    // One simulated second from rest, every step timed; or a warm-up step
                    // (the sparse analysis) and `steps` timed ones.
                    let (warmup, timed) = if args.whole_second {
                        (0, (1.0 / sim.dt()).round().max(1.0) as usize)
                    } else {
                        (1, steps)
                    };
                    let samples = time_steps(&mut sim, t, warmup, timed)
                        .with_context(|| format!("implicit {fabric} {n}x{n} dt = 1/{rate}"))?;
                    let mut c = case(fabric, n, &sim, t, &samples, "implicit", None);
                    if args.whole_second {
                        c.measured_wall_per_simulated_second =
                            Some(samples.iter().map(|s| s.0).sum());
                    }
                    c.speedup_vs_explicit = Some(explicit_wall / c.wall_per_simulated_second);
                    out.push(c);
                }
            }
        }
    }
    Ok(out)
}

/// Prints the implicit bench's table.
pub fn print_implicit(cases: &[ImplicitCase]) {
    println!("cosserat bench --integrator implicit: hanging curtain (1 m square, vertical, top edge pinned, gravity, 3 m/s draught),");
    println!("from rest. explicit: symplectic Euler at 0.9 x its critical dt estimate (rounded down); implicit: backward");
    println!("Euler, Newton with the implicit defaults (membrane-cholesky). ms/step = median of the timed steps; wall s per simulated s is");
    println!("EXTRAPOLATED from it (median / dt); measured s/s (--whole-second) is the sum over every step of one simulated");
    println!("second from rest. x = explicit / implicit wall per simulated second, extrapolated (> 1: implicit faster).");
    println!("Fabrics: the presets of `cosserat materials`.\n");
    println!(
        "{:<7} {:>4} {:>6} {:>3} {:<8} {:>10} {:>5} {:>10} {:>10} {:>10} {:>7} {:>7} {:>6} {:>9} {:>7}",
        "fabric",
        "n",
        "verts",
        "thr",
        "integr",
        "dt (s)",
        "steps",
        "ms/step",
        "wall s/s",
        "measured",
        "Newton",
        "linear",
        "evals",
        "residual",
        "x"
    );
    for c in cases {
        let x = c
            .speedup_vs_explicit
            .map_or_else(|| "-".to_string(), |x| format!("{x:.2}"));
        let measured = c
            .measured_wall_per_simulated_second
            .map_or_else(|| "-".to_string(), |x| format!("{x:.3}"));
        println!(
            "{:<7} {:>4} {:>6} {:>3} {:<8} {:>10.3e} {:>5} {:>10.3} {:>10.3} {:>10} {:>7.2} {:>7.2} {:>6.1} {:>9.2e} {:>7}",
            c.fabric,
            c.segments,
            c.vertices,
            c.threads,
            c.integrator,
            c.dt,
            c.steps,
            c.ms_per_step,
            c.wall_per_simulated_second,
            measured,
            c.newton_per_step,
            c.linear_per_step,
            c.evaluations_per_step,
            c.max_residual,
            x
        );
    }
}
