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
    }
}

/// Wrinkles form from a seed of 0.005 t: the amplitude grows by more than 100×, with at least
/// four zero crossings across the centre line. Scaling every length by ½ (L, W, t and the
/// mesh) leaves the energy per area and the strains unchanged, so the solution is the same
/// sheet at half size: the wavelength and the amplitude halve (to 10⁻⁶ relative; the solves
/// differ only in round-off).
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
}
