//! Errors of surface smoothing.

use thiserror::Error;

/// Why a surface cannot be smoothed as asked.
#[derive(Debug, Error)]
pub enum GeoflowError {
    /// The mesh cannot be used (non-manifold, non-finite, …).
    #[error(transparent)]
    Geometry(#[from] geometry::GeometryError),
    /// A parameter out of its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
}

pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> GeoflowError {
    GeoflowError::InvalidParameter { name, message: message.into() }
}
