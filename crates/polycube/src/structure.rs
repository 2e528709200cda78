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

use crate::charts::{Charts, direction_sign, direction_vector};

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
    /// Edges whose orientation the chart layout overruled (their surface convexity closed a
    /// cycle of orders).
    pub turned_edges: usize,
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
        /// Charts around the cycle (each must be above the one before).
        cycle: Vec<u32>,
        /// The polycube edges whose orders close it (index into the edges built so far).
        edges: Vec<usize>,
    },
    /// A chart's polygon, from the corner positions, is not a simple counter-clockwise polygon
    /// (it crosses itself or runs the wrong way round): no bijective map onto it exists.
    BadPolygon {
        /// The chart.
        chart: u32,
    },
    /// An edge ends on the same chart at both ends (it would have length zero).
    ZeroEdge {
        /// The two charts of the edge.
        charts: [u32; 2],
        /// The chart at both ends.
        end_chart: u32,
    },
}

impl Structure {
    /// The polycube surface as polygons: corner positions (frame coordinates) and one
    /// counter-clockwise corner loop per chart.
    pub fn polygons(&self) -> (Vec<[f64; 3]>, Vec<Vec<u32>>) {
        let ids: Vec<u32> = self.corner_position.keys().copied().collect();
        let positions = self.corner_position.values().copied().collect();
        let index = |v: u32| ids.binary_search(&v).unwrap_or(0) as u32;
        let polygons = self
            .loops
            .iter()
            .map(|l| {
                l.edges.iter().map(|&(e, backwards)| index(self.edges[e].corners[usize::from(backwards)])).collect()
            })
            .collect();
        (positions, polygons)
    }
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
    // Constraints h[hi] − h[lo] ≥ δ, per axis, from each edge's orientation: the surface's
    // convexity along it, weighted by how clearly it shows (the mean offset per mesh edge).
    // Where the orders of an axis close a cycle, the least clear edge of the cycle is turned
    // round (each edge at most once) until none is left: local convexity misreads short
    // curves, and the chart layout decides there.
    let mut orient: Vec<(f64, f64)> = edges
        .iter()
        .map(|e| match edge_orientation(mesh, topo, ch, frame, e) {
            Some((sign, clarity)) => (sign, clarity),
            None => (frame_coord(e.corners[1], e.axis) - frame_coord(e.corners[0], e.axis), 0.0),
        })
        .collect();
    let mut turned = vec![false; edges.len()];
    let third = |e: &PolycubeEdge, v: u32| {
        corner_charts[&v].iter().copied().find(|&x| x != e.charts[0] && x != e.charts[1]).unwrap_or(0) as usize
    };
    let mut heights = m.clone();
    for ax in 0..3 {
        let ids: Vec<usize> = (0..edges.len()).filter(|&i| edges[i].axis == ax).collect();
        loop {
            let cs: Vec<(usize, usize)> = ids
                .iter()
                .map(|&i| {
                    let e = &edges[i];
                    let (tp, tq) = (third(e, e.corners[0]), third(e, e.corners[1]));
                    if orient[i].0 >= 0.0 { (tp, tq) } else { (tq, tp) }
                })
                .collect();
            let Some(cyc) = find_cycle(k, &cs) else {
                hildreth(&mut heights, &m, &w, &cs, delta);
                break;
            };
            let weakest = cyc
                .iter()
                .map(|&ci| ids[ci])
                .filter(|&i| !turned[i])
                .min_by(|&a, &b| orient[a].1.total_cmp(&orient[b].1).then(a.cmp(&b)));
            match weakest {
                Some(i) => {
                    orient[i].0 = -orient[i].0;
                    turned[i] = true;
                }
                None => {
                    return Err(StructureProblem::InconsistentOrder {
                        axis: ax,
                        cycle: cyc.iter().map(|&ci| cs[ci].0 as u32).collect(),
                        edges: cyc.iter().map(|&ci| ids[ci]).collect(),
                    });
                }
            }
        }
    }
    let turned_edges = turned.iter().filter(|&&t| t).count();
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
    let st = Structure { heights, edges, loops, corner_position, min_edge_length, delta, turned_edges };
    let (pos, polys) = st.polygons();
    for (c, poly) in polys.iter().enumerate() {
        let (u, v) = ((axis(ch.direction[c]) + 1) % 3, (axis(ch.direction[c]) + 2) % 3);
        let sign = direction_sign(ch.direction[c]);
        let pts: Vec<[f64; 2]> = poly.iter().map(|&i| [pos[i as usize][u], sign * pos[i as usize][v]]).collect();
        if !simple_ccw(&pts) {
            return Err(StructureProblem::BadPolygon { chart: c as u32 });
        }
    }
    Ok(st)
}

/// The sign of (Q − P)·e_b the polycube needs for edge P → Q, from the surface's convexity
/// along it. Walking the boundary of the first chart c (outward direction n) with the second
/// chart c′ (n′) beyond, an orthogonal polyhedron's edge runs along +(n × n′) where it is
/// convex and −(n × n′) where it is concave. Convexity is read from the surface: on a convex
/// edge each side's triangles lie behind the other side's plane — Σ over the curve's mesh edges
/// of (centroid(f) − midpoint)·n′ + (centroid(g) − midpoint)·n < 0. Returns the sign and how
/// clearly it shows (|Σ| per triangle); None when the sum is 0.
fn edge_orientation(
    mesh: &TriMesh,
    topo: &Topology,
    ch: &Charts,
    frame: &[[f64; 3]; 3],
    e: &PolycubeEdge,
) -> Option<(f64, f64)> {
    let dir = |c: u32| direction_vector(ch.direction[c as usize], frame);
    let (n, n2) = (dir(e.charts[0]), dir(e.charts[1]));
    let centroid = |f: usize| -> [f64; 3] {
        let t = mesh.triangles[f];
        [0, 1, 2].map(|k| t.iter().map(|&v| mesh.positions[v as usize][k]).sum::<f64>() / 3.0)
    };
    let mut convex = 0.0;
    let mut count = 0usize;
    for w in e.path.windows(2) {
        let Some(ei) = topo.edge_index(w[0], w[1]) else { continue };
        let mid = [0, 1, 2].map(|k| 0.5 * (mesh.positions[w[0] as usize][k] + mesh.positions[w[1] as usize][k]));
        for &f in topo.edge_faces.row(ei as usize) {
            let f = f as usize;
            let c = ch.of_face[f];
            let other = if c == e.charts[0] {
                n2
            } else if c == e.charts[1] {
                n
            } else {
                continue;
            };
            convex += dot(sub(centroid(f), mid), other);
            count += 1;
        }
    }
    if convex == 0.0 || count == 0 {
        return None;
    }
    let along = dot(geometry::vec3::cross(n, n2), frame[e.axis]);
    Some((if convex < 0.0 { along } else { -along }, convex.abs() / count as f64))
}

/// Whether a polygon is simple (no two non-adjacent sides meet) with positive area.
fn simple_ccw(p: &[[f64; 2]]) -> bool {
    let n = p.len();
    if n < 3 {
        return false;
    }
    let area: f64 = (0..n).map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1]).sum();
    if !(area > 0.0) {
        return false;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
    let on = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        c[0] >= a[0].min(b[0]) && c[0] <= a[0].max(b[0]) && c[1] >= a[1].min(b[1]) && c[1] <= a[1].max(b[1])
    };
    let meet = |a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]| {
        let (d1, d2, d3, d4) = (cross(c, d, a), cross(c, d, b), cross(a, b, c), cross(a, b, d));
        if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
            return true;
        }
        (d1 == 0.0 && on(c, d, a))
            || (d2 == 0.0 && on(c, d, b))
            || (d3 == 0.0 && on(a, b, c))
            || (d4 == 0.0 && on(a, b, d))
    };
    for i in 0..n {
        for j in i + 1..n {
            // Adjacent sides share a corner.
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            if meet(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]) {
                return false;
            }
        }
    }
    true
}

/// A cycle of the constraint graph (lo → hi), as constraint indices in order, or None when
/// it is acyclic (depth-first search, deterministic).
fn find_cycle(n: usize, cons: &[(usize, usize)]) -> Option<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, &(lo, _)) in cons.iter().enumerate() {
        out[lo].push(i);
    }
    // 0 unvisited, 1 on the stack, 2 done.
    let mut state = vec![0u8; n];
    let mut via: Vec<usize> = vec![usize::MAX; n];
    for root in 0..n {
        if state[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        state[root] = 1;
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if *next < out[v].len() {
                let ci = out[v][*next];
                *next += 1;
                let w = cons[ci].1;
                match state[w] {
                    0 => {
                        state[w] = 1;
                        via[w] = ci;
                        stack.push((w, 0));
                    }
                    1 => {
                        // Back edge v → w: the cycle is w … v, w.
                        let mut cyc = vec![ci];
                        let mut x = v;
                        while x != w {
                            cyc.push(via[x]);
                            x = cons[via[x]].0;
                        }
                        cyc.reverse();
                        return Some(cyc);
                    }
                    _ => {}
                }
            } else {
                state[v] = 2;
                stack.pop();
            }
        }
    }
    None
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
