//! The aerodynamic load ([`Load::Air`]) in the integrators: a flat plate falling in still air
//! reaches the terminal speed √(2μg/(ρC_N)) and follows the exact v(t) = v_t tanh(g t/v_t) at
//! the second order; a sheet in a wind gets the flat-plate normal force (drag and
//! lift); the linearly implicit drag (in both integrators) follows its one-step recurrence
//! exactly and cannot overshoot the wind however light the sheet. (A run in a turbulent,
//! gusting wind resumes bitwise from a checkpoint: `checkpoint.rs`.)

use cosserat::material::CosseratMaterial;
use cosserat::math::{Point3, Real, Vec2, Vec3};
use cosserat::mesh::build::paper_grid;
use cosserat::mesh::Mesh;
use cosserat::sim::{
    Air, ImplicitOptions, ImplicitScheme, Integrator, Load, NewtonOptions, SimOptions, Simulation,
    TimeStep, WindField,
};
use nalgebra::Matrix3;

const RHO: Real = 1.2;
const CN: Real = 1.17;

/// A free 6×6 unit sheet (ζ = 2 N/m, ξ = 1e-3 N·m, areal density `mu`), rotated by `tilt`
/// (rad) about the x axis from the plane z = 0, with the loads `loads`.
fn free_sheet(
    mu: Real,
    tilt: Real,
    loads: Vec<Load>,
    integrator: Integrator,
    dt: Real,
) -> Simulation {
    free_sheet_of((2.0, 1e-3), mu, tilt, loads, integrator, dt)
}

/// [`free_sheet`] with (ζ, ξ) = `moduli` (N/m, N·m).
fn free_sheet_of(
    (zeta, xi): (Real, Real),
    mu: Real,
    tilt: Real,
    loads: Vec<Load>,
    integrator: Integrator,
    dt: Real,
) -> Simulation {
    let g = paper_grid(6, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
    let (c, s) = (tilt.cos(), tilt.sin());
    let positions: Vec<Point3> = g
        .positions
        .iter()
        .map(|p| Point3::new(p.x, p.y * c - p.z * s, p.y * s + p.z * c))
        .collect();
    let mesh = Mesh::try_new(positions, &g.faces).unwrap();
    let material = CosseratMaterial::try_new(zeta, xi, 0.0)
        .unwrap()
        .with_density(mu)
        .unwrap();
    let options = SimOptions {
        dt: TimeStep::Fixed(dt),
        integrator,
        ..SimOptions::default()
    };
    Simulation::try_new(mesh, material, vec![], loads, &options).unwrap()
}

fn still_air() -> Air {
    Air {
        wind: WindField::uniform(Vec3::zeros()),
        density: RHO,
        normal: CN,
        friction: 0.01,
    }
}

fn gravity() -> Load {
    Load::Gravity {
        acceleration: Vec3::new(0.0, 0.0, -9.81),
    }
}

fn implicit(scheme: ImplicitScheme) -> Integrator {
    Integrator::Implicit(ImplicitOptions {
        scheme,
        newton: NewtonOptions {
            tolerance: 1e-12,
            step_tolerance: 1e-14,
            ..NewtonOptions::implicit()
        },
        ..ImplicitOptions::default()
    })
}

/// Mean fall speed −v_z over the vertices, and the largest deviation of one vertex from it
/// (the sheet falls flat: a rigid translation).
fn fall_speed(sim: &Simulation) -> (Real, Real) {
    let v = &sim.state().velocities;
    let mean = -v.iter().map(|v| v.z).sum::<Real>() / v.len() as Real;
    let spread = v
        .iter()
        .map(|v| (-v.z - mean).abs().max(v.x.abs()).max(v.y.abs()))
        .fold(0.0, Real::max);
    (mean, spread)
}

/// A flat sheet of μ = 1 kg/m² falls in still air: it stays flat and reaches the flat plate's
/// terminal speed v_t = √(2μg/(ρC_N)) = 3.74 m/s, with the implicit and the explicit
/// integrator (the steady state is exact in the linearized drag).
#[test]
fn a_falling_sheet_reaches_the_flat_plates_terminal_speed() {
    let mu = 1.0;
    let vt = (2.0 * mu * 9.81 / (RHO * CN)).sqrt();
    let loads = || vec![gravity(), Load::Air(still_air())];
    let mut sim = free_sheet(
        mu,
        0.0,
        loads(),
        implicit(ImplicitScheme::BackwardEuler),
        1.0 / 60.0,
    );
    for _ in 0..360 {
        sim.step().unwrap();
    }
    let (v, spread) = fall_speed(&sim);
    assert!((v - vt).abs() <= 1e-9 * vt, "implicit: {v} vs {vt}");
    assert!(spread <= 1e-9 * vt, "implicit: spread {spread}");
    let probe = free_sheet(mu, 0.0, loads(), Integrator::Explicit, 1e-6);
    let dt = 0.5 * probe.critical_dt().unwrap();
    let mut sim = free_sheet(mu, 0.0, loads(), Integrator::Explicit, dt);
    while sim.state().time < 6.0 {
        sim.step().unwrap();
    }
    let (v, spread) = fall_speed(&sim);
    assert!((v - vt).abs() <= 1e-9 * vt, "explicit: {v} vs {vt}");
    assert!(spread <= 1e-9 * vt, "explicit: spread {spread}");
}

/// The fall from rest against the exact v(t) = v_t tanh(g t / v_t) at t = 0.4 s, at 20 to 160
/// steps: both schemes converge at the second order (observed 1.9–2.1).
/// - Backward Euler, first order in general, is second order here: its drag k v_n v_{n+1},
///   lagged in |v|, is k v_{n+½}² + O(h²) (the geometric mean of the step's end speeds), and
///   gravity is constant; the expansion of v_{n+1} = (v_n + h g)/(1 + h k v_n) matches the
///   exact solution's to h².
/// - BDF2 makes its drag matrix from the extrapolated 2v_n − v_{n−1}; lagged at v_n it measured
///   first order (1.02, 1.01, 1.01), 1.3 % off at 20 steps.
#[test]
fn the_implicit_fall_converges_to_the_exact_speed_at_second_order() {
    let mu = 1.0;
    let g = 9.81;
    let vt = (2.0 * mu * g / (RHO * CN)).sqrt();
    let t_end = 0.4;
    let exact = vt * (g * t_end / vt).tanh();
    for scheme in [ImplicitScheme::BackwardEuler, ImplicitScheme::Bdf2] {
        let errors: Vec<Real> = [20u32, 40, 80, 160]
            .iter()
            .map(|&steps| {
                let dt = t_end / Real::from(steps);
                let mut sim = free_sheet(
                    mu,
                    0.0,
                    vec![gravity(), Load::Air(still_air())],
                    implicit(scheme),
                    dt,
                );
                for _ in 0..steps {
                    sim.step().unwrap();
                }
                (fall_speed(&sim).0 - exact).abs() / exact
            })
            .collect();
        let orders: Vec<Real> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        eprintln!("{scheme:?}: errors {errors:?}, orders {orders:.3?}");
        for o in &orders {
            assert!(
                (1.9..=2.1).contains(o),
                "{scheme:?}: orders {orders:?}, errors {errors:?}"
            );
        }
    }
}

/// A sheet at rest tilted by α = 0.4 rad in a horizontal wind of 10 m/s along y: the explicit
/// step's force per unit mass is the flat plate's normal force ½ρC_N U² sin α per area over μ,
/// along the normal (its components are the drag and the lift), plus the skin friction
/// ½ρC_f U² cos² α along the plate, at every vertex (read off the first step, whose drag acts on
/// the new velocity).
#[test]
fn a_tilted_sheet_in_a_wind_gets_the_flat_plates_drag_and_lift() {
    let (mu, alpha, speed) = (0.2, 0.4, 10.0);
    let air = Air {
        wind: WindField::uniform(Vec3::new(0.0, speed, 0.0)),
        ..still_air()
    };
    let probe = free_sheet(mu, alpha, vec![], Integrator::Explicit, 1e-6);
    let dt = 0.5 * probe.critical_dt().unwrap();
    let mut sim = free_sheet(mu, alpha, vec![Load::Air(air)], Integrator::Explicit, dt);
    sim.step().unwrap();
    // The sheet's normal (0, −sin α, cos α) up to sign; the wind makes the angle α with it.
    let n = Vec3::new(0.0, -alpha.sin(), alpha.cos());
    let q = 0.5 * RHO * speed * speed;
    let normal = q * CN * alpha.sin() / mu;
    let along = q * 0.01 * alpha.cos() * alpha.cos() / mu;
    let t = Vec3::new(0.0, alpha.cos(), alpha.sin());
    let expected = -n * normal + t * along;
    // The explicit step takes the drag implicitly: (m I + h D) v₁ = h f, D = ½ρA(C_N U nnᵀ +
    // C_f U cos α (I − nnᵀ)), so v₁/h + (D/m) v₁ is the force per unit mass.
    let nn = n * n.transpose();
    let d_over_m = (nn * (CN * speed) + (Matrix3::identity() - nn) * (0.01 * speed * alpha.cos()))
        * (0.5 * RHO / mu);
    for (i, v) in sim.state().velocities.iter().enumerate() {
        let a = v / dt + d_over_m * v;
        assert!(
            (a - expected).norm() <= 1e-9 * normal,
            "vertex {i}: {a} vs {expected}"
        );
    }
    // The wind hits the upper face (the plate rises along the wind): the sheet is pushed along
    // +y (drag) and down (negative lift).
    let v = sim.state().velocities[0];
    assert!(v.y > 0.0 && v.z < 0.0, "{v}");
}

/// A very light sheet (μ = 0.01 kg/m², nearly no stiffness) broadside to a 20 m/s wind,
/// stepped at 1/30 s: h D/m is 468 at the start, where a drag taken at the step's start would
/// reverse and grow the relative velocity e = w − v by a factor 467 per step. The implicit step
/// and the explicit one (whose drag is implicit like its damping) both give exactly
/// e_{n+1} = e_n / (1 + h ½ρC_N e_n/μ): the sheet's speed rises monotonically to the wind's.
#[test]
fn the_drag_cannot_overshoot_the_wind_in_either_integrator() {
    let (mu, w, h) = (0.01, 20.0, 1.0 / 30.0);
    let air = || Air {
        wind: WindField::uniform(Vec3::new(0.0, 0.0, w)),
        ..still_air()
    };
    for integrator in [
        implicit(ImplicitScheme::BackwardEuler),
        Integrator::Explicit,
    ] {
        // ζ = 1e-6 N/m: the explicit step's stable limit is far above h.
        let mut sim = free_sheet_of(
            (1e-6, 1e-12),
            mu,
            0.0,
            vec![Load::Air(air())],
            integrator,
            h,
        );
        let mut e = w;
        for step in 0..30 {
            sim.step().unwrap();
            e /= 1.0 + h * 0.5 * RHO * CN * e / mu;
            let (v, spread) = fall_speed(&sim);
            let v = -v;
            assert!(
                ((w - v) - e).abs() <= 1e-9 * w,
                "{integrator:?} step {step}: relative speed {} vs the recurrence's {e}",
                w - v
            );
            assert!(
                v <= w && spread <= 1e-9 * w,
                "step {step}: v = {v}, spread {spread}"
            );
        }
        assert!(e < 1e-2 * w, "the sheet reached the wind speed: e = {e}");
    }
}

/// An inadmissible air load is refused by `set_load` with a typed error naming the load and
/// why, and the loads stay as they were: a negative density, a NaN coefficient, a non-finite
/// wind mode.
#[test]
fn bad_air_parameters_are_refused_with_the_load_named() {
    let base = free_sheet(
        1.0,
        0.0,
        vec![gravity(), Load::Air(still_air())],
        Integrator::Explicit,
        1e-4,
    );
    let mut bad_mode =
        WindField::uniform(Vec3::new(5.0, 0.0, 0.0)).with_gust(Vec3::new(0.0, 1.0, 0.0), 1.0);
    bad_mode.modes[0].phase = Real::INFINITY;
    for air in [
        Air {
            density: -1.2,
            ..still_air()
        },
        Air {
            normal: Real::NAN,
            ..still_air()
        },
        Air::new(bad_mode),
    ] {
        let mut sim = base.clone();
        let e = sim.set_load(1, Load::Air(air.clone())).unwrap_err();
        let text = e.to_string();
        assert!(
            matches!(e, cosserat::SimError::InvalidParameter { .. })
                && text.contains("load 1")
                && text.contains("air: the wind field must be finite"),
            "{text}"
        );
        assert_eq!(sim.loads()[1], Load::Air(still_air()));
    }
}
