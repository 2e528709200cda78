//! Errors of surface smoothing.

use thiserror::Error;

/// Why a surface cannot be smoothed as asked.
#[derive(Debug, Error)]
pub enum GeoflowError {
    /// The mesh cannot be used (non-manifold, non-finite, …).
    #[error(transparent)]
    Geometry(#[from] geometry::GeometryError),
    /// The limit surface or its operators cannot be built.
    #[error(transparent)]
    Subdiv(#[from] subdiv_iga::SubdivError),
    /// A parameter out of its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The flow could not take a step even after shrinking it.
    #[error("the flow stopped at step {step}: {reason}")]
    Diverged {
        /// The step (0-based).
        step: usize,
        /// Why every attempt was rejected.
        reason: String,
    },
}

pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> GeoflowError {
    GeoflowError::InvalidParameter { name, message: message.into() }
}
