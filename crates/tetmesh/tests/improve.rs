//! Quality improvement on generated volumes: validity, conformity, volumes, targets,
//! determinism.

mod common;

use common::{assert_closed_surfaces, checkerboard, nested_balls, random_volume, set};
use geometry::generate::nested_phantom;
use geometry::quality::tet_mesh_quality;
use geometry::{Grid3, TetMesh};
use std::collections::BTreeMap;
use tetmesh::{
    DcParams, ImproveParams, ImproveStats, check_conformity, dual_contour, improve, mesh_metrics, voxel_volumes,
};

/// Raw and improved meshes of `labels`, with the improvement's statistics.
fn raw_and_improved(labels: &Grid3<u32>, background: bool) -> (TetMesh, TetMesh, ImproveStats) {
    let out = dual_contour(labels, &DcParams { background, ..DcParams::default() }).expect("dual contouring");
    let present: std::collections::BTreeSet<i32> = out.mesh.labels.iter().copied().collect();
    let mut targets: BTreeMap<i32, f64> = voxel_volumes(labels);
    targets.retain(|l, _| present.contains(l));
    let mut mesh = out.mesh.clone();
    let stats = improve(&mut mesh, &targets, &ImproveParams { fix_boundary: background, ..ImproveParams::default() });
    (out.mesh, mesh, stats)
}

/// What must hold after every improvement: valid, conforming with the same connectivity, closed
/// material surfaces bounding their tets, every material within 2 % of its voxel volume, and the
/// worst dihedral angles and Joe–Liu no worse than the raw mesh's (or inside the targets).
fn assert_improved(labels: &Grid3<u32>, raw: &TetMesh, mesh: &TetMesh, name: &str) {
    mesh.validate().unwrap_or_else(|e| panic!("{name}: invalid mesh: {e}"));
    // swaps change the connectivity inside the materials, never the vertices or the interfaces
    assert_eq!(mesh.positions.len(), raw.positions.len(), "{name}: vertices added or removed");
    let conf = check_conformity(mesh);
    let conf0 = check_conformity(raw);
    assert!(
        conf.interface_faces == conf0.interface_faces && conf.boundary_faces == conf0.boundary_faces,
        "{name}: interfaces changed"
    );
    assert!(conf.faces_match(), "{name}: faces do not match");
    assert_closed_surfaces(&conf, name);
    let m = mesh_metrics(mesh, labels);
    for mm in &m.materials {
        assert!(
            mm.relative_difference.abs() < 0.02,
            "{name}: label {} volume {} vs voxels {}",
            mm.label,
            mm.volume,
            mm.voxel_volume
        );
    }
    let (q0, q1) = (tet_mesh_quality(raw), tet_mesh_quality(mesh));
    assert_eq!(q1.inverted, 0);
    assert!(
        q1.dihedral.min >= q0.dihedral.min.min(16.0) - 1e-9,
        "{name}: min dihedral {} < raw {}",
        q1.dihedral.min,
        q0.dihedral.min
    );
    assert!(
        q1.dihedral.max <= q0.dihedral.max.max(164.0) + 1e-9,
        "{name}: max dihedral {} > raw {}",
        q1.dihedral.max,
        q0.dihedral.max
    );
    assert!(
        q1.joe_liu.min >= q0.joe_liu.min.min(0.15) - 1e-12,
        "{name}: min Joe-Liu {} < raw {}",
        q1.joe_liu.min,
        q0.joe_liu.min
    );
    println!(
        "{name}: dihedral {:.2}–{:.2} → {:.2}–{:.2}, Joe-Liu min {:.3} → {:.3}, volumes {:?}",
        q0.dihedral.min,
        q0.dihedral.max,
        q1.dihedral.min,
        q1.dihedral.max,
        q0.joe_liu.min,
        q1.joe_liu.min,
        m.materials.iter().map(|m| (m.label, format!("{:+.4}%", 100.0 * m.relative_difference))).collect::<Vec<_>>()
    );
}

#[test]
fn a_single_voxel_gets_its_volume_back() {
    let mut g = Grid3::filled([3, 3, 3], 0u32);
    set(&mut g, 1, 1, 1, 1);
    for background in [false, true] {
        let (raw, mesh, stats) = raw_and_improved(&g, background);
        // raw: the octahedral cell of one voxel holds a third of it
        let m0 = mesh_metrics(&raw, &g);
        assert!(m0.material(1).map(|m| m.relative_difference).unwrap_or(0.0) < -0.5);
        assert_improved(&g, &raw, &mesh, &format!("single voxel (background {background})"));
        assert!(stats.volume.max_error_after < 1e-3, "{:?}", stats.volume);
    }
}

#[test]
fn two_touching_materials_meet_the_targets() {
    let mut g = Grid3::filled([6, 5, 4], 1u32);
    for z in 0..4 {
        for y in 0..5 {
            for x in 0..6 {
                if x + y / 2 >= 3 {
                    set(&mut g, x, y, z, 2);
                }
            }
        }
    }
    for background in [false, true] {
        let (raw, mesh, _) = raw_and_improved(&g, background);
        assert_improved(&g, &raw, &mesh, &format!("two materials (background {background})"));
        let q = tet_mesh_quality(&mesh);
        assert!(q.dihedral.min >= 15.0 && q.dihedral.max <= 165.0 && q.joe_liu.min >= 0.1, "{q:?}");
    }
}

#[test]
fn checkerboard_is_improved_without_harm() {
    let g = checkerboard([4, 4, 3]);
    for background in [false, true] {
        let (raw, mesh, _) = raw_and_improved(&g, background);
        assert_improved(&g, &raw, &mesh, &format!("checkerboard (background {background})"));
    }
}

#[test]
fn nested_phantom_meets_every_target() {
    let (labels, _) = nested_phantom(7);
    let g = labels.grid.map(|&v| v.round() as u32);
    let (raw, mesh, stats) = raw_and_improved(&g, false);
    assert_improved(&g, &raw, &mesh, "nested phantom");
    let q = tet_mesh_quality(&mesh);
    assert!(q.dihedral.min >= 15.0 && q.dihedral.max <= 165.0 && q.joe_liu.min >= 0.1, "{q:?}");
    // the smoothing did move the interfaces
    assert!(stats.smooth.kept > stats.sheet_vertices, "{:?}", stats.smooth);
    let moved = raw.positions.iter().zip(&mesh.positions).filter(|(a, b)| a != b).count();
    assert!(moved > stats.sheet_vertices / 2);
}

#[test]
fn gho_interfaces_meet_every_target() {
    // Two nested ellipsoids, small enough for a test: closed 2-manifold material boundaries,
    // so the GHO flow takes every sheet.
    let n = 24;
    let mut g = Grid3::filled([n, n, n], 0u32);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let (dx, dy, dz) = (x as f64 - 11.5, y as f64 - 11.5, z as f64 - 11.5);
                let r = |a: f64, b: f64, c: f64, o: f64| ((dx - o) / a).powi(2) + (dy / b).powi(2) + (dz / c).powi(2);
                if r(5.0, 4.0, 4.5, 1.0) <= 1.0 {
                    set(&mut g, x, y, z, 2);
                } else if r(10.0, 9.0, 8.0, 0.0) <= 1.0 {
                    set(&mut g, x, y, z, 1);
                }
            }
        }
    }
    let out = dual_contour(&g, &DcParams::default()).expect("dual contouring");
    let targets = voxel_volumes(&g);
    let mut mesh = out.mesh.clone();
    let mut p = ImproveParams::default();
    p.smooth.smoother = tetmesh::smooth::Smoother::Gho;
    let stats = improve(&mut mesh, &targets, &p);
    assert_improved(&g, &out.mesh, &mesh, "nested ellipsoids, GHO interfaces");
    let q = tet_mesh_quality(&mesh);
    assert!(q.dihedral.min >= 15.0 && q.dihedral.max <= 165.0 && q.joe_liu.min >= 0.1, "{q:?}");
    assert!(stats.smooth.gho_materials > 0 && stats.smooth.gho_fallbacks == 0, "{:?}", stats.smooth);
    // The flow moved the sheets, and differently from λ|μ.
    let mut taubin = out.mesh.clone();
    improve(&mut taubin, &targets, &ImproveParams::default());
    let moved = out.mesh.positions.iter().zip(&mesh.positions).filter(|(a, b)| a != b).count();
    assert!(moved > stats.sheet_vertices / 2, "{moved} of {} sheet vertices moved", stats.sheet_vertices);
    assert_ne!(mesh.positions, taubin.positions);
}

#[test]
fn improvement_is_the_same_on_any_thread_count() {
    let (labels, _) = nested_phantom(3);
    let g = labels.grid.map(|&v| v.round() as u32);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        pool.install(|| raw_and_improved(&g, false).1)
    };
    let (a, b) = (run(1), run(3));
    assert!(a.positions == b.positions, "positions differ between 1 and 3 threads");
}

#[test]
fn adaptive_interior_is_coarser_conforming_and_keeps_the_interfaces() {
    // nested balls in a 40³ box, thick enough to have interiors worth coarsening
    let g = nested_balls(40, [8.0, 13.0, 18.0], false);
    let raw = dual_contour(&g, &DcParams::default()).expect("dual contouring").mesh;
    let mut mesh = raw.clone();
    let th = tetmesh::Targets::default().thresholds();
    let stats = tetmesh::coarsen(&mut mesh, &tetmesh::CoarsenParams::default(), &th, false);
    mesh.validate().expect("no inverted tet");
    assert!(stats.tets_after * 100 < stats.tets_before * 85, "{stats:?}");
    assert_eq!(stats.tets_after, mesh.len());
    let conf = check_conformity(&mesh);
    assert!(conf.faces_match());
    for s in conf.materials.iter().chain([&conf.outer]) {
        assert!(s.is_closed_manifold() || s.label.is_none(), "{s:?}");
        assert_eq!(s.boundary_edges, 0);
    }
    // only interior vertices go: every material keeps its volume and its boundary exactly
    let (m0, m1) = (mesh_metrics(&raw, &g), mesh_metrics(&mesh, &g));
    for (a, b) in m0.materials.iter().zip(&m1.materials) {
        assert!((a.volume - b.volume).abs() < 1e-9 * a.volume, "label {}: {} → {}", a.label, a.volume, b.volume);
    }
    let (c0, c1) = (check_conformity(&raw), conf);
    assert_eq!(c0.interface_faces, c1.interface_faces);
    assert_eq!(c0.boundary_faces, c1.boundary_faces);
    // the new tets meet the targets; the raw worst tets (at the interfaces) are untouched
    let (q0, q1) = (tet_mesh_quality(&raw), tet_mesh_quality(&mesh));
    assert!(q1.dihedral.min >= q0.dihedral.min - 1e-9 && q1.dihedral.max <= q0.dihedral.max.max(164.0) + 1e-9);
    // deterministic on any thread count
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool");
    let again = pool.install(|| {
        let mut m = raw.clone();
        tetmesh::coarsen(&mut m, &tetmesh::CoarsenParams::default(), &th, false);
        m
    });
    assert!(again.cells == mesh.cells && again.positions == mesh.positions);
    // and the improvement still meets every target on the coarser mesh
    let mut targets = voxel_volumes(&g);
    targets.remove(&0);
    let coarse = mesh.clone();
    improve(&mut mesh, &targets, &ImproveParams::default());
    assert_improved(&g, &coarse, &mesh, "adaptive balls");
    let q = tet_mesh_quality(&mesh);
    assert!(q.dihedral.min >= 15.0 && q.dihedral.max <= 165.0 && q.joe_liu.min >= 0.1, "{q:?}");
    println!("adaptive: {} → {} tets in {} rounds", stats.tets_before, stats.tets_after, stats.collapses.len());
}

#[test]
fn swaps_keep_volumes_interfaces_and_conformity_and_lift_the_worst_tets() {
    let (labels, _) = nested_phantom(5);
    let g = labels.grid.map(|&v| v.round() as u32);
    // the improved mesh: its poorest tets are inside the materials, where swaps may act
    let (_, raw, _) = raw_and_improved(&g, false);
    let mut mesh = raw.clone();
    let th = tetmesh::Targets::default().thresholds();
    let p = tetmesh::swap::SwapParams { below_joe_liu: 0.4, ..Default::default() };
    let stats = tetmesh::swap::swap_tets(&mut mesh, &p, &th);
    let ops: usize = stats.edge_removals.iter().chain(&stats.face_swaps).sum();
    assert!(ops > 0, "{stats:?}");
    mesh.validate().expect("no inverted tet");
    assert_eq!(mesh.positions, raw.positions);
    let (c0, c1) = (check_conformity(&raw), check_conformity(&mesh));
    assert!(c1.faces_match());
    assert_eq!((c0.interface_faces, c0.boundary_faces), (c1.interface_faces, c1.boundary_faces));
    let (m0, m1) = (mesh_metrics(&raw, &g), mesh_metrics(&mesh, &g));
    for (a, b) in m0.materials.iter().zip(&m1.materials) {
        assert!((a.volume - b.volume).abs() < 1e-9 * a.volume, "label {}: {} → {}", a.label, a.volume, b.volume);
        // every replacement beats the worst tet it replaced, so no material's worst gets worse
        assert!(b.min_joe_liu >= a.min_joe_liu - 1e-12 && b.min_dihedral >= a.min_dihedral.min(16.0) - 1e-9);
    }
    // each op lifts the worst of the tets it replaces and leaves no more with Joe–Liu < 0.3
    let low = |m: &TetMesh| (0..m.len()).filter(|&t| geometry::quality::tet_joe_liu(&m.corners(t)) < 0.3).count();
    assert!(low(&mesh) <= low(&raw), "{} vs {}", low(&mesh), low(&raw));
}

#[test]
fn pinched_surfaces_are_resolved_by_relabelling() {
    // a checkerboard pinches both materials at every voxel edge; random labels (2–5 of them,
    // 5–9 voxels a side) in many places
    let mut boards = vec![("checkerboard", checkerboard([4, 4, 3]))];
    boards.push(("random", random_volume(99, [7, 6, 5], 3)));
    for seed in 0..30u64 {
        let dims = [6 + seed as usize % 4, 5, 5 + seed as usize % 3];
        boards.push(("random", random_volume(seed, dims, 2 + (seed % 4) as u32)));
    }
    let (mut random_before, mut random_after, mut random_left) = (0, 0, 0);
    for (name, g) in boards {
        for background in [false, true] {
            let raw = dual_contour(&g, &DcParams { background, ..DcParams::default() }).expect("dc").mesh;
            let before = check_conformity(&raw);
            let pinched = |c: &tetmesh::ConformityReport| {
                c.materials.iter().map(|m| m.nonmanifold_edges + m.nonmanifold_vertices).sum::<usize>()
            };
            let mut mesh = raw.clone();
            let stats = tetmesh::make_manifold(&mut mesh, 40);
            mesh.validate().expect("valid");
            let after = check_conformity(&mesh);
            assert!(after.faces_match(), "{name}");
            assert!(pinched(&before) > 0, "{name}: nothing to resolve");
            println!("{name} (background {background}): pinches {} → {}, {stats:?}", pinched(&before), pinched(&after));
            // the checkerboards resolve completely; random labels keep a few (see the docs)
            assert!(pinched(&after) * 4 <= pinched(&before), "{name} (background {background}): {stats:?}");
            if name == "checkerboard" {
                assert_eq!(pinched(&after), 0, "{name} (background {background}): {stats:?}");
            } else {
                random_before += pinched(&before);
                random_after += pinched(&after);
                random_left += usize::from(pinched(&after) > 0);
            }
            for s in after.materials.iter().chain([&after.outer]) {
                assert_eq!(s.boundary_edges, 0);
            }
            // relabelling, and removal of the groups given to the outside (with the vertices
            // only they used): nothing else changes
            assert_eq!(mesh.cells.len(), raw.cells.len() - stats.removed_tets);
            assert!(mesh.positions.len() <= raw.positions.len());
            if stats.removed_tets == 0 {
                assert_eq!(mesh.positions, raw.positions);
                assert_eq!(mesh.cells, raw.cells);
            }
        }
    }
    // measured: 16 of 7 468 pinches left, in 11 of the 62 random volumes (the brains and the liver: none)
    println!("random volumes: pinches {random_before} → {random_after}, {random_left} of 62 volumes keep some");
    assert!(random_after * 100 <= random_before, "{random_before} → {random_after}");
    assert!(random_left * 4 <= 62, "{random_left} of 62 volumes keep pinches");
}

#[test]
fn coarsened_interfaces_keep_every_material_closed_in_place_and_inside_the_targets() {
    // nested balls (radii 6.5, 10.5, 14.5 in a 32³ box), the outer shell split at x = 16 into
    // labels 1 and 4: sheets, triple lines (where 1|4 meets 2 and the outside), closed surfaces
    let g = nested_balls(32, [6.5, 10.5, 14.5], true);
    let (_, improved, _) = raw_and_improved(&g, false);
    let th = tetmesh::Targets::default().thresholds();
    let p = tetmesh::CoarsenParams { rounds: 60, relaxations: 1, ..tetmesh::CoarsenParams::interfaces(3.0, 0.2) };
    let mut mesh = improved.clone();
    let stats = tetmesh::coarsen(&mut mesh, &p, &th, false);
    mesh.validate().expect("no inverted tet");
    assert!(stats.tets_after * 2 < stats.tets_before, "{stats:?}");
    // relaxation moved interface vertices only within the tolerance, and the swaps took part
    assert!(stats.surface_error_max <= 0.2 * (1.0 + 1e-9), "{stats:?}");
    assert!(stats.swapped.iter().sum::<usize>() > 0, "{stats:?}");
    // the labelled complex is the same up to the collapsed edges: conforming, every material's
    // boundary still a closed 2-manifold enclosing its tets, as many surfaces as before
    let (c0, c1) = (check_conformity(&improved), check_conformity(&mesh));
    assert!(c1.faces_match());
    assert_closed_surfaces(&c1, "coarsened");
    assert_eq!(c0.materials.len(), c1.materials.len());
    for (a, b) in c0.materials.iter().zip(&c1.materials) {
        assert!(b.is_closed_manifold(), "{b:?}");
        assert_eq!((a.nonmanifold_edges, a.nonmanifold_vertices), (b.nonmanifold_edges, b.nonmanifold_vertices));
    }
    // the interfaces stay where they were: the 2|3 sheet on the sphere of radius 6.5 (the voxel
    // staircase of it lies within half a voxel diagonal), the 1|4 sheet on the plane between the voxels 15 and 16
    let stars = tetmesh::faces::vertex_stars(&mesh);
    let faces = tetmesh::faces::classify_faces(&mesh, &stars);
    let (mut on_ball, mut on_plane) = (0, 0);
    for f in &faces.surface {
        for &v in &f.v {
            let x = mesh.positions[v as usize];
            let r = ((x[0] - 15.5).powi(2) + (x[1] - 15.5).powi(2) + (x[2] - 15.5).powi(2)).sqrt();
            if (f.inner, f.outer) == (2, 3) {
                assert!((r - 6.5).abs() < 1.0, "2|3 vertex at radius {r}");
                on_ball += 1;
            }
            if (f.inner, f.outer) == (1, 4) {
                assert!((x[0] - 15.5).abs() < 0.75, "1|4 vertex at x = {}", x[0]);
                on_plane += 1;
            }
        }
    }
    assert!(on_ball > 0 && on_plane > 0);
    // the improvement brings every material back to its voxel volume, inside the targets
    let mut targets = voxel_volumes(&g);
    targets.remove(&0);
    let coarse = mesh.clone();
    let mut again = ImproveParams::default();
    again.smooth.iterations = 0;
    improve(&mut mesh, &targets, &again);
    assert_improved(&g, &coarse, &mesh, "coarsened interfaces");
    let q = tet_mesh_quality(&mesh);
    assert!(q.dihedral.min >= 15.0 && q.dihedral.max <= 165.0 && q.joe_liu.min >= 0.1, "{q:?}");
    // deterministic on any thread count
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("pool");
    let other = pool.install(|| {
        let mut m = improved.clone();
        tetmesh::coarsen(&mut m, &p, &th, false);
        m
    });
    assert!(other.cells == coarse.cells && other.positions == coarse.positions);
    println!(
        "coarsened interfaces: {} → {} tets in {} rounds",
        stats.tets_before,
        stats.tets_after,
        stats.collapses.len()
    );
}
