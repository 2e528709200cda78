//! `cvtmesh hexmesh INPUT --output HEX.vtk|HEX.mesh`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use hexmesh::{HexParams, OptimiseParams, Resolution, hex_mesh};
use mesh_seg::{Method, NormalSegParams};
use polycube::PolycubeParams;
use polycube::deform::DeformParams;
use serde::Serialize;

use crate::outcome::input;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Closed triangle surface (.off .obj .ply .stl): genus 0 through its polycube, genus 1 by
    /// the torus primitive, any genus by the grid (--mesher).
    pub input: PathBuf,
    /// About this many hexes before pillowing (the default resolution).
    #[arg(long, conflicts_with_all = ["cells", "size"])]
    pub hexes: Option<usize>,
    /// Cells along the polycube's longest axis.
    #[arg(long, conflicts_with = "size")]
    pub cells: Option<usize>,
    /// Cell size (input units).
    #[arg(long)]
    pub size: Option<f64>,
    /// Polycube segmentation method.
    #[arg(long, value_enum, default_value_t = super::polycube::MethodArg::Hbecvt)]
    pub method: super::polycube::MethodArg,
    /// Weight λ of HBECVT's boundary-enhanced term (4.4).
    #[arg(long, default_value_t = 0.1)]
    pub lambda: f64,
    /// HBECVT's update: cluster or all (see `cvtmesh polycube --help`).
    #[arg(long, value_enum, default_value = "cluster")]
    pub harmonic_sum: super::segment::HarmonicSumArg,
    /// Skip pillowing (one layer of hexes along the boundary).
    #[arg(long)]
    pub no_pillow: bool,
    /// Skip the scaled-Jacobian optimisation (untangling and quality sweeps).
    #[arg(long)]
    pub no_optimize: bool,
    /// Polycube edges where the surface's normals turn by more than this many degrees (mean
    /// along the edge) are features: their nodes stay on them (not where the polycube edge is
    /// over 4 times its curve on the surface) [default: 60].
    #[arg(long)]
    pub feature_angle: Option<f64>,
    /// Relaxation sweeps of the boundary quads on the surface before the interior is placed
    /// (see docs/hexmesh.md, step 4) [default: 50].
    #[arg(long)]
    pub surface_iterations: Option<usize>,
    /// Boundary nodes may not slide so that the input ends farther than this from the hex
    /// boundary, and nodes whose quads miss it by more move toward it (fraction of the
    /// bounding-box diagonal; 0: off) [default: 0.005].
    #[arg(long)]
    pub coverage: Option<f64>,
    /// Do not untangle the hexes the quality sweeps leave inverted with all nodes around them
    /// at once (Garanzha et al. 2021: the interior, then also the inverted hexes' boundary
    /// nodes sliding on the surface; on by default, and then the sweeps run again).
    #[arg(long)]
    pub no_global_untangle: bool,
    /// Which polycube: `auto` meshes the polycube of a copy of the input deformed toward the
    /// axes, then the input's own, then a copy deformed with shorter-range averaging, until a
    /// mesh meets --target-min-sj and --target-hausdorff (else keeps the best); `off` only the
    /// input's own (the thesis); a number N only the copy deformed by N rounds (see
    /// docs/hexmesh.md, "Deformed polycubes").
    #[arg(long, default_value = "auto")]
    pub deform: String,
    /// Averaging passes of the deformation's rotation field, with --deform N [default: 100].
    #[arg(long)]
    pub deform_smoothing: Option<usize>,
    /// With --deform auto: the minimum scaled Jacobian a mesh must reach to stop trying
    /// [default: 0.3].
    #[arg(long)]
    pub target_min_sj: Option<f64>,
    /// With --deform auto: the Hausdorff distance (fraction of the bounding-box diagonal) a mesh
    /// must stay within to stop trying [default: 0.01].
    #[arg(long)]
    pub target_hausdorff: Option<f64>,
    /// Which mesher: `auto` the polycubes of --deform (the torus primitive for genus 1), then —
    /// when no mesh of theirs meets the targets, or they refuse the genus — the grid-based
    /// mesher, keeping the best; `polycube` only the polycubes or the torus primitive (the
    /// thesis); `grid` only the grid-based mesher (cells of a uniform grid inside the surface,
    /// their boundary nodes on it: docs/hexmesh.md, "The grid-based mesher").
    #[arg(long, value_enum, default_value_t = MesherArg::Auto)]
    pub mesher: MesherArg,
    /// The hex mesh out (.vtk legacy or .mesh MEDIT).
    #[arg(long)]
    pub output: PathBuf,
    /// The boundary quads out (.vtk, .mesh, or .ply/.obj/.off split into triangles).
    #[arg(long)]
    pub output_boundary: Option<PathBuf>,
    /// Also the volumetric T-mesh (octree subdivision of the finished mesh) out (.vtk: levels
    /// as cell labels, hanging nodes as cell and point data).
    #[arg(long)]
    pub tmesh: Option<PathBuf>,
    /// T-mesh: split boundary cells farther than this from the input (fraction of its
    /// bounding-box diagonal) [default: 0.002].
    #[arg(long, requires = "tmesh")]
    pub tolerance: Option<f64>,
    /// T-mesh: levels of subdivision at most [default: 3].
    #[arg(long, requires = "tmesh")]
    pub tmesh_levels: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MesherArg {
    Auto,
    Polycube,
    Grid,
}

impl From<MesherArg> for hexmesh::Mesher {
    fn from(m: MesherArg) -> Self {
        match m {
            MesherArg::Auto => hexmesh::Mesher::Auto,
            MesherArg::Polycube => hexmesh::Mesher::Polycube,
            MesherArg::Grid => hexmesh::Mesher::Grid,
        }
    }
}

#[derive(Serialize)]
struct TMeshSummary {
    #[serde(flatten)]
    stats: hexmesh::TMeshStats,
    min_scaled_jacobian: f64,
    mean_scaled_jacobian: f64,
    inverted: usize,
    hausdorff_rel: f64,
    params: hexmesh::TMeshParams,
    output: String,
}

#[derive(Serialize)]
struct PolycubeSummary {
    charts: usize,
    corners: usize,
    /// Charts given the side they lacked instead of merged (polycube::valence).
    sides_given: usize,
    /// The deformation of the polycube kept (0 iterations: the input's own).
    deform: DeformParams,
    /// Polycubes tried (`detail.attempts` has each).
    attempts: usize,
    /// Seconds of all the attempts (polycubes and their hex meshes).
    seconds: f64,
}

#[derive(Serialize)]
struct Report {
    input: String,
    triangles: usize,
    hexes: usize,
    vertices: usize,
    min_scaled_jacobian: f64,
    mean_scaled_jacobian: f64,
    max_condition: f64,
    mean_condition: f64,
    inverted: usize,
    scaled_jacobian_histogram: Vec<usize>,
    hausdorff_rel: f64,
    hausdorff: hexmesh::Hausdorff,
    /// "polycube", "grid" for the grid-based mesher, or "torus" for the torus primitive
    /// (genus 1).
    primitive: &'static str,
    /// The polycube (null for the torus primitive and the grid).
    polycube: Option<PolycubeSummary>,
    /// Meshes tried (`detail.attempts` has each: polycubes, then the grid).
    attempts: usize,
    stages: Vec<(String, hexmesh::StageQuality)>,
    /// The volumetric T-mesh (with --tmesh).
    tmesh: Option<TMeshSummary>,
    detail: hexmesh::HexOutput,
    params: HexParams,
    seconds: f64,
    output: String,
}

/// Writes a T-mesh as legacy VTK: its levels as the cell labels, the hanging nodes on each
/// hex as the cell array `hanging_nodes`, whether each node hangs as the point array
/// `hanging`.
pub(crate) fn write_tmesh(path: &std::path::Path, t: &hexmesh::TMesh) -> Result<()> {
    let mut cells: geometry::CellMesh = t.mesh.clone().into();
    cells.hex_labels = t.level.iter().map(|&l| i32::from(l)).collect();
    let per_hex: Vec<i32> = t.hanging_per_hex.iter().map(|&h| i32::from(h)).collect();
    let per_node: Vec<i32> = t.hanging.iter().map(|&h| i32::from(h)).collect();
    geometry::io::write_vtk_with_arrays(path, &cells, &[("hanging_nodes", &per_hex)], &[("hanging", &per_node)])
        .with_context(|| format!("writing {}", path.display()))
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    if !geometry::io::is_cell_mesh_path(&a.output) {
        return Err(input(format!("{}: the hex mesh is written as .vtk or .mesh", a.output.display())));
    }
    if let Some(b) = &a.output_boundary
        && !matches!(geometry::io::extension(b).as_str(), "vtk" | "mesh" | "ply" | "obj" | "off")
    {
        return Err(input(format!("{}: the boundary is written as .vtk, .mesh, .ply, .obj or .off", b.display())));
    }
    if let Some(t) = &a.tmesh
        && geometry::io::extension(t) != "vtk"
    {
        return Err(input(format!(
            "{}: the T-mesh is written as .vtk (its levels and hanging nodes are VTK cell and point data)",
            t.display()
        )));
    }
    let tmesh_params = a.tmesh.as_ref().map(|_| {
        let d = hexmesh::TMeshParams::default();
        hexmesh::TMeshParams {
            tolerance: a.tolerance.unwrap_or(d.tolerance),
            max_levels: a.tmesh_levels.unwrap_or(d.max_levels),
            ..d
        }
    });
    if let Some(t) = &tmesh_params {
        t.validate().map_err(|e| input(format!("--tolerance / --tmesh-levels: {e}")))?;
    }
    if !(a.lambda >= 0.0) {
        return Err(input(format!("--lambda {} must be ≥ 0", a.lambda)));
    }
    if let Some(f) = a.feature_angle
        && !(0.0..=180.0).contains(&f)
    {
        return Err(input(format!("--feature-angle {f} must be in [0, 180] degrees")));
    }
    if let Some(c) = a.coverage
        && !(0.0..1.0).contains(&c)
    {
        return Err(input(format!("--coverage {c} must be in [0, 1) (a fraction of the bounding-box diagonal)")));
    }
    let (choice, deform) = match a.deform.as_str() {
        "auto" => (hexmesh::PolycubeChoice::Auto, DeformParams::default()),
        "off" => (hexmesh::PolycubeChoice::Given, DeformParams::default()),
        n => match n.parse::<usize>() {
            Ok(k) => (
                hexmesh::PolycubeChoice::Given,
                DeformParams {
                    iterations: k,
                    smoothing: a.deform_smoothing.unwrap_or(DeformParams::default().smoothing),
                    ..DeformParams::default()
                },
            ),
            Err(_) => return Err(input(format!("--deform {n}: expected auto, off or a number of rounds"))),
        },
    };
    let targets = hexmesh::Targets {
        min_scaled_jacobian: a.target_min_sj.unwrap_or(hexmesh::Targets::default().min_scaled_jacobian),
        hausdorff: a.target_hausdorff.unwrap_or(hexmesh::Targets::default().hausdorff),
    };
    if !(-1.0..=1.0).contains(&targets.min_scaled_jacobian) {
        return Err(input(format!("--target-min-sj {} must be in [-1, 1]", targets.min_scaled_jacobian)));
    }
    if !(targets.hausdorff > 0.0 && targets.hausdorff.is_finite()) {
        return Err(input(format!("--target-hausdorff {} must be > 0", targets.hausdorff)));
    }
    let resolution = match (a.hexes, a.cells, a.size) {
        (_, _, Some(h)) if !(h > 0.0 && h.is_finite()) => return Err(input(format!("--size {h} must be > 0"))),
        (_, _, Some(h)) => Resolution::Size(h),
        (_, Some(0), _) | (Some(0), _, _) => return Err(input("--cells and --hexes must be at least 1")),
        (_, Some(n), _) => Resolution::Cells(n),
        (Some(n), _, _) => Resolution::Hexes(n),
        _ => Resolution::Hexes(30_000),
    };
    let start = Instant::now();
    let name = a.input.display().to_string();
    let mesh = geometry::io::read_mesh(&a.input).with_context(|| format!("reading {name}"))?;
    let seg = NormalSegParams {
        method: match a.method {
            super::polycube::MethodArg::Cvt => Method::Cvt,
            super::polycube::MethodArg::Hbecvt => Method::Hbecvt,
        },
        lambda: a.lambda,
        harmonic_sum: a.harmonic_sum.into(),
        ..Default::default()
    };
    let pcp = PolycubeParams { segmentation: seg, deform, ..Default::default() };
    let defaults = HexParams::default();
    let params = HexParams {
        resolution,
        pillow: !a.no_pillow,
        feature_angle: a.feature_angle.unwrap_or(defaults.feature_angle),
        surface_iterations: a.surface_iterations.unwrap_or(defaults.surface_iterations),
        optimise: if a.no_optimize {
            OptimiseParams { untangle_passes: 0, passes: 0, tail_passes: 0, coverage_passes: 0, ..defaults.optimise }
        } else {
            OptimiseParams {
                coverage: a.coverage.unwrap_or(defaults.optimise.coverage),
                global_untangle_rings: if a.no_global_untangle { 0 } else { defaults.optimise.global_untangle_rings },
                ..defaults.optimise
            }
        },
        tmesh: tmesh_params,
        polycube_choice: choice,
        targets,
        mesher: a.mesher.into(),
        ..defaults
    };
    let (pc, out) = hex_mesh(&mesh, &pcp, &params).with_context(|| format!("hex mesh of {name}"))?;
    let kept = out.attempts.iter().find(|t| t.kept);
    let primitive = match kept.map(|t| t.method) {
        Some(hexmesh::Method::Torus) => "torus",
        Some(hexmesh::Method::Grid) => "grid",
        _ => "polycube",
    };
    let polycubes = out.attempts.iter().filter(|t| t.method == hexmesh::Method::Polycube);
    let polycube = pc.map(|pc| PolycubeSummary {
        charts: pc.charts,
        corners: pc.corners.len(),
        sides_given: pc.sides_given,
        deform: kept.and_then(|t| t.deform).unwrap_or(pcp.deform),
        attempts: polycubes.clone().count(),
        seconds: polycubes.map(|t| t.seconds).sum(),
    });
    geometry::io::write_cell_mesh(&a.output, &out.mesh.clone().into())
        .with_context(|| format!("writing {}", a.output.display()))?;
    if let Some(path) = &a.output_boundary {
        let cells: geometry::CellMesh = if geometry::io::is_cell_mesh_path(path) {
            out.boundary.clone().into()
        } else {
            let tris = out.boundary.cells.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
            geometry::TriMesh::new(out.boundary.positions.clone(), tris).into()
        };
        geometry::io::write_cell_mesh(path, &cells).with_context(|| format!("writing {}", path.display()))?;
    }
    let tmesh = match (&out.tmesh, &a.tmesh, tmesh_params) {
        (Some(t), Some(path), Some(params)) => {
            write_tmesh(path, t)?;
            let q = &t.stats.quality;
            ctx.say(format!(
                "T-mesh: {} hexes ({:?} per level), {} hanging nodes, min scaled Jacobian {:.3}, {} inverted, Hausdorff {:.3} % (sampled boundary distance {:.3} % → {:.3} %)",
                t.stats.hexes,
                t.stats.per_level,
                t.stats.hanging_nodes,
                q.scaled_jacobian.min,
                q.inverted,
                100.0 * t.stats.hausdorff.relative,
                100.0 * t.stats.max_distance_before,
                100.0 * t.stats.max_distance_after,
            ));
            Some(TMeshSummary {
                stats: t.stats.clone(),
                min_scaled_jacobian: q.scaled_jacobian.min,
                mean_scaled_jacobian: q.scaled_jacobian.mean,
                inverted: q.inverted,
                hausdorff_rel: t.stats.hausdorff.relative,
                params,
                output: path.display().to_string(),
            })
        }
        _ => None,
    };
    let seconds = start.elapsed().as_secs_f64();
    let q = &out.quality;
    ctx.say(format!(
        "{name}: {} → {} hexes, min scaled Jacobian {:.3} (mean {:.3}), {} inverted, Hausdorff {:.3} % of the diagonal, {seconds:.2}s",
        match (&polycube, primitive) {
            (Some(p), _) => format!("{} charts, {} corners", p.charts, p.corners),
            (None, "grid") => format!("grid {:?}", out.lattice),
            _ => "torus primitive".into(),
        },
        out.mesh.len(),
        q.scaled_jacobian.min,
        q.scaled_jacobian.mean,
        q.inverted,
        100.0 * out.hausdorff.relative,
    ));
    super::to_report(&Report {
        input: name,
        triangles: mesh.num_faces(),
        hexes: out.mesh.len(),
        vertices: out.mesh.positions.len(),
        min_scaled_jacobian: q.scaled_jacobian.min,
        mean_scaled_jacobian: q.scaled_jacobian.mean,
        max_condition: q.condition.max,
        mean_condition: q.condition.mean,
        inverted: q.inverted,
        scaled_jacobian_histogram: q.scaled_jacobian.histogram.clone(),
        hausdorff_rel: out.hausdorff.relative,
        hausdorff: out.hausdorff,
        primitive,
        polycube,
        attempts: out.attempts.len(),
        stages: out.stages.clone(),
        tmesh,
        params,
        detail: out,
        seconds,
        output: a.output.display().to_string(),
    })
}
