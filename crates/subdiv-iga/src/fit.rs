//! Geometry fitting: control points whose Loop limit surface interpolates the input vertices.
//!
//! Taking the mesh itself as the control mesh (the thesis) shrinks the shape: the limit of a
//! vertex of valence n is (1 − nχ_n) x + χ_n Σ ring. The fit solves Lim · X = P for the control
//! points X (Lim the sparse limit-stencil matrix, rows summing to 1), by sparse LU (faer), and
//! checks the residual; the limit surface of X then passes through every input vertex.

use faer::Mat;
use faer::sparse::{SparseColMat, Triplet};
use geometry::{Topology, TriMesh};

use crate::error::SubdivError;
use crate::subdivide::limit_weight;

/// The limit positions of a control mesh's vertices.
pub fn limit_positions(mesh: &TriMesh, topo: &Topology) -> Vec<[f64; 3]> {
    (0..mesh.num_vertices())
        .map(|v| {
            let ring = topo.vertex_vertices.row(v);
            let chi = limit_weight(ring.len());
            let mut p = mesh.positions[v].map(|x| x * (1.0 - ring.len() as f64 * chi));
            for &r in ring {
                for k in 0..3 {
                    p[k] += chi * mesh.positions[r as usize][k];
                }
            }
            p
        })
        .collect()
}

/// The control mesh (same triangles) whose limit surface interpolates `mesh`'s vertices.
pub fn fit_limit(mesh: &TriMesh) -> Result<TriMesh, SubdivError> {
    let topo = Topology::new(mesh)?;
    topo.require_closed_manifold(mesh)?;
    geometry::validate::check_finite(&mesh.positions)?;
    let n = mesh.num_vertices();
    let mut trips = Vec::new();
    for v in 0..n {
        let ring = topo.vertex_vertices.row(v);
        let chi = limit_weight(ring.len());
        trips.push(Triplet::new(v, v, 1.0 - ring.len() as f64 * chi));
        for &r in ring {
            trips.push(Triplet::new(v, r as usize, chi));
        }
    }
    let singular =
        || SubdivError::InvalidParameter { name: "mesh", message: "the limit-stencil system is singular".into() };
    let lim = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trips).map_err(|_| singular())?;
    let mut x = Mat::<f64>::from_fn(n, 3, |i, k| mesh.positions[i][k]);
    crate::seq::sparse_lu_solve(&lim, x.as_mut(), "limit-stencil system")?;
    let positions: Vec<[f64; 3]> = (0..n).map(|i| [x[(i, 0)], x[(i, 1)], x[(i, 2)]]).collect();
    let fitted = TriMesh::new(positions, mesh.triangles.clone());
    // The limit must come back to the input.
    let back = limit_positions(&fitted, &topo);
    let scale = mesh.bounding_box().diagonal().max(f64::MIN_POSITIVE);
    let worst = back
        .iter()
        .zip(&mesh.positions)
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    if !(worst <= 1e-9 * scale) {
        return Err(SubdivError::InvalidParameter {
            name: "mesh",
            message: format!(
                "the limit-stencil system is ill-conditioned (residual {:.1e} of the diagonal)",
                worst / scale
            ),
        });
    }
    Ok(fitted)
}
