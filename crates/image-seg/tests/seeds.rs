//! The warm start's claim (docs/segmentation.md): on a grey image, harmonic k-means settled on
//! the distinct values hands the edge stage the same generators from every seed, so HEWCVT
//! ends at one labelling whatever the seed. (Stopping it at ε = 1e-4 instead fails this test:
//! SCV 1.4e-4 %, three end states. The merge–split check has its own unit test in cvt-core.)

use image_seg::{Method, SegParams, features, segment_runs};

/// A 96×96 8-bit "slice": background (70 % of the pixels) around three nested tissues, with
/// deterministic noise, and its 4-class truth.
fn slice() -> (Vec<f64>, Vec<u32>) {
    let (w, h) = (96usize, 96usize);
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut noise = || {
        // sum of four uniforms ≈ Gaussian, σ ≈ 1
        (0..4)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .sum::<f64>()
            * 1.73
    };
    let mut img = Vec::with_capacity(w * h);
    let mut truth = Vec::with_capacity(w * h);
    for y in 0..h {
        for x in 0..w {
            let r = (((x as f64 - 48.0) / 30.0).powi(2) + ((y as f64 - 48.0) / 26.0).powi(2)).sqrt();
            let (class, mean) = if r > 1.0 {
                (0, 20.0)
            } else if r > 0.8 {
                (1, 80.0)
            } else if r > 0.45 {
                (2, 140.0)
            } else {
                (3, 200.0)
            };
            img.push((mean + 22.0 * noise()).round().clamp(0.0, 255.0));
            truth.push(class);
        }
    }
    (img, truth)
}

#[test]
fn every_seed_reaches_one_hewcvt_labelling() {
    let (img, truth) = slice();
    let f = features::scalar_features(&img).unwrap();
    let p = SegParams { clusters: 4, method: Method::Hewcvt, lambda: 0.002, omega: 2, ..Default::default() };
    let m = segment_runs(&f, 1, [96, 96, 1], &p, 12, Some((&truth, 2))).unwrap();
    // One labelling: every run scores the same against the truth, and the energies differ
    // only where harmonic k-means stopped (below 1e-12 relative) — SCV far below any seed effect.
    let sas: Vec<f64> = m.runs.iter().map(|r| r.metrics.as_ref().unwrap().sa).collect();
    assert!(sas.iter().all(|&s| s == sas[0]), "{sas:?}");
    assert!(m.scv < 1e-6, "SCV {} %: {:?}", m.scv, m.energies);
    assert!(sas[0] > 0.9, "SA {}", sas[0]);
}
