//! # cvtmesh — centroidal Voronoi tessellation for image and mesh processing
//!
//! The facade of the workspace: each narrow crate is re-exported as a module, so one dependency
//! gives the whole toolkit while each crate stays usable alone.
//!
//! | module | crate | thesis |
//! |---|---|---|
//! | [`geometry`] | shared types, topology, quality metrics, file formats | — |
//! | [`cvt`] | the generic CVT engine | ch. 3.1–3.2 |
//! | [`image_seg`] | 2D/3D HEWCVT image segmentation | ch. 3.2, 7.1 |
//! | [`superpixel`] | adaptive superpixels, SLIC baseline | ch. 3.3–3.4 |
//! | [`mesh_seg`] | normal-space / eigen-space / skeleton CVT of surfaces | ch. 4.2, 5.1–5.2, 6.2 |
//! | [`subdiv_iga`] | Loop subdivision IGA, LBO/SLO eigenfunctions | ch. 6.1 |
//! | [`polycube`] | polycube structure and parametric mapping | ch. 4.1 |
//! | [`hexmesh`] | all-hex meshes, pillowing, T-meshes | ch. 4.3, 5.3 |
//! | [`tetmesh`] | dual-contouring tet meshes | ch. 7.2–7.4 |
//! | [`geoflow`] | GHO geometric flows and baseline smoothers | ch. 7.3 |
//!
//! ```
//! use cvtmesh::geometry::{generate, info};
//! let sphere = generate::icosphere(2);
//! let report = info::surface_info(&sphere).unwrap();
//! assert_eq!((report.genus, report.closed), (Some(0), true));
//! ```

pub use cvt_core as cvt;
pub use geoflow;
pub use geometry;
pub use hexmesh;
pub use image_seg;
pub use mesh_seg;
pub use polycube;
pub use subdiv_iga;
pub use superpixel;
pub use tetmesh;
