//! A copy of the surface deformed toward the polycube's axes, for the segmentation to see.
//!
//! Each round turns every triangle toward its nearest axis (±X, ±Y, ±Z of the principal frame
//! of the input's normals) by a rotation, averages the rotations over neighbouring triangles,
//! and solves for the positions whose edges best follow the turned edges — the global step of
//! as-rigid-as-possible deformation with the rotations given (Sorkine and Alexa 2007), the
//! surface-only form of Gregson, Sheffer and Zhang's polycube deformation ("All-hex mesh
//! generation via volumetric polycube deformation", SGP 2011).
//!
//! Why: the thesis segments the input's own normals (4.1). A neck or a leg at an angle to the
//! axes then spreads over two or three directions and merges with the body's sides, and the
//! polycube folds it in (diplodocus: 12 charts for a body, a neck, a tail and four legs). The
//! thesis' answer is a skeleton-based segmentation in local frames (ch. 5); turning the
//! shape instead lets the segmentation stay as it is. The copy keeps the input's vertices and
//! triangles, so a polycube built on it maps back to the input through the same triangles and
//! barycentric coordinates: the segmentation sees normals that cluster at the axes, the hex
//! mesh the input's geometry.

use geometry::TriMesh;
use geometry::cg3::{Cg3Params, conjugate_gradients3};
use geometry::vec3::{cross, dot, scale, sub};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::PolycubeError;

/// Parameters of [`deform`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DeformParams {
    /// Rounds of (rotations, positions); 0: no deformation.
    pub iterations: usize,
    /// Averaging passes of the rotation field per round (over edge-adjacent triangles): how far
    /// one triangle's turn spreads, so that a part turns as a whole rather than facet by facet.
    pub smoothing: usize,
    /// Fraction of the way to its axis a triangle is turned per round, in (0, 1].
    pub step: f64,
    /// Which axes the triangles are turned toward.
    pub frame: DeformFrame,
}

/// The axes of the deformation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DeformFrame {
    /// The input's coordinate axes (a model posed along them).
    Input,
    /// The frame nearest the normals in the ℓ1 sense ([`l1_frame`]).
    L1,
}

impl Default for DeformParams {
    fn default() -> Self {
        DeformParams { iterations: 0, smoothing: 100, step: 1.0, frame: DeformFrame::Input }
    }
}

impl DeformParams {
    /// The deformation the hex mesher tries first: three rounds, 100 averaging passes.
    pub fn polycube() -> Self {
        DeformParams { iterations: 3, ..Default::default() }
    }
}

/// Weight of each vertex's pull to where it was at the start of the round, against the
/// edges' unit weights: keeps the system definite (translations) and the shape in place.
const ANCHOR: f64 = 4e-3;
/// The solve's relative residual.
const TOLERANCE: f64 = 1e-8;
const MAX_CG: usize = 5000;

type Quat = [f64; 4];

/// The shortest rotation taking the unit vector n to the unit vector a (n ≠ −a).
fn quat_between(n: [f64; 3], a: [f64; 3]) -> Quat {
    let c = cross(n, a);
    let q = [1.0 + dot(n, a), c[0], c[1], c[2]];
    let l = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if l > 1e-12 { q.map(|v| v / l) } else { [1.0, 0.0, 0.0, 0.0] }
}

/// The rotation by the fraction t of q's angle (q with w ≥ 0).
fn partial(q: Quat, t: f64) -> Quat {
    let s = (q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if s < 1e-15 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let half = s.atan2(q[0]) * t;
    let k = half.sin() / s;
    [half.cos(), q[1] * k, q[2] * k, q[3] * k]
}

fn rotate(q: Quat, v: [f64; 3]) -> [f64; 3] {
    let u = [q[1], q[2], q[3]];
    let t = scale(cross(u, v), 2.0);
    let r = cross(u, t);
    [0, 1, 2].map(|k| v[k] + q[0] * t[k] + r[k])
}

/// The nearest of ±frame[0], ±frame[1], ±frame[2] to the unit normal n.
fn nearest_axis(n: [f64; 3], frame: &[[f64; 3]; 3]) -> [f64; 3] {
    let d = frame.map(|a| dot(a, n));
    let k = (0..3).max_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs())).unwrap_or(0);
    frame[k].map(|v| v * d[k].signum())
}

/// The rotation matrix of Z-Y-X Euler angles (radians); its rows are the frame's axes.
fn euler(a: f64, b: f64, c: f64) -> [[f64; 3]; 3] {
    let (sa, ca, sb, cb, sc, cc) = (a.sin(), a.cos(), b.sin(), b.cos(), c.sin(), c.cos());
    [
        [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
        [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
        [-sb, cb * sc, cb * cc],
    ]
}

/// The frame whose axes the normals lie nearest, in the sense of Σ area·|R n|₁ (which is
/// smallest, Σ area, when every normal is on an axis; the measure of Huang et al.'s ℓ1
/// polycube deformation, SIGGRAPH Asia 2014): a grid of Euler angles over the quarter turns,
/// then a pattern search. A model posed along its axes keeps them; the principal axes of the
/// normals do not (diplodocus' neck and tail tilt them, and its deformed polycube had no
/// consistent order).
pub fn l1_frame(normals: &[[f64; 3]], areas: &[f64]) -> [[f64; 3]; 3] {
    let cost = |e: [f64; 3]| -> f64 {
        let r = euler(e[0], e[1], e[2]);
        normals
            .iter()
            .zip(areas)
            .map(|(n, a)| a * (dot(r[0], *n).abs() + dot(r[1], *n).abs() + dot(r[2], *n).abs()))
            .sum()
    };
    let step = std::f64::consts::FRAC_PI_2 / 9.0;
    let grid: Vec<[f64; 3]> =
        (0..9 * 9 * 9).map(|i| [(i / 81) as f64 * step, ((i / 9) % 9) as f64 * step, (i % 9) as f64 * step]).collect();
    let costs: Vec<f64> = grid.par_iter().map(|&e| cost(e)).collect();
    let (mut best, mut best_cost) = (grid[0], costs[0]);
    for (e, c) in grid.iter().zip(&costs) {
        if *c < best_cost {
            (best, best_cost) = (*e, *c);
        }
    }
    let mut h = step / 2.0;
    while h > 1e-4 {
        let mut improved = false;
        for k in 0..3 {
            for s in [-1.0, 1.0] {
                let mut e = best;
                e[k] += s * h;
                let c = cost(e);
                if c < best_cost {
                    (best, best_cost, improved) = (e, c, true);
                }
            }
        }
        if !improved {
            h /= 2.0;
        }
    }
    euler(best[0], best[1], best[2])
}

/// Edge-adjacent triangles of every triangle.
fn face_neighbours(mesh: &TriMesh) -> Vec<Vec<u32>> {
    let mut edge = std::collections::HashMap::new();
    let mut out = vec![Vec::new(); mesh.triangles.len()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if let Some(g) = edge.insert((a.min(b), a.max(b)), f as u32) {
                out[f].push(g);
                out[g as usize].push(f as u32);
            }
        }
    }
    out
}

/// The graph Laplacian with one unit weight per triangle edge (an interior edge counts twice):
/// neighbours and weights per vertex, and the diagonal. Uniform rather than cotangent weights:
/// those go negative on the obtuse triangles of scanned meshes and the solve would not be
/// definite.
fn laplacian(mesh: &TriMesh) -> (Vec<Vec<(u32, f64)>>, Vec<f64>) {
    let n = mesh.positions.len();
    let mut w: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    let mut diag = vec![0.0; n];
    for t in &mesh.triangles {
        for k in 0..3 {
            let (i, j) = (t[k], t[(k + 1) % 3]);
            for (a, c) in [(i, j), (j, i)] {
                let row = &mut w[a as usize];
                match row.iter_mut().find(|e| e.0 == c) {
                    Some(e) => e.1 += 1.0,
                    None => row.push((c, 1.0)),
                }
                diag[a as usize] += 1.0;
            }
        }
    }
    (w, diag)
}

/// The deformed positions (the input's vertices, in order). A round whose result has a
/// degenerate triangle, or whose solve does not converge, is not taken: the rounds before it
/// are the result.
pub fn deform(mesh: &TriMesh, p: &DeformParams) -> Result<Vec<[f64; 3]>, PolycubeError> {
    if !(p.step > 0.0 && p.step <= 1.0) {
        return Err(PolycubeError::InvalidParameter {
            name: "deformation step",
            message: format!("{} (must be in (0, 1])", p.step),
        });
    }
    let mut x = mesh.positions.clone();
    if p.iterations == 0 || x.is_empty() {
        return Ok(x);
    }
    let normals = mesh.face_normals()?;
    let frame = match p.frame {
        DeformFrame::Input => [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        DeformFrame::L1 => l1_frame(&normals, &mesh.face_areas()),
    };
    let nbrs = face_neighbours(mesh);
    let (w, lap_diag) = laplacian(mesh);
    let diag: Vec<f64> = lap_diag.iter().map(|d| d + ANCHOR).collect();
    let apply = |v: &[[f64; 3]], out: &mut [[f64; 3]]| {
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let mut s = v[i].map(|c| c * diag[i]);
            for &(j, wij) in &w[i] {
                for c in 0..3 {
                    s[c] -= wij * v[j as usize][c];
                }
            }
            *o = s;
        });
    };
    for _ in 0..p.iterations {
        let current = TriMesh::new(x.clone(), mesh.triangles.clone());
        let Ok(normals) = current.face_normals() else { break };
        let areas = current.face_areas();
        let mut q: Vec<Quat> =
            normals.iter().map(|&nf| partial(quat_between(nf, nearest_axis(nf, &frame)), p.step)).collect();
        for _ in 0..p.smoothing {
            q = (0..q.len())
                .into_par_iter()
                .map(|f| {
                    let mut s = q[f].map(|v| v * areas[f]);
                    for &g in &nbrs[f] {
                        let g = g as usize;
                        // q and −q are one rotation: add the one on q[f]'s side.
                        let sign = if (0..4).map(|k| q[f][k] * q[g][k]).sum::<f64>() < 0.0 { -1.0 } else { 1.0 };
                        for k in 0..4 {
                            s[k] += sign * areas[g] * q[g][k];
                        }
                    }
                    let l = s.iter().map(|v| v * v).sum::<f64>().sqrt();
                    if l > 0.0 { s.map(|v| v / l) } else { q[f] }
                })
                .collect();
        }
        // b_i = Σ over the triangles t at i and their edges (i, j): R_t (x_i − x_j), plus the
        // anchor's pull.
        let mut b: Vec<[f64; 3]> = x.iter().map(|xi| xi.map(|c| ANCHOR * c)).collect();
        for (f, t) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let e = rotate(q[f], sub(x[i], x[j]));
                for c in 0..3 {
                    b[i][c] += e[c];
                    b[j][c] -= e[c];
                }
            }
        }
        let mut next = x.clone();
        let cg = Cg3Params { tol: TOLERANCE, max_iter: MAX_CG, freeze_converged: false };
        if !conjugate_gradients3(&apply, &diag, &b, &mut next, &cg).converged {
            break;
        }
        let moved = TriMesh::new(next, mesh.triangles.clone());
        if moved.face_normals().is_err() || moved.positions.iter().flatten().any(|v| !v.is_finite()) {
            break;
        }
        x = moved.positions;
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::generate::icosphere;

    /// Area-weighted mean of |n · nearest axis| over the triangles.
    fn alignment(mesh: &TriMesh, frame: &[[f64; 3]; 3]) -> f64 {
        let (n, a) = (mesh.face_normals().unwrap(), mesh.face_areas());
        let s: f64 = n.iter().zip(&a).map(|(n, a)| a * dot(*n, nearest_axis(*n, frame))).sum();
        s / a.iter().sum::<f64>()
    }

    #[test]
    fn a_sphere_turns_toward_a_cube() {
        let mesh = icosphere(3);
        let frame = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let before = alignment(&mesh, &frame);
        // A few averaging passes: on 1 280 triangles a hundred would spread every turn over the
        // whole sphere, and a uniform rotation turns nothing toward the axes.
        let p = DeformParams { smoothing: 5, ..DeformParams::polycube() };
        let moved = TriMesh::new(deform(&mesh, &p).unwrap(), mesh.triangles.clone());
        let after = alignment(&moved, &frame);
        assert!(after > before + 0.05, "{before} -> {after}");
        // Still about the same size: the anchor and the rotations keep the scale.
        let r = moved.positions.iter().map(|p| dot(*p, *p).sqrt()).fold(0.0, f64::max);
        assert!(r > 0.7 && r < 1.3, "{r}");
    }

    #[test]
    fn the_l1_frame_finds_a_turned_box() {
        // A box turned by 30° about z and 20° about x: its faces' normals are the frame's axes.
        let r = euler(0.52, 0.0, 0.35);
        let mut normals = Vec::new();
        for k in 0..3 {
            for s in [1.0, -1.0] {
                // The world direction whose coordinates in the frame r are ±e_k: the k-th row.
                normals.push(r[k].map(|v| s * v));
            }
        }
        let f = l1_frame(&normals, &[1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
        for n in &normals {
            let best = f.iter().map(|a| dot(*a, *n).abs()).fold(0.0, f64::max);
            assert!(best > 1.0 - 1e-6, "{f:?}");
        }
    }

    #[test]
    fn zero_rounds_is_the_identity_and_a_bad_step_is_refused() {
        let mesh = icosphere(2);
        assert_eq!(deform(&mesh, &DeformParams::default()).unwrap(), mesh.positions);
        for step in [0.0, 1.5, f64::NAN] {
            let p = DeformParams { step, ..DeformParams::polycube() };
            assert!(matches!(deform(&mesh, &p), Err(PolycubeError::InvalidParameter { .. })));
        }
    }

    #[test]
    fn the_result_does_not_depend_on_the_thread_count() {
        let mesh = icosphere(3);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| deform(&mesh, &DeformParams::polycube()).unwrap())
        };
        assert_eq!(run(1), run(3));
    }
}
