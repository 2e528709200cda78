//! Eigen-space CVT on given modes: the split a mode implies, the boundary term's smoothing, the
//! L∞ norm, feature lines, determinism and refusals.

use geometry::generate::{box_mesh, icosphere};
use mesh_seg::{EigenSegParams, segment_eigen};
use rand::{Rng, SeedableRng};

fn xs(mesh: &geometry::TriMesh) -> Vec<f64> {
    mesh.positions.iter().map(|p| p[0]).collect()
}

/// A 2 × 1 × 1 box in the space of its x coordinate, two clusters, no boundary term: the split
/// is at the middle (every vertex with x < 0.9 on one side, x > 1.1 on the other), the
/// boundary is one loop round the box with no junction, and the two face regions are the two
/// halves.
#[test]
fn a_linear_mode_splits_a_box_in_two() {
    let m = box_mesh([2.0, 1.0, 1.0], 10);
    let seg = segment_eigen(&m, &[xs(&m)], &EigenSegParams { clusters: 2, eta: 0.0, ..Default::default() }).unwrap();
    let left = seg.vertex_labels[m.positions.iter().position(|p| p[0] == 0.0).unwrap()];
    for (p, &l) in m.positions.iter().zip(&seg.vertex_labels) {
        if p[0] < 0.9 {
            assert_eq!(l, left, "{p:?}");
        } else if p[0] > 1.1 {
            assert_ne!(l, left, "{p:?}");
        }
    }
    assert_eq!((seg.regions, seg.feature_lines, seg.junctions), (2, 1, 0));
    let line = &seg.features.lines[0];
    assert_eq!(line.first(), line.last(), "a closed loop");
    assert!(seg.converged);
    assert!(seg.energy.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "{:?}", seg.energy);
}

/// Noise on the mode speckles the η = 0 segmentation into many regions; the boundary term
/// (5.5) pulls the speckles back: the two halves, a shorter boundary.
#[test]
fn the_boundary_term_removes_speckles() {
    let m = box_mesh([2.0, 1.0, 1.0], 12);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let noisy: Vec<f64> = xs(&m).iter().map(|x| x + (rng.random::<f64>() - 0.5)).collect();
    let run = |eta| {
        segment_eigen(&m, std::slice::from_ref(&noisy), &EigenSegParams { clusters: 2, eta, ..Default::default() })
            .unwrap()
    };
    let (rough, smooth) = (run(0.0), run(0.2));
    println!(
        "regions {} → {}, feature edges {} → {}",
        rough.regions, smooth.regions, rough.feature_edges, smooth.feature_edges
    );
    assert!(rough.regions > 4, "η = 0: {} regions", rough.regions);
    // Measured: 7 regions and 104 boundary edges at η = 0, the two halves and 84 at η = 0.2.
    assert!(
        smooth.regions == 2 && smooth.feature_edges < rough.feature_edges,
        "{} vs {} regions, {} vs {} edges",
        smooth.regions,
        rough.regions,
        smooth.feature_edges,
        rough.feature_edges
    );
}

/// With one mode the L∞ and L2 distances are the same |ψ − c|, so both norms give the same
/// partition (the L∞ centroids come from Powell's method, the L2 ones in closed form).
#[test]
fn one_mode_linf_equals_l2() {
    let m = icosphere(3);
    let z: Vec<f64> = m.positions.iter().map(|p| p[2] + 0.3 * p[0] * p[1]).collect();
    let p = EigenSegParams { clusters: 3, eta: 0.05, ..Default::default() };
    let l2 = segment_eigen(&m, std::slice::from_ref(&z), &p).unwrap();
    let linf =
        segment_eigen(&m, std::slice::from_ref(&z), &EigenSegParams { metric: cvt_core::Metric::LInf, ..p }).unwrap();
    let differ = l2.vertex_labels.iter().zip(&linf.vertex_labels).filter(|(a, b)| a != b).count();
    assert!(differ <= m.num_vertices() / 200, "{differ} of {} vertices differ", m.num_vertices());
}

/// Same seed, same result on one and two threads, for both norms.
#[test]
fn same_result_on_one_and_two_threads() {
    let m = icosphere(3);
    let modes: Vec<Vec<f64>> =
        (0..3).map(|k| m.positions.iter().map(|p| p[k] + 0.2 * p[(k + 1) % 3].powi(2)).collect()).collect();
    for metric in [cvt_core::Metric::L2, cvt_core::Metric::LInf] {
        let p = EigenSegParams { clusters: 5, metric, seed: 4, ..Default::default() };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| segment_eigen(&m, &modes, &p).unwrap())
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a.vertex_labels, b.vertex_labels);
        assert_eq!(a.energy, b.energy);
        assert_eq!(a.features, b.features);
    }
}

/// Bad parameters and inputs are refused by name.
#[test]
fn bad_input_is_refused() {
    let m = icosphere(2);
    let x = xs(&m);
    let p = EigenSegParams::default();
    let err = |modes: &[Vec<f64>], p: &EigenSegParams| segment_eigen(&m, modes, p).unwrap_err().to_string();
    assert!(err(std::slice::from_ref(&x), &EigenSegParams { eta: -1.0, ..p }).contains("eta"));
    assert!(err(std::slice::from_ref(&x), &EigenSegParams { omega: 0, ..p }).contains("omega"));
    assert!(err(&[], &p).contains("modes"));
    assert!(err(&[x[..10].to_vec()], &p).contains("values for"));
    assert!(err(&[vec![1.0; m.num_vertices()]], &p).contains("constant"));
    let mut nan = x.clone();
    nan[3] = f64::NAN;
    assert!(err(&[nan], &p).contains("finite"));
    let mut open = m.clone();
    open.triangles.pop();
    assert!(segment_eigen(&open, std::slice::from_ref(&x), &p).is_err());
}
