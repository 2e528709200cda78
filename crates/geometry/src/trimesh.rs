//! Triangle surface meshes: positions and triangles, plus per-face geometry.

use crate::error::{GeometryError, Result};
use crate::vec3::{Aabb, add, cross, norm, scale, sub};

/// A triangle mesh: `#V` positions (f64) and `#F` triangles (u32 vertex indices,
/// counter-clockwise seen from outside for an outward-oriented closed surface).
///
/// Topology (adjacency, boundary, genus) is derived once by [`crate::Topology::new`]; the mesh
/// itself stores only these two arrays so that geometry can change without touching topology.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, `#V×3`.
    pub positions: Vec<[f64; 3]>,
    /// Triangles, `#F×3` vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// A mesh from its two arrays (not validated; see [`TriMesh::check_indices`] and
    /// [`crate::validate`]).
    pub fn new(positions: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>) -> Self {
        TriMesh { positions, triangles }
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn num_faces(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `f`.
    pub fn corners(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.triangles[f];
        [self.positions[a as usize], self.positions[b as usize], self.positions[c as usize]]
    }

    /// Errors on an empty mesh, an out-of-range index or a non-finite coordinate: the checks
    /// every algorithm needs before it may index or compute.
    pub fn check_indices(&self) -> Result<()> {
        if self.triangles.is_empty() || self.positions.is_empty() {
            return Err(GeometryError::Empty("triangle mesh"));
        }
        crate::validate::check_finite(&self.positions)?;
        crate::validate::check_index_range(&self.triangles, self.positions.len(), "triangle")
    }

    /// Unnormalised face normal (cross product of two edges; length = twice the area).
    pub fn face_cross(&self, f: usize) -> [f64; 3] {
        let [a, b, c] = self.corners(f);
        cross(sub(b, a), sub(c, a))
    }

    /// Area of every triangle, `#F`.
    pub fn face_areas(&self) -> Vec<f64> {
        (0..self.num_faces()).map(|f| 0.5 * norm(self.face_cross(f))).collect()
    }

    /// Unit normal of every triangle, `#F×3`. A zero-area triangle is an error naming it:
    /// callers that need normals cannot give it a meaningful direction.
    pub fn face_normals(&self) -> Result<Vec<[f64; 3]>> {
        let tol = self.degenerate_area_tolerance();
        (0..self.num_faces())
            .map(|f| {
                let n = self.face_cross(f);
                let l = norm(n);
                if l <= 2.0 * tol || !l.is_finite() {
                    Err(GeometryError::Degenerate { face: f, reason: "zero area" })
                } else {
                    Ok(scale(n, 1.0 / l))
                }
            })
            .collect()
    }

    /// Area-weighted vertex normals, `#V×3` (unit; zero for an unreferenced vertex or one whose
    /// incident areas cancel).
    pub fn vertex_normals(&self) -> Vec<[f64; 3]> {
        let mut acc = vec![[0.0; 3]; self.num_vertices()];
        for (f, tri) in self.triangles.iter().enumerate() {
            let n = self.face_cross(f);
            for &v in tri {
                acc[v as usize] = add(acc[v as usize], n);
            }
        }
        for n in &mut acc {
            let l = norm(*n);
            *n = if l > 0.0 { scale(*n, 1.0 / l) } else { [0.0; 3] };
        }
        acc
    }

    /// Axis-aligned bounding box of the positions (an empty box for no vertices).
    pub fn bounding_box(&self) -> Aabb {
        Aabb::of_points(&self.positions)
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        self.face_areas().iter().sum()
    }

    /// Signed enclosed volume (divergence theorem); positive for an outward-oriented closed
    /// surface.
    pub fn signed_volume(&self) -> f64 {
        (0..self.num_faces())
            .map(|f| {
                let [a, b, c] = self.corners(f);
                crate::vec3::dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Mean edge length over triangle sides (each interior edge counted twice).
    pub fn mean_edge_length(&self) -> f64 {
        if self.triangles.is_empty() {
            return 0.0;
        }
        let total: f64 = (0..self.num_faces())
            .map(|f| {
                let [a, b, c] = self.corners(f);
                norm(sub(b, a)) + norm(sub(c, b)) + norm(sub(a, c))
            })
            .sum();
        total / (3 * self.num_faces()) as f64
    }

    /// Area below which a triangle counts as degenerate: relative to the squared bounding-box
    /// diagonal, so the test means the same at 1e-8 and 1e8 scale.
    pub fn degenerate_area_tolerance(&self) -> f64 {
        let d = self.bounding_box().diagonal();
        1e-14 * d * d
    }
}
