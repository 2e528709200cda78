//! Segmentation metrics against a truth labelling.
//!
//! - **SA** (3.12): the fraction of pixels whose cluster is matched to their truth class, the
//!   clusters matched one-to-one to classes by the Hungarian algorithm on the overlap counts
//!   (maximum total agreement; clusters left unmatched count as wrong).
//! - **Dice** per truth class under that matching: 2|A∩B| / (|A| + |B|).
//! - **BR** (3.13), **BP**, **BF**: a boundary pixel is one whose right, lower (or, in 3D,
//!   back) face neighbour has another label — the same rule for result and truth. BR is the
//!   share of truth boundary pixels with a result boundary pixel within the tolerance window
//!   (Chebyshev distance ≤ 2 px: the 5×5 window), BP the share of result boundary pixels with a
//!   truth boundary pixel within it, BF = 2·BP·BR / (BP + BR), the BSDS boundary F-measure.
//!   BR alone rewards speckle (every pixel a boundary gives BR = 1); BP and BF do not.
//!
//! Every value is a fraction in [0, 1].

use serde::Serialize;

use crate::error::SegError;
use crate::hungarian::min_cost_assignment;

/// Metrics of a segmentation against a truth.
#[derive(Debug, Clone, Serialize)]
pub struct SegMetrics {
    /// Segmentation accuracy (3.12) in [0, 1].
    pub sa: f64,
    /// Boundary recall (3.13) in [0, 1].
    pub br: f64,
    /// Boundary precision in [0, 1].
    pub bp: f64,
    /// Boundary F-measure in [0, 1].
    pub bf: f64,
    /// Dice per truth class (in the order of `classes`).
    pub dice: Vec<f64>,
    /// The truth class values, sorted.
    pub classes: Vec<u32>,
    /// Cluster → truth class value (`null` when unmatched), indexed by cluster label.
    pub mapping: Vec<Option<u32>>,
    /// Boundary tolerance in pixels.
    pub tolerance: usize,
}

/// Compares `labels` with `truth` on a grid of `dims`; any label values (they are compacted).
pub fn evaluate(labels: &[u32], truth: &[u32], dims: [usize; 3], tolerance: usize) -> Result<SegMetrics, SegError> {
    let n: usize = dims.iter().product();
    if n == 0 {
        return Err(SegError::Empty);
    }
    if labels.len() != n || truth.len() != n {
        return Err(SegError::SizeMismatch {
            what: "truth",
            expected: dims.to_vec(),
            got: vec![truth.len().min(labels.len())],
        });
    }
    let (lab_ids, lab) = compact(labels);
    let (classes, tru) = compact(truth);
    let (nl, nc) = (lab_ids.len(), classes.len());
    let mut overlap = vec![0u64; nl * nc];
    for i in 0..n {
        overlap[lab[i] as usize * nc + tru[i] as usize] += 1;
    }
    let cost: Vec<f64> = overlap.iter().map(|&o| -(o as f64)).collect();
    let assign = min_cost_assignment(&cost, nl, nc);
    let correct: u64 = assign.iter().enumerate().filter_map(|(k, c)| c.map(|c| overlap[k * nc + c])).sum();
    let sa = correct as f64 / n as f64;
    let mut dice = Vec::with_capacity(nc);
    let lab_size: Vec<u64> = (0..nl).map(|k| (0..nc).map(|c| overlap[k * nc + c]).sum()).collect();
    let cls_size: Vec<u64> = (0..nc).map(|c| (0..nl).map(|k| overlap[k * nc + c]).sum()).collect();
    for c in 0..nc {
        let k = assign.iter().position(|&a| a == Some(c));
        let (inter, a) = k.map_or((0, 0), |k| (overlap[k * nc + c], lab_size[k]));
        let denom = a + cls_size[c];
        dice.push(if denom > 0 { 2.0 * inter as f64 / denom as f64 } else { 1.0 });
    }
    // Mapping indexed by the caller's label values (0..=max label).
    let max_label = lab_ids.iter().copied().max().unwrap_or(0) as usize;
    let mut mapping = vec![None; max_label + 1];
    for (k, &id) in lab_ids.iter().enumerate() {
        mapping[id as usize] = assign[k].map(|c| classes[c]);
    }
    let rb = boundary(labels, dims);
    let tb = boundary(truth, dims);
    let rd = dilate(&rb, dims, tolerance);
    let td = dilate(&tb, dims, tolerance);
    let ratio = |a: &[bool], near: &[bool]| {
        let total = a.iter().filter(|&&b| b).count();
        if total == 0 {
            return 1.0;
        }
        a.iter().zip(near).filter(|(a, n)| **a && **n).count() as f64 / total as f64
    };
    let br = ratio(&tb, &rd);
    let bp = ratio(&rb, &td);
    let bf = if bp + br > 0.0 { 2.0 * bp * br / (bp + br) } else { 0.0 };
    Ok(SegMetrics { sa, br, bp, bf, dice, classes, mapping, tolerance })
}

/// Distinct values sorted, and each element's index among them.
fn compact(v: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut ids: Vec<u32> = v.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let idx = v.iter().map(|x| ids.binary_search(x).unwrap_or(0) as u32).collect();
    (ids, idx)
}

/// Boundary pixels: the right, lower or back face neighbour has another label.
pub fn boundary(labels: &[u32], dims: [usize; 3]) -> Vec<bool> {
    let [nx, ny, nz] = dims;
    (0..labels.len())
        .map(|i| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            (x + 1 < nx && labels[i + 1] != labels[i])
                || (y + 1 < ny && labels[i + nx] != labels[i])
                || (z + 1 < nz && labels[i + nx * ny] != labels[i])
        })
        .collect()
}

/// Chebyshev dilation by `r` (separable running maximum along each axis).
fn dilate(b: &[bool], dims: [usize; 3], r: usize) -> Vec<bool> {
    let [nx, ny, nz] = dims;
    let mut cur = b.to_vec();
    for (axis, len, stride) in [(0, nx, 1), (1, ny, nx), (2, nz, nx * ny)] {
        if len <= 1 || r == 0 {
            continue;
        }
        let _ = axis;
        let src = cur.clone();
        for (i, out) in cur.iter_mut().enumerate() {
            let pos = (i / stride) % len;
            let lo = pos.saturating_sub(r);
            let hi = (pos + r).min(len - 1);
            let base = i - pos * stride;
            *out = (lo..=hi).any(|p| src[base + p * stride]);
        }
    }
    cur
}
