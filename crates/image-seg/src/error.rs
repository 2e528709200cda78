//! Errors of image segmentation and its metrics.

/// What can be wrong with a segmentation problem.
#[derive(Debug, thiserror::Error)]
pub enum SegError {
    /// The CVT engine refused the problem (too many clusters, bad λ, …).
    #[error(transparent)]
    Cvt(#[from] cvt_core::CvtError),
    /// The image or volume has no pixels.
    #[error("the image is empty")]
    Empty,
    /// A pixel or voxel value is NaN or infinite.
    #[error("pixel/voxel {index} is not a finite number")]
    NonFinite {
        /// Linear index, x fastest.
        index: usize,
    },
    /// Two images that must match in size do not.
    #[error("{what} is {got:?} but the segmentation is {expected:?}")]
    SizeMismatch {
        /// Which image.
        what: &'static str,
        /// Expected dims.
        expected: Vec<usize>,
        /// Actual dims.
        got: Vec<usize>,
    },
    /// A parameter outside its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        message: String,
    },
}
