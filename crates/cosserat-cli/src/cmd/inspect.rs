//! `cosserat inspect FILE`: load a mesh, validate it, and describe its topology and quality.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use cosserat::{FaceId, VertexId};

use crate::input::{load_mesh, Format, LoadedMesh};

/// Arguments of `cosserat inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// Mesh file: .obj or .ply (ASCII or binary), triangles only.
    pub file: PathBuf,
    /// Also run the estimators and write per-vertex normals, principal curvatures and directions,
    /// H and K to this PLY file.
    #[arg(long, value_name = "OUT.ply")]
    pub geometry: Option<PathBuf>,
}

/// Runs `cosserat inspect`: prints the [`Summary`] of the file, or fails with the typed
/// [`crate::input::LoadError`] (file, line or byte offset, element, fix) as context.
///
/// # Errors
/// Any load or validation error, or an estimator or write error with `--geometry`.
pub fn run(args: &InspectArgs) -> Result<()> {
    let loaded = load_mesh(&args.file)
        .with_context(|| format!("cosserat inspect: cannot use {}", args.file.display()))?;
    print!("{}", Summary::new(&loaded));
    match crate::input::simulation_check(&loaded.mesh) {
        Ok(()) => println!("simulation          can be simulated (the run's rest state builds)"),
        Err(why) => println!("simulation          CANNOT be simulated: {why}"),
    }
    if let Some(out) = &args.geometry {
        write_geometry(&loaded, out)?;
    }
    Ok(())
}

/// `--geometry OUT.ply`: runs the default (jet) estimators on the mesh as it stands and writes
/// per-vertex geometry as PLY properties: the normal (`nx ny nz`), principal curvatures `k1 ≤ k2`
/// with their unit directions (`d1_x…`, `d2_x…`), mean curvature `H` and Gaussian curvature `K`
/// (sign convention: b_αβ = a_3 · r_,αβ, so a sphere with outward normal has H = −1/R).
///
/// The material chart is the OBJ/PLY texture coordinates when the file has exactly one per
/// vertex, otherwise per-vertex tangent charts (invariants do not depend on that choice).
fn write_geometry(loaded: &LoadedMesh, out: &Path) -> Result<()> {
    use cosserat::geometry::{
        gaussian_curvature, mean_curvature, principal_at, EstimatorOptions, MaterialChart,
        ReferenceGeometry,
    };
    let mesh = &loaded.mesh;
    let chart = match &loaded.uvs {
        Some(uv) => MaterialChart::Global(uv.clone()),
        None => MaterialChart::Tangent { reference_shift: 0 },
    };
    let reference = ReferenceGeometry::new(
        &mesh.topology,
        &mesh.positions,
        &chart,
        EstimatorOptions::default(),
    )
    .with_context(|| {
        format!(
            "--geometry: estimators cannot be built on {}",
            loaded.file.display()
        )
    })?;
    let n = mesh.positions.len();
    let (mut k1, mut k2, mut h, mut k) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut normal, mut d1, mut d2) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    // The full rest estimate (the reference keeps only A, B and the fits).
    let mut full = cosserat::geometry::StepGeometry::default();
    reference
        .estimator
        .update(&mesh.topology, &mesh.positions, &mut full);
    for (i, g) in full.vertices.iter().enumerate() {
        let p = principal_at(&g.frame.tangents, &g.metric, &g.curvature);
        k1[i] = p.k1;
        k2[i] = p.k2;
        h[i] = mean_curvature(&g.metric, &g.curvature);
        k[i] = gaussian_curvature(&g.metric, &g.curvature);
        normal.push(g.frame.normal);
        d1.push(p.d1);
        d2.push(p.d2);
    }
    if let Some(v) = reference.rest.degenerate.first() {
        anyhow::bail!(
            "--geometry: the estimate is degenerate at {v} ({} vertices in all); nothing written",
            reference.rest.degenerate.len()
        );
    }
    crate::output::meshio::write_ply(
        out,
        &mesh.positions,
        &mesh
            .topology
            .faces()
            .iter()
            .map(|f| f.map(|v| v.0))
            .collect::<Vec<_>>(),
        &[("k1", &k1), ("k2", &k2), ("H", &h), ("K", &k)],
        &[("normal", &normal), ("d1", &d1), ("d2", &d2)],
        &crate::output::meshio::PlyOptions::default(),
    )
    .with_context(|| format!("writing {}", out.display()))?;
    println!(
        "geometry:       {} (normal, k1, k2, d1, d2, H, K per vertex)",
        out.display()
    );
    Ok(())
}

/// What `inspect` reports about a mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// The file.
    pub file: PathBuf,
    /// "OBJ" or "PLY (encoding)".
    pub format: String,
    /// Vertex count V.
    pub n_vertices: usize,
    /// Face count F.
    pub n_faces: usize,
    /// Undirected edge count E.
    pub n_edges: usize,
    /// Connected components.
    pub n_components: usize,
    /// χ = V − E + F.
    pub euler_characteristic: i64,
    /// Vertex count of each boundary loop, in the library's loop order.
    pub boundary_loop_lengths: Vec<usize>,
    /// valence → number of interior vertices with it.
    pub valence_interior: BTreeMap<usize, usize>,
    /// valence → number of boundary vertices with it.
    pub valence_boundary: BTreeMap<usize, usize>,
    /// Smallest interior angle over all triangles, degrees.
    pub min_angle_deg: f64,
    /// The triangle with that angle.
    pub worst_face: FaceId,
    /// Its corners.
    pub worst_corners: [VertexId; 3],
    /// Whether per-vertex texture coordinates were read.
    pub has_uvs: bool,
    /// Loader notes (ignored data).
    pub notes: Vec<String>,
}

impl Summary {
    /// Computes the summary of a loaded mesh.
    #[must_use]
    pub fn new(loaded: &LoadedMesh) -> Self {
        let topo = &loaded.mesh.topology;
        let mut valence_interior = BTreeMap::new();
        let mut valence_boundary = BTreeMap::new();
        for v in 0..topo.n_vertices() {
            let v = VertexId(v as u32);
            let hist = if topo.is_boundary(v) {
                &mut valence_boundary
            } else {
                &mut valence_interior
            };
            *hist.entry(topo.valence(v)).or_insert(0) += 1;
        }
        let q = cosserat::mesh::quality::quality(&loaded.mesh.topology, &loaded.mesh.positions);
        let (min_angle_deg, worst_face) = (q.min_angle_deg, q.worst_face);
        let format = match (loaded.format, loaded.encoding) {
            (Format::Obj, _) => "OBJ".to_owned(),
            (Format::Ply, Some(e)) => format!("PLY ({e})"),
            (Format::Ply, None) => "PLY".to_owned(),
        };
        Self {
            file: loaded.file.clone(),
            format,
            n_vertices: topo.n_vertices(),
            n_faces: topo.n_faces(),
            n_edges: topo.n_edges(),
            n_components: topo.n_components(),
            euler_characteristic: topo.euler_characteristic(),
            boundary_loop_lengths: topo.boundary_loops().iter().map(Vec::len).collect(),
            valence_interior,
            valence_boundary,
            min_angle_deg,
            worst_face,
            worst_corners: topo.faces()[worst_face.idx()],
            has_uvs: loaded.uvs.is_some(),
            notes: loaded.notes.clone(),
        }
    }
}

/// Smallest corner angle (degrees) over all faces and the face that has it (the first one on
/// ties). Angle at corner a of triangle abc: atan2(|ab × ac|, ab · ac), exact for all angles.
///
fn histogram(h: &BTreeMap<usize, usize>) -> String {
    if h.is_empty() {
        return "none".to_owned();
    }
    h.iter()
        .map(|(valence, count)| format!("{valence}:{count}"))
        .collect::<Vec<_>>()
        .join(" ")
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "file                {} ({})",
            self.file.display(),
            self.format
        )?;
        writeln!(f, "vertices            {}", self.n_vertices)?;
        writeln!(f, "faces               {}", self.n_faces)?;
        writeln!(f, "edges               {}", self.n_edges)?;
        writeln!(f, "components          {}", self.n_components)?;
        writeln!(
            f,
            "euler               {} (V - E + F)",
            self.euler_characteristic
        )?;
        if self.boundary_loop_lengths.is_empty() {
            writeln!(f, "boundary loops      0 (closed)")?;
        } else {
            let lengths: Vec<String> = self
                .boundary_loop_lengths
                .iter()
                .map(ToString::to_string)
                .collect();
            writeln!(
                f,
                "boundary loops      {} (vertices: {})",
                self.boundary_loop_lengths.len(),
                lengths.join(" ")
            )?;
        }
        writeln!(
            f,
            "valence interior    {}",
            histogram(&self.valence_interior)
        )?;
        writeln!(
            f,
            "valence boundary    {}",
            histogram(&self.valence_boundary)
        )?;
        let [a, b, c] = self.worst_corners;
        writeln!(
            f,
            "min angle           {:.3} deg at {} (vertices {} {} {})",
            self.min_angle_deg, self.worst_face, a.0, b.0, c.0
        )?;
        writeln!(
            f,
            "texture coords      {}",
            if self.has_uvs { "per vertex" } else { "none" }
        )?;
        for note in &self.notes {
            writeln!(f, "note                {note}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_text_lists_every_field() {
        let s = Summary {
            file: PathBuf::from("m.ply"),
            format: "PLY (binary_little_endian)".into(),
            n_vertices: 12,
            n_faces: 9,
            n_edges: 19,
            n_components: 2,
            euler_characteristic: 2,
            boundary_loop_lengths: vec![8, 3],
            valence_interior: BTreeMap::from([(6, 1)]),
            valence_boundary: BTreeMap::from([(2, 5), (3, 2), (4, 4)]),
            min_angle_deg: 45.0,
            worst_face: FaceId(0),
            worst_corners: [VertexId(0), VertexId(1), VertexId(4)],
            has_uvs: true,
            notes: vec!["PLY `vertex` properties ignored: red".into()],
        };
        let want = "\
file                m.ply (PLY (binary_little_endian))
vertices            12
faces               9
edges               19
components          2
euler               2 (V - E + F)
boundary loops      2 (vertices: 8 3)
valence interior    6:1
valence boundary    2:5 3:2 4:4
min angle           45.000 deg at face 0 (vertices 0 1 4)
texture coords      per vertex
note                PLY `vertex` properties ignored: red
";
        assert_eq!(s.to_string(), want);
        let closed = Summary {
            boundary_loop_lengths: vec![],
            valence_boundary: BTreeMap::new(),
            notes: vec![],
            has_uvs: false,
            ..s
        };
        let text = closed.to_string();
        assert!(text.contains("boundary loops      0 (closed)\n"), "{text}");
        assert!(text.contains("valence boundary    none\n"), "{text}");
        assert!(text.ends_with("texture coords      none\n"), "{text}");
    }
}
