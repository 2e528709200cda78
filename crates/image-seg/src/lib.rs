//! # image-seg — 2D and 3D image segmentation by HEWCVT
//!
//! Will hold intensity/colour feature extraction (CIELAB, normalised to [0, 1]), HEWCVT
//! segmentation of 2D images with square/disk ω-neighbourhoods and of 3D volumes with spherical
//! ω-rings (thesis ch. 3.1–3.2 and 7.1), small-segment merging, and the SA (3.12), BR (3.13),
//! Dice and SCV (3.14) metrics, all built on `cvt-core`.
//!
//! Status: created by the foundation issue; the algorithms land with the CVT engine issue.
