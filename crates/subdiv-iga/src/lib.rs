//! # subdiv-iga — Loop-subdivision isogeometric analysis
//!
//! Thesis ch. 6.1: the Loop subdivision surface of a closed triangle mesh, its basis functions,
//! the LBO/SLO operators on it and their eigenfunctions.
//!
//! One step of Loop subdivision with its sparse matrix ([`subdivide`], thesis
//! (6.8)–(6.9)), the twelve quartic box-spline basis functions of a regular patch with first and
//! second derivatives ([`box_spline`], Stam 1998), patches with one extraordinary vertex by
//! repeated local subdivision ([`irregular`], thesis (6.11)), and the control nets of patches
//! gathered from the mesh ([`patch`]).
//!
//! ```
//! use subdiv_iga::{patch::{HalfEdges, regular_point}, subdivide::subdivide};
//! // A torus of valence-6 vertices: every patch is regular, and the limit surface does not
//! // change under subdivision.
//! let coarse = geometry::generate::torus(2.0, 0.7, 12, 8);
//! let fine = subdivide(&coarse).unwrap().mesh;
//! let tri = coarse.triangles[5];
//! let net = HalfEdges::new(&coarse).regular_net(tri).unwrap();
//! let p = regular_point(&coarse.positions, &net, 0.2, 0.1)[0];
//! // Face 5's first child is (P0, m01, m20), covering u + v ≤ 1/2 at twice the scale.
//! let child = fine.triangles[4 * 5];
//! let q = regular_point(&fine.positions, &HalfEdges::new(&fine).regular_net(child).unwrap(), 0.4, 0.2)[0];
//! assert!((0..3).all(|k| (p[k] - q[k]).abs() < 1e-12));
//! ```
//!
//! Also: Gauss rules ([`quadrature`]); assembly of the mass matrix C and the LBO and SLO
//! stiffness on the limit surface ([`assemble`], directly or through one refinement and
//! C₀ = SᵀC₁S, on one shared CSR pattern, [`sparse`]); limit-surface differential geometry —
//! normal, fundamental forms, H, K, principal curvatures — and integration over the limit
//! surface ([`evaluate`]); the fitted geometry whose limit interpolates the input ([`fit`]); a
//! dense generalised eigensolver ([`dense_eigen`]) and a certified sparse one (block
//! shift-invert Lanczos with an inertia check, [`sparse_eigen`]); the cotangent baseline
//! ([`cotan`]); and [`spectrum`], from a mesh to its checked modes:
//!
//! ```
//! use subdiv_iga::spectrum::{SpectrumParams, spectrum};
//! // The unit sphere's LBO: 0, then l(l+1) = 2 three times.
//! let s = spectrum(&geometry::generate::icosphere(2), &SpectrumParams::default()).unwrap();
//! assert!(s.certified && s.eigenvalues[0].abs() < 1e-9);
//! assert!(s.eigenvalues[1..4].iter().all(|l| (l - 2.0).abs() < 1e-2));
//! ```

pub mod assemble;
pub mod box_spline;
pub mod cotan;
pub mod dense_eigen;
pub mod error;
pub mod evaluate;
pub mod fit;
pub mod irregular;
pub mod patch;
pub mod quadrature;
pub mod seq;
pub mod sparse;
pub mod sparse_eigen;
pub mod spectrum;
pub mod subdivide;

pub use error::SubdivError;
