//! The boundary surface of every material, as triangle meshes one can open and look at.

use crate::faces::{OUTSIDE, classify_faces, vertex_stars};
use geometry::{TetMesh, TriMesh};
use std::collections::BTreeMap;

/// One material's boundary: outward triangles and, per triangle, the label across it
/// ([`OUTSIDE`] on the outer boundary).
#[derive(Debug, Clone)]
pub struct MaterialSurface {
    /// The material.
    pub label: i32,
    /// Its boundary, outward-oriented, vertices numbered compactly.
    pub surface: TriMesh,
    /// Label on the other side of each triangle.
    pub across: Vec<i32>,
    /// The tet-mesh vertex of each surface vertex.
    pub vertices: Vec<u32>,
}

/// The boundary surfaces of all materials, in label order.
pub fn material_surfaces(mesh: &TetMesh) -> Vec<MaterialSurface> {
    let faces = classify_faces(mesh, &vertex_stars(mesh));
    let mut per: BTreeMap<i32, (Vec<[u32; 3]>, Vec<i32>)> = BTreeMap::new();
    for f in &faces.surface {
        let e = per.entry(f.inner).or_default();
        e.0.push(f.v);
        e.1.push(f.outer);
        if f.outer != OUTSIDE {
            let e = per.entry(f.outer).or_default();
            e.0.push([f.v[0], f.v[2], f.v[1]]);
            e.1.push(f.inner);
        }
    }
    let mut remap = vec![u32::MAX; mesh.positions.len()];
    per.into_iter()
        .map(|(label, (tris, across))| {
            let mut positions = Vec::new();
            let mut used = Vec::new();
            let triangles = tris
                .iter()
                .map(|t| {
                    t.map(|v| {
                        let r = &mut remap[v as usize];
                        if *r == u32::MAX {
                            *r = positions.len() as u32;
                            positions.push(mesh.positions[v as usize]);
                            used.push(v);
                        }
                        *r
                    })
                })
                .collect();
            for &v in &used {
                remap[v as usize] = u32::MAX;
            }
            MaterialSurface { label, surface: TriMesh::new(positions, triangles), across, vertices: used }
        })
        .collect()
}
