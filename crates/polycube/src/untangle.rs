//! Untangling a folded planar embedding with its boundary fixed: the method of Garanzha,
//! Kaporin, Kudryavtseva, Protais, Ray and Sokolov, "Foldover-free maps in 50 lines of code"
//! (ACM TOG 40(4), 2021).
//!
//! Tutte's map is bijective onto convex polygons only; a chart of an L-shaped polycube face can
//! fold. The thesis uses the unsigned-area minimisation of its reference [142]; we use this
//! later, simpler and published method instead. For the Jacobian J of each triangle (from its
//! own rest shape, scaled to the polygon's area, to the plane) it minimises
//!
//!   E_ε = Σ_t A_t [ (1 − θ) tr(JᵀJ) / χ(det J, ε) + θ (det² J + 1) / χ(det J, ε) ],
//!   χ(D, ε) = (D + √(ε² + D²)) / 2,
//!
//! with θ = 1/128, by L-BFGS over the free vertices, lowering ε between minimisations as the
//! paper does: χ regularises det J > 0, and as ε → 0 every triangle is pushed to positive area
//! while the first term keeps shapes close to the surface's. Fixed vertices never move.
//!
//! From the paper's reference implementation we take: the problem scaled to a box of side 10
//! (so ε and the gradient tolerance mean the same on every chart); ε starting at 1; χ of a
//! negative determinant in the form without cancellation; rest triangles of aspect ratio
//! above 10 replaced by equilateral ones. Where we differ, measured on our charts (mostly
//! unfolded, with folds at reflex corners): each minimisation is capped at [`INNER`]
//! iterations, σ is at least [`SIGMA_MIN`], and a call gives up when ε reaches its floor with
//! a fold left (no foldover-free placement of that free set exists) or after [`MAX_ROUNDS`].

use geometry::foldover::{chi, next_eps};
use geometry::lbfgs::Lbfgs;

/// One chart's problem: triangles over local vertex indices, which of them are free.
pub struct Problem<'a> {
    /// Triangles (local vertex indices), counter-clockwise in the plane when unfolded.
    pub triangles: &'a [[usize; 3]],
    /// Rest shape of each triangle: the inverse of its 2×2 edge matrix, and its area.
    pub rest: &'a [([[f64; 2]; 2], f64)],
    /// Whether each vertex moves.
    pub free: &'a [bool],
}

const THETA: f64 = 1.0 / 128.0;

/// Side of the box every problem is scaled to.
const BOX: f64 = 10.0;

/// L-BFGS iterations one call may spend in all (a fold that resists this long is left for
/// the caller to report).
const BUDGET: usize = 20_000;

/// Inner convergence: gradient norm relative to the problem's scale.
const GTOL: f64 = 1e-4;

/// L-BFGS iterations per minimisation. Not to convergence: at a large ε a converged
/// minimisation settles into the shape the regularised energy prefers, from which the folds
/// near a reflex corner do not come undone as ε falls (measured on the bunny's and the
/// armadillo's charts: capped, every fold is undone; converged, the budget runs out).
const INNER: usize = 200;

/// Floor of σ, the fraction ε shrinks by per minimisation in the paper's schedule (the paper:
/// 0.1). Our charts are mostly unfolded already, so E changes little per round and σ sits
/// at its floor: 0.1 takes ε down by ~5 % per round, 0.5 by ~30 % — five times fewer
/// rounds, and on every mesh of `docs/polycube.md` the same or fewer folds left.
const SIGMA_MIN: f64 = 0.5;

/// Polishing continues while some det J (relative to the rest shapes, scaled to the polygon's
/// area) is below this — a hundred times the mapping's degenerate threshold — up to
/// `MAX_POLISH` rounds.
const POLISH_DET: f64 = 1e-4;
const MAX_POLISH: usize = 30;

/// Minimisations (ε steps) one call may run.
const MAX_ROUNDS: usize = 100;

/// L-BFGS memory.
const MEMORY: usize = 8;

/// Rest shape of the surface triangle (a, b, c) scaled by `k`: the inverse of its edge matrix
/// in a local orthonormal frame, and its area. A triangle of aspect ratio above 10 gets an
/// equilateral rest shape of its mean edge length instead (as the paper's code does: a sliver's
/// rest shape would dominate the energy and its own inversion is harmless to undo).
pub fn rest_shape(a: [f64; 3], b: [f64; 3], c: [f64; 3], k: f64) -> ([[f64; 2]; 2], f64) {
    use geometry::vec3::{dot, norm, normalize, scale, sub};
    let (d1, d2) = (sub(b, a), sub(c, a));
    let ex = normalize(d1);
    let ey = normalize(sub(d2, scale(ex, dot(d2, ex))));
    let (mut p1, mut p2) = ([k * dot(d1, ex), 0.0], [k * dot(d2, ex), k * dot(d2, ey)]);
    let lens = [norm(d1), norm(sub(c, b)), norm(d2)].map(|l| k * l);
    let area2 = p1[0] * p2[1];
    let lmax = lens.iter().copied().fold(0.0, f64::max);
    let aspect = lmax * lens.iter().sum::<f64>() / (2.0 * 3f64.sqrt() * area2.abs().max(1e-300));
    if !(aspect <= 10.0) {
        let l = lens.iter().sum::<f64>() / 3.0;
        p1 = [l, 0.0];
        p2 = [0.5 * l, 0.5 * 3f64.sqrt() * l];
    }
    let m = [[p1[0], p2[0]], [p1[1], p2[1]]];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    ([[m[1][1] / det, -m[0][1] / det], [-m[1][0] / det, m[0][0] / det]], 0.5 * det.abs())
}

fn chi_deriv(d: f64, eps: f64) -> f64 {
    0.5 * (1.0 + d / (eps * eps + d * d).sqrt())
}

/// The scaled problem: per triangle the gradients of its three hat functions in rest
/// coordinates (J = Σ_i x_i ⊗ ∇φ_i) and its rest area; the free degrees of freedom.
struct Scaled<'a> {
    triangles: &'a [[usize; 3]],
    grads: Vec<[[f64; 2]; 3]>,
    area: Vec<f64>,
    /// Local vertex of every free slot.
    free: Vec<usize>,
}

impl Scaled<'_> {
    fn jacobian(&self, x: &[[f64; 2]], t: usize) -> [[f64; 2]; 2] {
        let g = &self.grads[t];
        let mut j = [[0.0; 2]; 2];
        for (i, &v) in self.triangles[t].iter().enumerate() {
            for k in 0..2 {
                j[k][0] += x[v][k] * g[i][0];
                j[k][1] += x[v][k] * g[i][1];
            }
        }
        j
    }

    fn min_det(&self, x: &[[f64; 2]]) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let j = self.jacobian(x, t);
                j[0][0] * j[1][1] - j[0][1] * j[1][0]
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// E_ε at x; with `grad`, its gradient per vertex (all vertices; fixed ones are ignored by
    /// the caller).
    fn energy(&self, x: &[[f64; 2]], eps: f64, mut grad: Option<&mut [[f64; 2]]>) -> f64 {
        if let Some(g) = grad.as_deref_mut() {
            g.iter_mut().for_each(|v| *v = [0.0; 2]);
        }
        let mut e = 0.0;
        for t in 0..self.triangles.len() {
            let j = self.jacobian(x, t);
            let area = self.area[t];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            let tr = j[0][0] * j[0][0] + j[0][1] * j[0][1] + j[1][0] * j[1][0] + j[1][1] * j[1][1];
            let c = chi(det, eps);
            let f = tr / c;
            let h = (det * det + 1.0) / c;
            e += area * ((1.0 - THETA) * f + THETA * h);
            let Some(g) = grad.as_deref_mut() else { continue };
            // dE/dJ = (1−θ)(2J − f χ′ cof J)/χ + θ(2 det − h χ′) cof J / χ.
            let cd = chi_deriv(det, eps);
            let cof = [[j[1][1], -j[1][0]], [-j[0][1], j[0][0]]];
            let kf = ((1.0 - THETA) * (-f * cd) + THETA * (2.0 * det - h * cd)) / c;
            let ks = (1.0 - THETA) * 2.0 / c;
            let mut dj = [[0.0; 2]; 2];
            for r in 0..2 {
                for s in 0..2 {
                    dj[r][s] = area * (ks * j[r][s] + kf * cof[r][s]);
                }
            }
            let gr = &self.grads[t];
            for (i, &v) in self.triangles[t].iter().enumerate() {
                for k in 0..2 {
                    g[v][k] += dj[k][0] * gr[i][0] + dj[k][1] * gr[i][1];
                }
            }
        }
        e
    }
}

fn scatter(p: &Scaled, z: &[f64], x: &mut [[f64; 2]]) {
    for (slot, &v) in p.free.iter().enumerate() {
        x[v] = [z[2 * slot], z[2 * slot + 1]];
    }
}

/// Minimises E_ε from x by L-BFGS ([`geometry::lbfgs`]) to ‖∇E‖ ≤ GTOL·√dofs or `iterations`;
/// returns the final energy and the iterations used. x ends at the last accepted point.
fn minimise(
    p: &Scaled,
    x: &mut [[f64; 2]],
    eps: f64,
    iterations: usize,
    st: &mut Lbfgs,
    full: &mut [[f64; 2]],
) -> (f64, usize) {
    let mut z: Vec<f64> = p.free.iter().flat_map(|&v| x[v]).collect();
    let tol = GTOL * (z.len() as f64).sqrt();
    st.minimise(&mut z, iterations, tol, &mut |z, g| {
        scatter(p, z, x);
        match g {
            None => p.energy(x, eps, None),
            Some(g) => {
                let e = p.energy(x, eps, Some(full));
                for (slot, &v) in p.free.iter().enumerate() {
                    g[2 * slot] = full[v][0];
                    g[2 * slot + 1] = full[v][1];
                }
                e
            }
        }
    })
}

/// Untangles `x` (free vertices move); true when every triangle ends with det J > 0.
pub fn untangle(p: &Problem, x: &mut [[f64; 2]]) -> bool {
    if p.triangles.is_empty() {
        return true;
    }
    // Scale to a box of side BOX: J and det J do not change, areas and gradients do.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for v in x.iter() {
        for k in 0..2 {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    let side = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    if !(side > 0.0) || !side.is_finite() {
        return false;
    }
    let sc = BOX / side;
    let mut xs: Vec<[f64; 2]> = x.iter().map(|v| [(v[0] - lo[0]) * sc, (v[1] - lo[1]) * sc]).collect();
    let grads = p
        .rest
        .iter()
        .map(|(r, _)| {
            // Rows of R (rest edge matrix inverse) are ∇φ_b, ∇φ_c; ∇φ_a = −(∇φ_b + ∇φ_c).
            let (b, c) = ([r[0][0] / sc, r[0][1] / sc], [r[1][0] / sc, r[1][1] / sc]);
            [[-(b[0] + c[0]), -(b[1] + c[1])], b, c]
        })
        .collect();
    let area = p.rest.iter().map(|(_, a)| a * sc * sc).collect();
    let free: Vec<usize> = (0..x.len()).filter(|&v| p.free[v]).collect();
    let sp = Scaled { triangles: p.triangles, grads, area, free };
    if sp.free.is_empty() {
        return sp.min_det(&xs) > 0.0;
    }
    let mut st = Lbfgs::new(2 * sp.free.len(), MEMORY);
    let mut full = vec![[0.0; 2]; xs.len()];
    let mut eps = 1.0;
    let mut spent = 0;
    let mut free_rounds = 0;
    let mut rounds = 0;
    let mut ok = false;
    while spent < BUDGET {
        let e_prev = sp.energy(&xs, eps, None);
        let (e, used) = minimise(&sp, &mut xs, eps, INNER.min(BUDGET - spent), &mut st, &mut full);
        spent += used.max(1);
        let md = sp.min_det(&xs);
        if md > 0.0 {
            ok = true;
            // Foldover-free is the goal; a few more rounds polish the shapes, and more while a
            // triangle is nearly flat (the barrier lets squeezed triangles approach zero area;
            // given room, the energy spreads them out again).
            free_rounds += 1;
            let flat = md < POLISH_DET;
            if (!flat && ((e_prev - e).abs() / e < 1e-5 || free_rounds >= 3)) || free_rounds >= MAX_POLISH {
                break;
            }
        }
        // The paper's schedule: shrink ε in proportion to the energy decrease, and to what the
        // smallest determinant allows.
        // None: ε is at its floor with a fold left, and this free set has no foldover-free
        // placement (e.g. a vertex whose neighbours are all fixed and do not see each other).
        let Some(next) = next_eps(e, e_prev, md, eps, SIGMA_MIN) else { break };
        eps = next;
        rounds += 1;
        if rounds >= MAX_ROUNDS {
            break;
        }
    }
    if !ok {
        ok = sp.min_det(&xs) > 0.0;
    }
    for (v, s) in x.iter_mut().zip(&xs) {
        *v = [s[0] / sc + lo[0], s[1] / sc + lo[1]];
    }
    // Unscaling can round a tiny positive area to zero; the caller re-checks in its frame.
    ok
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fan of six triangles around one free centre, its boundary a regular hexagon, with the
    /// centre pushed far outside: every triangle but a few is inverted, and untangling must
    /// bring the centre back inside.
    #[test]
    fn a_folded_fan_is_untangled() {
        let mut x: Vec<[f64; 2]> = (0..6)
            .map(|i| {
                let a = std::f64::consts::PI / 3.0 * i as f64;
                [a.cos(), a.sin()]
            })
            .collect();
        x.push([3.0, 2.5]);
        let tris: Vec<[usize; 3]> = (0..6).map(|i| [6, i, (i + 1) % 6]).collect();
        let eq = rest_shape([0.0; 3], [1.0, 0.0, 0.0], [0.5, 0.75f64.sqrt(), 0.0], 1.0);
        let rest = vec![eq; 6];
        let free: Vec<bool> = (0..7).map(|v| v == 6).collect();
        let p = Problem { triangles: &tris, rest: &rest, free: &free };
        let sc = Scaled {
            triangles: &tris,
            grads: rest.iter().map(|(r, _)| [[-(r[0][0] + r[1][0]), -(r[0][1] + r[1][1])], r[0], r[1]]).collect(),
            area: rest.iter().map(|r| r.1).collect(),
            free: vec![6],
        };
        assert!(sc.min_det(&x) < 0.0);
        assert!(untangle(&p, &mut x));
        assert!(sc.min_det(&x) > 0.0);
        // By symmetry the optimum is the centre.
        assert!(x[6][0].hypot(x[6][1]) < 1e-3, "{:?}", x[6]);
    }

    /// The gradient matches central differences of the energy.
    #[test]
    fn gradient_matches_differences() {
        let x = vec![[0.0, 0.0], [1.0, 0.1], [0.2, 1.0], [0.9, 0.8]];
        let tris = [[0, 1, 2], [1, 3, 2]];
        let rest = [rest_shape([0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1.0); 2];
        let sc = Scaled {
            triangles: &tris,
            grads: rest.iter().map(|(r, _)| [[-(r[0][0] + r[1][0]), -(r[0][1] + r[1][1])], r[0], r[1]]).collect(),
            area: rest.iter().map(|r| r.1).collect(),
            free: vec![0, 1, 2, 3],
        };
        let mut g = vec![[0.0; 2]; 4];
        let eps = 0.3;
        sc.energy(&x, eps, Some(&mut g));
        for v in 0..4 {
            for k in 0..2 {
                let (mut a, mut b) = (x.clone(), x.clone());
                a[v][k] += 1e-6;
                b[v][k] -= 1e-6;
                let fd = (sc.energy(&a, eps, None) - sc.energy(&b, eps, None)) / 2e-6;
                assert!((fd - g[v][k]).abs() < 1e-5 * (1.0 + fd.abs()), "{v} {k}: {fd} vs {}", g[v][k]);
            }
        }
    }

    #[test]
    fn slivers_get_an_equilateral_rest_shape() {
        let (_, a) = rest_shape([0.0; 3], [1.0, 0.0, 0.0], [0.5, 1e-4, 0.0], 1.0);
        assert!((a - 3f64.sqrt() / 4.0 * (1.0f64 + 2.0 * 0.5f64.hypot(1e-4)).powi(2) / 9.0).abs() < 1e-9);
    }
}
