//! `cvtmesh smooth INPUT --flow gho-aniso|gho-iso|laplacian|mcf|taubin|bilateral --output OUT`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use geoflow::bilateral::BilateralParams;
use geoflow::creases::CreaseParams;
use geoflow::gho::{GRADED, GhoParams, GhoStats};
use geoflow::metrics::Metrics;
use geoflow::weight::{Placement, Weight};
use geoflow::{Flow, SmoothParams, smooth};
use geometry::io;
use serde::Serialize;

use crate::outcome::input;

/// The values of χ's cases 3–5 ([`Weight`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WeightArg {
    /// |κ|min / |κ|max.
    Ratio,
    /// κmin / (H|K|) and 1/|K|, capped at 1/T².
    Thesis,
}

/// Where χ enters the flow ([`Placement`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlacementArg {
    /// χ □(χH): a frozen vertex's curvature is hidden from its neighbours too.
    Both,
    /// χ □H, as (7.11) writes it.
    Outside,
}

/// Where χ's cases apply (`geoflow::creases`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ChiWhereArg {
    /// Near the creases of the bilateral-filtered input; χ = 1 elsewhere.
    Creases,
    /// At every vertex, as the thesis.
    Everywhere,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlowArg {
    /// The anisotropic GHO flow on the Loop limit surface (thesis (7.11)).
    GhoAniso,
    /// The isotropic GHO flow (thesis (7.5)).
    GhoIso,
    /// Uniform ("umbrella") Laplacian.
    Laplacian,
    /// Implicit cotangent mean-curvature flow (Desbrun et al. 1999).
    Mcf,
    /// Taubin's λ|μ.
    Taubin,
    /// Bilateral normal filtering (Zheng et al. 2011).
    Bilateral,
}

impl FlowArg {
    fn flow(self) -> Flow {
        match self {
            FlowArg::GhoAniso => Flow::GhoAniso,
            FlowArg::GhoIso => Flow::GhoIso,
            FlowArg::Laplacian => Flow::Laplacian,
            FlowArg::Mcf => Flow::Mcf,
            FlowArg::Taubin => Flow::Taubin,
            FlowArg::Bilateral => Flow::Bilateral,
        }
    }
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Triangle surface (.off .obj .ply .stl); closed for the GHO flows.
    pub input: PathBuf,
    /// The smoother.
    #[arg(long, value_enum, default_value_t = FlowArg::GhoAniso)]
    pub flow: FlowArg,
    /// Steps: GHO steps of --dt (default 20: t = 2), Laplacian steps or Taubin pairs (10), MCF steps
    /// (3), bilateral normal passes (20).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Time step: GHO in mean-edge-length units (default 0.1; the thesis' 0.02), MCF over the
    /// squared mean edge length (default 0.2).
    #[arg(long)]
    pub dt: Option<f64>,
    /// The anisotropic weight's threshold T on |κ|, per mean edge length (the thesis: 0.01 in
    /// its voxel units).
    #[arg(long, default_value_t = 0.4)]
    pub threshold: f64,
    /// The values of χ's cases 3–5: ratio |κ|min/|κ|max (default), or the thesis' (7.11; with
    /// `--chi-placement outside`, else its values, up to 1/T², enter squared).
    #[arg(long, value_enum, default_value_t = WeightArg::Ratio)]
    pub weight: WeightArg,
    /// Where χ enters the flow: both (χ □(χH), default) or outside (χ □H, the thesis' (7.11)).
    #[arg(long, value_enum, default_value_t = PlacementArg::Both)]
    pub chi_placement: PlacementArg,
    /// Where χ's cases apply: everywhere (default, as the thesis), or near the creases of the
    /// bilateral-filtered input, χ = 1 elsewhere.
    #[arg(long, value_enum, default_value_t = ChiWhereArg::Everywhere)]
    pub chi_where: ChiWhereArg,
    /// With `--chi-where creases`: the dihedral angle (degrees) above which an edge of the
    /// filtered input is a crease.
    #[arg(long, default_value_t = 30.0)]
    pub crease_angle: f64,
    /// With `--chi-where creases`: the rings around the crease vertices where χ's cases apply.
    #[arg(long, default_value_t = 1)]
    pub crease_rings: usize,
    /// With `--chi-where creases`: σ_s of the bilateral pre-filter that finds the creases.
    #[arg(long, default_value_t = 0.35)]
    pub crease_sigma_s: f64,
    /// With `--chi-where creases`: the pre-filter's normal passes.
    #[arg(long, default_value_t = 20)]
    pub crease_passes: usize,
    /// The scale τ (squared mean edge lengths) of the regularised surface whose curvatures χ
    /// reads (0: the surface itself, as the thesis).
    #[arg(long, default_value_t = 1.0)]
    pub chi_scale: f64,
    /// GHO tangential speed v (0: off).
    #[arg(long, default_value_t = 1.0)]
    pub tangent: f64,
    /// GHO with the thesis' literal sign(K)·□ instead of the rectified operator.
    #[arg(long)]
    pub literal: bool,
    /// GHO curvature floor ε (per mean edge length) of the rectified operator: flat regions
    /// diffuse at ε instead of not at all (0: the thesis' operator).
    #[arg(long, default_value_t = 0.2)]
    pub floor: f64,
    /// GHO curvature cap (per mean edge length) of the rectified operator: curvatures above
    /// it diffuse as if they were this large (default: none, the thesis' operator).
    #[arg(long)]
    pub cap: Option<f64>,
    /// GHO on a limit surface fitted to interpolate the input instead of the limit of the input
    /// as control mesh (the thesis; default).
    #[arg(long)]
    pub fit: bool,
    /// GHO without the per-step volume restore.
    #[arg(long)]
    pub no_volume_restore: bool,
    /// Laplacian/Taubin factor λ.
    #[arg(long, default_value_t = 0.5)]
    pub lambda: f64,
    /// Taubin's factor μ (use --mu=-0.53).
    #[arg(long, default_value_t = -0.53, allow_hyphen_values = true)]
    pub mu: f64,
    /// Bilateral σ_s.
    #[arg(long, default_value_t = 0.35)]
    pub sigma_s: f64,
    /// Bilateral vertex-update passes.
    #[arg(long, default_value_t = 10)]
    pub vertex_iters: usize,
    /// The clean surface to measure against (same triangles for the normal error).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Treat INPUT as clean: add Gaussian noise along the normals of this fraction of the mean
    /// edge length first, and measure against INPUT.
    #[arg(long)]
    pub noise: Option<f64>,
    /// Seed of --noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The smoothed surface (.obj .off .ply .stl).
    #[arg(long, short)]
    pub output: PathBuf,
}

#[derive(Serialize)]
struct Report {
    flow: FlowArg,
    vertices: usize,
    faces: usize,
    #[serde(flatten)]
    after: Metrics,
    input: Metrics,
    #[serde(skip_serializing_if = "Option::is_none")]
    gho: Option<GhoStats>,
    params: SmoothParams,
    seconds: f64,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    let t0 = Instant::now();
    super::require_file(&a.input)?;
    if !matches!(io::extension(&a.output).as_str(), "obj" | "off" | "ply" | "stl") {
        return Err(input(format!("--output {}: use .obj, .off, .ply or .stl", a.output.display())));
    }
    if let Some(r) = &a.reference {
        super::require_file(r)?;
    }
    if let Some(s) = a.noise
        && !(s > 0.0 && s.is_finite())
    {
        return Err(input(format!("--noise {s}: must be positive")));
    }
    let name = a.input.display().to_string();
    let original = io::read_mesh(&a.input).with_context(|| format!("reading {name}"))?;
    let reference = match (&a.reference, a.noise) {
        (Some(r), _) => Some(io::read_mesh(r).with_context(|| format!("reading {}", r.display()))?),
        (None, Some(_)) => Some(original.clone()),
        (None, None) => None,
    };
    let mut mesh = original;
    if let Some(s) = a.noise {
        geometry::generate::add_normal_noise(&mut mesh, s, a.seed);
    }
    let flow = a.flow.flow();
    let mut p = SmoothParams { flow, ..Default::default() };
    p.gho = GhoParams {
        threshold: a.threshold,
        weight: match a.weight {
            WeightArg::Ratio => Weight::Ratio,
            WeightArg::Thesis => Weight::Thesis,
        },
        placement: match a.chi_placement {
            PlacementArg::Both => Placement::Both,
            PlacementArg::Outside => Placement::Outside,
        },
        creases: match a.chi_where {
            ChiWhereArg::Creases => {
                let d = CreaseParams::default();
                let guide =
                    BilateralParams { sigma_s: a.crease_sigma_s, normal_iterations: a.crease_passes, ..d.guide };
                Some(CreaseParams { angle_deg: a.crease_angle, rings: a.crease_rings, guide })
            }
            ChiWhereArg::Everywhere => None,
        },
        chi_scale: a.chi_scale,
        tangent_speed: a.tangent,
        literal: a.literal,
        floor: a.floor,
        control_mesh: !a.fit,
        cap: a.cap.unwrap_or(f64::INFINITY),
        volume_restore: !a.no_volume_restore,
        ..p.gho
    };
    p.umbrella.lambda = a.lambda;
    p.umbrella.mu = a.mu;
    p.bilateral.sigma_s = a.sigma_s;
    p.bilateral.vertex_iterations = a.vertex_iters;
    if let Some(s) = a.steps {
        p.gho.steps = s;
        p.umbrella.steps = s;
        p.mcf.steps = s;
        p.bilateral.normal_iterations = s;
    }
    if let Some(dt) = a.dt {
        p.gho.dt = dt;
        p.mcf.dt = dt;
    }
    let out = smooth(&mesh, None, &p).with_context(|| format!("smoothing {name}"))?;
    io::write_mesh(&a.output, &out.mesh).with_context(|| format!("writing {}", a.output.display()))?;
    let before = Metrics::of(&mesh, &mesh, reference.as_ref());
    let after = Metrics::of(&mesh, &out.mesh, reference.as_ref());
    let fmt = |x: Option<f64>, unit: &str| x.map_or("n/a".to_string(), |v| format!("{v:.4}{unit}"));
    ctx.say(format!(
        "{name}: {} in {:.2} s — normal error {} → {}, volume change {}, smallest angle {:.1}° → {:.1}°",
        serde_json::to_value(a.flow).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
        t0.elapsed().as_secs_f64(),
        fmt(before.normal_error_deg, "°"),
        fmt(after.normal_error_deg, "°"),
        fmt(after.volume_change_rel.map(|v| 100.0 * v), " %"),
        before.min_angle_deg,
        after.min_angle_deg,
    ));
    if let Some(g) = out.gho.as_ref().filter(|g| g.edge_spread > GRADED) {
        ctx.say(format!(
            "note: {name} is graded (its 95th-percentile edge is {:.1} times its 5th): the GHO flows carry the \
             shape on the Loop limit surface, which on such meshes is far from the mesh itself; expect a poor \
             result (docs/geoflow.md, \"Which smoother\")",
            g.edge_spread
        ));
    }
    super::to_report(&Report {
        flow: a.flow,
        vertices: out.mesh.num_vertices(),
        faces: out.mesh.num_faces(),
        after,
        input: before,
        gho: out.gho,
        params: p,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
