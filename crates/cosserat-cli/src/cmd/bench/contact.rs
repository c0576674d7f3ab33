//! `cosserat bench --integrator contact`: the cost of contact. A 1 m square sheet (the paper's
//! grid, `n` segments per side) falls from 0.45 m onto a sphere (radius 0.2 m, resting on the
//! ground) and the ground, with the implicit integrator at dt = 1/60 s; the same scene without
//! the colliders (the sheet falls freely) is the "off" case. The material is a soft sheet that
//! the Newton solver handles well in folds (ζ = 50 N/m, ξ = 1e-3 N·m, μ = 0.15 kg/m²,
//! ϱ = 0.05 kg/(m² s)); the colliders have thickness 2 mm and friction μ_s = 0.4, μ_k = 0.3.
//! Steps 0 … `--steps` are timed (the sheet reaches the sphere at step 5); the contact share is
//! the time in `crate::contact` (barrier, friction, broad phase, Hessian products, CCD) over
//! the whole step, from the library's stage timer.

use std::time::Instant;

use cosserat::contact::{Collider, ContactOptions, Friction, Shape};
use cosserat::diagnostics::with_threads;
use cosserat::material::CosseratMaterial;
use cosserat::mesh::build::paper_grid;
use cosserat::mesh::Mesh;
use cosserat::sim::{ImplicitOptions, Integrator, Load, SimOptions, Simulation, TimeStep};
use cosserat::{Point3, Vec2, Vec3};
use nalgebra::{Isometry3, Translation3};
use serde::Serialize;

use super::{median, BenchArgs};

/// One row of the contact bench.
#[derive(Serialize, Debug, Clone)]
pub struct ContactCase {
    /// Segments per side.
    pub segments: usize,
    /// Vertices.
    pub vertices: usize,
    /// Rayon threads.
    pub threads: usize,
    /// Whether the colliders are there.
    pub contact: bool,
    /// Timed steps.
    pub steps: usize,
    /// Median wall time of one step (ms).
    pub ms_per_step: f64,
    /// Total wall time of the timed steps (s).
    pub total_s: f64,
    /// Mean Newton iterations per step.
    pub newton_per_step: f64,
    /// Mean linear (CG) iterations per step.
    pub linear_per_step: f64,
    /// Time in contact code over the whole step time (0 … 1).
    pub contact_share: f64,
    /// Active collider contacts at the last step.
    pub contacts: usize,
}

fn scene(n: usize, contact: bool) -> anyhow::Result<Simulation> {
    let g = paper_grid(n, Vec2::new(-0.5, -0.5), Vec2::new(0.5, 0.5));
    let positions: Vec<Point3> = g
        .positions
        .iter()
        .map(|p| Point3::new(p.x, p.y, 0.45))
        .collect();
    let mesh = Mesh::try_new(positions, &g.faces)?;
    let mut material = CosseratMaterial::try_new(50.0, 1e-3, 0.0)?;
    material.density = 0.15;
    let material = material.with_damping(0.05)?;
    let friction = Friction {
        static_coefficient: 0.4,
        kinetic_coefficient: 0.3,
    };
    let colliders = if contact {
        vec![
            Collider {
                friction,
                ..Collider::new(Shape::Plane, Isometry3::identity(), 2e-3)
            },
            Collider {
                friction,
                ..Collider::new(
                    Shape::Sphere { radius: 0.2 },
                    Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.2), Default::default()),
                    2e-3,
                )
            },
        ]
    } else {
        Vec::new()
    };
    let options = SimOptions {
        dt: TimeStep::Fixed(1.0 / 60.0),
        integrator: Integrator::Implicit(ImplicitOptions {
            adaptive: true,
            ..ImplicitOptions::default()
        }),
        contact: ContactOptions {
            colliders,
            self_contact: None,
        },
        ..SimOptions::default()
    };
    Ok(Simulation::try_new(
        mesh,
        material,
        vec![],
        vec![Load::Gravity {
            acceleration: Vec3::new(0.0, 0.0, -9.81),
        }],
        &options,
    )?)
}

/// Runs the bench for every size and thread count, contact off and on.
///
/// # Errors
/// A setup error or a failed step.
pub fn run_contact(
    args: &BenchArgs,
    sizes: &[usize],
    threads: &[usize],
) -> anyhow::Result<Vec<ContactCase>> {
    let steps = args.steps.unwrap_or(if args.quick { 8 } else { 40 });
    let mut out = Vec::new();
    for &n in sizes {
        for &t in threads {
            for contact in [false, true] {
                let case = with_threads(t, || -> anyhow::Result<ContactCase> {
                    let mut sim = scene(n, contact)?;
                    sim.set_timing(true);
                    let (mut ms, mut newton, mut linear) = (Vec::new(), 0u64, 0u64);
                    let (mut inside, mut whole) = (0.0, 0.0);
                    let mut contacts = 0;
                    let start = Instant::now();
                    for _ in 0..steps {
                        let t0 = Instant::now();
                        let r = sim.step()?;
                        ms.push(t0.elapsed().as_secs_f64() * 1e3);
                        newton += u64::from(r.solve.newton_iterations);
                        linear += u64::from(r.solve.linear_iterations);
                        inside += r.timings.contact.as_secs_f64();
                        whole += r.timings.total().as_secs_f64();
                        contacts = r.contact.map_or(0, |c| c.collider_contacts);
                    }
                    Ok(ContactCase {
                        segments: n,
                        vertices: (n + 1) * (n + 1),
                        threads: t,
                        contact,
                        steps,
                        ms_per_step: median(ms),
                        total_s: start.elapsed().as_secs_f64(),
                        newton_per_step: newton as f64 / steps as f64,
                        linear_per_step: linear as f64 / steps as f64,
                        contact_share: if whole > 0.0 { inside / whole } else { 0.0 },
                        contacts,
                    })
                })??;
                out.push(case);
            }
        }
    }
    Ok(out)
}

/// Prints the table.
pub fn print_contact(cases: &[ContactCase]) {
    println!("cosserat bench --integrator contact: a 1 m sheet dropped from 0.45 m onto a sphere (r = 0.2 m) and the");
    println!("ground, implicit backward Euler at dt = 1/60 s; `off` is the same fall without the colliders. ms/step =");
    println!("median over the timed steps; contact = share of the step spent in contact code (barrier, friction,");
    println!("broad phase, Hessian products, CCD).\n");
    println!(
        "{:>4} {:>6} {:>3} {:>7} {:>6} {:>9} {:>8} {:>7} {:>7} {:>8} {:>8}",
        "n",
        "verts",
        "thr",
        "contact",
        "steps",
        "ms/step",
        "total s",
        "newton",
        "cg",
        "share",
        "contacts"
    );
    for c in cases {
        println!(
            "{:>4} {:>6} {:>3} {:>7} {:>6} {:>9.2} {:>8.2} {:>7.1} {:>7.1} {:>7.1}% {:>8}",
            c.segments,
            c.vertices,
            c.threads,
            if c.contact { "on" } else { "off" },
            c.steps,
            c.ms_per_step,
            c.total_s,
            c.newton_per_step,
            c.linear_per_step,
            100.0 * c.contact_share,
            c.contacts
        );
    }
}
