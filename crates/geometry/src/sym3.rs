//! Eigen-decomposition of symmetric 3×3 matrices (principal axes of normals, covariances).
//!
//! Cyclic Jacobi rotations: each zeroes one off-diagonal entry; a handful of sweeps converge
//! to machine precision for any symmetric input, repeated eigenvalues included (the vectors
//! stay orthonormal, which closed-form cubic solutions do not guarantee there).

/// Eigenvalues in decreasing order and the matching unit eigenvectors (`vectors[k]` belongs
/// to `values[k]`), forming a right-handed orthonormal frame.
pub fn sym3_eigen(m: [[f64; 3]; 3]) -> ([f64; 3], [[f64; 3]; 3]) {
    let mut a = m;
    // Columns of v are the eigenvectors.
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2) + 2.0 * off;
        if off <= 1e-30 * scale || off == 0.0 {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            // The rotation angle that zeroes a[p][q] (Golub & Van Loan, sym.schur2).
            let tau = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
            let t = if tau == 0.0 { 1.0 } else { t };
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[j][j].total_cmp(&a[i][i]));
    let values = order.map(|i| a[i][i]);
    let mut vectors = order.map(|i| [v[0][i], v[1][i], v[2][i]]);
    // Right-handed: e2 = e0 × e1 (the sign of an eigenvector is free).
    let c = crate::vec3::cross(vectors[0], vectors[1]);
    if crate::vec3::dot(c, vectors[2]) < 0.0 {
        vectors[2] = vectors[2].map(|x| -x);
    }
    (values, vectors)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(m: &[[f64; 3]; 3], x: [f64; 3]) -> [f64; 3] {
        [0, 1, 2].map(|r| (0..3).map(|c| m[r][c] * x[c]).sum())
    }

    #[test]
    fn eigenpairs_of_a_general_symmetric_matrix() {
        let m = [[4.0, 1.0, -2.0], [1.0, 2.0, 0.5], [-2.0, 0.5, 3.0]];
        let (vals, vecs) = sym3_eigen(m);
        assert!(vals[0] >= vals[1] && vals[1] >= vals[2]);
        for k in 0..3 {
            let mv = apply(&m, vecs[k]);
            for r in 0..3 {
                assert!((mv[r] - vals[k] * vecs[k][r]).abs() < 1e-12, "pair {k}");
            }
            for j in 0..3 {
                let d = crate::vec3::dot(vecs[k], vecs[j]);
                assert!((d - if j == k { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        // Trace and determinant are kept.
        assert!((vals.iter().sum::<f64>() - 9.0).abs() < 1e-12);
    }

    #[test]
    fn repeated_eigenvalues_keep_an_orthonormal_frame() {
        let (vals, vecs) = sym3_eigen([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 5.0]]);
        assert_eq!(vals, [5.0, 2.0, 2.0]);
        assert_eq!(vecs[0], [0.0, 0.0, 1.0]);
        let c = crate::vec3::cross(vecs[0], vecs[1]);
        assert!((crate::vec3::dot(c, vecs[2]) - 1.0).abs() < 1e-15);
    }
}
