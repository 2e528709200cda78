//! The generalised symmetric eigenproblem M W = λ C W by dense factorisation (faer): C = LLᵀ,
//! the eigenpairs of L⁻¹ M L⁻ᵀ, W = L⁻ᵀ U. For small problems (a few hundred unknowns) and as
//! the oracle the sparse solver is tested against.

use faer::{Mat, Par};

use crate::error::SubdivError;

/// Eigenvalues (ascending) and C-orthonormal eigenvectors (columns) of M W = λ C W, both n × n
/// row-major and symmetric (C positive definite).
pub fn generalised_eigen(c: &[f64], m: &[f64], n: usize) -> Result<(Vec<f64>, Vec<Vec<f64>>), SubdivError> {
    let sym = |a: &[f64]| Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (a[i * n + j] + a[j * n + i]));
    let (cm, mm) = (sym(c), sym(m));
    let l = crate::seq::dense_llt(cm, "mass matrix")?;
    let mut b = mm;
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l.as_ref(), b.as_mut(), Par::Seq);
    let mut bt = b.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l.as_ref(), bt.as_mut(), Par::Seq);
    // Symmetrise against rounding before the symmetric eigensolver.
    let bs = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (bt[(i, j)] + bt[(j, i)]));
    let (values, mut w) = crate::seq::symmetric_eigen(bs.as_ref())?;
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), w.as_mut(), Par::Seq);
    let vectors = (0..n).map(|j| (0..n).map(|i| w[(i, j)]).collect()).collect();
    Ok((values, vectors))
}
