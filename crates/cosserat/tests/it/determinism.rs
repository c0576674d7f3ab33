//! Bitwise determinism: a simulation gives the same bits on 1, 2, 3 and 4 threads (every
//! per-vertex loop writes its own element and every reduction runs in a fixed order).

use cosserat::diagnostics::with_threads;
use cosserat::forces::{ForceScheme, Membrane};
use cosserat::geometry::{EstimatorKind, EstimatorOptions, JetStencil, MaterialChart};
use cosserat::material::CosseratMaterial;
use cosserat::math::{Real, Vec2, Vec3};
use cosserat::mesh::build::{irregular_square, paper_grid};
use cosserat::mesh::Mesh;
use cosserat::sim::{Load, PinGroup, PinMotion, SimOptions, Simulation, TimeStep};
use cosserat::VertexId;

/// A sheet with a fixed bottom edge, a slowly rising top edge, gravity, wind and a pull at the centre:
/// every load and pin path of the step runs.
fn scene(grid: bool, n: usize, kind: EstimatorKind, scheme: ForceScheme) -> Simulation {
    scene_with(grid, n, kind, scheme, Membrane::Faces)
}

/// [`scene`] with the membrane rule `membrane`.
fn scene_with(
    grid: bool,
    n: usize,
    kind: EstimatorKind,
    scheme: ForceScheme,
    membrane: Membrane,
) -> Simulation {
    let (lo, hi) = (Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let g = if grid {
        paper_grid(n, lo, hi)
    } else {
        irregular_square(n, lo, hi, 3)
    };
    let chart = MaterialChart::Global(g.material.clone().unwrap());
    let mesh = Mesh::try_new(g.positions, &g.faces).unwrap();
    let p = mesh.positions.clone();
    let select = |f: &dyn Fn(Real, Real) -> bool| -> Vec<VertexId> {
        (0..p.len())
            .filter(|&i| f(p[i].x, p[i].y))
            .map(|i| VertexId(i as u32))
            .collect()
    };
    let pins = vec![
        PinGroup {
            name: "bottom".into(),
            vertices: select(&|_, y| y < 1e-9),
            motion: PinMotion::Fixed,
            clamp: false,
            ..PinGroup::default()
        },
        PinGroup {
            name: "top".into(),
            vertices: select(&|_, y| y > 1.0 - 1e-9),
            motion: PinMotion::Linear {
                velocity: Vec3::new(0.0, 0.0, 1e-3),
            },
            clamp: false,
            ..PinGroup::default()
        },
    ];
    let loads = vec![
        Load::Gravity {
            acceleration: Vec3::new(0.0, 0.0, -9.81),
        },
        Load::Wind {
            velocity: Vec3::new(0.3, 0.0, 1.0),
            drag: 0.05,
        },
        Load::Region {
            name: "centre".into(),
            vertices: select(&|x, y| (x - 0.5).abs() < 0.15 && (y - 0.5).abs() < 0.15),
            force: Vec3::new(0.01, 0.0, 0.5),
            start: 0.0,
            end: Real::INFINITY,
        },
    ];
    let material = CosseratMaterial::try_new(1.0, 1e-3, 1e-4)
        .unwrap()
        .with_damping(0.01)
        .unwrap();
    let options = SimOptions {
        chart,
        estimator: EstimatorOptions {
            kind,
            stencil: JetStencil::TwoRing,
            reference_shift: 0,
            ..EstimatorOptions::default()
        },
        scheme,
        dt: TimeStep::Fixed(2e-3),
        substep: true,
        skip_stability_check: false,
        integrator: Default::default(),
        contact: Default::default(),
    };
    let mut sim = Simulation::try_new(mesh, material, pins, loads, &options).unwrap();
    sim.set_membrane(membrane).unwrap();
    sim
}

/// Every number the step produces, as bits: positions, velocities, internal forces, strains and
/// stresses, the geometry's normals and metric determinants, and the reported energies.
fn fingerprint(sim: &Simulation, energies: &[Real]) -> Vec<u64> {
    let mut bits = Vec::new();
    for i in 0..sim.n_vertices() {
        bits.extend(sim.state().positions[i].iter().map(|c| c.to_bits()));
        bits.extend(sim.state().velocities[i].iter().map(|c| c.to_bits()));
        bits.extend(sim.internal_forces()[i].iter().map(|c| c.to_bits()));
        let s = &sim.vertex_stress(i);
        bits.extend(s.strain.stretch.0.iter().map(|c| c.to_bits()));
        bits.extend(s.strain.bend.0.iter().map(|c| c.to_bits()));
        bits.extend(s.membrane.0.iter().map(|c| c.to_bits()));
        bits.extend(s.transverse.iter().map(|c| c.to_bits()));
        bits.push(s.density.total().to_bits());
        let g = &sim.vertex_geometry(i);
        bits.extend(g.frame.normal.iter().map(|c| c.to_bits()));
        bits.push(g.metric.det.to_bits());
    }
    bits.extend(energies.iter().map(|e| e.to_bits()));
    bits
}

fn run(
    grid: bool,
    n: usize,
    (kind, scheme, membrane): (EstimatorKind, ForceScheme, Membrane),
    threads: usize,
) -> (Vec<u64>, Real) {
    with_threads(threads, || {
        let mut sim = scene_with(grid, n, kind, scheme, membrane);
        let mut energies = Vec::new();
        for _ in 0..12 {
            let r = sim.step().unwrap();
            energies.push(r.energies.total());
            energies.push(r.max_speed);
        }
        (fingerprint(&sim, &energies), sim.max_displacement())
    })
    .unwrap()
}

fn check(grid: bool, n: usize, kind: EstimatorKind, scheme: ForceScheme) {
    check_with(grid, n, kind, scheme, Membrane::Faces);
}

/// [`check`] with the membrane rule `membrane`.
fn check_with(grid: bool, n: usize, kind: EstimatorKind, scheme: ForceScheme, membrane: Membrane) {
    let (one, moved) = run(grid, n, (kind, scheme, membrane), 1);
    // Non-vacuity: the sheet moved, so the comparison is between non-trivial states.
    assert!(moved > 1e-6, "the scene did not move ({moved})");
    for threads in [2, 3, 4] {
        let (many, _) = run(grid, n, (kind, scheme, membrane), threads);
        assert_eq!(one.len(), many.len());
        let first = one.iter().zip(&many).position(|(a, b)| a != b);
        assert_eq!(
            first,
            None,
            "{} {n} {kind:?} {scheme:?} {membrane:?}: {threads} threads differ from 1 thread at word {first:?}",
            if grid { "grid" } else { "irregular" }
        );
    }
}

#[test]
fn variational_step_is_bitwise_identical_for_any_thread_count() {
    // 33² = 1089 vertices: below PARALLEL_MIN_VERTICES, so the sweep runs in one part (the
    // other loops of the step still run in parallel chunks).
    check(true, 32, EstimatorKind::Jet, ForceScheme::Variational);
    check(false, 32, EstimatorKind::Jet, ForceScheme::Variational);
}

#[test]
fn variational_parallel_sweep_is_bitwise_identical_for_any_thread_count() {
    // 105² = 11025 vertices: above PARALLEL_MIN_VERTICES, so the sweep itself runs in one part
    // per thread on its first, third and fifth sweeps at least (the timed choice's trials
    // alternate parallel and serial).
    for grid in [true, false] {
        let n = scene(grid, 104, EstimatorKind::Jet, ForceScheme::Variational).n_vertices();
        assert!(
            n >= cosserat::forces::PARALLEL_MIN_VERTICES,
            "{n} vertices: the parallel sweep is not exercised"
        );
        check(grid, 104, EstimatorKind::Jet, ForceScheme::Variational);
    }
}

/// The jet membrane's vertex stretching (its energy summed by each chunk's owner in index
/// order) keeps the sweep bitwise for any thread count, in one part and in parallel parts.
#[test]
fn jet_membrane_step_is_bitwise_identical_for_any_thread_count() {
    let jet = Membrane::Jet { faces: 0.1 };
    check_with(false, 32, EstimatorKind::Jet, ForceScheme::Variational, jet);
    check_with(
        false,
        104,
        EstimatorKind::Jet,
        ForceScheme::Variational,
        jet,
    );
}

#[test]
fn paper_step_is_bitwise_identical_for_any_thread_count() {
    check(true, 32, EstimatorKind::Paper, ForceScheme::PaperDivergence);
}

/// The simulation evaluates the variational scheme in one sweep; it must give the same
/// bits as the public two-call path `Estimator::update` + `InternalForces::compute`.
#[test]
fn blocked_sweep_equals_update_then_compute() {
    for grid in [true, false] {
        let mut sim = scene(grid, 32, EstimatorKind::Jet, ForceScheme::Variational);
        for _ in 0..5 {
            sim.step().unwrap();
        }
        // Move off the stepped state so that nothing is stale.
        for (k, p) in sim.state_mut().positions.iter_mut().enumerate() {
            p.z += 1e-3 * ((k as Real) * 0.37).sin();
        }
        let swept = sim.energies().internal;
        let mut geometry = sim.geometry().clone();
        let mut internal = sim.internal().clone();
        let mut forces = vec![Vec3::zeros(); sim.n_vertices()];
        sim.reference()
            .estimator
            .update(sim.topology(), &sim.state().positions, &mut geometry);
        let two_call = internal.compute(
            sim.reference(),
            sim.material(),
            &geometry,
            &sim.state().positions,
            &mut forces,
        );
        assert_eq!(swept.total().to_bits(), two_call.total().to_bits());
        assert!(swept.total() > 0.0);
        for (i, f) in forces.iter().enumerate() {
            assert_eq!(&sim.internal_forces()[i], f, "force at {i}");
            assert_eq!(
                sim.vertex_geometry(i),
                geometry.vertices[i],
                "geometry at {i}"
            );
            assert_eq!(
                sim.vertex_stress(i),
                internal.vertex_stress(sim.reference(), sim.material(), &geometry, i),
                "stress at {i}"
            );
        }
        assert_eq!(sim.geometry().degenerate, geometry.degenerate);
    }
}

/// The sweep's collapse scan names the same first vertex as a scan of the public geometry.
#[test]
fn blocked_sweep_reports_the_first_collapsed_vertex() {
    let mut sim = scene(true, 32, EstimatorKind::Jet, ForceScheme::Variational);
    // Squash the right part of the sheet towards the line x = 0.7 by 1e-6: area ratio 1e-6,
    // then 1e-12 in the metric determinant, all still finite.
    for p in sim.state_mut().positions.iter_mut() {
        if p.x > 0.7 {
            p.x = 0.7 + (p.x - 0.7) * 1e-6;
        }
    }
    let err = sim.step().unwrap_err();
    let expected = (0..sim.n_vertices())
        .map(|i| sim.vertex_geometry(i))
        .zip(&sim.reference().rest.vertices)
        .position(|(g, r)| {
            let ratio = g.metric.det / r.metric.det;
            ratio.is_nan() || ratio <= 1e-8
        })
        .unwrap();
    assert!(expected > 0);
    match err {
        cosserat::SimError::Collapsed { vertex, .. } => assert_eq!(vertex.idx(), expected),
        other => panic!("expected a collapse, got {other:?}"),
    }
}
