//! faer factorisations with sequential parallelism. faer's high-level calls take the global
//! setting, whose default splits work by the rayon pool's size, so their rounding — and the
//! modes — would change with the thread count. These call the same kernels with `Par::Seq`.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{LltParams, LltRegularization};
use faer::linalg::evd::{ComputeEigenvectors, SelfAdjointEvdParams, self_adjoint_evd, self_adjoint_evd_scratch};
use faer::sparse::SparseColMat;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::{Conj, Mat, MatMut, MatRef, Par, Side, Spec};

use crate::error::SubdivError;

/// A sparse LLᵀ factorisation (AMD ordering, sequential: the same digits on any thread count).
pub struct SparseLlt {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
}

impl SparseLlt {
    /// Factorises the symmetric positive definite `a` (its lower triangle is read).
    pub fn new(a: &SparseColMat<usize, f64>, what: &'static str) -> Result<SparseLlt, SubdivError> {
        let symbolic = factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|_| SubdivError::NotPositiveDefinite { what })?;
        let mut values = vec![0.0f64; symbolic.len_val()];
        let params: Spec<LltParams, f64> = Default::default();
        let mut buf = MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, params));
        symbolic
            .factorize_numeric_llt::<f64>(
                &mut values,
                a.as_ref(),
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut buf),
                params,
            )
            .map_err(|_| SubdivError::NotPositiveDefinite { what })?;
        Ok(SparseLlt { symbolic, values })
    }

    /// Overwrites `rhs` with A⁻¹ rhs.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        let mut buf = MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), Par::Seq));
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut buf),
        );
    }
}

impl SparseLlt {
    /// Factorises the symmetric positive definite matrix with values `vals` on `pattern`.
    pub fn of(pattern: &crate::sparse::Pattern, vals: &[f64], what: &'static str) -> Result<SparseLlt, SubdivError> {
        SparseLlt::new(&pattern.faer(|k| vals[k])?, what)
    }

    /// Overwrites the points `b` (three right-hand sides) with A⁻¹ b.
    pub fn solve_points(&self, b: &mut [[f64; 3]]) {
        let mut m = Mat::<f64>::from_fn(b.len(), 3, |i, k| b[i][k]);
        self.solve_in_place(m.as_mut());
        for (i, p) in b.iter_mut().enumerate() {
            *p = [m[(i, 0)], m[(i, 1)], m[(i, 2)]];
        }
    }
}

/// Eigenvalues (ascending) and eigenvectors (columns) of the symmetric `a`.
pub(crate) fn symmetric_eigen(a: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>), SubdivError> {
    let n = a.nrows();
    let params: Spec<SelfAdjointEvdParams, f64> = Default::default();
    let mut buf = MemBuffer::new(self_adjoint_evd_scratch::<f64>(n, ComputeEigenvectors::Yes, Par::Seq, params));
    let mut s = Mat::<f64>::zeros(n, 1);
    let mut u = Mat::<f64>::zeros(n, n);
    self_adjoint_evd(
        a,
        s.as_mut().col_mut(0).as_diagonal_mut(),
        Some(u.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .map_err(|_| SubdivError::NotPositiveDefinite { what: "symmetric eigenproblem (no convergence)" })?;
    Ok(((0..n).map(|i| s[(i, 0)]).collect(), u))
}

/// The lower Cholesky factor of the symmetric positive definite `a` (overwritten).
pub(crate) fn dense_llt(mut a: Mat<f64>, what: &'static str) -> Result<Mat<f64>, SubdivError> {
    let n = a.nrows();
    let params: Spec<LltParams, f64> = Default::default();
    let mut buf =
        MemBuffer::new(faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, params));
    faer::linalg::cholesky::llt::factor::cholesky_in_place(
        a.as_mut(),
        LltRegularization::default(),
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .map_err(|_| SubdivError::NotPositiveDefinite { what })?;
    // Only the lower triangle holds L.
    for j in 0..n {
        for i in 0..j {
            a[(i, j)] = 0.0;
        }
    }
    Ok(a)
}

/// Solves A X = B in place for a square sparse `a` by LU with partial pivoting.
pub(crate) fn sparse_lu_solve(
    a: &SparseColMat<usize, f64>,
    rhs: MatMut<'_, f64>,
    what: &'static str,
) -> Result<(), SubdivError> {
    use faer::linalg::lu::partial_pivoting::factor::PartialPivLuParams;
    use faer::sparse::linalg::lu::{LuSymbolicParams, NumericLu, factorize_symbolic_lu};
    let failed = || SubdivError::InvalidParameter { name: "mesh", message: format!("the {what} is singular") };
    let symbolic = factorize_symbolic_lu(a.symbolic(), LuSymbolicParams::default()).map_err(|_| failed())?;
    let params: Spec<PartialPivLuParams, f64> = Default::default();
    let mut numeric = NumericLu::<usize, f64>::new();
    let mut buf = MemBuffer::new(
        symbolic
            .factorize_numeric_lu_scratch::<f64>(Par::Seq, params)
            .or(symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), Par::Seq)),
    );
    let lu = symbolic
        .factorize_numeric_lu::<f64>(&mut numeric, a.as_ref(), Par::Seq, MemStack::new(&mut buf), params)
        .map_err(|_| failed())?;
    lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut buf));
    Ok(())
}
