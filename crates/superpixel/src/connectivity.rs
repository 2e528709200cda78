//! Connectivity post-processing of superpixel labels (the last step of SLIC, Achanta et al.
//! 2012, and of the adaptive method): every output superpixel is one 4-connected region of at
//! least `min_size` pixels.
//!
//! The labels are first split into their 4-connected components, so a label that falls apart
//! into several large pieces becomes several superpixels. Components of at least `min_size`
//! pixels are kept as they are. Every smaller component (a *fragment*) is merged into the
//! adjacent superpixel with which it shares the **longest boundary** (counted in 4-neighbour
//! pixel edges), rather than SLIC's "the label found first next to the fragment's first pixel":
//! the longest boundary is the neighbour the fragment is most part of, while SLIC's choice
//! depends on where the raster scan enters the fragment.
//!
//! Fragments are visited in raster order of their first pixel, and the candidates of a fragment
//! are the large components next to it and the fragments before it (whose superpixel is
//! already decided), never fragments after it. That keeps the whole step one O(pixels) pass
//! with no iteration: a fragment's first pixel always has an upper or left neighbour in an
//! earlier component, so only the component holding pixel (0, 0) can find no candidate. That
//! one becomes the root of its own superpixel, later fragments may join it, and if it is still
//! smaller than `min_size` at the end it is merged whole into its longest-boundary neighbour.
//! Ties go to the candidate whose first pixel comes first in raster order.
//!
//! Hence after the step every superpixel has at least `min_size` pixels unless the image holds
//! a single superpixel (e.g. the whole image is smaller than `min_size`).

use geometry::grid::for_each_face_neighbour;

use crate::error::{SuperpixelError, invalid};

const NONE: u32 = u32::MAX;

/// Makes every superpixel of `labels` (`w·h`, x fastest; any `u32` values) one 4-connected
/// region of at least `min_size` pixels, in place, and returns their number n.
///
/// Output labels are `0..n` numbered in raster order of each superpixel's first pixel. See the
/// module documentation for which neighbour a small fragment is merged into. `min_size` 0 or 1
/// only splits labels into their connected components. O(pixels), sequential, deterministic.
///
/// Errors: `Empty` for a zero-sized grid, `InvalidParameter` when `labels.len() != w·h` or the
/// image has more pixels than `u32` labels can number.
pub fn enforce_connectivity(labels: &mut [u32], dims: [usize; 2], min_size: usize) -> Result<usize, SuperpixelError> {
    let [w, h] = dims;
    let n = w.checked_mul(h).ok_or_else(|| invalid("dims", format!("{w}×{h} overflows")))?;
    if n == 0 {
        return Err(SuperpixelError::Empty);
    }
    if labels.len() != n {
        return Err(invalid("labels", format!("{} labels for a {w}×{h} image", labels.len())));
    }
    if n >= NONE as usize {
        return Err(invalid("dims", format!("{w}×{h} has more pixels than u32 labels can number")));
    }
    let comps = Components::of(labels, dims);
    let nc = comps.count();
    let large: Vec<bool> = (0..nc).map(|c| comps.size(c) >= min_size).collect();

    // root[c]: the component whose superpixel c ends in (itself for large components).
    let mut root: Vec<u32> = (0..nc as u32).collect();
    let mut group_size: Vec<usize> = (0..nc).map(|c| if large[c] { comps.size(c) } else { 0 }).collect();
    let mut tally = Tally::new(nc);
    for c in 0..nc {
        if large[c] {
            continue;
        }
        for &p in comps.pixels(c) {
            comps.for_each_neighbour(p as usize, |q| {
                let d = comps.comp[q] as usize;
                if d == c {
                    return;
                }
                if large[d] {
                    tally.add(d as u32);
                } else if d < c {
                    tally.add(root[d]);
                }
            });
        }
        let r = tally.take_best().unwrap_or(c as u32);
        root[c] = r;
        group_size[r as usize] += comps.size(c);
    }

    // Only component 0 can root a group of fragments; merge it if it stayed too small.
    if !large[0] && root[0] == 0 && group_size[0] < min_size {
        let members: Vec<usize> = (0..nc).filter(|&c| root[c] == 0).collect();
        for &c in &members {
            for &p in comps.pixels(c) {
                comps.for_each_neighbour(p as usize, |q| {
                    let r = root[comps.comp[q] as usize];
                    if r != 0 {
                        tally.add(r);
                    }
                });
            }
        }
        if let Some(r) = tally.take_best() {
            for &c in &members {
                root[c] = r;
            }
        }
    }

    let mut new_id = vec![NONE; nc];
    let mut next = 0u32;
    for (l, &c) in labels.iter_mut().zip(&comps.comp) {
        let r = root[c as usize] as usize;
        if new_id[r] == NONE {
            new_id[r] = next;
            next += 1;
        }
        *l = new_id[r];
    }
    Ok(next as usize)
}

/// 4-connected components of equal labels, numbered in raster order of their first pixel,
/// with their pixels grouped (CSR).
struct Components {
    dims: [usize; 2],
    /// Component of every pixel.
    comp: Vec<u32>,
    /// Pixels grouped by component.
    order: Vec<u32>,
    /// `order[start[c]..start[c + 1]]` are the pixels of component c.
    start: Vec<usize>,
}

impl Components {
    fn of(labels: &[u32], dims: [usize; 2]) -> Self {
        let n = labels.len();
        let mut c = Components { dims, comp: vec![NONE; n], order: Vec::with_capacity(n), start: vec![0] };
        for seed in 0..n {
            if c.comp[seed] != NONE {
                continue;
            }
            let id = (c.start.len() - 1) as u32;
            c.comp[seed] = id;
            c.order.push(seed as u32);
            // Breadth-first fill: `order` itself is the queue.
            let mut head = c.order.len() - 1;
            while head < c.order.len() {
                let p = c.order[head] as usize;
                head += 1;
                let l = labels[p];
                let (comp, order) = (&mut c.comp, &mut c.order);
                neighbours4(dims, p, |q| {
                    if comp[q] == NONE && labels[q] == l {
                        comp[q] = id;
                        order.push(q as u32);
                    }
                });
            }
            c.start.push(c.order.len());
        }
        c
    }

    fn count(&self) -> usize {
        self.start.len() - 1
    }

    fn size(&self, c: usize) -> usize {
        self.start[c + 1] - self.start[c]
    }

    fn pixels(&self, c: usize) -> &[u32] {
        &self.order[self.start[c]..self.start[c + 1]]
    }

    fn for_each_neighbour(&self, p: usize, f: impl FnMut(usize)) {
        neighbours4(self.dims, p, f)
    }
}

fn neighbours4(dims: [usize; 2], p: usize, f: impl FnMut(usize)) {
    for_each_face_neighbour([dims[0], dims[1], 1], p, f)
}

/// Boundary counts per candidate with O(touched) reset, so each fragment costs its perimeter.
struct Tally {
    count: Vec<u32>,
    touched: Vec<u32>,
}

impl Tally {
    fn new(n: usize) -> Self {
        Tally { count: vec![0; n], touched: Vec::new() }
    }

    fn add(&mut self, c: u32) {
        if self.count[c as usize] == 0 {
            self.touched.push(c);
        }
        self.count[c as usize] += 1;
    }

    /// The candidate with the most edges (ties: the smallest id), and resets.
    fn take_best(&mut self) -> Option<u32> {
        let mut best: Option<(u32, u32)> = None;
        for &c in &self.touched {
            let k = self.count[c as usize];
            if best.is_none_or(|(bk, bc)| k > bk || (k == bk && c < bc)) {
                best = Some((k, c));
            }
            self.count[c as usize] = 0;
        }
        self.touched.clear();
        best.map(|(_, c)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_label_becomes_two_superpixels() {
        // label 7 in two separate columns, label 3 between them
        let mut l = vec![7, 3, 7, 7, 3, 7];
        let n = enforce_connectivity(&mut l, [3, 2], 1).expect("valid");
        assert_eq!(n, 3);
        assert_eq!(l, vec![0, 1, 2, 0, 1, 2]);
    }

    #[test]
    fn fragment_joins_longest_boundary() {
        // 4×3: the single pixel of label 9 at (1,1) touches label 1 on three sides (left,
        // up, down) and label 2 on one (right).
        #[rustfmt::skip]
        let mut l = vec![
            1, 1, 2, 2,
            1, 9, 2, 2,
            1, 1, 2, 2,
        ];
        let n = enforce_connectivity(&mut l, [4, 3], 2).expect("valid");
        assert_eq!(n, 2);
        assert_eq!(l[5], 0, "joined the left label");
        // the same fragment touching 2 more than 1 joins 2, although 1 is found first in raster order
        #[rustfmt::skip]
        let mut l = vec![
            1, 2, 2, 2,
            1, 9, 2, 2,
            1, 2, 2, 2,
        ];
        enforce_connectivity(&mut l, [4, 3], 2).expect("valid");
        assert_eq!(l[5], l[6]);
    }

    #[test]
    fn fragments_at_the_origin_form_a_superpixel_or_merge() {
        // four one-pixel fragments in the top-left 2×2 block, then one region of label 1
        #[rustfmt::skip]
        let block = vec![
            5, 6, 1, 1,
            7, 8, 1, 1,
            1, 1, 1, 1,
        ];
        // min_size 3: the fragments glue into one 4-pixel superpixel at the origin
        let mut l = block.clone();
        assert_eq!(enforce_connectivity(&mut l, [4, 3], 3).expect("valid"), 2);
        assert_eq!(l, vec![0, 0, 1, 1, 0, 0, 1, 1, 1, 1, 1, 1]);
        // min_size 5: the glued group is still too small and joins its neighbour
        let mut l = block;
        assert_eq!(enforce_connectivity(&mut l, [4, 3], 5).expect("valid"), 1);
        assert!(l.iter().all(|&v| v == 0));
    }

    #[test]
    fn image_smaller_than_min_size_is_one_superpixel() {
        let mut l = vec![0, 1, 2, 3, 4, 5];
        assert_eq!(enforce_connectivity(&mut l, [3, 2], 100).expect("valid"), 1);
        assert_eq!(l, vec![0; 6]);
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(matches!(enforce_connectivity(&mut [], [0, 3], 1), Err(SuperpixelError::Empty)));
        assert!(matches!(
            enforce_connectivity(&mut [1, 2, 3], [2, 2], 1),
            Err(SuperpixelError::InvalidParameter { name: "labels", .. })
        ));
    }
}
