//! Thesis 7.1, step 4: merge small isolated segments into the neighbouring cluster with the
//! longest shared boundary.

use geometry::grid::for_each_face_neighbour;

/// Face-connected (4-connected in 2D, 6 in 3D) components of equal label smaller than
/// `min_size` take the label that shares most faces with them. Repeated until no component is
/// small or nothing changes (a small component surrounded only by small ones merges once its
/// neighbours have). Returns the number of components merged. Deterministic: components are
/// processed in order of their first voxel.
pub fn merge_small_segments(labels: &mut [u32], dims: [usize; 3], min_size: usize) -> usize {
    let [nx, ny, nz] = dims;
    let n = labels.len();
    let mut merged = 0;
    for _pass in 0..8 {
        let mut comp = vec![u32::MAX; n];
        let mut members: Vec<u32> = Vec::new();
        let mut changed = false;
        for seed in 0..n {
            if comp[seed] != u32::MAX {
                continue;
            }
            let id = seed as u32;
            let lab = labels[seed];
            members.clear();
            members.push(seed as u32);
            comp[seed] = id;
            let mut head = 0;
            while head < members.len() {
                let i = members[head] as usize;
                head += 1;
                for_each_face_neighbour([nx, ny, nz], i, |j| {
                    if comp[j] == u32::MAX && labels[j] == lab {
                        comp[j] = id;
                        members.push(j as u32);
                    }
                });
            }
            if members.len() >= min_size || members.len() == n {
                continue;
            }
            // Shared boundary per neighbouring label.
            let mut shared: Vec<(u32, usize)> = Vec::new();
            for &i in &members {
                for_each_face_neighbour([nx, ny, nz], i as usize, |j| {
                    let l = labels[j];
                    if l != lab {
                        match shared.iter_mut().find(|(k, _)| *k == l) {
                            Some(e) => e.1 += 1,
                            None => shared.push((l, 1)),
                        }
                    }
                });
            }
            if let Some(&(to, _)) = shared.iter().max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0))) {
                for &i in &members {
                    labels[i as usize] = to;
                }
                merged += 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    merged
}
