//! Errors of the tet mesher: every variant names the offending input.

/// What can be wrong with a labelled volume handed to the mesher.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TetError {
    /// A dimension is zero: there are no voxels.
    #[error("the label volume is empty (dims {dims:?})")]
    EmptyVolume {
        /// `[nx, ny, nz]` as given.
        dims: [usize; 3],
    },
    /// The voxel data does not hold `nx·ny·nz` values.
    #[error("label volume of dims {dims:?} needs {expected} voxels, got {got}")]
    SizeMismatch {
        /// `[nx, ny, nz]` as given.
        dims: [usize; 3],
        /// `nx·ny·nz` (saturated on overflow).
        expected: usize,
        /// Length of the data.
        got: usize,
    },
    /// Every voxel is background (label 0): there is nothing to mesh.
    #[error("every voxel is background (label 0): nothing to mesh")]
    AllBackground,
    /// Every voxel holds the same non-zero label: the volume is not segmented, there is no
    /// material interface to mesh (pad it with background to mesh the box).
    #[error("every voxel has label {label}: a single label is not a segmentation, nothing to mesh")]
    SingleLabel {
        /// The one label value.
        label: u32,
    },
    /// A label above [`crate::DcParams::max_label`] (or above `i32::MAX`, the range of the mesh's
    /// element labels).
    #[error("voxel ({x}, {y}, {z}) has label {label}, above the maximum {max}")]
    LabelOutOfRange {
        /// The label found.
        label: u32,
        /// The largest accepted label.
        max: u32,
        /// Voxel x.
        x: usize,
        /// Voxel y.
        y: usize,
        /// Voxel z.
        z: usize,
    },
    /// Spacing not finite and positive, or origin not finite.
    #[error("invalid volume geometry: {what} {value:?}")]
    BadGeometry {
        /// "spacing" or "origin".
        what: &'static str,
        /// The value given.
        value: [f64; 3],
    },
    /// The mesh would need more vertices than `u32` indices can address.
    #[error("the volume is too large to mesh: {what}")]
    TooLarge {
        /// What overflowed.
        what: &'static str,
    },
}
