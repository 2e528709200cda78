//! Helpers shared by the superpixel tests.

/// Pixels of each label, and whether each label's pixels form one 4-connected region.
pub fn regions_connected(labels: &[u32], dims: [usize; 2], n: usize) -> Vec<bool> {
    let [w, h] = dims;
    let mut seen = vec![false; labels.len()];
    let mut visited_label = vec![false; n];
    let mut connected = vec![true; n];
    for s in 0..labels.len() {
        if seen[s] {
            continue;
        }
        let l = labels[s] as usize;
        if visited_label[l] {
            connected[l] = false; // a second component of the same label
        }
        visited_label[l] = true;
        let mut stack = vec![s];
        seen[s] = true;
        while let Some(p) = stack.pop() {
            geometry::grid::for_each_face_neighbour([w, h, 1], p, |q| {
                if !seen[q] && labels[q] == labels[p] {
                    seen[q] = true;
                    stack.push(q);
                }
            });
        }
    }
    connected
}
