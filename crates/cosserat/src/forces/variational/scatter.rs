//! The scatter of a source vertex's generalized stresses H_k into the force accumulators of
//! its stencil: F_j −= Σ_k w_ijk H_k(i).

use super::Sweep;
use crate::geometry::stencil::Lanes;
use crate::math::Real;
use crate::simd::Batch4;

impl Sweep<'_> {
    /// The jet terms of source i with generalized stresses `hr`: acc_j −= Σ_k w_ijk H_k(i) for
    /// every j ∈ S_i ∪ {i} among the part's vertices `a..a + acc.len()` (lane 3 untouched).
    #[inline(always)]
    pub(super) fn scatter<V: Batch4>(
        &self,
        i: usize,
        hr: &[Lanes; 3],
        a: usize,
        acc: &mut [Lanes],
    ) {
        let len = acc.len();
        // H_0, H_1 and H_k = s_k a_3 (k = 2, 3, 4), lanes x, y, z, 0.
        let a3 = V::from_lanes(hr[2]).with_lane3(0.0);
        let hv = [
            V::from_lanes(hr[0]).with_lane3(0.0),
            V::from_lanes(hr[1]).with_lane3(0.0),
            a3 * V::splat(hr[0][3]),
            a3 * V::splat(hr[1][3]),
            a3 * V::splat(hr[2][3]),
        ];
        let (nb, w) = self.jet.stencil(i);
        for (j, w) in nb.iter().zip(w) {
            let j = j.idx().wrapping_sub(a);
            if j < len {
                let x = &mut acc[j];
                *x = (V::from_lanes(*x) - jet_term(&hv, w)).to_lanes();
            }
        }
        let j = i.wrapping_sub(a);
        if j < len {
            let w = &self.data.neg_centre[self.jet.table(i)];
            let x = &mut acc[j];
            *x = (V::from_lanes(*x) - jet_term(&hv, w)).to_lanes();
        }
    }
}

/// Σ_k w_k H_k of one source vertex for the weights `w` of one of its stencil entries:
/// `w_0 H_0 + (w_1 H_1 + (w_2 H_2 + (w_3 H_3 + w_4 H_4)))` with `hv` = [H_0, …, H_4] (lanes
/// x, y, z, 0). Fused multiply-adds where the lane type has them (AVX + FMA).
#[inline(always)]
fn jet_term<V: Batch4>(hv: &[V; 5], w: &[Real; 5]) -> V {
    let [h0, h1, h2, h3, h4] = *hv;
    let t = h3.mul_add(V::splat(w[3]), h4 * V::splat(w[4]));
    h0.mul_add(
        V::splat(w[0]),
        h1.mul_add(V::splat(w[1]), h2.mul_add(V::splat(w[2]), t)),
    )
}
