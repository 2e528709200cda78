//! Optimisation-based smoothing (thesis 7.3): each vertex of a tet that misses the quality
//! targets is moved to lower the local objective
//!
//! `Σ_{η ∈ star} max(1/Q_η − q, 0)^p  +  Σ_{η ∈ star} s_η²`,
//!
//! the thesis' Joe–Liu objective (Q the Joe–Liu parameter, q and p its parameters) plus the
//! squared [`crate::guard::badness`] `s_η`, which ties the search to the dihedral-angle targets
//! the Joe–Liu term alone does not see. Interior vertices move in 3D, sheet vertices in their
//! tangent plane (the interface keeps its place and, to first order, the volumes), line vertices
//! along their line; junctions stay. The search is a compass search (derivative-free: the
//! objective has kinks where a tet crosses a target). Vertices are processed in colour classes
//! (no two in a class share a tet) so a class is optimised in parallel with exact local
//! objectives, deterministically.

use crate::guard::{Thresholds, badness};
use crate::vertex_class::{VertexClass, VertexClasses};
use geometry::quality::tet_joe_liu;
use geometry::vec3::{cross, norm, normalize, sub};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Parameters of [`optimise_vertices`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OptimiseParams {
    /// Passes over the vertices of bad tets.
    pub passes: usize,
    /// q of the Joe–Liu objective: tets with Q ≥ 1/q do not count.
    pub q: f64,
    /// p of the Joe–Liu objective.
    pub p: f64,
    /// Objective evaluations per vertex at most.
    pub evaluations: usize,
}

impl Default for OptimiseParams {
    fn default() -> Self {
        OptimiseParams { passes: 4, q: 2.0, p: 2.0, evaluations: 80 }
    }
}

/// What [`optimise_vertices`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct OptimiseStats {
    /// Passes run.
    pub passes: usize,
    /// Tets missing the targets before the first pass.
    pub bad_before: usize,
    /// After the last.
    pub bad_after: usize,
    /// Vertex relocations kept over all passes.
    pub moved: usize,
}

fn objective(x: &[[f64; 3]; 4], targets: &Thresholds, p: &OptimiseParams) -> f64 {
    let s = badness(x, targets);
    if s.is_infinite() {
        return f64::INFINITY;
    }
    let q = tet_joe_liu(x);
    let excess = (1.0 / q - p.q).max(0.0);
    // (most tets of a star count nothing: skip the power there, 0^p = 0 for p > 0)
    let term = if excess == 0.0 && p.p > 0.0 { 0.0 } else { excess.powf(p.p) };
    term + s * s
}

/// Tets missing the targets, in order.
pub fn bad_tets(mesh: &TetMesh, targets: &Thresholds) -> Vec<u32> {
    (0..mesh.cells.len() as u32)
        .into_par_iter()
        .with_min_len(1 << 12)
        .filter(|&t| badness(&mesh.corners(t as usize), targets) > 0.0)
        .collect()
}

/// How far the optimisation may take a vertex off its interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freedom {
    /// Sheet vertices in their tangent plane, line vertices along their line, junctions stay.
    OnInterfaces,
    /// Every vertex not held fixed moves in 3D: the last resort for tets the constrained moves
    /// cannot repair (the interfaces move by a fraction of an edge there; the volume correction
    /// after it restores the volumes).
    Free,
}

/// Directions a vertex may move in (empty: it stays).
fn directions(v: usize, mesh: &TetMesh, classes: &VertexClasses, normal: [f64; 3], freedom: Freedom) -> Vec<[f64; 3]> {
    let free = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if freedom == Freedom::Free && classes.class[v] != VertexClass::Fixed {
        return free.to_vec();
    }
    match classes.class[v] {
        VertexClass::Interior => free.to_vec(),
        VertexClass::Sheet(_) => {
            if norm(normal) == 0.0 {
                return Vec::new();
            }
            let n = normalize(normal);
            let helper = if n[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
            let a = normalize(cross(n, helper));
            vec![a, cross(n, a)]
        }
        VertexClass::Line(_) => {
            let nb = classes.surface_neighbours.row(v);
            if nb.len() != 2 {
                return Vec::new();
            }
            let d = sub(mesh.positions[nb[1] as usize], mesh.positions[nb[0] as usize]);
            if norm(d) == 0.0 { Vec::new() } else { vec![normalize(d)] }
        }
        VertexClass::Junction | VertexClass::Fixed => Vec::new(),
    }
}

/// Compass search for vertex `v` with its neighbours fixed; the new position if it improves.
fn relocate(
    v: usize,
    mesh: &TetMesh,
    stars: &Csr,
    dirs: &[[f64; 3]],
    targets: &Thresholds,
    p: &OptimiseParams,
    allowed: &Allowed<'_>,
) -> Option<[f64; 3]> {
    let star = stars.row(v);
    let x0 = mesh.positions[v];
    if !allowed(v as u32, x0) {
        return None; // (never the case in the coarsening; a move would not be judged fairly)
    }
    let eval = |x: [f64; 3]| -> f64 {
        if !allowed(v as u32, x) {
            return f64::INFINITY;
        }
        star.iter()
            .map(|&t| {
                let c = mesh.cells[t as usize];
                objective(&c.map(|w| if w as usize == v { x } else { mesh.positions[w as usize] }), targets, p)
            })
            .sum()
    };
    // step: a tenth of the mean distance to the star's other vertices
    let (mut sum, mut cnt) = (0.0, 0usize);
    for &t in star {
        for w in mesh.cells[t as usize] {
            if w as usize != v {
                sum += norm(sub(mesh.positions[w as usize], x0));
                cnt += 1;
            }
        }
    }
    let mut step = 0.1 * sum / cnt.max(1) as f64;
    let min_step = step * 1e-3;
    let f0 = eval(x0);
    let (mut x, mut f) = (x0, f0);
    let mut evals = 1;
    while step > min_step && evals < p.evaluations {
        let mut improved = false;
        for d in dirs {
            for sgn in [1.0, -1.0] {
                let y = std::array::from_fn(|k| x[k] + sgn * step * d[k]);
                let fy = eval(y);
                evals += 1;
                if fy < f {
                    (x, f) = (y, fy);
                    improved = true;
                    break;
                }
            }
            if improved {
                break;
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    // keep only a real gain, and never a worse tet against the targets
    if !(f < f0 * (1.0 - 1e-9)) {
        return None;
    }
    let worse = star.iter().any(|&t| {
        let c = mesh.cells[t as usize];
        let before = c.map(|w| mesh.positions[w as usize]);
        let after = c.map(|w| if w as usize == v { x } else { mesh.positions[w as usize] });
        badness(&after, targets) > badness(&before, targets) && badness(&after, targets) > 0.0
    });
    // a move that trades one tet's badness for another's lowered the sum; accept it only when
    // the worst tet of the star improved too
    if worse {
        let worst = |pos: [f64; 3]| -> f64 {
            star.iter()
                .map(|&t| {
                    let c = mesh.cells[t as usize];
                    badness(&c.map(|w| if w as usize == v { pos } else { mesh.positions[w as usize] }), targets)
                })
                .fold(0.0, f64::max)
        };
        if !(worst(x) < worst(x0)) {
            return None;
        }
    }
    Some(x)
}

/// Where a vertex may go besides its [`Freedom`]: `allowed(v, x)` false rules position `x` of
/// vertex `v` out.
pub type Allowed<'a> = dyn Fn(u32, [f64; 3]) -> bool + Sync + 'a;

/// Greedy colouring of `vertices` so that no two of one colour share a tet; the classes in
/// colour order, each in vertex order.
fn colour_classes(vertices: &[u32], mesh: &TetMesh, stars: &Csr) -> Vec<Vec<u32>> {
    const NONE: u32 = u32::MAX;
    let mut colour = vec![NONE; mesh.positions.len()];
    let mut classes: Vec<Vec<u32>> = Vec::new();
    let mut used: Vec<u32> = Vec::new();
    for &v in vertices {
        used.clear();
        for &t in stars.row(v as usize) {
            for w in mesh.cells[t as usize] {
                if colour[w as usize] != NONE {
                    used.push(colour[w as usize]);
                }
            }
        }
        used.sort_unstable();
        used.dedup();
        let c = (0..).find(|c| used.binary_search(c).is_err()).unwrap_or(0);
        colour[v as usize] = c;
        if classes.len() <= c as usize {
            classes.resize(c as usize + 1, Vec::new());
        }
        classes[c as usize].push(v);
    }
    classes
}

/// Relocates the movable vertices of the tets missing `targets` (see the module docs).
/// `normals`: per vertex the sheet normal ([`crate::vertex_class::sheet_normals`]); `candidates`:
/// a superset of the tets missing the targets (all tets, or what an earlier call returned when
/// only guarded moves happened since: those never make a tet bad). Returns the statistics and
/// the tets still missing the targets.
#[allow(clippy::too_many_arguments)]
pub fn optimise_vertices(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    normals: &[[f64; 3]],
    targets: &Thresholds,
    p: &OptimiseParams,
    freedom: Freedom,
    candidates: &[u32],
) -> (OptimiseStats, Vec<u32>) {
    let select = |x: &[[f64; 3]; 4]| badness(x, targets) > 0.0;
    optimise_where(mesh, stars, classes, normals, targets, p, freedom, candidates, &select, &|_, _| true)
}

/// Relocates the movable vertices of the tets among `candidates` whose Joe–Liu parameter is
/// below 1/q — the tets the objective counts — on the same objective and under the same guard:
/// raises the quality of tets that meet the targets (an edge collapse next to them may then
/// meet them too). Positions `allowed` rules out are never taken (the coarsening keeps
/// interface vertices within its quadric tolerance so). Returns the statistics and the tets
/// still below 1/q.
#[allow(clippy::too_many_arguments)]
pub fn relax_vertices(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    normals: &[[f64; 3]],
    targets: &Thresholds,
    p: &OptimiseParams,
    freedom: Freedom,
    candidates: &[u32],
    allowed: &Allowed<'_>,
) -> (OptimiseStats, Vec<u32>) {
    let limit = 1.0 / p.q;
    let select = |x: &[[f64; 3]; 4]| tet_joe_liu(x) < limit;
    optimise_where(mesh, stars, classes, normals, targets, p, freedom, candidates, &select, allowed)
}

#[allow(clippy::too_many_arguments)]
fn optimise_where(
    mesh: &mut TetMesh,
    stars: &Csr,
    classes: &VertexClasses,
    normals: &[[f64; 3]],
    targets: &Thresholds,
    p: &OptimiseParams,
    freedom: Freedom,
    candidates: &[u32],
    select: &(dyn Fn(&[[f64; 3]; 4]) -> bool + Sync),
    allowed: &Allowed<'_>,
) -> (OptimiseStats, Vec<u32>) {
    let mut stats = OptimiseStats::default();
    let still_bad = |mesh: &TetMesh, tets: &[u32]| -> Vec<u32> {
        tets.par_iter().copied().filter(|&t| select(&mesh.corners(t as usize))).collect()
    };
    let mut bad = still_bad(mesh, candidates);
    stats.bad_before = bad.len();
    for _ in 0..p.passes {
        if bad.is_empty() {
            break;
        }
        stats.passes += 1;
        let mut verts: Vec<u32> = bad.iter().flat_map(|&t| mesh.cells[t as usize]).collect();
        verts.sort_unstable();
        verts.dedup();
        verts.retain(|&v| classes.class[v as usize] != VertexClass::Fixed);
        let mut moved: Vec<u32> = Vec::new();
        for class in colour_classes(&verts, mesh, stars) {
            let m = &*mesh;
            let new: Vec<(u32, [f64; 3])> = class
                .par_iter()
                .filter_map(|&v| {
                    let dirs = directions(v as usize, m, classes, normals[v as usize], freedom);
                    if dirs.is_empty() {
                        return None;
                    }
                    relocate(v as usize, m, stars, &dirs, targets, p, allowed).map(|x| (v, x))
                })
                .collect();
            for (v, x) in new {
                mesh.positions[v as usize] = x;
                moved.push(v);
            }
        }
        stats.moved += moved.len();
        // a relocation may trade a good tet for a better worst one: look at every moved star
        let mut look: Vec<u32> = moved.iter().flat_map(|&v| stars.row(v as usize).iter().copied()).collect();
        look.extend_from_slice(&bad);
        look.sort_unstable();
        look.dedup();
        bad = still_bad(mesh, &look);
        if moved.is_empty() {
            break;
        }
    }
    stats.bad_after = bad.len();
    (stats, bad)
}
