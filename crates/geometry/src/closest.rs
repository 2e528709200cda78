//! Distances from points to triangle surfaces: the closest point of a triangle (Ericson, *Real-Time
//! Collision Detection*, 5.1.5: Voronoi regions of the vertices, edges and face) and a
//! bounding-volume hierarchy over a mesh's triangles for nearest-surface queries — what the
//! smoothing metrics (distance to a reference) and Hausdorff distances need.

use crate::trimesh::TriMesh;
use crate::vec3::{add, dot, scale, sub};

/// The point of triangle (a, b, c) closest to p.
pub fn closest_point_triangle(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return add(a, scale(ab, d1 / (d1 - d3)));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return add(a, scale(ac, d2 / (d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return add(b, scale(sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    let denom = va + vb + vc;
    if !(denom.abs() > 0.0) {
        // A degenerate triangle: the nearest of its three edges' closest points.
        let seg = |u: [f64; 3], v: [f64; 3]| {
            let d = sub(v, u);
            let l = dot(d, d);
            let t = if l > 0.0 { (dot(sub(p, u), d) / l).clamp(0.0, 1.0) } else { 0.0 };
            add(u, scale(d, t))
        };
        let dist = |q: [f64; 3]| dot(sub(p, q), sub(p, q));
        return [seg(a, b), seg(b, c), seg(c, a)].into_iter().min_by(|x, y| dist(*x).total_cmp(&dist(*y))).unwrap_or(a);
    }
    let (v, w) = (vb / denom, vc / denom);
    add(a, add(scale(ab, v), scale(ac, w)))
}

/// A node of the hierarchy: a box and either two children or a run of triangles.
#[derive(Debug, Clone)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Children (left, right) for an inner node.
    children: Option<(u32, u32)>,
    /// The run of `order` a leaf holds.
    start: u32,
    end: u32,
}

/// A bounding-volume hierarchy (axis-aligned boxes, median splits) over a mesh's triangles.
#[derive(Debug, Clone)]
pub struct TriangleBvh {
    triangles: Vec<[[f64; 3]; 3]>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

const LEAF: usize = 8;

impl TriangleBvh {
    /// Builds the hierarchy of `mesh`'s triangles.
    pub fn new(mesh: &TriMesh) -> TriangleBvh {
        let triangles: Vec<[[f64; 3]; 3]> =
            mesh.triangles.iter().map(|t| t.map(|v| mesh.positions[v as usize])).collect();
        let centres: Vec<[f64; 3]> =
            triangles.iter().map(|t| [0, 1, 2].map(|k| (t[0][k] + t[1][k] + t[2][k]) / 3.0)).collect();
        let mut bvh = TriangleBvh { order: (0..triangles.len() as u32).collect(), triangles, nodes: Vec::new() };
        if !bvh.triangles.is_empty() {
            bvh.build(0, bvh.order.len(), &centres);
        }
        bvh
    }

    fn build(&mut self, start: usize, end: usize, centres: &[[f64; 3]]) -> u32 {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &f in &self.order[start..end] {
            for p in &self.triangles[f as usize] {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(Node { lo, hi, children: None, start: start as u32, end: end as u32 });
        if end - start > LEAF {
            let axis = (0..3).max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b]))).unwrap_or(0);
            let mid = (start + end) / 2;
            self.order[start..end].select_nth_unstable_by(mid - start, |&x, &y| {
                centres[x as usize][axis].total_cmp(&centres[y as usize][axis]).then(x.cmp(&y))
            });
            let left = self.build(start, mid, centres);
            let right = self.build(mid, end, centres);
            self.nodes[id as usize].children = Some((left, right));
        }
        id
    }

    /// The nearest surface point to p: (distance, triangle, point); None for an empty mesh.
    pub fn nearest(&self, p: [f64; 3]) -> Option<(f64, usize, [f64; 3])> {
        self.nearest_where(p, |_| true)
    }

    /// The nearest point to p on the triangles `accept` takes: (distance, triangle, point);
    /// None when it takes none.
    pub fn nearest_where(&self, p: [f64; 3], accept: impl Fn(usize) -> bool) -> Option<(f64, usize, [f64; 3])> {
        if self.nodes.is_empty() {
            return None;
        }
        let box_d2 = |n: &Node| {
            (0..3)
                .map(|k| {
                    let d = (n.lo[k] - p[k]).max(0.0).max(p[k] - n.hi[k]);
                    d * d
                })
                .sum::<f64>()
        };
        let mut best = (f64::INFINITY, 0usize, p);
        let mut stack = vec![0u32];
        while let Some(id) = stack.pop() {
            let node = &self.nodes[id as usize];
            if box_d2(node) >= best.0 {
                continue;
            }
            match node.children {
                Some((l, r)) => {
                    // Nearer child last, so it is searched first.
                    let (dl, dr) = (box_d2(&self.nodes[l as usize]), box_d2(&self.nodes[r as usize]));
                    if dl < dr {
                        stack.extend([r, l]);
                    } else {
                        stack.extend([l, r]);
                    }
                }
                None => {
                    for &f in &self.order[node.start as usize..node.end as usize] {
                        if !accept(f as usize) {
                            continue;
                        }
                        let [a, b, c] = self.triangles[f as usize];
                        let q = closest_point_triangle(p, a, b, c);
                        let d = sub(p, q);
                        let d2 = dot(d, d);
                        if d2 < best.0 || (d2 == best.0 && (f as usize) < best.1) {
                            best = (d2, f as usize, q);
                        }
                    }
                }
            }
        }
        best.0.is_finite().then(|| (best.0.sqrt(), best.1, best.2))
    }
}

/// Mean and largest distance from the vertices of `from` to the surface `to` (one side of a
/// Hausdorff distance; take the larger of both sides for the two-sided one).
pub fn vertex_distances(from: &TriMesh, to: &TriangleBvh) -> Option<(f64, f64)> {
    if from.positions.is_empty() {
        return None;
    }
    let mut sum = 0.0;
    let mut max = 0.0f64;
    for &p in &from.positions {
        let (d, _, _) = to.nearest(p)?;
        sum += d;
        max = max.max(d);
    }
    Some((sum / from.positions.len() as f64, max))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failing unwrap is a failing test
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn nearest_where_skips_the_triangles_it_does_not_take() {
        // A slab 1 thick: from a point inside 0.4 above its bottom (facing down), its top is
        // the nearest side that faces up.
        let a = crate::generate::box_mesh([4.0, 4.0, 1.0], 2);
        let bvh = TriangleBvh::new(&a);
        let p = [1.1, 1.2, 0.4];
        let (d, t, _) = bvh.nearest(p).unwrap();
        assert!((d - 0.4).abs() < 1e-12, "{d}");
        let up = |f: usize| a.face_cross(f)[2] > 0.0;
        assert!(!up(t));
        let (d, t, q) = bvh.nearest_where(p, up).unwrap();
        assert!(up(t) && (d - 0.6).abs() < 1e-12 && (q[2] - 1.0).abs() < 1e-12, "{d} {q:?}");
        assert!(bvh.nearest_where(p, |_| false).is_none());
    }

    fn brute(mesh: &TriMesh, p: [f64; 3]) -> f64 {
        mesh.triangles
            .iter()
            .map(|t| {
                let q = closest_point_triangle(
                    p,
                    mesh.positions[t[0] as usize],
                    mesh.positions[t[1] as usize],
                    mesh.positions[t[2] as usize],
                );
                dot(sub(p, q), sub(p, q)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Every Voronoi region of a triangle: vertices, edges, face, and points in its plane.
    #[test]
    fn closest_points_of_a_triangle() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]);
        for (p, want) in [
            ([-1.0, -1.0, 3.0], a),
            ([3.0, -1.0, 0.0], b),
            ([-0.5, 3.0, 1.0], c),
            ([1.0, -2.0, 1.0], [1.0, 0.0, 0.0]),
            ([-2.0, 1.0, -1.0], [0.0, 1.0, 0.0]),
            ([2.0, 2.0, 0.0], [1.0, 1.0, 0.0]),
            ([0.5, 0.5, 4.0], [0.5, 0.5, 0.0]),
        ] {
            let q = closest_point_triangle(p, a, b, c);
            assert!((0..3).all(|k| (q[k] - want[k]).abs() < 1e-12), "{p:?}: {q:?}, want {want:?}");
        }
        // Degenerate (collinear) triangle: the nearest point of the segment.
        let q = closest_point_triangle([1.0, 1.0, 0.0], a, b, [1.0, 0.0, 0.0]);
        assert!((q[0] - 1.0).abs() < 1e-12 && q[1].abs() < 1e-12);
    }

    /// The hierarchy finds the brute-force nearest distance at random points near and far.
    #[test]
    fn hierarchy_matches_brute_force() {
        let mesh = crate::generate::torus(2.0, 0.6, 40, 20);
        let bvh = TriangleBvh::new(&mesh);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..300 {
            let p = [0, 1, 2].map(|_| rng.random_range(-3.5..3.5));
            let (d, f, q) = bvh.nearest(p).unwrap();
            assert!((d - brute(&mesh, p)).abs() < 1e-12, "{p:?}");
            let t = mesh.triangles[f];
            let q2 = closest_point_triangle(
                p,
                mesh.positions[t[0] as usize],
                mesh.positions[t[1] as usize],
                mesh.positions[t[2] as usize],
            );
            assert!((0..3).all(|k| (q[k] - q2[k]).abs() < 1e-12));
        }
        assert!(TriangleBvh::new(&TriMesh::new(Vec::new(), Vec::new())).nearest([0.0; 3]).is_none());
    }

    /// Every vertex of a sphere mesh scaled by 1.01 is 0.01 from the unit sphere mesh (its own
    /// vertex below is nearest); the unit mesh's vertices are at most 0.01 from the big one.
    #[test]
    fn distances_between_two_spheres() {
        let unit = crate::generate::icosphere(3);
        let mut big = unit.clone();
        big.positions.iter_mut().for_each(|p| *p = p.map(|x| 1.01 * x));
        let (mean, max) = vertex_distances(&big, &TriangleBvh::new(&unit)).unwrap();
        assert!((mean - 0.01).abs() < 1e-12 && (max - 0.01).abs() < 1e-12, "{mean} {max}");
        let (mean, max) = vertex_distances(&unit, &TriangleBvh::new(&big)).unwrap();
        assert!(mean > 0.005 && max <= 0.01 + 1e-12, "{mean} {max}");
    }
}
