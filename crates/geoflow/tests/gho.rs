//! The GHO flows: the operator against the sphere's exact □, the sphere kept a sphere, the
//! volume kept, noise removed, fixed vertices kept, the same digits on any thread count, and
//! bad input refused; the MCF and bilateral baselines against their known behaviour.

use geoflow::creases::CreaseParams;
use geoflow::gho::{GhoParams, gho_flow};
use geoflow::metrics::Metrics;
use geoflow::operator::{Gho, Metric};
use geoflow::weight::Placement;
use geoflow::{Flow, GeoflowError, SmoothParams, smooth};
use geometry::TriMesh;
use geometry::generate::{add_normal_noise, box_mesh, icosphere, noisy_cube, torus, transform};
use geometry::vec3::{norm, sub};
use subdiv_iga::assemble::{AssemblyParams, Plan};

fn mean_radius(m: &TriMesh) -> f64 {
    m.positions.iter().map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()).sum::<f64>() / m.num_vertices() as f64
}

/// On a sphere of radius R, □ = −Δ/R, so the rectified and the literal stiffness are both
/// M^L / R up to the fitted surface's curvature error, and every row sums to zero. The error
/// is measured on the quadratic forms of the l = 1 and l = 2 harmonics (x, y, z, xy, yz, x² − y²)
/// and falls under refinement; near the extraordinary vertices the limit surface's curvature
/// error does not, so a row-wise norm would not converge.
#[test]
fn the_operator_on_a_sphere_is_the_lbo_over_the_radius() {
    let mut errors = Vec::new();
    for level in [2, 3, 4] {
        let mut m = icosphere(level);
        transform(&mut m, 2.0, [0.0; 3]);
        let control = subdiv_iga::fit::fit_limit(&m).unwrap();
        let plan = Plan::new(&control, &AssemblyParams::default(), true).unwrap();
        for metric in [Metric::Rectified, Metric::Literal] {
            let ops = plan.assemble(&control.positions, Some(&Gho { metric, floor: 0.0, cap: f64::INFINITY })).unwrap();
            let scale = ops.pattern.norm1(&ops.stiffness);
            let form = |vals: &[f64], f: &[f64]| {
                let mut y = vec![0.0; f.len()];
                ops.pattern.mul(vals, f, &mut y);
                y.iter().zip(f).map(|(a, b)| a * b).sum::<f64>()
            };
            let harmonics: [fn([f64; 3]) -> f64; 6] =
                [|p| p[0], |p| p[1], |p| p[2], |p| p[0] * p[1], |p| p[1] * p[2], |p| p[0] * p[0] - p[1] * p[1]];
            let worst = harmonics
                .iter()
                .map(|h| {
                    let f: Vec<f64> = control.positions.iter().map(|&p| h(p)).collect();
                    let (a, l) = (form(&ops.slo, &f), form(&ops.stiffness, &f) / 2.0);
                    ((a - l) / l).abs()
                })
                .fold(0.0, f64::max);
            errors.push(worst);
            for i in 0..ops.n {
                let s: f64 = ops.pattern.row(i).map(|k| ops.slo[k]).sum();
                assert!(s.abs() < 1e-12 * scale, "row {i} sums to {s:e}");
            }
        }
    }
    // Both metrics agree on a convex surface.
    for pair in errors.chunks(2) {
        assert!((pair[0] - pair[1]).abs() < 1e-9, "{errors:?}");
    }
    assert!(errors[2] < 0.5 * errors[0] && errors[4] < 0.5 * errors[2] && errors[4] < 1e-2, "{errors:?}");
}

/// 100 steps of Δt = 0.02 (the thesis' run) on a unit sphere: every vertex stays within 0.1 %
/// of the radius (the tangential term moves them a little off the sphere; without it, under
/// ±0.04 %).
#[test]
fn the_flow_keeps_a_sphere_a_sphere() {
    let m = icosphere(3);
    for aniso in [false, true] {
        let thesis = GhoParams { dt: 0.02, steps: 100, ..Default::default() };
        let (out, stats) = gho_flow(&m, None, aniso, &thesis).unwrap();
        for p in &out.positions {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((r - 1.0).abs() < 1e-3, "aniso {aniso}: a vertex at radius {r}");
        }
        assert_eq!(stats.steps, 100, "{stats:?}");
        // Five times as long (t = 10): the mean radius still moves by under 0.1 %.
        let (out, _) = gho_flow(&m, None, aniso, &GhoParams { steps: 100, ..Default::default() }).unwrap();
        let r = mean_radius(&out);
        assert!((r - 1.0).abs() < 1e-3, "aniso {aniso}: mean radius {r}");
    }
}

/// The unweighted flow keeps the enclosed volume without any correction (thesis (7.9): the rows
/// of □ sum to zero): under 0.5 % over the run on a noisy sphere and a noisy torus.
#[test]
fn the_isotropic_flow_keeps_the_volume_by_itself() {
    let mut sphere = icosphere(3);
    add_normal_noise(&mut sphere, 0.2, 3);
    let mut ring = torus(2.0, 0.7, 40, 16);
    add_normal_noise(&mut ring, 0.2, 4);
    // The thesis' run (Δt = 0.02): the drift left is the time discretisation's, O(Δt w²). The
    // fitted start is the input itself (the control mesh's limit is not: it has less volume).
    let p = GhoParams {
        volume_restore: false,
        tangent_speed: 0.0,
        dt: 0.02,
        steps: 100,
        control_mesh: false,
        ..Default::default()
    };
    for m in [sphere, ring] {
        let (out, stats) = gho_flow(&m, None, false, &p).unwrap();
        let dv = (out.signed_volume() - m.signed_volume()) / m.signed_volume();
        assert!(dv.abs() < 5e-3, "volume change {dv:e} ({stats:?})");
    }
}

/// A cube with normal noise (0.2 × the mean edge): both GHO flows lower the face-normal error
/// by more than 40 % and below the uniform Laplacian's (10 steps of λ = 0.5), the volume is kept
/// to 1e-6 with the restore, and the result is the same on one thread and on two.
#[test]
fn the_flows_remove_noise_keep_the_volume_and_ignore_the_thread_count() {
    let clean = box_mesh([2.0, 2.0, 2.0], 16);
    let noisy = noisy_cube(1);
    let before = Metrics::of(&noisy, &noisy, Some(&clean)).normal_error_deg.unwrap();
    let lap = smooth(&noisy, None, &SmoothParams { flow: Flow::Laplacian, ..Default::default() }).unwrap().mesh;
    let lap = Metrics::of(&noisy, &lap, Some(&clean)).normal_error_deg.unwrap();
    for aniso in [false, true] {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| gho_flow(&noisy, None, aniso, &GhoParams { threshold: 1.0, ..Default::default() }).unwrap())
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.0.positions, two.0.positions, "aniso {aniso}: thread count changed the result");
        let m = Metrics::of(&noisy, &one.0, Some(&clean));
        let after = m.normal_error_deg.unwrap();
        assert!(after < 0.6 * before && after < lap, "aniso {aniso}: {before:.2}° → {after:.2}° (Laplacian {lap:.2}°)");
        assert!(m.volume_change_rel.unwrap().abs() < 1e-6, "{m:?}");
    }
}

/// Fixed vertices come out bit-identical; the others move.
#[test]
fn fixed_vertices_do_not_move() {
    let noisy = noisy_cube(2);
    let fixed: Vec<bool> = (0..noisy.num_vertices()).map(|v| v % 3 == 0).collect();
    for flow in [Flow::GhoIso, Flow::GhoAniso, Flow::Laplacian, Flow::Taubin, Flow::Mcf, Flow::Bilateral] {
        let mut p = SmoothParams { flow, ..Default::default() };
        p.gho.steps = 10;
        let out = smooth(&noisy, Some(&fixed), &p).unwrap().mesh;
        let mut moved = 0;
        for (v, (a, b)) in noisy.positions.iter().zip(&out.positions).enumerate() {
            if fixed[v] {
                assert_eq!(a, b, "{flow:?} moved fixed vertex {v}");
            } else if a != b {
                moved += 1;
            }
        }
        assert!(moved > noisy.num_vertices() / 2, "{flow:?} moved only {moved}");
    }
}

/// Open, non-manifold or non-finite surfaces and a non-positive or NaN time step are refused
/// with an error naming the problem.
#[test]
fn bad_input_is_refused() {
    let sphere = icosphere(2);
    let mut open = sphere.clone();
    open.triangles.pop();
    let mut fin = sphere.clone();
    let [a, b, _] = fin.triangles[0];
    fin.positions.push([3.0, 3.0, 3.0]);
    fin.triangles.push([a, b, fin.positions.len() as u32 - 1]);
    let mut nan = sphere.clone();
    nan.positions[5][1] = f64::NAN;
    let p = GhoParams::default();
    for (m, what) in [(&open, "boundary"), (&fin, "non-manifold"), (&nan, "finite")] {
        let e = gho_flow(m, None, true, &p).unwrap_err().to_string();
        assert!(e.contains(what) || e.to_lowercase().contains(what), "{what}: {e}");
    }
    for dt in [0.0, -1.0, f64::NAN] {
        let e = gho_flow(&sphere, None, false, &GhoParams { dt, ..p }).unwrap_err();
        assert!(matches!(e, GeoflowError::InvalidParameter { name: "dt", .. }), "{e}");
    }
}

/// Implicit mean-curvature flow on a sphere follows r² = r₀² − 4t (dr/dt = −2/r) to within 5 %
/// of the shrinkage.
#[test]
fn mcf_shrinks_a_sphere_at_the_mean_curvature_rate() {
    let m = icosphere(4);
    let h = m.mean_edge_length();
    let p = geoflow::mcf::McfParams { steps: 10, dt: 0.5, rescale_volume: false };
    let out = geoflow::mcf::mcf(&m, None, &p).unwrap();
    let t = 10.0 * 0.5 * h * h;
    let (r0, r) = (mean_radius(&m), mean_radius(&out));
    let expected = r0 * r0 - 4.0 * t;
    assert!(((r0 * r0 - r * r) - (r0 * r0 - expected)).abs() < 0.05 * 4.0 * t, "r² {} vs {expected}", r * r);
}

/// Bilateral normal filtering keeps a noisy cube's faces flat: the normal error falls by more
/// than the Laplacian's, and the volume changes by under 1 %.
#[test]
fn bilateral_filtering_beats_the_laplacian_on_a_cube() {
    let clean = box_mesh([2.0, 2.0, 2.0], 16);
    let noisy = noisy_cube(1);
    let m = |flow| {
        let out = smooth(&noisy, None, &SmoothParams { flow, ..Default::default() }).unwrap().mesh;
        Metrics::of(&noisy, &out, Some(&clean))
    };
    let (b, l) = (m(Flow::Bilateral), m(Flow::Laplacian));
    assert!(b.normal_error_deg.unwrap() < l.normal_error_deg.unwrap(), "{b:?} vs {l:?}");
    assert!(b.volume_change_rel.unwrap().abs() < 0.01, "{b:?}");
}

/// χ reads its curvatures off the regularised surface: on a noisy cube (noise 0.2 h̄) the face
/// vertices are told from the edges and corners there, and not on the noisy surface itself,
/// where noise spikes have the curvature of an edge.
#[test]
fn the_regularised_surface_tells_the_cube_faces_from_its_edges() {
    let noisy = noisy_cube(1);
    // box_mesh(_, 16): 6 · 15² face-interior vertices, 12 · 15 + 8 on the edges and corners;
    // 6 · 13² of the face vertices are two rings or more from an edge (the regularised
    // surface's edges are about two rings wide).
    let (faces, edges, inner) = (6 * 15 * 15, 12 * 15 + 8, 6 * 13 * 13);
    assert_eq!(noisy.num_vertices(), faces + edges);
    let cases = |chi_scale: f64| {
        let p = GhoParams { steps: 1, dt: 1e-3, chi_scale, ..Default::default() };
        gho_flow(&noisy, None, true, &p).unwrap().1.chi_cases
    };
    let (smoothed, raw) = (cases(1.0), cases(0.0));
    let flat = |c: [usize; 5]| c[0];
    assert!(flat(smoothed) >= inner * 9 / 10, "regularised: {smoothed:?}");
    assert!(noisy.num_vertices() - flat(smoothed) >= edges / 2, "regularised: {smoothed:?}");
    assert!(flat(raw) < faces / 2, "raw: {raw:?}");
}

/// χ inside □ as well (Placement::Both) hides a frozen crease's curvature from the flat
/// vertices beside it. On the noisy cube at the defaults (the input as control mesh, t = 2) the
/// faces end nearer the clean normals than with χ outside only (measured: 6.69° against 7.24°;
/// at t = 4, 6.50° against 7.86°).
#[test]
fn weighting_h_inside_the_operator_denoises_the_cube_better() {
    let clean = box_mesh([2.0, 2.0, 2.0], 16);
    let noisy = noisy_cube(1);
    let error = |placement: Placement| {
        let (out, _) = gho_flow(&noisy, None, true, &GhoParams { placement, ..Default::default() }).unwrap();
        Metrics::of(&noisy, &out, Some(&clean)).normal_error_deg.unwrap()
    };
    let (both, outside) = (error(Placement::Both), error(Placement::Outside));
    assert!(both < outside - 0.3, "both {both:.2}°, outside {outside:.2}°");
}

/// Away from the creases the confined anisotropic flow is the isotropic one: on a noisy sphere,
/// where the pre-filter finds no crease, the two give the same surface.
#[test]
fn with_no_crease_found_the_anisotropic_flow_is_the_isotropic_one() {
    let mut noisy = icosphere(3);
    add_normal_noise(&mut noisy, 0.1, 3);
    let p = GhoParams { steps: 5, creases: Some(CreaseParams::default()), ..Default::default() };
    let (aniso, stats) = gho_flow(&noisy, None, true, &p).unwrap();
    let (iso, _) = gho_flow(&noisy, None, false, &p).unwrap();
    assert_eq!(stats.crease_vertices, 0);
    assert_eq!(stats.chi_cases[0], noisy.num_vertices());
    let moved = aniso.positions.iter().zip(&noisy.positions).map(|(a, b)| norm(sub(*a, *b))).fold(0.0, f64::max);
    let apart = aniso.positions.iter().zip(&iso.positions).map(|(a, b)| norm(sub(*a, *b))).fold(0.0, f64::max);
    assert!(moved > 1e-3 && apart < 1e-12 * moved.max(1.0), "moved {moved:.2e}, apart {apart:.2e}");
}
