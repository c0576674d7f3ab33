//! Static plate benchmarks against plate theory (verification guide §3): the simply supported
//! square (A1) and the cantilever strip (free edges).

use cosserat::experiments::{
    cantilever_strip, navier_ss_deflection, simply_supported_plate, simply_supported_plate_with,
};
use cosserat::geometry::HessianRule;

#[test]
fn navier_series_matches_the_textbook_coefficient() {
    // 0.0040624 q a⁴/D at the centre (spec §2.5; the series gives 0.00406235).
    assert!((navier_ss_deflection(0.5, 0.5) - 0.004_062_35).abs() < 1e-8);
}

/// A1 (verification guide §3), measured with the dual-cell operator: grid +2.74, +0.90, +0.257,
/// +0.068 % and irregular +2.01, +0.61, +0.200, +0.051 % at n = 8, 16, 32, 64 (CG residual ≤
/// 1e-10): second order towards Navier on both. (The point jet converged at second order to a
/// plate 2.4 % too soft: +2.72 % at 64; `point_jet_plate_converges_to_a_wrong_limit`.)
#[test]
fn simply_supported_plate_converges_to_navier() {
    for irregular in [false, true] {
        let mut prev = f64::INFINITY;
        for n in [16, 32, 64] {
            let r = simply_supported_plate(n, irregular);
            assert!(r.residual < 1e-9, "CG residual {}", r.residual);
            // Observed order ≥ 1.5 per doubling, from above (the discrete plate is softer).
            assert!(
                r.relative_error > 0.0 && r.relative_error < prev / 2.8,
                "irregular={irregular} n={n}: {r:?}"
            );
            prev = r.relative_error;
        }
        assert!(prev < 0.005, "irregular={irregular} n=64: {prev}");
    }
}

/// The defect the dual-cell operator removes, pinned: the point jet's plate tends to a limit
/// 2.4 % too soft (its successive differences fall 4× while the error stays above 2 %).
#[test]
fn point_jet_plate_converges_to_a_wrong_limit() {
    let e: Vec<f64> = [16, 32]
        .iter()
        .map(|&n| simply_supported_plate_with(n, false, HessianRule::Jet).relative_error)
        .collect();
    assert!(e[0] > 0.07 && e[1] > 0.035, "{e:?}");
}

/// The free-edge benchmark: a wide cantilever strip (width 4L) under its own weight tends to the
/// cylindrical-bending value qL⁴/(8D) at mid-width (measured with the dual-cell operator +11.1,
/// +5.6, +3.1 % at n = 8, 16, 32: first order, from the ghost-row clamp), and a narrow one
/// (width L/4) lies between that and the beam value 9/8 of it (+19.1, +13.1, +10.8 %).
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
    // Between the cylindrical-bending value (0) and the beam value (+12.5 %), near the latter.
    assert!(
        narrow.relative_error > 0.08 && narrow.relative_error < 0.145,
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
