//! Properties of the adaptive and uniform pipelines on generated images.

use superpixel::LabImage;
use superpixel::adaptive::{AdaptiveParams, Mode, superpixels};

mod common;
use common::regions_connected;

/// Smooth colour blobs with sharp-edged discs, and seeded noise.
fn test_image(w: usize, h: usize, seed: u64) -> LabImage {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut noise = move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 6.0
    };
    let lab = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            let disc = ((x - 0.3 * w as f64).hypot(y - 0.5 * h as f64) < 0.2 * h as f64) as u8 as f64;
            let disc2 = ((x - 0.75 * w as f64).hypot(y - 0.3 * h as f64) < 0.12 * h as f64) as u8 as f64;
            [
                40.0 + 30.0 * disc - 20.0 * disc2 + 5.0 * (x / 17.0).sin() + noise(),
                10.0 * (y / 23.0).cos() + 25.0 * disc2 + noise(),
                -15.0 * disc + noise(),
            ]
        })
        .collect();
    LabImage::new([w, h], lab).expect("finite Lab values")
}

/// Every label of 0..n is used and each is one 4-connected region.
fn connected(labels: &[u32], dims: [usize; 2], n: usize) -> bool {
    let mut used = vec![false; n];
    labels.iter().for_each(|&l| used[l as usize] = true);
    used.iter().all(|&u| u) && regions_connected(labels, dims, n).iter().all(|&c| c)
}

#[test]
fn every_pixel_labelled_and_every_superpixel_connected() {
    let img = test_image(160, 107, 1);
    for mode in [Mode::Adaptive, Mode::Uniform] {
        for k in [40, 150] {
            let out = superpixels(&img, &AdaptiveParams { mode, count: Some(k), ..Default::default() }, false).unwrap();
            assert_eq!(out.labels.len(), img.len());
            assert!(out.labels.iter().all(|&l| (l as usize) < out.superpixels), "{mode:?} {k}: label out of range");
            assert!(
                connected(&out.labels, img.dims, out.superpixels),
                "{mode:?} {k}: a superpixel is not one 4-connected region"
            );
        }
    }
}

#[test]
fn uniform_count_is_within_ten_percent() {
    for (w, h, k) in [(160, 107, 40), (160, 107, 300), (97, 211, 120), (64, 64, 16)] {
        let img = test_image(w, h, 2);
        let out =
            superpixels(&img, &AdaptiveParams { mode: Mode::Uniform, count: Some(k), ..Default::default() }, false)
                .unwrap();
        let err = out.superpixels.abs_diff(k) as f64 / k as f64;
        assert!(err <= 0.1, "{w}×{h}, K = {k}: {} superpixels", out.superpixels);
    }
}

#[test]
fn plane_cvt_energy_never_increases() {
    let img = test_image(160, 107, 3);
    let out = superpixels(&img, &AdaptiveParams { count: Some(120), ..Default::default() }, false).unwrap();
    for w in out.plane_energy.windows(2) {
        assert!(w[1] <= w[0] * (1.0 + 1e-12), "plane CVT energy rose: {:?}", out.plane_energy);
    }
}

#[test]
fn local_hewcvt_energy_falls() {
    // A rising iteration would be undone and end the run, so the test asks for more: the
    // energy falls over several accepted iterations, each one no higher than the last.
    let img = test_image(160, 107, 6);
    for mode in [Mode::Adaptive, Mode::Uniform] {
        let out = superpixels(&img, &AdaptiveParams { mode, count: Some(120), ..Default::default() }, false).unwrap();
        let e = &out.energy;
        assert!(e.windows(2).all(|w| w[1] <= w[0]), "{mode:?}: {e:?}");
        assert!(out.iterations >= 3, "{mode:?}: stopped after {} iterations ({e:?})", out.iterations);
        assert!(e[e.len() - 1] < 0.99 * e[0], "{mode:?}: energy barely fell: {e:?}");
    }
}

#[test]
fn adaptive_superpixels_are_smaller_where_the_image_has_detail() {
    // Left half flat, right half a fine sinusoidal texture: the quadtree puts more seeds on the right.
    let (w, h) = (128, 96);
    let lab = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if x < w / 2 {
                [50.0, 0.0, 0.0]
            } else {
                [50.0 + 30.0 * (x as f64 / 4.0).sin() * (y as f64 / 4.0).sin(), 10.0, 0.0]
            }
        })
        .collect();
    let img = LabImage::new([w, h], lab).unwrap();
    let mut p = AdaptiveParams { count: Some(100), ..Default::default() };
    // The thesis' MinL 3 alone gives 64 uniform leaves: let the quadtree choose.
    p.quadtree.min_level = 1;
    let out = superpixels(&img, &p, false).unwrap();
    let mut left = std::collections::BTreeSet::new();
    let mut right = std::collections::BTreeSet::new();
    for (i, &l) in out.labels.iter().enumerate() {
        if i % w < w / 4 {
            left.insert(l);
        } else if i % w >= 3 * w / 4 {
            right.insert(l);
        }
    }
    assert!(right.len() > 2 * left.len(), "left quarter {} superpixels, right quarter {}", left.len(), right.len());
}

#[test]
fn same_result_on_one_and_three_threads() {
    let img = test_image(150, 100, 4);
    let p = AdaptiveParams { count: Some(100), ..Default::default() };
    let run = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| superpixels(&img, &p, false).unwrap())
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.energy, b.energy);
    assert_eq!(a.plane_energy, b.plane_energy);
}

#[test]
fn bad_requests_are_errors() {
    let img = test_image(20, 10, 5);
    for k in [0, 201] {
        assert!(superpixels(&img, &AdaptiveParams { count: Some(k), ..Default::default() }, false).is_err(), "K = {k}");
    }
    let one = LabImage::new([1, 1], vec![[50.0, 0.0, 0.0]]).unwrap();
    let out = superpixels(&one, &AdaptiveParams { count: Some(1), ..Default::default() }, false).unwrap();
    assert_eq!(out.superpixels, 1);
}
