//! The pointwise constitutive law written once over a lane type [`Simd`] (`f64` for one
//! vertex, four lanes for the step's fused sweep) and generic over the tensors ([`Tensors`]:
//! the paper's isotropic C of eq 19 scaled by ζ, ξ, φ ([`Moduli`]), or general orthotropic
//! frame tensors ([`General`], which include the isotropic C_ν of any Poisson ratio)): strains
//! (eq 17), the resultants N′ and M (eq 27, convention (E)), the membrane resultant N (eq 28)
//! and the stored energy density W by term. Every user of the law calls these functions: the
//! variational sweep and its on-request per-vertex values, the paper's scheme, and the public
//! scalar API of [`crate::constitutive`]. Only `+ − ×` are used, in one order, so every lane is
//! bitwise the scalar law.
//!
//! Layout: a symmetric 2×2 tensor is its three independent entries `[x_00, x_01, x_11]`;
//! covariant inputs (a_αβ, b_αβ, A_αβ, B_αβ, ε_αβ, κ_αβ), contravariant outputs (A^αβ, N′^αβ,
//! M^αβ). The non-symmetric N^αβ is `[N^00, N^01, N^10, N^11]` (first index = component).

use crate::geometry::RestVertex;
use crate::material::{CosseratMaterial, FrameTensor};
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
    /// Θ[κ]: the coupling part of N′ (φ C[κ] for the paper's law), contravariant, N/m; the
    /// variational scheme's vertex energy has N′ = ∂W_i/∂ε = Θ[κ].
    pub nv: [V; 3],
    /// N′^αβ = ζ C[ε] + φ C[κ] (eq 27), contravariant, N/m.
    pub nn: [V; 3],
    /// M^αβ = ξ C[κ] + φ C[ε] (eq 27), contravariant, N.
    pub mm: [V; 3],
    /// N^αβ = N′^αβ − b^α_γ M^γβ (eq 28), not symmetric: `[N^00, N^01, N^10, N^11]`.
    pub membrane: [V; 4],
    /// W per unit rest area by term (J/m²): `[½ζ C(ε, ε), ½ξ C(κ, κ), φ C(ε, κ)]`.
    pub density: [V; 3],
}

/// What a [`Tensors`] gives from the strains at one point: N′^αβ (N/m), M^αβ (N), Θ[κ] (N/m),
/// all contravariant `[x^00, x^01, x^11]`, and W by term (J/m²):
/// `[½Φ(ε, ε), ½Ψ(κ, κ), Θ(ε, κ)]`.
pub(crate) struct Resultants<V> {
    pub nn: [V; 3],
    pub mm: [V; 3],
    pub nv: [V; 3],
    pub density: [V; 3],
}

/// The three elastic tensors Φ, Ψ, Θ of the law at a point.
pub(crate) trait Tensors: Copy + Send + Sync {
    /// Whether the law reads the material axes (`ax` of [`Tensors::resultants`]); the
    /// paper's isotropic law does not, and the sweep then does not gather them.
    const AXES: bool;

    /// N′ = Φ[ε] + Θ[κ], M = Ψ[κ] + Θ[ε], Θ[κ] and the densities from the covariant strains
    /// `e` = ε_αβ, `k` = κ_αβ at rest `r`; `ax` = `[d^0, d^1, e^0, e^1]` are the contravariant
    /// chart components of the rest-orthonormal warp and weft axes (read only if
    /// [`Tensors::AXES`]).
    fn resultants<V: Simd>(
        &self,
        r: &RestV<V>,
        ax: &[V; 4],
        e: &[V; 3],
        k: &[V; 3],
    ) -> Resultants<V>;

    /// The P1 face's stretching (spec §5.4(d)): from the Green strain `e` = ε (`[ε_00, ε_01,
    /// ε_11]`, dimensionless) in the face's orthonormal rest frame (rest metric = identity),
    /// the second Piola stress S = Φ[ε] (`[S_00, S_01, S_11]`, N/m) and the energy density
    /// ½ ε:Φ[ε] (J/m²); `ax` = `[cos θ, sin θ, −sin θ, cos θ]`, the warp and weft in that frame
    /// (read only if [`Tensors::AXES`]).
    fn face_stretch<V: Simd>(&self, e: &[V; 3], ax: &[V; 4]) -> ([V; 3], V);

    /// The same tensors with the stretching tensor Φ scaled by `s` (Ψ and Θ unchanged): the
    /// shares of Φ that the jet membrane ([`crate::forces::Membrane::Jet`]) gives the vertex
    /// strains and the P1 faces.
    fn with_stretch_scaled(&self, s: f64) -> Self;
}

impl Tensors for Moduli {
    const AXES: bool = false;

    /// The paper's law: C[·] of eq 19 from A^αβ, then eq 27 (the arithmetic of the original
    /// code, bitwise).
    #[inline(always)]
    fn resultants<V: Simd>(
        &self,
        r: &RestV<V>,
        _ax: &[V; 4],
        e: &[V; 3],
        k: &[V; 3],
    ) -> Resultants<V> {
        let (ce, ck) = (c_apply(&r.ai, e), c_apply(&r.ai, k));
        let (nn, mm) = resultants(*self, &ce, &ck);
        let phi = V::splat(self.phi);
        Resultants {
            nn,
            mm,
            nv: [phi * ck[0], phi * ck[1], phi * ck[2]],
            density: densities(*self, e, k, &ce, &ck),
        }
    }

    /// S = ζ(tr ε I + 2ε), W = ½ζ(tr² ε + 2|ε|²) (the original arithmetic, bitwise).
    #[inline(always)]
    fn face_stretch<V: Simd>(&self, e: &[V; 3], _ax: &[V; 4]) -> ([V; 3], V) {
        let (half, two, z) = (V::splat(0.5), V::splat(2.0), V::splat(self.zeta));
        let [e00, e01, e11] = *e;
        let tr = e00 + e11;
        let (s00, s01, s11) = (z * (tr + two * e00), z * (two * e01), z * (tr + two * e11));
        let w = half * z * (tr * tr + two * (e00 * e00 + two * (e01 * e01) + e11 * e11));
        ([s00, s01, s11], w)
    }

    fn with_stretch_scaled(&self, s: f64) -> Self {
        Self {
            zeta: self.zeta * s,
            ..*self
        }
    }
}

/// General orthotropic tensors by their frame components `[dd, de, ee, shear]`
/// ([`FrameTensor`]): Φ (N/m), Ψ (N·m), Θ (N). The isotropic C_ν of any ν is the case
/// dd = ee, de = ν dd, shear = (1−ν) dd/2, whatever the axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct General {
    pub stretch: [f64; 4],
    pub bend: [f64; 4],
    pub coupling: [f64; 4],
}

impl General {
    /// The frame tensors of `material` ([`CosseratMaterial::frame_tensors`]).
    pub(crate) fn of(material: &CosseratMaterial) -> Self {
        let [s, b, c] = material.frame_tensors().map(|t: FrameTensor| t.to_array());
        Self {
            stretch: s,
            bend: b,
            coupling: c,
        }
    }
}

/// The frame components `[X_dd, X_ee, X_de]` = `[d·X·d, e·X·e, d·X·e]` of a covariant
/// symmetric `x` = `[X_00, X_01, X_11]`, with `ax` = `[d^0, d^1, e^0, e^1]` (contravariant).
#[inline(always)]
pub(crate) fn frame_project<V: Simd>(ax: &[V; 4], x: &[V; 3]) -> [V; 3] {
    let [d0, d1, e0, e1] = *ax;
    let xd = [d0 * x[0] + d1 * x[1], d0 * x[1] + d1 * x[2]];
    let xe = [e0 * x[0] + e1 * x[1], e0 * x[1] + e1 * x[2]];
    [
        d0 * xd[0] + d1 * xd[1],
        e0 * xe[0] + e1 * xe[1],
        d0 * xe[0] + d1 * xe[1],
    ]
}

/// A frame tensor `t` = `[dd, de, ee, shear]` on frame components `p` = `[X_dd, X_ee, X_de]`:
/// the frame components `[N^dd, N^ee, N^de]` = `[dd X_dd + de X_ee, de X_dd + ee X_ee,
/// 2 shear X_de]` of N = C[X].
#[inline(always)]
pub(crate) fn frame_apply<V: Simd>(t: &[f64; 4], p: &[V; 3]) -> [V; 3] {
    let [dd, de, ee, sh] = t.map(V::splat);
    [
        dd * p[0] + de * p[1],
        de * p[0] + ee * p[1],
        V::splat(2.0) * (sh * p[2]),
    ]
}

/// Contravariant chart components `[N^00, N^01, N^11]` of
/// `N = n_dd d⊗d + n_ee e⊗e + n_de (d⊗e + e⊗d)` from its frame components `n`, with
/// `ax` = `[d^0, d^1, e^0, e^1]`.
#[inline(always)]
pub(crate) fn frame_lift<V: Simd>(ax: &[V; 4], n: &[V; 3]) -> [V; 3] {
    let [d0, d1, e0, e1] = *ax;
    let two = V::splat(2.0);
    [
        n[0] * (d0 * d0) + n[1] * (e0 * e0) + two * (n[2] * (d0 * e0)),
        n[0] * (d0 * d1) + n[1] * (e0 * e1) + n[2] * (d0 * e1 + e0 * d1),
        n[0] * (d1 * d1) + n[1] * (e1 * e1) + two * (n[2] * (d1 * e1)),
    ]
}

/// X : N in frame components: `X_dd N^dd + X_ee N^ee + 2 X_de N^de`.
#[inline(always)]
pub(crate) fn frame_contract<V: Simd>(p: &[V; 3], n: &[V; 3]) -> V {
    p[0] * n[0] + p[1] * n[1] + V::splat(2.0) * (p[2] * n[2])
}

/// `C[X]` of a general frame tensor `t` (`[dd, de, ee, shear]`) on a covariant symmetric `x`
/// (`[X_00, X_01, X_11]`) at axes `ax` (`[d^0, d^1, e^0, e^1]`, contravariant, orthonormal in
/// the rest metric): contravariant `[C^00, C^01, C^11]`, units of t × units of X. The general
/// counterpart of [`c_apply`]; linear in X.
#[inline(always)]
pub(crate) fn tensor_apply<V: Simd>(t: &[f64; 4], ax: &[V; 4], x: &[V; 3]) -> [V; 3] {
    frame_lift(ax, &frame_apply(t, &frame_project(ax, x)))
}

impl Tensors for General {
    const AXES: bool = true;

    #[inline(always)]
    fn resultants<V: Simd>(
        &self,
        _r: &RestV<V>,
        ax: &[V; 4],
        e: &[V; 3],
        k: &[V; 3],
    ) -> Resultants<V> {
        let (pe, pk) = (frame_project(ax, e), frame_project(ax, k));
        let (se, bk) = (
            frame_apply(&self.stretch, &pe),
            frame_apply(&self.bend, &pk),
        );
        let (ce, ck) = (
            frame_apply(&self.coupling, &pe),
            frame_apply(&self.coupling, &pk),
        );
        let nn = [se[0] + ck[0], se[1] + ck[1], se[2] + ck[2]];
        let mm = [bk[0] + ce[0], bk[1] + ce[1], bk[2] + ce[2]];
        let half = V::splat(0.5);
        Resultants {
            nn: frame_lift(ax, &nn),
            mm: frame_lift(ax, &mm),
            nv: frame_lift(ax, &ck),
            density: [
                half * frame_contract(&pe, &se),
                half * frame_contract(&pk, &bk),
                frame_contract(&pe, &ck),
            ],
        }
    }

    #[inline(always)]
    fn face_stretch<V: Simd>(&self, e: &[V; 3], ax: &[V; 4]) -> ([V; 3], V) {
        let pe = frame_project(ax, e);
        let se = frame_apply(&self.stretch, &pe);
        (
            frame_lift(ax, &se),
            V::splat(0.5) * frame_contract(&pe, &se),
        )
    }

    fn with_stretch_scaled(&self, s: f64) -> Self {
        Self {
            stretch: self.stretch.map(|x| x * s),
            ..*self
        }
    }
}

/// The law (eqs 17, 27, 28; energy of convention (E)) with tensors `m` at a vertex with
/// current metric a_αβ = `a` (covariant), its inverse a^αβ = `au` (contravariant), current
/// curvature b_αβ = `b` (covariant, 1/m; b = a_3 · r_,αβ), rest values `r` and material axes
/// `ax` (`[d^0, d^1, e^0, e^1]`, read only by tensors with [`Tensors::AXES`]).
#[inline(always)]
pub(crate) fn law<T: Tensors, V: Simd>(
    m: T,
    a: &[V; 3],
    au: &[V; 3],
    b: &[V; 3],
    r: &RestV<V>,
    ax: &[V; 4],
) -> Law<V> {
    let half = V::splat(0.5);
    let e = [
        half * (a[0] - r.a[0]),
        half * (a[1] - r.a[1]),
        half * (a[2] - r.a[2]),
    ];
    let k = [-(b[0] - r.b[0]), -(b[1] - r.b[1]), -(b[2] - r.b[2])];
    let Resultants {
        nn,
        mm,
        nv,
        density,
    } = m.resultants(r, ax, &e, &k);
    Law {
        e,
        k,
        nv,
        nn,
        mm,
        membrane: membrane(au, b, &nn, &mm),
        density,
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
