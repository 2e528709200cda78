//! Optimisation that raises the minimum scaled Jacobian (thesis 4.3 maximises it per vertex).
//!
//! Each vertex moves to raise a soft minimum `F = −(1/k) ln Σ exp(−k·s_i)` over the 9
//! Jacobians (8 corners and the centre) of every hex it belongs to, each counted twice: by its
//! scaled Jacobian and by its (signed) mean ratio 3·det^{2/3}/|J|²_F. For large k F is the
//! minimum, but smooth, so the search also lifts the second worst; the mean ratio is there
//! because the scaled Jacobian does not see edge lengths — a node may slide almost onto its
//! neighbour without changing it. A move is kept only when F rises and the hexes' true minimum does not fall (or stays
//! above `floor`), so the mesh's minimum never decreases: a valid mesh stays valid, and an
//! inverted one is untangled as far as single moves can. The search is a compass search with
//! halving steps — the objective has kinks where the minimum changes hands, and a boundary
//! node's objective goes through the inverse map, which has no useful derivative.
//!
//! Interior nodes move in 3D. Boundary nodes move in their tangent plane and are projected
//! back to the nearest surface point; on a sharp polycube edge they move along it on the
//! polycube and take the inverse map's surface point; corners of sharp edges stay. No
//! boundary node leaves the input surface, and the features the polycube edges follow stay.
//!
//! The vertices are swept in colour classes (no two in a class share a hex), each class in
//! parallel with exact local objectives: the result does not depend on the thread count.

use geometry::TriMesh;
use geometry::closest::TriangleBvh;
use geometry::quality::{hex_jacobians, hex_scaled_jacobians};
use geometry::vec3::{cross, det3, norm, normalize, sub};
use polycube::InverseMap;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::coverage::Coverage;
use crate::placement::{BoundaryNode, Slide};

/// Parameters of [`optimise`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OptimiseParams {
    /// Untangling sweeps at most (interior nodes, while a hex is inverted).
    pub untangle_passes: usize,
    /// When the sweeps leave hexes inverted, the interior nodes within this many rings of them
    /// are untangled together ([`crate::untangle`]) and the sweeps run again (0: not; never
    /// without sweeps).
    pub global_untangle_rings: usize,
    /// Quality sweeps over the vertices (all three sweep counts 0: no optimisation).
    pub passes: usize,
    /// Sharpness k of the soft minimum.
    pub sharpness: f64,
    /// Objective evaluations per vertex and sweep at most.
    pub evaluations: usize,
    /// After the first sweep only the vertices of hexes whose scaled Jacobian is below this
    /// are moved.
    pub active_below: f64,
    /// A move may lower a vertex's worst Jacobian when it stays at or above this.
    pub floor: f64,
    /// Then sweeps over the vertices of the worst hexes only, with a larger budget: the few
    /// hexes that decide the minimum (their movable vertices at most 1 % of all: the worst first).
    pub tail_passes: usize,
    /// The tail sweeps' hexes: scaled Jacobian below this (or lower, see `tail_passes`).
    pub tail_below: f64,
    /// The tail sweeps' evaluations per vertex.
    pub tail_evaluations: usize,
    /// The first sweep moves every vertex (false: only those of hexes below `active_below`,
    /// as the later ones — for a mesh that is mostly optimised already).
    pub sweep_all_first: bool,
    /// In the full sweeps a boundary node's move is refused when it leaves an input sample
    /// near its quads farther than this from them (relative to the input's
    /// bounding-box diagonal), or one already beyond farther still ([`crate::coverage`]; 0:
    /// not checked); the tail sweeps go unchecked unless their threshold came down. After
    /// them, the nodes whose quads still miss the input by more move to close the gap.
    pub coverage: f64,
    /// Those moves' sweeps at most.
    pub coverage_passes: usize,
    /// A move toward the input may lower a node's worst scaled Jacobian when it stays at or
    /// above this,
    pub coverage_floor: f64,
    /// or this when the node's quads miss a sample by more than twice `coverage` (the 1 %
    /// Hausdorff target with the default; the minimum scaled Jacobian's target is 0.3),
    pub coverage_hard_floor: f64,
    /// and its worst mean ratio when that stays at or above this (about a 10:1 edge ratio at
    /// 0.2).
    pub coverage_ratio_floor: f64,
}

impl Default for OptimiseParams {
    fn default() -> Self {
        OptimiseParams {
            untangle_passes: 30,
            global_untangle_rings: 3,
            passes: 8,
            sharpness: 20.0,
            evaluations: 200,
            active_below: 0.6,
            floor: 0.8,
            tail_passes: 30,
            tail_below: 0.4,
            tail_evaluations: 300,
            sweep_all_first: true,
            coverage: 0.005,
            coverage_passes: 10,
            coverage_floor: 0.35,
            coverage_hard_floor: 0.3,
            coverage_ratio_floor: 0.2,
        }
    }
}

/// What [`optimise`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct OptimiseStats {
    /// Sweeps run.
    pub passes: usize,
    /// Minimum scaled Jacobian before and after.
    pub min_before: f64,
    /// After the untangling sweeps.
    pub min_untangled: f64,
    /// Untangling sweeps run.
    pub untangle_passes: usize,
    /// After the quality sweeps (the last round of them).
    pub min_after_sweeps: f64,
    /// The interior untangled all at once, when the sweeps left hexes inverted (then the sweeps
    /// run again): without and then with the inverted hexes' boundary nodes.
    pub global_untangle: Vec<crate::untangle::GlobalUntangle>,
    /// After.
    pub min_after: f64,
    /// Moves kept over all sweeps.
    pub moved: usize,
    /// Moves of boundary nodes toward the input they missed.
    pub coverage_moves: usize,
}

/// The tail sweeps' threshold: `below`, or lower so that the movable nodes of the hexes
/// under it are at most `cap` (the worst hex always in, and any tied with the last one taken)
/// — on a mesh with many hexes under `below` the tail still works on the few that decide the
/// minimum (armadillo: hundreds under 0.4 around its hands and ears).
fn tail_threshold(mins: &[f64], hexes: &[[u32; 8]], movable: &[bool], cap: usize, below: f64) -> f64 {
    let mut order: Vec<usize> = (0..mins.len()).filter(|&e| mins[e] < below).collect();
    order.sort_by(|&a, &b| mins[a].total_cmp(&mins[b]).then(a.cmp(&b)));
    let mut seen = vec![false; movable.len()];
    let mut count = 0;
    for (k, &e) in order.iter().enumerate() {
        let new = hexes[e].iter().filter(|&&v| movable[v as usize] && !seen[v as usize]).count();
        if k > 0 && count + new > cap {
            return mins[order[k - 1]].next_up().min(below);
        }
        count += new;
        hexes[e].iter().for_each(|&v| seen[v as usize] = true);
    }
    below
}

/// How a node may move.
#[derive(Debug, Clone, PartialEq)]
pub enum Freedom {
    /// Anywhere (an interior node).
    Interior,
    /// On the polycube, through the inverse map.
    Surface(BoundaryNode),
    /// Not at all (a T-mesh's hanging node, held during the optimisation and put back on its
    /// coarse edge or face after it).
    Fixed,
}

/// The elements of every node, with the node's corner index in each (CSR).
pub(crate) fn incidence<const N: usize>(n: usize, hexes: &[[u32; N]]) -> (Vec<u32>, Vec<(u32, u8)>) {
    let mut start = vec![0u32; n + 1];
    for h in hexes {
        for &v in h {
            start[v as usize + 1] += 1;
        }
    }
    for i in 1..=n {
        start[i] += start[i - 1];
    }
    let mut fill = start.clone();
    let mut list = vec![(0u32, 0u8); start[n] as usize];
    for (e, h) in hexes.iter().enumerate() {
        for (i, &v) in h.iter().enumerate() {
            list[fill[v as usize] as usize] = (e as u32, i as u8);
            fill[v as usize] += 1;
        }
    }
    (start, list)
}

struct Local<'a> {
    positions: &'a [[f64; 3]],
    hexes: &'a [[u32; 8]],
    start: &'a [u32],
    list: &'a [(u32, u8)],
    k: f64,
}

/// The scaled Jacobian and the signed mean ratio 3·det^(2/3)/|A|² of one Jacobian matrix: the
/// scaled Jacobian does not see edge lengths, and without the mean ratio a pillow node slides
/// onto the surface. An inverted Jacobian (det ≤ 0, at a corner or the centre) gets
/// det/min(l₁l₂l₃, L) for both, L the
/// product of its edge lengths before the move (`lengths`): the scaled Jacobian there, never
/// above it, and it rises only by untangling. Both measures divide by powers of the current
/// edge lengths, so a negative one rises toward 0 as an edge grows without bound — on fandisk
/// a node of an inverted hex ran off to seven million times the model's size that way; with L
/// alone a node could shrink an inverted corner's edges and lower its scaled Jacobian unseen.
fn terms([a, b, cc]: [[f64; 3]; 3], lengths: f64) -> (f64, f64) {
    let det = det3(a, b, cc);
    let (la, lb, lc) = (norm(a), norm(b), norm(cc));
    if det <= 0.0 {
        let l = (la * lb * lc).min(lengths);
        let t = if l > 0.0 { det / l } else { 0.0 };
        return (t, t);
    }
    let sj = det / (la * lb * lc);
    let fro = la * la + lb * lb + lc * lc;
    (sj, 3.0 * det.cbrt().powi(2) / fro)
}

/// The products of the three edge lengths of Jacobians (the scale of [`terms`]' inverted
/// corners).
fn edge_products(jac: &[[[f64; 3]; 3]; 9]) -> [f64; 9] {
    jac.map(|[a, b, cc]| norm(a) * norm(b) * norm(cc))
}

/// One of a node's hexes: the node's corner index, the corners, the (sj, mr) of all nine
/// Jacobians (those that move with the node recomputed on every evaluation), the edge-length
/// products of its Jacobians ([`terms`]).
type PreparedHex = (usize, [[f64; 3]; 8], [(f64, f64); 9], [f64; 9]);

/// What a node's objective needs from its hexes, gathered once per node: their corners, and
/// the terms of the Jacobians that do not move with it (four of the nine per hex).
struct Prepared {
    hexes: Vec<PreparedHex>,
}

/// Calls `f(sj, mr)` for each of the nine Jacobians of each prepared hex, with the node at x
/// (only the five that move with it recomputed).
fn each_term(prep: &Prepared, x: [f64; 3], mut f: impl FnMut(f64, f64)) {
    for (i, c, fixed, lengths) in &prep.hexes {
        let mut c = *c;
        c[*i] = x;
        let mut t = *fixed;
        for j in geometry::quality::hex_jacobians_moving_with(*i) {
            t[j] = terms(geometry::quality::hex_jacobian_at(&c, j), lengths[j]);
        }
        for (sj, mr) in t {
            f(sj, mr);
        }
    }
}

impl Local<'_> {
    /// v's hexes as they are, for [`Local::eval_prepared`].
    fn prepare(&self, v: usize) -> Prepared {
        let hexes = self.list[self.start[v] as usize..self.start[v + 1] as usize]
            .iter()
            .map(|&(e, i)| {
                let c = self.hexes[e as usize].map(|u| self.positions[u as usize]);
                let jac = hex_jacobians(&c);
                let lengths = edge_products(&jac);
                (i as usize, c, std::array::from_fn(|j| terms(jac[j], lengths[j])), lengths)
            })
            .collect();
        Prepared { hexes }
    }

    /// (soft minimum, minimum) of v's hexes with v at x: the same numbers as
    /// [`Local::eval`], from the prepared hexes (only the five moving Jacobians per hex are
    /// recomputed).
    fn eval_prepared(&self, prep: &Prepared, x: [f64; 3]) -> (f64, f64) {
        let mut all: Vec<f64> = Vec::with_capacity(18 * prep.hexes.len());
        let mut min = f64::INFINITY;
        each_term(prep, x, |sj, mr| {
            min = min.min(sj);
            all.push(sj);
            all.push(mr);
        });
        let lowest = all.iter().copied().fold(min, f64::min);
        (soft_min(&all, lowest, self.k), min)
    }

    /// The smallest scaled Jacobian and the smallest mean ratio of v's hexes with v at x
    /// (prepared).
    fn worst_prepared(&self, prep: &Prepared, x: [f64; 3]) -> (f64, f64) {
        let mut min = (f64::INFINITY, f64::INFINITY);
        each_term(prep, x, |sj, mr| min = (min.0.min(sj), min.1.min(mr)));
        min
    }

    /// (soft minimum, minimum) of v's hexes with v at x.
    #[cfg(test)]
    fn eval(&self, v: usize, x: [f64; 3]) -> (f64, f64) {
        let mut all = Vec::new();
        let mut min = f64::INFINITY;
        for &(e, i) in &self.list[self.start[v] as usize..self.start[v + 1] as usize] {
            let mut c = self.hexes[e as usize].map(|u| self.positions[u as usize]);
            let lengths = edge_products(&hex_jacobians(&c));
            c[i as usize] = x;
            let jac = hex_jacobians(&c);
            for (sj, mr) in (0..9).map(|j| terms(jac[j], lengths[j])) {
                min = min.min(sj);
                all.push(sj);
                all.push(mr);
            }
        }
        let lowest = all.iter().copied().fold(min, f64::min);
        (soft_min(&all, lowest, self.k), min)
    }

    /// Worst scaled Jacobian of hex e.
    fn hex_min(&self, e: usize) -> f64 {
        hex_scaled_jacobians(&self.hexes[e].map(|u| self.positions[u as usize]))
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    }
}

/// −(1/k) ln Σ exp(−k·s) of `values` whose minimum is `min` (shifted by it, so no term
/// overflows).
pub(crate) fn soft_min(values: &[f64], min: f64, k: f64) -> f64 {
    let sum: f64 = values.iter().map(|&s| (-k * (s - min)).exp()).sum();
    min - sum.ln() / k
}

/// Greedy colouring of `vertices` so that no two of a class share an element.
pub(crate) fn colour_classes<const N: usize>(
    vertices: &[u32],
    hexes: &[[u32; N]],
    start: &[u32],
    list: &[(u32, u8)],
) -> Vec<Vec<u32>> {
    let n = start.len() - 1;
    let mut colour = vec![u32::MAX; n];
    let mut classes: Vec<Vec<u32>> = Vec::new();
    let mut taken: Vec<bool> = Vec::new();
    for &v in vertices {
        taken.iter_mut().for_each(|t| *t = false);
        for &(e, _) in &list[start[v as usize] as usize..start[v as usize + 1] as usize] {
            for &u in &hexes[e as usize] {
                let c = colour[u as usize];
                if c != u32::MAX {
                    taken[c as usize] = true;
                }
            }
        }
        let c = taken.iter().position(|&t| !t).unwrap_or(classes.len());
        if c == classes.len() {
            classes.push(Vec::new());
            taken.push(false);
        }
        colour[v as usize] = c as u32;
        classes[c].push(v);
    }
    classes
}

/// What a sweep needs besides the positions and freedoms.
struct Sweeper<'a> {
    hexes: &'a [[u32; 8]],
    start: &'a [u32],
    list: &'a [(u32, u8)],
    nbrs: &'a [Vec<u32>],
    surface: &'a Surface<'a>,
    k: f64,
}

/// A node's objective (higher is better) and the minimum that must not fall below the floor,
/// with the node (third argument) at x.
type Objective<'o> = dyn Fn(&Local, &Prepared, usize, [f64; 3]) -> (f64, f64) + Sync + 'o;

impl Sweeper<'_> {
    /// One sweep of [`relocate`] over the `active` nodes, in colour classes (each in
    /// parallel, exact local objectives). Returns the moves kept.
    fn sweep(
        &self,
        positions: &mut [[f64; 3]],
        freedom: &mut [Freedom],
        active: &[u32],
        evaluations: usize,
        floor: f64,
        objective: &Objective,
    ) -> usize {
        let mut moved = 0;
        for class in colour_classes(active, self.hexes, self.start, self.list) {
            let local = Local { positions, hexes: self.hexes, start: self.start, list: self.list, k: self.k };
            let moves: Vec<Option<Relocated>> = class
                .par_iter()
                .map(|&v| {
                    let v = v as usize;
                    let mut around = self.nbrs[v].iter().map(|&u| {
                        // Surface nodes do not keep their polycube point up to date.
                        let q = match &freedom[u as usize] {
                            Freedom::Surface(b) if b.slide != Slide::Surface => Some(b.polycube),
                            _ => None,
                        };
                        (local.positions[u as usize], q)
                    });
                    let prep = local.prepare(v);
                    relocate(local.positions[v], &freedom[v], &mut around, self.surface, evaluations, floor, &|x| {
                        objective(&local, &prep, v, x)
                    })
                })
                .collect();
            for (&v, m) in class.iter().zip(moves) {
                if let Some((x, poly)) = m {
                    positions[v as usize] = x;
                    if let (Some(q), Freedom::Surface(b)) = (poly, &mut freedom[v as usize]) {
                        b.polycube = q;
                    }
                    moved += 1;
                }
            }
        }
        moved
    }
}

/// Optimises `positions` in place (`freedom` per node; `inverse` needed for surface nodes).
pub fn optimise(
    positions: &mut [[f64; 3]],
    hexes: &[[u32; 8]],
    freedom: &mut [Freedom],
    surface: &Surface,
    p: &OptimiseParams,
) -> OptimiseStats {
    let n = positions.len();
    let (start, list) = incidence(n, hexes);
    let nbrs = crate::uniform::edge_neighbours(n, hexes);
    let global_min = |pos: &[[f64; 3]]| {
        hexes
            .par_iter()
            .map(|h| hex_scaled_jacobians(&h.map(|u| pos[u as usize])).into_iter().fold(f64::INFINITY, f64::min))
            .reduce(|| f64::INFINITY, f64::min)
    };
    let mut stats = OptimiseStats { min_before: global_min(positions), ..Default::default() };
    stats.untangle_passes = untangle(positions, hexes, freedom, &start, &list, &nbrs, surface, p);
    stats.min_untangled = global_min(positions);
    let movable = |v: usize, freedom: &[Freedom]| match &freedom[v] {
        Freedom::Interior => true,
        Freedom::Surface(b) => b.slide != Slide::Fixed,
        Freedom::Fixed => false,
    };
    let sweeper = Sweeper { hexes, start: &start, list: &list, nbrs: &nbrs, surface, k: p.sharpness };
    // The coverage check: the boundary quads and the input's samples, once.
    let covered = p.coverage > 0.0;
    let (quads, points) = if covered {
        (crate::coverage::boundary_quads(hexes), crate::metrics::samples(surface.mesh))
    } else {
        (Vec::new(), Vec::new())
    };
    let tolerance = p.coverage * surface.mesh.bounding_box().diagonal();
    // The samples a sweep may watch: those farther than a quarter of the tolerance from the
    // quads now (most of the input is much closer; checking only these keeps the per-sweep
    // lists cheap). A sample nearer than that needs the quads moved by a quarter of the
    // tolerance toward losing it before it is watched.
    let mut candidates =
        if covered { crate::coverage::far_samples(positions, &quads, &points, 0.25 * tolerance) } else { Vec::new() };
    // The sweeps; then, when hexes are still inverted, the interior around them is untangled
    // all at once and the sweeps run again from there. Meshes the one-node-at-a-time methods
    // untangle never get here (and pay nothing for it).
    for round in 0..3 {
        if round > 0 {
            if p.global_untangle_rings == 0 || p.passes + p.tail_passes == 0 || stats.min_after_sweeps > 0.0 {
                break;
            }
            // First the interior alone; then, if hexes are still inverted, with the boundary
            // nodes of the inverted hexes sliding on the surface too: a hex on a folded boundary
            // quad cannot be untangled from inside (homer kept two that way), but boundary
            // nodes that slide farther than that leave the input uncovered (armadillo's
            // Hausdorff distance went from 3.3 % to 5.6 % with a ring of them around).
            let interior: Vec<bool> = freedom.iter().map(|f| matches!(f, Freedom::Interior)).collect();
            let sliding: Vec<bool> = if round == 1 {
                vec![false; n]
            } else {
                let on_surface: Vec<bool> =
                    freedom.iter().map(|f| matches!(f, Freedom::Surface(b) if b.slide == Slide::Surface)).collect();
                crate::untangle::region(positions, hexes, &start, &list, &on_surface, 0)
            };
            if round == 2 && !sliding.iter().any(|&b| b) {
                break;
            }
            let inner = crate::untangle::region(positions, hexes, &start, &list, &interior, p.global_untangle_rings);
            let free: Vec<bool> = inner.iter().zip(&sliding).map(|(&a, &b)| a || b).collect();
            if !free.iter().any(|&b| b) {
                continue;
            }
            let project = |x: [f64; 3]| surface.bvh.nearest(x).map(|(_, f, q)| (q, surface.normal(f)));
            let g = crate::untangle::untangle(positions, hexes, &start, &list, &free, &sliding, &project);
            let kept = g.kept;
            stats.global_untangle.push(g);
            if !kept {
                continue;
            }
            if round == 2 && covered {
                // Boundary nodes moved: the samples to watch are those far from the quads now.
                candidates = crate::coverage::far_samples(positions, &quads, &points, 0.25 * tolerance);
            }
        }
        let mut pass = 0;
        while pass < p.passes + p.tail_passes {
            let tail = pass >= p.passes;
            let (below, evaluations) =
                if tail { (p.tail_below, p.tail_evaluations) } else { (p.active_below, p.evaluations) };
            // Whether the tail's threshold had to come down: then it works on many nodes, and
            // unchecked they slide off the input (armadillo: Hausdorff 0.86 % → 2.7 %).
            let mut lowered = false;
            let active: Vec<u32> = if pass == 0 && p.sweep_all_first {
                (0..n as u32).filter(|&v| movable(v as usize, freedom)).collect()
            } else {
                let local = Local { positions, hexes, start: &start, list: &list, k: p.sharpness };
                let mins: Vec<f64> = (0..hexes.len()).into_par_iter().map(|e| local.hex_min(e)).collect();
                let below = if tail {
                    let can: Vec<bool> = (0..n).map(|v| movable(v, freedom)).collect();
                    tail_threshold(&mins, hexes, &can, n / 100, below)
                } else {
                    below
                };
                lowered = tail && below < p.tail_below;
                let bad: Vec<bool> = mins.iter().map(|&m| m < below).collect();
                (0..n as u32)
                    .filter(|&v| {
                        movable(v as usize, freedom)
                            && list[start[v as usize] as usize..start[v as usize + 1] as usize]
                                .iter()
                                .any(|&(e, _)| bad[e as usize])
                    })
                    .collect()
            };
            if active.is_empty() {
                break;
            }
            stats.passes += 1;
            // The tail's few worst hexes go unchecked (unless its threshold came down: then it
            // works on hundreds of nodes): their minimum is the mesh's, and the moves toward the
            // input afterwards may lower a node's worst only down to their floor.
            let coverage = (covered && (!tail || lowered))
                .then(|| Coverage::new(positions, &quads, &points, &candidates, tolerance));
            let is_surface: Vec<bool> = freedom.iter().map(|f| matches!(f, Freedom::Surface(_))).collect();
            let objective = |local: &Local, prep: &Prepared, v: usize, x: [f64; 3]| {
                if let Some(c) = &coverage
                    && is_surface[v]
                    && !c.keeps(v as u32, x, local.positions)
                {
                    return (f64::NEG_INFINITY, f64::NEG_INFINITY);
                }
                local.eval_prepared(prep, x)
            };
            let moved_this = sweeper.sweep(positions, freedom, &active, evaluations, p.floor, &objective);
            stats.moved += moved_this;
            pass += 1;
            if moved_this == 0 {
                if tail {
                    break;
                }
                // Nothing moved: the remaining full sweeps would repeat this one.
                pass = p.passes;
            }
        }
        stats.min_after_sweeps = global_min(positions);
    }
    // Then the boundary nodes whose quads miss the input by more than the tolerance move to
    // close the gap, as far as their hexes allow: their worst scaled Jacobian and their worst
    // mean ratio each may not fall, or stays at or above its floor (the mean ratio too, or a
    // node slides up to its neighbour: the scaled Jacobian does not see edge lengths). The
    // sweeps above only kept the gaps from growing.
    if covered {
        let candidates = crate::coverage::far_samples(positions, &quads, &points, 0.5 * tolerance);
        for _ in 0..p.coverage_passes {
            let c = Coverage::new(positions, &quads, &points, &candidates, tolerance);
            // A node of an inverted hex does not move for coverage: its worst not falling would
            // still let one of its other hexes turn over (fandisk went from 3 to 5 inverted).
            let local = Local { positions, hexes, start: &start, list: &list, k: p.sharpness };
            let valid = |v: u32| {
                list[start[v as usize] as usize..start[v as usize + 1] as usize]
                    .iter()
                    .all(|&(e, _)| local.hex_min(e as usize) > 0.0)
            };
            let active: Vec<u32> = c
                .short(positions)
                .into_iter()
                .filter(|&v| matches!(&freedom[v as usize], Freedom::Surface(b) if b.slide != Slide::Fixed) && valid(v))
                .collect();
            // Where the quads miss a sample by more than twice the tolerance (homer's
            // fingertips: 1.05 % of the diagonal with the floor at 0.35 everywhere), the
            // quality may be spent down to the hard floor; elsewhere only to the soft one (at
            // 0.3 everywhere bunny00's minimum fell from 0.35 to 0.30 for no gain).
            let far: Vec<bool> = {
                let pos: &[[f64; 3]] = positions;
                let far: Vec<bool> =
                    active.par_iter().map(|&v| c.gap(v, pos[v as usize], pos) > 2.0 * tolerance).collect();
                let mut all = vec![false; n];
                for (&v, f) in active.iter().zip(far) {
                    all[v as usize] = f;
                }
                all
            };
            let ratio_floor = p.coverage_ratio_floor;
            let objective = |local: &Local, prep: &Prepared, v: usize, x: [f64; 3]| {
                let (sj0, mr0) = local.worst_prepared(prep, local.positions[v]);
                let (sj, mr) = local.worst_prepared(prep, x);
                let floor = if far[v] { p.coverage_hard_floor } else { p.coverage_floor };
                let kept = (sj >= sj0 || sj >= floor) && (mr >= mr0 || mr >= ratio_floor);
                (-c.gap(v as u32, x, local.positions), if kept { 1.0 } else { f64::NEG_INFINITY })
            };
            let moved = sweeper.sweep(positions, freedom, &active, p.evaluations, 1.0, &objective);
            stats.coverage_moves += moved;
            if moved == 0 {
                break;
            }
        }
    }
    stats.min_after = global_min(positions);
    stats
}

/// A node's new position, and its polycube point when it slides on a sharp edge.
pub(crate) type Relocated = ([f64; 3], Option<[f64; 3]>);

/// The compass search of one node from `x0` (`own` its freedom; `nbrs` its neighbours'
/// positions and polycube points) for a higher `eval` = (soft minimum, minimum): its new
/// position (and polycube point for a node on a sharp edge), or None when nothing better was
/// found. A step is kept when the soft minimum rises and the minimum does not fall (or stays
/// at or above `floor`).
pub(crate) fn relocate(
    x0: [f64; 3],
    own: &Freedom,
    nbrs: &mut dyn Iterator<Item = ([f64; 3], Option<[f64; 3]>)>,
    surface: &Surface,
    evaluations: usize,
    floor: f64,
    eval: &dyn Fn([f64; 3]) -> (f64, f64),
) -> Option<Relocated> {
    // The search space: 3D for interior nodes, the tangent plane for surface nodes (moves
    // projected back), the polycube edge's axis for sharp-edge nodes.
    enum Space<'a> {
        Free,
        Tangent,
        Edge(usize, &'a [u32]),
    }
    let (space, origin, dirs): (Space, [f64; 3], Vec<[f64; 3]>) = match own {
        Freedom::Interior => (Space::Free, x0, vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
        Freedom::Fixed => return None,
        Freedom::Surface(b) => match b.slide {
            Slide::Fixed => return None,
            Slide::Surface => {
                let (_, f, _) = surface.bvh.nearest(x0)?;
                let (t1, t2) = tangents(surface.normal(f));
                (Space::Tangent, x0, vec![t1, t2])
            }
            Slide::Edge { axis } => {
                let mut d = [0.0; 3];
                d[axis] = 1.0;
                (Space::Edge(axis, &b.charts), b.polycube, vec![d])
            }
        },
    };
    // Step: a fifth of the shortest edge, measured where the node moves.
    let mut shortest = f64::INFINITY;
    let (mut centroid, mut count) = ([0.0; 3], 0usize);
    for (x, q) in nbrs {
        for k in 0..3 {
            centroid[k] += x[k];
        }
        count += 1;
        let d = match space {
            Space::Edge(axis, _) => match q {
                Some(q) => (q[axis] - origin[axis]).abs(),
                None => continue,
            },
            _ => norm(sub(x, x0)),
        };
        if d > 0.0 {
            shortest = shortest.min(d);
        }
    }
    if !shortest.is_finite() {
        return None;
    }
    let place = |q: [f64; 3]| -> Option<[f64; 3]> {
        match space {
            Space::Free => Some(q),
            Space::Tangent => surface.bvh.nearest(q).map(|r| r.2),
            Space::Edge(_, charts) => on_edge(surface.inverse?, charts, q),
        }
    };
    let (mut f0, mut m0) = eval(x0);
    let mut at = origin;
    let mut best: Option<([f64; 3], [f64; 3])> = None;
    // An interior node first tries its neighbours' centroid and the way there (Laplacian
    // smoothing, kept only when it helps): one move that a tangle of several nodes often needs,
    // and that unit steps along the axes reach only after many sweeps.
    if matches!(space, Space::Free) && count > 0 {
        let c = centroid.map(|x| x / count as f64);
        for t in [1.0, 0.5] {
            let q = [0, 1, 2].map(|k| x0[k] + t * (c[k] - x0[k]));
            let (f, m) = eval(q);
            if f > f0 + 1e-12 && (m >= m0 || m >= floor) {
                (f0, m0, at) = (f, m, q);
                best = Some((q, q));
                break;
            }
        }
    }
    let s0 = 0.2 * shortest;
    let mut step = s0;
    let mut evals = 0;
    while evals < evaluations && step > s0 / 64.0 {
        let mut improved = false;
        'dirs: for d in &dirs {
            for sign in [1.0, -1.0] {
                let q = [0, 1, 2].map(|k| at[k] + sign * step * d[k]);
                evals += 1;
                let Some(x) = place(q) else { continue };
                let (f, m) = eval(x);
                if f > f0 + 1e-12 && (m >= m0 || m >= floor) {
                    (f0, m0) = (f, m);
                    // On the surface the next step starts from the projected point.
                    at = if matches!(space, Space::Tangent) { x } else { q };
                    best = Some((x, q));
                    improved = true;
                    break 'dirs;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    best.map(|(x, q)| (x, matches!(space, Space::Edge(..)).then_some(q)))
}

/// Untangling (Knupp's objective): each interior node of an inverted hex minimises
/// `Σ max(0, β − α_j)` over the corner Jacobian determinants α_j of its hexes, β = 10⁻³ℓ³ (ℓ
/// its mean edge length, at most twice what it was when the untangling started). A corner's determinant is six times a tetrahedron's volume, affine
/// in each node's position, so the objective is convex per node and a compass search finds its
/// minimum (as far as its evaluation budget and smallest step reach); the centre Jacobian,
/// cubic in the position, is left to the quality sweeps. Boundary
/// nodes stay: the surface's quads are already as good as they get. Returns the sweeps run.
#[allow(clippy::too_many_arguments)]
fn untangle(
    positions: &mut [[f64; 3]],
    hexes: &[[u32; 8]],
    freedom: &[Freedom],
    start: &[u32],
    list: &[(u32, u8)],
    nbrs: &[Vec<u32>],
    surface: &Surface,
    p: &OptimiseParams,
) -> usize {
    let n = positions.len();
    let mut passes = 0;
    // β follows the node's mean edge length, but not beyond twice its value before the sweeps:
    // a node that had moved away from its neighbours got a larger β, which pushed it farther
    // still (on diplodocus one ended 6·10¹² model sizes out). (β from the starting length alone
    // changed every mesh's path; homer's minimum went from 0.30 to 0.17.)
    let mean_edge = |pos: &[[f64; 3]], v: usize| {
        nbrs[v].iter().map(|&u| norm(sub(pos[u as usize], pos[v]))).sum::<f64>() / nbrs[v].len().max(1) as f64
    };
    let cap: Vec<f64> = (0..n).into_par_iter().map(|v| 2.0 * mean_edge(positions, v)).collect();
    for _ in 0..p.untangle_passes {
        let inverted: Vec<bool> = hexes
            .par_iter()
            .map(|h| {
                hex_jacobians(&h.map(|u| positions[u as usize]))[..8].iter().any(|[a, b, c]| !(det3(*a, *b, *c) > 0.0))
            })
            .collect();
        let active: Vec<u32> = (0..n as u32)
            .filter(|&v| {
                matches!(freedom[v as usize], Freedom::Interior)
                    && list[start[v as usize] as usize..start[v as usize + 1] as usize]
                        .iter()
                        .any(|&(e, _)| inverted[e as usize])
            })
            .collect();
        if active.is_empty() {
            break;
        }
        passes += 1;
        let mut moved = 0;
        for class in colour_classes(&active, hexes, start, list) {
            let pos: &[[f64; 3]] = positions;
            let moves: Vec<Option<[f64; 3]>> = class
                .par_iter()
                .map(|&v| {
                    let v = v as usize;
                    let l = mean_edge(pos, v).min(cap[v]);
                    let beta = 1e-3 * l * l * l;
                    let mine = &list[start[v] as usize..start[v + 1] as usize];
                    let eval = |x: [f64; 3]| {
                        let mut u = 0.0;
                        for &(e, i) in mine {
                            let mut c = hexes[e as usize].map(|w| pos[w as usize]);
                            c[i as usize] = x;
                            for [a, b, cc] in &hex_jacobians(&c)[..8] {
                                u += (beta - det3(*a, *b, *cc)).max(0.0);
                            }
                        }
                        (-u, -u)
                    };
                    let mut around = nbrs[v].iter().map(|&w| (pos[w as usize], None));
                    relocate(pos[v], &Freedom::Interior, &mut around, surface, p.evaluations, f64::NEG_INFINITY, &eval)
                        .map(|(x, _)| x)
                })
                .collect();
            for (&v, m) in class.iter().zip(moves) {
                if let Some(x) = m {
                    positions[v as usize] = x;
                    moved += 1;
                }
            }
        }
        if moved == 0 {
            break;
        }
    }
    passes
}

/// The surface point of polycube point q on the edge between `charts`: q must lie in every one
/// of them (in one only, it has run past the edge's end into a chart with a reflex corner there).
pub(crate) fn on_edge(inverse: &InverseMap, charts: &[u32], q: [f64; 3]) -> Option<[f64; 3]> {
    let mut first = None;
    for &c in charts {
        let s = inverse.locate_on(&[c], q)?;
        first.get_or_insert(s.position);
    }
    first
}

/// Two unit tangents of the plane with normal n.
pub(crate) fn tangents(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let a = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let t1 = normalize(cross(n, a));
    (t1, cross(n, t1))
}

/// The input surface, for nodes that slide on it.
pub struct Surface<'a> {
    /// Its triangles' hierarchy (projection).
    pub bvh: &'a TriangleBvh,
    /// The mesh.
    pub mesh: &'a TriMesh,
    /// The polycube's inverse map (nodes on sharp edges; None without a polycube).
    pub inverse: Option<&'a InverseMap>,
}

impl Surface<'_> {
    /// Unit normal of triangle f.
    pub fn normal(&self, f: usize) -> [f64; 3] {
        let t = self.mesh.triangles[f].map(|v| self.mesh.positions[v as usize]);
        normalize(cross(sub(t[1], t[0]), sub(t[2], t[0])))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prepared_objective_is_the_full_one_bit_for_bit() {
        // A 2×2×2 block of hexes, jittered, and its centre node moved about.
        let idx = |i: u32, j: u32, k: u32| i + 3 * (j + 3 * k);
        let mut seed = 12345u64;
        let mut jitter = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.3
        };
        let (mut positions, hexes) = geometry::generate::hex_block([2, 2, 2]);
        for p in &mut positions {
            *p = [p[0] + jitter(), p[1] + jitter(), p[2] + jitter()];
        }
        let (start, list) = incidence(positions.len(), &hexes);
        let local = Local { positions: &positions, hexes: &hexes, start: &start, list: &list, k: 20.0 };
        for v in [idx(1, 1, 1) as usize, idx(0, 1, 1) as usize, idx(2, 2, 2) as usize] {
            let prep = local.prepare(v);
            for step in 0..20 {
                let x = positions[v].map(|c| c + 0.05 * step as f64 - 0.4 * jitter());
                let (a, b) = (local.eval(v, x), local.eval_prepared(&prep, x));
                assert_eq!(a.0.to_bits(), b.0.to_bits());
                assert_eq!(a.1.to_bits(), b.1.to_bits());
            }
        }
    }
}

#[cfg(test)]
mod tail_tests {
    use super::tail_threshold;

    /// Three hexes in a row sharing faces (16 nodes, 4 per shared face): the threshold keeps
    /// the worst first and stops before the movable-node budget is exceeded.
    #[test]
    fn the_tail_takes_the_worst_hexes_up_to_its_node_budget() {
        let hexes = [[0, 1, 2, 3, 4, 5, 6, 7], [4, 5, 6, 7, 8, 9, 10, 11], [8, 9, 10, 11, 12, 13, 14, 15]];
        let all = [true; 16];
        let mins = [0.35, 0.1, 0.2];
        let cut = |m: f64| m.next_up();
        // All three fit in 16 nodes: the threshold stays.
        assert_eq!(tail_threshold(&mins, &hexes, &all, 16, 0.4), 0.4);
        // 12 nodes: the worst (1) and then 2 (4 new nodes) fit, 0 does not.
        assert_eq!(tail_threshold(&mins, &hexes, &all, 12, 0.4), cut(0.2));
        // 8 nodes: only the worst; and the worst even when it alone is over the budget.
        assert_eq!(tail_threshold(&mins, &hexes, &all, 8, 0.4), cut(0.1));
        assert_eq!(tail_threshold(&mins, &hexes, &all, 0, 0.4), cut(0.1));
        // Hexes above the threshold never count.
        assert_eq!(tail_threshold(&mins, &hexes, &all, 8, 0.15), 0.15);
        // Only movable nodes count: with hex 0's own four fixed, all three fit in 12.
        let mut some = all;
        some[..4].iter_mut().for_each(|m| *m = false);
        assert_eq!(tail_threshold(&mins, &hexes, &some, 12, 0.4), 0.4);
        // A tie with the last hex taken comes in with it.
        assert!(
            [0.1, 0.1, 0.2].iter().filter(|&&m| m < tail_threshold(&[0.1, 0.1, 0.2], &hexes, &all, 8, 0.4)).count()
                == 2
        );
    }
}
