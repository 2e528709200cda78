//! The baseline the isogeometric operators are compared with: the cotangent Laplacian with the
//! barycentric lumped mass on the mesh itself (Pinkall–Polthier 1993; Meyer et al. 2003),
//!
//!   M_ij = −½ (cot α_ij + cot β_ij) (i ≠ j, over the two angles opposite edge ij),
//!   M_ii = −Σ_j M_ij,   C_ii = Σ_{t ∋ i} A_t / 3.

use geometry::TriMesh;
use geometry::vec3::{cross, dot, norm, sub};

use crate::error::SubdivError;

/// The cotangent operators of a mesh.
#[derive(Debug, Clone)]
pub struct Cotan {
    /// Stiffness triplets (i, j, value), duplicates to be summed.
    pub stiffness: Vec<(u32, u32, f64)>,
    /// The lumped mass diagonal.
    pub mass: Vec<f64>,
}

/// The cotangent stiffness and the lumped mass of `mesh`.
pub fn cotan_laplacian(mesh: &TriMesh) -> Result<Cotan, SubdivError> {
    geometry::validate::check_finite(&mesh.positions)?;
    let mut trips = Vec::with_capacity(12 * mesh.num_faces());
    let mut mass = vec![0.0; mesh.num_vertices()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        let p = t.map(|v| mesh.positions[v as usize]);
        let area2 = norm(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        if !(area2 > 0.0) {
            return Err(SubdivError::DegenerateLimitSurface { face: f });
        }
        for k in 0..3 {
            // The angle at corner k is opposite edge (k+1, k+2).
            let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
            let cot = dot(sub(b, a), sub(c, a)) / area2;
            let (i, j) = (t[(k + 1) % 3], t[(k + 2) % 3]);
            let w = 0.5 * cot;
            trips.extend([(i, j, -w), (j, i, -w), (i, i, w), (j, j, w)]);
            mass[t[k] as usize] += area2 / 6.0;
        }
    }
    Ok(Cotan { stiffness: trips, mass })
}
