//! Volume correction: every material gets back the volume of its voxels by moving its interface
//! sheets along their normals.
//!
//! With one multiplier μ_a per material (0 for a material without a target, such as the
//! outside), each sheet between `a` and `b` moves by `t_ab = μ_a − μ_b` along its unit normal,
//! which changes `V_a` by ≈ `W_ab·t_ab` (`W_ab` = Σ |g_v| over the sheet, g the volume gradient
//! of [`crate::vertex_class::sheet_normals`]). The μ solving `Σ_b W_ab (μ_a − μ_b) = ΔV_a` give
//! the smallest such offsets in the W-weighted sense — a weighted graph Laplacian over the
//! materials, solved densely (a label volume has at most a few hundred materials). Triple lines
//! and junctions stay; the linearisation and the guard's refusals are made up by repeating.
//!
//! The offset is uniform per sheet: a material's total volume is restored, not each part's. A
//! thin sheet that DC thinned locally gets thickened everywhere by the same distance.

use crate::faces::{Faces, OUTSIDE};
use crate::guard::{Thresholds, apply_guarded};
use crate::vertex_class::{VertexClass, VertexClasses, sheet_normals};
use geometry::quality::tet_signed_volume;
use geometry::vec3::{norm, scale};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Parameters of [`correct_volumes`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VolumeParams {
    /// Rounds at most.
    pub rounds: usize,
    /// Stop when every material is within this relative error.
    pub tolerance: f64,
    /// Largest move per round, as a fraction of the vertex' mean surface edge length.
    pub max_step: f64,
}

impl Default for VolumeParams {
    fn default() -> Self {
        VolumeParams { rounds: 8, tolerance: 1e-4, max_step: 0.25 }
    }
}

/// What [`correct_volumes`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct VolumeStats {
    /// Rounds run.
    pub rounds: usize,
    /// Largest relative volume error over the materials with a target, before.
    pub max_error_before: f64,
    /// The same after.
    pub max_error_after: f64,
    /// Sheet vertex moves kept by the guard, over all rounds.
    pub moves_kept: usize,
    /// Moves proposed.
    pub moves_proposed: usize,
}

/// Volume per label.
pub fn label_volumes(mesh: &TetMesh) -> BTreeMap<i32, f64> {
    let parts: Vec<BTreeMap<i32, f64>> = mesh
        .cells
        .par_chunks(1 << 16)
        .enumerate()
        .map(|(c, chunk)| {
            let mut m = BTreeMap::new();
            for (i, cell) in chunk.iter().enumerate() {
                let t = (c << 16) + i;
                *m.entry(mesh.labels[t]).or_insert(0.0) += tet_signed_volume(&cell.map(|v| mesh.positions[v as usize]));
            }
            m
        })
        .collect();
    let mut all = BTreeMap::new();
    for p in parts {
        for (l, v) in p {
            *all.entry(l).or_insert(0.0) += v;
        }
    }
    all
}

fn max_error(volumes: &BTreeMap<i32, f64>, targets: &BTreeMap<i32, f64>) -> f64 {
    targets
        .iter()
        .filter(|(_, t)| **t > 0.0)
        .map(|(l, t)| ((volumes.get(l).copied().unwrap_or(0.0) - t) / t).abs())
        .fold(0.0, f64::max)
}

/// Solves `A x = b` for a small dense symmetric positive (semi)definite `A` by Gaussian
/// elimination with partial pivoting; a ridge of 1e-12·trace keeps singular systems (materials
/// with no unconstrained neighbour, whose total is fixed) solvable.
fn solve_dense(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let ridge = 1e-12 * (0..n).map(|i| a[i][i]).sum::<f64>().max(1e-300);
    for (i, row) in a.iter_mut().enumerate() {
        row[i] += ridge;
    }
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs())).unwrap_or(col);
        a.swap(col, piv);
        b.swap(col, piv);
        let d = a[col][col];
        if d == 0.0 {
            continue;
        }
        for r in col + 1..n {
            let f = a[r][col] / d;
            if f != 0.0 {
                for k in col..n {
                    a[r][k] -= f * a[col][k];
                }
                b[r] -= f * b[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = if a[r][r] != 0.0 { (b[r] - s) / a[r][r] } else { 0.0 };
    }
    x
}

/// Mean length of the surface edges at each vertex (0 without any).
pub fn surface_edge_scale(mesh: &TetMesh, classes: &VertexClasses) -> Vec<f64> {
    let nb = &classes.surface_neighbours;
    (0..mesh.positions.len())
        .into_par_iter()
        .map(|v| {
            let row = nb.row(v);
            if row.is_empty() {
                return 0.0;
            }
            let x = mesh.positions[v];
            row.iter().map(|&w| norm(geometry::vec3::sub(mesh.positions[w as usize], x))).sum::<f64>() / row.len() as f64
        })
        .collect()
}

/// Moves the interface sheets until every material with a target volume has it (see the module
/// docs). `targets`: label → volume; labels without one (and the outside) absorb the change.
pub fn correct_volumes(
    mesh: &mut TetMesh,
    stars: &Csr,
    faces: &Faces,
    classes: &VertexClasses,
    targets: &BTreeMap<i32, f64>,
    p: &VolumeParams,
    quality: &Thresholds,
) -> VolumeStats {
    let mut stats = VolumeStats::default();
    let mut volumes = label_volumes(mesh);
    stats.max_error_before = max_error(&volumes, targets);
    stats.max_error_after = stats.max_error_before;
    let scale_len = surface_edge_scale(mesh, classes);
    // Materials with a target, numbered.
    let index: BTreeMap<i32, usize> =
        targets.keys().filter(|&&l| l != OUTSIDE).enumerate().map(|(i, &l)| (l, i)).collect();
    for _ in 0..p.rounds {
        if stats.max_error_after <= p.tolerance {
            break;
        }
        stats.rounds += 1;
        let g = sheet_normals(mesh, faces, classes);
        let m = index.len();
        let mut a = vec![vec![0.0; m]; m];
        for (v, c) in classes.class.iter().enumerate() {
            if let VertexClass::Sheet([i, o]) = *c {
                let w = norm(g[v]);
                let (ii, oo) = (index.get(&i).copied(), index.get(&o).copied());
                if let Some(ii) = ii {
                    a[ii][ii] += w;
                }
                if let Some(oo) = oo {
                    a[oo][oo] += w;
                }
                if let (Some(ii), Some(oo)) = (ii, oo) {
                    a[ii][oo] -= w;
                    a[oo][ii] -= w;
                }
            }
        }
        let b: Vec<f64> =
            index.keys().map(|l| targets[l] - volumes.get(l).copied().unwrap_or(0.0)).collect();
        let mu = solve_dense(a, b);
        let mu_of = |l: i32| index.get(&l).map_or(0.0, |&i| mu[i]);
        let moves: Vec<(u32, [f64; 3])> = classes
            .class
            .par_iter()
            .enumerate()
            .filter_map(|(v, c)| {
                let VertexClass::Sheet([i, o]) = *c else { return None };
                let w = norm(g[v]);
                if w == 0.0 {
                    return None;
                }
                let mut t = mu_of(i) - mu_of(o);
                let cap = p.max_step * scale_len[v];
                t = t.clamp(-cap, cap);
                if t == 0.0 {
                    return None;
                }
                let x = mesh.positions[v];
                let d = scale(g[v], t / w);
                Some((v as u32, [x[0] + d[0], x[1] + d[1], x[2] + d[2]]))
            })
            .collect();
        stats.moves_proposed += moves.len();
        stats.moves_kept += apply_guarded(mesh, stars, &moves, quality);
        volumes = label_volumes(mesh);
        stats.max_error_after = max_error(&volumes, targets);
    }
    stats
}
