//! The anisotropic flow's weight χ (thesis (7.11)): five cases by the principal curvatures and
//! the threshold T.
//!
//! 1. |κ₁| ≤ T and |κ₂| ≤ T — a noisy, nearly flat region: χ = 1 (the isotropic flow).
//! 2. both above T and K > 0 — a convex or concave feature: χ = 0 (frozen).
//! 3. |κ₁| the smallest of |κ₁|, |κ₂|, |H|: χ = κ₁ / (H|K|).
//! 4. |κ₂| the smallest: χ = κ₂ / (H|K|).
//! 5. |H| the smallest (a balanced saddle): χ = 1 / |K|.
//!
//! The division by |K| is the thesis' ("|K| is used to scale the speed"); without it the cases
//! are Meyer et al.'s (2003) anisotropic weights. Cases 3–5 carry a sign that the literal flow
//! sign(K)·□H multiplies in; with the rectified operator (positive semi-definite everywhere,
//! [`crate::operator`]) only the magnitude is used. The magnitude grows as 1/κ² toward the
//! threshold, so it is capped at 1/T² (the value case 5 takes where |κ| = T).

use serde::Serialize;

/// Which case of (7.11) a vertex fell in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Case {
    /// Both curvatures within the threshold.
    Flat,
    /// An elliptic feature, frozen.
    Feature,
    /// |κ₁| the smallest.
    AlongFirst,
    /// |κ₂| the smallest.
    AlongSecond,
    /// |H| the smallest.
    Saddle,
}

impl Case {
    /// The case's number in the thesis, 1–5.
    pub fn number(self) -> usize {
        match self {
            Case::Flat => 1,
            Case::Feature => 2,
            Case::AlongFirst => 3,
            Case::AlongSecond => 4,
            Case::Saddle => 5,
        }
    }
}

/// χ (signed, capped at 1/T² in magnitude) and its case, for principal curvatures κ₁, κ₂.
pub fn chi(k1: f64, k2: f64, t: f64) -> (f64, Case) {
    let (a1, a2) = (k1.abs(), k2.abs());
    if a1 <= t && a2 <= t {
        return (1.0, Case::Flat);
    }
    let k = k1 * k2;
    if a1 > t && a2 > t && k > 0.0 {
        return (0.0, Case::Feature);
    }
    let h = 0.5 * (k1 + k2);
    let cap = 1.0 / (t * t);
    let clamp = |x: f64| if x.is_finite() { x.clamp(-cap, cap) } else { cap.copysign(x) };
    let ah = h.abs();
    // κ₁/(H|K|) = sign κ₁ / (H|κ₂|): finite where κ₁ = 0.
    let sign = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
    if a1 <= a2 && a1 <= ah {
        (clamp(sign(k1) / (h * a2)), Case::AlongFirst)
    } else if a2 <= ah {
        (clamp(sign(k2) / (h * a1)), Case::AlongSecond)
    } else {
        (clamp(1.0 / k.abs()), Case::Saddle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_case_is_reached_with_its_value() {
        let t = 0.1;
        assert_eq!(chi(0.05, -0.02, t), (1.0, Case::Flat));
        assert_eq!(chi(0.5, 0.3, t), (0.0, Case::Feature));
        assert_eq!(chi(-0.5, -0.3, t), (0.0, Case::Feature));
        // A cylinder-like point: κ₁ = 0.5, κ₂ = 0.01 — the smallest is κ₂.
        let (c, case) = chi(0.5, 0.01, t);
        let (h, k) = (0.255, 0.005);
        assert_eq!(case, Case::AlongSecond);
        assert!((c - 0.01 / (h * k)).abs() < 1e-9 * c.abs());
        let (c, case) = chi(-0.02, 0.4, t);
        assert_eq!(case, Case::AlongFirst);
        assert!(c < 0.0, "κ₁ < 0 at a saddle: {c}");
        // A balanced saddle: |H| is the smallest.
        let (c, case) = chi(0.5, -0.4, t);
        assert_eq!(case, Case::Saddle);
        assert!((c - 1.0 / 0.2).abs() < 1e-12);
        // κ₁ = 0 exactly: the limit 1/(H|κ₂|), not a division by zero.
        assert!((chi(0.0, 0.5, t).0 - 8.0).abs() < 1e-12);
        // The cap where the curvatures just pass the threshold.
        assert!((chi(0.0, 0.10001, 0.1).0 - 100.0).abs() < 1e-9);
    }
}
