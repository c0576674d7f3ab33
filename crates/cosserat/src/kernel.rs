//! The per-vertex kernels of the default scheme, written once over a lane type [`Simd`]:
//! the jet geometry from the stencil sums ([`jet_geometry`]) and the strains, stresses,
//! energy densities and generalized stresses of the variational scheme
//! ([`variational_stress`]).
//!
//! Instantiated for one vertex (`f64`: [`crate::geometry::jet_at`], `Estimator::update`,
//! `InternalForces::compute`, and the on-demand per-vertex values) and for four vertices at
//! a time in SIMD lanes (the step's fused pass). Only `+ − × ÷ √` are used, in the same order
//! in every instantiation, so the lanes are bitwise equal to the scalar kernel.
//!
//! Layout: a symmetric 2×2 tensor is its three independent entries `[x_00, x_01, x_11]`
//! (the jet estimates make a_αβ, b_αβ, A_αβ, B_αβ and A^αβ exactly symmetric); a 3-vector is
//! `[x, y, z]` in Cartesian components.

use crate::simd::Simd;

/// The jet geometry of one vertex (or of one vertex per lane), spec §3.2–3.4.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JetGeom<V> {
    /// Convected tangents a_0 = r_,0 and a_1 = r_,1 (length per chart length).
    pub t: [[V; 3]; 2],
    /// Unit normal a_3 = a_0 × a_1 / |a_0 × a_1| (eq 13; NaN when the tangents are parallel).
    pub n: [V; 3],
    /// Covariant metric a_αβ = a_α · a_β (eq 7), entries 00, 01, 11.
    pub a: [V; 3],
    /// Contravariant metric a^αβ (closed-form inverse; NaN unless 0 < a < ∞).
    pub au: [V; 3],
    /// a = det a_αβ = a_00 a_11 − a_01².
    pub det: V,
    /// Covariant curvature b_αβ = a_3 · r_,αβ (eq 10), entries 00, 01, 11 (1/m for unit chart
    /// scale; sphere with outward normal: −a_αβ/R).
    pub b: [V; 3],
    /// Second derivatives `[r_,00, r_,01, r_,11]`.
    pub h: [[V; 3]; 3],
}

/// (x_0 y_0 + x_1 y_1) + x_2 y_2.
#[inline(always)]
fn dot<V: Simd>(x: &[V; 3], y: &[V; 3]) -> V {
    (x[0] * y[0] + x[1] * y[1]) + x[2] * y[2]
}

/// The jet geometry (spec §3.2–3.4) from the stencil sums
/// `d = [r_,0, r_,1, r_,00, r_,01, r_,11]` (each a Cartesian 3-vector, per lane).
#[inline(always)]
pub(crate) fn jet_geometry<V: Simd>(d: &[[V; 3]; 5]) -> JetGeom<V> {
    let (t0, t1) = (d[0], d[1]);
    // a_0 × a_1, normalized (0/0 = NaN for parallel tangents).
    let c = [
        t0[1] * t1[2] - t0[2] * t1[1],
        t0[2] * t1[0] - t0[0] * t1[2],
        t0[0] * t1[1] - t0[1] * t1[0],
    ];
    let norm = dot(&c, &c).sqrt();
    let n = [c[0] / norm, c[1] / norm, c[2] / norm];
    let a = [dot(&t0, &t0), dot(&t0, &t1), dot(&t1, &t1)];
    let det = a[0] * a[2] - a[1] * a[1];
    let au = [
        V::nan_unless_positive(det, a[2] / det),
        V::nan_unless_positive(det, -a[1] / det),
        V::nan_unless_positive(det, a[0] / det),
    ];
    let h = [d[2], d[3], d[4]];
    let b = [dot(&n, &h[0]), dot(&n, &h[1]), dot(&n, &h[2])];
    JetGeom {
        t: [t0, t1],
        n,
        a,
        au,
        det,
        b,
        h,
    }
}

/// The rest values the stress kernel reads: A_αβ, A^αβ, B_αβ (entries 00, 01, 11).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RestV<V> {
    /// A_αβ (covariant).
    pub a: [V; 3],
    /// A^αβ (contravariant).
    pub ai: [V; 3],
    /// B_αβ (covariant).
    pub b: [V; 3],
}

/// Material constants of eq 27 (convention E): ζ (N/m), ξ (N·m), φ (N).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Moduli {
    /// ζ, stretching.
    pub zeta: f64,
    /// ξ, bending.
    pub xi: f64,
    /// φ, coupling.
    pub phi: f64,
}

/// The variational kernel's outputs for one vertex (per lane).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StressV<V> {
    /// ε_αβ = ½(a_αβ − A_αβ) (eq 17), covariant, dimensionless.
    pub e: [V; 3],
    /// κ_αβ = −(b_αβ − B_αβ) (eq 17), covariant, 1/m.
    pub k: [V; 3],
    /// N′^αβ = ζ C[ε] + φ C[κ] (eq 27), contravariant, N/m.
    pub nn: [V; 3],
    /// M^αβ = ξ C[κ] + φ C[ε] (eq 27), contravariant, N.
    pub mm: [V; 3],
    /// N^αβ = N′^αβ − b^α_γ M^γβ (eq 28), not symmetric: entries 00, 01, 10, 11 (first index
    /// = component).
    pub membrane: [V; 4],
    /// W per unit rest area by term (J/m²): stretch ½ζ C(ε, ε), bend ½ξ C(κ, κ), coupling
    /// φ C(ε, κ) (the vertex estimate; the step's stretching energy is the faces').
    pub density: [V; 3],
    /// Generalized stresses H_k = A_i G_k in the three four-lane rows of
    /// `forces::Generalized`: `[[H_0, s_2], [H_1, s_3], [a_3, s_4]]`, H_k = s_k a_3 (k ≥ 2).
    pub h: [[V; 4]; 3],
}

/// Strains, stresses, densities (eq 17, 27, 28) and the generalized stresses H_k(i) = A_i G_k(i)
/// of the variational scheme, with ∂W_i/∂r_j = Σ_k G_k w_ijk:
/// `H = A_i [P_0 + a_3 m_0, P_1 + a_3 m_1, −M^00 a_3, −(M^01 + M^10) a_3, −M^11 a_3]`,
/// P_β = N′^αβ a_α with N′ = φ C[κ] (the vertex energy's part), m_γ = M^αβ Γ^γ_αβ =
/// a^γδ a_δ · (M^αβ r_,αβ); `area` is the rest area A_i (m²).
/// Every tensor is handled as its three independent entries ([`c_apply`], [`contract`]).
#[inline(always)]
pub(crate) fn variational_stress<V: Simd>(
    m: Moduli,
    g: &JetGeom<V>,
    r: &RestV<V>,
    area: V,
) -> StressV<V> {
    let (zeta, xi, phi) = (V::splat(m.zeta), V::splat(m.xi), V::splat(m.phi));
    let (half, two) = (V::splat(0.5), V::splat(2.0));
    let e = [
        half * (g.a[0] - r.a[0]),
        half * (g.a[1] - r.a[1]),
        half * (g.a[2] - r.a[2]),
    ];
    let k = [-(g.b[0] - r.b[0]), -(g.b[1] - r.b[1]), -(g.b[2] - r.b[2])];
    let (ce, ck) = (c_apply(&r.ai, &e), c_apply(&r.ai, &k));
    let nn = [
        zeta * ce[0] + phi * ck[0],
        zeta * ce[1] + phi * ck[1],
        zeta * ce[2] + phi * ck[2],
    ];
    let mm = [
        xi * ck[0] + phi * ce[0],
        xi * ck[1] + phi * ce[1],
        xi * ck[2] + phi * ce[2],
    ];
    // b^α_γ = a^αδ b_δγ (current inverse metric), then N = N′ − b^α_γ M^γβ (eq 28).
    let (au, b) = (&g.au, &g.b);
    let bx = [
        au[0] * b[0] + au[1] * b[1],
        au[0] * b[1] + au[1] * b[2],
        au[1] * b[0] + au[2] * b[1],
        au[1] * b[1] + au[2] * b[2],
    ];
    let membrane = [
        nn[0] - (bx[0] * mm[0] + bx[1] * mm[1]),
        nn[1] - (bx[0] * mm[1] + bx[1] * mm[2]),
        nn[1] - (bx[2] * mm[0] + bx[3] * mm[1]),
        nn[2] - (bx[2] * mm[1] + bx[3] * mm[2]),
    ];
    let density = [
        half * zeta * contract(&e, &ce),
        half * xi * contract(&k, &ck),
        phi * contract(&e, &ck),
    ];
    // ∂W_i/∂ε_i of the vertex energy ½ξC(κ,κ) + φC(ε,κ): N′ = φ C[κ]; P_β = N′^αβ a_α.
    let ne = [phi * ck[0], phi * ck[1], phi * ck[2]];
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
    StressV {
        e,
        k,
        nn,
        mm,
        membrane,
        density,
        h,
    }
}

/// C[X] = tr(A⁻¹X) A⁻¹ + 2 A⁻¹ X A⁻¹ (eq 19) for symmetric X, with `ai` = A^αβ; entries 00,
/// 01, 11 in and out (contravariant out for covariant X).
#[inline(always)]
fn c_apply<V: Simd>(ai: &[V; 3], x: &[V; 3]) -> [V; 3] {
    let [i00, i01, i11] = *ai;
    let two = V::splat(2.0);
    let m00 = i00 * x[0] + i01 * x[1];
    let m01 = i00 * x[1] + i01 * x[2];
    let m10 = i01 * x[0] + i11 * x[1];
    let m11 = i01 * x[1] + i11 * x[2];
    let tau = m00 + m11;
    [
        tau * i00 + two * (m00 * i00 + m01 * i01),
        tau * i01 + two * (m00 * i01 + m01 * i11),
        tau * i11 + two * (m10 * i01 + m11 * i11),
    ]
}

/// X : Y = X_00 Y^00 + 2 X_01 Y^01 + X_11 Y^11 for symmetric X, Y (entries 00, 01, 11).
#[inline(always)]
fn contract<V: Simd>(x: &[V; 3], y: &[V; 3]) -> V {
    x[0] * y[0] + V::splat(2.0) * (x[1] * y[1]) + x[2] * y[2]
}

mod convert {
    use super::{JetGeom, RestV, StressV};
    use crate::constitutive::{ConstitutiveStress, EnergyDensity, Strain};
    use crate::forces::VertexStress;
    use crate::geometry::{Frame, Metric, RestVertex, VertexGeometry};
    use crate::math::{Contravariant2, Covariant2, Mat2, Mat3x2, Vec2, Vec3};
    use crate::simd::Simd;

    fn sym(x: &[f64; 3]) -> Mat2 {
        Mat2::new(x[0], x[1], x[1], x[2])
    }
    fn entries(m: &Mat2) -> [f64; 3] {
        [m[(0, 0)], m[(0, 1)], m[(1, 1)]]
    }
    fn vec3(x: &[f64; 3]) -> Vec3 {
        Vec3::new(x[0], x[1], x[2])
    }
    fn arr3(x: &Vec3) -> [f64; 3] {
        [x.x, x.y, x.z]
    }

    impl<V: Simd> JetGeom<V> {
        /// Lane `l` as a scalar geometry.
        #[cfg(test)]
        pub(crate) fn lane(&self, l: usize) -> JetGeom<f64> {
            let v3 = |x: &[V; 3]| x.map(|c| c.lane(l));
            JetGeom {
                t: self.t.map(|x| v3(&x)),
                n: v3(&self.n),
                a: v3(&self.a),
                au: v3(&self.au),
                det: self.det.lane(l),
                b: v3(&self.b),
                h: self.h.map(|x| v3(&x)),
            }
        }
    }

    impl<V: crate::simd::Batch4> JetGeom<V> {
        /// Four scalar geometries in the lanes of one batch.
        #[inline(always)]
        pub(crate) fn from_scalar_lanes(g: &[JetGeom<f64>; 4]) -> Self {
            let v = |f: fn(&JetGeom<f64>) -> f64| {
                V::from_lanes([f(&g[0]), f(&g[1]), f(&g[2]), f(&g[3])])
            };
            JetGeom {
                t: [
                    [v(|g| g.t[0][0]), v(|g| g.t[0][1]), v(|g| g.t[0][2])],
                    [v(|g| g.t[1][0]), v(|g| g.t[1][1]), v(|g| g.t[1][2])],
                ],
                n: [v(|g| g.n[0]), v(|g| g.n[1]), v(|g| g.n[2])],
                a: [v(|g| g.a[0]), v(|g| g.a[1]), v(|g| g.a[2])],
                au: [v(|g| g.au[0]), v(|g| g.au[1]), v(|g| g.au[2])],
                det: v(|g| g.det),
                b: [v(|g| g.b[0]), v(|g| g.b[1]), v(|g| g.b[2])],
                h: [
                    [v(|g| g.h[0][0]), v(|g| g.h[0][1]), v(|g| g.h[0][2])],
                    [v(|g| g.h[1][0]), v(|g| g.h[1][1]), v(|g| g.h[1][2])],
                    [v(|g| g.h[2][0]), v(|g| g.h[2][1]), v(|g| g.h[2][2])],
                ],
            }
        }
    }

    impl<V: crate::simd::Batch4> RestV<V> {
        /// Four scalar rest values in the lanes of one batch.
        #[inline(always)]
        pub(crate) fn from_scalar_lanes(r: &[RestV<f64>; 4]) -> Self {
            macro_rules! l {
                ($f:ident, $c:expr) => {
                    V::from_lanes([r[0].$f[$c], r[1].$f[$c], r[2].$f[$c], r[3].$f[$c]])
                };
            }
            RestV {
                a: [l!(a, 0), l!(a, 1), l!(a, 2)],
                ai: [l!(ai, 0), l!(ai, 1), l!(ai, 2)],
                b: [l!(b, 0), l!(b, 1), l!(b, 2)],
            }
        }
    }

    impl JetGeom<f64> {
        /// As the public per-vertex record (symmetric tensors stored in full).
        pub(crate) fn to_vertex_geometry(self) -> VertexGeometry {
            VertexGeometry {
                frame: Frame {
                    tangents: Mat3x2::from_columns(&[vec3(&self.t[0]), vec3(&self.t[1])]),
                    normal: vec3(&self.n),
                },
                metric: Metric {
                    lower: Covariant2(sym(&self.a)),
                    upper: Contravariant2(sym(&self.au)),
                    det: self.det,
                },
                curvature: Covariant2(sym(&self.b)),
                hessian: self.h.map(|x| vec3(&x)),
            }
        }

        /// From the public per-vertex record of a jet estimate (whose tensors are symmetric).
        pub(crate) fn from_vertex_geometry(g: &VertexGeometry) -> Self {
            let t = &g.frame.tangents;
            Self {
                t: [0, 1].map(|c| [t[(0, c)], t[(1, c)], t[(2, c)]]),
                n: arr3(&g.frame.normal),
                a: entries(&g.metric.lower.0),
                au: entries(&g.metric.upper.0),
                det: g.metric.det,
                b: entries(&g.curvature.0),
                h: g.hessian.map(|x| arr3(&x)),
            }
        }

        /// True when the estimate is degenerate: a ≤ 0 (or NaN), or a non-finite curvature
        /// or normal (as `estimator::is_degenerate`).
        pub(crate) fn is_degenerate(&self) -> bool {
            !(self.det > 0.0
                && self.b.iter().all(|c| c.is_finite())
                && self.n.iter().all(|c| c.is_finite()))
        }
    }

    impl RestV<f64> {
        /// A_αβ, A^αβ, B_αβ of a rest vertex.
        pub(crate) fn from_rest(r: &RestVertex) -> Self {
            Self {
                a: entries(&r.metric.lower.0),
                ai: entries(&r.metric.upper.0),
                b: entries(&r.curvature.0),
            }
        }
    }

    impl<V: Simd> StressV<V> {
        /// Lane `l` as a scalar result.
        #[cfg(test)]
        pub(crate) fn lane(&self, l: usize) -> StressV<f64> {
            let v3 = |x: &[V; 3]| x.map(|c| c.lane(l));
            StressV {
                e: v3(&self.e),
                k: v3(&self.k),
                nn: v3(&self.nn),
                mm: v3(&self.mm),
                membrane: self.membrane.map(|c| c.lane(l)),
                density: v3(&self.density),
                h: self.h.map(|r| r.map(|c| c.lane(l))),
            }
        }
    }

    impl StressV<f64> {
        /// As the public per-vertex record; `stretch_density` replaces the vertex estimate of
        /// the stretching density (the variational scheme displays the faces' energy).
        pub(crate) fn to_vertex_stress(self, stretch_density: f64) -> VertexStress {
            VertexStress {
                strain: Strain {
                    stretch: Covariant2(sym(&self.e)),
                    bend: Covariant2(sym(&self.k)),
                },
                constitutive: ConstitutiveStress {
                    effective_membrane: Contravariant2(sym(&self.nn)),
                    bending: Contravariant2(sym(&self.mm)),
                },
                membrane: Contravariant2(Mat2::new(
                    self.membrane[0],
                    self.membrane[1],
                    self.membrane[2],
                    self.membrane[3],
                )),
                transverse: Vec2::zeros(),
                density: EnergyDensity {
                    stretch: stretch_density,
                    bend: self.density[1],
                    coupling: self.density[2],
                },
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let s = variational_stress(m, &g, &r, area[l]);
        (g, s)
    }

    fn lanes<V: Batch4>(
        d: &[[[f64; 4]; 3]; 5],
        rest: &[[[f64; 4]; 3]; 3],
        area: &[f64; 4],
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
        let s = variational_stress(m, &g, &r, V::from_lanes(*area));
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
        v.extend(&s.e);
        v.extend(&s.k);
        v.extend(&s.nn);
        v.extend(&s.mm);
        v.extend(&s.membrane);
        v.extend(&s.density);
        v.extend(s.h.iter().flatten());
        v.iter()
            .map(|x| if x.is_nan() { f64::NAN } else { *x }.to_bits())
            .collect()
    }

    fn check<V: Batch4>(batch: &(JetGeom<V>, StressV<V>)) {
        let (d, rest, area) = self::batch();
        for l in 0..4 {
            let (g, s) = scalar(&d, &rest, &area, l);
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
        check(&lanes::<P4>(&d, &rest, &area));
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_batches_equal_the_scalar_kernel_bitwise() {
        #[target_feature(enable = "avx,fma")]
        unsafe fn run() {
            let (d, rest, area) = batch();
            check(&lanes::<crate::simd::A4>(&d, &rest, &area));
        }
        if crate::parallel::has_avx() {
            // SAFETY: AVX and FMA were detected.
            unsafe { run() };
        }
    }
}
