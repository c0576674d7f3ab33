//! Materials beyond the paper: any Poisson ratio and orthotropic (woven-fabric) tensors, checked
//! against analytic values on meshes: the paper's case unchanged, uniaxial stress, shear,
//! cylindrical bends along warp and weft, rotated warps, chart independence, finite-difference
//! forces and the typed refusals.

use cosserat::constitutive::{c_apply, energy_density_at, tensor_apply, MaterialAxes, Strain};
use cosserat::error::MaterialError;
use cosserat::forces::{ForceScheme, ForceSetupError, Membrane};
use cosserat::geometry::{EstimatorKind, JetStencil, MaterialChart, Metric};
use cosserat::material::{
    presets, CosseratMaterial, FrameTensor, Orthotropy, Parameter, WarpSite, POISSON,
};
use cosserat::math::{Contravariant2, Covariant2, Mat3x2, Point3, Real, Vec2, Vec3};
use cosserat::mesh::build::{irregular_square, paper_grid};
use cosserat::mesh::Mesh;
use cosserat::sim::{SimError, SimOptions, Simulation};

use super::forces::{deform, Lcg, Setup};

/// A setup prepared for its material (the general law needs its axes).
fn prepared(mut s: Setup) -> Setup {
    s.forces
        .set_material(&s.topo, &s.reference, &s.material)
        .unwrap();
    s
}

/// Flat unit square (irregular unless `grid`), `n` segments, with the given chart.
fn flat(grid: bool, n: usize, chart: Option<usize>, m: CosseratMaterial) -> Setup {
    let g = if grid {
        paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0))
    } else {
        irregular_square(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 7)
    };
    let chart = match chart {
        None => MaterialChart::Global(g.material.clone().unwrap()),
        Some(shift) => MaterialChart::Tangent {
            reference_shift: shift,
        },
    };
    let mut options = cosserat::geometry::EstimatorOptions {
        kind: EstimatorKind::Jet,
        stencil: JetStencil::default(),
        ..Default::default()
    };
    if let Some(shift) = match &chart {
        MaterialChart::Tangent { reference_shift } => Some(*reference_shift),
        MaterialChart::Global(_) => None,
    } {
        options.reference_shift = shift;
    }
    prepared(Setup::with_options(
        &g.positions,
        &g.faces,
        chart,
        options,
        ForceScheme::Variational,
        m,
    ))
}

fn ortho(
    warp: Vec3,
    stretch: FrameTensor,
    bend: FrameTensor,
    coupling: FrameTensor,
) -> CosseratMaterial {
    CosseratMaterial::orthotropic(Orthotropy {
        warp,
        stretch,
        bend,
        coupling,
    })
    .unwrap()
}

/// A woven-like orthotropic material: E_d = 500, E_e = 200 N/m, ν_de = 0.3, G = 40 N/m,
/// B_d = 0.03, B_e = 0.01 N·m, ν_b = 0.2, small coupling.
fn woven(warp: Vec3, coupled: bool) -> CosseratMaterial {
    let c = if coupled {
        FrameTensor {
            dd: 0.02,
            de: 0.005,
            ee: 0.01,
            shear: 0.004,
        }
    } else {
        FrameTensor::ZERO
    };
    ortho(
        warp,
        FrameTensor::from_tensile(500.0, 200.0, 0.3, 40.0),
        FrameTensor::from_bending(0.03, 0.01, 0.2),
        c,
    )
}

/// Relative difference |a − b| / max(|a|, |b|).
fn rel(a: Real, b: Real) -> Real {
    (a - b).abs() / a.abs().max(b.abs())
}

fn max_diff(a: &[Vec3], b: &[Vec3]) -> Real {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, Real::max)
}

fn max_norm(a: &[Vec3]) -> Real {
    a.iter().map(|x| x.norm()).fold(0.0, Real::max)
}

/// (a) The paper's ν = 1/3 through the new API is the paper's law bitwise; the general tensors
/// with the paper's values (isotropic ν = 1/3 frame tensors, any warp) agree to round-off.
#[test]
fn the_paper_nu_is_bitwise_the_paper_law_and_general_tensors_reduce_to_it() {
    let paper = CosseratMaterial::try_new(1.0, 0.02, 0.05).unwrap();
    let same = paper.with_poisson(POISSON).unwrap();
    assert!(same.is_paper_law());
    let iso = |s: Real| FrameTensor::isotropic(s, POISSON);
    let general = ortho(Vec3::new(0.8, 0.6, 0.0), iso(1.0), iso(0.02), iso(0.05));
    assert!(!general.is_paper_law());
    let via_engineering =
        CosseratMaterial::from_engineering_with_poisson(8.0 / 3.0, POISSON, 0.06).unwrap();
    assert!(via_engineering.is_paper_law());
    for chart in [None, Some(0), Some(2)] {
        let mut a = flat(false, 8, chart, paper);
        let mut b = flat(false, 8, chart, same);
        let mut c = flat(false, 8, chart, general);
        let x: Vec<Point3> = a.rest().iter().map(deform).collect();
        let (ea, fa) = a.eval(&x);
        let (eb, fb) = b.eval(&x);
        let (ec, fc) = c.eval(&x);
        assert_eq!(ea.to_bits(), eb.to_bits());
        let bits = |f: &[Vec3]| {
            f.iter()
                .flat_map(|v| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&fa), bits(&fb));
        // Measured: 2e-16 (energy), 5e-15 (forces, relative to the largest).
        assert!(rel(ea, ec) < 1e-13, "chart {chart:?}: {ea} vs {ec}");
        let df = max_diff(&fa, &fc) / max_norm(&fa);
        assert!(df < 1e-12, "chart {chart:?}: forces differ by {df:e}");
    }
    // tensor_apply of (3, 1, 3, 1) is c_apply for any rest metric and any axes.
    let mut rng = Lcg(5);
    for _ in 0..50 {
        let t = Mat3x2::from_fn(|_, _| rng.next()) + Mat3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let rest = Metric::try_from_lower(Covariant2(t.transpose() * t), 1e-6).unwrap();
        let axes = MaterialAxes::from_warp(&t, &rest, &rng.vec())
            .unwrap_or_else(|_| MaterialAxes::of_chart(&rest));
        let x = Covariant2::new(rng.next(), rng.next(), rng.next(), rng.next());
        let want = c_apply(&rest.upper, &x);
        let got = tensor_apply(&FrameTensor::isotropic(1.0, POISSON), &axes, &x);
        assert!(
            got.max_abs_diff(&want) < 1e-12 * want.0.amax().max(1.0),
            "{got:?} vs {want:?}"
        );
    }
}

/// (b) A uniformly stretched patch under uniaxial stress with ν = 0.2: the energy is ½Eh e²
/// per unit area with Eh = 2(1+ν)ζ, N′^00 = Eh e and N′^11 = 0 at every vertex (from
/// `vertex_stress`), the lateral strain that frees N′^11 is −ν e, interior forces vanish.
#[test]
fn uniaxial_stress_with_a_general_poisson_ratio() {
    let (zeta, nu) = (2.0, 0.2);
    let m = CosseratMaterial::try_new(zeta, 0.01, 0.0)
        .unwrap()
        .with_poisson(nu)
        .unwrap();
    let eh = m.youngs_modulus_2d();
    assert!(rel(eh, 2.0 * 1.2 * zeta) < 1e-15);
    for chart in [None, Some(1)] {
        let mut s = flat(false, 10, chart, m);
        let e: Real = 0.02;
        let rest = s.rest();
        let stretch = |lateral: Real| -> Vec<Point3> {
            let (l1, l2) = ((1.0 + 2.0 * e).sqrt(), (1.0 + 2.0 * lateral).sqrt());
            rest.iter()
                .map(|p| Point3::new(l1 * p.x, l2 * p.y, 0.0))
                .collect()
        };
        let x = stretch(-nu * e);
        let (energy, f) = s.eval(&x);
        // Measured: 1e-15.
        assert!(rel(energy, 0.5 * eh * e * e) < 1e-12, "{energy}");
        let boundary: Vec<bool> = (0..x.len())
            .map(|i| {
                let p = rest[i];
                p.x < 1e-9 || p.y < 1e-9 || p.x > 1.0 - 1e-9 || p.y > 1.0 - 1e-9
            })
            .collect();
        let interior: Real = f
            .iter()
            .zip(&boundary)
            .filter(|(_, b)| !**b)
            .map(|(f, _)| f.norm())
            .fold(0.0, Real::max);
        assert!(interior < 1e-12 * eh, "interior force {interior:e}");
        // The vertex law at every vertex (the jet strain is exact for a uniform stretch).
        // With the Global chart A = I; with tangent charts compare the invariants.
        let n = x.len();
        for i in 0..n {
            let st = s
                .forces
                .vertex_stress(&s.reference, &s.material, &s.geometry, i);
            let a = s.reference.rest_metric(i);
            let nn = st.constitutive.effective_membrane;
            let eps = st.strain.stretch;
            // Invariants: N′:ε = Eh e² (uniaxial), tr(A N′) = Eh e (the only principal value).
            let work = eps.contract(&nn);
            let trace = (a.lower.0 * nn.0).trace();
            assert!(rel(work, eh * e * e) < 1e-9, "vertex {i}: {work}");
            assert!(rel(trace, eh * e) < 1e-9, "vertex {i}: {trace}");
            if chart.is_none() {
                assert!(rel(nn.0[(0, 0)], eh * e) < 1e-9);
                assert!(nn.0[(1, 1)].abs() < 1e-9 * eh * e, "{nn:?}");
            }
        }
        if chart.is_none() {
            // The lateral strain at which N′^11 vanishes, from N′^11 linear in ε_11.
            let n11 = |s: &mut Setup, lat: Real| {
                let x = stretch(lat);
                s.eval(&x);
                let i = n / 2;
                s.forces
                    .vertex_stress(&s.reference, &s.material, &s.geometry, i)
                    .constitutive
                    .effective_membrane
                    .0[(1, 1)]
            };
            let (na, nb) = (n11(&mut s, 0.0), n11(&mut s, -e));
            let free = -e * na / (na - nb);
            let ratio = -free / e;
            assert!((ratio - nu).abs() < 1e-9, "lateral strain ratio {ratio}");
        }
    }
}

/// (c) Orthotropic: uniaxial tension along the warp gives E_d, along the weft E_e; pure shear
/// gives G; a warp at 30° and the mesh turned with it give the same energies and turned forces.
#[test]
fn orthotropic_tension_shear_and_rotated_warp() {
    let m = woven(Vec3::x(), false);
    let [s_t, _, _] = m.frame_tensors();
    let (ed, ee, nu, g) = (500.0, 200.0, 0.3, 40.0);
    let nu_ed = nu * ee / ed;
    let mut s = flat(false, 10, None, m);
    let e: Real = 0.01;
    let map = |s: &Setup, a: Real, b: Real| -> Vec<Point3> {
        let (l1, l2) = ((1.0 + 2.0 * a).sqrt(), (1.0 + 2.0 * b).sqrt());
        s.rest()
            .iter()
            .map(|p| Point3::new(l1 * p.x, l2 * p.y, 0.0))
            .collect()
    };
    let x = map(&s, e, -nu * e);
    let (w, _) = s.eval(&x);
    assert!(
        rel(w, 0.5 * ed * e * e) < 1e-12,
        "warp: {w} vs {}",
        0.5 * ed * e * e
    );
    let st = s
        .forces
        .vertex_stress(&s.reference, &s.material, &s.geometry, 50);
    assert!(rel(st.constitutive.effective_membrane.0[(0, 0)], ed * e) < 1e-9);
    assert!(st.constitutive.effective_membrane.0[(1, 1)].abs() < 1e-9 * ed * e);
    let x = map(&s, -nu_ed * e, e);
    let (w, _) = s.eval(&x);
    assert!(rel(w, 0.5 * ee * e * e) < 1e-12, "weft: {w}");
    // Simple shear r = (x + γ y, y): ε = [[0, γ/2], [γ/2, γ²/2]]; N′^01 = 2 G ε_01 = G γ and
    // the energy ½(c_ee ε_11² + 4 G ε_01²).
    let gam: Real = 0.004;
    let x: Vec<Point3> = s
        .rest()
        .iter()
        .map(|p| Point3::new(p.x + gam * p.y, p.y, 0.0))
        .collect();
    let (w, _) = s.eval(&x);
    let e11 = 0.5 * gam * gam;
    let want = 0.5 * (s_t.ee * e11 * e11 + 4.0 * g * (0.5 * gam).powi(2));
    assert!(rel(w, want) < 1e-12, "shear: {w} vs {want}");
    let st = s
        .forces
        .vertex_stress(&s.reference, &s.material, &s.geometry, 50);
    assert!(rel(st.constitutive.effective_membrane.0[(0, 1)], g * gam) < 1e-9);

    // The warp at 30° in the sheet: uniaxial tension along it gives E_d again.
    let th = std::f64::consts::PI / 6.0;
    let (c, sn) = (th.cos(), th.sin());
    let mut s30 = flat(false, 10, None, woven(Vec3::new(c, sn, 0.0), false));
    let (l1, l2) = ((1.0 + 2.0 * e).sqrt(), (1.0 - 2.0 * nu * e).sqrt());
    let x: Vec<Point3> = s30
        .rest()
        .iter()
        .map(|p| {
            // Coordinates along warp and weft, stretched, back.
            let (u, v) = (c * p.x + sn * p.y, -sn * p.x + c * p.y);
            let (u, v) = (l1 * u, l2 * v);
            Point3::new(c * u - sn * v, sn * u + c * v, 0.0)
        })
        .collect();
    let (w, _) = s30.eval(&x);
    assert!(rel(w, 0.5 * ed * e * e) < 1e-12, "30°: {w}");

    // The mesh, its deformation and the warp turned by 30° about z (tangent charts): the same
    // energy, forces turned.
    let rot = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), th);
    let g0 = irregular_square(8, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 7);
    let turned: Vec<Point3> = g0.positions.iter().map(|p| rot * p).collect();
    let options = cosserat::geometry::EstimatorOptions::default();
    let tangent = MaterialChart::Tangent { reference_shift: 0 };
    let mut a = prepared(Setup::with_options(
        &g0.positions,
        &g0.faces,
        tangent.clone(),
        options,
        ForceScheme::Variational,
        woven(Vec3::new(1.0, 0.2, 0.0), true),
    ));
    let mut b = prepared(Setup::with_options(
        &turned,
        &g0.faces,
        tangent,
        options,
        ForceScheme::Variational,
        woven(rot * Vec3::new(1.0, 0.2, 0.0), true),
    ));
    let xa: Vec<Point3> = a.rest().iter().map(deform).collect();
    let xb: Vec<Point3> = xa.iter().map(|p| rot * p).collect();
    let (wa, fa) = a.eval(&xa);
    let (wb, fb) = b.eval(&xb);
    assert!(rel(wa, wb) < 1e-12, "{wa} vs {wb}");
    let fa_turned: Vec<Vec3> = fa.iter().map(|f| rot * f).collect();
    assert!(max_diff(&fa_turned, &fb) < 1e-11 * max_norm(&fa));
}

/// (c) Independence of the chart: the global (u, v) chart and tangent charts with different
/// reference edges give the same energy and forces for an orthotropic material (its tensor is
/// built in each chart's components from the same 3-D warp).
#[test]
fn orthotropic_results_do_not_depend_on_the_chart_or_reference_edge() {
    // Bending-dominated, so that the vertex (chart-built) terms carry the energy and forces.
    let m = ortho(
        Vec3::new(0.6, 0.8, 0.3),
        FrameTensor::from_tensile(0.5, 0.2, 0.3, 0.04),
        FrameTensor::from_bending(0.03, 0.01, 0.2),
        FrameTensor {
            dd: 0.002,
            de: 0.0005,
            ee: 0.001,
            shear: 0.0004,
        },
    );
    let parts = |s: &mut Setup, x: &[Point3]| {
        s.reference.estimator.update(&s.topo, x, &mut s.geometry);
        let mut f = vec![Vec3::zeros(); x.len()];
        let e = s
            .forces
            .compute(&s.reference, &s.material, &s.geometry, x, &mut f);
        (e, f)
    };
    let mut base = flat(false, 8, Some(0), m);
    let x: Vec<Point3> = base.rest().iter().map(deform).collect();
    let (e0, f0) = parts(&mut base, &x);
    assert!(
        e0.bend > 0.2 * e0.total() && e0.coupling.abs() > 1e-4 * e0.total(),
        "{e0:?}"
    );
    for chart in [Some(1), Some(3), None] {
        let mut s = flat(false, 8, chart, m);
        let (e, f) = parts(&mut s, &x);
        let (db, dc) = (rel(e.bend, e0.bend), rel(e.coupling, e0.coupling));
        let df = max_diff(&f, &f0) / max_norm(&f0);
        println!("chart {chart:?}: bend {db:.2e}, coupling {dc:.2e}, forces {df:.2e}");
        assert!(
            db < 1e-10 && dc < 1e-10 && df < 1e-9,
            "chart {chart:?}: {db:e} {dc:e} {df:e}"
        );
    }
}

/// FD check of F = −∂E/∂r (central differences in a random direction).
fn check_fd(s: &mut Setup, what: &str) {
    super::forces::check_gradient(s, what, 0);
}

/// (d) The forces are the exact negative energy gradient for a general ν and for an orthotropic
/// material with coupling, on an irregular mesh, in a global and a tangent chart, with the P1
/// faces and with the jet membrane.
#[test]
fn general_forces_are_the_exact_negative_energy_gradient() {
    let nu = CosseratMaterial::try_new(1.0, 0.02, 0.05)
        .unwrap()
        .with_poisson(0.1)
        .unwrap();
    let woven = woven(Vec3::new(1.0, 0.4, 0.0), true);
    for (m, name) in [(nu, "nu = 0.1"), (woven, "orthotropic")] {
        for chart in [None, Some(2)] {
            // And with the jet membrane (docs/method.md §3.6), whose vertex strains meet the
            // general law's material axes.
            for membrane in [Membrane::Faces, Membrane::Jet { faces: 0.2 }] {
                let mut s = flat(false, 8, chart, m);
                s.forces.set_membrane(membrane);
                check_fd(&mut s, &format!("{name}, chart {chart:?}, {membrane:?}"));
            }
        }
    }
}

/// (e) A cylindrical bend (isometric roll of radius R) along the warp stores ½B_d/R² per unit
/// area, along the weft ½B_e/R², converging under refinement.
#[test]
fn cylindrical_bends_along_warp_and_weft_give_their_rigidities() {
    let r = 0.8;
    // Stretching stiff enough, bending soft: the roll is isometric.
    let mat = |warp: Vec3| {
        ortho(
            warp,
            FrameTensor::from_tensile(5.0, 3.0, 0.3, 1.0),
            FrameTensor::from_bending(0.03, 0.01, 0.2),
            FrameTensor::ZERO,
        )
    };
    for (warp, b, what) in [(Vec3::x(), 0.03, "warp"), (Vec3::y(), 0.01, "weft")] {
        let mut prev = Real::INFINITY;
        for n in [20, 40] {
            let mut s = flat(true, n, None, mat(warp));
            // Curvature along x: the bend is along the warp when the warp is x.
            let x: Vec<Point3> = s
                .rest()
                .iter()
                .map(|p| Point3::new(r * (p.x / r).sin(), p.y, r * (1.0 - (p.x / r).cos())))
                .collect();
            let (energy, _) = s.eval(&x);
            let expect = 0.5 * b / (r * r);
            let err = (energy / expect - 1.0).abs();
            println!("{what} roll n={n}: relative error {err:.3e}");
            assert!(
                err < 0.02 && err < prev,
                "{what} n={n}: {energy} vs {expect}"
            );
            prev = err;
        }
    }
    // Pointwise, exactly: κ_dd = k, κ_ee = 0 gives W = ½B_d k² and ½B_e k² the other way.
    let m = mat(Vec3::x());
    let ai = Contravariant2::new(1.0, 0.0, 0.0, 1.0);
    let axes = MaterialAxes {
        warp: Vec2::new(1.0, 0.0),
        weft: Vec2::new(0.0, 1.0),
    };
    let k = 0.5;
    for (kap, b) in [
        (Covariant2::new(k, 0.0, 0.0, 0.0), 0.03),
        (Covariant2::new(0.0, 0.0, 0.0, k), 0.01),
    ] {
        let w = energy_density_at(
            &m,
            &ai,
            &axes,
            &Strain {
                stretch: Covariant2::zeros(),
                bend: kap,
            },
        );
        assert!(rel(w.bend, 0.5 * b * k * k) < 1e-15, "{w:?}");
    }
}

/// The energy of every general material is positive for random strains, metrics and axes.
#[test]
fn general_energies_are_positive() {
    let mut rng = Lcg(3);
    let ms = [
        woven(Vec3::x(), true),
        CosseratMaterial::try_new(1.0, 0.1, 0.2)
            .unwrap()
            .with_poisson(-0.5)
            .unwrap(),
        CosseratMaterial::try_new(1.0, 0.1, 0.2)
            .unwrap()
            .with_poisson(0.9)
            .unwrap(),
    ];
    for m in ms {
        for _ in 0..300 {
            let t = Mat3x2::from_fn(|_, _| rng.next()) + Mat3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
            let Some(rest) = Metric::try_from_lower(Covariant2(t.transpose() * t), 1e-3) else {
                continue;
            };
            let axes = MaterialAxes::from_warp(&t, &rest, &rng.vec())
                .unwrap_or_else(|_| MaterialAxes::of_chart(&rest));
            let s = Strain {
                stretch: Covariant2::new(rng.next(), 0.0, 0.0, rng.next()) + {
                    let o = rng.next();
                    Covariant2::new(0.0, o, o, 0.0)
                },
                bend: {
                    let o = rng.next();
                    Covariant2::new(rng.next(), o, o, rng.next())
                },
            };
            let w = energy_density_at(&m, &rest.upper, &axes, &s);
            assert!(w.total() > 0.0 && w.stretch > 0.0 && w.bend > 0.0, "{w:?}");
        }
    }
}

/// The typed refusals: a warp normal to the sheet, and the paper's scheme with a general law.
#[test]
fn degenerate_warp_and_paper_scheme_are_refused() {
    let g = irregular_square(4, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 7);
    let mesh = || Mesh::try_new(g.positions.clone(), &g.faces).unwrap();
    let options = SimOptions {
        chart: MaterialChart::Global(g.material.clone().unwrap()),
        skip_stability_check: true,
        dt: cosserat::sim::TimeStep::Fixed(1e-4),
        ..SimOptions::default()
    };
    let e =
        Simulation::try_new(mesh(), woven(Vec3::z(), false), vec![], vec![], &options).unwrap_err();
    assert!(
        matches!(e, SimError::Material(MaterialError::DegenerateWarp { site: WarpSite::Vertex(v), ratio }) if v.0 == 0 && ratio < 1e-12),
        "{e:?}"
    );
    assert!(e.to_string().contains("vertex 0"), "{e}");
    let paper = SimOptions {
        scheme: ForceScheme::PaperDivergence,
        estimator: cosserat::geometry::EstimatorOptions {
            kind: EstimatorKind::Paper,
            ..Default::default()
        },
        ..options.clone()
    };
    let nu = CosseratMaterial::paper_set_a().with_poisson(0.2).unwrap();
    let e = Simulation::try_new(mesh(), nu, vec![], vec![], &paper).unwrap_err();
    assert!(
        matches!(e, SimError::ForceSetup(ForceSetupError::PaperNeedsPaperLaw)),
        "{e:?}"
    );
    // The simulation of a preset runs (warp x in the sheet).
    let denim = presets::find("denim").unwrap().material(Vec3::x()).unwrap();
    let sim = Simulation::try_new(mesh(), denim, vec![], vec![], &options).unwrap();
    assert_eq!(sim.material().orthotropy.unwrap().warp, Vec3::x());
    let e = CosseratMaterial::paper_set_a()
        .with_poisson(1.0)
        .unwrap_err();
    assert!(matches!(
        e,
        MaterialError::OutOfRange {
            parameter: Parameter::Poisson,
            ..
        }
    ));
}
