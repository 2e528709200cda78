//! PLACEHOLDER (skeleton branch only).
use std::io::Write;
use crate::error::{GeometryError, Result}; use crate::io::Volume;
/// Parses the bytes of a file (gzip detected by its magic).
pub fn read(_bytes: &[u8]) -> Result<Volume> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes the volume, gzip-compressed when `gz`.
pub fn write(_w: &mut dyn Write, _v: &Volume, _gz: bool) -> std::io::Result<()> { Ok(()) }
