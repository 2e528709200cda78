//! Reading and writing label images and volumes, and turning inputs into features.

use std::path::Path;

use anyhow::{Context, Result};
use geometry::io::{self, ScalarType, Volume};
use geometry::{Grid2, Grid3};

use crate::outcome::input;

/// An input image or volume as features on a grid.
pub struct Input {
    /// Flat features, `n × dim`.
    pub features: Vec<f64>,
    /// Feature dimension (1 grey, 3 Lab).
    pub dim: usize,
    /// `[nx, ny, nz]`.
    pub dims: [usize; 3],
    /// Spacing and origin to give the output.
    pub spacing: [f64; 3],
    /// Origin.
    pub origin: [f64; 3],
    /// Raw intensity range (grey inputs) to report generators in input units.
    pub range: Option<(f64, f64)>,
    /// An 8-bit RGB rendering for overlays (2D only).
    pub rgb: Option<Grid2<[u8; 3]>>,
}

pub fn read_input(path: &Path) -> Result<Input> {
    let name = path.display().to_string();
    if io::is_volume_path(path) {
        let v = io::read_volume(path).with_context(|| format!("reading {name}"))?;
        let features =
            image_seg::features::scalar_features(&v.grid.data).with_context(|| format!("features of {name}"))?;
        let range = min_max(&v.grid.data);
        return Ok(Input {
            features,
            dim: 1,
            dims: v.grid.dims,
            spacing: v.grid.spacing,
            origin: v.grid.origin,
            range: Some(range),
            rgb: None,
        });
    }
    let r = io::read_image(path).with_context(|| format!("reading {name}"))?;
    let (features, dim) = image_seg::features::raster_features(&r).with_context(|| format!("features of {name}"))?;
    let d = r.channels[0].dims;
    let max = if r.bit_depth == 16 { 65535.0 } else { 255.0 };
    let rgb = Grid2 {
        dims: d,
        spacing: [1.0; 2],
        origin: [0.0; 2],
        data: (0..d[0] * d[1])
            .map(|i| {
                let c = |k: usize| {
                    (r.channels[k.min(r.channels.len() - 1)].data[i] / max * 255.0).round().clamp(0.0, 255.0) as u8
                };
                [c(0), c(1), c(2)]
            })
            .collect(),
    };
    let range = (dim == 1).then(|| min_max(&r.channels[0].data));
    Ok(Input { features, dim, dims: [d[0], d[1], 1], spacing: [1.0; 3], origin: [0.0; 3], range, rgb: Some(rgb) })
}

fn min_max(v: &[f64]) -> (f64, f64) {
    v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)))
}

/// Reads a label volume with its spacing and origin (one read of the file).
pub fn read_label_grid(path: &Path) -> Result<geometry::Grid3<u32>> {
    let name = path.display().to_string();
    let v = io::read_volume(path).with_context(|| format!("reading {name}"))?;
    let data = v
        .grid
        .data
        .iter()
        .map(|&x| to_label(x))
        .collect::<Option<Vec<u32>>>()
        .ok_or_else(|| input(format!("{name}: labels must be non-negative integers")))?;
    Ok(geometry::Grid3 { dims: v.grid.dims, spacing: v.grid.spacing, origin: v.grid.origin, data })
}

/// Reads a label image or volume: grey values are labels; RGB colours are numbered as
/// 0xRRGGBB so colour-coded truths work too. Returns labels and dims.
pub fn read_labels(path: &Path) -> Result<(Vec<u32>, [usize; 3])> {
    let name = path.display().to_string();
    let non_integer = || input(format!("{name}: labels must be non-negative integers"));
    if io::is_volume_path(path) {
        let g = read_label_grid(path)?;
        return Ok((g.data, g.dims));
    }
    let r = io::read_image(path).with_context(|| format!("reading {name}"))?;
    let d = r.channels[0].dims;
    let n = d[0] * d[1];
    let labels = if r.channels.len() >= 3 {
        (0..n)
            .map(|i| {
                let c = |k: usize| to_label(r.channels[k].data[i]);
                Some((c(0)? << 16) | (c(1)? << 8) | c(2)?)
            })
            .collect::<Option<Vec<u32>>>()
    } else {
        r.channels[0].data.iter().map(|&x| to_label(x)).collect::<Option<Vec<u32>>>()
    }
    .ok_or_else(non_integer)?;
    Ok((labels, [d[0], d[1], 1]))
}

fn to_label(x: f64) -> Option<u32> {
    (x >= 0.0 && x.fract() == 0.0 && x <= u32::MAX as f64).then_some(x as u32)
}

/// Writes labels: `.png` (16-bit ids, 2D only) or any volume format (u8/u16 by range).
pub fn write_labels(path: &Path, labels: &[u32], dims: [usize; 3], spacing: [f64; 3], origin: [f64; 3]) -> Result<()> {
    let name = path.display().to_string();
    let max = labels.iter().copied().max().unwrap_or(0);
    if io::extension(path) == "png" {
        if dims[2] > 1 {
            return Err(input(format!("{name}: a volume's labels cannot be a PNG; use .nii.gz, .mha or .inr")));
        }
        let data = labels.iter().map(|&l| l.min(u16::MAX as u32) as u16).collect();
        let img = Grid2 { dims: [dims[0], dims[1]], spacing: [1.0; 2], origin: [0.0; 2], data };
        return io::image::write_png_gray16(path, &img).with_context(|| format!("writing {name}"));
    }
    if !io::is_volume_path(path) {
        return Err(input(format!("{name}: labels are written as .png (2D) or .nii/.nii.gz/.mha/.mhd/.inr/.inr.gz")));
    }
    let grid = Grid3 { dims, spacing, origin, data: labels.iter().map(|&l| l as f64).collect() };
    let scalar = if max <= 255 {
        ScalarType::U8
    } else if max <= 65535 {
        ScalarType::U16
    } else {
        ScalarType::U32
    };
    io::write_volume(path, &Volume { grid, scalar }).with_context(|| format!("writing {name}"))
}
