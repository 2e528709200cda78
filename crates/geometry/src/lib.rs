//! # geometry — shared types, topology, quality metrics and file formats of cvtmesh
//!
//! Every other cvtmesh crate builds on these types:
//! - [`TriMesh`] (positions f64, triangles u32) and its derived [`Topology`]: edges, edge→faces,
//!   face adjacency, vertex→faces and vertex→vertices (CSR), boundary loops, components, Euler
//!   characteristic, genus, manifoldness, orientation; k-rings of vertices and triangles (the
//!   vertex-sharing ω-rings of the thesis' boundary terms, ch. 3.2, 4.2).
//! - [`Grid2`] / [`Grid3`] images and volumes with spacing and origin.
//! - [`TetMesh`], [`HexMesh`] (8-node, VTK order), [`QuadMesh`], each with per-element labels,
//!   and [`CellMesh`], the mixed container of the VTK/MEDIT formats.
//! - [`quality`]: hex scaled Jacobian and condition number, tet dihedral angles and the Joe–Liu
//!   parameter (thesis 7.3), quad scaled Jacobian, triangle aspect ratio, [`quality::Summary`].
//! - [`io`]: OBJ, OFF, PLY, STL, VTK, MEDIT, PNG/JPEG/TIFF, NIfTI-1, MetaImage, INRIMAGE-4.
//! - [`validate`]: checks that name the problem and its location.
//! - [`lbfgs`]: limited-memory BFGS with a backtracking line search, and [`foldover`]: the
//!   foldover-free barrier χ and its ε schedule (the untanglers).
//! - [`cg3`]: Jacobi-preconditioned conjugate gradients on three columns (node positions).
//! - [`sym3`]: eigen-decomposition of symmetric 3×3 matrices (principal axes).
//!
//! ```
//! use geometry::{TriMesh, Topology};
//! // A tetrahedron's surface: closed, genus 0.
//! let mesh = TriMesh::new(
//!     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
//!     vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
//! );
//! let topo = Topology::new(&mesh).unwrap();
//! assert_eq!(topo.euler_characteristic(), 2);
//! assert_eq!(topo.genus(), Some(0));
//! assert!(topo.is_closed() && topo.is_oriented());
//! ```

pub mod cells;
pub mod cg3;
pub mod closest;
pub mod colour;
pub mod csr;
pub mod error;
pub mod fans;
pub mod foldover;
pub mod generate;
pub mod grid;
pub mod info;
pub mod io;
pub mod lbfgs;
pub mod quality;
pub mod render;
pub mod rings;
pub mod sym3;
pub mod topology;
pub mod trimesh;
pub mod validate;
pub mod vec3;

pub use cells::{CellMesh, HexMesh, QuadMesh, TetMesh};
pub use csr::Csr;
pub use error::{GeometryError, Location, Result};
pub use grid::{Grid2, Grid3};
pub use topology::Topology;
pub use trimesh::TriMesh;
pub use vec3::Aabb;
