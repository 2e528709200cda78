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

pub use geometry::colour::srgb_to_lab;
