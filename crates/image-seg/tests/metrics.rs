//! Metric definitions on hand cases, Hungarian against brute force, colour conversion, merge.

use image_seg::features::srgb_to_lab;
use image_seg::hungarian::min_cost_assignment;
use image_seg::merge::merge_small_segments;
use image_seg::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![vec![]];
    }
    let mut out = Vec::new();
    for p in permutations(n - 1) {
        for i in 0..=p.len() {
            let mut q = p.clone();
            q.insert(i, n - 1);
            out.push(q);
        }
    }
    out
}

#[test]
fn hungarian_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for n in 1..=6 {
        for _ in 0..20 {
            let cost: Vec<f64> = (0..n * n).map(|_| rng.random_range(0..50) as f64).collect();
            let a = min_cost_assignment(&cost, n, n);
            let got: f64 = a.iter().enumerate().map(|(r, c)| cost[r * n + c.unwrap()]).sum();
            let best = permutations(n)
                .iter()
                .map(|p| (0..n).map(|r| cost[r * n + p[r]]).sum::<f64>())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(got, best, "n={n}");
        }
    }
    // rectangular both ways: 2 rows, 3 columns and 3 rows, 2 columns
    let c = [5.0, 1.0, 9.0, 2.0, 8.0, 0.0];
    assert_eq!(min_cost_assignment(&c, 2, 3), vec![Some(1), Some(2)]);
    // rows (5, 1), (9, 2), (8, 0): the optimum is row 0 → col 0 and row 2 → col 1 (5 + 0),
    // row 1 unmatched.
    let c = [5.0, 1.0, 9.0, 2.0, 8.0, 0.0];
    assert_eq!(min_cost_assignment(&c, 3, 2), vec![Some(0), None, Some(1)]);
}

#[test]
fn sa_dice_and_boundaries_on_a_hand_case() {
    // 4×4: truth left half 0, right half 1; result has the labels swapped and one wrong pixel.
    let dims = [4, 4, 1];
    let truth: Vec<u32> = (0..16).map(|i| u32::from(i % 4 >= 2)).collect();
    let mut res: Vec<u32> = truth.iter().map(|&t| 7 - 7 * t).collect(); // 7 ↔ 0
    res[0] = 0;
    let m = evaluate(&res, &truth, dims, 0).unwrap();
    assert!((m.sa - 15.0 / 16.0).abs() < 1e-15);
    assert_eq!(m.mapping[7], Some(0));
    assert_eq!(m.mapping[0], Some(1));
    // class 0: 8 truth pixels, 7 predicted, all correct: Dice = 14/15; class 1: 9 predicted, 8 correct: 16/17
    assert!((m.dice[0] - 14.0 / 15.0).abs() < 1e-15 && (m.dice[1] - 16.0 / 17.0).abs() < 1e-15, "{:?}", m.dice);
    // Truth boundary: column 1 (right neighbour differs), 4 pixels. Result boundary: column 1
    // plus pixel 0 (its right neighbour differs) and pixel 0 again via its lower neighbour.
    assert_eq!(m.br, 1.0);
    assert!((m.bp - 4.0 / 5.0).abs() < 1e-15, "{}", m.bp);
    assert!((m.bf - 2.0 * 0.8 / 1.8).abs() < 1e-15);
    // with a 1-pixel tolerance the stray boundary pixel (column 0) is near the truth boundary
    let m1 = evaluate(&res, &truth, dims, 1).unwrap();
    assert_eq!(m1.bp, 1.0);
    // speckle: BR saturates, BP does not
    let speckle: Vec<u32> = (0..16).map(|i| (i % 2) as u32).collect();
    let m = evaluate(&speckle, &truth, dims, 2).unwrap();
    assert_eq!(m.br, 1.0);
    let big = [64, 64, 1];
    let truth: Vec<u32> = (0..4096).map(|i| u32::from(i % 64 >= 32)).collect();
    let speckle: Vec<u32> = (0..4096).map(|i| ((i + i / 64) % 2) as u32).collect();
    let m = evaluate(&speckle, &truth, big, 2).unwrap();
    assert_eq!(m.br, 1.0);
    assert!(m.bp < 0.1, "{}", m.bp);
    assert!(evaluate(&speckle, &truth[..100], big, 2).is_err());
}

#[test]
fn lab_of_known_colours() {
    let white = srgb_to_lab([1.0, 1.0, 1.0]);
    assert!((white[0] - 100.0).abs() < 1e-3 && white[1].abs() < 1e-3 && white[2].abs() < 1e-3, "{white:?}");
    let red = srgb_to_lab([1.0, 0.0, 0.0]);
    assert!((red[0] - 53.24).abs() < 0.01 && (red[1] - 80.09).abs() < 0.01 && (red[2] - 67.20).abs() < 0.01, "{red:?}");
    let black = srgb_to_lab([0.0, 0.0, 0.0]);
    assert!(black.iter().all(|v| v.abs() < 1e-9));
}

#[test]
fn small_segments_merge_into_the_longest_border() {
    // 6×4: left 3 columns label 0, right 3 label 1, a 1-pixel island of 2 in the left part
    // and a 2-pixel island of 3 straddling the border (shares 1 face with 0, 3 with 1... ).
    let dims = [6, 4, 1];
    let mut l: Vec<u32> = (0..24).map(|i| u32::from(i % 6 >= 3)).collect();
    l[7] = 2; // (1, 1), inside label 0
    l[15] = 3; // (3, 2)
    l[16] = 3; // (4, 2)
    let merged = merge_small_segments(&mut l, dims, 3);
    assert_eq!(merged, 2);
    assert_eq!(l[7], 0);
    assert_eq!((l[15], l[16]), (1, 1));
    assert!(l.iter().all(|&x| x <= 1));
}

#[test]
fn bad_input_is_named() {
    let dims = [8, 8, 1];
    let f = vec![0.5; 64];
    let p = SegParams { clusters: 2, ..Default::default() };
    assert!(matches!(
        segment(&f, 1, dims, &p, &cvt_core::Silent),
        Err(SegError::Cvt(cvt_core::CvtError::TooManyClusters { .. }))
    ));
    let mut g: Vec<f64> = (0..64).map(|i| i as f64).collect();
    g[5] = f64::NAN;
    assert!(matches!(features::scalar_features(&g), Err(SegError::NonFinite { index: 5 })));
    let f: Vec<f64> = (0..64).map(|i| (i % 2) as f64).collect();
    let p = SegParams { clusters: 2, omega: 0, ..Default::default() };
    assert!(matches!(
        segment(&f, 1, dims, &p, &cvt_core::Silent),
        Err(SegError::InvalidParameter { name: "omega", .. })
    ));
    let p = SegParams { clusters: 2, lambda: -0.5, ..Default::default() };
    assert!(segment(&f, 1, dims, &p, &cvt_core::Silent).is_err());
    assert!(features::scalar_features(&[]).is_err());
}
