//! Conformity of a multi-material tet mesh: face matching, interface and outer-boundary counts,
//! and each material's boundary surface checked for being a closed 2-manifold.
//!
//! A conforming mesh has every face shared by at most two tets, the two seeing it with opposite
//! orientation; faces of one tet are on the outer boundary, faces of two tets of different labels
//! on a material interface. A face of one tet that only partly overlaps a face of another (a
//! hanging node, a T-junction) leaves both unmatched: they show up as extra boundary faces, and
//! the surface they belong to is no longer the closed 2-manifold it should be.

use crate::faces::{OUTSIDE, classify_faces, vertex_stars};
use geometry::quality::tet_signed_volume;
use geometry::{TetMesh, Topology, TriMesh};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// Topology of one boundary surface (a material's, or the whole mesh's outer boundary).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceReport {
    /// Material label, or `None` for the outer boundary of the whole mesh.
    pub label: Option<i32>,
    /// Triangles of the surface.
    pub triangles: usize,
    /// Vertices referenced by them.
    pub vertices: usize,
    /// Edges with exactly one triangle (0 for a closed surface).
    pub boundary_edges: usize,
    /// Edges with more than two triangles.
    pub nonmanifold_edges: usize,
    /// Vertices whose triangles form more than one fan.
    pub nonmanifold_vertices: usize,
    /// Manifold edges traversed the same way by both triangles (0 when outward-oriented).
    pub inconsistent_edges: usize,
    /// Vertex-connected components.
    pub components: usize,
    /// Euler characteristic V − E + F.
    pub euler: i64,
    /// Total genus, when the surface is an orientable manifold.
    pub genus: Option<i64>,
    /// Volume enclosed by the outward-oriented surface (divergence theorem).
    pub enclosed_volume: f64,
    /// Sum of the volumes of the tets it bounds; equals `enclosed_volume` for a closed surface.
    pub tet_volume: f64,
}

impl SurfaceReport {
    /// True for a closed, consistently oriented 2-manifold (every edge with exactly two
    /// triangles, one fan per vertex).
    pub fn is_closed_manifold(&self) -> bool {
        self.triangles > 0
            && self.boundary_edges == 0
            && self.nonmanifold_edges == 0
            && self.nonmanifold_vertices == 0
            && self.inconsistent_edges == 0
    }
}

/// What [`check_conformity`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConformityReport {
    /// Distinct faces.
    pub faces: usize,
    /// Faces of two tets of the same label.
    pub interior_faces: usize,
    /// Faces of two tets of different labels (material interfaces).
    pub interface_faces: usize,
    /// Faces of one tet (outer boundary of the mesh).
    pub boundary_faces: usize,
    /// Faces of more than two tets: never in a conforming mesh.
    pub overshared_faces: usize,
    /// Faces of two tets that traverse them the same way (overlapping or inverted neighbours).
    pub inconsistent_faces: usize,
    /// The outer boundary of the whole mesh.
    pub outer: SurfaceReport,
    /// Each material's boundary surface (faces with a tet of that material on exactly one side),
    /// in label order.
    pub materials: Vec<SurfaceReport>,
}

impl ConformityReport {
    /// No face with more than two tets, no inconsistently shared face.
    pub fn faces_match(&self) -> bool {
        self.overshared_faces == 0 && self.inconsistent_faces == 0
    }
    /// The report of material `label`.
    pub fn material(&self, label: i32) -> Option<&SurfaceReport> {
        self.materials.iter().find(|s| s.label == Some(label))
    }
}

fn surface_report(mesh: &TetMesh, label: Option<i32>, tris: &[[u32; 3]], tet_volume: f64) -> SurfaceReport {
    // Compact numbering of the referenced vertices, in vertex order.
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    for t in tris {
        for &v in t {
            remap[v as usize] = 0;
        }
    }
    let mut positions: Vec<[f64; 3]> = Vec::new();
    for (v, r) in remap.iter_mut().enumerate() {
        if *r == 0 {
            *r = positions.len() as u32;
            positions.push(mesh.positions[v]);
        }
    }
    let triangles: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| remap[v as usize])).collect();
    let surface = TriMesh::new(positions, triangles);
    let empty = SurfaceReport {
        label,
        triangles: 0,
        vertices: 0,
        boundary_edges: 0,
        nonmanifold_edges: 0,
        nonmanifold_vertices: 0,
        inconsistent_edges: 0,
        components: 0,
        euler: 0,
        genus: None,
        enclosed_volume: 0.0,
        tet_volume,
    };
    let Ok(topo) = Topology::new(&surface) else { return empty };
    SurfaceReport {
        triangles: surface.num_faces(),
        vertices: topo.referenced_vertices,
        boundary_edges: topo.boundary_edges().count(),
        nonmanifold_edges: topo.nonmanifold_edges.len(),
        nonmanifold_vertices: topo.nonmanifold_vertices.len(),
        inconsistent_edges: topo.inconsistent_edges.len(),
        components: topo.num_components,
        euler: topo.euler_characteristic(),
        genus: topo.genus(),
        enclosed_volume: surface.signed_volume(),
        ..empty
    }
}

/// Checks face matching and extracts each material's boundary surface (see the module docs).
/// Tets are taken as given: an inverted tet's faces are oriented inwards and show up as
/// inconsistent faces or inconsistent surface edges.
pub fn check_conformity(mesh: &TetMesh) -> ConformityReport {
    let faces = classify_faces(mesh, &vertex_stars(mesh));
    let mut outer: Vec<[u32; 3]> = Vec::new();
    let mut per_label: BTreeMap<i32, Vec<[u32; 3]>> = BTreeMap::new();
    for f in &faces.surface {
        per_label.entry(f.inner).or_default().push(f.v);
        if f.outer == OUTSIDE {
            outer.push(f.v);
        } else {
            per_label.entry(f.outer).or_default().push([f.v[0], f.v[2], f.v[1]]);
        }
    }
    let mut volume: BTreeMap<i32, f64> = BTreeMap::new();
    for (t, &l) in mesh.labels.iter().enumerate() {
        *volume.entry(l).or_default() += tet_signed_volume(&mesh.corners(t));
    }
    let total: f64 = volume.values().sum();
    let materials = volume
        .par_iter()
        .map(|(&l, &v)| surface_report(mesh, Some(l), per_label.get(&l).map_or(&[][..], |t| &t[..]), v))
        .collect();
    ConformityReport {
        faces: faces.total,
        interior_faces: faces.interior,
        interface_faces: faces.interface,
        boundary_faces: faces.boundary,
        overshared_faces: faces.overshared,
        inconsistent_faces: faces.inconsistent,
        outer: surface_report(mesh, None, &outer, total),
        materials,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_tet_is_a_closed_sphere() {
        let mut mesh =
            TetMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], vec![[0, 1, 2, 3]]);
        mesh.labels = vec![7];
        let r = check_conformity(&mesh);
        assert_eq!((r.faces, r.boundary_faces, r.interior_faces), (4, 4, 0));
        assert!(r.outer.is_closed_manifold());
        assert_eq!(r.outer.genus, Some(0));
        assert!((r.outer.enclosed_volume - 1.0 / 6.0).abs() < 1e-15);
        assert!((r.material(7).map(|m| m.tet_volume).unwrap_or(0.0) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn a_duplicated_tet_is_caught() {
        let mut mesh = TetMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 1, 2, 3], [0, 1, 2, 3]],
        );
        mesh.labels = vec![1, 1];
        let r = check_conformity(&mesh);
        assert_eq!(r.inconsistent_faces, 4);
        assert!(!r.faces_match());
    }
}
