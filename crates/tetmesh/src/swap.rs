//! Topological improvement (thesis 7.3): face swapping (2-3) and edge removal (n → 2n − 4, which
//! for n = 3 is the 3-2 swap), within one material, around the tets that are worst.
//!
//! - **Edge removal**: an edge inside a material (its ring of n ≤ 7 tets closed and of one
//!   label) is removed; the ring polygon r₀…r_{n−1} is triangulated so that the worst of the
//!   new tets (a, r_i, r_k, r_j) and (b, r_j, r_k, r_i) is best (dynamic programming over the
//!   sub-polygons, Shewchuk's "Two discrete optimization algorithms for the topological
//!   improvement of tetrahedral meshes").
//! - **2-3 face swap**: a face inside a material, shared by tets with apexes d and e, is replaced
//!   by the three tets around the new edge de.
//!
//! An operation is kept only if the worst new tet is better than the worst tet it replaces (by
//! the targets' [`badness`], then by Joe–Liu), it leaves no more poor tets (Joe–Liu < 0.3) than
//! it removes, and it creates no edge that exists already (which
//! would make the complex non-manifold). Operations are found in parallel and accepted greedily
//! in tet order when they touch disjoint vertex sets, so the result does not depend on the
//! thread count; new tets inherit the material and the orientation follows from the ring's
//! winding, never from a sign test. Vertices never move, so interfaces and volumes are exact.

use crate::faces::vertex_stars;
use crate::guard::{Thresholds, badness};
use geometry::quality::tet_joe_liu;
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Parameters of [`swap_tets`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SwapParams {
    /// Tets with a Joe–Liu below this (or missing the targets) are the ones worked on; by
    /// default only the tets missing the targets.
    pub below_joe_liu: f64,
    /// Largest ring size for edge removal.
    pub max_ring: usize,
    /// Rounds at most.
    pub rounds: usize,
}

impl Default for SwapParams {
    fn default() -> Self {
        SwapParams { below_joe_liu: 0.0, max_ring: 7, rounds: 3 }
    }
}

/// What [`swap_tets`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SwapStats {
    /// Edge removals (3-2 swaps included) per round.
    pub edge_removals: Vec<usize>,
    /// 2-3 face swaps per round.
    pub face_swaps: Vec<usize>,
    /// Tets before and after.
    pub tets_before: usize,
    /// Tets after.
    pub tets_after: usize,
}

/// How good a tet is, one number: minus its badness when it misses the targets, else its
/// Joe–Liu parameter (so any tet inside the targets beats any outside).
fn goodness(x: &[[f64; 3]; 4], th: &Thresholds) -> f64 {
    let b = badness(x, th);
    if b > 0.0 { -b } else { tet_joe_liu(x) }
}

/// Goodness below which a tet counts as poor: an operation may not leave more poor tets than it
/// replaced, so lifting the worst never spreads mediocre tets.
const POOR: f64 = 0.3;

fn poor_count(tets: &[[[f64; 3]; 4]], th: &Thresholds) -> usize {
    tets.iter().filter(|x| goodness(x, th) < POOR).count()
}

fn tets_of_edge(stars: &Csr, mesh: &TetMesh, a: u32, b: u32) -> Vec<u32> {
    stars.row(a as usize).iter().copied().filter(|&t| mesh.cells[t as usize].contains(&b)).collect()
}

fn adjacent(stars: &Csr, mesh: &TetMesh, a: u32, b: u32) -> bool {
    stars.row(a as usize).iter().any(|&t| mesh.cells[t as usize].contains(&b))
}

/// Parity of the permutation taking `c` to `p` (same four vertices): true when odd.
fn odd(c: [u32; 4], p: [u32; 4]) -> bool {
    let mut idx = p.map(|v| c.iter().position(|&w| w == v).unwrap_or(0));
    let mut odd = false;
    for i in 0..4 {
        for j in 0..3 - i {
            if idx[j] > idx[j + 1] {
                idx.swap(j, j + 1);
                odd = !odd;
            }
        }
    }
    odd
}

/// A replacement: tets removed, tets added (label of the removed ones).
struct Op {
    removed: Vec<u32>,
    added: Vec<[u32; 4]>,
    label: i32,
    vertices: Vec<u32>,
    edge_removal: bool,
}

/// Edge removal of (a, b), if it improves.
fn remove_edge(mesh: &TetMesh, stars: &Csr, a: u32, b: u32, p: &SwapParams, th: &Thresholds) -> Option<Op> {
    let ring_tets = tets_of_edge(stars, mesh, a, b);
    let n = ring_tets.len();
    if !(3..=p.max_ring).contains(&n) {
        return None;
    }
    let label = mesh.labels[ring_tets[0] as usize];
    if ring_tets.iter().any(|&t| mesh.labels[t as usize] != label) {
        return None;
    }
    // ring edges (x → y) with (a, b, x, y) positive
    let mut next: Vec<(u32, u32)> = ring_tets
        .iter()
        .map(|&t| {
            let c = mesh.cells[t as usize];
            let mut o = c.iter().copied().filter(|&v| v != a && v != b);
            let (x, y) = (o.next().unwrap_or(a), o.next().unwrap_or(a));
            if odd(c, [a, b, x, y]) { (y, x) } else { (x, y) }
        })
        .collect();
    next.sort_unstable();
    let mut ring = vec![next[0].0];
    for _ in 1..n {
        let last = *ring.last()?;
        let i = next.binary_search_by(|e| e.0.cmp(&last)).ok()?;
        ring.push(next[i].1);
    }
    let last = *ring.last()?;
    let i = next.binary_search_by(|e| e.0.cmp(&last)).ok()?;
    if next[i].1 != ring[0] {
        return None; // not a closed ring: the edge is on the boundary
    }
    {
        let mut r = ring.clone();
        r.sort_unstable();
        if r.windows(2).any(|w| w[0] == w[1]) {
            return None;
        }
    }
    let old = ring_tets.iter().map(|&t| goodness(&mesh.corners(t as usize), th)).fold(f64::INFINITY, f64::min);
    let pos = |v: u32| mesh.positions[v as usize];
    // q[i][j][k]: the two tets of ring triangle (i < k < j); −∞ when a new diagonal exists already
    let is_diag = |i: usize, j: usize| j - i > 1 && !(i == 0 && j == n - 1);
    let ok_diag = |i: usize, j: usize| !is_diag(i, j) || !adjacent(stars, mesh, ring[i], ring[j]);
    let tri = |i: usize, k: usize, j: usize| -> f64 {
        if !ok_diag(i, k) || !ok_diag(k, j) || !ok_diag(i, j) {
            return f64::NEG_INFINITY;
        }
        let (ri, rk, rj) = (ring[i], ring[k], ring[j]);
        let ta = [pos(a), pos(ri), pos(rk), pos(rj)];
        let tb = [pos(b), pos(rj), pos(rk), pos(ri)];
        goodness(&ta, th).min(goodness(&tb, th))
    };
    // best[i][j]: best worst-goodness triangulating ring[i..=j]
    let mut best = vec![vec![f64::INFINITY; n]; n];
    let mut split = vec![vec![0usize; n]; n];
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            let mut bv = f64::NEG_INFINITY;
            for k in i + 1..j {
                let l = if k - i >= 2 { best[i][k] } else { f64::INFINITY };
                let r = if j - k >= 2 { best[k][j] } else { f64::INFINITY };
                let v = tri(i, k, j).min(l).min(r);
                if v > bv {
                    bv = v;
                    split[i][j] = k;
                }
            }
            best[i][j] = bv;
        }
    }
    let new = best[0][n - 1];
    if !(new > old + 1e-9) || new == f64::NEG_INFINITY || new < -1e6 {
        return None;
    }
    let mut added = Vec::new();
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j - i < 2 {
            continue;
        }
        let k = split[i][j];
        added.push([a, ring[i], ring[k], ring[j]]);
        added.push([b, ring[j], ring[k], ring[i]]);
        stack.push((i, k));
        stack.push((k, j));
    }
    let old_tets: Vec<[[f64; 3]; 4]> = ring_tets.iter().map(|&t| mesh.corners(t as usize)).collect();
    let new_tets: Vec<[[f64; 3]; 4]> = added.iter().map(|c| c.map(pos)).collect();
    if poor_count(&new_tets, th) > poor_count(&old_tets, th) {
        return None;
    }
    let mut vertices = ring.clone();
    vertices.extend([a, b]);
    Some(Op { removed: ring_tets, added, label, vertices, edge_removal: true })
}

/// 2-3 swap of face `f` (local face index) of tet `t`, if it improves.
fn swap_face(mesh: &TetMesh, stars: &Csr, t: u32, f: usize, th: &Thresholds) -> Option<Op> {
    let c = mesh.cells[t as usize];
    let d = c[3 - f];
    let face: Vec<u32> = c.iter().copied().filter(|&v| v != d).collect();
    let (p0, p1, p2) = (face[0], face[1], face[2]);
    let other = stars
        .row(p0 as usize)
        .iter()
        .copied()
        .find(|&u| u != t && mesh.cells[u as usize].contains(&p1) && mesh.cells[u as usize].contains(&p2))?;
    let label = mesh.labels[t as usize];
    if mesh.labels[other as usize] != label {
        return None;
    }
    let e = mesh.cells[other as usize].iter().copied().find(|&v| v != p0 && v != p1 && v != p2)?;
    if adjacent(stars, mesh, d, e) {
        return None;
    }
    // ring (p, q, r) with (d, p, q, r) an even permutation of t
    let (p, q, r) = if odd(c, [d, p0, p1, p2]) { (p0, p2, p1) } else { (p0, p1, p2) };
    let added = vec![[d, e, p, q], [d, e, q, r], [d, e, r, p]];
    let old = goodness(&mesh.corners(t as usize), th).min(goodness(&mesh.corners(other as usize), th));
    let new = added.iter().map(|n| goodness(&n.map(|v| mesh.positions[v as usize]), th)).fold(f64::INFINITY, f64::min);
    if !(new > old + 1e-9) || new < -1e6 {
        return None;
    }
    let old_tets = [mesh.corners(t as usize), mesh.corners(other as usize)];
    let new_tets: Vec<[[f64; 3]; 4]> = added.iter().map(|c| c.map(|v| mesh.positions[v as usize])).collect();
    if poor_count(&new_tets, th) > poor_count(&old_tets, th) {
        return None;
    }
    Some(Op {
        removed: vec![t.min(other), t.max(other)],
        added,
        label,
        vertices: vec![d, e, p, q, r],
        edge_removal: false,
    })
}

/// Edge removals and 2-3 swaps around the poor tets of `mesh` (see the module docs).
pub fn swap_tets(mesh: &mut TetMesh, p: &SwapParams, th: &Thresholds) -> SwapStats {
    let mut stats = SwapStats { tets_before: mesh.len(), ..Default::default() };
    for _ in 0..p.rounds {
        let stars = vertex_stars(mesh);
        let poor: Vec<u32> = (0..mesh.len() as u32)
            .into_par_iter()
            .with_min_len(1 << 12)
            .filter(|&t| {
                let x = mesh.corners(t as usize);
                badness(&x, th) > 0.0 || tet_joe_liu(&x) < p.below_joe_liu
            })
            .collect();
        let m = &*mesh;
        let ops: Vec<Option<Op>> = poor
            .par_iter()
            .map(|&t| {
                let c = m.cells[t as usize];
                let mut best: Option<(f64, Op)> = None;
                let mut consider = |op: Option<Op>| {
                    if let Some(op) = op {
                        let g = op
                            .added
                            .iter()
                            .map(|n| goodness(&n.map(|v| m.positions[v as usize]), th))
                            .fold(f64::INFINITY, f64::min);
                        if best.as_ref().is_none_or(|b| g > b.0) {
                            best = Some((g, op));
                        }
                    }
                };
                for i in 0..4 {
                    for j in i + 1..4 {
                        consider(remove_edge(m, &stars, c[i], c[j], p, th));
                    }
                }
                for f in 0..4 {
                    consider(swap_face(m, &stars, t, f, th));
                }
                best.map(|b| b.1)
            })
            .collect();
        let mut locked = vec![false; mesh.positions.len()];
        let mut dead = vec![false; mesh.len()];
        let (mut removals, mut swaps) = (0, 0);
        let mut added: Vec<([u32; 4], i32)> = Vec::new();
        for op in ops.into_iter().flatten() {
            if op.vertices.iter().any(|&v| locked[v as usize]) || op.removed.iter().any(|&t| dead[t as usize]) {
                continue;
            }
            // An op only reads adjacency among its own vertices and only changes tets made of
            // them: ops on disjoint vertex sets cannot see each other.
            for &v in &op.vertices {
                locked[v as usize] = true;
            }
            for &t in &op.removed {
                dead[t as usize] = true;
            }
            if op.edge_removal {
                removals += 1;
            } else {
                swaps += 1;
            }
            added.extend(op.added.iter().map(|&n| (n, op.label)));
        }
        stats.edge_removals.push(removals);
        stats.face_swaps.push(swaps);
        if added.is_empty() {
            break;
        }
        let last = (removals + swaps) * 100_000 < mesh.len();
        let mut cells = Vec::with_capacity(mesh.len() + added.len());
        let mut labels = Vec::with_capacity(mesh.len() + added.len());
        for (t, c) in mesh.cells.iter().enumerate() {
            if !dead[t] {
                cells.push(*c);
                labels.push(mesh.labels[t]);
            }
        }
        for (c, l) in added {
            cells.push(c);
            labels.push(l);
        }
        mesh.cells = cells;
        mesh.labels = labels;
        if last {
            break; // too few to pay for another round's stars
        }
    }
    stats.tets_after = mesh.len();
    stats
}
