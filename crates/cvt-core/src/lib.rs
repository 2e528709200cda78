//! # cvt-core — the generic centroidal Voronoi tessellation engine
//!
//! Will hold the one CVT loop every variant of the thesis reuses (ch. 3.1–3.2, 4.2, 5.1, 6.2):
//! points of any dimension with optional per-point and per-dimension weights, a neighbourhood
//! abstraction (CSR lists, grid stencils counted with running sums), classic CVT / k-means
//! (3.2)–(3.3), the edge-weighted distance (3.5), the harmonic energy and update (3.6)–(3.8),
//! and the L2 / L∞ metrics (6.14)–(6.15). It knows nothing of pixels or triangles and depends on
//! no other crate of the workspace, so it can be lifted into an unrelated project alone.
//!
//! Status: created by the foundation issue; the engine lands with the CVT engine issue.
