//! Compressed sparse rows: the adjacency-list type of every derived relation.

/// Row `i` holds `indices[offsets[i]..offsets[i + 1]]`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Csr {
    /// `#rows + 1` offsets into `indices`.
    pub offsets: Vec<u32>,
    /// Concatenated rows.
    pub indices: Vec<u32>,
}

impl Csr {
    /// Builds rows from `(row, value)` pairs, keeping the pairs' order within each row
    /// (a stable counting sort, so the result is deterministic).
    pub fn from_pairs(rows: usize, pairs: impl Iterator<Item = (u32, u32)> + Clone) -> Csr {
        let mut counts = vec![0u32; rows + 1];
        for (r, _) in pairs.clone() {
            counts[r as usize + 1] += 1;
        }
        for i in 0..rows {
            counts[i + 1] += counts[i];
        }
        let offsets = counts.clone();
        let mut next = counts;
        let mut indices = vec![0u32; offsets[rows] as usize];
        for (r, v) in pairs {
            let slot = &mut next[r as usize];
            indices[*slot as usize] = v;
            *slot += 1;
        }
        Csr { offsets, indices }
    }

    /// Builds rows from nested lists.
    pub fn from_rows<R: AsRef<[u32]>>(rows: &[R]) -> Csr {
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        let mut indices = Vec::new();
        offsets.push(0);
        for r in rows {
            indices.extend_from_slice(r.as_ref());
            offsets.push(indices.len() as u32);
        }
        Csr { offsets, indices }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Row `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Length of row `i`.
    #[inline]
    pub fn row_len(&self, i: usize) -> usize {
        (self.offsets[i + 1] - self.offsets[i]) as usize
    }

    /// Sorts each row and removes duplicates.
    pub fn sort_dedup_rows(&mut self) {
        let mut out =
            Csr { offsets: Vec::with_capacity(self.offsets.len()), indices: Vec::with_capacity(self.indices.len()) };
        out.offsets.push(0);
        let mut buf = Vec::new();
        for i in 0..self.rows() {
            buf.clear();
            buf.extend_from_slice(self.row(i));
            buf.sort_unstable();
            buf.dedup();
            out.indices.extend_from_slice(&buf);
            out.offsets.push(out.indices.len() as u32);
        }
        *self = out;
    }
}
