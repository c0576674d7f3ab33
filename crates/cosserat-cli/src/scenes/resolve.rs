//! [`SceneFile`] → [`Resolved`]: every value checked (errors name their key path), every
//! default filled in, and the library's simulation inputs built from it.

use std::path::Path;

use cosserat::forces::Membrane;
use cosserat::material::{presets, CosseratMaterial, FrameTensor, Orthotropy, Parameter, POISSON};
use cosserat::sim::{
    Air, ImplicitOptions, ImplicitScheme, Integrator, LinearSolver, Load, NewtonOptions, PinGroup,
    PinMotion, PinTarget, SimOptions, Simulation, StressStiffness, Subject, TimeStep, WindField,
    AIR_DENSITY, PLATE_NORMAL, SKIN_FRICTION,
};
use cosserat::{MaterialError, Mesh, Point3, SimError, Vec3};

pub use super::contact::ContactPlan;
use super::error::{finite, finite3, invalid, non_negative, positive, SceneError, SceneErrorKind};
use super::initial::{resolve_initial, resolve_ramp, resolve_target};
use super::probes::resolve_probes;
pub use super::probes::Probe;
use super::schema::{
    Field, FrameFormat, IntegratorKind, LinearKind, LoadSpec, MaterialSpec, MotionSpec, NewtonSpec,
    OutputSpec, PinSpec, SceneFile, SchemeKind, StressKind, TimeSpec, UntilRestSpec, View,
};
use super::select::{pin_vertices, region_vertices};
use super::sheet::{resolve_mesh, Sheet};

// ---------------------------------------------------------------------------------------------
// Resolution
// ---------------------------------------------------------------------------------------------

/// Command-line overrides applied while resolving.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    /// Run exactly this many steps (sets the duration to steps × dt).
    pub steps: Option<u64>,
    /// Simulated time (s).
    pub duration: Option<f64>,
    /// Time step (s).
    pub dt: Option<f64>,
}

/// What and how often a run writes, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputPlan {
    /// Write a frame every this many steps (and at the last step).
    pub every: u64,
    /// Mesh frame format.
    pub frames: FrameFormat,
    /// PNG frames.
    pub png: bool,
    /// Animated GIF.
    pub gif: bool,
    /// `animation.glb` (glTF 2.0).
    pub gltf: bool,
    /// Triangle edges over the PNG frames and the GIF.
    pub wireframe: bool,
    /// Colour field.
    pub field: Field,
    /// Fixed colour range.
    pub range: Option<[f64; 2]>,
    /// Image size (px).
    pub width: u32,
    /// Image size (px).
    pub height: u32,
    /// Camera direction.
    pub view: View,
    /// Explicit camera direction.
    pub view_dir: Option<[f64; 3]>,
    /// Refit the camera every frame.
    pub follow: bool,
    /// Steps between two checkpoints (0: none).
    pub checkpoint_interval: u64,
}

/// A load that the run sets anew before every step from the time t ([`Self::load_at`]): a
/// gusting wind or a gravity ramp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedLoad {
    /// Index of the load among the loads (the scene's and the simulation's).
    pub load: usize,
    /// How it varies.
    pub kind: TimedKind,
}

/// How a [`TimedLoad`] varies with time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimedKind {
    /// A gusting wind: velocity `base + amplitude sin(2π frequency t)`, drag `drag`.
    Gust {
        /// Mean wind velocity (m/s).
        base: Vec3,
        /// Amplitude (m/s).
        amplitude: Vec3,
        /// Frequency (Hz).
        frequency: f64,
        /// Drag coefficient (kg/(m² s)).
        drag: f64,
    },
    /// Gravity ramped up: `acceleration` × ρ(t/duration), ρ(τ) = 3τ² − 2τ³ for τ < 1 and 1
    /// after (zero rate at both ends).
    GravityRamp {
        /// The full acceleration (m/s²).
        acceleration: Vec3,
        /// The ramp's duration T (s, > 0).
        duration: f64,
    },
}

impl TimedLoad {
    /// Whether it is the gravity ramp (which a static solve leaves at the full gravity).
    #[must_use]
    pub fn is_gravity_ramp(&self) -> bool {
        matches!(self.kind, TimedKind::GravityRamp { .. })
    }

    /// The load at time `t` (s).
    #[must_use]
    pub fn load_at(&self, t: f64) -> Load {
        match self.kind {
            TimedKind::Gust {
                base,
                amplitude,
                frequency,
                drag,
            } => Load::Wind {
                velocity: base + amplitude * (std::f64::consts::TAU * frequency * t).sin(),
                drag,
            },
            TimedKind::GravityRamp {
                acceleration,
                duration,
            } => {
                let tau = (t / duration).clamp(0.0, 1.0);
                Load::Gravity {
                    acceleration: acceleration * (tau * tau * (3.0 - 2.0 * tau)),
                }
            }
        }
    }
}

/// The rest test of `time.until_rest`, resolved ([`UntilRestSpec`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UntilRest {
    /// Relative force residual threshold, > 0.
    pub residual: f64,
    /// Free-vertex speed threshold (m/s), > 0.
    pub speed: f64,
}

/// A scene ready to run.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The scene with every default filled in (written as `scene.toml`).
    pub scene: SceneFile,
    /// Scene name.
    pub name: String,
    /// The simulation at t = 0.
    pub sim: Simulation,
    /// Triangles, for the writers and the renderer.
    pub faces: Vec<[u32; 3]>,
    /// Steps to run.
    pub steps: u64,
    /// Outputs.
    pub output: OutputPlan,
    /// The loads set anew before every step: gusting winds and the gravity ramp.
    pub timed: Vec<TimedLoad>,
    /// Probe points, in scene order.
    pub probes: Vec<Probe>,
    /// Stop early at rest (`time.until_rest`), if set.
    pub until_rest: Option<UntilRest>,
    /// Colliders, self-contact and the drape measures, if the scene has any (the run audits
    /// contact after every step).
    pub contact: Option<ContactPlan>,
}

impl SceneFile {
    /// Checks every value, fills in every default, builds the mesh, pins, loads and the
    /// [`Simulation`] (which estimates the critical dt), and plans the outputs.
    ///
    /// `base_dir` is the folder that a relative `mesh.file` is read from; `default_name` names
    /// the scene when `name` is not given.
    ///
    /// # Errors
    /// The first problem found, as a [`SceneError`] with its key path.
    pub fn resolve(
        &self,
        base_dir: &Path,
        default_name: &str,
        overrides: &Overrides,
    ) -> Result<Resolved, SceneError> {
        let mut out = self.clone();
        let name = scene_name(self.name.as_deref().unwrap_or(default_name))?;
        out.name = Some(name.clone());
        let sheet = resolve_mesh(&mut out.mesh, base_dir)?;
        let material = resolve_material(&mut out.material)?;
        let pins = resolve_pins(&mut out.pins, &sheet, base_dir)?;
        let (loads, timed) = resolve_loads(&mut out.loads, &sheet)?;
        let probes = resolve_probes(&out.probes, &sheet)?;
        let initial = out
            .initial
            .as_mut()
            .map(|init| resolve_initial(init, &sheet, base_dir))
            .transpose()?;
        let contact =
            super::contact::resolve_contact(&mut out.colliders, out.contact.as_mut(), base_dir)?;
        let Sheet {
            mesh, faces, chart, ..
        } = sheet;
        let membrane = resolve_membrane(&out.material)?;
        let t = &mut out.time;
        let integrator = resolve_integrator(t)?;
        let explicit = integrator == Integrator::Explicit;
        let stability_check = !explicit || *t.stability_check.get_or_insert(true);
        let substep = explicit && *t.substep.get_or_insert(false);
        let until_rest = t.until_rest.as_mut().map(resolve_until_rest).transpose()?;
        let dt = match given_dt(t, overrides, stability_check)? {
            // The implicit and static integrators have no stable estimate to derive dt from.
            None if !explicit => Some(DEFAULT_IMPLICIT_DT),
            dt => dt,
        };
        // Without a dt, the library picks half the stable estimate, rounded down.
        let options = SimOptions {
            chart,
            dt: dt.map_or(TimeStep::Stable { fraction: 0.5 }, TimeStep::Fixed),
            substep,
            skip_stability_check: !stability_check,
            integrator,
            contact: contact.clone(),
            ..SimOptions::default()
        };
        // A copy for the error message of a rest state that cannot be built (which names the
        // vertex's neighbours).
        let kept = mesh.clone();
        // Contact trouble at the start is named by the scene's own check (the intersecting
        // triangle pair, the vertex inside a collider) before the library refuses it.
        if !contact.is_empty() {
            let start = initial.as_ref().map_or(&mesh.positions, |(p, _)| p);
            super::contact::check_start(start, &faces, &contact, 0.0)?;
        }
        let mut sim = Simulation::try_new(mesh, material, pins, loads, &options)
            .map_err(|e| setup_error(&e, &self.material, Some(&kept)))?;
        drop(kept);
        if out.material.fold_barrier == Some(false) {
            sim.set_fold_barrier(None)
                .map_err(|e| setup_error(&e, &self.material, None))?;
        }
        if let Some(membrane) = membrane {
            sim.set_membrane(membrane)
                .map_err(|e| setup_error(&e, &self.material, None))?;
        }
        if let Some((positions, velocities)) = initial {
            // The stable step (and a default dt) is re-estimated at the initial state.
            sim.set_initial_state(positions, velocities)
                .map_err(|e| setup_error(&e, &self.material, None))?;
        }
        let contact =
            resolve_contact_plan(contact, out.drape.as_mut(), &self.material, &sim, &faces)?;
        let dt = sim.dt();
        t.dt = Some(dt);
        let (steps, duration) = run_length(t, overrides, dt)?;
        let output = resolve_output(&mut out.output, dt, duration)?;
        Ok(Resolved {
            scene: out,
            name,
            sim,
            faces,
            steps,
            output,
            timed,
            probes,
            until_rest,
            contact,
        })
    }
}

/// The [`ContactPlan`] of a scene with colliders, self-contact or `[drape]` (`None` without
/// any); refuses a start in contact trouble ([`super::contact::check_start`]) at the initial
/// state.
fn resolve_contact_plan(
    options: cosserat::contact::ContactOptions,
    drape: Option<&mut super::schema::DrapeSpec>,
    material: &MaterialSpec,
    sim: &Simulation,
    faces: &[[u32; 3]],
) -> Result<Option<ContactPlan>, SceneError> {
    if !options.is_empty() {
        let s = sim.state();
        super::contact::check_start(&s.positions, faces, &options, s.time)?;
    }
    let drape = match drape {
        Some(d) => {
            let rest = &sim.reference().rest_positions;
            let area: f64 = faces
                .iter()
                .map(|f| {
                    let [a, b, c] = f.map(|v| rest[v as usize]);
                    (b - a).cross(&(c - a)).norm() / 2.0
                })
                .sum();
            Some(super::contact::resolve_drape(d, area)?)
        }
        None => None,
    };
    let measured = drape
        .as_ref()
        .and_then(|d| super::contact::MeasuredComparison::of(material, d));
    Ok(
        (!options.is_empty() || drape.is_some()).then_some(ContactPlan {
            options,
            drape,
            measured,
        }),
    )
}

/// The default dt of the implicit and static integrators (s): 1/60, one step per frame of a
/// 60 Hz animation.
pub const DEFAULT_IMPLICIT_DT: f64 = 1.0 / 60.0;

/// Checks `time.integrator` and the keys that belong to one integrator only (`substep`,
/// `stability_check`: explicit; `scheme`, `adaptive`: implicit; `[time.newton]`: implicit and
/// static), fills in the defaults of the chosen one and builds its [`Integrator`].
fn resolve_integrator(t: &mut TimeSpec) -> Result<Integrator, SceneError> {
    let kind = *t.integrator.get_or_insert(IntegratorKind::Explicit);
    let name = kind.name();
    let not_for = |key: &str, only: &str, fix: &str| {
        invalid(
            format!("time.{key}"),
            format!("applies only to {only}, not to integrator = \"{name}\"; {fix}"),
        )
    };
    if kind != IntegratorKind::Explicit {
        let fix = "remove it (the implicit and static integrators have no stability limit: any dt is accepted)";
        if t.substep.is_some() {
            return Err(not_for("substep", "integrator = \"explicit\"", fix));
        }
        if t.stability_check.is_some() {
            return Err(not_for("stability_check", "integrator = \"explicit\"", fix));
        }
    }
    if kind != IntegratorKind::Implicit {
        let fix = "remove it, or set integrator = \"implicit\"";
        if t.scheme.is_some() {
            return Err(not_for("scheme", "integrator = \"implicit\"", fix));
        }
        if t.adaptive.is_some() {
            return Err(not_for("adaptive", "integrator = \"implicit\"", fix));
        }
    }
    if kind == IntegratorKind::Explicit && t.newton.is_some() {
        return Err(not_for(
            "newton",
            "integrator = \"implicit\" or \"static\"",
            "remove it, or set integrator = \"implicit\" or \"static\"",
        ));
    }
    Ok(match kind {
        IntegratorKind::Explicit => Integrator::Explicit,
        IntegratorKind::Implicit => {
            let scheme = match *t.scheme.get_or_insert(SchemeKind::BackwardEuler) {
                SchemeKind::BackwardEuler => ImplicitScheme::BackwardEuler,
                SchemeKind::Bdf2 => ImplicitScheme::Bdf2,
            };
            let adaptive = *t.adaptive.get_or_insert(false);
            let newton = resolve_newton(
                t.newton.get_or_insert_with(NewtonSpec::default),
                NewtonOptions::implicit(),
            )?;
            Integrator::Implicit(ImplicitOptions {
                scheme,
                newton,
                adaptive,
            })
        }
        IntegratorKind::Static => Integrator::Static(resolve_newton(
            t.newton.get_or_insert_with(NewtonSpec::default),
            NewtonOptions::default(),
        )?),
    })
}

/// Checks `[time.newton]` and fills in the defaults `d` ([`NewtonOptions::implicit`] for the
/// implicit integrator, [`NewtonOptions::default`] for the static one).
pub fn resolve_newton(n: &mut NewtonSpec, d: NewtonOptions) -> Result<NewtonOptions, SceneError> {
    let tolerance = positive(
        "time.newton.tolerance",
        *n.tolerance.get_or_insert(d.tolerance),
    )?;
    let step_tolerance = non_negative(
        "time.newton.step_tolerance",
        *n.step_tolerance.get_or_insert(d.step_tolerance),
    )?;
    let max_iterations = *n.max_iterations.get_or_insert(d.max_iterations);
    let max_linear_iterations = *n
        .max_linear_iterations
        .get_or_insert(d.max_linear_iterations);
    for (key, v) in [
        ("max_iterations", max_iterations),
        ("max_linear_iterations", max_linear_iterations),
    ] {
        if v == 0 {
            return Err(invalid(format!("time.newton.{key}"), "must be ≥ 1"));
        }
    }
    let linear_tolerance = *n.linear_tolerance.get_or_insert(d.linear_tolerance);
    if !(linear_tolerance > 0.0 && linear_tolerance < 1.0) {
        return Err(invalid(
            "time.newton.linear_tolerance",
            format!("must be in (0, 1) (got {linear_tolerance}); the default is 0.01"),
        ));
    }
    // The exact stress model needs the direct solver: it is the default under `stress = "full"`.
    let default_linear = match d.linear {
        _ if n.stress == Some(StressKind::Full) => LinearKind::Direct,
        LinearSolver::Direct => LinearKind::Direct,
        LinearSolver::LaggedDirect => LinearKind::LaggedDirect,
        LinearSolver::MembraneCholesky => LinearKind::MembraneCholesky,
        LinearSolver::BlockJacobi => LinearKind::BlockJacobi,
    };
    let linear = match *n.linear.get_or_insert(default_linear) {
        LinearKind::Direct => LinearSolver::Direct,
        LinearKind::LaggedDirect => LinearSolver::LaggedDirect,
        LinearKind::MembraneCholesky => LinearSolver::MembraneCholesky,
        LinearKind::BlockJacobi => LinearSolver::BlockJacobi,
    };
    let default_stress = match d.stress {
        StressStiffness::PositivePart => StressKind::PositivePart,
        StressStiffness::Full => StressKind::Full,
    };
    let stress = match *n.stress.get_or_insert(default_stress) {
        StressKind::PositivePart => StressStiffness::PositivePart,
        StressKind::Full if linear != LinearSolver::Direct => {
            return Err(invalid(
                "time.newton.stress",
                "`full` (an indefinite model) needs `linear = \"direct\"`: conjugate gradients need a positive definite model; set time.newton.linear = \"direct\" or use stress = \"positive-part\"",
            ))
        }
        StressKind::Full => StressStiffness::Full,
    };
    Ok(NewtonOptions {
        tolerance,
        step_tolerance,
        max_iterations,
        linear,
        max_linear_iterations,
        linear_tolerance,
        stress,
    })
}

/// Checks `time.until_rest` and fills in its defaults (residual 1e-6, speed 1e-8 m/s).
fn resolve_until_rest(u: &mut UntilRestSpec) -> Result<UntilRest, SceneError> {
    let residual = positive("time.until_rest.residual", *u.residual.get_or_insert(1e-6))?;
    let speed = positive("time.until_rest.speed", *u.speed.get_or_insert(1e-8))?;
    Ok(UntilRest { residual, speed })
}

/// `name`, if it can name a run folder.
fn scene_name(name: &str) -> Result<String, SceneError> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
        || name.starts_with('.')
    {
        return Err(invalid(
            "name",
            format!("`{name}` must be non-empty and use only letters, digits, `-`, `_`, `.` (it names the run folder)"),
        ));
    }
    Ok(name.to_string())
}

/// The time step dt (s) given by `--dt` or `time.dt`, if any: > 0, and required when the
/// stability check is off (there is no estimate then).
fn given_dt(
    t: &TimeSpec,
    overrides: &Overrides,
    stability_check: bool,
) -> Result<Option<f64>, SceneError> {
    match overrides.dt.or(t.dt) {
        Some(dt) => Ok(Some(positive("time.dt", dt)?)),
        None if !stability_check => Err(invalid(
            "time.dt",
            "required when time.stability_check = false (there is no estimate to derive it from)",
        )),
        None => Ok(None),
    }
}

/// (steps, duration (s)): `--steps`, else ⌈duration / dt⌉ steps of the `--duration` or
/// `time.duration` (default 2 s); the duration written back is steps × dt under `--steps`.
fn run_length(t: &mut TimeSpec, overrides: &Overrides, dt: f64) -> Result<(u64, f64), SceneError> {
    let steps = if let Some(s) = overrides.steps {
        if s == 0 {
            return Err(invalid("--steps", "must be ≥ 1"));
        }
        s
    } else {
        let d = match overrides.duration {
            Some(d) => positive("--duration", d)?,
            None => positive("time.duration", t.duration.unwrap_or(2.0))?,
        };
        ((d / dt - 1e-9).ceil() as u64).max(1)
    };
    if steps > 100_000_000 {
        return Err(invalid(
            "time.duration",
            format!("{steps} steps is too many (at most 10^8); raise dt or shorten the run"),
        ));
    }
    let duration = match (overrides.steps, overrides.duration) {
        (Some(s), _) => s as f64 * dt,
        (None, Some(d)) => d,
        (None, None) => t.duration.unwrap_or(2.0),
    };
    t.duration = Some(duration);
    Ok((steps, duration))
}

/// The scene key of a material constant the library refused; `given` is the `[material]` as
/// written. An indefinite coupling is blamed on the key the user wrote (coupling, else bend,
/// else stretch): a preset alone is always definite.
fn material_key(e: &MaterialError, given: &MaterialSpec) -> &'static str {
    match e {
        MaterialError::NonFinite { parameter, .. }
        | MaterialError::NotPositive { parameter, .. }
        | MaterialError::Negative { parameter, .. }
        | MaterialError::OutOfRange { parameter, .. }
        | MaterialError::NotPositiveDefinite { parameter, .. } => match parameter {
            Parameter::Stretch => "material.stretch",
            Parameter::Bend => "material.bend",
            Parameter::Coupling | Parameter::CouplingTensor => "material.coupling",
            Parameter::Density => "material.density",
            Parameter::Damping => "material.damping",
            Parameter::Poisson | Parameter::PoissonWarp => "material.poisson",
            Parameter::Warp => "material.warp",
            Parameter::TensileWarp => "material.tensile_warp",
            Parameter::TensileWeft => "material.tensile_weft",
            Parameter::ShearStiffness => "material.shear",
            Parameter::BendingWarp => "material.bend_warp",
            Parameter::BendingWeft => "material.bend_weft",
            Parameter::BendingCross | Parameter::BendingTwist => "material.bend_poisson",
            _ => "material",
        },
        MaterialError::IndefiniteCoupling { .. } => {
            if given.coupling.is_none() && given.bend.is_some() {
                "material.bend"
            } else if given.coupling.is_none() && given.stretch.is_some() {
                "material.stretch"
            } else {
                "material.coupling"
            }
        }
        MaterialError::DegenerateWarp { .. } => "material.warp",
    }
}

/// The names `material.preset` accepts: the paper's two sets, then the fabrics.
pub fn preset_names() -> Vec<&'static str> {
    let mut names = vec!["paper-a", "paper-b"];
    names.extend(presets::FABRICS.iter().map(|p| p.name));
    names
}

/// Checks `[material]` and fills in its defaults: preset `paper-a`, density 1 (a fabric: its
/// own), damping 0, ν = 1/3; an orthotropic material (a fabric preset or any orthotropic key)
/// gets every orthotropic key filled in and no `stretch`/`bend`.
fn resolve_material(m: &mut MaterialSpec) -> Result<CosseratMaterial, SceneError> {
    let given = m.clone();
    let name = m.preset.clone().unwrap_or_else(|| "paper-a".to_string());
    let fabric = match name.as_str() {
        "paper-a" | "paper-b" => None,
        other => Some(presets::find(other).ok_or_else(|| {
            invalid(
                "material.preset",
                format!(
                    "unknown preset `{other}`; the presets are {} (`cosserat materials` lists them)",
                    preset_names().join(", ")
                ),
            )
        })?),
    };
    let orthotropic = fabric.is_some()
        || m.warp.is_some()
        || m.tensile_warp.is_some()
        || m.tensile_weft.is_some()
        || m.shear.is_some()
        || m.bend_warp.is_some()
        || m.bend_weft.is_some()
        || m.bend_poisson.is_some();
    let density = positive(
        "material.density",
        m.density.unwrap_or(fabric.map_or(1.0, |p| p.density)),
    )?;
    let damping = non_negative("material.damping", m.damping.unwrap_or(0.0))?;
    let lib = |e: MaterialError| invalid(material_key(&e, &given), e.to_string());
    if !orthotropic {
        let base = if name == "paper-b" {
            CosseratMaterial::paper_set_b()
        } else {
            CosseratMaterial::paper_set_a()
        };
        let stretch = positive("material.stretch", m.stretch.unwrap_or(base.stretch))?;
        let bend = non_negative("material.bend", m.bend.unwrap_or(base.bend))?;
        let coupling = finite("material.coupling", m.coupling.unwrap_or(base.coupling))?;
        let poisson = finite("material.poisson", m.poisson.unwrap_or(POISSON))?;
        let mat = CosseratMaterial::try_new(stretch, bend, coupling)
            .and_then(|x| x.with_poisson(poisson))
            .and_then(|x| x.with_density(density))
            .and_then(|x| x.with_damping(damping))
            .map_err(lib)?;
        *m = MaterialSpec {
            preset: Some(name),
            stretch: Some(stretch),
            bend: Some(bend),
            coupling: Some(coupling),
            poisson: Some(poisson),
            density: Some(density),
            damping: Some(damping),
            fold_barrier: Some(given.fold_barrier.unwrap_or(true)),
            membrane: given.membrane.clone(),
            membrane_faces: given.membrane_faces,
            ..MaterialSpec::default()
        };
        return Ok(mat);
    }
    for (key, v) in [("material.stretch", m.stretch), ("material.bend", m.bend)] {
        if v.is_some() {
            return Err(invalid(
                key,
                "does not apply to an orthotropic material (a fabric preset or orthotropic keys): give tensile_warp, tensile_weft, shear, bend_warp, bend_weft",
            ));
        }
    }
    let pick = |key: &str, v: Option<f64>, preset: Option<f64>| -> Result<f64, SceneError> {
        match v.or(preset) {
            Some(x) => finite(key, x),
            None => Err(invalid(
                key,
                "required for an orthotropic material without a fabric preset",
            )),
        }
    };
    let tensile_warp = pick(
        "material.tensile_warp",
        m.tensile_warp,
        fabric.map(|p| p.tensile_warp),
    )?;
    let tensile_weft = pick(
        "material.tensile_weft",
        m.tensile_weft,
        fabric.map(|p| p.tensile_weft),
    )?;
    let shear = pick("material.shear", m.shear, fabric.map(|p| p.shear))?;
    let bend_warp = pick(
        "material.bend_warp",
        m.bend_warp,
        fabric.map(|p| p.bending_warp),
    )?;
    let bend_weft = pick(
        "material.bend_weft",
        m.bend_weft,
        fabric.map(|p| p.bending_weft),
    )?;
    let poisson = finite(
        "material.poisson",
        m.poisson.unwrap_or(fabric.map_or(POISSON, |p| p.poisson)),
    )?;
    let bend_poisson = finite(
        "material.bend_poisson",
        m.bend_poisson
            .unwrap_or(fabric.map_or(poisson, |p| p.bending_poisson)),
    )?;
    let coupling = finite("material.coupling", m.coupling.unwrap_or(0.0))?;
    let warp = finite3("material.warp", m.warp.unwrap_or([1.0, 0.0, 0.0]))?;
    for (key, v) in [
        ("material.tensile_warp", tensile_warp),
        ("material.tensile_weft", tensile_weft),
        ("material.shear", shear),
        ("material.bend_warp", bend_warp),
        ("material.bend_weft", bend_weft),
    ] {
        positive(key, v)?;
    }
    for (key, v) in [
        ("material.poisson", poisson),
        ("material.bend_poisson", bend_poisson),
    ] {
        if !(v > -1.0 && v < 1.0) {
            return Err(invalid(key, format!("must be in (-1, 1), got {v}")));
        }
    }
    if poisson * poisson * tensile_weft / tensile_warp >= 1.0 {
        return Err(invalid(
            "material.poisson",
            format!(
                "warp Poisson ratio {poisson} too large for the stiffnesses: need ν² tensile_weft / tensile_warp < 1 (the stretching tensor is not positive definite), got {}",
                poisson * poisson * tensile_weft / tensile_warp
            ),
        ));
    }
    let mat = CosseratMaterial::orthotropic(Orthotropy {
        warp,
        stretch: FrameTensor::from_tensile(tensile_warp, tensile_weft, poisson, shear),
        bend: FrameTensor::from_bending(bend_warp, bend_weft, bend_poisson),
        coupling: FrameTensor::isotropic(coupling, POISSON),
    })
    .and_then(|x| x.with_density(density))
    .and_then(|x| x.with_damping(damping))
    .map_err(lib)?;
    *m = MaterialSpec {
        preset: given.preset.clone(),
        stretch: None,
        bend: None,
        coupling: Some(coupling),
        poisson: Some(poisson),
        warp: Some([warp.x, warp.y, warp.z]),
        tensile_warp: Some(tensile_warp),
        tensile_weft: Some(tensile_weft),
        shear: Some(shear),
        bend_warp: Some(bend_warp),
        bend_weft: Some(bend_weft),
        bend_poisson: Some(bend_poisson),
        density: Some(density),
        damping: Some(damping),
        fold_barrier: Some(given.fold_barrier.unwrap_or(true)),
        membrane: given.membrane.clone(),
        membrane_faces: given.membrane_faces,
    };
    Ok(mat)
}

/// `material.membrane` and `material.membrane_faces` as the library's rule (`None`: the
/// default, the P1 faces).
fn resolve_membrane(m: &MaterialSpec) -> Result<Option<Membrane>, SceneError> {
    let faces = m
        .membrane_faces
        .map(|b| finite("material.membrane_faces", b))
        .transpose()?;
    match m.membrane.as_deref() {
        None | Some("faces") => match faces {
            Some(_) => Err(invalid(
                "material.membrane_faces",
                "applies only with membrane = \"jet\" (the faces carry all the stretching otherwise)",
            )),
            None => Ok(None),
        },
        Some("jet") => {
            let beta = faces.unwrap_or(0.0);
            if !(0.0..1.0).contains(&beta) {
                return Err(invalid(
                    "material.membrane_faces",
                    format!("{beta} is outside [0, 1): give the faces' share of the stretching stiffness, e.g. 0"),
                ));
            }
            Ok(Some(Membrane::Jet { faces: beta }))
        }
        Some(other) => Err(invalid(
            "material.membrane",
            format!("unknown membrane \"{other}\": give \"faces\" (P1 faces, the default) or \"jet\" (the vertex strains)"),
        )),
    }
}

/// Checks `[[pins]]`, names every group and builds the [`PinGroup`]s; a vertex may be in one
/// group only.
fn resolve_pins(
    pins: &mut [PinSpec],
    sheet: &Sheet,
    base_dir: &Path,
) -> Result<Vec<PinGroup>, SceneError> {
    let mut owner: Vec<Option<usize>> = vec![None; sheet.coords.len()];
    let mut groups = Vec::with_capacity(pins.len());
    for (k, pin) in pins.iter_mut().enumerate() {
        let p = format!("pins[{k}]");
        let (vertices, label) = pin_vertices(&p, &pin.select, sheet)?;
        if vertices.is_empty() {
            return Err(invalid(
                format!("{p}.select"),
                format!("`{label}` selects no vertex of the mesh"),
            ));
        }
        for v in &vertices {
            if let Some(first) = owner[v.idx()] {
                return Err(invalid(
                    &p,
                    format!("{v} (selected by `{label}`) is already pinned by pins[{first}]; put every vertex in one pin group"),
                ));
            }
            owner[v.idx()] = Some(k);
        }
        let motion = *pin.motion.get_or_insert(MotionSpec::Fixed);
        let motion = resolve_motion(&format!("{p}.motion"), motion)?;
        let name = pin.name.get_or_insert_with(|| format!("{p} ({label})"));
        let clamp = *pin.clamp.get_or_insert(false);
        if clamp && matches!(motion, PinMotion::Rotation { .. }) {
            return Err(invalid(
                format!("{p}.clamp"),
                "a clamped group holds its rest slope and cannot rotate; set `clamp = false` or use a fixed, linear or sinusoidal motion".to_string(),
            ));
        }
        let target = match pin.target.as_mut() {
            None => PinTarget::Rest,
            Some(t) => resolve_target(&format!("{p}.target"), t, &vertices, sheet, base_dir)?,
        };
        let ramp = pin
            .ramp
            .as_mut()
            .map(|r| resolve_ramp(&format!("{p}.ramp"), r))
            .transpose()?;
        groups.push(PinGroup {
            name: name.clone(),
            vertices,
            motion,
            clamp,
            target,
            ramp,
        });
    }
    if !owner.is_empty() && owner.iter().all(Option::is_some) {
        // Nothing would move (and there is no stiffness left to take a stable step from).
        let k = owner.last().copied().flatten().unwrap_or(0);
        return Err(invalid(
            format!("pins[{k}].select"),
            format!(
                "the pins hold all {} vertices, so nothing is left to move; select fewer vertices (e.g. `select = \"edge\"` or a predicate)",
                owner.len()
            ),
        ));
    }
    Ok(groups)
}

/// The [`PinMotion`] of `pins[k].motion` (key path `mp`), checked.
fn resolve_motion(mp: &str, motion: MotionSpec) -> Result<PinMotion, SceneError> {
    Ok(match motion {
        MotionSpec::Fixed => PinMotion::Fixed,
        MotionSpec::Linear { velocity } => PinMotion::Linear {
            velocity: finite3(&format!("{mp}.velocity"), velocity)?,
        },
        MotionSpec::Sinusoidal {
            amplitude,
            frequency,
        } => PinMotion::Sinusoidal {
            amplitude: finite3(&format!("{mp}.amplitude"), amplitude)?,
            frequency: non_negative(&format!("{mp}.frequency"), frequency)?,
        },
        MotionSpec::Rotation {
            center,
            axis,
            angular_velocity,
        } => {
            let axis3 = finite3(&format!("{mp}.axis"), axis)?;
            if axis3.norm() <= 0.0 {
                return Err(invalid(format!("{mp}.axis"), "must be non-zero"));
            }
            PinMotion::Rotation {
                center: Point3::from(finite3(&format!("{mp}.center"), center)?),
                axis: axis3,
                angular_velocity: finite(&format!("{mp}.angular_velocity"), angular_velocity)?,
            }
        }
    })
}

/// Checks `[[loads]]`, fills in their defaults and builds the [`Load`]s and the
/// [`TimedLoad`]s of the gusting winds and the gravity ramp; gravity may be given once.
fn resolve_loads(
    loads: &mut [LoadSpec],
    sheet: &Sheet,
) -> Result<(Vec<Load>, Vec<TimedLoad>), SceneError> {
    let mut out = Vec::with_capacity(loads.len());
    let mut timed = Vec::new();
    let mut gravity_seen = false;
    for (k, load) in loads.iter_mut().enumerate() {
        let p = format!("loads[{k}]");
        match load {
            LoadSpec::Gravity { g, ramp } => {
                if gravity_seen {
                    return Err(invalid(&p, "gravity is given twice; keep one gravity load"));
                }
                gravity_seen = true;
                let acc = finite3(&format!("{p}.g"), *g.get_or_insert([0.0, 0.0, -9.81]))?;
                if let Some(duration) = ramp {
                    timed.push(TimedLoad {
                        load: out.len(),
                        kind: TimedKind::GravityRamp {
                            acceleration: acc,
                            duration: positive(&format!("{p}.ramp"), *duration)?,
                        },
                    });
                }
                out.push(Load::Gravity { acceleration: acc });
            }
            LoadSpec::Region {
                name,
                center,
                radius,
                indices,
                expr,
                force,
                start,
                end,
            } => {
                let vertices = region_vertices(
                    &p,
                    (*center, *radius),
                    indices.as_deref(),
                    expr.as_deref(),
                    sheet,
                )?;
                if vertices.is_empty() {
                    return Err(invalid(&p, "the region selects no vertex of the mesh (widen the radius or check the centre against the mesh's (u, v) extent)"));
                }
                let force = finite3(&format!("{p}.force"), *force)?;
                let (start, end) = time_window(&p, start, *end)?;
                out.push(Load::Region {
                    name: name.get_or_insert_with(|| p.clone()).clone(),
                    vertices,
                    force,
                    start,
                    end,
                });
            }
            LoadSpec::Wind {
                velocity,
                drag,
                gust,
                gust_frequency,
            } => {
                let velocity = finite3(&format!("{p}.velocity"), *velocity)?;
                let drag = non_negative(&format!("{p}.drag"), *drag)?;
                let amplitude = finite3(&format!("{p}.gust"), *gust.get_or_insert([0.0; 3]))?;
                let frequency = non_negative(
                    &format!("{p}.gust_frequency"),
                    gust_frequency.unwrap_or(0.5),
                )?;
                *gust_frequency = Some(frequency);
                if amplitude.norm() > 0.0 {
                    timed.push(TimedLoad {
                        load: out.len(),
                        kind: TimedKind::Gust {
                            base: velocity,
                            amplitude,
                            frequency,
                            drag,
                        },
                    });
                }
                out.push(Load::Wind { velocity, drag });
            }
            LoadSpec::Air {
                velocity,
                gust,
                gust_frequency,
                turbulence,
                turbulence_scale,
                turbulence_modes,
                seed,
                density,
                normal,
                friction,
            } => {
                let key = |k: &str| format!("{p}.{k}");
                let mean = finite3(&key("velocity"), *velocity.get_or_insert([0.0; 3]))?;
                let amplitude = finite3(&key("gust"), *gust.get_or_insert([0.0; 3]))?;
                let frequency =
                    non_negative(&key("gust_frequency"), *gust_frequency.get_or_insert(0.5))?;
                let intensity = non_negative(&key("turbulence"), *turbulence.get_or_insert(0.0))?;
                let scale = positive(
                    &key("turbulence_scale"),
                    *turbulence_scale.get_or_insert(0.5),
                )?;
                let modes = *turbulence_modes.get_or_insert(24);
                if !(1..=256).contains(&modes) {
                    return Err(invalid(
                        key("turbulence_modes"),
                        format!("{modes} modes: give 1 to 256 (24 is the default)"),
                    ));
                }
                if intensity > 0.0 && mean.norm() == 0.0 {
                    return Err(invalid(
                        key("turbulence"),
                        "turbulence is carried by the mean wind, and `velocity` is zero: give a mean wind or set turbulence = 0",
                    ));
                }
                let mut wind = WindField::uniform(mean);
                if amplitude.norm() > 0.0 {
                    wind = wind.with_gust(amplitude, frequency);
                }
                let wind =
                    wind.with_turbulence(intensity, scale, modes as usize, *seed.get_or_insert(1));
                out.push(Load::Air(Air {
                    wind,
                    density: non_negative(&key("density"), *density.get_or_insert(AIR_DENSITY))?,
                    normal: non_negative(&key("normal"), *normal.get_or_insert(PLATE_NORMAL))?,
                    friction: non_negative(
                        &key("friction"),
                        *friction.get_or_insert(SKIN_FRICTION),
                    )?,
                }));
            }
        }
    }
    Ok((out, timed))
}

/// (start, end) (s) of a region load at key path `p`: start ≥ 0 (default 0, written back),
/// end > start (default: never ends, ∞).
fn time_window(
    p: &str,
    start: &mut Option<f64>,
    end: Option<f64>,
) -> Result<(f64, f64), SceneError> {
    let s = non_negative(&format!("{p}.start"), start.unwrap_or(0.0))?;
    *start = Some(s);
    let Some(e) = end else {
        return Ok((s, f64::INFINITY));
    };
    let e = finite(&format!("{p}.end"), e)?;
    if e <= s {
        return Err(invalid(
            format!("{p}.end"),
            format!("must be after start = {s}, got {e}"),
        ));
    }
    Ok((s, e))
}

/// Checks `[output]` and fills in its defaults: a frame every `every` steps, or every
/// `interval` s rounded to whole steps of `dt` (s), default 60 frames over `duration` (s).
fn resolve_output(o: &mut OutputSpec, dt: f64, duration: f64) -> Result<OutputPlan, SceneError> {
    let every = match (o.every, o.interval) {
        (Some(_), Some(_)) => {
            return Err(invalid(
                "output",
                "give `interval` (seconds) or `every` (steps), not both",
            ))
        }
        (Some(e), None) => {
            if e == 0 {
                return Err(invalid("output.every", "must be ≥ 1"));
            }
            e
        }
        (None, Some(i)) => ((positive("output.interval", i)? / dt).round() as u64).max(1),
        (None, None) => ((duration / 60.0 / dt).round() as u64).max(1),
    };
    o.every = Some(every);
    o.interval = None;
    let width = *o.width.get_or_insert(480);
    let height = *o.height.get_or_insert(360);
    for (key, v) in [("width", width), ("height", height)] {
        if !(16..=4096).contains(&v) {
            return Err(invalid(
                format!("output.{key}"),
                format!("must be in 16..=4096 pixels, got {v}"),
            ));
        }
    }
    if let Some(r) = o.range {
        finite("output.range[0]", r[0])?;
        finite("output.range[1]", r[1])?;
        if r[0] >= r[1] {
            return Err(invalid(
                "output.range",
                format!("low must be below high, got [{}, {}]", r[0], r[1]),
            ));
        }
    }
    if let Some(d) = o.view_dir {
        if finite3("output.view_dir", d)?.norm() <= 0.0 {
            return Err(invalid("output.view_dir", "must be non-zero"));
        }
    }
    let checkpoint_interval = *o.checkpoint_interval.get_or_insert(every);
    Ok(OutputPlan {
        checkpoint_interval,
        every,
        frames: *o.frames.get_or_insert(FrameFormat::Ply),
        png: *o.png.get_or_insert(true),
        gif: *o.gif.get_or_insert(true),
        gltf: *o.gltf.get_or_insert(true),
        wireframe: *o.wireframe.get_or_insert(false),
        field: *o.field.get_or_insert(Field::Energy),
        range: o.range,
        width,
        height,
        view: *o.view.get_or_insert(View::Iso),
        view_dir: o.view_dir,
        follow: *o.follow.get_or_insert(false),
    })
}

/// Maps a setup refusal of the library to the scene key it comes from; `material` is the
/// `[material]` as written.
fn setup_error(e: &SimError, material: &MaterialSpec, mesh: Option<&Mesh>) -> SceneError {
    let path = match e {
        SimError::Mesh(_) | SimError::Reference(_) | SimError::ForceSetup(_) => "mesh".into(),
        SimError::Material(m) => material_key(m, material).into(),
        SimError::InvalidTimeStep { .. }
        | SimError::TimeStepTooLarge { .. }
        | SimError::NoStableEstimate { .. } => "time.dt".into(),
        SimError::DoublyPinned { .. } => "pins".into(),
        SimError::ImplicitNeedsVariational { .. } => "time.integrator".into(),
        SimError::ClampDeforms { subject } | SimError::ClampRotates { subject } => match subject {
            Subject::PinGroup { index, .. } => format!("pins[{index}].clamp"),
            Subject::Load { index } => format!("loads[{index}]"),
        },
        SimError::InitialStateSize { .. }
        | SimError::InitialStateNonFinite { .. }
        | SimError::AlreadyStarted { .. } => "initial".into(),
        SimError::VertexOutOfRange { subject, .. } | SimError::InvalidParameter { subject, .. } => {
            match subject {
                Subject::PinGroup { index, .. } => format!("pins[{index}]"),
                Subject::Load { index } => format!("loads[{index}]"),
            }
        }
        _ => String::new(),
    };
    let mut message = e.to_string();
    if let (SimError::Reference(r), Some(mesh)) = (e, mesh) {
        message = crate::input::explain_reference_error(mesh, r);
    }
    if matches!(e, SimError::TimeStepTooLarge { .. }) {
        message
            .push_str(" (or set time.substep = true; time.stability_check = false runs it anyway)");
    }
    SceneError::new(SceneErrorKind::Setup, path, message)
}
