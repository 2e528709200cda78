//! The input of every superpixel method: an image in CIELAB (L in [0, 100]), x fastest.
//!
//! Unlike `image-seg` (which divides Lab by 100 so that λ carries over from grey images), the
//! superpixel methods work in plain Lab units: the quadtree tolerance ε of the thesis (5–10,
//! Table 3.4), N_c (10–15) and SLIC's compactness m (10) are all stated in them.

use geometry::colour::srgb_to_lab;
use geometry::io::Raster;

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
        let max = match r.bit_depth {
            8 => 255.0,
            16 => 65535.0,
            _ => r.channels.iter().flat_map(|c| c.data.iter()).fold(0.0f64, |a, &b| a.max(b)).max(1e-300),
        };
        let n = first.len();
        let rgb: Vec<[f64; 3]> = match r.channels.len() {
            1 => first.data.iter().map(|&g| [g / max; 3]).collect(),
            3 => (0..n).map(|i| [0, 1, 2].map(|c| r.channels[c].data[i] / max)).collect(),
            k => return Err(invalid("image", format!("{k} channels (expected grey or RGB)"))),
        };
        let rgb: Vec<[f64; 3]> = rgb.into_iter().map(|c| c.map(|v| v.clamp(0.0, 1.0))).collect();
        LabImage::from_srgb(dims, &rgb)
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
