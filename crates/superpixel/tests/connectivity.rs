//! Properties of `enforce_connectivity` on random label images: blocky labels with speckle, so
//! that there are large components, fragments, split labels and fragment clusters.

use proptest::prelude::*;
use superpixel::enforce_connectivity;

mod common;
use common::regions_connected;

/// 4-connected components of the input: component id per pixel and sizes.
fn components(labels: &[u32], dims: [usize; 2]) -> (Vec<usize>, Vec<usize>) {
    let mut relabelled: Vec<u32> = labels.to_vec();
    let n = enforce_connectivity(&mut relabelled, dims, 0).expect("valid");
    let mut sizes = vec![0; n];
    relabelled.iter().for_each(|&c| sizes[c as usize] += 1);
    (relabelled.into_iter().map(|c| c as usize).collect(), sizes)
}

fn label_image() -> impl Strategy<Value = (Vec<u32>, [usize; 2], usize)> {
    (1usize..24, 1usize..24, 1usize..7, 1u32..6).prop_flat_map(|(w, h, block, alphabet)| {
        let cells = w.div_ceil(block) * h.div_ceil(block);
        (
            proptest::collection::vec(0..alphabet, cells),
            proptest::collection::vec((0..w * h, 0..alphabet), 0..(w * h / 4 + 1)),
            0usize..40,
        )
            .prop_map(move |(table, speckle, min_size)| {
                let cw = w.div_ceil(block);
                let mut l: Vec<u32> = (0..w * h).map(|i| table[(i / w / block) * cw + (i % w) / block]).collect();
                for (p, v) in speckle {
                    l[p] = v;
                }
                (l, [w, h], min_size)
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn output_is_connected_consecutive_and_large((input, dims, min_size) in label_image()) {
        let mut labels = input.clone();
        let n = enforce_connectivity(&mut labels, dims, min_size).expect("valid");
        // consecutive, numbered in raster order of first pixel
        let mut next = 0u32;
        for &l in &labels {
            prop_assert!(l <= next, "label {} before {}", l, next);
            if l == next {
                next += 1;
            }
        }
        prop_assert_eq!(next as usize, n);
        // every superpixel one 4-connected region
        prop_assert!(regions_connected(&labels, dims, n).iter().all(|&c| c));
        // none below min_size unless it is the only one
        let mut sizes = vec![0usize; n];
        labels.iter().for_each(|&l| sizes[l as usize] += 1);
        prop_assert!(n == 1 || sizes.iter().all(|&s| s >= min_size), "sizes {:?} min {}", sizes, min_size);
        // input components are never split; large ones are kept apart
        let (comp, comp_size) = components(&input, dims);
        let mut out_of_comp = vec![u32::MAX; comp_size.len()];
        let mut large_in_region = vec![usize::MAX; n];
        for (p, &c) in comp.iter().enumerate() {
            if out_of_comp[c] == u32::MAX {
                out_of_comp[c] = labels[p];
                if comp_size[c] >= min_size.max(1) {
                    let r = labels[p] as usize;
                    prop_assert!(large_in_region[r] == usize::MAX || large_in_region[r] == c,
                        "two large components in superpixel {}", r);
                    large_in_region[r] = c;
                }
            }
            prop_assert_eq!(out_of_comp[c], labels[p]);
        }
        // idempotent
        let mut again = labels.clone();
        prop_assert_eq!(enforce_connectivity(&mut again, dims, min_size).expect("valid"), n);
        prop_assert_eq!(again, labels);
    }
}

#[test]
fn large_random_speckle_is_linear_and_clean() {
    // 300×200 of independent labels from 3 values: almost every component is a fragment
    let dims = [300, 200];
    let mut state = 12345u64;
    let mut labels: Vec<u32> = (0..dims[0] * dims[1])
        .map(|_| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((state >> 33) % 3) as u32
        })
        .collect();
    let n = enforce_connectivity(&mut labels, dims, 50).expect("valid");
    let mut sizes = vec![0usize; n];
    labels.iter().for_each(|&l| sizes[l as usize] += 1);
    assert!(n >= 1 && (n == 1 || sizes.iter().all(|&s| s >= 50)));
    assert!(regions_connected(&labels, dims, n).iter().all(|&c| c));
}
