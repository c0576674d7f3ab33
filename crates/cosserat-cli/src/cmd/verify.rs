//! `cosserat verify`: the classical verification cases (patch tests, plates, membrane, cantilever;
//! verification guide §3) at several resolutions, from [`cosserat::experiments::verify`].
//!
//! Prints, per case and resolution: case id, mesh kind, n, reference, measured value, error
//! (relative, or absolute where the reference is 0), observed order p = log2(e_n/e_2n) against
//! the previous resolution, the static solver's residual, and PASS/FAIL against the case's gate.
//! `--json` prints the same as JSON (one object per case with its rows and gate); `--quick` runs
//! the CI-sized levels. The exit status is 1 when any case fails its gate (after printing
//! everything), so that a script or CI job can use it directly.

use cosserat::experiments::verify::{run_all_with, Case, ErrorKind, Levels, Row};
use serde::Serialize;

/// Arguments of `cosserat verify`.
#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run the CI-sized subset (coarse levels only).
    #[arg(long)]
    pub quick: bool,
}

/// A gate as printed by `--json`.
#[derive(Serialize, Debug)]
pub struct GateJson {
    kind: &'static str,
    tolerance: Option<f64>,
    text: String,
}

/// A row as printed by `--json`.
#[derive(Serialize, Debug)]
pub struct RowJson {
    mesh: &'static str,
    n: usize,
    vertices: usize,
    reference: f64,
    measured: f64,
    error: f64,
    order: Option<f64>,
    residual: Option<f64>,
    iterations: Option<usize>,
    /// `null` where the gate does not judge the row.
    pass: Option<bool>,
}

/// A case as printed by `--json`.
#[derive(Serialize, Debug)]
pub struct CaseJson {
    id: &'static str,
    title: &'static str,
    quantity: &'static str,
    note: &'static str,
    error_kind: &'static str,
    gate: GateJson,
    pass: bool,
    wall_s: f64,
    rows: Vec<RowJson>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl CaseJson {
    fn new(c: &Case) -> Self {
        Self {
            id: c.id,
            title: c.title,
            quantity: c.quantity,
            note: c.note,
            error_kind: c.error_kind.name(),
            gate: GateJson {
                kind: c.gate.kind(),
                tolerance: c.gate.tolerance(),
                text: c.gate.describe(),
            },
            pass: c.pass,
            wall_s: c.wall_s,
            rows: c
                .rows
                .iter()
                .map(|r: &Row| RowJson {
                    mesh: r.mesh,
                    n: r.n,
                    vertices: r.vertices,
                    reference: r.reference,
                    measured: r.measured,
                    error: r.error,
                    order: r.order.and_then(finite),
                    residual: r.residual,
                    iterations: r.iterations,
                    pass: r.pass,
                })
                .collect(),
        }
    }
}

/// Runs `cosserat verify`.
///
/// # Errors
/// When the JSON cannot be written, or when a case fails its gate (naming the cases).
pub fn run(args: &VerifyArgs) -> anyhow::Result<()> {
    let levels = if args.quick {
        Levels::quick()
    } else {
        Levels::full()
    };
    let cases = if args.json {
        let cases = run_all_with(&levels, |_| {});
        let list: Vec<CaseJson> = cases.iter().map(CaseJson::new).collect();
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "cases": list }))?
        );
        cases
    } else {
        print_header();
        let cases = run_all_with(&levels, print_case);
        let passed = cases.iter().filter(|c| c.pass).count();
        println!("{passed} of {} cases pass", cases.len());
        cases
    };
    let failed: Vec<&str> = cases.iter().filter(|c| !c.pass).map(|c| c.id).collect();
    if !failed.is_empty() {
        anyhow::bail!(
            "{} case(s) failed their gates: {}",
            failed.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

fn opt(x: Option<f64>, width: usize, prec: usize) -> String {
    match x {
        Some(v) => format!("{v:>width$.prec$}"),
        None => format!("{:>width$}", "-"),
    }
}

fn print_header() {
    println!(
        "{:<11} {:<9} {:>4} {:>7} {:>12} {:>12} {:>10} {:>6} {:>8}  gate",
        "case", "mesh", "n", "verts", "reference", "measured", "error", "p", "resid"
    );
}

/// Prints one case: a heading line, its rows and its verdict.
fn print_case(c: &Case) {
    println!(
        "# {} — {}: {} [{}; {} error]  {}",
        c.id,
        c.title,
        c.quantity,
        c.note,
        c.error_kind.name(),
        c.gate.describe()
    );
    for r in &c.rows {
        let err = match c.error_kind {
            ErrorKind::Relative => {
                format!("{:>+9.3}%", 100.0 * r.error)
            }
            ErrorKind::Absolute => {
                format!("{:>10.2e}", r.error)
            }
        };
        let verdict = match r.pass {
            Some(true) => "PASS",
            Some(false) => "FAIL",
            None => "-",
        };
        println!(
            "{:<11} {:<9} {:>4} {:>7} {:>12.5e} {:>12.5e} {} {} {}  {}",
            c.id,
            r.mesh,
            r.n,
            r.vertices,
            r.reference,
            r.measured,
            err,
            opt(r.order, 6, 2),
            r.residual
                .map_or_else(|| format!("{:>8}", "-"), |x| format!("{x:>8.1e}")),
            verdict
        );
    }
    println!(
        "{:<11} {} ({:.1} s)",
        c.id,
        if c.pass { "case PASS" } else { "case FAIL" },
        c.wall_s
    );
}
