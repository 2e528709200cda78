//! The warm start (`CvtParams::warm_start`): a feature-space clustering at λ = 0 that the
//! edge-weighted iterations start from — a continuation from λ = 0 to λ.
//!
//! The edge term freezes whatever partition it starts from, so the basin the warm-up settles
//! in decides the result. Three things make that basin the same from (almost) every seed:
//! - **Lloyd first, then harmonic k-means (HEWCVT, L2 metric; under L∞ harmonic k-means
//!   alone, as Lloyd's Powell updates would double the cost).** Harmonic k-means from k-means++ seeds
//!   fell into a basin with two generators in the background on the 7 %-noise slice for 6 of
//!   30 seeds; started from Lloyd's fixed point, for none (docs/segmentation.md). Lloyd's
//!   several nearby fixed points all lead harmonic k-means to one point: its soft memberships
//!   smooth out what Lloyd's hard partition cannot.
//! - **A merge–split check.** Lloyd and harmonic k-means share a bad basin: two generators
//!   splitting the largest class while two other classes share one generator. At the settled
//!   state the pair whose merge costs least (Ward: m_a m_b / (m_a + m_b) · |c_a − c_b|²) is
//!   merged, the cluster with the largest squared error (another one) is split at c ± σ, the
//!   warm-up runs again from there, and the result is kept if the model's λ = 0 energy fell by
//!   more than ε. Repeated while it helps (at most L times; on the points themselves, at most
//!   3 × the iteration cap in all). Deterministic: no seed is drawn. Only for L ≥ 3 (a third
//!   cluster to split) and the L2 metric (Powell's L∞ update is too costly to repeat). With
//!   several features the split is along c ± (σ_1 … σ_d), a crude direction: a trial that
//!   splits the wrong way is merely rejected.
//! - **Distinct values.** For a grey image (one feature, L2, no per-dimension weights) with few
//!   distinct values (at most 4096 and n / 8; 8-bit images have ≤ 256), the warm-up clusters the distinct values
//!   weighted by their multiplicity: the same energies, in a few hundred points instead of
//!   millions, which is what makes the repeated warm-ups affordable on volumes.

use std::collections::HashMap;

use crate::engine::State;
use crate::neighbourhood::Neighbourhood;
use crate::params::{CvtParams, Metric, Model};
use crate::points::Points;

/// Use the distinct values when there are at most this fraction of the points and at most
/// [`DISTINCT_MAX`] of them.
const DISTINCT_FRACTION: usize = 8;
const DISTINCT_MAX: usize = 4096;
/// Harmonic k-means' stopping rule and each stage's iteration cap on the distinct values.
const DISTINCT_EPSILON: f64 = 1e-12;
const DISTINCT_CAP: usize = 1000;
/// On the points themselves, no merge–split trial starts after this many times the
/// iteration cap has been spent.
const TRIAL_BUDGET: usize = 3;

/// Generators after the warm-up from `gens`, and the iterations it ran (all stages and trials).
/// `p` is the caller's run; the warm-up uses its model at λ = 0 with the soft update over
/// all points for HEWCVT (`warm` is `p` with `HarmonicSum::All`).
pub(crate) fn warm_up(points: &Points, warm: &CvtParams, gens: Vec<f64>) -> (Vec<f64>, usize) {
    let scalar = points.dim() == 1 && points.dim_weights().is_none() && warm.metric == Metric::L2;
    let distinct = if scalar { distinct_values(points) } else { None };
    match &distinct {
        Some((values, weights)) => {
            // Both come from finite values and non-negative weights, so the view is valid.
            let view = Points::new(values, 1).and_then(|p| p.with_weights(weights));
            match view {
                // A few hundred points: settle harmonic k-means far below ε, so that every
                // seed hands the edge stage the same generators, not ones that differ by
                // where each stopped on its slow final approach.
                Ok(view) => settle_with_checks(
                    &view,
                    warm,
                    gens,
                    Stop { epsilon: DISTINCT_EPSILON, cap: DISTINCT_CAP, budget: usize::MAX },
                ),
                Err(_) => settle_with_checks(points, warm, gens, Stop::of(warm)),
            }
        }
        None => settle_with_checks(points, warm, gens, Stop::of(warm)),
    }
}

/// When harmonic k-means is settled, and the iteration cap of each stage.
#[derive(Clone, Copy)]
struct Stop {
    epsilon: f64,
    cap: usize,
    /// No trial starts once the warm-up has run this many iterations.
    budget: usize,
}

impl Stop {
    fn of(p: &CvtParams) -> Self {
        Stop { epsilon: p.epsilon, cap: p.max_iterations, budget: TRIAL_BUDGET.saturating_mul(p.max_iterations) }
    }
}

fn settle_with_checks(points: &Points, warm: &CvtParams, gens: Vec<f64>, stop: Stop) -> (Vec<f64>, usize) {
    let mut st = State::plain(points, &Neighbourhood::None, warm, gens);
    let harmonic = warm.model == Model::Harmonic;
    let mut iterations = settle(&mut st, harmonic, stop);
    let mut energy = st.measure(harmonic).0;
    // The check needs a third cluster to split, and Powell's L∞ update is too costly to repeat.
    if st.l < 3 || warm.metric != Metric::L2 {
        return (st.gens, iterations);
    }
    for _ in 0..st.l {
        if iterations >= stop.budget {
            break;
        }
        let Some(trial) = merge_split(&st) else { break };
        let mut t = State::plain(points, &Neighbourhood::None, warm, trial);
        iterations += settle(&mut t, harmonic, stop);
        let e = t.measure(harmonic).0;
        if !(e < energy * (1.0 - warm.epsilon)) {
            break;
        }
        energy = e;
        st = t;
    }
    (st.gens, iterations)
}

/// Lloyd to a fixed point (no label changes; skipped for HEWCVT under L∞), then for HEWCVT
/// harmonic k-means until the relative energy change is below ε. Leaves every label at its
/// nearest generator.
fn settle(st: &mut State, harmonic: bool, stop: Stop) -> usize {
    let cap = stop.cap;
    let lloyd = !harmonic || st.p.metric == Metric::L2;
    let mut it = 0;
    st.assign(&[]);
    for _ in 0..if lloyd { cap } else { 0 } {
        let (_, sums, mass) = st.measure(false);
        st.update(&sums, &mass, false);
        it += 1;
        if st.assign(&[]) == 0 {
            break;
        }
    }
    if harmonic {
        let mut prev = f64::INFINITY;
        for _ in 0..cap {
            let (e, sums, mass) = st.measure(true);
            st.update(&sums, &mass, true);
            it += 1;
            st.assign(&[]);
            // e = 0: every point sits on a generator (L ≥ the distinct values); nothing moves.
            if e == 0.0 || ((prev - e) / e).abs() < stop.epsilon {
                break;
            }
            prev = e;
        }
    }
    it
}

/// Generators with the cheapest pair merged and the worst other cluster split, or `None`
/// when no cluster can be split (every other one has zero spread or no mass).
fn merge_split(st: &State) -> Option<Vec<f64>> {
    let (l, dim) = (st.l, st.dim);
    let pts = st.points;
    let mut mass = vec![0.0; l];
    let mut sse = vec![0.0; l];
    let mut var = vec![0.0; l * dim];
    for i in 0..pts.len() {
        let k = st.labels[i] as usize;
        let w = pts.weight(i);
        mass[k] += w;
        sse[k] += w * st.d2(i, k);
        for (j, &x) in pts.point(i).iter().enumerate() {
            let d = x - st.gens[k * dim + j];
            var[k * dim + j] += w * d * d;
        }
    }
    let g = |k: usize| &st.gens[k * dim..(k + 1) * dim];
    let dw = pts.dim_weights();
    let gap = |a: &[f64], b: &[f64]| -> f64 {
        a.iter().zip(b).enumerate().map(|(j, (x, y))| dw.map_or(1.0, |w| w[j]) * (x - y) * (x - y)).sum()
    };
    let mut pair = None;
    let mut cheapest = f64::INFINITY;
    for a in 0..l {
        for b in a + 1..l {
            let m = mass[a] + mass[b];
            let cost = if m > 0.0 { mass[a] * mass[b] / m * gap(g(a), g(b)) } else { 0.0 };
            if cost < cheapest {
                cheapest = cost;
                pair = Some((a, b));
            }
        }
    }
    let (a, b) = pair?;
    let s = (0..l)
        .filter(|&k| k != a && k != b && mass[k] > 0.0 && sse[k] > 0.0)
        .max_by(|&x, &y| sse[x].total_cmp(&sse[y]))?;
    let mut out = st.gens.clone();
    let m = mass[a] + mass[b];
    for j in 0..dim {
        let merged = if m > 0.0 { (mass[a] * g(a)[j] + mass[b] * g(b)[j]) / m } else { 0.5 * (g(a)[j] + g(b)[j]) };
        let sigma = (var[s * dim + j] / mass[s]).sqrt();
        out[a * dim + j] = merged;
        out[b * dim + j] = g(s)[j] + sigma;
        out[s * dim + j] = g(s)[j] - sigma;
    }
    Some(out)
}

/// The distinct values of one-dimensional points, ascending, with their total weight; `None`
/// when there are more than n / [`DISTINCT_FRACTION`] of them.
fn distinct_values(points: &Points) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = points.len();
    let cap = (n / DISTINCT_FRACTION).min(DISTINCT_MAX);
    let mut index: HashMap<u64, usize> = HashMap::new();
    let mut weights: Vec<f64> = Vec::new();
    let mut values: Vec<f64> = Vec::new();
    for (i, &x) in points.data().iter().enumerate() {
        // −0.0 and 0.0 are one value.
        let key = if x == 0.0 { 0 } else { x.to_bits() };
        let next = values.len();
        let k = *index.entry(key).or_insert(next);
        if k == next {
            if next >= cap {
                return None;
            }
            values.push(if x == 0.0 { 0.0 } else { x });
            weights.push(0.0);
        }
        weights[k] += points.weight(i);
    }
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    Some((order.iter().map(|&k| values[k]).collect(), order.iter().map(|&k| weights[k]).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::HarmonicSum;

    /// Four classes on a line, the first the largest (an image's background), each with a
    /// deterministic spread; every value is repeated, as in an 8-bit image.
    fn four_classes() -> Vec<f64> {
        let mut v = Vec::new();
        for (centre, count) in [(0.1, 4000), (0.4, 900), (0.6, 1100), (0.85, 1000)] {
            for i in 0..count {
                let t = ((i * 37) % 21) as f64 / 20.0 - 0.5; // −0.5 ..= 0.5 in 21 steps
                v.push(((centre + 0.12 * t) * 255.0f64).round() / 255.0);
            }
        }
        v
    }

    fn params(model: Model) -> CvtParams {
        CvtParams { clusters: 4, model, lambda: 0.0, harmonic_sum: HarmonicSum::All, ..Default::default() }
    }

    #[test]
    fn distinct_values_carry_the_multiplicities() {
        let v = four_classes();
        let pts = Points::new(&v, 1).unwrap();
        let (values, weights) = distinct_values(&pts).unwrap();
        assert!(values.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(weights.iter().sum::<f64>(), v.len() as f64);
        for (x, w) in values.iter().zip(&weights) {
            assert_eq!(v.iter().filter(|&&y| y == *x).count() as f64, *w);
        }
        // too many distinct values: the points themselves are used
        let ramp: Vec<f64> = (0..100).map(|i| i as f64).collect();
        assert!(distinct_values(&Points::new(&ramp, 1).unwrap()).is_none());
    }

    #[test]
    fn the_distinct_values_settle_where_the_points_do() {
        let v = four_classes();
        let pts = Points::new(&v, 1).unwrap();
        let (values, weights) = distinct_values(&pts).unwrap();
        let compact = Points::new(&values, 1).unwrap().with_weights(&weights).unwrap();
        for model in [Model::EdgeWeighted, Model::Harmonic] {
            let p = params(model);
            let start = vec![0.05, 0.3, 0.7, 0.9];
            let mut a = State::plain(&pts, &Neighbourhood::None, &p, start.clone());
            let mut b = State::plain(&compact, &Neighbourhood::None, &p, start);
            settle(&mut a, model == Model::Harmonic, Stop::of(&p));
            settle(&mut b, model == Model::Harmonic, Stop::of(&p));
            for (x, y) in a.gens.iter().zip(&b.gens) {
                assert!((x - y).abs() < 1e-9, "{model:?}: {:?} against {:?}", a.gens, b.gens);
            }
        }
    }

    #[test]
    fn merge_split_leaves_the_basin_with_two_generators_in_the_largest_class() {
        let v = four_classes();
        let pts = Points::new(&v, 1).unwrap();
        for model in [Model::EdgeWeighted, Model::Harmonic] {
            let p = params(model);
            let harmonic = model == Model::Harmonic;
            // two generators in the background, one for the two middle classes
            let start = vec![0.07, 0.13, 0.5, 0.85];
            let mut plain = State::plain(&pts, &Neighbourhood::None, &p, start.clone());
            settle(&mut plain, harmonic, Stop::of(&p));
            let stuck = plain.measure(harmonic).0;
            assert!(plain.gens[1] < 0.2, "{model:?} left the basin without the check: {:?}", plain.gens);
            let (gens, _) = warm_up(&pts, &p, start);
            let mut sorted = gens.clone();
            sorted.sort_by(f64::total_cmp);
            for (g, c) in sorted.iter().zip([0.1, 0.4, 0.6, 0.85]) {
                assert!((g - c).abs() < 0.03, "{model:?}: {sorted:?}");
            }
            let mut done = State::plain(&pts, &Neighbourhood::None, &p, gens);
            done.assign(&[]);
            assert!(done.measure(harmonic).0 < stuck);
        }
    }

    #[test]
    fn a_warm_up_with_a_generator_on_every_value_stops_at_once() {
        // Three distinct values, three clusters: harmonic k-means' energy reaches 0, which the
        // relative-change rule cannot measure; it must stop rather than run to its cap.
        let v: Vec<f64> = (0..64).map(|i| [0.0, 0.5, 1.0][i % 3]).collect();
        let pts = Points::new(&v, 1).unwrap();
        let p = CvtParams { clusters: 3, ..params(Model::Harmonic) };
        let (mut gens, iterations) = warm_up(&pts, &p, vec![0.1, 0.4, 0.9]);
        gens.sort_by(f64::total_cmp);
        assert_eq!(gens, vec![0.0, 0.5, 1.0]);
        assert!(iterations < 20, "{iterations} iterations");
    }
}
