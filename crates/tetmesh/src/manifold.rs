//! Manifold material surfaces: where voxels of one material touch another of the same material
//! only along an edge or at a corner (the ambiguous configurations the thesis resolves with a
//! trilinear test before dualising), dual contouring pinches that material's surface at a vertex
//! or an edge of the mesh. Here the ambiguity is resolved afterwards, on the tets, by relabelling:
//! at every vertex each label's region on the vertex link must be a disk — one group of tets
//! sharing faces there, Euler characteristic V − E + F = 1 on the link (2 for the whole link).
//! - Several groups: the smallest group of another label touching two of them is given to the
//!   pinched label (so a thin sheet whose voxels connect only diagonally stays one sheet: the
//!   trilinear decider's choice for a saddle whose centre lies on the pinched material's side);
//!   failing that the smallest pinched group goes to the meshed label it shares most faces with,
//!   or, with only the unmeshed background beside it, to the outside (its tets are removed).
//! - Holes (one group, χ < 1): the smallest meshed component of the rest is given to the label;
//!   at a vertex on the outer boundary where no hole can be filled so, the fewest tets of the
//!   label from a hole to the outer boundary are given to the hole's label instead (the annulus
//!   is cut into a disk).
//!
//! Then the same for the tets around every edge on which a material's surface has more than two
//! faces. Groups never relabelled are preferred; a tet is relabelled at most twice, so the rounds
//! end (giving a group to the outside is final and takes any tet). Relabelling never changes the connectivity, so the
//! mesh stays conforming; it moves slivers of volume between labels (restored by
//! [`crate::volume::correct_volumes`] in the improvement). Where the outside itself is pinched
//! at a vertex (its boundary faces there form two loops or more), the smallest group touching
//! two of the loops is given to the outside (removed), which joins them.

use crate::faces::{OUTSIDE, TET_FACES, classify_faces, vertex_stars};
use geometry::quality::tet_signed_volume;
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::Serialize;

/// Label of tets taken out of the mesh (given to the unmeshed outside) while resolving.
const REMOVED: i32 = i32::MIN + 1;

/// What [`make_manifold`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ManifoldStats {
    /// Tets relabelled per round.
    pub relabelled: Vec<usize>,
    /// Pinches found in the last vertex round and the last edge round that could not be
    /// resolved.
    pub unresolved: usize,
    /// Tets removed (pinched groups touching only the unmeshed outside, given to it).
    pub removed_tets: usize,
}

/// The volume of a group of star tets, infinite when the group may not be relabelled.
type GroupVolume<'a> = dyn Fn(&[usize]) -> f64 + 'a;

/// A relabelling: tets of a group and the label they get.
struct Fix {
    tets: Vec<u32>,
    label: i32,
}

/// The faces at vertex `v` of tet `t`: the sorted pairs of their other two vertices.
fn faces_at_vertex(mesh: &TetMesh, v: u32, t: u32) -> Vec<[u32; 2]> {
    let c = mesh.cells[t as usize];
    TET_FACES
        .iter()
        .map(|f| f.map(|i| c[i]))
        .filter(|fv| fv.contains(&v))
        .map(|fv| {
            let mut o = fv.iter().copied().filter(|&w| w != v);
            let (a, b) = (o.next().unwrap_or(v), o.next().unwrap_or(v));
            [a.min(b), a.max(b)]
        })
        .collect()
}

/// The faces at edge (a, b) of tet `t`: their third vertex.
fn faces_at_edge(mesh: &TetMesh, a: u32, b: u32, t: u32) -> Vec<[u32; 2]> {
    mesh.cells[t as usize].iter().copied().filter(|&w| w != a && w != b).map(|w| [w, u32::MAX]).collect()
}

/// The fix of the pinches among `star` (the tets around a vertex or an edge, `faces_of` giving
/// each one's faces at that simplex), if any: see the module docs.
fn fix_in(
    mesh: &TetMesh,
    star: &[u32],
    faces_of: &dyn Fn(u32) -> Vec<[u32; 2]>,
    frozen: &[u8],
    on_vertex: bool,
) -> (Option<Fix>, bool) {
    // Tets given to the outside are outside already: their faces here are outer boundary.
    let star: Vec<u32> = star.iter().copied().filter(|&t| mesh.labels[t as usize] != REMOVED).collect();
    let star = &star[..];
    let m = star.len();
    // face → the (at most two) tets holding it
    let mut recs: Vec<([u32; 2], usize)> = Vec::with_capacity(3 * m);
    for (i, &t) in star.iter().enumerate() {
        for f in faces_of(t) {
            recs.push((f, i));
        }
    }
    recs.sort_unstable();
    let mut nb: Vec<Vec<usize>> = vec![Vec::new(); m];
    // faces at the simplex with one tet: on the outer boundary (the outside is across them)
    let mut open_faces: Vec<([u32; 2], usize)> = Vec::new();
    let mut i = 0;
    while i < recs.len() {
        let mut j = i + 1;
        while j < recs.len() && recs[j].0 == recs[i].0 {
            j += 1;
        }
        if j - i == 2 {
            let (a, b) = (recs[i].1, recs[i + 1].1);
            nb[a].push(b);
            nb[b].push(a);
        } else if j - i == 1 {
            open_faces.push((recs[i].0, recs[i].1));
        }
        i = j;
    }
    let label = |i: usize| mesh.labels[star[i] as usize];
    let mut on_outer = vec![false; m];
    for f in &open_faces {
        on_outer[f.1] = true;
    }
    // The shortest chain of tets (through faces at the simplex) satisfying `inside`, from a
    // neighbour of `from` to a tet on the outer boundary, and the tet of `from` it starts at.
    let bridge = |from: &[usize], inside: &dyn Fn(usize) -> bool| -> Option<(Vec<usize>, usize)> {
        let mut prev = vec![usize::MAX; m];
        let mut queue: Vec<usize> = Vec::new();
        for &x in from {
            for &y in &nb[x] {
                if inside(y) && prev[y] == usize::MAX {
                    prev[y] = x;
                    queue.push(y);
                }
            }
        }
        let mut k = 0;
        while k < queue.len() {
            let x = queue[k];
            if on_outer[x] {
                let mut path = vec![x];
                let mut y = x;
                while !from.contains(&prev[y]) {
                    y = prev[y];
                    path.push(y);
                }
                return Some((path, prev[y]));
            }
            for &y in &nb[x] {
                if inside(y) && prev[y] == usize::MAX {
                    prev[y] = x;
                    queue.push(y);
                }
            }
            k += 1;
        }
        None
    };
    // groups: connected same-label tets through faces at v
    let mut group = vec![usize::MAX; m];
    let mut groups: Vec<(i32, Vec<usize>)> = Vec::new();
    for s in 0..m {
        if group[s] != usize::MAX {
            continue;
        }
        let g = groups.len();
        let mut members = vec![s];
        group[s] = g;
        let mut k = 0;
        while k < members.len() {
            let x = members[k];
            for &y in &nb[x] {
                if group[y] == usize::MAX && label(y) == label(x) {
                    group[y] = g;
                    members.push(y);
                }
            }
            k += 1;
        }
        groups.push((label(s), members));
    }
    // A group holding a tet relabelled before is relabelled again to join or to give away only
    // when no other will do, and a tet relabelled twice never (no ping-pong between two
    // materials pinching each other in turn); filling a hole may take a tet relabelled once;
    // giving to the outside, which is final, any tet.
    let sum_volume = |members: &[usize]| -> f64 {
        members.iter().map(|&x| tet_signed_volume(&mesh.corners(star[x] as usize))).sum()
    };
    let volume = |members: &[usize]| -> f64 {
        if members.iter().any(|&x| frozen[star[x] as usize] > 0) {
            return f64::INFINITY;
        }
        sum_volume(members)
    };
    let raw_volume = |members: &[usize]| -> f64 {
        if members.iter().any(|&x| frozen[star[x] as usize] > 1) {
            return f64::INFINITY;
        }
        sum_volume(members)
    };
    let mut pinched = false;
    let mut best: Option<(f64, Fix)> = None;
    // Joining and giving away take groups never relabelled first; where every candidate was
    // relabelled once, the same rules again with tets relabelled once allowed (never twice), so
    // that a pinch two earlier fixes both touched is not left behind.
    let tiers: [&GroupVolume; 2] = [&volume, &raw_volume];
    for volume in tiers {
        if best.is_some() {
            break;
        }
        for (l, _) in &groups {
            if groups.iter().filter(|(l2, _)| l2 == l).count() < 2 {
                continue;
            }
            pinched = true;
            // Join first: the smallest group of another label touching two of l's groups goes to
            // l (a thin sheet that voxels connect only diagonally stays one sheet).
            for (gi, (l2, members)) in groups.iter().enumerate() {
                if l2 == l {
                    continue;
                }
                let mut touching: Vec<usize> = members
                    .iter()
                    .flat_map(|&x| nb[x].iter().copied())
                    .filter(|&y| group[y] != gi && label(y) == *l)
                    .map(|y| group[y])
                    .collect();
                touching.sort_unstable();
                touching.dedup();
                if touching.len() >= 2 {
                    let vol = volume(members);
                    if vol.is_finite() && best.as_ref().is_none_or(|b| vol < b.0) {
                        best = Some((vol, Fix { tets: members.iter().map(|&x| star[x]).collect(), label: *l }));
                    }
                }
            }
        }
        if best.is_none() {
            // Nothing meshed separates the groups on both sides (the outside does): give the
            // smallest pinched group to the label it shares most faces with.
            for (gi, (l, members)) in groups.iter().enumerate() {
                if groups.iter().filter(|(l2, _)| l2 == l).count() < 2 {
                    continue;
                }
                let mut across: Vec<i32> = members
                    .iter()
                    .flat_map(|&x| nb[x].iter().copied())
                    .filter(|&y| group[y] != gi)
                    .map(label)
                    .collect();
                across.sort_unstable();
                let mut top: Option<(usize, i32)> = None;
                let mut i = 0;
                while i < across.len() {
                    let mut j = i + 1;
                    while j < across.len() && across[j] == across[i] {
                        j += 1;
                    }
                    if across[i] != *l && top.is_none_or(|t| j - i > t.0) {
                        top = Some((j - i, across[i]));
                    }
                    i = j;
                }
                // nothing meshed to give it to: the outside takes it (the tets are removed)
                let to = top.map_or(REMOVED, |t| t.1);
                let vol = volume(members);
                if vol.is_finite() && best.as_ref().is_none_or(|b| vol < b.0) {
                    best = Some((vol, Fix { tets: members.iter().map(|&x| star[x]).collect(), label: to }));
                }
            }
        }
    }

    if best.is_none() && on_vertex {
        // One group per label, but a label's region on the vertex link may still have holes
        // (an annulus: its surface has two fans here). Its Euler characteristic V − E + F on
        // the link is 1 for a disk (2 for the whole sphere); less means holes, which the
        // smallest meshed component of the rest, given to the label, fills.
        let mut opened: Option<(f64, Fix)> = None;
        let mut labels: Vec<i32> = groups.iter().map(|g| g.0).collect();
        labels.sort_unstable();
        labels.dedup();
        for l in labels {
            let mine: Vec<usize> = (0..m).filter(|&i| label(i) == l).collect();
            if mine.len() == m {
                continue;
            }
            let mut verts: Vec<u32> = Vec::new();
            let mut edges: Vec<[u32; 2]> = Vec::new();
            for &i in &mine {
                for f in faces_of(star[i]) {
                    verts.extend(f);
                    edges.push(f);
                }
            }
            verts.sort_unstable();
            verts.dedup();
            edges.sort_unstable();
            edges.dedup();
            let chi = verts.len() as i64 - edges.len() as i64 + mine.len() as i64;
            if chi >= 1 {
                continue;
            }
            pinched = true;
            // components of the rest (any label), through faces at v
            let mut comp = vec![usize::MAX; m];
            let mut comps: Vec<Vec<usize>> = Vec::new();
            for s0 in 0..m {
                if label(s0) == l || comp[s0] != usize::MAX {
                    continue;
                }
                let c = comps.len();
                comp[s0] = c;
                let mut members = vec![s0];
                let mut k = 0;
                while k < members.len() {
                    let x = members[k];
                    for &y in &nb[x] {
                        if comp[y] == usize::MAX && label(y) != l {
                            comp[y] = c;
                            members.push(y);
                        }
                    }
                    k += 1;
                }
                comps.push(members);
            }
            // at a vertex on the outer boundary only the components that do not reach it are
            // holes: filling one that does leaves l's χ as it was
            let open = on_outer.iter().any(|&x| x);
            for members in &comps {
                if open && members.iter().any(|&x| on_outer[x]) {
                    continue;
                }
                let vol = raw_volume(members);
                if vol.is_finite() && best.as_ref().is_none_or(|b| vol < b.0) {
                    best = Some((vol, Fix { tets: members.iter().map(|&x| star[x]).collect(), label: l }));
                }
                // At a vertex on the outer boundary a hole that does not reach the outside can
                // instead be opened to it: the fewest tets of l from the hole to the outer boundary,
                // given to the hole's label, cut l's annulus into a disk.
                if !open {
                    continue;
                }
                if let Some((path, to)) = bridge(members, &|x| label(x) == l) {
                    let vol = raw_volume(&path);
                    if vol.is_finite() && opened.as_ref().is_none_or(|b| vol < b.0) {
                        opened = Some((vol, Fix { tets: path.iter().map(|&x| star[x]).collect(), label: label(to) }));
                    }
                }
            }
        }
        // opening only where no hole can be filled (filling keeps the outer boundary's labels)
        if best.is_none() {
            best = opened;
        }
    }
    if best.is_none() && on_vertex && !open_faces.is_empty() {
        // The outside pinched at v: the boundary faces at v (edges of the link) form two loops
        // or more, one per piece of outside. The smallest group touching two of them goes to the
        // outside (is removed), which joins those pieces.
        let mut ids: Vec<u32> = open_faces.iter().flat_map(|f| f.0).collect();
        ids.sort_unstable();
        ids.dedup();
        let mut parent: Vec<usize> = (0..ids.len()).collect();
        fn root(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let at = |v: u32| ids.binary_search(&v).unwrap_or(0);
        for f in &open_faces {
            let (a, b) = (root(&mut parent, at(f.0[0])), root(&mut parent, at(f.0[1])));
            parent[a] = b;
        }
        let loop_of: Vec<usize> = open_faces.iter().map(|f| root(&mut parent, at(f.0[0]))).collect();
        let mut loops = loop_of.clone();
        loops.sort_unstable();
        loops.dedup();
        if loops.len() >= 2 {
            pinched = true;
            for (gi, (_, members)) in groups.iter().enumerate() {
                let mut touched: Vec<usize> =
                    open_faces.iter().zip(&loop_of).filter(|(f, _)| group[f.1] == gi).map(|(_, &lp)| lp).collect();
                touched.sort_unstable();
                touched.dedup();
                if touched.len() >= 2 {
                    // removal is final (a removed tet never comes back), so it may take tets
                    // relabelled twice without any risk of ping-pong
                    let vol = sum_volume(members);
                    if vol.is_finite() && best.as_ref().is_none_or(|b| vol < b.0) {
                        best = Some((vol, Fix { tets: members.iter().map(|&x| star[x]).collect(), label: REMOVED }));
                    }
                }
            }
        }
    }
    (best.map(|b| b.1), pinched)
}

/// Resolves pinched material surfaces by relabelling (see the module docs), in rounds — pinched
/// vertices, then pinched edges (a material's surface with more than two faces on an edge) —
/// until none is left or `rounds` is reached.
pub fn make_manifold(mesh: &mut TetMesh, rounds: usize) -> ManifoldStats {
    let mut stats = ManifoldStats::default();
    let mut frozen = vec![0u8; mesh.len()];
    // Relabelling leaves the connectivity alone: one set of stars serves every round, and after
    // the first round only the vertices around the tets looked at before need another look.
    let stars = vertex_stars(mesh);
    let mut candidates: Vec<u32> = (0..mesh.positions.len() as u32).collect();
    // vertices on the outer boundary of the input (tets removed later take their vertices into
    // the next round's candidates with a removed tet in their star)
    let mut on_outer = vec![false; mesh.positions.len()];
    for f in classify_faces(mesh, &stars).surface.iter().filter(|f| f.outer == OUTSIDE) {
        for v in f.v {
            on_outer[v as usize] = true;
        }
    }
    let mut edges_next = false;
    // pinches without a fix in the last vertex round and the last edge round
    let mut unresolved = [0usize; 2];
    let mut vertices_left: Vec<u32> = Vec::new();
    for _ in 0..rounds {
        // (tets examined, fix, its vertex or u32::MAX for an edge) per pinch, in a fixed order
        let found: Vec<(Vec<u32>, Option<Fix>, u32)> = if !edges_next {
            let m = &*mesh;
            candidates
                .par_iter()
                .with_min_len(1 << 10)
                .filter_map(|&v| {
                    // only vertices whose star holds two labels or more, or that lie on the
                    // outer boundary (the outside may be pinched there), can be pinched
                    let s = stars.row(v as usize);
                    let l0 = s.first().map(|&t| m.labels[t as usize]);
                    if !on_outer[v as usize] && s.iter().all(|&t| Some(m.labels[t as usize]) == l0) {
                        return None;
                    }
                    let (fix, pinched) = fix_in(m, s, &|t| faces_at_vertex(m, v, t), &frozen, true);
                    pinched.then(|| (s.to_vec(), fix, v))
                })
                .collect()
        } else {
            let m = &*mesh;
            pinched_edges(m, &stars)
                .par_iter()
                .map(|&(a, b)| {
                    let ring: Vec<u32> =
                        stars.row(a as usize).iter().copied().filter(|&t| m.cells[t as usize].contains(&b)).collect();
                    (ring.clone(), fix_in(m, &ring, &|t| faces_at_edge(m, a, b, t), &frozen, false).0, u32::MAX)
                })
                .collect()
        };
        unresolved[usize::from(edges_next)] = found.iter().filter(|f| f.1.is_none()).count();
        // Apply in order; a fix was planned on the labels of all the tets it examined, so one
        // overlapping a fix made this round waits for the next round.
        let mut touched = vec![false; mesh.len()];
        let mut n = 0;
        let mut next: Vec<u32> = Vec::new();
        if edges_next {
            // the vertices a vertex round could not fix are looked at again after the edges
            next.extend_from_slice(&vertices_left);
        } else {
            vertices_left = found.iter().filter(|f| f.1.is_none()).map(|f| f.2).collect();
        }
        for (examined, fix, _) in found {
            next.extend(examined.iter().flat_map(|&t| mesh.cells[t as usize]));
            let Some(fix) = fix else { continue };
            if examined.iter().any(|&t| touched[t as usize]) {
                continue;
            }
            for &t in &examined {
                touched[t as usize] = true;
            }
            for &t in &fix.tets {
                mesh.labels[t as usize] = fix.label;
                frozen[t as usize] = frozen[t as usize].saturating_add(1);
            }
            n += fix.tets.len();
        }
        next.sort_unstable();
        next.dedup();
        candidates = next;
        stats.relabelled.push(n);
        if n == 0 {
            if edges_next {
                break;
            }
            edges_next = true;
        } else {
            edges_next = false;
        }
    }
    stats.unresolved = unresolved[0] + unresolved[1];
    stats.removed_tets = remove_marked(mesh);
    stats
}

/// Drops the tets labelled [`REMOVED`] and the vertices no tet uses any more (the others keep
/// their order); returns how many tets went.
fn remove_marked(mesh: &mut TetMesh) -> usize {
    let before = mesh.len();
    if !mesh.labels.contains(&REMOVED) {
        return 0;
    }
    let keep: Vec<usize> = (0..before).filter(|&t| mesh.labels[t] != REMOVED).collect();
    let mut used = vec![false; mesh.positions.len()];
    for &t in &keep {
        for v in mesh.cells[t] {
            used[v as usize] = true;
        }
    }
    let mut renumber = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    for (v, &u) in used.iter().enumerate() {
        if u {
            renumber[v] = positions.len() as u32;
            positions.push(mesh.positions[v]);
        }
    }
    mesh.cells = keep.iter().map(|&t| mesh.cells[t].map(|v| renumber[v as usize])).collect();
    mesh.labels = keep.iter().map(|&t| mesh.labels[t]).collect();
    mesh.positions = positions;
    before - mesh.len()
}

/// Edges on which some material's surface has more than two faces.
fn pinched_edges(mesh: &TetMesh, stars: &Csr) -> Vec<(u32, u32)> {
    let faces = classify_faces(mesh, stars);
    let mut recs: Vec<(u32, u32, i32)> = Vec::new();
    for f in &faces.surface {
        for l in [f.inner, f.outer] {
            // the tets given to the outside go at the end: their pinches do not count
            if l == OUTSIDE || l == REMOVED {
                continue;
            }
            for k in 0..3 {
                let (a, b) = (f.v[k], f.v[(k + 1) % 3]);
                recs.push((a.min(b), a.max(b), l));
            }
        }
    }
    recs.par_sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < recs.len() {
        let mut j = i + 1;
        while j < recs.len() && recs[j] == recs[i] {
            j += 1;
        }
        if j - i > 2 && out.last() != Some(&(recs[i].0, recs[i].1)) {
            out.push((recs[i].0, recs[i].1));
        }
        i = j;
    }
    out
}
