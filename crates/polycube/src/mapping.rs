//! The parametric map of thesis 4.1.2: every surface vertex to a point of the polycube.
//!
//! - **Boundary**: the vertices along each polycube edge go onto the straight edge between its
//!   corners by chord length (the parameter grows with the length walked along the curve);
//!   corners go to their corner positions.
//! - **Interior**: each chart's interior vertices are embedded in the chart's polygon by
//!   Tutte's barycentric map (every interior vertex at the mean of its neighbours), solved by
//!   conjugate gradients — bijective onto a convex polygon (Tutte 1963; Floater 2003).
//! - **Check**: a triangle is flipped when its signed area in the chart's plane, seen from the
//!   chart's outward direction, is not positive; the count is reported, never hidden. Polygons
//!   of non-convex charts (L-shapes) can fold under Tutte's map.
//!
//! Distortion per triangle from the singular values σ₁ ≥ σ₂ of the map's Jacobian: the angle
//! (conformal) distortion σ₁/σ₂ (1 = angles kept) and the area ratio σ₁σ₂ normalised by the
//! total area ratio (1 = areas kept).

use geometry::vec3::{cross, dot, norm, normalize, sub};
use geometry::{Topology, TriMesh};
use rayon::prelude::*;
use serde::Serialize;

use crate::charts::{Charts, direction_sign};
use crate::structure::Structure;

/// Min, area-weighted mean and max of a per-triangle measure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Smallest.
    pub min: f64,
    /// Area-weighted mean.
    pub mean: f64,
    /// Largest.
    pub max: f64,
}

/// The map and its quality.
#[derive(Debug, Clone, Serialize)]
pub struct Mapping {
    /// Polycube position of every vertex (frame coordinates).
    #[serde(skip)]
    pub positions: Vec<[f64; 3]>,
    /// Triangles with non-positive area on the polycube.
    pub flipped: usize,
    /// Triangles of positive but degenerate area ([`DEGENERATE_RATIO`]): the map is bijective
    /// when this and `flipped` are zero.
    pub degenerate: usize,
    /// The flipped triangles.
    #[serde(skip)]
    pub flipped_faces: Vec<u32>,
    /// The degenerate triangles.
    #[serde(skip)]
    pub degenerate_faces: Vec<u32>,
    /// Flipped triangles of Tutte's map, before untangling.
    pub tutte_flipped: usize,
    /// Charts that were untangled.
    pub untangled_charts: usize,
    /// Conformal distortion σ₁/σ₂ of the other triangles.
    pub angle: Spread,
    /// Normalised area ratio of the other triangles.
    pub area: Spread,
    /// Conjugate-gradient iterations of the interior solve.
    pub iterations: usize,
}

/// In-plane axes (u, v) of a chart of axis a, with e_u × e_v = e_a.
fn plane_axes(a: usize) -> (usize, usize) {
    ((a + 1) % 3, (a + 2) % 3)
}

/// In-plane axes of a chart of direction d and the orientation sign: +1 when its outward
/// normal is +e_a (counter-clockwise in (u, v) seen from outside), −1 for −e_a.
fn chart_frame(d: u32) -> (usize, usize, f64) {
    let (u, w) = plane_axes((d / 2) as usize);
    (u, w, direction_sign(d))
}

/// Maps every vertex onto the polycube.
pub fn map_to_polycube(mesh: &TriMesh, topo: &Topology, ch: &Charts, st: &Structure) -> Mapping {
    let nv = mesh.num_vertices();
    let mut pos = vec![[0.0f64; 3]; nv];
    let mut fixed = vec![false; nv];
    for (&v, &p) in &st.corner_position {
        pos[v as usize] = p;
        fixed[v as usize] = true;
    }
    for e in &st.edges {
        let (p, q) = (st.corner_position[&e.corners[0]], st.corner_position[&e.corners[1]]);
        let lens: Vec<f64> = e
            .path
            .windows(2)
            .map(|w| norm(sub(mesh.positions[w[1] as usize], mesh.positions[w[0] as usize])))
            .collect();
        let total: f64 = lens.iter().sum();
        let mut walked = 0.0;
        for (i, &v) in e.path.iter().enumerate().skip(1).take(e.path.len().saturating_sub(2)) {
            walked += lens[i - 1];
            let t = if total > 0.0 { walked / total } else { i as f64 / (e.path.len() - 1) as f64 };
            pos[v as usize] = [0, 1, 2].map(|k| p[k] + t * (q[k] - p[k]));
            fixed[v as usize] = true;
        }
    }
    // Chart of each interior vertex (any incident face's chart: all agree off the boundary).
    let mut chart_of_vertex = vec![u32::MAX; nv];
    for (f, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            chart_of_vertex[v as usize] = ch.of_face[f];
        }
    }
    let interior: Vec<usize> = (0..nv).filter(|&v| !fixed[v] && chart_of_vertex[v] != u32::MAX).collect();
    let mut slot = vec![usize::MAX; nv];
    interior.iter().enumerate().for_each(|(i, &v)| slot[v] = i);
    // Interior vertices sit on their chart's plane.
    for &v in &interior {
        let c = chart_of_vertex[v] as usize;
        pos[v][(ch.direction[c] / 2) as usize] = st.heights[c];
    }
    // Tutte: deg(i) x_i − Σ_{j interior} x_j = Σ_{j fixed} x_j, in the chart's (u, v).
    let n = interior.len();
    let mut rhs = vec![[0.0f64; 2]; n];
    for (i, &v) in interior.iter().enumerate() {
        let (u, w) = plane_axes((ch.direction[chart_of_vertex[v] as usize] / 2) as usize);
        for &j in topo.vertex_vertices.row(v) {
            if slot[j as usize] == usize::MAX {
                let p = pos[j as usize];
                rhs[i][0] += p[u];
                rhs[i][1] += p[w];
            }
        }
    }
    let deg: Vec<f64> = interior.iter().map(|&v| topo.vertex_vertices.row(v).len() as f64).collect();
    let apply = |x: &[[f64; 2]], out: &mut [[f64; 2]]| {
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let mut s = [deg[i] * x[i][0], deg[i] * x[i][1]];
            for &j in topo.vertex_vertices.row(interior[i]) {
                let k = slot[j as usize];
                if k != usize::MAX {
                    s[0] -= x[k][0];
                    s[1] -= x[k][1];
                }
            }
            *o = s;
        });
    };
    // Start from the chart's mean boundary position (the centre of its polygon).
    let mut x: Vec<[f64; 2]> = (0..n).map(|i| [rhs[i][0] / deg[i], rhs[i][1] / deg[i]]).collect();
    let iterations = conjugate_gradients(&apply, &rhs, &mut x, 1e-12, 20 * n.max(10));
    for (i, &v) in interior.iter().enumerate() {
        let (u, w) = plane_axes((ch.direction[chart_of_vertex[v] as usize] / 2) as usize);
        pos[v][u] = x[i][0];
        pos[v][w] = x[i][1];
    }
    let tutte = quality(mesh, ch, &pos);
    let tutte_flipped = tutte.flipped.len();
    let mut untangled = 0;
    if !tutte.flipped.is_empty() || !tutte.degenerate.is_empty() {
        let mut bad = vec![false; mesh.num_faces()];
        tutte.flipped.iter().chain(&tutte.degenerate).for_each(|&f| bad[f as usize] = true);
        untangled = untangle_charts(mesh, topo, ch, &fixed, &bad, &mut pos);
    }
    let q = quality(mesh, ch, &pos);
    Mapping {
        positions: pos,
        flipped: q.flipped.len(),
        degenerate: q.degenerate.len(),
        flipped_faces: q.flipped,
        degenerate_faces: q.degenerate,
        tutte_flipped,
        untangled_charts: untangled,
        angle: q.angle,
        area: q.area,
        iterations,
    }
}

/// Twice the signed area of triangle f on its chart's plane, seen from the chart's outside.
fn signed_area(mesh: &TriMesh, ch: &Charts, pos: &[[f64; 3]], f: usize) -> f64 {
    let d = ch.direction[ch.of_face[f] as usize];
    let (u, w, s) = chart_frame(d);
    let q = mesh.triangles[f].map(|v| [pos[v as usize][u], pos[v as usize][w]]);
    s * ((q[1][0] - q[0][0]) * (q[2][1] - q[0][1]) - (q[1][1] - q[0][1]) * (q[2][0] - q[0][0]))
}

/// Untangles every chart with a `bad` (flipped or degenerate) triangle ([`crate::untangle`]),
/// charts in parallel; returns how many were untangled. Only the interior vertices within a
/// few rings of the bad triangles move (8 rings, then the whole chart if still folded): Tutte's
/// positions elsewhere are already valid, and small problems converge fast.
fn untangle_charts(
    mesh: &TriMesh,
    topo: &Topology,
    ch: &Charts,
    fixed: &[bool],
    bad: &[bool],
    pos: &mut [[f64; 3]],
) -> usize {
    let mut faces_of: Vec<Vec<usize>> = vec![Vec::new(); ch.len()];
    ch.of_face.iter().enumerate().for_each(|(f, &c)| faces_of[c as usize].push(f));
    let bad_charts: Vec<usize> = (0..ch.len()).filter(|&c| faces_of[c].iter().any(|&f| bad[f])).collect();
    let snapshot: Vec<[f64; 3]> = pos.to_vec();
    let results: Vec<(usize, Vec<usize>, Vec<[f64; 2]>)> = bad_charts
        .par_iter()
        .map(|&c| {
            let mut current = snapshot.clone();
            let mut out = (c, Vec::new(), Vec::new());
            for rings in [8usize, usize::MAX] {
                let (verts, x, ok) = untangle_region(mesh, topo, ch, fixed, bad, &current, &faces_of[c], c, rings);
                let d = ch.direction[c];
                let (u, w, s) = chart_frame(d);
                for (i, &v) in verts.iter().enumerate() {
                    current[v][u] = x[i][0];
                    current[v][w] = s * x[i][1];
                }
                out = (c, verts, x);
                if ok {
                    break;
                }
            }
            // Report every vertex of the chart, as finally placed.
            let d = ch.direction[c];
            let (u, w, s) = chart_frame(d);
            let mut verts: Vec<usize> =
                faces_of[c].iter().flat_map(|&f| mesh.triangles[f].map(|v| v as usize)).collect();
            verts.sort_unstable();
            verts.dedup();
            let x = verts.iter().map(|&v| [current[v][u], s * current[v][w]]).collect();
            out.1 = verts;
            out.2 = x;
            out
        })
        .collect();
    for (c, verts, x) in &results {
        let d = ch.direction[*c];
        let (u, w, s) = chart_frame(d);
        for (i, &v) in verts.iter().enumerate() {
            if !fixed[v] {
                pos[v][u] = x[i][0];
                pos[v][w] = s * x[i][1];
            }
        }
    }
    results.len()
}

/// Untangles the part of chart `c` within `rings` vertex rings of its flipped triangles;
/// returns the local vertices, their positions (u, s·v) and whether no triangle is left folded.
#[allow(clippy::too_many_arguments)]
fn untangle_region(
    mesh: &TriMesh,
    topo: &Topology,
    ch: &Charts,
    fixed: &[bool],
    bad: &[bool],
    pos: &[[f64; 3]],
    faces: &[usize],
    c: usize,
    rings: usize,
) -> (Vec<usize>, Vec<[f64; 2]>, bool) {
    let d = ch.direction[c];
    let (u, w, s) = chart_frame(d);
    // Free vertices: interior vertices of the chart within `rings` of a flipped triangle.
    let mut depth: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    let mut queue = std::collections::VecDeque::new();
    for &f in faces {
        if bad[f] || signed_area(mesh, ch, pos, f) <= 0.0 {
            for &v in &mesh.triangles[f] {
                if depth.insert(v as usize, 0).is_none() {
                    queue.push_back(v as usize);
                }
            }
        }
    }
    while let Some(v) = queue.pop_front() {
        let dv = depth[&v];
        if dv >= rings || fixed[v] {
            continue;
        }
        for &j in topo.vertex_vertices.row(v) {
            let j = j as usize;
            if let std::collections::hash_map::Entry::Vacant(e) = depth.entry(j) {
                e.insert(dv + 1);
                queue.push_back(j);
            }
        }
    }
    let is_free = |v: usize| !fixed[v] && depth.contains_key(&v);
    let tri_faces: Vec<usize> =
        faces.iter().copied().filter(|&f| mesh.triangles[f].iter().any(|&v| is_free(v as usize))).collect();
    let mut verts: Vec<usize> = tri_faces.iter().flat_map(|&f| mesh.triangles[f].map(|v| v as usize)).collect();
    verts.sort_unstable();
    verts.dedup();
    let local = |v: usize| verts.binary_search(&v).unwrap_or(0);
    let tris: Vec<[usize; 3]> = tri_faces.iter().map(|&f| mesh.triangles[f].map(|v| local(v as usize))).collect();
    let mut x: Vec<[f64; 2]> = verts.iter().map(|&v| [pos[v][u], s * pos[v][w]]).collect();
    let free: Vec<bool> = verts.iter().map(|&v| is_free(v)).collect();
    // Rest shapes: the surface triangles, scaled to the chart polygon's area.
    let poly: f64 = faces.iter().map(|&f| 0.5 * signed_area(mesh, ch, pos, f)).sum();
    let surf: f64 = faces.iter().map(|&f| 0.5 * norm(mesh.face_cross(f))).sum();
    let k = if surf > 0.0 && poly > 0.0 { (poly / surf).sqrt() } else { 1.0 };
    let rest: Vec<([[f64; 2]; 2], f64)> = tri_faces
        .iter()
        .map(|&f| {
            let p = mesh.triangles[f].map(|v| mesh.positions[v as usize]);
            crate::untangle::rest_shape(p[0], p[1], p[2], k)
        })
        .collect();
    let problem = crate::untangle::Problem { triangles: &tris, rest: &rest, free: &free };
    let ok = crate::untangle::untangle(&problem, &mut x);
    (verts, x, ok)
}

/// A linear operator on pairs of coordinates.
type Operator<'a> = dyn Fn(&[[f64; 2]], &mut [[f64; 2]]) + 'a;

/// Conjugate gradients on an SPD operator, two right-hand sides at once (u and v); returns the
/// iterations.
fn conjugate_gradients(apply: &Operator, b: &[[f64; 2]], x: &mut [[f64; 2]], tol: f64, max_iter: usize) -> usize {
    let n = b.len();
    if n == 0 {
        return 0;
    }
    let dotc = |a: &[[f64; 2]], b: &[[f64; 2]], c: usize| -> f64 {
        a.par_chunks(4096)
            .zip(b.par_chunks(4096))
            .map(|(p, q)| p.iter().zip(q).map(|(s, t)| s[c] * t[c]).sum::<f64>())
            .collect::<Vec<_>>()
            .iter()
            .sum()
    };
    let mut ax = vec![[0.0; 2]; n];
    apply(x, &mut ax);
    let mut r: Vec<[f64; 2]> = b.iter().zip(&ax).map(|(b, a)| [b[0] - a[0], b[1] - a[1]]).collect();
    let mut p = r.clone();
    let mut rr = [dotc(&r, &r, 0), dotc(&r, &r, 1)];
    let bb = [dotc(b, b, 0).max(1e-300), dotc(b, b, 1).max(1e-300)];
    let mut ap = vec![[0.0; 2]; n];
    for it in 0..max_iter {
        if rr[0] <= tol * tol * bb[0] && rr[1] <= tol * tol * bb[1] {
            return it;
        }
        apply(&p, &mut ap);
        let pap = [dotc(&p, &ap, 0), dotc(&p, &ap, 1)];
        let alpha = [0, 1].map(|c| if pap[c] > 0.0 { rr[c] / pap[c] } else { 0.0 });
        for i in 0..n {
            for c in 0..2 {
                x[i][c] += alpha[c] * p[i][c];
                r[i][c] -= alpha[c] * ap[i][c];
            }
        }
        let rr_new = [dotc(&r, &r, 0), dotc(&r, &r, 1)];
        let beta = [0, 1].map(|c| if rr[c] > 0.0 { rr_new[c] / rr[c] } else { 0.0 });
        for i in 0..n {
            for c in 0..2 {
                p[i][c] = r[i][c] + beta[c] * p[i][c];
            }
        }
        rr = rr_new;
    }
    max_iter
}

/// A triangle whose area on the polycube, relative to its surface area and normalised by the
/// total ratio, is below this is *degenerate*: squashed flat onto a polycube edge (the
/// untangling's barrier lets a triangle with no room approach zero area without inverting).
/// The map is not usefully invertible there — the inverse's barycentric coordinates lose all
/// their digits — so it counts against bijectivity like an inverted one.
pub const DEGENERATE_RATIO: f64 = 1e-6;

/// The map's quality: inverted and degenerate triangles, the distortion of the others.
#[derive(Debug, Clone)]
pub struct Quality {
    /// Triangles with non-positive area on the polycube.
    pub flipped: Vec<u32>,
    /// Triangles of positive but degenerate area ([`DEGENERATE_RATIO`]).
    pub degenerate: Vec<u32>,
    /// Angle distortion of the others.
    pub angle: Spread,
    /// Normalised area ratio of the others.
    pub area: Spread,
}

/// Flipped and degenerate triangles and the distortion spreads of the others.
pub fn quality(mesh: &TriMesh, ch: &Charts, pos: &[[f64; 3]]) -> Quality {
    let mut flipped = Vec::new();
    // (face, angle distortion, area ratio, mesh area) of each unflipped triangle.
    type Measured = (u32, f64, f64, f64);
    let mut per: Vec<Measured> = Vec::new();
    let (mut total_mesh, mut total_param) = (0.0, 0.0);
    for (f, tri) in mesh.triangles.iter().enumerate() {
        let d = ch.direction[ch.of_face[f] as usize];
        let (u, w, s) = chart_frame(d);
        let q = tri.map(|v| [pos[v as usize][u], pos[v as usize][w]]);
        let e1 = [q[1][0] - q[0][0], q[1][1] - q[0][1]];
        let e2 = [q[2][0] - q[0][0], q[2][1] - q[0][1]];
        let a_param = 0.5 * s * (e1[0] * e2[1] - e1[1] * e2[0]);
        let p = tri.map(|v| mesh.positions[v as usize]);
        let (d1, d2) = (sub(p[1], p[0]), sub(p[2], p[0]));
        let a_mesh = 0.5 * norm(cross(d1, d2));
        if !(a_param > 0.0) || !(a_mesh > 0.0) {
            flipped.push(f as u32);
            continue;
        }
        // Local 2D frame of the mesh triangle: x along d1.
        let ex = normalize(d1);
        let ey = normalize(sub(d2, geometry::vec3::scale(ex, dot(d2, ex))));
        let m = [[dot(d1, ex), dot(d2, ex)], [dot(d1, ey), dot(d2, ey)]];
        // J = [e1 e2] · M⁻¹ (columns e1, e2 in (u, v); orientation by s).
        let det_m = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let inv = [[m[1][1] / det_m, -m[0][1] / det_m], [-m[1][0] / det_m, m[0][0] / det_m]];
        let pm = [[e1[0], e2[0]], [s * e1[1], s * e2[1]]];
        let j = [
            [pm[0][0] * inv[0][0] + pm[0][1] * inv[1][0], pm[0][0] * inv[0][1] + pm[0][1] * inv[1][1]],
            [pm[1][0] * inv[0][0] + pm[1][1] * inv[1][0], pm[1][0] * inv[0][1] + pm[1][1] * inv[1][1]],
        ];
        let fro2 = j[0][0].powi(2) + j[0][1].powi(2) + j[1][0].powi(2) + j[1][1].powi(2);
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let disc = (fro2 * fro2 - 4.0 * det * det).max(0.0).sqrt();
        let s1 = (0.5 * (fro2 + disc)).sqrt();
        // σ₂ = det/σ₁: the difference form cancels for slivers.
        let s2 = det.abs() / s1;
        per.push((f as u32, if s2 > 0.0 { s1 / s2 } else { f64::INFINITY }, a_param / a_mesh, a_mesh));
        total_mesh += a_mesh;
        total_param += a_param;
    }
    let norm_ratio = if total_mesh > 0.0 { total_param / total_mesh } else { 1.0 };
    let (degenerate, per): (Vec<_>, Vec<_>) = per.into_iter().partition(|t| t.2 / norm_ratio < DEGENERATE_RATIO);
    let spread = |f: &dyn Fn(&Measured) -> f64| -> Spread {
        if per.is_empty() {
            return Spread { min: f64::NAN, mean: f64::NAN, max: f64::NAN };
        }
        let (mut lo, mut hi, mut sum, mut wsum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
        for t in &per {
            let v = f(t);
            lo = lo.min(v);
            hi = hi.max(v);
            sum += v * t.3;
            wsum += t.3;
        }
        Spread { min: lo, mean: sum / wsum, max: hi }
    };
    let angle = spread(&|t| t.1);
    let area = spread(&|t| t.2 / norm_ratio);
    Quality { flipped, degenerate: degenerate.into_iter().map(|t| t.0).collect(), angle, area }
}
