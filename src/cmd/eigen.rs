//! `cvtmesh eigen INPUT --operator lbo|slo|cotan --modes k --output MODES.ply|.json`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use geometry::io::{self, Colours};
use serde::Serialize;
use subdiv_iga::assemble::{AssemblyParams, SloWeight};
use subdiv_iga::sparse_eigen::EigenParams;
use subdiv_iga::spectrum::{Fit, Operator, Spectrum, SpectrumParams, spectrum};

use crate::outcome::input;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OperatorArg {
    /// Laplace–Beltrami operator on the Loop limit surface.
    Lbo,
    /// Shape operator's Laplacian on the Loop limit surface (thesis (6.5)).
    Slo,
    /// Cotangent Laplacian with lumped mass on the mesh (the usual discrete baseline).
    Cotan,
}

impl OperatorArg {
    /// The library's operator, with the SLO's weight Φ and regularisation ε.
    pub fn with(self, phi: PhiArg, epsilon: f64) -> Operator {
        match self {
            OperatorArg::Lbo => Operator::Lbo,
            OperatorArg::Cotan => Operator::Cotan,
            OperatorArg::Slo => Operator::Slo(match phi {
                PhiArg::One => SloWeight::One { epsilon_rel: epsilon },
                PhiArg::Gauss => SloWeight::Curvature,
            }),
        }
    }

    /// The operator's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            OperatorArg::Lbo => "LBO",
            OperatorArg::Slo => "SLO",
            OperatorArg::Cotan => "cotangent",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PhiArg {
    /// Φ = 1 (the thesis' choice for ch. 6), regularised where K = 0 by --epsilon.
    One,
    /// Φ = K, the Gaussian curvature: regular everywhere, blind where K = 0.
    Gauss,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FitArg {
    /// Control points solved so that the limit surface passes through the input vertices.
    Limit,
    /// The input as the control mesh (the thesis; the limit surface shrinks the shape).
    Control,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Closed manifold triangle surface (.off .obj .ply .stl).
    pub input: PathBuf,
    /// The operator.
    #[arg(long, value_enum, default_value_t = OperatorArg::Lbo)]
    pub operator: OperatorArg,
    /// The SLO's weight Φ.
    #[arg(long, value_enum, default_value_t = PhiArg::One)]
    pub phi: PhiArg,
    /// Regularisation of Φ = 1 where the surface is flat: 1/κ² becomes 1/(κ² + ε²), ε this
    /// value over √(area / 4π).
    #[arg(long, default_value_t = 0.1)]
    pub epsilon: f64,
    /// Number of the smallest eigenpairs.
    #[arg(long, default_value_t = 6)]
    pub modes: usize,
    /// Control mesh of the limit surface.
    #[arg(long, value_enum, default_value_t = FitArg::Limit)]
    pub fit: FitArg,
    /// Gauss points per (sub-)patch: 6 (the thesis), 12 or 16.
    #[arg(long, default_value_t = 6)]
    pub quadrature: usize,
    /// Relative residual ‖MW − λCW‖ / ‖MW‖ every mode must reach.
    #[arg(long, default_value_t = 1e-10)]
    pub tolerance: f64,
    /// Seed of the eigensolver's starting block.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Modes out: .ply (the surface with per-vertex properties mode_1 … mode_k and colours by
    /// the first non-constant mode) or .json (eigenvalues and the modes' values per vertex).
    #[arg(long)]
    pub output: PathBuf,
    /// A picture out (.png): the first non-constant mode (blue negative, red positive) from the
    /// front and the back.
    #[arg(long)]
    pub render: Option<PathBuf>,
}

#[derive(Serialize)]
struct Report<'a> {
    operator: OperatorArg,
    #[serde(skip_serializing_if = "Option::is_none")]
    phi: Option<PhiArg>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fit: Option<FitArg>,
    vertices: usize,
    /// The largest of `residuals`.
    max_residual: f64,
    #[serde(flatten)]
    spectrum: &'a Spectrum,
    seconds: f64,
}

#[derive(Serialize)]
struct ModesJson<'a> {
    eigenvalues: &'a [f64],
    /// modes[j][v]: mode j at vertex v.
    modes: &'a [Vec<f64>],
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    let t0 = Instant::now();
    super::require_file(&a.input)?;
    let ext = io::extension(&a.output);
    if ext != "ply" && ext != "json" {
        return Err(input(format!("--output {}: use .ply or .json", a.output.display())));
    }
    if !(a.epsilon > 0.0 && a.epsilon.is_finite()) {
        return Err(input(format!("--epsilon {}: must be positive", a.epsilon)));
    }
    if let Some(f) = &a.render
        && io::extension(f) != "png"
    {
        return Err(input(format!("--render {}: use .png", f.display())));
    }
    let name = a.input.display().to_string();
    let mesh = io::read_mesh(&a.input).with_context(|| format!("reading {name}"))?;
    let operator = a.operator.with(a.phi, a.epsilon);
    let p = SpectrumParams {
        operator,
        fit: match a.fit {
            FitArg::Limit => Fit::Limit,
            FitArg::Control => Fit::Control,
        },
        assembly: AssemblyParams { quadrature_points: a.quadrature, ..Default::default() },
        eigen: EigenParams { modes: a.modes, tolerance: a.tolerance, seed: a.seed, ..Default::default() },
    };
    let s = spectrum(&mesh, &p).with_context(|| format!("the {} modes of {name}", a.operator.name()))?;
    if !s.certified {
        return Err(anyhow::anyhow!(
            "the eigensolver could not certify {} modes of {name} (residuals {:?}, {} eigenvalues below the shift)",
            a.modes,
            s.residuals,
            s.below_shift.unwrap_or(0)
        ));
    }
    write_modes(&a.output, &mesh, &s).with_context(|| format!("writing {}", a.output.display()))?;
    if let Some(f) = &a.render
        && let Some(j) = first_varying(&s)
    {
        let per_face: Vec<f64> =
            mesh.triangles.iter().map(|t| t.iter().map(|&v| s.at_vertices[j][v as usize]).sum::<f64>() / 3.0).collect();
        super::render_views(f, &mesh, &diverging(&per_face))?;
    }
    ctx.say(format!(
        "{name}: {} modes of the {} on {} unknowns ({} solver, certified {}) in {:.2} s",
        s.eigenvalues.len(),
        a.operator.name(),
        s.dofs,
        s.solver,
        s.certified,
        t0.elapsed().as_secs_f64()
    ));
    for (j, (l, r)) in s.eigenvalues.iter().zip(&s.residuals).enumerate() {
        ctx.say(format!("  λ{j} = {l:.10e}   residual {r:.1e}"));
    }
    let curved = a.operator != OperatorArg::Cotan;
    super::to_report(&Report {
        operator: a.operator,
        phi: (a.operator == OperatorArg::Slo).then_some(a.phi),
        fit: curved.then_some(a.fit),
        vertices: mesh.num_vertices(),
        max_residual: s.residuals.iter().copied().fold(0.0, f64::max),
        spectrum: &s,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

fn write_modes(path: &std::path::Path, mesh: &geometry::TriMesh, s: &Spectrum) -> Result<()> {
    if io::extension(path) == "json" {
        let text = serde_json::to_string(&ModesJson { eigenvalues: &s.eigenvalues, modes: &s.at_vertices })?;
        io::atomic::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
        return Ok(());
    }
    let scalars: Vec<(String, Vec<f64>)> =
        s.at_vertices.iter().enumerate().map(|(j, m)| (format!("mode_{}", j + 1), m.clone())).collect();
    let colours = match first_varying(s) {
        Some(j) => Colours::PerVertex(diverging(&s.at_vertices[j])),
        None => Colours::None,
    };
    io::write_ply_with_scalars(path, mesh, &colours, &scalars)?;
    Ok(())
}

/// The first mode that is not the constant one.
fn first_varying(s: &Spectrum) -> Option<usize> {
    s.eigenvalues.iter().position(|&l| l.abs() > 1e-9 * s.eigenvalues.last().copied().unwrap_or(1.0))
}

/// Blue (negative) – white (zero) – red (positive), scaled by the largest magnitude.
fn diverging(values: &[f64]) -> Vec<[u8; 3]> {
    let big = values.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(f64::MIN_POSITIVE);
    values
        .iter()
        .map(|&x| {
            let t = (x / big).clamp(-1.0, 1.0);
            let fade = |s: f64| (255.0 * (1.0 - s)).round() as u8;
            if t >= 0.0 { [255, fade(t), fade(t)] } else { [fade(-t), fade(-t), 255] }
        })
        .collect()
}
