//! Errors of the subdivision crate.

use thiserror::Error;

/// Why a surface cannot be subdivided, evaluated or assembled.
#[derive(Debug, Error)]
pub enum SubdivError {
    /// The mesh is not a closed, consistently oriented 2-manifold (or cannot be indexed).
    #[error(transparent)]
    Geometry(#[from] geometry::GeometryError),
    /// Vertices no face uses carry no basis function (the mass matrix would be singular).
    #[error("{count} isolated vertices (no face uses them; the first is {first}): remove them first")]
    IsolatedVertices {
        /// How many.
        count: usize,
        /// The lowest index.
        first: usize,
    },
    /// A face has more than one extraordinary vertex: refine the mesh once first.
    #[error("face {face} has more than one extraordinary vertex (refine the mesh once first)")]
    TwoExtraordinary {
        /// The face.
        face: usize,
    },
    /// The limit surface has no tangent plane at a quadrature point of a face.
    #[error("the limit surface is degenerate on face {face} (no tangent plane)")]
    DegenerateLimitSurface {
        /// The face.
        face: usize,
    },
    /// A matrix that must be positive definite is not.
    #[error("the {what} is not positive definite")]
    NotPositiveDefinite {
        /// Which matrix.
        what: &'static str,
    },
    /// A parameter out of its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// Refuses a mesh with vertices that no face uses.
pub fn require_no_isolated(topo: &geometry::Topology) -> Result<(), SubdivError> {
    let isolated: Vec<usize> = (0..topo.vertex_faces.rows()).filter(|&v| topo.vertex_faces.row_len(v) == 0).collect();
    match isolated.first() {
        Some(&first) => Err(SubdivError::IsolatedVertices { count: isolated.len(), first }),
        None => Ok(()),
    }
}
