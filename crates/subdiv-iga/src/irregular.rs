//! Exact evaluation of a patch with one extraordinary vertex (valence N ≠ 6 at P0) by repeated
//! local subdivision (thesis (6.11); Stam 1998 evaluates the same surface through the
//! eigen-decomposition of the subdivision matrix).
//!
//! The patch's K = N + 6 control vertices ([`crate::patch::HalfEdges::net`]) subdivide into the
//! same roles one level down by the K×K matrix A; near P0 the patch is the union of regular
//! sub-patches: at level n (u + v ∈ (2⁻ⁿ, 2¹⁻ⁿ]) the point lies in one of three regular
//! sub-patches k whose twelve control vertices are rows `PICK[k]` of Ā (A with six more level-1
//! edge points), applied to Aⁿ⁻¹ times the net. So the basis functions are
//! φ(u, v) = N(t)ᵀ Ā[pick_k] Aⁿ⁻¹ with the box splines N of [`crate::box_spline`] at the
//! sub-patch coordinate t, and ∂/∂u = σ_k 2ⁿ ∂/∂t₁ (σ = −1 on the flipped middle sub-patch).
//! We take powers rather than eigenvectors: exact at every valence (A is not diagonalisable at
//! N = 3) and cheap at the levels quadrature and evaluation use.

use crate::box_spline::regular_basis;
use crate::subdivide::{limit_weight, loop_alpha};

/// Basis functions of one patch at one point, over its K control vertices, with derivatives
/// in the patch's (u, v).
#[derive(Debug, Clone, PartialEq)]
pub struct PatchBasis {
    /// φ_i.
    pub value: Vec<f64>,
    /// ∂φ_i/∂u.
    pub du: Vec<f64>,
    /// ∂φ_i/∂v.
    pub dv: Vec<f64>,
    /// ∂²φ_i/∂u².
    pub duu: Vec<f64>,
    /// ∂²φ_i/∂u∂v.
    pub duv: Vec<f64>,
    /// ∂²φ_i/∂v².
    pub dvv: Vec<f64>,
}

impl From<crate::box_spline::RegularBasis> for PatchBasis {
    fn from(b: crate::box_spline::RegularBasis) -> Self {
        PatchBasis {
            value: b.value.to_vec(),
            du: b.du.to_vec(),
            dv: b.dv.to_vec(),
            duu: b.duu.to_vec(),
            duv: b.duv.to_vec(),
            dvv: b.dvv.to_vec(),
        }
    }
}

/// Subdivision matrices of the K = N + 6 net of valence N: A (K×K, row-major) and Ā ((N+12)×K).
#[derive(Debug, Clone)]
pub struct IrregularPatch {
    n: usize,
    a: Vec<f64>,
    abar: Vec<f64>,
}

/// Deepest level evaluated; below 2⁻⁵⁰ of the patch the point is the extraordinary vertex.
const MAX_LEVEL: u32 = 50;

impl IrregularPatch {
    /// The matrices for valence `n` (≥ 3).
    pub fn new(n: usize) -> Self {
        let k = n + 6;
        let mut abar = vec![0.0; (n + 12) * k];
        let mut set = |r: usize, c: usize, w: f64| abar[r * k + c] += w;
        let alpha = loop_alpha(n);
        // Ring index i ∈ 1..=n, cyclic.
        let ring = |i: usize| (i + n - 1) % n + 1;
        set(0, 0, 1.0 - n as f64 * alpha);
        for i in 1..=n {
            set(0, i, alpha);
            set(i, 0, 0.375);
            set(i, i, 0.375);
            set(i, ring(i + 1), 0.125);
            set(i, ring(i + n - 1), 0.125);
        }
        let (x1, x2, xn, xn1) = (1, 2, n, n - 1);
        let (e1, e2, e3, e4, e5) = (n + 1, n + 2, n + 3, n + 4, n + 5);
        // Edge x1–xN, vertex x1, edge x1–x2, vertex xN, edge x(N−1)–xN.
        for (r, terms) in [
            (e1, vec![(x1, 0.375), (xn, 0.375), (0, 0.125), (e1, 0.125)]),
            (e2, vec![(x1, 0.625), (0, 0.0625), (x2, 0.0625), (xn, 0.0625), (e1, 0.0625), (e2, 0.0625), (e3, 0.0625)]),
            (e3, vec![(x1, 0.375), (x2, 0.375), (0, 0.125), (e3, 0.125)]),
            (e4, vec![(xn, 0.625), (0, 0.0625), (x1, 0.0625), (xn1, 0.0625), (e1, 0.0625), (e4, 0.0625), (e5, 0.0625)]),
            (e5, vec![(xn1, 0.375), (xn, 0.375), (0, 0.125), (e5, 0.125)]),
            // Ā's six further level-1 edge points.
            (n + 6, vec![(x1, 0.375), (e1, 0.375), (xn, 0.125), (e2, 0.125)]),
            (n + 7, vec![(x1, 0.375), (e2, 0.375), (e1, 0.125), (e3, 0.125)]),
            (n + 8, vec![(x1, 0.375), (e3, 0.375), (x2, 0.125), (e2, 0.125)]),
            (n + 9, vec![(xn, 0.375), (e1, 0.375), (x1, 0.125), (e4, 0.125)]),
            (n + 10, vec![(xn, 0.375), (e4, 0.375), (e1, 0.125), (e5, 0.125)]),
            (n + 11, vec![(xn, 0.375), (e5, 0.375), (xn1, 0.125), (e4, 0.125)]),
        ] {
            for (c, w) in terms {
                set(r, c, w);
            }
        }
        let a = abar[..k * k].to_vec();
        IrregularPatch { n, a, abar }
    }

    /// Number of control vertices, N + 6.
    pub fn net_size(&self) -> usize {
        self.n + 6
    }

    /// Rows of Ā giving the twelve control vertices of regular sub-patch k (0: next to P1,
    /// 1: the middle one, flipped, 2: next to P2), in box-spline order.
    fn pick(&self, k: usize) -> [usize; 12] {
        let n = self.n;
        match k {
            0 => [1, n + 2, n + 3, 2, 0, n, n + 1, n + 6, n + 7, n + 8, n + 9, n + 4],
            1 => [n + 1, n, n + 4, n + 9, n + 6, n + 2, 1, 0, n - 1, n + 5, 2, n + 3],
            _ => [n, n + 1, 1, 0, n - 1, n + 5, n + 4, n + 9, n + 6, n + 2, n + 10, n + 11],
        }
    }

    /// W_{m,k} = Ā[pick_k] · A^(m−1) (12 × K, row-major): the twelve control vertices of regular
    /// sub-patch k at level m ≥ 1 as combinations of the patch's K.
    pub fn sub_patch(&self, level: u32, k: usize) -> Vec<f64> {
        let kk = self.net_size();
        let mut w: Vec<f64> = self.pick(k).iter().flat_map(|&r| self.abar[r * kk..(r + 1) * kk].to_vec()).collect();
        let mut next = vec![0.0; 12 * kk];
        for _ in 1..level {
            next.iter_mut().for_each(|x| *x = 0.0);
            for r in 0..12 {
                for m in 0..kk {
                    let x = w[r * kk + m];
                    if x != 0.0 {
                        let row = &self.a[m * kk..(m + 1) * kk];
                        for c in 0..kk {
                            next[r * kk + c] += x * row[c];
                        }
                    }
                }
            }
            std::mem::swap(&mut w, &mut next);
        }
        w
    }

    /// The weights of the limit position of the extraordinary vertex (P0 itself): 1 − Nχ_N on
    /// it, χ_N on each ring vertex, 0 on the rest.
    pub fn limit_stencil(&self) -> Vec<f64> {
        let chi = limit_weight(self.n);
        let mut w = vec![0.0; self.net_size()];
        w[0] = 1.0 - self.n as f64 * chi;
        w[1..=self.n].iter_mut().for_each(|x| *x = chi);
        w
    }

    /// The basis at (u, v) of the patch (u, v ≥ 0, u + v ≤ 1); None at the extraordinary vertex
    /// itself (u + v below 2⁻⁵⁰), where no parametric derivative exists — its position is
    /// [`Self::limit_stencil`].
    pub fn basis(&self, u: f64, v: f64) -> Option<PatchBasis> {
        let s = u + v;
        if !(s > (-(MAX_LEVEL as f64)).exp2()) {
            return None;
        }
        // Level n ≥ 1 with 2^(n−1) s ∈ (1/2, 1].
        let mut level = (1.0 - s.log2()).floor().max(1.0) as u32;
        while level > 1 && (level as f64 - 1.0).exp2() * s > 1.0 {
            level -= 1;
        }
        while (level as f64 - 1.0).exp2() * s <= 0.5 {
            level += 1;
        }
        let scale = (level as f64 - 1.0).exp2();
        let (up, vp) = (scale * u, scale * v);
        let (k, t, sigma) = if up > 0.5 {
            (0, [2.0 * up - 1.0, 2.0 * vp], 1.0)
        } else if vp > 0.5 {
            (2, [2.0 * up, 2.0 * vp - 1.0], 1.0)
        } else {
            (1, [1.0 - 2.0 * up, 1.0 - 2.0 * vp], -1.0)
        };
        let kk = self.net_size();
        let w = self.sub_patch(level, k);
        let b = regular_basis(t[0], t[1]);
        let d1 = sigma * (level as f64).exp2();
        let d2 = d1 * d1;
        let mut out = PatchBasis {
            value: vec![0.0; kk],
            du: vec![0.0; kk],
            dv: vec![0.0; kk],
            duu: vec![0.0; kk],
            duv: vec![0.0; kk],
            dvv: vec![0.0; kk],
        };
        for r in 0..12 {
            for c in 0..kk {
                let x = w[r * kk + c];
                out.value[c] += b.value[r] * x;
                out.du[c] += d1 * b.du[r] * x;
                out.dv[c] += d1 * b.dv[r] * x;
                out.duu[c] += d2 * b.duu[r] * x;
                out.duv[c] += d2 * b.duv[r] * x;
                out.dvv[c] += d2 * b.dvv[r] * x;
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At valence 6 the irregular evaluator is the regular box-spline patch.
    #[test]
    fn valence_six_is_the_regular_patch() {
        let p = IrregularPatch::new(6);
        for (u, v) in [(0.3, 0.2), (0.01, 0.02), (0.6, 0.35), (1e-6, 3e-7)] {
            let b = p.basis(u, v).unwrap();
            let r = regular_basis(u, v);
            for j in 0..12 {
                assert!((b.value[j] - r.value[j]).abs() < 1e-14);
                assert!((b.du[j] - r.du[j]).abs() < 1e-10 * (1.0 + r.du[j].abs()));
                // Second derivatives carry the 4^level factor of the sub-patch scaling: their
                // rounding grows with depth, so compare them away from the vertex.
                if u + v > 1e-3 {
                    assert!((b.dvv[j] - r.dvv[j]).abs() < 1e-8 * (1.0 + r.dvv[j].abs()));
                }
            }
        }
    }

    #[test]
    fn partition_of_unity_and_derivatives_at_every_valence() {
        for n in [3, 4, 5, 7, 8, 12] {
            let p = IrregularPatch::new(n);
            // Points inside sub-patches (the differences stay within one; second derivatives
            // jump across sub-patch boundaries next to a vertex of valence 3).
            for (u, v) in [(0.3, 0.15), (0.05, 0.1), (0.001, 0.0004), (0.7, 0.2)] {
                let b = p.basis(u, v).unwrap();
                assert!((b.value.iter().sum::<f64>() - 1.0).abs() < 1e-13, "N = {n}");
                assert!(b.du.iter().sum::<f64>().abs() < 1e-9 * (1.0 + b.du.iter().map(|x| x.abs()).sum::<f64>()));
                // Derivatives against central differences within one sub-patch (a step of
                // 1e-4 of its size: truncation and rounding both ~1e-8 of the derivative's scale).
                let h = 1e-4 * (u + v);
                let (pu, mu) = (p.basis(u + h, v).unwrap(), p.basis(u - h, v).unwrap());
                let scale1 = b.du.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let scale2 = b.duu.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                for i in 0..p.net_size() {
                    let fd = (pu.value[i] - mu.value[i]) / (2.0 * h);
                    assert!((fd - b.du[i]).abs() < 1e-6 * scale1, "N = {n}, ({u}, {v}) φ{i}: {fd} vs {}", b.du[i]);
                    let fd2 = (pu.du[i] - mu.du[i]) / (2.0 * h);
                    assert!((fd2 - b.duu[i]).abs() < 1e-6 * scale2, "N = {n}, ({u}, {v}) φ{i}: {fd2} vs {}", b.duu[i]);
                }
            }
            // Approaching the extraordinary vertex the basis tends to its limit stencil.
            let near = p.basis(1e-12, 1e-12).unwrap();
            for (a, b) in near.value.iter().zip(p.limit_stencil()) {
                assert!((a - b).abs() < 1e-6, "N = {n}");
            }
            assert!(p.basis(0.0, 0.0).is_none());
        }
    }
}
