//! PLACEHOLDER (skeleton branch only).
use std::io::Write;
use crate::error::{GeometryError, Result}; use crate::CellMesh;
/// Parses the bytes of a file.
pub fn read(_bytes: &[u8]) -> Result<CellMesh> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes the mesh with element labels.
pub fn write(_w: &mut dyn Write, _mesh: &CellMesh) -> std::io::Result<()> { Ok(()) }
