//! # hexmesh — all-hex meshes from polycubes
//!
//! Thesis ch. 4.3 and 5.3: a closed genus-0 surface, its polycube (`polycube`), and from it a
//! conforming all-hex mesh whose boundary nodes lie on the surface.
//!
//! 1. [`lattice`]: the polycube quantised to an integer lattice (order-preserving per axis,
//!    so no chart, edge or corner is lost) and its solid found by ray parity along all three
//!    axes;
//! 2. [`uniform`]: one hex per inside cell; the boundary checked to be one closed sphere;
//! 3. [`placement`]: boundary nodes through the polycube's inverse map onto the surface,
//!    interior nodes by the discrete harmonic extension; [`surface`]: the boundary quads
//!    relaxed and optimised on the surface first;
//! 4. [`pillow`]: one layer of hexes along the boundary, so no hex has two boundary faces;
//! 5. [`optimise`]: untangling (Knupp's objective on the interior nodes), then per-vertex
//!    maximisation of a soft minimum of the scaled Jacobians and mean ratios that does not
//!    lower the mesh's minimum; boundary nodes slide on the surface (projected back), or along
//!    sharp polycube edges, and the corners of those stay; [`untangle`]: what the sweeps leave
//!    inverted, the nodes around it all at once, then the sweeps again; [`coverage`]: in the full sweeps a
//!    boundary node may not leave the input farther than a tolerance from the hex boundary,
//!    and afterwards the nodes whose quads miss it by more move toward it;
//! 6. [`metrics`]: quality and the two-sided Hausdorff distance to the input;
//! 7. [`tmesh`] (when asked for): the volumetric T-mesh — the result's hexes split into eight,
//!    recursively, where the boundary is farther from the input than a tolerance; blocks of
//!    siblings split whole, strongly balanced, hanging nodes marked.
//!
//! [`hex_mesh`] runs it all, for several polycubes in turn when needed ([`attempts`]: the
//! polycube of a copy of the surface deformed toward the axes, `polycube::deform`, first, then
//! the surface's own, …, until a mesh meets the quality targets), and when none does through
//! [`voxel`], the grid-based mesher that needs no polycube (the cells of a uniform grid inside
//! the surface, made manifold, their boundary nodes on the surface, then steps 4–6), keeping
//! the best mesh. Tori go through [`torus`] instead: the thesis' primitive of four cube domains
//! glued end to end, mapped onto the surface from its own axis.
//!
//! ```
//! use geometry::generate::icosphere;
//! use hexmesh::{HexParams, Resolution, hex_mesh};
//! let sphere = icosphere(3);
//! let p = HexParams { resolution: Resolution::Cells(6), ..Default::default() };
//! let (pc, out) = hex_mesh(&sphere, &Default::default(), &p).unwrap();
//! assert_eq!(pc.expect("the polycube's mesh meets the targets").corners.len(), 8);
//! assert_eq!(out.quality.inverted, 0);
//! // Boundary nodes are on the input surface.
//! let bvh = geometry::closest::TriangleBvh::new(&sphere);
//! let off = |v: u32| bvh.nearest(out.mesh.positions[v as usize]).unwrap().0;
//! assert!(out.boundary.cells.iter().flatten().all(|&v| off(v) < 1e-9));
//! ```

pub mod attempts;
pub mod coverage;
pub mod error;
pub mod lattice;
pub mod metrics;
pub mod optimise;
pub mod pillow;
pub mod pipeline;
pub mod placement;
pub mod surface;
pub mod tmesh;
pub mod torus;
pub mod uniform;
pub mod untangle;
pub mod voxel;

pub use attempts::{Attempt, Mesher, Method, PolycubeChoice, Targets};
pub use error::HexError;
pub use lattice::Lattice;
pub use metrics::Hausdorff;
pub use optimise::{OptimiseParams, OptimiseStats};
pub use pipeline::{HexOutput, HexParams, Resolution, StageQuality, hex_mesh, hex_mesh_from_polycube};
pub use tmesh::{TMesh, TMeshParams, TMeshStats, tmesh};
pub use torus::torus_hex_mesh;
pub use voxel::voxel_hex_mesh;
