//! Initial generators: L distinct random points, k-means++, or given.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{CvtError, invalid};
use crate::params::Init;
use crate::points::Points;

/// Initial generators, `L × dim` flat.
pub fn initial_generators(points: &Points, l: usize, init: &Init) -> Result<Vec<f64>, CvtError> {
    let dim = points.dim();
    match init {
        Init::Given(g) => {
            if g.len() != l * dim {
                return Err(CvtError::SizeMismatch { what: "given generators", expected: l * dim, got: g.len() });
            }
            if g.iter().any(|v| !v.is_finite()) {
                return Err(invalid("generators", "given generators must be finite"));
            }
            Ok(g.clone())
        }
        Init::Random { seed } => random_distinct(points, l, *seed),
        Init::KMeansPlusPlus { seed } => kmeans_pp(points, l, *seed),
    }
}

/// L random points with distinct values. Random draws are tried first; when they keep
/// repeating values (few distinct values), a scan in random order finishes the job or proves
/// there are fewer than L distinct values.
fn random_distinct(points: &Points, l: usize, seed: u64) -> Result<Vec<f64>, CvtError> {
    let n = points.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut chosen: Vec<&[f64]> = Vec::with_capacity(l);
    let mut attempts = 0;
    while chosen.len() < l && attempts < 20 * l + 100 {
        attempts += 1;
        let p = points.point(rng.random_range(0..n));
        if !chosen.contains(&p) {
            chosen.push(p);
        }
    }
    if chosen.len() < l {
        let start = rng.random_range(0..n);
        for k in 0..n {
            let p = points.point((start + k) % n);
            if !chosen.contains(&p) {
                chosen.push(p);
                if chosen.len() == l {
                    break;
                }
            }
        }
    }
    if chosen.len() < l {
        return Err(CvtError::TooManyClusters { clusters: l, distinct: chosen.len() });
    }
    Ok(chosen.concat())
}

/// Greedy k-means++ (Arthur & Vassilvitskii 2007, with the local trials of scikit-learn):
/// each next generator is the best — by the total weighted squared distance it leaves — of
/// 2 + ⌊ln L⌋ candidates drawn with probability proportional to the weighted squared distance
/// to the nearest generator so far.
fn kmeans_pp(points: &Points, l: usize, seed: u64) -> Result<Vec<f64>, CvtError> {
    let n = points.len();
    let dim = points.dim();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let trials = 2 + (l as f64).ln().floor() as usize;
    let first = rng.random_range(0..n);
    let mut gens: Vec<f64> = points.point(first).to_vec();
    let mut d2: Vec<f64> = (0..n).map(|i| crate::engine::sq_dist(points, i, points.point(first))).collect();
    let mut cumulative = vec![0.0; n];
    for _ in 1..l {
        let mut acc = 0.0;
        for i in 0..n {
            acc += d2[i] * points.weight(i);
            cumulative[i] = acc;
        }
        if !(acc > 0.0) {
            return Err(CvtError::TooManyClusters { clusters: l, distinct: gens.len() / dim });
        }
        let mut best: Option<(f64, usize)> = None;
        for _ in 0..trials {
            let t = rng.random::<f64>() * acc;
            let mut pick = cumulative.partition_point(|&c| c <= t).min(n - 1);
            if d2[pick] == 0.0 {
                pick = (0..n).rev().find(|&i| d2[i] > 0.0).unwrap_or(pick);
            }
            let c = points.point(pick);
            let potential: f64 =
                (0..n).map(|i| d2[i].min(crate::engine::sq_dist(points, i, c)) * points.weight(i)).sum();
            if best.is_none_or(|(b, _)| potential < b) {
                best = Some((potential, pick));
            }
        }
        let pick = best.map_or(0, |(_, p)| p);
        let c = points.point(pick).to_vec();
        for i in 0..n {
            d2[i] = d2[i].min(crate::engine::sq_dist(points, i, &c));
        }
        gens.extend(c);
    }
    Ok(gens)
}
