//! Errors of the CVT engine: every one names the offending input.

/// What can be wrong with a CVT problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CvtError {
    /// No points.
    #[error("no points to cluster")]
    Empty,
    /// The flat data length is not a multiple of the dimension, or the dimension is 0.
    #[error("point data of length {len} does not hold whole points of dimension {dim}")]
    BadShape {
        /// Length of the flat data.
        len: usize,
        /// Declared dimension.
        dim: usize,
    },
    /// A coordinate or weight is NaN or infinite.
    #[error("point {index} has a non-finite {what}")]
    NonFinite {
        /// Point index.
        index: usize,
        /// "coordinate" or "weight".
        what: &'static str,
    },
    /// A per-point or per-dimension weight is negative.
    #[error("{what} {index} is negative")]
    NegativeWeight {
        /// "point weight" or "dimension weight".
        what: &'static str,
        /// Index.
        index: usize,
    },
    /// More clusters than distinct points (or zero clusters).
    #[error("{clusters} clusters requested but the data has {distinct} distinct point(s)")]
    TooManyClusters {
        /// Requested.
        clusters: usize,
        /// Available distinct values (a lower bound when sampling stopped early).
        distinct: usize,
    },
    /// A parameter outside its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        message: String,
    },
    /// Sizes of inputs disagree.
    #[error("{what}: expected {expected}, got {got}")]
    SizeMismatch {
        /// What was compared.
        what: &'static str,
        /// Expected.
        expected: usize,
        /// Got.
        got: usize,
    },
}

/// Shorthand for an invalid parameter.
pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> CvtError {
    CvtError::InvalidParameter { name, message: message.into() }
}
