//! Volume correction: every material gets back the volume of its voxels by moving the vertices
//! on its boundary.
//!
//! For a vertex v and a label l, `G_vl` = ∂V_l/∂x_v is the sum of the volume gradients of v's
//! tets of label l (zero unless v is on l's boundary; the `G_vl` of one vertex sum to zero
//! inside the mesh). The smallest displacements (Σ|δ_v|²) that change each material with a
//! target by its shortfall ΔV_l to first order are `δ_v = Σ_l μ_l G_vl`, with μ solving the
//! Gram system `Σ_m (Σ_v G_vl·G_vm) μ_m = ΔV_l` — one unknown per material (a few hundred at
//! most), solved densely. Sheets, triple lines and junctions all take part; vertices held fixed
//! do not. The linearisation, the step cap and the guard's refusals are made up by repeating.
//!
//! The correction restores each material's total volume, spread over its whole boundary; it does
//! not restore each part's. A thin sheet that dual contouring thinned locally gets thickened
//! wherever the solution puts the correction.

use crate::guard::{Thresholds, apply_guarded};
use crate::vertex_class::{VertexClass, VertexClasses};
use geometry::quality::tet_signed_volume;
use geometry::vec3::{cross, dot, norm, sub};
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
    /// Largest move per round, as a fraction of the mean edge length at the vertex.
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
    /// Vertex moves kept by the guard, over all rounds.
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

/// Mean length of the edges at vertex `v` in its star.
fn edge_scale(mesh: &TetMesh, stars: &Csr, v: usize) -> f64 {
    let x = mesh.positions[v];
    let (mut sum, mut n) = (0.0, 0usize);
    for &t in stars.row(v) {
        for w in mesh.cells[t as usize] {
            if w as usize != v {
                sum += norm(sub(mesh.positions[w as usize], x));
                n += 1;
            }
        }
    }
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// ∂vol/∂x_k of a tet for each of its vertices.
fn volume_gradients(x: &[[f64; 3]; 4]) -> [[f64; 3]; 4] {
    let (a, b, c) = (sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0]));
    let g1 = cross(b, c).map(|v| v / 6.0);
    let g2 = cross(c, a).map(|v| v / 6.0);
    let g3 = cross(a, b).map(|v| v / 6.0);
    let g0 = std::array::from_fn(|k| -(g1[k] + g2[k] + g3[k]));
    [g0, g1, g2, g3]
}

/// A vertex and its `(material index, G_vl)` per material with a target.
type BoundaryGradient = (u32, Vec<(usize, [f64; 3])>);

/// For every movable vertex on a material boundary: `(vertex, [(material index, G_vl)])` over
/// the materials with a target that it touches.
fn boundary_gradients(
    mesh: &TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    index: &BTreeMap<i32, usize>,
) -> Vec<BoundaryGradient> {
    (0..mesh.positions.len())
        .into_par_iter()
        .with_min_len(1 << 12)
        .filter(|&v| !matches!(classes.class[v], VertexClass::Interior | VertexClass::Fixed))
        .filter_map(|v| {
            let mut g: Vec<(usize, [f64; 3])> = Vec::new();
            for &t in stars.row(v) {
                let Some(&l) = index.get(&mesh.labels[t as usize]) else { continue };
                let c = mesh.cells[t as usize];
                let k = c.iter().position(|&w| w as usize == v).unwrap_or(0);
                let d = volume_gradients(&mesh.corners(t as usize))[k];
                match g.iter_mut().find(|e| e.0 == l) {
                    Some(e) => e.1 = std::array::from_fn(|i| e.1[i] + d[i]),
                    None => g.push((l, d)),
                }
            }
            g.retain(|e| dot(e.1, e.1) > 0.0);
            (!g.is_empty()).then_some((v as u32, g))
        })
        .collect()
}

/// Moves the material boundaries until every material with a target volume has it (see the
/// module docs). `targets`: label → volume; labels without one (and the outside) absorb the
/// change.
pub fn correct_volumes(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    targets: &BTreeMap<i32, f64>,
    p: &VolumeParams,
    quality: &Thresholds,
) -> VolumeStats {
    let mut stats = VolumeStats::default();
    let mut volumes = label_volumes(mesh);
    stats.max_error_before = max_error(&volumes, targets);
    stats.max_error_after = stats.max_error_before;
    let index: BTreeMap<i32, usize> = targets.keys().enumerate().map(|(i, &l)| (l, i)).collect();
    for _ in 0..p.rounds {
        if stats.max_error_after <= p.tolerance {
            break;
        }
        stats.rounds += 1;
        let grads = boundary_gradients(mesh, stars, classes, &index);
        let m = index.len();
        let mut a = vec![vec![0.0; m]; m];
        for (_, g) in &grads {
            for &(l, gl) in g {
                for &(k, gk) in g {
                    a[l][k] += dot(gl, gk);
                }
            }
        }
        let b: Vec<f64> = index.keys().map(|l| targets[l] - volumes.get(l).copied().unwrap_or(0.0)).collect();
        let mu = solve_dense(a, b);
        let moves: Vec<(u32, [f64; 3])> = grads
            .par_iter()
            .filter_map(|(v, g)| {
                let mut d = [0.0; 3];
                for &(l, gl) in g {
                    for k in 0..3 {
                        d[k] += mu[l] * gl[k];
                    }
                }
                let len = norm(d);
                if len == 0.0 {
                    return None;
                }
                let cap = p.max_step * edge_scale(mesh, stars, *v as usize);
                let f = if len > cap { cap / len } else { 1.0 };
                let x = mesh.positions[*v as usize];
                Some((*v, std::array::from_fn(|k| x[k] + f * d[k])))
            })
            .collect();
        stats.moves_proposed += moves.len();
        stats.moves_kept += apply_guarded(mesh, stars, &moves, quality);
        volumes = label_volumes(mesh);
        stats.max_error_after = max_error(&volumes, targets);
    }
    stats
}
