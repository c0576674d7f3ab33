//! Checkpoints: a simulation restored from a checkpoint (encoded to words and decoded, as a
//! file would carry it) continues bitwise as the one that was never stopped — explicit with
//! sub-stepping (the renewal's warm start) and moving pins (the pending pin work), and
//! implicit BDF2 with the lagged membrane Cholesky (the factor rebuilt where it was made), also
//! in a turbulent, gusting wind (the air load's drag in the factor).

use cosserat::material::CosseratMaterial;
use cosserat::math::{Point3, Real, Vec2, Vec3};
use cosserat::mesh::build::paper_grid;
use cosserat::mesh::Mesh;
use cosserat::sim::{
    Air, Checkpoint, CheckpointError, ImplicitOptions, ImplicitScheme, Integrator, Load, PinGroup,
    PinMotion, SimOptions, Simulation, TimeStep, WindField,
};
use cosserat::VertexId;

/// A 6×6 sheet held at y = 1 (that edge moving sinusoidally in z), under gravity.
fn sheet(integrator: Integrator, dt: Real, substep: bool) -> Simulation {
    sheet_of(2.0, integrator, dt, substep)
}

/// [`sheet`] with stretch modulus ζ = `stretch` (N/m).
fn sheet_of(stretch: Real, integrator: Integrator, dt: Real, substep: bool) -> Simulation {
    sheet_in(stretch, integrator, dt, substep, vec![])
}

/// [`sheet_of`] with the loads `extra` besides gravity.
fn sheet_in(
    stretch: Real,
    integrator: Integrator,
    dt: Real,
    substep: bool,
    extra: Vec<Load>,
) -> Simulation {
    let g = paper_grid(6, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let mesh = Mesh::try_new(g.positions, &g.faces).unwrap();
    let top: Vec<VertexId> = (0..mesh.positions.len())
        .filter(|&i| (mesh.positions[i].y - 1.0).abs() < 1e-12)
        .map(|i| VertexId(i as u32))
        .collect();
    let material = CosseratMaterial::try_new(stretch, 1e-3, 0.0)
        .unwrap()
        .with_damping(0.05)
        .unwrap();
    let pins = vec![PinGroup {
        name: "top".into(),
        vertices: top,
        motion: PinMotion::Sinusoidal {
            amplitude: Vec3::new(0.0, 0.0, 0.05),
            frequency: 2.0,
        },
        clamp: false,
        ..PinGroup::default()
    }];
    let mut loads = vec![Load::Gravity {
        acceleration: Vec3::new(0.0, -3.0, -6.0),
    }];
    loads.extend(extra);
    let options = SimOptions {
        dt: TimeStep::Fixed(dt),
        integrator,
        substep,
        ..SimOptions::default()
    };
    Simulation::try_new(mesh, material, pins, loads, &options).unwrap()
}

fn bits(sim: &Simulation) -> Vec<u64> {
    let s = sim.state();
    s.positions
        .iter()
        .map(|p: &Point3| p.coords)
        .chain(s.velocities.iter().copied())
        .flat_map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
        .chain([s.time.to_bits(), s.step])
        .collect()
}

/// Runs `total` steps straight, and again stopping at each of `stops` (checkpoint → words →
/// a fresh simulation → restore); the final states must agree bit for bit.
fn resumes_bitwise(make: impl Fn() -> Simulation, total: u64, stops: &[u64]) {
    let mut straight = make();
    for _ in 0..total {
        straight.step().unwrap();
    }
    let mut sim = make();
    for &stop in stops {
        while sim.state().step < stop {
            sim.step().unwrap();
        }
        let words = sim.checkpoint().encode();
        let c = Checkpoint::decode(&words).unwrap();
        assert_eq!(c.step(), stop);
        sim = make();
        sim.restore(&c).unwrap();
    }
    while sim.state().step < total {
        sim.step().unwrap();
    }
    let (a, b) = (bits(&sim), bits(&straight));
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!((a.len(), differ), (b.len(), 0), "words that differ");
    assert_eq!(sim.substeps(), straight.substeps());
    assert_eq!(
        sim.critical_dt().map(f64::to_bits),
        straight.critical_dt().map(f64::to_bits)
    );
}

#[test]
fn explicit_substepped_run_resumes_bitwise() {
    // dt 1.5× the stable step: sub-stepped, the estimate renewed at steps 100 and 200.
    // A stiff membrane (ζ = 2000 N/m): small strains, so the estimate at rest stays valid.
    let probe = sheet_of(2000.0, Integrator::Explicit, 1e-6, true);
    let dt = 1.5 * probe.critical_dt().unwrap();
    let make = || sheet_of(2000.0, Integrator::Explicit, dt, true);
    assert!(make().substeps() >= 2);
    resumes_bitwise(make, 230, &[37, 100, 181]);
}

#[test]
fn implicit_bdf2_run_resumes_bitwise_with_the_lagged_factor() {
    let make = || {
        sheet(
            Integrator::Implicit(ImplicitOptions {
                scheme: ImplicitScheme::Bdf2,
                ..ImplicitOptions::default()
            }),
            4e-3,
            false,
        )
    };
    resumes_bitwise(make, 40, &[1, 9, 23]);
}

/// The same BDF2 run in a turbulent, gusting wind (the air load, linearly implicit): the lagged
/// factor's recorded diagonal holds the drag it was made with, so the restored factor is the
/// same; and the wind moved the sheet.
#[test]
fn a_run_in_turbulent_air_resumes_bitwise() {
    let make = || {
        let wind = WindField::uniform(Vec3::new(0.0, 2.0, 4.0))
            .with_gust(Vec3::new(1.5, 0.0, 0.0), 1.5)
            .with_turbulence(0.2, 0.3, 8, 3);
        sheet_in(
            2.0,
            Integrator::Implicit(ImplicitOptions {
                scheme: ImplicitScheme::Bdf2,
                ..ImplicitOptions::default()
            }),
            1.0 / 60.0,
            false,
            vec![Load::Air(Air::new(wind))],
        )
    };
    resumes_bitwise(make, 40, &[1, 9, 23]);
    let (mut calm, mut windy) = (
        sheet(
            Integrator::Implicit(ImplicitOptions {
                scheme: ImplicitScheme::Bdf2,
                ..ImplicitOptions::default()
            }),
            1.0 / 60.0,
            false,
        ),
        make(),
    );
    for _ in 0..40 {
        calm.step().unwrap();
        windy.step().unwrap();
    }
    let apart = calm
        .state()
        .positions
        .iter()
        .zip(&windy.state().positions)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, Real::max);
    assert!(
        apart > 0.05,
        "the wind moved the sheet by {apart} m at most"
    );
}

/// Gravity ramped up by [`Simulation::set_load`] before every step (as a scene's `ramp` does):
/// the energy guard counts each change of gravity as the load's work at the check's positions,
/// so the ramp runs without a blow-up, and a run resumed mid-ramp, whose fresh simulation
/// starts from the full gravity before the caller sets the ramp's value again, ends with the
/// whole checkpoint (the guard's budget included) bitwise that of the straight run.
#[test]
fn a_gravity_ramp_resumes_with_the_same_energy_budget() {
    let dt = 2e-3;
    let g = Vec3::new(0.0, -3.0, -6.0);
    let ramp = |sim: &mut Simulation| {
        let tau = (sim.state().time / 0.1).clamp(0.0, 1.0);
        let acceleration = g * (tau * tau * (3.0 - 2.0 * tau));
        sim.set_load(0, Load::Gravity { acceleration }).unwrap();
    };
    let make = || sheet(Integrator::Explicit, dt, false);
    let total = 80;
    let mut straight = make();
    for _ in 0..total {
        ramp(&mut straight);
        straight.step().unwrap();
    }
    let mut sim = make();
    for stop in [13, 31] {
        while sim.state().step < stop {
            ramp(&mut sim);
            sim.step().unwrap();
        }
        let c = Checkpoint::decode(&sim.checkpoint().encode()).unwrap();
        sim = make();
        sim.restore(&c).unwrap();
    }
    while sim.state().step < total {
        ramp(&mut sim);
        sim.step().unwrap();
    }
    assert_eq!(sim.checkpoint().encode(), straight.checkpoint().encode());
}

#[test]
fn checkpoint_of_another_simulation_or_damaged_words_is_refused() {
    let mut explicit = sheet(Integrator::Explicit, 1e-4, false);
    explicit.step().unwrap();
    let words = explicit.checkpoint().encode();
    let mut implicit = sheet(
        Integrator::Implicit(ImplicitOptions::default()),
        1e-3,
        false,
    );
    let c = Checkpoint::decode(&words).unwrap();
    assert!(matches!(
        implicit.restore(&c),
        Err(CheckpointError::Mismatch { .. })
    ));
    assert_eq!(implicit.state().step, 0);
    for cut in [0, 1, words.len() / 2, words.len() - 1] {
        assert!(matches!(
            Checkpoint::decode(&words[..cut]),
            Err(CheckpointError::Malformed { .. })
        ));
    }
    let mut extra = words.clone();
    extra.push(0);
    assert!(Checkpoint::decode(&extra).is_err());
    // The previous format's magic ("COSSCKP2": no contact blocks in the factor sources) is
    // still read; this explicit checkpoint has no factor source, so its words are the same.
    let mut previous = words.clone();
    previous[0] = u64::from_be_bytes(*b"COSSCKP2");
    assert_eq!(
        Checkpoint::decode(&previous).unwrap().encode(),
        words,
        "the previous format decodes to the same checkpoint"
    );
    let mut bad = words;
    bad[0] ^= 1 << 8;
    assert!(Checkpoint::decode(&bad).is_err());
}
