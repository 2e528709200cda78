//! k-ring neighbourhoods of vertices and triangles, as CSR lists.
//!
//! The thesis' boundary terms (ñ_k in (3.5), (4.4), (5.4)) count the neighbours of an element
//! within an ω-ring. For triangles the ring is *vertex-sharing*: the 1-ring of a triangle is
//! every triangle that shares at least one vertex with it, and the k-ring grows that set k
//! times. Rings exclude the element itself and are sorted, so results are deterministic.

use crate::TriMesh;
use crate::csr::Csr;
use crate::topology::Topology;

/// Vertices within `k` edges of `v` (excluding `v`), sorted.
pub fn vertex_ring(topo: &Topology, v: u32, k: usize) -> Vec<u32> {
    let mut stamp = vec![false; topo.num_vertices()];
    let mut out = Vec::new();
    ring_bfs(v, k, &mut stamp, &mut out, |u, push| topo.vertex_vertices.row(u as usize).iter().for_each(|&w| push(w)));
    out.sort_unstable();
    out
}

/// Triangles within the vertex-sharing `k`-ring of triangle `f` (excluding `f`), sorted.
pub fn face_ring(mesh: &TriMesh, topo: &Topology, f: u32, k: usize) -> Vec<u32> {
    let mut stamp = vec![false; mesh.num_faces()];
    let mut out = Vec::new();
    ring_bfs(f, k, &mut stamp, &mut out, |g, push| {
        for &v in &mesh.triangles[g as usize] {
            topo.vertex_faces.row(v as usize).iter().for_each(|&h| push(h));
        }
    });
    out.sort_unstable();
    out
}

/// The `k`-ring of every vertex, as CSR (`#V` rows).
pub fn vertex_rings(topo: &Topology, k: usize) -> Csr {
    all_rings(topo.num_vertices(), k, |u, push| topo.vertex_vertices.row(u as usize).iter().for_each(|&w| push(w)))
}

/// The vertex-sharing `k`-ring of every triangle, as CSR (`#F` rows).
pub fn face_rings(mesh: &TriMesh, topo: &Topology, k: usize) -> Csr {
    all_rings(mesh.num_faces(), k, |g, push| {
        for &v in &mesh.triangles[g as usize] {
            topo.vertex_faces.row(v as usize).iter().for_each(|&h| push(h));
        }
    })
}

fn all_rings(n: usize, k: usize, neighbours: impl Fn(u32, &mut dyn FnMut(u32))) -> Csr {
    let mut stamp = vec![false; n];
    let mut out = Vec::new();
    let mut offsets = Vec::with_capacity(n + 1);
    let mut indices = Vec::new();
    offsets.push(0u32);
    for s in 0..n as u32 {
        out.clear();
        ring_bfs(s, k, &mut stamp, &mut out, &neighbours);
        out.sort_unstable();
        indices.extend_from_slice(&out);
        offsets.push(indices.len() as u32);
    }
    Csr { offsets, indices }
}

/// Breadth-first rings around `s`; `stamp` is all-false on entry and restored on exit so one
/// buffer serves every source.
fn ring_bfs(s: u32, k: usize, stamp: &mut [bool], out: &mut Vec<u32>, neighbours: impl Fn(u32, &mut dyn FnMut(u32))) {
    stamp[s as usize] = true;
    let mut frontier_start = 0;
    out.push(s);
    for _ in 0..k {
        let frontier_end = out.len();
        if frontier_start == frontier_end {
            break;
        }
        for i in frontier_start..frontier_end {
            let u = out[i];
            neighbours(u, &mut |w| {
                if !stamp[w as usize] {
                    stamp[w as usize] = true;
                    out.push(w);
                }
            });
        }
        frontier_start = frontier_end;
    }
    for &u in out.iter() {
        stamp[u as usize] = false;
    }
    out.swap_remove(0);
}
