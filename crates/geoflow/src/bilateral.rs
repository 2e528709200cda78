//! Bilateral normal filtering (Zheng, Fu, Au, Tai, IEEE TVCG 2011, the local iterative
//! scheme) — the strong feature-preserving baseline. Face normals are filtered first,
//!
//!   n_i ← normalise( Σ_{j ∈ N(i)} A_j W_c(‖c_i − c_j‖) W_s(‖n_i − n_j‖) n_j ),
//!   W(x) = exp(−x² / 2σ²),
//!
//! over the faces N(i) sharing a vertex with face i (i included), with σ_c the mean distance
//! between centroids of edge-adjacent faces and σ_s the normal-difference scale (the paper's
//! range 0.2–0.6); then the vertices follow the filtered normals (Sun, Rosin, Martin, Langbein
//! 2007): x_v += (1/|F_v|) Σ_{f ∋ v} n_f (n_f · (c_f − x_v)), centroids refreshed every pass.
//! Fixed and boundary vertices do not move.

use geometry::TriMesh;
use geometry::vec3::{add, dot, norm, scale, sub};
use serde::{Deserialize, Serialize};

use crate::error::{GeoflowError, invalid};

/// Parameters of [`bilateral`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BilateralParams {
    /// σ_s, the normal-difference scale.
    pub sigma_s: f64,
    /// Normal filtering passes.
    pub normal_iterations: usize,
    /// Vertex updating passes.
    pub vertex_iterations: usize,
}

impl Default for BilateralParams {
    fn default() -> Self {
        BilateralParams { sigma_s: 0.35, normal_iterations: 20, vertex_iterations: 10 }
    }
}

fn centroid(t: [[f64; 3]; 3]) -> [f64; 3] {
    scale(add(add(t[0], t[1]), t[2]), 1.0 / 3.0)
}

/// Filters the face normals, then moves the vertices to match them.
pub fn bilateral(mesh: &TriMesh, fixed: Option<&[bool]>, p: &BilateralParams) -> Result<TriMesh, GeoflowError> {
    if !(p.sigma_s > 0.0 && p.sigma_s.is_finite()) {
        return Err(invalid("sigma_s", format!("{} (positive and finite)", p.sigma_s)));
    }
    let topo = crate::umbrella::check_manifold(mesh)?;
    let free = crate::umbrella::movable(mesh, &topo, fixed);
    let nf = mesh.num_faces();
    let centres: Vec<[f64; 3]> = (0..nf).map(|f| centroid(mesh.corners(f))).collect();
    let areas = mesh.face_areas();
    let unit = |v: [f64; 3]| {
        let l = norm(v);
        if l > 0.0 { scale(v, 1.0 / l) } else { [0.0; 3] }
    };
    let mut normals: Vec<[f64; 3]> = (0..nf).map(|f| unit(mesh.face_cross(f))).collect();
    // σ_c: the mean centroid distance over edge-adjacent faces.
    let (mut sum, mut count) = (0.0, 0usize);
    for e in 0..topo.num_edges() {
        if let [a, b] = topo.edge_faces.row(e) {
            sum += norm(sub(centres[*a as usize], centres[*b as usize]));
            count += 1;
        }
    }
    let sigma_c = if count > 0 { sum / count as f64 } else { 1.0 };
    // Faces sharing a vertex with each face (sorted, itself included).
    let rings: Vec<Vec<u32>> = (0..nf)
        .map(|f| {
            let mut r: Vec<u32> =
                mesh.triangles[f].iter().flat_map(|&v| topo.vertex_faces.row(v as usize)).copied().collect();
            r.sort_unstable();
            r.dedup();
            r
        })
        .collect();
    let (wc, ws) = (-0.5 / (sigma_c * sigma_c), -0.5 / (p.sigma_s * p.sigma_s));
    for _ in 0..p.normal_iterations {
        normals = (0..nf)
            .map(|i| {
                let mut acc = [0.0; 3];
                for &j in &rings[i] {
                    let j = j as usize;
                    let dc = norm(sub(centres[i], centres[j]));
                    let ds = norm(sub(normals[i], normals[j]));
                    let w = areas[j] * (wc * dc * dc).exp() * (ws * ds * ds).exp();
                    acc = add(acc, scale(normals[j], w));
                }
                let n = unit(acc);
                if n == [0.0; 3] { normals[i] } else { n }
            })
            .collect();
    }
    let mut x = mesh.positions.clone();
    for _ in 0..p.vertex_iterations {
        let cur = TriMesh::new(x.clone(), mesh.triangles.clone());
        let c: Vec<[f64; 3]> = (0..nf).map(|f| centroid(cur.corners(f))).collect();
        let old = x.clone();
        for (v, q) in x.iter_mut().enumerate() {
            let faces = topo.vertex_faces.row(v);
            if !free[v] || faces.is_empty() {
                continue;
            }
            let mut d = [0.0; 3];
            for &f in faces {
                let (n, cf) = (normals[f as usize], c[f as usize]);
                d = add(d, scale(n, dot(n, sub(cf, old[v]))));
            }
            *q = add(old[v], scale(d, 1.0 / faces.len() as f64));
        }
    }
    Ok(TriMesh::new(x, mesh.triangles.clone()))
}
