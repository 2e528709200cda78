//! `cvtmesh tetmesh LABELS --output TET.mesh|TET.vtk`

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::Grid3;
use serde::Serialize;
use tetmesh::{DcParams, ImproveParams, check_conformity, dual_contour, improve, mesh_metrics, voxel_volumes};

use super::labels_io::read_labels;
use crate::outcome::input;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Labelled volume (.nii[.gz] .mha .mhd .inr[.gz]); label 0 is background.
    pub input: PathBuf,
    /// Mesh the background (label 0) too.
    #[arg(long)]
    pub background: bool,
    /// Largest label value accepted.
    #[arg(long, default_value_t = 255)]
    pub max_label: u32,
    /// Improve the mesh: interface smoothing, volume correction, optimisation-based smoothing.
    #[arg(long)]
    pub improve: bool,
    /// Tet mesh out: .mesh (MEDIT) or .vtk, with material labels.
    #[arg(long, short)]
    pub output: PathBuf,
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
    diagnostics: tetmesh::DcDiagnostics,
    #[serde(skip_serializing_if = "Option::is_none")]
    improvement: Option<tetmesh::ImproveStats>,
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
    let (labels, dims) = read_labels(&a.input)?;
    let v = geometry::io::read_volume(&a.input).with_context(|| format!("reading {name}"))?;
    let grid = Grid3 { dims, spacing: v.grid.spacing, origin: v.grid.origin, data: labels };
    let p = DcParams { background: a.background, max_label: a.max_label };
    let mut out = dual_contour(&grid, &p).with_context(|| format!("meshing {name}"))?;
    let improvement = a.improve.then(|| {
        let present: std::collections::BTreeSet<i32> = out.mesh.labels.iter().copied().collect();
        let mut targets = voxel_volumes(&grid);
        targets.retain(|l, _| present.contains(l));
        let ip = ImproveParams { fix_boundary: a.background, ..ImproveParams::default() };
        improve(&mut out.mesh, &targets, &ip)
    });
    let conf = check_conformity(&out.mesh);
    let m = mesh_metrics(&out.mesh, &grid);
    geometry::io::write_cell_mesh(&a.output, &out.mesh.clone().into())
        .with_context(|| format!("writing {}", a.output.display()))?;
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
        diagnostics: out.diagnostics.clone(),
        improvement,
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
