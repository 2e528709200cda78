//! Images people look at: a colour per label, and the input with boundaries drawn on it.

use geometry::Grid2;

/// A distinct, stable colour for label `k` (a fixed palette, then golden-angle hues).
pub fn label_colour(k: u32) -> [u8; 3] {
    const PALETTE: [[u8; 3]; 10] = [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ];
    if (k as usize) < PALETTE.len() {
        return PALETTE[k as usize];
    }
    let h = (k as f64 * 137.508).rem_euclid(360.0) / 60.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [r, g, b].map(|c| (40.0 + 200.0 * c) as u8)
}

/// The grey (or colour) input blended 50/50 with the label colours, boundaries in white.
/// `base` holds the input as 8-bit RGB.
pub fn overlay(base: &Grid2<[u8; 3]>, labels: &[u32]) -> Grid2<[u8; 3]> {
    let [w, h] = base.dims;
    let b = crate::metrics::boundary(labels, [w, h, 1]);
    let mut out = base.clone();
    for i in 0..w * h {
        out.data[i] = if b[i] {
            [255, 255, 255]
        } else {
            let c = label_colour(labels[i]);
            [0, 1, 2].map(|k| ((base.data[i][k] as u16 + c[k] as u16) / 2) as u8)
        };
    }
    out
}

/// An 8-bit RGB rendering of normalised features (grey, or Lab/100 shown through L only).
pub fn features_to_rgb(features: &[f64], dim: usize, dims: [usize; 2]) -> Grid2<[u8; 3]> {
    let data = features.chunks(dim).map(|f| [(f[0].clamp(0.0, 1.0) * 255.0).round() as u8; 3]).collect();
    Grid2 { dims, spacing: [1.0; 2], origin: [0.0; 2], data }
}
