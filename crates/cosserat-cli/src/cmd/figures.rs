//! The paper's figures that come from the estimators (Figs 4 and 5), rendered as PNG panels with
//! colour legends; shared by `cosserat validate --out` and `cosserat paper`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use cosserat::analytic::surface_by_name;
use cosserat::geometry::EstimatorOptions;
use cosserat::material::CosseratMaterial;
use cosserat::math::Point3;
use cosserat::validation::{covariant_case, energy_case, MeshKind};

use crate::output::render::{
    render_mesh, save_png, side_by_side, Camera, ColorMap, FieldStyle, RenderOptions,
};

/// A camera looking along the mean normal of the faces, tilted so that relief shows.
pub fn camera_for(positions: &[Point3], faces: &[[u32; 3]]) -> (Vec<[f64; 3]>, Camera) {
    let mut n = [0.0f64; 3];
    for f in faces {
        let [a, b, d] = f.map(|v| positions[v as usize]);
        let fnrm = (b - a).cross(&(d - a));
        for k in 0..3 {
            n[k] += fnrm[k];
        }
    }
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt().max(1e-300);
    let view = [n[0] / len - 0.25, n[1] / len - 0.35, n[2] / len + 0.1];
    let pos: Vec<[f64; 3]> = positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let camera = Camera::fit(&pos, view);
    (pos, camera)
}

fn panel(
    positions: &[Point3],
    faces: &[[u32; 3]],
    field: &[f64],
    name: &str,
    title: String,
) -> image::RgbImage {
    let (pos, camera) = camera_for(positions, faces);
    let style = FieldStyle::new(name.to_string(), ColorMap::Magma);
    let opts = RenderOptions::sized(480, 360).with_title(title);
    render_mesh(&pos, faces, Some((field, &style)), &camera, &opts)
}

/// Fig. 4: energy density of a plane deformed into a paraboloid and into the saddle, stretching
/// and bending contributions side by side (paper set a: ζ = 0.1, ξ = 1e-4, φ = 1e-6).
/// Returns the written files and a Markdown table of the total energies.
///
/// # Errors
/// Estimator or write errors.
pub fn energy_maps(dir: &Path, segments: usize) -> anyhow::Result<(Vec<PathBuf>, String)> {
    let material = CosseratMaterial::paper_set_a();
    let mut files = Vec::new();
    let mut table = String::from(
        "| surface | stretching energy (J) | bending energy (J) | coupling energy (J) |\n|---|---|---|---|\n",
    );
    for name in ["paraboloid", "saddle"] {
        let s = surface_by_name(name).context("surface")?;
        let e = energy_case(s.as_ref(), MeshKind::Grid, segments, &material)?;
        let panels = [
            panel(
                &e.positions,
                &e.faces,
                &e.stretch,
                "stretching W (J/m2)",
                format!("{name} n={segments}: stretching"),
            ),
            panel(
                &e.positions,
                &e.faces,
                &e.bend,
                "bending W (J/m2)",
                format!("{name} n={segments}: bending"),
            ),
        ];
        let img = side_by_side(
            &panels,
            &["(a) metric term eps", "(b) curvature term kappa"],
        );
        let path = dir.join(format!("fig4_energy_{name}.png"));
        save_png(&img, &path)?;
        files.push(path);
        table += &format!(
            "| {name} | {:.4e} | {:.4e} | {:.4e} |\n",
            e.totals.stretch, e.totals.bend, e.totals.coupling
        );
    }
    Ok((files, table))
}

/// Fig. 5: the scalar Σ |M^βα|_γ| (8 terms) on the saddle and on the flat-then-parabola surface,
/// estimated (default estimators) beside the closed form.
///
/// # Errors
/// Estimator or write errors.
pub fn covariant_maps(dir: &Path, segments: usize) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for name in ["saddle", "flat-then-parabola"] {
        let s = surface_by_name(name).context("surface")?;
        let c = covariant_case(
            s.as_ref(),
            MeshKind::Grid,
            segments,
            EstimatorOptions::default(),
        )?;
        let panels = [
            panel(
                &c.positions,
                &c.faces,
                &c.estimated_sum,
                "sum |M^ba|_g|",
                format!("{name} n={segments}: estimated"),
            ),
            panel(
                &c.positions,
                &c.faces,
                &c.exact_sum,
                "sum |M^ba|_g|",
                format!("{name} n={segments}: closed form"),
            ),
        ];
        let img = side_by_side(&panels, &["estimated (jet)", "exact"]);
        let path = dir.join(format!("fig5_covariant_{name}.png"));
        save_png(&img, &path)?;
        files.push(path);
    }
    Ok(files)
}
