//! Internal forces: energy consistency, rest and rigid-motion invariance, and the stability of the
//! discretization itself (the stiffness spectrum of a small plate), for both force schemes.

use cosserat::forces::{ForceScheme, InternalForces};
use cosserat::geometry::{
    EstimatorKind, EstimatorOptions, HessianRule, JetOrder, JetStencil, MaterialChart,
    ReferenceGeometry, StepGeometry,
};
use cosserat::material::CosseratMaterial;
use cosserat::math::{Point3, Real, Vec2, Vec3};
use cosserat::mesh::build::{irregular_square, paper_grid};
use cosserat::mesh::MeshTopology;

/// A rest state with its evaluator.
pub struct Setup {
    pub topo: MeshTopology,
    pub reference: ReferenceGeometry,
    pub forces: InternalForces,
    pub geometry: StepGeometry,
    pub material: CosseratMaterial,
}

impl Setup {
    pub fn new(
        positions: &[Point3],
        faces: &[[u32; 3]],
        chart: MaterialChart,
        kind: EstimatorKind,
        stencil: JetStencil,
        scheme: ForceScheme,
        material: CosseratMaterial,
    ) -> Self {
        let options = EstimatorOptions {
            kind,
            stencil,
            reference_shift: 0,
            ..EstimatorOptions::default()
        };
        Self::with_options(positions, faces, chart, options, scheme, material)
    }

    /// As [`Self::new`] with every estimator option given.
    pub fn with_options(
        positions: &[Point3],
        faces: &[[u32; 3]],
        chart: MaterialChart,
        options: EstimatorOptions,
        scheme: ForceScheme,
        material: CosseratMaterial,
    ) -> Self {
        let topo = MeshTopology::from_faces(positions.len(), faces).unwrap();
        let reference = ReferenceGeometry::new(&topo, positions, &chart, options).unwrap();
        let forces = InternalForces::new(&topo, &reference, scheme).unwrap();
        let geometry = StepGeometry::default();
        Self {
            topo,
            reference,
            forces,
            geometry,
            material,
        }
    }

    /// Flat unit-square sheet, z = 0, chart = (x, y).
    pub fn flat(
        grid: bool,
        n: usize,
        kind: EstimatorKind,
        scheme: ForceScheme,
        m: CosseratMaterial,
    ) -> Self {
        Self::flat_with(grid, n, kind, JetStencil::default(), scheme, m)
    }

    pub fn flat_with(
        grid: bool,
        n: usize,
        kind: EstimatorKind,
        stencil: JetStencil,
        scheme: ForceScheme,
        m: CosseratMaterial,
    ) -> Self {
        let g = if grid {
            paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0))
        } else {
            irregular_square(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 7)
        };
        let uv = g.material.clone().unwrap();
        Self::new(
            &g.positions,
            &g.faces,
            MaterialChart::Global(uv),
            kind,
            stencil,
            scheme,
            m,
        )
    }

    /// Energy and forces at `positions`.
    pub fn eval(&mut self, positions: &[Point3]) -> (Real, Vec<Vec3>) {
        self.reference
            .estimator
            .update(&self.topo, positions, &mut self.geometry);
        let mut f = vec![Vec3::zeros(); positions.len()];
        let e = self.forces.compute(
            &self.reference,
            &self.material,
            &self.geometry,
            positions,
            &mut f,
        );
        (e.total(), f)
    }

    pub fn rest(&self) -> Vec<Point3> {
        self.reference.rest_positions.clone()
    }
}

/// Deterministic pseudo-random numbers in [−1, 1).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
    }
    pub fn vec(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
}

fn material() -> CosseratMaterial {
    CosseratMaterial::try_new(1.0, 0.02, 0.05).unwrap()
}

/// A smooth, large deformation of the flat sheet: stretch, bend and twist.
pub fn deform(p: &Point3) -> Point3 {
    let (x, y) = (p.x, p.y);
    Point3::new(
        1.1 * x + 0.05 * y * y,
        0.95 * y + 0.03 * x * y,
        0.3 * (x * x - 0.5 * y) + 0.1 * x * y,
    )
}

/// The finite-difference check of F = −∂E/∂r at [`deform`] of the rest state: central
/// differences of the energy along a random direction for ε = 1e-2 … 1e-6 must reach 1e-7
/// relative and fall by more than 50× per decade from ε = 1e-2 (`from` = 0) or 1e-3
/// (`from` = 1) to 1e-4 (the difference formula's own O(ε²)).
pub fn check_gradient(s: &mut Setup, what: &str, from: usize) {
    let x: Vec<Point3> = s.rest().iter().map(deform).collect();
    let (e0, f) = s.eval(&x);
    assert!(e0.abs() > 1e-3, "{what}: non-trivial energy {e0}");
    let mut rng = Lcg(11);
    let dir: Vec<Vec3> = (0..x.len()).map(|_| rng.vec()).collect();
    let analytic: Real = -f.iter().zip(&dir).map(|(f, d)| f.dot(d)).sum::<Real>();
    assert!(
        analytic.abs() > 1e-3,
        "{what}: non-vacuous directional derivative {analytic}"
    );
    let mut errs = Vec::new();
    for eps in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
        let plus: Vec<Point3> = x.iter().zip(&dir).map(|(p, d)| p + d * eps).collect();
        let minus: Vec<Point3> = x.iter().zip(&dir).map(|(p, d)| p - d * eps).collect();
        let fd = (s.eval(&plus).0 - s.eval(&minus).0) / (2.0 * eps);
        errs.push(((fd - analytic) / analytic).abs());
    }
    let best = errs.iter().cloned().fold(Real::INFINITY, Real::min);
    assert!(best < 1e-7, "{what}: relative errors {errs:?}");
    for k in from..3 {
        assert!(
            errs[k] / errs[k + 1] > 50.0,
            "{what}: no O(eps^2) drop at {k}: {errs:?}"
        );
    }
}

#[test]
fn variational_forces_are_the_exact_negative_energy_gradient() {
    // Measured (dual-cell operator, grid): 1.35, 1.4e-2, 1.4e-4, 1.4e-6, 1.4e-8: the central
    // difference's own O(ε²) error, falling 100× per decade down to ε = 1e-6, so the forces
    // are the energy's gradient to well below that.
    for grid in [true, false] {
        let mut s = Setup::flat(
            grid,
            8,
            EstimatorKind::Jet,
            ForceScheme::Variational,
            material(),
        );
        check_gradient(&mut s, &format!("grid={grid}"), 0);
    }
}

/// The estimators each force scheme is paired with: the jet for the variational forces, the
/// paper's estimators for the paper's divergence form.
fn estimator_for(scheme: ForceScheme) -> EstimatorKind {
    if scheme == ForceScheme::Variational {
        EstimatorKind::Jet
    } else {
        EstimatorKind::Paper
    }
}

#[test]
fn rest_state_feels_no_force_flat_and_curved() {
    for scheme in [ForceScheme::Variational, ForceScheme::PaperDivergence] {
        let kind = estimator_for(scheme);
        let mut s = Setup::flat(true, 10, kind, scheme, material());
        let (_, f) = s.eval(&s.rest());
        let max = f.iter().map(|v| v.norm()).fold(0.0, Real::max);
        assert!(max < 1e-14, "{scheme:?} flat rest force {max}");
        // Curved rest shape: the deformed sheet taken as the rest state.
        let g = paper_grid(10, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
        let curved: Vec<Point3> = g.positions.iter().map(deform).collect();
        let mut c = Setup::new(
            &curved,
            &g.faces,
            MaterialChart::Global(g.material.unwrap()),
            kind,
            JetStencil::default(),
            scheme,
            material(),
        );
        let (e, f) = c.eval(&curved);
        let max = f.iter().map(|v| v.norm()).fold(0.0, Real::max);
        assert!(
            max < 1e-13 && e.abs() < 1e-20,
            "{scheme:?} curved rest force {max}, energy {e}"
        );
    }
}

#[test]
fn rigid_motions_give_zero_force_and_rotations_are_equivariant() {
    let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
    let shift = Vec3::new(0.4, -2.0, 1.5);
    for scheme in [ForceScheme::Variational, ForceScheme::PaperDivergence] {
        let kind = estimator_for(scheme);
        let mut s = Setup::flat(false, 10, kind, scheme, material());
        let rest = s.rest();
        let moved: Vec<Point3> = rest.iter().map(|p| rot * p + shift).collect();
        let (_, f) = s.eval(&moved);
        let max = f.iter().map(|v| v.norm()).fold(0.0, Real::max);
        assert!(max < 1e-12, "{scheme:?}: rigid-motion force {max}");
        let x: Vec<Point3> = rest.iter().map(deform).collect();
        let (_, fx) = s.eval(&x);
        let xr: Vec<Point3> = x.iter().map(|p| rot * p + shift).collect();
        let (_, fr) = s.eval(&xr);
        let scale = fx.iter().map(|v| v.norm()).fold(0.0, Real::max);
        let err = fx
            .iter()
            .zip(&fr)
            .map(|(a, b)| (rot * a - b).norm())
            .fold(0.0, Real::max);
        assert!(
            err < 1e-11 * scale,
            "{scheme:?}: equivariance error {err} (scale {scale})"
        );
    }
}

#[test]
fn variational_forces_balance_linear_and_angular_momentum() {
    let mut s = Setup::flat(
        false,
        12,
        EstimatorKind::Jet,
        ForceScheme::Variational,
        material(),
    );
    let x: Vec<Point3> = s.rest().iter().map(deform).collect();
    let (_, f) = s.eval(&x);
    let total: Vec3 = f.iter().sum();
    let torque: Vec3 = x.iter().zip(&f).map(|(p, f)| p.coords.cross(f)).sum();
    let scale: Real = f.iter().map(|v| v.norm()).sum();
    let tscale: Real = x
        .iter()
        .zip(&f)
        .map(|(p, f)| p.coords.norm() * f.norm())
        .sum();
    assert!(scale > 1e-2);
    assert!(total.norm() < 1e-13 * scale, "net force {}", total.norm());
    assert!(
        torque.norm() < 1e-13 * tscale,
        "net torque {}",
        torque.norm()
    );
}

/// K = −∂F/∂r over the free degrees of freedom by central differences (DOF order: vertex-major,
/// x y z).
pub fn stiffness(s: &mut Setup, at: &[Point3], free: &[bool]) -> nalgebra::DMatrix<Real> {
    let dofs: Vec<(usize, usize)> = (0..at.len())
        .filter(|&i| free[i])
        .flat_map(|i| (0..3).map(move |k| (i, k)))
        .collect();
    let m = dofs.len();
    let mut k = nalgebra::DMatrix::zeros(m, m);
    let eps = 1e-6;
    let mut x = at.to_vec();
    for (col, &(i, c)) in dofs.iter().enumerate() {
        x[i][c] += eps;
        let (_, fp) = s.eval(&x);
        x[i][c] -= 2.0 * eps;
        let (_, fm) = s.eval(&x);
        x[i][c] += eps;
        for (row, &(j, d)) in dofs.iter().enumerate() {
            k[(row, col)] = -(fp[j][d] - fm[j][d]) / (2.0 * eps);
        }
    }
    k
}

/// The out-of-plane (z) block of a stiffness matrix in vertex-major x y z order. At a flat rest
/// state the in-plane and out-of-plane motions decouple, so this is the bending stiffness.
pub fn z_block(k: &nalgebra::DMatrix<Real>) -> nalgebra::DMatrix<Real> {
    let m = k.nrows() / 3;
    nalgebra::DMatrix::from_fn(m, m, |r, c| k[(3 * r + 2, 3 * c + 2)])
}

/// Smallest real part of the spectrum, relative asymmetry ‖K − Kᵀ‖/‖K‖, and largest |λ|.
pub fn spectrum(k: &nalgebra::DMatrix<Real>) -> (Real, Real, Real) {
    let asym = (k - k.transpose()).norm() / k.norm();
    let ev = k.complex_eigenvalues();
    let min_re = ev.iter().map(|z| z.re).fold(Real::INFINITY, Real::min);
    let max_abs = ev.iter().map(|z| z.norm()).fold(0.0, Real::max);
    (min_re, asym, max_abs)
}

/// Stability of the discretization itself (issue: "every eigenvalue must have a positive real
/// part"): K = −∂F/∂r at the flat rest state of a 12×12 plate on the paper's grid and on the
/// irregular mesh, simply supported (boundary ring fixed) and clamped (two rings fixed).
///
/// Measured (ζ = ξ = 1, φ = 0): the variational scheme's smallest eigenvalue is 0.258 (SS) and
/// 0.370 (clamped) on the grid, 0.255 / 0.376 on the irregular mesh, all in-plane; its bending
/// block's smallest is 7.91 (grid) and 7.90 (irregular) with the dual-cell operator against the
/// continuum 4π⁴D h² = 8.12 (the point jet: 7.3); the asymmetry ‖K − Kᵀ‖/‖K‖ is at the
/// finite-difference noise level (≤ 4e-11). The paper's
/// divergence scheme has eigenvalues with negative real part down to −35.8 (SS, grid) and −42.5
/// (SS, irregular), i.e. modes that grow at any dt, and an asymmetry of 0.49 / 0.84.
#[test]
fn plate_stiffness_spectrum() {
    let m = CosseratMaterial::try_new(1.0, 1.0, 0.0).unwrap();
    for grid in [true, false] {
        for rings in [0u32, 1] {
            let mut s = Setup::flat_with(
                grid,
                12,
                EstimatorKind::Jet,
                JetStencil::TwoRing,
                ForceScheme::Variational,
                m,
            );
            let d = s.topo.boundary_distance();
            let free: Vec<bool> = d.iter().map(|&x| x > rings).collect();
            let rest = s.rest();
            let k = stiffness(&mut s, &rest, &free);
            let (min_re, asym, _) = spectrum(&k);
            let (bend_min, _, _) = spectrum(&z_block(&k));
            assert!(
                min_re > 0.2,
                "variational grid={grid} rings={rings}: min Re {min_re}"
            );
            assert!(asym < 1e-9, "variational asymmetry {asym}");
            if rings == 0 {
                // Lowest SS bending eigenvalue against the continuum 4π⁴ D h² (D = 3ξ, h = 1/12).
                let continuum = 4.0 * std::f64::consts::PI.powi(4) * 3.0 / 144.0;
                // Measured: −2.6 % (grid), −2.7 % (irregular) with the dual-cell operator.
                // (A plain least-squares face fit instead of the corner-interpolating one had a
                // sub-lattice mode at −58 %: this bound is what caught it.)
                assert!(
                    (bend_min / continuum - 1.0).abs() < 0.05,
                    "bending {bend_min} vs {continuum}"
                );
            }
        }
        let mut p = Setup::flat(
            grid,
            12,
            EstimatorKind::Paper,
            ForceScheme::PaperDivergence,
            m,
        );
        let d = p.topo.boundary_distance();
        let free: Vec<bool> = d.iter().map(|&x| x > 0).collect();
        let rest = p.rest();
        let k = stiffness(&mut p, &rest, &free);
        let (min_re, asym, _) = spectrum(&k);
        assert!(
            min_re < -10.0,
            "paper scheme grid={grid}: expected growing modes, min Re {min_re}"
        );
        assert!(asym > 0.3, "paper scheme asymmetry {asym}");
    }
}

/// The plate stiffness with cubic jets (`JetOrder::Cubic`): symmetric, positive definite with the
/// boundary fixed, and a lowest simply supported bending eigenvalue near the continuum's.
/// Measured at 12×12: smallest eigenvalue 0.258 / 0.255 (grid / irregular, boundary ring
/// fixed), against the quadratic jet's > 0.2 bound in `plate_stiffness_spectrum`.
#[test]
fn plate_stiffness_spectrum_cubic_jets() {
    let m = CosseratMaterial::try_new(1.0, 1.0, 0.0).unwrap();
    let continuum = 4.0 * std::f64::consts::PI.powi(4) * 3.0 / 144.0;
    for grid in [true, false] {
        for rings in [0u32, 1] {
            let g = if grid {
                paper_grid(12, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0))
            } else {
                irregular_square(12, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 7)
            };
            let options = EstimatorOptions {
                order: JetOrder::Cubic,
                hessian: HessianRule::Jet,
                ..EstimatorOptions::default()
            };
            let mut s = Setup::with_options(
                &g.positions,
                &g.faces,
                MaterialChart::Global(g.material.clone().unwrap()),
                options,
                ForceScheme::Variational,
                m,
            );
            let d = s.topo.boundary_distance();
            let free: Vec<bool> = d.iter().map(|&x| x > rings).collect();
            let rest = s.rest();
            let k = stiffness(&mut s, &rest, &free);
            let (min_re, asym, _) = spectrum(&k);
            let (bend_min, _, _) = spectrum(&z_block(&k));
            println!(
                "cubic grid={grid} rings={rings}: min Re {min_re:.4}, asym {asym:.2e}, \
                 lowest bending {bend_min:.4} ({:+.1}% of continuum)",
                100.0 * (bend_min / continuum - 1.0)
            );
            assert!(
                min_re > 0.2,
                "cubic grid={grid} rings={rings}: min Re {min_re}"
            );
            assert!(asym < 1e-9, "cubic asymmetry {asym}");
            if rings == 0 {
                // Measured −19.2 % (grid) and −18.0 % (irregular); the quadratic jet: see
                // `plate_stiffness_spectrum` (within 15 %).
                assert!(
                    (bend_min / continuum - 1.0).abs() < 0.25,
                    "cubic bending {bend_min} vs {continuum}"
                );
            }
        }
    }
}

#[test]
#[ignore = "measurement printout"]
fn print_plate_spectra() {
    for (scheme, stencil) in [
        (ForceScheme::Variational, JetStencil::Adaptive),
        (ForceScheme::Variational, JetStencil::TwoRing),
        (ForceScheme::PaperDivergence, JetStencil::Adaptive),
    ] {
        for grid in [true, false] {
            for (label, rings) in [
                ("SS (boundary ring fixed)", 0u32),
                ("clamped (two rings fixed)", 1),
            ] {
                let kind = estimator_for(scheme);
                let mut s = Setup::flat_with(
                    grid,
                    12,
                    kind,
                    stencil,
                    scheme,
                    CosseratMaterial::try_new(1.0, 1.0, 0.0).unwrap(),
                );
                let d = s.topo.boundary_distance();
                let free: Vec<bool> = d.iter().map(|&x| x > rings).collect();
                let rest = s.rest();
                let k = stiffness(&mut s, &rest, &free);
                let (min_re, asym, max_abs) = spectrum(&k);
                let zb = z_block(&k);
                let (zmin, _, _) = spectrum(&zb);
                println!("{scheme:?} {stencil:?} grid={grid} {label}: min Re λ = {min_re:.4e}, bending min Re λ = {zmin:.4e}, max |λ| = {max_abs:.4e}, asym = {asym:.3e}");
            }
        }
    }
}

#[test]
#[ignore = "diagnostic printout"]
fn print_soft_mode() {
    let mut s = Setup::flat_with(
        true,
        12,
        EstimatorKind::Jet,
        JetStencil::TwoRing,
        ForceScheme::Variational,
        CosseratMaterial::try_new(1.0, 1.0, 0.0).unwrap(),
    );
    let d = s.topo.boundary_distance();
    let free: Vec<bool> = d.iter().map(|&x| x > 0).collect();
    let rest = s.rest();
    let k = stiffness(&mut s, &rest, &free);
    let k = if std::env::var("ZBLOCK").is_ok() {
        // Embed the z block back in 3×3 (x, y rows zero) for the printout below.
        let zb = z_block(&k);
        let mut e = nalgebra::DMatrix::<Real>::identity(k.nrows(), k.ncols()) * 1e6;
        for a in 0..zb.nrows() {
            for b in 0..zb.ncols() {
                e[(3 * a + 2, 3 * b + 2)] = zb[(a, b)];
            }
        }
        e
    } else {
        k
    };
    let ks = (&k + k.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(ks);
    let mut idx: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    for &m in idx.iter().take(6) {
        let v = eig.eigenvectors.column(m);
        let z: Real = (0..v.len())
            .filter(|r| r % 3 == 2)
            .map(|r| v[r] * v[r])
            .sum();
        println!("λ = {:.4e}, z fraction {:.3}", eig.eigenvalues[m], z);
    }
    let m = idx[0];
    let v = eig.eigenvectors.column(m);
    let frees: Vec<usize> = (0..rest.len()).filter(|&i| free[i]).collect();
    for j in (1..12).rev() {
        let mut line = String::new();
        for i in 1..12 {
            let vid = j * 13 + i;
            let pos = frees.iter().position(|&f| f == vid).unwrap();
            let c = if (0..3).map(|k| v[3 * pos + k].abs()).sum::<Real>() > 0.0 {
                v[3 * pos + 2]
            } else {
                0.0
            };
            line += &format!("{:6.2}", c * 10.0);
        }
        println!("{line}");
    }
}

/// The engineering constants through the discrete energy (material docs, spec §2): a uniaxial
/// stretch (Green strain e along x, the lateral strain −e/3 that leaves N′^11 = 0) stores
/// ½ Y e² per unit area with Y = Eh = 8ζ/3; an isometric roll onto a cylinder of radius R stores
/// ½ D/R² per unit area with D = 3ξ (measured relative errors 2.4e-3 and 5.9e-4 at n = 20 and 40).
#[test]
fn uniaxial_stretch_gives_young_and_cylindrical_bend_gives_d() {
    let m = CosseratMaterial::try_new(2.0, 0.01, 0.0).unwrap();
    let mut s = Setup::flat(false, 10, EstimatorKind::Jet, ForceScheme::Variational, m);
    let e: Real = 0.02;
    let (l1, l2) = ((1.0 + 2.0 * e).sqrt(), (1.0 - 2.0 * e / 3.0).sqrt());
    let x: Vec<Point3> = s
        .rest()
        .iter()
        .map(|p| Point3::new(l1 * p.x, l2 * p.y, 0.0))
        .collect();
    let (energy, _) = s.eval(&x);
    let young = m.youngs_modulus_2d();
    assert!((young - 8.0 * 2.0 / 3.0).abs() < 1e-14);
    assert!(
        (energy / (0.5 * young * e * e) - 1.0).abs() < 1e-12,
        "{energy}"
    );

    let r = 0.8;
    let mut prev = Real::INFINITY;
    for n in [20, 40] {
        let mut s = Setup::flat(true, n, EstimatorKind::Jet, ForceScheme::Variational, m);
        let x: Vec<Point3> = s
            .rest()
            .iter()
            .map(|p| Point3::new(r * (p.x / r).sin(), p.y, r * (1.0 - (p.x / r).cos())))
            .collect();
        let (energy, _) = s.eval(&x);
        let expect = 0.5 * m.bending_stiffness() / (r * r);
        let err = (energy / expect - 1.0).abs();
        println!("roll n={n}: relative error {err:.3e}");
        assert!(err < 0.02 && err < prev, "n={n}: {energy} vs {expect}");
        prev = err;
    }
}

/// The paper's divergence forces against the negative gradient of the discrete energy that its
/// own estimators define, on a smooth deformation of a plate with the boundary fixed:
/// r = ‖F + ∇E‖/‖∇E‖ over the free vertices, and the projection ratio ⟨F, −∇E⟩/‖∇E‖².
/// Run with `cargo test --release -p cosserat --test it paper_consistency -- --ignored
/// --nocapture`.
#[test]
#[ignore = "measurement printout"]
fn paper_consistency_under_refinement() {
    for n in [10, 20, 40] {
        let m = CosseratMaterial::try_new(1.0, 0.02, 0.0).unwrap();
        let mut s = Setup::flat(
            true,
            n,
            EstimatorKind::Paper,
            ForceScheme::PaperDivergence,
            m,
        );
        let rest = s.rest();
        let d = s.topo.boundary_distance();
        let x: Vec<Point3> = rest
            .iter()
            .zip(&d)
            .map(|(p, &dist)| {
                if dist == 0 {
                    *p
                } else {
                    let w = 0.05
                        * (std::f64::consts::PI * p.x).sin()
                        * (std::f64::consts::PI * p.y).sin();
                    Point3::new(p.x + 0.3 * w, p.y - 0.2 * w, w)
                }
            })
            .collect();
        let (_, f) = s.eval(&x);
        let eps = 1e-6;
        let (mut num, mut den, mut dot) = (0.0, 0.0, 0.0);
        let mut y = x.clone();
        for i in 0..x.len() {
            if d[i] == 0 {
                continue;
            }
            for c in 0..3 {
                y[i][c] += eps;
                let ep = s.eval(&y).0;
                y[i][c] -= 2.0 * eps;
                let em = s.eval(&y).0;
                y[i][c] += eps;
                let g = (ep - em) / (2.0 * eps);
                num += (f[i][c] + g).powi(2);
                den += g * g;
                dot += -f[i][c] * g;
            }
        }
        // The same deformation under the (converged, energy-consistent) variational scheme.
        let mut v = Setup::flat(true, n, EstimatorKind::Jet, ForceScheme::Variational, m);
        let (_, fv) = v.eval(&x);
        let (mut dn, mut dd, mut dp) = (0.0, 0.0, 0.0);
        for i in 0..x.len() {
            if d[i] >= 3 {
                dn += (f[i] - fv[i]).norm_squared();
                dd += fv[i].norm_squared();
                dp += f[i].norm_squared();
            }
        }
        println!("  interior ‖F_paper‖/‖F_var‖ = {:.3e}", (dp / dd).sqrt());
        println!(
            "paper scheme n={n}: ‖F + ∇E‖/‖∇E‖ = {:.3e}, ⟨F, −∇E⟩/‖∇E‖² = {:.4}, interior ‖F − F_var‖/‖F_var‖ = {:.3e}",
            (num / den).sqrt(),
            dot / den,
            (dn / dd).sqrt()
        );
    }
}

/// Force densities F_i/A_i of smooth fields at interior vertices of the paper's grid, against
/// the continuum: u = (½e x², 0, 0) gives div N′ = 3ζe along x; w = e r⁴ gives −D Δ²w = −64·3ξe.
/// With mixed Voronoi areas (h² at every vertex of this grid) the variational membrane density
/// is pointwise right at valence-4 and valence-8 vertices alike (with barycentric areas it was
/// 0.75× and 1.5×); its bending density alternates 1.21× / 0.75× between the two kinds of
/// vertex at every resolution (a weakly consistent stencil: the static plate converges). The
/// paper's strong form is pointwise right in this smooth interior.
/// The force densities F_i / A_i (force per rest area, per vertex) of the `n × n` paper grid
/// over the unit square with material `m`, at its rest positions moved by `field`.
fn grid_force_densities(
    n: usize,
    kind: EstimatorKind,
    scheme: ForceScheme,
    m: CosseratMaterial,
    field: impl Fn(&Point3) -> Point3,
) -> Vec<Vec3> {
    let mut s = Setup::flat(true, n, kind, scheme, m);
    let x: Vec<Point3> = s.rest().iter().map(field).collect();
    let (_, f) = s.eval(&x);
    f.iter()
        .zip(&s.reference.rest_areas)
        .map(|(f, &a)| f / a)
        .collect()
}

#[test]
fn force_densities_of_smooth_fields_on_the_paper_grid() {
    let e0 = 1e-3;
    for (kind, scheme) in [
        (EstimatorKind::Paper, ForceScheme::PaperDivergence),
        (EstimatorKind::Jet, ForceScheme::Variational),
    ] {
        let n = 20;
        let c = (n / 2) * (n + 1) + n / 2;
        let membrane = CosseratMaterial::try_new(1.0, 0.0, 0.0).unwrap();
        let d = grid_force_densities(n, kind, scheme, membrane, |p| {
            Point3::new(p.x + 0.5 * e0 * p.x * p.x, p.y, 0.0)
        });
        for v in [c, c + 1] {
            assert!(
                (d[v].x / (3.0 * e0) - 1.0).abs() < 3e-3,
                "{scheme:?} membrane at {v}: {}",
                d[v].x
            );
        }
        let plate = CosseratMaterial::try_new(1.0, 1.0, 0.0).unwrap();
        let d = grid_force_densities(n, kind, scheme, plate, |p| {
            let r2 = (p.x - 0.5).powi(2) + (p.y - 0.5).powi(2);
            Point3::new(p.x, p.y, e0 * r2 * r2)
        });
        let expect = -3.0 * 64.0 * e0;
        let (d0, d1) = (d[c].z / expect, d[c + 1].z / expect);
        if scheme == ForceScheme::PaperDivergence {
            assert!(
                (d0 - 1.0).abs() < 1e-6 && (d1 - 1.0).abs() < 1e-6,
                "paper bending {d0} {d1}"
            );
        } else {
            assert!(
                (0.5 * (d0 + d1) - 1.0).abs() < 0.03,
                "variational bending mean {d0} {d1}"
            );
        }
    }
}

/// The displayed per-vertex stretching density is the faces' energy shared to their corners per
/// barycentric area: under a uniform stretch every face has the same density W, so every vertex
/// shows exactly W, on the paper's grid (valences 4 and 8, where Voronoi and barycentric areas
/// differ) and on the irregular mesh, boundary included; the total is the faces' sum.
#[test]
fn displayed_stretch_density_is_uniform_under_uniform_stretch() {
    use cosserat::mesh::Mesh;
    use cosserat::sim::{SimOptions, Simulation, TimeStep};
    for grid in [true, false] {
        let g = if grid {
            paper_grid(8, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0))
        } else {
            irregular_square(8, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0), 3)
        };
        let chart = MaterialChart::Global(g.material.clone().unwrap());
        let mesh = Mesh::try_new(g.positions, &g.faces).unwrap();
        let zeta = 2.0;
        let material = CosseratMaterial::try_new(zeta, 1e-3, 0.0).unwrap();
        let o = SimOptions {
            chart,
            dt: TimeStep::Fixed(1e-9),
            ..SimOptions::default()
        };
        let mut sim = Simulation::try_new(mesh, material, vec![], vec![], &o).unwrap();
        let s = 1.1;
        for p in &mut sim.state_mut().positions {
            p.x *= s;
        }
        let e = sim.energies();
        // ε = diag(½(s² − 1), 0); W = ½ζ(tr ε² + 2 ε:ε) = (3/2) ζ ε₀₀².
        let e00 = 0.5 * (s * s - 1.0);
        let w = 1.5 * zeta * e00 * e00;
        for (i, st) in sim.vertex_stresses().enumerate() {
            let d = st.density.stretch;
            assert!(
                (d / w - 1.0).abs() < 1e-12,
                "grid={grid} vertex {i}: {d} vs {w}"
            );
        }
        let area: Real = sim.reference().rest_areas.iter().sum();
        assert!(
            (e.internal.stretch / (w * area) - 1.0).abs() < 1e-12,
            "grid={grid}"
        );
    }
}
