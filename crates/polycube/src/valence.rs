//! Giving a chart with too few neighbours the side it lacks, instead of merging it away.
//!
//! [`crate::constraints::enforce`] merges a chart with fewer than four neighbours into the
//! neighbour with the longest shared boundary (the thesis' rule). Where the chart's faces are
//! far from every neighbour's direction that flattens a bent surface onto one polycube face:
//! on fandisk a triangular −X chart of the fan under the top slab (two sides on −Y, one on +Z)
//! went to −Y, whose faces then turned by up to 98° from its axis.
//!
//! The repair here follows the turning-point idea of Mestrallet et al., "Validity-first
//! automatic polycube labeling for CAD models" (2025): the chart's boundary with its main
//! neighbour W, which as a polycube edge must run along the third axis b, reverses along b at
//! an apex. From the apex a path is traced across W along the chart's own axis a, and the band
//! of W's triangles along it takes the direction ±b. W is split in two, and the chart's sides
//! become: its other neighbour, W, the band, W — four. The band's own sides: the chart, both
//! halves of W, and the chart it reaches at the far end of W. The change is kept only when the
//! chart then has four neighbours and no constraint that held before fails.

use geometry::vec3::{dot, norm, sub};
use geometry::{Topology, TriMesh};

use crate::charts::{Charts, charts};
use crate::constraints::{creates_opposite, violations};

/// A chart is given a side instead of merged when the best direction it could be merged into
/// is farther than this from its faces (area-weighted mean angle, degrees).
pub const MERGE_ANGLE: f64 = 45.0;

/// Gives each chart with fewer than `min_neighbours` neighbours whose merge would bend it by
/// more than [`MERGE_ANGLE`] the side it lacks, where a band can be cut in (see the module
/// doc). `normals`: outward face normals; `frame`: the polycube axes. Returns the charts given a
/// side.
pub fn give_sides(
    mesh: &TriMesh,
    topo: &Topology,
    labels: &mut [u32],
    normals: &[[f64; 3]],
    frame: &[[f64; 3]; 3],
    min_neighbours: usize,
) -> usize {
    let mut given = 0;
    let areas = mesh.face_areas();
    // Each attempt changes the charts; a bounded number of rounds.
    for _ in 0..16 {
        let ch = charts(mesh, topo, labels);
        let before = violations(mesh, topo, &ch, min_neighbours).len();
        let mut done = false;
        let mut turns = None;
        for c in 0..ch.len() {
            if ch.neighbours[c].len() >= min_neighbours || ch.neighbours[c].len() < 2 || !ch.is_disk(c) {
                continue;
            }
            let turns = turns.get_or_insert_with(|| ch.mean_turns(normals, frame, &areas));
            let best = ch.neighbours[c]
                .iter()
                .map(|&(n, _)| turns[c][ch.direction[n as usize] as usize])
                .fold(f64::INFINITY, f64::min);
            if best <= MERGE_ANGLE {
                continue;
            }
            let mut trial = labels.to_vec();
            if !cut_band(mesh, topo, &ch, &mut trial, c, frame, normals, &areas) {
                continue;
            }
            let after = charts(mesh, topo, &trial);
            let now = violations(mesh, topo, &after, min_neighbours).len();
            // The chart's faces keep their direction: find it again by one of them.
            let first = (0..ch.of_face.len()).find(|&f| ch.of_face[f] as usize == c);
            let fixed = first.is_some_and(|f| after.neighbours[after.of_face[f] as usize].len() >= min_neighbours);
            if fixed && now < before {
                labels.copy_from_slice(&trial);
                given += 1;
                done = true;
                break;
            }
        }
        if !done {
            break;
        }
    }
    given
}

/// Cuts a band of direction ±b into chart c's main neighbour from the apex of their shared
/// boundary (see the module doc); false when there is no apex or no path across.
#[allow(clippy::too_many_arguments)]
fn cut_band(
    mesh: &TriMesh,
    topo: &Topology,
    ch: &Charts,
    labels: &mut [u32],
    c: usize,
    frame: &[[f64; 3]; 3],
    normals: &[[f64; 3]],
    areas: &[f64],
) -> bool {
    let dc = ch.direction[c];
    // The neighbour with the longest shared boundary, of another axis.
    let Some(&(w, _)) = ch.neighbours[c]
        .iter()
        .filter(|&&(n, _)| ch.direction[n as usize] / 2 != dc / 2)
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
    else {
        return false;
    };
    let w = w as usize;
    let dw = ch.direction[w];
    let b = 3 - dc / 2 - dw / 2;
    let p = &mesh.positions;
    let in_chart =
        |v: u32, k: usize| topo.vertex_faces.row(v as usize).iter().any(|&f| ch.of_face[f as usize] as usize == k);
    // The boundary between c and w as runs of vertices.
    let Some(run) = longest_run(topo, ch, c, w) else { return false };
    // The apex: the interior vertex farthest outside the range of the run's ends along b.
    let s: Vec<f64> = run.iter().map(|&v| dot(p[v as usize], frame[b as usize])).collect();
    let (lo, hi) = (s[0].min(s[s.len() - 1]), s[0].max(s[s.len() - 1]));
    let mean_edge = run.windows(2).map(|e| norm(sub(p[e[0] as usize], p[e[1] as usize]))).sum::<f64>()
        / (run.len() - 1).max(1) as f64;
    let Some((apex, excess)) = (1..run.len().saturating_sub(1))
        .map(|i| (i, (s[i] - hi).max(lo - s[i])))
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
    else {
        return false;
    };
    if excess < mean_edge {
        return false;
    }
    let start = run[apex];
    // A path across w along ±a (whichever leaves c), to w's boundary with another chart.
    let axis = frame[(dc / 2) as usize];
    let mut best: Option<Vec<u32>> = None;
    for sign in [1.0, -1.0] {
        let t = axis.map(|x| sign * x);
        if let Some(path) = trace(topo, p, start, t, |v| in_chart(v, w), |v| in_chart(v, c), ch, w)
            && best.as_ref().is_none_or(|b| path.len() < b.len())
        {
            best = Some(path);
        }
    }
    let Some(path) = best else { return false };
    // The band: w's triangles at the path's vertices.
    let mut band: Vec<usize> = path
        .iter()
        .flat_map(|&v| topo.vertex_faces.row(v as usize).iter().map(|&f| f as usize))
        .filter(|&f| ch.of_face[f] as usize == w)
        .collect();
    band.sort_unstable();
    band.dedup();
    // Its direction: the far end's chart's when that is of axis b, else the sign its faces'
    // normals lean to.
    let end = *path.last().unwrap_or(&start);
    let far: Vec<u32> = topo
        .vertex_faces
        .row(end as usize)
        .iter()
        .map(|&f| ch.of_face[f as usize])
        .filter(|&k| k as usize != w && ch.direction[k as usize] / 2 == b)
        .collect();
    let d = match far.first() {
        Some(&k) => ch.direction[k as usize],
        None => {
            let lean: f64 = band.iter().map(|&f| areas[f] * dot(normals[f], frame[b as usize])).sum();
            2 * b + u32::from(lean < 0.0)
        }
    };
    let moving = |g: usize| band.binary_search(&g).is_ok();
    if creates_opposite(mesh, topo, labels, &band, d, moving) {
        return false;
    }
    band.iter().for_each(|&f| labels[f] = d);
    true
}

/// The longest run of vertices along the edges shared by charts c and w, in order.
fn longest_run(topo: &Topology, ch: &Charts, c: usize, w: usize) -> Option<Vec<u32>> {
    let mut adj: std::collections::BTreeMap<u32, Vec<u32>> = std::collections::BTreeMap::new();
    for (i, e) in topo.edges.iter().enumerate() {
        if let &[f, g] = topo.edge_faces.row(i) {
            let (a, b) = (ch.of_face[f as usize] as usize, ch.of_face[g as usize] as usize);
            if (a == c && b == w) || (a == w && b == c) {
                adj.entry(e[0]).or_default().push(e[1]);
                adj.entry(e[1]).or_default().push(e[0]);
            }
        }
    }
    let mut seen = std::collections::BTreeSet::new();
    let mut best: Option<Vec<u32>> = None;
    // Runs start at their ends (one shared edge at the vertex); closed loops have none.
    for (&v, n) in &adj {
        if n.len() != 1 || seen.contains(&v) {
            continue;
        }
        let mut run = vec![v];
        seen.insert(v);
        let mut at = v;
        while let Some(&next) = adj[&at].iter().find(|&&u| !seen.contains(&u)) {
            if adj[&next].len() > 2 {
                run.push(next);
                break;
            }
            seen.insert(next);
            run.push(next);
            at = next;
        }
        if best.as_ref().is_none_or(|b| run.len() > b.len()) {
            best = Some(run);
        }
    }
    best.filter(|r| r.len() >= 3)
}

/// A vertex path from `start` across chart `w` in direction `t`: each step to the neighbour
/// on w, off c and not yet on the path that is best aligned with t, until a vertex touches a
/// chart other than w (and so other than c). None when no step is within 73° of t (cosine
/// 0.3) or the path runs too long.
#[allow(clippy::too_many_arguments)]
fn trace(
    topo: &Topology,
    p: &[[f64; 3]],
    start: u32,
    t: [f64; 3],
    on_w: impl Fn(u32) -> bool,
    on_c: impl Fn(u32) -> bool,
    ch: &Charts,
    w: usize,
) -> Option<Vec<u32>> {
    let mut path = vec![start];
    let mut on_path = std::collections::HashSet::from([start]);
    let mut at = start;
    for _ in 0..10_000 {
        let next = topo
            .vertex_vertices
            .row(at as usize)
            .iter()
            .copied()
            .filter(|&u| on_w(u) && !on_c(u) && !on_path.contains(&u))
            .map(|u| {
                let d = sub(p[u as usize], p[at as usize]);
                (u, dot(d, t) / norm(d).max(f64::MIN_POSITIVE))
            })
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))?;
        if next.1 < 0.3 {
            return None;
        }
        let u = next.0;
        path.push(u);
        on_path.insert(u);
        if topo.vertex_faces.row(u as usize).iter().any(|&f| ch.of_face[f as usize] as usize != w) {
            return Some(path);
        }
        at = u;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit box with each face labelled by its normal, and a −Z triangle cut into the −Y
    /// face: base on the box's edge with −X (x = 0, z from 0.25 to 0.75), apex at x = 0.45. The
    /// triangle's neighbours are −Y (two sides) and −X: two.
    fn box_with_triangle() -> (TriMesh, Topology, Vec<u32>, [[f64; 3]; 3]) {
        let mesh = geometry::generate::box_mesh([1.0, 1.0, 1.0], 8);
        let topo = Topology::new(&mesh).unwrap();
        let normals = mesh.face_normals().unwrap();
        let mut labels: Vec<u32> = normals
            .iter()
            .map(|n| {
                let a = (0..3).max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap();
                2 * a as u32 + u32::from(n[a] < 0.0)
            })
            .collect();
        for (f, t) in mesh.triangles.iter().enumerate() {
            let c = [0, 1, 2].map(|k| t.iter().map(|&v| mesh.positions[v as usize][k]).sum::<f64>() / 3.0);
            // Inside the triangle (0, 0.25) – (0.45, 0.5) – (0, 0.75) in (x, z).
            if labels[f] == 3 && c[0] < 0.45 * (1.0 - (c[2] - 0.5).abs() / 0.25) {
                labels[f] = 5;
            }
        }
        (mesh, topo, labels, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    }

    #[test]
    fn a_band_gives_a_triangular_chart_its_fourth_side() {
        let (mesh, topo, mut labels, frame) = box_with_triangle();
        let ch = charts(&mesh, &topo, &labels);
        let c = (0..ch.len()).find(|&c| ch.direction[c] == 5 && ch.area[c] < 0.5).unwrap();
        assert_eq!(ch.neighbours[c].len(), 2);
        let normals = mesh.face_normals().unwrap();
        let areas = mesh.face_areas();
        assert!(cut_band(&mesh, &topo, &ch, &mut labels, c, &frame, &normals, &areas));
        let after = charts(&mesh, &topo, &labels);
        let f = (0..ch.of_face.len()).find(|&f| ch.of_face[f] as usize == c).unwrap();
        let c2 = after.of_face[f] as usize;
        // Its sides: −X, −Y, the band (±X), −Y again — four charts.
        let mut dirs: Vec<u32> = after.neighbours[c2].iter().map(|&(n, _)| after.direction[n as usize]).collect();
        dirs.sort_unstable();
        assert_eq!(after.neighbours[c2].len(), 4, "{dirs:?}");
        assert_eq!(dirs.iter().filter(|&&d| d == 3).count(), 2, "{dirs:?}");
        assert!(dirs.contains(&1) && dirs.iter().any(|&d| d / 2 == 0 && d != 1), "{dirs:?}");
        // Every chart a disk, no opposite directions touching, and the −Y face split in two.
        let v = violations(&mesh, &topo, &after, 4);
        assert!(
            !v.iter().any(|x| matches!(
                x,
                crate::constraints::Violation::OppositeContact { .. } | crate::constraints::Violation::NotDisk { .. }
            )),
            "{v:?}"
        );
        assert_eq!((0..after.len()).filter(|&k| after.direction[k] == 3).count(), 2);
    }

    #[test]
    fn charts_that_a_merge_would_not_bend_are_left_to_it() {
        // The −Z triangle lies on −Y faces: merging it into −Y costs nothing, so no band.
        let (mesh, topo, mut labels, frame) = box_with_triangle();
        let before = labels.clone();
        let normals = mesh.face_normals().unwrap();
        assert_eq!(give_sides(&mesh, &topo, &mut labels, &normals, &frame, 4), 0);
        assert_eq!(labels, before);
    }
}
