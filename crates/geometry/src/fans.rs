//! Splitting a surface at its non-manifold vertices: one copy of a vertex per fan of faces
//! around it (faces joined through edges that have exactly two faces), so that surfaces that
//! touch at a vertex — or along an edge of four faces, when the sheets' fans separate there —
//! come apart topologically while staying in place. Operators that need a 2-manifold (Loop
//! subdivision, the GHO flow) then run on the split surface with the copies held fixed.

use crate::TriMesh;
use crate::error::Result;
use crate::topology::Topology;

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

/// The split surface and, for each of its vertices, the vertex of `mesh` it copies (vertices
/// of one fan keep their order; copies are numbered by their first corner in face order).
pub fn split_fans(mesh: &TriMesh) -> Result<(TriMesh, Vec<u32>)> {
    let topo = Topology::new(mesh)?;
    let corners = 3 * mesh.num_faces();
    let mut parent: Vec<u32> = (0..corners as u32).collect();
    let corner = |f: u32, v: u32| -> u32 {
        let t = mesh.triangles[f as usize];
        3 * f + t.iter().position(|&x| x == v).unwrap_or(0) as u32
    };
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        if let [f, g] = topo.edge_faces.row(e) {
            for v in [a, b] {
                let (x, y) = (find(&mut parent, corner(*f, v)), find(&mut parent, corner(*g, v)));
                if x != y {
                    parent[x.max(y) as usize] = x.min(y);
                }
            }
        }
    }
    let mut id = vec![u32::MAX; corners];
    let mut origin = Vec::new();
    let mut triangles = Vec::with_capacity(mesh.num_faces());
    for (f, t) in mesh.triangles.iter().enumerate() {
        let mut out = [0u32; 3];
        for k in 0..3 {
            let r = find(&mut parent, (3 * f + k) as u32) as usize;
            if id[r] == u32::MAX {
                id[r] = origin.len() as u32;
                origin.push(t[k]);
            }
            out[k] = id[r];
        }
        triangles.push(out);
    }
    let positions = origin.iter().map(|&v| mesh.positions[v as usize]).collect();
    Ok((TriMesh::new(positions, triangles), origin))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tetrahedra sharing one vertex: the shared vertex is non-manifold; split, it becomes two
    /// vertices and the surface a closed 2-manifold of two components. A manifold surface comes
    /// back unchanged.
    #[test]
    fn touching_tetrahedra_come_apart() {
        let tet = |o: [f64; 3], s: f64| {
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                .map(|p| [o[0] + s * p[0], o[1] + s * p[1], o[2] + s * p[2]])
        };
        let mut positions = tet([0.0; 3], 1.0).to_vec();
        positions.extend(&tet([0.0; 3], -1.0)[1..]);
        let faces = |v: [u32; 4]| [[v[0], v[2], v[1]], [v[0], v[1], v[3]], [v[0], v[3], v[2]], [v[1], v[2], v[3]]];
        let mut triangles = faces([0, 1, 2, 3]).to_vec();
        triangles.extend(faces([0, 4, 5, 6]));
        let m = TriMesh::new(positions, triangles);
        assert!(!Topology::new(&m).unwrap().nonmanifold_vertices.is_empty());
        let (s, origin) = split_fans(&m).unwrap();
        assert_eq!(s.num_vertices(), 8);
        assert_eq!(origin.iter().filter(|&&v| v == 0).count(), 2);
        let t = Topology::new(&s).unwrap();
        assert!(t.nonmanifold_vertices.is_empty() && t.nonmanifold_edges.is_empty() && t.num_components == 2);
        let sphere = crate::generate::icosphere(2);
        let (same, origin) = split_fans(&sphere).unwrap();
        assert_eq!((same.num_vertices(), same.triangles.len()), (sphere.num_vertices(), sphere.triangles.len()));
        for (a, b) in same.triangles.iter().zip(&sphere.triangles) {
            assert_eq!(a.map(|v| origin[v as usize]), *b);
        }
    }
}
