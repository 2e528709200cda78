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
//! [`eigen_space`]: the segmentation of a closed surface in the space of chosen SLO or LBO
//! eigenfunctions (thesis 5.1.1, 6.2.1, (5.5)–(5.7), (6.14)–(6.15)) by harmonic
//! boundary-enhanced CVT with the L2 or L∞ norm, its cluster boundaries traced into feature
//! lines ([`features`]). The modes come from `subdiv-iga`:
//!
//! ```
//! use geometry::generate::icosphere;
//! use mesh_seg::{EigenSegParams, segment_eigen};
//! // The sphere's first mode (∝ z): two clusters split along the equator, one loop.
//! let sphere = icosphere(3);
//! let z: Vec<f64> = sphere.positions.iter().map(|p| p[2]).collect();
//! let seg = segment_eigen(&sphere, &[z], &EigenSegParams { clusters: 2, ..Default::default() }).unwrap();
//! assert_eq!((seg.regions, seg.feature_lines, seg.junctions), (2, 1, 0));
//! ```
//!
//! Skeleton-based CVT (ch. 5.2) is still to come.

pub mod eigen_space;
pub mod error;
pub mod features;
pub mod normal_space;

pub use eigen_space::{EigenInit, EigenSegParams, EigenSegmentation, FeatureScale, segment_eigen};

pub use cvt_core::HarmonicSum;
pub use error::MeshSegError;
pub use normal_space::{
    DIRECTION_NAMES, Method, NormalInit, NormalSegParams, NormalSegmentation, outward_normals, principal_frame,
    segment_normals,
};
