//! Integration tests: analytic surfaces (`cosserat::analytic`).
//!
//! Closed forms are checked three ways: against the classical formulas of spec §6.1, against
//! high-order finite differences of `position` (so a wrong closed-form tangent or second
//! derivative cannot pass), and against identities (Christoffel symbols from the metric,
//! Codazzi–Mainardi, principal-curvature invariants).

use cosserat::analytic::{
    all_surfaces, surface_by_name, Cylinder, FlatThenParabola, HeightField, Paraboloid,
    ParametricSurface, Plane, Saddle, SphereCap, SurfaceError, Torus, SURFACE_NAMES,
};
use cosserat::{Mat2, Real, Vec2, Vec3};

/// An n×n grid of (u, v) points covering the surface's domain, boundary included.
fn samples(s: &dyn ParametricSurface, n: usize) -> Vec<Vec2> {
    let (lo, hi) = s.domain();
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let t = Vec2::new(i as Real, j as Real) / (n - 1) as Real;
            out.push(lo + (hi - lo).component_mul(&t));
        }
    }
    out
}

/// Sample points away from any singular line (band of half-width 0.05 in (u, v)).
fn smooth_samples(s: &dyn ParametricSurface, n: usize) -> Vec<Vec2> {
    samples(s, n)
        .into_iter()
        .filter(|&p| !s.near_singularity(p, 0.05))
        .collect()
}

/// Calls `check(s, p)` at every smooth sample ([`smooth_samples`] with n = 7) of every surface.
fn for_smooth_samples(mut check: impl FnMut(&dyn ParametricSurface, Vec2)) {
    for s in all_surfaces() {
        for p in smooth_samples(s.as_ref(), 7) {
            check(s.as_ref(), p);
        }
    }
}

fn unit(g: usize) -> Vec2 {
    let mut e = Vec2::zeros();
    e[g] = 1.0;
    e
}

/// 6th-order central first difference of a vector field along x^g:
/// (−f₋₃ + 9f₋₂ − 45f₋₁ + 45f₁ − 9f₂ + f₃)/(60h). Truncation (h⁶/140)|f⁽⁷⁾|.
fn d1_6(f: &dyn Fn(Vec2) -> Vec3, p: Vec2, g: usize, h: Real) -> Vec3 {
    let e = unit(g) * h;
    let at = |k: Real| f(p + e * k);
    (-at(-3.0) + 9.0 * at(-2.0) - 45.0 * at(-1.0) + 45.0 * at(1.0) - 9.0 * at(2.0) + at(3.0))
        / (60.0 * h)
}

/// 6th-order central second difference along x^g:
/// (2f₋₃ − 27f₋₂ + 270f₋₁ − 490f₀ + 270f₁ − 27f₂ + 2f₃)/(180h²).
fn d2_6(f: &dyn Fn(Vec2) -> Vec3, p: Vec2, g: usize, h: Real) -> Vec3 {
    let e = unit(g) * h;
    let at = |k: Real| f(p + e * k);
    (2.0 * at(-3.0) - 27.0 * at(-2.0) + 270.0 * at(-1.0) - 490.0 * at(0.0) + 270.0 * at(1.0)
        - 27.0 * at(2.0)
        + 2.0 * at(3.0))
        / (180.0 * h * h)
}

fn assert_close(what: &str, got: Real, want: Real, tol: Real) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got:.15e}, want {want:.15e}, |diff| {:.3e} > tol {tol:.1e}",
        (got - want).abs()
    );
}

fn assert_mat(what: &str, got: &Mat2, want: &Mat2, tol: Real) {
    let d = (got - want).amax();
    assert!(
        d <= tol,
        "{what}: got {got:?}, want {want:?}, max |diff| {d:.3e} > tol {tol:.1e}"
    );
}

fn assert_vec(what: &str, got: &Vec3, want: &Vec3, tol: Real) {
    let d = (got - want).amax();
    assert!(
        d <= tol,
        "{what}: got {got:?}, want {want:?}, max |diff| {d:.3e} > tol {tol:.1e}"
    );
}

#[test]
fn registry_names_order_and_domains() {
    let names: Vec<&str> = all_surfaces().iter().map(|s| s.name()).collect();
    // The registry's order, each name as its own type reports it.
    let own: [&dyn ParametricSurface; 7] = [
        &Plane,
        &Saddle::default(),
        &Paraboloid::default(),
        &Cylinder::default(),
        &SphereCap::default(),
        &Torus::default(),
        &FlatThenParabola::default(),
    ];
    assert_eq!(names, own.map(|s| s.name()));
    assert_eq!(names, SURFACE_NAMES);
    for name in SURFACE_NAMES {
        assert_eq!(surface_by_name(name).map(|s| s.name()), Some(name));
    }
    assert!(surface_by_name("Sphere").is_none());
    assert!(surface_by_name("").is_none());

    let square = (Vec2::new(-1.0, -1.0), Vec2::new(1.0, 1.0));
    let expected = [
        square,
        square,
        square,
        square,
        (Vec2::new(-1.0, -0.8), Vec2::new(1.0, 0.8)),
        (Vec2::new(-1.0, -1.5), Vec2::new(1.0, 1.5)),
        square,
    ];
    for (s, d) in all_surfaces().iter().zip(expected) {
        assert_eq!(s.domain(), d, "{}", s.name());
    }
}

#[test]
fn defaults_match_spec_parameters() {
    assert_eq!(Saddle::default().c, 1.0);
    assert_eq!(Paraboloid::default().c, 0.5);
    assert_eq!(Cylinder::default().radius, 1.0);
    assert_eq!(SphereCap::default().radius, 1.5);
    let t = Torus::default();
    assert_eq!((t.major_radius, t.minor_radius), (2.0, 0.75));
    let f = FlatThenParabola::default();
    assert_eq!((f.c, f.u0), (0.5, 0.0));
    assert_eq!(Saddle::new(0.5), Saddle { c: 0.5 });
    assert_eq!(Torus::new(3.0, 1.0), Torus::try_new(3.0, 1.0).unwrap());
}

#[test]
fn invalid_parameters_are_typed_errors() {
    let bad = |r: Result<(), SurfaceError>, surface: &str, parameter: &str| match r {
        Err(SurfaceError::InvalidParameter {
            surface: s,
            parameter: p,
            ..
        }) => assert_eq!((s, p), (surface, parameter)),
        Ok(()) => panic!("{surface}.{parameter} accepted"),
    };
    bad(SphereCap::try_new(-1.0).map(|_| ()), "sphere", "radius");
    bad(Cylinder::try_new(0.0).map(|_| ()), "cylinder", "radius");
    bad(
        Torus::try_new(1.0, 2.0).map(|_| ()),
        "torus",
        "major_radius",
    );
    bad(
        Torus::try_new(2.0, -0.1).map(|_| ()),
        "torus",
        "minor_radius",
    );
    bad(Saddle::try_new(Real::NAN).map(|_| ()), "saddle", "c");
    bad(
        Paraboloid::try_new(Real::INFINITY).map(|_| ()),
        "paraboloid",
        "c",
    );
    bad(
        FlatThenParabola::try_new(0.5, Real::NAN).map(|_| ()),
        "flat-then-parabola",
        "u0",
    );
    assert!(Saddle::try_new(0.0).is_ok());
    assert!(Torus::default().validate().is_ok());
    let msg = Torus::try_new(1.0, 2.0).unwrap_err().to_string();
    assert!(
        msg.contains("torus") && msg.contains("major_radius"),
        "{msg}"
    );
}

/// a_α = ∂r/∂x^α against 6th-order differences of `position` (h = 1e-2: truncation ~1e-14,
/// round-off ~1e-13).
#[test]
fn tangents_match_finite_differences_of_position() {
    for s in all_surfaces() {
        let pos = |p: Vec2| s.position(p).coords;
        for p in smooth_samples(s.as_ref(), 7) {
            let t = s.tangents(p);
            for g in 0..2 {
                let fd = d1_6(&pos, p, g, 1e-2);
                let name = format!("{} a_{g} at {p:?}", s.name());
                assert_vec(&name, &t.column(g).into_owned(), &fd, 1e-12);
            }
        }
    }
}

/// r_,αβ against 6th-order differences of the (already checked) closed-form tangents, and
/// against second differences of `position` itself.
#[test]
fn second_derivatives_match_finite_differences() {
    for s in all_surfaces() {
        let pos = |p: Vec2| s.position(p).coords;
        let a0 = |p: Vec2| s.tangents(p).column(0).into_owned();
        let a1 = |p: Vec2| s.tangents(p).column(1).into_owned();
        for p in smooth_samples(s.as_ref(), 7) {
            let [ruu, ruv, rvv] = s.second_derivatives(p);
            let name = |q: &str| format!("{} {q} at {p:?}", s.name());
            assert_vec(&name("r_uu (a_0)"), &ruu, &d1_6(&a0, p, 0, 1e-2), 1e-12);
            assert_vec(&name("r_uv (a_0)"), &ruv, &d1_6(&a0, p, 1, 1e-2), 1e-12);
            assert_vec(&name("r_vu (a_1)"), &ruv, &d1_6(&a1, p, 0, 1e-2), 1e-12);
            assert_vec(&name("r_vv (a_1)"), &rvv, &d1_6(&a1, p, 1, 1e-2), 1e-12);
            // Straight from the position: round-off ~ε|r|/h² ≈ 1e-12 at h = 2e-2 (measured ≤ 3e-12).
            assert_vec(&name("r_uu (r)"), &ruu, &d2_6(&pos, p, 0, 2e-2), 1e-10);
            assert_vec(&name("r_vv (r)"), &rvv, &d2_6(&pos, p, 1, 2e-2), 1e-10);
            let ru = |q: Vec2| d1_6(&pos, q, 0, 2e-2);
            assert_vec(&name("r_uv (r)"), &ruv, &d1_6(&ru, p, 1, 2e-2), 1e-10);
        }
    }
}

/// Γ_abg = ½(∂_b a_ag + ∂_a a_bg − ∂_g a_ab) from `metric_derivative` (differences of the
/// closed-form metric), and Γ^g_ab = a^gl Γ_abl.
#[test]
fn christoffel_symbols_match_metric_derivatives() {
    for_smooth_samples(|s, p| {
        let da = s.metric_derivative(p);
        let first = s.christoffel_first(p);
        let second = s.christoffel_second(p);
        let ginv = s.inverse_metric(p).0;
        for g in 0..2 {
            for a in 0..2 {
                for b in 0..2 {
                    let want = 0.5 * (da[b][(a, g)] + da[a][(b, g)] - da[g][(a, b)]);
                    let name = format!("{} Γ_{a}{b}{g} at {p:?}", s.name());
                    assert_close(&name, first[g][(a, b)], want, 1e-11);
                    let raised: Real = (0..2).map(|l| ginv[(g, l)] * first[l][(a, b)]).sum();
                    let name = format!("{} Γ^{g}_{a}{b} at {p:?}", s.name());
                    assert_close(&name, second[g][(a, b)], raised, 1e-12);
                }
            }
        }
    });
}

/// Codazzi–Mainardi: b_αβ;γ = ∂_γ b_αβ − Γ^λ_γα b_λβ − Γ^λ_γβ b_αλ is symmetric in (β, γ).
/// A non-trivial check of `curvature_derivative`, `curvature` and `christoffel_second` together.
#[test]
fn codazzi_mainardi_holds() {
    for_smooth_samples(|s, p| {
        let db = s.curvature_derivative(p);
        let gam = s.christoffel_second(p);
        let b = s.curvature(p).0;
        let cov = |a: usize, bb: usize, g: usize| -> Real {
            let mut v = db[g][(a, bb)];
            for l in 0..2 {
                v -= gam[l][(g, a)] * b[(l, bb)] + gam[l][(g, bb)] * b[(a, l)];
            }
            v
        };
        for a in 0..2 {
            let name = format!("{} b_{a}0;1 vs b_{a}1;0 at {p:?}", s.name());
            assert_close(&name, cov(a, 0, 1), cov(a, 1, 0), 5e-11);
        }
    });
}

#[test]
fn plane_closed_forms() {
    let s = Plane::new();
    for p in samples(&s, 5) {
        assert_mat("plane a", &s.metric(p).0, &Mat2::identity(), 0.0);
        assert_mat("plane b", &s.curvature(p).0, &Mat2::zeros(), 0.0);
        assert_eq!(s.christoffel_second(p), [Mat2::zeros(); 2]);
        assert_eq!(s.normal(p), Vec3::z());
        assert_eq!(s.position(p).coords, Vec3::new(p.x, p.y, 0.0));
    }
}

#[test]
fn sphere_closed_forms() {
    let r = 1.5;
    let s = SphereCap::default();
    for p in samples(&s, 7) {
        let (u, v) = (p.x, p.y);
        let a = s.metric(p).0;
        let name = |q: &str| format!("sphere {q} at {p:?}");
        assert_mat(
            &name("a"),
            &a,
            &Mat2::new(r * r * v.cos().powi(2), 0.0, 0.0, r * r),
            1e-12,
        );
        assert_mat(&name("b = −a/R"), &s.curvature(p).0, &(-a / r), 1e-12);
        assert_close(&name("K"), s.gaussian_curvature(p), 1.0 / (r * r), 1e-12);
        assert_close(&name("H"), s.mean_curvature(p), -1.0 / r, 1e-12);
        let gam = s.christoffel_second(p);
        assert_close(&name("Γ^0_01"), gam[0][(0, 1)], -v.tan(), 1e-12);
        assert_close(&name("Γ^0_10"), gam[0][(1, 0)], -v.tan(), 1e-12);
        assert_close(&name("Γ^1_00"), gam[1][(0, 0)], v.sin() * v.cos(), 1e-12);
        for (g, a_, b_) in [(0, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1)] {
            assert_close(&name("zero Γ"), gam[g][(a_, b_)], 0.0, 1e-12);
        }
        // Outward: a_3 = r/R.
        let out = Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin());
        assert_vec(&name("a_3 outward"), &s.normal(p), &out, 1e-12);
        // ∂_v b_00 = ∂_v(−R cos² v) = 2R sin v cos v, ∂_v a_00 = −2R² sin v cos v.
        let db = s.curvature_derivative(p);
        assert_close(
            &name("∂_v b_00"),
            db[1][(0, 0)],
            2.0 * r * v.sin() * v.cos(),
            1e-11,
        );
        assert_mat(&name("∂_u b"), &db[0], &Mat2::zeros(), 1e-11);
        let da = s.metric_derivative(p);
        assert_close(
            &name("∂_v a_00"),
            da[1][(0, 0)],
            -2.0 * r * r * v.sin() * v.cos(),
            1e-11,
        );
    }
}

#[test]
fn cylinder_closed_forms() {
    let r = 1.0;
    let s = Cylinder::default();
    for p in samples(&s, 7) {
        let name = |q: &str| format!("cylinder {q} at {p:?}");
        assert_mat(&name("a"), &s.metric(p).0, &Mat2::identity(), 1e-12);
        assert_mat(
            &name("b"),
            &s.curvature(p).0,
            &Mat2::new(-1.0 / r, 0.0, 0.0, 0.0),
            1e-12,
        );
        assert_close(&name("K"), s.gaussian_curvature(p), 0.0, 1e-12);
        assert_close(&name("H"), s.mean_curvature(p), -0.5 / r, 1e-12);
        for g in s.christoffel_second(p) {
            assert_mat(&name("Γ"), &g, &Mat2::zeros(), 1e-12);
        }
        // Outward normal: a_3 = (x, y, 0)/R.
        let q = s.position(p).coords;
        assert_vec(
            &name("a_3 outward"),
            &s.normal(p),
            &(Vec3::new(q.x, q.y, 0.0) / r),
            1e-12,
        );
        // Principal: k1 = −1/R around (along a_0), k2 = 0 along the axis.
        let pr = s.principal(p);
        assert_close(&name("k1"), pr.k1, -1.0 / r, 1e-12);
        assert_close(&name("k2"), pr.k2, 0.0, 1e-12);
        let a0 = s.tangents(p).column(0).into_owned();
        assert_close(&name("|d1·a_0|"), pr.d1.dot(&a0).abs(), 1.0, 1e-12);
        assert_close(&name("|d2·e_z|"), pr.d2.z.abs(), 1.0, 1e-12);
    }
    // A radius-2 cylinder: b = diag(−1/2, 0) and the arc-length metric stays I.
    let s = Cylinder::new(2.0);
    let p = Vec2::new(0.3, -0.2);
    assert_mat("cylinder R=2 a", &s.metric(p).0, &Mat2::identity(), 1e-12);
    assert_mat(
        "cylinder R=2 b",
        &s.curvature(p).0,
        &Mat2::new(-0.5, 0.0, 0.0, 0.0),
        1e-12,
    );
}

#[test]
fn torus_closed_forms() {
    let (r0, rho) = (2.0, 0.75);
    let s = Torus::default();
    for p in samples(&s, 7) {
        let v = p.y;
        let w = r0 + rho * v.cos();
        let name = |q: &str| format!("torus {q} at {p:?}");
        assert_mat(
            &name("a"),
            &s.metric(p).0,
            &Mat2::new(w * w, 0.0, 0.0, rho * rho),
            1e-12,
        );
        assert_mat(
            &name("b"),
            &s.curvature(p).0,
            &Mat2::new(-w * v.cos(), 0.0, 0.0, -rho),
            1e-12,
        );
        assert_close(
            &name("K"),
            s.gaussian_curvature(p),
            v.cos() / (rho * w),
            1e-12,
        );
        let h = -(w + rho * v.cos()) / (2.0 * rho * w);
        assert_close(&name("H"), s.mean_curvature(p), h, 1e-12);
        let gam = s.christoffel_second(p);
        assert_close(&name("Γ^0_01"), gam[0][(0, 1)], -rho * v.sin() / w, 1e-12);
        assert_close(&name("Γ^1_00"), gam[1][(0, 0)], w * v.sin() / rho, 1e-12);
        for (g, a_, b_) in [(0, 0, 0), (0, 1, 1), (1, 0, 1), (1, 1, 1)] {
            assert_close(&name("zero Γ"), gam[g][(a_, b_)], 0.0, 1e-12);
        }
        // ∂_v a_00 = −2ρ w sin v; ∂_v b_00 = ∂_v(−w cos v) = (ρ cos v + w) sin v.
        let da = s.metric_derivative(p);
        assert_close(
            &name("∂_v a_00"),
            da[1][(0, 0)],
            -2.0 * rho * w * v.sin(),
            1e-11,
        );
        let db = s.curvature_derivative(p);
        let want = (rho * v.cos() + w) * v.sin();
        assert_close(&name("∂_v b_00"), db[1][(0, 0)], want, 1e-11);
        assert_mat(&name("∂_u b"), &db[0], &Mat2::zeros(), 1e-11);
    }
}

/// K = cos v/(ρ(R0 + ρ cos v)) changes sign between the outer equator (v = 0) and the inner
/// one (v = π, outside the meshed domain but inside the parametrization).
#[test]
fn torus_gaussian_curvature_changes_sign() {
    let (r0, rho) = (2.0, 0.75);
    let s = Torus::default();
    let k_outer = s.gaussian_curvature(Vec2::new(0.2, 0.0));
    let k_inner = s.gaussian_curvature(Vec2::new(0.2, std::f64::consts::PI));
    assert_close("K outer", k_outer, 1.0 / (rho * (r0 + rho)), 1e-12);
    assert_close("K inner", k_inner, -1.0 / (rho * (r0 - rho)), 1e-12);
    assert!(k_outer > 0.0 && k_inner < 0.0);
    for i in 0..=40 {
        let v = -std::f64::consts::PI + i as Real * std::f64::consts::PI / 20.0;
        let k = s.gaussian_curvature(Vec2::new(-0.4, v));
        let want = v.cos() / (rho * (r0 + rho * v.cos()));
        assert_close(&format!("torus K at v={v}"), k, want, 1e-12);
    }
    // Inside the meshed domain |v| ≤ 1.5 < π/2, so K > 0 there.
    assert!(samples(&s, 9)
        .iter()
        .all(|&p| s.gaussian_curvature(p) > 0.0));
}

/// Graph formulas of spec §6.1 on every HeightField: a = δ + h_a h_b, b = h_ab/W,
/// Γ^l_ab = h_l h_ab/W², Γ_abg = h_g h_ab, a_3 = (−h_u, −h_v, 1)/W.
fn check_graph<S: HeightField + ParametricSurface>(s: &S) {
    for p in samples(s, 9) {
        if ParametricSurface::near_singularity(s, p, 1e-9) {
            continue;
        }
        let grad = s.gradient(p);
        let hess = s.hessian(p);
        let w2 = 1.0 + grad.norm_squared();
        let w = w2.sqrt();
        let name = |q: &str| format!("{} {q} at {p:?}", ParametricSurface::name(s));
        assert_mat(
            &name("a"),
            &s.metric(p).0,
            &(Mat2::identity() + grad * grad.transpose()),
            1e-12,
        );
        assert_mat(&name("b"), &s.curvature(p).0, &(hess / w), 1e-12);
        let second = s.christoffel_second(p);
        let first = s.christoffel_first(p);
        for l in 0..2 {
            assert_mat(&name("Γ^l"), &second[l], &(hess * (grad[l] / w2)), 1e-12);
            assert_mat(&name("Γ_..l"), &first[l], &(hess * grad[l]), 1e-12);
        }
        let n = Vec3::new(-grad.x, -grad.y, 1.0) / w;
        assert_vec(&name("a_3"), &s.normal(p), &n, 1e-12);
        assert_close(
            &name("K"),
            s.gaussian_curvature(p),
            hess.determinant() / (w2 * w2),
            1e-12,
        );
        assert_close(&name("height"), s.position(p).z, s.height(p), 0.0);
    }
}

#[test]
fn graph_surfaces_follow_graph_formulas() {
    check_graph(&Plane);
    check_graph(&Saddle::default());
    check_graph(&Saddle::new(0.5));
    check_graph(&Paraboloid::default());
    check_graph(&FlatThenParabola::default());
    check_graph(&FlatThenParabola::new(-1.0, 0.3));
}

#[test]
fn saddle_and_paraboloid_at_origin() {
    let o = Vec2::zeros();
    for c in [1.0, 0.5, -0.25] {
        let s = Saddle::new(c);
        assert_mat(
            "saddle b(0)",
            &s.curvature(o).0,
            &Mat2::new(2.0 * c, 0.0, 0.0, -2.0 * c),
            1e-15,
        );
        assert_close("saddle K(0)", s.gaussian_curvature(o), -4.0 * c * c, 1e-14);
        assert_close("saddle H(0)", s.mean_curvature(o), 0.0, 1e-15);
        let p = Paraboloid::new(c);
        assert_mat(
            "paraboloid b(0)",
            &p.curvature(o).0,
            &(Mat2::identity() * (2.0 * c)),
            1e-15,
        );
        assert_close(
            "paraboloid K(0)",
            p.gaussian_curvature(o),
            4.0 * c * c,
            1e-14,
        );
        assert_close("paraboloid H(0)", p.mean_curvature(o), 2.0 * c, 1e-14);
    }
    // Saddle z = u² − v² at a generic point: h = 1.0·(0.3² − 0.6²).
    let s = Saddle::default();
    let p = Vec2::new(0.3, 0.6);
    assert_close("saddle z", s.position(p).z, 0.09 - 0.36, 1e-15);
    let w2: Real = 1.0 + 0.36 + 1.44;
    assert_close("saddle K", s.gaussian_curvature(p), -4.0 / (w2 * w2), 1e-14);
}

#[test]
fn flat_then_parabola_jump_and_band() {
    let s = FlatThenParabola::default(); // c = ½, u0 = 0
    let flat = Vec2::new(-0.5, 0.3);
    assert_mat("flat side b", &s.curvature(flat).0, &Mat2::zeros(), 0.0);
    assert_eq!(s.position(flat).z, 0.0);
    let curved = Vec2::new(0.5, 0.3);
    let w = (1.0 + 0.5_f64.powi(2)).sqrt(); // h_u = 2c u = 0.5
    assert_mat(
        "curved side b",
        &s.curvature(curved).0,
        &Mat2::new(1.0 / w, 0.0, 0.0, 0.0),
        1e-15,
    );
    assert_close("curved z", s.position(curved).z, 0.125, 1e-15);
    // Just past the kink b_00 → 2c/W with W → 1: the jump of spec §6.1.
    let eps = Vec2::new(1e-9, 0.0);
    assert_close("b_00 at u0+", s.curvature(eps).0[(0, 0)], 1.0, 1e-12);
    assert_close("b_00 at u0−", s.curvature(-eps).0[(0, 0)], 0.0, 0.0);
    for p in samples(&s, 9) {
        assert_close("K", s.gaussian_curvature(p), 0.0, 0.0);
    }
    // The band |u − u0| < 2h.
    let h = 0.1;
    assert!(ParametricSurface::near_singularity(
        &s,
        Vec2::new(0.19, 0.7),
        h
    ));
    assert!(ParametricSurface::near_singularity(
        &s,
        Vec2::new(-0.19, -0.7),
        h
    ));
    assert!(!ParametricSurface::near_singularity(
        &s,
        Vec2::new(0.21, 0.0),
        h
    ));
    assert!(!ParametricSurface::near_singularity(
        &s,
        Vec2::new(-0.21, 0.0),
        h
    ));
    let moved = FlatThenParabola::new(0.5, 0.5);
    assert!(ParametricSurface::near_singularity(
        &moved,
        Vec2::new(0.45, 0.0),
        h
    ));
    assert!(!ParametricSurface::near_singularity(
        &moved,
        Vec2::new(0.0, 0.0),
        h
    ));
    // Other surfaces have no singular band.
    for t in all_surfaces()
        .iter()
        .filter(|t| t.name() != "flat-then-parabola")
    {
        assert!(samples(t.as_ref(), 5)
            .iter()
            .all(|&p| !t.near_singularity(p, 0.5)));
    }
}

/// Principal curvatures: k1 ≤ k2, k1 + k2 = 2H, k1 k2 = K, directions unit, tangent,
/// orthogonal, d1 × d2 = a_3, and each solves the generalized eigenproblem b x = k a x.
#[test]
fn principal_curvatures_are_consistent() {
    for s in all_surfaces() {
        for p in samples(s.as_ref(), 7) {
            let pr = s.principal(p);
            let n = s.normal(p);
            let name = |q: &str| format!("{} {q} at {p:?}", s.name());
            assert!(pr.k1 <= pr.k2, "{}", name("k1 ≤ k2"));
            assert_close(
                &name("k1+k2"),
                pr.k1 + pr.k2,
                2.0 * s.mean_curvature(p),
                1e-12,
            );
            assert_close(
                &name("k1 k2"),
                pr.k1 * pr.k2,
                s.gaussian_curvature(p),
                1e-12,
            );
            let mixed = s.curvature_mixed(p);
            assert_close(&name("tr b^a_b"), mixed.trace(), pr.k1 + pr.k2, 1e-12);
            assert_close(
                &name("det b^a_b"),
                mixed.determinant(),
                pr.k1 * pr.k2,
                1e-12,
            );
            assert_close(&name("|d1|"), pr.d1.norm(), 1.0, 1e-12);
            assert_close(&name("|d2|"), pr.d2.norm(), 1.0, 1e-12);
            assert_close(&name("d1·a_3"), pr.d1.dot(&n), 0.0, 1e-12);
            assert_close(&name("d2·a_3"), pr.d2.dot(&n), 0.0, 1e-12);
            assert_close(&name("d1·d2"), pr.d1.dot(&pr.d2), 0.0, 1e-12);
            assert_vec(&name("d1×d2"), &pr.d1.cross(&pr.d2), &n, 1e-12);
            // Coordinates x^α of d: a_αβ x^β = a_α · d; then b x = k a x.
            let t = s.tangents(p);
            let g = s.metric(p).0;
            let b = s.curvature(p).0;
            let ginv = s.inverse_metric(p).0;
            for (k, d) in [(pr.k1, pr.d1), (pr.k2, pr.d2)] {
                let x = ginv * (t.transpose() * d);
                assert_vec(&name("d = x^α a_α"), &(t * x), &d, 1e-12);
                let r = b * x - g * x * k;
                assert!(r.amax() <= 1e-12, "{}: residual {r:?}", name("b x = k a x"));
            }
        }
    }
}

#[test]
fn principal_at_umbilics_and_known_points() {
    // Sphere: k1 = k2 = −1/R everywhere, directions still an orthonormal tangent pair.
    let s = SphereCap::default();
    let pr = s.principal(Vec2::new(0.4, -0.3));
    assert_close("sphere k1", pr.k1, -1.0 / 1.5, 1e-12);
    assert_close("sphere k2", pr.k2, -1.0 / 1.5, 1e-12);
    assert_close("sphere d1·d2", pr.d1.dot(&pr.d2), 0.0, 1e-12);
    // Plane: k = 0 with the returned pair orthonormal.
    let pr = Plane.principal(Vec2::new(0.1, 0.2));
    assert_eq!((pr.k1, pr.k2), (0.0, 0.0));
    assert_vec("plane d1×d2", &pr.d1.cross(&pr.d2), &Vec3::z(), 1e-15);
    // Saddle z = u² − v² at the origin: k1 = −2 along v, k2 = +2 along u.
    let pr = Saddle::default().principal(Vec2::zeros());
    assert_close("saddle k1", pr.k1, -2.0, 1e-14);
    assert_close("saddle k2", pr.k2, 2.0, 1e-14);
    assert_close("saddle |d1·e_y|", pr.d1.y.abs(), 1.0, 1e-14);
    assert_close("saddle |d2·e_x|", pr.d2.x.abs(), 1.0, 1e-14);
    // Saddle rotated by 45° in its principal frame: z = 2c·u v has off-diagonal b only; our
    // surface at (t, t) has b_01 = 0 but a_01 ≠ 0, so the raw-b eigenvalues would be wrong.
    let s = Saddle::default();
    let p = Vec2::new(0.5, 0.5);
    let pr = s.principal(p);
    let b = s.curvature(p).0;
    let raw = nalgebra::SymmetricEigen::new(b).eigenvalues;
    assert!(
        (raw.min() - pr.k1).abs() > 1e-3,
        "raw eigenvalues of b_αβ should differ from those of b^α_β where a ≠ I"
    );
    // Torus at v = 0: k1 = −1/ρ (around the tube), k2 = −cos v/w = −1/(R0 + ρ) (around the axis).
    let pr = Torus::default().principal(Vec2::new(0.3, 0.0));
    assert_close("torus k1", pr.k1, -1.0 / 0.75, 1e-12);
    assert_close("torus k2", pr.k2, -1.0 / 2.75, 1e-12);
    assert_close("torus |d1·e_z|", pr.d1.z.abs(), 1.0, 1e-12);
}

/// `curvature_derivative` and `metric_derivative` against the exact graph derivatives of the
/// saddle: a_00 = 1 + 4c²u² so ∂_u a_00 = 8c²u; b_00 = 2c/W so ∂_γ b_00 = −2c W_γ / W².
#[test]
fn derivative_helpers_match_exact_graph_derivatives() {
    let c = 1.0;
    let s = Saddle::new(c);
    for p in samples(&s, 7) {
        let (u, v) = (p.x, p.y);
        let da = s.metric_derivative(p);
        assert_close("∂_u a_00", da[0][(0, 0)], 8.0 * c * c * u, 1e-11);
        assert_close("∂_v a_11", da[1][(1, 1)], 8.0 * c * c * v, 1e-11);
        assert_close("∂_u a_01", da[0][(0, 1)], -4.0 * c * c * v, 1e-11);
        let w2 = 1.0 + 4.0 * c * c * (u * u + v * v);
        let w = w2.sqrt();
        let dw = [4.0 * c * c * u / w, 4.0 * c * c * v / w];
        let db = s.curvature_derivative(p);
        for g in 0..2 {
            let want = -2.0 * c * dw[g] / w2;
            assert_close(&format!("∂_{g} b_00 at {p:?}"), db[g][(0, 0)], want, 1e-11);
            assert_close(&format!("∂_{g} b_11 at {p:?}"), db[g][(1, 1)], -want, 1e-11);
            assert_close(&format!("∂_{g} b_01 at {p:?}"), db[g][(0, 1)], 0.0, 1e-11);
        }
    }
}
