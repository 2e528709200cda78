//! The classic explicit smoothers on the mesh itself: the uniform ("umbrella") Laplacian
//! x_i += λ (mean of the neighbours − x_i) and Taubin's λ|μ pairs (Taubin 1995), which
//! alternate a shrinking step λ > 0 and an inflating step μ < −λ so that low frequencies pass
//! and the surface does not shrink like the plain Laplacian. Vertices on a boundary, and those
//! the caller fixes, do not move.

use geometry::{Topology, TriMesh};
use serde::{Deserialize, Serialize};

use crate::error::{GeoflowError, invalid};

/// Parameters of [`laplacian`] and [`taubin`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UmbrellaParams {
    /// Steps (Taubin: λ|μ pairs).
    pub steps: usize,
    /// The shrinking factor λ ∈ (0, 1].
    pub lambda: f64,
    /// Taubin's inflating factor μ < −λ (typical: −0.53 with λ = 0.5, Taubin's kPB ≈ 0.1).
    pub mu: f64,
}

impl Default for UmbrellaParams {
    fn default() -> Self {
        UmbrellaParams { steps: 10, lambda: 0.5, mu: -0.53 }
    }
}

fn check(mesh: &TriMesh, p: &UmbrellaParams, taubin: bool) -> Result<Topology, GeoflowError> {
    if !(p.lambda > 0.0 && p.lambda <= 1.0) {
        return Err(invalid("lambda", format!("{} (in (0, 1])", p.lambda)));
    }
    if taubin && !(p.mu < -p.lambda && p.mu.is_finite()) {
        return Err(invalid("mu", format!("{} (below −λ = {})", p.mu, -p.lambda)));
    }
    check_manifold(mesh)
}

/// The topology of a finite, edge-manifold mesh (open boundaries allowed).
pub(crate) fn check_manifold(mesh: &TriMesh) -> Result<Topology, GeoflowError> {
    geometry::validate::check_finite(&mesh.positions)?;
    let topo = Topology::new(mesh)?;
    if let Some(&e) = topo.nonmanifold_edges.first() {
        let [a, b] = topo.edges[e as usize];
        return Err(invalid("mesh", format!("edge ({a}, {b}) is shared by more than two faces (non-manifold)")));
    }
    Ok(topo)
}

/// Vertices that move: referenced, not on a boundary, not fixed by the caller.
pub(crate) fn movable(mesh: &TriMesh, topo: &Topology, fixed: Option<&[bool]>) -> Vec<bool> {
    let mut free: Vec<bool> = (0..mesh.num_vertices()).map(|v| topo.vertex_vertices.row_len(v) > 0).collect();
    for l in &topo.boundary_loops {
        for &v in l {
            free[v as usize] = false;
        }
    }
    if let Some(f) = fixed {
        for (m, &x) in free.iter_mut().zip(f) {
            *m &= !x;
        }
    }
    free
}

/// One umbrella step with factor `t` (Jacobi: every vertex from the old positions).
fn step(positions: &mut [[f64; 3]], topo: &Topology, free: &[bool], t: f64) {
    let old = positions.to_vec();
    for (v, p) in positions.iter_mut().enumerate() {
        if !free[v] {
            continue;
        }
        let ring = topo.vertex_vertices.row(v);
        let mut mean = [0.0; 3];
        for &u in ring {
            for k in 0..3 {
                mean[k] += old[u as usize][k];
            }
        }
        for k in 0..3 {
            p[k] += t * (mean[k] / ring.len() as f64 - old[v][k]);
        }
    }
}

/// `p.steps` uniform-Laplacian steps of factor λ.
pub fn laplacian(mesh: &TriMesh, fixed: Option<&[bool]>, p: &UmbrellaParams) -> Result<TriMesh, GeoflowError> {
    let topo = check(mesh, p, false)?;
    let free = movable(mesh, &topo, fixed);
    let mut positions = mesh.positions.clone();
    for _ in 0..p.steps {
        step(&mut positions, &topo, &free, p.lambda);
    }
    Ok(TriMesh::new(positions, mesh.triangles.clone()))
}

/// `p.steps` Taubin pairs: a step of λ, then one of μ.
pub fn taubin(mesh: &TriMesh, fixed: Option<&[bool]>, p: &UmbrellaParams) -> Result<TriMesh, GeoflowError> {
    let topo = check(mesh, p, true)?;
    let free = movable(mesh, &topo, fixed);
    let mut positions = mesh.positions.clone();
    for _ in 0..p.steps {
        step(&mut positions, &topo, &free, p.lambda);
        step(&mut positions, &topo, &free, p.mu);
    }
    Ok(TriMesh::new(positions, mesh.triangles.clone()))
}
