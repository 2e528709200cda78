//! `cvtmesh segment-mesh INPUT --modes 1-3 --clusters L --norm l2|linf --output SEG.ply`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use cvt_core::Metric;
use geometry::io::{self, Colours};
use mesh_seg::{EigenInit, EigenSegParams, EigenSegmentation, FeatureScale, segment_eigen};
use serde::Serialize;
use subdiv_iga::assemble::AssemblyParams;
use subdiv_iga::sparse_eigen::EigenParams;
use subdiv_iga::spectrum::{Fit, SpectrumParams, spectrum};

use super::eigen::{FitArg, OperatorArg, PhiArg};
use crate::outcome::input;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum NormArg {
    /// Euclidean distance in mode space, centroid update (5.7).
    L2,
    /// Largest coordinate difference (6.14), centroids by Powell's method on (6.15).
    Linf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InitArg {
    /// k-means++ seeding.
    Kmeanspp,
    /// L distinct random vertices.
    Random,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Closed manifold triangle surface (.off .obj .ply .stl).
    pub input: PathBuf,
    /// Modes spanning the feature space, counted from the first non-constant one: `1-3`, `2`
    /// or `1,3,5`.
    #[arg(long, value_parser = parse_modes, default_value = "1-3")]
    pub modes: Modes,
    /// Clusters L.
    #[arg(long, default_value_t = 6)]
    pub clusters: usize,
    /// Norm of the feature space.
    #[arg(long, value_enum, default_value_t = NormArg::L2)]
    pub norm: NormArg,
    /// Weight η of the boundary term (5.5)/(6.14).
    #[arg(long, default_value_t = 0.1)]
    pub eta: f64,
    /// Vertex ring ω of the boundary term.
    #[arg(long, default_value_t = 2)]
    pub omega: usize,
    /// Seed of the initial generators (the same for both norms).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Initial generators: k-means++ (spread-out vertices) or L random vertices (the thesis).
    #[arg(long, value_enum, default_value_t = InitArg::Kmeanspp)]
    pub init: InitArg,
    /// Operator whose modes are used.
    #[arg(long, value_enum, default_value_t = OperatorArg::Slo)]
    pub operator: OperatorArg,
    /// The SLO's weight Φ.
    #[arg(long, value_enum, default_value_t = PhiArg::One)]
    pub phi: PhiArg,
    /// Regularisation of Φ = 1 on flat parts (see `cvtmesh eigen --help`).
    #[arg(long, default_value_t = 0.1)]
    pub epsilon: f64,
    /// Control mesh of the limit surface.
    #[arg(long, value_enum, default_value_t = FitArg::Limit)]
    pub fit: FitArg,
    /// Use the raw mode values (the thesis) instead of scaling them by their largest range.
    #[arg(long)]
    pub raw: bool,
    /// Count vertices instead of weighing them by area.
    #[arg(long)]
    pub count_weighted: bool,
    /// Run the clustering without the boundary term to convergence first (Lloyd then
    /// harmonic k-means under L2, harmonic k-means under L∞).
    #[arg(long)]
    pub warm_start: bool,
    /// Segmentation out: faces coloured by cluster (.ply with per-vertex `cluster` and the
    /// modes, or .obj/.off).
    #[arg(long)]
    pub output: PathBuf,
    /// Feature lines out: the cluster boundaries as OBJ polylines.
    #[arg(long)]
    pub features: Option<PathBuf>,
    /// A picture out (.png): the segmentation from the front and the back.
    #[arg(long)]
    pub render: Option<PathBuf>,
}

/// Chosen modes, 1-based from the first non-constant one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Modes(pub Vec<usize>);

fn parse_modes(s: &str) -> Result<Modes, String> {
    let mut out = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        let num = |x: &str| x.trim().parse::<usize>().map_err(|_| format!("'{x}' is not a mode number"));
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (num(a)?, num(b)?);
                if a > b {
                    return Err(format!("range {part} is empty"));
                }
                out.extend(a..=b);
            }
            None => out.push(num(part)?),
        }
    }
    if out.contains(&0) {
        return Err("mode 0 is the constant function; modes count from 1".into());
    }
    out.sort_unstable();
    out.dedup();
    if out.is_empty() || out.len() > 64 {
        return Err("choose between 1 and 64 modes".into());
    }
    Ok(Modes(out))
}

#[derive(Serialize)]
struct Report<'a> {
    operator: OperatorArg,
    modes: &'a [usize],
    /// Eigenvalues of the chosen modes.
    eigenvalues: Vec<f64>,
    certified: bool,
    norm: NormArg,
    clusters: usize,
    eta: f64,
    omega: usize,
    seed: u64,
    init: InitArg,
    vertices: usize,
    #[serde(flatten)]
    segmentation: &'a EigenSegmentation,
    spectrum_seconds: f64,
    segmentation_seconds: f64,
    seconds: f64,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    let t0 = Instant::now();
    super::require_file(&a.input)?;
    let ext = io::extension(&a.output);
    if !["ply", "obj", "off"].contains(&ext.as_str()) {
        return Err(input(format!("--output {}: use .ply, .obj or .off", a.output.display())));
    }
    if let Some(f) = &a.features
        && io::extension(f) != "obj"
    {
        return Err(input(format!("--features {}: use .obj", f.display())));
    }
    if let Some(f) = &a.render
        && io::extension(f) != "png"
    {
        return Err(input(format!("--render {}: use .png", f.display())));
    }
    if a.clusters < 2 {
        return Err(input(format!("--clusters {}: at least 2", a.clusters)));
    }
    if !(a.epsilon > 0.0 && a.epsilon.is_finite()) {
        return Err(input(format!("--epsilon {}: must be positive", a.epsilon)));
    }
    let name = a.input.display().to_string();
    let mesh = io::read_mesh(&a.input).with_context(|| format!("reading {name}"))?;
    let operator = a.operator.with(a.phi, a.epsilon);
    let highest = a.modes.0.last().copied().unwrap_or(1);
    let sp = SpectrumParams {
        operator,
        fit: match a.fit {
            FitArg::Limit => Fit::Limit,
            FitArg::Control => Fit::Control,
        },
        assembly: AssemblyParams::default(),
        eigen: EigenParams { modes: highest + 1, ..Default::default() },
    };
    let s = spectrum(&mesh, &sp).with_context(|| format!("the {} modes of {name}", a.operator.name()))?;
    if !s.certified {
        return Err(anyhow::anyhow!("the eigensolver could not certify the {} modes of {name}", highest + 1));
    }
    let spectrum_seconds = t0.elapsed().as_secs_f64();
    let chosen: Vec<Vec<f64>> = a.modes.0.iter().map(|&m| s.at_vertices[m].clone()).collect();
    let p = EigenSegParams {
        clusters: a.clusters,
        eta: a.eta,
        omega: a.omega,
        metric: match a.norm {
            NormArg::L2 => Metric::L2,
            NormArg::Linf => Metric::LInf,
        },
        seed: a.seed,
        init: match a.init {
            InitArg::Kmeanspp => EigenInit::KMeansPlusPlus,
            InitArg::Random => EigenInit::Random,
        },
        scale: if a.raw { FeatureScale::Raw } else { FeatureScale::Range },
        area_weighted: !a.count_weighted,
        warm_start: a.warm_start,
        ..Default::default()
    };
    let t1 = Instant::now();
    let seg = segment_eigen(&mesh, &chosen, &p).with_context(|| format!("segmenting {name}"))?;
    let segmentation_seconds = t1.elapsed().as_secs_f64();
    let face_colours: Vec<[u8; 3]> = seg.face_labels.iter().map(|&l| image_seg::render::label_colour(l)).collect();
    if let Some(f) = &a.render {
        super::render_views(f, &mesh, &face_colours)?;
    }
    let colours = Colours::PerFace(face_colours);
    if ext == "ply" {
        let mut scalars = vec![("cluster".to_string(), seg.vertex_labels.iter().map(|&l| f64::from(l)).collect())];
        scalars.extend(a.modes.0.iter().zip(&chosen).map(|(m, v)| (format!("mode_{m}"), v.clone())));
        io::write_ply_with_scalars(&a.output, &mesh, &colours, &scalars)
    } else {
        io::write_mesh_coloured(&a.output, &mesh, &colours)
    }
    .with_context(|| format!("writing {}", a.output.display()))?;
    if let Some(f) = &a.features {
        io::obj::write_polylines(f, &mesh.positions, &seg.features.lines)
            .with_context(|| format!("writing {}", f.display()))?;
    }
    ctx.say(format!(
        "{name}: {} clusters in modes {:?} ({:?}), {} iterations (converged {}), {} regions, {} feature edges in {} lines, {:.2} s",
        a.clusters,
        a.modes.0,
        a.norm,
        seg.iterations,
        seg.converged,
        seg.regions,
        seg.feature_edges,
        seg.feature_lines,
        t0.elapsed().as_secs_f64()
    ));
    super::to_report(&Report {
        operator: a.operator,
        modes: &a.modes.0,
        eigenvalues: a.modes.0.iter().map(|&m| s.eigenvalues[m]).collect(),
        certified: s.certified,
        norm: a.norm,
        clusters: a.clusters,
        eta: a.eta,
        omega: a.omega,
        seed: a.seed,
        init: a.init,
        vertices: mesh.num_vertices(),
        segmentation: &seg,
        spectrum_seconds,
        segmentation_seconds,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
