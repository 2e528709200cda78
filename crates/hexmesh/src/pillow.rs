//! Pillowing (thesis 4.3): one layer of hexes along the boundary, so that no hex has two faces
//! on it. At a polycube edge or corner a grid hex has two or three faces on the boundary, and
//! where the surface there is smooth those faces meet at nearly 180°: no placement gives such a
//! hex a good Jacobian. After pillowing every boundary quad belongs to its own new hex and the
//! old hexes are all interior.
//!
//! Every boundary node gets an inner copy, which replaces it in the old hexes; each boundary
//! quad (a, b, c, d), counter-clockwise from outside, with its copies (a′, b′, c′, d′) becomes
//! the hex a′b′c′d′abcd (VTK order: the bottom face's normal points to the top). The copy sits
//! under its node along the node's normal (its quads' area-weighted normal), `depth` times
//! the mean length of its boundary edges deep: the pillow layer is a shell under the surface
//! quads, valid wherever they are and the surface is smooth on the scale of the depth, and at
//! a polycube edge or corner (where a grid node has no interior neighbour) it still points
//! into the solid, along the bisector. Where the old hexes now fold over the shell, the
//! optimiser's untangling moves their interior nodes.

use geometry::vec3::{add, cross, norm, normalize, scale, sub};

/// Positions and hexes after pillowing; the boundary quads keep their node indices, and
/// `inner[v]` is the copy of boundary node v (`u32::MAX` for interior nodes).
#[derive(Debug, Clone)]
pub struct Pillowed {
    /// Node positions: the old ones, then the copies.
    pub positions: Vec<[f64; 3]>,
    /// The old hexes on the copies, then one hex per boundary quad.
    pub hexes: Vec<[u32; 8]>,
    /// The copy of each old node (`u32::MAX` when it was interior).
    pub inner: Vec<u32>,
}

/// Pillows the mesh (`quads` its boundary, counter-clockwise from outside); `depth(p, n, ℓ)`
/// is how deep the copy of the node at p goes along −n (n its unit normal, ℓ its mean
/// boundary edge length).
pub fn pillow(
    positions: &[[f64; 3]],
    hexes: &[[u32; 8]],
    quads: &[[u32; 4]],
    depth: &dyn Fn([f64; 3], [f64; 3], f64) -> f64,
) -> Pillowed {
    let n = positions.len();
    let mut on = vec![false; n];
    for q in quads {
        for &v in q {
            on[v as usize] = true;
        }
    }
    let mut normal = vec![[0.0; 3]; n];
    let mut length = vec![(0.0, 0usize); n];
    for q in quads {
        let x = q.map(|v| positions[v as usize]);
        let nq = cross(sub(x[2], x[0]), sub(x[3], x[1]));
        for i in 0..4 {
            let v = q[i] as usize;
            normal[v] = add(normal[v], nq);
            length[v].0 += norm(sub(x[(i + 1) % 4], x[i])) + norm(sub(x[(i + 3) % 4], x[i]));
            length[v].1 += 2;
        }
    }
    let mut out = positions.to_vec();
    let mut inner = vec![u32::MAX; n];
    for v in 0..n {
        if !on[v] {
            continue;
        }
        inner[v] = out.len() as u32;
        let nv = normalize(normal[v]);
        let d = depth(positions[v], nv, length[v].0 / length[v].1.max(1) as f64);
        out.push(sub(positions[v], scale(nv, d)));
    }
    let swap = |v: u32| if on[v as usize] { inner[v as usize] } else { v };
    let mut new_hexes: Vec<[u32; 8]> = hexes.iter().map(|h| h.map(swap)).collect();
    for q in quads {
        let c = q.map(|v| inner[v as usize]);
        new_hexes.push([c[0], c[1], c[2], c[3], q[0], q[1], q[2], q[3]]);
    }
    Pillowed { positions: out, hexes: new_hexes, inner }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::quality::hex_scaled_jacobian;

    #[test]
    fn a_pillowed_cube_is_seven_valid_hexes() {
        let x = [
            [0., 0., 0.],
            [1., 0., 0.],
            [1., 1., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [1., 0., 1.],
            [1., 1., 1.],
            [0., 1., 1.],
        ];
        let hexes = [[0, 1, 2, 3, 4, 5, 6, 7]];
        // Outward, counter-clockwise from outside.
        let quads = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [2, 3, 7, 6], [1, 2, 6, 5], [0, 4, 7, 3]];
        let p = pillow(&x, &hexes, &quads, &|_, _, l| 0.25 * l);
        assert_eq!(p.hexes.len(), 7);
        assert_eq!(p.positions.len(), 16);
        for h in &p.hexes {
            let sj = hex_scaled_jacobian(&h.map(|v| p.positions[v as usize]));
            assert!(sj > 0.0, "{sj}");
        }
    }
}
