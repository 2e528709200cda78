//! The classic smoothers and the metrics: noise goes down, Taubin keeps the volume the
//! Laplacian loses, fixed and boundary vertices stay, bad input is refused.

use geoflow::metrics::{Metrics, min_angle_deg, normal_error_deg};
use geoflow::umbrella::{UmbrellaParams, laplacian, taubin};
use geometry::generate::{add_normal_noise, icosphere};

/// A mesh against itself: no volume change, no distance, no normal error; the smallest angle
/// of an icosphere is near 60° (measured 52°–60°).
#[test]
fn metrics_of_an_unchanged_mesh_are_zero() {
    let m = icosphere(3);
    let r = Metrics::of(&m, &m, Some(&m));
    assert_eq!(r.volume_change_rel, Some(0.0));
    assert_eq!((r.mean_dist_rel, r.max_dist_rel), (Some(0.0), Some(0.0)));
    assert_eq!(r.normal_error_deg, Some(0.0));
    assert!(r.min_angle_deg > 45.0 && r.min_angle_deg <= 60.0, "{}", r.min_angle_deg);
    assert!((min_angle_deg([[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]) - 45.0).abs() < 1e-12);
    let mut other = m.clone();
    other.triangles.pop();
    assert_eq!(normal_error_deg(&m, &other), None);
}

/// On a sphere with normal noise of 0.2 × the mean edge, ten steps of either smoother lower the
/// face-normal error against the clean sphere; the Laplacian shrinks the volume by over 2 %,
/// Taubin by under 1 % — what PEERS.md's table shows for the same pair of smoothers.
#[test]
fn smoothers_remove_noise_and_taubin_keeps_the_volume() {
    let clean = icosphere(4);
    let mut noisy = clean.clone();
    add_normal_noise(&mut noisy, 0.2, 7);
    let before = Metrics::of(&noisy, &noisy, Some(&clean));
    let p = UmbrellaParams::default();
    let lap = Metrics::of(&noisy, &laplacian(&noisy, None, &p).unwrap(), Some(&clean));
    let tau = Metrics::of(&noisy, &taubin(&noisy, None, &p).unwrap(), Some(&clean));
    let (b, l, t) = (before.normal_error_deg.unwrap(), lap.normal_error_deg.unwrap(), tau.normal_error_deg.unwrap());
    assert!(l < 0.5 * b && t < 0.5 * b, "normal error {b:.2}° → Laplacian {l:.2}°, Taubin {t:.2}°");
    let (vl, vt) = (lap.volume_change_rel.unwrap(), tau.volume_change_rel.unwrap());
    assert!(vl < -0.02 && vt.abs() < 0.01, "volume: Laplacian {vl:.4}, Taubin {vt:.4}");
    assert!(tau.mean_dist_rel.unwrap() < lap.mean_dist_rel.unwrap());
}

/// Boundary vertices of an open surface and vertices the caller fixes do not move.
#[test]
fn boundary_and_fixed_vertices_stay() {
    let mut m = icosphere(2);
    m.triangles.truncate(m.triangles.len() - 5);
    add_normal_noise(&mut m, 0.1, 3);
    let topo = geometry::Topology::new(&m).unwrap();
    let boundary: Vec<u32> = topo.boundary_loops.iter().flatten().copied().collect();
    assert!(!boundary.is_empty());
    let mut fixed = vec![false; m.num_vertices()];
    fixed[0] = true;
    for out in [
        laplacian(&m, Some(&fixed), &UmbrellaParams::default()).unwrap(),
        taubin(&m, Some(&fixed), &UmbrellaParams::default()).unwrap(),
    ] {
        for &v in boundary.iter().chain([0u32].iter()) {
            assert_eq!(out.positions[v as usize], m.positions[v as usize], "vertex {v} moved");
        }
        assert!(out.positions.iter().zip(&m.positions).any(|(a, b)| a != b));
    }
}

/// λ outside (0, 1], μ not below −λ, non-finite positions and non-manifold edges are refused.
#[test]
fn bad_input_is_refused() {
    let m = icosphere(1);
    let p = UmbrellaParams::default();
    for (q, what) in [
        (UmbrellaParams { lambda: 0.0, ..p }, "lambda"),
        (UmbrellaParams { lambda: 1.5, ..p }, "lambda"),
        (UmbrellaParams { mu: -0.4, ..p }, "mu"),
    ] {
        let e = taubin(&m, None, &q).unwrap_err().to_string();
        assert!(e.contains(what), "{e}");
    }
    let mut nan = m.clone();
    nan.positions[2][0] = f64::NAN;
    assert!(laplacian(&nan, None, &p).is_err());
    let mut fin = m.clone();
    let [a, b, _] = fin.triangles[0];
    fin.positions.push([2.0; 3]);
    fin.triangles.push([a, b, fin.positions.len() as u32 - 1]);
    let e = laplacian(&fin, None, &p).unwrap_err().to_string();
    assert!(e.contains("non-manifold"), "{e}");
}
