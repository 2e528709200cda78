//! Adaptive interiors by edge collapse: away from the material interfaces the voxel-sized tets
//! of dual contouring are merged into larger ones, the allowed edge length growing with the
//! distance from the nearest interface up to `2^levels` times the initial edge length.
//!
//! By default only interior vertices (all tets around them of one material, not on the outer
//! boundary) are removed, so interfaces, triple lines and the outer boundary keep every vertex
//! and face: the materials' volumes and surfaces are exactly those of the mesh coarsened. An interior vertex
//! `u` is collapsed onto a neighbour `w` (to `w`'s position, or to the midpoint when `w` is
//! interior too — whichever leaves the better worst tet) only if
//! - every tet left around the merged vertex is positive and meets the quality [`Thresholds`],
//! - no new edge is longer than the size field allows at its midpoint,
//! - the link condition holds (no tet or face is duplicated: the mesh stays a manifold
//!   simplicial complex, conforming by construction).
//!
//! Collapses are chosen in rounds: candidates are evaluated in parallel on the current mesh,
//! then accepted greedily in vertex order while no accepted collapse writes a tet another one
//! reads (a few sub-rounds on the same mesh), so the result does not depend on the thread
//! count. What a vertex' search found is kept while nothing within two edges of it (all a
//! search reads) changes: a vertex without a collapse is not searched again, and one whose
//! collapse lost to a neighbour's offers the same collapse next round. This replaces the
//! thesis' octree cells with a graded unstructured interior; transitions are conforming
//! because nothing but collapses happen.
//!
//! With [`CoarsenParams::interface_size`] the interfaces are coarsened too: sheet vertices
//! collapse along their sheet and triple-line vertices along their line (junctions stay), under
//! the rules of [`crate::interface_collapse`] — no face changes type, link conditions on every
//! interface — and within a quadric error of the original surfaces; the allowed edge length
//! starts at `interface_size` on the interfaces and grows into the interiors. The materials'
//! volumes then drift a little and are restored by the volume correction of [`crate::improve`].
//!
//! Collapses stop where the tets they would leave are too flat. Between rounds the mesh may
//! therefore be relaxed ([`CoarsenParams::relaxations`]): vertices of tets of Joe–Liu below ½ are
//! relocated on the optimiser's objective — with interface coarsening, interface vertices too,
//! on their sheet or line and only within the quadric tolerance — and, with
//! [`CoarsenParams::swap_below`], edge removals and 2-3 swaps ([`crate::swap`]) reshape the tets
//! below it.

use crate::faces::{TET_FACES, classify_faces, vertex_stars};
use crate::guard::{Thresholds, badness};
use crate::interface_collapse::{SurfaceQuadrics, VertexSurface, keeps_interfaces};
use crate::optimise::{Freedom, OptimiseParams, relax_vertices};
use crate::swap::{SwapParams, swap_tets};
use crate::vertex_class::{VertexClass, classify_vertices, sheet_normals};
use geometry::vec3::{norm, sub};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::cell::OnceCell;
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
    /// Coarsen the interfaces too, to edges of about this many initial median edge lengths
    /// (None: interfaces, triple lines and the outer boundary keep every vertex).
    pub interface_size: Option<f64>,
    /// Largest root-mean-square distance of a merged interface vertex from the planes of the
    /// original faces merged into it, in initial median edge lengths.
    pub interface_tolerance: f64,
    /// Relaxations at most: when a round collapses less than half of what the round after the
    /// last relaxation did (or it would stop), relocate the vertices of the tets of Joe–Liu
    /// below ½ on the optimiser's objective ([`crate::optimise::relax_vertices`]; interface
    /// vertices only with `interface_size`, within `interface_tolerance`). Collapses
    /// stop where the tets they would leave miss the targets; better-shaped neighbours let more
    /// pass.
    pub relaxations: usize,
    /// With each relaxation, edge removals and 2-3 face swaps ([`crate::swap::swap_tets`])
    /// around the tets of Joe–Liu below this (0: none). They change neither vertices nor
    /// interfaces, and reshape the flat tets that stop collapses.
    pub swap_below: f64,
}

impl Default for CoarsenParams {
    fn default() -> Self {
        CoarsenParams {
            levels: 2,
            grading: 0.5,
            keep_layers: 2,
            rounds: 30,
            interface_size: None,
            interface_tolerance: 0.2,
            relaxations: 0,
            swap_below: 0.0,
        }
    }
}

impl CoarsenParams {
    /// Interfaces coarsened to edges of about `size` initial median edges within `tolerance`
    /// (RMS, same unit), every vertex eligible (no layers kept), interior edges growing by
    /// `grading × size` per hop from the interfaces up to 2^⌈log₂ 2·size⌉ (at least 8) median
    /// edges, ten relaxations each followed by swaps around the tets of Joe–Liu below ½ — what
    /// `tetmesh --coarsen` runs.
    pub fn interfaces(size: f64, tolerance: f64) -> Self {
        CoarsenParams {
            interface_size: Some(size),
            interface_tolerance: tolerance,
            keep_layers: 0,
            levels: ((2.0 * size).log2().ceil() as u32).max(3),
            rounds: 200,
            relaxations: 10,
            swap_below: 0.5,
            ..CoarsenParams::default()
        }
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
    /// Vertices moved by each relaxation.
    pub relaxed: Vec<usize>,
    /// Edge removals and face swaps with each relaxation.
    pub swapped: Vec<usize>,
    /// The initial median edge length (the unit of the sizes and the tolerance).
    pub median_edge: f64,
    /// Largest RMS distance of an interface vertex from the planes of the original faces merged
    /// into it, in initial median edge lengths (0 when the interfaces are kept).
    pub surface_error_max: f64,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Where the seconds went.
    pub phase_seconds: PhaseSeconds,
}

/// Wall-clock seconds of each phase of [`coarsen`].
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PhaseSeconds {
    /// Building the vertex stars and marking the searches near the last changes stale.
    pub stars: f64,
    /// Evaluating collapses and choosing non-overlapping ones.
    pub evaluate: f64,
    /// Applying them (renumbering the mesh).
    pub apply: f64,
    /// Relaxations.
    pub relax: f64,
    /// Swaps after the relaxations.
    pub swap: f64,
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
#[derive(Debug, Clone, Copy, PartialEq)]
struct Collapse {
    u: u32,
    w: u32,
    x: [f64; 3],
}

/// Whether collapsing `u` onto `w` keeps the complex: the link condition for the tets (faces
/// and vertices) and, with `surface`, the interface rules — unless `interior` (both vertices
/// interior, every face at them in exactly two tets: with the link condition so are the merged
/// vertex' faces, no surface face anywhere, so the rules hold). None of it depends on where the merged vertex goes, so it is found once
/// per edge.
#[allow(clippy::too_many_arguments)]
fn keeps_complex(
    mesh: &TetMesh,
    stars: &Csr,
    u: u32,
    w: u32,
    nu: &[u32],
    surface: bool,
    interior: bool,
    at_u: &OnceCell<VertexSurface>,
) -> bool {
    let su = stars.row(u as usize);
    let sw = stars.row(w as usize);
    // The merged vertex' new star: u's tets with u → w, and w's tets not on the edge. Every
    // face at w in it must be shared by at most two tets (the face part of the link condition;
    // a duplicated tet shows up here too).
    let mut faces: Vec<[u32; 3]> = Vec::with_capacity(3 * (su.len() + sw.len()));
    for &t in su.iter().chain(sw) {
        let c = mesh.cells[t as usize];
        let has_u = c.contains(&u);
        if has_u && c.contains(&w) {
            continue; // removed with the edge
        }
        let r = if has_u { c.map(|v| if v == u { w } else { v }) } else { c };
        for face in TET_FACES {
            let mut f = face.map(|i| r[i]);
            if f.contains(&w) {
                f.sort_unstable();
                faces.push(f);
            }
        }
    }
    // vertices of the tets around the edge uw (its link)
    let mut edge_link: Vec<u32> = Vec::new();
    for &t in su {
        let c = mesh.cells[t as usize];
        if c.contains(&w) {
            edge_link.extend(c.iter().copied().filter(|&v| v != u && v != w));
        }
    }
    if edge_link.is_empty() {
        return false;
    }
    edge_link.sort_unstable();
    edge_link.dedup();
    // link condition, vertex part: common neighbours of u and w are exactly the edge's link
    let nw = neighbours(mesh, sw, w);
    let mut common = 0;
    let (mut i, mut j) = (0, 0);
    while i < nu.len() && j < nw.len() {
        match nu[i].cmp(&nw[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if nu[i] != u && nu[i] != w {
                    if edge_link.binary_search(&nu[i]).is_err() {
                        return false;
                    }
                    common += 1;
                }
                i += 1;
                j += 1;
            }
        }
    }
    if common != edge_link.len() {
        return false;
    }
    faces.sort_unstable();
    if faces.windows(3).any(|f| f[0] == f[2]) {
        return false;
    }
    !surface || interior || keeps_interfaces(mesh, stars, at_u.get_or_init(|| VertexSurface::new(mesh, stars, u)), u, w)
}

/// What a vertex' last search for a collapse found.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Memo {
    /// Out of date (or never searched).
    Stale,
    /// This collapse, the best there is while nothing near changes.
    Found(Collapse),
    /// No collapse.
    Nothing,
}

/// The collapse of `u` onto `w` with the merged vertex at `x`: the worst badness of the tets it
/// leaves (0 = all inside the targets), or None when it breaks validity, the size field, (with
/// `surface`) the quadric tolerance, or `keeps` — the complex test of [`keeps_complex`],
/// evaluated at most once per edge through `kept`, after the cheaper geometric tests.
#[allow(clippy::too_many_arguments)]
fn evaluate(
    mesh: &TetMesh,
    stars: &Csr,
    u: u32,
    w: u32,
    x: [f64; 3],
    size: &dyn Fn(u32) -> f64,
    th: &Thresholds,
    surface: Option<(&SurfaceQuadrics, f64)>,
    kept: &mut Option<bool>,
    keeps: &dyn Fn() -> bool,
) -> Option<f64> {
    if let Some((quadrics, tol2)) = surface
        && quadrics.error(u, w, x) > tol2
    {
        return None;
    }
    let su = stars.row(u as usize);
    let sw = stars.row(w as usize);
    // every tet left that changes must meet the targets
    let moved_w = x != mesh.positions[w as usize];
    let pos = |v: u32| if v == u || v == w { x } else { mesh.positions[v as usize] };
    let mut worst = 0.0f64;
    for &t in su.iter().chain(sw) {
        let c = mesh.cells[t as usize];
        let (has_u, has_w) = (c.contains(&u), c.contains(&w));
        if has_u && has_w {
            continue; // removed with the edge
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
    // (checked after the quality, which rejects far more collapses and costs less)
    if !*kept.get_or_insert_with(keeps) {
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

/// Coarsens `mesh` (see the module docs): its interiors, and with
/// [`CoarsenParams::interface_size`] its interfaces too.
pub fn coarsen(mesh: &mut TetMesh, p: &CoarsenParams, th: &Thresholds, fix_boundary: bool) -> CoarsenStats {
    let start = std::time::Instant::now();
    let mut stats =
        CoarsenStats { tets_before: mesh.len(), vertices_before: mesh.positions.len(), ..Default::default() };
    let h0 = median_edge(mesh);
    let h_surface = h0 * p.interface_size.unwrap_or(1.0).max(1.0);
    let max_len = (h0 * 2f64.powi(p.levels as i32)).max(h_surface);
    let tol2 = (p.interface_tolerance * h0).powi(2);
    // The classes and the distance field are found once, on the input, and carried with the
    // vertices: neither the collapses allowed nor the swaps change a survivor's class; its hop
    // distance may shrink (collapses) or grow (edge removals), so the carried one is only an
    // estimate of the size field's distance.
    let (mut class, mut hops, mut quadrics, conforming) = {
        let stars = vertex_stars(mesh);
        let faces = classify_faces(mesh, &stars);
        let classes = classify_vertices(mesh, &stars, &faces, fix_boundary);
        let interior: Vec<bool> = classes.class.iter().map(|c| *c == VertexClass::Interior).collect();
        let hops = hops_from_interfaces(mesh, &stars, &interior);
        let quadrics = p.interface_size.map(|_| SurfaceQuadrics::new(mesh, &faces));
        (classes.class, hops, quadrics, faces.overshared == 0)
    };
    // What each vertex' last evaluation found, while nothing within two edges of it (all an
    // evaluation reads) has changed since: a vertex that found no collapse is not tried again,
    // and one whose collapse lost to a neighbour's offers it again without a new search.
    let mut memo = vec![Memo::Stale; mesh.positions.len()];
    let mut touched: Vec<u32> = Vec::new();
    // collapses of the first round after the last relaxation
    let mut since_relax: Option<usize> = None;
    let mut clock = std::time::Instant::now();
    let mut lap = |slot: &mut f64| {
        let now = std::time::Instant::now();
        *slot += (now - clock).as_secs_f64();
        clock = now;
    };
    let mut ph = PhaseSeconds::default();
    for round in 0..p.rounds {
        lap(&mut 0.0);
        let stars = vertex_stars(mesh);
        for &m in &touched {
            for &t in stars.row(m as usize) {
                for x in mesh.cells[t as usize] {
                    for &t2 in stars.row(x as usize) {
                        for y in mesh.cells[t2 as usize] {
                            memo[y as usize] = Memo::Stale;
                        }
                    }
                }
            }
        }
        lap(&mut ph.stars);
        let size = |v: u32| -> f64 {
            let d = hops[v as usize].min(1 << 20) as f64;
            (h_surface * (1.0 + p.grading * d)).min(max_len)
        };
        let movable = |v: u32| match class[v as usize] {
            VertexClass::Interior => hops[v as usize] >= p.keep_layers,
            VertexClass::Sheet(_) | VertexClass::Line(_) => quadrics.is_some(),
            VertexClass::Junction | VertexClass::Fixed => false,
        };
        let surface = quadrics.as_ref().map(|q| (q, tol2));
        // Collapses of one round must not interfere: each writes star(u) ∪ star(w) and reads
        // those and (at an interface) the stars of the edge's link vertices. Accepted in vertex
        // order while nothing one writes is read by another, in a few sub-rounds on the same
        // mesh, so the result does not depend on the thread count.
        let mut written = vec![false; mesh.cells.len()];
        let mut read = vec![false; mesh.cells.len()];
        let mut tried = vec![false; mesh.positions.len()];
        let mut accepted: Vec<Collapse> = Vec::new();
        let mut proposed = 0;
        // vertices of written tets: a collapse there would read what another writes
        let mut blocked = vec![false; mesh.positions.len()];
        for sub in 0..4u64 {
            for c in &accepted {
                for &t in stars.row(c.u as usize).iter().chain(stars.row(c.w as usize)) {
                    for v in mesh.cells[t as usize] {
                        blocked[v as usize] = true;
                    }
                }
            }
            let open =
                |v: u32| movable(v) && memo[v as usize] != Memo::Nothing && !tried[v as usize] && !blocked[v as usize];
            // Luby-style preselection: a vertex is tried only when its pseudo-random priority
            // beats every open neighbour's, so the tried vertices are spread out and most of
            // them can be accepted together.
            let priority = |v: u32| -> u64 {
                let mut z = (u64::from(v) << 24 | (round as u64) << 4 | sub).wrapping_add(0x9E37_79B9_7F4A_7C15);
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                z ^ (z >> 31)
            };
            let proposals: Vec<(u32, Option<Collapse>)> = (0..mesh.positions.len() as u32)
                .into_par_iter()
                .with_min_len(1 << 10)
                .filter_map(|u| {
                    if !open(u) {
                        return None;
                    }
                    let pu = priority(u);
                    let beaten = stars
                        .row(u as usize)
                        .iter()
                        .flat_map(|&t| mesh.cells[t as usize])
                        .any(|w| w != u && priority(w) > pu && open(w));
                    if beaten {
                        return None;
                    }
                    Some(match memo[u as usize] {
                        Memo::Found(c) => (u, Some(c)),
                        _ => (
                            u,
                            best_collapse(mesh, &stars, u, &class, conforming, quadrics.as_ref(), &size, th, surface),
                        ),
                    })
                })
                .collect();
            let before = accepted.len();
            for (u, c) in proposals {
                tried[u as usize] = true;
                let Some(c) = c else {
                    memo[u as usize] = Memo::Nothing;
                    continue;
                };
                memo[u as usize] = Memo::Found(c);
                proposed += 1;
                let writes: Vec<u32> = stars.row(c.u as usize).iter().chain(stars.row(c.w as usize)).copied().collect();
                let link_reads: Vec<u32> = if quadrics.is_some() {
                    stars
                        .row(c.u as usize)
                        .iter()
                        .map(|&t| mesh.cells[t as usize])
                        .filter(|cell| cell.contains(&c.w))
                        .flatten()
                        .filter(|&v| v != c.u && v != c.w)
                        .flat_map(|v| stars.row(v as usize).iter().copied())
                        .collect()
                } else {
                    Vec::new()
                };
                let clash = writes.iter().any(|&t| read[t as usize] || written[t as usize])
                    || link_reads.iter().any(|&t| written[t as usize]);
                if clash {
                    continue;
                }
                for &t in &writes {
                    written[t as usize] = true;
                    read[t as usize] = true;
                }
                for &t in &link_reads {
                    read[t as usize] = true;
                }
                accepted.push(c);
            }
            if (accepted.len() - before) * 20 < before.max(1) {
                break;
            }
        }
        stats.proposed.push(proposed);
        stats.collapses.push(accepted.len());
        let count = accepted.len();
        lap(&mut ph.evaluate);
        if count > 0 {
            touched = apply(mesh, &stars, &accepted, &mut hops, &mut class, &mut memo, quadrics.as_mut());
        }
        lap(&mut ph.apply);
        let reference = *since_relax.get_or_insert(count);
        let stalling = count * 1000 < mesh.positions.len();
        if (stalling || 2 * count < reference) && stats.relaxed.len() < p.relaxations {
            stats.relaxed.push(relax(mesh, th, fix_boundary, quadrics.as_ref().map(|q| (q, tol2))));
            lap(&mut ph.relax);
            if p.swap_below > 0.0 {
                let sp = SwapParams { below_joe_liu: p.swap_below, ..SwapParams::default() };
                let s = swap_tets(mesh, &sp, th);
                stats.swapped.push(s.edge_removals.iter().sum::<usize>() + s.face_swaps.iter().sum::<usize>());
            }
            lap(&mut ph.swap);
            memo.iter_mut().for_each(|m| *m = Memo::Stale);
            touched.clear();
            since_relax = None;
        } else if stalling {
            break;
        }
    }
    if let Some(q) = &quadrics {
        let worst = (0..mesh.positions.len() as u32)
            .into_par_iter()
            .map(|v| q.vertex_error(v, mesh.positions[v as usize]))
            .reduce(|| 0.0, f64::max);
        stats.surface_error_max = worst.sqrt() / h0;
    }
    stats.phase_seconds = ph;
    stats.median_edge = h0;
    stats.tets_after = mesh.len();
    stats.vertices_after = mesh.positions.len();
    stats.seconds = start.elapsed().as_secs_f64();
    stats
}

/// The vertices sharing a tet of `star` with `me`, sorted.
fn neighbours(mesh: &TetMesh, star: &[u32], me: u32) -> Vec<u32> {
    let mut v: Vec<u32> = star.iter().flat_map(|&t| mesh.cells[t as usize]).filter(|&v| v != me).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The best collapse of `u` onto one of its nearest neighbours (a surface vertex only along its
/// surface), or None.
#[allow(clippy::too_many_arguments)]
fn best_collapse(
    mesh: &TetMesh,
    stars: &Csr,
    u: u32,
    class: &[VertexClass],
    conforming: bool,
    quadrics: Option<&SurfaceQuadrics>,
    size: &dyn Fn(u32) -> f64,
    th: &Thresholds,
    surface: Option<(&SurfaceQuadrics, f64)>,
) -> Option<Collapse> {
    let cu = class[u as usize];
    let on_surface = cu != VertexClass::Interior;
    let x = mesh.positions[u as usize];
    let nu = neighbours(mesh, stars.row(u as usize), u);
    let mut nb: Vec<(f64, u32)> = nu
        .iter()
        .filter(|&&w| !(on_surface && class[w as usize] == VertexClass::Interior))
        .map(|&w| (norm(sub(mesh.positions[w as usize], x)), w))
        .collect();
    nb.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(f64, Collapse)> = None;
    let at_u = OnceCell::new();
    for &(len, w) in nb.iter().take(if on_surface { 6 } else { 4 }) {
        if len > 0.5 * (size(u) + size(w)) {
            break;
        }
        let y = mesh.positions[w as usize];
        let mut sites = vec![y];
        if class[w as usize] == cu {
            let s = match quadrics {
                Some(q) if on_surface => q.best_on_segment(u, w, x, y),
                _ => std::array::from_fn(|k| 0.5 * (x[k] + y[k])),
            };
            // (the segment's end: the same evaluation again, and a tie never replaces)
            if s != y {
                sites.push(s);
            }
        }
        let mut kept = None;
        // (an interior vertex has no face of one tet; with `conforming` none of three or more)
        let interior = conforming && !on_surface && class[w as usize] == VertexClass::Interior;
        let keeps = || keeps_complex(mesh, stars, u, w, &nu, surface.is_some(), interior, &at_u);
        for s in sites {
            if let Some(score) = evaluate(mesh, stars, u, w, s, size, th, surface, &mut kept, &keeps)
                && best.as_ref().is_none_or(|b| score < b.0)
            {
                best = Some((score, Collapse { u, w, x: s }));
            }
        }
    }
    best.map(|b| b.1)
}

/// Applies independent collapses, drops the removed tets and vertices and renumbers (keeping the
/// order of the survivors), carrying the per-vertex data along; returns the merged vertices'
/// new numbers.
fn apply(
    mesh: &mut TetMesh,
    stars: &Csr,
    accepted: &[Collapse],
    hops: &mut Vec<u32>,
    class: &mut Vec<VertexClass>,
    memo: &mut Vec<Memo>,
    mut quadrics: Option<&mut SurfaceQuadrics>,
) -> Vec<u32> {
    let n = mesh.positions.len();
    let mut target: Vec<u32> = (0..n as u32).collect();
    let mut dead_tet = vec![false; mesh.cells.len()];
    for c in accepted {
        target[c.u as usize] = c.w;
        if let Some(q) = quadrics.as_deref_mut() {
            q.merge(c.u, c.w);
        }
        mesh.positions[c.w as usize] = c.x;
        for &t in stars.row(c.u as usize) {
            if mesh.cells[t as usize].contains(&c.w) {
                dead_tet[t as usize] = true;
                // (their vertices are next to the merged one and marked stale next round; a
                // vertex left without tets would not be)
                for v in mesh.cells[t as usize] {
                    memo[v as usize] = Memo::Stale;
                }
            }
        }
    }
    let mut renumber = vec![u32::MAX; n];
    let mut positions = Vec::with_capacity(n - accepted.len());
    let mut new_hops = Vec::with_capacity(n - accepted.len());
    let mut new_class = Vec::with_capacity(n - accepted.len());
    let mut new_memo = Vec::with_capacity(n - accepted.len());
    for v in 0..n {
        if target[v] == v as u32 {
            renumber[v] = positions.len() as u32;
            positions.push(mesh.positions[v]);
            new_hops.push(hops[v]);
            new_class.push(class[v]);
            new_memo.push(memo[v]);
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
    if let Some(q) = quadrics {
        let keep: Vec<bool> = (0..n).map(|v| target[v] == v as u32).collect();
        q.retain(&keep);
    }
    mesh.positions = positions;
    mesh.cells = cells;
    mesh.labels = labels;
    *hops = new_hops;
    *class = new_class;
    // a remembered collapse in the new numbering (one next to a change is stale next round anyway)
    for m in &mut new_memo {
        if let Memo::Found(c) = m {
            let w = target[c.w as usize];
            *m = if target[c.u as usize] == c.u && w == c.w {
                Memo::Found(Collapse { u: renumber[c.u as usize], w: renumber[w as usize], x: c.x })
            } else {
                Memo::Stale
            };
        }
    }
    *memo = new_memo;
    accepted.iter().map(|c| renumber[c.w as usize]).collect()
}

/// One relaxation (see [`CoarsenParams::relaxations`]); returns the vertices moved. With
/// `surface` (the quadrics and the squared tolerance) sheet and line vertices move too, on
/// their sheet or line, as far as their quadric error stays within the tolerance; without,
/// they stay.
fn relax(mesh: &mut TetMesh, th: &Thresholds, fix_boundary: bool, surface: Option<(&SurfaceQuadrics, f64)>) -> usize {
    let stars = vertex_stars(mesh);
    let faces = classify_faces(mesh, &stars);
    let mut classes = classify_vertices(mesh, &stars, &faces, fix_boundary);
    if surface.is_none() {
        for c in &mut classes.class {
            if *c != VertexClass::Interior {
                *c = VertexClass::Junction;
            }
        }
    }
    let normals = sheet_normals(mesh, &faces, &classes);
    let all: Vec<u32> = (0..mesh.cells.len() as u32).collect();
    let p = OptimiseParams { passes: 1, evaluations: 40, ..OptimiseParams::default() };
    // (an interior vertex has no planes: its error is 0, so one test covers every class)
    let allowed = |v: u32, x: [f64; 3]| surface.is_none_or(|(q, tol2)| q.vertex_error(v, x) <= tol2);
    relax_vertices(mesh, &stars, &classes, &normals, th, &p, Freedom::OnInterfaces, &all, &allowed).0.moved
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
