//! Errors of hex meshing.

/// Why a surface could not be hex meshed.
#[derive(Debug, thiserror::Error)]
pub enum HexError {
    /// The polycube construction refused the surface (open, non-manifold, genus, …).
    #[error(transparent)]
    Polycube(#[from] polycube::PolycubeError),
    /// The polycube was built but is not valid: it is never meshed.
    #[error("the polycube is not valid ({0}); it is not meshed")]
    InvalidPolycube(String),
    /// The polycube's solid cannot be told from its polygons (they cross one another).
    #[error("the polycube's polygons do not bound one solid ({0}); it is not meshed")]
    NotASolid(String),
    /// The grid-based mesher's cells do not make a solid of the surface's topology.
    #[error("the grid-based mesh {0}; it is not meshed")]
    Grid(String),
    /// A boundary node of the grid found no surface point through the inverse map.
    #[error("{misses} boundary nodes of the grid are not on the polycube (inverse map misses)")]
    InverseMiss {
        /// How many.
        misses: usize,
    },
    /// A surface this mesher does not handle (genus 2 or more, or a torus whose tube is not
    /// star-shaped about its centre circle).
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// A parameter outside its range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        message: String,
    },
}
