//! The linear static solver behind the benchmarks: K w = b on the free out-of-plane degrees of
//! freedom about a flat base state, with K = −∂F_z/∂z applied matrix-free by central
//! directional differences of the library's internal forces and the system solved by conjugate
//! gradients to a relative residual ‖b − K w‖/‖b‖ ≤ 1e-10.
//!
//! Everything goes through the public discretization ([`ReferenceGeometry`], the estimator's
//! update and [`InternalForces::compute`]), so a change of the bending discretization reaches
//! every benchmark without a change here.

use crate::forces::{ForceScheme, InternalEnergy, InternalForces};
use crate::geometry::{EstimatorOptions, MaterialChart, ReferenceGeometry, StepGeometry};
use crate::material::CosseratMaterial;
use crate::math::{Point3, Real, Vec3};
use crate::mesh::build::GeneratedMesh;
use crate::mesh::MeshTopology;

/// Relative residual at which the conjugate gradients stop.
pub(crate) const CG_TOLERANCE: Real = 1e-10;

/// A flat generated mesh with its rest geometry and force evaluator (variational scheme, chart =
/// the generator's (u, v)).
pub(crate) struct Discretization {
    /// Topology of the mesh.
    pub topo: MeshTopology,
    /// Rest geometry (operators, A_αβ, B_αβ, rest areas A_i in m²).
    pub reference: ReferenceGeometry,
    internal: InternalForces,
    geom: StepGeometry,
    forces: Vec<Vec3>,
}

/// The result of a static solve.
pub(crate) struct StaticSolve {
    /// Out-of-plane displacement of every vertex (m), 0 at fixed vertices.
    pub w: Vec<Real>,
    /// Conjugate-gradient iterations used.
    pub iterations: usize,
    /// Final relative residual ‖b − K w‖ / ‖b‖ (of the CG recurrence).
    pub residual: Real,
}

impl Discretization {
    /// The discretization of `mesh` (which must be a flat generator's, with a global chart) with
    /// the estimator `options`.
    ///
    /// # Panics
    /// When the mesh has no chart or the library rejects it (generated meshes are valid).
    pub fn new(mesh: &GeneratedMesh, options: EstimatorOptions) -> Self {
        Self::with_clamp(mesh, options, &[])
    }

    /// [`Self::new`] with the vertices `clamped` (per vertex; empty: none) clamped
    /// ([`ReferenceGeometry::with_clamp`]).
    ///
    /// # Panics
    /// As [`Self::new`].
    pub fn with_clamp(mesh: &GeneratedMesh, options: EstimatorOptions, clamped: &[bool]) -> Self {
        let n = mesh.positions.len();
        let topo = MeshTopology::from_faces(n, &mesh.faces).expect("generated mesh is valid");
        let chart =
            MaterialChart::Global(mesh.material.clone().expect("flat generator has a chart"));
        let reference =
            ReferenceGeometry::with_clamp(&topo, &mesh.positions, &chart, options, clamped)
                .expect("estimators on a generated mesh");
        let internal = InternalForces::new(&topo, &reference, ForceScheme::Variational)
            .expect("jet estimators");
        Self {
            topo,
            reference,
            internal,
            geom: StepGeometry::default(),
            forces: vec![Vec3::zeros(); n],
        }
    }

    /// Internal nodal forces F_i (N) at `positions` and the energy by term (J).
    pub fn forces_at(
        &mut self,
        material: &CosseratMaterial,
        positions: &[Point3],
    ) -> (&[Vec3], InternalEnergy) {
        self.reference
            .estimator
            .update(&self.topo, positions, &mut self.geom);
        let e = self.internal.compute(
            &self.reference,
            material,
            &self.geom,
            positions,
            &mut self.forces,
        );
        (&self.forces, e)
    }

    /// Solves K w = b for the z displacements of the `free` vertices about the flat `base`
    /// state (K = −∂F_z/∂z by central differences with step 1e-4 × mean √A_i, conjugate
    /// gradients to [`CG_TOLERANCE`], at most 20 × vertices iterations). `b` holds the nodal
    /// loads (N) along +z; entries at fixed vertices are ignored.
    pub fn solve_z(
        &mut self,
        material: &CosseratMaterial,
        base: &[Point3],
        free: &[bool],
        b: &[Real],
    ) -> StaticSolve {
        let n = base.len();
        let scale = self
            .reference
            .rest_areas
            .iter()
            .map(|a| a.sqrt())
            .sum::<Real>()
            / n as Real;
        let eps = 1e-4 * scale;
        let mut x = base.to_vec();
        let mut fp = vec![0.0; n];
        let mut apply = |this: &mut Self, v: &[Real], out: &mut [Real]| {
            for sign in [1.0, -1.0] {
                for i in 0..n {
                    x[i] = base[i] + Vec3::z() * (sign * eps * v[i]);
                }
                let (f, _) = this.forces_at(material, &x);
                for i in 0..n {
                    if sign > 0.0 {
                        fp[i] = f[i].z;
                    } else {
                        out[i] = if free[i] {
                            -(fp[i] - f[i].z) / (2.0 * eps)
                        } else {
                            0.0
                        };
                    }
                }
            }
        };
        let b: Vec<Real> = (0..n).map(|i| if free[i] { b[i] } else { 0.0 }).collect();
        let dot = |a: &[Real], b: &[Real]| a.iter().zip(b).map(|(x, y)| x * y).sum::<Real>();
        let bnorm = dot(&b, &b).sqrt();
        let mut w = vec![0.0; n];
        let mut r = b.clone();
        let mut p = r.clone();
        let mut kp = vec![0.0; n];
        let mut rr = dot(&r, &r);
        let max_iter = 20 * n;
        let mut it = 0;
        while it < max_iter && rr.sqrt() > CG_TOLERANCE * bnorm {
            apply(self, &p, &mut kp);
            let alpha = rr / dot(&p, &kp);
            for i in 0..n {
                w[i] += alpha * p[i];
                r[i] -= alpha * kp[i];
            }
            let rr_new = dot(&r, &r);
            let beta = rr_new / rr;
            rr = rr_new;
            for i in 0..n {
                p[i] = r[i] + beta * p[i];
            }
            it += 1;
        }
        StaticSolve {
            w,
            iterations: it,
            residual: if bnorm > 0.0 { rr.sqrt() / bnorm } else { 0.0 },
        }
    }
}
