//! PLACEHOLDER (skeleton branch only).
use std::io::Write; use std::path::Path;
use crate::error::{GeometryError, Result}; use crate::io::Volume;
/// Reads .mha (header + data) or .mhd (header naming a data file beside it).
pub fn read_file(_path: &Path) -> Result<Volume> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes a single-file .mha.
pub fn write_mha(_w: &mut dyn Write, _v: &Volume) -> std::io::Result<()> { Ok(()) }
/// Writes .mhd plus its .raw data file, both atomically.
pub fn write_mhd(_path: &Path, _v: &Volume) -> Result<()> { Err(GeometryError::Unsupported("placeholder".into())) }
