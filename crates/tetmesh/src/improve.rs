//! Quality improvement of a multi-material tet mesh (thesis 7.3): interface smoothing, volume
//! correction, optimisation-based smoothing, then a second volume correction and optimisation to
//! repair what the first correction cost; face swaps and edge removals inside the materials
//! and another optimisation; for tets still missing the targets, a last optimisation with the
//! interface vertices free in 3D and a final volume correction. Only the swaps change the
//! connectivity (never the vertices or the interfaces); every vertex move
//! goes through [`crate::guard`], so no tet ever inverts and no tet gets worse against the
//! targets.

use crate::faces::{classify_faces, vertex_stars};
use crate::guard::Targets;
use crate::optimise::{Freedom, OptimiseParams, OptimiseStats, bad_tets, optimise_vertices};
use crate::smooth::{SmoothParams, SmoothStats, smooth_interfaces};
use crate::swap::{SwapParams, SwapStats, swap_tets};
use crate::vertex_class::{VertexClass, classify_vertices, sheet_normals};
use crate::volume::{VolumeParams, VolumeStats, correct_volumes};
use geometry::TetMesh;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::time::Instant;

/// Parameters of [`improve`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct ImproveParams {
    /// Quality targets.
    pub targets: Targets,
    /// Interface smoothing.
    pub smooth: SmoothParams,
    /// Volume correction.
    pub volume: VolumeParams,
    /// Optimisation-based smoothing.
    pub optimise: OptimiseParams,
    /// Face swapping and edge removal.
    pub swap: SwapParams,
    /// Hold the outer boundary fixed (a meshed background's box); otherwise it is an interface
    /// with the outside like any other.
    pub fix_boundary: bool,
}

/// What [`improve`] did, stage by stage.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ImproveStats {
    /// Vertices free in 3D.
    pub interior_vertices: usize,
    /// Vertices on an interface sheet.
    pub sheet_vertices: usize,
    /// Vertices on a triple line.
    pub line_vertices: usize,
    /// Vertices where four or more labels meet.
    pub junction_vertices: usize,
    /// Vertices that never move (a fixed outer boundary).
    pub fixed_vertices: usize,
    /// Interface smoothing.
    pub smooth: SmoothStats,
    /// First volume correction.
    pub volume: VolumeStats,
    /// First optimisation.
    pub optimise: OptimiseStats,
    /// Second volume correction.
    pub volume_again: VolumeStats,
    /// Second optimisation.
    pub optimise_again: OptimiseStats,
    /// Face swaps and edge removals.
    pub swap: SwapStats,
    /// Optimisation after the swaps.
    pub optimise_after_swap: OptimiseStats,
    /// Optimisation with every vertex free, for the tets still missing the targets.
    pub rescue: OptimiseStats,
    /// Volume correction after the rescue.
    pub volume_final: VolumeStats,
    /// Wall-clock seconds per stage: setup, smoothing, volume, optimisation, volume,
    /// optimisation, swaps (with the optimisation after them), rescue, volume.
    pub stage_seconds: [f64; 9],
    /// Total wall-clock seconds.
    pub seconds: f64,
}

/// Improves `mesh` in place (see the module docs). `target_volumes`: label → the volume it
/// should have (the voxel volume of that label); labels without one absorb the corrections.
pub fn improve(mesh: &mut TetMesh, target_volumes: &BTreeMap<i32, f64>, p: &ImproveParams) -> ImproveStats {
    let start = Instant::now();
    let mut lap = Instant::now();
    let mut stats = ImproveStats::default();
    let mut split = |i: usize, stats: &mut ImproveStats| {
        stats.stage_seconds[i] = lap.elapsed().as_secs_f64();
        lap = Instant::now();
    };
    let th = p.targets.thresholds();
    let stars = vertex_stars(mesh);
    let faces = classify_faces(mesh, &stars);
    let classes = classify_vertices(mesh, &stars, &faces, p.fix_boundary);
    for c in &classes.class {
        match c {
            VertexClass::Interior => stats.interior_vertices += 1,
            VertexClass::Sheet(_) => stats.sheet_vertices += 1,
            VertexClass::Line(_) => stats.line_vertices += 1,
            VertexClass::Junction => stats.junction_vertices += 1,
            VertexClass::Fixed => stats.fixed_vertices += 1,
        }
    }
    split(0, &mut stats);
    stats.smooth = smooth_interfaces(mesh, &stars, &classes, &p.smooth, &th);
    split(1, &mut stats);
    stats.volume = correct_volumes(mesh, &stars, &classes, target_volumes, &p.volume, &th);
    split(2, &mut stats);
    // Guarded moves never make a tet bad, so the tets bad now are the only candidates later.
    let bad = bad_tets(mesh, &th);
    let normals = sheet_normals(mesh, &faces, &classes);
    let on = Freedom::OnInterfaces;
    let (o, bad) = optimise_vertices(mesh, &stars, &classes, &normals, &th, &p.optimise, on, &bad);
    stats.optimise = o;
    split(3, &mut stats);
    stats.volume_again = correct_volumes(mesh, &stars, &classes, target_volumes, &p.volume, &th);
    split(4, &mut stats);
    let normals = sheet_normals(mesh, &faces, &classes);
    let (o, _) = optimise_vertices(mesh, &stars, &classes, &normals, &th, &p.optimise, on, &bad);
    stats.optimise_again = o;
    split(5, &mut stats);
    // For tets that vertex moves on the interfaces could not repair: swaps around them (which
    // change the connectivity, not the vertices, their classes or the interfaces: stars and
    // faces are rebuilt after them) and another optimisation.
    if bad.is_empty() {
        return finish(stats, start);
    }
    stats.swap = swap_tets(mesh, &p.swap, &th);
    let stars = vertex_stars(mesh);
    let faces = classify_faces(mesh, &stars);
    let classes = classify_vertices(mesh, &stars, &faces, p.fix_boundary);
    let normals = sheet_normals(mesh, &faces, &classes);
    let bad = bad_tets(mesh, &th);
    let (o, bad) = optimise_vertices(mesh, &stars, &classes, &normals, &th, &p.optimise, on, &bad);
    stats.optimise_after_swap = o;
    split(6, &mut stats);
    if !bad.is_empty() {
        let (o, _) = optimise_vertices(mesh, &stars, &classes, &normals, &th, &p.optimise, Freedom::Free, &bad);
        stats.rescue = o;
        split(7, &mut stats);
        stats.volume_final = correct_volumes(mesh, &stars, &classes, target_volumes, &p.volume, &th);
        split(8, &mut stats);
    }
    finish(stats, start)
}

fn finish(mut stats: ImproveStats, start: Instant) -> ImproveStats {
    stats.seconds = start.elapsed().as_secs_f64();
    stats
}
