//! `cvtmesh superpixels INPUT --method adaptive|uniform|slic --output LABELS.png`

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use geometry::Grid2;
use geometry::io::{self, Raster};
use serde::Serialize;
use superpixel::LabImage;
use superpixel::adaptive::{AdaptiveParams, Mode, superpixels};
use superpixel::quadtree::Criterion;
use superpixel::render;
use superpixel::slic::{SlicParams, slic};

use super::labels_io::write_labels;
use crate::outcome::input;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input image (.png .jpg .tif; grey, RGB or RGBA, 8- or 16-bit).
    pub input: PathBuf,
    /// adaptive (quadtree + density + local HEWCVT), uniform (same, uniform seeds) or slic.
    #[arg(long, value_enum, default_value_t = MethodArg::Adaptive)]
    pub method: MethodArg,
    /// Requested number of superpixels (adaptive: the quadtree ε is searched for it).
    #[arg(long, short = 'k')]
    pub count: Option<usize>,
    /// Quadtree tolerance ε in Lab units (adaptive, without --count).
    #[arg(long, default_value_t = 10.0)]
    pub epsilon: f64,
    /// Quadtree minimum level.
    #[arg(long, default_value_t = 3)]
    pub min_level: u32,
    /// Quadtree maximum level (uniform without --count: the level used).
    #[arg(long, default_value_t = 6)]
    pub max_level: u32,
    /// Quadtree variation measure.
    #[arg(long, value_enum, default_value_t = CriterionArg::StdDev)]
    pub criterion: CriterionArg,
    /// Edge weight λ of (3.9).
    #[arg(long, default_value_t = 0.01)]
    pub lambda: f64,
    /// Disk radius ω of the edge term.
    #[arg(long, default_value_t = 4)]
    pub omega: usize,
    /// Colour normaliser N_c (Lab units; smaller follows colour edges more, less compact).
    #[arg(long, default_value_t = 8.0)]
    pub nc: f64,
    /// Local HEWCVT iteration cap (default: enough for a boundary to cross half a superpixel,
    /// 3–11); SLIC: its fixed iteration count (default 10).
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Local HEWCVT assignment sweeps per centre update.
    #[arg(long, default_value_t = 3)]
    pub sweeps: usize,
    /// SLIC compactness m.
    #[arg(long, default_value_t = 10.0)]
    pub compactness: f64,
    /// Label image to write (16-bit PNG).
    #[arg(long, short)]
    pub output: PathBuf,
    /// The input with superpixel boundaries (PNG).
    #[arg(long)]
    pub overlay: Option<PathBuf>,
    /// Each superpixel in its mean colour (PNG).
    #[arg(long)]
    pub mean_colour: Option<PathBuf>,
    /// Human segmentations to evaluate against (UE, UE_NP, BR@2, ASA, CO in the report).
    #[arg(long, num_args = 1..)]
    pub truth: Vec<PathBuf>,
    /// Write the stages as PNGs (quadtree, density, initial Voronoi, plane CVT) to this directory.
    #[arg(long)]
    pub stages: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodArg {
    Adaptive,
    Uniform,
    Slic,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum CriterionArg {
    StdDev,
    MeanDistance,
}

#[derive(Serialize)]
struct Report {
    method: MethodArg,
    dims: [usize; 2],
    requested: Option<usize>,
    superpixels: usize,
    iterations: usize,
    energy: Vec<f64>,
    seconds: f64,
    /// Adaptive/uniform: seeds, ε, the plane CVT and local HEWCVT diagnostics.
    adaptive: Option<superpixel::adaptive::Superpixels>,
    params: serde_json::Value,
    /// With --truth: the metrics averaged over the truths.
    metrics: Option<superpixel::SuperpixelMetrics>,
    output: String,
}

fn rgb8(r: &Raster) -> Grid2<[u8; 3]> {
    let d = r.channels[0].dims;
    let max = match r.bit_depth {
        8 => 255.0,
        16 => 65535.0,
        _ => r.channels.iter().flat_map(|c| c.data.iter()).fold(0.0f64, |a, &b| a.max(b)).max(1e-300),
    };
    let data = (0..d[0] * d[1])
        .map(|i| {
            let c = |k: usize| {
                (r.channels[k.min(r.channels.len() - 1)].data[i] / max * 255.0).round().clamp(0.0, 255.0) as u8
            };
            [c(0), c(1), c(2)]
        })
        .collect();
    Grid2 { dims: d, spacing: [1.0; 2], origin: [0.0; 2], data }
}

fn write_png(path: &Path, img: &Grid2<[u8; 3]>) -> Result<()> {
    io::image::write_png_rgb8(path, img).with_context(|| format!("writing {}", path.display()))
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    if io::extension(&a.output) != "png" {
        return Err(input(format!("{}: superpixel labels are written as a 16-bit PNG", a.output.display())));
    }
    if a.stages.is_some() && a.method == MethodArg::Slic {
        return Err(input("--stages is for the adaptive and uniform methods"));
    }
    let start = Instant::now();
    let name = a.input.display().to_string();
    let raster = io::read_image(&a.input).with_context(|| format!("reading {name}"))?;
    let img = LabImage::from_raster(&raster).with_context(|| format!("colour of {name}"))?;
    let truths = super::eval_superpixels::read_truths(&a.truth, [img.dims[0], img.dims[1], 1])?;
    let (labels, count, iterations, energy, adaptive, params) = match a.method {
        MethodArg::Slic => {
            let k = a.count.ok_or_else(|| input("--method slic needs --count"))?;
            let mut p = SlicParams { count: k, compactness: a.compactness, ..Default::default() };
            if let Some(n) = a.iterations {
                p.iterations = n;
            }
            let out = slic(&img, &p).with_context(|| format!("SLIC of {name}"))?;
            (out.labels, out.superpixels, out.iterations, out.residual, None, super::to_report(&p)?)
        }
        MethodArg::Adaptive | MethodArg::Uniform => {
            let mut p = AdaptiveParams {
                mode: if a.method == MethodArg::Adaptive { Mode::Adaptive } else { Mode::Uniform },
                count: a.count,
                ..Default::default()
            };
            p.quadtree.epsilon = a.epsilon;
            p.quadtree.min_level = a.min_level;
            p.quadtree.max_level = a.max_level;
            p.quadtree.criterion = match a.criterion {
                CriterionArg::StdDev => Criterion::StdDev,
                CriterionArg::MeanDistance => Criterion::MeanDistance,
            };
            p.local.lambda = a.lambda;
            p.local.omega = a.omega;
            p.local.nc = a.nc;
            p.local.sweeps = a.sweeps;
            if let Some(n) = a.iterations {
                p.local.max_iterations = Some(n);
            }
            let mut out =
                superpixels(&img, &p, a.stages.is_some()).with_context(|| format!("superpixels of {name}"))?;
            if let (Some(dir), Some(st)) = (&a.stages, out.stages.take()) {
                std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
                let base = rgb8(&raster);
                let seeds: Vec<[f64; 2]> = st.cells.iter().map(|c| c.centre()).collect();
                write_png(&dir.join("b_quadtree.png"), &render::cells_picture(&base, &st.cells))?;
                write_png(&dir.join("c_density.png"), &render::density_picture(&st.rho, img.dims))?;
                write_png(&dir.join("d_initial_voronoi.png"), &render::cvt_picture(&base, &st.initial, &seeds))?;
                write_png(
                    &dir.join("e_plane_cvt.png"),
                    &render::cvt_picture(&base, &st.plane.labels, &st.plane.generators),
                )?;
            }
            let labels = std::mem::take(&mut out.labels);
            (labels, out.superpixels, out.iterations, out.energy.clone(), Some(out), super::to_report(&p)?)
        }
    };
    if count > 65536 {
        return Err(input(format!("{count} superpixels do not fit a 16-bit label PNG (at most 65536)")));
    }
    write_labels(&a.output, &labels, [img.dims[0], img.dims[1], 1], [1.0; 3], [0.0; 3])?;
    if a.overlay.is_some() || a.mean_colour.is_some() {
        let base = rgb8(&raster);
        if let Some(path) = &a.overlay {
            write_png(path, &render::boundary_overlay(&base, &labels))?;
        }
        if let Some(path) = &a.mean_colour {
            write_png(path, &render::mean_colour(&base, &labels))?;
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    ctx.say(format!("{name}: {:?}, {count} superpixels, {iterations} iterations, {seconds:.3}s", a.method));
    let metrics = if truths.is_empty() {
        None
    } else {
        let (m, _) = superpixel::evaluate_many(&labels, &truths, img.dims, 2)?;
        ctx.say(format!("  UE {:.4}, UE_NP {:.4}, BR@2 {:.4}, ASA {:.4}, CO {:.4}", m.ue, m.ue_np, m.br, m.asa, m.co));
        Some(m)
    };
    super::to_report(&Report {
        method: a.method,
        dims: img.dims,
        requested: a.count,
        superpixels: count,
        iterations,
        energy,
        seconds,
        adaptive,
        params,
        metrics,
        output: a.output.display().to_string(),
    })
}
