//! Smoothing of the boundary quads on the input surface, before the interior is placed.
//!
//! The lattice's boundary quads are squares on the polycube; through the inverse map they take
//! on its distortion, and where it is strong a quad folds over or narrows to a sliver — which
//! no placement of the interior repairs, since a hex with that face is bad however its other
//! nodes sit. So the boundary nodes are first relaxed on the surface: each moves halfway to
//! the mean of its quad neighbours and is projected back to the nearest surface point. A node
//! on a sharp polycube edge ([`Slide::Edge`]) keeps to it: the projected point goes to the
//! polycube by the forward map, only its coordinate along the edge is kept, and the inverse
//! map gives its surface position; corners of sharp edges stay. Every position is a point of
//! the input surface. A move is kept only when the worst corner of the node's quads — the sine of its
//! angle, signed by the surface normal — does not fall below min(its value before, `floor`).
//! All nodes move at once from the previous positions (Jacobi), so the result does not depend
//! on the thread count.

use geometry::TriMesh;
use geometry::closest::TriangleBvh;
use geometry::vec3::{cross, dot, norm, sub};
use polycube::InverseMap;
use rayon::prelude::*;
use serde::Serialize;

use crate::placement::{BoundaryNode, Slide};

/// What [`smooth_surface`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SurfaceStats {
    /// Iterations run.
    pub iterations: usize,
    /// Quad corners folded over (sine ≤ 0 against the surface normal) before and after.
    pub folded_before: usize,
    /// After.
    pub folded_after: usize,
    /// Smallest corner sine before and after.
    pub min_sine_before: f64,
    /// After.
    pub min_sine_after: f64,
}

/// Barycentric coordinates of q (on or near triangle abc).
fn barycentric(q: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (e0, e1, e2) = (sub(b, a), sub(c, a), sub(q, a));
    let (d00, d01, d11, d20, d21) = (dot(e0, e0), dot(e0, e1), dot(e1, e1), dot(e2, e0), dot(e2, e1));
    let den = d00 * d11 - d01 * d01;
    if den == 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    let b = [1.0 - v - w, v, w].map(|x| x.max(0.0));
    let s: f64 = b.iter().sum();
    b.map(|x| x / s)
}

/// A node as the quad measures see it: position, surface normal, and whether it is on a sharp
/// polycube edge (where its own normal is one side's, or either).
pub(crate) type NodeView = ([f64; 3], [f64; 3], bool);

/// (sine, 2D mean ratio 2(e₁×e₂)·n/(|e₁|²+|e₂|²)) at each corner of quad q, signed by the
/// surface normal under the corner: the corner node's own, or for a node on a sharp edge the
/// normal of the quad's next node off it (the quad's side of the crease).
pub(crate) fn corner_measures(q: &[u32; 4], at: &dyn Fn(u32) -> NodeView) -> [(f64, f64); 4] {
    let x = q.map(at);
    [0, 1, 2, 3].map(|i| {
        let n = if !x[i].2 {
            x[i].1
        } else {
            [1, 3, 2].iter().map(|&d| x[(i + d) % 4]).find(|y| !y.2).map_or_else(
                || {
                    let d = cross(sub(x[2].0, x[0].0), sub(x[3].0, x[1].0));
                    let l = norm(d);
                    if l > 0.0 { d.map(|c| c / l) } else { d }
                },
                |y| y.1,
            )
        };
        let (a, b) = (sub(x[(i + 1) % 4].0, x[i].0), sub(x[(i + 3) % 4].0, x[i].0));
        let (la, lb) = (norm(a), norm(b));
        let area = dot(cross(a, b), n);
        let sine = if la * lb > 0.0 { area / (la * lb) } else { 0.0 };
        let ratio = if la * la + lb * lb > 0.0 { 2.0 * area / (la * la + lb * lb) } else { 0.0 };
        (sine, ratio)
    })
}

/// Whether each node is on a sharp polycube edge.
fn crease_flags(nodes: &[Option<BoundaryNode>]) -> Vec<bool> {
    nodes.iter().map(|b| b.as_ref().is_some_and(|b| b.slide != Slide::Surface)).collect()
}

/// The corner sines of [`corner_measures`].
fn corner_sines(q: &[u32; 4], at: &dyn Fn(u32) -> NodeView) -> [f64; 4] {
    corner_measures(q, at).map(|m| m.0)
}

/// Relaxes the boundary nodes (`pos` and `nodes` indexed by node; interior entries are
/// ignored) of the boundary `quads` on `input`. Nodes on polycube edges need the polycube's
/// chart of each face and its inverse map (`polycube`); without them they stay.
#[allow(clippy::too_many_arguments)]
pub fn smooth_surface(
    pos: &mut [[f64; 3]],
    nodes: &mut [Option<BoundaryNode>],
    quads: &[[u32; 4]],
    input: &TriMesh,
    bvh: &TriangleBvh,
    polycube: Option<(&[u32], &InverseMap)>,
    iterations: usize,
    floor: f64,
) -> SurfaceStats {
    let n = pos.len();
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut quads_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (k, q) in quads.iter().enumerate() {
        for i in 0..4 {
            nbrs[q[i] as usize].push(q[(i + 1) % 4]);
            nbrs[q[i] as usize].push(q[(i + 3) % 4]);
            quads_of[q[i] as usize].push(k as u32);
        }
    }
    for l in &mut nbrs {
        l.sort_unstable();
        l.dedup();
    }
    let face_normal = |f: usize| {
        let t = input.triangles[f].map(|v| input.positions[v as usize]);
        let nf = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let l = norm(nf);
        if l > 0.0 { nf.map(|x| x / l) } else { nf }
    };
    let on: Vec<bool> = nodes.iter().map(Option::is_some).collect();
    let crease = crease_flags(nodes);
    let normals = |pos: &[[f64; 3]]| -> Vec<[f64; 3]> {
        (0..n)
            .into_par_iter()
            .map(|v| if on[v] { bvh.nearest(pos[v]).map_or([0.0; 3], |(_, f, _)| face_normal(f)) } else { [0.0; 3] })
            .collect()
    };
    let census = |pos: &[[f64; 3]], normal: &[[f64; 3]]| {
        let at = |u: u32| (pos[u as usize], normal[u as usize], crease[u as usize]);
        let s: Vec<f64> = quads.iter().flat_map(|q| corner_sines(q, &at)).collect();
        (s.iter().filter(|&&x| x <= 0.0).count(), s.iter().copied().fold(f64::INFINITY, f64::min))
    };
    let mut normal = normals(pos);
    let (folded_before, min_sine_before) = census(pos, &normal);
    let mut stats = SurfaceStats { folded_before, min_sine_before, ..Default::default() };
    // The worst corner of v's quads with v at x (surface normal nv there).
    let worst = |v: usize, x: [f64; 3], nv: [f64; 3], pos: &[[f64; 3]], normal: &[[f64; 3]]| {
        let at = |u: u32| {
            if u as usize == v { (x, nv, crease[v]) } else { (pos[u as usize], normal[u as usize], crease[u as usize]) }
        };
        quads_of[v].iter().flat_map(|&k| corner_sines(&quads[k as usize], &at)).fold(f64::INFINITY, f64::min)
    };
    for _ in 0..iterations {
        // (position, polycube point, surface normal) of each node that moves.
        type Move = Option<([f64; 3], [f64; 3], [f64; 3])>;
        let moves: Vec<Move> = (0..n)
            .into_par_iter()
            .map(|v| {
                let b = nodes[v].as_ref()?;
                if b.slide == Slide::Fixed || nbrs[v].is_empty() {
                    return None;
                }
                let mut mean = [0.0; 3];
                for &u in &nbrs[v] {
                    for k in 0..3 {
                        mean[k] += pos[u as usize][k];
                    }
                }
                let mean = mean.map(|m| m / nbrs[v].len() as f64);
                let target = [0, 1, 2].map(|k| 0.5 * (pos[v][k] + mean[k]));
                let (_, f, q) = bvh.nearest(target)?;
                let (x, face, p) = match b.slide {
                    Slide::Edge { axis } => {
                        let (chart_of_face, inverse) = polycube?;
                        if !b.charts.contains(&chart_of_face[f]) {
                            return None;
                        }
                        let t = input.triangles[f].map(|v| input.positions[v as usize]);
                        let mut p = b.polycube;
                        p[axis] = inverse.polycube_point(f as u32, barycentric(q, t[0], t[1], t[2]))[axis];
                        let x = crate::optimise::on_edge(inverse, &b.charts, p)?;
                        let face = bvh.nearest(x).map_or(f, |r| r.1);
                        (x, face, p)
                    }
                    _ => (q, f, b.polycube),
                };
                let sp_position = x;
                let before = worst(v, pos[v], normal[v], pos, &normal);
                let nv = face_normal(face);
                let after = worst(v, sp_position, nv, pos, &normal);
                (after >= before.min(floor)).then_some((sp_position, p, nv))
            })
            .collect();
        let mut moved = 0;
        for (v, m) in moves.into_iter().enumerate() {
            if let (Some((x, p, nv)), Some(b)) = (m, nodes[v].as_mut()) {
                pos[v] = x;
                b.polycube = p;
                normal[v] = nv;
                moved += 1;
            }
        }
        stats.iterations += 1;
        if moved == 0 {
            break;
        }
    }
    normal = normals(pos);
    (stats.folded_after, stats.min_sine_after) = census(pos, &normal);
    stats
}

/// Parameters of [`optimise_quads`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct QuadOptimiseParams {
    /// Sweeps (0: none).
    pub passes: usize,
    /// Sharpness of the soft minimum.
    pub sharpness: f64,
    /// Objective evaluations per node and sweep at most.
    pub evaluations: usize,
    /// A move may lower a node's worst corner when it stays at or above this.
    pub floor: f64,
}

impl Default for QuadOptimiseParams {
    fn default() -> Self {
        QuadOptimiseParams { passes: 10, sharpness: 20.0, evaluations: 40, floor: 0.8 }
    }
}

/// Raises the worst corner of the boundary quads on the surface: each movable node (in
/// colour classes, no two sharing a quad, each class in parallel) takes the compass search of
/// [`crate::optimise`] on the soft minimum of its quads' corner sines and 2D mean ratios
/// 2(e₁×e₂)·n/(|e₁|²+|e₂|²), signed by the surface normal at each corner. Returns the
/// number of moves kept.
pub fn optimise_quads(
    pos: &mut [[f64; 3]],
    nodes: &mut [Option<BoundaryNode>],
    quads: &[[u32; 4]],
    surface: &crate::optimise::Surface,
    p: &QuadOptimiseParams,
) -> usize {
    use crate::optimise::{Freedom, colour_classes, incidence, relocate, soft_min};
    let n = pos.len();
    let (start, list) = incidence(n, quads);
    let mut normal: Vec<[f64; 3]> = (0..n)
        .into_par_iter()
        .map(|v| {
            if nodes[v].is_some() {
                surface.bvh.nearest(pos[v]).map_or([0.0; 3], |(_, f, _)| surface.normal(f))
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let crease = crease_flags(nodes);
    let movable: Vec<u32> =
        (0..n as u32).filter(|&v| nodes[v as usize].as_ref().is_some_and(|b| b.slide != Slide::Fixed)).collect();
    let classes = colour_classes(&movable, quads, &start, &list);
    let mut moved = 0;
    for _ in 0..p.passes {
        let mut moved_this = 0;
        for class in &classes {
            type Move = Option<([f64; 3], Option<[f64; 3]>, [f64; 3])>;
            let moves: Vec<Move> = class
                .par_iter()
                .map(|&v| {
                    let v = v as usize;
                    let b = nodes[v].as_ref()?;
                    let own = Freedom::Surface(b.clone());
                    let mine = &list[start[v] as usize..start[v + 1] as usize];
                    let eval = |x: [f64; 3]| {
                        let nv = surface.bvh.nearest(x).map_or(normal[v], |(_, f, _)| surface.normal(f));
                        let at = |u: u32| {
                            if u as usize == v {
                                (x, nv, crease[v])
                            } else {
                                (pos[u as usize], normal[u as usize], crease[u as usize])
                            }
                        };
                        let mut vals = [0.0f64; 8 * 16];
                        let (mut k, mut min) = (0, f64::INFINITY);
                        for &(e, _) in mine {
                            for (sine, ratio) in corner_measures(&quads[e as usize], &at) {
                                min = min.min(sine);
                                if k + 1 < vals.len() {
                                    vals[k] = sine;
                                    vals[k + 1] = ratio;
                                    k += 2;
                                }
                            }
                        }
                        let lowest = vals[..k].iter().copied().fold(min, f64::min);
                        (soft_min(&vals[..k], lowest, p.sharpness), min)
                    };
                    let mut around = mine.iter().flat_map(|&(e, i)| {
                        let q = quads[e as usize];
                        // Surface nodes do not keep their polycube point up to date.
                        [q[(i as usize + 1) % 4], q[(i as usize + 3) % 4]].map(|u| {
                            let poly = nodes[u as usize]
                                .as_ref()
                                .filter(|bu| bu.slide != Slide::Surface)
                                .map(|bu| bu.polycube);
                            (pos[u as usize], poly)
                        })
                    });
                    let (x, poly) = relocate(pos[v], &own, &mut around, surface, p.evaluations, p.floor, &eval)?;
                    let nv = surface.bvh.nearest(x).map_or(normal[v], |(_, f, _)| surface.normal(f));
                    Some((x, poly, nv))
                })
                .collect();
            for (&v, m) in class.iter().zip(moves) {
                if let Some((x, poly, nv)) = m {
                    pos[v as usize] = x;
                    normal[v as usize] = nv;
                    if let (Some(q), Some(b)) = (poly, nodes[v as usize].as_mut()) {
                        b.polycube = q;
                    }
                    moved_this += 1;
                }
            }
        }
        moved += moved_this;
        if moved_this == 0 {
            break;
        }
    }
    moved
}
