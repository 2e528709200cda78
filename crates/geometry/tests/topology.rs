//! Topology invariants over generated shapes and the hard cases of the thesis' inputs.

use geometry::generate::{box_mesh, icosphere, torus, transform};
use geometry::rings::{face_ring, face_rings, vertex_ring, vertex_rings};
use geometry::validate::{degenerate_faces, duplicate_faces, validate_closed_surface};
use geometry::{GeometryError, Topology, TriMesh};

fn two_torus() -> TriMesh {
    // Two tori glued is awkward to generate; a genus-2 surface is also the connected sum, but
    // for topology counts two disjoint tori (2 components, total genus 2) suffice.
    let a = torus(2.0, 0.5, 24, 12);
    let mut b = torus(2.0, 0.5, 24, 12);
    transform(&mut b, 1.0, [10.0, 0.0, 0.0]);
    let off = a.num_vertices() as u32;
    let mut m = a;
    m.positions.extend(b.positions);
    m.triangles.extend(b.triangles.iter().map(|t| t.map(|v| v + off)));
    m
}

#[test]
fn icospheres_are_closed_oriented_genus_zero() {
    for level in 0..4 {
        let m = icosphere(level);
        let t = Topology::new(&m).unwrap();
        assert_eq!(m.num_faces(), 20 * 4usize.pow(level));
        assert_eq!(t.num_edges(), 3 * m.num_faces() / 2);
        assert_eq!(t.euler_characteristic(), 2);
        assert_eq!(t.genus(), Some(0));
        assert!(t.is_closed() && t.is_oriented() && t.is_manifold() && t.orientable);
        assert_eq!(t.num_components, 1);
        assert!(m.signed_volume() > 0.0, "outward orientation");
        validate_closed_surface(&m).unwrap();
    }
}

#[test]
fn tori_and_boxes() {
    let t = Topology::new(&torus(2.0, 0.5, 32, 16)).unwrap();
    assert_eq!(t.euler_characteristic(), 0);
    assert_eq!(t.genus(), Some(1));
    let m = two_torus();
    let t = Topology::new(&m).unwrap();
    assert_eq!(t.num_components, 2);
    assert_eq!(t.genus(), Some(2));
    let b = box_mesh([2.0, 2.0, 2.0], 4);
    let t = Topology::new(&b).unwrap();
    assert_eq!(t.genus(), Some(0));
    assert!(t.is_oriented());
    assert!((b.area() - 24.0).abs() < 1e-12);
    assert!((b.signed_volume() - 8.0).abs() < 1e-12);
}

#[test]
fn scale_does_not_change_topology_or_degeneracy() {
    for s in [1e-8, 1.0, 1e8] {
        let mut m = icosphere(2);
        transform(&mut m, s, [s, -s, 0.5 * s]);
        assert!(degenerate_faces(&m).is_empty(), "scale {s}");
        assert_eq!(Topology::new(&m).unwrap().genus(), Some(0));
        validate_closed_surface(&m).unwrap();
    }
}

#[test]
fn adjacency_relations_agree() {
    let m = icosphere(2);
    let t = Topology::new(&m).unwrap();
    for f in 0..m.num_faces() {
        assert_eq!(t.face_faces.row(f).len(), 3);
        for (k, &e) in t.face_edges[f].iter().enumerate() {
            let [a, b] = t.edges[e as usize];
            let (p, q) = (m.triangles[f][k], m.triangles[f][(k + 1) % 3]);
            assert_eq!([a, b], [p.min(q), p.max(q)]);
            assert!(t.edge_faces.row(e as usize).contains(&(f as u32)));
        }
    }
    for v in 0..m.num_vertices() {
        let nb = t.vertex_vertices.row(v);
        assert_eq!(nb.len(), t.vertex_faces.row(v).len(), "closed manifold: valence = face count");
        for &w in nb {
            assert!(t.vertex_vertices.row(w as usize).contains(&(v as u32)), "symmetric");
        }
    }
}

#[test]
fn open_boundary_is_traced_and_rejected() {
    // Remove the triangles touching vertex 0 of an icosphere: one hole.
    let mut m = icosphere(1);
    m.triangles.retain(|t| !t.contains(&0));
    let t = Topology::new(&m).unwrap();
    assert_eq!(t.boundary_loops.len(), 1);
    assert_eq!(t.boundary_loops[0].len(), 5);
    assert_eq!(t.genus(), Some(0));
    assert!(!t.is_closed());
    assert!(matches!(validate_closed_surface(&m), Err(GeometryError::OpenBoundary { loops: 1, .. })));
}

#[test]
fn hard_cases_are_reported() {
    // Three triangles on one edge.
    let m = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
    );
    let t = Topology::new(&m).unwrap();
    assert_eq!(t.nonmanifold_edges.len(), 1);
    assert!(!t.is_manifold() && t.genus().is_none());
    assert!(matches!(validate_closed_surface(&m), Err(GeometryError::NonManifoldEdge { faces: 3, .. })));

    // Bow-tie: two tetrahedra sharing a vertex.
    let mut bow = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [-1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, -1.0],
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 5, 4], [0, 4, 6], [0, 6, 5], [4, 5, 6]],
    );
    let t = Topology::new(&bow).unwrap();
    assert_eq!(t.nonmanifold_vertices, vec![0]);
    assert!(t.nonmanifold_edges.is_empty() && t.is_closed());
    assert!(matches!(validate_closed_surface(&bow), Err(GeometryError::NonManifoldVertex { vertex: 0, fans: 2 })));

    // Flip one face: inconsistent but orientable.
    bow.triangles[0] = [0, 1, 2];
    let t = Topology::new(&bow).unwrap();
    assert!(!t.is_oriented());
    assert_eq!(t.inconsistent_edges.len(), 3);
    assert!(t.orientable);

    // Degenerate and duplicate triangles.
    let m = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2], [0, 1, 3], [3, 1, 0], [0, 0, 3]],
    );
    assert_eq!(degenerate_faces(&m), vec![0, 3]);
    assert_eq!(duplicate_faces(&m), vec![(1, 2)]);
    assert!(matches!(validate_closed_surface(&m), Err(GeometryError::Degenerate { face: 0, reason: "zero area" })));
}

#[test]
fn moebius_strip_is_not_orientable() {
    let n = 12u32;
    let mut pos = Vec::new();
    for i in 0..n {
        let u = std::f64::consts::TAU * i as f64 / n as f64;
        for s in [-0.3, 0.3] {
            let r = 1.0 + s * (u / 2.0).cos();
            pos.push([r * u.cos(), r * u.sin(), s * (u / 2.0).sin()]);
        }
    }
    let mut tris = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        let (c, d) = if i + 1 < n { (2 * i + 2, 2 * i + 3) } else { (1, 0) };
        tris.push([a, c, b]);
        tris.push([b, c, d]);
    }
    let t = Topology::new(&TriMesh::new(pos, tris)).unwrap();
    assert!(!t.orientable);
    assert_eq!(t.genus(), None);
    assert_eq!(t.boundary_loops.len(), 1);
}

#[test]
fn bad_indices_are_errors_not_panics() {
    let m = TriMesh::new(vec![[0.0; 3]; 3], vec![[0, 1, 7]]);
    assert!(matches!(Topology::new(&m), Err(GeometryError::IndexOutOfRange { vertex: 7, .. })));
    assert!(matches!(Topology::new(&TriMesh::default()), Err(GeometryError::Empty(_))));
    let m = TriMesh::new(vec![[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]);
    assert!(matches!(m.check_indices(), Err(GeometryError::NonFinite { vertex: 1 })));
}

#[test]
fn rings_grow_and_match_single_queries() {
    let m = icosphere(2);
    let t = Topology::new(&m).unwrap();
    let v1 = vertex_rings(&t, 1);
    let v2 = vertex_rings(&t, 2);
    for v in 0..m.num_vertices() {
        assert_eq!(v1.row(v), t.vertex_vertices.row(v));
        assert_eq!(v2.row(v), vertex_ring(&t, v as u32, 2).as_slice());
        assert!(v1.row(v).iter().all(|w| v2.row(v).contains(w)));
        assert!(!v2.row(v).contains(&(v as u32)));
    }
    let f1 = face_rings(&m, &t, 1);
    let f2 = face_rings(&m, &t, 2);
    for f in 0..m.num_faces() {
        // On a regular patch of valence 6 a triangle's vertex-sharing 1-ring has 12 triangles;
        // at the 12 valence-5 vertices one fewer per such corner.
        let n = f1.row(f).len();
        assert!((9..=12).contains(&n), "face {f} ring {n}");
        assert!(f1.row(f).iter().all(|g| f2.row(f).contains(g)));
        assert_eq!(f2.row(f), face_ring(&m, &t, f as u32, 2).as_slice());
        // every 1-ring triangle shares a vertex
        for &g in f1.row(f) {
            assert!(m.triangles[g as usize].iter().any(|v| m.triangles[f].contains(v)));
        }
    }
}

#[test]
fn voxel_slab_with_two_holes_is_a_two_torus() {
    let mut g = geometry::Grid3::filled([5, 3, 1], true);
    let (i1, i3) = (g.index(1, 1, 0), g.index(3, 1, 0));
    g.data[i1] = false;
    g.data[i3] = false;
    let m = geometry::generate::voxel_surface(&g);
    let t = Topology::new(&m).unwrap();
    assert!(t.is_manifold() && t.is_closed() && t.is_oriented());
    assert_eq!(t.genus(), Some(2));
    // 15 − 2 voxels of volume 1
    assert!((m.signed_volume() - 13.0).abs() < 1e-12);
}
