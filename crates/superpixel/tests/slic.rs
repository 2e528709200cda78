//! SLIC on synthetic images: every pixel labelled, every superpixel 4-connected, the count near
//! K, the same output for any thread count, boundaries on a sharp edge.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use superpixel::{LabImage, SlicParams, SuperpixelError, evaluate, slic};

/// A mosaic of 40 random-colour Voronoi regions over a smooth gradient, with noise (±3 Lab).
fn mosaic(w: usize, h: usize, seed: u64) -> LabImage {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let sites: Vec<([f64; 2], [f64; 3])> = (0..40)
        .map(|_| {
            let p = [rng.random::<f64>() * w as f64, rng.random::<f64>() * h as f64];
            let c = [rng.random_range(20.0..80.0), rng.random_range(-40.0..40.0), rng.random_range(-40.0..40.0)];
            (p, c)
        })
        .collect();
    let lab = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let (_, c) = sites
                .iter()
                .min_by(|a, b| {
                    let d = |s: &[f64; 2]| (s[0] - x).powi(2) + (s[1] - y).powi(2);
                    d(&a.0).total_cmp(&d(&b.0))
                })
                .expect("sites");
            let ramp = 10.0 * x / w as f64;
            [0, 1, 2].map(|k| c[k] + if k == 0 { ramp } else { 0.0 } + rng.random_range(-3.0..3.0))
        })
        .collect();
    LabImage::new([w, h], lab).expect("finite")
}

fn check_partition(labels: &[u32], dims: [usize; 2], n: usize) {
    let [w, h] = dims;
    assert_eq!(labels.len(), w * h);
    assert!(labels.iter().all(|&l| (l as usize) < n), "every pixel labelled in 0..{n}");
    // each label one 4-connected region: flood from its first pixel reaches all its pixels
    let mut size = vec![0usize; n];
    labels.iter().for_each(|&l| size[l as usize] += 1);
    let mut seen = vec![false; w * h];
    let mut done = vec![false; n];
    for s in 0..w * h {
        let l = labels[s] as usize;
        if done[l] {
            continue;
        }
        done[l] = true;
        let (mut stack, mut reached) = (vec![s], 0);
        seen[s] = true;
        while let Some(p) = stack.pop() {
            reached += 1;
            let (x, y) = (p % w, p / w);
            for (ok, q) in
                [(x > 0, p.wrapping_sub(1)), (x + 1 < w, p + 1), (y > 0, p.wrapping_sub(w)), (y + 1 < h, p + w)]
            {
                if ok && !seen[q] && labels[q] as usize == l {
                    seen[q] = true;
                    stack.push(q);
                }
            }
        }
        assert_eq!(reached, size[l], "superpixel {l} is not 4-connected");
    }
    assert!(done.iter().all(|&d| d), "labels 0..{n} all used");
}

fn run(img: &LabImage, count: usize) -> superpixel::SlicOutput {
    slic(img, &SlicParams { count, ..Default::default() }).expect("valid parameters")
}

#[test]
fn counts_within_ten_percent_and_partitions() {
    let big = mosaic(481, 321, 1);
    for k in [50, 100, 200, 400, 800, 1200, 2000] {
        let out = run(&big, k);
        check_partition(&out.labels, big.dims, out.superpixels);
        let err = out.superpixels.abs_diff(k) as f64 / k as f64;
        assert!(err <= 0.1, "481×321, K = {k}: {} superpixels ({:.1}%)", out.superpixels, 100.0 * err);
        assert_eq!(out.residual.len(), 10);
        assert!(out.residual.iter().all(|r| r.is_finite() && *r >= 0.0));
        assert!(out.residual[9] < out.residual[0], "K = {k}: centres settle: {:?}", out.residual);
    }
    // Small K on small or thin images: a label cut by the mosaic's strong edges into two large
    // pieces is one extra superpixel, which at K = 10 is already 10%; allow 3 there.
    for (w, h, ks) in
        [(100, 60, vec![10, 30, 60, 100, 300]), (321, 481, vec![400]), (37, 5, vec![5]), (200, 3, vec![20])]
    {
        let img = mosaic(w, h, 2);
        for k in ks {
            let out = run(&img, k);
            check_partition(&out.labels, img.dims, out.superpixels);
            let allowed = if k >= 50 { k / 10 } else { (k / 10).max(3) };
            assert!(out.superpixels.abs_diff(k) <= allowed, "{w}×{h}, K = {k}: {} superpixels", out.superpixels);
        }
    }
}

#[test]
fn tiny_images() {
    let one = LabImage::new([1, 1], vec![[50.0, 0.0, 0.0]]).expect("finite");
    let out = run(&one, 1);
    assert_eq!((out.labels, out.superpixels), (vec![0], 1));
    // as many superpixels as pixels: the connectivity step (min size ¼ px) keeps them all
    let img = mosaic(4, 3, 3);
    let out = run(&img, 12);
    check_partition(&out.labels, img.dims, out.superpixels);
    assert_eq!(out.superpixels, 12);
}

#[test]
fn same_output_for_one_and_four_threads() {
    let img = mosaic(241, 161, 4);
    let p = SlicParams { count: 300, ..Default::default() };
    let with = |n: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().expect("thread pool");
        pool.install(|| slic(&img, &p).expect("valid"))
    };
    let (a, b) = (with(1), with(4));
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.residual, b.residual, "bit-identical centre updates");
}

#[test]
fn boundaries_hug_a_sharp_vertical_edge() {
    // two flat colours split at a column that is not a multiple of the grid step, plus noise
    let (w, h, edge) = (200, 120, 83);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let lab = (0..w * h)
        .map(|i| {
            let base = if i % w < edge { [35.0, 40.0, 20.0] } else { [70.0, -30.0, 45.0] };
            base.map(|v| v + rng.random_range(-2.0..2.0))
        })
        .collect();
    let img = LabImage::new([w, h], lab).expect("finite");
    let truth: Vec<u32> = (0..w * h).map(|i| (i % w >= edge) as u32).collect();
    for k in [50, 200] {
        let out = run(&img, k);
        let m = evaluate(&out.labels, &truth, [w, h], 2).expect("same size");
        assert!(m.br >= 0.95, "K = {k}: BR@2 {}", m.br);
        assert!(m.ue_np < 0.01, "K = {k}: superpixels straddle the edge: UE_NP {}", m.ue_np);
    }
}

#[test]
fn bad_parameters_are_errors() {
    let img = mosaic(10, 10, 6);
    let bad = |p: SlicParams, name: &str| match slic(&img, &p) {
        Err(SuperpixelError::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
        other => panic!("{name}: {other:?}"),
    };
    bad(SlicParams { count: 0, ..Default::default() }, "count");
    bad(SlicParams { count: 101, ..Default::default() }, "count");
    bad(SlicParams { count: 10, compactness: 0.0, ..Default::default() }, "compactness");
    bad(SlicParams { count: 10, compactness: f64::NAN, ..Default::default() }, "compactness");
    bad(SlicParams { count: 10, compactness: f64::INFINITY, ..Default::default() }, "compactness");
    bad(SlicParams { count: 10, min_size_factor: -1.0, ..Default::default() }, "min_size_factor");
    // zero iterations: the grid cells themselves
    let out = slic(&img, &SlicParams { count: 4, iterations: 0, ..Default::default() }).expect("valid");
    assert_eq!((out.superpixels, out.residual.len()), (4, 0));
}
