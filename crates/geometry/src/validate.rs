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

/// Triangles that are degenerate: a repeated vertex, or an area below the scale-relative
/// tolerance of [`crate::TriMesh::degenerate_area_tolerance`].
pub fn degenerate_faces(mesh: &crate::TriMesh) -> Vec<u32> {
    let tol = mesh.degenerate_area_tolerance();
    (0..mesh.num_faces())
        .filter(|&f| {
            let [a, b, c] = mesh.triangles[f];
            a == b || b == c || a == c || 0.5 * crate::vec3::norm(mesh.face_cross(f)) <= tol
        })
        .map(|f| f as u32)
        .collect()
}

/// Pairs (first, later) of triangles on the same three vertices (in any order).
pub fn duplicate_faces(mesh: &crate::TriMesh) -> Vec<(u32, u32)> {
    let mut keyed: Vec<([u32; 3], u32)> = mesh
        .triangles
        .iter()
        .enumerate()
        .map(|(f, t)| {
            let mut k = *t;
            k.sort_unstable();
            (k, f as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.windows(2).filter(|w| w[0].0 == w[1].0).map(|w| (w[0].1, w[1].1)).collect()
}

/// Full validation of a surface that an algorithm needs to be a clean closed 2-manifold:
/// non-empty, finite, in range, no degenerate or duplicate triangle, manifold, consistently
/// oriented, closed. Returns the first problem, named.
pub fn validate_closed_surface(mesh: &crate::TriMesh) -> Result<crate::Topology> {
    mesh.check_indices()?;
    if let Some(&f) = degenerate_faces(mesh).first() {
        let [a, b, c] = mesh.triangles[f as usize];
        let reason = if a == b || b == c || a == c { "repeated vertex" } else { "zero area" };
        return Err(GeometryError::Degenerate { face: f as usize, reason });
    }
    if let Some(&(first, second)) = duplicate_faces(mesh).first() {
        return Err(GeometryError::DuplicateFace { first: first as usize, second: second as usize });
    }
    let topo = crate::Topology::new(mesh)?;
    topo.require_closed_manifold(mesh)?;
    Ok(topo)
}
