//! Surface → polycube → lattice → uniform hexes → pillowing → optimisation, with the
//! diagnostics of every stage.

use std::time::Instant;

use geometry::closest::TriangleBvh;
use geometry::quality::{HexQuality, hex_mesh_quality, hex_min_jacobian};
use geometry::vec3::{norm, scale, sub};
use geometry::{HexMesh, QuadMesh, TriMesh};
use polycube::{PolycubeParams, PolycubeSegmentation, polycube_segmentation};
use serde::{Deserialize, Serialize};

use crate::attempts::{Attempt, Mesher, PolycubeChoice, Targets};
use crate::error::HexError;
use crate::lattice::Lattice;
use crate::metrics::{Hausdorff, hausdorff};
use crate::optimise::{Freedom, OptimiseParams, OptimiseStats, Surface, optimise};
use crate::pillow::pillow;
use crate::placement::{boundary_nodes, harmonic_interior, sharp_edges};
use crate::surface::{QuadOptimiseParams, SurfaceStats, optimise_quads, smooth_surface};
use crate::tmesh::{TMesh, TMeshParams};
use crate::uniform::GridMesh;

/// How fine the lattice is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Resolution {
    /// About this many hexes before pillowing (the cell size from the polycube's volume,
    /// corrected once after a first count).
    Hexes(usize),
    /// This many cells along the polycube's longest axis.
    Cells(usize),
    /// Cells of this size (polycube units, which are the input's: the polycube's frame is a
    /// rotation).
    Size(f64),
}

/// Parameters of the hex mesher.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct HexParams {
    /// The lattice.
    pub resolution: Resolution,
    /// One layer of hexes along the boundary.
    pub pillow: bool,
    /// How deep the pillow layer's inner nodes sit under their boundary node, in units of its
    /// mean boundary edge length.
    pub pillow_depth: f64,
    /// Polycube edges where the input's normals turn by more than this (degrees, mean over
    /// the edge) are features: their nodes stay on them (not where the polycube stretches
    /// the edge, [`crate::placement::STRETCH`]; see [`crate::placement::sharp_edges`]).
    pub feature_angle: f64,
    /// Relaxation of the boundary quads on the surface before the interior is placed
    /// (iterations; 0: none).
    pub surface_iterations: usize,
    /// Then the optimisation of the boundary quads' worst corners on the surface.
    pub surface_optimise: QuadOptimiseParams,
    /// Optimisation of the minimum scaled Jacobian (passes 0: none).
    pub optimise: OptimiseParams,
    /// The volumetric T-mesh of the finished mesh too (None: not built).
    pub tmesh: Option<TMeshParams>,
    /// Which polycubes [`hex_mesh`] meshes ([`crate::attempts`]).
    pub polycube_choice: PolycubeChoice,
    /// What a mesh must reach for the choice to stop trying.
    pub targets: Targets,
    /// Polycubes, the grid, or the grid when no polycube's mesh meets the targets.
    pub mesher: Mesher,
    /// The grid-based mesher's grid shifted by this fraction of a cell along every axis
    /// ([`crate::voxel_hex_mesh`]; [`hex_mesh`] tries [`crate::voxel::GRID_SHIFTS`] instead).
    pub grid_shift: f64,
}

impl Default for HexParams {
    fn default() -> Self {
        HexParams {
            resolution: Resolution::Hexes(30_000),
            pillow: true,
            pillow_depth: 0.5,
            feature_angle: 60.0,
            surface_iterations: 50,
            surface_optimise: QuadOptimiseParams::default(),
            optimise: OptimiseParams::default(),
            tmesh: None,
            polycube_choice: PolycubeChoice::Auto,
            targets: Targets::default(),
            mesher: Mesher::Auto,
            grid_shift: 0.0,
        }
    }
}

/// Minimum scaled Jacobian and inverted hexes after one stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StageQuality {
    /// Hexes.
    pub hexes: usize,
    /// Minimum scaled Jacobian.
    pub min_scaled_jacobian: f64,
    /// Hexes with a non-positive Jacobian somewhere.
    pub inverted: usize,
}

pub(crate) fn stage(mesh: &[[f64; 3]], hexes: &[[u32; 8]]) -> StageQuality {
    use rayon::prelude::*;
    let (min, inverted) = hexes
        .par_iter()
        .map(|h| {
            let c = h.map(|v| mesh[v as usize]);
            (geometry::quality::hex_scaled_jacobian(&c), usize::from(!(hex_min_jacobian(&c) > 0.0)))
        })
        .reduce(|| (f64::INFINITY, 0), |a, b| (a.0.min(b.0), a.1 + b.1));
    StageQuality { hexes: hexes.len(), min_scaled_jacobian: min, inverted }
}

/// A hex mesh with its diagnostics.
#[derive(Debug, Clone, Serialize)]
pub struct HexOutput {
    /// The mesh (input coordinates, VTK order).
    #[serde(skip)]
    pub mesh: HexMesh,
    /// Its boundary quads (counter-clockwise from outside), on the input surface.
    #[serde(skip)]
    pub boundary: QuadMesh,
    /// Lattice cells along each axis.
    pub lattice: [usize; 3],
    /// Cell size (polycube units).
    pub cell: f64,
    /// Quality of the uniform mesh, after pillowing, after optimisation.
    pub stages: Vec<(String, StageQuality)>,
    /// Quality of the result.
    pub quality: HexQuality,
    /// Distance between its boundary and the input.
    pub hausdorff: Hausdorff,
    /// What the optimisation did (None without it).
    pub optimise: Option<OptimiseStats>,
    /// The boundary quads' relaxation on the surface.
    pub surface: SurfaceStats,
    /// Moves kept by the boundary quads' optimisation.
    pub surface_moves: usize,
    /// Which polycube edges were held as features.
    pub features: crate::placement::Features,
    /// CG iterations of the harmonic interior.
    pub harmonic_iterations: usize,
    /// The volumetric T-mesh, when asked for.
    #[serde(skip)]
    pub tmesh: Option<TMesh>,
    /// Seconds per stage: lattice, placement, pillow, optimise, metrics.
    pub seconds: Vec<(String, f64)>,
    /// The polycubes [`hex_mesh`] tried, in order (empty from [`hex_mesh_from_polycube`]).
    pub attempts: Vec<Attempt>,
    /// What the grid-based mesher did to its cells (None from a polycube or the torus).
    pub grid: Option<crate::voxel::GridStats>,
}

/// The cell size for a resolution, from the polycube's extent and volume.
fn cell_size(st: &polycube::Structure, direction: &[u32], r: Resolution) -> Result<f64, HexError> {
    let (corners, _) = st.polygons();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &corners {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let longest = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    match r {
        Resolution::Size(h) if h > 0.0 && h.is_finite() => Ok(h),
        Resolution::Size(h) => Err(HexError::InvalidParameter { name: "size", message: format!("{h} (must be > 0)") }),
        Resolution::Cells(n) if n >= 1 => Ok(longest / n as f64),
        Resolution::Hexes(n) if n >= 1 => {
            // Volume from a coarse lattice, then the size that gives n cells.
            let coarse = longest / 32.0;
            let l = Lattice::new(st, direction, coarse)?;
            let v = l.count() as f64 * coarse.powi(3);
            Ok((v / n as f64).cbrt())
        }
        _ => Err(HexError::InvalidParameter { name: "resolution", message: "must be at least 1".into() }),
    }
}

/// Hex meshes `mesh` through its polycube `pc` (which must be valid).
pub fn hex_mesh_from_polycube(mesh: &TriMesh, pc: &PolycubeSegmentation, p: &HexParams) -> Result<HexOutput, HexError> {
    if !(p.pillow_depth > 0.0 && p.pillow_depth < 1.0) {
        return Err(HexError::InvalidParameter {
            name: "pillow depth",
            message: format!("{} (must be in (0, 1))", p.pillow_depth),
        });
    }
    let o = &p.optimise;
    let q = &p.surface_optimise;
    for (name, k) in [("optimise sharpness", o.sharpness), ("surface sharpness", q.sharpness)] {
        if !(k > 0.0 && k.is_finite()) {
            return Err(HexError::InvalidParameter { name, message: format!("{k} (must be > 0)") });
        }
    }
    if !(o.coverage >= 0.0 && o.coverage < 1.0) {
        return Err(HexError::InvalidParameter {
            name: "coverage",
            message: format!("{} (must be in [0, 1), relative to the bounding-box diagonal)", o.coverage),
        });
    }
    for (name, f) in [
        ("optimise floor", o.floor),
        ("surface floor", q.floor),
        ("coverage floor", o.coverage_floor),
        ("coverage hard floor", o.coverage_hard_floor),
        ("coverage ratio floor", o.coverage_ratio_floor),
    ] {
        if !(f > 0.0 && f <= 1.0) {
            return Err(HexError::InvalidParameter { name, message: format!("{f} (must be in (0, 1])") });
        }
    }
    if let Some(t) = &p.tmesh {
        t.validate()?;
    }
    if !(p.feature_angle >= 0.0 && p.feature_angle <= 180.0) {
        return Err(HexError::InvalidParameter {
            name: "feature angle",
            message: format!("{} (must be in [0, 180] degrees)", p.feature_angle),
        });
    }
    let (Some(st), true) = (pc.structure.as_ref(), pc.valid) else {
        let why = match (&pc.structure_problem, pc.violations.first()) {
            (Some(sp), _) => format!("{sp:?}"),
            (None, Some(v)) => format!("{v:?}"),
            _ => "no structure".into(),
        };
        return Err(HexError::InvalidPolycube(why));
    };
    if let Some(m) = &pc.mapping
        && (m.flipped > 0 || m.degenerate > 0)
    {
        return Err(HexError::InvalidPolycube(format!(
            "its map has {} flipped and {} degenerate triangles",
            m.flipped, m.degenerate
        )));
    }
    let inverse = pc.inverse_map(mesh).ok_or_else(|| HexError::InvalidPolycube("no map".into()))?;
    let mut seconds = Vec::new();
    let mut t = Instant::now();
    let mut lap = |name: &str, t: &mut Instant| {
        seconds.push((name.to_string(), t.elapsed().as_secs_f64()));
        *t = Instant::now();
    };
    let mut cell = cell_size(st, &pc.chart_directions, p.resolution)?;
    let mut lattice = Lattice::new(st, &pc.chart_directions, cell)?;
    if let Resolution::Hexes(n) = p.resolution {
        // The quantisation's minimum steps add cells, more where the polycube has many thin
        // parts (a deformed armadillo's first lattice had 17 000 cells for 30 000 asked after
        // one correction): correct the size until the count is within 10 %, four times at most.
        for _ in 0..4 {
            let ratio = lattice.count() as f64 / n as f64;
            if (0.9..=1.1).contains(&ratio) {
                break;
            }
            cell *= ratio.cbrt();
            lattice = Lattice::new(st, &pc.chart_directions, cell)?;
        }
    }
    let grid = GridMesh::new(&lattice)?;
    lap("lattice", &mut t);
    let features = sharp_edges(mesh, st, p.feature_angle.to_radians())?;
    let (fixed, mut nodes) = boundary_nodes(&grid, &lattice, &inverse, st, &features)?;
    let bvh = TriangleBvh::new(mesh);
    let mut surface_pos: Vec<[f64; 3]> = fixed.iter().map(|p| p.unwrap_or([0.0; 3])).collect();
    let surface = smooth_surface(
        &mut surface_pos,
        &mut nodes,
        &grid.quads,
        mesh,
        &bvh,
        Some((&pc.chart_of_face, &inverse)),
        p.surface_iterations,
        0.5,
    );
    let surface_moves = optimise_quads(
        &mut surface_pos,
        &mut nodes,
        &grid.quads,
        &Surface { bvh: &bvh, mesh, inverse: Some(&inverse) },
        &p.surface_optimise,
    );
    let fixed: Vec<Option<[f64; 3]>> = nodes.iter().zip(&surface_pos).map(|(b, &x)| b.as_ref().map(|_| x)).collect();
    let (positions, harmonic_iterations) = harmonic_interior(&grid.hexes, &fixed);
    lap("placement", &mut t);
    let f =
        finish(mesh, &bvh, positions, grid.hexes.clone(), grid.quads.clone(), nodes, Some(&inverse), p, &mut seconds)?;
    let placed =
        Placed { lattice: lattice.dims, cell, surface, surface_moves, features, harmonic_iterations, grid: None };
    Ok(f.output(placed, seconds))
}

/// What [`finish`] returns.
pub(crate) struct Finished {
    pub mesh: HexMesh,
    pub boundary: QuadMesh,
    pub stages: Vec<(String, StageQuality)>,
    pub quality: HexQuality,
    pub hausdorff: Hausdorff,
    pub optimise: Option<OptimiseStats>,
    pub tmesh: Option<TMesh>,
}

/// What a mesher did before [`finish`], for its [`HexOutput`].
pub(crate) struct Placed {
    pub lattice: [usize; 3],
    pub cell: f64,
    pub surface: SurfaceStats,
    pub surface_moves: usize,
    pub features: crate::placement::Features,
    pub harmonic_iterations: usize,
    pub grid: Option<crate::voxel::GridStats>,
}

impl Finished {
    /// The output of a mesh placed as `placed` (no attempts: [`hex_mesh`] adds them).
    pub(crate) fn output(self, placed: Placed, seconds: Vec<(String, f64)>) -> HexOutput {
        HexOutput {
            mesh: self.mesh,
            boundary: self.boundary,
            lattice: placed.lattice,
            cell: placed.cell,
            stages: self.stages,
            quality: self.quality,
            hausdorff: self.hausdorff,
            optimise: self.optimise,
            surface: placed.surface,
            surface_moves: placed.surface_moves,
            features: placed.features,
            harmonic_iterations: placed.harmonic_iterations,
            tmesh: self.tmesh,
            seconds,
            attempts: Vec::new(),
            grid: placed.grid,
        }
    }
}

/// The stages every hex mesh goes through once its nodes are placed: orientation, pillowing,
/// optimisation, metrics, the T-mesh when asked for (`nodes`: each boundary node's freedom,
/// None inside).
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish(
    mesh: &TriMesh,
    bvh: &TriangleBvh,
    mut positions: Vec<[f64; 3]>,
    mut hexes: Vec<[u32; 8]>,
    mut quads: Vec<[u32; 4]>,
    nodes: Vec<Option<crate::placement::BoundaryNode>>,
    inverse: Option<&polycube::InverseMap>,
    p: &HexParams,
    seconds: &mut Vec<(String, f64)>,
) -> Result<Finished, HexError> {
    let mut t = Instant::now();
    let mut lap = |name: &str, t: &mut Instant| {
        seconds.push((name.to_string(), t.elapsed().as_secs_f64()));
        *t = Instant::now();
    };
    orient(&positions, &mut hexes, &mut quads);
    let mut stages = vec![("uniform".to_string(), stage(&positions, &hexes))];
    let mut freedom: Vec<Freedom> = nodes.into_iter().map(|b| b.map_or(Freedom::Interior, Freedom::Surface)).collect();
    if p.pillow {
        // Half a boundary edge deep, but no deeper than 0.4 of the way to the medial surface
        // below the node: in a part one or two cells thick the pillows from both sides would
        // otherwise flatten the hexes between them.
        let depth = |x: [f64; 3], n: [f64; 3], l: f64| {
            let want = p.pillow_depth * l;
            // Clear at depth s unless the nearest surface point from there is another sheet:
            // nearer than 0.9 s and not near the node (at a convex edge or corner it is a
            // neighbouring face of the node's own, nearer than s but close by).
            let clear = |s: f64| {
                bvh.nearest(sub(x, scale(n, s))).is_none_or(|(d, _, y)| d >= 0.9 * s || norm(sub(y, x)) <= 1.5 * s)
            };
            if clear(2.5 * want) {
                return want;
            }
            let (mut lo, mut hi) = (0.0, 2.5 * want);
            for _ in 0..10 {
                let mid = 0.5 * (lo + hi);
                if clear(mid) { lo = mid } else { hi = mid }
            }
            want.min(0.4 * lo).max(0.05 * want)
        };
        let pl = pillow(&positions, &hexes, &quads, &depth);
        positions = pl.positions;
        hexes = pl.hexes;
        freedom.resize(positions.len(), Freedom::Interior);
        stages.push(("pillowed".to_string(), stage(&positions, &hexes)));
    }
    lap("pillow", &mut t);
    let o = &p.optimise;
    let optimise_stats = (o.untangle_passes + o.passes + o.tail_passes + o.coverage_passes > 0).then(|| {
        let surface = Surface { bvh, mesh, inverse };
        let s = optimise(&mut positions, &hexes, &mut freedom, &surface, &p.optimise);
        stages.push(("optimised".to_string(), stage(&positions, &hexes)));
        s
    });
    lap("optimise", &mut t);
    let hex = HexMesh::new(positions, hexes);
    let quality = hex_mesh_quality(&hex);
    let hd = hausdorff(&hex.positions, &quads, mesh, bvh);
    lap("metrics", &mut t);
    let tmesh = p
        .tmesh
        .map(|tp| {
            crate::tmesh::tmesh(&hex.positions, &hex.cells, &quads, &freedom, mesh, bvh, inverse, &tp, &p.optimise)
        })
        .transpose()?;
    if tmesh.is_some() {
        lap("tmesh", &mut t);
    }
    let boundary = QuadMesh::new(hex.positions.clone(), quads);
    Ok(Finished { mesh: hex, boundary, stages, quality, hausdorff: hd, optimise: optimise_stats, tmesh })
}

/// Turns every hex (and boundary quad) over when the whole mesh has negative volume: a lattice
/// order is right-handed in its own coordinates, and a mirrored frame would make every hex
/// inside out.
pub(crate) fn orient(positions: &[[f64; 3]], hexes: &mut [[u32; 8]], quads: &mut [[u32; 4]]) {
    let total: f64 = hexes.iter().map(|h| signed_volume(&h.map(|v| positions[v as usize]))).sum();
    if total < 0.0 {
        for h in hexes.iter_mut() {
            *h = [h[1], h[0], h[3], h[2], h[5], h[4], h[7], h[6]];
        }
        for q in quads.iter_mut() {
            q.reverse();
        }
    }
}

/// Signed volume of a hex (sum of its five-tet split's signed volumes; positive for a
/// right-handed hex).
fn signed_volume(x: &[[f64; 3]; 8]) -> f64 {
    const TETS: [[usize; 4]; 5] = [[0, 1, 3, 4], [1, 2, 3, 6], [1, 4, 5, 6], [3, 4, 6, 7], [1, 3, 4, 6]];
    TETS.iter().map(|t| geometry::quality::tet_signed_volume(&t.map(|i| x[i]))).sum()
}

/// The whole pipeline: the polycube of `mesh` (`polycube` parameters), then its hex mesh.
///
/// With [`HexParams::polycube_choice`] `Auto` (the default) several polycubes are meshed in
/// turn until one meets [`HexParams::targets`] ([`crate::attempts`]); a genus-1 surface goes to
/// the torus primitive instead ([`crate::torus`]). With [`HexParams::mesher`] `Auto` (the
/// default) the grid-based mesher ([`crate::voxel`]) is tried when none of those meets the
/// targets or they refuse the surface's genus, and the best mesh is kept. `HexOutput::attempts`
/// says what each gave; the polycube returned is the kept mesh's (None for the torus' and the
/// grid's). Errors about the input or the parameters come from the first attempt; when nothing
/// could be meshed, the error is that of the input's own polycube, or the grid's where the
/// polycube or the torus primitive refused the surface (or with [`Mesher::Grid`]).
pub fn hex_mesh(
    mesh: &TriMesh,
    polycube: &PolycubeParams,
    p: &HexParams,
) -> Result<(Option<PolycubeSegmentation>, HexOutput), HexError> {
    use crate::attempts::{Figures, Method, candidates, failed, is_final, meshed};
    let mut records = Vec::new();
    let mut errors: Vec<(bool, HexError)> = Vec::new();
    type Best = Option<(Option<PolycubeSegmentation>, HexOutput, usize)>;
    let keep = |pc: Option<PolycubeSegmentation>, out: HexOutput, at: usize, best: &mut Best| {
        if best.as_ref().is_none_or(|(_, b, _)| Figures::of(&out).better(&Figures::of(b), &p.targets)) {
            *best = Some((pc, out, at));
        }
    };
    let mut best: Best = None;
    // A genus the thesis' meshers do not take: only the grid can (Auto), or the first
    // attempt's error is the answer (Polycube).
    let mut refused = false;
    let genus = geometry::Topology::new(mesh).ok().and_then(|t| t.genus());
    if p.mesher != Mesher::Grid && genus == Some(1) {
        let t = Instant::now();
        match crate::torus::torus_hex_mesh(mesh, p) {
            Ok(out) => {
                records.push(meshed(Method::Torus, None, &out, &p.targets, t.elapsed().as_secs_f64()));
                keep(None, out, records.len() - 1, &mut best);
            }
            Err(e @ HexError::Unsupported(_)) if p.mesher == Mesher::Auto => {
                records.push(failed(Method::Torus, None, &e, t.elapsed().as_secs_f64()));
                errors.push((false, e));
                refused = true;
            }
            Err(e) => return Err(e),
        }
    } else if p.mesher != Mesher::Grid {
        for cand in candidates(polycube, p.polycube_choice) {
            let t = Instant::now();
            let result = polycube_segmentation(mesh, &cand)
                .map_err(HexError::from)
                .and_then(|pc| hex_mesh_from_polycube(mesh, &pc, p).map(|out| (pc, out)));
            let seconds = t.elapsed().as_secs_f64();
            match result {
                Err(e @ HexError::Polycube(polycube::PolycubeError::Genus { .. })) if p.mesher == Mesher::Auto => {
                    records.push(failed(Method::Polycube, Some(cand.deform), &e, seconds));
                    errors.push((false, e));
                    refused = true;
                    break;
                }
                Err(e) if is_final(&e) => return Err(e),
                Err(e) => {
                    records.push(failed(Method::Polycube, Some(cand.deform), &e, seconds));
                    errors.push((cand.deform.iterations == 0, e));
                }
                Ok((pc, out)) => {
                    let record = meshed(Method::Polycube, Some((cand.deform, pc.charts)), &out, &p.targets, seconds);
                    let done = record.meets;
                    records.push(record);
                    keep(Some(pc), out, records.len() - 1, &mut best);
                    if done {
                        break;
                    }
                }
            }
        }
    }
    let met = records.iter().any(|r| r.meets);
    if p.mesher == Mesher::Grid || (p.mesher == Mesher::Auto && (!met || refused)) {
        for shift in crate::voxel::GRID_SHIFTS {
            let t = Instant::now();
            let shifted = HexParams { grid_shift: shift, ..*p };
            match crate::voxel::voxel_hex_mesh(mesh, &shifted) {
                Err(e) if is_final(&e) => return Err(e),
                Err(e) => {
                    let mut record = failed(Method::Grid, None, &e, t.elapsed().as_secs_f64());
                    record.grid_shift = Some(shift);
                    records.push(record);
                    // Where the thesis' meshers refused the surface (or were not asked), the
                    // grid's is the error that matters.
                    errors.push((refused || p.mesher == Mesher::Grid, e));
                }
                Ok(out) => {
                    let mut record = meshed(Method::Grid, None, &out, &p.targets, t.elapsed().as_secs_f64());
                    record.grid_shift = Some(shift);
                    let done = record.meets;
                    records.push(record);
                    keep(None, out, records.len() - 1, &mut best);
                    if done {
                        break;
                    }
                }
            }
        }
    }
    match best {
        Some((pc, mut out, i)) => {
            records[i].kept = true;
            out.attempts = records;
            Ok((pc, out))
        }
        None => {
            let i = errors.iter().position(|(own, _)| *own).unwrap_or(0);
            Err(errors.swap_remove(i).1)
        }
    }
}
