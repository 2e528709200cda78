//! Validation that names the problem: the checks every reader and algorithm shares.

use crate::error::{GeometryError, Result};

/// Errors on the first vertex with a NaN or infinite coordinate.
pub fn check_finite(positions: &[[f64; 3]]) -> Result<()> {
    match positions.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
        Some(vertex) => Err(GeometryError::NonFinite { vertex }),
        None => Ok(()),
    }
}

/// Errors on the first element that references a vertex ≥ `vertices`.
pub fn check_index_range<const N: usize>(cells: &[[u32; N]], vertices: usize, element: &'static str) -> Result<()> {
    for (index, c) in cells.iter().enumerate() {
        if let Some(&v) = c.iter().find(|&&v| v as usize >= vertices) {
            return Err(GeometryError::IndexOutOfRange { element, index, vertex: v as u64, vertices });
        }
    }
    Ok(())
}
