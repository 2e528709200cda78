//! Charts of a direction labelling: connected same-direction regions, their adjacency, the
//! corners where three or more meet, and whether each is a disk.
//!
//! A chart is an edge-connected set of triangles of one direction (two regions of a direction
//! that touch only at a vertex are two charts). Two charts are neighbours when they share an
//! edge; the shared boundary length is the sum of those edges' lengths. A corner is a vertex
//! whose incident triangles belong to three or more charts (the polycube's vertices, counted
//! by the thesis as singularities). A chart can map onto a planar polygon only if it is a
//! topological disk: Euler characteristic V − E + F = 1 and one boundary loop.

use geometry::vec3::{dot, norm, sub};
use geometry::{Topology, TriMesh};
use serde::Serialize;

/// A corner: a vertex where three or more charts meet.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Corner {
    /// The vertex.
    pub vertex: u32,
    /// The charts around it, sorted.
    pub charts: Vec<u32>,
}

/// The charts of a labelling.
#[derive(Debug, Clone)]
pub struct Charts {
    /// Chart of every triangle.
    pub of_face: Vec<u32>,
    /// Direction (0..6: +X −X +Y −Y +Z −Z) of every chart.
    pub direction: Vec<u32>,
    /// Triangles of every chart.
    pub faces: Vec<usize>,
    /// Area of every chart.
    pub area: Vec<f64>,
    /// Neighbour charts of every chart with the shared boundary length, sorted by chart.
    pub neighbours: Vec<Vec<(u32, f64)>>,
    /// Corners, by vertex.
    pub corners: Vec<Corner>,
    /// Euler characteristic V − E + F of every chart.
    pub euler: Vec<i64>,
    /// Boundary loops of every chart (edges to other charts, joined at shared vertices).
    pub boundary_loops: Vec<usize>,
}

impl Charts {
    /// Number of charts.
    pub fn len(&self) -> usize {
        self.direction.len()
    }

    /// True when there is no chart (never for a mesh with triangles).
    pub fn is_empty(&self) -> bool {
        self.direction.is_empty()
    }

    /// Whether chart `c` is a topological disk.
    pub fn is_disk(&self, c: usize) -> bool {
        self.euler[c] == 1 && self.boundary_loops[c] == 1
    }

    /// How far each chart's faces turn from each of the six directions: the area-weighted mean
    /// angle in degrees between the face normals and [`direction_vector`]`(d, frame)`, indexed
    /// `[chart][d]`. One pass over the faces.
    pub fn mean_turns(&self, normals: &[[f64; 3]], frame: &[[f64; 3]; 3], areas: &[f64]) -> Vec<[f64; 6]> {
        let axes: [[f64; 3]; 6] = std::array::from_fn(|d| direction_vector(d as u32, frame));
        let mut sum = vec![[0.0; 6]; self.len()];
        let mut area = vec![0.0; self.len()];
        for (f, &c) in self.of_face.iter().enumerate() {
            area[c as usize] += areas[f];
            for (d, axis) in axes.iter().enumerate() {
                sum[c as usize][d] += areas[f] * dot(normals[f], *axis).clamp(-1.0, 1.0).acos().to_degrees();
            }
        }
        sum.iter().zip(&area).map(|(s, &a)| s.map(|t| if a > 0.0 { t / a } else { 0.0 })).collect()
    }
}

/// +1 for the directions 0, 2, 4 (+X +Y +Z), −1 for 1, 3, 5.
pub fn direction_sign(d: u32) -> f64 {
    if d.is_multiple_of(2) { 1.0 } else { -1.0 }
}

/// The unit vector of direction `d` (0..6: +X −X +Y −Y +Z −Z in `frame`).
pub fn direction_vector(d: u32, frame: &[[f64; 3]; 3]) -> [f64; 3] {
    frame[(d / 2) as usize].map(|x| direction_sign(d) * x)
}

/// The charts of `labels` (a direction per triangle) on a closed mesh.
pub fn charts(mesh: &TriMesh, topo: &Topology, labels: &[u32]) -> Charts {
    let n = labels.len();
    // Components over edge adjacency, numbered in order of first face.
    let mut of_face = vec![u32::MAX; n];
    let mut direction = Vec::new();
    let mut stack = Vec::new();
    for f in 0..n {
        if of_face[f] != u32::MAX {
            continue;
        }
        let c = direction.len() as u32;
        direction.push(labels[f]);
        of_face[f] = c;
        stack.push(f);
        while let Some(g) = stack.pop() {
            for &h in topo.face_faces.row(g) {
                let h = h as usize;
                if of_face[h] == u32::MAX && labels[h] == labels[f] {
                    of_face[h] = c;
                    stack.push(h);
                }
            }
        }
    }
    let k = direction.len();
    let areas = mesh.face_areas();
    let mut faces = vec![0usize; k];
    let mut area = vec![0.0; k];
    for f in 0..n {
        faces[of_face[f] as usize] += 1;
        area[of_face[f] as usize] += areas[f];
    }
    // Edges: shared lengths between charts, edges per chart, boundary edges per chart.
    let mut pairs: Vec<(u32, u32, f64)> = Vec::new();
    let mut edges = vec![0i64; k];
    let mut boundary: Vec<Vec<[u32; 2]>> = vec![Vec::new(); k];
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let fs = topo.edge_faces.row(e);
        let mut cs: Vec<u32> = fs.iter().map(|&f| of_face[f as usize]).collect();
        cs.sort_unstable();
        cs.dedup();
        for &c in &cs {
            edges[c as usize] += 1;
        }
        if cs.len() > 1 {
            let len = norm(sub(mesh.positions[a as usize], mesh.positions[b as usize]));
            for i in 0..cs.len() {
                boundary[cs[i] as usize].push([a, b]);
                for j in 0..cs.len() {
                    if i != j {
                        pairs.push((cs[i], cs[j], len));
                    }
                }
            }
        }
    }
    pairs.sort_by_key(|x| (x.0, x.1));
    let mut neighbours: Vec<Vec<(u32, f64)>> = vec![Vec::new(); k];
    for (a, b, len) in pairs {
        match neighbours[a as usize].last_mut() {
            Some(last) if last.0 == b => last.1 += len,
            _ => neighbours[a as usize].push((b, len)),
        }
    }
    // Vertices per chart and corners.
    let mut verts = vec![0i64; k];
    let mut corners = Vec::new();
    let mut around: Vec<u32> = Vec::new();
    for v in 0..mesh.num_vertices() {
        around.clear();
        around.extend(topo.vertex_faces.row(v).iter().map(|&f| of_face[f as usize]));
        around.sort_unstable();
        around.dedup();
        for &c in &around {
            verts[c as usize] += 1;
        }
        if around.len() >= 3 {
            corners.push(Corner { vertex: v as u32, charts: around.clone() });
        }
    }
    let euler: Vec<i64> = (0..k).map(|c| verts[c] - edges[c] + faces[c] as i64).collect();
    let boundary_loops = boundary.iter().map(|b| loops(b)).collect();
    Charts { of_face, direction, faces, area, neighbours, corners, euler, boundary_loops }
}

/// Connected components of a set of edges (joined at shared vertices).
fn loops(edges: &[[u32; 2]]) -> usize {
    let mut ids: Vec<u32> = edges.iter().flatten().copied().collect();
    ids.sort_unstable();
    ids.dedup();
    let idx = |v: u32| ids.binary_search(&v).unwrap_or(0);
    let mut parent: Vec<usize> = (0..ids.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut comps = ids.len();
    for &[a, b] in edges {
        let (ra, rb) = (find(&mut parent, idx(a)), find(&mut parent, idx(b)));
        if ra != rb {
            parent[ra] = rb;
            comps -= 1;
        }
    }
    comps
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::generate::box_mesh;

    /// A box labelled by its faces: six disk charts, four neighbours each, eight corners of
    /// three charts.
    #[test]
    fn box_faces_are_six_disk_charts_with_eight_corners() {
        let mesh = box_mesh([1.0, 2.0, 3.0], 2);
        let topo = Topology::new(&mesh).unwrap();
        let normals = mesh.face_normals().unwrap();
        let labels: Vec<u32> = normals
            .iter()
            .map(|n| {
                let a = (0..3).max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap();
                2 * a as u32 + u32::from(n[a] < 0.0)
            })
            .collect();
        let ch = charts(&mesh, &topo, &labels);
        assert_eq!(ch.len(), 6);
        assert_eq!(ch.corners.len(), 8);
        assert!(ch.corners.iter().all(|c| c.charts.len() == 3));
        for c in 0..6 {
            assert!(ch.is_disk(c), "chart {c}: euler {} loops {}", ch.euler[c], ch.boundary_loops[c]);
            assert_eq!(ch.neighbours[c].len(), 4);
        }
        // The +X face (1 × 2 box side of size 2 × 3) shares edges of length 2, 3, 2, 3.
        let px = (0..6).find(|&c| ch.direction[c] == 0).unwrap();
        let total: f64 = ch.neighbours[px].iter().map(|n| n.1).sum();
        assert!((total - 10.0).abs() < 1e-12, "{total}");
    }

    /// A band around a box (four side faces as one direction) is an annulus: two loops.
    #[test]
    fn an_annulus_is_not_a_disk() {
        let mesh = box_mesh([1.0, 1.0, 1.0], 2);
        let topo = Topology::new(&mesh).unwrap();
        let normals = mesh.face_normals().unwrap();
        let labels: Vec<u32> =
            normals.iter().map(|n| if n[2].abs() > 0.5 { u32::from(n[2] < 0.0) + 4 } else { 0 }).collect();
        let ch = charts(&mesh, &topo, &labels);
        assert_eq!(ch.len(), 3);
        let band = (0..3).find(|&c| ch.direction[c] == 0).unwrap();
        assert_eq!((ch.euler[band], ch.boundary_loops[band]), (0, 2));
        assert!(!ch.is_disk(band));
        assert!(ch.corners.is_empty());
    }
}
