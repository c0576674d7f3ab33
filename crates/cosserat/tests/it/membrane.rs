//! The jet membrane (`forces::Membrane::Jet`, docs/method.md §3.6): the stretching energy from
//! the vertex strains of the jet (the dual-cell averages of the face fits) plus a share β of
//! the P1 faces. Exact gradient, exact energy of a uniform stretch, the membrane patch test
//! away from the boundary, and no spurious zero-energy mode.

use crate::forces::{stiffness, Setup};
use cosserat::forces::{ForceScheme, Membrane};
use cosserat::geometry::EstimatorKind;
use cosserat::material::CosseratMaterial;
use cosserat::math::{Point3, Real};

fn setup(grid: bool, n: usize, m: CosseratMaterial, membrane: Membrane) -> Setup {
    let mut s = Setup::flat(grid, n, EstimatorKind::Jet, ForceScheme::Variational, m);
    s.forces.set_membrane(membrane);
    s
}

/// F = −∂E_h/∂r with the jet membrane (vertex strains alone, and with a share of the faces),
/// on the paper's grid and the irregular mesh: the central difference of the energy along a
/// random direction falls 100× per decade of ε to ≤ 1e-7 relative (its own O(ε²) error).
#[test]
fn jet_membrane_forces_are_the_exact_negative_energy_gradient() {
    let m = CosseratMaterial::try_new(1.0, 0.02, 0.05).unwrap();
    for grid in [true, false] {
        for membrane in [Membrane::Jet { faces: 0.0 }, Membrane::Jet { faces: 0.3 }] {
            let mut s = setup(grid, 8, m, membrane);
            // From ε = 1e-3 (at 1e-2 the irregular mesh's quartic term still shows: 42×).
            crate::forces::check_gradient(&mut s, &format!("grid={grid} {membrane:?}"), 1);
        }
    }
}

/// A uniform stretch x = (1.1 X, 0.95 Y): every vertex strain is exact (the face fits
/// reproduce affine fields), so the stretching energy is the exact A W(ε) for every β, the
/// same as the faces'; and since the dual-cell rows telescope, the interior vertices beyond
/// the boundary's face fits (here: the middle 40 % of the square) feel no force, to round-off
/// (measured 1.6e-16 N on the grid, 2.3e-16 N irregular, against 3e-2 N at the boundary).
/// Nearer the boundary the face fits of the boundary faces reach in and leave forces of
/// about 6 % of the boundary's, a self-equilibrated layer two rings wide (measured 2.1e-3 N).
#[test]
fn uniform_stretch_has_the_exact_energy_and_no_interior_force() {
    let m = CosseratMaterial::try_new(1.0, 1e-3, 0.0).unwrap();
    // ε = diag(½(1.1² − 1), ½(0.95² − 1)); W = ½ζ(tr² ε + 2 ε:ε), area 1.
    let (e00, e11) = (0.5 * (1.1f64 * 1.1 - 1.0), 0.5 * (0.95f64 * 0.95 - 1.0));
    let w = 0.5 * ((e00 + e11).powi(2) + 2.0 * (e00 * e00 + e11 * e11));
    for grid in [true, false] {
        for membrane in [
            Membrane::Faces,
            Membrane::Jet { faces: 0.0 },
            Membrane::Jet { faces: 0.5 },
        ] {
            let mut s = setup(grid, 10, m, membrane);
            let rest = s.rest();
            let x: Vec<Point3> = rest
                .iter()
                .map(|p| Point3::new(1.1 * p.x, 0.95 * p.y, 0.0))
                .collect();
            let (e, f) = s.eval(&x);
            assert!(
                (e / w - 1.0).abs() < 1e-12,
                "grid={grid} {membrane:?}: {e} vs {w}"
            );
            let deep = |p: &Point3| p.x > 0.3 && p.x < 0.7 && p.y > 0.3 && p.y < 0.7;
            let boundary = |p: &Point3| p.x.min(p.y).min(1.0 - p.x).min(1.0 - p.y) < 1e-9;
            let max_where = |pick: &dyn Fn(&Point3) -> bool| {
                rest.iter()
                    .zip(&f)
                    .filter(|(p, _)| pick(p))
                    .map(|(_, f)| f.norm())
                    .fold(0.0, Real::max)
            };
            let (inner, edge) = (max_where(&deep), max_where(&boundary));
            assert!(edge > 1e-2, "{edge}");
            assert!(
                inner < 1e-14 * edge * 100.0,
                "grid={grid} {membrane:?}: {inner} vs {edge}"
            );
        }
    }
}

/// The in-plane stiffness of the free flat sheet (10 × 10, central differences of the
/// forces) has exactly the three rigid zero modes with the jet membrane too, with no face
/// share at all: the face fits interpolate their corners, so no checkerboard escapes them.
/// Measured: the three rigid eigenvalues ≤ 2e-12, the fourth (the softest elastic mode)
/// 0.0918 (grid) and 0.0976 (irregular) with β = 0, against 0.1116 and 0.1115 with the P1
/// faces; the largest 9.39 / 9.36 against 15.7 / 18.8 (the P1 faces' checkerboard).
#[test]
fn jet_membrane_has_only_the_rigid_zero_modes() {
    let m = CosseratMaterial::try_new(1.0, 1e-3, 0.0).unwrap();
    for grid in [true, false] {
        let mut fourth = Vec::new();
        for membrane in [Membrane::Faces, Membrane::Jet { faces: 0.0 }] {
            let mut s = setup(grid, 10, m, membrane);
            let rest = s.rest();
            let free = vec![true; rest.len()];
            let k = stiffness(&mut s, &rest, &free);
            let n = k.nrows() / 3;
            let plane = nalgebra::DMatrix::from_fn(2 * n, 2 * n, |r, c| {
                k[(3 * (r / 2) + r % 2, 3 * (c / 2) + c % 2)]
            });
            let sym = (&plane + plane.transpose()) * 0.5;
            let mut ev: Vec<Real> = sym.symmetric_eigenvalues().iter().cloned().collect();
            ev.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let top = ev[ev.len() - 1];
            assert!(
                ev[..3].iter().all(|l| l.abs() < 1e-9 * top),
                "grid={grid} {membrane:?}: {:?}",
                &ev[..4]
            );
            fourth.push(ev[3]);
        }
        assert!(fourth[1] > 0.75 * fourth[0], "grid={grid}: {fourth:?}");
    }
}
