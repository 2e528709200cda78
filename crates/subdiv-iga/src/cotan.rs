//! The baseline the isogeometric operators are compared with: the cotangent Laplacian with the
//! barycentric lumped mass on the mesh itself (Pinkall–Polthier 1993; Meyer et al. 2003),
//!
//!   M_ij = −½ (cot α_ij + cot β_ij) (i ≠ j, over the two angles opposite edge ij),
//!   M_ii = −Σ_j M_ij,   C_ii = Σ_{t ∋ i} A_t / 3.

use geometry::TriMesh;
use geometry::vec3::{cross, dot, norm, sub};

use crate::error::SubdivError;
use crate::sparse::Pattern;

/// The cotangent operators of a mesh: the stiffness on the edge pattern, the lumped mass.
#[derive(Debug, Clone)]
pub struct Cotan {
    /// The vertices and their edges.
    pub pattern: Pattern,
    /// Stiffness values on the pattern.
    pub stiffness: Vec<f64>,
    /// The lumped mass diagonal.
    pub mass: Vec<f64>,
}

impl Cotan {
    /// The lumped mass as values on the pattern (zero off the diagonal).
    pub fn mass_values(&self) -> Vec<f64> {
        let mut v = vec![0.0; self.pattern.nnz()];
        for (i, &m) in self.mass.iter().enumerate() {
            if let Some(k) = self.pattern.find(i as u32, i as u32) {
                v[k] = m;
            }
        }
        v
    }
}

/// The cotangent stiffness and the lumped mass of `mesh`.
pub fn cotan_laplacian(mesh: &TriMesh) -> Result<Cotan, SubdivError> {
    geometry::validate::check_finite(&mesh.positions)?;
    crate::error::require_no_isolated(&geometry::Topology::new(mesh)?)?;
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
    let n = mesh.num_vertices();
    let pattern = Pattern::from_entries(n, trips.iter().map(|&(i, j, _)| (i, j)).chain((0..n as u32).map(|i| (i, i))));
    let mut stiffness = vec![0.0; pattern.nnz()];
    for (i, j, w) in trips {
        if let Some(k) = pattern.find(i, j) {
            stiffness[k] += w;
        }
    }
    Ok(Cotan { pattern, stiffness, mass })
}
