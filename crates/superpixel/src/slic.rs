//! SLIC superpixels (Achanta et al., "SLIC superpixels compared to state-of-the-art superpixel
//! methods", TPAMI 34(11), 2012), the baseline the adaptive method is measured against.
//!
//! As in the paper and its reference code (SLIC.cpp, `PerformSuperpixelSLIC`):
//! 1. K grid seeds with interval S = √(N/K), each moved to the lowest gradient position of its
//!    3×3 neighbourhood, G(x, y) = ‖I(x+1, y) − I(x−1, y)‖² + ‖I(x, y+1) − I(x, y−1)‖² in Lab;
//! 2. each pixel is assigned to the centre minimising D² = d_c² + (d_s / S)²·m² among the
//!    centres whose 2S×2S window covers it (d_c in Lab, d_s in pixels, m the compactness);
//! 3. every centre moves to the mean (L, a, b, x, y) of its pixels; 2–3 repeat a fixed number of
//!    times (10 in the paper);
//! 4. connectivity is enforced ([`enforce_connectivity`]) with minimum size `min_size_factor`·S²
//!    (the reference code merges components of at most S²/4 pixels).
//!
//! The colour space is plain CIELAB in float, L ∈ [0, 100] ([`LabImage`]), with no smoothing,
//! so m = 10 means what it means in the paper. (OpenCV's SLIC works on 8-bit Lab, L scaled by
//! 255/100 and a, b offset, after a 3×3 blur; scikit-image's on float Lab after an optional
//! Gaussian.)
//!
//! Where this departs from the reference code, and why:
//! - The grid is nx × ny cells of size sx × sy = (w/nx) × (h/ny), with nx·ny chosen so the seed
//!   count is within 2% of K where the image shape allows it and the cells are as square as
//!   possible; the reference rounds w/S and h/S, which can miss K by 10% or more. S = √(sx·sy)
//!   normalises d_s, and the search window is ±sx × ±sy (2S×2S for square cells), so the
//!   windows always cover the image at the start.
//! - The assignment is computed row by row (each row takes the centres whose window covers it,
//!   found through the grid cells of the neighbouring grid rows, and sweeps their spans in
//!   index order) instead of centre by centre over whole windows: the same result, but rows
//!   are independent, so they run in parallel and the output does not depend on the thread
//!   count. Ties go to the lower centre index, as in the reference's strict `<` over centres
//!   in index order. A pixel no window covers keeps its previous label, as in the reference.
//! - The gradient uses clamped neighbours at the border (the reference sets it to 0 there, so
//!   seeds near the border were drawn onto it).
//! - A centre that lost all its pixels stays where it is (the reference moved it to (0, 0)).
//! - `residual` records, per iteration, the mean spatial distance (pixels) each centre moved
//!   in the update — the paper's residual error E, averaged over centres instead of summed.
//!
//! The number of superpixels produced follows K closely on smooth or piecewise-flat images
//! (within a few % from K = 50 to 2000 at 481×321). On strongly textured images at m = 10 and
//! small K it falls short: the colour term outweighs (d_s/S)·m, clusters shatter into pieces
//! smaller than S²/4 and those are merged away (BSDS 147091: 40 for K = 50, 174 for K = 200,
//! within 7% from K = 400 on; with m = 20 within 10% from K = 50). That is SLIC's behaviour,
//! not corrected here.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::connectivity::enforce_connectivity;
use crate::error::{SuperpixelError, invalid};
use crate::lab_image::LabImage;

/// SLIC parameters with the paper's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SlicParams {
    /// Requested number of superpixels K (1 ≤ K ≤ pixels).
    pub count: usize,
    /// Compactness m, weighing the spatial against the colour distance (Lab units; 10).
    pub compactness: f64,
    /// Assignment/update iterations (10, which the paper finds enough for most images).
    pub iterations: usize,
    /// Connected components smaller than this factor times S² pixels are merged into a
    /// neighbour (1/4, as the reference code).
    pub min_size_factor: f64,
}

impl Default for SlicParams {
    fn default() -> Self {
        SlicParams { count: 400, compactness: 10.0, iterations: 10, min_size_factor: 0.25 }
    }
}

/// SLIC result.
#[derive(Debug, Clone, Serialize)]
pub struct SlicOutput {
    /// Superpixel of every pixel (`w·h`, x fastest), `0..superpixels` in raster order of first
    /// pixel; every superpixel is one 4-connected region.
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// Number of superpixels after the connectivity step.
    pub superpixels: usize,
    /// Grid seeds `[nx, ny]`; nx·ny is the number of clusters before the connectivity step.
    pub grid: [usize; 2],
    /// Iterations run.
    pub iterations: usize,
    /// Mean distance in pixels the centres moved in each iteration's update.
    pub residual: Vec<f64>,
}

/// A cluster centre: L, a, b, x, y.
type Centre = [f64; 5];

/// Runs SLIC on `img`.
///
/// Errors (`InvalidParameter`): K = 0 or more than the pixel count, m not positive and
/// finite, `min_size_factor` negative or not finite.
///
/// ```
/// use superpixel::{LabImage, SlicParams, evaluate, slic};
/// // 60×40: a red left part and a green right part, split at x = 27
/// let lab = (0..60 * 40).map(|i| if i % 60 < 27 { [50.0, 60.0, 40.0] } else { [70.0, -50.0, 50.0] }).collect();
/// let img = LabImage::new([60, 40], lab)?;
/// let out = slic(&img, &SlicParams { count: 24, ..Default::default() })?;
/// let truth: Vec<u32> = (0..60 * 40).map(|i| (i % 60 >= 27) as u32).collect();
/// let m = evaluate(&out.labels, &truth, img.dims, 2)?;
/// assert!(m.br == 1.0 && m.ue_np == 0.0, "no superpixel straddles the edge");
/// # Ok::<(), superpixel::SuperpixelError>(())
/// ```
pub fn slic(img: &LabImage, p: &SlicParams) -> Result<SlicOutput, SuperpixelError> {
    let [w, h] = img.dims;
    let n = img.len();
    if p.count == 0 || p.count > n {
        return Err(invalid("count", format!("{} superpixels requested for {n} pixels", p.count)));
    }
    if !(p.compactness > 0.0 && p.compactness.is_finite()) {
        return Err(invalid("compactness", format!("{} (must be positive and finite)", p.compactness)));
    }
    if !(p.min_size_factor >= 0.0 && p.min_size_factor.is_finite()) {
        return Err(invalid("min_size_factor", format!("{} (must be ≥ 0 and finite)", p.min_size_factor)));
    }
    let [nx, ny] = grid_shape(w, h, p.count);
    let (sx, sy) = (w as f64 / nx as f64, h as f64 / ny as f64);
    let s = (sx * sy).sqrt();
    let grid = Grid { nx, ny, sx, sy };

    let mut centres = seeds(img, &grid);
    // Before the first assignment every pixel belongs to its grid cell.
    let mut labels: Vec<u32> = (0..n).map(|i| grid.bucket((i % w) as f64, (i / w) as f64) as u32).collect();
    let spatial_weight = (p.compactness / s).powi(2);
    let mut residual = Vec::with_capacity(p.iterations);
    for _ in 0..p.iterations {
        let buckets = Buckets::new(&grid, &centres);
        let a = Assign { img, grid: &grid, centres: &centres, buckets: &buckets, spatial_weight };
        labels
            .par_chunks_mut(w)
            .enumerate()
            .for_each_init(|| (Vec::new(), Vec::new()), |scratch, (y, row)| assign_row(&a, y, row, scratch));
        residual.push(update(img, &labels, &mut centres));
    }

    let min_size = (p.min_size_factor * s * s).round() as usize;
    let superpixels = enforce_connectivity(&mut labels, [w, h], min_size)?;
    Ok(SlicOutput { labels, superpixels, grid: [nx, ny], iterations: p.iterations, residual })
}

/// The seed grid: nx × ny cells of sx × sy pixels.
struct Grid {
    nx: usize,
    ny: usize,
    sx: f64,
    sy: f64,
}

impl Grid {
    fn cell(&self, x: f64, y: f64) -> (usize, usize) {
        // clamped: centres are means of pixel coordinates, so in [0, w−1], but rounding may touch nx
        (((x / self.sx) as usize).min(self.nx - 1), ((y / self.sy) as usize).min(self.ny - 1))
    }

    fn bucket(&self, x: f64, y: f64) -> usize {
        let (i, j) = self.cell(x, y);
        j * self.nx + i
    }
}

/// nx × ny with nx ≤ w, ny ≤ h minimising |nx·ny − K|/K + |ln(cell aspect)|/4: a cell
/// aspect of 1.5 weighs as much as a 10% count error, so the count stays close to K while
/// cells stay near square, and thin images still get K cells in a row.
fn grid_shape(w: usize, h: usize, k: usize) -> [usize; 2] {
    let mut best = ([1, 1], f64::INFINITY);
    for nx in 1..=w.min(k) {
        let ny = ((k as f64 / nx as f64).round() as usize).clamp(1, h);
        let err = (nx * ny).abs_diff(k) as f64 / k as f64;
        let aspect = ((w as f64 / nx as f64) / (h as f64 / ny as f64)).ln().abs();
        let score = err + aspect / 4.0;
        if score < best.1 {
            best = ([nx, ny], score);
        }
    }
    best.0
}

/// Grid-cell centres moved to the lowest gradient in their 3×3 neighbourhood.
fn seeds(img: &LabImage, g: &Grid) -> Vec<Centre> {
    let [w, h] = img.dims;
    let at = |x: usize, y: usize| img.lab[y * w + x];
    let dist2 = |a: [f64; 3], b: [f64; 3]| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>();
    let gradient = |x: usize, y: usize| {
        let (xl, xr) = (x.saturating_sub(1), (x + 1).min(w - 1));
        let (yu, yd) = (y.saturating_sub(1), (y + 1).min(h - 1));
        dist2(at(xr, y), at(xl, y)) + dist2(at(x, yd), at(x, yu))
    };
    let mut out = Vec::with_capacity(g.nx * g.ny);
    for j in 0..g.ny {
        for i in 0..g.nx {
            let x0 = (((i as f64 + 0.5) * g.sx) as usize).min(w - 1);
            let y0 = (((j as f64 + 0.5) * g.sy) as usize).min(h - 1);
            let (mut bx, mut by, mut bg) = (x0, y0, gradient(x0, y0));
            // the reference's neighbour order; strict < keeps the first minimum
            for (dx, dy) in [(-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1)] {
                let (x, y) = (x0 as isize + dx, y0 as isize + dy);
                if x < 0 || y < 0 || x >= w as isize || y >= h as isize {
                    continue;
                }
                let gr = gradient(x as usize, y as usize);
                if gr < bg {
                    (bx, by, bg) = (x as usize, y as usize, gr);
                }
            }
            let [l, a, b] = at(bx, by);
            out.push([l, a, b, bx as f64, by as f64]);
        }
    }
    out
}

/// Centres binned by grid cell (CSR, cells row by row), so that a row finds every centre whose
/// window covers it in the grid rows next to its own.
struct Buckets {
    start: Vec<usize>,
    items: Vec<u32>,
}

impl Buckets {
    fn new(g: &Grid, centres: &[Centre]) -> Self {
        let cells = g.nx * g.ny;
        let of: Vec<usize> = centres.iter().map(|c| g.bucket(c[3], c[4])).collect();
        let mut start = vec![0usize; cells + 1];
        for &b in &of {
            start[b + 1] += 1;
        }
        for i in 0..cells {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; centres.len()];
        for (k, &b) in of.iter().enumerate() {
            items[fill[b]] = k as u32;
            fill[b] += 1;
        }
        Buckets { start, items }
    }
}

/// What every row's assignment reads.
struct Assign<'a> {
    img: &'a LabImage,
    grid: &'a Grid,
    centres: &'a [Centre],
    buckets: &'a Buckets,
    spatial_weight: f64,
}

/// Assigns one row: the centres whose window covers the row, in increasing index, each sweep
/// their ±sx span of the row keeping the strictly smaller distance — the reference's
/// per-centre window loop restricted to one row, so rows are independent and ties still go to
/// the lower index.
fn assign_row(a: &Assign, y: usize, row: &mut [u32], scratch: &mut (Vec<f64>, Vec<u32>)) {
    let Assign { img, grid: g, centres, buckets, spatial_weight } = *a;
    let w = img.dims[0];
    let yf = y as f64;
    let (_, cj) = g.cell(0.0, yf);
    let (dist, cand) = scratch;
    cand.clear();
    for j in cj.saturating_sub(1)..=(cj + 1).min(g.ny - 1) {
        let cells = buckets.start[j * g.nx]..buckets.start[(j + 1) * g.nx];
        cand.extend(buckets.items[cells].iter().filter(|&&k| (yf - centres[k as usize][4]).abs() < g.sy));
    }
    cand.sort_unstable();
    dist.clear();
    dist.resize(w, f64::INFINITY);
    let lab = &img.lab[y * w..(y + 1) * w];
    for &k in cand.iter() {
        let c = &centres[k as usize];
        let dy = yf - c[4];
        let dy2 = dy * dy;
        // integer x with |x − cx| < sx
        let lo = ((c[3] - g.sx).floor() + 1.0).max(0.0) as usize;
        let hi = (((c[3] + g.sx).ceil() - 1.0) as usize).min(w - 1);
        for x in lo..=hi {
            let dx = x as f64 - c[3];
            let p = lab[x];
            let d = (p[0] - c[0]).powi(2)
                + (p[1] - c[1]).powi(2)
                + (p[2] - c[2]).powi(2)
                + (dx * dx + dy2) * spatial_weight;
            if d < dist[x] {
                dist[x] = d;
                row[x] = k;
            }
        }
    }
}

/// Moves every centre to the mean (L, a, b, x, y) of its pixels; returns the mean spatial move.
/// Sequential in raster order: cheap next to the assignment, and the sums do not depend on the
/// thread count.
fn update(img: &LabImage, labels: &[u32], centres: &mut [Centre]) -> f64 {
    let w = img.dims[0];
    let mut sums = vec![[0.0f64; 6]; centres.len()];
    for (y, (row, lab_row)) in labels.chunks(w).zip(img.lab.chunks(w)).enumerate() {
        for (x, (&k, lab)) in row.iter().zip(lab_row).enumerate() {
            let s = &mut sums[k as usize];
            s[0] += lab[0];
            s[1] += lab[1];
            s[2] += lab[2];
            s[3] += x as f64;
            s[4] += y as f64;
            s[5] += 1.0;
        }
    }
    let mut moved = 0.0;
    for (c, s) in centres.iter_mut().zip(&sums) {
        if s[5] == 0.0 {
            continue;
        }
        let new = [s[0] / s[5], s[1] / s[5], s[2] / s[5], s[3] / s[5], s[4] / s[5]];
        moved += (new[3] - c[3]).hypot(new[4] - c[4]);
        *c = new;
    }
    moved / centres.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_counts_track_k() {
        for k in [1, 2, 7, 50, 100, 400, 800, 1200, 2000] {
            let [nx, ny] = grid_shape(481, 321, k);
            let err = (nx * ny).abs_diff(k) as f64 / k as f64;
            assert!(err <= 0.05 || k < 10, "K = {k}: {nx}×{ny}");
        }
        assert_eq!(grid_shape(1, 1, 1), [1, 1]);
        assert_eq!(grid_shape(1000, 1, 10), [10, 1]);
        assert_eq!(grid_shape(1, 1000, 10), [1, 10]);
        assert_eq!(grid_shape(481, 321, 400), [25, 16]);
        assert_eq!(grid_shape(481, 321, 7), [3, 2], "near-square cells beat an exact count of strips");
    }
}
