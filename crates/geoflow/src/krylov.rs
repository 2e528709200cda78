//! Matrix-free Krylov solvers with a Jacobi preconditioner, sequential so that the iterates —
//! and the flow — are the same on any thread count.

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solve {
    /// Iterations taken.
    pub iterations: usize,
    /// ‖b − Ax‖ / ‖b‖ at the end.
    pub relative_residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn nrm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// The solve of a zero right-hand side: x = 0, nothing to do.
const SOLVED: Solve = Solve { iterations: 0, relative_residual: 0.0, converged: true };

/// Conjugate gradients for a symmetric positive definite `a` (y = A x), from x = 0.
pub fn cg(a: impl Fn(&[f64], &mut [f64]), diag: &[f64], b: &[f64], tol: f64, max_iter: usize) -> (Vec<f64>, Solve) {
    let n = b.len();
    let bn = nrm(b);
    let mut x = vec![0.0; n];
    if bn == 0.0 {
        return (x, SOLVED);
    }
    let mut r = b.to_vec();
    let mut z: Vec<f64> = r.iter().zip(diag).map(|(r, d)| r / d).collect();
    let mut p = z.clone();
    let mut ap = vec![0.0; n];
    let mut rz = dot(&r, &z);
    for it in 1..=max_iter {
        a(&p, &mut ap);
        let alpha = rz / dot(&p, &ap);
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let rel = nrm(&r) / bn;
        if rel < tol {
            return (x, Solve { iterations: it, relative_residual: rel, converged: true });
        }
        for i in 0..n {
            z[i] = r[i] / diag[i];
        }
        let rz1 = dot(&r, &z);
        let beta = rz1 / rz;
        rz = rz1;
        for i in 0..n {
            p[i] = z[i] + beta * p[i];
        }
    }
    let rel = nrm(&r) / bn;
    (x, Solve { iterations: max_iter, relative_residual: rel, converged: rel < tol })
}

/// BiCGSTAB (van der Vorst 1992) for a general `a` with right Jacobi preconditioning, from x = 0.
pub fn bicgstab(
    a: impl Fn(&[f64], &mut [f64]),
    diag: &[f64],
    b: &[f64],
    tol: f64,
    max_iter: usize,
) -> (Vec<f64>, Solve) {
    let n = b.len();
    let bn = nrm(b);
    let mut x = vec![0.0; n];
    if bn == 0.0 {
        return (x, SOLVED);
    }
    let mut r = b.to_vec();
    let r0 = r.clone();
    let (mut rho, mut alpha, mut omega) = (1.0, 1.0, 1.0);
    let (mut v, mut p) = (vec![0.0; n], vec![0.0; n]);
    let (mut ph, mut sh, mut t) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut s = vec![0.0; n];
    for it in 1..=max_iter {
        let rho1 = dot(&r0, &r);
        if rho1 == 0.0 || omega == 0.0 {
            break;
        }
        let beta = (rho1 / rho) * (alpha / omega);
        rho = rho1;
        for i in 0..n {
            p[i] = r[i] + beta * (p[i] - omega * v[i]);
            ph[i] = p[i] / diag[i];
        }
        a(&ph, &mut v);
        alpha = rho / dot(&r0, &v);
        for i in 0..n {
            s[i] = r[i] - alpha * v[i];
        }
        if nrm(&s) / bn < tol {
            for i in 0..n {
                x[i] += alpha * ph[i];
            }
            return (x, Solve { iterations: it, relative_residual: nrm(&s) / bn, converged: true });
        }
        for i in 0..n {
            sh[i] = s[i] / diag[i];
        }
        a(&sh, &mut t);
        let tt = dot(&t, &t);
        omega = if tt > 0.0 { dot(&t, &s) / tt } else { 0.0 };
        for i in 0..n {
            x[i] += alpha * ph[i] + omega * sh[i];
            r[i] = s[i] - omega * t[i];
        }
        let rel = nrm(&r) / bn;
        if rel < tol {
            return (x, Solve { iterations: it, relative_residual: rel, converged: true });
        }
    }
    // The true residual, not the recurrence's.
    let mut ax = vec![0.0; n];
    a(&x, &mut ax);
    let rel = nrm(&b.iter().zip(&ax).map(|(b, y)| b - y).collect::<Vec<_>>()) / bn;
    (x, Solve { iterations: max_iter, relative_residual: rel, converged: rel < tol })
}

#[cfg(test)]
mod tests {
    use super::*;

    // A 1D Laplacian plus a shift: SPD; with a skew part: not symmetric.
    fn op(skew: f64) -> impl Fn(&[f64], &mut [f64]) {
        move |x: &[f64], y: &mut [f64]| {
            let n = x.len();
            for i in 0..n {
                let l = if i > 0 { x[i - 1] } else { 0.0 };
                let r = if i + 1 < n { x[i + 1] } else { 0.0 };
                y[i] = 2.5 * x[i] - (1.0 + skew) * l - (1.0 - skew) * r;
            }
        }
    }

    #[test]
    fn solvers_reach_their_tolerance() {
        let n = 200;
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 13) as f64 - 6.0).collect();
        let diag = vec![2.5; n];
        for (skew, symmetric) in [(0.0, true), (0.3, false)] {
            let a = op(skew);
            let (x, s) = if symmetric { cg(&a, &diag, &b, 1e-10, 500) } else { bicgstab(&a, &diag, &b, 1e-10, 500) };
            assert!(s.converged, "{s:?}");
            let mut ax = vec![0.0; n];
            a(&x, &mut ax);
            let res = ax.iter().zip(&b).map(|(y, b)| (y - b).powi(2)).sum::<f64>().sqrt() / nrm(&b);
            assert!(res < 1e-9, "residual {res}");
        }
    }
}
