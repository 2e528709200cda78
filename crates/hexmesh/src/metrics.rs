//! How far the hex mesh's boundary is from the input surface: the two-sided Hausdorff
//! distance, sampled. Hex side: every boundary quad at a 5×5 bilinear grid of points (its
//! corners, edges and inside; a quad is not planar, the bilinear patch is what the hexes'
//! faces are). Input side: every vertex and triangle centroid of the input, to the boundary
//! quads split into triangles.

use geometry::TriMesh;
use geometry::closest::TriangleBvh;
use rayon::prelude::*;
use serde::Serialize;

/// The two one-sided distances and their maximum, absolute and relative to the input's
/// bounding-box diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Hausdorff {
    /// Largest distance from a hex boundary sample to the input.
    pub hex_to_input: f64,
    /// Largest distance from an input sample to the hex boundary.
    pub input_to_hex: f64,
    /// Mean distance from the hex boundary samples to the input.
    pub mean_hex_to_input: f64,
    /// max of both, over the input's bounding-box diagonal.
    pub relative: f64,
}

/// The input's samples: its vertices, then its triangle centroids.
pub(crate) fn samples(input: &TriMesh) -> Vec<[f64; 3]> {
    input
        .positions
        .iter()
        .copied()
        .chain(input.triangles.iter().map(|t| {
            let p = t.map(|v| input.positions[v as usize]);
            [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0)
        }))
        .collect()
}

/// Hausdorff distance between the quads (`positions`, counter-clockwise) and `input`.
pub fn hausdorff(positions: &[[f64; 3]], quads: &[[u32; 4]], input: &TriMesh, input_bvh: &TriangleBvh) -> Hausdorff {
    const S: usize = 5;
    let (sum, hex_to_input) = quads
        .par_iter()
        .map(|q| {
            let c = q.map(|v| positions[v as usize]);
            let (mut sum, mut max) = (0.0, 0.0f64);
            for i in 0..S {
                for j in 0..S {
                    let (u, w) = (i as f64 / (S - 1) as f64, j as f64 / (S - 1) as f64);
                    let p = [0, 1, 2].map(|k| {
                        (1.0 - u) * (1.0 - w) * c[0][k]
                            + u * (1.0 - w) * c[1][k]
                            + u * w * c[2][k]
                            + (1.0 - u) * w * c[3][k]
                    });
                    let d = input_bvh.nearest(p).map_or(0.0, |r| r.0);
                    sum += d;
                    max = max.max(d);
                }
            }
            (sum, max)
        })
        .collect::<Vec<_>>()
        .into_iter()
        .fold((0.0, 0.0f64), |(s, m), (a, b)| (s + a, m.max(b)));
    let tris: Vec<[u32; 3]> = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    let hex_bvh = TriangleBvh::new(&TriMesh::new(positions.to_vec(), tris));
    let input_to_hex =
        samples(input).par_iter().map(|&p| hex_bvh.nearest(p).map_or(0.0, |r| r.0)).reduce(|| 0.0, f64::max);
    let diag = input.bounding_box().diagonal().max(f64::MIN_POSITIVE);
    Hausdorff {
        hex_to_input,
        input_to_hex,
        mean_hex_to_input: sum / (quads.len() * S * S).max(1) as f64,
        relative: hex_to_input.max(input_to_hex) / diag,
    }
}
