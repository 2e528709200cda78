//! # cvt-core — one centroidal Voronoi tessellation engine for every space
//!
//! Every CVT variant of the thesis is one loop over points x_i in a feature space
//! (ch. 3.1–3.2, 4.2, 5.1, 6.2, 7.1):
//! - **assign**: label_i = argmin_k d²(x_i, c_k) + 2λ·ñ_k(i), where ñ_k(i) counts the
//!   neighbours of i outside cluster k (the edge-weighted distance of (3.5); λ = 0 is k-means);
//! - **update**: the mean of each cluster (classic CVT (3.3), EWCVT), the harmonic soft
//!   memberships u_ik of (3.8) over all points (HEWCVT; or over each cluster's own points
//!   with [`HarmonicSum::Cluster`]), or Powell's method on the cluster's
//!   share of the energy for the L∞ metric ((6.14)–(6.15));
//! - **stop** when |E_{t+1} − E_t| / E_t < ε (1e-4) or at the iteration cap.
//!
//! The caller gives the points ([`Points`]: flat f64 of any dimension, optional per-point and
//! per-dimension weights), a [`Neighbourhood`] (CSR lists for mesh rings, grid stencils for
//! pixels and voxels) and [`CvtParams`]. The crate knows nothing of images or meshes and
//! depends on no other cvtmesh crate.
//!
//! ```
//! use cvt_core::{run, CvtParams, Init, Model, Neighbourhood, Points, Silent, StencilShape};
//! // A 1D "image" of 8×8 pixels: left half dark, right half bright, one noisy pixel.
//! let mut v = vec![0.0; 64];
//! for i in 0..64 { if i % 8 >= 4 { v[i] = 1.0; } }
//! v[9] = 0.9;
//! let pts = Points::new(&v, 1).unwrap();
//! let nb = Neighbourhood::grid([8, 8, 1], StencilShape::Square, 1).unwrap();
//! let p = CvtParams { clusters: 2, model: Model::Harmonic, lambda: 0.2, init: Init::Given(vec![0.2, 0.8]), ..Default::default() };
//! let out = run(&pts, &nb, &p, &Silent).unwrap();
//! assert_eq!(out.labels[9], out.labels[8]); // the edge term pulls the noisy pixel back
//! assert_ne!(out.labels[0], out.labels[7]);
//! ```
//!
//! ## Energies
//! - Classic: E = Σ_i ρ_i d²(x_i, c_{l_i}) (3.2).
//! - EWCVT: E = Σ_i ρ_i (d²(x_i, c_{l_i}) + λ ñ_{l_i}(i)). **Departure from (3.5):** the thesis
//!   writes 2λñ in the energy as in the distance, but a disagreeing neighbour pair is counted
//!   from both of its ends, so the assignment by the 2λñ distance does not descend (3.5); it
//!   descends exactly this energy (for symmetric neighbourhoods), which is therefore
//!   non-increasing per iteration (tested). The segmentation is the thesis' — only the energy
//!   reported (and so the SCV) is the consistent one.
//! - HEWCVT: E = Σ_i ρ_i L / Σ_l D_il^{-1}, D_il = d²(x_i, c_l) + 2λñ_l(i) (3.6), with a
//!   point that sits exactly on a generator contributing 0.
//!
//! ## Warm start
//! With `warm_start` the edge-weighted iterations start from a clustering at λ = 0 (Lloyd, then
//! harmonic k-means for HEWCVT), checked for the basin with two generators in one class by a
//! deterministic merge–split trial (L ≥ 3, L2 metric), and settled on the distinct values of a grey image
//! (module `warmup`, private; docs/segmentation.md has the measurements).
//!
//! ## Edge counts and determinism
//! n_k(i) is kept for every point and cluster ([`counts`]): computed once by summed-area
//! tables (square/cube stencils), x-run prefix sums (disk/sphere) or one walk of the lists
//! (CSR), then updated incrementally when a label changes — a point's edge term is O(1), never
//! a walk of its neighbourhood per cluster. Assignment sweeps in place over a colouring of the
//! neighbourhood graph (no two neighbours share a colour; grids colour by coordinates modulo
//! ω+1), each colour class in parallel; reductions add fixed-size chunks in a fixed order.
//! The result is bit-identical for any number of threads.

pub mod counts;
pub mod engine;
pub mod error;
pub mod exclusion;
pub mod init;
pub mod multistart;
pub mod neighbourhood;
pub mod params;
pub mod points;
pub mod powell;
mod warmup;

pub use engine::{CvtOutput, Observer, Silent, harmonic_terms, run, run_excluding};
pub use error::CvtError;
pub use exclusion::{Exclusion, NO_PARTNER, Partners, opposite_pairs};
pub use multistart::{run_seeds, scv};
pub use neighbourhood::{CsrNeighbourhood, GridStencil, Neighbourhood, StencilShape};
pub use params::{CvtParams, HarmonicSum, Init, Metric, Model};
pub use points::Points;
