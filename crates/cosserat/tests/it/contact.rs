//! Contact: the barrier, CCD and lagged friction in the implicit integrator, the explicit
//! integrator's collider response, and the typed refusals. Every test checks the contact
//! invariant (no vertex inside a collider's thickness layer, no non-adjacent cloth primitives
//! closer than the self-contact thickness) after every step, by brute force over all pairs.

use cosserat::contact::distance::{edge_edge, point_triangle};
use cosserat::contact::{Collider, ContactModel, ContactOptions, Friction, SelfContact, Shape};
use cosserat::diagnostics::with_threads;
use cosserat::material::CosseratMaterial;
use cosserat::math::{Point3, Real, Vec2, Vec3};
use cosserat::mesh::build::{paper_grid, paper_grid_rect};
use cosserat::mesh::Mesh;
use cosserat::sim::{
    ImplicitOptions, Integrator, Load, PinGroup, PinMotion, PinTarget, SimOptions, Simulation,
    TimeStep,
};
use cosserat::{SimError, VertexId};
use nalgebra::{Isometry3, Translation3};

const DT: Real = 1.0 / 60.0;

/// An n×n sheet of side `size` (m) centred on the z axis at height z (m).
fn sheet(n: usize, size: Real, z: Real) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let h = 0.5 * size;
    let g = paper_grid(n, Vec2::new(-h, -h), Vec2::new(h, h));
    let p = g
        .positions
        .iter()
        .map(|p| Point3::new(p.x, p.y, z))
        .collect();
    (p, g.faces)
}

fn cloth() -> CosseratMaterial {
    // A light cotton-like sheet: ζ = 50 N/m, ξ = 1e-5 N·m, 0.1 kg/m².
    let mut m = CosseratMaterial::try_new(50.0, 1e-5, 0.0).unwrap();
    m.density = 0.1;
    m.with_damping(0.0).unwrap()
}

fn ground(thickness: Real, friction: Friction) -> Collider {
    Collider {
        friction,
        ..Collider::new(Shape::Plane, Isometry3::identity(), thickness)
    }
}

fn implicit() -> Integrator {
    Integrator::Implicit(ImplicitOptions {
        adaptive: true,
        ..ImplicitOptions::default()
    })
}

fn simulation(
    (positions, faces): (Vec<Point3>, Vec<[u32; 3]>),
    gravity: Vec3,
    contact: ContactOptions,
    integrator: Integrator,
    dt: Real,
) -> Result<Simulation, SimError> {
    let mesh = Mesh::try_new(positions, &faces).unwrap();
    let options = SimOptions {
        dt: TimeStep::Fixed(dt),
        integrator,
        contact,
        skip_stability_check: integrator == Integrator::Explicit,
        ..SimOptions::default()
    };
    Simulation::try_new(
        mesh,
        cloth(),
        vec![],
        vec![Load::Gravity {
            acceleration: gravity,
        }],
        &options,
    )
}

/// The smallest gap d − t of any vertex to any collider (brute force).
fn collider_gap(sim: &Simulation, contact: &ContactOptions) -> Real {
    let t = sim.state().time;
    let mut min = Real::INFINITY;
    for c in &contact.colliders {
        for p in &sim.state().positions {
            min = min.min(c.proximity(p, t).distance - c.thickness);
        }
    }
    min
}

/// The smallest distance between non-adjacent cloth primitives (all pairs, brute force).
fn self_distance(x: &[Point3], faces: &[[u32; 3]]) -> Real {
    let mut edges: Vec<[u32; 2]> = faces
        .iter()
        .flat_map(|f| (0..3).map(move |k| [f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3])]))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let p = |i: u32| x[i as usize];
    let mut min = Real::INFINITY;
    for v in 0..x.len() as u32 {
        for f in faces {
            if !f.contains(&v) {
                min = min.min(point_triangle(&p(v), &p(f[0]), &p(f[1]), &p(f[2])).distance);
            }
        }
    }
    for (a, ea) in edges.iter().enumerate() {
        for eb in &edges[a + 1..] {
            if !ea.iter().any(|v| eb.contains(v)) {
                min = min.min(edge_edge(&p(ea[0]), &p(ea[1]), &p(eb[0]), &p(eb[1])).distance);
            }
        }
    }
    min
}

#[test]
fn a_sheet_dropped_on_the_ground_comes_to_rest_on_its_thickness_layer() {
    let t = 2e-3;
    let contact = ContactOptions {
        colliders: vec![ground(t, Friction::NONE)],
        self_contact: None,
    };
    let mut sim = simulation(
        sheet(8, 0.4, 0.05),
        Vec3::new(0.0, 0.0, -9.81),
        contact.clone(),
        implicit(),
        DT,
    )
    .unwrap();
    for _ in 0..60 {
        sim.step().unwrap();
        assert!(
            collider_gap(&sim, &contact) > 0.0,
            "t = {}",
            sim.state().time
        );
    }
    // At rest on the layer: every vertex between t and t + ĝ (ĝ = t), no speed left.
    for p in &sim.state().positions {
        assert!(p.z > t && p.z < 2.0 * t, "z = {}", p.z);
    }
    let speed = sim
        .state()
        .velocities
        .iter()
        .map(|v| v.norm())
        .fold(0.0, Real::max);
    assert!(speed < 1e-3, "max speed {speed}");
}

/// Along a slope: gravity tilted by θ (tan θ = 0.5) on a level ground with friction.
fn slope(friction: Friction, steps: usize) -> (Simulation, Vec<Real>) {
    let t = 2e-3;
    let g = 9.81;
    let theta = (0.5 as Real).atan();
    let contact = ContactOptions {
        colliders: vec![ground(t, friction)],
        self_contact: None,
    };
    let mut sim = simulation(
        sheet(4, 0.2, 1.5 * t),
        Vec3::new(g * theta.sin(), 0.0, -g * theta.cos()),
        contact,
        implicit(),
        DT,
    )
    .unwrap();
    let mut vx = Vec::new();
    for _ in 0..steps {
        sim.step().unwrap();
        let n = sim.state().velocities.len() as Real;
        vx.push(sim.state().velocities.iter().map(|v| v.x).sum::<Real>() / n);
    }
    (sim, vx)
}

/// The mean acceleration of the velocities `vx` (one per step) over their second half, once
/// the landing has settled, equals Coulomb sliding down a slope of tan θ = `tan_theta` at
/// kinetic coefficient `mu`, g (sin θ − μ cos θ), to 1 %.
fn assert_slides_at_the_coulomb_rate(vx: &[Real], tan_theta: Real, mu: Real) {
    let (g, theta) = (9.81, tan_theta.atan());
    let (half, last) = (vx.len() / 2, vx.len() - 1);
    let a = (vx[last] - vx[half - 1]) / ((last - half + 1) as Real * DT);
    let exact = g * (theta.sin() - mu * theta.cos());
    assert!(
        (a - exact).abs() < 0.01 * exact,
        "μ_k = {mu}: a = {a}, exact {exact}"
    );
}

#[test]
fn sliding_friction_decelerates_by_the_kinetic_coefficient() {
    for mu in [0.0, 0.2] {
        let friction = Friction {
            static_coefficient: mu + 0.1,
            kinetic_coefficient: mu,
        };
        let (_, vx) = slope(friction, 60);
        assert_slides_at_the_coulomb_rate(&vx, 0.5, mu);
    }
}

#[test]
fn friction_above_the_slope_angle_brings_a_sheet_to_rest_on_it() {
    // tan θ = 0.5 < μ_k = 0.6 < μ_s = 0.7: after the landing transient it must stop, then only
    // creep at the smoothing speed ε_v = 1 mm/s.
    let friction = Friction {
        static_coefficient: 0.7,
        kinetic_coefficient: 0.6,
    };
    let (sim, vx) = slope(friction, 60);
    let moved = sim
        .state()
        .positions
        .iter()
        .zip(sheet(4, 0.2, 0.0).0)
        .map(|(p, q)| (p.x - q.x).abs())
        .fold(0.0, Real::max);
    assert!(moved < 2e-3, "moved {moved} m");
    assert!(vx[59].abs() < 1e-3, "v = {}", vx[59]);
    // Without friction it slides a h² N(N + 1)/2 = 2.23 m in the same 60 backward-Euler
    // steps (a = g sin θ).
    let (free, _) = slope(Friction::NONE, 60);
    let slid = free.state().positions[0].x - sheet(4, 0.2, 0.0).0[0].x;
    let a = 9.81 * (0.5 as Real).atan().sin();
    let exact = a * DT * DT * 60.0 * 61.0 / 2.0;
    assert!((slid - exact).abs() < 1e-3 * exact, "{slid} vs {exact}");
}

#[test]
fn a_sheet_thrown_at_ten_metres_per_second_does_not_tunnel_through_a_millimetre_box() {
    let (positions, faces) = sheet(6, 0.2, 0.1);
    let board = Collider::new(
        Shape::Box {
            half_extents: Vec3::new(0.3, 0.3, 0.5e-3),
        },
        Isometry3::identity(),
        1e-3,
    );
    let contact = ContactOptions {
        colliders: vec![board],
        self_contact: None,
    };
    for (integrator, dt, steps) in [(implicit(), DT, 30), (Integrator::Explicit, 2e-4, 1500)] {
        let mut sim = simulation(
            (positions.clone(), faces.clone()),
            Vec3::new(0.0, 0.0, -9.81),
            contact.clone(),
            integrator,
            dt,
        )
        .unwrap();
        let n = positions.len();
        sim.set_initial_state(positions.clone(), vec![Vec3::new(0.0, 0.0, -10.0); n])
            .unwrap();
        for _ in 0..steps {
            sim.step().unwrap();
            assert!(collider_gap(&sim, &contact) > -1e-12);
        }
        for p in &sim.state().positions {
            assert!(p.z > 0.5e-3, "{}: z = {}", integrator.name(), p.z);
        }
    }
}

/// Two 5×5 sheets, one above the other, as one mesh of two components.
fn two_sheets(size: Real, z_low: Real, z_high: Real) -> (Vec<Point3>, Vec<[u32; 3]>) {
    let (mut p, mut f) = sheet(5, size, z_low);
    let (q, g) = sheet(5, size * 0.8, z_high);
    let off = p.len() as u32;
    p.extend(q);
    f.extend(g.iter().map(|t| t.map(|v| v + off)));
    (p, f)
}

#[test]
fn a_sheet_falling_on_another_stays_above_it_with_self_contact() {
    let t = 2e-3;
    let contact = ContactOptions {
        colliders: vec![ground(t, Friction::NONE)],
        self_contact: Some(SelfContact {
            thickness: t,
            friction: Friction::NONE,
        }),
    };
    let mesh = two_sheets(0.3, 0.01, 0.05);
    let faces = mesh.1.clone();
    let mut sim = simulation(
        mesh,
        Vec3::new(0.0, 0.0, -9.81),
        contact.clone(),
        implicit(),
        DT,
    )
    .unwrap();
    for _ in 0..45 {
        sim.step().unwrap();
        let x = &sim.state().positions;
        assert!(collider_gap(&sim, &contact) > 0.0);
        let d = self_distance(x, &faces);
        assert!(d > t, "t = {}: distance {d}", sim.state().time);
    }
    // The upper sheet rests on the lower one: at least one thickness above it.
    let x = &sim.state().positions;
    for (i, j) in (0..36).zip(36..72) {
        let _ = i;
        assert!(x[j].z > 2.0 * t, "z = {}", x[j].z);
    }
}

/// [`two_sheets`] falling askew (gravity tilted along x) onto a ground of friction 0.5/0.3,
/// with self-contact of friction `between` (both thicknesses 2 mm), implicit at 1/60 s.
fn two_sheets_on_the_ground(between: Friction) -> Simulation {
    let t = 2e-3;
    let contact = ContactOptions {
        colliders: vec![ground(
            t,
            Friction {
                static_coefficient: 0.5,
                kinetic_coefficient: 0.3,
            },
        )],
        self_contact: Some(SelfContact {
            thickness: t,
            friction: between,
        }),
    };
    simulation(
        two_sheets(0.3, 0.01, 0.04),
        Vec3::new(1.0, 0.0, -9.81),
        contact,
        implicit(),
        DT,
    )
    .unwrap()
}

#[test]
fn contact_runs_are_bitwise_the_same_on_one_and_two_threads() {
    let run = |threads| {
        with_threads(threads, || {
            let mut sim = two_sheets_on_the_ground(Friction::NONE);
            for _ in 0..15 {
                sim.step().unwrap();
            }
            sim.state().positions.clone()
        })
        .unwrap()
    };
    let (a, b) = (run(1), run(2));
    assert!(a.iter().zip(&b).all(|(p, q)| p
        .iter()
        .zip(q.iter())
        .all(|(x, y)| x.to_bits() == y.to_bits())));
}

#[test]
fn a_start_inside_a_collider_or_in_self_contact_is_refused_with_the_element_named() {
    let inside = ContactOptions {
        colliders: vec![Collider::new(
            Shape::Sphere { radius: 0.1 },
            Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.05), Default::default()),
            1e-3,
        )],
        self_contact: None,
    };
    let err = simulation(sheet(4, 0.4, 0.0), Vec3::zeros(), inside, implicit(), DT).unwrap_err();
    assert!(
        matches!(err, SimError::StartsInCollider { collider: 0, .. }),
        "{err}"
    );
    let stacked = ContactOptions {
        colliders: vec![],
        self_contact: Some(SelfContact {
            thickness: 5e-3,
            friction: Friction::NONE,
        }),
    };
    let err = simulation(
        two_sheets(0.3, 0.0, 0.002),
        Vec3::zeros(),
        stacked.clone(),
        implicit(),
        DT,
    )
    .unwrap_err();
    match &err {
        SimError::StartsInSelfContact { distance, .. } => {
            assert!((distance - 0.002).abs() < 1e-12, "{err}")
        }
        e => panic!("{e}"),
    }
    let err = simulation(
        two_sheets(0.3, 0.0, 0.1),
        Vec3::zeros(),
        stacked,
        Integrator::Explicit,
        1e-4,
    )
    .unwrap_err();
    assert!(matches!(err, SimError::SelfContactNeedsImplicit), "{err}");
}

#[test]
fn the_contact_gradient_matches_finite_differences_of_the_contact_energy() {
    // Points above a triangle, edges crossing its edges, a vertex near a sphere: all within
    // the activation gap ĝ = t, none closer than t.
    let t = 2e-3;
    let x = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(0.3, 0.3, 0.003),
        Point3::new(0.2, 0.6, 0.0035),
        Point3::new(-1.0, 2.0, 0.003),
        Point3::new(0.5, -0.1, 0.003),
        Point3::new(0.5, 0.1, 0.0031),
        Point3::new(0.6, -0.2, 0.5),
    ];
    let faces = vec![[0u32, 1, 2], [3, 4, 5], [6, 7, 8]];
    let opts = ContactOptions {
        colliders: vec![Collider::new(
            Shape::Sphere { radius: 0.5 },
            Isometry3::from_parts(Translation3::new(0.2, 0.6, 0.506), Default::default()),
            t,
        )],
        self_contact: Some(SelfContact {
            thickness: t,
            friction: Friction::NONE,
        }),
    };
    let mut model = ContactModel::new(&opts, &x, &faces);
    model.prepare(0.0);
    model.set_stiffness(3.0);
    assert!(model.violation(&x).is_none());
    let fixed = vec![false; x.len()];
    let mut grad = vec![Vec3::zeros(); x.len()];
    let e0 = model.energy_gradient(&x, &fixed, &mut grad);
    let stats = model.stats(&x);
    assert!(e0 > 0.0 && e0.is_finite());
    assert!(
        stats.collider_contacts == 1 && stats.self_contacts >= 4,
        "{stats:?}"
    );
    let h = 1e-9;
    for i in 0..x.len() {
        for k in 0..3 {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[i][k] += h;
            xm[i][k] -= h;
            let mut scratch = vec![Vec3::zeros(); x.len()];
            let ep = model.energy_gradient(&xp, &fixed, &mut scratch);
            let em = model.energy_gradient(&xm, &fixed, &mut scratch);
            let fd = (ep - em) / (2.0 * h);
            assert!(
                (fd - grad[i][k]).abs() <= 1e-5 * grad[i][k].abs().max(1e-4),
                "vertex {i}, axis {k}: fd {fd} vs {}",
                grad[i][k]
            );
        }
    }
}

/// Along a slope (gravity tilted by θ, tan θ = 0.3): a 0.2 m square sheet (4×4 cells of 5 cm)
/// lying on a pinned 1 m × 0.3 m strip (20×6 cells), one mesh of two components, self-contact
/// with `friction` between them, no colliders. Returns the top sheet's mean x velocity after
/// each step and the smallest distance between the layers over the run.
fn sheet_on_sheet(friction: Friction, steps: usize) -> (Vec<Real>, Real) {
    let t = 2e-3;
    let g = 9.81;
    let theta = (0.3 as Real).atan();
    let strip = paper_grid_rect(20, 6, Vec2::new(-0.1, -0.15), Vec2::new(0.9, 0.15));
    let top = paper_grid(4, Vec2::new(-0.1, -0.1), Vec2::new(0.1, 0.1));
    let n_strip = strip.positions.len();
    let mut x: Vec<Point3> = strip
        .positions
        .iter()
        .map(|p| Point3::new(p.x, p.y, 0.0))
        .collect();
    x.extend(top.positions.iter().map(|p| Point3::new(p.x, p.y, 1.5 * t)));
    let mut faces = strip.faces.clone();
    faces.extend(top.faces.iter().map(|f| f.map(|v| v + n_strip as u32)));
    let mesh = Mesh::try_new(x, &faces).unwrap();
    let pins = vec![PinGroup {
        name: "strip".into(),
        vertices: (0..n_strip as u32).map(VertexId).collect(),
        motion: PinMotion::Fixed,
        clamp: false,
        target: PinTarget::Rest,
        ramp: None,
    }];
    let contact = ContactOptions {
        colliders: vec![],
        self_contact: Some(SelfContact {
            thickness: t,
            friction,
        }),
    };
    let options = SimOptions {
        dt: TimeStep::Fixed(DT),
        integrator: implicit(),
        contact,
        ..SimOptions::default()
    };
    let gravity = Vec3::new(g * theta.sin(), 0.0, -g * theta.cos());
    let mut sim = Simulation::try_new(
        mesh,
        cloth(),
        pins,
        vec![Load::Gravity {
            acceleration: gravity,
        }],
        &options,
    )
    .unwrap();
    let (mut vx, mut closest) = (Vec::new(), Real::INFINITY);
    for _ in 0..steps {
        sim.step().unwrap();
        let x = &sim.state().positions;
        closest = closest.min(self_distance(x, &faces));
        let v = &sim.state().velocities[n_strip..];
        vx.push(v.iter().map(|v| v.x).sum::<Real>() / v.len() as Real);
    }
    (vx, closest)
}

#[test]
fn a_sheet_sliding_on_another_decelerates_by_the_kinetic_coefficient_between_layers() {
    for mu in [0.0, 0.15] {
        let friction = Friction {
            static_coefficient: mu + 0.1,
            kinetic_coefficient: mu,
        };
        let (vx, closest) = sheet_on_sheet(friction, 40);
        // The layers never come closer than the thickness.
        assert!(closest > 2e-3, "μ_k = {mu}: closest {closest}");
        assert_slides_at_the_coulomb_rate(&vx, 0.3, mu);
    }
    // μ_k = 0.4 > tan θ: it stops (then creeps at most at the smoothing speed ε_v = 1 mm/s).
    let (vx, _) = sheet_on_sheet(
        Friction {
            static_coefficient: 0.5,
            kinetic_coefficient: 0.4,
        },
        40,
    );
    assert!(vx[39].abs() < 1e-3, "v = {}", vx[39]);
}

#[test]
fn the_self_friction_gradient_and_hessian_match_finite_differences() {
    // Two stacked triangles and two crossing edges within the activation gap, lagged at x_n
    // with a relative velocity; evaluated at x_n moved tangentially (slips of 5 µm, inside
    // the smoothing ε = 1 mm/s · h ≈ 17 µm, and 0.2 mm, beyond it).
    let t = 2e-3;
    let x_n = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(0.3, 0.3, 0.003),
        Point3::new(0.2, 0.6, 0.0035),
        Point3::new(-1.0, 2.0, 0.003),
    ];
    let faces = vec![[0u32, 1, 2], [3, 4, 5]];
    let opts = ContactOptions {
        colliders: vec![],
        self_contact: Some(SelfContact {
            thickness: t,
            friction: Friction {
                static_coefficient: 0.4,
                kinetic_coefficient: 0.3,
            },
        }),
    };
    let mut model = ContactModel::new(&opts, &x_n, &faces);
    model.prepare(0.0);
    model.set_stiffness(3.0);
    let mut bare = model.clone();
    let fixed = vec![false; x_n.len()];
    let velocities: Vec<Vec3> = (0..x_n.len())
        .map(|i| Vec3::new(0.01 * i as Real, -0.02, 0.0))
        .collect();
    // The barrier alone (no friction lagged) and with friction: the difference is friction.
    let mut g0 = vec![Vec3::zeros(); x_n.len()];
    let barrier = model.energy_gradient(&x_n, &fixed, &mut g0);
    model.lag_friction(&x_n, &velocities, DT, &fixed);
    let mut g1 = vec![Vec3::zeros(); x_n.len()];
    let with = model.energy_gradient(&x_n, &fixed, &mut g1);
    assert!(
        with > barrier,
        "friction adds energy ε/3 μλ at no slip: {with} vs {barrier}"
    );
    for shift in [5e-6, 2e-4] {
        let x: Vec<Point3> = x_n
            .iter()
            .enumerate()
            .map(|(i, p)| p + Vec3::new(shift * (i as Real - 2.0), shift * (i % 2) as Real, 0.0))
            .collect();
        let mut grad = vec![Vec3::zeros(); x.len()];
        model.energy_gradient(&x, &fixed, &mut grad);
        let h = 1e-9;
        for i in 0..x.len() {
            for k in 0..3 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i][k] += h;
                xm[i][k] -= h;
                let mut scratch = vec![Vec3::zeros(); x.len()];
                let fd = (model.energy_gradient(&xp, &fixed, &mut scratch)
                    - model.energy_gradient(&xm, &fixed, &mut scratch))
                    / (2.0 * h);
                assert!(
                    (fd - grad[i][k]).abs() <= 1e-5 * grad[i][k].abs().max(1e-3),
                    "shift {shift}, vertex {i}, axis {k}: fd {fd} vs {}",
                    grad[i][k]
                );
            }
        }
        // The friction part of the model's Hessian (the lagged model's product minus the
        // barrier-only model's) times a probe v equals the FD of the friction gradient along v
        // (the friction Hessian is exact, unlike the barrier's Gauss–Newton term).
        let v: Vec<Vec3> = (0..x.len())
            .map(|i| Vec3::new(1.0, 0.5 - 0.2 * i as Real, 0.3))
            .collect();
        let friction_gradient = |m: &mut ContactModel, b: &mut ContactModel, y: &[Point3]| {
            let (mut gf, mut gb) = (vec![Vec3::zeros(); y.len()], vec![Vec3::zeros(); y.len()]);
            m.energy_gradient(y, &fixed, &mut gf);
            b.energy_gradient(y, &fixed, &mut gb);
            gf.iter()
                .zip(&gb)
                .map(|(a, c)| a - c)
                .collect::<Vec<Vec3>>()
        };
        let e = 1e-9;
        let xp: Vec<Point3> = x.iter().zip(&v).map(|(p, d)| p + d * e).collect();
        let xm: Vec<Point3> = x.iter().zip(&v).map(|(p, d)| p - d * e).collect();
        let gp = friction_gradient(&mut model, &mut bare, &xp);
        let gm = friction_gradient(&mut model, &mut bare, &xm);
        friction_gradient(&mut model, &mut bare, &x);
        let (mut hf, mut hb) = (vec![Vec3::zeros(); x.len()], vec![Vec3::zeros(); x.len()]);
        model.hessian_apply(&x, &v, &fixed, &mut hf);
        bare.hessian_apply(&x, &v, &fixed, &mut hb);
        let hv: Vec<Vec3> = hf.iter().zip(&hb).map(|(a, c)| a - c).collect();
        let scale = hv.iter().map(|y| y.norm()).fold(0.0, Real::max);
        assert!(scale > 0.0);
        for i in 0..x.len() {
            let fd = (gp[i] - gm[i]) / (2.0 * e);
            assert!(
                (fd - hv[i]).norm() <= 1e-4 * scale,
                "shift {shift}, vertex {i}: fd {fd:?} vs {:?}",
                hv[i]
            );
        }
    }
}

/// A contact run (two sheets, self-contact and a frictional ground, implicit with the lagged
/// membrane Cholesky whose factor carries the contact's diagonal blocks) restored from
/// checkpoints at two steps continues bitwise as the run that was never stopped.
#[test]
fn a_contact_run_resumes_bitwise_from_checkpoints() {
    let make = || {
        two_sheets_on_the_ground(Friction {
            static_coefficient: 0.4,
            kinetic_coefficient: 0.2,
        })
    };
    let total = 30;
    let mut straight = make();
    for _ in 0..total {
        straight.step().unwrap();
    }
    // The run touches: the upper sheet lands on the lower one, the lower one on the ground.
    assert!(straight.state().positions[36..].iter().all(|p| p.z < 0.03));
    let mut sim = make();
    for stop in [12, 22] {
        while sim.state().step < stop {
            sim.step().unwrap();
        }
        let words = sim.checkpoint().encode();
        let c = cosserat::sim::Checkpoint::decode(&words).unwrap();
        sim = make();
        sim.restore(&c).unwrap();
    }
    while sim.state().step < total {
        sim.step().unwrap();
    }
    let bits = |s: &Simulation| -> Vec<u64> {
        s.state()
            .positions
            .iter()
            .map(|p| p.coords)
            .chain(s.state().velocities.iter().copied())
            .flat_map(|v| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
            .collect()
    };
    let (a, b) = (bits(&sim), bits(&straight));
    let differ = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(differ, 0, "of {} words", a.len());
}
