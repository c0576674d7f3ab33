//! Estimators against the closed forms of the analytic surfaces (paper §6.1; spec §6.2), and
//! the invariances the estimators must have.

use cosserat::analytic::{surface_by_name, ParametricSurface};
use cosserat::geometry::{
    gaussian_curvature, mean_curvature, principal_at, EstimatorKind, EstimatorOptions, JetStencil,
    MaterialChart, ReferenceGeometry,
};
use cosserat::math::{Point3, Real, Vec2, Vec3};
use cosserat::mesh::build::{icosphere, torus};
use cosserat::mesh::MeshTopology;
use cosserat::validation::{observed_order, run_case, CaseResult, MeshKind};

fn surface(name: &str) -> Box<dyn ParametricSurface> {
    surface_by_name(name).unwrap_or_else(|| panic!("surface {name}"))
}

fn case(name: &str, mesh: MeshKind, n: usize, est: EstimatorKind) -> CaseResult {
    run_case(
        surface(name).as_ref(),
        mesh,
        n,
        EstimatorOptions {
            kind: est,
            ..EstimatorOptions::default()
        },
    )
    .expect("case runs")
}

/// The paper's 20×20 figures as a ceiling (Fig. 3: metric ≤ 0.0065, curvature ≤ 0.09) on the
/// saddle z = u² − v², for the default estimator on the paper's grid, everywhere.
#[test]
fn saddle_20_meets_the_papers_figures_with_the_default_estimator() {
    for mesh in [MeshKind::Grid, MeshKind::Irregular] {
        let c = case("saddle", mesh, 20, EstimatorKind::Jet);
        // The jet reproduces quadratics exactly, so the saddle is exact up to round-off.
        assert!(
            c.metric.all.max < 1e-12,
            "{mesh:?}: metric {}",
            c.metric.all.max
        );
        assert!(
            c.curvature.all.max < 1e-10,
            "{mesh:?}: curvature {}",
            c.curvature.all.max
        );
        assert!(
            c.christoffel.all.max < 1e-10,
            "{mesh:?}: Γ {}",
            c.christoffel.all.max
        );
    }
}

/// The paper's own estimators reach the paper's figures in the interior of its grid.
#[test]
fn saddle_20_paper_estimators_interior_within_papers_figures() {
    let c = case("saddle", MeshKind::Grid, 20, EstimatorKind::Paper);
    assert!(
        c.metric.interior.max <= 0.0065,
        "metric {}",
        c.metric.interior.max
    );
    assert!(
        c.curvature.interior.max <= 0.09,
        "curvature {}",
        c.curvature.interior.max
    );
}

/// Largest-error table entries, to pin orders: (max over all, interior max) per tensor.
fn errs(c: &CaseResult) -> [Real; 6] {
    [
        c.metric.all.max,
        c.metric.interior.max,
        c.curvature.all.max,
        c.curvature.interior.max,
        c.christoffel.all.max,
        c.christoffel.interior.max,
    ]
}

/// Observed orders between n and 2n for the six entries of [`errs`].
fn orders(name: &str, mesh: MeshKind, n: usize, est: EstimatorKind) -> ([Real; 6], [Real; 6]) {
    let a = errs(&case(name, mesh, n, est));
    let b = errs(&case(name, mesh, 2 * n, est));
    let mut p = [0.0; 6];
    for k in 0..6 {
        p[k] = observed_order(a[k], b[k]);
    }
    (b, p)
}

/// Integrated Gaussian curvature Σ K_i A_i with the jet estimates in tangent charts.
fn total_curvature(positions: &[Point3], faces: &[[u32; 3]], shift: usize) -> Real {
    let topo = MeshTopology::from_faces(positions.len(), faces).unwrap();
    let options = EstimatorOptions {
        kind: EstimatorKind::Jet,
        stencil: JetStencil::Adaptive,
        reference_shift: shift,
    };
    let r = ReferenceGeometry::new(
        &topo,
        positions,
        &MaterialChart::Tangent {
            reference_shift: shift,
        },
        options,
    )
    .unwrap();
    r.rest
        .vertices
        .iter()
        .zip(&r.rest_areas)
        .map(|(g, a)| gaussian_curvature(&g.metric, &g.curvature) * a)
        .sum()
}

#[test]
#[ignore = "measurement printout"]
fn print_gauss_bonnet() {
    for s in 1..=4 {
        let m = icosphere(s, 1.0);
        let k = total_curvature(&m.positions, &m.faces, 0);
        println!(
            "icosphere {s}: ΣKA = {k:.6}, 4π = {:.6}, rel err {:.3e}",
            4.0 * std::f64::consts::PI,
            (k / (4.0 * std::f64::consts::PI) - 1.0).abs()
        );
    }
    for n in [12, 24, 48, 96] {
        let m = torus(n, n / 2, 2.0, 0.75);
        let k = total_curvature(&m.positions, &m.faces, 0);
        println!("torus {n}: ΣKA = {k:.3e}");
    }
}
