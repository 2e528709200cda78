//! The CVT loop: assign, update, measure, stop.

use rayon::prelude::*;
use serde::Serialize;

use crate::counts::LabelCounts;
use crate::error::{CvtError, invalid};
use crate::exclusion::{Exclusion, NO_PARTNER, union_colouring};
use crate::init::initial_generators;
use crate::neighbourhood::Neighbourhood;
use crate::params::{CvtParams, HarmonicSum, Metric, Model};
use crate::points::Points;
use crate::powell::{PowellParams, powell};
use crate::warmup::warm_up;

/// Points per chunk of every parallel reduction. Fixed, so sums are added in the same order
/// whatever the number of threads: results are bit-identical for 1 and N threads.
const CHUNK: usize = 4096;

/// Points per parallel task of an assignment sweep. Decisions within a colour class are
/// independent and applied in class order, so any size gives the same result; small enough
/// that a class of a small image still spreads over the threads.
const SWEEP_CHUNK: usize = 512;

/// Called once per iteration (progress bars, logging). Must be cheap.
pub trait Observer: Sync {
    /// After iteration `t` (0-based) with its energy and the number of points that changed
    /// cluster in its assignment step.
    fn iteration(&self, _t: usize, _energy: f64, _changes: usize) {}
}

/// An observer that does nothing.
pub struct Silent;
impl Observer for Silent {}

/// The result of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CvtOutput {
    /// Cluster of every point, `n`.
    pub labels: Vec<u32>,
    /// Generators, `L × dim` flat: the centroids of `labels`' clusters under the model.
    pub generators: Vec<f64>,
    /// Feature dimension.
    pub dim: usize,
    /// Energy per iteration (see the crate docs for each model's energy).
    pub energy: Vec<f64>,
    /// Points that changed cluster in each iteration's assignment.
    pub changes: Vec<usize>,
    /// Iterations run.
    pub iterations: usize,
    /// True when the relative energy change fell below ε before the iteration cap.
    pub converged: bool,
    /// Feature-space iterations at λ = 0 run before the edge term (with `warm_start`): Lloyd,
    /// then harmonic k-means for HEWCVT under either [`crate::HarmonicSum`], over every
    /// merge–split trial; on the distinct values of a grey image these are cheap and many.
    pub warmup_iterations: usize,
    /// Edge-weighted iterations of the stages before the last (`lambda_stages` > 1 with
    /// `warm_start`); `energy` and `iterations` are the last stage's.
    pub stage_iterations: usize,
}

impl CvtOutput {
    /// The final energy.
    pub fn final_energy(&self) -> f64 {
        self.energy.last().copied().unwrap_or(f64::NAN)
    }
    /// Generator k.
    pub fn generator(&self, k: usize) -> &[f64] {
        &self.generators[k * self.dim..(k + 1) * self.dim]
    }
}

/// Weighted squared Euclidean distance between point i and c.
#[inline]
pub fn sq_dist(points: &Points, i: usize, c: &[f64]) -> f64 {
    let x = points.point(i);
    match points.dim_weights() {
        None => x.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum(),
        Some(w) => x.iter().zip(c).zip(w).map(|((a, b), w)| w * (a - b) * (a - b)).sum(),
    }
}

/// Squared distance under the metric.
#[inline]
pub fn metric_sq_dist(points: &Points, metric: Metric, i: usize, c: &[f64]) -> f64 {
    match metric {
        Metric::L2 => sq_dist(points, i, c),
        Metric::LInf => {
            let x = points.point(i);
            let m = match points.dim_weights() {
                None => x.iter().zip(c).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max),
                Some(w) => x.iter().zip(c).zip(w).map(|((a, b), w)| w.sqrt() * (a - b).abs()).fold(0.0, f64::max),
            };
            m * m
        }
    }
}

/// The harmonic quantities of one point: S = Σ_l 1/D_l and the memberships
/// u_l = (D_l·S)^{-2} of (3.8), with D_l the squared edge-weighted distances. A zero distance
/// (the point sits on a generator) is the limit: membership 1 shared among the zero ones and
/// energy 0.
#[inline]
pub fn harmonic_terms(d: &[f64], u: &mut [f64]) -> f64 {
    // u_k = (D_k S)^-2 = (1/D_k)² / S²: one division per cluster and one for S.
    // The test first and the reciprocals in a loop of their own, so that they vectorise.
    if d.iter().any(|&dk| dk <= 0.0) {
        return on_a_generator(d, u);
    }
    for (uk, &dk) in u.iter_mut().zip(d) {
        *uk = 1.0 / dk;
    }
    let mut s = 0.0;
    for &inv in u.iter() {
        s += inv;
    }
    let is = 1.0 / s;
    let is2 = is * is;
    for uk in u.iter_mut() {
        *uk = *uk * *uk * is2;
    }
    s
}

/// The limit of [`harmonic_terms`] when some D_k = 0.
#[cold]
fn on_a_generator(d: &[f64], u: &mut [f64]) -> f64 {
    let zeros = d.iter().filter(|&&v| v <= 0.0).count();
    for (uk, &dk) in u.iter_mut().zip(d) {
        *uk = if dk <= 0.0 { 1.0 / zeros as f64 } else { 0.0 };
    }
    f64::INFINITY
}

pub(crate) struct State<'a> {
    pub(crate) points: &'a Points<'a>,
    pub(crate) nbhd: &'a Neighbourhood,
    pub(crate) p: &'a CvtParams,
    pub(crate) l: usize,
    pub(crate) dim: usize,
    pub(crate) labels: Vec<u32>,
    pub(crate) gens: Vec<f64>,
    counts: Option<LabelCounts>,
    /// Unweighted 1-D L2 (grey images): the distance without slices or weight lookups.
    scalar: bool,
    /// Clusters that may not touch, with the current partner of each cluster; `excluding` is
    /// off for the unconstrained initial assignment.
    exclusion: Option<&'a Exclusion>,
    partner: Vec<u32>,
    excluding: bool,
}

impl<'a> State<'a> {
    /// A state without edge term or exclusion: labels all 0 until the first assignment.
    pub(crate) fn plain(points: &'a Points<'a>, nbhd: &'a Neighbourhood, p: &'a CvtParams, gens: Vec<f64>) -> Self {
        let (l, dim) = (p.clusters, points.dim());
        State {
            points,
            nbhd,
            p,
            l,
            dim,
            labels: vec![0; points.len()],
            gens,
            counts: None,
            scalar: dim == 1 && points.dim_weights().is_none() && p.metric == Metric::L2,
            exclusion: None,
            partner: vec![NO_PARTNER; l],
            excluding: false,
        }
    }

    #[inline]
    pub(crate) fn d2(&self, i: usize, k: usize) -> f64 {
        if self.scalar {
            let d = self.points.data()[i] - self.gens[k];
            return d * d;
        }
        metric_sq_dist(self.points, self.p.metric, i, &self.gens[k * self.dim..(k + 1) * self.dim])
    }

    /// ñ_k(i), or 0 without an edge term.
    #[inline]
    fn outside(&self, i: usize, k: usize) -> f64 {
        self.counts.as_ref().map_or(0.0, |c| c.outside(i, k))
    }

    /// D_k(i) = d²(x_i, c_k) + 2λ·ñ_k(i) for every k, into `out` (`L` long): one pass over the
    /// point's count row rather than a lookup per cluster.
    #[inline(always)]
    fn distances(&self, i: usize, two_lambda: f64, out: &mut [f64]) {
        let counts = self.counts.as_ref().filter(|_| two_lambda != 0.0);
        if self.scalar {
            // Grey images, the hot case: feature and edge term in one pass over the count row.
            let x = self.points.data()[i];
            match counts {
                Some(c) => {
                    let t = c.total(i);
                    for ((o, g), &n) in out.iter_mut().zip(&self.gens).zip(c.row(i)) {
                        let d = x - g;
                        *o = d * d + two_lambda * (t - n) as f64;
                    }
                }
                None => {
                    for (o, g) in out.iter_mut().zip(&self.gens) {
                        let d = x - g;
                        *o = d * d;
                    }
                }
            }
            return;
        }
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.d2(i, k);
        }
        if let Some(c) = counts {
            let t = c.total(i);
            for (o, &n) in out.iter_mut().zip(c.row(i)) {
                *o += two_lambda * (t - n) as f64;
            }
        }
    }

    /// The cluster minimising d² + 2λñ; the current one wins ties (no flip-flopping). `buf` is
    /// scratch of length L.
    #[inline]
    fn best(&self, i: usize, buf: &mut [f64]) -> u32 {
        let cur = self.labels[i] as usize;
        let two_lambda = if self.counts.is_some() { 2.0 * self.p.lambda } else { 0.0 };
        self.distances(i, two_lambda, buf);
        if let Some(ex) = self.exclusion.filter(|_| self.excluding) {
            return self.best_excluding(i, ex, buf);
        }
        let mut best = cur;
        let mut best_v = buf[cur];
        for (k, &v) in buf.iter().enumerate() {
            if v < best_v {
                best_v = v;
                best = k;
            }
        }
        best as u32
    }

    /// [`State::best`] under the exclusion rule (see [`crate::exclusion`]): the partners of the
    /// contacts' clusters are no candidates; a point whose own cluster is excluded moves to the
    /// nearest candidate among its contacts' clusters, else to the nearest candidate.
    fn best_excluding(&self, i: usize, ex: &Exclusion, buf: &mut [f64]) -> u32 {
        let cur = self.labels[i] as usize;
        let contacts = ex.contacts.row(i);
        for &j in contacts {
            let q = self.partner[self.labels[j as usize] as usize];
            if q != NO_PARTNER {
                buf[q as usize] = f64::INFINITY;
            }
        }
        let argmin = |ks: &mut dyn Iterator<Item = usize>| {
            ks.filter(|&k| buf[k].is_finite()).fold(None, |b: Option<(usize, f64)>, k| match b {
                Some((_, v)) if v <= buf[k] => b,
                _ => Some((k, buf[k])),
            })
        };
        if buf[cur].is_finite() {
            // Allowed to stay: the usual choice among the candidates, ties to the current.
            let (mut best, mut best_v) = (cur, buf[cur]);
            for (k, &v) in buf.iter().enumerate() {
                if v < best_v {
                    best_v = v;
                    best = k;
                }
            }
            return best as u32;
        }
        let mut held = contacts.iter().map(|&j| self.labels[j as usize] as usize);
        argmin(&mut held).or_else(|| argmin(&mut (0..self.l))).map_or(cur, |(k, _)| k) as u32
    }

    /// One assignment sweep. Without an edge term every point is independent. With one, the
    /// colour classes are swept in order: decisions within a class read only counts that no
    /// other member changes, and the class's changes are applied afterwards.
    pub(crate) fn assign(&mut self, classes: &[Vec<u32>]) -> usize {
        if self.counts.is_none() && !(self.excluding && self.exclusion.is_some()) {
            let new: Vec<u32> = (0..self.labels.len())
                .into_par_iter()
                .map_init(|| vec![0.0; self.l], |buf, i| self.best(i, buf))
                .collect();
            let changes = new.iter().zip(&self.labels).filter(|(a, b)| a != b).count();
            self.labels = new;
            return changes;
        }
        let mut total = 0;
        for class in classes {
            let this = &*self;
            let changes: Vec<Vec<(u32, u32)>> = class
                .par_chunks(SWEEP_CHUNK)
                .map(|chunk| {
                    let mut buf = vec![0.0; this.l];
                    chunk
                        .iter()
                        .filter_map(|&i| {
                            let b = this.best(i as usize, &mut buf);
                            (b != this.labels[i as usize]).then_some((i, b))
                        })
                        .collect()
                })
                .collect();
            for &(i, b) in changes.iter().flatten() {
                let old = self.labels[i as usize];
                self.labels[i as usize] = b;
                if let Some(c) = self.counts.as_mut() {
                    c.relabel(self.nbhd, i as usize, old, b);
                }
                total += 1;
            }
        }
        total
    }

    /// Energy at the current generators and labels, and the weighted sums for the centroid
    /// update (harmonic memberships over all points or over each point's own cluster, see
    /// [`HarmonicSum`]; or hard means), in one deterministic chunked pass.
    pub(crate) fn measure(&self, harmonic: bool) -> (f64, Vec<f64>, Vec<f64>) {
        let (l, dim) = (self.l, self.dim);
        let own_cluster = self.p.harmonic_sum == HarmonicSum::Cluster;
        let n = self.labels.len();
        let two_lambda = if self.counts.is_some() { 2.0 * self.p.lambda } else { 0.0 };
        let partials: Vec<(f64, Vec<f64>, Vec<f64>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let range = c * CHUNK..((c + 1) * CHUNK).min(n);
                if harmonic && self.scalar {
                    return self.harmonic_scalar(range, two_lambda, own_cluster);
                }
                let mut e = 0.0;
                let mut sums = vec![0.0; l * dim];
                let mut mass = vec![0.0; l];
                let mut d = vec![0.0; l];
                let mut u = vec![0.0; l];
                for i in range {
                    let w = self.points.weight(i);
                    let x = self.points.point(i);
                    if harmonic {
                        self.distances(i, two_lambda, &mut d);
                        let s = harmonic_terms(&d, &mut u);
                        e += w * l as f64 / s;
                        if own_cluster {
                            let k = self.labels[i] as usize;
                            let wk = w * u[k];
                            mass[k] += wk;
                            for j in 0..dim {
                                sums[k * dim + j] += wk * x[j];
                            }
                            continue;
                        }
                        for k in 0..l {
                            let wk = w * u[k];
                            mass[k] += wk;
                            for j in 0..dim {
                                sums[k * dim + j] += wk * x[j];
                            }
                        }
                    } else {
                        let k = self.labels[i] as usize;
                        // λ·ñ (not 2λ·ñ): the energy that the 2λñ assignment descends, see the
                        // crate docs.
                        e += w * (self.d2(i, k) + 0.5 * two_lambda * self.outside(i, k));
                        mass[k] += w;
                        for j in 0..dim {
                            sums[k * dim + j] += w * x[j];
                        }
                    }
                }
                (e, sums, mass)
            })
            .collect();
        let mut e = 0.0;
        let mut sums = vec![0.0; l * dim];
        let mut mass = vec![0.0; l];
        for (pe, ps, pm) in partials {
            e += pe;
            sums.iter_mut().zip(ps).for_each(|(a, b)| *a += b);
            mass.iter_mut().zip(pm).for_each(|(a, b)| *a += b);
        }
        (e, sums, mass)
    }

    /// [`State::measure`]'s harmonic sums for scalar features: the same arithmetic in the same
    /// order, with the per-dimension loop and its index checks gone (the HEWCVT measure of a
    /// grey image is most of an iteration).
    fn harmonic_scalar(
        &self,
        range: std::ops::Range<usize>,
        two_lambda: f64,
        own_cluster: bool,
    ) -> (f64, Vec<f64>, Vec<f64>) {
        let l = self.l;
        let lf = l as f64;
        let data = self.points.data();
        let mut e = 0.0;
        let mut sums = vec![0.0; l];
        let mut mass = vec![0.0; l];
        let mut d = vec![0.0; l];
        let mut u = vec![0.0; l];
        for i in range {
            let w = self.points.weight(i);
            let x = data[i];
            self.distances(i, two_lambda, &mut d);
            let s = harmonic_terms(&d, &mut u);
            e += w * lf / s;
            if own_cluster {
                let k = self.labels[i] as usize;
                let wk = w * u[k];
                mass[k] += wk;
                sums[k] += wk * x;
                continue;
            }
            for ((m, sk), &uk) in mass.iter_mut().zip(sums.iter_mut()).zip(&u) {
                let wk = w * uk;
                *m += wk;
                *sk += wk * x;
            }
        }
        (e, sums, mass)
    }

    /// Means of the clusters (a cluster with no mass keeps its generator).
    fn update_mean(&mut self, sums: &[f64], mass: &[f64]) {
        let dim = self.dim;
        for k in 0..self.l {
            if mass[k] > 0.0 {
                for j in 0..dim {
                    self.gens[k * dim + j] = sums[k * dim + j] / mass[k];
                }
            }
        }
    }

    /// New generators from the sums (L2) or by Powell's method on each cluster's share of the
    /// energy (L∞; the harmonic energy when `harmonic`). A cluster with no mass keeps its
    /// generator.
    pub(crate) fn update(&mut self, sums: &[f64], mass: &[f64], harmonic: bool) {
        let dim = self.dim;
        match self.p.metric {
            Metric::L2 => self.update_mean(sums, mass),
            Metric::LInf => {
                let new: Vec<Vec<f64>> = (0..self.l).into_par_iter().map(|k| self.linf_centroid(k, harmonic)).collect();
                for (k, g) in new.into_iter().enumerate() {
                    self.gens[k * dim..(k + 1) * dim].copy_from_slice(&g);
                }
            }
        }
    }

    /// Minimises cluster k's share of the energy over c_k with the other generators fixed.
    fn linf_centroid(&self, k: usize, harmonic: bool) -> Vec<f64> {
        let dim = self.dim;
        let start = self.gens[k * dim..(k + 1) * dim].to_vec();
        let n = self.labels.len();
        let two_lambda = if self.counts.is_some() { 2.0 * self.p.lambda } else { 0.0 };
        let members: Vec<usize> = (0..n).filter(|&i| self.labels[i] as usize == k).collect();
        let own_cluster = self.p.harmonic_sum == HarmonicSum::Cluster;
        if (!harmonic || own_cluster) && members.is_empty() {
            return start;
        }
        // Scale of the search: the spread of the cluster's points (or of all points).
        let pool: &[usize] = &members;
        let spread = (0..dim)
            .map(|j| {
                let it = || -> Box<dyn Iterator<Item = f64>> {
                    if pool.is_empty() {
                        Box::new((0..n).map(move |i| self.points.point(i)[j]))
                    } else {
                        Box::new(pool.iter().map(move |&i| self.points.point(i)[j]))
                    }
                };
                let (lo, hi) = it().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
                (hi - lo).max(1e-12)
            })
            .fold(0.0, f64::max);
        // The harmonic energy as a function of c_k changes only through D_k: the other
        // clusters' Σ_{l≠k} 1/D_l and cluster k's edge term are fixed during the search, so
        // they are summed once (a point with some D_l = 0, l ≠ k, contributes nothing).
        let over: Vec<usize> = if !harmonic || own_cluster { members.clone() } else { (0..n).collect() };
        let fixed: Vec<(f64, f64)> = if harmonic {
            over.iter()
                .map(|&i| {
                    let mut s = 0.0;
                    for l in (0..self.l).filter(|&l| l != k) {
                        let dl = self.d2(i, l) + two_lambda * self.outside(i, l);
                        if dl <= 0.0 {
                            return (f64::NAN, 0.0);
                        }
                        s += 1.0 / dl;
                    }
                    (s, two_lambda * self.outside(i, k))
                })
                .collect()
        } else {
            Vec::new()
        };
        let f = |c: &[f64]| -> f64 {
            if harmonic {
                // E_H(c_k) = Σ_i w_i L / (Σ_{l≠k} 1/D_l + 1/D_k(c)), over all points or
                // (HarmonicSum::Cluster) over cluster k's members.
                let mut e = 0.0;
                for (&i, &(rest, edge)) in over.iter().zip(&fixed) {
                    if rest.is_nan() {
                        continue;
                    }
                    let dk = metric_sq_dist(self.points, Metric::LInf, i, c) + edge;
                    if dk > 0.0 {
                        e += self.points.weight(i) * self.l as f64 / (rest + 1.0 / dk);
                    }
                }
                e
            } else {
                over.iter().map(|&i| self.points.weight(i) * metric_sq_dist(self.points, Metric::LInf, i, c)).sum()
            }
        };
        powell(
            f,
            &start,
            &PowellParams { step: 0.25 * spread, tolerance: 1e-10 * spread.max(1.0), max_iterations: 200 },
        )
    }
}

/// Runs a CVT of `points` with spatial neighbourhood `nbhd` (use [`Neighbourhood::None`] for
/// a pure feature-space CVT).
pub fn run(
    points: &Points,
    nbhd: &Neighbourhood,
    p: &CvtParams,
    observer: &dyn Observer,
) -> Result<CvtOutput, CvtError> {
    run_inner(points, nbhd, p, None, observer)
}

/// [`run`] with clusters that may not touch ([`Exclusion`]: the polycube rule of thesis
/// 4.1–4.2). Every assignment after the first (plain nearest-generator) one respects it.
pub fn run_excluding(
    points: &Points,
    nbhd: &Neighbourhood,
    p: &CvtParams,
    exclusion: &Exclusion,
    observer: &dyn Observer,
) -> Result<CvtOutput, CvtError> {
    run_inner(points, nbhd, p, Some(exclusion), observer)
}

fn run_inner(
    points: &Points,
    nbhd: &Neighbourhood,
    p: &CvtParams,
    exclusion: Option<&Exclusion>,
    observer: &dyn Observer,
) -> Result<CvtOutput, CvtError> {
    // The whole run on a pool thread: an iteration makes one parallel call per colour class
    // (25 for a disk of radius 4), and each call from outside the pool is a round trip
    // through its injector and a sleeping thread; from inside, it is a local fork-join.
    rayon::scope(|_| run_in_pool(points, nbhd, p, exclusion, observer))
}

fn run_in_pool(
    points: &Points,
    nbhd: &Neighbourhood,
    p: &CvtParams,
    exclusion: Option<&Exclusion>,
    observer: &dyn Observer,
) -> Result<CvtOutput, CvtError> {
    let n = points.len();
    let l = p.clusters;
    if l == 0 {
        return Err(invalid("clusters", "at least one cluster is needed"));
    }
    if l > n {
        return Err(CvtError::TooManyClusters { clusters: l, distinct: n });
    }
    if l > u16::MAX as usize {
        return Err(invalid("clusters", format!("{l} clusters is more than the engine supports (65535)")));
    }
    if !(p.lambda >= 0.0) || !p.lambda.is_finite() {
        return Err(invalid("lambda", format!("λ must be a finite number ≥ 0, got {}", p.lambda)));
    }
    if !(p.epsilon > 0.0) {
        return Err(invalid("epsilon", format!("ε must be > 0, got {}", p.epsilon)));
    }
    if p.max_iterations == 0 {
        return Err(invalid("max_iterations", "at least one iteration is needed"));
    }
    if p.lambda_stages == 0 {
        return Err(invalid("lambda_stages", "at least one stage (1: straight to λ) is needed"));
    }
    if let Some(m) = nbhd.num_points().filter(|&m| m != n) {
        return Err(CvtError::SizeMismatch { what: "neighbourhood points", expected: n, got: m });
    }
    if let Some(ex) = exclusion {
        ex.check(n, l)?;
    }
    let dim = points.dim();
    let gens = initial_generators(points, l, &p.init)?;
    let scalar = dim == 1 && points.dim_weights().is_none() && p.metric == Metric::L2;
    let warm_params = CvtParams { harmonic_sum: HarmonicSum::All, ..p.clone() };
    let k = p.lambda_stages;
    let stage_params: Vec<CvtParams> =
        (1..k).map(|s| CvtParams { lambda: p.lambda * s as f64 / k as f64, ..p.clone() }).collect();
    let mut st = State {
        points,
        nbhd,
        p,
        l,
        dim,
        labels: vec![0; n],
        gens,
        counts: None,
        scalar,
        exclusion,
        partner: vec![NO_PARTNER; l],
        excluding: false,
    };
    // Initial labels: nearest generator in feature space alone; the edge term needs labels.
    let changes0 = st.assign(&[]);
    let edge = p.model != Model::Classic && p.lambda > 0.0 && !matches!(nbhd, Neighbourhood::None);
    let mut warmup_iterations = 0;
    if edge && p.warm_start {
        // The model at λ = 0 first (crate::warmup says how, and why each step is there).
        let (gens, iterations) = warm_up(points, &warm_params, std::mem::take(&mut st.gens));
        st.gens = gens;
        warmup_iterations = iterations;
        st.assign(&[]);
    }
    if edge {
        st.counts = Some(LabelCounts::new(nbhd, &st.labels, l));
    }
    let classes = match exclusion {
        Some(ex) => union_colouring(nbhd, &ex.contacts, n),
        None if edge => nbhd.colouring(n),
        None => Vec::new(),
    };
    st.excluding = exclusion.is_some();
    let mut stage_iterations = 0;
    if edge && p.warm_start {
        // The continuation in λ goes on in steps (CvtParams::lambda_stages).
        for sp in &stage_params {
            st.p = sp;
            stage_iterations += iterate(&mut st, &classes, exclusion, None, &Silent).0.len();
        }
        st.p = p;
    }
    let first = (!edge && exclusion.is_none()).then_some(changes0);
    let (energy, changes, converged) = iterate(&mut st, &classes, exclusion, first, observer);
    let iterations = energy.len();
    Ok(CvtOutput {
        labels: st.labels,
        generators: st.gens,
        dim,
        energy,
        changes,
        iterations,
        converged,
        warmup_iterations,
        stage_iterations,
    })
}

/// Iterations at `st.p` until the relative change of the energy is below ε or the cap:
/// the energy and the points changed per iteration, and whether ε was met. `first` is the
/// change count of an assignment already made (the plain model's initial one): iteration 0
/// then does not assign again.
fn iterate(
    st: &mut State,
    classes: &[Vec<u32>],
    exclusion: Option<&Exclusion>,
    first: Option<usize>,
    observer: &dyn Observer,
) -> (Vec<f64>, Vec<usize>, bool) {
    let p = st.p;
    let harmonic = p.model == Model::Harmonic;
    let (dim, l) = (st.dim, st.l);
    let mut energy = Vec::new();
    let mut changes = Vec::new();
    for t in 0..p.max_iterations {
        if let Some(ex) = exclusion {
            st.partner = ex.partners_for(&st.gens, dim, l);
        }
        let c = match first {
            Some(c) if t == 0 => c,
            _ => st.assign(classes),
        };
        let (e, sums, mass) = st.measure(harmonic);
        st.update(&sums, &mass, harmonic);
        observer.iteration(t, e, c);
        let prev = energy.last().copied();
        energy.push(e);
        changes.push(c);
        if let Some(prev) = prev {
            let rel = if prev != 0.0 { ((prev - e) / prev).abs() } else { (prev - e).abs() };
            if rel < p.epsilon {
                return (energy, changes, true);
            }
        }
    }
    (energy, changes, false)
}
