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
//!
//! [`Weight::Ratio`] (the default) keeps the five cases and replaces the values of cases 3–5
//! by |κ|_min / |κ|_max ∈ [0, 1]: a crease (one curvature large, the other near zero) is
//! nearly frozen, a balanced saddle moves at full speed, and no vertex moves faster than a flat
//! one. The thesis' values do the opposite near the threshold — χ ≈ 2/κ² at a crease, 1/T²
//! just above T — so with T in the range that tells a crease from noise (0.3–1/h̄) creases ran
//! faster than the faces around them and were rounded (Fandisk: faces at the creases 28° from
//! the clean normals against 24° after Taubin; measured in docs/geoflow.md).
//!
//! [`Placement`] says where χ enters the flow: outside □ as (7.11) writes it, or (the default)
//! on H inside □ as well, χ □(χH), so that a frozen vertex's curvature does not move its
//! neighbours either.

use serde::{Deserialize, Serialize};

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

/// The values χ takes in cases 3–5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Weight {
    /// κ_min / (H|K|) and 1/|K| as (7.11) writes them, capped at 1/T².
    Thesis,
    /// |κ|_min / |κ|_max: features only ever slow down.
    #[default]
    Ratio,
}

/// Where χ enters the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Placement {
    /// ∂x/∂t = χ □H n, as (7.11) writes it.
    Outside,
    /// ∂x/∂t = χ □(χH) n. □ couples two rings, so with χ outside only, a flat vertex beside a
    /// frozen crease still sees the crease's large H and moves: the band along every crease is
    /// rounded while the crease itself stands still. Weighting H as well hides a frozen vertex's
    /// curvature from its neighbours. With the input as control mesh (the default) it lowers
    /// the normal error on three of the four closed pairs, not SharpSphere, whose strongly
    /// curved smooth part is tagged as a feature (docs/geoflow.md; the noisy cube of the tests:
    /// 6.69° against 7.24° at t = 2). From the fitted start, whose control net carries the
    /// noise four times over, noise tagged as a feature is hidden too, and the flow does worse
    /// (that cube: 9.73° against 7.50°). Without held vertices χ□χ is positive semi-definite
    /// wherever □ is (the rectified operator), so the semi-implicit step keeps its form. With
    /// the thesis' values (up to 1/T²) χ enters squared: pair [`Weight::Thesis`] with
    /// `Outside` for (7.11).
    #[default]
    Both,
}

/// χ and its case for principal curvatures κ₁, κ₂: [`Weight::Thesis`] signed and capped at 1/T²
/// in magnitude, [`Weight::Ratio`] in [0, 1].
pub fn chi(k1: f64, k2: f64, t: f64, weight: Weight) -> (f64, Case) {
    let (a1, a2) = (k1.abs(), k2.abs());
    if a1 <= t && a2 <= t {
        return (1.0, Case::Flat);
    }
    let k = k1 * k2;
    if a1 > t && a2 > t && k > 0.0 {
        return (0.0, Case::Feature);
    }
    let h = 0.5 * (k1 + k2);
    let ah = h.abs();
    let case = if a1 <= a2 && a1 <= ah {
        Case::AlongFirst
    } else if a2 <= ah {
        Case::AlongSecond
    } else {
        Case::Saddle
    };
    if weight == Weight::Ratio {
        return (a1.min(a2) / a1.max(a2), case);
    }
    let cap = 1.0 / (t * t);
    let clamp = |x: f64| if x.is_finite() { x.clamp(-cap, cap) } else { cap.copysign(x) };
    // κ₁/(H|K|) = sign κ₁ / (H|κ₂|): finite where κ₁ = 0.
    let sign = |x: f64| if x < 0.0 { -1.0 } else { 1.0 };
    let value = match case {
        Case::AlongFirst => sign(k1) / (h * a2),
        Case::AlongSecond => sign(k2) / (h * a1),
        _ => 1.0 / k.abs(),
    };
    (clamp(value), case)
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: Weight = Weight::Thesis;

    #[test]
    fn every_case_is_reached_with_its_value() {
        let t = 0.1;
        assert_eq!(chi(0.05, -0.02, t, W), (1.0, Case::Flat));
        assert_eq!(chi(0.5, 0.3, t, W), (0.0, Case::Feature));
        assert_eq!(chi(-0.5, -0.3, t, W), (0.0, Case::Feature));
        // A cylinder-like point: κ₁ = 0.5, κ₂ = 0.01 — the smallest is κ₂.
        let (c, case) = chi(0.5, 0.01, t, W);
        let (h, k) = (0.255, 0.005);
        assert_eq!(case, Case::AlongSecond);
        assert!((c - 0.01 / (h * k)).abs() < 1e-9 * c.abs());
        let (c, case) = chi(-0.02, 0.4, t, W);
        assert_eq!(case, Case::AlongFirst);
        assert!(c < 0.0, "κ₁ < 0 at a saddle: {c}");
        // A balanced saddle: |H| is the smallest.
        let (c, case) = chi(0.5, -0.4, t, W);
        assert_eq!(case, Case::Saddle);
        assert!((c - 1.0 / 0.2).abs() < 1e-12);
        // κ₁ = 0 exactly: the limit 1/(H|κ₂|), not a division by zero.
        assert!((chi(0.0, 0.5, t, W).0 - 8.0).abs() < 1e-12);
        // The cap where the curvatures just pass the threshold.
        assert!((chi(0.0, 0.10001, 0.1, W).0 - 100.0).abs() < 1e-9);
    }

    #[test]
    fn the_ratio_weight_freezes_creases_and_never_speeds_up() {
        let t = 0.1;
        let r = Weight::Ratio;
        // Cases 1 and 2 as the thesis'.
        assert_eq!(chi(0.05, -0.02, t, r), (1.0, Case::Flat));
        assert_eq!(chi(0.5, 0.3, t, r), (0.0, Case::Feature));
        // A crease: κ₂/κ₁ = 0.02, where the thesis' weight is 1/(H|κ₁|) = 7.8.
        let (c, case) = chi(0.5, 0.01, t, r);
        assert_eq!(case, Case::AlongSecond);
        assert!((c - 0.02).abs() < 1e-12);
        assert!((chi(0.5, 0.01, t, W).0 - 7.84).abs() < 0.01);
        // A balanced saddle moves at nearly full speed.
        let (c, case) = chi(0.5, -0.4, t, r);
        assert_eq!(case, Case::Saddle);
        assert!((c - 0.8).abs() < 1e-12);
        // Never above 1, wherever the curvatures are.
        for k1 in [-3.0, -0.5, -0.11, 0.0, 0.05, 0.2, 1.0, 4.0] {
            for k2 in [-2.0, -0.3, 0.0, 0.09, 0.15, 0.7, 3.0] {
                let c = chi(k1, k2, t, r).0;
                assert!((0.0..=1.0).contains(&c), "χ({k1}, {k2}) = {c}");
            }
        }
    }
}
