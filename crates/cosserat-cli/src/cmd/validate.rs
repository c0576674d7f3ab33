//! `cosserat validate`: estimator errors against exact surfaces (paper §6.1, Fig. 3).
//!
//! Runs every analytic surface × {paper grid, irregular} × segments × {paper, jet, jet3 (cubic)}
//! and prints the
//! max/mean errors of a_αβ, b_αβ and Γ^γ_αβ with observed orders log2(e_n/e_2n), for all,
//! interior (≥ 2 rings from the boundary) and boundary (rings 0–1) vertices.

use std::path::PathBuf;

use anyhow::Context;
use cosserat::analytic::{all_surfaces, surface_by_name, ParametricSurface};
use cosserat::geometry::{EstimatorKind, EstimatorOptions, HessianRule, JetOrder, JetStencil};
use cosserat::validation::{
    covariant_case, observed_order, run_case, CaseResult, CovariantCase, MeshKind,
};
use serde::Serialize;

/// Arguments of `cosserat validate`.
#[derive(clap::Args, Debug)]
pub struct ValidateArgs {
    /// Surfaces to run (default: all). Names: plane, saddle, paraboloid, cylinder, sphere, torus,
    /// flat-then-parabola.
    #[arg(long, value_delimiter = ',')]
    pub surfaces: Vec<String>,
    /// Segments per side.
    #[arg(long, value_delimiter = ',', default_value = "10,20,40,80")]
    pub res: Vec<usize>,
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Also write per-vertex error maps (PNG with legend) and PLY files carrying the error
    /// fields into this directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Jet stencil rule: `two-ring` (default) or `adaptive` (one-ring where it has ≥ 6
    /// neighbours, else two-ring).
    #[arg(long, default_value = "two-ring")]
    pub stencil: StencilArg,
    /// Estimator sets to compare, in table order: `paper` (the paper's §5.1–5.2), `jet` (the
    /// quadratic point jet over the `--stencil` rule), `jet3` (cubic point jets over three
    /// rings) and `dual-cell` (the simulation's default operator: cell averages, see
    /// docs/method.md §3). Default: all four.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "paper,jet,jet3,dual-cell"
    )]
    pub estimators: Vec<EstimatorArg>,
}

/// An estimator set of the comparison on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimatorArg {
    /// The paper's estimators (§5.1–5.2).
    Paper,
    /// Quadratic point jets.
    Jet,
    /// Cubic point jets over three rings.
    Jet3,
    /// The dual-cell operator (the simulation's default).
    DualCell,
}

impl EstimatorArg {
    /// The library options of this set with the jet stencil rule `stencil`.
    fn options(self, stencil: JetStencil) -> EstimatorOptions {
        let (kind, order, hessian) = match self {
            Self::Paper => (EstimatorKind::Paper, JetOrder::Quadratic, HessianRule::Jet),
            Self::Jet => (EstimatorKind::Jet, JetOrder::Quadratic, HessianRule::Jet),
            Self::Jet3 => (EstimatorKind::Jet, JetOrder::Cubic, HessianRule::Jet),
            Self::DualCell => (
                EstimatorKind::Jet,
                JetOrder::Quadratic,
                HessianRule::DualCell,
            ),
        };
        EstimatorOptions {
            kind,
            stencil,
            order,
            reference_shift: 0,
            hessian,
        }
    }
}

/// The jet stencil rule on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum StencilArg {
    /// One-ring where it has ≥ 6 neighbours, else two-ring.
    Adaptive,
    /// Two-ring everywhere.
    TwoRing,
}

/// One case as printed by `--json`.
#[derive(Serialize, Debug)]
pub struct CaseJson {
    surface: &'static str,
    mesh: &'static str,
    estimator: &'static str,
    segments: usize,
    vertices: usize,
    excluded_vertices: usize,
    metric_max_error: f64,
    metric_mean_error: f64,
    metric_interior_max_error: f64,
    metric_boundary_max_error: f64,
    metric_order: Option<f64>,
    curvature_max_error: f64,
    curvature_mean_error: f64,
    curvature_interior_max_error: f64,
    curvature_boundary_max_error: f64,
    curvature_order: Option<f64>,
    curvature_interior_order: Option<f64>,
    curvature_boundary_order: Option<f64>,
    christoffel_max_error: f64,
    christoffel_mean_error: f64,
    christoffel_interior_max_error: f64,
    christoffel_boundary_max_error: f64,
    christoffel_order: Option<f64>,
    christoffel_interior_order: Option<f64>,
    /// M^βα|_γ on the sheet bent from flat onto the surface (paper §6.3): largest component
    /// error over interior vertices / largest exact component there.
    covariant_max_relative_error: Option<f64>,
    /// The same over all vertices, boundary rings included.
    covariant_all_max_relative_error: Option<f64>,
    /// The same for N^3β = M^βα|_α (interior).
    transverse_max_relative_error: Option<f64>,
    covariant_order: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl CaseJson {
    fn new(
        c: &CaseResult,
        prev: Option<&CaseResult>,
        cov: &CovariantCase,
        prev_cov: Option<&CovariantCase>,
    ) -> Self {
        let ord = |f: fn(&CaseResult) -> f64| {
            prev.and_then(|p| {
                // Orders are defined for a doubling of the resolution.
                (p.segments * 2 == c.segments)
                    .then(|| finite(observed_order(f(p), f(c))))
                    .flatten()
            })
        };
        Self {
            surface: c.surface,
            mesh: c.mesh.name(),
            estimator: c.options.label(),
            segments: c.segments,
            vertices: c.positions.len(),
            excluded_vertices: c.excluded.iter().filter(|&&e| e).count(),
            metric_max_error: c.metric.all.max,
            metric_mean_error: c.metric.all.mean,
            metric_interior_max_error: c.metric.interior.max,
            metric_boundary_max_error: c.metric.boundary.max,
            metric_order: ord(|c| c.metric.all.max),
            curvature_max_error: c.curvature.all.max,
            curvature_mean_error: c.curvature.all.mean,
            curvature_interior_max_error: c.curvature.interior.max,
            curvature_boundary_max_error: c.curvature.boundary.max,
            curvature_order: ord(|c| c.curvature.all.max),
            curvature_interior_order: ord(|c| c.curvature.interior.max),
            curvature_boundary_order: ord(|c| c.curvature.boundary.max),
            christoffel_max_error: c.christoffel.all.max,
            christoffel_mean_error: c.christoffel.all.mean,
            christoffel_interior_max_error: c.christoffel.interior.max,
            christoffel_boundary_max_error: c.christoffel.boundary.max,
            christoffel_order: ord(|c| c.christoffel.all.max),
            christoffel_interior_order: ord(|c| c.christoffel.interior.max),
            covariant_max_relative_error: finite(cov.interior_relative_error),
            covariant_all_max_relative_error: finite(cov.all_relative_error),
            transverse_max_relative_error: finite(cov.transverse_relative_error),
            covariant_order: prev_cov.and_then(|p| {
                (p.segments * 2 == cov.segments)
                    .then(|| {
                        finite(observed_order(
                            p.interior_relative_error,
                            cov.interior_relative_error,
                        ))
                    })
                    .flatten()
            }),
        }
    }
}

/// Runs every requested case, in the order surface, mesh, estimator, segments.
///
/// # Errors
/// An unknown surface name, or a case whose mesh or estimators cannot be built.
pub fn run_all(args: &ValidateArgs) -> anyhow::Result<Vec<(CaseResult, CaseJson)>> {
    let surfaces: Vec<Box<dyn ParametricSurface>> = if args.surfaces.is_empty() {
        all_surfaces()
    } else {
        args.surfaces
            .iter()
            .map(|s| {
                surface_by_name(s).with_context(|| {
                    format!("unknown surface `{s}`; known: plane, saddle, paraboloid, cylinder, sphere, torus, flat-then-parabola")
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
    let mut out = Vec::new();
    for s in &surfaces {
        for mesh in [MeshKind::Grid, MeshKind::Irregular] {
            for est in &args.estimators {
                let options = est.options(match args.stencil {
                    StencilArg::Adaptive => JetStencil::Adaptive,
                    StencilArg::TwoRing => JetStencil::TwoRing,
                });
                let mut prev: Option<(CaseResult, CovariantCase)> = None;
                for &n in &args.res {
                    let c = run_case(s.as_ref(), mesh, n, options).with_context(|| {
                        format!(
                            "case {} / {} / {} / {n}",
                            s.name(),
                            mesh.name(),
                            options.label()
                        )
                    })?;
                    let cov = covariant_case(s.as_ref(), mesh, n, options)?;
                    let j = CaseJson::new(
                        &c,
                        prev.as_ref().map(|p| &p.0),
                        &cov,
                        prev.as_ref().map(|p| &p.1),
                    );
                    out.push((c.clone(), j));
                    prev = Some((c, cov));
                }
            }
        }
    }
    Ok(out)
}

fn fmt_order(o: Option<f64>) -> String {
    o.map_or_else(|| "   -".to_string(), |v| format!("{v:4.1}"))
}

/// Prints the table.
pub fn print_table(cases: &[(CaseResult, CaseJson)]) {
    println!(
        "Estimator errors against closed forms: largest component error in the (u, v) parametrization."
    );
    println!("int = interior (>= 2 rings from the boundary), bnd = boundary ring and first interior ring; p = log2(e_n / e_2n).");
    println!("M|g rel = max error of the covariant derivative M^ba|_g (sheet bent from flat onto the surface, paper 6.3) over deep-interior vertices (>= 4 rings from the boundary) / max exact value.\n");
    println!(
        "{:<19} {:<9} {:<9} {:>3} | {:>9} {:>4} {:>9} {:>9} | {:>9} {:>4} {:>9} {:>4} {:>9} {:>4} | {:>9} {:>4} {:>9} {:>9} | {:>8} {:>4}",
        "surface", "mesh", "est", "n", "a max", "p", "a int", "a bnd", "b max", "p", "b int", "p", "b bnd", "p",
        "G max", "p", "G int", "G bnd", "M|g rel", "p"
    );
    let mut last = ("", "", "");
    for (_, j) in cases {
        let key = (j.surface, j.mesh, j.estimator);
        if key != last && !last.0.is_empty() {
            println!();
        }
        last = key;
        println!(
            "{:<19} {:<9} {:<9} {:>3} | {:>9.2e} {} {:>9.2e} {:>9.2e} | {:>9.2e} {} {:>9.2e} {} {:>9.2e} {} | {:>9.2e} {} {:>9.2e} {:>9.2e} | {:>8} {}",
            j.surface, j.mesh, j.estimator, j.segments,
            j.metric_max_error, fmt_order(j.metric_order), j.metric_interior_max_error, j.metric_boundary_max_error,
            j.curvature_max_error, fmt_order(j.curvature_order), j.curvature_interior_max_error,
            fmt_order(j.curvature_interior_order), j.curvature_boundary_max_error,
            fmt_order(j.curvature_boundary_order),
            j.christoffel_max_error, fmt_order(j.christoffel_order), j.christoffel_interior_max_error,
            j.christoffel_boundary_max_error,
            j.covariant_max_relative_error.map_or_else(|| "-".to_string(), |v| format!("{:.1}%", 100.0 * v)),
            fmt_order(j.covariant_order),
        );
    }
}

/// `cosserat validate`.
///
/// # Errors
/// See [`run_all`]; also output-directory errors with `--out`.
pub fn run(args: &ValidateArgs) -> anyhow::Result<()> {
    let cases = run_all(args)?;
    if args.json {
        let list: Vec<&CaseJson> = cases.iter().map(|(_, j)| j).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "cases": list }))?
        );
    } else {
        print_table(&cases);
    }
    if let Some(dir) = &args.out {
        write_maps(dir, &cases)?;
    }
    Ok(())
}

/// Per-vertex error maps (paper Fig. 3): for every surface and mesh at the map resolution (the
/// first resolution ≥ 20, else the finest), one PNG per tensor with the paper's estimators beside
/// the default, each panel with its own colour legend; plus one PLY per case carrying the error
/// fields.
fn write_maps(dir: &std::path::Path, cases: &[(CaseResult, CaseJson)]) -> anyhow::Result<()> {
    use crate::output::render::{
        render_mesh, save_png, side_by_side, ColorMap, FieldStyle, RenderOptions,
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let map_n = cases
        .iter()
        .map(|(c, _)| c.segments)
        .filter(|&n| n >= 20)
        .min()
        .or_else(|| cases.iter().map(|(c, _)| c.segments).max());
    let mut written = 0;
    for (c, _) in cases {
        write_case_ply(dir, c)?;
        if Some(c.segments) != map_n || c.estimator != EstimatorKind::Paper {
            continue;
        }
        let Some((jet, _)) = cases.iter().find(|(o, _)| {
            o.surface == c.surface
                && o.mesh == c.mesh
                && o.segments == c.segments
                && o.options.label() == "jet"
        }) else {
            continue;
        };
        let (pos, camera) = super::figures::camera_for(&c.positions, &c.faces);
        for (label, field) in [
            (
                "metric a_ab",
                (|c: &CaseResult| &c.metric_error[..]) as fn(&CaseResult) -> &[f64],
            ),
            ("curvature b_ab", |c: &CaseResult| &c.curvature_error[..]),
            ("Christoffel G", |c: &CaseResult| &c.christoffel_error[..]),
        ] {
            let panels: Vec<_> = [c, jet]
                .iter()
                .map(|case| {
                    let values = field(case);
                    let style = FieldStyle::new(format!("{label} error"), ColorMap::Viridis);
                    let opts = RenderOptions::sized(480, 360).with_title(format!(
                        "{} {} n={} {}",
                        case.surface,
                        case.mesh.name(),
                        case.segments,
                        case.estimator.name()
                    ));
                    render_mesh(&pos, &case.faces, Some((values, &style)), &camera, &opts)
                })
                .collect();
            let img = side_by_side(&panels, &["paper estimators", "point jet"]);
            let name = format!(
                "{}_{}_{}_{}.png",
                c.surface,
                c.mesh.name(),
                c.segments,
                label.split(' ').next().unwrap_or("field")
            );
            save_png(&img, dir.join(name))?;
            written += 1;
        }
    }
    let map_n = map_n.unwrap_or(20);
    let (energy, _) = super::figures::energy_maps(dir, map_n)?;
    let covariant = super::figures::covariant_maps(dir, map_n.max(40))?;
    eprintln!(
        "wrote {written} error maps, {} energy maps (Fig. 4), {} covariant-derivative maps (Fig. 5) and {} PLY files to {}",
        energy.len(),
        covariant.len(),
        cases.len(),
        dir.display()
    );
    Ok(())
}

/// One PLY per case with the per-vertex error fields (`error_metric`, `error_curvature`,
/// `error_christoffel`, `boundary_distance`, `excluded`) and the (u, v) chart.
fn write_case_ply(dir: &std::path::Path, c: &CaseResult) -> anyhow::Result<()> {
    use crate::output::meshio::{write_ply, PlyOptions};
    let path = dir.join(format!(
        "{}_{}_{}_{}.ply",
        c.surface,
        c.mesh.name(),
        c.options.label(),
        c.segments
    ));
    let u: Vec<f64> = c.uv.iter().map(|x| x.x).collect();
    let v: Vec<f64> = c.uv.iter().map(|x| x.y).collect();
    let dist: Vec<f64> = c.boundary_distance.iter().map(|&d| f64::from(d)).collect();
    let excluded: Vec<f64> = c.excluded.iter().map(|&e| f64::from(u8::from(e))).collect();
    write_ply(
        &path,
        &c.positions,
        &c.faces,
        &[
            ("u", &u),
            ("v", &v),
            ("error_metric", &c.metric_error),
            ("error_curvature", &c.curvature_error),
            ("error_christoffel", &c.christoffel_error),
            ("boundary_distance", &dist),
            ("excluded", &excluded),
        ],
        &[],
        &PlyOptions::default(),
    )
    .with_context(|| format!("writing {}", path.display()))
}
