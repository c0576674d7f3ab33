//! The fold barrier: a term of E_h that keeps a vertex's dual cell from folding flat.
//!
//! **Why.** The bending energy lives on vertices, with the jet estimates of the dual-cell
//! operator (docs/method.md §2–3): a_α = r_,α and r_,αβ are averages over the vertex's cell.
//! When the cloth folds through a vertex tighter than its cell can represent (a crease whose
//! radius is below the edge length: a corner-hung denim sheet folds in half along its
//! diagonal, a pile folds onto itself), the two halves of the cell fold onto each other. The
//! averaged tangents a_α then become parallel, det a → 0, and the vertex's normal and curvature
//! are undefined. Nothing in E_h resists this: the P1 membrane faces keep their areas, and the
//! vertex's bending energy stays finite, so the Newton minimiser folds the cell flat and the
//! run ends with "surface collapsed" (measured before this term: drape-denim at step 28,
//! curtain-push with friction between layers at t = 1.38 s; and the contact scenes that ran to
//! the end had vertices at a/A = 5e-7 (pile) to 2e-5 (drape-sphere) — folded cells whose
//! curvature was meaningless).
//!
//! **What.** Per vertex i, with the area ratio ρ_i = det a(i) / det A(i) of its jet metric
//! (chart components, dimensionless; 1 at rest):
//! ```text
//! E_fold = Σ_i k A_i g(ρ_i),   g(ρ) = −(ρ − ρ₀)² ln(ρ / ρ₀) for 0 < ρ < ρ₀,  0 for ρ ≥ ρ₀
//! ```
//! g is IPC's barrier function (Li et al. 2020) in ρ: C² at ρ₀ (g = g′ = g″ = 0 there), convex,
//! +∞ as ρ → 0. k = `scale` × ζ (J/m², the material's stretch modulus
//! [`crate::material::CosseratMaterial::stretch`]; the shear modulus c_s for an orthotropic
//! fabric), A_i the vertex's rest area (m²). The default ρ₀ = 1/4 is the cell of a symmetric
//! fold by a bend angle of 120° inside one cell (ρ = cos²(ψ/2) for the bend angle ψ: 0 flat,
//! 180° folded flat), already a fold that the jet resolves poorly. The term is exactly zero — not added at all — while every
//! vertex has ρ ≥ ρ₀, so every state that a mesh resolves (all verified results: plates,
//! patch tests, wrinkles, the paper's scenes, the Cusick drape at 30 rings with min ρ = 0.62)
//! is bitwise unchanged. Its gradient, through ∂det a/∂a_0 = 2(a_11 a_0 − a_01 a_1) and
//! ∂det a/∂a_1 = 2(a_00 a_1 − a_01 a_0), enters the generalized stresses H_0, H_1 of the
//! variational sweep; its Gauss–Newton Hessian k A_i g″(ρ) ∇ρ ∇ρᵀ (PSD) enters
//! [`super::hessian::Hessian`]; [`max_step`] bounds Newton's line search so that no cell can
//! jump across the barrier between two trial points. The paper's divergence scheme has no such
//! term.

use crate::geometry::stencil::JetOperator;
use crate::math::{Point3, Real, Vec3};

/// The fold barrier's parameters (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoldBarrier {
    /// ρ₀: the area ratio det a / det A of a vertex's jet metric below which the barrier acts,
    /// 0 < ρ₀ < 1. Default 1/4.
    pub threshold: Real,
    /// k/ζ: the barrier's stiffness as a multiple of the stretch modulus ζ, > 0. Default 1.
    pub scale: Real,
}

impl Default for FoldBarrier {
    fn default() -> Self {
        Self {
            threshold: 0.25,
            scale: 1.0,
        }
    }
}

impl FoldBarrier {
    /// Whether the parameters are admissible: 0 < ρ₀ < 1 and 0 < scale, both finite.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.threshold > 0.0 && self.threshold < 1.0 && self.scale > 0.0 && self.scale.is_finite()
    }
}

/// The barrier in effect for one evaluation: ρ₀ and k = scale · ζ (J/m²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ActiveBarrier {
    pub threshold: Real,
    pub stiffness: Real,
}

impl ActiveBarrier {
    /// The barrier of `b` for the stretch modulus `zeta` (N/m).
    pub(crate) fn new(b: &FoldBarrier, zeta: Real) -> Self {
        Self {
            threshold: b.threshold,
            stiffness: b.scale * zeta,
        }
    }

    /// Whether the barrier acts at the area ratio `rho` (0 < ρ < ρ₀; a NaN or non-positive ratio
    /// is a degenerate vertex, reported by the collapse check instead).
    #[inline(always)]
    pub(crate) fn acts(&self, rho: Real) -> bool {
        rho < self.threshold && rho > 0.0
    }

    /// (g, g′, g″) of the module docs at ρ, for 0 < ρ < ρ₀ (dimensionless).
    #[inline]
    pub(crate) fn g(&self, rho: Real) -> (Real, Real, Real) {
        let r0 = self.threshold;
        let d = rho - r0;
        let l = (rho / r0).ln();
        (
            -d * d * l,
            -2.0 * d * l - d * d / rho,
            -2.0 * l - 4.0 * d / rho + d * d / (rho * rho),
        )
    }

    /// The barrier's energy k A g(ρ) (J) and ∂E/∂a_0, ∂E/∂a_1 (N) of a vertex with rest area
    /// `area` (m²), rest determinant `rest_det` = det A, tangents `t` = [a_0, a_1] and metric
    /// `a` = [a_00, a_01, a_11] (chart components), where [`Self::acts`] holds.
    #[inline]
    pub(crate) fn vertex(
        &self,
        area: Real,
        rest_det: Real,
        t: &[[Real; 3]; 2],
        a: &[Real; 3],
    ) -> (Real, [[Real; 3]; 2]) {
        let rho = (a[0] * a[2] - a[1] * a[1]) / rest_det;
        let (g, dg, _) = self.g(rho);
        let c = 2.0 * self.stiffness * area * dg / rest_det;
        let grad = [
            std::array::from_fn(|k| c * (a[2] * t[0][k] - a[1] * t[1][k])),
            std::array::from_fn(|k| c * (a[0] * t[1][k] - a[1] * t[0][k])),
        ];
        (self.stiffness * area * g, grad)
    }
}

/// a_0, a_1 of vertex i's jet at the points `x(j)` (the first-derivative rows of `jet`, the
/// centre's weight −Σ_j w_ij; with the clamps' constant when `constant`): the jet map, m/m.
fn tangents(jet: &JetOperator, x: impl Fn(usize) -> Vec3, i: usize, constant: bool) -> [Vec3; 2] {
    let (nb, w) = jet.stencil(i);
    let xi = x(i);
    let mut t = [Vec3::zeros(); 2];
    for (j, c) in nb.iter().zip(w) {
        let e = x(j.idx()) - xi;
        t[0] += e * c[0];
        t[1] += e * c[1];
    }
    if constant {
        if let Some(c) = jet.constant(i) {
            t[0] += Vec3::new(c[0][0], c[0][1], c[0][2]);
            t[1] += Vec3::new(c[1][0], c[1][1], c[1][2]);
        }
    }
    t
}

/// The largest fraction α ≤ 1 of the step `direction` from `start` (m) that keeps every vertex
/// cell away from the fold barrier's singularity: where the step could bring a vertex below
/// ρ₀, α is capped so that |a_0 × a_1| stays at least half its starting value along the whole
/// segment (so ρ at least a quarter of it). With a_α(α) = a_α + α d_α (the jet is linear),
/// a_0 × a_1 = c_0 + α c_1 + α² c_2 (c_1 = a_0 × d_1 + d_0 × a_1, c_2 = d_0 × d_1), and
/// |c_1| α + |c_2| α² ≤ ½|c_0| is a sufficient condition. A vertex that cannot reach ρ₀ on the
/// segment (|c_0| − |c_1| − |c_2| ≥ √(ρ₀ det A)) is not capped. `rest_det` per vertex (det A).
pub(crate) fn max_step(
    jet: &JetOperator,
    barrier: &ActiveBarrier,
    rest_det: impl Fn(usize) -> Real,
    start: &[Point3],
    direction: &[Vec3],
) -> Real {
    let mut alpha: Real = 1.0;
    for i in 0..jet.n_vertices() {
        let a = tangents(jet, |j| start[j].coords, i, true);
        let s = tangents(jet, |j| direction[j], i, false);
        let c0 = a[0].cross(&a[1]).norm();
        let c1 = (a[0].cross(&s[1]) + s[0].cross(&a[1])).norm();
        let c2 = s[0].cross(&s[1]).norm();
        let floor = (barrier.threshold * rest_det(i)).sqrt();
        if !(c0 - c1 - c2 < floor) || !(c0 > 0.0) {
            continue;
        }
        // The positive root of c_2 α² + c_1 α − c_0/2 = 0.
        let half = 0.5 * c0;
        let root = if c2 > 0.0 {
            2.0 * half / (c1 + (c1 * c1 + 4.0 * c2 * half).sqrt())
        } else if c1 > 0.0 {
            half / c1
        } else {
            1.0
        };
        alpha = alpha.min(root);
    }
    alpha
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::forces::{ForceScheme, InternalEnergy, InternalForces};
    use crate::geometry::{jet_at, EstimatorOptions, MaterialChart, ReferenceGeometry};
    use crate::geometry::{StepGeometry, VertexGeometry};
    use crate::material::CosseratMaterial;
    use crate::math::Vec2;
    use crate::mesh::MeshTopology;

    /// g, g′ and g″ agree with central differences of each other on (0, ρ₀), g is positive,
    /// decreasing and convex there, and g, g′, g″ all tend to 0 at ρ₀ (C² continuation by 0).
    #[test]
    fn barrier_function_is_c2_at_its_threshold_and_its_derivatives_match() {
        let b = ActiveBarrier::new(&FoldBarrier::default(), 1.0);
        for rho in [1e-4, 0.01, 0.05, 0.1, 0.2, 0.24] {
            let h = 1e-5 * rho;
            let (g, dg, ddg) = b.g(rho);
            let (gp, dgp, _) = b.g(rho + h);
            let (gm, dgm, _) = b.g(rho - h);
            assert!(
                g > 0.0 && dg < 0.0 && ddg > 0.0,
                "ρ = {rho}: {g} {dg} {ddg}"
            );
            assert!(((gp - gm) / (2.0 * h) - dg).abs() <= 1e-6 * dg.abs().max(1e-3));
            assert!(((dgp - dgm) / (2.0 * h) - ddg).abs() <= 1e-6 * ddg.abs().max(1e-3));
        }
        let (g, dg, ddg) = b.g(0.25 - 1e-9);
        assert!(g.abs() < 1e-17 && dg.abs() < 1e-16 && ddg.abs() < 1e-7);
        assert!(!b.acts(0.25) && !b.acts(0.5) && b.acts(0.249) && !b.acts(0.0));
        assert!(!b.acts(Real::NAN));
    }

    /// An 8×8 unit sheet folded along x = 1/2 by the bend angle `angle` (the half x > 1/2
    /// rotated about that line), the paper's moduli scaled so that both terms matter.
    pub(crate) struct Folded {
        pub reference: ReferenceGeometry,
        pub material: CosseratMaterial,
        pub forces: InternalForces,
        pub x: Vec<Point3>,
    }

    pub(crate) fn folded(angle: Real) -> Folded {
        let g = crate::mesh::build::paper_grid(8, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
        let topo = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        let rest: Vec<Point3> = g
            .positions
            .iter()
            .map(|p| Point3::new(p.x, p.y, 0.0))
            .collect();
        let uv: Vec<Vec2> = rest.iter().map(|p| Vec2::new(p.x, p.y)).collect();
        let reference = ReferenceGeometry::new(
            &topo,
            &rest,
            &MaterialChart::Global(uv),
            EstimatorOptions::default(),
        )
        .unwrap();
        let material = CosseratMaterial::try_new(1.0, 1e-2, 0.0).unwrap();
        let mut forces = InternalForces::new(&topo, &reference, ForceScheme::Variational).unwrap();
        forces.set_material(&topo, &reference, &material).unwrap();
        let (c, s) = (angle.cos(), angle.sin());
        let mut rng = crate::rng::SplitMix64(11);
        let x = rest
            .iter()
            .map(|p| {
                let d = p.x - 0.5;
                let q = if d > 0.0 {
                    Point3::new(0.5 + d * c, p.y, d * s)
                } else {
                    *p
                };
                // A small generic perturbation, so that no symmetry hides an error.
                q + Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 1e-3
            })
            .collect();
        Folded {
            reference,
            material,
            forces,
            x,
        }
    }

    impl Folded {
        fn energy(&mut self, x: &[Point3]) -> (InternalEnergy, Vec<Vec3>) {
            let mut f = vec![Vec3::zeros(); x.len()];
            let mut geometry = StepGeometry::default();
            let e = self
                .forces
                .evaluate_fused(
                    &self.reference.estimator,
                    &self.reference,
                    &self.material,
                    x,
                    &mut geometry,
                    &mut f,
                )
                .unwrap();
            (e, f)
        }

        fn jet(&self, x: &[Point3], i: usize) -> VertexGeometry {
            jet_at(self.reference.estimator.jet.as_ref().unwrap(), x, i)
        }

        pub(crate) fn ratio(&self, x: &[Point3], i: usize) -> Real {
            self.jet(x, i).metric.det / self.reference.rest.vertices[i].metric.det
        }
    }

    pub(crate) fn direction(n: usize, seed: u64) -> Vec<Vec3> {
        let mut rng = crate::rng::SplitMix64(seed);
        (0..n)
            .map(|_| Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()))
            .collect()
    }

    /// On a sheet folded by 150° through a column of vertices (their cells at ρ ≈ 0.07 < ρ₀):
    /// the barrier acts on exactly those vertices, its energy is k A_i g(ρ_i) summed, the other
    /// terms are bitwise those without the barrier, and the forces with it are the exact
    /// negative gradient of the total energy (central differences along random directions).
    #[test]
    fn folded_cells_get_the_barrier_energy_and_its_exact_gradient() {
        let mut s = folded(150f64.to_radians());
        let x = s.x.clone();
        let n = x.len();
        let (e, f) = s.energy(&x);
        let acting: Vec<usize> = (0..n).filter(|&i| s.ratio(&x, i) < 0.25).collect();
        assert_eq!(acting.len(), 9, "the fold's column of 9 vertices");
        assert!(acting
            .iter()
            .all(|&i| (s.ratio(&x, i) - 0.067).abs() < 0.01));
        assert_eq!(s.forces.folded_vertices(), 9);
        let b = ActiveBarrier::new(&FoldBarrier::default(), s.material.stretch);
        let want: Real = acting
            .iter()
            .map(|&i| b.stiffness * s.reference.rest_areas[i] * b.g(s.ratio(&x, i)).0)
            .sum();
        assert!(
            (e.fold - want).abs() <= 1e-12 * want,
            "{} vs {want}",
            e.fold
        );
        s.forces.set_fold_barrier(None);
        let (off, f_off) = s.energy(&x);
        assert_eq!(s.forces.folded_vertices(), 0);
        assert_eq!(off.fold, 0.0);
        assert_eq!(
            [off.stretch, off.bend, off.coupling].map(Real::to_bits),
            [e.stretch, e.bend, e.coupling].map(Real::to_bits)
        );
        assert!(f.iter().zip(&f_off).any(|(a, b)| (a - b).norm() > 1e-3));
        s.forces.set_fold_barrier(Some(FoldBarrier::default()));
        for seed in [1, 2, 3] {
            let v = direction(n, seed);
            let h = 1e-6;
            let at =
                |t: Real| -> Vec<Point3> { x.iter().zip(&v).map(|(p, d)| p + d * t).collect() };
            let (ep, _) = s.energy(&at(h));
            let (em, _) = s.energy(&at(-h));
            let fd = (ep.total() - em.total()) / (2.0 * h);
            let exact: Real = -f.iter().zip(&v).map(|(a, b)| a.dot(b)).sum::<Real>();
            assert!(
                (fd - exact).abs() <= 1e-6 * exact.abs().max(1.0),
                "seed {seed}: finite differences {fd} vs −F·v {exact}"
            );
        }
    }

    /// [`max_step`]: a step that would fold the cells of the fold's column through flat
    /// (rotating the folded half on by 60°, through 180°) is capped, and along the capped
    /// segment no cell's ratio falls below a quarter of its start (sampled finely); a small
    /// step is not capped.
    #[test]
    fn the_line_search_cap_keeps_cells_off_the_singularity() {
        let s = folded(150f64.to_radians());
        let x = s.x.clone();
        let jet = s.reference.estimator.jet.clone().unwrap();
        let b = ActiveBarrier::new(&FoldBarrier::default(), s.material.stretch);
        let rest = |i: usize| s.reference.rest.vertices[i].metric.det;
        let on = folded(210f64.to_radians());
        let d: Vec<Vec3> = x.iter().zip(&on.x).map(|(a, b)| b - a).collect();
        let alpha = max_step(&jet, &b, rest, &x, &d);
        assert!(alpha > 0.0 && alpha < 1.0, "α = {alpha}");
        for k in 0..=200 {
            let t = alpha * Real::from(k) / 200.0;
            let xt: Vec<Point3> = x.iter().zip(&d).map(|(p, v)| p + v * t).collect();
            for i in 0..x.len() {
                assert!(
                    s.ratio(&xt, i) >= 0.25 * s.ratio(&x, i) * (1.0 - 1e-12),
                    "vertex {i} at {t}"
                );
            }
        }
        let small: Vec<Vec3> = d.iter().map(|v| v * 1e-3).collect();
        assert_eq!(max_step(&jet, &b, rest, &x, &small), 1.0);
    }
}
