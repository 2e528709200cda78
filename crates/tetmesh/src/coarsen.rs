//! Adaptive interiors by edge collapse: away from the material interfaces the voxel-sized tets
//! of dual contouring are merged into larger ones, the allowed edge length growing with the
//! distance from the nearest interface up to `2^levels` times the initial edge length.
//!
//! Only interior vertices (all tets around them of one material, not on the outer boundary) are
//! removed, so interfaces, triple lines and the outer boundary keep every vertex and face: the
//! materials' volumes and surfaces are exactly those of the mesh coarsened. An interior vertex
//! `u` is collapsed onto a neighbour `w` (to `w`'s position, or to the midpoint when `w` is
//! interior too — whichever leaves the better worst tet) only if
//! - every tet left around the merged vertex is positive and meets the quality [`Thresholds`],
//! - no new edge is longer than the size field allows at its midpoint,
//! - the link condition holds (no tet or face is duplicated: the mesh stays a manifold
//!   simplicial complex, conforming by construction).
//!
//! Collapses are chosen in rounds: candidates are evaluated in parallel on the current mesh,
//! then accepted greedily in vertex order when their neighbourhoods do not touch, so the result
//! does not depend on the thread count. This replaces the thesis' octree cells with a graded
//! unstructured interior; transitions are conforming because nothing but collapses happen.

use crate::faces::{classify_faces, vertex_stars};
use crate::guard::{Thresholds, badness};
use crate::vertex_class::{VertexClass, classify_vertices};
use geometry::vec3::{norm, sub};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Parameters of [`coarsen`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CoarsenParams {
    /// Largest edge = `2^levels` × the initial median edge length.
    pub levels: u32,
    /// Growth of the allowed edge length per initial edge length of distance from the nearest
    /// interface (a gradation of 0.5 doubles the size every two edge lengths).
    pub grading: f64,
    /// Interior vertices closer than this many edges (hops) to an interface are kept, so every
    /// interface has a layer of unchanged tets on each side.
    pub keep_layers: u32,
    /// Rounds at most.
    pub rounds: usize,
}

impl Default for CoarsenParams {
    fn default() -> Self {
        CoarsenParams { levels: 2, grading: 0.5, keep_layers: 2, rounds: 30 }
    }
}

/// What [`coarsen`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CoarsenStats {
    /// Tets before.
    pub tets_before: usize,
    /// Tets after.
    pub tets_after: usize,
    /// Vertices before.
    pub vertices_before: usize,
    /// Vertices after.
    pub vertices_after: usize,
    /// Collapses per round.
    pub collapses: Vec<usize>,
    /// Valid collapses found per round (before choosing non-overlapping ones).
    pub proposed: Vec<usize>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Hop distance of every vertex from the nearest non-interior vertex (multi-source BFS over the
/// edges of the stars).
fn hops_from_interfaces(mesh: &TetMesh, stars: &Csr, interior: &[bool]) -> Vec<u32> {
    let n = mesh.positions.len();
    let mut d = vec![u32::MAX; n];
    let mut queue = VecDeque::new();
    for v in 0..n {
        if !interior[v] {
            d[v] = 0;
            queue.push_back(v as u32);
        }
    }
    while let Some(v) = queue.pop_front() {
        let dv = d[v as usize];
        for &t in stars.row(v as usize) {
            for w in mesh.cells[t as usize] {
                if d[w as usize] == u32::MAX {
                    d[w as usize] = dv + 1;
                    queue.push_back(w);
                }
            }
        }
    }
    d
}

/// A proposed collapse: remove `u`, merge it into `w`, the merged vertex at `x`.
#[derive(Debug, Clone, Copy)]
struct Collapse {
    u: u32,
    w: u32,
    x: [f64; 3],
}

/// The collapse of `u` onto `w` with the merged vertex at `x`: the worst badness of the tets it
/// leaves (0 = all inside the targets), or None when it breaks validity, the link condition or
/// the size field.
#[allow(clippy::too_many_arguments)]
fn evaluate(
    mesh: &TetMesh,
    stars: &Csr,
    u: u32,
    w: u32,
    x: [f64; 3],
    size: &dyn Fn(u32) -> f64,
    th: &Thresholds,
) -> Option<f64> {
    let su = stars.row(u as usize);
    let sw = stars.row(w as usize);
    // vertices of the tets around the edge uw (its link)
    let mut edge_link: Vec<u32> = Vec::new();
    for &t in su {
        let c = mesh.cells[t as usize];
        if c.contains(&w) {
            edge_link.extend(c.iter().copied().filter(|&v| v != u && v != w));
        }
    }
    if edge_link.is_empty() {
        return None;
    }
    edge_link.sort_unstable();
    edge_link.dedup();
    // link condition, vertex part: common neighbours of u and w are exactly the edge's link
    let neighbours = |s: &[u32], me: u32| -> Vec<u32> {
        let mut v: Vec<u32> = s.iter().flat_map(|&t| mesh.cells[t as usize]).filter(|&v| v != me).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (nu, nw) = (neighbours(su, u), neighbours(sw, w));
    let mut common = 0;
    let (mut i, mut j) = (0, 0);
    while i < nu.len() && j < nw.len() {
        match nu[i].cmp(&nw[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if nu[i] != u && nu[i] != w {
                    if edge_link.binary_search(&nu[i]).is_err() {
                        return None;
                    }
                    common += 1;
                }
                i += 1;
                j += 1;
            }
        }
    }
    if common != edge_link.len() {
        return None;
    }
    // The merged vertex' new star: u's tets with u → w, and w's tets not on the edge. Every
    // face at w in it must be shared by at most two tets (the face part of the link condition;
    // a duplicated tet shows up here too), and every tet must meet the targets.
    let moved_w = x != mesh.positions[w as usize];
    let pos = |v: u32| if v == u || v == w { x } else { mesh.positions[v as usize] };
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut worst = 0.0f64;
    for &t in su.iter().chain(sw) {
        let c = mesh.cells[t as usize];
        let (has_u, has_w) = (c.contains(&u), c.contains(&w));
        if has_u && has_w {
            continue; // removed with the edge
        }
        let r = if has_u { c.map(|v| if v == u { w } else { v }) } else { c };
        for k in 0..4 {
            if r[k] != w {
                let mut f = [0u32; 3];
                let mut m = 0;
                for (i, &v) in r.iter().enumerate() {
                    if i != k {
                        f[m] = v;
                        m += 1;
                    }
                }
                f.sort_unstable();
                faces.push(f);
            }
        }
        if !has_u && !moved_w {
            continue; // unchanged
        }
        let b = badness(&c.map(pos), th);
        if b > 0.0 {
            return None;
        }
        worst = worst.max(b);
        // new or moved edges from the merged vertex within the size field
        for v in c {
            if v != u && v != w {
                let len = norm(sub(mesh.positions[v as usize], x));
                if len > 0.5 * (size(w) + size(v)) {
                    return None;
                }
            }
        }
    }
    faces.sort_unstable();
    if faces.windows(3).any(|f| f[0] == f[2]) {
        return None;
    }
    // tie-break towards well-shaped results: the smallest Joe–Liu left
    let min_q = su
        .iter()
        .chain(sw)
        .filter(|&&t| {
            let c = mesh.cells[t as usize];
            !(c.contains(&u) && c.contains(&w))
        })
        .map(|&t| geometry::quality::tet_joe_liu(&mesh.cells[t as usize].map(pos)))
        .fold(f64::INFINITY, f64::min);
    Some(worst - min_q)
}

/// Coarsens the interior of `mesh` (see the module docs); `h0`: the reference edge length
/// (None: the median edge length of the mesh).
pub fn coarsen(mesh: &mut TetMesh, p: &CoarsenParams, th: &Thresholds, fix_boundary: bool) -> CoarsenStats {
    let start = std::time::Instant::now();
    let mut stats =
        CoarsenStats { tets_before: mesh.len(), vertices_before: mesh.positions.len(), ..Default::default() };
    let h0 = median_edge(mesh);
    let max_len = h0 * 2f64.powi(p.levels as i32);
    // The classes and the distance field are found once, on the input, and carried with the
    // vertices: removing interior vertices changes neither for the others.
    let (mut class, mut hops) = {
        let stars = vertex_stars(mesh);
        let faces = classify_faces(mesh, &stars);
        let classes = classify_vertices(mesh, &stars, &faces, fix_boundary);
        let interior: Vec<bool> = classes.class.iter().map(|c| *c == VertexClass::Interior).collect();
        let hops = hops_from_interfaces(mesh, &stars, &interior);
        (interior, hops)
    };
    for round in 0..p.rounds {
        let stars = vertex_stars(mesh);
        let size = |v: u32| -> f64 {
            let d = hops[v as usize].min(1 << 20) as f64;
            (h0 * (1.0 + p.grading * d)).min(max_len)
        };
        let eligible = |v: u32| class[v as usize] && hops[v as usize] >= p.keep_layers;
        // Luby-style preselection: a vertex is tried only when its pseudo-random priority beats
        // every eligible neighbour's, so the tried vertices are spread out and most of them can
        // be accepted together.
        let priority = |v: u32| -> u64 {
            let mut z = (u64::from(v) << 16 | round as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let proposals: Vec<Option<Collapse>> = (0..mesh.positions.len() as u32)
            .into_par_iter()
            .with_min_len(1 << 10)
            .map(|u| {
                if !eligible(u) {
                    return None;
                }
                let pu = priority(u);
                let beaten = stars
                    .row(u as usize)
                    .iter()
                    .flat_map(|&t| mesh.cells[t as usize])
                    .any(|w| w != u && eligible(w) && priority(w) > pu);
                if beaten {
                    return None;
                }
                let x = mesh.positions[u as usize];
                let mut nb: Vec<(f64, u32)> = stars
                    .row(u as usize)
                    .iter()
                    .flat_map(|&t| mesh.cells[t as usize])
                    .filter(|&w| w != u)
                    .map(|w| (norm(sub(mesh.positions[w as usize], x)), w))
                    .collect();
                nb.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                nb.dedup_by_key(|e| e.1);
                nb.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                let mut best: Option<(f64, Collapse)> = None;
                for &(len, w) in nb.iter().take(4) {
                    if len > 0.5 * (size(u) + size(w)) {
                        break;
                    }
                    let mut sites = vec![mesh.positions[w as usize]];
                    if class[w as usize] {
                        let y = mesh.positions[w as usize];
                        sites.push(std::array::from_fn(|k| 0.5 * (x[k] + y[k])));
                    }
                    for s in sites {
                        if let Some(score) = evaluate(mesh, &stars, u, w, s, &size, th)
                            && best.as_ref().is_none_or(|b| score < b.0)
                        {
                            best = Some((score, Collapse { u, w, x: s }));
                        }
                    }
                }
                best.map(|b| b.1)
            })
            .collect();
        // Greedy independent set in vertex order: no two accepted collapses share a tet of
        // star(u) ∪ star(w) — a collapse reads and writes only those tets (and the positions of
        // their vertices, which another collapse could only change through a shared tet).
        let mut locked = vec![false; mesh.cells.len()];
        let mut accepted: Vec<Collapse> = Vec::new();
        let mut proposed = 0;
        for c in proposals.into_iter().flatten() {
            proposed += 1;
            let region = || stars.row(c.u as usize).iter().chain(stars.row(c.w as usize));
            if region().any(|&t| locked[t as usize]) {
                continue;
            }
            for &t in region() {
                locked[t as usize] = true;
            }
            accepted.push(c);
        }
        stats.proposed.push(proposed);
        stats.collapses.push(accepted.len());
        if accepted.is_empty() {
            break;
        }
        apply(mesh, &stars, &accepted, &mut hops, &mut class);
        if accepted.len() * 1000 < mesh.positions.len() {
            break;
        }
    }
    stats.tets_after = mesh.len();
    stats.vertices_after = mesh.positions.len();
    stats.seconds = start.elapsed().as_secs_f64();
    stats
}

/// Applies independent collapses, drops the removed tets and vertices and renumbers (keeping the
/// order of the survivors), carrying `hops` along.
fn apply(mesh: &mut TetMesh, stars: &Csr, accepted: &[Collapse], hops: &mut Vec<u32>, class: &mut Vec<bool>) {
    let n = mesh.positions.len();
    let mut target: Vec<u32> = (0..n as u32).collect();
    let mut dead_tet = vec![false; mesh.cells.len()];
    for c in accepted {
        target[c.u as usize] = c.w;
        mesh.positions[c.w as usize] = c.x;
        for &t in stars.row(c.u as usize) {
            if mesh.cells[t as usize].contains(&c.w) {
                dead_tet[t as usize] = true;
            }
        }
    }
    let mut renumber = vec![u32::MAX; n];
    let mut positions = Vec::with_capacity(n - accepted.len());
    let mut new_hops = Vec::with_capacity(n - accepted.len());
    let mut new_class = Vec::with_capacity(n - accepted.len());
    for v in 0..n {
        if target[v] == v as u32 {
            renumber[v] = positions.len() as u32;
            positions.push(mesh.positions[v]);
            new_hops.push(hops[v]);
            new_class.push(class[v]);
        }
    }
    let mut cells = Vec::with_capacity(mesh.cells.len());
    let mut labels = Vec::with_capacity(mesh.cells.len());
    for (t, c) in mesh.cells.iter().enumerate() {
        if !dead_tet[t] {
            cells.push(c.map(|v| renumber[target[v as usize] as usize]));
            labels.push(mesh.labels[t]);
        }
    }
    mesh.positions = positions;
    mesh.cells = cells;
    mesh.labels = labels;
    *hops = new_hops;
    *class = new_class;
}

/// Median edge length over the tets' six edges (sampled every 64th tet on big meshes).
fn median_edge(mesh: &TetMesh) -> f64 {
    let step = if mesh.len() > 1 << 16 { 64 } else { 1 };
    let mut lens: Vec<f64> = Vec::new();
    for t in (0..mesh.len()).step_by(step) {
        let x = mesh.corners(t);
        for i in 0..4 {
            for j in i + 1..4 {
                lens.push(norm(sub(x[j], x[i])));
            }
        }
    }
    if lens.is_empty() {
        return 1.0;
    }
    let mid = lens.len() / 2;
    lens.select_nth_unstable_by(mid, f64::total_cmp);
    lens[mid]
}
