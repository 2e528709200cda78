//! Gauss rules on the triangle u, v ≥ 0, u + v ≤ 1 (Dunavant 1985): 6 points of degree 4 (the
//! thesis' rule), 12 of degree 6 and 16 of degree 8. Weights sum to the triangle's area, 1/2.

// The published digits are kept as published (rounded to f64 by the compiler).
#![allow(clippy::excessive_precision)]

/// A quadrature rule: points (u, v) and weights.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// Points (u, v).
    pub points: Vec<[f64; 2]>,
    /// Weights, summing to 1/2.
    pub weights: Vec<f64>,
}

/// The rules offered: points 6, 12 or 16.
pub const POINTS: [usize; 3] = [6, 12, 16];

/// The three permutations of (a, b, b), b = (1 − a)/2, as (u, v) = the last two barycentrics.
fn orbit3(a: f64, w: f64, r: &mut Rule) {
    let b = 0.5 * (1.0 - a);
    for p in [[b, b], [a, b], [b, a]] {
        r.points.push(p);
        r.weights.push(0.5 * w);
    }
}

/// The six permutations of (a, b, 1 − a − b).
fn orbit6(a: f64, b: f64, w: f64, r: &mut Rule) {
    let c = 1.0 - a - b;
    for p in [[a, b], [b, a], [a, c], [c, a], [b, c], [c, b]] {
        r.points.push(p);
        r.weights.push(0.5 * w);
    }
}

/// The rule with `points` points (6, 12 or 16); None for another count.
pub fn rule(points: usize) -> Option<Rule> {
    let mut r = Rule { points: Vec::new(), weights: Vec::new() };
    match points {
        6 => {
            // Closed forms: a = (8 − √10 ± √(38 − 44√(2/5)))/18.
            let s10 = 10f64.sqrt();
            let root = (38.0 - 44.0 * (0.4f64).sqrt()).sqrt();
            let (a1, a2) = ((8.0 - s10 + root) / 18.0, (8.0 - s10 - root) / 18.0);
            let q = (213125.0 - 53320.0 * s10).sqrt();
            let (w1, w2) = ((620.0 + q) / 3720.0, (620.0 - q) / 3720.0);
            // orbit3 takes the repeated coordinate's complement: (1 − 2a, a, a).
            orbit3(1.0 - 2.0 * a1, w1, &mut r);
            orbit3(1.0 - 2.0 * a2, w2, &mut r);
        }
        12 => {
            orbit3(0.501_426_509_658_179_16, 0.116_786_275_726_379_37, &mut r);
            orbit3(0.873_821_971_016_995_54, 0.050_844_906_370_206_817, &mut r);
            orbit6(0.053_145_049_844_816_947, 0.310_352_451_033_784_41, 0.082_851_075_618_373_575, &mut r);
        }
        16 => {
            r.points.push([1.0 / 3.0, 1.0 / 3.0]);
            r.weights.push(0.5 * 0.144_315_607_677_787_17);
            orbit3(0.081_414_823_414_553_688, 0.095_091_634_267_284_625, &mut r);
            orbit3(0.658_861_384_496_479_59, 0.103_217_370_534_718_25, &mut r);
            orbit3(0.898_905_543_365_938_05, 0.032_458_497_623_198_08, &mut r);
            orbit6(0.008_394_777_409_957_605_3, 0.263_112_829_634_638_11, 0.027_230_314_174_434_994, &mut r);
        }
        _ => return None,
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn factorial(n: u32) -> f64 {
        (1..=n).map(f64::from).product()
    }

    /// Each rule integrates every monomial uⁱvʲ of its degree exactly: i! j! / (i + j + 2)!.
    #[test]
    fn rules_are_exact_to_their_degree() {
        for (points, degree) in [(6, 4), (12, 6), (16, 8)] {
            let r = rule(points).unwrap();
            assert_eq!(r.points.len(), points);
            for i in 0..=degree {
                for j in 0..=(degree - i) {
                    let q: f64 = r.points.iter().zip(&r.weights).map(|(p, w)| w * p[0].powi(i) * p[1].powi(j)).sum();
                    let exact = factorial(i as u32) * factorial(j as u32) / factorial((i + j + 2) as u32);
                    assert!((q - exact).abs() < 1e-14, "{points} points, u^{i} v^{j}: {q} vs {exact}");
                }
            }
            assert!(r.points.iter().all(|p| p[0] > 0.0 && p[1] > 0.0 && p[0] + p[1] < 1.0));
        }
        assert!(rule(7).is_none());
    }
}
