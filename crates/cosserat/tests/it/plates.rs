//! Static plate benchmarks against plate theory (verification guide §3): the simply supported
//! square (A1) and the cantilever strip (free edges).

use cosserat::experiments::{cantilever_strip, navier_ss_deflection, simply_supported_plate};

#[test]
fn navier_series_matches_the_textbook_coefficient() {
    // 0.0040624 q a⁴/D at the centre (spec §2.5; the series gives 0.00406235).
    assert!((navier_ss_deflection(0.5, 0.5) - 0.004_062_35).abs() < 1e-8);
}

/// A1, measured: grid +22.5%, +7.5%, +3.7%, +2.7% and irregular +15.5%, +6.0%, +3.9%, +2.5%
/// at n = 8, 16, 32, 64 (CG residual ≤ 9e-11). The slow final order is a boundary effect: the
/// fixed boundary vertices keep a one-sided bending energy estimate.
#[test]
fn simply_supported_plate_converges_to_navier() {
    let mut prev = f64::INFINITY;
    for n in [8, 16, 32] {
        let r = simply_supported_plate(n, false);
        assert!(r.residual < 1e-9, "CG residual {}", r.residual);
        assert!(
            r.relative_error > 0.0 && r.relative_error < prev / 1.8,
            "n={n}: {r:?}"
        );
        prev = r.relative_error;
    }
    assert!(prev < 0.045, "grid n=32: {prev}");
    let irr = simply_supported_plate(32, true);
    assert!(irr.relative_error.abs() < 0.05, "irregular n=32: {irr:?}");
}

/// The free-edge benchmark: a wide cantilever strip (width 4L) under its own weight tends to the
/// cylindrical-bending value qL⁴/(8D) at mid-width (measured +13.0%, +6.8%, +4.3% at n = 8, 16,
/// 32), and a narrow one (width L/4) to the beam value 9/8 of it (+22.5%, +17.0%, +12.9%).
#[test]
fn cantilever_strip_tends_to_plate_theory() {
    let mut prev = f64::INFINITY;
    for n in [8, 16, 32] {
        let r = cantilever_strip(n, 4.0, false);
        assert!(
            r.relative_error > 0.0 && r.relative_error < prev,
            "n={n}: {r:?}"
        );
        prev = r.relative_error;
    }
    assert!(prev < 0.06, "wide strip n=32: {prev}");
    let narrow = cantilever_strip(32, 0.25, false);
    assert!(
        (narrow.relative_error - 0.125).abs() < 0.02,
        "narrow strip: {narrow:?}"
    );
}

#[test]
#[ignore = "measurement printout"]
fn print_plates() {
    for n in [8, 16, 32, 64] {
        let g = simply_supported_plate(n, false);
        let i = simply_supported_plate(n, true);
        println!(
            "SS n={n}: grid {:+.3}% ({} it, res {:.1e}), irregular {:+.3}%",
            100.0 * g.relative_error,
            g.iterations,
            g.residual,
            100.0 * i.relative_error
        );
    }
    for n in [8, 16, 32] {
        let w = cantilever_strip(n, 4.0, false);
        let nar = cantilever_strip(n, 0.25, false);
        println!(
            "cantilever n={n}: wide {:+.3}% narrow {:+.3}% (beam value is +12.5%)",
            100.0 * w.relative_error,
            100.0 * nar.relative_error
        );
    }
}
