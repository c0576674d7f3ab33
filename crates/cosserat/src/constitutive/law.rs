//! The pointwise constitutive law written once over a lane type [`Simd`] (`f64` for one
//! vertex, four lanes for the step's fused sweep): strains (eq 17), the isotropic tensor C
//! (eq 19), the resultants N′ and M (eq 27, convention (E)), the membrane resultant N (eq 28)
//! and the stored energy density W by term. Every user of the law calls these functions: the
//! variational sweep and its on-request per-vertex values, the paper's scheme, and the public
//! scalar API of [`crate::constitutive`]. Only `+ − ×` are used, in one order, so every lane is
//! bitwise the scalar law.
//!
//! Layout: a symmetric 2×2 tensor is its three independent entries `[x_00, x_01, x_11]`;
//! covariant inputs (a_αβ, b_αβ, A_αβ, B_αβ, ε_αβ, κ_αβ), contravariant outputs (A^αβ, N′^αβ,
//! M^αβ). The non-symmetric N^αβ is `[N^00, N^01, N^10, N^11]` (first index = component).

use crate::geometry::RestVertex;
use crate::material::CosseratMaterial;
use crate::simd::{Batch4, Simd};

/// The rest values the law reads at a vertex: A_αβ (covariant), A^αβ (contravariant), B_αβ
/// (covariant, 1/m), entries 00, 01, 11.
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

impl Moduli {
    /// ζ, ξ, φ of `material`.
    #[inline]
    pub(crate) fn of(material: &CosseratMaterial) -> Self {
        Self {
            zeta: material.stretch,
            xi: material.bend,
            phi: material.coupling,
        }
    }
}

/// The law's values at one vertex (per lane).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Law<V> {
    /// ε_αβ = ½(a_αβ − A_αβ) (eq 17), covariant, dimensionless.
    pub e: [V; 3],
    /// κ_αβ = −(b_αβ − B_αβ) (eq 17), covariant, 1/m.
    pub k: [V; 3],
    /// C[κ] (eq 19), contravariant, 1/m (the variational scheme's N′ = φ C[κ] reuses it).
    pub ck: [V; 3],
    /// N′^αβ = ζ C[ε] + φ C[κ] (eq 27), contravariant, N/m.
    pub nn: [V; 3],
    /// M^αβ = ξ C[κ] + φ C[ε] (eq 27), contravariant, N.
    pub mm: [V; 3],
    /// N^αβ = N′^αβ − b^α_γ M^γβ (eq 28), not symmetric: `[N^00, N^01, N^10, N^11]`.
    pub membrane: [V; 4],
    /// W per unit rest area by term (J/m²): `[½ζ C(ε, ε), ½ξ C(κ, κ), φ C(ε, κ)]`.
    pub density: [V; 3],
}

/// The law (eqs 17, 19, 27, 28; energy of convention (E)) at a vertex with current metric
/// a_αβ = `a` (covariant), its inverse a^αβ = `au` (contravariant), current curvature
/// b_αβ = `b` (covariant, 1/m; b = a_3 · r_,αβ) and rest values `r`.
#[inline(always)]
pub(crate) fn law<V: Simd>(m: Moduli, a: &[V; 3], au: &[V; 3], b: &[V; 3], r: &RestV<V>) -> Law<V> {
    let half = V::splat(0.5);
    let e = [
        half * (a[0] - r.a[0]),
        half * (a[1] - r.a[1]),
        half * (a[2] - r.a[2]),
    ];
    let k = [-(b[0] - r.b[0]), -(b[1] - r.b[1]), -(b[2] - r.b[2])];
    let (ce, ck) = (c_apply(&r.ai, &e), c_apply(&r.ai, &k));
    let (nn, mm) = resultants(m, &ce, &ck);
    Law {
        e,
        k,
        ck,
        nn,
        mm,
        membrane: membrane(au, b, &nn, &mm),
        density: densities(m, &e, &k, &ce, &ck),
    }
}

/// N′^αβ = ζ C[ε] + φ C[κ] (N/m) and M^αβ = ξ C[κ] + φ C[ε] (N) (eq 27, convention (E)) from
/// `ce` = C[ε] and `ck` = C[κ] (contravariant entries 00, 01, 11).
#[inline(always)]
pub(crate) fn resultants<V: Simd>(m: Moduli, ce: &[V; 3], ck: &[V; 3]) -> ([V; 3], [V; 3]) {
    let (zeta, xi, phi) = (V::splat(m.zeta), V::splat(m.xi), V::splat(m.phi));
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
    (nn, mm)
}

/// W per unit rest area by term (J/m², convention (E)): `[½ζ ε:C[ε], ½ξ κ:C[κ], φ ε:C[κ]]`
/// from the strains `e` = ε_αβ, `k` = κ_αβ and `ce` = C[ε], `ck` = C[κ].
#[inline(always)]
pub(crate) fn densities<V: Simd>(
    m: Moduli,
    e: &[V; 3],
    k: &[V; 3],
    ce: &[V; 3],
    ck: &[V; 3],
) -> [V; 3] {
    let (zeta, xi, phi) = (V::splat(m.zeta), V::splat(m.xi), V::splat(m.phi));
    let half = V::splat(0.5);
    [
        half * zeta * contract(e, ce),
        half * xi * contract(k, ck),
        phi * contract(e, ck),
    ]
}

/// N^αβ = N′^αβ − b^α_γ M^γβ (eq 28, spec D5) with b^α_γ = a^αδ b_δγ raised by the **current**
/// inverse metric `au`; `b` = b_αβ, `nn` = N′^αβ, `mm` = M^αβ (symmetric entries). Output
/// `[N^00, N^01, N^10, N^11]`, N/m, first index = component along a_α.
#[inline(always)]
pub(crate) fn membrane<V: Simd>(au: &[V; 3], b: &[V; 3], nn: &[V; 3], mm: &[V; 3]) -> [V; 4] {
    let bx = [
        au[0] * b[0] + au[1] * b[1],
        au[0] * b[1] + au[1] * b[2],
        au[1] * b[0] + au[2] * b[1],
        au[1] * b[1] + au[2] * b[2],
    ];
    [
        nn[0] - (bx[0] * mm[0] + bx[1] * mm[1]),
        nn[1] - (bx[0] * mm[1] + bx[1] * mm[2]),
        nn[1] - (bx[2] * mm[0] + bx[3] * mm[1]),
        nn[2] - (bx[2] * mm[1] + bx[3] * mm[2]),
    ]
}

/// C[X] = tr(A⁻¹X) A⁻¹ + 2 A⁻¹ X A⁻¹ (eq 19) for symmetric X, with `ai` = A^αβ; entries 00,
/// 01, 11 in and out (contravariant out for covariant X; units of X).
#[inline(always)]
pub(crate) fn c_apply<V: Simd>(ai: &[V; 3], x: &[V; 3]) -> [V; 3] {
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

/// X : Y = X_00 Y^00 + 2 X_01 Y^01 + X_11 Y^11 for symmetric X (covariant), Y (contravariant),
/// entries 00, 01, 11.
#[inline(always)]
pub(crate) fn contract<V: Simd>(x: &[V; 3], y: &[V; 3]) -> V {
    x[0] * y[0] + V::splat(2.0) * (x[1] * y[1]) + x[2] * y[2]
}

impl<V: Batch4> RestV<V> {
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

impl RestV<f64> {
    /// A_αβ, A^αβ, B_αβ of a rest vertex (upper triangles: the rest tensors are symmetric).
    pub(crate) fn from_rest(r: &RestVertex) -> Self {
        use crate::geometry::jet::entries;
        Self {
            a: entries(&r.metric.lower.0),
            ai: entries(&r.metric.upper.0),
            b: entries(&r.curvature.0),
        }
    }
}
