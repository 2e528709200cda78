//! The smallest eigenpairs of M W = λ C W (M positive semi-definite with constants in its
//! kernel, C positive definite) for large sparse problems: block shift-invert Lanczos with full
//! C-reorthogonalisation, certified by Sylvester's inertia.
//!
//! T = (M + δC)⁻¹C is self-adjoint in ⟨x, y⟩_C with eigenvalues 1/(λ + δ): the smallest λ are its
//! largest, which a Krylov basis finds first. Blocks of `block` vectors (seeded) let a multiplet
//! of up to that size appear at once; every new block is C-orthogonalised against the whole
//! basis twice (classical Gram–Schmidt, two passes). Rayleigh–Ritz on the basis gives the Ritz
//! pairs; a pair is accepted when its relative residual ‖Mw − λCw‖ / ‖Mw‖ is below the
//! tolerance or within 10× of its f64 floor ε‖(|M| + |λ||C|)|w|‖ / ‖Mw‖, where it cannot
//! improve further (the backward error ‖Mw − λCw‖ / ((‖M‖₁ + |λ|‖C‖₁)‖w‖) is reported too).
//! **Certificate**: with s in the first gap of the Ritz values after the k-th
//! (between the k-th and the next, or past the end of a multiplet the k-th is part of), the
//! number of negative pivots of the LDLᵀ factorisation of M − sC is the number of eigenvalues
//! below s; it must equal the Ritz values found below s, or an eigenvalue (a copy of a
//! multiplet) was skipped and the basis grows further.
//!
//! The LLᵀ and LDLᵀ are faer's (sequential: the same result on any thread count).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{LdltParams, LdltRegularization};
use faer::sparse::linalg::cholesky::supernodal::SupernodalLdltRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::{Mat, Par, Side, Spec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::error::SubdivError;
use crate::sparse::Pattern;

/// Parameters of the sparse eigensolver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct EigenParams {
    /// How many of the smallest eigenpairs.
    pub modes: usize,
    /// Block size (the largest multiplet found in one step).
    pub block: usize,
    /// Relative-residual tolerance of an accepted pair.
    pub tolerance: f64,
    /// Seed of the starting block.
    pub seed: u64,
}

impl Default for EigenParams {
    fn default() -> Self {
        EigenParams { modes: 10, block: 8, tolerance: 1e-10, seed: 0 }
    }
}

/// The eigenpairs and their certificate.
#[derive(Debug, Clone, Serialize)]
pub struct Eigenpairs {
    /// Eigenvalues, ascending.
    pub values: Vec<f64>,
    /// C-orthonormal eigenvectors (one per value).
    #[serde(skip)]
    pub vectors: Vec<Vec<f64>>,
    /// Backward error of every pair, ‖Mw − λCw‖ / ((‖M‖₁ + |λ|‖C‖₁)‖w‖).
    pub backward_errors: Vec<f64>,
    /// Relative residual of every pair, ‖Mw − λCw‖ / ‖Mw‖ (/ (‖M‖₁‖w‖) for a zero eigenvalue,
    /// where ‖Mw‖ is rounding).
    pub residuals: Vec<f64>,
    /// The shift s of the inertia check (between the last value and the next).
    pub certificate_shift: f64,
    /// Eigenvalues below s by the inertia of M − sC (more than the values returned when a
    /// multiplet straddles the last one: s sits in the first gap after it).
    pub below_shift: usize,
    /// True when `below_shift` equals the number of Ritz values below s: none was skipped.
    pub certified: bool,
    /// Krylov basis size at the end.
    pub basis: usize,
}

/// The pencil (C, M) on one pattern.
struct Pencil<'a> {
    pattern: &'a Pattern,
    c: &'a [f64],
    m: &'a [f64],
}

impl Pencil<'_> {
    fn mul(&self, vals: &[f64], x: &[f64], y: &mut [f64]) {
        self.pattern.mul(vals, x, y)
    }

    fn check(&self) -> Result<(), SubdivError> {
        let nnz = self.pattern.nnz();
        if self.c.len() != nnz || self.m.len() != nnz {
            return Err(SubdivError::InvalidParameter {
                name: "matrix",
                message: format!("{} and {} values for {nnz} pattern entries", self.c.len(), self.m.len()),
            });
        }
        Ok(())
    }
}

/// A pair whose relative residual is within this factor of the f64 floor
/// ε‖(|M| + |λ||C|)|w|‖ / ‖Mw‖ is as accurate as f64 allows, whatever the tolerance.
const AT_FLOOR: f64 = 10.0;

/// The relative residual that rounding w to f64 alone can cause (see [`relative_residual`]).
pub(crate) fn residual_floor(pattern: &Pattern, c: &[f64], m: &[f64], lambda: f64, w: &[f64], mw: &[f64]) -> f64 {
    let bound: Vec<f64> = (0..pattern.n)
        .map(|i| {
            pattern
                .row(i)
                .map(|k| (m[k].abs() + lambda.abs() * c[k].abs()) * w[pattern.cols[k] as usize].abs())
                .sum::<f64>()
        })
        .collect();
    let nb = bound.iter().map(|x| x * x).sum::<f64>().sqrt();
    let nw = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    f64::EPSILON * relative_residual(nb, mw, pattern.norm1(m) * nw)
}

/// ‖r‖ / ‖Mw‖, or ‖r‖ / (‖M‖₁‖w‖) when ‖Mw‖ is at rounding level (a zero eigenvalue).
pub(crate) fn relative_residual(r: f64, mw: &[f64], scale: f64) -> f64 {
    let nmw = mw.iter().map(|x| x * x).sum::<f64>().sqrt();
    if nmw > 1e-8 * scale { r / nmw } else { r / scale }
}

/// Number of eigenvalues of M W = λ C W below s: the negative pivots of LDLᵀ(M − sC).
fn count_below(p: &Pencil, s: f64) -> Result<usize, SubdivError> {
    let a = p.pattern.faer(|k| p.m[k] - s * p.c[k])?;
    let failed = |e: String| SubdivError::InvalidParameter { name: "shift", message: e };
    let sym = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams::default(),
    )
    .map_err(|e| failed(format!("{e:?}")))?;
    let mut vals = vec![0.0f64; sym.len_val()];
    let params: Spec<LdltParams, f64> = Default::default();
    let mut buf = MemBuffer::new(sym.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, params));
    sym.factorize_numeric_ldlt::<f64>(
        &mut vals,
        a.as_ref(),
        Side::Lower,
        LdltRegularization::default(),
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .map_err(|e| failed(format!("LDLᵀ at s = {s}: {e:?}")))?;
    Ok(match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(st) => {
            let cp = st.col_ptr();
            (0..st.nrows()).filter(|&k| vals[cp[k]] < 0.0).count()
        }
        SymbolicCholeskyRaw::Supernodal(st) => {
            let f = SupernodalLdltRef::new(st, &vals);
            (0..st.n_supernodes())
                .map(|i| {
                    let d = f.supernode(i).val().diagonal().column_vector();
                    (0..d.nrows()).filter(|&j| d[j] < 0.0).count()
                })
                .sum()
        }
    })
}

/// Number of eigenvalues of M W = λ C W below `s` (Sylvester's inertia of M − sC), the pencil
/// given as for [`smallest_eigenpairs`].
pub fn eigenvalues_below(pattern: &Pattern, c: &[f64], m: &[f64], s: f64) -> Result<usize, SubdivError> {
    let pen = Pencil { pattern, c, m };
    pen.check()?;
    count_below(&pen, s)
}

/// The `modes` smallest eigenpairs of the pencil (C, M), both symmetric with values on
/// `pattern`.
pub fn smallest_eigenpairs(
    pattern: &Pattern,
    c: &[f64],
    m: &[f64],
    p: &EigenParams,
) -> Result<Eigenpairs, SubdivError> {
    let pen = Pencil { pattern, c, m };
    pen.check()?;
    let n = pattern.n;
    let k = p.modes;
    if k == 0 || k + 1 >= n {
        return Err(SubdivError::InvalidParameter { name: "modes", message: format!("{k} of {n} unknowns") });
    }
    if p.block == 0 || !(p.tolerance > 0.0) {
        return Err(SubdivError::InvalidParameter { name: "block/tolerance", message: "must be positive".into() });
    }
    let trace = |v: &[f64]| pattern.diag(v).iter().sum::<f64>();
    // A shift well below the mean eigenvalue keeps M + δC positive definite and the small
    // eigenvalues of T well separated.
    let delta = 1e-5 * trace(pen.m) / trace(pen.c);
    let llt = crate::seq::SparseLlt::new(&pattern.faer(|q| pen.m[q] + delta * pen.c[q])?, "shifted stiffness M + δC")?;
    let (norm_m, norm_c) = (pattern.norm1(pen.m), pattern.norm1(pen.c));
    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let mut basis: Vec<Vec<f64>> = Vec::new(); // C-orthonormal
    let mut cbasis: Vec<Vec<f64>> = Vec::new(); // C · basis
    let mut tbasis: Vec<Vec<f64>> = Vec::new(); // T · basis
    let mut hmat: Vec<Vec<f64>> = Vec::new(); // H = Vᵀ C (T V), grown a block at a time
    let mut buf = vec![0.0; n];
    // Room for the last wanted pairs to converge: on fine meshes and stiff SLOs the k-th takes
    // up to ~200 vectors (measured: 118 left the sixth SLO mode of a 9k-vertex CAD part at 1e-8).
    let max_dim = n.min((8 * k).max(k + 200) + 4 * p.block);
    // C-orthonormalises `v` against the C-orthonormal `done` (with their C-images `cdone`) and
    // `fresh` (two classical Gram–Schmidt passes, one product with C per pass); false when it
    // vanishes.
    let orthonormalise =
        |v: &mut Vec<f64>, done: &[Vec<f64>], cdone: &[Vec<f64>], fresh: &[Vec<f64>], buf: &mut Vec<f64>| -> bool {
            let dot = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| x * y).sum() };
            pen.mul(pen.c, v, buf);
            let n0 = dot(v, buf).sqrt();
            for _ in 0..2 {
                // ⟨q, v⟩_C = (Cq)·v for the basis, q·(Cv) for the fresh block.
                let a: Vec<f64> = cdone.iter().map(|cq| dot(cq, v)).collect();
                pen.mul(pen.c, v, buf);
                let b: Vec<f64> = fresh.iter().map(|q| dot(q, buf)).collect();
                for (q, x) in done.iter().zip(a).chain(fresh.iter().zip(b)) {
                    v.iter_mut().zip(q).for_each(|(y, z)| *y -= x * z);
                }
            }
            pen.mul(pen.c, v, buf);
            let nv = dot(v, buf).sqrt();
            if !(nv > 1e-10 * n0) {
                return false;
            }
            v.iter_mut().for_each(|x| *x /= nv);
            true
        };
    let mut block: Vec<Vec<f64>> = Vec::new();
    while block.len() < p.block.min(n) {
        let mut v: Vec<f64> = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
        if orthonormalise(&mut v, &basis, &cbasis, &block, &mut buf) {
            block.push(v);
        }
    }
    let mut last = Eigenpairs {
        values: Vec::new(),
        vectors: Vec::new(),
        backward_errors: Vec::new(),
        residuals: Vec::new(),
        certificate_shift: f64::NAN,
        below_shift: 0,
        certified: false,
        basis: 0,
    };
    loop {
        // T applied to the new block.
        let mut rhs = Mat::<f64>::zeros(n, block.len());
        for (j, q) in block.iter().enumerate() {
            pen.mul(pen.c, q, &mut buf);
            for i in 0..n {
                rhs[(i, j)] = buf[i];
            }
        }
        llt.solve_in_place(rhs.as_mut());
        let d0 = basis.len();
        for (j, q) in block.drain(..).enumerate() {
            let mut cq = vec![0.0; n];
            pen.mul(pen.c, &q, &mut cq);
            basis.push(q);
            cbasis.push(cq);
            tbasis.push((0..n).map(|i| rhs[(i, j)]).collect());
        }
        // Rayleigh–Ritz: H = Vᵀ C (T V); only the new block's rows and columns are computed.
        let d = basis.len();
        let hdot = |a: usize, b: usize| -> f64 {
            let x: f64 = cbasis[a].iter().zip(&tbasis[b]).map(|(u, v)| u * v).sum();
            let y: f64 = cbasis[b].iter().zip(&tbasis[a]).map(|(u, v)| u * v).sum();
            0.5 * (x + y)
        };
        hmat.iter_mut().for_each(|row| row.resize(d, 0.0));
        for a in 0..d0 {
            for b in d0..d {
                hmat[a][b] = hdot(a, b);
            }
        }
        for b in d0..d {
            hmat.push((0..d).map(|a| if a < d0 { hmat[a][b] } else { hdot(a, b) }).collect());
        }
        let h = Mat::<f64>::from_fn(d, d, |a, b| hmat[a][b]);
        let (theta, ritz) = crate::seq::symmetric_eigen(h.as_ref())?;
        // Largest θ first = smallest λ.
        let mut order: Vec<usize> = (0..d).filter(|&j| theta[j] > 0.0).collect();
        order.sort_by(|&a, &b| theta[b].total_cmp(&theta[a]));
        // Certifying k values needs a gap after them: when a multiplet straddles the k-th
        // value, the first gap after it (m ≥ k values below the shift), up to a block further.
        let lambdas: Vec<f64> =
            order.iter().take((k + p.block + 1).min(order.len())).map(|&j| 1.0 / theta[j] - delta).collect();
        let gap = (k..lambdas.len()).find(|&m| lambdas[m] - lambdas[m - 1] > 1e-6 * lambdas[m].abs() + 1e-12);
        let want = gap.unwrap_or(k).min(lambdas.len());
        let (mut values, mut vectors, mut errors, mut residuals) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut floors = Vec::new();
        for (&j, &lambda) in order.iter().zip(&lambdas).take(want) {
            let mut y = vec![0.0; n];
            for (a, q) in basis.iter().enumerate() {
                let s = ritz[(a, j)];
                y.iter_mut().zip(q).for_each(|(x, v)| *x += s * v);
            }
            let (mut my, mut cy) = (vec![0.0; n], vec![0.0; n]);
            pen.mul(pen.m, &y, &mut my);
            pen.mul(pen.c, &y, &mut cy);
            let r = my.iter().zip(&cy).map(|(a, b)| (a - lambda * b).powi(2)).sum::<f64>().sqrt();
            let ny = y.iter().map(|x| x * x).sum::<f64>().sqrt();
            errors.push(r / ((norm_m + lambda.abs() * norm_c) * ny));
            residuals.push(relative_residual(r, &my, norm_m * ny));
            floors.push(residual_floor(pattern, pen.c, pen.m, lambda, &y, &my));
            values.push(lambda);
            vectors.push(y);
        }
        if let Some(m) = gap
            && values.len() == m
            && residuals.iter().zip(&floors).all(|(&r, &f)| r < p.tolerance || r < AT_FLOOR * f)
        {
            let s = 0.5 * (lambdas[m - 1] + lambdas[m]);
            let below = count_below(&pen, s)?;
            last = Eigenpairs {
                values: values[..k].to_vec(),
                vectors: vectors[..k].to_vec(),
                backward_errors: errors[..k].to_vec(),
                residuals: residuals[..k].to_vec(),
                certificate_shift: s,
                below_shift: below,
                certified: below == m,
                basis: d,
            };
            if below == m {
                return Ok(last);
            }
        }
        if d + p.block > max_dim {
            // Out of room: what was found, uncertified (or the last certificate attempt).
            if last.values.is_empty() {
                last.values = values.iter().take(k).copied().collect();
                last.backward_errors = errors.iter().take(k).copied().collect();
                last.residuals = residuals.iter().take(k).copied().collect();
                last.vectors = vectors.into_iter().take(k).collect();
                last.basis = d;
            }
            return Ok(last);
        }
        // The next block: T times the last block, orthonormalised against everything.
        let from = d.saturating_sub(p.block);
        for j in from..d {
            let mut v = tbasis[j].clone();
            // An exhausted direction (an invariant subspace) is replaced by a fresh random one.
            while !orthonormalise(&mut v, &basis, &cbasis, &block, &mut buf) {
                v = (0..n).map(|_| rng.random::<f64>() - 0.5).collect();
            }
            block.push(v);
        }
    }
}
