//! Dual contouring on generated volumes: conformity, validity, volumes, errors, determinism.

mod common;

use common::{assert_closed_surfaces, checkerboard, random_volume, set};
use geometry::Grid3;
use geometry::generate::nested_phantom;
use tetmesh::{DcOutput, DcParams, TetError, check_conformity, dual_contour, mesh_metrics};

fn run(labels: &Grid3<u32>, background: bool) -> DcOutput {
    let p = DcParams { background, ..DcParams::default() };
    match dual_contour(labels, &p) {
        Ok(out) => out,
        Err(e) => panic!("dual contouring failed: {e}"),
    }
}

/// Validity and face matching every mesh must have; returns the conformity report.
fn assert_valid(out: &DcOutput) -> tetmesh::ConformityReport {
    if let Err(e) = out.mesh.validate() {
        panic!("invalid mesh: {e}");
    }
    let q = geometry::quality::tet_mesh_quality(&out.mesh);
    assert_eq!(q.inverted, 0);
    assert!(q.dihedral.min > 0.0 && q.dihedral.max < 180.0, "degenerate tet: {:?}", q.dihedral);
    let d = &out.diagnostics;
    assert_eq!(d.tets, out.mesh.len());
    assert_eq!(d.tets, 2 * d.pyramids + 4 * d.diamonds);
    let conf = check_conformity(&out.mesh);
    assert!(conf.faces_match(), "faces shared by >2 tets or inconsistently: {conf:?}");
    assert_eq!(conf.overshared_faces, 0);
    // The outer boundary and every material's boundary are closed surfaces bounding exactly
    // their tets (divergence theorem).
    assert_eq!(conf.outer.boundary_edges, 0, "outer boundary open");
    assert_eq!(conf.outer.inconsistent_edges, 0);
    assert_closed_surfaces(&conf, "dual contouring");
    // no unreferenced vertex
    let mut used = vec![false; out.mesh.positions.len()];
    for c in &out.mesh.cells {
        for &v in c {
            used[v as usize] = true;
        }
    }
    assert!(used.iter().all(|&u| u), "unreferenced vertices");
    conf
}

#[test]
fn single_voxel_is_a_cube_of_a_third_of_the_voxel() {
    let mut g = Grid3::filled([3, 3, 3], 0u32);
    g.spacing = [1.0, 2.0, 0.5];
    g.origin = [10.0, -4.0, 3.0];
    set(&mut g, 1, 1, 1, 1);
    let out = run(&g, false);
    let conf = assert_valid(&out);
    let d = &out.diagnostics;
    // 6 change edges, one meshed pyramid each; one grid point + 8 dual vertices
    assert_eq!((d.pyramids, d.diamonds, d.tets, d.vertices), (6, 0, 12, 9));
    // each of the 8 cells has 3 change edges: the dual vertices are the centre ± spacing/6,
    // a box of a third of the voxel in each direction
    let m = mesh_metrics(&out.mesh, &g);
    let m1 = m.material(1).expect("material 1");
    assert!((m1.volume - 1.0 / 27.0).abs() < 1e-12, "volume {}", m1.volume);
    assert!((m1.voxel_volume - 1.0).abs() < 1e-12);
    for p in &out.mesh.positions[1..] {
        for k in 0..3 {
            let c = g.origin[k] + g.spacing[k];
            assert!(((p[k] - c).abs() - g.spacing[k] / 6.0).abs() < 1e-12, "{p:?}");
        }
    }
    let s = conf.material(1).expect("surface of 1");
    assert!(s.is_closed_manifold());
    assert_eq!((s.triangles, s.vertices, s.euler, s.genus), (12, 8, 2, Some(0)));
    // With the background meshed the voxel's cube is unchanged and shared with the background.
    let out_bg = run(&g, true);
    let conf_bg = assert_valid(&out_bg);
    let m_bg = mesh_metrics(&out_bg.mesh, &g);
    assert!((m_bg.material(1).map(|m| m.volume).unwrap_or(0.0) - 1.0 / 27.0).abs() < 1e-12);
    assert_eq!(conf_bg.interface_faces, 12);
    assert!(conf_bg.materials.iter().all(|s| s.is_closed_manifold()));
    // background: a box with a cube-shaped hole, two components of its boundary
    assert_eq!(conf_bg.material(0).map(|s| (s.components, s.euler)), Some((2, 4)));
    println!("single voxel: bg volume {} of {} voxel volume", m_bg.materials[0].volume, m_bg.materials[0].voxel_volume);
}

fn two_halves() -> Grid3<u32> {
    let mut g = Grid3::filled([6, 4, 4], 1u32);
    g.spacing = [0.5, 1.0, 1.5];
    g.origin = [1.0, 2.0, 3.0];
    for z in 0..4 {
        for y in 0..4 {
            for x in 3..6 {
                set(&mut g, x, y, z, 2);
            }
        }
    }
    g
}

#[test]
fn two_touching_materials_share_a_flat_interface() {
    let g = two_halves();
    for background in [false, true] {
        let out = run(&g, background);
        let conf = assert_valid(&out);
        assert_eq!(out.diagnostics.relaxed_cells, 0);
        for l in [1, 2] {
            let s = conf.material(l).expect("surface");
            assert!(s.is_closed_manifold(), "{s:?}");
            assert_eq!((s.components, s.genus), (1, Some(0)));
        }
        // The interface (faces between tets of 1 and 2) lies in the plane x = 2.5 voxels.
        let xi = g.origin[0] + 2.5 * g.spacing[0];
        let mut interface = 0;
        let faces = [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]];
        let mut seen = std::collections::HashMap::new();
        for (t, c) in out.mesh.cells.iter().enumerate() {
            for f in faces {
                let mut k = f.map(|i| c[i]);
                k.sort_unstable();
                if let Some(&o) = seen.get(&k) {
                    if out.mesh.labels[o] != out.mesh.labels[t] {
                        interface += 1;
                        for v in k {
                            assert!((out.mesh.positions[v as usize][0] - xi).abs() < 1e-12);
                        }
                    }
                } else {
                    seen.insert(k, t);
                }
            }
        }
        if !background {
            assert_eq!(interface, conf.interface_faces);
            assert_eq!(interface, 2 * 16); // one quad (2 triangles) per 1–2 edge
        }
        let m = mesh_metrics(&out.mesh, &g);
        let (m1, m2) = (m.material(1).expect("1"), m.material(2).expect("2"));
        // mirror symmetry about the interface
        assert!((m1.volume - m2.volume).abs() < 1e-9 * m1.volume, "{} vs {}", m1.volume, m2.volume);
        assert!((m1.voxel_volume - 48.0 * 0.75).abs() < 1e-12);
        if background {
            // the meshed box is the voxel box, cut in two halves by the flat interface
            assert!(m1.relative_difference.abs() < 1e-12, "{}", m1.relative_difference);
        } else {
            // a 3×4×4-voxel box loses its corners and edges: a small box, so a loose bound
            assert!(m1.relative_difference < 0.0 && m1.relative_difference > -0.3, "{}", m1.relative_difference);
        }
        println!(
            "two halves (background {background}): volume {} vs voxels {} ({:+.2}%)",
            m1.volume,
            m1.voxel_volume,
            100.0 * m1.relative_difference
        );
    }
}

#[test]
fn checkerboard_is_valid_and_conforming() {
    let g = checkerboard([3, 3, 3]);
    for background in [false, true] {
        let out = run(&g, background);
        let conf = assert_valid(&out);
        let d = &out.diagnostics;
        // every cell of the 2×2×2 interior cells has ambiguous faces
        assert!(d.ambiguous_cells >= 8);
        let m = mesh_metrics(&out.mesh, &g);
        assert_eq!(m.materials.len(), 2);
        // Voxels of label 2 touch one another only along edges: its boundary closes but is not
        // a manifold there (the trilinear splitting of the thesis is not implemented).
        let s2 = conf.material(2).expect("surface 2");
        assert_eq!(s2.boundary_edges, 0);
        assert!(s2.nonmanifold_edges > 0 || s2.nonmanifold_vertices > 0);
        println!(
            "checkerboard (background {background}): {} tets, relaxed {} cells in {} rounds, 2nd diagonal {}, volumes {:?}, nonmanifold edges {:?}, min dihedral {:.2}",
            out.mesh.len(),
            d.relaxed_cells,
            d.relaxation_rounds,
            d.second_diagonal,
            m.materials.iter().map(|m| (m.label, m.volume, m.voxel_volume)).collect::<Vec<_>>(),
            conf.materials.iter().map(|s| (s.label, s.nonmanifold_edges, s.nonmanifold_vertices)).collect::<Vec<_>>(),
            m.quality.dihedral.min,
        );
    }
}

#[test]
fn random_label_volumes_give_valid_conforming_meshes() {
    for seed in 0..6 {
        for background in [false, true] {
            let g = random_volume(seed, [7, 6, 5], 3 + (seed % 2) as u32);
            let out = run(&g, background);
            let conf = assert_valid(&out);
            let m = mesh_metrics(&out.mesh, &g);
            if background {
                // The whole box is meshed and its outer boundary is the voxel box (7·6·5).
                let total: f64 = m.materials.iter().map(|m| m.volume).sum();
                assert!((total - 210.0).abs() < 1e-9, "{total}");
            }
            println!(
                "seed {seed} background {background}: relaxed {} rounds {} second {}",
                out.diagnostics.relaxed_cells, out.diagnostics.relaxation_rounds, out.diagnostics.second_diagonal
            );
            assert!(conf.materials.iter().all(|s| s.boundary_edges == 0));
        }
    }
}

fn phantom_labels() -> Grid3<u32> {
    let (labels, _) = nested_phantom(7);
    labels.grid.map(|&v| v.round() as u32)
}

#[test]
fn nested_phantom_is_conforming_valid_and_keeps_volumes() {
    let g = phantom_labels();
    for background in [false, true] {
        let out = run(&g, background);
        let conf = assert_valid(&out);
        let m = mesh_metrics(&out.mesh, &g);
        let d = &out.diagnostics;
        println!("phantom (background {background}): {:?}", d);
        for (mm, s) in m.materials.iter().zip(&conf.materials) {
            println!(
                "  label {}: {} tets, volume {:.1} vs voxels {:.1} ({:+.2}%), dihedral [{:.2}, {:.2}], min Joe-Liu {:.4}, surface: {} tris, closed manifold {}, components {}, genus {:?}",
                mm.label,
                mm.tets,
                mm.volume,
                mm.voxel_volume,
                100.0 * mm.relative_difference,
                mm.min_dihedral,
                mm.max_dihedral,
                mm.min_joe_liu,
                s.triangles,
                s.is_closed_manifold(),
                s.components,
                s.genus
            );
        }
        println!(
            "  overall: {} tets, {} vertices, dihedral [{:.2}, {:.2}], Joe-Liu min {:.4} mean {:.4}",
            m.tets,
            m.vertices,
            m.quality.dihedral.min,
            m.quality.dihedral.max,
            m.quality.joe_liu.min,
            m.quality.joe_liu.mean
        );
        let expected = if background { vec![0, 1, 2, 3] } else { vec![1, 2, 3] };
        assert_eq!(m.materials.iter().map(|m| m.label).collect::<Vec<_>>(), expected);
        // Nested smooth ellipsoids: every material's boundary is a closed 2-manifold; the
        // shells (1, 2, and the background when meshed) have an inner and an outer sphere.
        for s in &conf.materials {
            assert!(s.is_closed_manifold(), "material {:?}: {s:?}", s.label);
            let spheres = if s.label == Some(3) { 1 } else { 2 };
            assert_eq!((s.components, s.genus), (spheres, Some(0)), "material {:?}", s.label);
        }
        for mm in &m.materials {
            // Raw dual contouring (before smoothing/improvement) cuts convex staircase corners and
            // fills concave ones: a few per cent on these ellipsoids; 15% is a loose bound.
            assert!(mm.relative_difference.abs() < 0.15, "label {}: {:+.3}", mm.label, mm.relative_difference);
        }
    }
}

#[test]
fn dual_contouring_is_deterministic() {
    let g = phantom_labels();
    let (a, b) = (run(&g, false), run(&g, false));
    assert_eq!(a.mesh, b.mesh);
    let r = random_volume(3, [9, 8, 7], 4);
    let (a, b) = (run(&r, true), run(&r, true));
    assert_eq!(a.mesh, b.mesh);
    let (mut da, mut db) = (a.diagnostics, b.diagnostics);
    da.seconds = 0.0;
    db.seconds = 0.0;
    assert_eq!(da, db);
}

#[test]
fn bad_input_is_named() {
    let p = DcParams::default();
    let bg = Grid3::filled([4, 4, 4], 0u32);
    assert_eq!(dual_contour(&bg, &p).err(), Some(TetError::AllBackground));
    assert_eq!(dual_contour(&bg, &DcParams { background: true, ..p }).err(), Some(TetError::AllBackground));
    let one = Grid3::filled([4, 4, 4], 3u32);
    assert_eq!(dual_contour(&one, &p).err(), Some(TetError::SingleLabel { label: 3 }));
    let mut short = Grid3::filled([4, 4, 4], 0u32);
    short.data.truncate(63);
    assert_eq!(dual_contour(&short, &p).err(), Some(TetError::SizeMismatch { dims: [4, 4, 4], expected: 64, got: 63 }));
    let empty = Grid3 { dims: [0, 4, 4], spacing: [1.0; 3], origin: [0.0; 3], data: Vec::<u32>::new() };
    assert_eq!(dual_contour(&empty, &p).err(), Some(TetError::EmptyVolume { dims: [0, 4, 4] }));
    let mut big = Grid3::filled([4, 4, 4], 0u32);
    set(&mut big, 1, 2, 3, 300);
    assert_eq!(
        dual_contour(&big, &p).err(),
        Some(TetError::LabelOutOfRange { label: 300, max: 255, x: 1, y: 2, z: 3 })
    );
    assert!(dual_contour(&big, &DcParams { max_label: 1000, ..p }).is_ok());
    let mut huge = Grid3::filled([2, 2, 2], 1u32);
    huge.data[0] = u32::MAX;
    assert!(matches!(
        dual_contour(&huge, &DcParams { max_label: u32::MAX, ..p }),
        Err(TetError::LabelOutOfRange { max, .. }) if max == i32::MAX as u32
    ));
    let mut flat = Grid3::filled([4, 4, 4], 0u32);
    set(&mut flat, 1, 1, 1, 1);
    flat.spacing = [1.0, 0.0, 1.0];
    assert!(matches!(dual_contour(&flat, &p), Err(TetError::BadGeometry { what: "spacing", .. })));
    flat.spacing = [1.0; 3];
    flat.origin = [f64::NAN, 0.0, 0.0];
    assert!(matches!(dual_contour(&flat, &p), Err(TetError::BadGeometry { what: "origin", .. })));
    // messages name the problem
    let msg = TetError::LabelOutOfRange { label: 300, max: 255, x: 1, y: 2, z: 3 }.to_string();
    assert!(msg.contains("(1, 2, 3)") && msg.contains("300"));
}
