//! Errors of superpixel generation and its metrics.

/// What can be wrong with a superpixel problem.
#[derive(Debug, thiserror::Error)]
pub enum SuperpixelError {
    /// The image has no pixels.
    #[error("the image is empty")]
    Empty,
    /// A pixel value is NaN or infinite.
    #[error("pixel {index} is not a finite number")]
    NonFinite {
        /// Linear index, x fastest.
        index: usize,
    },
    /// Two images that must match in size do not.
    #[error("{what} is {got:?} but the superpixels are {expected:?}")]
    SizeMismatch {
        /// Which image.
        what: &'static str,
        /// Expected [width, height].
        expected: [usize; 2],
        /// Actual [width, height].
        got: [usize; 2],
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

pub(crate) fn invalid(name: &'static str, message: impl Into<String>) -> SuperpixelError {
    SuperpixelError::InvalidParameter { name, message: message.into() }
}
