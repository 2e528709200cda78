//! Pictures of superpixels and of the pipeline's stages (thesis Fig. 3.1 b–f), as 8-bit RGB.
//!
//! Boundaries are drawn with the metric's rule (a pixel whose right or lower 4-neighbour has
//! another label), one pixel wide, so what is drawn is what boundary recall counts.

use geometry::Grid2;

use crate::quadtree::Cell;

const LINE: [u8; 3] = [255, 230, 0];

/// Pixels on a boundary: the right or lower 4-neighbour has another label.
pub fn boundary_pixels(labels: &[u32], dims: [usize; 2]) -> Vec<bool> {
    let [w, h] = dims;
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            (x + 1 < w && labels[i + 1] != labels[i]) || (y + 1 < h && labels[i + w] != labels[i])
        })
        .collect()
}

/// The input with superpixel boundaries drawn in yellow.
pub fn boundary_overlay(base: &Grid2<[u8; 3]>, labels: &[u32]) -> Grid2<[u8; 3]> {
    let b = boundary_pixels(labels, base.dims);
    let mut out = base.clone();
    for (p, &on) in out.data.iter_mut().zip(&b) {
        if on {
            *p = LINE;
        }
    }
    out
}

/// Each superpixel filled with its mean input colour (the image's compact representation).
pub fn mean_colour(base: &Grid2<[u8; 3]>, labels: &[u32]) -> Grid2<[u8; 3]> {
    let k = labels.iter().copied().max().map_or(0, |m| m as usize + 1);
    let mut sum = vec![[0u64; 4]; k];
    for (p, &l) in base.data.iter().zip(labels) {
        let s = &mut sum[l as usize];
        s[0] += p[0] as u64;
        s[1] += p[1] as u64;
        s[2] += p[2] as u64;
        s[3] += 1;
    }
    let mean: Vec<[u8; 3]> =
        sum.iter().map(|s| [0, 1, 2].map(|c| (s[c] + s[3] / 2).checked_div(s[3]).unwrap_or(0) as u8)).collect();
    Grid2 { data: labels.iter().map(|&l| mean[l as usize]).collect(), ..base.clone() }
}

/// The quadtree (Fig. 3.1 b): leaf outlines on the input.
pub fn cells_picture(base: &Grid2<[u8; 3]>, cells: &[Cell]) -> Grid2<[u8; 3]> {
    let w = base.width();
    let mut out = base.clone();
    for c in cells {
        for x in c.x0..c.x1 {
            out.data[c.y0 * w + x] = LINE;
            out.data[(c.y1 - 1) * w + x] = LINE;
        }
        for y in c.y0..c.y1 {
            out.data[y * w + c.x0] = LINE;
            out.data[y * w + c.x1 - 1] = LINE;
        }
    }
    out
}

/// The density (Fig. 3.1 c): ρ scaled so its maximum is white.
pub fn density_picture(rho: &[f64], dims: [usize; 2]) -> Grid2<[u8; 3]> {
    let max = rho.iter().cloned().fold(0.0f64, f64::max).max(1e-300);
    let data = rho.iter().map(|r| [((r / max) * 255.0).round().clamp(0.0, 255.0) as u8; 3]).collect();
    Grid2 { dims, spacing: [1.0; 2], origin: [0.0; 2], data }
}

/// A Voronoi diagram or CVT (Fig. 3.1 d–e): cell boundaries and generators (red) on the input.
pub fn cvt_picture(base: &Grid2<[u8; 3]>, labels: &[u32], generators: &[[f64; 2]]) -> Grid2<[u8; 3]> {
    let mut out = boundary_overlay(base, labels);
    let [w, h] = base.dims;
    for g in generators {
        let (x, y) = (g[0].round() as isize, g[1].round() as isize);
        for (dx, dy) in [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)] {
            let (a, b) = (x + dx, y + dy);
            if a >= 0 && b >= 0 && (a as usize) < w && (b as usize) < h {
                out.data[b as usize * w + a as usize] = [230, 20, 20];
            }
        }
    }
    out
}
