//! Powell's derivative-free minimiser (conjugate directions with golden-section line
//! searches), for centroids under metrics whose energy has no usable gradient (L∞, (6.15)).

/// Settings of [`powell`].
#[derive(Debug, Clone, Copy)]
pub struct PowellParams {
    /// Initial step along each coordinate direction (the scale of the problem).
    pub step: f64,
    /// Stop when an iteration moves the point by less than this (in every coordinate).
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

/// Minimises `f` from `x0`. Each iteration line-minimises along every direction of the set,
/// then along the overall displacement, which replaces the direction of largest decrease
/// (Powell 1964, with the usual discard rule). Deterministic.
pub fn powell(f: impl Fn(&[f64]) -> f64, x0: &[f64], p: &PowellParams) -> Vec<f64> {
    let n = x0.len();
    let mut dirs: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| if i == j { p.step } else { 0.0 }).collect()).collect();
    let mut x = x0.to_vec();
    let mut fx = f(&x);
    for _ in 0..p.max_iterations {
        let start = x.clone();
        let f_start = fx;
        let mut biggest = (0usize, 0.0f64);
        for (k, d) in dirs.iter().enumerate() {
            let before = fx;
            let (t, ft) = line_min(&f, &x, d, fx);
            if ft < fx {
                for j in 0..n {
                    x[j] += t * d[j];
                }
                fx = ft;
            }
            if before - fx > biggest.1 {
                biggest = (k, before - fx);
            }
        }
        let disp: Vec<f64> = (0..n).map(|j| x[j] - start[j]).collect();
        let moved = disp.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if moved <= p.tolerance {
            break;
        }
        let (t, ft) = line_min(&f, &x, &disp, fx);
        if ft < fx {
            for j in 0..n {
                x[j] += t * disp[j];
            }
            fx = ft;
            // Keep the directions independent: replace the one that did most only when the
            // new direction is worth it.
            if f_start - fx > 0.0 {
                dirs[biggest.0] = disp;
            }
        }
    }
    x
}

/// Minimum of t ↦ f(x + t·d): bracket by expansion from [0, 1], then golden-section search.
/// Returns (t, f). `f0` is f(x).
fn line_min(f: &impl Fn(&[f64]) -> f64, x: &[f64], d: &[f64], f0: f64) -> (f64, f64) {
    let at = |t: f64| -> f64 {
        let y: Vec<f64> = x.iter().zip(d).map(|(a, b)| a + t * b).collect();
        f(&y)
    };
    let g = 1.618_033_988_749_895;
    // Bracket a < b < c with f(b) ≤ f(a), f(c).
    let (mut a, mut fa) = (0.0, f0);
    let (mut b, mut fb) = (1.0, at(1.0));
    if fb > fa {
        // try the other way
        let (bm, fbm) = (-1.0, at(-1.0));
        if fbm < fa {
            b = bm;
            fb = fbm;
        } else {
            // minimum inside (-1, 1)
            return golden(&at, -1.0, 1.0, (0.0, f0));
        }
    }
    let mut c = b + g * (b - a);
    let mut fc = at(c);
    let mut guard = 0;
    while fc < fb && guard < 60 {
        a = b;
        fa = fb;
        b = c;
        fb = fc;
        c = b + g * (b - a);
        fc = at(c);
        guard += 1;
    }
    let _ = fa;
    let (lo, hi) = if a < c { (a, c) } else { (c, a) };
    golden(&at, lo, hi, (b, fb))
}

/// Golden-section search on [lo, hi] knowing an interior point; returns the best (t, f) seen.
fn golden(at: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, known: (f64, f64)) -> (f64, f64) {
    let r = 0.618_033_988_749_895;
    let mut best = known;
    let mut x1 = hi - r * (hi - lo);
    let mut x2 = lo + r * (hi - lo);
    let mut f1 = at(x1);
    let mut f2 = at(x2);
    for _ in 0..80 {
        if f1 < best.1 {
            best = (x1, f1);
        }
        if f2 < best.1 {
            best = (x2, f2);
        }
        if (hi - lo).abs() <= 1e-12 * (1.0 + best.0.abs()) {
            break;
        }
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - r * (hi - lo);
            f1 = at(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + r * (hi - lo);
            f2 = at(x2);
        }
    }
    best
}
