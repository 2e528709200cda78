//! Segmentation of a 2D image or 3D volume by k-means, CVT, EWCVT or HEWCVT on cvt-core.

use std::time::Instant;

use cvt_core::{
    CvtParams, HarmonicSum, Init, Model, Neighbourhood, Observer, Points, StencilShape, run, run_seeds, scv,
};
use serde::{Deserialize, Serialize};

use crate::error::SegError;
use crate::merge::merge_small_segments;
use crate::metrics::{SegMetrics, evaluate};
use rayon::prelude::*;

/// The clustering method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Lloyd's k-means from k-means++ seeds (the usual baseline).
    KMeans,
    /// Classic CVT (3.2)–(3.3): Lloyd from the chosen initialisation (random pixels in the
    /// thesis' protocol).
    Cvt,
    /// Edge-weighted CVT (3.5).
    Ewcvt,
    /// Harmonic edge-weighted CVT (3.6)–(3.8).
    Hewcvt,
}

/// How the generators start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InitKind {
    /// L distinct random pixel values: the thesis' protocol.
    Random,
    /// Greedy k-means++ seeding.
    #[serde(rename = "kmeans++")]
    KMeansPlusPlus,
}

/// Shape of the ω-neighbourhood.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// 2D: square of half-width ω; 3D: cube.
    Square,
    /// 2D: disk of radius ω; 3D: sphere (the thesis' ω-ring, 7.1).
    Disk,
}

/// Segmentation parameters with the thesis' defaults (ω = 4 in 2D per Table 3.1; 7.1 uses
/// ω = 3 for volumes: pass it; λ = 0.1 as for the brain slice).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegParams {
    /// Number of clusters L.
    pub clusters: usize,
    /// Method.
    pub method: Method,
    /// Edge weight λ (EWCVT, HEWCVT), on features scaled to [0, 1].
    pub lambda: f64,
    /// Neighbourhood radius ω.
    pub omega: usize,
    /// Neighbourhood shape.
    pub shape: Shape,
    /// Initialisation (k-means++ by default; `Random` is the thesis' protocol). The `KMeans`
    /// method always uses k-means++.
    pub init: InitKind,
    /// Seed of the initialisation.
    pub seed: u64,
    /// ε of the stopping rule.
    pub epsilon: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Connected segments (face-connected) smaller than this many pixels/voxels are merged into
    /// the neighbouring segment with the longest shared boundary (7.1 step 4); 0 = off.
    pub min_segment: usize,
    /// Start EWCVT/HEWCVT from the converged λ = 0 clustering of the same seed: Lloyd, or
    /// Lloyd then harmonic k-means, with a merge–split check of the basin (see
    /// `cvt_core::CvtParams::warm_start`).
    pub warm_start: bool,
    /// HEWCVT: whether each generator's harmonic update (3.8) sums over its own edge-weighted
    /// Voronoi cluster (the default: the more accurate reading on the MRI phantom, slices and
    /// volumes, docs/segmentation.md) or over all pixels (`cvt_core::HarmonicSum`).
    #[serde(default = "cluster_sum")]
    pub harmonic_sum: HarmonicSum,
    /// With the warm start: reach λ in this many stages (`cvt_core::CvtParams::lambda_stages`;
    /// default 1, straight to λ: four stages raise SA on the MRI slices and two phantom volumes
    /// but lower it on the two others, docs/segmentation.md).
    #[serde(default = "one")]
    pub lambda_stages: usize,
}

fn cluster_sum() -> HarmonicSum {
    HarmonicSum::Cluster
}

fn one() -> usize {
    1
}

impl Default for SegParams {
    fn default() -> Self {
        SegParams {
            clusters: 2,
            method: Method::Hewcvt,
            lambda: 0.1,
            omega: 4,
            shape: Shape::Disk,
            init: InitKind::KMeansPlusPlus,
            seed: 0,
            epsilon: 1e-4,
            max_iterations: 100,
            min_segment: 0,
            warm_start: true,
            harmonic_sum: cluster_sum(),
            lambda_stages: one(),
        }
    }
}

/// A segmentation.
#[derive(Debug, Clone, Serialize)]
pub struct Segmentation {
    /// Method used.
    pub method: Method,
    /// Clusters.
    pub clusters: usize,
    /// Grid size `[nx, ny, nz]` (`nz = 1` for images).
    pub dims: [usize; 3],
    /// Label of every pixel/voxel, x fastest. Clusters are numbered by increasing generator
    /// intensity (the first feature: grey value or L), so label 0 is the darkest.
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// Generators in feature units (normalised intensity, or Lab/100), `clusters × dim`.
    pub generators: Vec<Vec<f64>>,
    /// Energy per iteration.
    pub energy: Vec<f64>,
    /// Iterations.
    pub iterations: usize,
    /// Converged before the cap.
    pub converged: bool,
    /// Iterations of the λ = 0 warm-up (on the distinct values of a grey image, so cheap).
    pub warmup_iterations: usize,
    /// Edge-weighted iterations of the λ stages before the last (`lambda_stages` > 1).
    pub stage_iterations: usize,
    /// Segments merged by the small-segment step.
    pub merged_segments: usize,
    /// Seed of this run.
    pub seed: u64,
    /// Wall-clock seconds of the run.
    pub seconds: f64,
}

/// One of several runs.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Seed.
    pub seed: u64,
    /// Final energy.
    pub energy: f64,
    /// Iterations.
    pub iterations: usize,
    /// Edge-weighted iterations of the λ stages before the last.
    pub stage_iterations: usize,
    /// Converged before the cap.
    pub converged: bool,
    /// Metrics against the truth, when one was given.
    pub metrics: Option<SegMetrics>,
}

/// Several runs from different seeds.
#[derive(Debug, Clone, Serialize)]
pub struct MultiRun {
    /// The run with the lowest final energy (first on ties).
    pub best: Segmentation,
    /// Final energy of every run, in seed order.
    pub energies: Vec<f64>,
    /// SCV (3.14) of those energies, in percent.
    pub scv: f64,
    /// Every run, in seed order.
    pub runs: Vec<RunSummary>,
}

fn problem<'a>(
    features: &'a [f64],
    dim: usize,
    dims: [usize; 3],
    p: &SegParams,
) -> Result<(Points<'a>, Neighbourhood, CvtParams), SegError> {
    let n: usize = dims.iter().product();
    if n == 0 {
        return Err(SegError::Empty);
    }
    if features.len() != n * dim {
        return Err(SegError::SizeMismatch { what: "features", expected: vec![n * dim], got: vec![features.len()] });
    }
    let points = Points::new(features, dim)?;
    let three_d = dims[2] > 1;
    let shape = match (p.shape, three_d) {
        (Shape::Square, false) => StencilShape::Square,
        (Shape::Disk, false) => StencilShape::Disk,
        (Shape::Square, true) => StencilShape::Cube,
        (Shape::Disk, true) => StencilShape::Sphere,
    };
    let edge = matches!(p.method, Method::Ewcvt | Method::Hewcvt);
    let nbhd = if edge {
        if p.omega == 0 {
            return Err(SegError::InvalidParameter { name: "omega", message: "ω must be at least 1".into() });
        }
        Neighbourhood::grid(dims, shape, p.omega)?
    } else {
        Neighbourhood::None
    };
    let init = match (p.method, p.init) {
        (Method::KMeans, _) | (_, InitKind::KMeansPlusPlus) => Init::KMeansPlusPlus { seed: p.seed },
        (_, InitKind::Random) => Init::Random { seed: p.seed },
    };
    let model = match p.method {
        Method::KMeans | Method::Cvt => Model::Classic,
        Method::Ewcvt => Model::EdgeWeighted,
        Method::Hewcvt => Model::Harmonic,
    };
    let cvt = CvtParams {
        clusters: p.clusters,
        model,
        lambda: if edge { p.lambda } else { 0.0 },
        metric: cvt_core::Metric::L2,
        init,
        epsilon: p.epsilon,
        max_iterations: p.max_iterations,
        warm_start: p.warm_start,
        harmonic_sum: p.harmonic_sum,
        lambda_stages: p.lambda_stages,
    };
    if !(p.lambda >= 0.0) || !p.lambda.is_finite() {
        return Err(SegError::InvalidParameter {
            name: "lambda", message: format!("λ must be ≥ 0, got {}", p.lambda)
        });
    }
    Ok((points, nbhd, cvt))
}

fn finish(out: cvt_core::CvtOutput, dims: [usize; 3], p: &SegParams, seed: u64, start: Instant) -> Segmentation {
    let dim = out.dim;
    // Canonical numbering: by increasing first feature of the generator.
    let mut order: Vec<usize> = (0..p.clusters).collect();
    order.sort_by(|&a, &b| out.generator(a)[0].total_cmp(&out.generator(b)[0]).then(a.cmp(&b)));
    let mut rank = vec![0u32; p.clusters];
    for (r, &k) in order.iter().enumerate() {
        rank[k] = r as u32;
    }
    let mut labels: Vec<u32> = out.labels.iter().map(|&l| rank[l as usize]).collect();
    let generators = order.iter().map(|&k| out.generators[k * dim..(k + 1) * dim].to_vec()).collect();
    let merged = if p.min_segment > 0 { merge_small_segments(&mut labels, dims, p.min_segment) } else { 0 };
    Segmentation {
        method: p.method,
        clusters: p.clusters,
        dims,
        labels,
        generators,
        energy: out.energy,
        iterations: out.iterations,
        converged: out.converged,
        warmup_iterations: out.warmup_iterations,
        stage_iterations: out.stage_iterations,
        merged_segments: merged,
        seed,
        seconds: start.elapsed().as_secs_f64(),
    }
}

/// Segments features on a grid (`dims = [nx, ny, nz]`, features `n × dim`, x fastest).
pub fn segment(
    features: &[f64],
    dim: usize,
    dims: [usize; 3],
    p: &SegParams,
    observer: &dyn Observer,
) -> Result<Segmentation, SegError> {
    let start = Instant::now();
    let (points, nbhd, cvt) = problem(features, dim, dims, p)?;
    let out = run(&points, &nbhd, &cvt, observer)?;
    Ok(finish(out, dims, p, p.seed, start))
}

/// `runs` segmentations from seeds `p.seed, p.seed + 1, …` in parallel; SCV of their final
/// energies, each run's metrics against `truth` (when given, with boundary tolerance
/// `tolerance`), and the lowest-energy run.
pub fn segment_runs(
    features: &[f64],
    dim: usize,
    dims: [usize; 3],
    p: &SegParams,
    runs: usize,
    truth: Option<(&[u32], usize)>,
) -> Result<MultiRun, SegError> {
    if runs == 0 {
        return Err(SegError::InvalidParameter { name: "runs", message: "at least one run".into() });
    }
    let start = Instant::now();
    let (points, nbhd, cvt) = problem(features, dim, dims, p)?;
    if let Some((t, _)) = truth.filter(|(t, _)| t.len() != points.len()) {
        return Err(SegError::SizeMismatch { what: "truth", expected: dims.to_vec(), got: vec![t.len()] });
    }
    let seeds: Vec<u64> = (0..runs as u64).map(|k| p.seed.wrapping_add(k)).collect();
    let outs = run_seeds(&points, &nbhd, &cvt, &seeds, &cvt_core::Silent)?;
    let segs: Vec<Segmentation> =
        outs.into_par_iter().zip(seeds.par_iter()).map(|(o, &s)| finish(o, dims, p, s, start)).collect();
    let summaries: Vec<RunSummary> = segs
        .par_iter()
        .map(|s| -> Result<RunSummary, SegError> {
            let metrics = truth.map(|(t, tol)| evaluate(&s.labels, t, dims, tol)).transpose()?;
            Ok(RunSummary {
                seed: s.seed,
                energy: s.energy.last().copied().unwrap_or(f64::NAN),
                iterations: s.iterations,
                stage_iterations: s.stage_iterations,
                converged: s.converged,
                metrics,
            })
        })
        .collect::<Result<_, _>>()?;
    let energies: Vec<f64> = summaries.iter().map(|r| r.energy).collect();
    let best_i = (0..segs.len()).min_by(|&a, &b| energies[a].total_cmp(&energies[b]).then(a.cmp(&b))).unwrap_or(0);
    let mut best = segs.into_iter().nth(best_i).ok_or(SegError::Empty)?;
    best.seconds = start.elapsed().as_secs_f64();
    Ok(MultiRun { best, scv: scv(&energies), energies, runs: summaries })
}
