//! Curvature estimation (paper §5.2) and derived invariants.
//!
//! * [`batagelo_wu`]: the paper's per-vertex least squares on normal variation along the
//!   one-ring edges, in the local orthonormal frame {t, b, n} (Batagelo & Wu 2007, made precise
//!   as the 3×3 normal equations of Rusinkiewicz 2004 summed over edges, spec §3.6, erratum E12).
//!   It fits the shape operator S = dn/ds, which is −b in the convention b_αβ = a_3 · r_,αβ
//!   (spec D1, E6), and [`shape_operator_to_covariant`] converts it to the a_α basis.
//! * [`vertex_normals_max`]: face-weighted vertex normals with Max's (1999) weights, the
//!   paper's "traditional" normal (spec §3.4 P).
//! * [`principal_at`], [`mean_curvature`], [`gaussian_curvature`]: invariants of (g, b).

use crate::ids::VertexId;
use crate::math::{Covariant2, Mat2, Mat3x2, Point3, Real, Vec3};
use crate::mesh::MeshTopology;

use super::metric::Metric;

/// A local orthonormal frame {t, b, n} at a vertex (paper §5.2, Fig. 2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// t: the reference edge projected into the tangent plane, normalized.
    pub t: Vec3,
    /// b = n × t.
    pub b: Vec3,
    /// n: the vertex normal.
    pub n: Vec3,
}

impl LocalFrame {
    /// t = P_n(e)/|P_n(e)| with P_n = I − n nᵀ (erratum E12: the raw edge is not orthogonal to
    /// n), b = n × t. `None` when the edge is (nearly) parallel to n.
    #[must_use]
    pub fn from_edge(n: &Vec3, edge: &Vec3) -> Option<Self> {
        let p = edge - n * n.dot(edge);
        let len = p.norm();
        if !(len > 1e-12 * edge.norm()) {
            return None;
        }
        let t = p / len;
        Some(Self {
            t,
            b: n.cross(&t),
            n: *n,
        })
    }
}

/// Batagelo–Wu shape operator at a vertex: the symmetric 2×2 S (in {t, b}) minimizing
/// Σ_j |P(n_j − n_i) − S P(r_j − r_i)|² over the one-ring, where P projects onto (t, b).
///
/// Normal equations (spec §3.6), unknowns (S_tt, S_tb, S_bb):
/// ```text
/// | Σu²   Σuv      0   |       | Σ p u       |
/// | Σuv   Σ(u²+v²) Σuv | S  =  | Σ(p v + q u)|
/// | 0     Σuv      Σv² |       | Σ q v       |
/// ```
/// with (u, v) the edge and (p, q) the normal difference in the frame, unit weights.
/// `neighbours` yields (r_j, n_j). Returns `None` when the system is singular
/// (determinant below 1e-12 (Σu²+Σv²)³, i.e. the edges do not span two directions).
/// Sign: S = dn/ds, so b = −S in the a_α basis (see [`shape_operator_to_covariant`]).
#[must_use]
pub fn batagelo_wu(
    frame: &LocalFrame,
    r_i: &Point3,
    n_i: &Vec3,
    neighbours: impl IntoIterator<Item = (Point3, Vec3)>,
) -> Option<Mat2> {
    let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
    let (mut m0, mut m1, mut m2) = (0.0, 0.0, 0.0);
    for (r_j, n_j) in neighbours {
        let e = r_j - r_i;
        let dn = n_j - n_i;
        let (u, v) = (e.dot(&frame.t), e.dot(&frame.b));
        let (p, q) = (dn.dot(&frame.t), dn.dot(&frame.b));
        suu += u * u;
        suv += u * v;
        svv += v * v;
        m0 += p * u;
        m1 += p * v + q * u;
        m2 += q * v;
    }
    let a = nalgebra::Matrix3::new(suu, suv, 0.0, suv, suu + svv, suv, 0.0, suv, svv);
    let scale = (suu + svv).powi(3);
    if !(a.determinant().abs() > 1e-12 * scale) {
        return None;
    }
    let x = a.lu().solve(&Vec3::new(m0, m1, m2))?;
    Some(Mat2::new(x[0], x[1], x[1], x[2]))
}

/// Converts a shape operator S (in the orthonormal {t, b}) to covariant curvature components in
/// the a_α basis: b_αβ = −(Pᵀ S P)_αβ with P_cα = t_c · a_α (spec §3.6; the minus sign is D1).
#[must_use]
pub fn shape_operator_to_covariant(frame: &LocalFrame, tangents: &Mat3x2, s: &Mat2) -> Covariant2 {
    let p = Mat2::new(
        frame.t.dot(&tangents.column(0)),
        frame.t.dot(&tangents.column(1)),
        frame.b.dot(&tangents.column(0)),
        frame.b.dot(&tangents.column(1)),
    );
    Covariant2(-(p.transpose() * s * p))
}

/// Max-weighted vertex normals (Max 1999, trimesh2's default; spec §3.4): for each corner of
/// face f at vertex i with edges e1, e2 leaving i, add (e1 × e2)/(|e1|²|e2|²); normalize.
///
/// Falls back to area weights (e1 × e2) at a vertex whose Max sum vanishes; a vertex whose
/// area-weighted sum vanishes too gets a NaN normal (caught by the finite checks). `out` has one
/// entry per vertex.
pub fn vertex_normals_max(topo: &MeshTopology, positions: &[Point3], out: &mut [Vec3]) {
    out.iter_mut().for_each(|n| *n = Vec3::zeros());
    let mut area = vec![Vec3::zeros(); out.len()];
    for f in topo.faces() {
        for k in 0..3 {
            let (i, j, l) = (f[k].idx(), f[(k + 1) % 3].idx(), f[(k + 2) % 3].idx());
            let e1 = positions[j] - positions[i];
            let e2 = positions[l] - positions[i];
            let c = e1.cross(&e2);
            out[i] += c / (e1.norm_squared() * e2.norm_squared());
            area[i] += c;
        }
    }
    for (n, a) in out.iter_mut().zip(&area) {
        let len = n.norm();
        *n = if len > 0.0 && len.is_finite() {
            *n / len
        } else {
            a.normalize()
        };
    }
}

/// Principal curvatures and directions at a vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrincipalCurvatures {
    /// k_1 ≤ k_2, the eigenvalues of b^α_β = a^αγ b_γβ (sign of b, spec D1).
    pub k1: Real,
    /// The larger principal curvature.
    pub k2: Real,
    /// Unit Cartesian direction of k_1 (x^α a_α normalized).
    pub d1: Vec3,
    /// Unit Cartesian direction of k_2.
    pub d2: Vec3,
}

/// Principal curvatures: eigen-pairs of the mixed tensor b^α_β, i.e. the generalized
/// eigenproblem b x = k g x, with directions d = x^α a_α (Cartesian, unit). At an umbilic the
/// directions are a_0/|a_0| and the unit tangent orthogonal to it.
#[must_use]
pub fn principal_at(tangents: &Mat3x2, metric: &Metric, b: &Covariant2) -> PrincipalCurvatures {
    // Orthonormalize: g = L Lᵀ (Cholesky), B̃ = L⁻¹ b L⁻ᵀ is symmetric with the same eigenvalues.
    let g = metric.lower.0;
    let l00 = g[(0, 0)].sqrt();
    let l10 = g[(1, 0)] / l00;
    let l11 = (g[(1, 1)] - l10 * l10).max(0.0).sqrt();
    let l = Mat2::new(l00, 0.0, l10, l11);
    let Some(linv) = l.try_inverse() else {
        let nan = Vec3::from_element(Real::NAN);
        return PrincipalCurvatures {
            k1: Real::NAN,
            k2: Real::NAN,
            d1: nan,
            d2: nan,
        };
    };
    let bt = linv * b.0 * linv.transpose();
    let bt = 0.5 * (bt + bt.transpose());
    let eig = nalgebra::SymmetricEigen::new(bt);
    let (i1, i2) = if eig.eigenvalues[0] <= eig.eigenvalues[1] {
        (0, 1)
    } else {
        (1, 0)
    };
    // Eigenvector y of B̃ maps to x = L⁻ᵀ y in the a_α basis; Cartesian d = a x.
    let dir = |k: usize| {
        let x = linv.transpose() * eig.eigenvectors.column(k);
        (tangents * x).normalize()
    };
    PrincipalCurvatures {
        k1: eig.eigenvalues[i1],
        k2: eig.eigenvalues[i2],
        d1: dir(i1),
        d2: dir(i2),
    }
}

/// Mean curvature H = ½ a^αβ b_αβ (sign of b: −1/R on a sphere with outward normal).
#[must_use]
pub fn mean_curvature(metric: &Metric, b: &Covariant2) -> Real {
    0.5 * metric.trace(b)
}

/// Gaussian curvature K = det(b_αβ)/det(a_αβ).
#[must_use]
pub fn gaussian_curvature(metric: &Metric, b: &Covariant2) -> Real {
    b.0.determinant() / metric.det
}

/// Neighbour positions and normals of vertex `v` over its one-ring, for [`batagelo_wu`].
pub(crate) fn ring_samples<'a>(
    topo: &'a MeshTopology,
    positions: &'a [Point3],
    normals: &'a [Vec3],
    v: VertexId,
) -> impl Iterator<Item = (Point3, Vec3)> + 'a {
    topo.one_ring(v)
        .iter()
        .map(move |j| (positions[j.idx()], normals[j.idx()]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_patch_gives_negative_b_with_outward_normal() {
        // Points of a unit sphere around the north pole, with exact outward normals.
        let r0 = Point3::new(0.0, 0.0, 1.0);
        let n0 = Vec3::z();
        let ring: Vec<(Point3, Vec3)> = (0..6)
            .map(|k| {
                let t = k as Real * std::f64::consts::PI / 3.0;
                let p = Vec3::new(0.1 * t.cos(), 0.1 * t.sin(), 1.0).normalize();
                (Point3::from(p), p)
            })
            .collect();
        let frame = LocalFrame::from_edge(&n0, &(ring[0].0 - r0)).unwrap();
        let s = batagelo_wu(&frame, &r0, &n0, ring.iter().copied()).unwrap();
        // dn/ds = +I on the unit sphere with outward normal (exact for the sphere: n = r).
        assert!((s - Mat2::identity()).amax() < 1e-12, "{s}");
        let tangents = Mat3x2::new(1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let b = shape_operator_to_covariant(&frame, &tangents, &s);
        assert!((b.0 + Mat2::identity()).amax() < 1e-12);
        let p = principal_at(&tangents, &Metric::identity(), &b);
        assert!((p.k1 + 1.0).abs() < 1e-12 && (p.k2 + 1.0).abs() < 1e-12);
    }

    #[test]
    fn principal_curvatures_in_a_skew_basis() {
        // Cylinder-like b = diag(1, 0) in an orthonormal basis, expressed in a skew basis.
        let tangents = Mat3x2::new(1.0, 1.0, 0.0, 1.0, 0.0, 0.0);
        let metric =
            Metric::try_from_lower(Covariant2(tangents.transpose() * tangents), 0.0).unwrap();
        // b_αβ = a_α · B a_β with B = diag(1, 0, 0) (Cartesian).
        let bc = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let b = Covariant2(tangents.transpose() * bc * tangents);
        let p = principal_at(&tangents, &metric, &b);
        assert!(p.k1.abs() < 1e-14 && (p.k2 - 1.0).abs() < 1e-14);
        assert!((p.d2.x.abs() - 1.0).abs() < 1e-14 && (p.d1.y.abs() - 1.0).abs() < 1e-14);
        assert!((mean_curvature(&metric, &b) - 0.5).abs() < 1e-14);
        assert!(gaussian_curvature(&metric, &b).abs() < 1e-14);
    }
}
