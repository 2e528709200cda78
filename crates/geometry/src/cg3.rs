//! Jacobi-preconditioned conjugate gradients for a symmetric positive definite operator on
//! three right-hand sides at once — the x, y, z of node positions — each column with its own
//! step lengths. Dot products are summed in index order, so the iterates do not depend on the
//! thread count (the operator may be parallel, as long as each output entry is).

/// A linear operator on node positions: `out = A x`.
pub type Operator3<'a> = &'a dyn Fn(&[[f64; 3]], &mut [[f64; 3]]);

/// When to stop, and how the three columns share the iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cg3Params {
    /// Stop when every column's residual is at most `tol` times its right-hand side.
    pub tol: f64,
    /// Iteration budget.
    pub max_iter: usize,
    /// Stop stepping a column once it has converged while the others go on. Without it a
    /// converged column keeps taking (tiny) steps until the last one is done.
    pub freeze_converged: bool,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cg3Solve {
    /// Iterations taken (`max_iter` when the tolerance was not met).
    pub iterations: usize,
    /// Whether every column met the tolerance.
    pub converged: bool,
}

/// Solves A x = b from the start `x` (A given by `apply`, its diagonal by `diag`).
pub fn conjugate_gradients3(
    apply: Operator3,
    diag: &[f64],
    b: &[[f64; 3]],
    x: &mut [[f64; 3]],
    p: &Cg3Params,
) -> Cg3Solve {
    let n = b.len();
    if n == 0 {
        return Cg3Solve { iterations: 0, converged: true };
    }
    let dot = |a: &[[f64; 3]], c: &[[f64; 3]]| {
        let mut s = [0.0; 3];
        for (u, v) in a.iter().zip(c) {
            for k in 0..3 {
                s[k] += u[k] * v[k];
            }
        }
        s
    };
    let mut ax = vec![[0.0; 3]; n];
    apply(x, &mut ax);
    let mut r: Vec<[f64; 3]> = (0..n).map(|i| [0, 1, 2].map(|k| b[i][k] - ax[i][k])).collect();
    let precondition = |r: &[[f64; 3]]| -> Vec<[f64; 3]> { (0..n).map(|i| r[i].map(|v| v / diag[i])).collect() };
    let mut z = precondition(&r);
    let mut dir = z.clone();
    let mut rz = dot(&r, &z);
    let bb = dot(b, b);
    // A zero right-hand side is met by a zero residual: the floor keeps the test meaningful.
    let target = bb.map(|v| (p.tol * p.tol * v).max(f64::MIN_POSITIVE));
    let mut ap = vec![[0.0; 3]; n];
    for it in 0..p.max_iter {
        let rr = dot(&r, &r);
        if (0..3).all(|k| rr[k] <= target[k]) {
            return Cg3Solve { iterations: it, converged: true };
        }
        apply(&dir, &mut ap);
        let pap = dot(&dir, &ap);
        let alpha = [0, 1, 2].map(|k| {
            let done = p.freeze_converged && rr[k] <= target[k];
            if pap[k] > 0.0 && !done { rz[k] / pap[k] } else { 0.0 }
        });
        for i in 0..n {
            for k in 0..3 {
                x[i][k] += alpha[k] * dir[i][k];
                r[i][k] -= alpha[k] * ap[i][k];
            }
        }
        z = precondition(&r);
        let rz_new = dot(&r, &z);
        let beta = [0, 1, 2].map(|k| if rz[k] > 0.0 { rz_new[k] / rz[k] } else { 0.0 });
        for i in 0..n {
            for k in 0..3 {
                dir[i][k] = z[i][k] + beta[k] * dir[i][k];
            }
        }
        rz = rz_new;
    }
    Cg3Solve { iterations: p.max_iter, converged: false }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The path 0..n with both ends tied to 0 and the last node pulled by b: x is linear.
    fn path(n: usize, freeze_converged: bool) -> (Vec<[f64; 3]>, Cg3Solve) {
        let apply = |x: &[[f64; 3]], out: &mut [[f64; 3]]| {
            for i in 0..n {
                for k in 0..3 {
                    let l = if i > 0 { x[i - 1][k] } else { 0.0 };
                    let r = if i + 1 < n { x[i + 1][k] } else { 0.0 };
                    out[i][k] = 2.0 * x[i][k] - l - r;
                }
            }
        };
        let mut b = vec![[0.0; 3]; n];
        b[n - 1] = [1.0, 2.0, 3.0];
        let mut x = vec![[0.0; 3]; n];
        let p = Cg3Params { tol: 1e-12, max_iter: 500, freeze_converged };
        let s = conjugate_gradients3(&apply, &vec![2.0; n], &b, &mut x, &p);
        (x, s)
    }

    #[test]
    fn solves_a_path_laplacian_with_and_without_freezing() {
        let n = 50;
        for freeze in [true, false] {
            let (x, s) = path(n, freeze);
            assert!(s.converged && s.iterations <= n + 1, "{s:?}");
            for (i, xi) in x.iter().enumerate() {
                let t = (i + 1) as f64 / (n + 1) as f64;
                for k in 0..3 {
                    assert!((xi[k] - t * (k + 1) as f64).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn a_budget_too_small_is_reported() {
        let apply = |x: &[[f64; 3]], out: &mut [[f64; 3]]| {
            for i in 0..x.len() {
                for k in 0..3 {
                    let l = if i > 0 { x[i - 1][k] } else { 0.0 };
                    let r = if i + 1 < x.len() { x[i + 1][k] } else { 0.0 };
                    out[i][k] = 2.0 * x[i][k] - l - r;
                }
            }
        };
        let n = 40;
        let mut b = vec![[0.0; 3]; n];
        b[n - 1] = [1.0, 1.0, 1.0];
        let mut x = vec![[0.0; 3]; n];
        let p = Cg3Params { tol: 1e-12, max_iter: 5, freeze_converged: true };
        let s = conjugate_gradients3(&apply, &vec![2.0; n], &b, &mut x, &p);
        assert_eq!(s, Cg3Solve { iterations: 5, converged: false });
    }
}
