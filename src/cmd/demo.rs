//! `cvtmesh demo [--out DIR]`: the main jobs on generated inputs. Grows with each capability.

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::generate::{icosphere, torus};
use geometry::info::surface_info;
use geometry::io::{self, Colours};
use serde::Serialize;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Write the generated inputs and results here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Serialize)]
struct Step {
    name: &'static str,
    output: Option<String>,
    info: geometry::info::SurfaceInfo,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let shapes = [("sphere", icosphere(3)), ("torus", torus(2.0, 0.6, 48, 24))];
    let mut steps = Vec::new();
    for (name, mesh) in shapes {
        let info = surface_info(&mesh)?;
        ctx.say(format!(
            "{name}: {} vertices, {} faces, χ = {}, genus {}, closed {}, area {:.4}, volume {:.4}",
            info.vertices,
            info.faces,
            info.euler,
            info.genus.map_or("undefined".into(), |g| g.to_string()),
            info.closed,
            info.area,
            info.volume.unwrap_or(f64::NAN)
        ));
        let output = match &a.out {
            Some(dir) => {
                // Colour faces by the sign of z so the viewer shows orientation and shading.
                let colours = (0..mesh.num_faces())
                    .map(|f| {
                        if mesh.corners(f).iter().map(|p| p[2]).sum::<f64>() >= 0.0 {
                            [230, 120, 40]
                        } else {
                            [40, 120, 230]
                        }
                    })
                    .collect();
                let path = dir.join(format!("{name}.ply"));
                io::write_mesh_coloured(&path, &mesh, &Colours::PerFace(colours))?;
                ctx.say(format!("  wrote {}", path.display()));
                Some(path.display().to_string())
            }
            None => None,
        };
        steps.push(Step { name, output, info });
    }
    let segmentations = segment_demo(a, ctx)?;
    let superpixels = superpixel_demo(a, ctx)?;
    let eigen = eigen_demo(a, ctx)?;
    let smoothing = smooth_demo(a, ctx)?;
    let polycube = polycube_demo(a, ctx)?;
    let hexmesh = hexmesh_demo(a, ctx)?;
    super::to_report(&serde_json::json!({
        "steps": steps, "segmentations": segmentations, "superpixels": superpixels, "eigen": eigen,
        "smoothing": smoothing, "polycube": polycube, "hexmesh": hexmesh,
    }))
}

#[derive(Serialize)]
struct PolycubeStep {
    charts: usize,
    corners: usize,
    valid: bool,
    flipped: Option<usize>,
    outputs: Vec<String>,
}

/// HBECVT of a stretched sphere's normals into six directions and its polycube — a box: six
/// charts, eight corners, a bijective map (thesis 4.1–4.2).
fn polycube_demo(a: &Args, ctx: &super::Ctx) -> Result<PolycubeStep> {
    let mut mesh = icosphere(4);
    mesh.positions.iter_mut().for_each(|p| *p = [1.5 * p[0], p[1], 0.7 * p[2]]);
    let out = polycube::polycube_segmentation(&mesh, &polycube::PolycubeParams::default())?;
    let flipped = out.mapping.as_ref().map(|m| m.flipped);
    ctx.say(format!(
        "ellipsoid polycube (HBECVT): {} charts, {} corners, valid {}, flipped {}",
        out.charts,
        out.corners.len(),
        out.valid,
        flipped.map_or("-".into(), |f| f.to_string())
    ));
    let mut outputs = Vec::new();
    if let Some(dir) = &a.out {
        let colours = super::polycube::direction_colours(&out.labels);
        let path = dir.join("ellipsoid_polycube_seg.ply");
        io::write_mesh_coloured(&path, &mesh, &Colours::PerFace(colours.clone()))?;
        outputs.push(path.display().to_string());
        if let Some(m) = &out.mapping {
            let path = dir.join("ellipsoid_polycube_map.ply");
            let mapped = geometry::TriMesh::new(m.positions.clone(), mesh.triangles.clone());
            io::write_mesh_coloured(&path, &mapped, &Colours::PerFace(colours))?;
            outputs.push(path.display().to_string());
        }
        for p in &outputs {
            ctx.say(format!("  wrote {p}"));
        }
    }
    Ok(PolycubeStep { charts: out.charts, corners: out.corners.len(), valid: out.valid, flipped, outputs })
}

#[derive(Serialize)]
struct HexStep {
    hexes: usize,
    min_scaled_jacobian: f64,
    mean_scaled_jacobian: f64,
    inverted: usize,
    hausdorff_rel: f64,
    output: Option<String>,
    tmesh: TMeshStep,
    /// The generated torus by the grid-based mesher (no polycube, no torus primitive).
    grid: GridStep,
}

#[derive(Serialize)]
struct GridStep {
    hexes: usize,
    min_scaled_jacobian: f64,
    inverted: usize,
    hausdorff_rel: f64,
    output: Option<String>,
}

#[derive(Serialize)]
struct TMeshStep {
    hexes: usize,
    per_level: Vec<usize>,
    hanging_nodes: usize,
    min_scaled_jacobian: f64,
    inverted: usize,
    hausdorff_rel: f64,
    output: Option<String>,
}

/// An all-hex mesh of the generated sphere through its polycube (a cube): lattice, pillow,
/// optimisation (thesis 4.3), and its volumetric T-mesh; and the generated torus by the
/// grid-based mesher.
/// With `--out`, `name` there written by `write`, said, and its path for the report.
fn write_output(
    a: &Args,
    ctx: &super::Ctx,
    name: &str,
    write: impl FnOnce(&std::path::Path) -> Result<()>,
) -> Result<Option<String>> {
    let Some(dir) = &a.out else { return Ok(None) };
    let path = dir.join(name);
    write(&path)?;
    ctx.say(format!("  wrote {}", path.display()));
    Ok(Some(path.display().to_string()))
}

fn hexmesh_demo(a: &Args, ctx: &super::Ctx) -> Result<HexStep> {
    let mesh = icosphere(3);
    let p = hexmesh::HexParams {
        resolution: hexmesh::Resolution::Hexes(2000),
        tmesh: Some(hexmesh::TMeshParams { tolerance: 0.001, max_levels: 2, ..Default::default() }),
        ..Default::default()
    };
    let (_, out) = hexmesh::hex_mesh(&mesh, &polycube::PolycubeParams::default(), &p)?;
    let q = &out.quality;
    ctx.say(format!(
        "sphere hex mesh: {} hexes, scaled Jacobian min {:.3} mean {:.3}, {} inverted, Hausdorff {:.3} % of the diagonal",
        out.mesh.len(),
        q.scaled_jacobian.min,
        q.scaled_jacobian.mean,
        q.inverted,
        100.0 * out.hausdorff.relative
    ));
    let output =
        write_output(a, ctx, "sphere_hex.vtk", |path| Ok(io::write_cell_mesh(path, &out.mesh.clone().into())?))?;
    let t = out.tmesh.as_ref().ok_or_else(|| anyhow::anyhow!("the T-mesh was not built"))?;
    ctx.say(format!(
        "sphere T-mesh: {} hexes ({:?} per level), {} hanging nodes, scaled Jacobian min {:.3}, Hausdorff {:.3} %",
        t.stats.hexes,
        t.stats.per_level,
        t.stats.hanging_nodes,
        t.stats.quality.scaled_jacobian.min,
        100.0 * t.stats.hausdorff.relative
    ));
    let tmesh_output = write_output(a, ctx, "sphere_tmesh.vtk", |path| super::hexmesh::write_tmesh(path, t))?;
    let tmesh = TMeshStep {
        hexes: t.stats.hexes,
        per_level: t.stats.per_level.clone(),
        hanging_nodes: t.stats.hanging_nodes,
        min_scaled_jacobian: t.stats.quality.scaled_jacobian.min,
        inverted: t.stats.quality.inverted,
        hausdorff_rel: t.stats.hausdorff.relative,
        output: tmesh_output,
    };
    let torus = geometry::generate::torus(2.0, 0.6, 64, 32);
    let gp = hexmesh::HexParams { resolution: hexmesh::Resolution::Hexes(3000), ..Default::default() };
    let g = hexmesh::voxel_hex_mesh(&torus, &gp)?;
    ctx.say(format!(
        "torus grid hex mesh: {} hexes, scaled Jacobian min {:.3}, {} inverted, Hausdorff {:.3} %",
        g.mesh.len(),
        g.quality.scaled_jacobian.min,
        g.quality.inverted,
        100.0 * g.hausdorff.relative
    ));
    let grid_output =
        write_output(a, ctx, "torus_grid_hex.vtk", |path| Ok(io::write_cell_mesh(path, &g.mesh.clone().into())?))?;
    let grid = GridStep {
        hexes: g.mesh.len(),
        min_scaled_jacobian: g.quality.scaled_jacobian.min,
        inverted: g.quality.inverted,
        hausdorff_rel: g.hausdorff.relative,
        output: grid_output,
    };
    Ok(HexStep {
        grid,
        tmesh,
        hexes: out.mesh.len(),
        min_scaled_jacobian: q.scaled_jacobian.min,
        mean_scaled_jacobian: q.scaled_jacobian.mean,
        inverted: q.inverted,
        hausdorff_rel: out.hausdorff.relative,
        output,
    })
}

#[derive(Serialize)]
struct SmoothStep {
    flow: &'static str,
    normal_error_deg: Option<f64>,
    volume_change_rel: Option<f64>,
    min_angle_deg: f64,
    output: Option<String>,
}

/// The noisy cube (normal noise 0.2 × the mean edge) smoothed by the anisotropic GHO flow and
/// by the uniform Laplacian, against the clean cube (thesis 7.3).
fn smooth_demo(a: &Args, ctx: &super::Ctx) -> Result<Vec<SmoothStep>> {
    use geoflow::metrics::Metrics;
    use geoflow::{Flow, SmoothParams, smooth};
    let clean = geometry::generate::box_mesh([2.0, 2.0, 2.0], 16);
    let noisy = geometry::generate::noisy_cube(1);
    let before = Metrics::of(&noisy, &noisy, Some(&clean));
    ctx.say(format!("noisy cube: normal error {:.2}°", before.normal_error_deg.unwrap_or(f64::NAN)));
    let mut out = Vec::new();
    for (flow, name) in [(Flow::GhoAniso, "gho-aniso"), (Flow::Laplacian, "laplacian")] {
        let s = smooth(&noisy, None, &SmoothParams { flow, ..Default::default() })?;
        let m = Metrics::of(&noisy, &s.mesh, Some(&clean));
        ctx.say(format!(
            "  {name}: normal error {:.2}°, volume change {:+.4} %, smallest angle {:.1}°",
            m.normal_error_deg.unwrap_or(f64::NAN),
            100.0 * m.volume_change_rel.unwrap_or(f64::NAN),
            m.min_angle_deg
        ));
        let output = match &a.out {
            Some(dir) => {
                let path = dir.join(format!("cube_{name}.obj"));
                io::write_mesh(&path, &s.mesh)?;
                ctx.say(format!("  wrote {}", path.display()));
                Some(path.display().to_string())
            }
            None => None,
        };
        out.push(SmoothStep {
            flow: name,
            normal_error_deg: m.normal_error_deg,
            volume_change_rel: m.volume_change_rel,
            min_angle_deg: m.min_angle_deg,
            output,
        });
    }
    Ok(out)
}

#[derive(Serialize)]
struct EigenStep {
    /// The sphere's LBO eigenvalues 1–15 (Loop-IGA, fitted limit surface).
    sphere_eigenvalues: Vec<f64>,
    /// Their largest relative error against l(l+1).
    sphere_error: f64,
    /// The same for the cotangent Laplacian.
    cotan_error: f64,
    /// Eigen-space CVT of the torus in its LBO modes 1–2: clusters and feature lines.
    torus_regions: usize,
    torus_feature_lines: usize,
    outputs: Vec<String>,
}

/// The unit sphere's Laplace–Beltrami spectrum, isogeometric against cotangent, and an
/// eigen-space segmentation of the torus (thesis 6.1, 6.2.1).
fn eigen_demo(a: &Args, ctx: &super::Ctx) -> Result<EigenStep> {
    use subdiv_iga::sparse_eigen::EigenParams;
    use subdiv_iga::spectrum::{Operator, SpectrumParams, spectrum};
    let sphere = icosphere(3);
    let modes = |operator| SpectrumParams {
        operator,
        eigen: EigenParams { modes: 16, ..Default::default() },
        ..Default::default()
    };
    let error = |values: &[f64]| {
        (1..16)
            .map(|j| {
                let l = (j as f64).sqrt().floor();
                (values[j] - l * (l + 1.0)).abs() / (l * (l + 1.0))
            })
            .fold(0.0, f64::max)
    };
    let iga = spectrum(&sphere, &modes(Operator::Lbo))?;
    let cot = spectrum(&sphere, &modes(Operator::Cotan))?;
    let (sphere_error, cotan_error) = (error(&iga.eigenvalues), error(&cot.eigenvalues));
    ctx.say(format!(
        "sphere LBO (642 unknowns): eigenvalues 2–16 within {sphere_error:.2e} of l(l+1) (cotangent {cotan_error:.2e}, {:.0}× worse)",
        cotan_error / sphere_error
    ));
    let donut = torus(2.0, 0.6, 48, 24);
    let t = spectrum(
        &donut,
        &SpectrumParams { eigen: EigenParams { modes: 3, ..Default::default() }, ..Default::default() },
    )?;
    let seg = mesh_seg::segment_eigen(
        &donut,
        &t.at_vertices[1..3],
        &mesh_seg::EigenSegParams { clusters: 4, ..Default::default() },
    )?;
    ctx.say(format!(
        "torus in its LBO modes 1–2: {} clusters, {} regions, {} feature lines",
        4, seg.regions, seg.feature_lines
    ));
    let mut outputs = Vec::new();
    if let Some(dir) = &a.out {
        let scalars: Vec<(String, Vec<f64>)> =
            iga.at_vertices.iter().enumerate().map(|(j, m)| (format!("mode_{}", j + 1), m.clone())).collect();
        let path = dir.join("sphere_modes.ply");
        io::write_ply_with_scalars(&path, &sphere, &Colours::None, &scalars)?;
        outputs.push(path.display().to_string());
        let colours: Vec<[u8; 3]> = seg.face_labels.iter().map(|&l| image_seg::render::label_colour(l)).collect();
        let path = dir.join("torus_segments.ply");
        io::write_mesh_coloured(&path, &donut, &Colours::PerFace(colours.clone()))?;
        outputs.push(path.display().to_string());
        let path = dir.join("torus_segments.png");
        super::render_views(&path, &donut, &colours)?;
        outputs.push(path.display().to_string());
        outputs.iter().for_each(|o| ctx.say(format!("  wrote {o}")));
    }
    Ok(EigenStep {
        sphere_eigenvalues: iga.eigenvalues[1..].to_vec(),
        sphere_error,
        cotan_error,
        torus_regions: seg.regions,
        torus_feature_lines: seg.feature_lines,
        outputs,
    })
}

#[derive(Serialize)]
struct SegStep {
    name: &'static str,
    method: image_seg::Method,
    sa: f64,
    dice: Vec<f64>,
    iterations: usize,
    output: Option<String>,
    mesh: Option<TetStep>,
}

/// HEWCVT of the generated two-class image (thesis Fig. 3.2) and of the 64³ phantom, against
/// their truths.
fn segment_demo(a: &Args, ctx: &super::Ctx) -> Result<Vec<SegStep>> {
    use geometry::generate::{nested_phantom, two_class_image};
    use image_seg::{Method, SegParams, evaluate, features::scalar_features, segment};
    let (img, truth) = two_class_image(20261213);
    let (labels, t1) = nested_phantom(20261214);
    let cases = [
        (
            "two-class image",
            img.data.iter().map(|&v| v as f64).collect::<Vec<f64>>(),
            truth.data.iter().map(|&v| v as u32).collect::<Vec<u32>>(),
            [img.dims[0], img.dims[1], 1],
            SegParams { clusters: 2, method: Method::Hewcvt, lambda: 0.005, omega: 4, ..Default::default() },
        ),
        (
            "phantom volume",
            t1.grid.data.clone(),
            labels.grid.data.iter().map(|&v| v as u32).collect(),
            t1.grid.dims,
            SegParams { clusters: 4, method: Method::Hewcvt, lambda: 0.005, omega: 2, ..Default::default() },
        ),
    ];
    let mut out = Vec::new();
    for (name, data, truth, dims, p) in cases {
        let f = scalar_features(&data)?;
        let seg = segment(&f, 1, dims, &p, &cvt_core::Silent)?;
        let m = evaluate(&seg.labels, &truth, dims, 2)?;
        ctx.say(format!(
            "{name}: HEWCVT L={} → SA {:.4}, Dice {:?}, {} iterations",
            p.clusters,
            m.sa,
            round(&m.dice),
            seg.iterations
        ));
        let output = match &a.out {
            Some(dir) if dims[2] == 1 => {
                let base = image_seg::render::features_to_rgb(&f, 1, [dims[0], dims[1]]);
                let path = dir.join("two_class_hewcvt.png");
                io::image::write_png_rgb8(&path, &image_seg::render::overlay(&base, &seg.labels))?;
                ctx.say(format!("  wrote {}", path.display()));
                Some(path.display().to_string())
            }
            Some(dir) => {
                let path = dir.join("phantom_hewcvt.nii.gz");
                super::labels_io::write_labels(&path, &seg.labels, dims, t1.grid.spacing, t1.grid.origin)?;
                ctx.say(format!("  wrote {}", path.display()));
                Some(path.display().to_string())
            }
            None => None,
        };
        let mesh = if dims[2] > 1 { Some(tet_demo(&seg.labels, &t1.grid, a, ctx)?) } else { None };
        out.push(SegStep { name, method: p.method, sa: m.sa, dice: m.dice, iterations: seg.iterations, output, mesh });
    }
    Ok(out)
}

#[derive(Serialize)]
struct SuperpixelStep {
    superpixels: usize,
    br: f64,
    ue: f64,
    co: f64,
    output: Option<String>,
}

/// Adaptive superpixels (thesis 3.3) of the noisy two-class image, against its truth.
fn superpixel_demo(a: &Args, ctx: &super::Ctx) -> Result<SuperpixelStep> {
    let (img, truth) = geometry::generate::two_class_image(20261215);
    let rgb: Vec<[f64; 3]> = img.data.iter().map(|&v| [v as f64 / 255.0; 3]).collect();
    let lab = superpixel::LabImage::from_srgb(img.dims, &rgb)?;
    let mut p = superpixel::AdaptiveParams { count: Some(150), ..Default::default() };
    // σ = 30 noise: the thesis' λ for its noisy brain image (Table 3.4) rather than 0.01.
    p.local.lambda = 0.1;
    let sp = superpixel::superpixels(&lab, &p, false)?;
    let truth: Vec<u32> = truth.data.iter().map(|&v| v as u32).collect();
    let m = superpixel::evaluate(&sp.labels, &truth, img.dims, 2)?;
    ctx.say(format!(
        "two-class image: {} adaptive superpixels, BR@2 {:.4}, UE {:.4}, CO {:.3}",
        sp.superpixels, m.br, m.ue, m.co
    ));
    let output = match &a.out {
        Some(dir) => {
            let base = img.map(|&v| [v; 3]);
            let path = dir.join("two_class_superpixels.png");
            io::image::write_png_rgb8(&path, &superpixel::render::boundary_overlay(&base, &sp.labels))?;
            ctx.say(format!("  wrote {}", path.display()));
            Some(path.display().to_string())
        }
        None => None,
    };
    Ok(SuperpixelStep { superpixels: sp.superpixels, br: m.br, ue: m.ue, co: m.co, output })
}

#[derive(Serialize)]
struct TetStep {
    tets: usize,
    inverted: usize,
    min_dihedral: f64,
    conforming: bool,
    closed_material_surfaces: bool,
    output: Option<String>,
}

/// The segmented phantom → a conforming tet mesh by dual contouring (thesis 7.2), improved
/// (7.3): materials back to their voxel volumes, dihedral angles inside 15°–165°.
fn tet_demo(labels: &[u32], like: &geometry::Grid3<f64>, a: &Args, ctx: &super::Ctx) -> Result<TetStep> {
    let grid = geometry::Grid3 { dims: like.dims, spacing: like.spacing, origin: like.origin, data: labels.to_vec() };
    let mut out = tetmesh::dual_contour(&grid, &tetmesh::DcParams::default())?;
    // As `cvtmesh tetmesh --improve` does: pinches resolved first, the improvement's volume
    // correction gives back what the relabelling moves.
    let manifold = tetmesh::make_manifold(&mut out.mesh, 30);
    let mut targets = tetmesh::voxel_volumes(&grid);
    targets.remove(&0);
    targets.retain(|l, _| out.mesh.labels.contains(l));
    tetmesh::improve(&mut out.mesh, &targets, &tetmesh::ImproveParams::default());
    let m = tetmesh::mesh_metrics(&out.mesh, &grid);
    let q = &m.quality;
    let conformity = tetmesh::check_conformity(&out.mesh);
    let conforming = conformity.faces_match();
    let closed_material_surfaces = conformity.materials.iter().all(|s| s.is_closed_manifold());
    ctx.say(format!(
        "  → improved tet mesh: {} tets, dihedral {:.2}°–{:.2}°, inverted {}, conforming {conforming}, closed material surfaces {closed_material_surfaces} ({} tets relabelled), worst material volume {:+.3}% of its voxels",
        out.mesh.len(),
        q.dihedral.min,
        q.dihedral.max,
        q.inverted,
        manifold.relabelled.iter().sum::<usize>(),
        100.0 * m.max_relative_volume_difference()
    ));
    let output = match &a.out {
        Some(dir) => {
            let path = dir.join("phantom_tets.vtk");
            // binary VTK: a 64³ phantom gives ~0.8 M tets, too many for a quick ASCII write
            let cells: geometry::CellMesh = out.mesh.clone().into();
            io::atomic::write_atomic(&path, |w| io::vtk::write_binary(w, &cells))?;
            ctx.say(format!("  wrote {}", path.display()));
            Some(path.display().to_string())
        }
        None => None,
    };
    Ok(TetStep {
        tets: out.mesh.len(),
        inverted: q.inverted,
        min_dihedral: q.dihedral.min,
        conforming,
        closed_material_surfaces,
        output,
    })
}

fn round(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| (x * 1e4).round() / 1e4).collect()
}
