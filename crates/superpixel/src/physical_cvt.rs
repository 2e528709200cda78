//! The density-weighted CVT in the image plane (thesis 3.3.2, Fig. 3.1 d–e): Lloyd's method on
//! the pixel grid, independent of colour. Each pixel goes to its nearest generator (Euclidean,
//! in pixel coordinates) and each generator moves to the ρ-weighted mean of its pixels.
//!
//! Nearest generators are found exactly through a bucket grid of the generators (rings of
//! buckets are searched until no closer generator can lie outside them), each pixel on its own,
//! rows in parallel — so the labels do not depend on the thread count. Ties go to the lower
//! generator index. The energy Σ ρ_i ‖x_i − g_{l(i)}‖², measured after each assignment, is
//! non-increasing (Lloyd); the run stops when no generator moves more than `tolerance` pixels,
//! when the energy changes by less than ε relatively, or at the iteration cap. Cells of 64
//! pixels or more start on the 2×2-binned density (coarse to fine; the last 4 iterations at
//! full resolution).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{SuperpixelError, invalid};

/// Lloyd parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LloydParams {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Stop when no generator moves more than this (pixels).
    pub tolerance: f64,
    /// Stop when the relative energy change is below ε.
    pub epsilon: f64,
}

impl Default for LloydParams {
    fn default() -> Self {
        LloydParams { max_iterations: 15, tolerance: 0.1, epsilon: 1e-4 }
    }
}

/// The CVT in the plane.
#[derive(Debug, Clone, Serialize)]
pub struct PlaneCvt {
    /// Generator of each pixel, x fastest.
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// Final generator positions (x, y); the first and last assignments use these.
    #[serde(skip)]
    pub generators: Vec<[f64; 2]>,
    /// Energy after each assignment.
    pub energy: Vec<f64>,
    /// Lloyd iterations done.
    pub iterations: usize,
}

/// Exact nearest-generator queries on a grid of buckets.
pub(crate) struct Buckets {
    size: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Buckets {
    pub(crate) fn new(dims: [usize; 2], gens: &[[f64; 2]]) -> Self {
        let [w, h] = dims;
        let size = ((w * h) as f64 / gens.len().max(1) as f64).sqrt().max(1.0);
        let nx = (w as f64 / size).ceil().max(1.0) as usize;
        let ny = (h as f64 / size).ceil().max(1.0) as usize;
        let cell = |g: &[f64; 2]| {
            let bx = ((g[0] / size).floor().max(0.0) as usize).min(nx - 1);
            let by = ((g[1] / size).floor().max(0.0) as usize).min(ny - 1);
            by * nx + bx
        };
        let mut count = vec![0u32; nx * ny + 1];
        for g in gens {
            count[cell(g) + 1] += 1;
        }
        for i in 0..nx * ny {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; gens.len()];
        for (k, g) in gens.iter().enumerate() {
            let c = cell(g);
            items[fill[c] as usize] = k as u32;
            fill[c] += 1;
        }
        Buckets { size, nx, ny, start: count, items }
    }

    /// Every generator within `reach` of `c` (with its position; a few just beyond it may come
    /// too), in bucket order.
    pub(crate) fn within(&self, gens: &[[f64; 2]], c: [f64; 2], reach: f64, out: &mut Vec<(u32, [f64; 2])>) {
        // Squared distances against a slightly widened reach: no square root, and rounding
        // cannot drop a generator at the edge (an extra one only costs a comparison).
        let r2 = reach * reach * (1.0 + 1e-9);
        let lo = |v: f64, n: usize| (((v - reach) / self.size).floor().max(0.0) as usize).min(n - 1);
        let hi = |v: f64, n: usize| (((v + reach) / self.size).floor().max(0.0) as usize).min(n - 1);
        for j in lo(c[1], self.ny)..=hi(c[1], self.ny) {
            for i in lo(c[0], self.nx)..=hi(c[0], self.nx) {
                let b = j * self.nx + i;
                for &k in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
                    let g = gens[k as usize];
                    if (g[0] - c[0]).powi(2) + (g[1] - c[1]).powi(2) <= r2 {
                        out.push((k, g));
                    }
                }
            }
        }
    }

    /// The nearest generator to (x, y); ties to the lower index.
    pub(crate) fn nearest(&self, gens: &[[f64; 2]], x: f64, y: f64) -> u32 {
        let bx = ((x / self.size).floor().max(0.0) as usize).min(self.nx - 1) as isize;
        let by = ((y / self.size).floor().max(0.0) as usize).min(self.ny - 1) as isize;
        let (mut best, mut best_d) = (u32::MAX, f64::INFINITY);
        let max_r = self.nx.max(self.ny) as isize;
        for r in 0..=max_r {
            for j in (by - r)..=(by + r) {
                if j < 0 || j >= self.ny as isize {
                    continue;
                }
                let on_edge_row = j == by - r || j == by + r;
                let step = if on_edge_row || r == 0 { 1 } else { (2 * r) as usize };
                let mut i = bx - r;
                while i <= bx + r {
                    if i >= 0 && i < self.nx as isize {
                        let b = j as usize * self.nx + i as usize;
                        for &k in &self.items[self.start[b] as usize..self.start[b + 1] as usize] {
                            let g = gens[k as usize];
                            let d = (g[0] - x).powi(2) + (g[1] - y).powi(2);
                            if d < best_d || (d == best_d && k < best) {
                                best_d = d;
                                best = k;
                            }
                        }
                    }
                    i += step as isize;
                }
            }
            // Every generator outside ring r is at least r bucket widths away (the pixel sits
            // inside bucket (bx, by)), so none can beat a closer one.
            let reach = r as f64 * self.size;
            if best != u32::MAX && best_d < reach * reach {
                break;
            }
        }
        best
    }
}

/// Labels every pixel with its nearest generator (ties to the lower index).
///
/// Per bucket-sized tile of pixels the candidates are gathered once: with c the tile centre,
/// h its half-diagonal and D = min_g ‖c − g‖ + h (every pixel of the tile has a generator
/// within D), only generators with ‖c − g‖ ≤ D + h can be nearest to any of its pixels. Each
/// pixel then scans that short list — exact, and without per-pixel ring bookkeeping.
pub(crate) fn assign(dims: [usize; 2], gens: &[[f64; 2]], labels: &mut [u32]) {
    let b = Buckets::new(dims, gens);
    let [w, h] = dims;
    let tile = (b.size / 2.0).max(b.size.min(6.0)).floor().max(1.0) as usize;
    let rows: Vec<(usize, &mut [u32])> = labels.chunks_mut(w * tile).enumerate().collect();
    rows.into_par_iter().for_each(|(ty, band)| {
        let y0 = ty * tile;
        let y1 = (y0 + tile).min(h);
        let mut cand: Vec<(u32, [f64; 2])> = Vec::new();
        for x0 in (0..w).step_by(tile) {
            let x1 = (x0 + tile).min(w);
            let c = [(x0 + x1 - 1) as f64 / 2.0, (y0 + y1 - 1) as f64 / 2.0];
            let half = 0.5 * ((x1 - x0 - 1) as f64).hypot((y1 - y0 - 1) as f64);
            let near = gens[b.nearest(gens, c[0], c[1]) as usize];
            let reach = (near[0] - c[0]).hypot(near[1] - c[1]) + 2.0 * half;
            cand.clear();
            b.within(gens, c, reach, &mut cand);
            for y in y0..y1 {
                let row = &mut band[(y - y0) * w..(y - y0 + 1) * w];
                let yf = y as f64;
                for x in x0..x1 {
                    let xf = x as f64;
                    let (mut best, mut best_d) = (u32::MAX, f64::INFINITY);
                    for &(k, g) in &cand {
                        let d = (g[0] - xf).powi(2) + (g[1] - yf).powi(2);
                        if d < best_d || (d == best_d && k < best) {
                            best_d = d;
                            best = k;
                        }
                    }
                    row[x] = best;
                }
            }
        }
    });
}

/// Lloyd's method with density `rho` from `seeds`.
pub fn plane_cvt(
    dims: [usize; 2],
    rho: &[f64],
    seeds: &[[f64; 2]],
    p: &LloydParams,
) -> Result<PlaneCvt, SuperpixelError> {
    let [w, h] = dims;
    if w * h == 0 {
        return Err(SuperpixelError::Empty);
    }
    if rho.len() != w * h {
        return Err(SuperpixelError::SizeMismatch { what: "density", expected: dims, got: [rho.len(), 1] });
    }
    if seeds.is_empty() || seeds.len() > w * h {
        return Err(invalid("count", format!("{} generators for {} pixels", seeds.len(), w * h)));
    }
    if let Some(i) = rho.iter().position(|r| !(*r > 0.0) || !r.is_finite()) {
        return Err(invalid("density", format!("pixel {i} has density {} (must be positive)", rho[i])));
    }
    let mut gens = seeds.to_vec();
    // Coarse to fine: while cells span many pixels, Lloyd on the 2×2-binned density (half the
    // resolution, a quarter of the work) brings the generators close, and a few full-resolution
    // iterations finish. The energy reported is the full-resolution one.
    let mut coarse_iterations = 0;
    if w >= 32 && h >= 32 && w * h >= 64 * seeds.len() && p.max_iterations >= FINE_ITERATIONS {
        let cd = [w / 2, h / 2];
        let mut crho = vec![0.0; cd[0] * cd[1]];
        for y in 0..cd[1] {
            for x in 0..cd[0] {
                crho[y * cd[0] + x] = rho[2 * y * w + 2 * x]
                    + rho[2 * y * w + 2 * x + 1]
                    + rho[(2 * y + 1) * w + 2 * x]
                    + rho[(2 * y + 1) * w + 2 * x + 1];
            }
        }
        // Coarse pixel (i, j) sits at (2i + ½, 2j + ½) in full-resolution pixels.
        let mut cg: Vec<[f64; 2]> = gens.iter().map(|g| [(g[0] - 0.5) / 2.0, (g[1] - 0.5) / 2.0]).collect();
        let coarse = LloydParams { max_iterations: p.max_iterations, tolerance: p.tolerance / 2.0, ..*p };
        let (_, _, it) = lloyd(cd, &crho, &mut cg, &coarse);
        coarse_iterations = it;
        gens = cg.iter().map(|g| [2.0 * g[0] + 0.5, 2.0 * g[1] + 0.5]).collect();
    }
    let fine = if coarse_iterations > 0 { LloydParams { max_iterations: FINE_ITERATIONS, ..*p } } else { *p };
    let (labels, energy, fine_iterations) = lloyd(dims, rho, &mut gens, &fine);
    let iterations = coarse_iterations + fine_iterations;
    Ok(PlaneCvt { labels, generators: gens, energy, iterations })
}

/// Full-resolution Lloyd iterations after the coarse phase.
const FINE_ITERATIONS: usize = 4;

/// Lloyd's method on the grid `dims` from `gens` (moved in place): the labels, the energy after
/// each assignment and the iterations done.
fn lloyd(dims: [usize; 2], rho: &[f64], gens: &mut [[f64; 2]], p: &LloydParams) -> (Vec<u32>, Vec<f64>, usize) {
    let mut labels = vec![0u32; dims[0] * dims[1]];
    let mut energy = Vec::new();
    let mut iterations = 0;
    loop {
        assign(dims, gens, &mut labels);
        let (e, sum) = moments(dims, rho, gens, &labels);
        let converged_energy = energy.last().is_some_and(|&last: &f64| (last - e).abs() <= p.epsilon * last);
        energy.push(e);
        if iterations >= p.max_iterations || converged_energy {
            break;
        }
        let mut moved = 0.0f64;
        for (g, s) in gens.iter_mut().zip(&sum) {
            // A generator that owns no pixel stays where it is.
            if s[2] > 0.0 {
                let c = [s[0] / s[2], s[1] / s[2]];
                moved = moved.max((c[0] - g[0]).hypot(c[1] - g[1]));
                *g = c;
            }
        }
        iterations += 1;
        if moved <= p.tolerance {
            assign(dims, gens, &mut labels);
            let (e, _) = moments(dims, rho, gens, &labels);
            energy.push(e);
            break;
        }
    }
    (labels, energy, iterations)
}

/// Rows per band of the parallel sums.
const BAND_ROWS: usize = 16;

/// The energy Σ ρ‖x − g‖² of `labels` and each generator's (Σρx, Σρy, Σρ): per band of rows in
/// parallel, the bands added in order so that the sums do not depend on the thread count.
fn moments(dims: [usize; 2], rho: &[f64], gens: &[[f64; 2]], labels: &[u32]) -> (f64, Vec<[f64; 3]>) {
    let w = dims[0];
    let bands: Vec<(f64, Vec<[f64; 3]>)> = labels
        .par_chunks(w * BAND_ROWS)
        .zip(rho.par_chunks(w * BAND_ROWS))
        .enumerate()
        .map(|(b, (lab, rh))| {
            let mut sum = vec![[0.0f64; 3]; gens.len()];
            let mut e = 0.0;
            for (r, (lrow, rrow)) in lab.chunks(w).zip(rh.chunks(w)).enumerate() {
                let y = (b * BAND_ROWS + r) as f64;
                for (x, (&l, &p)) in lrow.iter().zip(rrow).enumerate() {
                    let x = x as f64;
                    let g = gens[l as usize];
                    e += p * ((x - g[0]).powi(2) + (y - g[1]).powi(2));
                    let s = &mut sum[l as usize];
                    s[0] += p * x;
                    s[1] += p * y;
                    s[2] += p;
                }
            }
            (e, sum)
        })
        .collect();
    let mut e = 0.0;
    let mut sum = vec![[0.0f64; 3]; gens.len()];
    for (be, bs) in bands {
        e += be;
        for (a, b) in sum.iter_mut().zip(bs) {
            for c in 0..3 {
                a[c] += b[c];
            }
        }
    }
    (e, sum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn buckets_find_the_true_nearest() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let dims = [57, 31];
        let gens: Vec<[f64; 2]> = (0..40).map(|_| [rng.random_range(0.0..57.0), rng.random_range(0.0..31.0)]).collect();
        let b = Buckets::new(dims, &gens);
        for y in 0..31 {
            for x in 0..57 {
                let (xf, yf) = (x as f64, y as f64);
                let brute = (0..gens.len())
                    .min_by(|&a, &c| {
                        let da = (gens[a][0] - xf).powi(2) + (gens[a][1] - yf).powi(2);
                        let dc = (gens[c][0] - xf).powi(2) + (gens[c][1] - yf).powi(2);
                        da.total_cmp(&dc).then(a.cmp(&c))
                    })
                    .unwrap();
                assert_eq!(b.nearest(&gens, xf, yf) as usize, brute, "pixel ({x}, {y})");
            }
        }
    }

    #[test]
    fn tiled_assignment_is_exact() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (dims, k) in [([57, 31], 40), ([200, 90], 300), ([13, 7], 3)] {
            let gens: Vec<[f64; 2]> = (0..k)
                .map(|_| [rng.random_range(0.0..dims[0] as f64), rng.random_range(0.0..dims[1] as f64)])
                .collect();
            let mut labels = vec![0; dims[0] * dims[1]];
            assign(dims, &gens, &mut labels);
            let b = Buckets::new(dims, &gens);
            for (i, &l) in labels.iter().enumerate() {
                let (x, y) = ((i % dims[0]) as f64, (i / dims[0]) as f64);
                assert_eq!(l, b.nearest(&gens, x, y), "{dims:?} pixel {i}");
            }
        }
    }

    #[test]
    fn lloyd_energy_never_increases_and_density_shrinks_cells() {
        let dims = [64, 48];
        let rho: Vec<f64> = (0..64 * 48).map(|i| if i % 64 > 40 { 8.0 } else { 1.0 }).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        let seeds: Vec<[f64; 2]> =
            (0..30).map(|_| [rng.random_range(0.0..64.0), rng.random_range(0.0..48.0)]).collect();
        let out =
            plane_cvt(dims, &rho, &seeds, &LloydParams { max_iterations: 60, tolerance: 0.01, epsilon: 0.0 }).unwrap();
        for w in out.energy.windows(2) {
            assert!(w[1] <= w[0] * (1.0 + 1e-12), "energy rose: {:?}", out.energy);
        }
        // Dense region: more generators per area than the sparse one.
        let dense = out.generators.iter().filter(|g| g[0] > 40.5).count() as f64 / 23.0;
        let sparse = out.generators.iter().filter(|g| g[0] <= 40.5).count() as f64 / 41.0;
        assert!(dense > 1.3 * sparse, "dense {dense} sparse {sparse}");
    }

    #[test]
    fn rejects_bad_density() {
        assert!(plane_cvt([2, 2], &[1.0, 0.0, 1.0, 1.0], &[[0.0, 0.0]], &LloydParams::default()).is_err());
        assert!(plane_cvt([2, 2], &[1.0; 3], &[[0.0, 0.0]], &LloydParams::default()).is_err());
        assert!(plane_cvt([2, 2], &[1.0; 4], &[], &LloydParams::default()).is_err());
    }
}
