//! The regularised barrier of Garanzha, Kaporin, Kudryavtseva, Protais, Ray and Sokolov,
//! "Foldover-free maps in 50 lines of code" (ACM TOG 40(4), 2021), shared by the untanglers of
//! `polycube` (planar charts) and `hexmesh` (hex meshes): χ, which regularises det J > 0, and the
//! paper's rule for lowering ε between minimisations.

/// χ(D, ε) = (D + √(ε² + D²)) / 2, for negative D in the form without cancellation.
pub fn chi(d: f64, eps: f64) -> f64 {
    let r = (eps * eps + d * d).sqrt();
    if d > 0.0 { 0.5 * (d + r) } else { 0.5 * eps * eps / (r - d) }
}

/// The next ε after a minimisation that took the energy from `e_prev` to `e` and left `min_det`
/// as the smallest determinant: ε shrinks in proportion to the energy decrease (σ at least
/// `sigma_min`, at most 0.9) and to what the smallest determinant allows, never below 1e-9.
/// None when ε is at that floor with a fold left (the free set has no foldover-free
/// placement).
pub fn next_eps(e: f64, e_prev: f64, min_det: f64, eps: f64, sigma_min: f64) -> Option<f64> {
    let sigma = (1.0 - e / e_prev).clamp(sigma_min, 0.9);
    let mu = (1.0 - sigma) * chi(min_det, eps);
    if min_det <= 0.0 && eps <= 1e-9 {
        return None;
    }
    Some(if min_det < mu { (2.0 * (mu * (mu - min_det)).sqrt()).max(1e-9) } else { 1e-9 })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// χ is positive, tends to D for D ≫ ε and to ε²/(4|D|) for D ≪ −ε, and is ε/2 at 0.
    #[test]
    fn chi_regularises_the_determinant() {
        assert_eq!(chi(0.0, 1e-2), 0.5e-2);
        assert!((chi(10.0, 1e-3) - 10.0).abs() < 1e-7);
        let neg = chi(-10.0, 1e-3);
        assert!(neg > 0.0 && (neg / (1e-6 / 40.0) - 1.0).abs() < 1e-6, "{neg}");
    }

    /// A fold left at the floor ends the schedule; otherwise ε falls.
    #[test]
    fn eps_falls_until_its_floor() {
        assert_eq!(next_eps(1.0, 2.0, -0.1, 1e-9, 0.5), None);
        let e = next_eps(1.0, 2.0, -0.1, 1.0, 0.5).unwrap();
        assert!(e > 0.0 && e < 1.0, "{e}");
        assert_eq!(next_eps(1.0, 2.0, 0.5, 1.0, 0.5), Some(1e-9));
    }
}
