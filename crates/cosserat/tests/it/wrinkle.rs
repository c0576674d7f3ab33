//! The wrinkling experiment (`experiments::wrinkle`, issue #15) on a coarse sheet: the static
//! solve with the full stress model leaves the unstable flat state (by its negative-curvature
//! steps) and ends at a wrinkled minimum, and the measured wrinkles obey the problem's exact
//! scale invariance.

use cosserat::experiments::wrinkle::{solve, Loading, SheetMesh, WrinkleCase};

/// The study's base tension case (L = 1 m, W = 0.4 m, t = 0.4 mm, ε = 0.1) on 2 cm edges,
/// scaled by `s` in every length.
fn case(s: f64) -> WrinkleCase {
    WrinkleCase {
        length: s,
        width: 0.4 * s,
        loading: Loading::Stretch { strain: 0.1 },
        thickness: 4e-4 * s,
        stretch: 1.0,
        coupling: 0.0,
        poisson: 1.0 / 3.0,
        mesh: SheetMesh::Grid,
        edge: 0.02 * s,
        perturbation: 0.01,
        seed: 7,
        membrane: cosserat::forces::Membrane::Faces,
    }
}

/// The jet membrane (docs/method.md §3.6) lets an unaligned mesh wrinkle. The base case at
/// 1 cm edges on `irregular_rect` (seed 1) stays flat with the P1 faces (their spurious strain
/// along the stretch locks the wrinkle: measured amplitude 2.1e-9 m, 3 Newton iterations);
/// with the vertex strains it wrinkles (measured λ = 0.0583 m, 7 crossings, amplitude 4.1e-4 m),
/// within 5 % of the grid's λ with the same membrane (0.0555 m; 3.3 % at 7 mm edges, 1.5 % at
/// 5 mm).
#[test]
fn the_jet_membrane_wrinkles_an_irregular_mesh_like_the_grid() {
    use cosserat::forces::Membrane;
    let base = WrinkleCase {
        edge: 0.01,
        seed: 1,
        ..case(1.0)
    };
    let seed_amplitude = 0.5 * 0.01 * 4e-4;
    let irregular = |membrane| {
        solve(&WrinkleCase {
            mesh: SheetMesh::Irregular(1),
            membrane,
            ..base
        })
        .expect("the solve reaches a minimum")
        .wrinkles
    };
    let locked = irregular(Membrane::Faces);
    assert!(
        locked.amplitude < seed_amplitude,
        "P1 faces: amplitude {}",
        locked.amplitude
    );
    let jet = Membrane::Jet { faces: 0.0 };
    let free = irregular(jet);
    assert!(
        free.amplitude > 100.0 * seed_amplitude && free.crossings >= 4,
        "jet: amplitude {}, {} crossings",
        free.amplitude,
        free.crossings
    );
    let grid = solve(&WrinkleCase {
        membrane: jet,
        ..base
    })
    .unwrap()
    .wrinkles;
    let gap = (free.wavelength / grid.wavelength - 1.0).abs();
    assert!(
        gap < 0.06,
        "λ irregular {} vs grid {}",
        free.wavelength,
        grid.wavelength
    );
}

/// Wrinkles form from a seed of 0.005 t: the amplitude grows by more than 100×, with at least
/// four zero crossings across the centre line. Scaling every length by ½ (L, W, t and the
/// mesh) leaves the energy per area and the strains unchanged, so the solution is the same
/// sheet at half size: the wavelength and the amplitude halve (to 10⁻⁶ relative; the solves
/// differ only in round-off), and the energy at the equilibrium quarters (to 10⁻⁸).
#[test]
fn tension_wrinkles_form_and_scale_exactly() {
    let full = solve(&case(1.0))
        .expect("the solve reaches a minimum")
        .wrinkles;
    let seed_amplitude = 0.5 * 0.01 * 4e-4;
    assert!(
        full.amplitude > 100.0 * seed_amplitude,
        "amplitude {} m",
        full.amplitude
    );
    assert!(full.crossings >= 4, "{full:?}");
    assert!(
        full.wavelength > 0.0 && full.wavelength < 0.4,
        "{}",
        full.wavelength
    );
    let half = solve(&case(0.5))
        .expect("the solve reaches a minimum")
        .wrinkles;
    assert_eq!(half.vertices, full.vertices);
    assert_eq!(half.crossings, full.crossings);
    assert!(
        (half.wavelength / full.wavelength - 0.5).abs() < 1e-6,
        "λ {} vs {}",
        half.wavelength,
        full.wavelength
    );
    assert!(
        (half.amplitude / full.amplitude - 0.5).abs() < 1e-6,
        "amplitude {} vs {}",
        half.amplitude,
        full.amplitude
    );
    // The energy per area is the same, the area a quarter: E_h quarters.
    assert!(
        full.energy > 0.0 && (half.energy / full.energy - 0.25).abs() < 1e-8,
        "E {} vs {} J",
        half.energy,
        full.energy
    );
    // The wrinkled zone lies inside the sheet, away from the clamps, and scales with it.
    assert!(
        full.zone_length > 0.1 && full.zone_length < 1.0,
        "L_w {}",
        full.zone_length
    );
    // (to one strip of the measure, L/50 at 2 cm: a strip at the 10 % level may flip in
    // round-off)
    assert!(
        (half.zone_length - 0.5 * full.zone_length).abs() <= 0.5 * 0.02 + 1e-12,
        "L_w {} vs {}",
        half.zone_length,
        full.zone_length
    );
    let want = full.reference * full.zone_length.sqrt();
    assert!((full.zone_reference - want).abs() < 1e-15 * want);
}

/// The shear case with the jet membrane (the study's sheet sheared by γ = 0.05 between its long
/// edges, grid of 2 cm edges, seed 1) reaches a wrinkled minimum. Its solve meets a weak
/// negative curvature along which the curvilinear path releases only round-off; until the
/// straight search was tried there (`sim/integrator/newton.rs`), it stalled for 200 Newton
/// iterations (relative residual 1.8e-5 in the release build, 8.3e-5 in the tests'), and with
/// the study's cap of 400 it still stops there (400 iterations, 8.4e-5 in the tests'). Measured
/// since (release): 86 iterations, crests at 43.6°, 13 crossings before the short-step rule
/// (`newton::SHORT_CURVILINEAR`), 68 iterations, 44.2°, 14 crossings with it (the same case is
/// `cosserat wrinkles --starts --quick --membrane jet`'s grid, seed 1; tension-field theory:
/// 45°).
#[test]
fn the_jet_membranes_shear_case_reaches_a_minimum() {
    let sheared = solve(&WrinkleCase {
        loading: Loading::Shear { shear: 0.05 },
        seed: 1,
        membrane: cosserat::forces::Membrane::Jet { faces: 0.0 },
        ..case(1.0)
    })
    .expect("the solve reaches a minimum")
    .wrinkles;
    let seed_amplitude = 0.5 * 0.01 * 4e-4;
    assert!(sheared.residual <= 1e-6, "{}", sheared.residual);
    assert!(
        sheared.amplitude > 100.0 * seed_amplitude && sheared.crossings >= 8,
        "amplitude {}, {} crossings",
        sheared.amplitude,
        sheared.crossings
    );
    assert!(
        (sheared.angle_deg - 45.0).abs() < 3.0,
        "crests at {}°",
        sheared.angle_deg
    );
}
