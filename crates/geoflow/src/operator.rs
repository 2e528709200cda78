//! The Giaquinta–Hildebrandt operator □ (thesis (7.3)) in weak form on the Loop limit surface.
//!
//! □f = div(♦f) with the second tangential operator ♦f = [x_u, x_v] K B⁻¹ ∇f (7.4), and
//! K B⁻¹ = adj(B)/g — regular where K = 0. Green's formula (7.7) moves one derivative onto the
//! test function: ∫ φ_i □f dA = −∫ ∂φ_iᵀ (adj(B)/g) ∂f √g du dv, so with the outward normal
//! (B negative definite on a convex part) the stiffness
//!
//!   A_ij = ∫ ∂φ_iᵀ M ∂φ_j √g du dv,   M = −adj(B)/g = adj(S) G⁻¹,  S = −G⁻¹B the shape operator,
//!
//! gives ∫ φ_i □f = (A f)_i. On a sphere of radius R, A = M^L / R. Where K < 0, A is indefinite:
//! □ is then a backward diffusion in one principal direction, and the thesis' sign(K) factor
//! flips the whole operator rather than that direction. The default here ([`Metric::Rectified`])
//! takes |S| — the shape operator with |κ₁|, |κ₂| — in its place, M⁺ = adj(|S|) G⁻¹: diffusion
//! along the first principal direction at rate |κ₂| and along the second at |κ₁|. It equals A
//! wherever the surface is convex, is positive semi-definite everywhere and is orientation-free;
//! its rows sum to zero (Σφ_i ≡ 1), so the flow it drives keeps the enclosed volume. In closed
//! form, with s = |κ₁| + |κ₂|,
//!
//!   M⁺ = [(s² − |K|) G⁻¹ − G⁻¹ B G⁻¹ B G⁻¹] / s.
//!
//! [`Metric::Literal`] keeps M = −adj(B)/g (the flow multiplies rows by the nodal sign of K).
//! Both integrands also carry the loads the flow needs: ∫φ_i κ₁, ∫φ_i κ₂, ∫φ_i n.

use subdiv_iga::assemble::{Integrand, PointForms, sandwich};

/// Which metric the operator's stiffness uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// adj(|S|) G⁻¹: positive semi-definite, = the thesis' □ on convex parts.
    Rectified,
    /// −adj(B)/g: the thesis' □ as written, indefinite where K < 0.
    Literal,
}

/// Loads, per basis function, in this order: ∫ φ κ₁.
pub const LOAD_K1: usize = 0;
/// ∫ φ κ₂.
pub const LOAD_K2: usize = 1;
/// ∫ φ n (three components from here).
pub const LOAD_N: usize = 2;
/// Loads per basis function.
pub const LOADS: usize = 5;

/// The GHO stiffness and the flow's loads as a subdiv-iga integrand.
#[derive(Debug, Clone, Copy)]
pub struct Gho {
    /// The metric.
    pub metric: Metric,
    /// A curvature floor ε added to |κ₁| and |κ₂| in the rectified metric (M⁺ + εG⁻¹): where
    /// the surface is flat □ vanishes and noise there decays only as fast as its own curvature;
    /// the floor adds ε times the bi-Laplacian's rate. 0 is the thesis' operator.
    pub floor: f64,
    /// A cap c on |κ₁|, |κ₂| in the rectified metric (∞: none). Noise spikes and slivers have
    /// curvatures of many 1/h̄ and with them diffusivities that make the step stiff beyond what
    /// the semi-implicit scheme absorbs; above the cap the operator is that of curvature c.
    pub cap: f64,
}

/// adj(f(S)) G⁻¹ for the shape operator S = −G⁻¹B with eigenvalues κ₁ ≥ κ₂ and a scalar f,
/// by Sylvester's formula f(S) = αS + βI (α = (f(κ₁) − f(κ₂))/(κ₁ − κ₂), or f′(H) at an
/// umbilic): with adj(X) = tr(X) I − X for 2 × 2 and −S G⁻¹ = G⁻¹BG⁻¹,
/// adj(f(S)) G⁻¹ = (2αH + β) G⁻¹ + α G⁻¹BG⁻¹.
fn adj_f(p: &PointForms, h: f64, k1: f64, k2: f64, f: impl Fn(f64) -> f64, df: impl Fn(f64) -> f64) -> [f64; 3] {
    let (alpha, beta) = if k1 - k2 > 1e-9 * (k1.abs() + k2.abs()).max(1e-300) {
        let a = (f(k1) - f(k2)) / (k1 - k2);
        (a, f(k1) - a * k1)
    } else {
        (df(h), f(h) - df(h) * h)
    };
    let gbg = sandwich(p.ginv, p.b);
    [0, 1, 2].map(|i| (2.0 * alpha * h + beta) * p.ginv[i] + alpha * gbg[i])
}

impl Integrand for Gho {
    fn loads(&self) -> usize {
        LOADS
    }

    fn eval(&self, p: &PointForms, loads: &mut [f64]) -> [f64; 3] {
        let (h, _, [k1, k2]) = p.curvatures();
        loads[LOAD_K1] = k1;
        loads[LOAD_K2] = k2;
        loads[LOAD_N..LOAD_N + 3].copy_from_slice(&p.normal);
        match self.metric {
            Metric::Literal => {
                let [b11, b12, b22] = p.b;
                [-b22 / p.det, b12 / p.det, -b11 / p.det]
            }
            Metric::Rectified => {
                let (c, e) = (self.cap, self.floor);
                let f = |x: f64| x.abs().min(c) + e;
                let df = |x: f64| if x.abs() < c { x.signum() } else { 0.0 };
                adj_f(p, h, k1, k2, f, df)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Forms at a point with the principal curvatures κ₁, κ₂ along tangents rotated by θ and
    /// stretched (a non-orthonormal parametrisation), outward normal.
    fn forms(k1: f64, k2: f64, theta: f64) -> PointForms {
        // Tangents x_u, x_v in the principal frame (e1, e2).
        let (c, s) = (theta.cos(), theta.sin());
        let xu = [2.0 * c, 2.0 * s];
        let xv = [-0.5 * s + 0.3 * c, 0.5 * c + 0.3 * s];
        let g = [xu[0] * xu[0] + xu[1] * xu[1], xu[0] * xv[0] + xu[1] * xv[1], xv[0] * xv[0] + xv[1] * xv[1]];
        // b_ab = −x_aᵀ diag(κ) x_b (outward normal: B = −G S).
        let bf = |a: [f64; 2], b: [f64; 2]| -(k1 * a[0] * b[0] + k2 * a[1] * b[1]);
        let b = [bf(xu, xu), bf(xu, xv), bf(xv, xv)];
        let det = g[0] * g[2] - g[1] * g[1];
        PointForms { g, det, ginv: [g[2] / det, -g[1] / det, g[0] / det], normal: [0.0, 0.0, 1.0], b }
    }

    /// The metric pushed to the principal frame: J M Jᵀ with J = [x_u x_v].
    fn principal(p: &PointForms, m: [f64; 3], theta: f64) -> [f64; 3] {
        let (c, s) = (theta.cos(), theta.sin());
        let j = [[2.0 * c, -0.5 * s + 0.3 * c], [2.0 * s, 0.5 * c + 0.3 * s]];
        let mm = [[m[0], m[1]], [m[1], m[2]]];
        let mut out = [[0.0; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                for k in 0..2 {
                    for l in 0..2 {
                        out[a][b] += j[a][k] * mm[k][l] * j[b][l];
                    }
                }
            }
        }
        let _ = p;
        [out[0][0], out[0][1], out[1][1]]
    }

    #[test]
    fn rectified_metric_is_diag_abs_k2_abs_k1_in_the_principal_frame() {
        let mut loads = [0.0; LOADS];
        for (k1, k2) in [(1.0, 0.5), (0.7, -1.3), (-0.2, -0.9), (2.0, 0.0)] {
            for theta in [0.0, 0.4, 2.1] {
                let p = forms(k1, k2, theta);
                let (_, k, [a, b]) = p.curvatures();
                assert!((k - k1 * k2).abs() < 1e-12);
                assert!((a - k1.max(k2)).abs() < 1e-12 && (b - k1.min(k2)).abs() < 1e-12);
                let m = principal(
                    &p,
                    Gho { metric: Metric::Rectified, floor: 0.0, cap: f64::INFINITY }.eval(&p, &mut loads),
                    theta,
                );
                assert!(
                    (m[0] - k2.abs()).abs() < 1e-12 && m[1].abs() < 1e-12 && (m[2] - k1.abs()).abs() < 1e-12,
                    "{m:?}"
                );
                // The literal metric is adj(S): diag(κ₂, κ₁), indefinite at the saddle.
                let l = principal(
                    &p,
                    Gho { metric: Metric::Literal, floor: 0.0, cap: f64::INFINITY }.eval(&p, &mut loads),
                    theta,
                );
                assert!((l[0] - k2).abs() < 1e-12 && l[1].abs() < 1e-12 && (l[2] - k1).abs() < 1e-12, "{l:?}");
                // Capped at 0.8, floored at 0.1: diag(min(|κ₂|, c) + ε, min(|κ₁|, c) + ε).
                let g = Gho { metric: Metric::Rectified, floor: 0.1, cap: 0.8 };
                let m = principal(&p, g.eval(&p, &mut loads), theta);
                let f = |x: f64| x.abs().min(0.8) + 0.1;
                assert!((m[0] - f(k2)).abs() < 1e-12 && m[1].abs() < 1e-12 && (m[2] - f(k1)).abs() < 1e-12, "{m:?}");
            }
        }
        // An umbilic: f(S) = f(κ) I.
        let p = forms(0.6, 0.6, 0.3);
        let m = principal(&p, Gho { metric: Metric::Rectified, floor: 0.0, cap: 0.5 }.eval(&p, &mut loads), 0.3);
        assert!((m[0] - 0.5).abs() < 1e-12 && m[1].abs() < 1e-12 && (m[2] - 0.5).abs() < 1e-12, "{m:?}");
    }
}
