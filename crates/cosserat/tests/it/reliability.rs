//! Faults found by the reliability sweep (issue 14), one test per fix: a sub-stepped run that
//! stiffens between two renewals of its estimate, the blow-up hint, and a rejected step.

use cosserat::material::CosseratMaterial;
use cosserat::math::{Real, Vec2, Vec3};
use cosserat::mesh::build::paper_grid;
use cosserat::mesh::Mesh;
use cosserat::sim::{Load, PinGroup, SimOptions, Simulation, TimeStep};
use cosserat::{SimError, VertexId};

/// A soft 6×6 sheet (ζ = 2 N/m) held at y = 1, under a strong tilted gravity: it stretches by
/// tens of per cent, so it stiffens far beyond its rest estimate.
fn soft_sheet(dt: Option<Real>, substep: bool, gravity: Real) -> Simulation {
    let g = paper_grid(6, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let mesh = Mesh::try_new(g.positions, &g.faces).unwrap();
    let top: Vec<VertexId> = (0..mesh.positions.len())
        .filter(|&i| (mesh.positions[i].y - 1.0).abs() < 1e-12)
        .map(|i| VertexId(i as u32))
        .collect();
    let material = CosseratMaterial::try_new(2.0, 1e-3, 0.0)
        .unwrap()
        .with_damping(0.05)
        .unwrap();
    let pins = vec![PinGroup {
        name: "top".into(),
        vertices: top,
        ..PinGroup::default()
    }];
    let loads = vec![Load::Gravity {
        acceleration: Vec3::new(0.0, -0.5, -1.0) * gravity,
    }];
    let options = SimOptions {
        dt: dt.map_or(TimeStep::Stable { fraction: 0.5 }, TimeStep::Fixed),
        substep,
        ..SimOptions::default()
    };
    Simulation::try_new(mesh, material, pins, loads, &options).unwrap()
}

#[test]
fn substepping_holds_a_sheet_that_stiffens_between_renewals() {
    let critical = soft_sheet(None, true, 6.7).critical_dt().unwrap();
    let dt = 4.0 * critical;
    let mut sim = soft_sheet(Some(dt), true, 6.7);
    let start = sim.substeps();
    assert!(start >= 4, "{start}");
    for _ in 0..60 {
        let r = sim.step();
        assert!(r.is_ok(), "t = {}: {r:?}", sim.state().time);
    }
    // The retries raised the sub-step count as the sheet stretched.
    assert!(sim.substeps() > start, "{} sub-steps", sim.substeps());
    assert!(sim.max_displacement() > 0.1 && sim.max_displacement().is_finite());
}

#[test]
fn blow_up_hint_blames_the_loads_when_dt_is_not_the_cause() {
    // dt a tenth of the stable step, a load of 1e9 m/s²: not a time-step problem.
    let critical = soft_sheet(None, false, 1.0).critical_dt().unwrap();
    let mut sim = soft_sheet(Some(0.1 * critical), false, 1e9);
    let e = (0..50).find_map(|_| sim.step().err()).expect("it blows up");
    let text = e.to_string();
    assert!(
        matches!(
            e,
            SimError::EnergyBlowUp { .. } | SimError::NonFinite { .. }
        ),
        "{text}"
    );
    if let SimError::EnergyBlowUp { hint, .. } = e {
        assert!(
            hint.contains("not the cause") && hint.contains("loads"),
            "{hint}"
        );
        assert!(!text.contains("turn on sub-stepping"), "{text}");
        assert!(!text.contains("supplied budget"), "{text}");
    }
}

#[test]
fn rejected_step_returns_to_its_start_and_stops() {
    let mut sim = soft_sheet(Some(1e-3), false, 1.0);
    for _ in 0..3 {
        sim.step().unwrap();
    }
    let (x, v, t) = (
        sim.state().positions.clone(),
        sim.state().velocities.clone(),
        sim.state().time,
    );
    sim.step().unwrap();
    assert_ne!(sim.state().positions, x);
    sim.reject_step();
    assert_eq!(
        (
            &sim.state().positions,
            &sim.state().velocities,
            sim.state().time,
            sim.state().step
        ),
        (&x, &v, t, 3)
    );
    assert!(matches!(sim.step(), Err(SimError::Stopped { step: 3 })));
}
