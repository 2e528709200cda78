//! Sparse symmetric matrices sharing one pattern: C, M^L and M^S of a surface all couple the
//! same pairs of control vertices (those of a common patch), so they are stored as one CSR
//! pattern with a value array per matrix.

use faer::sparse::{SparseColMat, Triplet};

use crate::error::SubdivError;
use crate::subdivide::SparseRows;

/// A CSR pattern of an n × n matrix: row i has the sorted columns `cols[start[i]..start[i+1]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pattern {
    /// Rows (= columns).
    pub n: usize,
    /// Row offsets, n + 1.
    pub start: Vec<usize>,
    /// Column of every entry, sorted within a row.
    pub cols: Vec<u32>,
}

impl Pattern {
    /// The pattern holding every (i, j) of `entries` once.
    pub fn from_entries(n: usize, entries: impl IntoIterator<Item = (u32, u32)>) -> Pattern {
        let mut rows: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, j) in entries {
            rows[i as usize].push(j);
        }
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut cols = Vec::new();
        for mut r in rows {
            r.sort_unstable();
            r.dedup();
            cols.extend(r);
            start.push(cols.len());
        }
        Pattern { n, start, cols }
    }

    /// The pattern coupling every pair of vertices within each clique (a patch's control net):
    /// a marker per row instead of sorting the duplicates, which are many (a vertex is in the
    /// nets of a dozen or more faces).
    pub fn from_cliques(n: usize, cliques: &[Vec<u32>]) -> Pattern {
        let mut member: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (c, clique) in cliques.iter().enumerate() {
            for &v in clique {
                member[v as usize].push(c as u32);
            }
        }
        let mut mark = vec![u32::MAX; n];
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut cols = Vec::new();
        for (i, cs) in member.iter().enumerate() {
            let from = cols.len();
            for &c in cs {
                for &j in &cliques[c as usize] {
                    if mark[j as usize] != i as u32 {
                        mark[j as usize] = i as u32;
                        cols.push(j);
                    }
                }
            }
            cols[from..].sort_unstable();
            start.push(cols.len());
        }
        Pattern { n, start, cols }
    }

    /// The diagonal pattern.
    pub fn diagonal(n: usize) -> Pattern {
        Pattern { n, start: (0..=n).collect(), cols: (0..n as u32).collect() }
    }

    /// Stored entries.
    pub fn nnz(&self) -> usize {
        self.cols.len()
    }

    /// The slot of (i, j), if stored.
    pub fn find(&self, i: u32, j: u32) -> Option<usize> {
        let r = self.start[i as usize]..self.start[i as usize + 1];
        self.cols[r.clone()].binary_search(&j).ok().map(|k| r.start + k)
    }

    /// Row i's slots.
    pub fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i]..self.start[i + 1]
    }

    /// y = A x for the values `vals`.
    pub fn mul(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = self.row(i).map(|k| vals[k] * x[self.cols[k] as usize]).sum();
        }
    }

    /// ‖A‖₁ (the largest absolute column sum; = ‖A‖_∞ for a symmetric A).
    pub fn norm1(&self, vals: &[f64]) -> f64 {
        (0..self.n).map(|i| self.row(i).map(|k| vals[k].abs()).sum::<f64>()).fold(0.0, f64::max)
    }

    /// The diagonal of A.
    pub fn diag(&self, vals: &[f64]) -> Vec<f64> {
        (0..self.n).map(|i| self.find(i as u32, i as u32).map_or(0.0, |k| vals[k])).collect()
    }

    /// A dense row-major copy (small problems and tests).
    pub fn dense(&self, vals: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut d = vec![0.0; n * n];
        for i in 0..n {
            for k in self.row(i) {
                d[i * n + self.cols[k] as usize] = vals[k];
            }
        }
        d
    }

    /// As a faer matrix with the value of slot k given by `vals(k)`.
    pub fn faer(&self, vals: impl Fn(usize) -> f64) -> Result<SparseColMat<usize, f64>, SubdivError> {
        let trips: Vec<Triplet<usize, usize, f64>> = (0..self.n)
            .flat_map(|i| self.row(i).map(move |k| (i, k)))
            .map(|(i, k)| Triplet::new(i, self.cols[k] as usize, vals(k)))
            .collect();
        SparseColMat::try_new_from_triplets(self.n, self.n, &trips)
            .map_err(|e| SubdivError::InvalidParameter { name: "matrix", message: format!("{e:?}") })
    }

    /// Sᵀ A S for every value array of A at once (S n × n₀ by rows): the coarse matrices of a
    /// refined surface. Rows are formed one at a time with a dense accumulator, in a fixed
    /// order, so the sums do not depend on threads.
    pub fn project(&self, values: &[&[f64]], s: &SparseRows) -> (Pattern, Vec<Vec<f64>>) {
        let n0 = s.columns;
        // Sᵀ by rows: for coarse a, the fine rows i with S_ia ≠ 0.
        let mut st: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n0];
        for i in 0..s.rows() {
            for (a, w) in s.row(i) {
                st[a as usize].push((i as u32, w));
            }
        }
        let m = values.len();
        let mut start = vec![0usize];
        let mut cols = Vec::new();
        let mut out: Vec<Vec<f64>> = vec![Vec::new(); m];
        let mut acc = vec![0.0f64; n0 * m];
        let mut seen = vec![false; n0];
        let mut touched: Vec<u32> = Vec::new();
        for row in &st {
            // (Sᵀ A S)_a· = Σ_i S_ia Σ_j A_ij S_j·.
            for &(i, wa) in row {
                for k in self.row(i as usize) {
                    let j = self.cols[k] as usize;
                    for (b, wb) in s.row(j) {
                        let b = b as usize;
                        if !seen[b] {
                            seen[b] = true;
                            touched.push(b as u32);
                        }
                        let w = wa * wb;
                        for (v, vals) in values.iter().enumerate() {
                            acc[b * m + v] += w * vals[k];
                        }
                    }
                }
            }
            touched.sort_unstable();
            for &b in &touched {
                let b = b as usize;
                cols.push(b as u32);
                for v in 0..m {
                    out[v].push(acc[b * m + v]);
                    acc[b * m + v] = 0.0;
                }
                seen[b] = false;
            }
            touched.clear();
            start.push(cols.len());
        }
        (Pattern { n: n0, start, cols }, out)
    }
}
