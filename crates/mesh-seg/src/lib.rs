//! # mesh-seg — surface segmentation by CVT in derived spaces
//!
//! [`normal_space`]: the six-direction segmentation of a closed surface by classic CVT or
//! harmonic boundary-enhanced CVT (HBECVT) of its triangle normals (thesis ch. 4.1–4.2,
//! (4.1)–(4.9)), with the polycube rule that opposite directions never touch — the first step
//! of polycube construction (the `polycube` crate takes it from there). Built on `cvt-core`.
//!
//! ```
//! use geometry::generate::icosphere;
//! use mesh_seg::{NormalSegParams, segment_normals};
//! let sphere = icosphere(3);
//! let seg = segment_normals(&sphere, &NormalSegParams::default()).unwrap();
//! // Six direction clusters, none touching its opposite.
//! let mut used = [false; 6];
//! seg.labels.iter().for_each(|&l| used[l as usize] = true);
//! assert!(used.iter().all(|&u| u));
//! assert_eq!(seg.opposite_contacts, 0);
//! ```
//!
//! Eigen-space CVT on SLO eigenfunctions (ch. 5.1, 6.2.1) and skeleton-based CVT (ch. 5.2)
//! land with the subdivision issue.

pub mod error;
pub mod normal_space;

pub use error::MeshSegError;
pub use normal_space::{
    DIRECTION_NAMES, Method, NormalInit, NormalSegParams, NormalSegmentation, outward_normals, principal_frame,
    segment_normals,
};
