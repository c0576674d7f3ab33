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
