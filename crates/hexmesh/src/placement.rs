//! Node positions of the uniform mesh: boundary nodes through the polycube's inverse map
//! (thesis 4.3: the surface triangle holding the node's polycube point, and its barycentric
//! coordinates), interior nodes by the discrete harmonic (graph-Laplace) extension of the
//! boundary over the lattice's edges, solved by conjugate gradients.
//!
//! Each boundary node also gets its freedom for the optimiser ([`Slide`]): on a sharp
//! polycube edge it slides along the edge (on the polycube, so on the feature curve), at a
//! corner where two or more meet it stays (unless exactly two meet and run on straight,
//! [`STRAIGHT`]), at one where a single sharp edge ends it slides along that edge; everywhere
//! else it slides freely on the surface. A crease the polycube stretches more than
//! [`STRETCH`] times is not sharp.

use geometry::TriMesh;
use geometry::vec3::{dot, norm, sub};
use polycube::{InverseMap, Structure};
use rayon::prelude::*;

use crate::error::HexError;
use crate::lattice::Lattice;
use crate::uniform::GridMesh;

/// How a boundary node may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slide {
    /// Anywhere on the surface (tangent moves, projected back): inside a chart, or on a
    /// polycube edge or corner where the surface is smooth — there the polycube edge is no
    /// feature, and holding nodes to its curve (jagged along the mesh's edges) folds quads.
    Surface,
    /// Along a sharp polycube edge (on the polycube, through the inverse map): the feature
    /// curve keeps its nodes.
    Edge {
        /// The polycube axis of the edge.
        axis: usize,
    },
    /// Not at all: a polycube corner where two or more sharp edges meet.
    Fixed,
}

/// A boundary node: where it is on the polycube and how it may move.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryNode {
    /// Its point on the polycube (frame coordinates), kept up to date for [`Slide::Edge`].
    pub polycube: [f64; 3],
    /// The charts it lies on (one, two on a polycube edge, three at a corner).
    pub charts: Vec<u32>,
    /// How it may move.
    pub slide: Slide,
}

/// Which polycube edges are features.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Features {
    /// Per polycube edge: held as a feature (its nodes slide along it).
    #[serde(skip)]
    pub sharp: Vec<bool>,
    /// Edges held.
    pub held: usize,
    /// Creases not held because the polycube stretches them more than [`STRETCH`] times.
    pub stretched: usize,
    /// Corners where exactly two held edges meet and run on as one straight crease on the
    /// surface (their tangents more than [`STRAIGHT`] apart): the charts there, sorted.
    pub straight: Vec<Vec<u32>>,
    /// Those corners' polycube positions, in the same order.
    #[serde(skip)]
    pub straight_at: Vec<[f64; 3]>,
}

/// Two held edges at a corner whose surface tangents are more than this far apart (degrees)
/// are one crease running straight on.
pub const STRAIGHT: f64 = 150.0;

/// Which polycube edges are sharp: [`is_crease`] of the input's normal turns across the mesh
/// edges of the edge's path and across the other edges of the path's triangles, where the
/// polycube does not stretch the edge more than [`STRETCH`] times its curve on the surface.
pub fn sharp_edges(mesh: &TriMesh, st: &Structure, angle: f64) -> Result<Features, HexError> {
    let topo = geometry::Topology::new(mesh).map_err(polycube::PolycubeError::from)?;
    let normals = mesh.face_normals().map_err(polycube::PolycubeError::from)?;
    let turn = |i: usize| match topo.edge_faces.row(i) {
        &[a, b] => Some(dot(normals[a as usize], normals[b as usize]).clamp(-1.0, 1.0).acos()),
        _ => None,
    };
    let mut stretched = 0;
    let sharp: Vec<bool> = st
        .edges
        .iter()
        .map(|e| {
            let mut path: Vec<usize> = e
                .path
                .windows(2)
                .filter_map(|w| topo.edges.binary_search(&[w[0].min(w[1]), w[0].max(w[1])]).ok())
                .collect();
            let along: Vec<f64> = path.iter().filter_map(|&i| turn(i)).collect();
            path.sort_unstable();
            // A triangle at a bend of the path holds two of its edges: its third edge is one
            // edge beside the path, counted once.
            let mut beside: Vec<usize> = path
                .iter()
                .flat_map(|&i| topo.edge_faces.row(i).iter().flat_map(|&f| topo.face_edges[f as usize]))
                .map(|j| j as usize)
                .filter(|j| path.binary_search(j).is_err())
                .collect();
            beside.sort_unstable();
            beside.dedup();
            let beside: Vec<f64> = beside.into_iter().filter_map(turn).collect();
            let [a, b] = e.corners.map(|v| st.corner_position[&v]);
            let curve = curve_length(&mesh.positions, &e.path);
            let crease = is_crease(&along, &beside, angle);
            let held = crease && norm(sub(b, a)) <= STRETCH * curve;
            stretched += usize::from(crease && !held);
            held
        })
        .collect();
    let (straight, straight_at) = straight_corners(mesh, st, &sharp).into_iter().unzip();
    Ok(Features { held: sharp.iter().filter(|&&s| s).count(), sharp, stretched, straight, straight_at })
}

/// The charts and polycube positions of the corners where exactly two held edges meet at
/// more than [`STRAIGHT`]: the crease runs on through the corner, and the chart on its one side has a
/// polycube corner where the surface has none. Held fixed there, the quad in that corner has
/// both its edges on one straight line.
fn straight_corners(mesh: &TriMesh, st: &Structure, sharp: &[bool]) -> Vec<(Vec<u32>, [f64; 3])> {
    let p = &mesh.positions;
    // The tangent of an edge's curve at its end `v`: toward its point a quarter of the way along.
    let tangent = |e: &polycube::structure::PolycubeEdge, v: u32| {
        let path: Vec<u32> = if e.corners[0] == v { e.path.clone() } else { e.path.iter().rev().copied().collect() };
        let total = curve_length(p, &path);
        let mut run = 0.0;
        let mut at = path[path.len() - 1];
        for w in path.windows(2) {
            run += norm(sub(p[w[1] as usize], p[w[0] as usize]));
            if run >= 0.25 * total {
                at = w[1];
                break;
            }
        }
        let d = sub(p[at as usize], p[v as usize]);
        d.map(|x| x / norm(d).max(f64::MIN_POSITIVE))
    };
    let mut out = Vec::new();
    for (&v, &at) in &st.corner_position {
        let held: Vec<&polycube::structure::PolycubeEdge> =
            st.edges.iter().zip(sharp).filter(|&(e, &s)| s && e.corners.contains(&v)).map(|(e, _)| e).collect();
        if let [a, b] = held[..]
            && dot(tangent(a, v), tangent(b, v)) < STRAIGHT.to_radians().cos()
        {
            let mut charts: Vec<u32> =
                st.edges.iter().filter(|e| e.corners.contains(&v)).flat_map(|e| e.charts).collect();
            charts.sort_unstable();
            charts.dedup();
            out.push((charts, at));
        }
    }
    out
}

/// Length of a path of mesh vertices.
fn curve_length(positions: &[[f64; 3]], path: &[u32]) -> f64 {
    path.windows(2).map(|w| norm(sub(positions[w[1] as usize], positions[w[0] as usize]))).sum()
}

/// A crease is held only where its polycube edge is at most this many times as long as its
/// curve on the surface. Farther stretched, the lattice crams its nodes along the curve. On
/// fandisk the band that gives the fan's chart its fourth side ends at the flat face in a
/// crease of 0.036 whose polycube edge is 0.278 long (17 cells). The top face's quads were
/// pinched toward it, and a corner of the quad at the polycube corner, both of its edges on
/// the one straight crease, turned past 180°: one hex stayed inverted (min SJ −0.012). With
/// the crease not held: 0 inverted, min SJ 0.040, the same Hausdorff distance (0.50 %).
/// The other meshes of the regress cases came out the same.
pub const STRETCH: f64 = 4.0;

/// Whether a path is a crease line of the input, from the normal turns (radians) across its
/// mesh edges (`along`) and across the other edges of its triangles (`beside`): more than
/// `angle` on average and more than half of it at every edge along, and smooth beside — the
/// turns there that are not creases themselves (below `angle`) under `angle / 8` on average.
///
/// A crease of a CAD part separates smooth faces: on fandisk and the meshed cube the edges
/// beside every crease turn by at most 3° on average. Coarse curved input turns everywhere:
/// the short polycube edges of bunny_npm_lowres's ear (one to four mesh edges turning by
/// 86°–120°) have 16°–27° beside them, armadillo's five such edges 14°–37°. Counted sharp, the
/// ear's held bunny_npm_lowres's minimum scaled Jacobian at 0.26 (0.31 without). The second
/// condition is for paths that run partly along a crease and partly across smooth surface
/// (turns of 5° and 95° on the same bunny's polycube edges, averaging above 60°).
pub fn is_crease(along: &[f64], beside: &[f64], angle: f64) -> bool {
    let smooth: Vec<f64> = beside.iter().copied().filter(|&t| t < angle).collect();
    !along.is_empty()
        && along.iter().sum::<f64>() / along.len() as f64 > angle
        && along.iter().all(|&t| t > 0.5 * angle)
        && smooth.iter().sum::<f64>() <= smooth.len() as f64 * angle / 8.0
}

/// How a boundary node may move, from the charts it lies on, its lattice axes that are free
/// (not fixed by its quads' planes) and the sharp polycube edges (chart pair, axis); also the
/// charts an edge slide is held to.
///
/// A corner where exactly one sharp edge ends is the end of a feature curve: the node slides
/// along that edge, held to its two charts. Held fixed, such corners pinned the worst hexes
/// of bunny_npm_lowres, whose ear has a polycube edge of a single mesh edge that turns by 90°
/// (min SJ 0.12 → 0.24, Hausdorff 0.92 → 0.71 %, before [`is_crease`] looked beside the path).
/// Where two or more meet, it stays.
pub fn slide_of(charts: &[u32], free: &[usize], sharp: &[([u32; 2], usize)]) -> (Slide, Vec<u32>) {
    let on: Vec<&([u32; 2], usize)> =
        sharp.iter().filter(|(pair, _)| pair.iter().all(|c| charts.contains(c))).collect();
    match (on.as_slice(), free) {
        ([], _) => (Slide::Surface, charts.to_vec()),
        ([_], &[axis]) if charts.len() == 2 => (Slide::Edge { axis }, charts.to_vec()),
        (&[&(pair, axis)], _) if charts.len() >= 3 => (Slide::Edge { axis }, pair.to_vec()),
        _ => (Slide::Fixed, charts.to_vec()),
    }
}

/// Per node: its surface position and its freedom (None for interior nodes).
pub type BoundaryNodes = (Vec<Option<[f64; 3]>>, Vec<Option<BoundaryNode>>);

/// Boundary nodes' surface positions and freedoms (None for interior nodes); `features` from
/// [`sharp_edges`].
pub fn boundary_nodes(
    grid: &GridMesh,
    lattice: &Lattice,
    inverse: &InverseMap,
    st: &Structure,
    features: &Features,
) -> Result<BoundaryNodes, HexError> {
    let sharp = &features.sharp;
    let mut axes = vec![0u8; grid.nodes.len()];
    for (q, &d) in grid.quads.iter().zip(&grid.quad_direction) {
        for &v in q {
            axes[v as usize] |= 1 << (d / 2);
        }
    }
    // Sharp polycube edges by their chart pair, with their axis.
    let sharp_pairs: Vec<([u32; 2], usize)> = st
        .edges
        .iter()
        .zip(sharp)
        .filter(|&(_, &s)| s)
        .map(|(e, _)| ([e.charts[0].min(e.charts[1]), e.charts[0].max(e.charts[1])], e.axis))
        .collect();
    // Per node: None inside, Err when the inverse map misses it.
    type Located = Option<Result<([f64; 3], BoundaryNode), ()>>;
    let located: Vec<Located> = (0..grid.nodes.len())
        .into_par_iter()
        .map(|v| {
            if axes[v] == 0 {
                return None;
            }
            let p = lattice.polycube_point(grid.nodes[v]);
            let Some(sp) = inverse.locate(p) else { return Some(Err(())) };
            let free: Vec<usize> = (0..3).filter(|a| axes[v] & (1 << a) == 0).collect();
            let at = inverse.charts_at(p);
            // At a polycube corner the straight crease runs through, fixing the node gives the
            // quad of the one-sided chart's corner a 180° angle; sliding lets it round off.
            // Matched by position too: two corners may share their charts.
            let straight = at.len() >= 3
                && features
                    .straight
                    .iter()
                    .zip(&features.straight_at)
                    .any(|(c, &x)| *c == at && norm(sub(x, p)) <= 1e3 * inverse.tolerance());
            let (slide, charts) = if straight { (Slide::Surface, at) } else { slide_of(&at, &free, &sharp_pairs) };
            Some(Ok((sp.position, BoundaryNode { polycube: p, charts, slide })))
        })
        .collect();
    let misses = located.iter().filter(|l| matches!(l, Some(Err(())))).count();
    if misses > 0 {
        return Err(HexError::InverseMiss { misses });
    }
    Ok(located
        .into_iter()
        .map(|l| match l {
            Some(Ok((x, b))) => (Some(x), Some(b)),
            _ => (None, None),
        })
        .unzip())
}

/// Interior positions by the harmonic extension of the fixed ones over the hexes' edges.
/// Returns every node's position and the CG iterations.
pub fn harmonic_interior(hexes: &[[u32; 8]], fixed: &[Option<[f64; 3]>]) -> (Vec<[f64; 3]>, usize) {
    let n = fixed.len();
    let nbrs = crate::uniform::edge_neighbours(n, hexes);
    // Unknowns: the free nodes, numbered in order.
    let free: Vec<usize> = (0..n).filter(|&v| fixed[v].is_none()).collect();
    let mut slot = vec![usize::MAX; n];
    for (i, &v) in free.iter().enumerate() {
        slot[v] = i;
    }
    // L x = b with L the graph Laplacian on the free nodes, b the fixed neighbours' sum.
    let mut b = vec![[0.0; 3]; free.len()];
    let mut x = vec![[0.0; 3]; free.len()];
    for (i, &v) in free.iter().enumerate() {
        let mut mean = [0.0; 3];
        let mut fixed_count = 0;
        for &u in &nbrs[v] {
            if let Some(p) = fixed[u as usize] {
                for k in 0..3 {
                    b[i][k] += p[k];
                    mean[k] += p[k];
                }
                fixed_count += 1;
            }
        }
        if fixed_count > 0 {
            x[i] = mean.map(|m| m / fixed_count as f64);
        }
    }
    let apply = |x: &[[f64; 3]], out: &mut [[f64; 3]]| {
        out.par_iter_mut().enumerate().for_each(|(i, o)| {
            let v = free[i];
            let mut s = [0.0; 3];
            for &u in &nbrs[v] {
                if slot[u as usize] != usize::MAX {
                    let y = x[slot[u as usize]];
                    for k in 0..3 {
                        s[k] += y[k];
                    }
                }
            }
            let d = nbrs[v].len() as f64;
            *o = [0, 1, 2].map(|k| d * x[i][k] - s[k]);
        });
    };
    let diag: Vec<f64> = free.iter().map(|&v| nbrs[v].len() as f64).collect();
    let cg = geometry::cg3::Cg3Params { tol: 1e-10, max_iter: 10 * free.len().max(10), freeze_converged: true };
    let iterations = geometry::cg3::conjugate_gradients3(&apply, &diag, &b, &mut x, &cg).iterations;
    let mut pos: Vec<[f64; 3]> = fixed.iter().map(|p| p.unwrap_or([0.0; 3])).collect();
    for (i, &v) in free.iter().enumerate() {
        pos[v] = x[i];
    }
    (pos, iterations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_crease_turns_sharply_all_along_between_smooth_faces() {
        let a = 60f64.to_radians();
        let deg = |d: &[f64]| d.iter().map(|x| x.to_radians()).collect::<Vec<_>>();
        let flat = deg(&[0.0, 1.0, 0.5, 2.0]);
        assert!(is_crease(&deg(&[89.0, 90.0, 91.0]), &flat, a));
        assert!(is_crease(&deg(&[90.0]), &flat, a));
        // Other creases beside it (at a corner of the part) do not count against it.
        assert!(is_crease(&deg(&[90.0]), &deg(&[0.0, 90.0, 85.0, 1.0]), a));
        // Sharp on average, flat in places: a path across smooth surface.
        assert!(!is_crease(&deg(&[5.0, 95.0, 110.0, 100.0]), &flat, a));
        assert!(!is_crease(&deg(&[40.0, 45.0]), &flat, a));
        // Sharp, but so is everything around it: coarse curved input.
        assert!(!is_crease(&deg(&[90.0]), &deg(&[20.0, 25.0, 10.0, 30.0]), a));
        assert!(!is_crease(&[], &flat, a));
    }

    #[test]
    fn corners_hold_only_where_features_meet() {
        let sharp = [([1, 2], 0), ([2, 3], 1)];
        // Inside a chart, and on a smooth polycube edge: anywhere on the surface.
        assert_eq!(slide_of(&[1], &[0, 2], &sharp), (Slide::Surface, vec![1]));
        assert_eq!(slide_of(&[1, 3], &[2], &sharp).0, Slide::Surface);
        // On a sharp edge: along it.
        assert_eq!(slide_of(&[1, 2], &[0], &sharp), (Slide::Edge { axis: 0 }, vec![1, 2]));
        // A corner where one sharp edge ends: along that edge, held to its two charts.
        assert_eq!(slide_of(&[1, 2, 4], &[], &sharp), (Slide::Edge { axis: 0 }, vec![1, 2]));
        // A corner where two meet: fixed.
        assert_eq!(slide_of(&[1, 2, 3], &[], &sharp).0, Slide::Fixed);
    }
}

#[cfg(test)]
mod stretch_tests {
    use super::*;

    /// A box's twelve edges are creases; stretch the polycube along one axis past
    /// [`STRETCH`] and the four edges along that axis are no longer held, the rest still are.
    #[test]
    fn creases_are_not_held_where_the_polycube_stretches_them() {
        let mesh = geometry::generate::box_mesh([1.0, 1.0, 1.0], 3);
        let pc = polycube::polycube_segmentation(&mesh, &Default::default()).unwrap();
        let mut st = pc.structure.clone().unwrap();
        let angle = 60f64.to_radians();
        assert_eq!(st.edges.len(), 12);
        let before = sharp_edges(&mesh, &st, angle).unwrap();
        assert!(before.sharp.iter().all(|&s| s));
        assert_eq!((before.held, before.stretched), (12, 0));
        let axis = st.edges[0].axis;
        st.corner_position.values_mut().for_each(|p| p[axis] *= 1.2 * STRETCH);
        let after = sharp_edges(&mesh, &st, angle).unwrap();
        assert_eq!((after.held, after.stretched), (8, 4));
        for (e, s) in st.edges.iter().zip(&after.sharp) {
            assert_eq!(*s, e.axis != axis, "edge {:?} along {}", e.charts, e.axis);
        }
    }
}

#[cfg(test)]
mod straight_tests {
    use super::*;
    use polycube::structure::{PolycubeEdge, Structure};

    fn structure(edges: Vec<PolycubeEdge>) -> Structure {
        let corner_position =
            [(0u32, [0.0; 3]), (2, [1.0, 0.0, 0.0]), (4, [-1.0, 0.0, 0.0]), (5, [0.0, 1.0, 0.0])].into_iter().collect();
        Structure {
            heights: vec![0.0; 3],
            edges,
            loops: Vec::new(),
            corner_position,
            min_edge_length: 1.0,
            delta: 0.1,
            turned_edges: 0,
        }
    }

    /// Corner 0 with a crease running through it along x (0→2 and 0→4) and a third edge
    /// along y (0→5): straight only when exactly the two x edges are held.
    #[test]
    fn a_crease_running_straight_through_a_corner_is_listed() {
        let positions = vec![
            [0.0, 0.0, 0.0],
            [0.5, 0.01, 0.0],
            [1.0, 0.0, 0.0],
            [-0.5, -0.01, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let mesh = TriMesh::new(positions, Vec::new());
        let edge =
            |charts, path: Vec<u32>| PolycubeEdge { charts, corners: [path[0], *path.last().unwrap()], path, axis: 0 };
        // The x edges are stored in both directions to check the tangent is taken from corner 0.
        let st = structure(vec![edge([1, 2], vec![0, 1, 2]), edge([1, 3], vec![4, 3, 0]), edge([2, 3], vec![0, 5])]);
        assert_eq!(straight_corners(&mesh, &st, &[true, true, false]), vec![(vec![1, 2, 3], [0.0; 3])]);
        // Three held edges: a true corner of the surface, fixed as before.
        assert!(straight_corners(&mesh, &st, &[true, true, true]).is_empty());
        // Two held edges at a right angle: a corner of the crease, fixed as before.
        assert!(straight_corners(&mesh, &st, &[true, false, true]).is_empty());
        assert!(straight_corners(&mesh, &st, &[false, false, false]).is_empty());
    }
}
