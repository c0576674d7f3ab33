//! The CI-sized subset of `cosserat verify` (verification guide §3), through
//! `cosserat::experiments::verify`, with the gates asserted.
//!
//! The bounds below are gates and trends, not today's numbers, so that a change of the bending
//! discretization that improves the plates keeps them passing.

use cosserat::experiments::verify::{
    bending_patch, cantilever, clamped_disk_uniform, clamped_square_uniform, cylindrical_bend,
    membrane_patch, membrane_square_deflection, observed_order, pretensioned_membrane, rest_patch,
    rigid_patch, run_all, ss_disk_uniform, ss_square_point, ss_square_uniform, Case, Gate, Levels,
    PatchField,
};

const QUICK: [usize; 2] = [8, 16];

/// Asserts the case passes, printing it otherwise.
fn assert_pass(c: &Case) {
    assert!(
        c.pass,
        "{} fails its gate {}: {:#?}",
        c.id,
        c.gate.describe(),
        c.rows
    );
}

/// The rows' errors of one mesh kind, coarse to fine.
fn errors(c: &Case, mesh: &str) -> Vec<f64> {
    c.rows
        .iter()
        .filter(|r| r.mesh == mesh)
        .map(|r| r.error)
        .collect()
}

#[test]
fn observed_order_and_series_references() {
    // e falls by 4 per doubling: p = 2; over a tripling by 9: p = 2.
    assert!((observed_order(0.04, 8, 0.01, 16).unwrap() - 2.0).abs() < 1e-12);
    assert!((observed_order(0.09, 4, 0.01, 12).unwrap() - 2.0).abs() < 1e-12);
    assert_eq!(observed_order(0.0, 8, 0.0, 16), None);
    // T∇²w = −q on the unit square: 0.0736714 q a²/T at the centre (Timoshenko).
    assert!((membrane_square_deflection(0.5, 0.5) - 0.073_671_4).abs() < 2e-6);
    assert!(membrane_square_deflection(0.0, 0.5).abs() < 1e-12);
}

/// A10: the rest state and a rigid motion of it carry no force (≤ 1e-12 and 1e-10 of ζh).
#[test]
fn rest_and_rigid_motion_give_zero_force() {
    for c in [rest_patch(&QUICK), rigid_patch(&QUICK)] {
        assert_pass(&c);
        assert_eq!(c.rows.len(), 4);
        assert!(c
            .rows
            .iter()
            .all(|r| r.measured.is_finite() && r.measured >= 0.0));
    }
}

/// A11: a uniform stretch gives zero interior force (≤ 1e-10 of ζeh) on grid and irregular.
#[test]
fn constant_strain_patch_gives_zero_interior_force() {
    let c = membrane_patch(&QUICK);
    assert_pass(&c);
    assert!(matches!(c.gate, Gate::EveryRow(t) if t == 1e-10));
}

/// The SS disk, the ghost-ring clamped square and disk, the central point load: static solves
/// converged to 1e-10 and errors falling under refinement; the uniform-load plates within 35 %
/// at n = 16 and the point load within 60 %.
#[test]
fn plates_converge_under_refinement() {
    for (c, bound) in [
        (ss_disk_uniform(&QUICK), 0.35),
        (clamped_disk_uniform(&QUICK), 0.35),
        (clamped_square_uniform(&QUICK), 0.35),
        (ss_square_point(&QUICK), 0.6),
    ] {
        assert_pass(&c);
        for r in &c.rows {
            assert!(r.residual.unwrap() <= 1e-9, "{}: {r:?}", c.id);
            assert!(r.reference > 0.0 && r.measured > 0.0, "{}: {r:?}", c.id);
        }
        let last = c.rows.last().unwrap();
        assert!(last.error.abs() < bound, "{}: {last:?}", c.id);
    }
}

/// The cantilever strips tend to plate theory (wide) and beam theory (narrow).
#[test]
fn cantilevers_tend_to_plate_and_beam_theory() {
    for wide in [true, false] {
        let c = cantilever(wide, &QUICK);
        assert_pass(&c);
        let e = errors(&c, "grid");
        assert!(e[1].abs() < 0.15, "{}: {e:?}", c.id);
    }
}

/// The isometric cylindrical bend recovers ½D/R² per area within 2 % at n = 16, converging; the
/// pre-tensioned membrane (A6) is within 2 % of T∇²w = −q with T measured.
#[test]
fn cylindrical_bend_and_pretensioned_membrane() {
    let c = cylindrical_bend(&QUICK);
    assert_pass(&c);
    for mesh in ["grid", "irregular"] {
        assert!(errors(&c, mesh)[1].abs() < 0.02, "{mesh}: {:?}", c.rows);
    }
    let m = pretensioned_membrane(&QUICK);
    assert_pass(&m);
    assert_eq!(m.rows.len(), 4);
}

/// Every quick case is there once, with finite values and a verdict.
#[test]
fn quick_run_lists_every_case() {
    let cases = run_all(&Levels::quick());
    let ids: Vec<&str> = cases.iter().map(|c| c.id).collect();
    for id in [
        "A13-xx",
        "A13-iso",
        "A13-xy",
        "A13φ-xx",
        "A10-rest",
        "A10-rigid",
        "A11",
        "A1",
        "A2",
        "SSdisk",
        "CLsquare",
        "CLdisk",
        "CANTwide",
        "CANTnarrow",
        "CYLbend",
        "A6",
    ] {
        assert_eq!(
            ids.iter().filter(|&&i| i == id).count(),
            1,
            "{id} in {ids:?}"
        );
    }
    for c in &cases {
        assert!(!c.rows.is_empty(), "{}", c.id);
        for r in &c.rows {
            assert!(
                r.measured.is_finite() && r.error.is_finite(),
                "{}: {r:?}",
                c.id
            );
        }
    }
}

/// A13, the gate of issue 10: max interior |F|/(Dκ) ≤ 1e-8 (linear part) on grid, irregular
/// and disk, bending alone and with the coupling on, for ½κx², ½κ(x²+y²) and κxy in two
/// frames (measured ≤ 1.2e-12 at n = 32; the point jet: 0.29–0.93).
#[test]
fn bending_patch_test_passes() {
    for coupling in [false, true] {
        for f in [PatchField::Xx, PatchField::Iso, PatchField::Xy] {
            assert_pass(&bending_patch(f, coupling, &[16, 32]));
        }
    }
}

/// A1, the gate of issue 10: the SS square within 0.5 % of Navier at n = 64 on grid and
/// irregular meshes (measured +0.068 % / +0.051 %).
#[test]
fn ss_square_within_half_a_percent_at_64() {
    let c = ss_square_uniform(&[16, 32, 64]);
    assert_pass(&c);
    for mesh in ["grid", "irregular"] {
        let e = errors(&c, mesh);
        assert!(
            e[2].abs() <= 0.005 && e[2].abs() < e[1].abs(),
            "{mesh}: {e:?}"
        );
    }
}

/// The clamp feature (`PinGroup::clamp`) converges at order ≥ 1 on the square (grid and
/// irregular) and the disk (measured 1.8–1.95 from 8 to 16).
#[test]
fn clamp_feature_converges_at_order_one() {
    assert_pass(&cosserat::experiments::verify::clamped_square_feature(
        &QUICK,
    ));
    assert_pass(&cosserat::experiments::verify::clamped_disk_feature(&QUICK));
}

/// Plate vibration: the SS square's fundamental frequency within 0.5 % of 2π²√(D/μ) at n = 32
/// on grid and irregular meshes (measured −0.215 % / −0.195 %, order ≈ 1.8 from 16).
#[test]
fn plate_fundamental_frequency_converges() {
    let c = cosserat::experiments::verify::ss_square_frequency(&[16, 32]);
    assert_pass(&c);
    for mesh in ["grid", "irregular"] {
        let e = errors(&c, mesh);
        assert!(e[1].abs() < e[0].abs() / 3.0, "{mesh}: {e:?}");
    }
}
