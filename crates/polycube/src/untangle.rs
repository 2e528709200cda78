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
//! with θ = 1/128, by L-BFGS over the interior vertices, lowering ε between minimisations as
//! the paper does: χ regularises det J > 0, and as ε → 0 every triangle is pushed to positive
//! area while the first term keeps shapes close to the surface's. The boundary never moves.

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

fn chi(d: f64, eps: f64) -> f64 {
    0.5 * (d + (eps * eps + d * d).sqrt())
}

fn chi_deriv(d: f64, eps: f64) -> f64 {
    0.5 * (1.0 + d / (eps * eps + d * d).sqrt())
}

/// Jacobian of triangle t at positions x.
fn jacobian(p: &Problem, x: &[[f64; 2]], t: usize) -> [[f64; 2]; 2] {
    let [a, b, c] = p.triangles[t];
    let e = [[x[b][0] - x[a][0], x[c][0] - x[a][0]], [x[b][1] - x[a][1], x[c][1] - x[a][1]]];
    let r = p.rest[t].0;
    [
        [e[0][0] * r[0][0] + e[0][1] * r[1][0], e[0][0] * r[0][1] + e[0][1] * r[1][1]],
        [e[1][0] * r[0][0] + e[1][1] * r[1][0], e[1][0] * r[0][1] + e[1][1] * r[1][1]],
    ]
}

/// Energy, and its gradient into `g` when given.
fn energy(p: &Problem, x: &[[f64; 2]], eps: f64, mut g: Option<&mut [[f64; 2]]>) -> f64 {
    if let Some(g) = g.as_deref_mut() {
        g.iter_mut().for_each(|v| *v = [0.0; 2]);
    }
    let mut e = 0.0;
    for t in 0..p.triangles.len() {
        let j = jacobian(p, x, t);
        let area = p.rest[t].1;
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let tr = j[0][0].powi(2) + j[0][1].powi(2) + j[1][0].powi(2) + j[1][1].powi(2);
        let c = chi(det, eps);
        let f = tr / c;
        let h = (det * det + 1.0) / c;
        e += area * ((1.0 - THETA) * f + THETA * h);
        let Some(g) = g.as_deref_mut() else { continue };
        let cd = chi_deriv(det, eps);
        // dE/dJ = (1−θ)(2J/χ − tr χ′/χ² cof J) + θ(2 det/χ − (det²+1) χ′/χ²) cof J.
        let cof = [[j[1][1], -j[1][0]], [-j[0][1], j[0][0]]];
        let kf = (1.0 - THETA) * (-tr * cd / (c * c)) + THETA * (2.0 * det / c - (det * det + 1.0) * cd / (c * c));
        let mut dj = [[0.0; 2]; 2];
        for r in 0..2 {
            for s in 0..2 {
                dj[r][s] = area * ((1.0 - THETA) * 2.0 * j[r][s] / c + kf * cof[r][s]);
            }
        }
        // J = E R with E = [x_b − x_a, x_c − x_a]: dE/dE = dJ Rᵀ.
        let rm = p.rest[t].0;
        let de = [
            [dj[0][0] * rm[0][0] + dj[0][1] * rm[0][1], dj[0][0] * rm[1][0] + dj[0][1] * rm[1][1]],
            [dj[1][0] * rm[0][0] + dj[1][1] * rm[0][1], dj[1][0] * rm[1][0] + dj[1][1] * rm[1][1]],
        ];
        let [a, b, cc] = p.triangles[t];
        for k in 0..2 {
            g[b][k] += de[k][0];
            g[cc][k] += de[k][1];
            g[a][k] -= de[k][0] + de[k][1];
        }
    }
    if let Some(g) = g {
        for (v, gv) in g.iter_mut().enumerate() {
            if !p.free[v] {
                *gv = [0.0; 2];
            }
        }
    }
    e
}

/// The smallest det J.
fn min_det(p: &Problem, x: &[[f64; 2]]) -> f64 {
    (0..p.triangles.len())
        .map(|t| {
            let j = jacobian(p, x, t);
            j[0][0] * j[1][1] - j[0][1] * j[1][0]
        })
        .fold(f64::INFINITY, f64::min)
}

/// L-BFGS (10 pairs, backtracking Armijo line search) on E_ε; returns the final energy and
/// the iterations used.
fn lbfgs(p: &Problem, x: &mut [[f64; 2]], eps: f64, iterations: usize) -> (f64, usize) {
    let mut used = 0;
    let n = x.len();
    let flat = |v: &[[f64; 2]]| -> Vec<f64> { v.iter().flatten().copied().collect() };
    let mut g = vec![[0.0; 2]; n];
    let mut e = energy(p, x, eps, Some(&mut g));
    let mut hist: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::new();
    for _ in 0..iterations {
        used += 1;
        let gf = flat(&g);
        let gnorm = gf.iter().map(|v| v * v).sum::<f64>().sqrt();
        if gnorm < 1e-10 * (1.0 + e.abs()) {
            break;
        }
        // Two-loop recursion.
        let mut q = gf.clone();
        let mut alphas = Vec::with_capacity(hist.len());
        for (s, y, rho) in hist.iter().rev() {
            let a = rho * s.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
            q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= a * yi);
            alphas.push(a);
        }
        if let Some((s, y, _)) = hist.last() {
            let gamma = s.iter().zip(y).map(|(a, b)| a * b).sum::<f64>() / y.iter().map(|v| v * v).sum::<f64>();
            q.iter_mut().for_each(|v| *v *= gamma);
        } else {
            let scale = 1.0 / gnorm.max(1e-300);
            q.iter_mut().for_each(|v| *v *= scale * 1e-2);
        }
        for ((s, y, rho), a) in hist.iter().zip(alphas.iter().rev()) {
            let b = rho * y.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>();
            q.iter_mut().zip(s).for_each(|(qi, si)| *qi += (a - b) * si);
        }
        let dir: Vec<f64> = q.iter().map(|v| -v).collect();
        let slope: f64 = dir.iter().zip(&gf).map(|(a, b)| a * b).sum();
        let dir = if slope < 0.0 { dir } else { gf.iter().map(|v| -v * 1e-2 / gnorm.max(1e-300)).collect() };
        let slope: f64 = dir.iter().zip(&gf).map(|(a, b)| a * b).sum();
        let x0: Vec<[f64; 2]> = x.to_vec();
        let mut step = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            for (i, xi) in x.iter_mut().enumerate() {
                xi[0] = x0[i][0] + step * dir[2 * i];
                xi[1] = x0[i][1] + step * dir[2 * i + 1];
            }
            let en = energy(p, x, eps, None);
            if en.is_finite() && en <= e + 1e-4 * step * slope {
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            x.copy_from_slice(&x0);
            break;
        }
        let g0 = gf;
        let e_new = energy(p, x, eps, Some(&mut g));
        let s: Vec<f64> = x.iter().zip(&x0).flat_map(|(a, b)| [a[0] - b[0], a[1] - b[1]]).collect();
        let y: Vec<f64> = flat(&g).iter().zip(&g0).map(|(a, b)| a - b).collect();
        let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
        if sy > 1e-300 {
            hist.push((s, y, 1.0 / sy));
            if hist.len() > 10 {
                hist.remove(0);
            }
        }
        let done = (e - e_new).abs() < 1e-9 * e.abs().max(1e-300);
        e = e_new;
        if done {
            break;
        }
    }
    (e, used)
}

/// L-BFGS iterations one call may spend (a fold that resists this long is left for the
/// caller to report).
const BUDGET: usize = 20_000;

/// Untangles `x` (free vertices move); true when every triangle ends with det J > 0.
pub fn untangle(p: &Problem, x: &mut [[f64; 2]]) -> bool {
    let mut spent = 0;
    if p.triangles.is_empty() {
        return true;
    }
    let md = min_det(p, x);
    let mut eps = if md > 0.0 { 1e-9 } else { (1e-3f64).max(2.0 * (-md).max(0.0)) };
    let mut e_prev = energy(p, x, eps, None);
    let mut free_rounds = 0;
    for _ in 0..100 {
        if spent >= BUDGET {
            break;
        }
        let (e, used) = lbfgs(p, x, eps, 200.min(BUDGET - spent));
        spent += used;
        let md = min_det(p, x);
        // The paper's schedule: shrink ε in proportion to the energy decrease, and to what the
        // smallest determinant allows.
        let sigma = (1.0 - e / e_prev).max(0.1);
        let mu = (1.0 - sigma) * chi(md, eps);
        eps = if md < mu { 2.0 * (mu * (mu - md)).max(0.0).sqrt() } else { 1e-13 };
        // Foldover-free is the goal; three more rounds after it polish the shapes.
        if md > 0.0 {
            free_rounds += 1;
            if ((e_prev - e) / e).abs() < 1e-4 || free_rounds > 3 {
                return true;
            }
        }
        e_prev = energy(p, x, eps, None);
    }
    min_det(p, x) > 0.0
}
