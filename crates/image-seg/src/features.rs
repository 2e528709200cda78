//! Feature vectors of pixels and voxels, scaled so the thesis' λ values carry over.
//!
//! The thesis states λ for intensities whose differences are fractions of the range
//! (Table 3.1: λ = 0.5 two-class, 0.1 brain, 0.01–0.02 colour). We therefore normalise:
//! - grey images and volumes: min–max to [0, 1] (a constant image maps to 0);
//! - colour images: sRGB → CIELAB (D65), then L/100, a/100, b/100 — L in [0, 1] and a, b by the
//!   same factor, so perceptual distances keep their proportions.

use geometry::io::Raster;

use crate::error::SegError;

/// Features of a raster: 1 value per pixel for grey, 3 (L, a, b)/100 for colour. Returns
/// (flat features, dimension).
pub fn raster_features(img: &Raster) -> Result<(Vec<f64>, usize), SegError> {
    let first = img.channels.first().ok_or(SegError::Empty)?;
    if first.is_empty() {
        return Err(SegError::Empty);
    }
    for c in &img.channels {
        if let Some(i) = c.data.iter().position(|v| !v.is_finite()) {
            return Err(SegError::NonFinite { index: i });
        }
    }
    match img.channels.len() {
        1 => Ok((normalise(&first.data), 1)),
        3 => {
            let max = match img.bit_depth {
                8 => 255.0,
                16 => 65535.0,
                _ => img.channels.iter().flat_map(|c| c.data.iter()).fold(0.0f64, |a, &b| a.max(b)).max(1e-300),
            };
            let n = first.len();
            let mut out = Vec::with_capacity(3 * n);
            for i in 0..n {
                let rgb = [0, 1, 2].map(|c| img.channels[c].data[i] / max);
                let lab = srgb_to_lab(rgb);
                out.extend(lab.map(|v| v / 100.0));
            }
            Ok((out, 3))
        }
        k => Err(SegError::InvalidParameter { name: "image", message: format!("{k} channels (expected 1 or 3)") }),
    }
}

/// Min–max normalisation to [0, 1] of scalar data (validated finite).
pub fn scalar_features(data: &[f64]) -> Result<Vec<f64>, SegError> {
    if data.is_empty() {
        return Err(SegError::Empty);
    }
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(SegError::NonFinite { index: i });
    }
    Ok(normalise(data))
}

fn normalise(data: &[f64]) -> Vec<f64> {
    let (lo, hi) = data.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let span = hi - lo;
    if span > 0.0 { data.iter().map(|v| (v - lo) / span).collect() } else { vec![0.0; data.len()] }
}

/// sRGB (components in [0, 1], gamma-encoded) → CIELAB (D65 white, L in [0, 100]).
pub fn srgb_to_lab(rgb: [f64; 3]) -> [f64; 3] {
    let lin = rgb.map(|c| if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) });
    // IEC 61966-2-1 matrix, then normalised by the D65 white point.
    let x = (0.412_456_4 * lin[0] + 0.357_576_1 * lin[1] + 0.180_437_5 * lin[2]) / 0.950_47;
    let y = 0.212_672_9 * lin[0] + 0.715_152_2 * lin[1] + 0.072_175_0 * lin[2];
    let z = (0.019_333_9 * lin[0] + 0.119_192 * lin[1] + 0.950_304_1 * lin[2]) / 1.088_83;
    let f = |t: f64| {
        let d = 6.0 / 29.0;
        if t > d * d * d { t.cbrt() } else { t / (3.0 * d * d) + 4.0 / 29.0 }
    };
    let (fx, fy, fz) = (f(x), f(y), f(z));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}
