//! Properties of the CVT engine.

use cvt_core::counts::LabelCounts;
use cvt_core::powell::{PowellParams, powell};
use cvt_core::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A noisy two-region image, w×h, values in [0, 1].
fn noisy_image(w: usize, h: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let base = if (x - w as f64 / 2.0).hypot(y - h as f64 / 2.0) < w as f64 / 3.0 { 0.7 } else { 0.3 };
            let g: f64 = (0..12).map(|_| rng.random::<f64>()).sum::<f64>() - 6.0; // ~N(0, 1)
            base + sigma * g
        })
        .collect()
}

fn brute_counts(nb: &Neighbourhood, labels: &[u32], l: usize) -> Vec<Vec<u16>> {
    (0..labels.len())
        .map(|i| {
            let mut c = vec![0u16; l];
            nb.for_each_neighbour(i, |j| c[labels[j] as usize] += 1);
            c
        })
        .collect()
}

#[test]
fn incremental_counts_match_brute_force_for_every_stencil() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let cases = [
        ([13, 9, 1], StencilShape::Square, 2),
        ([13, 9, 1], StencilShape::Disk, 3),
        ([7, 6, 5], StencilShape::Cube, 1),
        ([7, 6, 5], StencilShape::Sphere, 2),
    ];
    for (dims, shape, r) in cases {
        let n = dims.iter().product::<usize>();
        let nb = Neighbourhood::grid(dims, shape, r).unwrap();
        let mut labels: Vec<u32> = (0..n).map(|_| rng.random_range(0..3)).collect();
        let mut counts = LabelCounts::new(&nb, &labels, 3);
        for _ in 0..200 {
            let i = rng.random_range(0..n);
            let new = rng.random_range(0..3);
            let old = labels[i];
            if old != new {
                labels[i] = new;
                counts.relabel(&nb, i, old, new);
            }
        }
        let brute = brute_counts(&nb, &labels, 3);
        for i in 0..n {
            assert_eq!(counts.row(i), brute[i].as_slice(), "{shape:?} point {i}");
            assert_eq!(counts.total(i), brute[i].iter().sum::<u16>());
        }
    }
    // stencil sizes: disk of radius 3 holds 29 points (without the centre: 28)
    assert_eq!(GridStencil::new([9, 9, 1], StencilShape::Disk, 3).unwrap().size(), 28);
    assert_eq!(GridStencil::new([9, 9, 1], StencilShape::Square, 4).unwrap().size(), 80);
    assert_eq!(GridStencil::new([9, 9, 9], StencilShape::Sphere, 3).unwrap().size(), 122);
}

#[test]
fn colour_classes_hold_no_neighbours() {
    for nb in [
        Neighbourhood::grid([11, 7, 1], StencilShape::Disk, 2).unwrap(),
        Neighbourhood::grid([6, 5, 4], StencilShape::Cube, 1).unwrap(),
        Neighbourhood::csr(5, &[0, 2, 4, 5, 6, 6], &[1, 2, 0, 3, 4, 0]).unwrap(),
    ] {
        let n = nb.num_points().unwrap();
        let classes = nb.colouring(n);
        let mut seen = vec![false; n];
        for class in &classes {
            for &i in class {
                assert!(!seen[i as usize]);
                seen[i as usize] = true;
                nb.for_each_neighbour(i as usize, |j| {
                    assert!(!class.contains(&(j as u32)), "{i} and {j} share a colour")
                });
            }
        }
        assert!(seen.iter().all(|&s| s), "every point coloured");
    }
}

fn params(model: Model, lambda: f64, seed: u64) -> CvtParams {
    CvtParams { clusters: 3, model, lambda, init: Init::Random { seed }, max_iterations: 60, ..Default::default() }
}

#[test]
fn classic_and_edge_weighted_energy_never_increases() {
    let v = noisy_image(40, 30, 0.15, 1);
    let pts = Points::new(&v, 1).unwrap();
    for nb in [
        Neighbourhood::None,
        Neighbourhood::grid([40, 30, 1], StencilShape::Square, 2).unwrap(),
        Neighbourhood::grid([40, 30, 1], StencilShape::Disk, 3).unwrap(),
    ] {
        for (model, lambda) in [(Model::Classic, 0.0), (Model::EdgeWeighted, 0.05), (Model::EdgeWeighted, 0.5)] {
            for seed in 0..4 {
                let out = run(&pts, &nb, &params(model, lambda, seed), &Silent).unwrap();
                for w in out.energy.windows(2) {
                    assert!(w[1] <= w[0] * (1.0 + 1e-12), "{model:?} λ={lambda}: {:?}", out.energy);
                }
                assert_eq!(out.labels.len(), v.len());
                assert!(out.labels.iter().all(|&l| l < 3));
            }
        }
    }
}

#[test]
fn edge_weighted_with_zero_lambda_is_kmeans() {
    let v = noisy_image(32, 32, 0.2, 2);
    let pts = Points::new(&v, 1).unwrap();
    let nb = Neighbourhood::grid([32, 32, 1], StencilShape::Square, 3).unwrap();
    for seed in 0..3 {
        let a = run(&pts, &Neighbourhood::None, &params(Model::Classic, 0.0, seed), &Silent).unwrap();
        let b = run(&pts, &nb, &params(Model::EdgeWeighted, 0.0, seed), &Silent).unwrap();
        assert_eq!(a.labels, b.labels);
        assert_eq!(a.generators, b.generators);
        assert_eq!(a.energy, b.energy);
    }
}

#[test]
fn edge_term_smooths_noise() {
    let v = noisy_image(48, 48, 0.2, 3);
    let pts = Points::new(&v, 1).unwrap();
    let nb = Neighbourhood::grid([48, 48, 1], StencilShape::Disk, 2).unwrap();
    let truth: Vec<bool> =
        (0..48 * 48).map(|i| ((i % 48) as f64 - 24.0).hypot((i / 48) as f64 - 24.0) < 16.0).collect();
    let acc = |labels: &[u32]| {
        let agree = labels.iter().zip(&truth).filter(|(l, t)| (**l == 1) == **t).count() as f64 / truth.len() as f64;
        agree.max(1.0 - agree)
    };
    let mut p = params(Model::Classic, 0.0, 0);
    p.clusters = 2;
    let km = run(&pts, &Neighbourhood::None, &p, &Silent).unwrap();
    p.model = Model::EdgeWeighted;
    p.lambda = 0.02;
    let ew = run(&pts, &nb, &p, &Silent).unwrap();
    p.model = Model::Harmonic;
    let hw = run(&pts, &nb, &p, &Silent).unwrap();
    assert!(acc(&ew.labels) > acc(&km.labels) + 0.03, "{} vs {}", acc(&ew.labels), acc(&km.labels));
    assert!(acc(&hw.labels) > acc(&km.labels) + 0.03);
}

#[test]
fn harmonic_update_is_the_closed_form() {
    // Points 0, 1, 3 (weights 1, 2, 1) and generators 0.5, 2.5, no edge term: one iteration.
    let x = [0.0, 1.0, 3.0];
    let w = [1.0, 2.0, 1.0];
    let c = [0.5, 2.5];
    let pts = Points::new(&x, 1).unwrap().with_weights(&w).unwrap();
    let p = CvtParams {
        clusters: 2,
        model: Model::Harmonic,
        lambda: 0.0,
        init: Init::Given(c.to_vec()),
        max_iterations: 1,
        ..Default::default()
    };
    let out = run(&pts, &Neighbourhood::None, &p, &Silent).unwrap();
    // u_ik = (Σ_l d²_ik / d²_il)^-2, c_k = Σ w u x / Σ w u; E = Σ w L / Σ_l d⁻²
    let mut num = [0.0; 2];
    let mut den = [0.0; 2];
    let mut e = 0.0;
    for i in 0..3 {
        let d: Vec<f64> = c.iter().map(|ck| (x[i] - ck) * (x[i] - ck)).collect();
        for k in 0..2 {
            let u = (d[k] / d[0] + d[k] / d[1]).powi(-2);
            num[k] += w[i] * u * x[i];
            den[k] += w[i] * u;
        }
        e += w[i] * 2.0 / (1.0 / d[0] + 1.0 / d[1]);
    }
    for k in 0..2 {
        assert!((out.generators[k] - num[k] / den[k]).abs() < 1e-14, "{:?}", out.generators);
    }
    assert!((out.energy[0] - e).abs() < 1e-14);
    // the same with an edge term: chain 0–1–2, λ = 0.1; labels stay (0, 0, 1)
    let nb = Neighbourhood::csr(3, &[0, 1, 3, 4], &[1, 0, 2, 1]).unwrap();
    let p = CvtParams { lambda: 0.1, ..p };
    let out = run(&pts, &nb, &p, &Silent).unwrap();
    assert_eq!(out.labels, vec![0, 0, 1]);
    // ñ_k(i) = neighbours of i outside cluster k, for labels (0, 0, 1) on the chain 0–1–2
    let outside = [[0.0, 1.0], [1.0, 1.0], [0.0, 1.0]];
    let (mut num, mut den) = ([0.0; 2], [0.0; 2]);
    for i in 0..3 {
        let d: Vec<f64> = (0..2).map(|k| (x[i] - c[k]).powi(2) + 0.2 * outside[i][k]).collect();
        for k in 0..2 {
            let u = (d[k] / d[0] + d[k] / d[1]).powi(-2);
            num[k] += w[i] * u * x[i];
            den[k] += w[i] * u;
        }
    }
    for k in 0..2 {
        assert!((out.generators[k] - num[k] / den[k]).abs() < 1e-14, "{} vs {}", out.generators[k], num[k] / den[k]);
    }
}

#[test]
fn harmonic_cluster_update_sums_over_the_cluster() {
    // As above, but each generator's (3.8) sums over its own Voronoi cluster only:
    // labels (0, 0, 1) for generators 0.5, 2.5 on the points 0, 1, 3.
    let x = [0.0, 1.0, 3.0];
    let w = [1.0, 2.0, 1.0];
    let c = [0.5, 2.5];
    let labels = [0usize, 0, 1];
    let pts = Points::new(&x, 1).unwrap().with_weights(&w).unwrap();
    let p = CvtParams {
        clusters: 2,
        model: Model::Harmonic,
        lambda: 0.0,
        init: Init::Given(c.to_vec()),
        max_iterations: 1,
        harmonic_sum: HarmonicSum::Cluster,
        ..Default::default()
    };
    for (nb, lambda, outside) in [
        (Neighbourhood::None, 0.0, [[0.0; 2]; 3]),
        (Neighbourhood::csr(3, &[0, 1, 3, 4], &[1, 0, 2, 1]).unwrap(), 0.1, [[0.0, 1.0], [1.0, 1.0], [0.0, 1.0]]),
    ] {
        let out = run(&pts, &nb, &CvtParams { lambda, ..p.clone() }, &Silent).unwrap();
        assert_eq!(out.labels, vec![0, 0, 1]);
        // A unit dimension weight takes the generic path instead of the scalar one: same bits.
        let generic_pts = Points::new(&x, 1).unwrap().with_weights(&w).unwrap().with_dim_weights(&[1.0]).unwrap();
        let generic = run(&generic_pts, &nb, &CvtParams { lambda, ..p.clone() }, &Silent).unwrap();
        assert_eq!(generic.labels, out.labels);
        assert_eq!(
            generic.generators.iter().chain(&generic.energy).map(|v| v.to_bits()).collect::<Vec<_>>(),
            out.generators.iter().chain(&out.energy).map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        let (mut num, mut den, mut e) = ([0.0; 2], [0.0; 2], 0.0);
        for i in 0..3 {
            let d: Vec<f64> = (0..2).map(|k| (x[i] - c[k]).powi(2) + 2.0 * lambda * outside[i][k]).collect();
            let k = labels[i];
            let u = (d[k] / d[0] + d[k] / d[1]).powi(-2);
            num[k] += w[i] * u * x[i];
            den[k] += w[i] * u;
            e += w[i] * 2.0 / (1.0 / d[0] + 1.0 / d[1]);
        }
        for k in 0..2 {
            assert!((out.generators[k] - num[k] / den[k]).abs() < 1e-14, "{:?}", out.generators);
        }
        // the energy is still (3.6) over all points
        assert!((out.energy[0] - e).abs() < 1e-14);
    }
}

#[test]
fn the_cluster_reading_starts_from_harmonic_k_means() {
    // With the warm start both readings run the soft update (3.8) over all points at λ = 0 —
    // the descent of (3.6) — so they enter the edge-weighted stage from the same generators and
    // labels: the first iteration's energy, (3.6) for both, is the same number. After it the
    // updates differ.
    let v = noisy_image(48, 40, 0.2, 3);
    let pts = Points::new(&v, 1).unwrap();
    let nb = Neighbourhood::grid([48, 40, 1], StencilShape::Disk, 2).unwrap();
    for seed in 0..3 {
        let base = CvtParams { warm_start: true, ..params(Model::Harmonic, 0.01, seed) };
        let all = run(&pts, &nb, &CvtParams { harmonic_sum: HarmonicSum::All, ..base.clone() }, &Silent).unwrap();
        let own = run(&pts, &nb, &CvtParams { harmonic_sum: HarmonicSum::Cluster, ..base.clone() }, &Silent).unwrap();
        assert!(all.warmup_iterations > 1);
        assert_eq!(all.warmup_iterations, own.warmup_iterations);
        assert_eq!(all.energy[0].to_bits(), own.energy[0].to_bits(), "seed {seed}");
        assert_ne!(all.generators, own.generators, "seed {seed}");
        // and that warm-up, harmonic k-means at λ = 0, is a descent of (3.6)
        let khm = run(&pts, &Neighbourhood::None, &CvtParams { lambda: 0.0, ..base.clone() }, &Silent).unwrap();
        assert!(khm.energy.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "{:?}", khm.energy);
    }
}

#[test]
fn same_bits_for_one_and_two_threads() {
    let v = noisy_image(64, 48, 0.2, 4);
    let pts = Points::new(&v, 1).unwrap();
    let nb = Neighbourhood::grid([64, 48, 1], StencilShape::Disk, 3).unwrap();
    let go = |threads: usize, model: Model, sum: HarmonicSum, warm_start: bool, lambda_stages: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let p = CvtParams { harmonic_sum: sum, warm_start, lambda_stages, ..params(model, 0.05, 11) };
        pool.install(|| run(&pts, &nb, &p, &Silent).unwrap())
    };
    for (model, sum, warm, stages) in [
        (Model::EdgeWeighted, HarmonicSum::All, false, 1),
        (Model::Harmonic, HarmonicSum::All, false, 1),
        (Model::EdgeWeighted, HarmonicSum::All, true, 1),
        (Model::Harmonic, HarmonicSum::All, true, 1),
        (Model::Harmonic, HarmonicSum::Cluster, true, 1),
        (Model::EdgeWeighted, HarmonicSum::All, true, 4),
        (Model::Harmonic, HarmonicSum::Cluster, true, 4),
    ] {
        let (a, b) = (go(1, model, sum, warm, stages), go(2, model, sum, warm, stages));
        assert_eq!(a.stage_iterations, b.stage_iterations);
        assert_eq!(a.stage_iterations > 0, warm && stages > 1);
        assert_eq!(a.labels, b.labels);
        assert_eq!(
            a.generators.iter().map(|g| g.to_bits()).collect::<Vec<_>>(),
            b.generators.iter().map(|g| g.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(
            a.energy.iter().map(|g| g.to_bits()).collect::<Vec<_>>(),
            b.energy.iter().map(|g| g.to_bits()).collect::<Vec<_>>()
        );
    }
    let seeds: Vec<u64> = (0..4).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let one = pool.install(|| run_seeds(&pts, &nb, &params(Model::Harmonic, 0.05, 0), &seeds, &Silent).unwrap());
    let two = run_seeds(&pts, &nb, &params(Model::Harmonic, 0.05, 0), &seeds, &Silent).unwrap();
    assert_eq!(one, two);
}

#[test]
fn linf_centroid_is_found_by_powell() {
    // 2D points whose L∞ centroid (argmin Σ max(|dx|,|dy|)²) is known: the four corners of
    // the square [0,2]² → its centre; and a brute-force check on an irregular set.
    let sq = [0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 2.0, 2.0];
    let pts = Points::new(&sq, 2).unwrap();
    let p = CvtParams {
        clusters: 1,
        model: Model::Classic,
        metric: Metric::LInf,
        init: Init::Given(vec![1.7, 0.2]),
        max_iterations: 3,
        ..Default::default()
    };
    let out = run(&pts, &Neighbourhood::None, &p, &Silent).unwrap();
    assert!((out.generators[0] - 1.0).abs() < 1e-6 && (out.generators[1] - 1.0).abs() < 1e-6, "{:?}", out.generators);

    let pts_v = [0.0, 0.0, 3.0, 0.5, 1.0, 2.0, 0.2, 1.1, 2.5, 2.2];
    let f = |c: &[f64]| -> f64 { pts_v.chunks(2).map(|p| (p[0] - c[0]).abs().max((p[1] - c[1]).abs()).powi(2)).sum() };
    let got = powell(f, &[0.0, 0.0], &PowellParams { step: 0.5, tolerance: 1e-10, max_iterations: 200 });
    let mut best = (f64::INFINITY, [0.0, 0.0]);
    for a in 0..=300 {
        for b in 0..=300 {
            let c = [a as f64 * 0.01, b as f64 * 0.01];
            let v = f(&c);
            if v < best.0 {
                best = (v, c);
            }
        }
    }
    assert!(f(&got) <= best.0 + 1e-9, "powell {} vs grid {}", f(&got), best.0);
    assert!((got[0] - best.1[0]).abs() < 0.02 && (got[1] - best.1[1]).abs() < 0.02, "{got:?} vs {:?}", best.1);
    // and a smooth quadratic with a known minimum
    let q = powell(
        |c: &[f64]| (c[0] - 1.0).powi(2) + 10.0 * (c[1] + 2.0).powi(2) + (c[0] - 1.0) * (c[1] + 2.0),
        &[5.0, 5.0],
        &PowellParams { step: 1.0, tolerance: 1e-12, max_iterations: 100 },
    );
    assert!((q[0] - 1.0).abs() < 1e-6 && (q[1] + 2.0).abs() < 1e-6, "{q:?}");
}

#[test]
fn scv_of_known_values() {
    assert_eq!(scv(&[2.0, 2.0, 2.0]), 0.0);
    assert!((scv(&[1.0, 3.0]) - 50.0).abs() < 1e-12);
}

#[test]
fn bad_input_is_named() {
    assert!(matches!(Points::new(&[1.0, f64::NAN], 1), Err(CvtError::NonFinite { index: 1, .. })));
    assert!(matches!(Points::new(&[], 1), Err(CvtError::Empty)));
    assert!(matches!(Points::new(&[1.0, 2.0, 3.0], 2), Err(CvtError::BadShape { .. })));
    assert!(matches!(
        Neighbourhood::grid([4, 4, 1], StencilShape::Disk, 0),
        Err(CvtError::InvalidParameter { name: "omega", .. })
    ));
    let v = [0.0, 0.0, 1.0, 1.0];
    let pts = Points::new(&v, 1).unwrap();
    let p = CvtParams { clusters: 3, ..Default::default() };
    assert!(matches!(
        run(&pts, &Neighbourhood::None, &p, &Silent),
        Err(CvtError::TooManyClusters { clusters: 3, distinct: 2 })
    ));
    let p = CvtParams { clusters: 2, lambda: -1.0, ..Default::default() };
    assert!(matches!(
        run(&pts, &Neighbourhood::None, &p, &Silent),
        Err(CvtError::InvalidParameter { name: "lambda", .. })
    ));
    let p = CvtParams { clusters: 2, lambda_stages: 0, ..Default::default() };
    assert!(matches!(
        run(&pts, &Neighbourhood::None, &p, &Silent),
        Err(CvtError::InvalidParameter { name: "lambda_stages", .. })
    ));
    let nb = Neighbourhood::grid([3, 3, 1], StencilShape::Square, 1).unwrap();
    let p = CvtParams { clusters: 2, ..Default::default() };
    assert!(matches!(run(&pts, &nb, &p, &Silent), Err(CvtError::SizeMismatch { .. })));
}

/// A chain of 40 points, the first half at 0 and the second at 1, with clusters 0 and 1 paired:
/// the plain CVT puts them side by side; the exclusion moves one junction point to the nearest
/// other cluster, and no contact pair is left in partner clusters.
#[test]
fn exclusion_keeps_partner_clusters_apart() {
    use cvt_core::{CsrNeighbourhood, Exclusion, NO_PARTNER, Partners, run_excluding};
    let n = 40;
    let v: Vec<f64> = (0..n).map(|i| if i < 20 { 0.0 } else { 1.0 }).collect();
    let pts = Points::new(&v, 1).unwrap();
    let mut off = vec![0u32];
    let mut idx = Vec::new();
    for i in 0..n {
        if i > 0 {
            idx.push(i as u32 - 1);
        }
        if i + 1 < n {
            idx.push(i as u32 + 1);
        }
        off.push(idx.len() as u32);
    }
    let contacts = CsrNeighbourhood::new(n, &off, &idx).unwrap();
    let p = CvtParams {
        clusters: 4,
        model: Model::Classic,
        init: Init::Given(vec![0.0, 1.0, 0.4, 5.0]),
        ..Default::default()
    };
    let plain = run(&pts, &Neighbourhood::None, &p, &Silent).unwrap();
    assert_eq!((plain.labels[19], plain.labels[20]), (0, 1));
    let ex = Exclusion { contacts, partners: Partners::Fixed(vec![1, 0, NO_PARTNER, NO_PARTNER]) };
    let out = run_excluding(&pts, &Neighbourhood::None, &p, &ex, &Silent).unwrap();
    for i in 0..n - 1 {
        let (a, b) = (out.labels[i], out.labels[i + 1]);
        assert!(!matches!((a, b), (0, 1) | (1, 0)), "points {i} and {} in clusters {a} and {b}", i + 1);
    }
    // One of the two points at the junction (which one is the sweep order's choice) moved.
    let moved: Vec<usize> = (0..n).filter(|&i| out.labels[i] != plain.labels[i]).collect();
    assert!(moved == [19] || moved == [20], "{:?}", out.labels);
    assert_eq!(out.labels[moved[0]], 2);
}

#[test]
fn staged_lambda_ends_at_the_same_lambda_and_ewcvt_still_descends() {
    // λ reached in four stages: the last stage runs at the full λ (its energy, recomputed from
    // the labels and generators at λ, is the reported one) and EWCVT's energy is
    // non-increasing through it, as without stages.
    let v = noisy_image(64, 48, 0.25, 9);
    let pts = Points::new(&v, 1).unwrap();
    let nb = Neighbourhood::grid([64, 48, 1], StencilShape::Disk, 2).unwrap();
    let p = CvtParams { warm_start: true, lambda_stages: 4, ..params(Model::EdgeWeighted, 0.02, 3) };
    let out = run(&pts, &nb, &p, &Silent).unwrap();
    assert!(out.stage_iterations >= 3, "{}", out.stage_iterations);
    assert!(out.energy.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-12)), "{:?}", out.energy);
    // the reported energy is Σ d² + λ ñ at the full λ
    let l = |i: usize| out.labels[i] as usize;
    let (w, h) = (64usize, 48usize);
    let mut e = 0.0;
    for i in 0..w * h {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        let mut outside = 0.0;
        for dy in -2i64..=2 {
            for dx in -2i64..=2 {
                let (xx, yy) = (x + dx, y + dy);
                if (dx, dy) == (0, 0) || dx * dx + dy * dy > 4 || xx < 0 || yy < 0 || xx >= w as i64 || yy >= h as i64 {
                    continue;
                }
                if l((yy as usize) * w + xx as usize) != l(i) {
                    outside += 1.0;
                }
            }
        }
        let d = v[i] - out.generators[l(i)];
        e += d * d + 0.02 * outside;
    }
    // the last entry is measured before the final update of the generators, so compare with
    // the labels' energy at the generators that produced them: within the last step's change
    let last = *out.energy.last().unwrap();
    assert!((e - last).abs() <= 1e-3 * last, "recomputed {e} against {last}");
}
