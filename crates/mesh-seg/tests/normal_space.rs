//! Properties of the normal-space segmentation.

use geometry::TriMesh;
use geometry::generate::{box_mesh, icosphere};
use geometry::vec3::{dot, normalize};
use mesh_seg::{HarmonicSum, Method, NormalInit, NormalSegParams, segment_normals};

fn direction(frame: &[[f64; 3]; 3], d: u32) -> [f64; 3] {
    let a = frame[d as usize / 2];
    if d.is_multiple_of(2) { a } else { a.map(|v| -v) }
}

/// At the thesis' λ for CAD parts (0.001, Table 4.1); a λ of 0.1 on a box this coarse lets the
/// rings that straddle an edge pull corner triangles across.
#[test]
fn a_box_splits_into_its_six_faces() {
    let mesh = box_mesh([2.0, 3.0, 4.0], 3);
    for method in [Method::Cvt, Method::Hbecvt] {
        let seg = segment_normals(&mesh, &NormalSegParams { method, lambda: 0.001, ..Default::default() }).unwrap();
        let normals = mesh.face_normals().unwrap();
        for (f, &l) in seg.labels.iter().enumerate() {
            // Every triangle's normal is its direction exactly.
            let d = dot(normals[f], direction(&seg.frame, l));
            assert!(d > 1.0 - 1e-9, "{method:?}: face {f} in {l}: {d}");
        }
        assert_eq!(seg.opposite_contacts, 0);
    }
}

#[test]
fn sphere_directions_follow_the_normals_and_never_touch_their_opposites() {
    let mesh = icosphere(3);
    for method in [Method::Cvt, Method::Hbecvt] {
        for init in [NormalInit::Pca, NormalInit::Random { seed: 7 }] {
            let p = NormalSegParams { method, init, ..Default::default() };
            let seg = segment_normals(&mesh, &p).unwrap();
            assert_eq!(seg.opposite_contacts, 0, "{method:?} {init:?}");
            let normals = mesh.face_normals().unwrap();
            let mut count = [0usize; 6];
            for (f, &l) in seg.labels.iter().enumerate() {
                count[l as usize] += 1;
                // Within 60° of the chart's direction (a cube's face seen from the centre spans ±55°).
                assert!(dot(normals[f], direction(&seg.frame, l)) > 0.5, "{method:?} {init:?}: face {f}");
            }
            assert!(count.iter().all(|&c| c > mesh.num_faces() / 10), "{method:?} {init:?}: {count:?}");
            for k in 0..6 {
                let g = normalize(seg.generators[k]);
                assert!(dot(g, direction(&seg.frame, k as u32)) > 0.9, "{method:?} {init:?}: generator {k}");
            }
        }
    }
}

/// The CVT energy falls. HBECVT's with (4.9) over all triangles need not fall at every step
/// (the hard boundary-enhanced assignment with the polycube rule is not a descent of (4.6)) but
/// ends below its start. The default cluster reading is not a minimiser of (4.6) at all (its
/// generators are each cluster's weighted means, not the soft means of (4.9) over all
/// triangles): for it, it stops by the ε rule before the cap, its energy stays within 1 % of
/// where it started (the ellipsoid's rises 0.4 %), and no triangle touches the opposite
/// direction.
#[test]
fn cvt_energy_falls_and_hbecvt_settles() {
    let mut mesh = icosphere(3);
    // An ellipsoid, so the CVT has something to converge.
    mesh.positions.iter_mut().for_each(|p| *p = [1.5 * p[0], p[1], 0.7 * p[2]]);
    let base = NormalSegParams { init: NormalInit::Random { seed: 3 }, ..Default::default() };
    let all = segment_normals(&mesh, &NormalSegParams { harmonic_sum: HarmonicSum::All, ..base }).unwrap();
    let e = &all.cvt_energy;
    assert!(e.last().unwrap() < &e[0], "{e:?}");
    let h = &all.hbecvt_energy;
    assert!(h.len() >= 2 && h.last().unwrap() < &h[0], "{h:?}");
    let own = segment_normals(&mesh, &base).unwrap();
    assert_eq!(own.cvt_energy, all.cvt_energy);
    let h = &own.hbecvt_energy;
    assert!(h.len() >= 2 && h.len() < base.max_iterations, "{h:?}");
    let rel = (h[h.len() - 1] - h[h.len() - 2]).abs() / h[h.len() - 2];
    assert!(rel < base.epsilon, "{h:?}");
    assert!(h.iter().all(|&e| (e - h[0]).abs() < 0.01 * h[0]), "{h:?}");
    assert_eq!((own.opposite_contacts, all.opposite_contacts), (0, 0));
}

#[test]
fn equal_areas_make_weighting_irrelevant_and_results_repeat() {
    let mesh = box_mesh([1.0, 1.0, 1.0], 4);
    let a = segment_normals(&mesh, &NormalSegParams::default()).unwrap();
    let b = segment_normals(&mesh, &NormalSegParams { area_weighted: false, ..Default::default() }).unwrap();
    assert_eq!(a.labels, b.labels);
    let c = segment_normals(&mesh, &NormalSegParams::default()).unwrap();
    assert_eq!(a.labels, c.labels);
    assert_eq!(a.hbecvt_energy, c.hbecvt_energy);
}

#[test]
fn same_result_on_one_and_three_threads() {
    let mesh = icosphere(3);
    let p = NormalSegParams { init: NormalInit::Random { seed: 11 }, ..Default::default() };
    let run = |t: usize| {
        rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap().install(|| segment_normals(&mesh, &p).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.hbecvt_energy, b.hbecvt_energy);
}

#[test]
fn open_meshes_and_bad_parameters_are_refused() {
    let mut open = icosphere(2);
    open.triangles.pop();
    let open = TriMesh::new(open.positions, open.triangles);
    let e = segment_normals(&open, &NormalSegParams::default()).unwrap_err().to_string();
    assert!(e.contains("boundary") || e.contains("open") || e.contains("closed"), "{e}");
    let sphere = icosphere(2);
    assert!(segment_normals(&sphere, &NormalSegParams { lambda: -1.0, ..Default::default() }).is_err());
    assert!(segment_normals(&sphere, &NormalSegParams { omega: 0, ..Default::default() }).is_err());
}
