//! From per-face labels to feature lines: the mesh edges between differently labelled faces,
//! traced into chains between junctions (vertices where three or more such edges meet) and
//! closed loops, in a fixed order.

use geometry::vec3::{cross, dot, norm, sub};
use geometry::{Topology, TriMesh};

/// Feature lines of a labelled closed surface.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FeatureLines {
    /// Edges (indices into `Topology::edges`) whose two faces differ in label, ascending.
    pub edges: Vec<u32>,
    /// Vertex chains: from junction to junction, then closed loops (first vertex repeated).
    pub lines: Vec<Vec<u32>>,
    /// Vertices where three or more feature edges meet.
    pub junctions: usize,
}

/// The feature lines of `face_labels` on the surface `topo`.
pub fn feature_lines(topo: &Topology, face_labels: &[u32]) -> FeatureLines {
    let edges: Vec<u32> = (0..topo.edges.len())
        .filter(|&e| {
            let faces = topo.edge_faces.row(e);
            faces.len() == 2 && face_labels[faces[0] as usize] != face_labels[faces[1] as usize]
        })
        .map(|e| e as u32)
        .collect();
    let nv = topo.num_vertices();
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for &e in &edges {
        let [a, b] = topo.edges[e as usize];
        incident[a as usize].push(e);
        incident[b as usize].push(e);
    }
    let mut used = vec![false; topo.edges.len()];
    let other = |e: u32, v: u32| {
        let [a, b] = topo.edges[e as usize];
        if a == v { b } else { a }
    };
    let junction = |v: usize| incident[v].len() >= 3;
    let mut lines = Vec::new();
    // Walks from v along e until a junction or the start.
    let walk = |start: u32, first: u32, used: &mut Vec<bool>| {
        let mut line = vec![start];
        let (mut v, mut e) = (start, first);
        loop {
            used[e as usize] = true;
            v = other(e, v);
            line.push(v);
            if v == start || junction(v as usize) {
                break;
            }
            match incident[v as usize].iter().find(|&&x| !used[x as usize]) {
                Some(&next) => e = next,
                None => break,
            }
        }
        line
    };
    for v in 0..nv {
        if junction(v) {
            for k in 0..incident[v].len() {
                let e = incident[v][k];
                if !used[e as usize] {
                    lines.push(walk(v as u32, e, &mut used));
                }
            }
        }
    }
    for v in 0..nv {
        for k in 0..incident[v].len() {
            let e = incident[v][k];
            if !used[e as usize] {
                lines.push(walk(v as u32, e, &mut used));
            }
        }
    }
    let junctions = (0..nv).filter(|&v| junction(v)).count();
    FeatureLines { edges, lines, junctions }
}

/// Edge-connected regions of equal label.
pub fn count_regions(topo: &Topology, face_labels: &[u32]) -> usize {
    let nf = face_labels.len();
    let mut seen = vec![false; nf];
    let mut regions = 0;
    let mut stack = Vec::new();
    for f in 0..nf {
        if seen[f] {
            continue;
        }
        regions += 1;
        seen[f] = true;
        stack.push(f);
        while let Some(g) = stack.pop() {
            for &h in topo.face_faces.row(g) {
                let h = h as usize;
                if !seen[h] && face_labels[h] == face_labels[g] {
                    seen[h] = true;
                    stack.push(h);
                }
            }
        }
    }
    regions
}

/// Signed bending angle of every interior edge in degrees: positive where the surface folds
/// inwards (a concave crease, where parts meet), negative on convex ridges, 0 where flat.
pub fn edge_bending(mesh: &TriMesh, topo: &Topology) -> Vec<f64> {
    let normal = |f: u32| {
        let t = mesh.triangles[f as usize].map(|v| mesh.positions[v as usize]);
        let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let l = norm(n);
        if l > 0.0 { n.map(|x| x / l) } else { [0.0; 3] }
    };
    let centre = |f: u32| {
        let t = mesh.triangles[f as usize].map(|v| mesh.positions[v as usize]);
        [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0)
    };
    (0..topo.edges.len())
        .map(|e| {
            let faces = topo.edge_faces.row(e);
            if faces.len() != 2 {
                return 0.0;
            }
            let (f, g) = (faces[0], faces[1]);
            let (nf, ng) = (normal(f), normal(g));
            let angle = dot(nf, ng).clamp(-1.0, 1.0).acos().to_degrees();
            // g's centre above f's plane: the surface turns towards its outside, a concave fold.
            if dot(nf, sub(centre(g), centre(f))) > 0.0 { angle } else { -angle }
        })
        .collect()
}
