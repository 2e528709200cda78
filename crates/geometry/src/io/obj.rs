//! PLACEHOLDER (skeleton branch only): Wavefront OBJ.
use std::io::Write; use std::path::Path;
use crate::error::{GeometryError, Result}; use crate::{TriMesh, io::Colours};
/// Parses OBJ bytes (polygons fan-triangulated).
pub fn read(_bytes: &[u8]) -> Result<TriMesh> { Err(GeometryError::Unsupported("placeholder".into())) }
/// Writes OBJ; per-vertex colours as `v x y z r g b`, per-face through `usemtl` of `mtl_name`.
pub fn write(_w: &mut dyn Write, _mesh: &TriMesh, _colours: &Colours, _mtl_name: Option<&str>) -> std::io::Result<()> { Ok(()) }
/// Writes OBJ (and its .mtl for per-face colours) atomically.
pub fn write_file(_path: &Path, _mesh: &TriMesh, _colours: &Colours) -> Result<()> { Err(GeometryError::Unsupported("placeholder".into())) }
