//! Superpixel metrics against human segmentations, with the definitions of `PEERS.md` (so our
//! numbers compare with the scikit-image / OpenCV rows there). n is the pixel count, S runs
//! over superpixels, G over truth regions, |·| counts pixels:
//!
//! - **UE**, the thesis' undersegmentation error (3.15): `(1/n)[Σ_G Σ_{S: S∩G≠∅} |S| − n]`.
//!   It charges a superpixel's whole area to every region it touches, so a single stray
//!   boundary pixel costs a full superpixel; it is not bounded by 1.
//! - **UE_NP**, Neubert & Protzel's corrected UE: `(1/n) Σ_G Σ_{S∩G≠∅} min(|S∩G|, |S−G|)` —
//!   each overlap is charged only its smaller side.
//! - **ASA**, achievable segmentation accuracy: `(1/n) Σ_S max_G |S∩G|`, the accuracy of the
//!   best segmentation that can be built from the superpixels.
//! - **BR@t**, boundary recall: the share of truth boundary pixels with a superpixel boundary
//!   pixel within the (2t+1)×(2t+1) window around them (clipped at the image border). A boundary
//!   pixel is one whose right or lower 4-neighbour has another label — the same rule for truth
//!   and superpixels. A truth with no boundary at all has nothing to recall: BR = 1 (the
//!   superpixel-benchmark code returns 0 there; BSDS truths always have boundaries).
//! - **CO**, Schick et al.'s compactness: `Σ_S (|S|/n) · 4π|S| / P_S²`, where the perimeter
//!   P_S counts the 4-neighbour pixel edges between S and other superpixels **and the image
//!   border**, as `Evaluation::computeCompactness` of davidstutz/superpixel-benchmark
//!   (lib_eval/evaluation.cpp) does: a pixel on the border adds one edge per side that lies on
//!   it. An a×a square has P = 4a, so CO ≤ π/4 on the pixel grid.
//! - **superpixels**: the number of distinct labels, as produced (no relabelling or merging).
//!
//! Labels and truths may use any `u32` values. Overlaps are counted sparsely (a dense table when
//! #S·#G is small, a hash map of (S, G) pairs otherwise) and boundary recall uses a summed-area
//! table of the superpixel boundary, so one evaluation is O(n). All sums are integers until the
//! final division, so the values do not depend on the summation order or thread count.

use std::collections::HashMap;

use rayon::prelude::*;
use serde::Serialize;

use crate::error::{SuperpixelError, invalid};

/// Metrics of one superpixel labelling against one truth (or their mean over several truths).
/// Every field but `superpixels` is a fraction; see the module documentation for definitions.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SuperpixelMetrics {
    /// Undersegmentation error (thesis 3.15), ≥ 0, not bounded by 1.
    pub ue: f64,
    /// Neubert–Protzel undersegmentation error in [0, 1] (1 only when no truth region holds
    /// more than half of any superpixel).
    pub ue_np: f64,
    /// Boundary recall at the given tolerance, in [0, 1].
    pub br: f64,
    /// Achievable segmentation accuracy in [0, 1].
    pub asa: f64,
    /// Schick compactness with 4-neighbour perimeters (border edges counted), in (0, π/4].
    pub co: f64,
    /// Number of distinct superpixel labels.
    pub superpixels: usize,
}

/// Evaluates superpixel `labels` against one `truth`, both `w·h` and x fastest; `tolerance` is
/// the boundary-recall half-window t in pixels (2 in the benchmarks).
///
/// Errors: `Empty` for a zero-sized grid; `SizeMismatch` when `truth` (or `labels`) does not
/// hold `w·h` values — a slice of the same width is reported with its height, any other as
/// `[len, 1]`.
pub fn evaluate(
    labels: &[u32],
    truth: &[u32],
    dims: [usize; 2],
    tolerance: usize,
) -> Result<SuperpixelMetrics, SuperpixelError> {
    let sp = Superpixels::new(labels, dims)?;
    sp.against(truth, tolerance)
}

/// Evaluates `labels` against each of several human segmentations (BSDS has five per image):
/// returns the mean of every field over the truths, and the metrics per truth in their order.
/// The superpixel side (compaction, boundary table, compactness) is computed once; the truths
/// are evaluated in parallel and averaged in order.
///
/// Errors: as [`evaluate`], and `InvalidParameter` when `truths` is empty.
pub fn evaluate_many(
    labels: &[u32],
    truths: &[Vec<u32>],
    dims: [usize; 2],
    tolerance: usize,
) -> Result<(SuperpixelMetrics, Vec<SuperpixelMetrics>), SuperpixelError> {
    if truths.is_empty() {
        return Err(invalid("truths", "no truth segmentation given"));
    }
    let sp = Superpixels::new(labels, dims)?;
    let per: Vec<SuperpixelMetrics> = truths.par_iter().map(|t| sp.against(t, tolerance)).collect::<Result<_, _>>()?;
    let k = per.len() as f64;
    let mean = |f: fn(&SuperpixelMetrics) -> f64| per.iter().map(f).sum::<f64>() / k;
    let m = SuperpixelMetrics {
        ue: mean(|m| m.ue),
        ue_np: mean(|m| m.ue_np),
        br: mean(|m| m.br),
        asa: mean(|m| m.asa),
        co: mean(|m| m.co),
        superpixels: sp.count,
    };
    Ok((m, per))
}

/// What does not depend on the truth.
struct Superpixels {
    dims: [usize; 2],
    /// Dense superpixel ids in 0..count.
    ids: Vec<u32>,
    count: usize,
    sizes: Vec<u64>,
    /// Summed-area table of the superpixel boundary map, (w+1)×(h+1).
    boundary_sat: Vec<u32>,
    co: f64,
}

impl Superpixels {
    fn new(labels: &[u32], dims: [usize; 2]) -> Result<Self, SuperpixelError> {
        let [w, h] = dims;
        let n = w.checked_mul(h).ok_or_else(|| invalid("dims", format!("{w}×{h} overflows")))?;
        if n == 0 {
            return Err(SuperpixelError::Empty);
        }
        check_len("labels", labels.len(), dims)?;
        let (ids, count) = compact(labels);
        let mut sizes = vec![0u64; count];
        for &s in &ids {
            sizes[s as usize] += 1;
        }
        let boundary_sat = summed_area(&boundary_map(&ids, dims), dims);
        let co = compactness(&ids, &sizes, dims);
        Ok(Superpixels { dims, ids, count, sizes, boundary_sat, co })
    }

    fn against(&self, truth: &[u32], tolerance: usize) -> Result<SuperpixelMetrics, SuperpixelError> {
        check_len("truth", truth.len(), self.dims)?;
        let n = self.ids.len() as u64;
        let (gids, ng) = compact(truth);
        // Overlap counts |S∩G| for every pair that meets; dense when the table is small.
        let pairs: Vec<(u32, u64)> = if self.count.saturating_mul(ng) <= 4 * self.ids.len() + 1024 {
            let mut t = vec![0u64; self.count * ng];
            for (&s, &g) in self.ids.iter().zip(&gids) {
                t[s as usize * ng + g as usize] += 1;
            }
            t.iter().enumerate().filter(|(_, c)| **c > 0).map(|(i, &c)| ((i / ng) as u32, c)).collect()
        } else {
            let mut m: HashMap<(u32, u32), u64> = HashMap::new();
            for (&s, &g) in self.ids.iter().zip(&gids) {
                *m.entry((s, g)).or_insert(0) += 1;
            }
            m.into_iter().map(|((s, _), c)| (s, c)).collect()
        };
        let mut touched_area = 0u64; // Σ_G Σ_{S∩G≠∅} |S|
        let mut np = 0u64;
        let mut best = vec![0u64; self.count];
        for &(s, c) in &pairs {
            let size = self.sizes[s as usize];
            touched_area += size;
            np += c.min(size - c);
            best[s as usize] = best[s as usize].max(c);
        }
        let nf = n as f64;
        Ok(SuperpixelMetrics {
            ue: (touched_area - n) as f64 / nf,
            ue_np: np as f64 / nf,
            br: self.boundary_recall(&boundary_map(&gids, self.dims), tolerance),
            asa: best.iter().sum::<u64>() as f64 / nf,
            co: self.co,
            superpixels: self.count,
        })
    }

    fn boundary_recall(&self, truth_boundary: &[bool], t: usize) -> f64 {
        let [w, h] = self.dims;
        let sat = &self.boundary_sat;
        let (mut found, mut total) = (0u64, 0u64);
        for y in 0..h {
            let (y0, y1) = (y.saturating_sub(t), (y + t + 1).min(h));
            for x in 0..w {
                if !truth_boundary[y * w + x] {
                    continue;
                }
                total += 1;
                let (x0, x1) = (x.saturating_sub(t), (x + t + 1).min(w));
                let at = |xx: usize, yy: usize| sat[yy * (w + 1) + xx] as i64;
                if at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0) > 0 {
                    found += 1;
                }
            }
        }
        if total == 0 { 1.0 } else { found as f64 / total as f64 }
    }
}

fn check_len(what: &'static str, len: usize, dims: [usize; 2]) -> Result<(), SuperpixelError> {
    let [w, h] = dims;
    if len == w * h {
        return Ok(());
    }
    let got = if len.is_multiple_of(w) { [w, len / w] } else { [len, 1] };
    Err(SuperpixelError::SizeMismatch { what, expected: dims, got })
}

/// Dense ids 0..k in order of first appearance.
fn compact(labels: &[u32]) -> (Vec<u32>, usize) {
    let n = labels.len();
    let max = labels.iter().copied().max().unwrap_or(0) as usize;
    let mut next = 0u32;
    let ids = if max < 4 * n + 1024 {
        let mut map = vec![u32::MAX; max + 1];
        labels
            .iter()
            .map(|&l| {
                let m = &mut map[l as usize];
                if *m == u32::MAX {
                    *m = next;
                    next += 1;
                }
                *m
            })
            .collect()
    } else {
        let mut map: HashMap<u32, u32> = HashMap::new();
        labels
            .iter()
            .map(|&l| {
                *map.entry(l).or_insert_with(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect()
    };
    (ids, next as usize)
}

/// A pixel is on a boundary when its right or lower 4-neighbour has another label.
fn boundary_map(ids: &[u32], dims: [usize; 2]) -> Vec<bool> {
    let [w, h] = dims;
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            (x + 1 < w && ids[i + 1] != ids[i]) || (y + 1 < h && ids[i + w] != ids[i])
        })
        .collect()
}

/// `sat[y·(w+1) + x]` = number of true pixels in [0, x) × [0, y).
fn summed_area(map: &[bool], dims: [usize; 2]) -> Vec<u32> {
    let [w, h] = dims;
    let mut sat = vec![0u32; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut row = 0u32;
        for x in 0..w {
            row += map[y * w + x] as u32;
            sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + row;
        }
    }
    sat
}

/// Schick compactness; perimeters count edges to other superpixels and to the image border.
fn compactness(ids: &[u32], sizes: &[u64], dims: [usize; 2]) -> f64 {
    let [w, h] = dims;
    let mut perimeter = vec![0u64; sizes.len()];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let l = ids[i];
            let differs = |cond: bool, j: usize| !cond || ids[j] != l;
            let edges = differs(x > 0, i.wrapping_sub(1)) as u64
                + differs(x + 1 < w, i + 1) as u64
                + differs(y > 0, i.wrapping_sub(w)) as u64
                + differs(y + 1 < h, i + w) as u64;
            perimeter[l as usize] += edges;
        }
    }
    let n = ids.len() as f64;
    sizes
        .iter()
        .zip(&perimeter)
        .map(|(&a, &p)| {
            let (a, p) = (a as f64, p as f64);
            (a / n) * 4.0 * std::f64::consts::PI * a / (p * p)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    // Truth: left half 0, right half 1. Superpixels: two 2×2 squares on top, a 3×2 block and
    // a 1×2 column below; the 3×2 block straddles the truth boundary.
    const TRUTH: [u32; 16] = [0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1];
    #[rustfmt::skip]
    const LABELS: [u32; 16] = [
        0, 0, 1, 1,
        0, 0, 1, 1,
        2, 2, 2, 3,
        2, 2, 2, 3,
    ];

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn hand_computed_4x4() {
        let m = evaluate(&LABELS, &TRUTH, [4, 4], 0).expect("valid");
        // G0 meets S0 (4) and S2 (6), G1 meets S1 (4), S2 (6), S3 (2): (22 − 16) / 16
        assert!(close(m.ue, 6.0 / 16.0), "ue {}", m.ue);
        // only S2 is split: min(4, 2) for G0 plus min(2, 4) for G1
        assert!(close(m.ue_np, 4.0 / 16.0), "ue_np {}", m.ue_np);
        // best overlaps 4 + 4 + 4 + 2
        assert!(close(m.asa, 14.0 / 16.0), "asa {}", m.asa);
        // truth boundary: column x = 1; superpixel boundary hits it at rows 0 and 1 only
        assert!(close(m.br, 0.5), "br@0 {}", m.br);
        // P: 8, 8, 10, 6 (border edges counted)
        let co = 2.0 * (4.0 / 16.0) * PI / 4.0 + (6.0 / 16.0) * 4.0 * PI * 6.0 / 100.0 + (2.0 / 16.0) * 8.0 * PI / 36.0;
        assert!(close(m.co, co), "co {} vs {co}", m.co);
        assert_eq!(m.superpixels, 4);
        // with a 3×3 window the rows 2 and 3 of x = 1 see the boundary at x = 2
        assert!(close(evaluate(&LABELS, &TRUTH, [4, 4], 1).expect("valid").br, 1.0));
    }

    #[test]
    fn label_values_do_not_matter() {
        let relabel = |v: &[u32], f: fn(u32) -> u32| v.iter().map(|&x| f(x)).collect::<Vec<_>>();
        let a = evaluate(&LABELS, &TRUTH, [4, 4], 1).expect("valid");
        let b = evaluate(&relabel(&LABELS, |x| u32::MAX - 7 * x), &relabel(&TRUTH, |x| 1_000_000 + x), [4, 4], 1)
            .expect("valid");
        assert_eq!(a, b);
    }

    #[test]
    fn identical_labels_and_truth_are_perfect() {
        for t in 0..3 {
            let m = evaluate(&LABELS, &LABELS, [4, 4], t).expect("valid");
            assert_eq!((m.ue, m.ue_np, m.asa, m.br), (0.0, 0.0, 1.0, 1.0), "t = {t}");
        }
        // one truth region and one superpixel: no boundary to recall, nothing missed
        let one = [0u32; 6];
        let m = evaluate(&one, &one, [3, 2], 2).expect("valid");
        assert_eq!((m.ue, m.ue_np, m.asa, m.br), (0.0, 0.0, 1.0, 1.0));
        // a 3×2 rectangle: 4π·6 / 10²
        assert!(close(m.co, 0.24 * PI));
    }

    #[test]
    fn square_superpixels_have_compactness_pi_over_4() {
        // 6×6 of 3×3 squares
        let labels: Vec<u32> = (0..36).map(|i| ((i % 6) / 3 + 2 * ((i / 6) / 3)) as u32).collect();
        let m = evaluate(&labels, &labels, [6, 6], 0).expect("valid");
        assert!(close(m.co, PI / 4.0), "{}", m.co);
    }

    #[test]
    fn sparse_and_dense_overlaps_agree() {
        // 64×64, every pixel its own superpixel (4096 × 4 pairs forces the hash map) against a
        // four-quadrant truth
        let dims = [64, 64];
        let labels: Vec<u32> = (0..4096).collect();
        let truth: Vec<u32> = (0..4096).map(|i| ((i % 64) / 32 + 2 * ((i / 64) / 32)) as u32).collect();
        let m = evaluate(&labels, &truth, dims, 0).expect("valid");
        assert_eq!((m.ue, m.ue_np, m.asa, m.br), (0.0, 0.0, 1.0, 1.0));
        assert!(close(m.co, PI / 4.0), "single pixels: P = 4, so 4π/16 each");
        // and a few big superpixels (dense table): the truth against itself
        let m = evaluate(&truth, &truth, dims, 0).expect("valid");
        assert_eq!((m.ue, m.ue_np, m.asa, m.br, m.superpixels), (0.0, 0.0, 1.0, 1.0, 4));
    }

    #[test]
    fn many_truths_average_in_order() {
        let flipped: Vec<u32> = TRUTH.iter().map(|&t| 1 - t).collect();
        let stripes: Vec<u32> = (0..16).map(|i| (i / 8) as u32).collect();
        let truths = vec![TRUTH.to_vec(), flipped, stripes];
        let (mean, per) = evaluate_many(&LABELS, &truths, [4, 4], 0).expect("valid");
        assert_eq!(per.len(), 3);
        assert_eq!(per[0], evaluate(&LABELS, &truths[0], [4, 4], 0).expect("valid"));
        assert_eq!(per[0], per[1], "label values of the truth do not matter");
        let avg = (per[0].ue + per[1].ue + per[2].ue) / 3.0;
        assert!(close(mean.ue, avg));
        assert_eq!(mean.superpixels, 4);
        assert!(matches!(evaluate_many(&LABELS, &[], [4, 4], 0), Err(SuperpixelError::InvalidParameter { .. })));
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(matches!(evaluate(&[], &[], [0, 4], 2), Err(SuperpixelError::Empty)));
        match evaluate(&LABELS, &TRUTH[..12], [4, 4], 2) {
            Err(SuperpixelError::SizeMismatch { what: "truth", expected: [4, 4], got: [4, 3] }) => {}
            other => panic!("{other:?}"),
        }
        match evaluate(&LABELS[..15], &TRUTH, [4, 4], 2) {
            Err(SuperpixelError::SizeMismatch { what: "labels", got: [15, 1], .. }) => {}
            other => panic!("{other:?}"),
        }
    }
}
