//! `cvtmesh segment INPUT --clusters L --method … --output LABELS`

use std::path::PathBuf;

use anyhow::{Context, Result};
use image_seg::{Method, SegParams, Shape, evaluate, segment, segment_runs};
use serde::Serialize;

use super::labels_io::{read_input, read_labels, write_labels};
use crate::outcome::input;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Image (.png .jpg .tif; grey or colour) or volume (.nii[.gz] .mha .mhd .inr[.gz]).
    pub input: PathBuf,
    /// Number of clusters L.
    #[arg(long, short = 'L')]
    pub clusters: usize,
    #[command(flatten)]
    pub seg: SegOptions,
    /// Run this many seeds; report SCV (3.14) and keep the lowest-energy result.
    #[arg(long, default_value_t = 1)]
    pub runs: usize,
    /// A truth labelling: report SA, BR, BP, BF and Dice (per run with --runs).
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Labels out: .png (2D, 16-bit ids) or a volume format.
    #[arg(long, short)]
    pub output: PathBuf,
    /// The input with label colours and boundaries (2D only).
    #[arg(long)]
    pub overlay: Option<PathBuf>,
}

/// The segmentation options shared by `segment` and `tetmesh --segment`.
#[derive(Debug, clap::Args)]
pub struct SegOptions {
    /// kmeans | cvt | ewcvt | hewcvt.
    #[arg(long, value_enum, default_value = "hewcvt")]
    pub method: MethodArg,
    /// Edge weight λ (features scaled to [0, 1]).
    #[arg(long, default_value_t = 0.1, allow_negative_numbers = true)]
    pub lambda: f64,
    /// Neighbourhood radius ω (default 4 for images, 3 for volumes, as in the thesis).
    #[arg(long)]
    pub omega: Option<usize>,
    /// Neighbourhood shape: disk (sphere in 3D) or square (cube).
    #[arg(long, value_enum, default_value = "disk")]
    pub shape: ShapeArg,
    /// Initialisation: kmeans++ (greedy k-means++) or random (L random pixel values, the
    /// thesis' protocol). The kmeans method always uses kmeans++.
    #[arg(long, value_enum, default_value = "kmeans++")]
    pub init: InitArg,
    /// Seed of the random initialisation (runs use seed, seed+1, …).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Merge connected segments smaller than this many pixels/voxels (7.1 step 4).
    #[arg(long, default_value_t = 0)]
    pub min_segment: usize,
    /// Start the edge-weighted iterations from the random generators' Voronoi cells, as the
    /// thesis does, instead of from the converged λ = 0 clustering (Lloyd for EWCVT, Lloyd
    /// then harmonic k-means for HEWCVT, with a merge–split check).
    #[arg(long)]
    pub no_warm_start: bool,
    /// HEWCVT: the points each generator's harmonic update (3.8) sums over: cluster (its own
    /// edge-weighted Voronoi cluster, as the thesis' algorithm step 2 reads; the default: the
    /// more accurate on the MRI phantom, docs/segmentation.md) or all (K-harmonic means, the
    /// stationarity condition of (3.6)). The warm start ends in harmonic k-means for both.
    #[arg(long, value_enum, default_value = "cluster")]
    pub harmonic_sum: HarmonicSumArg,
    /// With the warm start: reach λ in this many stages (λ/k, 2λ/k, …, λ), each to the
    /// stopping rule; 1 (the default) goes straight to λ (docs/segmentation.md: four stages
    /// help on some MRI data and hurt on others).
    #[arg(long, default_value_t = 1)]
    pub lambda_stages: usize,
    /// Iteration cap.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: usize,
    /// Stopping tolerance on the relative energy change.
    #[arg(long, default_value_t = 1e-4)]
    pub epsilon: f64,
}

impl SegOptions {
    /// The library parameters for `clusters` clusters; ω defaults by dimension.
    pub fn params(&self, clusters: usize, volume: bool) -> SegParams {
        SegParams {
            clusters,
            method: match self.method {
                MethodArg::Kmeans => Method::KMeans,
                MethodArg::Cvt => Method::Cvt,
                MethodArg::Ewcvt => Method::Ewcvt,
                MethodArg::Hewcvt => Method::Hewcvt,
            },
            lambda: self.lambda,
            omega: self.omega.unwrap_or(if volume { 3 } else { 4 }),
            shape: match self.shape {
                ShapeArg::Disk => Shape::Disk,
                ShapeArg::Square => Shape::Square,
            },
            init: match self.init {
                InitArg::KmeansPp => image_seg::InitKind::KMeansPlusPlus,
                InitArg::Random => image_seg::InitKind::Random,
            },
            seed: self.seed,
            epsilon: self.epsilon,
            max_iterations: self.max_iterations,
            min_segment: self.min_segment,
            warm_start: !self.no_warm_start,
            harmonic_sum: self.harmonic_sum.into(),
            lambda_stages: self.lambda_stages,
        }
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    Kmeans,
    Cvt,
    Ewcvt,
    Hewcvt,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum HarmonicSumArg {
    All,
    Cluster,
}

impl From<HarmonicSumArg> for cvt_core::HarmonicSum {
    fn from(a: HarmonicSumArg) -> Self {
        match a {
            HarmonicSumArg::All => cvt_core::HarmonicSum::All,
            HarmonicSumArg::Cluster => cvt_core::HarmonicSum::Cluster,
        }
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum InitArg {
    #[value(name = "kmeans++")]
    KmeansPp,
    Random,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ShapeArg {
    Disk,
    Square,
}

#[derive(Serialize)]
struct RunsReport {
    scv: f64,
    energies: Vec<f64>,
    best_seed: u64,
    /// SA of every run, in seed order (with --truth).
    run_sa: Option<Vec<f64>>,
    sa_mean: Option<f64>,
    sa_min: Option<f64>,
    dice_mean: Option<Vec<f64>>,
}

#[derive(Serialize)]
struct Report {
    method: Method,
    clusters: usize,
    lambda: f64,
    omega: usize,
    shape: Shape,
    init: image_seg::InitKind,
    warm_start: bool,
    harmonic_sum: image_seg::HarmonicSum,
    lambda_stages: usize,
    dims: [usize; 3],
    iterations: usize,
    warmup_iterations: usize,
    stage_iterations: usize,
    converged: bool,
    energy: Vec<f64>,
    generators: Vec<Vec<f64>>,
    generators_intensity: Option<Vec<f64>>,
    merged_segments: usize,
    seed: u64,
    seconds: f64,
    #[serde(flatten)]
    runs: Option<RunsReport>,
    #[serde(flatten)]
    metrics: Option<image_seg::SegMetrics>,
    output: String,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    if a.runs == 0 {
        return Err(input("--runs must be at least 1"));
    }
    let inp = read_input(&a.input)?;
    let p = a.seg.params(a.clusters, inp.dims[2] > 1);
    let omega = p.omega;
    let truth = match &a.truth {
        Some(t) => {
            super::require_file(t)?;
            let (labels, dims) = read_labels(t)?;
            if dims != inp.dims {
                return Err(input(format!("truth {} is {:?} but the input is {:?}", t.display(), dims, inp.dims)));
            }
            Some(labels)
        }
        None => None,
    };
    let name = a.input.display().to_string();
    let (seg, runs) = if a.runs > 1 {
        let m = segment_runs(&inp.features, inp.dim, inp.dims, &p, a.runs, truth.as_deref().map(|t| (t, 2)))
            .with_context(|| format!("segmenting {name}"))?;
        let sas: Vec<f64> = m.runs.iter().filter_map(|r| r.metrics.as_ref().map(|x| x.sa)).collect();
        let dice_mean = m.runs.first().and_then(|r| r.metrics.as_ref()).map(|first| {
            (0..first.dice.len())
                .map(|c| {
                    m.runs.iter().filter_map(|r| r.metrics.as_ref().map(|x| x.dice[c])).sum::<f64>()
                        / m.runs.len() as f64
                })
                .collect()
        });
        let rr = RunsReport {
            scv: m.scv,
            energies: m.energies.clone(),
            best_seed: m.best.seed,
            sa_mean: (!sas.is_empty()).then(|| sas.iter().sum::<f64>() / sas.len() as f64),
            run_sa: (!sas.is_empty()).then(|| sas.clone()),
            sa_min: sas.iter().copied().reduce(f64::min),
            dice_mean,
        };
        (m.best, Some(rr))
    } else {
        (
            segment(&inp.features, inp.dim, inp.dims, &p, &cvt_core::Silent)
                .with_context(|| format!("segmenting {name}"))?,
            None,
        )
    };
    let metrics = truth.as_deref().map(|t| evaluate(&seg.labels, t, inp.dims, 2)).transpose()?;
    write_labels(&a.output, &seg.labels, inp.dims, inp.spacing, inp.origin)?;
    if let Some(path) = &a.overlay {
        let base = inp.rgb.as_ref().ok_or_else(|| input("--overlay is for 2D images"))?;
        let img = image_seg::render::overlay(base, &seg.labels);
        geometry::io::image::write_png_rgb8(path, &img).with_context(|| format!("writing {}", path.display()))?;
    }
    ctx.say(format!(
        "{name}: {:?} L={} λ={} ω={omega}: {} iterations (converged {}), energy {:.6e}, {:.2}s",
        p.method,
        p.clusters,
        p.lambda,
        seg.iterations,
        seg.converged,
        seg.energy.last().copied().unwrap_or(f64::NAN),
        seg.seconds
    ));
    if let Some(r) = &runs {
        ctx.say(format!("  {} runs: SCV {:.3}%, best seed {}", a.runs, r.scv, r.best_seed));
    }
    if let Some(m) = &metrics {
        ctx.say(format!("  SA {:.4}, BR {:.4}, BP {:.4}, BF {:.4}, Dice {:?}", m.sa, m.br, m.bp, m.bf, m.dice));
    }
    let generators_intensity = inp.range.map(|(lo, hi)| seg.generators.iter().map(|g| lo + g[0] * (hi - lo)).collect());
    let report = Report {
        method: seg.method,
        clusters: seg.clusters,
        lambda: p.lambda,
        omega,
        shape: p.shape,
        init: p.init,
        warm_start: p.warm_start,
        harmonic_sum: p.harmonic_sum,
        lambda_stages: p.lambda_stages,
        dims: seg.dims,
        iterations: seg.iterations,
        warmup_iterations: seg.warmup_iterations,
        stage_iterations: seg.stage_iterations,
        converged: seg.converged,
        energy: seg.energy.clone(),
        generators: seg.generators.clone(),
        generators_intensity,
        merged_segments: seg.merged_segments,
        seed: seg.seed,
        seconds: seg.seconds,
        runs,
        metrics,
        output: a.output.display().to_string(),
    };
    super::to_report(&report)
}
