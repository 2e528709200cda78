//! The uniform hex mesh of a lattice solid: one hex per inside cell, its boundary quads with
//! their outward directions, and a check that the boundary is one closed genus-0 manifold (a
//! polycube's surface is a sphere; two cells touching only along an edge or at a corner
//! would not be).

use std::collections::HashMap;

use crate::error::HexError;
use crate::lattice::Lattice;

/// Hexes, nodes and boundary of the lattice solid.
#[derive(Debug, Clone)]
pub struct GridMesh {
    /// Lattice coordinates of every node.
    pub nodes: Vec<[usize; 3]>,
    /// Hexes in VTK order (right-handed in lattice coordinates).
    pub hexes: Vec<[u32; 8]>,
    /// Boundary quads, counter-clockwise seen from outside.
    pub quads: Vec<[u32; 4]>,
    /// Outward direction of every boundary quad (0..6: +X −X +Y −Y +Z −Z).
    pub quad_direction: Vec<u8>,
    /// Per node, when the cells at its lattice node fall apart into pieces that meet only
    /// along an edge or at the node (split meshes only), the cells of its own piece in the
    /// block around the node (bit 0: +x, 1: +y, 2: +z from the node's −x−y−z cell); else 0.
    pub split: Vec<u8>,
}

/// For each cell of a 2×2×2 block in `mask` (bit 0: +x, 1: +y, 2: +z), the cells of its
/// face-connected piece within the block (0 for cells not in `mask`).
pub fn block_pieces(mask: u8) -> [u8; 8] {
    let mut piece = [0u8; 8];
    for start in 0..8u8 {
        if mask & (1 << start) == 0 || piece[start as usize] != 0 {
            continue;
        }
        let mut seen = 1u8 << start;
        let mut stack = vec![start];
        while let Some(c) = stack.pop() {
            for b in 0..3 {
                let d = c ^ (1 << b);
                if mask & (1 << d) != 0 && seen & (1 << d) == 0 {
                    seen |= 1 << d;
                    stack.push(d);
                }
            }
        }
        for c in 0..8 {
            if seen & (1 << c) != 0 {
                piece[c] = seen;
            }
        }
    }
    piece
}

/// Corner offsets of a VTK hexahedron.
const HEX_OFFSETS: [[usize; 3]; 8] =
    [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];

impl GridMesh {
    /// The mesh of `lattice`'s inside cells (a polycube's solid: its boundary must be a sphere).
    pub fn new(lattice: &Lattice) -> Result<GridMesh, HexError> {
        GridMesh::from_cells(lattice.dims, &lattice.inside, 2, false)
    }

    /// The mesh of the cells marked in `inside` (x fastest over `dims`), whose boundary must
    /// be one closed 2-manifold of Euler characteristic `euler`. With `split`, cells that meet
    /// only along an edge or at a corner do not share the nodes there: each face-connected
    /// piece of a node's eight cells has a node of its own (the solid is taken face-connected,
    /// the space outside it through edges and corners too).
    pub fn from_cells(dims: [usize; 3], inside: &[bool], euler: i64, split: bool) -> Result<GridMesh, HexError> {
        let [nx, ny, _] = dims;
        let is_inside = |c: [i64; 3]| {
            (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < dims[a])
                && inside[c[0] as usize + nx * (c[1] as usize + ny * c[2] as usize)]
        };
        let node_key = |n: [usize; 3]| n[0] + (nx + 1) * (n[1] + (ny + 1) * n[2]);
        let pieces: Vec<[u8; 8]> = if split { (0..=255u8).map(block_pieces).collect() } else { Vec::new() };
        let mut index: HashMap<(usize, u8), u32> = HashMap::new();
        let mut nodes = Vec::new();
        let mut split_of = Vec::new();
        // Node `n` of the hex of cell `c`.
        let mut node = |n: [usize; 3], c: [usize; 3]| {
            let piece = if split {
                let mut mask = 0u8;
                for bit in 0..8 {
                    let cc = [0, 1, 2].map(|a| n[a] as i64 - 1 + ((bit >> a) & 1) as i64);
                    if is_inside(cc) {
                        mask |= 1 << bit;
                    }
                }
                let own = (0..3).map(|a| (c[a] + 1 - n[a]) << a).sum::<usize>();
                let p = pieces[mask as usize][own];
                if p == mask { 0 } else { p }
            } else {
                0
            };
            *index.entry((node_key(n), piece)).or_insert_with(|| {
                nodes.push(n);
                split_of.push(piece);
                (nodes.len() - 1) as u32
            })
        };
        let mut hexes = Vec::new();
        let mut quads = Vec::new();
        let mut quad_direction = Vec::new();
        for (i, &cell_inside) in inside.iter().enumerate() {
            if !cell_inside {
                continue;
            }
            let c = [i % nx, (i / nx) % ny, i / (nx * ny)];
            hexes.push(HEX_OFFSETS.map(|o| node([c[0] + o[0], c[1] + o[1], c[2] + o[2]], c)));
            for axis in 0..3 {
                let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                for plus in [true, false] {
                    let mut nb = c.map(|x| x as i64);
                    nb[axis] += if plus { 1 } else { -1 };
                    if is_inside(nb) {
                        continue;
                    }
                    let corner = |du: usize, dw: usize| {
                        let mut n = c;
                        n[axis] += usize::from(plus);
                        n[u] += du;
                        n[w] += dw;
                        n
                    };
                    let mut q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)].map(|n| node(n, c));
                    if !plus {
                        q.reverse();
                    }
                    quads.push(q);
                    quad_direction.push((2 * axis + usize::from(!plus)) as u8);
                }
            }
        }
        let mesh = GridMesh { nodes, hexes, quads, quad_direction, split: split_of };
        if mesh.hexes.is_empty() {
            return Err(HexError::NotASolid("no lattice cell is inside".into()));
        }
        mesh.check_boundary(euler)?;
        Ok(mesh)
    }

    /// The boundary is a closed 2-manifold of Euler characteristic `euler`: every edge in two
    /// quads (opposite ways), every vertex's quads one fan (2: one sphere, unless it were a
    /// sphere and a torus — which a polycube's solid does not give).
    fn check_boundary(&self, euler: i64) -> Result<(), HexError> {
        let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
        for q in &self.quads {
            for i in 0..4 {
                *edges.entry((q[i], q[(i + 1) % 4])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &n) in &edges {
            if n != 1 || edges.get(&(b, a)) != Some(&1) {
                return Err(HexError::NotASolid(format!(
                    "boundary edge {:?}–{:?} is not shared by exactly two boundary quads",
                    self.nodes[a as usize], self.nodes[b as usize]
                )));
            }
        }
        // Each vertex's link: the quads at v chained by their edges through v must close into
        // one cycle.
        let mut turns: Vec<Vec<(u32, u32)>> = vec![Vec::new(); self.nodes.len()];
        for q in &self.quads {
            for i in 0..4 {
                // At q[i], the quad turns from the edge to q[i-1] to the edge to q[i+1].
                turns[q[i] as usize].push((q[(i + 3) % 4], q[(i + 1) % 4]));
            }
        }
        let mut on_boundary = 0i64;
        for (v, t) in turns.iter().enumerate() {
            if t.is_empty() {
                continue;
            }
            on_boundary += 1;
            let (first, mut at, mut steps) = (t[0].0, t[0].1, 1);
            while at != first && steps <= t.len() {
                let Some(&(_, to)) = t.iter().find(|(from, _)| *from == at) else { break };
                at = to;
                steps += 1;
            }
            if at != first || steps != t.len() {
                return Err(HexError::NotASolid(format!(
                    "the boundary is pinched at lattice node {:?} (cells meet there only at a corner or an edge)",
                    self.nodes[v]
                )));
            }
        }
        let (v, e, f) = (on_boundary, edges.len() as i64 / 2, self.quads.len() as i64);
        if v - e + f != euler {
            return Err(HexError::NotASolid(format!(
                "the boundary has Euler characteristic {} (the surface has {euler})",
                v - e + f
            )));
        }
        Ok(())
    }

    /// Whether each node is on the boundary.
    pub fn boundary_nodes(&self) -> Vec<bool> {
        let mut on = vec![false; self.nodes.len()];
        for q in &self.quads {
            for &v in q {
                on[v as usize] = true;
            }
        }
        on
    }
}

/// Each node's neighbours along the hexes' edges (sorted, each once), for `n` nodes.
pub fn edge_neighbours(n: usize, hexes: &[[u32; 8]]) -> Vec<Vec<u32>> {
    const EDGES: [[usize; 2]; 12] =
        [[0, 1], [1, 2], [2, 3], [3, 0], [4, 5], [5, 6], [6, 7], [7, 4], [0, 4], [1, 5], [2, 6], [3, 7]];
    let mut nbrs: Vec<Vec<u32>> = vec![Vec::new(); n];
    for h in hexes {
        for [a, b] in EDGES {
            nbrs[h[a] as usize].push(h[b]);
            nbrs[h[b] as usize].push(h[a]);
        }
    }
    for l in &mut nbrs {
        l.sort_unstable();
        l.dedup();
    }
    nbrs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_meeting_along_an_edge_get_nodes_of_their_own_when_split() {
        // Cells (0, 0, 0) and (1, 1, 0) of a 2×2×1 grid share only the edge x = y = 1.
        let inside = [true, false, false, true];
        let dims = [2, 2, 1];
        assert!(matches!(GridMesh::from_cells(dims, &inside, 4, false), Err(HexError::NotASolid(_))));
        let m = GridMesh::from_cells(dims, &inside, 4, true).expect("two cubes apart");
        assert_eq!(m.nodes.len(), 16);
        assert_eq!(m.nodes.iter().filter(|n| n[0] == 1 && n[1] == 1).count(), 4);
        assert_eq!(m.split.iter().filter(|&&p| p != 0).count(), 4);
        // One piece per cell of each mask, the diagonal pair two.
        assert_eq!(block_pieces(0b1001_0110)[1], 0b0000_0010);
        assert_eq!(block_pieces(0b0000_0011)[0], 0b0000_0011);
    }
}
