//! `cvtmesh polycube INPUT --method cvt|hbecvt --output-seg SEG.ply`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use geometry::io::Colours;
use mesh_seg::{Method, NormalInit, NormalSegParams};
use polycube::{Corner, PolycubeParams, Violation, polycube_segmentation};
use rayon::prelude::*;
use serde::Serialize;

use crate::outcome::input;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodArg {
    /// Classic CVT of the normals (4.1)–(4.3).
    Cvt,
    /// Harmonic boundary-enhanced CVT (4.4)–(4.9), started from the CVT.
    Hbecvt,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InitArg {
    /// Principal axes of the normals and their opposites.
    Pca,
    /// Normals of six random triangles (--seed).
    Random,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Closed genus-0 triangle surface (.off .obj .ply .stl).
    pub input: PathBuf,
    /// Segmentation method.
    #[arg(long, value_enum, default_value_t = MethodArg::Hbecvt)]
    pub method: MethodArg,
    /// Weight λ of the boundary-enhanced term (4.4) (HBECVT; thesis 0.001–1).
    #[arg(long, default_value_t = 0.1)]
    pub lambda: f64,
    /// Vertex-sharing ring size ω of the boundary-enhanced term.
    #[arg(long, default_value_t = 2)]
    pub omega: usize,
    /// Initial generators.
    #[arg(long, value_enum, default_value_t = InitArg::Pca)]
    pub init: InitArg,
    /// Seed of the random initialisation (the first of --runs).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also run N random initialisations (seeds --seed … --seed+N−1) and report the spread of
    /// their corner counts (SCV, thesis (3.14)): the segmentation with its constraints repaired,
    /// as the thesis counts them (4.2), without building each polycube.
    #[arg(long, value_name = "N")]
    pub runs: Option<usize>,
    /// Count triangles instead of weighing them by area (the thesis' sums).
    #[arg(long)]
    pub count_weighted: bool,
    /// HBECVT: the triangles each generator's update (4.9) sums over: cluster (its own
    /// boundary-enhanced Voronoi cluster, the thesis' algorithm step 2) or all ((4.9) as written).
    #[arg(long, value_enum, default_value = "cluster")]
    pub harmonic_sum: super::segment::HarmonicSumArg,
    /// Segmentation out: the surface with faces coloured by direction (.ply, .obj or .off).
    #[arg(long)]
    pub output_seg: PathBuf,
    /// The polycube out: one polygon per chart (.obj), in the segmentation's frame.
    #[arg(long)]
    pub output_polycube: Option<PathBuf>,
    /// The mapped mesh out: the input's triangles at their polycube positions, coloured by
    /// direction (.ply, .obj or .off).
    #[arg(long)]
    pub output_map: Option<PathBuf>,
    /// A picture out (.png): the segmentation's direction colours on the input, from the front
    /// and the back.
    #[arg(long)]
    pub render: Option<PathBuf>,
    /// Segment a copy of the input deformed toward the axes by this many rounds (0: the input
    /// itself, the thesis; `cvtmesh hexmesh` tries 3 first, see docs/hexmesh.md). The outputs
    /// are on the input; the polycube and the map are those of the copy.
    #[arg(long, default_value_t = 0)]
    pub deform: usize,
    /// The deformation's axes: the input's coordinate axes, or the frame nearest its normals
    /// (ℓ1).
    #[arg(long, value_enum, default_value = "input")]
    pub deform_frame: DeformFrameArg,
    /// Averaging passes of the deformation's rotation field.
    #[arg(long, default_value_t = 100)]
    pub deform_smoothing: usize,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum DeformFrameArg {
    Input,
    L1,
}

#[derive(Serialize)]
struct Distortion {
    area: polycube::Spread,
    angle: polycube::Spread,
}

/// The inverse map checked by a round trip: points spread over every triangle, to the polycube
/// and back.
#[derive(Serialize)]
struct Inverse {
    queries: usize,
    misses: usize,
    /// Largest distance between a point and its round trip, over the bounding-box diagonal.
    max_error_rel: f64,
    /// Building the index and running the queries.
    seconds: f64,
}

#[derive(Serialize)]
struct Runs {
    seeds: Vec<u64>,
    corners: Vec<usize>,
    charts: Vec<usize>,
    /// Whether every constraint of 4.1/5.2 holds after the repairs (the structure and the map
    /// are not built per start).
    constraints_hold: Vec<bool>,
    corners_mean: f64,
    corners_scv: f64,
}

#[derive(Serialize)]
struct Report {
    method: MethodArg,
    triangles: usize,
    charts: usize,
    corners: usize,
    valid: bool,
    violations: Vec<Violation>,
    merges: usize,
    sides_given: usize,
    corner_repairs: usize,
    ears: usize,
    inverted_given_away: usize,
    realisation_merges: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    structure_problem: Option<polycube::StructureProblem>,
    /// Flipped triangles of the map (null without a structure).
    flipped: Option<usize>,
    /// Triangles squashed to (nearly) zero area on the polycube (null without a structure).
    degenerate: Option<usize>,
    tutte_flipped: Option<usize>,
    untangled_charts: Option<usize>,
    distortion: Option<Distortion>,
    inverse: Option<Inverse>,
    min_edge_length: Option<f64>,
    chart_directions: Vec<&'static str>,
    energy: Vec<f64>,
    iterations: [usize; 2],
    converged: bool,
    frame: [[f64; 3]; 3],
    params: PolycubeParams,
    #[serde(skip_serializing_if = "Option::is_none")]
    runs: Option<Runs>,
    corner_vertices: Vec<Corner>,
    seconds: f64,
    output_seg: String,
}

/// Face colours by direction: ±X red, ±Y green, ±Z blue, the − direction lighter (neighbouring
/// charts never share a direction, so the colours tell every chart from its neighbours).
pub fn direction_colours(labels: &[u32]) -> Vec<[u8; 3]> {
    const C: [[u8; 3]; 6] =
        [[214, 39, 40], [255, 152, 150], [44, 160, 44], [152, 223, 138], [31, 119, 180], [174, 199, 232]];
    labels.iter().map(|&l| C[l as usize % 6]).collect()
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    if !matches!(geometry::io::extension(&a.output_seg).as_str(), "ply" | "obj" | "off") {
        return Err(input(format!("{}: the segmentation is written as .ply, .obj or .off", a.output_seg.display())));
    }
    if let Some(f) = &a.render
        && geometry::io::extension(f) != "png"
    {
        return Err(input(format!("--render {}: use .png", f.display())));
    }
    if let Some(p) = &a.output_polycube
        && geometry::io::extension(p) != "obj"
    {
        return Err(input(format!("{}: the polycube is written as .obj (polygons)", p.display())));
    }
    if let Some(p) = &a.output_map
        && !matches!(geometry::io::extension(p).as_str(), "ply" | "obj" | "off")
    {
        return Err(input(format!("{}: the mapped mesh is written as .ply, .obj or .off", p.display())));
    }
    if a.runs == Some(0) {
        return Err(input("--runs must be at least 1"));
    }
    let start = Instant::now();
    let name = a.input.display().to_string();
    let mesh = geometry::io::read_mesh(&a.input).with_context(|| format!("reading {name}"))?;
    let seg = NormalSegParams {
        method: match a.method {
            MethodArg::Cvt => Method::Cvt,
            MethodArg::Hbecvt => Method::Hbecvt,
        },
        lambda: a.lambda,
        omega: a.omega,
        init: match a.init {
            InitArg::Pca => NormalInit::Pca,
            InitArg::Random => NormalInit::Random { seed: a.seed },
        },
        area_weighted: !a.count_weighted,
        harmonic_sum: a.harmonic_sum.into(),
        ..Default::default()
    };
    let deform = polycube::deform::DeformParams {
        iterations: a.deform,
        smoothing: a.deform_smoothing,
        frame: match a.deform_frame {
            DeformFrameArg::Input => polycube::deform::DeformFrame::Input,
            DeformFrameArg::L1 => polycube::deform::DeformFrame::L1,
        },
        ..Default::default()
    };
    let params = PolycubeParams { segmentation: seg, deform, ..Default::default() };
    let out = polycube_segmentation(&mesh, &params).with_context(|| format!("polycube of {name}"))?;
    let colours = Colours::PerFace(direction_colours(&out.labels));
    if (a.output_polycube.is_some() || a.output_map.is_some()) && out.mapping.is_none() {
        let why = match (&out.structure_problem, out.violations.first()) {
            (Some(p), _) => format!("{p:?}"),
            (None, Some(v)) => format!("{v:?}"),
            _ => "unknown".into(),
        };
        return Err(input(format!("{name}: no valid polycube to write ({why})")));
    }
    geometry::io::write_mesh_coloured(&a.output_seg, &mesh, &colours)
        .with_context(|| format!("writing {}", a.output_seg.display()))?;
    if let (Some(path), Some(st)) = (&a.output_polycube, &out.structure) {
        let (pos, polys) = st.polygons();
        geometry::io::obj::write_polygons(path, &pos, &polys).with_context(|| format!("writing {}", path.display()))?;
    }
    if let (Some(path), Some(m)) = (&a.output_map, &out.mapping) {
        let mapped = geometry::TriMesh::new(m.positions.clone(), mesh.triangles.clone());
        geometry::io::write_mesh_coloured(path, &mapped, &colours)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &a.render {
        super::render_views(path, &mesh, &direction_colours(&out.labels))?;
    }
    let runs = match a.runs {
        None => None,
        Some(n) => {
            let seeds: Vec<u64> = (a.seed..a.seed + n as u64).collect();
            let results: Vec<_> = seeds
                .par_iter()
                .map(|&s| {
                    let mut q = params;
                    q.segmentation.init = NormalInit::Random { seed: s };
                    polycube::constrained_segmentation(&mesh, &q).map(|(_, e)| e)
                })
                .collect::<Result<_, _>>()
                .with_context(|| format!("random initialisations of {name}"))?;
            let corners: Vec<usize> = results.iter().map(|r| r.charts.corners.len()).collect();
            let c: Vec<f64> = corners.iter().map(|&c| c as f64).collect();
            Some(Runs {
                corners_mean: c.iter().sum::<f64>() / c.len() as f64,
                corners_scv: cvt_core::scv(&c),
                charts: results.iter().map(|r| r.charts.len()).collect(),
                constraints_hold: results.iter().map(|r| r.violations.is_empty()).collect(),
                corners,
                seeds,
            })
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    ctx.say(format!(
        "{name}: {:?}, {} charts, {} corners, {}{}, {seconds:.3}s",
        a.method,
        out.charts,
        out.corners.len(),
        if out.valid {
            "valid".to_string()
        } else {
            format!("invalid ({} constraints fail)", out.violations.len().max(1))
        },
        out.mapping.as_ref().map_or(String::new(), |m| format!(", {} flipped, {} degenerate", m.flipped, m.degenerate)),
    ));
    if let Some(r) = &runs {
        ctx.say(format!(
            "  {} random starts: corners mean {:.1}, SCV {:.1} %, constraints hold in {}",
            r.corners.len(),
            r.corners_mean,
            r.corners_scv,
            r.constraints_hold.iter().filter(|&&v| v).count()
        ));
    }
    let inverse = {
        let t = Instant::now();
        out.inverse_map(&mesh).map(|inv| {
            let (queries, misses, worst) = inv.round_trip(4);
            Inverse {
                queries,
                misses,
                max_error_rel: worst / mesh.bounding_box().diagonal().max(f64::MIN_POSITIVE),
                seconds: t.elapsed().as_secs_f64(),
            }
        })
    };
    let s = &out.segmentation;
    let mut energy = s.cvt_energy.clone();
    energy.extend(&s.hbecvt_energy);
    super::to_report(&Report {
        method: a.method,
        triangles: mesh.num_faces(),
        charts: out.charts,
        corners: out.corners.len(),
        valid: out.valid,
        violations: out.violations.clone(),
        merges: out.merges,
        sides_given: out.sides_given,
        corner_repairs: out.corner_repairs,
        ears: out.ears,
        inverted_given_away: out.inverted_given_away,
        realisation_merges: out.realisation_merges,
        structure_problem: out.structure_problem.clone(),
        flipped: out.mapping.as_ref().map(|m| m.flipped),
        degenerate: out.mapping.as_ref().map(|m| m.degenerate),
        tutte_flipped: out.mapping.as_ref().map(|m| m.tutte_flipped),
        untangled_charts: out.mapping.as_ref().map(|m| m.untangled_charts),
        distortion: out.mapping.as_ref().map(|m| Distortion { area: m.area, angle: m.angle }),
        inverse,
        min_edge_length: out.structure.as_ref().map(|s| s.min_edge_length),
        chart_directions: out.chart_directions.iter().map(|&d| mesh_seg::DIRECTION_NAMES[d as usize]).collect(),
        energy,
        iterations: s.iterations,
        converged: s.converged,
        frame: s.frame,
        params,
        runs,
        corner_vertices: out.corners.clone(),
        seconds,
        output_seg: a.output_seg.display().to_string(),
    })
}
