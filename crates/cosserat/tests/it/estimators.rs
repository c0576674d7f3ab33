//! Estimators against the closed forms of the analytic surfaces (paper §6.1; spec §6.2), and
//! the invariances the estimators must have.

use cosserat::analytic::{surface_by_name, ParametricSurface};
use cosserat::geometry::{
    gaussian_curvature, mean_curvature, principal_at, EstimatorKind, EstimatorOptions, HessianRule,
    JetOrder, JetStencil, MaterialChart, ReferenceGeometry,
};
use cosserat::math::{Point3, Real, Vec3};
use cosserat::mesh::build::{icosphere, torus};
use cosserat::mesh::MeshTopology;
use cosserat::validation::{covariant_case, observed_order, run_case, CaseResult, MeshKind};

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
            hessian: HessianRule::Jet,
            ..EstimatorOptions::default()
        },
    )
    .expect("case runs")
}

/// [`case`] with the dual-cell operator (the simulation's default).
fn dual_case(name: &str, mesh: MeshKind, n: usize) -> CaseResult {
    run_case(
        surface(name).as_ref(),
        mesh,
        n,
        EstimatorOptions {
            hessian: HessianRule::DualCell,
            ..EstimatorOptions::default()
        },
    )
    .expect("case runs")
}

/// The paper's 20×20 figures as a ceiling (Fig. 3: metric ≤ 0.0065, curvature ≤ 0.09) on the
/// saddle z = u² − v², for the point jet on the paper's grid, everywhere.
#[test]
fn saddle_20_meets_the_papers_figures_with_the_point_jet() {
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

/// The paper's estimators as written do not reach the paper's Fig. 3 figures on the saddle
/// z = u² − v²: the reference-edge basis is a one-sided difference, so a_αβ carries an O(h) error
/// of about 4|u|h (measured 0.33 in the interior at n = 20). Pinned, so that a change that made
/// the "paper" set silently more accurate than the paper's method would be noticed.
#[test]
fn saddle_20_paper_estimators_as_written() {
    let c = case("saddle", MeshKind::Grid, 20, EstimatorKind::Paper);
    assert!(
        (c.metric.interior.max - 0.33).abs() < 0.01,
        "metric {}",
        c.metric.interior.max
    );
    assert!(
        c.curvature.interior.max > 0.09 && c.curvature.interior.max < 0.2,
        "curvature {}",
        c.curvature.interior.max
    );
    assert!(
        c.curvature.boundary.max > 0.3,
        "boundary curvature {}",
        c.curvature.boundary.max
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

/// The six entries of [`errs`] at `fine` and their observed orders from `coarse` to `fine`
/// (`fine / coarse` a power of two), per doubling of n.
fn orders(
    name: &str,
    mesh: MeshKind,
    [coarse, fine]: [usize; 2],
    est: EstimatorKind,
) -> ([Real; 6], [Real; 6]) {
    let a = errs(&case(name, mesh, coarse, est));
    let b = errs(&case(name, mesh, fine, est));
    let doublings = (fine / coarse).ilog2() as Real;
    let mut p = [0.0; 6];
    for k in 0..6 {
        p[k] = observed_order(a[k], b[k]) / doublings;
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
        ..EstimatorOptions::default()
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

/// The dual-cell operator as a pointwise estimator (it is a cell average: exact for the second
/// derivatives of a quadratic, but its tangents are the cell's mean, so a_αβ and b_αβ are O(h)
/// at boundary vertices and on irregular meshes). Measured max errors (metric / curvature,
/// interior), n = 20 → 40 → 80: grid sphere 4.2e-3 → 1.1e-3 → 2.6e-4 / 3.3e-3 → 8.3e-4 →
/// 2.1e-4; irregular sphere 2.9e-2 → 1.7e-2 → 1.2e-2 / 2.4e-2 → 1.5e-2 → 9.6e-3; saddle
/// interior on the grid exact (≤ 2e-13).
#[test]
fn dual_cell_orders() {
    for mesh in [MeshKind::Grid, MeshKind::Irregular] {
        let e = errs(&dual_case("saddle", mesh, 20));
        if mesh == MeshKind::Grid {
            // Symmetric cells: the cell mean of a linear gradient is its value at the vertex.
            assert!(e[1] < 1e-12 && e[3] < 1e-12, "saddle grid interior {e:?}");
        }
    }
    for name in ["sphere", "torus", "cylinder"] {
        let fine = errs(&dual_case(name, MeshKind::Grid, 80));
        let coarse = errs(&dual_case(name, MeshKind::Grid, 40));
        let p: Vec<Real> = (0..6).map(|k| observed_order(coarse[k], fine[k])).collect();
        assert!(
            p[1] > 1.9 && p[3] > 1.9,
            "{name} grid interior orders {p:?}"
        );
        assert!(
            p[0] > 0.9 && p[2] > 0.9,
            "{name} grid boundary orders {p:?}"
        );
        let fine = errs(&dual_case(name, MeshKind::Irregular, 80));
        let coarse = errs(&dual_case(name, MeshKind::Irregular, 20));
        let p: Vec<Real> = (0..6)
            .map(|k| observed_order(coarse[k], fine[k]) / 2.0)
            .collect();
        assert!(p[1] > 0.5 && p[3] > 0.5, "{name} irregular orders {p:?}");
    }
}

#[test]
fn jet_is_exact_on_quadratic_surfaces() {
    for name in ["plane", "saddle", "paraboloid", "flat-then-parabola"] {
        for mesh in [MeshKind::Grid, MeshKind::Irregular] {
            for n in [10, 40] {
                let e = errs(&case(name, mesh, n, EstimatorKind::Jet));
                assert!(e.iter().all(|&x| x < 1e-11), "{name} {mesh:?} {n}: {e:?}");
            }
        }
    }
}

/// Orders of the jet on the paper's grid, measured 40 → 80 (see the closing note's table):
/// a_αβ O(h²) everywhere; b_αβ O(h²) in the interior and O(h) at the boundary; Γ O(h) at the
/// boundary (it is a second derivative fitted one-sidedly there).
#[test]
fn jet_orders_on_the_grid() {
    for name in ["sphere", "torus", "cylinder"] {
        let (fine, p) = orders(name, MeshKind::Grid, [40, 80], EstimatorKind::Jet);
        assert!(p[0] > 1.9, "{name}: metric order {p:?}");
        assert!(p[3] > 1.9, "{name}: interior curvature order {p:?}");
        assert!(p[2] > 0.9, "{name}: curvature order {p:?}");
        assert!(p[4] > 0.9, "{name}: Christoffel order {p:?}");
        // Measured at n = 80 (two-ring stencils): sphere 2.6e-3 / 1.7e-2 / 3.5e-2, torus
        // 7.7e-3 / 8.8e-3 / 4.7e-2, cylinder 5.8e-4 / 3.6e-4 / 2.5e-2 (metric / curvature / Γ).
        assert!(
            fine[0] < 9e-3 && fine[2] < 2e-2 && fine[4] < 5e-2,
            "{name}: {fine:?}"
        );
    }
}

/// On the irregular meshes (a new random triangulation at every n, so orders are taken over
/// 20 → 80): a_αβ O(h²), b_αβ and Γ O(h).
#[test]
fn jet_orders_on_irregular_meshes() {
    for name in ["sphere", "torus", "cylinder"] {
        let (b, p) = orders(name, MeshKind::Irregular, [20, 80], EstimatorKind::Jet);
        // Measured (20 → 80, per doubling): metric 1.86 / 1.77 / 1.86, curvature 0.84 / 1.22 /
        // 1.87, Γ 0.77 / 0.75 / 0.91 for sphere / torus / cylinder.
        assert!(p[0] > 1.7, "{name}: metric order {p:?}");
        assert!(p[2] > 0.8, "{name}: curvature order {p:?}");
        assert!(p[4] > 0.6, "{name}: Christoffel order {p:?}");
        assert!(
            b[0] < 1.5e-2 && b[2] < 2.5e-2 && b[4] < 7e-2,
            "{name}: {b:?}"
        );
    }
}

/// The paper's estimators as written: one-sided reference edges make a_αβ only O(h), the
/// interior curvature O(h), and at the boundary the curvature error does not fall at all
/// (spec §5.1, E19). Pinned as measured, so that the comparison in `cosserat validate` stays true.
#[test]
fn paper_estimators_orders_on_the_grid() {
    for name in ["saddle", "sphere", "torus"] {
        let (_, p) = orders(name, MeshKind::Grid, [40, 80], EstimatorKind::Paper);
        assert!((p[0] - 1.0).abs() < 0.15, "{name}: metric order {p:?}");
        assert!(
            (p[3] - 1.0).abs() < 0.2,
            "{name}: interior curvature order {p:?}"
        );
        assert!(
            p[2].abs() < 0.2,
            "{name}: boundary-dominated curvature order {p:?}"
        );
    }
    // And the jet beats it everywhere on every curved surface at n = 40.
    for name in ["saddle", "paraboloid", "sphere", "torus", "cylinder"] {
        for mesh in [MeshKind::Grid, MeshKind::Irregular] {
            let paper = case(name, mesh, 40, EstimatorKind::Paper);
            let jet = case(name, mesh, 40, EstimatorKind::Jet);
            assert!(
                jet.curvature.all.max < paper.curvature.all.max,
                "{name} {mesh:?}"
            );
        }
    }
}

/// Invariants formed with a^αβ (traces, determinants, H, K, principal curvatures) of a mesh.
fn invariants(
    positions: &[Point3],
    faces: &[[u32; 3]],
    chart: MaterialChart,
    kind: EstimatorKind,
    shift: usize,
) -> Vec<[Real; 4]> {
    let topo = MeshTopology::from_faces(positions.len(), faces).unwrap();
    let options = EstimatorOptions {
        kind,
        stencil: JetStencil::Adaptive,
        reference_shift: shift,
        ..EstimatorOptions::default()
    };
    let r = ReferenceGeometry::new(&topo, positions, &chart, options).unwrap();
    // The full rest estimate (the reference keeps A, B only).
    let mut full = cosserat::geometry::StepGeometry::default();
    r.estimator.update(&topo, positions, &mut full);
    full.vertices
        .iter()
        .map(|g| {
            let p = principal_at(&g.frame.tangents, &g.metric, &g.curvature);
            [
                mean_curvature(&g.metric, &g.curvature),
                gaussian_curvature(&g.metric, &g.curvature),
                p.k1,
                p.k2,
            ]
        })
        .collect()
}

fn max_diff(a: &[[Real; 4]], b: &[[Real; 4]]) -> Real {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| (0..4).map(move |k| (x[k] - y[k]).abs()))
        .fold(0.0, Real::max)
}

#[test]
fn invariants_do_not_depend_on_the_reference_edges() {
    // Jet in tangent charts on closed meshes: the chart's reference edge is arbitrary.
    let sphere = icosphere(3, 1.0);
    let tor = torus(32, 16, 2.0, 0.75);
    for m in [&sphere, &tor] {
        let base = invariants(
            &m.positions,
            &m.faces,
            MaterialChart::Tangent { reference_shift: 0 },
            EstimatorKind::Jet,
            0,
        );
        for shift in [1, 2, 5] {
            let other = invariants(
                &m.positions,
                &m.faces,
                MaterialChart::Tangent {
                    reference_shift: shift,
                },
                EstimatorKind::Jet,
                shift,
            );
            assert!(
                max_diff(&base, &other) < 1e-10,
                "jet shift {shift}: {}",
                max_diff(&base, &other)
            );
        }
    }
    // The paper's estimators: the Batagelo–Wu frame edge and the a_α edges change, H and K and
    // the principal curvatures do not (they are eigenvalues of −S whatever the basis).
    let s = surface("sphere");
    let (uv, pos, faces) = cosserat::validation::surface_mesh(s.as_ref(), MeshKind::Irregular, 20);
    let base = invariants(
        &pos,
        &faces,
        MaterialChart::Global(uv.clone()),
        EstimatorKind::Paper,
        0,
    );
    for shift in [1, 3] {
        let other = invariants(
            &pos,
            &faces,
            MaterialChart::Global(uv.clone()),
            EstimatorKind::Paper,
            shift,
        );
        assert!(
            max_diff(&base, &other) < 1e-10,
            "paper shift {shift}: {}",
            max_diff(&base, &other)
        );
    }
}

#[test]
fn invariants_are_unchanged_by_rigid_motion_and_permuted_by_relabelling() {
    let m = icosphere(3, 1.3);
    let chart = || MaterialChart::Tangent { reference_shift: 0 };
    let base = invariants(&m.positions, &m.faces, chart(), EstimatorKind::Jet, 0);
    let rot = nalgebra::Rotation3::from_euler_angles(0.4, 1.2, -0.3);
    let moved: Vec<Point3> = m
        .positions
        .iter()
        .map(|p| rot * p + Vec3::new(3.0, -1.0, 2.0))
        .collect();
    let after = invariants(&moved, &m.faces, chart(), EstimatorKind::Jet, 0);
    assert!(
        max_diff(&base, &after) < 1e-10,
        "rigid motion: {}",
        max_diff(&base, &after)
    );
    // Relabel: vertex i becomes perm[i] (a fixed pseudo-random permutation).
    let n = m.positions.len();
    let mut perm: Vec<usize> = (0..n).collect();
    let mut state = 12345u64;
    for i in (1..n).rev() {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
        perm.swap(i, (state >> 33) as usize % (i + 1));
    }
    let mut pos2 = vec![Point3::origin(); n];
    for i in 0..n {
        pos2[perm[i]] = m.positions[i];
    }
    let faces2: Vec<[u32; 3]> = m
        .faces
        .iter()
        .map(|f| f.map(|v| perm[v as usize] as u32))
        .collect();
    let relabelled = invariants(&pos2, &faces2, chart(), EstimatorKind::Jet, 0);
    let back: Vec<[Real; 4]> = (0..n).map(|i| relabelled[perm[i]]).collect();
    assert!(
        max_diff(&base, &back) < 1e-10,
        "relabelling: {}",
        max_diff(&base, &back)
    );
    // And the values are right: H = −1/R, K = 1/R² (outward normal), to the estimator's accuracy.
    for v in &base {
        assert!(
            (v[0] + 1.0 / 1.3).abs() < 0.05 && (v[1] - 1.0 / 1.69).abs() < 0.08,
            "{v:?}"
        );
    }
}

/// Gauss–Bonnet, Σ K_i A_i = 2πχ: measured relative errors on the icosphere 3.2e-2, 7.0e-3,
/// 1.7e-3 (subdivisions 2, 3, 4: O(h²)); on the torus ΣKA = −0.53, −0.098, −0.022 for 24, 48, 96
/// segments around.
#[test]
fn gauss_bonnet_on_icosphere_and_torus() {
    let four_pi = 4.0 * std::f64::consts::PI;
    let mut prev = Real::INFINITY;
    for s in 2..=4 {
        let m = icosphere(s, 1.0);
        let err = (total_curvature(&m.positions, &m.faces, 0) / four_pi - 1.0).abs();
        assert!(err < prev / 3.5, "subdivision {s}: {err} after {prev}");
        prev = err;
    }
    assert!(prev < 2.5e-3);
    let mut prev = Real::INFINITY;
    for n in [24, 48, 96] {
        let m = torus(n, n / 2, 2.0, 0.75);
        let k = total_curvature(&m.positions, &m.faces, 0).abs();
        assert!(k < prev / 3.0, "torus {n}: {k} after {prev}");
        prev = k;
    }
    assert!(prev < 3e-2);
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

fn covariant(name: &str, mesh: MeshKind, n: usize, kind: EstimatorKind) -> Real {
    let options = EstimatorOptions {
        kind,
        hessian: HessianRule::Jet,
        ..EstimatorOptions::default()
    };
    covariant_case(surface(name).as_ref(), mesh, n, options)
        .unwrap()
        .interior_relative_error
}

/// The paper's claim for its covariant derivatives (§6.3: within 10% of the closed forms at
/// 40×40), checked for M^βα|_γ with the default estimators on every curved surface and both
/// meshes. Measured at n = 40: grid 2.8% (saddle), 0.7% (paraboloid), 0.25% (sphere), 0.39%
/// (torus), 0.5% (flat-then-parabola); irregular 2.9%, 0.8%, 4.6%, 3.8%, 0.6%.
#[test]
fn covariant_derivative_within_ten_percent_at_40() {
    for name in cosserat::validation::COVARIANT_SURFACES {
        for mesh in [MeshKind::Grid, MeshKind::Irregular] {
            let e = covariant(name, mesh, 40, EstimatorKind::Jet);
            assert!(e < 0.06, "{name} {mesh:?}: {e}");
        }
    }
}

/// Orders on the grid (40 → 80): O(h²) with the jet. The paper's estimators converge only at
/// O(h) on its grid and diverge on the irregular mesh (measured on the saddle: 426%, 897%,
/// 1488% at n = 20, 40, 80).
#[test]
fn covariant_derivative_orders() {
    for name in ["paraboloid", "sphere", "torus"] {
        let p = observed_order(
            covariant(name, MeshKind::Grid, 40, EstimatorKind::Jet),
            covariant(name, MeshKind::Grid, 80, EstimatorKind::Jet),
        );
        assert!(p > 1.8, "{name}: jet order {p}");
    }
    let p = observed_order(
        covariant("saddle", MeshKind::Grid, 40, EstimatorKind::Paper),
        covariant("saddle", MeshKind::Grid, 80, EstimatorKind::Paper),
    );
    assert!((p - 1.0).abs() < 0.2, "paper order on the grid {p}");
    let e40 = covariant("saddle", MeshKind::Irregular, 40, EstimatorKind::Paper);
    let e80 = covariant("saddle", MeshKind::Irregular, 80, EstimatorKind::Paper);
    assert!(
        e80 > e40 && e40 > 2.0,
        "paper set on the irregular mesh: {e40} → {e80}"
    );
}

/// Cubic jets (three rings, `JetOrder::Cubic`).
fn cubic() -> EstimatorOptions {
    EstimatorOptions {
        order: JetOrder::Cubic,
        hessian: HessianRule::Jet,
        ..EstimatorOptions::default()
    }
}

fn cubic_case(name: &str, mesh: MeshKind, n: usize) -> CaseResult {
    run_case(surface(name).as_ref(), mesh, n, cubic()).expect("case runs")
}

/// The cubic jet reproduces every quadratic surface exactly, as the quadratic jet does.
#[test]
fn cubic_jet_is_exact_on_quadratic_surfaces() {
    for name in ["saddle", "paraboloid", "flat-then-parabola"] {
        for mesh in [MeshKind::Grid, MeshKind::Irregular] {
            let e = errs(&cubic_case(name, mesh, 20));
            assert!(e.iter().all(|&x| x < 1e-10), "{name} {mesh:?}: {e:?}");
        }
    }
}

/// Issue #10 item 5: on the irregular meshes the quadratic jet's interior curvature converges
/// at O(h) or less (sphere 3.3e-2, 1.9e-2, 1.3e-2 at n = 20, 40, 80: order 0.5 at the end), the
/// cubic jet's at O(h²). Measured (`cosserat validate`, interior b_αβ max error, n = 20 → 80):
/// sphere 1.84e-2 → 1.27e-3, torus 3.11e-2 → 2.52e-3, cylinder 9.8e-3 → 6.5e-4, i.e. orders per
/// doubling 1.93, 1.81, 1.96; boundary b_αβ 2.6e-2 → 1.3e-3 (sphere, 2.0 per doubling), where the
/// quadratic jet is O(h).
#[test]
fn cubic_jet_orders_on_irregular_meshes() {
    for name in ["sphere", "torus", "cylinder"] {
        let coarse = cubic_case(name, MeshKind::Irregular, 20);
        let fine = cubic_case(name, MeshKind::Irregular, 80);
        let order = |f: fn(&CaseResult) -> Real| observed_order(f(&coarse), f(&fine)) / 2.0;
        let interior = order(|c| c.curvature.interior.max);
        let boundary = order(|c| c.curvature.boundary.max);
        assert!(
            interior >= 1.5,
            "{name}: interior curvature order {interior}"
        );
        // Measured 2.15, 1.58, 1.87 at the boundary.
        assert!(
            boundary >= 1.4,
            "{name}: boundary curvature order {boundary}"
        );
        assert!(
            fine.curvature.all.max < 5e-3,
            "{name}: curvature at 80 {}",
            fine.curvature.all.max
        );
        // The metric is a product of first derivatives, which the cubic fits at O(h³).
        let metric = order(|c| c.metric.all.max);
        assert!(metric > 2.5, "{name}: metric order {metric}");
    }
    // The quadratic jet on the same meshes, for the record of what is being fixed.
    let q20 = case("sphere", MeshKind::Irregular, 20, EstimatorKind::Jet);
    let q80 = case("sphere", MeshKind::Irregular, 80, EstimatorKind::Jet);
    let q = observed_order(q20.curvature.interior.max, q80.curvature.interior.max) / 2.0;
    assert!(
        q < 1.0,
        "quadratic jet interior order on the irregular sphere {q}"
    );
}

/// The covariant derivative M^βα|_γ on the irregular meshes converges with cubic jets (measured
/// interior relative error, n = 20 / 40 / 80: sphere 2.2 / 0.70 / 0.32 %, torus 2.5 / 0.72 /
/// 0.42 %); with quadratic jets it stalls (sphere 7.9 / 4.6 / 5.7 %).
#[test]
fn cubic_jet_covariant_derivative_converges_on_irregular_meshes() {
    for name in ["sphere", "torus"] {
        let e = |n| {
            covariant_case(surface(name).as_ref(), MeshKind::Irregular, n, cubic())
                .unwrap()
                .interior_relative_error
        };
        let (e20, e80) = (e(20), e(80));
        let p = observed_order(e20, e80) / 2.0;
        assert!(p > 1.0, "{name}: {e20} → {e80}, order {p}");
        assert!(e80 < 6e-3, "{name}: {e80}");
    }
}
