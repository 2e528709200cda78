//! Interface smoothing: Taubin's λ|μ filter (a shrinking umbrella step λ > 0 followed by an
//! inflating one μ < −λ) on every interface sheet and triple line, each vertex averaging over its
//! neighbours on its own sheet or line, so sheets stay sheets and lines stay lines. λ|μ removes
//! the voxel-scale bumps of the dual-contoured surface without the shrinkage of plain Laplacian
//! smoothing; what volume it still moves is restored afterwards by [`crate::volume`]. Every
//! step goes through [`crate::guard`]: no tet inverts or gets worse against the targets.
//!
//! [`Smoother::Gho`] runs the anisotropic GHO flow (thesis 7.3, [`geoflow`]) instead on each
//! material's closed boundary surface, moving only the sheet vertices of the interfaces whose
//! lower label is that material (each sheet once) and holding triple lines, junctions and the
//! other sheets; the lines are then smoothed by λ|μ along themselves. A material whose boundary
//! is not a closed 2-manifold (pinched labels) keeps λ|μ for its sheets. The flow's moves go
//! through the same guard.

use crate::guard::{Thresholds, apply_guarded};
use crate::vertex_class::{VertexClass, VertexClasses};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which smoother moves the interface sheets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Smoother {
    /// Taubin's λ|μ on sheets and lines.
    Taubin,
    /// The anisotropic GHO flow on each material's boundary, λ|μ on the lines.
    Gho,
}

/// Parameters of [`smooth_interfaces`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SmoothParams {
    /// The sheets' smoother.
    pub smoother: Smoother,
    /// λ|μ step pairs.
    pub iterations: usize,
    /// The shrinking factor λ.
    pub lambda: f64,
    /// The inflating factor μ (negative, |μ| slightly above λ).
    pub mu: f64,
    /// The GHO flow's parameters: by default the thesis' flow time on its brain meshes (100
    /// steps of 0.02, t = 2) as 20 steps of 0.1 (the semi-implicit step is stable at 0.1, and a
    /// step on a mesher's interfaces costs seconds), T = 1 per mean edge.
    pub gho: geoflow::gho::GhoParams,
}

impl Default for SmoothParams {
    /// Taubin's classic pair (pass-band k ≈ 0.1), three iterations: enough to take the corners
    /// off the voxel steps, few enough to stay on the interface. The GHO flow, when chosen,
    /// runs for the thesis' time t = 2 with T = 1 per mean edge.
    fn default() -> Self {
        SmoothParams {
            smoother: Smoother::Taubin,
            iterations: 3,
            lambda: 0.5,
            mu: -0.53,
            // The thesis' weight read off the surface itself, as measured on the brain phantom
            // (docs/geoflow.md, "In the tet mesher"); the denoising default is not measured there.
            gho: geoflow::gho::GhoParams {
                threshold: 1.0,
                steps: 20,
                dt: 0.1,
                weight: geoflow::weight::Weight::Thesis,
                placement: geoflow::weight::Placement::Outside,
                creases: None,
                chi_scale: 0.0,
                floor: 0.0,
                control_mesh: false,
                ..Default::default()
            },
        }
    }
}

/// Moves kept and proposed by [`smooth_interfaces`].
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SmoothStats {
    /// Vertex moves proposed over all steps.
    pub proposed: usize,
    /// Moves kept by the guard.
    pub kept: usize,
    /// Materials whose sheets the GHO flow smoothed.
    pub gho_materials: usize,
    /// Materials left to λ|μ (boundary not a closed 2-manifold, or the flow failed).
    pub gho_fallbacks: usize,
    /// Why, per material left to λ|μ: "label N: the flow's error".
    pub gho_fallback_reasons: Vec<String>,
}

/// Smoothing of the interface sheets and lines (see the module docs).
pub fn smooth_interfaces(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    p: &SmoothParams,
    targets: &Thresholds,
) -> SmoothStats {
    let mut stats = SmoothStats::default();
    let taubin_too: Vec<bool> = match p.smoother {
        Smoother::Taubin => vec![true; mesh.positions.len()],
        Smoother::Gho => gho_sheets(mesh, stars, classes, p, targets, &mut stats),
    };
    let movers: Vec<u32> = (0..mesh.positions.len() as u32)
        .filter(|&v| {
            matches!(classes.class[v as usize], VertexClass::Sheet(_) | VertexClass::Line(_))
                && classes.surface_neighbours.row_len(v as usize) >= 2
                && taubin_too[v as usize]
        })
        .collect();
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

/// The GHO flow on every material's boundary (see the module docs); returns the vertices λ|μ
/// still has to smooth (the lines, and the sheets of materials the flow could not take).
fn gho_sheets(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    p: &SmoothParams,
    targets: &Thresholds,
    stats: &mut SmoothStats,
) -> Vec<bool> {
    let mut taubin_too: Vec<bool> = classes.class.iter().map(|c| matches!(c, VertexClass::Line(_))).collect();
    // The pass that owns a sheet vertex: its interface's first (lower, or only) label.
    let owner = |v: u32| match classes.class[v as usize] {
        VertexClass::Sheet([inner, _]) => Some(inner),
        _ => None,
    };
    // Every material's flow input first (surface split at its fans, the held vertices, the
    // mesh vertex of each copy), so that they can all be written out before the long flows.
    let mut inputs = Vec::new();
    for s in crate::surfaces::material_surfaces(mesh) {
        // Where the material touches itself at a vertex, its boundary is split into one copy
        // per fan, and the copies held: the flow needs a 2-manifold.
        let (split, origin) = match geometry::fans::split_fans(&s.surface) {
            Ok(split) => split,
            Err(e) => {
                stats.gho_fallbacks += 1;
                stats.gho_fallback_reasons.push(format!("label {}: splitting its fans: {e}", s.label));
                for &v in s.vertices.iter().filter(|&&v| owner(v) == Some(s.label)) {
                    taubin_too[v as usize] = true;
                }
                continue;
            }
        };
        let mut copies = vec![0u32; s.vertices.len()];
        for &o in &origin {
            copies[o as usize] += 1;
        }
        let vertex: Vec<u32> = origin.iter().map(|&o| s.vertices[o as usize]).collect();
        let fixed: Vec<bool> =
            (0..origin.len()).map(|k| copies[origin[k] as usize] > 1 || owner(vertex[k]) != Some(s.label)).collect();
        if fixed.iter().all(|&f| f) {
            continue;
        }
        inputs.push((s.label, split, vertex, fixed));
    }
    // A flow that fails deep inside a long mesher run is reproduced from these alone.
    if let Some(dir) = std::env::var_os("TETMESH_GHO_DUMP") {
        for (label, split, _, fixed) in &inputs {
            let base = std::path::Path::new(&dir).join(format!("gho_input_label{label}"));
            let held: String = (0..fixed.len()).filter(|&k| fixed[k]).map(|k| format!("{k}\n")).collect();
            if let Err(e) = geometry::io::write_mesh(&base.with_extension("off"), split)
                .map_err(|e| e.to_string())
                .and_then(|_| std::fs::write(base.with_extension("fixed"), held).map_err(|e| e.to_string()))
            {
                eprintln!("TETMESH_GHO_DUMP: {e}");
            }
        }
    }
    let mut moves = Vec::new();
    for (label, split, vertex, fixed) in inputs {
        match geoflow::gho::gho_flow(&split, Some(&fixed), true, &p.gho) {
            Ok((out, _)) => {
                stats.gho_materials += 1;
                for k in (0..vertex.len()).filter(|&k| !fixed[k]) {
                    moves.push((vertex[k], out.positions[k]));
                }
            }
            Err(e) => {
                stats.gho_fallbacks += 1;
                stats.gho_fallback_reasons.push(format!("label {label}: {e}"));
                for k in (0..vertex.len()).filter(|&k| !fixed[k]) {
                    taubin_too[vertex[k] as usize] = true;
                }
            }
        }
    }
    stats.proposed += moves.len();
    stats.kept += apply_guarded(mesh, stars, &moves, targets);
    taubin_too
}
