//! Errors of polycube construction.

/// What can be wrong with a polycube problem.
#[derive(Debug, thiserror::Error)]
pub enum PolycubeError {
    /// The surface cannot be used (open, non-manifold, degenerate, …).
    #[error(transparent)]
    Geometry(#[from] geometry::GeometryError),
    /// The segmentation refused the problem.
    #[error(transparent)]
    Segmentation(#[from] mesh_seg::MeshSegError),
    /// A surface of genus other than 0 (the polycube of one cube-like domain needs a sphere).
    #[error(
        "the surface has genus {genus}; polycubes are built for genus-0 surfaces only (tori and higher genus are not supported)"
    )]
    Genus {
        /// Its genus.
        genus: i64,
    },
    /// The copy deformed toward the axes ([`crate::deform`]) could not be segmented.
    #[error("the copy of the surface deformed toward the axes cannot be segmented: {0}")]
    Deformed(String),
    /// A parameter outside its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        message: String,
    },
}
