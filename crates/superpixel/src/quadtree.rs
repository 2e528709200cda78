//! Seeds by quadtree decomposition (thesis 3.3.1): a cell splits while its colour varies more
//! than ε, between the levels MinL and MaxL; the seeds are the centres of the leaves.
//!
//! Level 0 is the whole image; a cell of level l splits into four by halving its width and
//! height (integer halves, so cells of a non-square image keep its aspect). A cell narrower or
//! lower than 2 pixels does not split. The two criteria of the thesis:
//! - [`Criterion::StdDev`]: √(mean ‖x − x̄‖²) over the cell in Lab (the "standard deviation of
//!   colour values"), O(1) per cell by summed-area tables of Lab and ‖Lab‖²;
//! - [`Criterion::MeanDistance`]: mean ‖x − x̄‖ over the cell, one pass over its pixels.
//!
//! The number of leaves is a step function of ε. [`for_count`] finds the ε that lands nearest
//! to a requested count by bisection, so that adaptive and uniform superpixels can be compared
//! at equal counts.

use serde::{Deserialize, Serialize};

use crate::error::{SuperpixelError, invalid};
use crate::lab_image::LabImage;

/// How a cell's colour variation is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Criterion {
    /// Root mean squared Lab distance to the cell mean.
    #[default]
    StdDev,
    /// Mean Lab distance to the cell mean.
    MeanDistance,
}

/// Quadtree parameters; defaults are the thesis' for colour images (Table 3.4: MinL 3, MaxL 6,
/// ε 10).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QuadtreeParams {
    /// Split a cell while its variation exceeds ε (Lab units).
    pub epsilon: f64,
    /// Every cell is split down to this level.
    pub min_level: u32,
    /// No cell is split below this level.
    pub max_level: u32,
    /// The variation measure.
    pub criterion: Criterion,
}

impl Default for QuadtreeParams {
    fn default() -> Self {
        QuadtreeParams { epsilon: 10.0, min_level: 3, max_level: 6, criterion: Criterion::StdDev }
    }
}

/// A leaf: the pixels `x0..x1 × y0..y1` at `level`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Cell {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// One past the last column.
    pub x1: usize,
    /// One past the last row.
    pub y1: usize,
    /// Depth in the tree (0 = the whole image).
    pub level: u32,
}

impl Cell {
    /// The centre in pixel coordinates (pixel (x, y) has its centre at (x, y)).
    pub fn centre(&self) -> [f64; 2] {
        [(self.x0 + self.x1 - 1) as f64 / 2.0, (self.y0 + self.y1 - 1) as f64 / 2.0]
    }
    /// Pixel count.
    pub fn area(&self) -> usize {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
    fn splittable(&self) -> bool {
        self.x1 - self.x0 >= 2 && self.y1 - self.y0 >= 2
    }
    fn children(&self) -> [Cell; 4] {
        let xm = (self.x0 + self.x1) / 2;
        let ym = (self.y0 + self.y1) / 2;
        let l = self.level + 1;
        [
            Cell { x0: self.x0, y0: self.y0, x1: xm, y1: ym, level: l },
            Cell { x0: xm, y0: self.y0, x1: self.x1, y1: ym, level: l },
            Cell { x0: self.x0, y0: ym, x1: xm, y1: self.y1, level: l },
            Cell { x0: xm, y0: ym, x1: self.x1, y1: self.y1, level: l },
        ]
    }
}

/// Summed-area tables of Lab and of ‖Lab‖², (w+1)×(h+1), for O(1) cell means and variances.
struct Integral {
    w1: usize,
    sum: Vec<[f64; 4]>,
}

impl Integral {
    fn new(img: &LabImage) -> Self {
        let [w, h] = img.dims;
        let w1 = w + 1;
        let mut sum = vec![[0.0; 4]; w1 * (h + 1)];
        for y in 0..h {
            let mut row = [0.0; 4];
            for x in 0..w {
                let p = img.lab[y * w + x];
                row[0] += p[0];
                row[1] += p[1];
                row[2] += p[2];
                row[3] += p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
                let above = sum[y * w1 + x + 1];
                sum[(y + 1) * w1 + x + 1] = [0, 1, 2, 3].map(|c| above[c] + row[c]);
            }
        }
        Integral { w1, sum }
    }
    fn cell(&self, c: &Cell) -> [f64; 4] {
        let at = |x: usize, y: usize| self.sum[y * self.w1 + x];
        let (a, b, d, e) = (at(c.x1, c.y1), at(c.x0, c.y1), at(c.x1, c.y0), at(c.x0, c.y0));
        [0, 1, 2, 3].map(|k| a[k] - b[k] - d[k] + e[k])
    }
}

fn variation(img: &LabImage, integral: &Integral, c: &Cell, criterion: Criterion) -> f64 {
    let n = c.area() as f64;
    let s = integral.cell(c);
    let mean = [s[0] / n, s[1] / n, s[2] / n];
    match criterion {
        Criterion::StdDev => (s[3] / n - (mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2])).max(0.0).sqrt(),
        Criterion::MeanDistance => {
            let w = img.dims[0];
            let mut total = 0.0;
            for y in c.y0..c.y1 {
                for p in &img.lab[y * w + c.x0..y * w + c.x1] {
                    total += ((p[0] - mean[0]).powi(2) + (p[1] - mean[1]).powi(2) + (p[2] - mean[2]).powi(2)).sqrt();
                }
            }
            total / n
        }
    }
}

fn check(p: &QuadtreeParams) -> Result<(), SuperpixelError> {
    if !(p.epsilon >= 0.0) || !p.epsilon.is_finite() {
        return Err(invalid("epsilon", format!("{} (must be a finite number ≥ 0)", p.epsilon)));
    }
    if p.min_level > p.max_level {
        return Err(invalid("min-level", format!("{} is above max-level {}", p.min_level, p.max_level)));
    }
    if p.max_level > 16 {
        return Err(invalid("max-level", format!("{} (at most 16)", p.max_level)));
    }
    Ok(())
}

/// The leaves of the adaptive quadtree, in depth-first order (children NW, NE, SW, SE).
pub fn quadtree(img: &LabImage, p: &QuadtreeParams) -> Result<Vec<Cell>, SuperpixelError> {
    check(p)?;
    let integral = Integral::new(img);
    Ok(leaves(img, &integral, p))
}

fn leaves(img: &LabImage, integral: &Integral, p: &QuadtreeParams) -> Vec<Cell> {
    let [w, h] = img.dims;
    let mut out = Vec::new();
    let mut stack = vec![Cell { x0: 0, y0: 0, x1: w, y1: h, level: 0 }];
    while let Some(c) = stack.pop() {
        let split = c.splittable()
            && c.level < p.max_level
            && (c.level < p.min_level || variation(img, integral, &c, p.criterion) > p.epsilon);
        if split {
            // Reversed so that the stack pops NW first.
            stack.extend(c.children().into_iter().rev());
        } else {
            out.push(c);
        }
    }
    out
}

/// The full subdivision to one level (the thesis' uniform mode).
pub fn uniform_level(dims: [usize; 2], level: u32) -> Result<Vec<Cell>, SuperpixelError> {
    let p = QuadtreeParams { epsilon: 0.0, min_level: level, max_level: level, criterion: Criterion::StdDev };
    check(&p)?;
    let img = LabImage::new(dims, vec![[0.0; 3]; dims[0] * dims[1]])?;
    Ok(leaves(&img, &Integral::new(&img), &p))
}

/// A uniform rectangular grid of about `count` cells (nx·ny nearest to it with cells as square
/// as the image allows): the uniform mode at an exact target count.
pub fn uniform_count(dims: [usize; 2], count: usize) -> Result<Vec<Cell>, SuperpixelError> {
    let [w, h] = dims;
    if count == 0 || count > w * h {
        return Err(invalid("count", format!("{count} superpixels for {} pixels (must be 1..={})", w * h, w * h)));
    }
    let (nx, ny) = grid_shape(dims, count);
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            out.push(Cell { x0: i * w / nx, y0: j * h / ny, x1: (i + 1) * w / nx, y1: (j + 1) * h / ny, level: 0 });
        }
    }
    Ok(out)
}

/// nx × ny with nx ≤ w, ny ≤ h, aspect near the image's and nx·ny nearest to `count`.
pub(crate) fn grid_shape(dims: [usize; 2], count: usize) -> (usize, usize) {
    let [w, h] = dims;
    let ideal = (count as f64 * w as f64 / h as f64).sqrt();
    let mut best = (1, 1, usize::MAX);
    let lo = (ideal * 0.7).floor().max(1.0) as usize;
    let hi = ((ideal * 1.3).ceil() as usize).clamp(1, w);
    for nx in lo.min(hi)..=hi {
        for ny in [count / nx, count / nx + 1] {
            let ny = ny.clamp(1, h);
            let err = (nx * ny).abs_diff(count);
            if err < best.2 {
                best = (nx, ny, err);
            }
        }
    }
    (best.0, best.1)
}

/// The adaptive quadtree whose leaf count is nearest to `count`: ε by bisection (the count
/// falls as ε grows), within the levels of `p` — except that MinL is lowered when 4^MinL
/// exceeds the count. Returns the leaves and the ε used.
pub fn for_count(img: &LabImage, p: &QuadtreeParams, count: usize) -> Result<(Vec<Cell>, f64), SuperpixelError> {
    check(p)?;
    if count == 0 || count > img.len() {
        return Err(invalid(
            "count",
            format!("{count} superpixels for {} pixels (must be 1..={})", img.len(), img.len()),
        ));
    }
    let integral = Integral::new(img);
    // MinL forces 4^MinL leaves; a smaller request lowers it rather than being overshot.
    let mut min_level = p.min_level;
    while min_level > 0 && 4usize.pow(min_level) > count {
        min_level -= 1;
    }
    let at = |eps: f64| leaves(img, &integral, &QuadtreeParams { epsilon: eps, min_level, ..*p });
    // The largest variation of any cell bounds ε from above: beyond it nothing splits.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while at(hi).len() > count && hi < 1e6 {
        hi *= 2.0;
    }
    let mut best = at(hi);
    let mut best_eps = hi;
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        let c = at(mid);
        if c.len().abs_diff(count) < best.len().abs_diff(count) {
            best_eps = mid;
            best = c.clone();
        }
        if c.len() > count {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-6 * hi.max(1e-9) {
            break;
        }
    }
    Ok((best, best_eps))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_halves(w: usize, h: usize) -> LabImage {
        LabImage::new(
            [w, h],
            (0..w * h).map(|i| if i % w < w / 3 { [20.0, 0.0, 0.0] } else { [80.0, 10.0, -5.0] }).collect(),
        )
        .unwrap()
    }

    #[test]
    fn leaves_tile_the_image() {
        let img = two_halves(37, 23);
        for eps in [0.0, 1.0, 100.0] {
            let cells =
                quadtree(&img, &QuadtreeParams { epsilon: eps, min_level: 1, max_level: 4, ..Default::default() })
                    .unwrap();
            let mut cover = vec![0u8; 37 * 23];
            for c in &cells {
                for y in c.y0..c.y1 {
                    for x in c.x0..c.x1 {
                        cover[y * 37 + x] += 1;
                    }
                }
            }
            assert!(cover.iter().all(|&c| c == 1), "ε {eps}: leaves must tile the image");
        }
    }

    #[test]
    fn splits_only_where_colour_varies() {
        let img = two_halves(64, 64);
        let cells =
            quadtree(&img, &QuadtreeParams { epsilon: 1.0, min_level: 1, max_level: 5, ..Default::default() }).unwrap();
        // Cells away from the edge at x = 21 stay at the minimum level; those on it go deepest.
        for c in &cells {
            let crosses = c.x0 < 21 && c.x1 > 21;
            if crosses {
                assert_eq!(c.level, 5);
            }
            if c.level == 5 {
                assert!(c.x0 <= 21 + 2 && c.x1 + 2 >= 21, "{c:?} is deep but far from the edge");
            }
        }
        assert!(cells.iter().any(|c| c.level == 1));
    }

    #[test]
    fn criteria_agree_on_a_two_colour_cell() {
        let img = LabImage::new([2, 1], vec![[20.0, 0.0, 0.0], [80.0, 10.0, -5.0]]).unwrap();
        let c = Cell { x0: 0, y0: 0, x1: 2, y1: 1, level: 0 };
        let integral = Integral::new(&img);
        // Two colours: every pixel is half the colour distance from the mean.
        let half = (60.0f64 * 60.0 + 100.0 + 25.0).sqrt() / 2.0;
        assert!((variation(&img, &integral, &c, Criterion::StdDev) - half).abs() < 1e-9);
        assert!((variation(&img, &integral, &c, Criterion::MeanDistance) - half).abs() < 1e-9);
    }

    #[test]
    fn count_search_lands_near_the_request() {
        let w = 120;
        let h = 80;
        let img = LabImage::new(
            [w, h],
            (0..w * h)
                .map(|i| [((i % w) as f64 * 0.37).sin() * 40.0 + 50.0, ((i / w) as f64 * 0.11).cos() * 20.0, 0.0])
                .collect(),
        )
        .unwrap();
        for target in [50, 200, 600] {
            let (cells, _) =
                for_count(&img, &QuadtreeParams { min_level: 2, max_level: 6, ..Default::default() }, target).unwrap();
            let err = cells.len().abs_diff(target) as f64 / target as f64;
            assert!(err < 0.1, "{} leaves for {target}", cells.len());
        }
    }

    #[test]
    fn uniform_counts() {
        for (dims, k) in [([481, 321], 400), ([481, 321], 1200), ([10, 10], 7), ([1, 1], 1), ([200, 3], 50)] {
            let cells = uniform_count(dims, k).unwrap();
            assert!((cells.len().abs_diff(k) as f64) <= 0.1 * k as f64 + 0.5, "{dims:?} {k}: {}", cells.len());
            assert!(cells.iter().all(|c| c.area() > 0));
        }
        assert!(uniform_count([4, 4], 0).is_err());
        assert!(uniform_count([4, 4], 17).is_err());
        assert_eq!(uniform_level([64, 32], 3).unwrap().len(), 64);
    }
}
