//! The cosserat library in the browser: [`WebSim`] steps one of the built-in scenes
//! ([`scenes::SCENES`]) for the page under `web/` (compiled to wasm32 with wasm-bindgen), and
//! reads back positions, a colour field and a hash of the state.
//!
//! The same code builds natively (an rlib): the tests and the example `native_hash` run the
//! scenes exactly as the page does, and `web/test.sh` compares the browser's hash of 1000 steps
//! of `stretch-release` with the native one.
//!
//! # Bitwise equality with the native library
//! The step uses IEEE `+ − × ÷ √` only (no libm function, no fused multiply-add on the portable
//! lanes), so wasm32 and x86-64 agree bit for bit **on the portable lane path**. On a CPU with
//! AVX + FMA the native library takes its AVX path (fused multiply-adds in the stencil sums and
//! the force scatter: different round-off), so the native reference hash is computed with
//! `cosserat::set_portable_lanes(true)` (`examples/native_hash.rs`).

use cosserat::sim::{Load, Simulation};
use cosserat::{MaterialError, MeshError, Point3, Real, SimError, Vec3, VertexId};
use wasm_bindgen::prelude::*;

pub mod scenes;

use scenes::{MaterialChoice, Scene};

/// What the page can get wrong, with what to do about it.
#[derive(Debug, thiserror::Error)]
pub enum WebError {
    /// A scene name not in [`scenes::SCENES`].
    #[error("unknown scene `{name}`; the scenes are {}", known.join(", "))]
    UnknownScene {
        /// The name given.
        name: String,
        /// The scenes.
        known: Vec<&'static str>,
    },
    /// A preset name not in `cosserat::material::presets::FABRICS`.
    #[error("unknown fabric preset `{name}`; the presets are {}", known.join(", "))]
    UnknownPreset {
        /// The name given.
        name: String,
        /// The presets.
        known: Vec<&'static str>,
    },
    /// A mesh resolution out of range.
    #[error("segments must be in 2..=80, got {segments}")]
    Segments {
        /// The number given.
        segments: usize,
    },
    /// A colour field name the page does not know.
    #[error("unknown field `{name}`; the fields are {}", FIELDS.join(", "))]
    UnknownField {
        /// The name given.
        name: String,
    },
    /// A vertex index out of range.
    #[error("vertex {index} is out of range (the mesh has {n} vertices)")]
    Vertex {
        /// The index given.
        index: usize,
        /// Vertices of the mesh.
        n: usize,
    },
    /// A drag target with a non-finite coordinate.
    #[error("drag target ({x}, {y}, {z}) is not finite")]
    Target {
        /// x (m).
        x: Real,
        /// y (m).
        y: Real,
        /// z (m).
        z: Real,
    },
    /// The library refused the material.
    #[error("material: {0}")]
    Material(#[from] MaterialError),
    /// The library refused the mesh.
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
    /// The simulation failed to set up or to step.
    #[error("simulation: {0}")]
    Sim(#[from] SimError),
}

/// The colour fields of [`Core::field`].
pub const FIELDS: [&str; 6] = [
    "energy",
    "stretch",
    "bend",
    "speed",
    "displacement",
    "height",
];

/// FNV-1a (64-bit) of the IEEE bits of every position, x, y, z per vertex in vertex order, each
/// `f64` as its 8 little-endian bytes: equal hashes ⇔ (almost surely) bitwise equal states.
#[must_use]
pub fn positions_hash(positions: &[Point3]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h = OFFSET;
    for p in positions {
        for c in [p.x, p.y, p.z] {
            for b in c.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(PRIME);
            }
        }
    }
    h
}

/// The mouse pull: a spring from the grabbed vertices' mass-weighted centroid c to the target
/// point T, F = k (T − c) − b v̄ (N) with k = [`DRAG_STIFFNESS`] M/dt², b = [`DRAG_DAMPING`] M/dt
/// (M: the grabbed mass, v̄ its mean velocity), spread over the vertices by rest area as a
/// region load (so every grabbed vertex gets the same acceleration F/M).
#[derive(Debug, Clone, PartialEq)]
struct Drag {
    /// Grabbed free vertices (the picked one and its free one-ring).
    vertices: Vec<VertexId>,
    /// Target point T (m).
    target: Point3,
}

/// The drag spring's k dt²/M: ω dt = √0.05 ≈ 0.22 per step, well inside the explicit limit
/// ω dt < 2, so the pulled patch follows the mouse within a few steps.
pub const DRAG_STIFFNESS: Real = 0.05;
/// The drag spring's b dt/M: damping ratio b/(2√(kM)) = 0.3/(2√0.05) ≈ 0.67.
pub const DRAG_DAMPING: Real = 0.3;

/// A scene being stepped (the native core of [`WebSim`]).
#[derive(Debug, Clone)]
pub struct Core {
    name: String,
    segments: Option<usize>,
    material: Option<MaterialChoice>,
    scene: Scene,
    drag: Option<Drag>,
}

impl Core {
    /// Scene `name` at t = 0 with `segments` (None: its own) and its own material.
    ///
    /// # Errors
    /// As [`scenes::build`].
    pub fn new(name: &str, segments: Option<usize>) -> Result<Self, WebError> {
        Ok(Self {
            name: name.to_string(),
            segments,
            material: None,
            scene: scenes::build(name, segments, None)?,
            drag: None,
        })
    }

    /// The simulation.
    #[must_use]
    pub fn sim(&self) -> &Simulation {
        &self.scene.sim
    }

    /// The simulation, mutable (the tests choose the lane path with it).
    pub fn sim_mut(&mut self) -> &mut Simulation {
        &mut self.scene.sim
    }

    /// Triangles.
    #[must_use]
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.scene.faces
    }

    /// Back to t = 0 (same scene, resolution and material).
    ///
    /// # Errors
    /// As [`scenes::build`].
    pub fn reset(&mut self) -> Result<(), WebError> {
        self.scene = scenes::build(&self.name, self.segments, self.material.as_ref())?;
        self.drag = None;
        Ok(())
    }

    /// Changes the material, keeping the state (positions, velocities, time, step count): the
    /// simulation is rebuilt on the same mesh with `material` (the stable dt is re-estimated at
    /// the rest state) and the state copied in.
    ///
    /// # Errors
    /// As [`scenes::build`]; the old simulation is kept on error.
    pub fn set_material(&mut self, material: MaterialChoice) -> Result<(), WebError> {
        let mut scene = scenes::build(&self.name, self.segments, Some(&material))?;
        let old = self.scene.sim.state().clone();
        *scene.sim.state_mut() = old;
        let drag = self.scene.sim.loads()[self.scene.drag_load].clone();
        scene.sim.set_load(scene.drag_load, drag)?;
        self.scene = scene;
        self.material = Some(material);
        Ok(())
    }

    /// The current material choice (the scene's own until [`Self::set_material`]).
    #[must_use]
    pub fn material(&self) -> MaterialChoice {
        self.material.clone().unwrap_or_else(|| {
            scenes::defaults(&self.name)
                .map(|d| d.1)
                .expect("a built scene has defaults")
        })
    }

    /// Grabs the vertex `index` and its free one-ring and pulls them toward `target` (m) from
    /// the next step on. Returns false (and grabs nothing) when `index` is pinned.
    ///
    /// # Errors
    /// [`WebError::Vertex`] out of range, [`WebError::Target`] non-finite.
    pub fn grab(&mut self, index: usize, target: Point3) -> Result<bool, WebError> {
        let sim = &self.scene.sim;
        let n = sim.n_vertices();
        if index >= n {
            return Err(WebError::Vertex { index, n });
        }
        check_target(&target)?;
        if sim.is_pinned(index) {
            return Ok(false);
        }
        let v = VertexId(index as u32);
        let mut vertices = vec![v];
        vertices.extend(
            sim.topology()
                .one_ring(v)
                .iter()
                .copied()
                .filter(|w| !sim.is_pinned(w.idx())),
        );
        vertices.sort_unstable();
        self.drag = Some(Drag { vertices, target });
        Ok(true)
    }

    /// Moves the drag target to `target` (m); nothing when nothing is grabbed.
    ///
    /// # Errors
    /// [`WebError::Target`] non-finite.
    pub fn drag_to(&mut self, target: Point3) -> Result<(), WebError> {
        check_target(&target)?;
        if let Some(d) = &mut self.drag {
            d.target = target;
        }
        Ok(())
    }

    /// Lets go: the drag load is dormant again from the next step on.
    ///
    /// # Errors
    /// As [`Simulation::set_load`] (never for the dormant load).
    pub fn release(&mut self) -> Result<(), WebError> {
        self.drag = None;
        self.scene
            .sim
            .set_load(self.scene.drag_load, scenes::dormant_drag())?;
        Ok(())
    }

    /// Whether something is grabbed.
    #[must_use]
    pub fn dragging(&self) -> bool {
        self.drag.is_some()
    }

    /// Runs `n` steps (each after setting the winds and the drag spring for the current state,
    /// as the CLI's step loop sets its gusts).
    ///
    /// # Errors
    /// The first failed step ([`SimError`]: a blow-up, a collapsed vertex, ...).
    pub fn step(&mut self, n: u32) -> Result<(), WebError> {
        for _ in 0..n {
            let t = self.scene.sim.state().time;
            for g in &self.scene.gusts {
                self.scene.sim.set_load(g.load, g.load_at(t))?;
            }
            if let Some(d) = &self.drag {
                let load = drag_load(&self.scene.sim, d);
                self.scene.sim.set_load(self.scene.drag_load, load)?;
            }
            self.scene.sim.step()?;
        }
        Ok(())
    }

    /// Per-vertex values of colour field `name` (one of [`FIELDS`]): energy density W and its
    /// stretch and bend parts (J/m²), speed |v| (m/s), displacement |r − R| (m), height z (m).
    /// A value the geometry cannot give (a degenerate vertex) is NaN; the page paints it grey.
    ///
    /// # Errors
    /// [`WebError::UnknownField`].
    pub fn field(&self, name: &str) -> Result<Vec<Real>, WebError> {
        let sim = &self.scene.sim;
        let n = sim.n_vertices();
        let st = sim.state();
        let rest = &sim.reference().rest_positions;
        Ok(match name {
            "energy" => (0..n)
                .map(|i| sim.vertex_stress(i).density.total())
                .collect(),
            "stretch" => (0..n)
                .map(|i| sim.vertex_stress(i).density.stretch)
                .collect(),
            "bend" => (0..n).map(|i| sim.vertex_stress(i).density.bend).collect(),
            "speed" => st.velocities.iter().map(|v| v.norm()).collect(),
            "displacement" => (0..n).map(|i| (st.positions[i] - rest[i]).norm()).collect(),
            "height" => st.positions.iter().map(|p| p.z).collect(),
            _ => {
                return Err(WebError::UnknownField {
                    name: name.to_string(),
                })
            }
        })
    }
}

/// [`WebError::Target`] unless every coordinate of `t` is finite.
fn check_target(t: &Point3) -> Result<(), WebError> {
    if t.iter().all(|c| c.is_finite()) {
        Ok(())
    } else {
        Err(WebError::Target {
            x: t.x,
            y: t.y,
            z: t.z,
        })
    }
}

/// The region load of drag `d` at the current state of `sim` (see [`Drag`]), active from now on.
fn drag_load(sim: &Simulation, d: &Drag) -> Load {
    let st = sim.state();
    let m = sim.masses();
    let mass: Real = d.vertices.iter().map(|v| m[v.idx()]).sum();
    let (mut c, mut vbar) = (Vec3::zeros(), Vec3::zeros());
    for v in &d.vertices {
        c += st.positions[v.idx()].coords * m[v.idx()];
        vbar += st.velocities[v.idx()] * m[v.idx()];
    }
    let (c, vbar) = (c / mass, vbar / mass);
    let dt = sim.dt();
    let force = (d.target.coords - c) * (DRAG_STIFFNESS * mass / (dt * dt))
        - vbar * (DRAG_DAMPING * mass / dt);
    Load::Region {
        name: "mouse drag".into(),
        vertices: d.vertices.clone(),
        force,
        start: st.time,
        end: Real::INFINITY,
    }
}

// ---------------------------------------------------------------------------------------------
// JavaScript face
// ---------------------------------------------------------------------------------------------

/// The [`JsError`] of a [`WebError`] (its message).
fn js(e: WebError) -> JsError {
    JsError::new(&e.to_string())
}

/// The scenes, one `name<TAB>description` per line.
#[wasm_bindgen(js_name = sceneList)]
#[must_use]
pub fn scene_list() -> String {
    scenes::SCENES
        .iter()
        .map(|(n, d)| format!("{n}\t{d}"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The fabric presets, one `name<TAB>description` per line.
#[wasm_bindgen(js_name = presetList)]
#[must_use]
pub fn preset_list() -> String {
    cosserat::material::presets::FABRICS
        .iter()
        .map(|p| format!("{}\t{}", p.name, p.description))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The colour fields, one a line.
#[wasm_bindgen(js_name = fieldList)]
#[must_use]
pub fn field_list() -> String {
    FIELDS.join("\n")
}

/// A scene stepped from JavaScript (see [`Core`]; positions in m, times in s).
#[wasm_bindgen]
pub struct WebSim {
    core: Core,
}

#[wasm_bindgen]
impl WebSim {
    /// Scene `name` with `segments` grid segments (0: the scene's own).
    ///
    /// # Errors
    /// An unknown scene, segments outside 2..=80, or a setup error, as a message.
    #[wasm_bindgen(constructor)]
    pub fn new(name: &str, segments: u32) -> Result<WebSim, JsError> {
        let seg = (segments > 0).then_some(segments as usize);
        Ok(Self {
            core: Core::new(name, seg).map_err(js)?,
        })
    }

    /// Runs `n` steps.
    ///
    /// # Errors
    /// The failed step's message.
    pub fn step(&mut self, n: u32) -> Result<(), JsError> {
        self.core.step(n).map_err(js)
    }

    /// Back to t = 0.
    ///
    /// # Errors
    /// A setup error's message.
    pub fn reset(&mut self) -> Result<(), JsError> {
        self.core.reset().map_err(js)
    }

    /// Positions r_i (m), `[x0, y0, z0, x1, ...]`.
    #[must_use]
    pub fn positions(&self) -> Vec<f64> {
        self.core
            .sim()
            .state()
            .positions
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .collect()
    }

    /// Triangles, `[a0, b0, c0, a1, ...]`.
    #[must_use]
    pub fn faces(&self) -> Vec<u32> {
        self.core.faces().iter().flatten().copied().collect()
    }

    /// 1 for a pinned vertex, 0 for a free one, per vertex.
    #[must_use]
    pub fn pinned(&self) -> Vec<u8> {
        let sim = self.core.sim();
        (0..sim.n_vertices())
            .map(|i| u8::from(sim.is_pinned(i)))
            .collect()
    }

    /// Per-vertex values of field `name` (see [`Core::field`]).
    ///
    /// # Errors
    /// An unknown field.
    pub fn field(&self, name: &str) -> Result<Vec<f64>, JsError> {
        self.core.field(name).map_err(js)
    }

    /// [`positions_hash`] of the current positions, as 16 hex digits.
    #[must_use]
    pub fn hash(&self) -> String {
        format!(
            "{:016x}",
            positions_hash(&self.core.sim().state().positions)
        )
    }

    /// Simulated time (s).
    #[must_use]
    pub fn time(&self) -> f64 {
        self.core.sim().state().time
    }

    /// Steps taken.
    #[wasm_bindgen(js_name = stepCount)]
    #[must_use]
    pub fn step_count(&self) -> f64 {
        self.core.sim().state().step as f64
    }

    /// Time step (s).
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.core.sim().dt()
    }

    /// The estimated critical step (s), NaN when none was made.
    #[wasm_bindgen(js_name = criticalDt)]
    #[must_use]
    pub fn critical_dt(&self) -> f64 {
        self.core.sim().critical_dt().unwrap_or(f64::NAN)
    }

    /// Vertices.
    #[wasm_bindgen(js_name = nVertices)]
    #[must_use]
    pub fn n_vertices(&self) -> u32 {
        self.core.sim().n_vertices() as u32
    }

    /// The material in use: `[ζ (N/m), ξ (N·m), φ (N), density (kg/m²), damping (kg/(m² s))]`
    /// (for a fabric preset: its ζ, ξ, φ equivalents as the library reports them).
    #[must_use]
    pub fn material(&self) -> Vec<f64> {
        let m = self.core.sim().material();
        vec![m.stretch, m.bend, m.coupling, m.density, m.damping]
    }

    /// The preset in use, or an empty string for an isotropic material.
    #[wasm_bindgen(js_name = presetName)]
    #[must_use]
    pub fn preset_name(&self) -> String {
        match self.core.material() {
            MaterialChoice::Preset { name, .. } => name,
            MaterialChoice::Isotropic { .. } => String::new(),
        }
    }

    /// Isotropic material ζ (N/m), ξ (N·m), φ (N), damping (kg/(m² s)), with the scene's
    /// density; the state is kept.
    ///
    /// # Errors
    /// A material the library refuses (ζ ≤ 0, ξ < 0, non-finite, ...).
    #[wasm_bindgen(js_name = setIsotropic)]
    pub fn set_isotropic(
        &mut self,
        stretch: f64,
        bend: f64,
        coupling: f64,
        damping: f64,
    ) -> Result<(), JsError> {
        let density = match scenes::defaults(&self.core.name) {
            Some((_, MaterialChoice::Isotropic { density, .. })) => density,
            _ => self.core.sim().material().density,
        };
        self.core
            .set_material(MaterialChoice::Isotropic {
                stretch,
                bend,
                coupling,
                density,
                damping,
            })
            .map_err(js)
    }

    /// Fabric preset `name` (its own density, warp along x) with `damping` (kg/(m² s)); the
    /// state is kept.
    ///
    /// # Errors
    /// An unknown preset or a refused damping.
    #[wasm_bindgen(js_name = setPreset)]
    pub fn set_preset(&mut self, name: &str, damping: f64) -> Result<(), JsError> {
        self.core
            .set_material(MaterialChoice::Preset {
                name: name.to_string(),
                damping,
            })
            .map_err(js)
    }

    /// Grabs vertex `index` (and its free one-ring) toward (x, y, z) (m); false when it is
    /// pinned.
    ///
    /// # Errors
    /// An index out of range or a non-finite target.
    pub fn grab(&mut self, index: u32, x: f64, y: f64, z: f64) -> Result<bool, JsError> {
        self.core
            .grab(index as usize, Point3::new(x, y, z))
            .map_err(js)
    }

    /// Moves the drag target to (x, y, z) (m).
    ///
    /// # Errors
    /// A non-finite target.
    #[wasm_bindgen(js_name = dragTo)]
    pub fn drag_to(&mut self, x: f64, y: f64, z: f64) -> Result<(), JsError> {
        self.core.drag_to(Point3::new(x, y, z)).map_err(js)
    }

    /// Lets go of the cloth.
    ///
    /// # Errors
    /// Never in practice (the dormant load is valid).
    pub fn release(&mut self) -> Result<(), JsError> {
        self.core.release().map_err(js)
    }
}
