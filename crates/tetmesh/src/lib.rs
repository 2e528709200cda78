//! # tetmesh — multi-material tetrahedral meshes of labelled volumes
//!
//! From a labelled voxel volume (`Grid3<u32>`, label 0 = background) to a conforming
//! multi-material tet mesh by dual contouring (thesis ch. 7.2, "Tetrahedral and Hexahedral Mesh
//! Generation"):
//! - [`dual_contour()`]: one dual vertex per cell of voxel centres (the mass centre of its
//!   material-change edges' midpoints, or the cell centre), a pyramid pair per material-change
//!   edge and a diamond per interior edge, split into 2 and 4 tets, each labelled with its
//!   material; background excluded by default ([`DcParams::background`] meshes it too).
//! - [`check_conformity`]: face matching, interface and boundary faces, and each material's
//!   boundary surface checked as a closed 2-manifold.
//! - [`mesh_metrics`]: per material tets, volume against voxel volume, dihedral and Joe–Liu
//!   extremes; overall [`geometry::quality::TetQuality`].
//!
//! - [`improve()`] (thesis 7.3): Taubin smoothing of the interface sheets and triple lines
//!   ([`smooth`]), per-material volume correction back to the voxel volumes ([`volume`]),
//!   optimisation-based smoothing on the thesis' Joe–Liu objective plus the dihedral targets
//!   ([`optimise`]), and where tets still miss the targets face swaps and edge removal inside
//!   the materials ([`swap`]); every move is guarded ([`guard`]): no tet inverts, none gets
//!   worse against the targets.
//! - [`coarsen()`]: adaptive interiors by guarded edge collapse away from the interfaces, and
//!   with [`CoarsenParams::interfaces`] coarser interfaces too, keeping every material's closed
//!   boundary and its shape within a quadric tolerance ([`interface_collapse`]).
//! - [`make_manifold`]: pinched material surfaces resolved by relabelling (removes the
//!   non-manifold edges; non-manifold vertices can remain, see `docs/tetmesh.md`).
//! - [`material_surfaces`]: each material's boundary as a triangle mesh, for viewing.
//!
//! Not here yet: a complete resolution of ambiguous cells (every label's region a disk on every
//! vertex link), and an octree-speed coarsening of large interiors (see `docs/tetmesh.md`).
//!
//! ```
//! use geometry::Grid3;
//! use tetmesh::{DcParams, check_conformity, dual_contour, mesh_metrics};
//!
//! // A 4×2×2 block: label 1 for x < 2, label 2 for x ≥ 2, in background (the padding).
//! let mut labels = Grid3::filled([4, 2, 2], 1u32);
//! for z in 0..2 { for y in 0..2 { for x in 2..4 { let i = labels.index(x, y, z); labels.data[i] = 2; } } }
//! let out = dual_contour(&labels, &DcParams::default()).unwrap();
//! out.mesh.validate().unwrap(); // every tet of positive volume
//! let conf = check_conformity(&out.mesh);
//! assert!(conf.faces_match() && conf.interface_faces > 0);
//! assert!(conf.materials.iter().all(|m| m.is_closed_manifold()));
//! let metrics = mesh_metrics(&out.mesh, &labels);
//! // mirror-symmetric: both materials get the same volume
//! let (v1, v2) = (metrics.materials[0].volume, metrics.materials[1].volume);
//! assert!((v1 - v2).abs() < 1e-9 && v1 > 0.0);
//!
//! // Improvement: each material back to its voxel volume, quality inside the targets.
//! let mut mesh = out.mesh;
//! let targets = tetmesh::voxel_volumes(&labels).into_iter().filter(|(l, _)| *l != 0).collect();
//! let stats = tetmesh::improve(&mut mesh, &targets, &tetmesh::ImproveParams::default());
//! mesh.validate().unwrap();
//! let after = mesh_metrics(&mesh, &labels);
//! assert!(after.max_relative_volume_difference() < 1e-3, "{:?}", stats.volume);
//! assert!(after.quality.dihedral.min >= 15.0);
//! ```
//!
//! ## Departures from the thesis
//! - Ambiguous cells are not split by a trilinear test (thesis ref. 153); the cell-by-cell dual is kept and
//!   any pyramid that the mass-centre placement would fold is repaired by choosing the better quad
//!   diagonal, then by pulling the dual vertices of its cells towards their cell centres until
//!   every tet is positive (details in [the module](mod@dual_contour)). Conforming and valid,
//!   but a material whose voxels touch only along an edge or a corner gets a non-manifold
//!   boundary there, which [`check_conformity`] reports.
//! - The volume is padded with one layer of background (or of a never-meshed outside marker when
//!   the background is meshed) so that border voxels get complete elements.

pub mod coarsen;
pub mod conformity;
pub mod dual_contour;
pub mod error;
pub mod faces;
pub mod guard;
pub mod improve;
pub mod interface_collapse;
pub mod manifold;
pub mod metrics;
pub mod optimise;
pub mod smooth;
pub mod surfaces;
pub mod swap;
pub mod vertex_class;
pub mod volume;

pub use coarsen::{CoarsenParams, CoarsenStats, PhaseSeconds, coarsen};
pub use conformity::{ConformityReport, SurfaceReport, check_conformity};
pub use dual_contour::{DcDiagnostics, DcOutput, DcParams, dual_contour};
pub use error::TetError;
pub use guard::Targets;
pub use improve::{ImproveParams, ImproveStats, improve};
pub use manifold::{ManifoldStats, make_manifold};
pub use metrics::{MaterialMetrics, MeshMetrics, mesh_metrics, voxel_volumes};
pub use surfaces::{MaterialSurface, material_surfaces};
