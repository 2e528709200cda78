//! Conformity of a multi-material tet mesh: face matching, interface and outer-boundary counts,
//! and each material's boundary surface checked for being a closed 2-manifold.
//!
//! A conforming mesh has every face shared by at most two tets, the two seeing it with opposite
//! orientation; faces of one tet are on the outer boundary, faces of two tets of different labels
//! on a material interface. A face of one tet that only partly overlaps a face of another (a
//! hanging node, a T-junction) leaves both unmatched: they show up as extra boundary faces, and
//! the surface they belong to is no longer the closed 2-manifold it should be.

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

/// Outward faces of a positively oriented tet `(v0, v1, v2, v3)`, opposite v3, v2, v1, v0.
const FACES: [[usize; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

/// Sorted key of a triangle and the parity of the permutation that sorts it.
fn key(f: [u32; 3]) -> ([u32; 3], bool) {
    let mut k = f;
    let mut odd = false;
    for (i, j) in [(0, 1), (1, 2), (0, 1)] {
        if k[i] > k[j] {
            k.swap(i, j);
            odd = !odd;
        }
    }
    (k, odd)
}

fn surface_report(mesh: &TetMesh, label: Option<i32>, tris: &[[u32; 3]], tet_volume: f64) -> SurfaceReport {
    let mut remap: BTreeMap<u32, u32> = BTreeMap::new();
    for t in tris {
        for &v in t {
            remap.entry(v).or_insert(0);
        }
    }
    for (i, val) in remap.values_mut().enumerate() {
        *val = i as u32;
    }
    let positions: Vec<[f64; 3]> = remap.keys().map(|&v| mesh.positions[v as usize]).collect();
    let triangles: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| remap[&v])).collect();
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
    // (key, tet, face) for every face of every tet, sorted: equal keys are adjacent.
    let mut recs: Vec<([u32; 3], u32, u8)> = mesh
        .cells
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, c)| (0..4u8).map(move |f| (key(FACES[f as usize].map(|i| c[i])).0, t as u32, f)))
        .collect();
    recs.par_sort_unstable();
    let oriented = |t: u32, f: u8| FACES[f as usize].map(|i| mesh.cells[t as usize][i]);
    let mut report_faces = (0, 0, 0, 0, 0, 0);
    let mut outer: Vec<[u32; 3]> = Vec::new();
    let mut per_label: BTreeMap<i32, Vec<[u32; 3]>> = BTreeMap::new();
    let mut i = 0;
    while i < recs.len() {
        let mut j = i + 1;
        while j < recs.len() && recs[j].0 == recs[i].0 {
            j += 1;
        }
        report_faces.0 += 1;
        match j - i {
            1 => {
                let (_, t, f) = recs[i];
                report_faces.3 += 1;
                outer.push(oriented(t, f));
                per_label.entry(mesh.labels[t as usize]).or_default().push(oriented(t, f));
            }
            2 => {
                let ((_, t1, f1), (_, t2, f2)) = (recs[i], recs[i + 1]);
                if key(oriented(t1, f1)).1 == key(oriented(t2, f2)).1 {
                    report_faces.5 += 1;
                }
                let (l1, l2) = (mesh.labels[t1 as usize], mesh.labels[t2 as usize]);
                if l1 == l2 {
                    report_faces.1 += 1;
                } else {
                    report_faces.2 += 1;
                    per_label.entry(l1).or_default().push(oriented(t1, f1));
                    per_label.entry(l2).or_default().push(oriented(t2, f2));
                }
            }
            _ => report_faces.4 += 1,
        }
        i = j;
    }
    let mut volume: BTreeMap<i32, f64> = BTreeMap::new();
    for (t, &l) in mesh.labels.iter().enumerate() {
        *volume.entry(l).or_default() += tet_signed_volume(&mesh.corners(t));
    }
    let total: f64 = volume.values().sum();
    let materials = volume
        .iter()
        .map(|(&l, &v)| surface_report(mesh, Some(l), per_label.get(&l).map_or(&[][..], |t| &t[..]), v))
        .collect();
    ConformityReport {
        faces: report_faces.0,
        interior_faces: report_faces.1,
        interface_faces: report_faces.2,
        boundary_faces: report_faces.3,
        overshared_faces: report_faces.4,
        inconsistent_faces: report_faces.5,
        outer: surface_report(mesh, None, &outer, total),
        materials,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_parity() {
        assert_eq!(key([1, 2, 3]), ([1, 2, 3], false));
        assert_eq!(key([2, 3, 1]), ([1, 2, 3], false));
        assert_eq!(key([3, 1, 2]), ([1, 2, 3], false));
        assert_eq!(key([1, 3, 2]), ([1, 2, 3], true));
        assert_eq!(key([3, 2, 1]), ([1, 2, 3], true));
        assert_eq!(key([2, 1, 3]), ([1, 2, 3], true));
    }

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
