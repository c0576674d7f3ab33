//! The variational scheme's per-vertex kernel, written once over a lane type [`Simd`]: from the
//! jet geometry ([`crate::geometry::jet`]) and the constitutive law ([`crate::constitutive`]) to
//! the generalized stresses H_k that the sweep scatters into the nodal forces
//! ([`variational_stress`]). Instantiated for one vertex (`f64`: the on-request per-vertex values
//! and the two-call path) and for four vertices per SIMD register (the step's fused sweep), with
//! the same operations in the same order, so the lanes are bitwise the scalar kernel.

use crate::constitutive::law::{law, Law, RestV, Tensors};
use crate::geometry::jet::{dot, JetGeom};
use crate::simd::Simd;

/// The variational kernel's outputs for one vertex (per lane).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StressV<V> {
    /// Strains, N′, M, N and the energy densities (the vertex estimate; the step's stretching
    /// energy is the faces').
    pub law: Law<V>,
    /// Generalized stresses H_k = A_i G_k in three four-lane rows:
    /// `[[H_0, s_2], [H_1, s_3], [a_3, s_4]]`, H_k = s_k a_3 (k ≥ 2).
    pub h: [[V; 4]; 3],
}

/// The law (eq 17, 27, 28) and the generalized stresses H_k(i) = A_i G_k(i) of the variational
/// scheme, with ∂W_i/∂r_j = Σ_k G_k w_ijk:
/// `H = A_i [P_0 + a_3 m_0, P_1 + a_3 m_1, −M^00 a_3, −(M^01 + M^10) a_3, −M^11 a_3]`,
/// P_β = N′^αβ a_α with N′ = Θ[κ] (the vertex energy's part; φ C[κ] for the paper's law),
/// m_γ = M^αβ Γ^γ_αβ = a^γδ a_δ · (M^αβ r_,αβ); `area` is the rest area A_i (m²), H in N
/// (k < 2) and N·m; `ax` the material axes of the law ([`Tensors::resultants`]). With
/// `stretch` (the jet membrane, [`crate::forces::Membrane::Jet`]) the vertex energy also holds
/// the stretching ½Φ(ε, ε) of the law `m` (whose Φ is then the vertices' share), and
/// N′ = Φ[ε] + Θ[κ].
#[inline(always)]
pub(crate) fn variational_stress<T: Tensors, V: Simd>(
    m: T,
    g: &JetGeom<V>,
    r: &RestV<V>,
    ax: &[V; 4],
    area: V,
    stretch: bool,
) -> StressV<V> {
    let law = law(m, &g.a, &g.au, &g.b, r, ax);
    let two = V::splat(2.0);
    let (mm, au) = (&law.mm, &g.au);
    // ∂W_i/∂ε_i of the vertex energy ½Ψ(κ,κ) + Θ(ε,κ) (+ ½Φ(ε,ε) with `stretch`):
    // N′ = Θ[κ] (+ Φ[ε]); P_β = N′^αβ a_α.
    let ne = if stretch { law.nn } else { law.nv };
    let ([t0, t1], a3, hv) = (&g.t, &g.n, &g.h);
    let mm01 = two * mm[1];
    let q = [
        hv[0][0] * mm[0] + hv[1][0] * mm01 + hv[2][0] * mm[2],
        hv[0][1] * mm[0] + hv[1][1] * mm01 + hv[2][1] * mm[2],
        hv[0][2] * mm[0] + hv[1][2] * mm01 + hv[2][2] * mm[2],
    ];
    let (q0, q1) = (dot(t0, &q), dot(t1, &q));
    let mg = [au[0] * q0 + au[1] * q1, au[1] * q0 + au[2] * q1];
    let h = [
        [
            ((t0[0] * ne[0] + t1[0] * ne[1]) + a3[0] * mg[0]) * area,
            ((t0[1] * ne[0] + t1[1] * ne[1]) + a3[1] * mg[0]) * area,
            ((t0[2] * ne[0] + t1[2] * ne[1]) + a3[2] * mg[0]) * area,
            -mm[0] * area,
        ],
        [
            ((t0[0] * ne[1] + t1[0] * ne[2]) + a3[0] * mg[1]) * area,
            ((t0[1] * ne[1] + t1[1] * ne[2]) + a3[1] * mg[1]) * area,
            ((t0[2] * ne[1] + t1[2] * ne[2]) + a3[2] * mg[1]) * area,
            -mm01 * area,
        ],
        [a3[0], a3[1], a3[2], -mm[2] * area],
    ];
    StressV { law, h }
}

impl<V: Simd> StressV<V> {
    /// Lane `l` as a scalar result.
    #[cfg(test)]
    pub(crate) fn lane(&self, l: usize) -> StressV<f64> {
        StressV {
            law: self.law.lane(l),
            h: self.h.map(|r| r.map(|c| c.lane(l))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constitutive::law::Moduli;
    use crate::geometry::jet::jet_geometry;
    use crate::simd::{Batch4, P4};

    /// Deterministic pseudo-random inputs in [−1, 1).
    fn inputs(seed: u64) -> impl FnMut() -> f64 {
        let mut x = seed;
        move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// Four vertices' sums and rest values; lane 2 is made degenerate (parallel tangents).
    #[allow(clippy::type_complexity)]
    fn batch() -> ([[[f64; 4]; 3]; 5], [[[f64; 4]; 3]; 3], [f64; 4]) {
        let mut r = inputs(7);
        let mut d = [[[0.0; 4]; 3]; 5];
        for q in d.iter_mut() {
            for c in q.iter_mut() {
                for l in c.iter_mut() {
                    *l = r();
                }
            }
        }
        for c in 0..3 {
            d[1][c][2] = 2.0 * d[0][c][2];
        }
        let mut rest = [[[0.0; 4]; 3]; 3];
        for (k, t) in rest.iter_mut().enumerate() {
            for (c, e) in t.iter_mut().enumerate() {
                for l in e.iter_mut() {
                    // A and A⁻¹ positive-ish on the diagonal; B anything.
                    *l = r() + if k < 2 && c != 1 { 2.0 } else { 0.0 };
                }
            }
        }
        let area = [0.3, 0.7, 1.1, 0.05];
        (d, rest, area)
    }

    fn scalar(
        d: &[[[f64; 4]; 3]; 5],
        rest: &[[[f64; 4]; 3]; 3],
        area: &[f64; 4],
        l: usize,
        stretch: bool,
    ) -> (JetGeom<f64>, StressV<f64>) {
        let m = Moduli {
            zeta: 3.0,
            xi: 0.01,
            phi: 0.02,
        };
        let g = jet_geometry::<f64>(&d.map(|q| q.map(|c| c[l])));
        let r = RestV {
            a: rest[0].map(|c| c[l]),
            ai: rest[1].map(|c| c[l]),
            b: rest[2].map(|c| c[l]),
        };
        let s = variational_stress(m, &g, &r, &[0.0; 4], area[l], stretch);
        (g, s)
    }

    fn lanes<V: Batch4>(
        d: &[[[f64; 4]; 3]; 5],
        rest: &[[[f64; 4]; 3]; 3],
        area: &[f64; 4],
        stretch: bool,
    ) -> (JetGeom<V>, StressV<V>) {
        let m = Moduli {
            zeta: 3.0,
            xi: 0.01,
            phi: 0.02,
        };
        let g = jet_geometry::<V>(&d.map(|q| q.map(V::from_lanes)));
        let r = RestV {
            a: rest[0].map(V::from_lanes),
            ai: rest[1].map(V::from_lanes),
            b: rest[2].map(V::from_lanes),
        };
        let s = variational_stress(
            m,
            &g,
            &r,
            &[V::splat(0.0); 4],
            V::from_lanes(*area),
            stretch,
        );
        (g, s)
    }

    /// Every output as bits, NaNs (the degenerate lane) as one canonical NaN: IEEE leaves the
    /// sign and payload of a NaN result unspecified.
    fn bits(g: &JetGeom<f64>, s: &StressV<f64>) -> Vec<u64> {
        let mut v: Vec<f64> = Vec::new();
        v.extend(g.t.iter().flatten());
        v.extend(&g.n);
        v.extend(&g.a);
        v.extend(&g.au);
        v.push(g.det);
        v.extend(&g.b);
        v.extend(g.h.iter().flatten());
        v.extend(&s.law.e);
        v.extend(&s.law.k);
        v.extend(&s.law.nn);
        v.extend(&s.law.mm);
        v.extend(&s.law.membrane);
        v.extend(&s.law.density);
        v.extend(s.h.iter().flatten());
        v.iter()
            .map(|x| if x.is_nan() { f64::NAN } else { *x }.to_bits())
            .collect()
    }

    fn check<V: Batch4>(batch: &(JetGeom<V>, StressV<V>), stretch: bool) {
        let (d, rest, area) = self::batch();
        for l in 0..4 {
            let (g, s) = scalar(&d, &rest, &area, l, stretch);
            assert_eq!(
                bits(&g, &s),
                bits(&batch.0.lane(l), &batch.1.lane(l)),
                "lane {l}"
            );
        }
        // The degenerate lane has NaN a^αβ and normal; the others are finite.
        assert!(batch.0.lane(2).au[0].is_nan() && batch.0.lane(2).n[0].is_nan());
        assert!(batch.0.lane(0).au.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn four_lane_batches_equal_the_scalar_kernel_bitwise() {
        let (d, rest, area) = batch();
        // The default vertex energy, and with the jet membrane's stretching.
        for stretch in [false, true] {
            check(&lanes::<P4>(&d, &rest, &area, stretch), stretch);
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_batches_equal_the_scalar_kernel_bitwise() {
        #[target_feature(enable = "avx,fma")]
        unsafe fn run() {
            let (d, rest, area) = batch();
            for stretch in [false, true] {
                check(
                    &lanes::<crate::simd::A4>(&d, &rest, &area, stretch),
                    stretch,
                );
            }
        }
        if crate::parallel::has_avx() {
            // SAFETY: AVX and FMA were detected.
            unsafe { run() };
        }
    }
}
