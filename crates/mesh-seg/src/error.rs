//! Errors of surface segmentation.

/// What can be wrong with a segmentation problem.
#[derive(Debug, thiserror::Error)]
pub enum MeshSegError {
    /// The mesh cannot be segmented as given (open, non-manifold, degenerate, …).
    #[error(transparent)]
    Geometry(#[from] geometry::GeometryError),
    /// The CVT engine refused the problem.
    #[error(transparent)]
    Cvt(#[from] cvt_core::CvtError),
    /// A parameter outside its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        message: String,
    },
}

pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> MeshSegError {
    MeshSegError::InvalidParameter { name, message: message.into() }
}
