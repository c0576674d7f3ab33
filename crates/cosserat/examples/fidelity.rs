use cosserat::forces::{ForceScheme, InternalForces};
use cosserat::geometry::{
    EstimatorOptions, HessianRule, MaterialChart, ReferenceGeometry, StepGeometry,
};
use cosserat::material::CosseratMaterial;
use cosserat::math::{Point3, Vec2, Vec3};
use cosserat::mesh::build::{disk, irregular_square, paper_grid, GeneratedMesh};
use cosserat::mesh::MeshTopology;

fn patch(mesh: &GeneratedMesh, rule: HessianRule, field: usize) -> f64 {
    let n = mesh.positions.len();
    let topo = MeshTopology::from_faces(n, &mesh.faces).unwrap();
    let chart = MaterialChart::Global(mesh.material.clone().unwrap());
    let opts = EstimatorOptions {
        hessian: rule,
        ..Default::default()
    };
    let reference = ReferenceGeometry::new(&topo, &mesh.positions, &chart, opts).unwrap();
    let mut internal = InternalForces::new(&topo, &reference, ForceScheme::Variational).unwrap();
    let m = if std::env::var("PHI").is_ok() {
        CosseratMaterial::try_new(1.0, 1.0, 0.5).unwrap()
    } else {
        CosseratMaterial::try_new(1e-30, 1.0, 0.0).unwrap()
    };
    let k: f64 = std::env::var("K")
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-6);
    let c = mesh
        .positions
        .iter()
        .fold(Vec3::zeros(), |s, p| s + p.coords)
        / n as f64;
    let (ca, sa) = (0.5f64.cos(), 0.5f64.sin());
    let x: Vec<Point3> = mesh
        .positions
        .iter()
        .map(|p| {
            let d = p - Point3::from(c);
            let (u, v) = (ca * d.x + sa * d.y, -sa * d.x + ca * d.y);
            let w = match field {
                0 => 0.5 * k * u * u,
                1 => 0.5 * k * (u * u + v * v),
                _ => k * u * v,
            };
            p + Vec3::z() * w
        })
        .collect();
    let mut g = StepGeometry::default();
    reference.estimator.update(&topo, &x, &mut g);
    let mut f = vec![Vec3::zeros(); n];
    internal.compute(&reference, &m, &g, &x, &mut f);
    if std::env::var("ODD").is_ok() {
        let x2: Vec<Point3> = mesh
            .positions
            .iter()
            .zip(&x)
            .map(|(p, q)| p - (q - p))
            .collect();
        reference.estimator.update(&topo, &x2, &mut g);
        let mut f2 = vec![Vec3::zeros(); n];
        internal.compute(&reference, &m, &g, &x2, &mut f2);
        for i in 0..n {
            f[i] = 0.5 * (f[i] - f2[i]);
        }
    }
    let d = topo.boundary_distance();
    let mut mx: f64 = 0.0;
    for i in 0..n {
        if d[i] >= 3 {
            mx = mx.max(if std::env::var("XY").is_ok() {
                f[i].xy().norm()
            } else {
                f[i].z.abs()
            });
        }
    }
    mx / (3.0 * k)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(|s| s.as_str()).unwrap_or("patch");
    if what == "estim" {
        estim();
    }
    if what == "plate" {
        for n in [8, 16, 32, 64] {
            let g = cosserat::experiments::simply_supported_plate(n, false);
            let i = cosserat::experiments::simply_supported_plate(n, true);
            println!(
                "SS n={n}: grid {:+.3}% ({} it) irr {:+.3}% ({} it)",
                100.0 * g.relative_error,
                g.iterations,
                100.0 * i.relative_error,
                i.iterations
            );
        }
        for n in [8, 16, 32] {
            let w = cosserat::experiments::cantilever_strip(n, 4.0, false);
            let nar = cosserat::experiments::cantilever_strip(n, 0.25, false);
            println!(
                "cantilever n={n}: wide {:+.3}% narrow {:+.3}%",
                100.0 * w.relative_error,
                100.0 * nar.relative_error
            );
        }
    }
    if what == "patch" {
        for rule in [HessianRule::Jet, HessianRule::DualCell] {
            for n in [16, 32] {
                let g = paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
                let ir = irregular_square(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 7);
                let dk = disk(n / 2, 1.0);
                let r: Vec<String> = [&g, &ir, &dk]
                    .iter()
                    .map(|m| {
                        format!(
                            "{:.2e} {:.2e} {:.2e}",
                            patch(m, rule, 0),
                            patch(m, rule, 1),
                            patch(m, rule, 2)
                        )
                    })
                    .collect();
                println!(
                    "{:?} n={n}: grid [{}] irr [{}] disk [{}]",
                    rule, r[0], r[1], r[2]
                );
            }
        }
    }
}

pub fn estim() {
    use cosserat::analytic::surface_by_name;
    use cosserat::validation::{covariant_case, run_case, MeshKind};
    for rule in [HessianRule::Jet, HessianRule::DualCell] {
        for name in ["saddle", "sphere", "torus", "cylinder"] {
            for mesh in [MeshKind::Grid, MeshKind::Irregular] {
                let mut line = format!("{rule:?} {name} {mesh:?}:");
                for n in [20, 40, 80] {
                    let opts = EstimatorOptions {
                        hessian: rule,
                        ..Default::default()
                    };
                    let s = surface_by_name(name).unwrap();
                    let c = run_case(s.as_ref(), mesh, n, opts).unwrap();
                    let cov = covariant_case(s.as_ref(), mesh, n, opts)
                        .map(|c| c.interior_relative_error)
                        .unwrap_or(f64::NAN);
                    line += &format!(
                        " n{n} a {:.1e}/{:.1e} b {:.1e}/{:.1e} G {:.1e}/{:.1e} cov {:.1e} |",
                        c.metric.all.max,
                        c.metric.interior.max,
                        c.curvature.all.max,
                        c.curvature.interior.max,
                        c.christoffel.all.max,
                        c.christoffel.interior.max,
                        cov
                    );
                }
                println!("{line}");
            }
        }
    }
}
