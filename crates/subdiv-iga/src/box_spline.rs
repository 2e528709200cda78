//! The twelve quartic box-spline basis functions of a regular Loop patch (Stam 1998, "Evaluation
//! of Loop Subdivision Surfaces", appendix), with first and second derivatives.
//!
//! Coordinates: the patch is the triangle P0 = (0,0), P1 = (1,0), P2 = (0,1) of a regular
//! triangulation, (u, v) its lattice coordinates, λ = 1 − u − v. Control vertex j sits at the
//! lattice point [`LATTICE`]`[j]` (Stam's subdivision order, "Figure 2": P0, its ring from P1 away
//! from P2 around to P2, then the second-ring vertices); [`crate::patch`] gathers them from a
//! mesh. The polynomials are stored as ×12 monomial coefficients over
//! `[1, u, v, u², uv, v², u³, u²v, uv², v³, u⁴, u³v, u²v², uv³, v⁴]`; the derivative tables are
//! derived from them once, so the three can never disagree.

/// Lattice coordinates (a, b) of the twelve control vertices: position P0 + a(P1 − P0) + b(P2 − P0)
/// in the regular triangulation whose triangles are (i,j),(i+1,j),(i,j+1) and
/// (i+1,j),(i+1,j+1),(i,j+1).
pub const LATTICE: [[i32; 2]; 12] =
    [[0, 0], [1, 0], [1, -1], [0, -1], [-1, 0], [-1, 1], [0, 1], [1, 1], [2, 0], [2, -1], [0, 2], [-1, 2]];

/// Exponents (of u, of v) of the 15 monomials up to degree 4.
const MONOMIALS: [[i32; 2]; 15] = [
    [0, 0],
    [1, 0],
    [0, 1],
    [2, 0],
    [1, 1],
    [0, 2],
    [3, 0],
    [2, 1],
    [1, 2],
    [0, 3],
    [4, 0],
    [3, 1],
    [2, 2],
    [1, 3],
    [0, 4],
];

/// 12 × N_j(u, v) in the monomial basis (Stam's appendix polynomials, expanded with λ = 1 − u − v).
const COEFFICIENTS: [[f64; 15]; 12] = [
    [6.0, 0.0, 0.0, -12.0, -12.0, -12.0, 8.0, 12.0, 12.0, 8.0, -1.0, -2.0, 0.0, -2.0, -1.0],
    [1.0, 4.0, 2.0, 6.0, 6.0, 0.0, -4.0, -6.0, -12.0, -4.0, -1.0, -2.0, 0.0, 4.0, 2.0],
    [1.0, 2.0, -2.0, 0.0, -6.0, 0.0, -4.0, 0.0, 6.0, 2.0, 2.0, 4.0, 0.0, -2.0, -1.0],
    [1.0, -2.0, -4.0, 0.0, 6.0, 6.0, 2.0, 0.0, -6.0, -4.0, -1.0, -2.0, 0.0, 2.0, 1.0],
    [1.0, -4.0, -2.0, 6.0, 6.0, 0.0, -4.0, -6.0, 0.0, 2.0, 1.0, 2.0, 0.0, -2.0, -1.0],
    [1.0, -2.0, 2.0, 0.0, -6.0, 0.0, 2.0, 6.0, 0.0, -4.0, -1.0, -2.0, 0.0, 4.0, 2.0],
    [1.0, 2.0, 4.0, 0.0, 6.0, 6.0, -4.0, -12.0, -6.0, -4.0, 2.0, 4.0, 0.0, -2.0, -1.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 6.0, 6.0, 2.0, -1.0, -2.0, 0.0, -2.0, -1.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, -1.0, -2.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 1.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, -2.0, -1.0],
];

/// The twelve basis functions at one (u, v) with their derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegularBasis {
    /// N_j.
    pub value: [f64; 12],
    /// ∂N_j/∂u.
    pub du: [f64; 12],
    /// ∂N_j/∂v.
    pub dv: [f64; 12],
    /// ∂²N_j/∂u².
    pub duu: [f64; 12],
    /// ∂²N_j/∂u∂v.
    pub duv: [f64; 12],
    /// ∂²N_j/∂v².
    pub dvv: [f64; 12],
}

/// u^a (0 for a negative exponent, as a differentiated constant).
fn pow(x: f64, a: i32) -> f64 {
    if a < 0 { 0.0 } else { x.powi(a) }
}

/// Evaluates the basis at (u, v); any (u, v) is accepted (the patch is u, v ≥ 0, u + v ≤ 1).
pub fn regular_basis(u: f64, v: f64) -> RegularBasis {
    let mut out =
        RegularBasis { value: [0.0; 12], du: [0.0; 12], dv: [0.0; 12], duu: [0.0; 12], duv: [0.0; 12], dvv: [0.0; 12] };
    for (k, &[a, b]) in MONOMIALS.iter().enumerate() {
        let (fa, fb) = (a as f64, b as f64);
        let m = pow(u, a) * pow(v, b);
        let mu = fa * pow(u, a - 1) * pow(v, b);
        let mv = fb * pow(u, a) * pow(v, b - 1);
        let muu = fa * (fa - 1.0) * pow(u, a - 2) * pow(v, b);
        let muv = fa * fb * pow(u, a - 1) * pow(v, b - 1);
        let mvv = fb * (fb - 1.0) * pow(u, a) * pow(v, b - 2);
        for j in 0..12 {
            let c = COEFFICIENTS[j][k] / 12.0;
            if c != 0.0 {
                out.value[j] += c * m;
                out.du[j] += c * mu;
                out.dv[j] += c * mv;
                out.duu[j] += c * muu;
                out.duv[j] += c * muv;
                out.dvv[j] += c * mvv;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const POINTS: [[f64; 2]; 6] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.2, 0.3], [0.6, 0.1], [1.0 / 3.0, 1.0 / 3.0]];

    #[test]
    fn partition_of_unity_and_linear_precision() {
        for [u, v] in POINTS {
            let b = regular_basis(u, v);
            let s: f64 = b.value.iter().sum();
            assert!((s - 1.0).abs() < 1e-14, "Σ N = {s} at ({u}, {v})");
            for d in [b.du, b.dv, b.duu, b.duv, b.dvv] {
                assert!(d.iter().sum::<f64>().abs() < 1e-13);
            }
            // Σ N_j · lattice_j reproduces (u, v): linear precision.
            let x: f64 = (0..12).map(|j| b.value[j] * LATTICE[j][0] as f64).sum();
            let y: f64 = (0..12).map(|j| b.value[j] * LATTICE[j][1] as f64).sum();
            assert!((x - u).abs() < 1e-14 && (y - v).abs() < 1e-14, "({x}, {y}) at ({u}, {v})");
            // …and its derivatives the identity map's.
            let xu: f64 = (0..12).map(|j| b.du[j] * LATTICE[j][0] as f64).sum();
            let yv: f64 = (0..12).map(|j| b.dv[j] * LATTICE[j][1] as f64).sum();
            assert!((xu - 1.0).abs() < 1e-13 && (yv - 1.0).abs() < 1e-13);
        }
    }

    /// At a corner the basis is the limit stencil of a valence-6 vertex: 1/2 at the vertex,
    /// 1/12 at each of its six neighbours, 0 elsewhere.
    #[test]
    fn corners_are_the_regular_limit_stencil() {
        let b = regular_basis(0.0, 0.0);
        assert!((b.value[0] - 0.5).abs() < 1e-15);
        for j in 1..=6 {
            assert!((b.value[j] - 1.0 / 12.0).abs() < 1e-15);
        }
        for j in 7..12 {
            assert!(b.value[j].abs() < 1e-15);
        }
        let b = regular_basis(1.0, 0.0);
        assert!((b.value[1] - 0.5).abs() < 1e-15);
        for j in [0, 2, 6, 7, 8, 9] {
            assert!((b.value[j] - 1.0 / 12.0).abs() < 1e-15, "N{j} at P1 = {}", b.value[j]);
        }
    }

    #[test]
    fn derivatives_match_differences() {
        let h = 1e-5;
        for [u, v] in POINTS {
            let b = regular_basis(u, v);
            let (pu, mu, pv, mv) =
                (regular_basis(u + h, v), regular_basis(u - h, v), regular_basis(u, v + h), regular_basis(u, v - h));
            for j in 0..12 {
                let close = |a: f64, e: f64| (a - e).abs() < 1e-8 * (1.0 + e.abs());
                assert!(close((pu.value[j] - mu.value[j]) / (2.0 * h), b.du[j]));
                assert!(close((pv.value[j] - mv.value[j]) / (2.0 * h), b.dv[j]));
                assert!(close((pu.du[j] - mu.du[j]) / (2.0 * h), b.duu[j]));
                assert!(close((pv.du[j] - mv.du[j]) / (2.0 * h), b.duv[j]));
                assert!(close((pv.dv[j] - mv.dv[j]) / (2.0 * h), b.dvv[j]));
            }
        }
    }
}
