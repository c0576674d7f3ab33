//! `cosserat wrinkles`: the wrinkling study of issue #15 from
//! [`cosserat::experiments::wrinkle`]: tension wrinkling against the Cerda–Mahadevan scaling
//! (strain, length and thickness sweeps with fitted exponents and prefactor), shear wrinkling
//! (angle and wavelength against the shear), the coupling φ swept over its admissible range in
//! both, and the grid against an irregular mesh.
//!
//! Prints one line per solved case, then the fits; writes into `--out` (default
//! `runs/wrinkles`): `wrinkles.json` (every case with its measures and the fits), `wrinkles.csv`
//! (one row per case) and the plots `tension.png` (λ/λ_CM against each swept parameter),
//! `coupling.png` (wavelength and amplitude against r = φ/√(ζξ)), `asymmetry.png`,
//! `resolution.png` (λ/λ_CM of the base case against the mean edge, grid and irregular) and
//! `profiles.png` (the wrinkle profile across the centre for r = −0.8, 0, 0.8). `--json`
//! prints the JSON instead of the table. `--quick` runs a coarse, reduced study (edges of 2 cm,
//! fewer points) for smoke tests; its wavelengths are under-resolved and are not results.
//! `--bendability` runs the far-from-threshold study, `--starts` the multistability study
//! (one case from several seeded starts per mesh, ranked by their energy).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use cosserat::experiments::wrinkle::{
    lowest_energy, power_fit, study, study_cases, BendabilityPlan, PowerFit, SheetMesh, StartsPlan,
    StudyPlan, Sweep, Wrinkles,
};
use cosserat::forces::Membrane;
use serde_json::json;

use crate::output::atomic::write_atomic_bytes;
use crate::output::plot::{save_line_plot, PlotOptions, Series};

/// Arguments of `cosserat wrinkles`.
#[derive(clap::Args, Debug)]
pub struct WrinklesArgs {
    /// Print JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// A coarse, reduced study (edges of 2 cm): a smoke test, not results.
    #[arg(long)]
    pub quick: bool,
    /// Target edge length (m) of the meshes (default 0.01; `--quick`: 0.02).
    #[arg(long)]
    pub edge: Option<f64>,
    /// Where the stretching energy is evaluated: `faces` (the P1 faces, the default) or
    /// `jet` (the vertex strains of the jet, docs/method.md §3.6).
    #[arg(long, default_value = "faces", value_parser = ["faces", "jet"])]
    pub membrane: String,
    /// Run the far-from-threshold study instead: the strain sweep at W/t = 1000, 2000, 4000,
    /// each case on edges of λ_CM/11 (or `--edge`), with the wrinkled zone's length (hours at
    /// full size; with `--quick`: W/t = 1000 at ε = 0.09, 0.1, 0.12 on edges of λ_CM/6, a smoke
    /// test).
    #[arg(long)]
    pub bendability: bool,
    /// With `--bendability`: also on the irregular mesh (`irregular_rect`, seed 1).
    #[arg(long, requires = "bendability")]
    pub irregular: bool,
    /// With `--bendability`: the thicknesses t (m) to sweep, comma-separated (default
    /// 4e-4,2e-4,1e-4: W/t = 1000, 2000, 4000).
    #[arg(long, requires = "bendability", value_delimiter = ',')]
    pub thicknesses: Option<Vec<f64>>,
    /// With `--bendability`: the strains ε of each sweep, comma-separated (default
    /// 0.05,0.07,0.1,0.14,0.2).
    #[arg(long, requires = "bendability", value_delimiter = ',')]
    pub strains: Option<Vec<f64>>,
    /// Run the multistability study instead: the shear case (γ = 0.05) solved from several
    /// seeded starts on the grid and the irregular mesh at each edge, with each start's E_h
    /// and, per mesh, the lowest-energy minimum; writes `starts.json`/`.csv` (`--quick`: 2 cm
    /// edges, seeds 1 and 2, a smoke test).
    #[arg(long, conflicts_with_all = ["bendability", "edge"])]
    pub starts: bool,
    /// With `--starts`: the mesh edges (m), comma-separated (default 0.01,0.007).
    #[arg(long, requires = "starts", value_delimiter = ',')]
    pub edges: Option<Vec<f64>>,
    /// With `--starts`: the perturbation seeds, comma-separated (default 1,2,3).
    #[arg(long, requires = "starts", value_delimiter = ',')]
    pub seeds: Option<Vec<u64>>,
    /// Output folder.
    #[arg(long, default_value = "runs/wrinkles")]
    pub out: PathBuf,
}

/// The membrane of `--membrane`.
fn membrane(args: &WrinklesArgs) -> Membrane {
    if args.membrane == "jet" {
        Membrane::Jet { faces: 0.0 }
    } else {
        Membrane::Faces
    }
}

/// `--edge`, refused unless a length in m between 1e-4 and 0.1.
fn checked_edge(edge: f64) -> anyhow::Result<f64> {
    anyhow::ensure!(
        edge.is_finite() && edge > 1e-4 && edge <= 0.1,
        "--edge {edge}: must be a length in m between 1e-4 and 0.1 (e.g. 0.01)"
    );
    Ok(edge)
}

/// The plan of `args`.
fn plan(args: &WrinklesArgs) -> anyhow::Result<StudyPlan> {
    let edge = checked_edge(args.edge.unwrap_or(if args.quick { 0.02 } else { 0.01 }))?;
    let mut p = StudyPlan::standard(edge);
    p.stretch.membrane = membrane(args);
    p.shear.membrane = membrane(args);
    if args.quick {
        p.strains = vec![0.1, 0.2];
        p.lengths = vec![1.0];
        p.thicknesses = vec![4e-4];
        p.shears = vec![0.05];
        p.couplings = vec![0.0, 0.8];
        p.resolutions = vec![0.02];
    }
    Ok(p)
}

/// The fit of λ against a swept parameter (points that wrinkled only), with the expected
/// exponent.
struct Fit {
    sweep: &'static str,
    expected: f64,
    fit: Option<PowerFit>,
}

fn fits(sweeps: &[Sweep]) -> Vec<Fit> {
    let mut out = Vec::new();
    for (name, expected) in [("strain", -0.25), ("length", 0.5), ("thickness", 0.5)] {
        let Some(s) = sweeps
            .iter()
            .find(|s| s.name == name && s.loading == "stretch")
        else {
            continue;
        };
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter_map(|(v, _, r)| r.as_ref().ok().map(|w| (*v, w.wavelength)))
            .filter(|p| p.1.is_finite())
            .collect();
        let distinct = pts.iter().any(|p| p.0 != pts[0].0);
        out.push(Fit {
            sweep: name,
            expected,
            fit: (pts.len() >= 2 && distinct).then(|| power_fit(&pts)),
        });
    }
    out
}

/// One measure of a solved case: a count or a real (non-finite: no measure).
#[derive(Clone, Copy)]
enum Measure {
    Count(u64),
    Real(f64),
}

/// The names of [`measures`], the CSV's columns after `sweep,loading,value,mesh` (the JSON rows
/// use the same names, and add `edges_per_wavelength`).
const COLUMNS: [&str; 15] = [
    "vertices",
    "mean_edge_m",
    "wavelength_m",
    "reference_m",
    "zone_length_m",
    "zone_length_half_m",
    "zone_reference_m",
    "ratio",
    "crossings",
    "amplitude_m",
    "asymmetry",
    "angle_deg",
    "energy_j",
    "newton_iterations",
    "residual",
];

/// The measures of one solved case, in the order of [`COLUMNS`].
fn measures(w: &Wrinkles) -> [Measure; 15] {
    use Measure::{Count, Real};
    [
        Count(w.vertices as u64),
        Real(w.mean_edge),
        Real(w.wavelength),
        Real(w.reference),
        Real(w.zone_length),
        Real(w.zone_length_half),
        Real(w.zone_reference),
        Real(w.ratio()),
        Count(w.crossings as u64),
        Real(w.amplitude),
        Real(w.asymmetry),
        Real(w.angle_deg),
        Real(w.energy),
        Count(u64::from(w.iterations)),
        Real(w.residual),
    ]
}

fn row_json(w: &Wrinkles) -> serde_json::Value {
    let json = |m: Measure| match m {
        Measure::Count(n) => json!(n),
        Measure::Real(x) => json!(x.is_finite().then_some(x)),
    };
    let mut row: serde_json::Map<String, serde_json::Value> = COLUMNS
        .iter()
        .zip(measures(w))
        .map(|(k, m)| ((*k).to_string(), json(m)))
        .collect();
    row.insert(
        "edges_per_wavelength".into(),
        json(Measure::Real(w.edges_per_wavelength())),
    );
    serde_json::Value::Object(row)
}

/// Runs `cosserat wrinkles`.
///
/// # Errors
/// A bad `--edge`, or an output file that cannot be written.
pub fn run(args: &WrinklesArgs) -> anyhow::Result<()> {
    if args.bendability {
        return bendability(args);
    }
    if args.starts {
        return starts(args);
    }
    let plan = plan(args)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output folder {}", args.out.display()))?;
    if !args.json {
        println!(
            "{:<9} {:<8} {:>9} {:>7} {:>6} {:>10} {:>10} {:>6} {:>6} {:>5} {:>10} {:>7} {:>7} {:>5}",
            "sweep", "loading", "value", "verts", "edge", "λ (m)", "λ_ref (m)", "ratio",
            "e/λ", "zeros", "amp (m)", "asym", "angle", "iter"
        );
    }
    let quiet = args.json;
    let sweeps = study(&plan, |name, loading, value, _, r| {
        if quiet {
            return;
        }
        match r {
            Ok(w) => println!(
                "{name:<9} {loading:<8} {value:>9.3e} {:>7} {:>6.4} {:>10.4e} {:>10.4e} {:>6.3} {:>6.1} {:>5} {:>10.3e} {:>+7.3} {:>7.1} {:>5}",
                w.vertices,
                w.mean_edge,
                w.wavelength,
                w.reference,
                w.ratio(),
                w.edges_per_wavelength(),
                w.crossings,
                w.amplitude,
                w.asymmetry,
                w.angle_deg,
                w.iterations
            ),
            Err(e) => println!("{name:<9} {loading:<8} {value:>9.3e} failed: {e}"),
        }
    });
    let fits = fits(&sweeps);
    // Prefactor: the mean λ/λ_CM over every tension case that wrinkled.
    let ratios: Vec<f64> = sweeps
        .iter()
        .filter(|s| s.loading == "stretch" && !s.name.starts_with("resolution"))
        .flat_map(|s| s.points.iter())
        .filter_map(|(_, _, r)| r.as_ref().ok().map(Wrinkles::ratio))
        .filter(|x| x.is_finite())
        .collect();
    let prefactor = (!ratios.is_empty()).then(|| ratios.iter().sum::<f64>() / ratios.len() as f64);
    let doc = json!({
        "edge_m": plan.stretch.edge,
        "quick": args.quick,
        "membrane": plan.stretch.membrane.name(),
        "poisson": cosserat::experiments::wrinkle::POISSON,
        "prefactor_mean_ratio": prefactor,
        "fits": fits.iter().map(|f| json!({
            "sweep": f.sweep,
            "expected_exponent": f.expected,
            "exponent": f.fit.map(|p| p.exponent),
            "prefactor": f.fit.map(|p| p.prefactor),
            "r2": f.fit.map(|p| p.r2),
        })).collect::<Vec<_>>(),
        "sweeps": sweeps.iter().map(|s| json!({
            "sweep": s.name,
            "loading": s.loading,
            "points": s.points.iter().map(|(v, c, r)| json!({
                "value": v,
                "mesh": c.mesh.name(),
                "length_m": c.length,
                "width_m": c.width,
                "thickness_m": c.thickness,
                "coupling_r": c.coupling,
                "result": match r { Ok(w) => row_json(w), Err(e) => json!({ "error": e }) },
            })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&doc)?;
    write_atomic_bytes(&args.out.join("wrinkles.json"), text.as_bytes())?;
    write_atomic_bytes(&args.out.join("wrinkles.csv"), csv(&sweeps).as_bytes())?;
    plots(args, &sweeps)?;
    if args.json {
        println!("{text}");
    } else {
        for f in &fits {
            match f.fit {
                Some(p) => println!(
                    "fit λ ∝ {}^p: p = {:+.3} (expected {:+.3}, {:+.1} %), R² = {:.4}",
                    f.sweep,
                    p.exponent,
                    f.expected,
                    100.0 * (p.exponent / f.expected - 1.0),
                    p.r2
                ),
                None => println!("fit λ ∝ {}^p: too few wrinkled points", f.sweep),
            }
        }
        if let Some(r) = prefactor {
            println!("prefactor: mean λ/λ_CM over the tension cases = {r:.3}");
        }
        println!("wrote {}", args.out.display());
    }
    Ok(())
}

fn csv(sweeps: &[Sweep]) -> String {
    let mut s = format!("sweep,loading,value,mesh,{}\n", COLUMNS.join(","));
    for sw in sweeps {
        for (v, c, r) in &sw.points {
            let _ = write!(s, "{},{},{v},{}", sw.name, sw.loading, c.mesh.name());
            push_measures(&mut s, r);
        }
    }
    s
}

/// Appends `,` and the [`COLUMNS`] of `r` (empty fields for a failed solve) and a newline.
fn push_measures(s: &mut String, r: &Result<Wrinkles, String>) {
    match r {
        Ok(w) => {
            for m in measures(w) {
                let _ = match m {
                    Measure::Count(n) => write!(s, ",{n}"),
                    Measure::Real(x) => write!(s, ",{x}"),
                };
            }
        }
        Err(_) => s.push_str(&",".repeat(COLUMNS.len())),
    }
    s.push('\n');
}

const COLORS: [[u8; 3]; 4] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [148, 103, 189],
];

fn plots(args: &WrinklesArgs, sweeps: &[Sweep]) -> anyhow::Result<()> {
    let points = |name: &str, loading: &str, f: &dyn Fn(f64, &Wrinkles) -> (f64, f64)| {
        sweeps
            .iter()
            .find(|s| s.name == name && s.loading == loading)
            .map(|s| {
                s.points
                    .iter()
                    .filter_map(|(v, _, r)| r.as_ref().ok().map(|w| f(*v, w)))
                    .collect::<Vec<_>>()
            })
            .unwrap_or_default()
    };
    // λ/λ_CM against the swept parameter, each normalised by its base value (so that the
    // three sweeps share one axis): flat lines mean the scaling law's exponent.
    let norm = |name: &str, base: f64| points(name, "stretch", &|v, w| (v / base, w.ratio()));
    let strain = norm("strain", 0.1);
    let length = norm("length", 1.0);
    let thick = norm("thickness", 4e-4);
    save_line_plot(
        &args.out.join("tension.png"),
        &[
            Series::new("strain ε / 0.1", &strain, COLORS[0]),
            Series::new("length L / 1 m", &length, COLORS[1]),
            Series::new("thickness t / 0.4 mm", &thick, COLORS[2]),
        ],
        &PlotOptions::new(
            "Tension wrinkling: measured λ over Cerda–Mahadevan λ_CM",
            "swept parameter / its base value",
            "λ / λ_CM",
            (800, 500),
        ),
    )?;
    let rel = |loading: &str, f: &dyn Fn(&Wrinkles) -> f64| {
        let pts = points("coupling", loading, &|v, w| (v, f(w)));
        let base = pts.iter().find(|p| p.0 == 0.0).map_or(1.0, |p| p.1);
        pts.iter().map(|&(r, y)| (r, y / base)).collect::<Vec<_>>()
    };
    let lam_s = rel("stretch", &|w| w.wavelength);
    let amp_s = rel("stretch", &|w| w.amplitude);
    let lam_h = rel("shear", &|w| w.wavelength);
    let amp_h = rel("shear", &|w| w.amplitude);
    save_line_plot(
        &args.out.join("coupling.png"),
        &[
            Series::new("tension: λ / λ(φ=0)", &lam_s, COLORS[0]),
            Series::new("tension: amplitude / amplitude(φ=0)", &amp_s, COLORS[1]),
            Series::new("shear: λ / λ(φ=0)", &lam_h, COLORS[2]),
            Series::new("shear: amplitude / amplitude(φ=0)", &amp_h, COLORS[3]),
        ],
        &PlotOptions::new(
            "The wrinkling factor φ: wavelength and amplitude",
            "r = φ / √(ζξ)",
            "relative to φ = 0",
            (800, 500),
        ),
    )?;
    // The resolution sweep: λ/λ_CM against the mean edge, grid and irregular.
    let grid = points("resolution", "stretch", &|_, w| (w.mean_edge, w.ratio()));
    let irregular = points("resolution-irregular", "stretch", &|_, w| {
        (w.mean_edge, w.ratio())
    });
    save_line_plot(
        &args.out.join("resolution.png"),
        &[
            Series::new("grid", &grid, COLORS[0]),
            Series::new("irregular", &irregular, COLORS[1]),
        ],
        &PlotOptions::new(
            "Tension wrinkling, base case: λ / λ_CM against the mesh",
            "mean edge (m)",
            "λ / λ_CM",
            (800, 500),
        ),
    )?;
    let asym_s = points("coupling", "stretch", &|v, w| (v, w.asymmetry));
    let asym_h = points("coupling", "shear", &|v, w| (v, w.asymmetry));
    save_line_plot(
        &args.out.join("asymmetry.png"),
        &[
            Series::new("tension", &asym_s, COLORS[0]),
            Series::new("shear", &asym_h, COLORS[2]),
        ],
        &PlotOptions::new(
            "The wrinkling factor φ: up–down asymmetry (max z + min z)/(max z − min z)",
            "r = φ / √(ζξ)",
            "asymmetry",
            (800, 500),
        ),
    )?;
    let profiles: Vec<(String, Vec<(f64, f64)>)> = sweeps
        .iter()
        .filter(|s| s.name == "coupling" && s.loading == "stretch")
        .flat_map(|s| s.points.iter())
        .filter(|(v, _, _)| [-0.8, 0.0, 0.8].contains(v))
        .filter_map(|(v, _, r)| {
            r.as_ref().ok().map(|w| {
                (
                    format!("r = {v:+.1}"),
                    w.profile.iter().map(|p| (p[0], 1e3 * p[1])).collect(),
                )
            })
        })
        .collect();
    let series: Vec<Series<'_>> = profiles
        .iter()
        .enumerate()
        .map(|(k, (l, p))| Series::new(l, p, COLORS[k % COLORS.len()]))
        .collect();
    save_line_plot(
        &args.out.join("profiles.png"),
        &series,
        &PlotOptions::new(
            "Tension wrinkles across the centre line X = L/2",
            "Y (m)",
            "z (mm)",
            (800, 500),
        ),
    )?;
    Ok(())
}

/// One strain sweep of the bendability study: its thickness and mesh, and the fits of
/// λ ∝ εᵖ and of the zone-corrected λ (L / L_w)^½ ∝ εᵖ (L_w from the 10 % and from the 50 %
/// level) over the cases that wrinkled.
struct BendabilityFit {
    thickness: f64,
    mesh: &'static str,
    /// (ε, λ/λ_CM, λ/λ_CM(L_w), λ/λ_CM(L_w from the 50 % level)) per wrinkled case.
    points: Vec<(f64, f64, f64, f64)>,
    fit: Option<PowerFit>,
    zone_fit: Option<PowerFit>,
    zone_half_fit: Option<PowerFit>,
}

fn bendability_fits(sweeps: &[Sweep]) -> Vec<BendabilityFit> {
    let mut out: Vec<BendabilityFit> = Vec::new();
    for (e, c, r) in sweeps.iter().flat_map(|s| s.points.iter()) {
        let pos = out
            .iter()
            .position(|f| f.thickness == c.thickness && f.mesh == c.mesh.name());
        let k = pos.unwrap_or_else(|| {
            out.push(BendabilityFit {
                thickness: c.thickness,
                mesh: c.mesh.name(),
                points: Vec::new(),
                fit: None,
                zone_fit: None,
                zone_half_fit: None,
            });
            out.len() - 1
        });
        if let Ok(w) = r {
            let zone = w.wavelength / w.zone_reference;
            let half = zone * (w.zone_length_half / w.zone_length).sqrt().recip();
            if w.wavelength.is_finite() && zone.is_finite() && half.is_finite() {
                out[k].points.push((*e, w.ratio(), zone, half));
            }
        }
    }
    for f in &mut out {
        let distinct = f.points.iter().any(|p| p.0 != f.points[0].0);
        if f.points.len() >= 2 && distinct {
            // λ/λ_CM ∝ ε^(p + ¼): fit λ itself through λ_CM's ε^(−¼).
            let fit = |ratio: fn(&(f64, f64, f64, f64)) -> f64| {
                let pts: Vec<(f64, f64)> = f
                    .points
                    .iter()
                    .map(|p| (p.0, ratio(p) * p.0.powf(-0.25)))
                    .collect();
                Some(power_fit(&pts))
            };
            let (lam, zone, half) = (fit(|p| p.1), fit(|p| p.2), fit(|p| p.3));
            (f.fit, f.zone_fit, f.zone_half_fit) = (lam, zone, half);
        }
    }
    out
}

/// `cosserat wrinkles --bendability`: the far-from-threshold study
/// ([`BendabilityPlan`]); writes `bendability.json`, `bendability.csv` and `bendability.png`.
fn bendability(args: &WrinklesArgs) -> anyhow::Result<()> {
    let mut plan = BendabilityPlan::standard(membrane(args));
    if args.irregular {
        plan.meshes.push(SheetMesh::Irregular(1));
    }
    if args.quick {
        plan.thicknesses = vec![4e-4];
        plan.strains = vec![0.09, 0.1, 0.12];
        plan.edges_per_reference = 6.0;
    }
    if let Some(t) = &args.thicknesses {
        anyhow::ensure!(
            !t.is_empty() && t.iter().all(|t| t.is_finite() && *t > 1e-6 && *t < 0.04),
            "--thicknesses {t:?}: each must be a thickness in m between 1e-6 and 0.04 (e.g. 2e-4)"
        );
        plan.thicknesses.clone_from(t);
    }
    if let Some(e) = &args.strains {
        anyhow::ensure!(
            !e.is_empty() && e.iter().all(|e| e.is_finite() && *e > 0.0 && *e < 1.0),
            "--strains {e:?}: each must be a strain between 0 and 1 (e.g. 0.1)"
        );
        plan.strains.clone_from(e);
    }
    let fixed_edge = args.edge.map(checked_edge).transpose()?;
    // `--edge`: every case on that edge instead of its λ_CM / 11.
    let cases: Vec<_> = plan
        .cases()
        .into_iter()
        .map(|(n, l, v, mut c)| {
            if let Some(edge) = fixed_edge {
                c.edge = edge;
            }
            (n, l, v, c)
        })
        .collect();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output folder {}", args.out.display()))?;
    let quiet = args.json;
    if !quiet {
        println!(
            "{:>8} {:<9} {:>5} {:>7} {:>7} {:>10} {:>6} {:>5} {:>5} {:>8} {:>8} {:>9} {:>10} {:>5}",
            "t (m)",
            "mesh",
            "ε",
            "verts",
            "edge",
            "λ (m)",
            "λ/λCM",
            "e/λ",
            "zeros",
            "L_w (m)",
            "L_w½ (m)",
            "λ/λCM(Lw)",
            "amp (m)",
            "iter"
        );
    }
    let sweeps = study_cases(cases, |_, _, e, c, r| {
        if quiet {
            return;
        }
        match r {
            Ok(w) => println!(
                "{:>8.1e} {:<9} {e:>5.2} {:>7} {:>7.5} {:>10.4e} {:>6.3} {:>5.1} {:>5} {:>8.3} {:>8.3} {:>9.3} {:>10.3e} {:>5}",
                c.thickness,
                c.mesh.name(),
                w.vertices,
                w.mean_edge,
                w.wavelength,
                w.ratio(),
                w.edges_per_wavelength(),
                w.crossings,
                w.zone_length,
                w.zone_length_half,
                w.wavelength / w.zone_reference,
                w.amplitude,
                w.iterations
            ),
            Err(err) => println!(
                "{:>8.1e} {:<9} {e:>5.2} failed: {err}",
                c.thickness,
                c.mesh.name()
            ),
        }
    });
    let fits = bendability_fits(&sweeps);
    let doc = json!({
        "membrane": plan.base.membrane.name(),
        "quick": args.quick,
        "edges_per_reference": fixed_edge.is_none().then_some(plan.edges_per_reference),
        "fixed_edge_m": fixed_edge,
        "width_m": plan.base.width,
        "length_m": plan.base.length,
        "fits": fits.iter().map(|f| json!({
            "thickness_m": f.thickness,
            "width_over_thickness": plan.base.width / f.thickness,
            "mesh": f.mesh,
            "expected_exponent": -0.25,
            "exponent": f.fit.map(|p| p.exponent),
            "r2": f.fit.map(|p| p.r2),
            "zone_exponent": f.zone_fit.map(|p| p.exponent),
            "zone_r2": f.zone_fit.map(|p| p.r2),
            "mean_ratio": mean(f.points.iter().map(|p| p.1)),
            "mean_zone_ratio": mean(f.points.iter().map(|p| p.2)),
            "zone_half_exponent": f.zone_half_fit.map(|p| p.exponent),
            "mean_zone_half_ratio": mean(f.points.iter().map(|p| p.3)),
        })).collect::<Vec<_>>(),
        "cases": sweeps.iter().flat_map(|s| s.points.iter()).map(|(e, c, r)| json!({
            "strain": e,
            "thickness_m": c.thickness,
            "mesh": c.mesh.name(),
            "edge_m": c.edge,
            "result": match r { Ok(w) => row_json(w), Err(err) => json!({ "error": err }) },
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&doc)?;
    write_atomic_bytes(&args.out.join("bendability.json"), text.as_bytes())?;
    write_atomic_bytes(&args.out.join("bendability.csv"), csv(&sweeps).as_bytes())?;
    let labels: Vec<(String, Vec<(f64, f64)>)> = fits
        .iter()
        .flat_map(|f| {
            let wt = plan.base.width / f.thickness;
            [
                (
                    format!("W/t = {wt:.0} ({}): λ / λ_CM", f.mesh),
                    f.points.iter().map(|p| (p.0, p.1)).collect(),
                ),
                (
                    format!("W/t = {wt:.0} ({}): λ / λ_CM(L_w)", f.mesh),
                    f.points.iter().map(|p| (p.0, p.2)).collect(),
                ),
            ]
        })
        .collect();
    let palette: [[u8; 3]; 8] = [
        COLORS[0],
        [158, 202, 225],
        COLORS[1],
        [252, 146, 114],
        COLORS[2],
        [161, 217, 155],
        COLORS[3],
        [188, 189, 220],
    ];
    let series: Vec<Series<'_>> = labels
        .iter()
        .enumerate()
        .map(|(k, (l, p))| Series::new(l, p, palette[k % palette.len()]))
        .collect();
    save_line_plot(
        &args.out.join("bendability.png"),
        &series,
        &PlotOptions::new(
            "Tension wrinkles far from threshold: λ over Cerda–Mahadevan, with L and with the wrinkled zone L_w",
            "strain ε",
            "λ / λ_CM",
            (900, 560),
        ),
    )?;
    if args.json {
        println!("{text}");
    } else {
        for f in &fits {
            let wt = plan.base.width / f.thickness;
            match (f.fit, f.zone_fit, f.zone_half_fit) {
                (Some(p), Some(z), Some(h)) => println!(
                    "W/t = {wt:.0} ({}): λ ∝ ε^{:+.3} (expected −0.25, {:+.1} %), mean λ/λ_CM = {:.3}; with L_w: ε^{:+.3} ({:+.1} %), mean λ/λ_CM(L_w) = {:.3}; with L_w of the 50 % level: ε^{:+.3} ({:+.1} %), mean {:.3}",
                    f.mesh,
                    p.exponent,
                    100.0 * (p.exponent / -0.25 - 1.0),
                    mean(f.points.iter().map(|p| p.1)).unwrap_or(f64::NAN),
                    z.exponent,
                    100.0 * (z.exponent / -0.25 - 1.0),
                    mean(f.points.iter().map(|p| p.2)).unwrap_or(f64::NAN),
                    h.exponent,
                    100.0 * (h.exponent / -0.25 - 1.0),
                    mean(f.points.iter().map(|p| p.3)).unwrap_or(f64::NAN),
                ),
                _ => println!("W/t = {wt:.0} ({}): too few wrinkled points", f.mesh),
            }
        }
        println!("wrote {}", args.out.display());
    }
    Ok(())
}

fn mean(xs: impl Iterator<Item = f64>) -> Option<f64> {
    let v: Vec<f64> = xs.collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// `cosserat wrinkles --starts`: the cases of [`StartsPlan::shear`] (or `--edges`, `--seeds`),
/// one line per start, then per edge the lowest-energy minimum of each mesh and their λ apart.
fn starts(args: &WrinklesArgs) -> anyhow::Result<()> {
    let mut plan = StartsPlan::shear(membrane(args));
    if args.quick {
        plan.edges = vec![0.02];
        plan.seeds = vec![1, 2];
    }
    if let Some(e) = &args.edges {
        anyhow::ensure!(
            !e.is_empty(),
            "--edges: give at least one edge in m (e.g. 0.01)"
        );
        plan.edges = e
            .iter()
            .map(|&e| {
                checked_edge(e).map_err(|_| {
                    anyhow::anyhow!(
                        "--edges {e}: each must be a length in m between 1e-4 and 0.1 (e.g. 0.01,0.007)"
                    )
                })
            })
            .collect::<anyhow::Result<_>>()?;
    }
    if let Some(s) = &args.seeds {
        anyhow::ensure!(
            !s.is_empty(),
            "--seeds: give at least one seed (e.g. 1,2,3)"
        );
        plan.seeds.clone_from(s);
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output folder {}", args.out.display()))?;
    let quiet = args.json;
    if !quiet {
        println!(
            "{:>7} {:<9} {:>5} {:>7} {:>7} {:>10} {:>5} {:>10} {:>6} {:>21} {:>5}",
            "edge",
            "mesh",
            "seed",
            "verts",
            "e/λ",
            "λ (m)",
            "zeros",
            "amp (m)",
            "angle",
            "E_h (J)",
            "iter"
        );
    }
    let sweeps = study_cases(plan.cases(), |_, _, edge, c, r| {
        if quiet {
            return;
        }
        match r {
            Ok(w) => println!(
                "{edge:>7.4} {:<9} {:>5} {:>7} {:>7.1} {:>10.4e} {:>5} {:>10.3e} {:>6.1} {:>21.15e} {:>5}",
                c.mesh.name(),
                c.seed,
                w.vertices,
                w.edges_per_wavelength(),
                w.wavelength,
                w.crossings,
                w.amplitude,
                w.angle_deg,
                w.energy,
                w.iterations
            ),
            Err(e) => println!("{edge:>7.4} {:<9} {:>5} failed: {e}", c.mesh.name(), c.seed),
        }
    });
    let points: Vec<&(f64, _, Result<Wrinkles, String>)> =
        sweeps.iter().flat_map(|s| s.points.iter()).collect();
    // Per edge and mesh, the start of least energy.
    let mut summary = Vec::new();
    let mut lines = Vec::new();
    for &edge in &plan.edges {
        let best = |mesh: &str| {
            let of: Vec<_> = points
                .iter()
                .filter(|(e, c, _)| *e == edge && c.mesh.name() == mesh)
                .collect();
            lowest_energy(of.iter().map(|(_, _, r)| r)).map(|k| {
                let (_, c, r) = of[k];
                (
                    c.seed,
                    r.as_ref().expect("lowest_energy picks a solved start"),
                )
            })
        };
        let (grid, irregular) = (best("grid"), best("irregular"));
        let apart = match (grid, irregular) {
            (Some((_, g)), Some((_, i))) => i.wavelength / g.wavelength - 1.0,
            _ => f64::NAN,
        };
        let side = |b: Option<(u64, &Wrinkles)>| match b {
            Some((seed, w)) => json!({
                "seed": seed,
                "wavelength_m": w.wavelength.is_finite().then_some(w.wavelength),
                "crossings": w.crossings,
                "energy_j": w.energy,
            }),
            None => serde_json::Value::Null,
        };
        summary.push(json!({
            "edge_m": edge,
            "grid": side(grid),
            "irregular": side(irregular),
            "wavelength_apart": apart.is_finite().then_some(apart),
        }));
        let show = |b: Option<(u64, &Wrinkles)>| match b {
            Some((seed, w)) => format!(
                "λ = {:.4} m, {} crossings (seed {seed})",
                w.wavelength, w.crossings
            ),
            None => "no start solved".into(),
        };
        lines.push(format!(
            "edge {edge}: lowest energy on the grid {}, on the irregular mesh {}; λ apart {:+.1} %",
            show(grid),
            show(irregular),
            100.0 * apart
        ));
    }
    let mut csv = format!("edge_m,mesh,seed,{}\n", COLUMNS.join(","));
    for (edge, c, r) in &points {
        let _ = write!(csv, "{edge},{},{}", c.mesh.name(), c.seed);
        push_measures(&mut csv, r);
    }
    let doc = json!({
        "membrane": plan.base.membrane.name(),
        "quick": args.quick,
        "loading": plan.base.loading.name(),
        "shear": match plan.base.loading {
            cosserat::experiments::wrinkle::Loading::Shear { shear } => Some(shear),
            cosserat::experiments::wrinkle::Loading::Stretch { .. } => None,
        },
        "irregular_seed": plan.irregular_seed,
        "lowest": summary,
        "starts": points.iter().map(|(edge, c, r)| json!({
            "edge_m": edge,
            "mesh": c.mesh.name(),
            "seed": c.seed,
            "result": match r { Ok(w) => row_json(w), Err(e) => json!({ "error": e }) },
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&doc)?;
    write_atomic_bytes(&args.out.join("starts.json"), text.as_bytes())?;
    write_atomic_bytes(&args.out.join("starts.csv"), csv.as_bytes())?;
    if args.json {
        println!("{text}");
    } else {
        for l in &lines {
            println!("{l}");
        }
        println!("wrote {}", args.out.display());
    }
    Ok(())
}
