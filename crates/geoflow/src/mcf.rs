//! Implicit mean-curvature flow with the cotangent Laplacian (Desbrun, Meyer, Schröder, Barr
//! 1999): (M + Δt L) Xⁿ⁺¹ = M Xⁿ per step, L the cotangent stiffness and M the barycentric
//! lumped mass of the current mesh, rebuilt every step. Δt is given relative to h̄² (h̄ the
//! input's mean edge length) so that one value means the same on any mesh. The system is
//! symmetric positive definite; fixed and boundary vertices keep their positions (their rows
//! and columns are eliminated). Desbrun et al.'s volume rescaling is optional and off by
//! default, as in the published comparisons.

use geometry::TriMesh;
use serde::{Deserialize, Serialize};
use subdiv_iga::cotan::cotan_laplacian;
use subdiv_iga::seq::SparseLlt;

use crate::error::{GeoflowError, invalid};

/// Parameters of [`mcf`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McfParams {
    /// Implicit steps.
    pub steps: usize,
    /// Δt / h̄².
    pub dt: f64,
    /// Rescale to the input's volume after every step (closed meshes).
    pub rescale_volume: bool,
}

impl Default for McfParams {
    /// Three steps of 0.2 h̄²: the best of the sweep on the Fandisk and Twelve pairs (larger
    /// steps round the features and shrink the volume by several per cent).
    fn default() -> Self {
        McfParams { steps: 3, dt: 0.2, rescale_volume: false }
    }
}

/// `p.steps` implicit cotangent mean-curvature steps.
pub fn mcf(mesh: &TriMesh, fixed: Option<&[bool]>, p: &McfParams) -> Result<TriMesh, GeoflowError> {
    if !(p.dt > 0.0 && p.dt.is_finite()) {
        return Err(invalid("dt", format!("{} (positive and finite)", p.dt)));
    }
    let topo = crate::umbrella::check_manifold(mesh)?;
    let free = crate::umbrella::movable(mesh, &topo, fixed);
    let dt = p.dt * mesh.mean_edge_length().powi(2);
    let closed = topo.boundary_loops.is_empty();
    let v0 = mesh.signed_volume();
    let mut x = mesh.positions.clone();
    for _ in 0..p.steps {
        let cur = TriMesh::new(x.clone(), mesh.triangles.clone());
        let c = cotan_laplacian(&cur)?;
        let pat = &c.pattern;
        let mut vals = vec![0.0; pat.nnz()];
        let mut rhs: Vec<[f64; 3]> = (0..x.len()).map(|i| x[i].map(|v| v * c.mass[i])).collect();
        for i in 0..x.len() {
            for k in pat.row(i) {
                let j = pat.cols[k] as usize;
                let a = dt * c.stiffness[k] + if i == j { c.mass[i] } else { 0.0 };
                match (free[i], free[j]) {
                    (true, true) => vals[k] = a,
                    // A fixed neighbour moves to the right-hand side.
                    (true, false) => {
                        for d in 0..3 {
                            rhs[i][d] -= a * x[j][d];
                        }
                    }
                    (false, _) => vals[k] = if i == j { 1.0 } else { 0.0 },
                }
            }
            if !free[i] {
                rhs[i] = x[i];
            }
        }
        // Unreferenced vertices have an empty row: keep them with a unit diagonal.
        for (i, r) in rhs.iter_mut().enumerate() {
            if topo.vertex_vertices.row_len(i) == 0 {
                *r = x[i];
            }
        }
        let llt = SparseLlt::of(pat, &vals, "implicit mean-curvature system")?;
        llt.solve_points(&mut rhs);
        x = rhs;
        if p.rescale_volume && closed {
            let v = TriMesh::new(x.clone(), mesh.triangles.clone()).signed_volume();
            if v.abs() > 0.0 && v0.abs() > 0.0 {
                let s = (v0 / v).cbrt();
                let n = x.len() as f64;
                let c = x.iter().fold([0.0; 3], |a, q| [a[0] + q[0] / n, a[1] + q[1] / n, a[2] + q[2] / n]);
                for (q, f) in x.iter_mut().zip(&free) {
                    if *f {
                        *q = [0, 1, 2].map(|d| c[d] + s * (q[d] - c[d]));
                    }
                }
            }
        }
    }
    Ok(TriMesh::new(x, mesh.triangles.clone()))
}
