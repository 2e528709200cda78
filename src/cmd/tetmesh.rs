//! `cvtmesh tetmesh LABELS --output TET.mesh|TET.vtk`

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::Grid3;
use serde::Serialize;
use tetmesh::{DcParams, ImproveParams, check_conformity, dual_contour, improve, mesh_metrics, voxel_volumes};

use super::labels_io::{read_input, read_label_grid, write_labels};
use crate::outcome::input;
use image_seg::segment;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Labelled volume (.nii[.gz] .mha .mhd .inr[.gz]); label 0 is background. With
    /// --segment, an intensity volume.
    pub input: PathBuf,
    /// Segment the (intensity) input into this many clusters first (the `segment` options
    /// below apply; label 0 is the darkest cluster, the background of a T1 scan).
    #[arg(long, value_name = "L")]
    pub segment: Option<usize>,
    #[command(flatten)]
    pub seg: super::segment::SegOptions,
    /// With --segment: write the segmentation here too (a volume format).
    #[arg(long)]
    pub labels_output: Option<PathBuf>,
    /// Write each material's boundary surface to DIR/material_<label>.ply, faces coloured by
    /// the label across them.
    #[arg(long, value_name = "DIR")]
    pub surfaces: Option<PathBuf>,
    /// Mesh the background (label 0) too.
    #[arg(long)]
    pub background: bool,
    /// Largest label value accepted.
    #[arg(long, default_value_t = 255)]
    pub max_label: u32,
    /// Improve the mesh: interface smoothing, volume correction, optimisation-based smoothing.
    #[arg(long)]
    pub improve: bool,
    /// With --improve: the interface smoother — Taubin's λ|μ, or the anisotropic GHO flow on
    /// each material's boundary (thesis 7.3; λ|μ along triple lines and for pinched materials).
    #[arg(long, value_enum, default_value_t = SmootherArg::Taubin)]
    pub smoother: SmootherArg,
    /// Resolve pinched material surfaces (voxels of one material touching along an edge or at
    /// a corner) by relabelling tets around them, so that every material's boundary is a closed
    /// 2-manifold (the brains and the liver: everywhere; random labels: nearly everywhere, see
    /// docs/tetmesh.md). Default: on with --improve, whose volume correction restores the volume
    /// relabelling moves; off without. `--manifold` alone means on.
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "on", value_name = "WHEN")]
    pub manifold: Option<Switch>,
    /// Coarsen the material interiors away from the interfaces: edges up to 2^LEVELS voxels.
    #[arg(long, value_name = "LEVELS")]
    pub adaptive: Option<u32>,
    /// With --improve: coarsen the interfaces too, to edges of about SIZE median edge lengths of the mesh (≈ 0.9 voxel; quadric
    /// error within --coarsen-tolerance of the smoothed interfaces), then improve again. Larger SIZE, fewer tets, until the
    /// tolerance and the quality targets stop it first (2 mm brain: past 6; 1 mm: 12 gives 7 % fewer than 6).
    #[arg(long, value_name = "SIZE")]
    pub coarsen: Option<f64>,
    /// With --coarsen: the largest RMS distance of an interface vertex (merged or relaxed) from
    /// the planes of the smoothed interfaces it stands for, in median edge lengths (0.5 ≈ 0.45
    /// voxel).
    #[arg(long, value_name = "D", default_value_t = 0.5)]
    pub coarsen_tolerance: f64,
    /// Tet mesh out: .mesh (MEDIT) or .vtk, with material labels.
    #[arg(long, short)]
    pub output: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Switch {
    On,
    Off,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SmootherArg {
    /// Taubin's λ|μ.
    Taubin,
    /// The anisotropic GHO flow.
    Gho,
}

#[derive(Serialize)]
struct SegSummary {
    method: image_seg::Method,
    clusters: usize,
    lambda: f64,
    omega: usize,
    harmonic_sum: image_seg::HarmonicSum,
    iterations: usize,
    converged: bool,
    seconds: f64,
}

#[derive(Serialize)]
struct Report {
    tets: usize,
    vertices: usize,
    materials: Vec<tetmesh::MaterialMetrics>,
    min_dihedral: f64,
    max_dihedral: f64,
    min_joe_liu: f64,
    mean_joe_liu: f64,
    inverted: usize,
    conforming: bool,
    closed_material_surfaces: bool,
    nonmanifold_surface_edges: usize,
    nonmanifold_surface_vertices: usize,
    diagnostics: tetmesh::DcDiagnostics,
    #[serde(skip_serializing_if = "Option::is_none")]
    manifold: Option<tetmesh::ManifoldStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    adaptivity: Option<tetmesh::CoarsenStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    improvement: Option<tetmesh::ImproveStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    coarsening: Option<tetmesh::CoarsenStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    improvement_after_coarsening: Option<tetmesh::ImproveStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    segmentation: Option<SegSummary>,
    seconds: f64,
    output: String,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    let start = std::time::Instant::now();
    if !geometry::io::is_volume_path(&a.input) {
        return Err(input(format!(
            "{}: tetmesh takes a labelled volume (.nii, .nii.gz, .mha, .mhd, .inr)",
            a.input.display()
        )));
    }
    let name = a.input.display().to_string();
    if let Some(size) = a.coarsen {
        if !a.improve {
            return Err(input("--coarsen goes with --improve (it coarsens the improved mesh)"));
        }
        if !(1.0..=64.0).contains(&size) {
            return Err(input(format!(
                "--coarsen {size}: the interface edge size must be in 1..=64 median edge lengths"
            )));
        }
        if !(a.coarsen_tolerance > 0.0 && a.coarsen_tolerance.is_finite()) {
            return Err(input(format!("--coarsen-tolerance {}: must be positive", a.coarsen_tolerance)));
        }
    }
    let (grid, segmentation) = match a.segment {
        None => {
            if a.labels_output.is_some() {
                return Err(input("--labels-output goes with --segment"));
            }
            (read_label_grid(&a.input)?, None)
        }
        Some(clusters) => {
            let inp = read_input(&a.input)?;
            if inp.dims[2] < 2 {
                return Err(input(format!("{name}: tetmesh --segment takes a volume, not a 2D image")));
            }
            let sp = a.seg.params(clusters, true);
            let seg = segment(&inp.features, inp.dim, inp.dims, &sp, &cvt_core::Silent)
                .with_context(|| format!("segmenting {name}"))?;
            ctx.say(format!(
                "{name}: {:?} L={clusters} λ={} ω={}: {} iterations, {:.2}s",
                sp.method, sp.lambda, sp.omega, seg.iterations, seg.seconds
            ));
            if let Some(path) = &a.labels_output {
                write_labels(path, &seg.labels, inp.dims, inp.spacing, inp.origin)?;
            }
            let summary = SegSummary {
                method: seg.method,
                clusters,
                lambda: sp.lambda,
                omega: sp.omega,
                harmonic_sum: sp.harmonic_sum,
                iterations: seg.iterations,
                converged: seg.converged,
                seconds: seg.seconds,
            };
            (Grid3 { dims: inp.dims, spacing: inp.spacing, origin: inp.origin, data: seg.labels }, Some(summary))
        }
    };
    let p = DcParams { background: a.background, max_label: a.max_label };
    let mut out = dual_contour(&grid, &p).with_context(|| format!("meshing {name}"))?;
    let manifold = a.manifold.map_or(a.improve, |w| w == Switch::On).then(|| tetmesh::make_manifold(&mut out.mesh, 30));
    let adaptivity = a.adaptive.map(|levels| {
        let cp = tetmesh::CoarsenParams { levels, ..tetmesh::CoarsenParams::default() };
        tetmesh::coarsen(&mut out.mesh, &cp, &tetmesh::Targets::default().thresholds(), a.background)
    });
    let improvement = a.improve.then(|| {
        let present: std::collections::BTreeSet<i32> = out.mesh.labels.iter().copied().collect();
        let mut targets = voxel_volumes(&grid);
        targets.retain(|l, _| present.contains(l));
        let mut ip = ImproveParams { fix_boundary: a.background, ..ImproveParams::default() };
        ip.smooth.smoother = match a.smoother {
            SmootherArg::Taubin => tetmesh::smooth::Smoother::Taubin,
            SmootherArg::Gho => tetmesh::smooth::Smoother::Gho,
        };
        let first = improve(&mut out.mesh, &targets, &ip);
        let coarsened = a.coarsen.map(|size| {
            let mut cp = tetmesh::CoarsenParams::interfaces(size, a.coarsen_tolerance);
            if let Some(levels) = a.adaptive {
                cp.levels = cp.levels.max(levels);
            }
            let c = tetmesh::coarsen(&mut out.mesh, &cp, &ip.targets.thresholds(), a.background);
            // the interfaces are already smooth: no second smoothing, only volumes and quality
            let mut again = ip;
            again.smooth.iterations = 0;
            again.smooth.smoother = tetmesh::smooth::Smoother::Taubin;
            (c, improve(&mut out.mesh, &targets, &again))
        });
        (first, coarsened)
    });
    let (improvement, coarsened) = match improvement {
        Some((f, c)) => (Some(f), c),
        None => (None, None),
    };
    let (coarsening, improvement_after_coarsening) = match coarsened {
        Some((c, i)) => (Some(c), Some(i)),
        None => (None, None),
    };
    let conf = check_conformity(&out.mesh);
    let m = mesh_metrics(&out.mesh, &grid);
    geometry::io::write_cell_mesh(&a.output, &out.mesh.clone().into())
        .with_context(|| format!("writing {}", a.output.display()))?;
    if let Some(dir) = &a.surfaces {
        write_surfaces(dir, &out.mesh)?;
    }
    let q = &m.quality;
    let report = Report {
        tets: m.tets,
        vertices: m.vertices,
        materials: m.materials.clone(),
        min_dihedral: q.dihedral.min,
        max_dihedral: q.dihedral.max,
        min_joe_liu: q.joe_liu.min,
        mean_joe_liu: q.joe_liu.mean,
        inverted: q.inverted,
        conforming: conf.faces_match(),
        closed_material_surfaces: conf.materials.iter().all(|s| s.is_closed_manifold()),
        nonmanifold_surface_edges: conf.materials.iter().map(|s| s.nonmanifold_edges).sum(),
        nonmanifold_surface_vertices: conf.materials.iter().map(|s| s.nonmanifold_vertices).sum(),
        diagnostics: out.diagnostics.clone(),
        manifold,
        adaptivity,
        improvement,
        coarsening,
        improvement_after_coarsening,
        segmentation,
        seconds: start.elapsed().as_secs_f64(),
        output: a.output.display().to_string(),
    };
    ctx.say(format!(
        "{name}: {} tets, {} vertices; dihedral {:.2}°–{:.2}°, Joe-Liu min {:.3} mean {:.3}, inverted {}, conforming {}, closed surfaces {}",
        report.tets,
        report.vertices,
        report.min_dihedral,
        report.max_dihedral,
        report.min_joe_liu,
        report.mean_joe_liu,
        report.inverted,
        report.conforming,
        report.closed_material_surfaces
    ));
    for mm in &report.materials {
        ctx.say(format!(
            "  label {}: {} tets, volume {:.1} vs voxels {:.1} ({:+.2}%)",
            mm.label,
            mm.tets,
            mm.volume,
            mm.voxel_volume,
            100.0 * mm.relative_difference
        ));
    }
    super::to_report(&report)
}

/// Each material's boundary as DIR/material_<label>.ply, faces coloured by the label across.
fn write_surfaces(dir: &std::path::Path, mesh: &geometry::TetMesh) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for s in tetmesh::material_surfaces(mesh) {
        let colours =
            s.across
                .iter()
                .map(|&l| {
                    if l == tetmesh::faces::OUTSIDE {
                        [200, 200, 200]
                    } else {
                        image_seg::render::label_colour(l as u32)
                    }
                })
                .collect();
        let path = dir.join(format!("material_{}.ply", s.label));
        geometry::io::write_mesh_coloured(&path, &s.surface, &geometry::io::Colours::PerFace(colours))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
