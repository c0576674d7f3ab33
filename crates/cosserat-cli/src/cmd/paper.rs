//! `cosserat paper --out DIR`: the paper's results section (§6) regenerated in one command — each
//! of Figs 3–8 and Table 1 as images and tables, with the paper's numbers beside ours where it
//! gives numbers, in `DIR/report.md`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use cosserat::analytic::surface_by_name;
use cosserat::geometry::{EstimatorKind, EstimatorOptions, HessianRule};
use cosserat::validation::{covariant_case, run_case, MeshKind};

use clap::Parser as _;

use super::bench;
use super::run::{run_scene, RunReport};
use crate::output::plot::{save_line_plot, PlotOptions, Series};
use crate::output::render::{
    render_mesh, save_png, side_by_side, ColorMap, FieldStyle, RenderOptions,
};
use crate::output::run_folder::{history, MetricsRow, RunFolder};
use crate::scenes::Overrides;

/// Arguments of `cosserat paper`.
#[derive(clap::Args, Debug)]
pub struct PaperArgs {
    /// Output directory for report.md and its images.
    #[arg(long, default_value = "paper")]
    pub out: PathBuf,
    /// Overwrite an existing report directory.
    #[arg(long)]
    pub force: bool,
    /// Skip the dynamic runs (Figs 6–8) and the timings (Table 1), for a quick estimator-only
    /// report.
    #[arg(long)]
    pub quick: bool,
}

/// Starts a report section: the `## heading` line and the `intro` paragraph, each followed by
/// a blank line.
fn section(md: &mut String, heading: &str, intro: &str) -> std::fmt::Result {
    writeln!(md, "## {heading}\n")?;
    writeln!(md, "{intro}\n")
}

fn rel(p: &Path, dir: &Path) -> String {
    p.strip_prefix(dir).unwrap_or(p).display().to_string()
}

/// Fig. 3: error maps of the metric and curvature estimates on a 20×20 grid (saddle), with the
/// paper's colour-scale ends (metric 0.001–0.0065, curvature 0.01–0.09) beside our ranges.
fn fig3(dir: &Path, md: &mut String) -> anyhow::Result<()> {
    let s = surface_by_name("saddle").context("saddle")?;
    section(md, "Fig. 3 — errors of the metric and curvature estimates, 20×20", "The saddle z = u² − v² on the paper's 20×20 grid, vertices placed on the surface (no forces). Error = largest component error in the (u, v) parametrization.")?;
    writeln!(md, "| estimator | metric error (min – max) | curvature error (min – max) | metric interior max | curvature interior max |\n|---|---|---|---|---|")?;
    writeln!(
        md,
        "| paper's Fig. 3 (surface unstated) | 0.001 – 0.0065 | 0.01 – 0.09 | | |"
    )?;
    let mut panels = Vec::new();
    for est in [EstimatorKind::Paper, EstimatorKind::Jet] {
        // Pointwise estimates: the point jet (the simulation's dual-cell operator is a cell
        // average, compared in `cosserat validate`).
        let options = EstimatorOptions {
            kind: est,
            hessian: HessianRule::Jet,
            ..EstimatorOptions::default()
        };
        let c = run_case(s.as_ref(), MeshKind::Grid, 20, options)?;
        let mn = |v: &[f64]| v.iter().cloned().fold(f64::INFINITY, f64::min);
        writeln!(
            md,
            "| ours, {} estimators | {:.2e} – {:.2e} | {:.2e} – {:.2e} | {:.2e} | {:.2e} |",
            est.name(),
            mn(&c.metric_error),
            c.metric.all.max,
            mn(&c.curvature_error),
            c.curvature.all.max,
            c.metric.interior.max,
            c.curvature.interior.max
        )?;
        let (pos, camera) = super::figures::camera_for(&c.positions, &c.faces);
        for (field, name) in [
            (&c.metric_error, "metric error"),
            (&c.curvature_error, "curvature error"),
        ] {
            let style = FieldStyle::new(name.to_string(), ColorMap::Viridis);
            let opts = RenderOptions::sized(400, 300)
                .with_title(format!("{} estimators: {name}", est.name()));
            panels.push(render_mesh(
                &pos,
                &c.faces,
                Some((field, &style)),
                &camera,
                &opts,
            ));
        }
    }
    let img = side_by_side(
        &panels,
        &[
            "(a) metric, paper",
            "(b) curvature, paper",
            "(a) metric, jet",
            "(b) curvature, jet",
        ],
    );
    let path = dir.join("fig3_errors.png");
    save_png(&img, &path)?;
    writeln!(md, "\n![Fig. 3]({})\n", rel(&path, dir))?;
    writeln!(md, "The paper's estimators as written (one-sided reference-edge basis) carry an O(h) metric error and an O(1) curvature error at the boundary rings; the default jet estimators reproduce the quadratic saddle exactly. `cosserat validate` gives the full table over 7 surfaces, 2 mesh kinds and 4 resolutions.\n")?;
    Ok(())
}

/// Fig. 4: energy maps, stretching and bending separately.
fn fig4(dir: &Path, md: &mut String) -> anyhow::Result<()> {
    section(md, "Fig. 4 — potential energy, metric and curvature contributions", "A plane (rest state) deformed into a paraboloid z = ½(u² + v²) and into the saddle, material set a (ζ, ξ, φ) = (0.1, 1e-4, 1e-6), 20×20 grid. As in the paper, stretching concentrates where the sheet is most stretched (the corners) and bending near the centre.")?;
    let (files, table) = super::figures::energy_maps(dir, 20)?;
    writeln!(md, "{table}")?;
    for f in files {
        writeln!(md, "![Fig. 4]({})\n", rel(&f, dir))?;
    }
    Ok(())
}

/// Fig. 5 and the 10% claim at 40×40.
fn fig5(dir: &Path, md: &mut String) -> anyhow::Result<()> {
    section(md, "Fig. 5 — covariant derivatives M^βα|_γ", "Σ over (β, α, γ) of |M^βα|_γ| (8 terms), 40×40 grid: small at the saddle's critical point, large where the flat part meets the parabola.")?;
    for f in super::figures::covariant_maps(dir, 40)? {
        writeln!(md, "![Fig. 5]({})\n", rel(&f, dir))?;
    }
    writeln!(md, "Largest error of M^βα|_γ over the deep interior divided by the largest exact value (the paper: within 10% at 40×40):\n")?;
    writeln!(
        md,
        "| surface | mesh | paper's estimators | point jet |\n|---|---|---|---|"
    )?;
    for name in cosserat::validation::COVARIANT_SURFACES {
        let s = surface_by_name(name).context("surface")?;
        for mesh in [MeshKind::Grid, MeshKind::Irregular] {
            let e = |kind| -> anyhow::Result<f64> {
                let options = EstimatorOptions {
                    kind,
                    hessian: HessianRule::Jet,
                    ..EstimatorOptions::default()
                };
                Ok(covariant_case(s.as_ref(), mesh, 40, options)?.interior_relative_error)
            };
            writeln!(
                md,
                "| {name} | {} | {:.1}% | {:.2}% |",
                mesh.name(),
                100.0 * e(EstimatorKind::Paper)?,
                100.0 * e(EstimatorKind::Jet)?
            )?;
        }
    }
    writeln!(md)?;
    Ok(())
}

/// `cosserat paper`.
///
/// # Errors
/// Output-directory, estimator, run or write errors.
pub fn run(args: &PaperArgs) -> anyhow::Result<()> {
    let dir = &args.out;
    if dir.exists() && std::fs::read_dir(dir)?.next().is_some() && !args.force {
        anyhow::bail!(
            "{} exists and is not empty; pass --force to overwrite it",
            dir.display()
        );
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut md = String::from("# cosserat — the paper's results (§6) regenerated\n\n");
    writeln!(md, "Generated by `cosserat paper --out {}`. Each section regenerates one figure or table of the paper's §6 with this implementation; where the paper gives numbers they are shown beside ours.\n", dir.display())?;
    fig3(dir, &mut md)?;
    fig4(dir, &mut md)?;
    fig5(dir, &mut md)?;
    if !args.quick {
        dynamic_sections(dir, &mut md)?;
    }
    crate::output::atomic::write_atomic_bytes(&dir.join("report.md"), md.as_bytes())
        .with_context(|| format!("writing {}", dir.join("report.md").display()))?;
    println!("wrote {}", dir.join("report.md").display());
    Ok(())
}

/// Runs a built-in scene into `DIR/runs/NAME` (as `cosserat run NAME --out DIR/runs/NAME
/// --force` would), failing if the run failed.
fn run_builtin(dir: &Path, name: &str) -> anyhow::Result<(RunReport, RunFolder)> {
    eprintln!("paper: running scene {name} …");
    let out = dir.join("runs").join(name);
    let (report, folder, _) = run_scene(name, Some(out), true, &Overrides::default(), false)?;
    if let Some(e) = &report.error {
        anyhow::bail!("scene {name} failed: {e}");
    }
    Ok((report, folder))
}

/// The PNG frames of a run nearest to the given times, side by side with their times.
fn frame_strip(
    folder: &RunFolder,
    rows: &[MetricsRow],
    times: &[f64],
    out: &Path,
) -> anyhow::Result<()> {
    let mut imgs = Vec::new();
    let mut labels = Vec::new();
    for &t in times {
        let row = rows
            .iter()
            .min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()))
            .context("a run without frames")?;
        imgs.push(read_png(&folder.png_path(row.frame))?);
        labels.push(format!("t = {:.2} s", row.time));
    }
    let labels: Vec<&str> = labels.iter().map(String::as_str).collect();
    save_png(&side_by_side(&imgs, &labels), out)
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or(f64::NAN)
}

/// Figs 6–8 (the dynamic scenes) and Table 1 (timings).
fn dynamic_sections(dir: &Path, md: &mut String) -> anyhow::Result<()> {
    let fig6 = fig6(dir, md)?;
    fig7(dir, md)?;
    fig8(dir, md)?;
    table1(&fig6.summary, md)
}

/// A PNG file as an RGB image.
fn read_png(path: &Path) -> anyhow::Result<image::RgbImage> {
    Ok(image::open(path)
        .with_context(|| format!("reading {}", path.display()))?
        .to_rgb8())
}

/// The largest displacement from rest (m) against time (s) of a run.
fn displacement_history(report: &RunReport) -> Vec<(f64, f64)> {
    history(&report.rows, |r| r.max_displacement)
}

/// Fig. 6: the `stretch-release` run — a frame strip, its displacement history (linear and
/// log scale) and the return-to-rest table. Returns the run's report (Table 1 quotes its
/// rendering time).
fn fig6(dir: &Path, md: &mut String) -> anyhow::Result<RunReport> {
    let (fig6, run6) = run_builtin(dir, "stretch-release")?;
    let s6 = &fig6.summary;
    let peak = num(s6, "peak_displacement");
    let release = 1.5;
    let settle = |tol: f64| {
        fig6.rows
            .iter()
            .filter(|r| r.time > release)
            .rev()
            .take_while(|r| r.max_displacement <= tol * peak)
            .last()
            .map(|r| r.time - release)
    };
    section(md, "Fig. 6 — stretching a cloth and releasing it (no gravity)", &format!("Scene `stretch-release` (`cosserat run stretch-release`): a 24×24 paper grid, boundary fixed, material set a; a force of 0.03 N pulls a central disc of radius 0.1 out of plane until t = {release} s, then lets go. The paper shows frames only; its claim is that the mesh returns to its initial state once the external forces vanish."))?;
    let strip = dir.join("fig6_frames.png");
    frame_strip(
        &run6,
        &fig6.rows,
        &[0.5, release, release + 0.5, num(s6, "time")],
        &strip,
    )?;
    let displacement_plot = |file: &str, points: &[(f64, f64)], title: &str, log_y: bool| {
        let path = dir.join(file);
        save_line_plot(
            &path,
            &[Series::new("max |r - R| (m)", points, [31, 119, 180])],
            &PlotOptions::new(title, "time (s)", "displacement (m)", (720, 420)).with_log_y(log_y),
        )
        .map(|()| path)
    };
    let plot = displacement_plot(
        "fig6_displacement.png",
        &displacement_history(&fig6),
        "Fig. 6: largest displacement from rest; release at t = 1.5 s",
        false,
    )?;
    let plot_log = displacement_plot(
        "fig6_displacement_log.png",
        &history(&fig6.rows, |r| r.max_displacement.max(1e-12)),
        "Fig. 6: the return to rest after release (log scale)",
        true,
    )?;
    let fmt_t = |t: Option<f64>| t.map_or("not reached".to_string(), |t| format!("{t:.2} s"));
    writeln!(md, "| quantity | value |\n|---|---|")?;
    writeln!(md, "| peak displacement (during the pull) | {peak:.4} m |")?;
    writeln!(
        md,
        "| final displacement (t = {:.1} s) | {:.3e} m ({:.2e} of the peak) |",
        num(s6, "time"),
        num(s6, "final_displacement"),
        num(s6, "final_displacement") / peak
    )?;
    writeln!(
        md,
        "| time after release to stay within 1% of the peak | {} |",
        fmt_t(settle(1e-2))
    )?;
    writeln!(
        md,
        "| time after release to stay within 0.1% of the peak | {} |",
        fmt_t(settle(1e-3))
    )?;
    writeln!(
        md,
        "| final / peak kinetic energy | {:.2e} |",
        num(s6, "final_kinetic_energy") / num(s6, "peak_kinetic_energy")
    )?;
    writeln!(
        md,
        "| steps, wall time | {}, {:.2} s |\n",
        s6["steps"],
        num(s6, "wall_seconds")
    )?;
    writeln!(md, "![Fig. 6 frames]({})\n", rel(&strip, dir))?;
    writeln!(md, "![Fig. 6 displacement]({})\n", rel(&plot, dir))?;
    writeln!(md, "![Fig. 6 displacement, log]({})\n", rel(&plot_log, dir))?;
    writeln!(md, "Animation: [{0}]({0}).\n", rel(&run6.gif_path(), dir))?;
    Ok(fig6)
}

/// Fig. 7: the stable sag states of `gravity-sag-a` and `gravity-sag-b` — their last frames
/// side by side, their sag histories and the comparison table.
fn fig7(dir: &Path, md: &mut String) -> anyhow::Result<()> {
    section(md, "Fig. 7 — stable states under gravity, two material sets", "Scenes `gravity-sag-a` (ζ, ξ, φ) = (1e-1, 1e-4, 1e-6) and `gravity-sag-b` (1e-2, 1e-5, 1e-7): boundary fixed, gravity on every free vertex, damped to rest. The paper shows the two stable states, the softer set b sagging more.")?;
    let (a, run_a) = run_builtin(dir, "gravity-sag-a")?;
    let (b, run_b) = run_builtin(dir, "gravity-sag-b")?;
    let last_png = |run: &RunFolder, rows: &[MetricsRow]| -> anyhow::Result<image::RgbImage> {
        read_png(&run.png_path(rows.last().context("no frames")?.frame))
    };
    let fig7 = dir.join("fig7_sag.png");
    save_png(
        &side_by_side(
            &[last_png(&run_a, &a.rows)?, last_png(&run_b, &b.rows)?],
            &[
                "(a) zeta=1e-1, xi=1e-4, phi=1e-6",
                "(b) zeta=1e-2, xi=1e-5, phi=1e-7",
            ],
        ),
        &fig7,
    )?;
    let (pa, pb) = (displacement_history(&a), displacement_history(&b));
    let plot7 = dir.join("fig7_sag_history.png");
    save_line_plot(
        &plot7,
        &[
            Series::new("(a)", &pa, [31, 119, 180]),
            Series::new("(b)", &pb, [214, 39, 40]),
        ],
        &PlotOptions::new(
            "Fig. 7: sag (largest displacement) against time",
            "time (s)",
            "sag (m)",
            (720, 420),
        ),
    )?;
    writeln!(md, "| set | final sag | peak displacement | final / peak kinetic energy | steps |\n|---|---|---|---|---|")?;
    for (label, r) in [("a", &a), ("b", &b)] {
        let s = &r.summary;
        writeln!(
            md,
            "| {label} | {:.4} m | {:.4} m | {:.2e} | {} |",
            num(s, "final_displacement"),
            num(s, "peak_displacement"),
            num(s, "final_kinetic_energy") / num(s, "peak_kinetic_energy"),
            s["steps"]
        )?;
    }
    writeln!(
        md,
        "\nSag ratio b / a: {:.2} (the paper gives no number; softer sags more, as it shows).\n",
        num(&b.summary, "final_displacement") / num(&a.summary, "final_displacement")
    )?;
    writeln!(md, "![Fig. 7]({})\n", rel(&fig7, dir))?;
    writeln!(md, "![Fig. 7 history]({})\n", rel(&plot7, dir))?;
    Ok(())
}

/// Fig. 8: the motion of the `fig8` scene as a strip of five frames.
fn fig8(dir: &Path, md: &mut String) -> anyhow::Result<()> {
    writeln!(md, "## Fig. 8 — the physical motion of a mesh\n")?;
    let (f8, run8) = run_builtin(dir, "fig8")?;
    let s8 = &f8.summary;
    writeln!(
        md,
        "Scene `fig8`: {}\n",
        s8["description"].as_str().unwrap_or("")
    )?;
    let end = num(s8, "time");
    let strip8 = dir.join("fig8_frames.png");
    frame_strip(
        &run8,
        &f8.rows,
        &[0.0, 0.2 * end, 0.4 * end, 0.6 * end, end],
        &strip8,
    )?;
    writeln!(md, "{} steps in {:.2} s of wall time; peak displacement {:.3} m; final / peak kinetic energy {:.2e}.\n", s8["steps"], num(s8, "wall_seconds"), num(s8, "peak_displacement"), num(s8, "final_kinetic_energy") / num(s8, "peak_kinetic_energy"))?;
    writeln!(md, "![Fig. 8]({})\n", rel(&strip8, dir))?;
    writeln!(md, "Animation: [{0}]({0}).\n", rel(&run8.gif_path(), dir))?;
    Ok(())
}

/// Table 1: median step times of `cosserat bench --sizes 20,40,80` beside the paper's, with
/// the rendering time of the Fig. 6 run (`s6`, its summary).
fn table1(s6: &serde_json::Value, md: &mut String) -> anyhow::Result<()> {
    writeln!(md, "## Table 1 — performance\n")?;
    let args = BenchCli::parse_from(["bench", "--sizes", "20,40,80", "--irregular", "0"]).bench;
    eprintln!("paper: timing steps (cosserat bench --sizes 20,40,80) …");
    let cases = bench::run_all(&args)?;
    writeln!(md, "Median time of one step (`cosserat bench --sizes 20,40,80`, default scheme) on this machine beside the paper's (one thread of an Intel i5-2500K). The paper's \"rendering time\" is its total time for a 19 s animation; ours is the wall time of rendering the PNG frames and GIF of the `stretch-release` run above ({:.1} s for {} frames).\n", num(s6, "render_seconds"), s6["png_frames"])?;
    writeln!(md, "| mesh | paper step (ms) | paper rendering (ms) | ours, 1 thread (ms) | ours, all threads (ms) | ns/vertex/step (1 thread) | speed-up (1 thread) |\n|---|---|---|---|---|---|---|")?;
    for (n, paper_ms) in bench::PAPER_TABLE_1 {
        let paper_render = match n {
            20 => "14·10³",
            40 => "140·10³",
            _ => "400·10³",
        };
        let one = cases.iter().find(|c| c.segments == n && c.threads == 1);
        let all = cases
            .iter()
            .filter(|c| c.segments == n)
            .max_by_key(|c| c.threads);
        if let (Some(one), Some(all)) = (one, all) {
            writeln!(md, "| {n}×{n} | {paper_ms:.2} | {paper_render} | {:.3} | {:.3} ({} threads) | {:.0} | {:.0}× |", one.ms_per_step, all.ms_per_step, all.threads, one.ns_per_vertex_step, paper_ms / one.ms_per_step)?;
        }
    }
    writeln!(md)?;
    Ok(())
}

/// `cosserat bench`'s options, parsed from an argument list (so that its defaults apply).
#[derive(clap::Parser)]
struct BenchCli {
    #[command(flatten)]
    bench: bench::BenchArgs,
}
