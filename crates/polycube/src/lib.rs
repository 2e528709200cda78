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
//! Then the polycube itself ([`structure`]: chart heights from an ordering-constrained QP,
//! edges, corners, polygons), the map of every vertex onto it ([`mapping`]: chord length on
//! the edges, Tutte inside, folds untangled by [`untangle`]) and its inverse ([`inverse`]: a
//! polycube point back to a surface triangle and barycentric coordinates).
//!
//! ```
//! # use geometry::generate::icosphere;
//! # use polycube::{PolycubeParams, polycube_segmentation};
//! let mesh = icosphere(3);
//! let out = polycube_segmentation(&mesh, &PolycubeParams::default()).unwrap();
//! let inv = out.inverse_map(&mesh).unwrap();
//! let corner = *out.structure.as_ref().unwrap().corner_position.values().next().unwrap();
//! let back = inv.locate(corner).unwrap(); // on the sphere
//! let r = back.position.iter().map(|x| x * x).sum::<f64>().sqrt();
//! assert!((r - 1.0).abs() < 1e-9);
//! ```

pub mod charts;
pub mod constraints;
pub mod deform;
pub mod error;
pub mod inverse;
pub mod mapping;
pub mod pipeline;
pub mod structure;
pub mod untangle;
pub mod valence;

pub use charts::{Charts, Corner, charts, direction_sign, direction_vector};
pub use constraints::{Enforced, RepairParams, Violation, enforce};
pub use error::PolycubeError;
pub use inverse::{InverseMap, SurfacePoint};
pub use mapping::{Mapping, Spread, map_to_polycube};
pub use pipeline::{PolycubeParams, PolycubeSegmentation, constrained_segmentation, polycube_segmentation};
pub use structure::{Structure, StructureProblem, structure};
