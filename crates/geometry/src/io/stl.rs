//! PLACEHOLDER (skeleton branch only).
use std::io::Write;
use crate::error::{GeometryError, Result}; use crate::TriMesh;
/// Parses ASCII or binary STL, merging coincident vertices.
pub fn read(_bytes: &[u8]) -> Result<TriMesh> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes binary STL.
pub fn write(_w: &mut dyn Write, _mesh: &TriMesh) -> std::io::Result<()> { Ok(()) }
