//! Element quality metrics shared by every mesher.
//!
//! Definitions (thesis 7.3, and the Verdict library's conventions it cites as [150, 152]):
//! - **hex scaled Jacobian**: at each of the 8 corners, det of the three unit edge vectors to the
//!   corner's neighbours in right-handed order; at the centre, det of the three unit principal
//!   axes; the element value is the minimum of those 9. 1 for a cube, ≤ 0 when inverted.
//! - **hex condition number**: κ(J) = |J|_F·|J⁻¹|_F / 3 over the same 9 Jacobians (max);
//!   divided by 3 so a cube scores 1 (Verdict's normalisation); ∞ for a singular Jacobian.
//! - **tet dihedral angles**: the six interior angles between face planes, in degrees.
//! - **Joe–Liu parameter** Q = 8·3^{5/2}·V·(Σe_j²)^{-3/2}: 1 for the regular tetrahedron,
//!   signed (negative when inverted).
//! - **quad scaled Jacobian**: at each corner, (ê₁ × ê₂)·n̂ with n̂ the quad's mean normal; min of 4.
//! - **triangle aspect ratio** l_max·(l₁+l₂+l₃)/(4√3·A): 1 for equilateral, ∞ when degenerate.

use serde::Serialize;

use crate::vec3::{cross, det3, dot, norm, normalize, scale, sub};

/// Corner-to-neighbour table of a VTK hexahedron: for corner i, its three neighbours in the
/// order that makes (n₁−xᵢ, n₂−xᵢ, n₃−xᵢ) right-handed for a valid element.
const HEX_CORNER_NEIGHBOURS: [[usize; 3]; 8] =
    [[1, 3, 4], [2, 0, 5], [3, 1, 6], [0, 2, 7], [7, 5, 0], [4, 6, 1], [5, 7, 2], [6, 4, 3]];

/// The 9 Jacobian matrices of a hex (8 corners, then the centre) as column triples.
pub fn hex_jacobians(x: &[[f64; 3]; 8]) -> [[[f64; 3]; 3]; 9] {
    std::array::from_fn(|j| hex_jacobian_at(x, j))
}

/// The Jacobian matrix of a hex at corner `j` (0..8) or at the centre (`j` = 8), as in
/// [`hex_jacobians`].
pub fn hex_jacobian_at(x: &[[f64; 3]; 8], j: usize) -> [[f64; 3]; 3] {
    if j < 8 {
        let nb = HEX_CORNER_NEIGHBOURS[j];
        return [sub(x[nb[0]], x[j]), sub(x[nb[1]], x[j]), sub(x[nb[2]], x[j])];
    }
    let axis = |plus: [usize; 4], minus: [usize; 4]| {
        let mut a = [0.0; 3];
        for k in 0..4 {
            a = crate::vec3::add(a, sub(x[plus[k]], x[minus[k]]));
        }
        scale(a, 0.25)
    };
    [axis([1, 2, 5, 6], [0, 3, 4, 7]), axis([3, 2, 7, 6], [0, 1, 4, 5]), axis([4, 5, 6, 7], [0, 1, 2, 3])]
}

/// The Jacobians (corners, then the centre 8) that move with corner `i` of a hex: its own,
/// its three neighbours', the centre's.
pub fn hex_jacobians_moving_with(i: usize) -> [usize; 5] {
    let nb = HEX_CORNER_NEIGHBOURS[i];
    let mut out = [i, nb[0], nb[1], nb[2], 8];
    out[..4].sort_unstable();
    out
}

/// Scaled Jacobian at the 8 corners and the centre of a hex (VTK order).
pub fn hex_scaled_jacobians(x: &[[f64; 3]; 8]) -> [f64; 9] {
    hex_jacobians(x).map(|[a, b, c]| {
        let (la, lb, lc) = (norm(a), norm(b), norm(c));
        if la == 0.0 || lb == 0.0 || lc == 0.0 { 0.0 } else { det3(a, b, c) / (la * lb * lc) }
    })
}

/// Hex scaled Jacobian: the minimum of [`hex_scaled_jacobians`].
pub fn hex_scaled_jacobian(x: &[[f64; 3]; 8]) -> f64 {
    hex_scaled_jacobians(x).into_iter().fold(f64::INFINITY, f64::min)
}

/// Minimum unscaled Jacobian determinant over corners and centre (validity test).
pub fn hex_min_jacobian(x: &[[f64; 3]; 8]) -> f64 {
    hex_jacobians(x).iter().map(|[a, b, c]| det3(*a, *b, *c)).fold(f64::INFINITY, f64::min)
}

/// Condition number κ = |A|_F |A⁻¹|_F / 3 of a 3×3 matrix given by columns; ∞ when singular
/// or inverted (a negative determinant is as unusable as a zero one).
pub fn condition_number3(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    let det = det3(a, b, c);
    if !(det > 0.0) {
        return f64::INFINITY;
    }
    // |A⁻¹|_F = |adj(A)|_F / det, and the adjugate's rows are the pairwise cross products.
    let adj = [cross(b, c), cross(c, a), cross(a, b)];
    let fro = |m: [[f64; 3]; 3]| m.iter().map(|v| dot(*v, *v)).sum::<f64>().sqrt();
    fro([a, b, c]) * fro(adj) / det / 3.0
}

/// Hex condition number: max over corners and centre of [`condition_number3`].
pub fn hex_condition(x: &[[f64; 3]; 8]) -> f64 {
    hex_jacobians(x).iter().map(|[a, b, c]| condition_number3(*a, *b, *c)).fold(0.0, f64::max)
}

/// Signed volume of a tetrahedron (positive for right-handed vertex order).
pub fn tet_signed_volume(x: &[[f64; 3]; 4]) -> f64 {
    det3(sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0])) / 6.0
}

/// The six dihedral angles of a tetrahedron in degrees, at edges (01, 02, 03, 12, 13, 23).
/// A degenerate tetrahedron gives 0 and 180 where its faces collapse (NaN never escapes).
pub fn tet_dihedral_angles(x: &[[f64; 3]; 4]) -> [f64; 6] {
    // Outward-or-inward consistent face normals: face k is opposite vertex k.
    let face = |i: usize, j: usize, k: usize, opp: usize| {
        let n = cross(sub(x[j], x[i]), sub(x[k], x[i]));
        // orient towards the opposite vertex (inward), so angles are interior either way
        if dot(n, sub(x[opp], x[i])) < 0.0 { scale(n, -1.0) } else { n }
    };
    let n = [face(1, 2, 3, 0), face(0, 2, 3, 1), face(0, 1, 3, 2), face(0, 1, 2, 3)];
    // The edge (a, b) lies on the two faces opposite the other two vertices (c, d).
    let edges = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    // the two vertices off edge (a, b), as (c, d) with c < d
    let off = |a: usize, b: usize| {
        let mut o = [0usize; 2];
        let mut k = 0;
        for v in 0..4 {
            if v != a && v != b {
                o[k] = v;
                k += 1;
            }
        }
        o
    };
    edges.map(|(a, b)| {
        let others = off(a, b);
        let (nc, nd) = (normalize(n[others[0]]), normalize(n[others[1]]));
        // interior dihedral angle = π − angle between inward normals
        let c = dot(nc, nd).clamp(-1.0, 1.0);
        180.0 - c.acos().to_degrees()
    })
}

/// Joe–Liu parameter Q = 8·3^{5/2}·V·(Σe²)^{-3/2} (thesis 7.3): 1 for a regular tetrahedron,
/// 0 when flat, negative when inverted.
pub fn tet_joe_liu(x: &[[f64; 3]; 4]) -> f64 {
    let v = tet_signed_volume(x);
    let mut s = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            let e = sub(x[j], x[i]);
            s += dot(e, e);
        }
    }
    if s == 0.0 {
        return 0.0;
    }
    8.0 * 3f64.powf(2.5) * v / s.powf(1.5)
}

/// Quad scaled Jacobian: min over the 4 corners of (ê₁ × ê₂)·n̂, n̂ the mean normal.
pub fn quad_scaled_jacobian(x: &[[f64; 3]; 4]) -> f64 {
    let mut n = [0.0; 3];
    for i in 0..4 {
        n = crate::vec3::add(n, cross(sub(x[(i + 1) % 4], x[i]), sub(x[(i + 3) % 4], x[i])));
    }
    let n = normalize(n);
    if n == [0.0; 3] {
        return 0.0;
    }
    (0..4)
        .map(|i| {
            let e1 = normalize(sub(x[(i + 1) % 4], x[i]));
            let e2 = normalize(sub(x[(i + 3) % 4], x[i]));
            dot(cross(e1, e2), n)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Triangle aspect ratio l_max·(l₁+l₂+l₃)/(4√3·A): 1 when equilateral, ∞ when degenerate.
pub fn triangle_aspect_ratio(x: &[[f64; 3]; 3]) -> f64 {
    let l = [norm(sub(x[1], x[0])), norm(sub(x[2], x[1])), norm(sub(x[0], x[2]))];
    let area = 0.5 * norm(cross(sub(x[1], x[0]), sub(x[2], x[0])));
    let lmax = l.iter().copied().fold(0.0, f64::max);
    if area <= 0.0 {
        return f64::INFINITY;
    }
    lmax * (l[0] + l[1] + l[2]) / (4.0 * 3f64.sqrt() * area)
}

/// Summary statistics of a quality measure: min, mean, max and a histogram over `[lo, hi]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Number of values.
    pub count: usize,
    /// Minimum (NaN for no values).
    pub min: f64,
    /// Mean of the finite values.
    pub mean: f64,
    /// Maximum.
    pub max: f64,
    /// Lower end of the histogram range.
    pub hist_lo: f64,
    /// Upper end of the histogram range.
    pub hist_hi: f64,
    /// Counts per equal-width bin; values outside the range go to the end bins.
    pub histogram: Vec<usize>,
}

impl Summary {
    /// Summary of `values` with `bins` histogram bins over `[lo, hi]`.
    pub fn of(values: &[f64], lo: f64, hi: f64, bins: usize) -> Summary {
        let mut acc = SummaryAcc::new(lo, hi, bins);
        for &v in values {
            acc.push(v);
        }
        acc.finish()
    }
}

/// A [`Summary`] being accumulated, mergeable, so that chunks of a large mesh can be
/// summarised in parallel (merged in a fixed order, the result does not depend on the threads).
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryAcc {
    lo: f64,
    hi: f64,
    count: usize,
    min: f64,
    max: f64,
    sum: f64,
    finite: usize,
    histogram: Vec<usize>,
}

impl SummaryAcc {
    /// Empty, with `bins` histogram bins over `[lo, hi]`.
    pub fn new(lo: f64, hi: f64, bins: usize) -> SummaryAcc {
        let bins = bins.max(1);
        SummaryAcc {
            lo,
            hi,
            count: 0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sum: 0.0,
            finite: 0,
            histogram: vec![0; bins],
        }
    }

    /// Adds one value; values outside the range go to the end bins, NaN to the last.
    #[inline]
    pub fn push(&mut self, v: f64) {
        let bins = self.histogram.len();
        self.count += 1;
        self.min = self.min.min(v);
        self.max = self.max.max(v);
        if v.is_finite() {
            self.sum += v;
            self.finite += 1;
        }
        let t = ((v - self.lo) / (self.hi - self.lo) * bins as f64).floor();
        let b = if t.is_nan() { bins - 1 } else { t.clamp(0.0, (bins - 1) as f64) as usize };
        self.histogram[b] += 1;
    }

    /// Adds everything `other` holds (same range and bins).
    pub fn merge(&mut self, other: &SummaryAcc) {
        self.count += other.count;
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
        self.sum += other.sum;
        self.finite += other.finite;
        for (a, b) in self.histogram.iter_mut().zip(&other.histogram) {
            *a += b;
        }
    }

    /// The summary (min, max and mean NaN when empty).
    pub fn finish(self) -> Summary {
        let empty = self.count == 0;
        Summary {
            count: self.count,
            min: if empty { f64::NAN } else { self.min },
            mean: if self.finite > 0 { self.sum / self.finite as f64 } else { f64::NAN },
            max: if empty { f64::NAN } else { self.max },
            hist_lo: self.lo,
            hist_hi: self.hi,
            histogram: self.histogram,
        }
    }
}

/// Quality of a whole hex mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HexQuality {
    /// Scaled Jacobian per element, summarised over [−1, 1].
    pub scaled_jacobian: Summary,
    /// Condition number per element, summarised over [1, 10].
    pub condition: Summary,
    /// Elements with a non-positive Jacobian at a corner or the centre.
    pub inverted: usize,
}

/// Quality of a whole tet mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TetQuality {
    /// All dihedral angles (6 per element) over [0, 180] degrees.
    pub dihedral: Summary,
    /// Joe–Liu parameter per element over [0, 1].
    pub joe_liu: Summary,
    /// Elements with non-positive volume.
    pub inverted: usize,
}

/// Quality of a hex mesh.
pub fn hex_mesh_quality(mesh: &crate::HexMesh) -> HexQuality {
    let sj: Vec<f64> = (0..mesh.len()).map(|e| hex_scaled_jacobian(&mesh.corners(e))).collect();
    let kappa: Vec<f64> = (0..mesh.len()).map(|e| hex_condition(&mesh.corners(e))).collect();
    let inverted = (0..mesh.len()).filter(|&e| !(hex_min_jacobian(&mesh.corners(e)) > 0.0)).count();
    HexQuality {
        scaled_jacobian: Summary::of(&sj, -1.0, 1.0, 20),
        condition: Summary::of(&kappa, 1.0, 10.0, 18),
        inverted,
    }
}

/// Quality of a tet mesh.
pub fn tet_mesh_quality(mesh: &crate::TetMesh) -> TetQuality {
    let mut acc = TetQualityAcc::new();
    for e in 0..mesh.len() {
        acc.push(&mesh.corners(e));
    }
    acc.finish()
}

/// A [`TetQuality`] being accumulated (mergeable, for parallel chunks).
#[derive(Debug, Clone, PartialEq)]
pub struct TetQualityAcc {
    dihedral: SummaryAcc,
    joe_liu: SummaryAcc,
    inverted: usize,
}

impl Default for TetQualityAcc {
    fn default() -> Self {
        Self::new()
    }
}

impl TetQualityAcc {
    /// Empty, with [`tet_mesh_quality`]'s ranges.
    pub fn new() -> Self {
        TetQualityAcc { dihedral: SummaryAcc::new(0.0, 180.0, 18), joe_liu: SummaryAcc::new(0.0, 1.0, 20), inverted: 0 }
    }
    /// Adds one tet.
    pub fn push(&mut self, x: &[[f64; 3]; 4]) {
        self.push_measured(&tet_dihedral_angles(x), tet_joe_liu(x), tet_signed_volume(x));
    }
    /// Adds one tet whose dihedral angles, Joe–Liu parameter and volume are known.
    pub fn push_measured(&mut self, dihedral: &[f64; 6], joe_liu: f64, volume: f64) {
        for &a in dihedral {
            self.dihedral.push(a);
        }
        self.joe_liu.push(joe_liu);
        if !(volume > 0.0) {
            self.inverted += 1;
        }
    }
    /// Adds everything `other` holds.
    pub fn merge(&mut self, other: &TetQualityAcc) {
        self.dihedral.merge(&other.dihedral);
        self.joe_liu.merge(&other.joe_liu);
        self.inverted += other.inverted;
    }
    /// The quality summary.
    pub fn finish(self) -> TetQuality {
        TetQuality { dihedral: self.dihedral.finish(), joe_liu: self.joe_liu.finish(), inverted: self.inverted }
    }
}
