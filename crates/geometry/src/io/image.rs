//! Raster images through the `image` crate (0.25): PNG, JPEG and TIFF decoding, PNG writing.
//!
//! [`read`] detects the format from the bytes, not the name, and returns one channel for grey
//! and grey+alpha images and three for RGB and RGBA (alpha is dropped), values as f64 in the
//! file's own range: 0–255 for 8-bit, 0–65535 for 16-bit (so 16-bit label PNGs keep their
//! integer labels), and the stored floats for 32-bit float RGB(A) TIFF (`bit_depth` 32).
//! Empty, truncated or unrecognised data are parse errors at [`Location::File`] (the decoder
//! gives no offset); colour types the `image` crate cannot decode are unsupported-errors.
//!
//! Deviation: single-channel 32-bit float TIFF is not decodable by `image` 0.25 (it maps only
//! RGB/RGBA float TIFF), so it is reported as unsupported rather than read.
//!
//! Writers: 8-bit RGB, 8-bit grey and 16-bit grey PNG (label images), each through
//! [`crate::io::atomic::write_atomic`]; pixel spacing and origin are not stored.

use std::io::{Cursor, Write};
use std::path::Path;

use image::{DynamicImage, ExtendedColorType, ImageEncoder, ImageError};

use crate::error::{GeometryError, Location, Result};
use crate::io::atomic::write_atomic;
use crate::{Grid2, io::Raster};

const FORMAT: &str = "image";

fn parse_err(msg: impl Into<String>) -> GeometryError {
    GeometryError::parse(FORMAT, Location::File, msg)
}

fn map_err(e: ImageError) -> GeometryError {
    match e {
        ImageError::Unsupported(u) => GeometryError::Unsupported(format!("image: {u}")),
        ImageError::Limits(l) => GeometryError::Unsupported(format!("image exceeds decoder limits: {l}")),
        other => parse_err(other.to_string()),
    }
}

/// Splits interleaved samples (`stride` per pixel) into the first `take` channels.
fn channels<T: Copy>(
    raw: &[T],
    dims: [usize; 2],
    stride: usize,
    take: usize,
    f: impl Fn(T) -> f64,
) -> Result<Vec<Grid2<f64>>> {
    (0..take).map(|c| Grid2::from_vec(dims, raw.iter().skip(c).step_by(stride).map(|&v| f(v)).collect())).collect()
}

/// Decodes PNG/JPEG/TIFF bytes.
pub fn read(bytes: &[u8]) -> Result<Raster> {
    if bytes.is_empty() {
        return Err(parse_err("empty file"));
    }
    let reader = image::ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| parse_err(format!("cannot read image: {e}")))?;
    if reader.format().is_none() {
        return Err(parse_err("not a PNG, JPEG or TIFF image (unrecognised signature)"));
    }
    let img = reader.decode().map_err(map_err)?;
    let dims = [img.width() as usize, img.height() as usize];
    if dims[0] == 0 || dims[1] == 0 {
        return Err(GeometryError::Empty("image"));
    }
    let u8f = |v: u8| v as f64;
    let u16f = |v: u16| v as f64;
    let f32f = |v: f32| v as f64;
    let (channels, bit_depth) = match &img {
        DynamicImage::ImageLuma8(b) => (channels(b.as_raw(), dims, 1, 1, u8f)?, 8),
        DynamicImage::ImageLumaA8(b) => (channels(b.as_raw(), dims, 2, 1, u8f)?, 8),
        DynamicImage::ImageRgb8(b) => (channels(b.as_raw(), dims, 3, 3, u8f)?, 8),
        DynamicImage::ImageRgba8(b) => (channels(b.as_raw(), dims, 4, 3, u8f)?, 8),
        DynamicImage::ImageLuma16(b) => (channels(b.as_raw(), dims, 1, 1, u16f)?, 16),
        DynamicImage::ImageLumaA16(b) => (channels(b.as_raw(), dims, 2, 1, u16f)?, 16),
        DynamicImage::ImageRgb16(b) => (channels(b.as_raw(), dims, 3, 3, u16f)?, 16),
        DynamicImage::ImageRgba16(b) => (channels(b.as_raw(), dims, 4, 3, u16f)?, 16),
        DynamicImage::ImageRgb32F(b) => (channels(b.as_raw(), dims, 3, 3, f32f)?, 32),
        DynamicImage::ImageRgba32F(b) => (channels(b.as_raw(), dims, 4, 3, f32f)?, 32),
        // `DynamicImage` is non-exhaustive; a future variant is read through float RGB.
        other => (channels(other.to_rgb32f().as_raw(), dims, 3, 3, f32f)?, 32),
    };
    Ok(Raster { channels, bit_depth })
}

fn encode(path: &Path, dims: [usize; 2], len: usize, buf: &[u8], color: ExtendedColorType) -> Result<()> {
    let (Ok(w), Ok(h)) = (u32::try_from(dims[0]), u32::try_from(dims[1])) else {
        return Err(GeometryError::InvalidParameter {
            name: "image",
            message: format!("{}×{} is too large for PNG", dims[0], dims[1]),
        });
    };
    if w == 0 || h == 0 {
        return Err(GeometryError::Empty("image"));
    }
    if len != dims[0] * dims[1] {
        return Err(GeometryError::SizeMismatch { what: "image data", expected: dims[0] * dims[1], got: len });
    }
    write_atomic(path, |out: &mut dyn Write| {
        image::codecs::png::PngEncoder::new(&mut *out).write_image(buf, w, h, color).map_err(std::io::Error::other)?;
        out.flush()
    })
}

/// Writes an 8-bit RGB PNG atomically.
pub fn write_png_rgb8(path: &Path, img: &Grid2<[u8; 3]>) -> Result<()> {
    let buf: Vec<u8> = img.data.iter().flatten().copied().collect();
    encode(path, img.dims, img.data.len(), &buf, ExtendedColorType::Rgb8)
}

/// Writes a 16-bit grey PNG (label images) atomically.
pub fn write_png_gray16(path: &Path, img: &Grid2<u16>) -> Result<()> {
    // The encoder takes native-endian samples and swaps them to PNG's big-endian itself.
    let buf: Vec<u8> = img.data.iter().flat_map(|v| v.to_ne_bytes()).collect();
    encode(path, img.dims, img.data.len(), &buf, ExtendedColorType::L16)
}

/// Writes an 8-bit grey PNG atomically.
pub fn write_png_gray8(path: &Path, img: &Grid2<u8>) -> Result<()> {
    encode(path, img.dims, img.data.len(), &img.data, ExtendedColorType::L8)
}
