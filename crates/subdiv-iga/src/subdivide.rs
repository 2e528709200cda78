//! One step of Loop subdivision of a closed triangle mesh (thesis (6.8)–(6.9); Loop 1987), as
//! the refined mesh and the sparse subdivision matrix S with X₁ = S X₀.
//!
//! - Old vertex of valence n: x′ = (1 − nα_n) x + α_n Σ ring, α_n = (5/8 − (3/8 + ¼cos(2π/n))²)/n
//!   (Loop's weights, which the thesis uses — not Warren's 3/(8n)).
//! - Edge (a, b) with wings c, d: e′ = 3/8 (a + b) + 1/8 (c + d).
//!
//! Numbering: the old vertices keep their indices, edge e of [`geometry::Topology::edges`] becomes
//! vertex n₀ + e; face f = (a, b, c) becomes faces 4f … 4f+3 = (a, m_ab, m_ca), (m_ab, b, m_bc),
//! (m_ca, m_bc, c), (m_ab, m_bc, m_ca), orientation kept. After one step no triangle has two
//! extraordinary vertices (every new vertex has valence 6).

use geometry::{Topology, TriMesh};

use crate::error::SubdivError;

/// Loop's vertex weight α_n for valence n.
pub fn loop_alpha(n: usize) -> f64 {
    let n = n as f64;
    let c = 0.375 + 0.25 * (2.0 * std::f64::consts::PI / n).cos();
    (0.625 - c * c) / n
}

/// Weight χ_n of each ring vertex in the limit position of a valence-n vertex,
/// x∞ = (1 − nχ_n) x + χ_n Σ ring (the left eigenvector of the local subdivision matrix).
pub fn limit_weight(n: usize) -> f64 {
    1.0 / (n as f64 + 3.0 / (8.0 * loop_alpha(n)))
}

/// A sparse matrix by rows: row i is `cols[start[i]..start[i+1]]` with `weights` alongside.
#[derive(Debug, Clone, PartialEq)]
pub struct SparseRows {
    /// Number of columns.
    pub columns: usize,
    /// Row offsets (rows + 1).
    pub start: Vec<usize>,
    /// Column of every entry.
    pub cols: Vec<u32>,
    /// Value of every entry.
    pub weights: Vec<f64>,
}

impl SparseRows {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.start.len() - 1
    }

    /// Row i as (column, weight) pairs.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let r = self.start[i]..self.start[i + 1];
        self.cols[r.clone()].iter().copied().zip(self.weights[r].iter().copied())
    }

    /// The product with a column of points.
    pub fn apply(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        (0..self.rows())
            .map(|i| {
                let mut p = [0.0; 3];
                for (c, w) in self.row(i) {
                    for k in 0..3 {
                        p[k] += w * x[c as usize][k];
                    }
                }
                p
            })
            .collect()
    }
}

/// The refined mesh and its subdivision matrix.
#[derive(Debug, Clone)]
pub struct Refined {
    /// The refined mesh (positions S·X₀).
    pub mesh: TriMesh,
    /// S, n₁ × n₀.
    pub matrix: SparseRows,
}

/// One Loop step of a closed, consistently oriented 2-manifold.
pub fn subdivide(mesh: &TriMesh) -> Result<Refined, SubdivError> {
    let topo = Topology::new(mesh)?;
    topo.require_closed_manifold(mesh)?;
    let n0 = mesh.num_vertices();
    let mut start = vec![0usize];
    let (mut cols, mut weights) = (Vec::new(), Vec::new());
    for v in 0..n0 {
        let ring = topo.vertex_vertices.row(v);
        let a = loop_alpha(ring.len());
        cols.push(v as u32);
        weights.push(1.0 - ring.len() as f64 * a);
        for &r in ring {
            cols.push(r);
            weights.push(a);
        }
        start.push(cols.len());
    }
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        cols.extend([a, b]);
        weights.extend([0.375, 0.375]);
        for &f in topo.edge_faces.row(e) {
            let t = mesh.triangles[f as usize];
            let wing = t.iter().copied().find(|&x| x != a && x != b).unwrap_or(a);
            cols.push(wing);
            weights.push(0.125);
        }
        start.push(cols.len());
    }
    let matrix = SparseRows { columns: n0, start, cols, weights };
    let mid = |a: u32, b: u32| n0 as u32 + topo.edge_index(a, b).unwrap_or(0);
    let mut triangles = Vec::with_capacity(4 * mesh.num_faces());
    for &[a, b, c] in &mesh.triangles {
        let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
        triangles.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Ok(Refined { mesh: TriMesh::new(matrix.apply(&mesh.positions), triangles), matrix })
}
