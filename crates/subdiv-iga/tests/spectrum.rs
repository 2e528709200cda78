//! The spectrum API: sphere accuracy against the cotangent baseline, SLO = LBO on the sphere,
//! determinism, and refusals of bad input.

use geometry::generate::icosphere;
use subdiv_iga::SubdivError;
use subdiv_iga::assemble::SloWeight;
use subdiv_iga::sparse_eigen::EigenParams;
use subdiv_iga::spectrum::{Fit, Operator, SpectrumParams, spectrum};

fn sphere_error(values: &[f64]) -> f64 {
    (1..16)
        .map(|j| {
            let l = (j as f64).sqrt().floor();
            (values[j] - l * (l + 1.0)).abs() / (l * (l + 1.0))
        })
        .fold(0.0, f64::max)
}

fn params(operator: Operator, modes: usize) -> SpectrumParams {
    SpectrumParams { operator, eigen: EigenParams { modes, ..Default::default() }, ..Default::default() }
}

/// At equal unknowns (icosphere levels 1–4: 42 to 2562 vertices, dense and sparse solvers) the
/// isogeometric LBO on the fitted limit surface is at least 10 times more accurate than the
/// cotangent Laplacian on eigenvalues 2–16 (measured ratios 36, 18, 55, 114), and converges
/// (measured 5.7e-3, 3.2e-3, 2.6e-4, 3.2e-5; cotangent 2.1e-1 … 3.6e-3, as libigl in PEERS.md).
#[test]
fn loop_iga_beats_cotan_tenfold_on_the_sphere() {
    let mut last = f64::INFINITY;
    for level in 1..=4 {
        let mesh = icosphere(level);
        let iga = spectrum(&mesh, &params(Operator::Lbo, 16)).unwrap();
        let cot = spectrum(&mesh, &params(Operator::Cotan, 16)).unwrap();
        assert!(iga.certified && cot.certified);
        let solver = if mesh.num_vertices() < subdiv_iga::spectrum::DENSE_BELOW { "dense" } else { "sparse" };
        assert_eq!((iga.solver, iga.dofs), (solver, mesh.num_vertices()));
        let (ei, ec) = (sphere_error(&iga.eigenvalues), sphere_error(&cot.eigenvalues));
        assert!(ec > 10.0 * ei, "level {level}: IGA {ei:.3e}, cotan {ec:.3e}");
        assert!(ei < last, "level {level}: {ei:.3e} after {last:.3e}");
        last = ei;
        assert!(iga.residuals.iter().all(|&r| r < 1e-9), "{:?}", iga.residuals);
    }
    assert!(last < 5e-5);
}

/// On the sphere B = −G/R, so the SLO with Φ = 1 is R² times the LBO, and with Φ = K it is the
/// LBO / R²: on the fitted unit limit sphere the spectra agree to the curvature error of the
/// fit, which converges (largest relative difference over λ2–λ9 measured 4.1e-2, 6.9e-3,
/// 3.2e-3 for Φ = 1 and 3.1e-2, 1.1e-2, 4.6e-3 for Φ = K on 162, 642, 2562 unknowns).
#[test]
fn slo_with_unit_weight_is_the_lbo_on_the_sphere() {
    for w in [SloWeight::One { epsilon_rel: 1e-3 }, SloWeight::Curvature] {
        let mut last = f64::INFINITY;
        for level in 2..=4 {
            let mesh = icosphere(level);
            let lbo = spectrum(&mesh, &params(Operator::Lbo, 9)).unwrap();
            let slo = spectrum(&mesh, &params(Operator::Slo(w), 9)).unwrap();
            let worst = (1..9)
                .map(|j| (slo.eigenvalues[j] - lbo.eigenvalues[j]).abs() / lbo.eigenvalues[j])
                .fold(0.0, f64::max);
            println!("{w:?} level {level}: largest relative difference {worst:.2e}");
            assert!(worst < 0.6 * last, "{w:?} level {level}: {worst:.2e} after {last:.2e}");
            last = worst;
        }
        assert!(last < 5e-3, "{w:?}: {last:.2e}");
    }
}

/// The modes do not depend on the thread count, and every output is finite; the values at
/// the vertices are the limit surface's (fitted: the input vertices).
#[test]
fn same_modes_on_one_and_two_threads() {
    let mesh = icosphere(4);
    let p = params(Operator::Slo(SloWeight::One { epsilon_rel: 0.1 }), 6);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| spectrum(&mesh, &p).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.eigenvalues, b.eigenvalues);
    assert!(a.at_vertices == b.at_vertices, "the modes differ between 1 and 2 threads");
    assert!(a.at_vertices.iter().flatten().all(|x| x.is_finite()));
}

/// Asking for a number of modes that ends inside a multiplet (2 or 3 of the sphere's l = 1
/// triplet, 6 inside the l = 2 quintet) still certifies: the inertia shift goes past the
/// multiplet, and the values returned are the smallest ones.
#[test]
fn modes_ending_inside_a_multiplet_are_certified() {
    let mesh = icosphere(4);
    for k in [2, 3, 6] {
        let s = spectrum(&mesh, &params(Operator::Lbo, k)).unwrap();
        assert_eq!((s.solver, s.eigenvalues.len()), ("sparse", k));
        assert!(s.certified, "{k} modes: {:?} below {:?}", s.below_shift, s.certificate_shift);
        assert_eq!(s.below_shift, Some(if k == 6 { 9 } else { 4 }));
        assert!(s.eigenvalues[1..].iter().zip([2.0, 2.0, 2.0, 6.0, 6.0]).all(|(a, b)| (a - b).abs() < 1e-3 * b));
    }
}

/// Open and non-manifold surfaces, isolated vertices, and more modes than unknowns are refused
/// with errors that say so.
#[test]
fn bad_input_is_refused() {
    let p = params(Operator::Lbo, 6);
    let mut open = icosphere(1);
    open.triangles.pop();
    let e = spectrum(&open, &p).unwrap_err().to_string();
    assert!(e.contains("boundary") || e.contains("open") || e.contains("closed"), "{e}");
    let mut nonmanifold = icosphere(1);
    let t = nonmanifold.triangles[0];
    nonmanifold.triangles.push([t[0], t[1], 7]);
    let e = spectrum(&nonmanifold, &p).unwrap_err().to_string();
    assert!(e.contains("manifold"), "{e}");
    let mut isolated = icosphere(1);
    isolated.positions.push([5.0, 5.0, 5.0]);
    let e = spectrum(&isolated, &p).unwrap_err();
    assert!(matches!(e, SubdivError::IsolatedVertices { count: 1, first: 42 }), "{e}");
    for op in [Operator::Lbo, Operator::Cotan] {
        let e = spectrum(&icosphere(1), &params(op, 42)).unwrap_err().to_string();
        assert!(e.contains("modes") && e.contains("42 unknowns"), "{e}");
    }
    let mut nan = icosphere(1);
    nan.positions[3][1] = f64::NAN;
    assert!(spectrum(&nan, &SpectrumParams { fit: Fit::Control, ..p }).is_err());
}
