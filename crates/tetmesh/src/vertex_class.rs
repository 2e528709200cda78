//! What each vertex of a multi-material tet mesh may do during improvement, from the labels
//! around it: move freely inside one material, slide on an interface sheet between two, slide
//! along a triple line between three, or stay (four or more, or a fixed outer boundary).

use crate::faces::{Faces, OUTSIDE};
use geometry::vec3::{add, cross, scale, sub};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;

/// The freedom of one vertex.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexClass {
    /// Every incident tet has one label and the vertex is not on the outer boundary.
    Interior,
    /// On the interface between two labels (`[inner, outer]` as in
    /// [`crate::faces::SurfaceFace`]; `outer` may be [`OUTSIDE`]).
    Sheet([i32; 2]),
    /// Where three labels meet (sorted).
    Line([i32; 3]),
    /// Where four or more labels meet: stays, except to rescue a bad tet.
    Junction,
    /// On an outer boundary that is held fixed.
    Fixed,
}

/// Classes of all vertices and their neighbours on the surfaces they slide on.
#[derive(Debug, Clone)]
pub struct VertexClasses {
    /// One per vertex.
    pub class: Vec<VertexClass>,
    /// For a sheet vertex: the vertices sharing a face of its interface; for a line vertex: the
    /// neighbours along its line (same labels, or a fixed junction); empty otherwise.
    pub surface_neighbours: Csr,
}

/// Canonical `[inner, outer]` of a face's two sides (as [`crate::faces::classify_faces`] orders them).
fn pair_of(a: i32, b: i32) -> [i32; 2] {
    if a == OUTSIDE || b == OUTSIDE { [a.max(b), OUTSIDE] } else { [a.min(b), a.max(b)] }
}

/// Classifies every vertex; with `fix_boundary` a vertex on the outer boundary never moves (a
/// meshed background's box).
pub fn classify_vertices(mesh: &TetMesh, stars: &Csr, faces: &Faces, fix_boundary: bool) -> VertexClasses {
    let n = mesh.positions.len();
    let mut on_boundary = vec![false; n];
    for f in faces.surface.iter().filter(|f| f.outer == OUTSIDE) {
        for &v in &f.v {
            on_boundary[v as usize] = true;
        }
    }
    let class: Vec<VertexClass> = (0..n)
        .into_par_iter()
        .map(|v| {
            let mut labels: Vec<i32> = stars.row(v).iter().map(|&t| mesh.labels[t as usize]).collect();
            if on_boundary[v] {
                if fix_boundary {
                    return VertexClass::Fixed;
                }
                labels.push(OUTSIDE);
            }
            labels.sort_unstable();
            labels.dedup();
            match labels.len() {
                0 => VertexClass::Fixed,
                1 => VertexClass::Interior,
                2 => VertexClass::Sheet(pair_of(labels[0], labels[1])),
                3 => VertexClass::Line([labels[0], labels[1], labels[2]]),
                _ => VertexClass::Junction,
            }
        })
        .collect();
    let on_line = |w: VertexClass, set: [i32; 3]| match w {
        VertexClass::Line(s) => s == set,
        VertexClass::Junction | VertexClass::Fixed => true,
        _ => false,
    };
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for f in &faces.surface {
        let p = pair_of(f.inner, f.outer);
        for k in 0..3 {
            let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
            for (u, w) in [(a, b), (b, a)] {
                let keep = match class[u as usize] {
                    VertexClass::Sheet(q) => q == p,
                    VertexClass::Line(set) => on_line(class[w as usize], set),
                    _ => false,
                };
                if keep {
                    pairs.push((u, w));
                }
            }
        }
    }
    let mut surface_neighbours = Csr::from_pairs(n, pairs.iter().copied());
    surface_neighbours.sort_dedup_rows();
    VertexClasses { class, surface_neighbours }
}

/// Per sheet vertex, its volume gradient on its interface: a third of the area vectors of its
/// interface faces, pointing from `inner` into `outer` (moving the vertex by δ grows `inner` by
/// ≈ g·δ). Zero for the other vertices.
pub fn sheet_normals(mesh: &TetMesh, faces: &Faces, classes: &VertexClasses) -> Vec<[f64; 3]> {
    let mut g = vec![[0.0; 3]; mesh.positions.len()];
    for f in &faces.surface {
        let p = pair_of(f.inner, f.outer);
        let x = f.v.map(|v| mesh.positions[v as usize]);
        let area = scale(cross(sub(x[1], x[0]), sub(x[2], x[0])), 1.0 / 6.0);
        // faces are stored outward from `inner`, which is p[0]
        for &v in &f.v {
            if classes.class[v as usize] == VertexClass::Sheet(p) {
                g[v as usize] = add(g[v as usize], area);
            }
        }
    }
    g
}
