//! # polycube — polycube structure from a normal-space segmentation
//!
//! Thesis ch. 4.1–4.2 and 5.2: a closed genus-0 surface is segmented into the six axis
//! directions (`mesh-seg`, CVT or HBECVT of the triangle normals), the connected regions of
//! one direction become charts ([`charts`]), and the constraints a polycube needs are repaired
//! and checked ([`constraints`]): at least four neighbouring charts per chart, every chart a
//! disk, no opposite directions in contact, every corner shared by three charts of three
//! axes. [`pipeline::polycube_segmentation`] runs it all and says which constraint fails where.
//!
//! ```
//! use geometry::generate::icosphere;
//! use polycube::{PolycubeParams, polycube_segmentation};
//! let out = polycube_segmentation(&icosphere(3), &PolycubeParams::default()).unwrap();
//! // A sphere becomes a cube: six charts, eight corners.
//! assert!(out.valid, "{:?}", out.violations);
//! assert_eq!((out.charts, out.corners.len()), (6, 8));
//! ```
//!
//! Still to come (the polycube issue): the polycube's chart coordinates, the bijective
//! chart-to-polygon map and its inverse.

pub mod charts;
pub mod constraints;
pub mod error;
pub mod mapping;
pub mod pipeline;
pub mod structure;
pub mod untangle;

pub use charts::{Charts, Corner, charts};
pub use constraints::{Enforced, RepairParams, Violation, enforce};
pub use error::PolycubeError;
pub use mapping::{Mapping, Spread, map_to_polycube};
pub use pipeline::{PolycubeParams, PolycubeSegmentation, polycube_segmentation};
pub use structure::{Structure, StructureProblem, structure};
