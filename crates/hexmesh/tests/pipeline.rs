//! Properties of the surface → hex pipeline on generated shapes.

#![allow(clippy::unwrap_used)] // a failing unwrap is a failing test

use std::collections::HashMap;

use geometry::closest::TriangleBvh;
use geometry::generate::{box_mesh, icosphere};
use geometry::quality::tet_signed_volume;
use hexmesh::{HexError, HexOutput, HexParams, Mesher, Resolution, hex_mesh, hex_mesh_from_polycube, voxel_hex_mesh};
use polycube::{PolycubeParams, polycube_segmentation};

/// The polycube pipeline only (the grid-based mesher has tests of its own below).
fn params(hexes: usize) -> HexParams {
    HexParams { resolution: Resolution::Hexes(hexes), mesher: Mesher::Polycube, ..Default::default() }
}

/// Enclosed volume of a closed triangle surface.
fn enclosed(m: &geometry::TriMesh) -> f64 {
    m.triangles
        .iter()
        .map(|t| {
            tet_signed_volume(&[
                [0.0; 3],
                m.positions[t[0] as usize],
                m.positions[t[1] as usize],
                m.positions[t[2] as usize],
            ])
        })
        .sum()
}

/// Volume of a hex mesh (five tets per hex).
fn hex_volume(out: &HexOutput) -> f64 {
    const TETS: [[usize; 4]; 5] = [[0, 1, 3, 4], [1, 2, 3, 6], [1, 4, 5, 6], [3, 4, 6, 7], [1, 3, 4, 6]];
    (0..out.mesh.len())
        .map(|e| {
            let x = out.mesh.corners(e);
            TETS.iter().map(|t| tet_signed_volume(&t.map(|i| x[i]))).sum::<f64>()
        })
        .sum()
}

/// Every claim the pipeline makes about a result, checked from the mesh itself.
fn check(input: &geometry::TriMesh, out: &HexOutput, min_sj: f64) {
    assert_eq!(out.quality.inverted, 0);
    assert!(out.quality.scaled_jacobian.min >= min_sj, "min SJ {}", out.quality.scaled_jacobian.min);
    out.mesh.validate().unwrap();
    // Boundary nodes lie on the input.
    let bvh = TriangleBvh::new(input);
    let diag = input.bounding_box().diagonal();
    for &v in out.boundary.cells.iter().flatten() {
        let d = bvh.nearest(out.mesh.positions[v as usize]).unwrap().0;
        assert!(d < 1e-9 * diag, "boundary node {v} is {d} off the surface");
    }
    // The boundary quads are exactly the hex faces used once, and (pillowed) no hex has two.
    const FACES: [[usize; 4]; 6] = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]];
    let mut count: HashMap<[u32; 4], (usize, usize)> = HashMap::new();
    for (e, h) in out.mesh.cells.iter().enumerate() {
        for f in FACES {
            let mut k = f.map(|i| h[i]);
            k.sort_unstable();
            let c = count.entry(k).or_insert((0, e));
            c.0 += 1;
        }
    }
    let mut boundary_faces_of: HashMap<usize, usize> = HashMap::new();
    let once: Vec<_> = count.iter().filter(|(_, c)| c.0 == 1).collect();
    assert_eq!(once.len(), out.boundary.cells.len());
    for &(_, &(_, e)) in &once {
        *boundary_faces_of.entry(e).or_insert(0) += 1;
    }
    assert!(count.values().all(|c| c.0 <= 2), "a face in three hexes");
    assert!(boundary_faces_of.values().all(|&n| n == 1), "a hex with two boundary faces after pillowing");
    // The volume is the input's, up to the boundary's chords.
    let (v, want) = (hex_volume(out), enclosed(input));
    assert!((v - want).abs() < 0.02 * want, "volume {v} vs {want}");
    assert!(out.hausdorff.relative < 0.01, "Hausdorff {}", out.hausdorff.relative);
}

#[test]
fn a_sphere_becomes_a_valid_pillowed_hex_mesh_on_its_surface() {
    let sphere = icosphere(4);
    let (pc, out) = hex_mesh(&sphere, &PolycubeParams::default(), &params(3000)).unwrap();
    let pc = pc.unwrap();
    assert_eq!((pc.charts, pc.corners.len()), (6, 8));
    check(&sphere, &out, 0.3);
    // Optimisation only raised the minimum.
    let stages: Vec<f64> = out.stages.iter().map(|s| s.1.min_scaled_jacobian).collect();
    assert!(stages.last().unwrap() >= &stages[1], "{stages:?}");
}

#[test]
fn a_box_keeps_its_edges_and_corners() {
    // Also the box of twelve triangles, whose every edge is a crease of one mesh edge: the
    // feature rule must not take it for coarse curved input (the faces beside are flat).
    for n in [12, 1] {
        let b = box_mesh([2.0, 1.0, 1.5], n);
        let (_, out) = hex_mesh(&b, &PolycubeParams::default(), &params(2000)).unwrap();
        check(&b, &out, 0.3);
        // Sharp polycube edges hold their nodes: the box's corners are hex nodes.
        for c in [[0.0, 0.0, 0.0], [2.0, 1.0, 1.5]] {
            let nearest = out
                .mesh
                .positions
                .iter()
                .map(|p| (0..3).map(|k| (p[k] - c[k]).powi(2)).sum::<f64>())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest.sqrt() < 1e-9, "{n}: corner {c:?} is not a node ({})", nearest.sqrt());
        }
    }
}

#[test]
fn the_same_mesh_on_one_and_two_threads() {
    let sphere = icosphere(3);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| hex_mesh(&sphere, &PolycubeParams::default(), &params(1500)).unwrap().1)
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.mesh, b.mesh);
}

#[test]
fn an_invalid_polycube_is_never_meshed() {
    let sphere = icosphere(3);
    let mut pc = polycube_segmentation(&sphere, &PolycubeParams::default()).unwrap();
    pc.valid = false;
    assert!(matches!(hex_mesh_from_polycube(&sphere, &pc, &params(1000)), Err(HexError::InvalidPolycube(_))));
    let pc = polycube_segmentation(&sphere, &PolycubeParams::default()).unwrap();
    let bad = HexParams { resolution: Resolution::Size(-1.0), ..Default::default() };
    assert!(matches!(hex_mesh_from_polycube(&sphere, &pc, &bad), Err(HexError::InvalidParameter { .. })));
}

#[test]
fn the_torus_primitive_meshes_a_torus() {
    let t = geometry::generate::torus(2.0, 0.6, 64, 32);
    let out = hexmesh::torus_hex_mesh(&t, &params(4000)).unwrap();
    // Four cube domains end to end: the cells around the ring split into four.
    assert_eq!(out.lattice[2] % 4, 0);
    check(&t, &out, 0.3);
    // Higher genus is refused, cleanly.
    let sphere = icosphere(2);
    assert!(matches!(hexmesh::torus_hex_mesh(&sphere, &params(1000)), Err(HexError::Unsupported(_))));
}

fn grid(hexes: usize) -> HexParams {
    HexParams { resolution: Resolution::Hexes(hexes), mesher: Mesher::Grid, ..Default::default() }
}

#[test]
fn the_grid_mesher_meshes_a_sphere_and_a_torus() {
    let sphere = icosphere(4);
    let (pc, out) = hex_mesh(&sphere, &PolycubeParams::default(), &grid(3000)).unwrap();
    assert!(pc.is_none());
    assert_eq!(out.attempts.len(), 1);
    assert_eq!(out.attempts[0].method, hexmesh::Method::Grid);
    check(&sphere, &out, 0.3);
    // No polycube needed: a genus-1 surface, whose grid solid keeps the hole.
    let torus = geometry::generate::torus(2.0, 0.6, 64, 32);
    let out = voxel_hex_mesh(&torus, &grid(4000)).unwrap();
    check(&torus, &out, 0.3);
}

#[test]
fn a_grid_that_closes_the_surfaces_hole_is_refused() {
    // Hole radius 0.1, cells about 0.6: the grid's solid has no hole, the surface has.
    let torus = geometry::generate::torus(2.0, 1.9, 64, 32);
    match voxel_hex_mesh(&torus, &grid(500)) {
        Err(HexError::Grid(m)) => assert!(m.contains("closer than a cell"), "{m}"),
        other => panic!("{:?}", other.map(|o| o.mesh.len())),
    }
}

#[test]
fn the_grid_mesh_does_not_depend_on_the_thread_count() {
    let sphere = icosphere(3);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| voxel_hex_mesh(&sphere, &grid(1500)).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.mesh, b.mesh);
}

#[test]
fn a_handle_the_grid_adds_to_a_sphere_is_cut() {
    // A C-shaped ring (genus 0) whose slit, one voxel wide, is narrower than the hex cells:
    // the grid's solid closes it into a ring, and the ball grown in it opens it again.
    let (n, h) = (40usize, 6usize);
    let mut solid = geometry::Grid3::filled([n, n, h], false);
    for z in 1..h - 1 {
        for y in 0..n {
            for x in 0..n {
                let (dx, dy) = (x as f64 + 0.5 - 20.0, y as f64 + 0.5 - 20.0);
                let r = dx.hypot(dy);
                let slit = dx > 0.0 && y == 21;
                if (8.0..16.0).contains(&r) && !slit {
                    let i = solid.index(x, y, z);
                    solid.data[i] = true;
                }
            }
        }
    }
    let c = geometry::generate::voxel_surface(&solid);
    let topo = geometry::Topology::new(&c).unwrap();
    assert_eq!(topo.genus(), Some(0));
    let out = voxel_hex_mesh(&c, &HexParams { resolution: Resolution::Size(2.5), ..grid(0) }).unwrap();
    let stats = out.grid.unwrap();
    assert!(stats.left_out > 0, "{stats:?}");
    assert_eq!(out.quality.inverted, 0);
    out.mesh.validate().unwrap();
    // The mesh's boundary is a sphere again: V − E + F = 2 over its quads.
    let b = &out.boundary;
    let mut edges = std::collections::HashSet::new();
    for q in &b.cells {
        for i in 0..4 {
            let (u, v) = (q[i].min(q[(i + 1) % 4]), q[i].max(q[(i + 1) % 4]));
            edges.insert((u, v));
        }
    }
    let verts: std::collections::HashSet<u32> = b.cells.iter().flatten().copied().collect();
    assert_eq!(verts.len() as i64 - edges.len() as i64 + b.cells.len() as i64, 2);
}

#[test]
fn the_disk_and_block_tables() {
    // Checked through the grid mesher's public behaviour above; here the two local tests
    // that make it: shared faces forming a disk, and manifold 2×2×2 blocks.
    use hexmesh::voxel::{block_is_manifold, faces_are_a_disk};
    assert!(faces_are_a_disk(0b000001));
    assert!(faces_are_a_disk(0b000101)); // +x and +y: adjacent
    assert!(!faces_are_a_disk(0b000011)); // +x and −x: opposite
    assert!(!faces_are_a_disk(0b001111)); // four round the z axis: an annulus
    assert!(faces_are_a_disk(0b011111)); // five
    assert!(!faces_are_a_disk(0b111111) && !faces_are_a_disk(0));
    assert!(block_is_manifold(0b0000_0011) && !block_is_manifold(0b1000_0001));
}
