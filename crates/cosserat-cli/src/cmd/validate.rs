//! `cosserat validate`: estimator errors against exact surfaces (paper §6.1, Fig. 3).
//!
//! Runs every analytic surface × {paper grid, irregular} × segments × {paper, jet} and prints the
//! max/mean errors of a_αβ, b_αβ and Γ^γ_αβ with observed orders log2(e_n/e_2n), for all,
//! interior (≥ 2 rings from the boundary) and boundary (rings 0–1) vertices.

use std::path::PathBuf;

use anyhow::Context;
use cosserat::analytic::{all_surfaces, surface_by_name, ParametricSurface};
use cosserat::geometry::EstimatorKind;
use cosserat::validation::{observed_order, run_case, CaseResult, MeshKind};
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
    christoffel_max_error: f64,
    christoffel_mean_error: f64,
    christoffel_interior_max_error: f64,
    christoffel_boundary_max_error: f64,
    christoffel_order: Option<f64>,
    christoffel_interior_order: Option<f64>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl CaseJson {
    fn new(c: &CaseResult, prev: Option<&CaseResult>) -> Self {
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
            estimator: c.estimator.name(),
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
            christoffel_max_error: c.christoffel.all.max,
            christoffel_mean_error: c.christoffel.all.mean,
            christoffel_interior_max_error: c.christoffel.interior.max,
            christoffel_boundary_max_error: c.christoffel.boundary.max,
            christoffel_order: ord(|c| c.christoffel.all.max),
            christoffel_interior_order: ord(|c| c.christoffel.interior.max),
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
            for est in [EstimatorKind::Paper, EstimatorKind::Jet] {
                let mut prev: Option<CaseResult> = None;
                for &n in &args.res {
                    let c = run_case(s.as_ref(), mesh, n, est).with_context(|| {
                        format!("case {} / {} / {} / {n}", s.name(), mesh.name(), est.name())
                    })?;
                    let j = CaseJson::new(&c, prev.as_ref());
                    out.push((c.clone(), j));
                    prev = Some(c);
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
    println!("int = interior (>= 2 rings from the boundary), bnd = boundary ring and first interior ring; p = log2(e_n / e_2n).\n");
    println!(
        "{:<19} {:<9} {:<5} {:>3} | {:>9} {:>4} {:>9} {:>9} | {:>9} {:>4} {:>9} {:>4} {:>9} | {:>9} {:>4} {:>9} {:>9}",
        "surface", "mesh", "est", "n", "a max", "p", "a int", "a bnd", "b max", "p", "b int", "p", "b bnd",
        "G max", "p", "G int", "G bnd"
    );
    let mut last = ("", "", "");
    for (_, j) in cases {
        let key = (j.surface, j.mesh, j.estimator);
        if key != last && !last.0.is_empty() {
            println!();
        }
        last = key;
        println!(
            "{:<19} {:<9} {:<5} {:>3} | {:>9.2e} {} {:>9.2e} {:>9.2e} | {:>9.2e} {} {:>9.2e} {} {:>9.2e} | {:>9.2e} {} {:>9.2e} {:>9.2e}",
            j.surface, j.mesh, j.estimator, j.segments,
            j.metric_max_error, fmt_order(j.metric_order), j.metric_interior_max_error, j.metric_boundary_max_error,
            j.curvature_max_error, fmt_order(j.curvature_order), j.curvature_interior_max_error,
            fmt_order(j.curvature_interior_order), j.curvature_boundary_max_error,
            j.christoffel_max_error, fmt_order(j.christoffel_order), j.christoffel_interior_max_error,
            j.christoffel_boundary_max_error,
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
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "cases": list }))?);
    } else {
        print_table(&cases);
    }
    if let Some(dir) = &args.out {
        write_maps(dir, &cases)?;
    }
    Ok(())
}

fn write_maps(dir: &std::path::Path, cases: &[(CaseResult, CaseJson)]) -> anyhow::Result<()> {
    let _ = (dir, cases);
    anyhow::bail!("--out is wired after the renderer lands")
}
