//! The polycube structure of a valid chart decomposition: chart boundary loops split at the
//! corners into polycube edges, one coordinate per chart along its axis, corner positions and
//! the chart polygons.
//!
//! Chart c of direction ±e_a lies in the plane x_a = h_c. An edge between charts c and c′ runs
//! along the third axis b from corner P to corner Q, whose b-coordinates are the heights of
//! the third charts at P and Q. The heights solve, per axis,
//!
//!   min Σ_c A_c (h_c − m_c)²  subject to  σ_PQ (h_{c_Q} − h_{c_P}) ≥ δ for every edge,
//!
//! with m_c the area-weighted mean coordinate of the chart's vertices, A_c its area, σ_PQ the
//! sign of (x_Q − x_P)·e_b on the mesh and δ = 1 % of the bounding-box diagonal: every
//! polycube edge gets positive length in the direction the surface runs, rather than whatever
//! averaging gives. The problem is a small convex QP with difference constraints; it is solved
//! by Hildreth's dual coordinate ascent after a topological sort has shown the constraints
//! acyclic (a cycle means no such heights exist, and is reported).
//!
//! Coordinates are in the segmentation's frame (X, Y, Z = its rows).

use geometry::vec3::{dot, norm, sub};
use geometry::{Topology, TriMesh};
use serde::Serialize;

use crate::charts::Charts;

/// One polycube edge: the boundary curve between two charts from one corner to the next.
#[derive(Debug, Clone, Serialize)]
pub struct PolycubeEdge {
    /// The two charts (the first traverses the curve in its boundary orientation).
    pub charts: [u32; 2],
    /// Corner vertices at the start and end.
    pub corners: [u32; 2],
    /// The mesh vertices along the curve, start and end corners included.
    #[serde(skip)]
    pub path: Vec<u32>,
    /// Axis the edge runs along (0, 1, 2).
    pub axis: usize,
}

/// The boundary loop of a chart split into its edges, in boundary order.
#[derive(Debug, Clone, Serialize)]
pub struct ChartLoop {
    /// Indices into [`Structure::edges`], in order around the chart (counter-clockwise seen
    /// from outside), each with whether the chart traverses it backwards.
    pub edges: Vec<(usize, bool)>,
}

/// The polycube.
#[derive(Debug, Clone, Serialize)]
pub struct Structure {
    /// Height of every chart along its axis (frame coordinates).
    pub heights: Vec<f64>,
    /// Polycube edges.
    pub edges: Vec<PolycubeEdge>,
    /// Each chart's loop.
    pub loops: Vec<ChartLoop>,
    /// Position of every corner vertex (frame coordinates), by vertex.
    #[serde(skip)]
    pub corner_position: std::collections::BTreeMap<u32, [f64; 3]>,
    /// The shortest polycube edge (positive when the structure is valid).
    pub min_edge_length: f64,
    /// The minimum edge length asked for (δ).
    pub delta: f64,
}

/// Why no structure exists.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "problem", rename_all = "kebab-case")]
pub enum StructureProblem {
    /// A chart's boundary is not one simple loop through corners.
    BadLoop {
        /// The chart.
        chart: u32,
    },
    /// The three charts at an edge's ends do not run along one third axis.
    BadEdge {
        /// The two charts of the edge.
        charts: [u32; 2],
    },
    /// The ordering constraints of one axis form a cycle.
    InconsistentOrder {
        /// The axis.
        axis: usize,
    },
    /// An edge ends on the same chart at both ends (it would have length zero).
    ZeroEdge {
        /// The two charts of the edge.
        charts: [u32; 2],
        /// The chart at both ends.
        end_chart: u32,
    },
}

/// Axis and sign of a direction index.
fn axis(d: u32) -> usize {
    (d / 2) as usize
}

/// Builds the structure of a valid chart decomposition (see [`crate::constraints`]).
pub fn structure(
    mesh: &TriMesh,
    topo: &Topology,
    ch: &Charts,
    frame: &[[f64; 3]; 3],
) -> Result<Structure, StructureProblem> {
    let k = ch.len();
    let is_corner = {
        let mut m = vec![false; mesh.num_vertices()];
        ch.corners.iter().for_each(|c| m[c.vertex as usize] = true);
        m
    };
    let corner_charts: std::collections::HashMap<u32, &Vec<u32>> =
        ch.corners.iter().map(|c| (c.vertex, &c.charts)).collect();
    // Boundary half-edges of each chart in face orientation: (from, to, other chart).
    let mut half: Vec<Vec<(u32, u32, u32)>> = vec![Vec::new(); k];
    for (f, tri) in mesh.triangles.iter().enumerate() {
        let c = ch.of_face[f];
        for j in 0..3 {
            let e = topo.face_edges[f][j] as usize;
            let other = topo.edge_faces.row(e).iter().map(|&g| g as usize).find(|&g| g != f);
            if let Some(g) = other {
                let cg = ch.of_face[g];
                if cg != c {
                    half[c as usize].push((tri[j], tri[(j + 1) % 3], cg));
                }
            }
        }
    }
    let mut edges: Vec<PolycubeEdge> = Vec::new();
    let mut edge_key: std::collections::HashMap<(u32, u32, u32, u32), usize> = std::collections::HashMap::new();
    let mut loops = Vec::with_capacity(k);
    for c in 0..k {
        let h = &half[c];
        let mut next: std::collections::HashMap<u32, usize> = std::collections::HashMap::with_capacity(h.len());
        for (i, &(a, _, _)) in h.iter().enumerate() {
            if next.insert(a, i).is_some() {
                return Err(StructureProblem::BadLoop { chart: c as u32 });
            }
        }
        // Walk the loop from a corner.
        let Some(start) = h.iter().position(|&(a, _, _)| is_corner[a as usize]) else {
            return Err(StructureProblem::BadLoop { chart: c as u32 });
        };
        let mut order = Vec::with_capacity(h.len());
        let mut i = start;
        loop {
            order.push(i);
            let Some(&j) = next.get(&h[i].1) else {
                return Err(StructureProblem::BadLoop { chart: c as u32 });
            };
            i = j;
            if i == start {
                break;
            }
            if order.len() > h.len() {
                return Err(StructureProblem::BadLoop { chart: c as u32 });
            }
        }
        if order.len() != h.len() {
            return Err(StructureProblem::BadLoop { chart: c as u32 });
        }
        // Split at corners.
        let mut chart_loop = Vec::new();
        let mut path = vec![h[order[0]].0];
        let mut other = h[order[0]].2;
        for (n, &i) in order.iter().enumerate() {
            let (_, b, o) = h[i];
            if o != other {
                return Err(StructureProblem::BadLoop { chart: c as u32 });
            }
            path.push(b);
            let last = n + 1 == order.len();
            if is_corner[b as usize] {
                let (p, q) = (path[0], b);
                let key = if (c as u32) < other { (c as u32, other, p, q) } else { (other, c as u32, q, p) };
                let idx = match edge_key.get(&key) {
                    Some(&idx) => idx,
                    None => {
                        let idx = edges.len();
                        let third = |v: u32| -> Option<u32> {
                            corner_charts.get(&v)?.iter().copied().find(|&x| x != c as u32 && x != other)
                        };
                        let (tp, tq) = match (third(p), third(q)) {
                            (Some(a), Some(b)) => (a, b),
                            _ => return Err(StructureProblem::BadEdge { charts: [c as u32, other] }),
                        };
                        let ax = axis(ch.direction[tp as usize]);
                        if ax != axis(ch.direction[tq as usize])
                            || ax == axis(ch.direction[c])
                            || ax == axis(ch.direction[other as usize])
                        {
                            return Err(StructureProblem::BadEdge { charts: [c as u32, other] });
                        }
                        if tp == tq {
                            return Err(StructureProblem::ZeroEdge { charts: [c as u32, other], end_chart: tp });
                        }
                        edges.push(PolycubeEdge {
                            charts: [c as u32, other],
                            corners: [p, q],
                            path: path.clone(),
                            axis: ax,
                        });
                        edge_key.insert(key, idx);
                        idx
                    }
                };
                chart_loop.push((idx, edges[idx].charts[0] != c as u32));
                path = vec![b];
                if !last {
                    other = h[order[n + 1]].2;
                }
            }
        }
        loops.push(ChartLoop { edges: chart_loop });
    }
    // Heights.
    let diag = {
        let bb = mesh.bounding_box();
        norm(sub(bb.max, bb.min))
    };
    let delta = 0.01 * diag;
    let frame_coord = |v: u32, a: usize| dot(mesh.positions[v as usize], frame[a]);
    let areas = mesh.face_areas();
    let mut m = vec![0.0; k];
    let mut w = vec![0.0; k];
    for (f, tri) in mesh.triangles.iter().enumerate() {
        let c = ch.of_face[f] as usize;
        let a = axis(ch.direction[c]);
        let mean = tri.iter().map(|&v| frame_coord(v, a)).sum::<f64>() / 3.0;
        m[c] += areas[f] * mean;
        w[c] += areas[f];
    }
    for c in 0..k {
        m[c] /= w[c].max(f64::MIN_POSITIVE);
    }
    // Constraints h[hi] − h[lo] ≥ δ, per axis.
    let mut cons: Vec<Vec<(usize, usize)>> = vec![Vec::new(); 3];
    for e in &edges {
        let [p, q] = e.corners;
        let third = |v: u32| {
            corner_charts[&v].iter().copied().find(|&x| x != e.charts[0] && x != e.charts[1]).unwrap_or(0) as usize
        };
        let (tp, tq) = (third(p), third(q));
        let d = frame_coord(q, e.axis) - frame_coord(p, e.axis);
        cons[e.axis].push(if d >= 0.0 { (tp, tq) } else { (tq, tp) });
    }
    let mut heights = m.clone();
    for (ax, cs) in cons.iter().enumerate() {
        if has_cycle(k, cs) {
            return Err(StructureProblem::InconsistentOrder { axis: ax });
        }
        hildreth(&mut heights, &m, &w, cs, delta);
    }
    let mut corner_position = std::collections::BTreeMap::new();
    for c in &ch.corners {
        let mut p = [0.0; 3];
        for &x in &c.charts {
            p[axis(ch.direction[x as usize])] = heights[x as usize];
        }
        corner_position.insert(c.vertex, p);
    }
    let min_edge_length = edges
        .iter()
        .map(|e| norm(sub(corner_position[&e.corners[1]], corner_position[&e.corners[0]])))
        .fold(f64::INFINITY, f64::min);
    Ok(Structure { heights, edges, loops, corner_position, min_edge_length, delta })
}

/// Whether the constraint graph (lo → hi) has a cycle (Kahn's algorithm).
fn has_cycle(n: usize, cons: &[(usize, usize)]) -> bool {
    let mut indeg = vec![0usize; n];
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(lo, hi) in cons {
        out[lo].push(hi);
        indeg[hi] += 1;
    }
    let mut stack: Vec<usize> = (0..n).filter(|&i| indeg[i] == 0).collect();
    let mut seen = 0;
    while let Some(i) = stack.pop() {
        seen += 1;
        for &j in &out[i] {
            indeg[j] -= 1;
            if indeg[j] == 0 {
                stack.push(j);
            }
        }
    }
    seen < n
}

/// min Σ w (h − m)² s.t. h[hi] − h[lo] ≥ δ by Hildreth's method (dual coordinate ascent):
/// exact at convergence for a feasible (acyclic) system.
fn hildreth(h: &mut [f64], m: &[f64], w: &[f64], cons: &[(usize, usize)], delta: f64) {
    if cons.is_empty() {
        return;
    }
    // h starts at m (the caller's); only this axis' charts move.
    let mut lambda = vec![0.0; cons.len()];
    let scale = m.iter().map(|v| v.abs()).fold(delta, f64::max);
    for _ in 0..100_000 {
        let (mut worst, mut moved) = (0.0f64, 0.0f64);
        for (k, &(lo, hi)) in cons.iter().enumerate() {
            // Constraint a·h ≥ δ with a = e_hi − e_lo; a W⁻¹ aᵀ = 1/w_lo + 1/w_hi.
            let slack = h[hi] - h[lo] - delta;
            let q = 1.0 / w[lo] + 1.0 / w[hi];
            let step = (-slack / q).max(-lambda[k]);
            if step != 0.0 {
                lambda[k] += step;
                h[hi] += step / w[hi];
                h[lo] -= step / w[lo];
                moved = moved.max((step / w[hi]).abs().max((step / w[lo]).abs()));
            }
            worst = worst.max(-slack);
        }
        // Feasible and the multipliers settled: the KKT point.
        if worst <= 1e-12 * scale && moved <= 1e-12 * scale {
            break;
        }
    }
}
