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
//! run ends with "surface collapsed" (measured before this term: corner-hang-denim at step
//! 28, curtain-push with friction between layers at t = 1.38 s; and the contact scenes that ran
//! to the end had vertices at a/A = 4e-7 (drape-sphere) to 1.5e-4 (tablecloth) — folded cells
//! whose curvature was meaningless).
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
//! 180° folded flat), already a fold that the jet resolves poorly. The term is exactly zero —
//! not added at all — while every vertex has ρ ≥ ρ₀, so every state that a mesh resolves (all
//! verified results: plates,
//! patch tests, wrinkles, the paper's scenes, the Cusick drape at 30 rings with min ρ = 0.62)
//! is bitwise unchanged. Its gradient, through ∂det a/∂a_0 = 2(a_11 a_0 − a_01 a_1) and
//! ∂det a/∂a_1 = 2(a_00 a_1 − a_01 a_0), enters the generalized stresses H_0, H_1 of the
//! variational sweep; the positive part of its Hessian in (a_0, a_1) enters
//! [`super::hessian::Hessian`]; `max_step` bounds Newton's line search so that no cell can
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

    /// The barrier's Hessian with respect to (a_0, a_1) of a vertex (arguments as for
    /// [`Self::vertex`], where [`Self::acts`] holds): 6×6, rows/columns 3α + k (tangent α,
    /// Cartesian k), N/m × (chart length)²,
    /// `k A [g″/(det A)² ∂D ∂Dᵀ + g′/det A ∂²D]` with D = det a = |a_0|²|a_1|² − (a_0·a_1)²,
    /// ∂²D/∂a_0² = 2(|a_1|² I − a_1 a_1ᵀ), ∂²D/∂a_1² = 2(|a_0|² I − a_0 a_0ᵀ) and
    /// ∂²D/∂a_0∂a_1 = 2(2 a_0 a_1ᵀ − a_1 a_0ᵀ − (a_0·a_1) I). With `project`, its positive
    /// part (negative eigenvalues set to zero), the block the Newton model K̃ uses (PSD).
    pub(crate) fn hessian(
        &self,
        area: Real,
        rest_det: Real,
        t: &[Vec3; 2],
        project: bool,
    ) -> [[Real; 6]; 6] {
        use nalgebra::{Matrix3, Matrix6};
        let (a0, a1) = (t[0], t[1]);
        let (m00, m01, m11) = (a0.dot(&a0), a0.dot(&a1), a1.dot(&a1));
        let rho = (m00 * m11 - m01 * m01) / rest_det;
        let (_, dg, ddg) = self.g(rho);
        let grad = [(a0 * m11 - a1 * m01) * 2.0, (a1 * m00 - a0 * m01) * 2.0];
        let id = Matrix3::identity();
        let second = [
            [
                (id * m11 - a1 * a1.transpose()) * 2.0,
                (a0 * a1.transpose() * 2.0 - a1 * a0.transpose() - id * m01) * 2.0,
            ],
            [
                (a1 * a0.transpose() * 2.0 - a0 * a1.transpose() - id * m01) * 2.0,
                (id * m00 - a0 * a0.transpose()) * 2.0,
            ],
        ];
        let (c1, c2) = (
            self.stiffness * area * ddg / (rest_det * rest_det),
            self.stiffness * area * dg / rest_det,
        );
        // Entry by entry: the same sums written as four 3×3 block copies through nalgebra's
        // `fixed_view_mut` gave a wrong (4, 3) entry in release builds only (opt-level 3;
        // right at opt-level 2, and right again with a print of the matrix added), which the
        // finite-difference test below caught once CI ran the unit tests in release too.
        let mut h = Matrix6::from_fn(|r, c| {
            let (x, y) = (r / 3, c / 3);
            let (i, j) = (r % 3, c % 3);
            grad[x][i] * grad[y][j] * c1 + second[x][y][(i, j)] * c2
        });
        if project {
            let e = nalgebra::SymmetricEigen::new(h);
            let d = e.eigenvalues.map(|l| l.max(0.0));
            h = e.eigenvectors * Matrix6::from_diagonal(&d) * e.eigenvectors.transpose();
        }
        std::array::from_fn(|r| std::array::from_fn(|c| h[(r, c)]))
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
/// c(α) = a_0 × a_1 = c_0 + α c_1 + α² c_2 (c_1 = a_0 × d_1 + d_0 × a_1, c_2 = d_0 × d_1), and
/// p(α) = |c(α)|² is a quartic. A vertex is not capped when it cannot reach ρ₀ on [0, 1]
/// (|c_0| − |c_1| − |c_2| ≥ √(ρ₀ det A)) or cannot lose half of |c_0| (|c_1| + |c_2| ≤ ½|c_0|).
/// Otherwise its cap is the first α where p reaches p(0)/4, approached from below: from the
/// safe α where |c_1| α + |c_2| α² = ½|c_0|, by conservative advancement with the bound
/// L = 2(|c_0| + |c_1| + |c_2|)(|c_1| + 2|c_2|) ≥ |p′| on [0, 1] (each advance (p − p(0)/4)/L
/// cannot pass the crossing); at most 64 advances, so the cap is always safe, and within a few
/// per cent of the crossing where it converges. `rest_det` per vertex (det A).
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
        let c0v = a[0].cross(&a[1]);
        let c1v = a[0].cross(&s[1]) + s[0].cross(&a[1]);
        let c2v = s[0].cross(&s[1]);
        let (c0, c1, c2) = (c0v.norm(), c1v.norm(), c2v.norm());
        let floor = (barrier.threshold * rest_det(i)).sqrt();
        if !(c0 - c1 - c2 < floor) || !(c0 > 0.0) || c1 + c2 <= 0.5 * c0 {
            continue;
        }
        // The safe start: the positive root of c_2 α² + c_1 α − c_0/2 = 0.
        let half = 0.5 * c0;
        let mut t = if c2 > 0.0 {
            2.0 * half / (c1 + (c1 * c1 + 4.0 * c2 * half).sqrt())
        } else {
            half / c1
        };
        let target = 0.25 * c0 * c0;
        let lipschitz = 2.0 * (c0 + c1 + c2) * (c1 + 2.0 * c2);
        for _ in 0..64 {
            if t >= alpha {
                break;
            }
            let q = (c0v + c1v * t + c2v * (t * t)).norm_squared() - target;
            if !(q > 0.01 * target) {
                break;
            }
            t += q / lipschitz;
        }
        alpha = alpha.min(t);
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

    /// The barrier's Hessian in (a_0, a_1) is the derivative of its gradient (central
    /// differences of [`ActiveBarrier::vertex`]) at a generic folded cell (ρ ≈ 0.06, a_0 and
    /// a_1 neither orthogonal nor of equal length); it is indefinite there (the ∂²D term), and
    /// its projection is PSD, equal to it on its positive eigenvectors.
    #[test]
    fn the_barrier_hessian_is_the_derivative_of_its_gradient() {
        let b = ActiveBarrier::new(&FoldBarrier::default(), 2.0);
        let (area, rest_det) = (0.3, 1.7);
        let t = [Vec3::new(1.1, 0.2, -0.3), Vec3::new(0.9, 0.5, -0.1)];
        let m = |t: &[Vec3; 2]| {
            let (a, c) = (t[0].dot(&t[0]), t[1].dot(&t[1]));
            [a, t[0].dot(&t[1]), c]
        };
        let rho = {
            let a = m(&t);
            (a[0] * a[2] - a[1] * a[1]) / rest_det
        };
        assert!(b.acts(rho) && rho > 0.01, "ρ = {rho}");
        let grad = |t: &[Vec3; 2]| -> [Real; 6] {
            let arr = t.map(|v| [v.x, v.y, v.z]);
            let (_, g) = b.vertex(area, rest_det, &arr, &m(t));
            std::array::from_fn(|r| g[r / 3][r % 3])
        };
        let exact = b.hessian(area, rest_det, &t, false);
        let h = 1e-6;
        let scale = exact
            .iter()
            .flatten()
            .fold(0.0, |s: Real, x| s.max(x.abs()));
        for c in 0..6 {
            let (mut tp, mut tm) = (t, t);
            tp[c / 3][c % 3] += h;
            tm[c / 3][c % 3] -= h;
            let (gp, gm) = (grad(&tp), grad(&tm));
            for r in 0..6 {
                let fd = (gp[r] - gm[r]) / (2.0 * h);
                assert!(
                    (fd - exact[r][c]).abs() <= 1e-6 * scale,
                    "({r}, {c}): {fd} vs {}",
                    exact[r][c]
                );
            }
        }
        let e = nalgebra::SymmetricEigen::new(nalgebra::Matrix6::from_fn(|r, c| exact[r][c]));
        assert!(
            e.eigenvalues.min() < -1e-6 * scale,
            "indefinite: {}",
            e.eigenvalues
        );
        let p = nalgebra::Matrix6::from_fn(|r, c| b.hessian(area, rest_det, &t, true)[r][c]);
        let ep = nalgebra::SymmetricEigen::new(p);
        assert!(ep.eigenvalues.min() >= -1e-12 * scale);
        for k in 0..6 {
            let v = e.eigenvectors.column(k);
            let want = v * e.eigenvalues[k].max(0.0);
            assert!((p * v - want).norm() <= 1e-10 * scale);
        }
    }

    /// An 8×8 unit sheet folded along x = 1/2 by the bend angle `angle` (the half x > 1/2
    /// rotated about that line), the paper's moduli scaled so that both terms matter.
    pub(crate) struct Folded {
        pub reference: ReferenceGeometry,
        pub material: CosseratMaterial,
        pub forces: InternalForces,
        pub x: Vec<Point3>,
    }

    /// A flat n×n unit sheet at rest, its chart `chart(p)` of each rest point, the paper's
    /// law with ζ = 1, ξ = 1e-2 (its evaluator prepared); `x` = the rest positions.
    pub(crate) fn flat_sheet(n: usize, chart: impl Fn(&Point3) -> Vec2) -> Folded {
        let g = crate::mesh::build::paper_grid(n, Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0));
        let topo = MeshTopology::from_faces(g.positions.len(), &g.faces).unwrap();
        let rest: Vec<Point3> = g
            .positions
            .iter()
            .map(|p| Point3::new(p.x, p.y, 0.0))
            .collect();
        let uv: Vec<Vec2> = rest.iter().map(chart).collect();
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
        Folded {
            reference,
            material,
            forces,
            x: rest,
        }
    }

    pub(crate) fn folded(angle: Real) -> Folded {
        let mut sheet = flat_sheet(8, |p| Vec2::new(p.x, p.y));
        let (c, s) = (angle.cos(), angle.sin());
        let mut rng = crate::rng::SplitMix64(11);
        sheet.x = sheet
            .x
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
        sheet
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
    /// (rotating the folded half on by 60°, through 180°) is capped; along the capped segment
    /// no cell's ratio falls below a quarter of its start (sampled finely), and some cell comes
    /// within 30 % of that bound (the cap is near the crossing, not far before it); a small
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
        let mut lowest: Real = 1.0;
        for k in 0..=200 {
            let t = alpha * Real::from(k) / 200.0;
            let xt: Vec<Point3> = x.iter().zip(&d).map(|(p, v)| p + v * t).collect();
            for i in 0..x.len() {
                lowest = lowest.min(s.ratio(&xt, i) / s.ratio(&x, i));
                assert!(
                    s.ratio(&xt, i) >= 0.25 * s.ratio(&x, i) * (1.0 - 1e-12),
                    "vertex {i} at {t}"
                );
            }
        }
        // Not much more cautious than it must be: some cell gets within 30 % of the bound.
        assert!(lowest < 0.3, "lowest ratio along the capped step: {lowest}");
        let small: Vec<Vec3> = d.iter().map(|v| v * 1e-3).collect();
        assert_eq!(max_step(&jet, &b, rest, &x, &small), 1.0);
    }
}
