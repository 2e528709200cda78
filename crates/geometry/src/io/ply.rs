//! PLACEHOLDER (skeleton branch only).
use std::io::Write;
use crate::error::{GeometryError, Result}; use crate::{TriMesh, io::Colours};
/// Parses the bytes of a file.
pub fn read(_bytes: &[u8]) -> Result<TriMesh> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes the mesh with optional colours.
pub fn write(_w: &mut dyn Write, _mesh: &TriMesh, _colours: &Colours) -> std::io::Result<()> { Ok(()) }
