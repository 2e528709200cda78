//! Interface smoothing: Taubin's λ|μ filter (a shrinking umbrella step λ > 0 followed by an
//! inflating one μ < −λ) on every interface sheet and triple line, each vertex averaging over its
//! neighbours on its own sheet or line, so sheets stay sheets and lines stay lines. λ|μ removes
//! the voxel-scale bumps of the dual-contoured surface without the shrinkage of plain Laplacian
//! smoothing; what volume it still moves is restored afterwards by [`crate::volume`]. Every
//! step goes through [`crate::guard`]: no tet inverts or gets worse against the targets.
//!
//! This is the "volume-preserving smoother now" of the tetmesh issue; the anisotropic GHO flow
//! (thesis 7.3) will plug in at the same place.

use crate::guard::{Thresholds, apply_guarded};
use crate::vertex_class::{VertexClass, VertexClasses};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Parameters of [`smooth_interfaces`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmoothParams {
    /// λ|μ step pairs.
    pub iterations: usize,
    /// The shrinking factor λ.
    pub lambda: f64,
    /// The inflating factor μ (negative, |μ| slightly above λ).
    pub mu: f64,
}

impl Default for SmoothParams {
    /// Taubin's classic pair (pass-band k ≈ 0.1), three iterations: enough to take the corners
    /// off the voxel steps, few enough to stay on the interface.
    fn default() -> Self {
        SmoothParams { iterations: 3, lambda: 0.5, mu: -0.53 }
    }
}

/// Moves kept and proposed by [`smooth_interfaces`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SmoothStats {
    /// Vertex moves proposed over all steps.
    pub proposed: usize,
    /// Moves kept by the guard.
    pub kept: usize,
}

/// Taubin smoothing of the interface sheets and lines (see the module docs).
pub fn smooth_interfaces(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    p: &SmoothParams,
    targets: &Thresholds,
) -> SmoothStats {
    let movers: Vec<u32> = (0..mesh.positions.len() as u32)
        .filter(|&v| {
            matches!(classes.class[v as usize], VertexClass::Sheet(_) | VertexClass::Line(_))
                && classes.surface_neighbours.row_len(v as usize) >= 2
        })
        .collect();
    let mut stats = SmoothStats::default();
    for _ in 0..p.iterations {
        for factor in [p.lambda, p.mu] {
            let positions = &mesh.positions;
            let moves: Vec<(u32, [f64; 3])> = movers
                .par_iter()
                .map(|&v| {
                    let nb = classes.surface_neighbours.row(v as usize);
                    let x = positions[v as usize];
                    let mut mean = [0.0; 3];
                    for &w in nb {
                        let y = positions[w as usize];
                        for k in 0..3 {
                            mean[k] += y[k];
                        }
                    }
                    let inv = 1.0 / nb.len() as f64;
                    (v, std::array::from_fn(|k| x[k] + factor * (mean[k] * inv - x[k])))
                })
                .collect();
            stats.proposed += moves.len();
            stats.kept += apply_guarded(mesh, stars, &moves, targets);
        }
    }
    stats
}
