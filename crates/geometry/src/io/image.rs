//! PLACEHOLDER (skeleton branch only).
use std::path::Path;
use crate::error::{GeometryError, Result}; use crate::{Grid2, io::Raster};
/// Decodes PNG/JPEG/TIFF bytes.
pub fn read(_bytes: &[u8]) -> Result<Raster> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes an 8-bit RGB PNG atomically.
pub fn write_png_rgb8(_path: &Path, _img: &Grid2<[u8; 3]>) -> Result<()> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes a 16-bit grey PNG (label images) atomically.
pub fn write_png_gray16(_path: &Path, _img: &Grid2<u16>) -> Result<()> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes an 8-bit grey PNG atomically.
pub fn write_png_gray8(_path: &Path, _img: &Grid2<u8>) -> Result<()> { Err(GeometryError::Unsupported("placeholder".into())) }
