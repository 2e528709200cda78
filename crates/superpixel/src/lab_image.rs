//! The input of every superpixel method: an image in CIELAB (L in [0, 100]), x fastest.
//!
//! Unlike `image-seg` (which divides Lab by 100 so that λ carries over from grey images), the
//! superpixel methods work in plain Lab units: the quadtree tolerance ε of the thesis (5–10,
//! Table 3.4), N_c (10–15) and SLIC's compactness m (10) are all stated in them.

use geometry::colour::{linear_to_lab, srgb_to_lab, srgb_to_linear};
use geometry::io::Raster;
use rayon::prelude::*;

use crate::error::{SuperpixelError, invalid};

/// A colour image in CIELAB.
#[derive(Debug, Clone, PartialEq)]
pub struct LabImage {
    /// [width, height].
    pub dims: [usize; 2],
    /// One Lab triple per pixel, x fastest.
    pub lab: Vec<[f64; 3]>,
}

impl LabImage {
    /// From Lab triples; rejects empty images and non-finite values.
    pub fn new(dims: [usize; 2], lab: Vec<[f64; 3]>) -> Result<Self, SuperpixelError> {
        if dims[0] == 0 || dims[1] == 0 {
            return Err(SuperpixelError::Empty);
        }
        if lab.len() != dims[0] * dims[1] {
            return Err(invalid("image", format!("{} pixels for a {}×{} image", lab.len(), dims[0], dims[1])));
        }
        if let Some(index) = lab.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(SuperpixelError::NonFinite { index });
        }
        Ok(LabImage { dims, lab })
    }

    /// From sRGB components in [0, 1] (gamma-encoded), x fastest.
    pub fn from_srgb(dims: [usize; 2], rgb: &[[f64; 3]]) -> Result<Self, SuperpixelError> {
        if let Some(index) = rgb.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(SuperpixelError::NonFinite { index });
        }
        LabImage::new(dims, rgb.iter().map(|&c| srgb_to_lab(c)).collect())
    }

    /// From a decoded raster: grey (taken as sRGB grey, so a = b = 0) or RGB, 8- or 16-bit or
    /// float (scaled by its maximum). Alpha was dropped by the reader.
    pub fn from_raster(r: &Raster) -> Result<Self, SuperpixelError> {
        let first = r.channels.first().ok_or(SuperpixelError::Empty)?;
        let dims = [first.width(), first.height()];
        if first.is_empty() {
            return Err(SuperpixelError::Empty);
        }
        for c in &r.channels {
            if let Some(index) = c.data.iter().position(|v| !v.is_finite()) {
                return Err(SuperpixelError::NonFinite { index });
            }
        }
        let n = first.len();
        let lab: Vec<[f64; 3]> = if r.bit_depth == 8 {
            // 8-bit: the transfer function tabulated once; pixels in parallel.
            let table: Vec<f64> = (0..256).map(|v| srgb_to_linear(v as f64 / 255.0)).collect();
            let lin = |c: usize, i: usize| table[r.channels[c].data[i].clamp(0.0, 255.0) as usize];
            match r.channels.len() {
                1 => (0..n).into_par_iter().map(|i| linear_to_lab([lin(0, i); 3])).collect(),
                3 => (0..n).into_par_iter().map(|i| linear_to_lab([lin(0, i), lin(1, i), lin(2, i)])).collect(),
                k => return Err(invalid("image", format!("{k} channels (expected grey or RGB)"))),
            }
        } else {
            let max = match r.bit_depth {
                16 => 65535.0,
                _ => r.channels.iter().flat_map(|c| c.data.iter()).fold(0.0f64, |a, &b| a.max(b)).max(1e-300),
            };
            let get = |c: usize, i: usize| (r.channels[c].data[i] / max).clamp(0.0, 1.0);
            match r.channels.len() {
                1 => (0..n).into_par_iter().map(|i| srgb_to_lab([get(0, i); 3])).collect(),
                3 => (0..n).into_par_iter().map(|i| srgb_to_lab([get(0, i), get(1, i), get(2, i)])).collect(),
                k => return Err(invalid("image", format!("{k} channels (expected grey or RGB)"))),
            }
        };
        LabImage::new(dims, lab)
    }

    /// Width.
    pub fn width(&self) -> usize {
        self.dims[0]
    }

    /// Height.
    pub fn height(&self) -> usize {
        self.dims[1]
    }

    /// Number of pixels.
    pub fn len(&self) -> usize {
        self.lab.len()
    }

    /// Always false for a constructed image (kept for clippy's `len` rule).
    pub fn is_empty(&self) -> bool {
        self.lab.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::Grid2;

    #[test]
    fn tabulated_8bit_conversion_matches_the_formula() {
        let vals: Vec<f64> = (0..256).map(|v| v as f64).collect();
        let grid = |d: Vec<f64>| Grid2 { dims: [256, 1], spacing: [1.0; 2], origin: [0.0; 2], data: d };
        let rev: Vec<f64> = vals.iter().rev().copied().collect();
        let r = Raster { channels: vec![grid(vals.clone()), grid(rev.clone()), grid(vals.clone())], bit_depth: 8 };
        let img = LabImage::from_raster(&r).unwrap();
        for i in 0..256 {
            let want = srgb_to_lab([vals[i] / 255.0, rev[i] / 255.0, vals[i] / 255.0]);
            for c in 0..3 {
                assert!((img.lab[i][c] - want[c]).abs() < 1e-9, "value {i}");
            }
        }
        let grey = LabImage::from_raster(&Raster { channels: vec![grid(vals)], bit_depth: 8 }).unwrap();
        assert!(grey.lab.iter().all(|p| p[1].abs() < 1e-3 && p[2].abs() < 1e-3), "grey has no chroma");
    }
}
