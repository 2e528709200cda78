//! Grid-based all-hex meshes of a closed surface: for shapes no polycube follows.
//!
//! A polycube of 30–100 charts cannot follow a cortex's gyri or an armadillo's claws at ~30k
//! hexes; the grid-based method, which the thesis uses for its brain hex meshes (ch. 7, after
//! Zhang, Hughes and Bajaj's dual-contouring hex meshing; Sandia's Sculpt works the same way),
//! needs no parameterisation at all:
//! 1. **Cells.** The cells of a uniform grid whose centres are inside the surface (winding
//!    number along x columns: each triangle's crossings of the column lines, signed by its
//!    normal).
//! 2. **Repair.** Only the largest face-connected solid is kept and cavities are filled; where
//!    cells meet only along an edge or at a corner (the boundary would not be a manifold) the
//!    grid cannot tell which side of the surface the contact is on, and there are three
//!    readings ([`solid_at`]): cells added until no such contact is left (keeps a thin blade
//!    whole — white matter); the contacts left apart, each piece of cells with nodes of its own
//!    there ([`GridMesh::from_cells`]'s split mesh), with the least certain cell (centre
//!    nearest the surface) of each block that is still not manifold flipped in or out (keeps a
//!    sulcus narrower than a cell open — a pial surface); or left apart with cells only added.
//!    The opened reading still seals a sulcus whose cells all have their centres inside: from
//!    each surface vertex deep inside the solid, a path of cells to the outside is carved and
//!    the reading repaired again ([`pockets`]).
//!    The readings with the surface's topology compete on how far their boundary is from the
//!    surface before any node moves ([`lattice_gap`]). Where every reading joins two parts of
//!    the surface closer than a cell into handles the surface has not, for a sphere the solid
//!    of the first two readings is grown again as a ball from its deepest cell, deeper cells
//!    first, each cell (or two, or a piece left over) taken only where it keeps the ball a
//!    ball ([`grow_ball`]), so every handle is cut where it closed last, and the two balls
//!    compete. A mismatch on a surface of another genus is refused.
//! 3. **Nodes.** Every boundary node goes to its closest point on the surface and is relaxed on
//!    it (the closest points crowd onto ridges), the interior by the harmonic extension; then
//!    the pipeline's common stages — the boundary quads' optimisation on the surface, pillowing (which gives the hexes at the boundary one face
//!    on it, where a staircase gives them two or three), the untangling and scaled-Jacobian
//!    optimisation with boundary nodes sliding on the surface, the coverage moves and the
//!    metrics.
//!
//! The grid's axes are the input's, its cells centred on the bounding box and shifted by
//! [`HexParams::grid_shift`] cells; cell size from [`Resolution`] (for `Hexes(n)` from the
//! enclosed volume, corrected until the count is within 10 %). Where a grid's boundary cuts
//! the surface decides the quads the nodes start from, and the quality after the optimisation
//! depends on it (bunny00: minimum scaled Jacobian 0.153, 0.301, 0.351 with shifts 0, ½, ¼):
//! [`crate::hex_mesh`] tries [`GRID_SHIFTS`] in turn.

use std::collections::VecDeque;

use geometry::TriMesh;
use geometry::closest::TriangleBvh;
use rayon::prelude::*;

use crate::error::HexError;
use crate::optimise::Surface;
use crate::pipeline::{HexOutput, HexParams, Placed, Resolution, finish, orient};
use crate::placement::{BoundaryNode, Slide, harmonic_interior};
use crate::surface::{optimise_quads, smooth_surface};
use crate::uniform::GridMesh;

/// The grid shifts (fractions of a cell) [`crate::hex_mesh`] tries, in order, until a mesh
/// meets the targets: eighths, each halving the largest gap left (van der Corput order). The
/// result is chaotic in the shift (and in the last bits of the grid's origin): session 25's
/// pial meshes at the eight shifts ended at min SJ 0.10–0.30 and 0.93–1.27 % from the input.
pub const GRID_SHIFTS: [f64; 8] = [0.0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875];

/// What the grid-based mesher did to its cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct GridStats {
    /// Cells whose centres the surface winds around.
    pub cells_inside: usize,
    /// Cells the repair added (where cells met only along an edge or at a corner).
    pub added: usize,
    /// Inside cells the repair took out (of a split solid's bad blocks, where that cell's
    /// centre was the nearest the surface).
    pub removed: usize,
    /// Whether cells meeting only along an edge or at a corner were left apart, with nodes of
    /// their own there, rather than repaired.
    pub split: bool,
    /// Cells left out of the ball grown when the repaired solid's topology was not the
    /// surface's ([`grow_ball`]).
    pub left_out: usize,
    /// Cells taken out to open pockets of the surface the repair had sealed ([`pockets`]).
    pub carved: usize,
}

/// The grid: cells of size `cell` from `origin`, `dims` along each axis.
#[derive(Debug, Clone)]
pub struct VoxelGrid {
    /// The corner of cell (0, 0, 0).
    pub origin: [f64; 3],
    /// Cell size.
    pub cell: f64,
    /// Cells along each axis.
    pub dims: [usize; 3],
    /// Per cell (x fastest), whether it is in the solid.
    pub inside: Vec<bool>,
    /// Cells whose centres the surface winds around.
    pub inside_before: usize,
    /// Cells the repair added.
    pub added: usize,
    /// Cells the repair took out.
    pub removed: usize,
    /// Inside cells left out of the grown ball ([`grow_ball`]; 0 when the repaired solid had the
    /// surface's topology).
    pub left_out: usize,
    /// Whether cells meeting only along an edge or at a corner are apart (a split mesh,
    /// [`GridMesh::from_cells`]) rather than repaired.
    pub split: bool,
    /// Cells taken out to open pockets of the surface the repair had sealed ([`pockets`]).
    pub carved: usize,
}

impl VoxelGrid {
    /// A grid with no cell in the solid.
    fn empty(origin: [f64; 3], cell: f64, dims: [usize; 3]) -> Self {
        VoxelGrid {
            origin,
            cell,
            dims,
            inside: vec![false; dims.iter().product()],
            inside_before: 0,
            added: 0,
            removed: 0,
            left_out: 0,
            split: false,
            carved: 0,
        }
    }

    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    fn centre(&self, c: [usize; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.origin[a] + (c[a] as f64 + 0.5) * self.cell)
    }

    /// Cells in the solid.
    pub fn count(&self) -> usize {
        self.inside.iter().filter(|&&b| b).count()
    }
}

/// The grid of cells of size `cell` over the surface's bounding box, with at least one empty
/// layer on every side, shifted by `shift` (0 to 1) cells along every axis from centred on
/// the box.
fn grid_over(mesh: &TriMesh, cell: f64, shift: f64) -> Result<VoxelGrid, HexError> {
    let bb = mesh.bounding_box();
    // Two cells over the box on each side: shifted by up to a cell, one empty layer is left.
    let cells: Vec<f64> = (0..3).map(|a| ((bb.max[a] - bb.min[a]) / cell).ceil() + 4.0).collect();
    if cells.iter().product::<f64>() > 2e8 {
        return Err(HexError::InvalidParameter { name: "resolution", message: "too fine for the grid".into() });
    }
    let dims = [0, 1, 2].map(|a| cells[a] as usize);
    // Also shifted by a small irrational fraction of a cell so that no column line runs
    // exactly through a vertex or an edge of a mesh built on a regular grid.
    let shift = [shift, shift + 1e-4 * std::f64::consts::SQRT_2, shift + 1e-4 * std::f64::consts::E];
    let origin = [0, 1, 2].map(|a| 0.5 * (bb.min[a] + bb.max[a]) - 0.5 * dims[a] as f64 * cell + shift[a] * cell);
    Ok(VoxelGrid::empty(origin, cell, dims))
}

/// Along the lines of cell centres parallel to `axis`: whether each cell's winding number is
/// not 0 (the surface winds around its centre).
fn sweep(mesh: &TriMesh, g: &VoxelGrid, axis: usize) -> Vec<bool> {
    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
    let (origin, cell, dims) = (g.origin, g.cell, g.dims);
    let (nu, nw) = (dims[u], dims[w]);
    // Each triangle crossing line (j, k) (at u_j, w_k) gives (line, position along the axis,
    // +1 entering or −1 leaving along +axis).
    let mut crossings: Vec<(usize, f64, i32)> = mesh
        .triangles
        .par_iter()
        .flat_map_iter(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            // The axis component of the normal, for the cyclic order (axis, u, w).
            let area2 = (b[u] - a[u]) * (c[w] - a[w]) - (c[u] - a[u]) * (b[w] - a[w]);
            let mut out = Vec::new();
            if area2 == 0.0 {
                return out.into_iter();
            }
            let lo = |k: usize| a[k].min(b[k]).min(c[k]);
            let hi = |k: usize| a[k].max(b[k]).max(c[k]);
            let first = |k: usize| (((lo(k) - origin[k]) / cell - 0.5).ceil().max(0.0)) as usize;
            let last = |k: usize, n: usize| (((hi(k) - origin[k]) / cell - 0.5).floor()).min(n as f64 - 1.0);
            let (j1, k1) = (last(u, nu), last(w, nw));
            if j1 < 0.0 || k1 < 0.0 {
                return out.into_iter();
            }
            for k in first(w)..=k1 as usize {
                let z = origin[w] + (k as f64 + 0.5) * cell;
                for j in first(u)..=j1 as usize {
                    let y = origin[u] + (j as f64 + 0.5) * cell;
                    // Barycentric coordinates of (y, z) in the projected triangle.
                    let wa = ((b[u] - y) * (c[w] - z) - (c[u] - y) * (b[w] - z)) / area2;
                    let wb = ((c[u] - y) * (a[w] - z) - (a[u] - y) * (c[w] - z)) / area2;
                    let wc = 1.0 - wa - wb;
                    if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                        continue;
                    }
                    let x = wa * a[axis] + wb * b[axis] + wc * c[axis];
                    out.push((j + nu * k, x, if area2 > 0.0 { -1 } else { 1 }));
                }
            }
            out.into_iter()
        })
        .collect();
    crossings.sort_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let n = dims.iter().product();
    let mut inside = vec![false; n];
    let mut s = 0;
    while s < crossings.len() {
        let line = crossings[s].0;
        let mut e = s;
        while e < crossings.len() && crossings[e].0 == line {
            e += 1;
        }
        let (j, k) = (line % nu, line / nu);
        let (mut winding, mut next) = (0, s);
        for i in 0..dims[axis] {
            let mut c = [0; 3];
            (c[axis], c[u], c[w]) = (i, j, k);
            let at = g.index(c);
            let x = origin[axis] + (i as f64 + 0.5) * cell;
            while next < e && crossings[next].1 < x {
                winding += crossings[next].2;
                next += 1;
            }
            inside[at] = winding != 0;
        }
        s = e;
    }
    inside
}

/// The cells whose centres the surface winds around (along x).
fn inside_cells(mesh: &TriMesh, cell: f64, shift: f64) -> Result<VoxelGrid, HexError> {
    let mut g = grid_over(mesh, cell, shift)?;
    g.inside = sweep(mesh, &g, 0);
    g.inside_before = g.count();
    Ok(g)
}

/// Whether the faces of a cube in `set` (bit 2a: the +a face, 2a + 1: the −a face) form one
/// disk on its surface: non-empty, not all six, and both they and the others edge-connected
/// (two faces share an edge unless they are opposite).
pub fn faces_are_a_disk(set: u8) -> bool {
    let connected = |set: u8| {
        let first = set.trailing_zeros() as u8;
        let mut seen = 1u8 << first;
        let mut stack = vec![first];
        while let Some(f) = stack.pop() {
            for g in 0..6u8 {
                if g / 2 != f / 2 && set & (1 << g) != 0 && seen & (1 << g) == 0 {
                    seen |= 1 << g;
                    stack.push(g);
                }
            }
        }
        seen == set
    };
    let others = !set & 0x3f;
    set != 0 && others != 0 && connected(set) && connected(others)
}

/// A solid of the surface's inside cells with the topology of a ball: grown from the deepest
/// cell, the deeper cells first, taking a cell only when the faces it shares with the solid
/// form one disk on it and every 2×2×2 block at its corners stays manifold — so each step
/// glues a cube onto the ball along a disk, and the ball stays a ball (a simple point in the
/// sense of digital topology). Where the grid would join two parts of the surface closer than
/// a cell into a handle, the last cell that would close it is left out.
///
/// Keeping the ball a manifold at every step can lock cells out that no handle needs: a cell
/// whose blocks only stay manifold when a neighbour comes with it. So where one cell cannot
/// be taken, it is tried with each face neighbour (the two keep the ball a ball when the
/// blocks stay manifold and the boundary's Euler characteristic does not change), and when
/// nothing more can be taken, each piece left is tried whole. Without these a forced regrowth
/// of a white-matter surface's grid, which has no handle, left out 852 cells in 87 pieces; the
/// pial surface's cuts went through gyri 4 cells wide (540 cells left out against 47).
fn grow_ball(g: &VoxelGrid, bvh: &TriangleBvh) -> Vec<bool> {
    let [nx, ny, nz] = g.dims;
    let n = g.inside.len();
    let coords = |i: usize| [i % nx, (i / nx) % ny, i / (nx * ny)];
    let depth: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|i| if g.inside[i] { bvh.nearest(g.centre(coords(i))).map_or(0.0, |r| r.0) } else { -1.0 })
        .collect();
    let disk: Vec<bool> = (0..64u8).map(faces_are_a_disk).collect();
    let manifold = manifold_table(g.split);
    let mut ball = vec![false; n];
    let Some(seed) = (0..n).filter(|&i| g.inside[i]).max_by(|&a, &b| depth[a].total_cmp(&depth[b]).then(b.cmp(&a)))
    else {
        return ball;
    };
    // Cells of the grid's outer layer are never inside, so neighbours and blocks stay on it.
    let candidate = |ball: &[bool], c: [usize; 3]| {
        let j = g.index(c);
        g.inside[j]
            && !ball[j]
            && (1..nx - 1).contains(&c[0])
            && (1..ny - 1).contains(&c[1])
            && (1..nz - 1).contains(&c[2])
    };
    let blocks_stay_manifold = |ball: &[bool], add: &[usize]| {
        let mut sorted = add.to_vec();
        sorted.sort_unstable();
        add.iter().all(|&k| {
            let c = coords(k);
            (0..8).all(|corner| {
                let base = [0, 1, 2].map(|a| c[a] + ((corner >> a) & 1) - 1);
                let mut mask = 0u8;
                for bit in 0..8 {
                    let j = g.index([base[0] + (bit & 1), base[1] + ((bit >> 1) & 1), base[2] + ((bit >> 2) & 1)]);
                    if ball[j] || sorted.binary_search(&j).is_ok() {
                        mask |= 1 << bit;
                    }
                }
                manifold[mask as usize]
            })
        })
    };
    // Deepest first; among equals the lower index (depths are ≥ 0, so their bits order them).
    let mut heap = std::collections::BinaryHeap::from([(depth[seed].to_bits(), std::cmp::Reverse(seed))]);
    let push_neighbours =
        |heap: &mut std::collections::BinaryHeap<(u64, std::cmp::Reverse<usize>)>, ball: &[bool], k: usize| {
            for nb in face_neighbours(g.dims, coords(k)) {
                if candidate(ball, nb) {
                    let j = g.index(nb);
                    heap.push((depth[j].to_bits(), std::cmp::Reverse(j)));
                }
            }
        };
    loop {
        while let Some((_, std::cmp::Reverse(i))) = heap.pop() {
            if ball[i] {
                continue;
            }
            let c = coords(i);
            let mut shared = 0u8;
            for (d, nb) in (0..6).map(|d| (d, face_step(c, d))) {
                if ball[g.index(nb)] {
                    shared |= 1 << d;
                }
            }
            let taken: Vec<usize> = if i == seed
                || (disk[shared as usize] && blocks_stay_manifold(&ball, &[i]) && delta_euler(g, &ball, &[i]) == 0)
            {
                vec![i]
            } else if shared != 0 {
                face_neighbours(g.dims, c)
                    .filter(|&nb| candidate(&ball, nb))
                    .map(|nb| g.index(nb))
                    .find(|&j| blocks_stay_manifold(&ball, &[i, j]) && delta_euler(g, &ball, &[i, j]) == 0)
                    .map_or(Vec::new(), |j| vec![i, j])
            } else {
                Vec::new()
            };
            for &k in &taken {
                ball[k] = true;
            }
            for &k in &taken {
                push_neighbours(&mut heap, &ball, k);
            }
        }
        // Nothing more one or two at a time: each piece left, whole, then all of them.
        let rest = VoxelGrid { inside: (0..n).map(|k| g.inside[k] && !ball[k]).collect(), ..g.clone() };
        let (label, sizes) = components(&rest, true, false);
        let mut pieces: Vec<Vec<usize>> = vec![Vec::new(); sizes.len()];
        for (k, l) in label.iter().enumerate() {
            if *l != usize::MAX {
                pieces[*l].push(k);
            }
        }
        // Pieces whose blocks only stay manifold together: all of them at once, last.
        let all: Vec<usize> = pieces.concat();
        if pieces.len() > 1 {
            pieces.push(all);
        }
        let mut grew = false;
        for piece in pieces {
            if piece.iter().all(|&k| candidate(&ball, coords(k)))
                && delta_euler(g, &ball, &piece) == 0
                && blocks_stay_manifold(&ball, &piece)
            {
                for &k in &piece {
                    ball[k] = true;
                }
                for &k in &piece {
                    push_neighbours(&mut heap, &ball, k);
                }
                grew = true;
            }
        }
        if !grew {
            return ball;
        }
    }
}

/// The neighbour of cell `c` across face `d` (2a: +a, 2a + 1: −a); `c` not on the grid's
/// outer layer.
fn face_step(c: [usize; 3], d: usize) -> [usize; 3] {
    let (a, up) = (d / 2, d.is_multiple_of(2));
    let mut nb = c;
    nb[a] = if up { c[a] + 1 } else { c[a] - 1 };
    nb
}

/// The change in the Euler characteristic of the solid's boundary when `add` joins `solid`:
/// counted over the vertices, edges and faces of the added cells only (nothing else changes).
fn delta_euler(g: &VoxelGrid, solid: &[bool], add: &[usize]) -> i64 {
    let [nx, ny, _] = g.dims;
    let coords = |i: usize| [i % nx, (i / nx) % ny, i / (nx * ny)];
    let mut verts = Vec::new();
    let mut edges = Vec::new();
    let mut faces = Vec::new();
    for &k in add {
        let c = coords(k);
        for o in 0..8usize {
            let v = [c[0] + (o & 1), c[1] + ((o >> 1) & 1), c[2] + ((o >> 2) & 1)];
            verts.push(v);
            for a in 0..3 {
                if (o >> a) & 1 == 0 {
                    edges.push((v, a));
                }
            }
        }
        for a in 0..3 {
            for up in 0..2 {
                let mut v = c;
                v[a] += up;
                faces.push((v, a));
            }
        }
    }
    verts.sort_unstable();
    verts.dedup();
    edges.sort_unstable();
    edges.dedup();
    faces.sort_unstable();
    faces.dedup();
    let mut sorted = add.to_vec();
    sorted.sort_unstable();
    let euler = |with: bool| {
        let at = |c: [usize; 3]| {
            let i = g.index(c);
            solid[i] || (with && sorted.binary_search(&i).is_ok())
        };
        // A split solid's mesh has a node for each face-connected piece of a node's cells, and
        // an edge for each of two cells on a diagonal round it.
        let v: usize = verts
            .iter()
            .map(|v| {
                let mut mask = 0u8;
                for bit in 0..8 {
                    if at([0, 1, 2].map(|a| v[a] + ((bit >> a) & 1) - 1)) {
                        mask |= 1 << bit;
                    }
                }
                if mask == 0 || mask == 255 {
                    return 0;
                }
                if !g.split {
                    return 1;
                }
                let pieces = crate::uniform::block_pieces(mask);
                (0..8).filter(|&c| pieces[c] != 0 && pieces[c].trailing_zeros() as usize == c).count()
            })
            .sum();
        let e: usize = edges
            .iter()
            .map(|(v, a)| {
                let (b, d) = ((a + 1) % 3, (a + 2) % 3);
                // Round the edge: the cells back (0, 0), (1, 0), (1, 1), (0, 1) along b and d.
                let round = [(0, 0), (1, 0), (1, 1), (0, 1)].map(|(ob, od)| {
                    let mut c = *v;
                    c[b] -= ob;
                    c[d] -= od;
                    at(c)
                });
                match round.iter().filter(|&&x| x).count() {
                    0 | 4 => 0,
                    2 if g.split && round[0] == round[2] => 2,
                    _ => 1,
                }
            })
            .sum();
        let f = faces
            .iter()
            .filter(|(v, a)| {
                let mut below = *v;
                below[*a] -= 1;
                at(*v) != at(below)
            })
            .count();
        v as i64 - e as i64 + f as i64
    };
    euler(true) - euler(false)
}

/// Face neighbours of cell `c`.
fn face_neighbours(dims: [usize; 3], c: [usize; 3]) -> impl Iterator<Item = [usize; 3]> {
    (0..6).filter_map(move |d| {
        let (a, up) = (d / 2, d % 2 == 0);
        let mut n = c;
        if up {
            if c[a] + 1 >= dims[a] {
                return None;
            }
            n[a] += 1;
        } else {
            if c[a] == 0 {
                return None;
            }
            n[a] -= 1;
        }
        Some(n)
    })
}

/// Components of the cells whose flag is `value`, face-connected (or with `through_edges`
/// connected along edges too): a label per cell (`usize::MAX` for the others) and each
/// component's size.
fn components(g: &VoxelGrid, value: bool, through_edges: bool) -> (Vec<usize>, Vec<usize>) {
    let n = g.inside.len();
    let mut label = vec![usize::MAX; n];
    let mut sizes = Vec::new();
    let [nx, ny, _] = g.dims;
    for start in 0..n {
        if g.inside[start] != value || label[start] != usize::MAX {
            continue;
        }
        let id = sizes.len();
        let mut size = 0;
        let mut queue = VecDeque::from([start]);
        label[start] = id;
        while let Some(i) = queue.pop_front() {
            size += 1;
            let c = [i % nx, (i / nx) % ny, i / (nx * ny)];
            let steps = if through_edges { &EDGE_STEPS[..] } else { &EDGE_STEPS[..6] };
            for d in steps {
                let nb = [0, 1, 2].map(|a| c[a] as i64 + d[a]);
                if (0..3).any(|a| nb[a] < 0 || nb[a] >= g.dims[a] as i64) {
                    continue;
                }
                let j = g.index(nb.map(|x| x as usize));
                if g.inside[j] == value && label[j] == usize::MAX {
                    label[j] = id;
                    queue.push_back(j);
                }
            }
        }
        sizes.push(size);
    }
    (label, sizes)
}

/// Steps to the 6 face neighbours of a cell, then to its 12 edge neighbours.
const EDGE_STEPS: [[i64; 3]; 18] = [
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
    [1, 1, 0],
    [1, -1, 0],
    [-1, 1, 0],
    [-1, -1, 0],
    [1, 0, 1],
    [1, 0, -1],
    [-1, 0, 1],
    [-1, 0, -1],
    [0, 1, 1],
    [0, 1, -1],
    [0, -1, 1],
    [0, -1, -1],
];

/// Whether the cells of a 2×2×2 block (bit 0: +x, bit 1: +y, bit 2: +z) in `mask` and those
/// not in it are each face-connected within the block — the boundary between them is then a
/// disk at the block's centre node.
pub fn block_is_manifold(mask: u8) -> bool {
    let connected = |set: u8| set == 0 || crate::uniform::block_pieces(set)[set.trailing_zeros() as usize] == set;
    connected(mask) && connected(!mask)
}

/// Per block mask, whether the boundary is a manifold at the block's centre node (in a split
/// solid or not).
fn manifold_table(split: bool) -> Vec<bool> {
    (0..=255u8).map(if split { block_splits_manifold } else { block_is_manifold }).collect()
}

/// Whether the boundary of a 2×2×2 block's cells in `mask` is a manifold at its centre node
/// once each face-connected piece of them has a node of its own (a split mesh,
/// [`GridMesh::from_cells`]): the cells not in each piece are face-connected within the block.
pub fn block_splits_manifold(mask: u8) -> bool {
    let pieces = crate::uniform::block_pieces(mask);
    (0..8).all(|c| pieces[c] == 0 || block_is_manifold(pieces[c]))
}

/// In the opening repair, a cell is added rather than one taken out only when its centre is
/// this many cells nearer the surface. Without the lean the pial surface's mesh ended 1.65 %
/// (shift 0) and 1.40 % (shift ½) from the input, with it 1.08 % and 1.30 %: an added cell
/// seals a sulcus pocket that the cells taken out would open.
const OPEN_LEAN: f64 = 0.25;

/// Makes the solid one face-connected piece without cavities whose boundary is a manifold
/// (for a split solid: once each piece of a node's cells has a node of its own): the largest
/// component only, cavities filled, and at every node whose block is not manifold the outside
/// cell nearest the surface added, until none is left. With `open`, the cell of the block whose
/// centre is nearest the surface is flipped instead, in or out (leaning out by [`OPEN_LEAN`];
/// each cell at most once; the
/// block's nearest outside cell is added when all its cells have flipped), and the largest
/// piece is kept after each round: where a sulcus runs between cells, its cells stay out.
fn repair(g: &mut VoxelGrid, bvh: &TriangleBvh, open: bool, keep_out: &[usize]) -> Result<(), HexError> {
    for &i in keep_out {
        g.inside[i] = false;
    }
    let (label, sizes) = components(g, true, false);
    let Some(largest) = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))) else {
        return Err(HexError::Grid("has no cell inside the surface: make the cells smaller".into()));
    };
    for (i, l) in label.iter().enumerate() {
        g.inside[i] = *l == largest;
    }
    let fill_cavities = |g: &mut VoxelGrid| {
        // The grid's first cell is outside (an empty layer surrounds the box).
        // In a split solid the space outside passes between cells that meet only along an
        // edge.
        let (label, _) = components(g, false, g.split);
        let outer = label[0];
        for (i, l) in label.iter().enumerate() {
            if *l != usize::MAX && *l != outer {
                g.inside[i] = true;
            }
        }
    };
    fill_cavities(g);
    let table = manifold_table(g.split);
    let [nx, ny, nz] = g.dims;
    let mut dist: Vec<f64> = vec![f64::NAN; g.inside.len()];
    let mut frozen = vec![false; g.inside.len()];
    for &i in keep_out {
        frozen[i] = true;
    }
    for _round in 0..1000 {
        // Every interior node's block; the fixes of one round are the outside cells nearest
        // the surface of each bad block, gathered first so that the order of the scan does not
        // matter.
        let bad: Vec<[usize; 3]> = (0..(nz - 1))
            .into_par_iter()
            .flat_map_iter(|k| {
                let g = &*g;
                let mut out = Vec::new();
                for j in 0..ny - 1 {
                    for i in 0..nx - 1 {
                        let mut mask = 0u8;
                        for bit in 0..8 {
                            let c = [i + (bit & 1), j + ((bit >> 1) & 1), k + ((bit >> 2) & 1)];
                            if g.inside[g.index(c)] {
                                mask |= 1 << bit;
                            }
                        }
                        if !table[mask as usize] {
                            out.push([i, j, k]);
                        }
                    }
                }
                out.into_iter()
            })
            .collect();
        if bad.is_empty() {
            return Ok(());
        }
        let mut add = Vec::with_capacity(bad.len());
        for b in bad {
            let mut best: Option<(f64, usize)> = None;
            for pass in 0..2 {
                for bit in 0..8 {
                    let c = [b[0] + (bit & 1), b[1] + ((bit >> 1) & 1), b[2] + ((bit >> 2) & 1)];
                    let i = g.index(c);
                    if pass == 0 && (frozen[i] || (g.inside[i] && !open)) || pass == 1 && g.inside[i] {
                        continue;
                    }
                    if dist[i].is_nan() {
                        dist[i] = bvh.nearest(g.centre(c)).map_or(f64::INFINITY, |r| r.0);
                    }
                    let cost = dist[i] + if open && !g.inside[i] { OPEN_LEAN * g.cell } else { 0.0 };
                    if best.is_none_or(|(d, j)| cost < d || (cost == d && i < j)) {
                        best = Some((cost, i));
                    }
                }
                if best.is_some() {
                    break;
                }
            }
            if let Some((_, i)) = best {
                add.push(i);
            }
        }
        add.sort_unstable();
        add.dedup();
        for &i in &add {
            if g.inside[i] {
                g.inside[i] = false;
                g.removed += 1;
            } else {
                g.inside[i] = true;
                g.added += 1;
            }
            frozen[i] = true;
        }
        if open {
            let (label, sizes) = components(g, true, false);
            if let Some(largest) = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))) {
                for (i, l) in label.iter().enumerate() {
                    g.inside[i] = *l == largest;
                }
            }
        }
        fill_cavities(g);
    }
    Err(HexError::Grid("could not be made a manifold solid".into()))
}

/// The manifold solid of cell size `cell` and its hexes, whose boundary has Euler
/// characteristic `euler`: repaired, and when its topology is not the surface's (and that is a
/// sphere's), the ball grown in it.
fn solid_at(
    mesh: &TriMesh,
    bvh: &TriangleBvh,
    cell: f64,
    shift: f64,
    euler: i64,
) -> Result<(VoxelGrid, GridMesh), HexError> {
    let raw = inside_cells(mesh, cell, shift)?;
    // Three readings of the cells where the grid cannot tell the surface's sides apart. Split,
    // with the least certain cell of each bad block flipped: keeps sulci open (a pial
    // surface's). Not split, cells only added: keeps thin blades whole (a white-matter
    // surface's). Split, cells only added. Those with the surface's topology compete on
    // `lattice_gap`; when none has it and the surface is a sphere, the balls grown in the first
    // two compete.
    let mut solids = Vec::new();
    let mut unsure = Vec::new();
    for (split, open) in [(true, true), (false, false), (true, false)] {
        let mut g = VoxelGrid { split, ..raw.clone() };
        repair(&mut g, bvh, open, &[])?;
        match GridMesh::from_cells(g.dims, &g.inside, euler, split) {
            Ok(m) if open => solids.push(carved(&raw, g, m, mesh, bvh, euler)?),
            Ok(m) => solids.push((g, m)),
            Err(HexError::NotASolid(_)) => unsure.push(g),
            Err(e) => return Err(e),
        }
    }
    if solids.is_empty() {
        if euler != 2 {
            return Err(HexError::Grid(format!(
                "has another topology than the surface: it joins parts of the surface closer than a cell ({cell:.4}); make the cells smaller"
            )));
        }
        for mut g in unsure.into_iter().take(2) {
            let before = g.count();
            g.inside = grow_ball(&g, bvh);
            g.left_out = before - g.count();
            match GridMesh::from_cells(g.dims, &g.inside, euler, g.split) {
                Ok(m) => solids.push((g, m)),
                Err(HexError::NotASolid(m)) => {
                    return Err(HexError::Grid(format!("grown as a ball is not one ({m}; cell {cell:.4})")));
                }
                Err(e) => return Err(e),
            }
        }
    }
    let gaps: Vec<f64> = solids.iter().map(|(g, m)| lattice_gap(g, m, mesh, bvh)).collect();
    let best = (0..solids.len()).min_by(|&a, &b| gaps[a].total_cmp(&gaps[b]).then(a.cmp(&b))).expect("a solid");
    Ok(solids.swap_remove(best))
}

/// How far the solid's boundary, at its lattice positions, is from the surface: the largest
/// distance from a surface vertex to it, or from one of its nodes to the surface. The
/// projection moves the nodes onto the surface, but parts of the surface the boundary does
/// not come near (a sealed sulcus, a blade cut off) stay far.
fn lattice_gap(g: &VoxelGrid, m: &GridMesh, mesh: &TriMesh, bvh: &TriangleBvh) -> f64 {
    let boundary = lattice_boundary(g, m);
    let boundary_bvh = TriangleBvh::new(&boundary);
    let to_boundary = mesh
        .positions
        .par_iter()
        .map(|&p| boundary_bvh.nearest(p).map_or(f64::INFINITY, |r| r.0))
        .reduce(|| 0.0, f64::max);
    let on = m.boundary_nodes();
    let to_surface = boundary
        .positions
        .par_iter()
        .zip(&on)
        .filter(|(_, b)| **b)
        .map(|(&p, _)| bvh.nearest(p).map_or(f64::INFINITY, |r| r.0))
        .reduce(|| 0.0, f64::max);
    to_boundary.max(to_surface)
}

/// The solid's boundary quads, split in triangles, at their lattice positions.
fn lattice_boundary(g: &VoxelGrid, m: &GridMesh) -> TriMesh {
    let at = |n: [usize; 3]| [0, 1, 2].map(|a| g.origin[a] + n[a] as f64 * g.cell);
    let positions: Vec<[f64; 3]> = m.nodes.iter().map(|&n| at(n)).collect();
    let triangles: Vec<[u32; 3]> = m.quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    TriMesh { positions, triangles }
}

/// How far inside a solid's lattice boundary, in cells, a surface vertex marks a pocket the
/// repair sealed ([`pockets`]). A surface the cells follow comes within about half a cell of
/// their boundary; the pial surface's sealed sulci at 30k hexes left vertices 0.88–1.15 cells
/// inside, and after the projection those were the 1.1–1.3 % Hausdorff distances.
const POCKET_DEPTH: f64 = 0.75;

/// The cells to take out of a solid to open the pockets of the surface it sealed: a surface
/// vertex inside the solid more than [`POCKET_DEPTH`] cells from its lattice boundary lies in
/// a sulcus the repair closed. From the cell of each such vertex, the cheapest face-connected
/// path of solid cells to the outside, each cell costing more the farther its centre is from
/// the surface — a sealed sulcus's cells straddle it, so the path runs along the sulcus to its
/// mouth.
fn pockets(g: &VoxelGrid, m: &GridMesh, mesh: &TriMesh, bvh: &TriangleBvh) -> Vec<usize> {
    let boundary = lattice_boundary(g, m);
    let boundary_bvh = TriangleBvh::new(&boundary);
    let [nx, ny, _] = g.dims;
    let cell_of = |p: [f64; 3]| {
        let c = [0, 1, 2].map(|a| ((p[a] - g.origin[a]) / g.cell).floor());
        ((0..3).all(|a| c[a] >= 0.0 && (c[a] as usize) < g.dims[a])).then(|| g.index(c.map(|x| x as usize)))
    };
    let mut targets: Vec<usize> = mesh
        .positions
        .par_iter()
        .filter_map(|&p| {
            let far = boundary_bvh.nearest(p).is_some_and(|r| r.0 > POCKET_DEPTH * g.cell);
            let i = cell_of(p)?;
            (far && g.inside[i]).then_some(i)
        })
        .collect();
    targets.sort_unstable();
    targets.dedup();
    if targets.is_empty() {
        return targets;
    }
    // Dijkstra from every outside cell through the solid.
    let coords = |i: usize| [i % nx, (i / nx) % ny, i / (nx * ny)];
    let n = g.inside.len();
    let cost: Vec<f64> = (0..n)
        .into_par_iter()
        .map(|i| {
            if !g.inside[i] {
                return 0.0;
            }
            let d = bvh.nearest(g.centre(coords(i))).map_or(f64::INFINITY, |r| r.0) / g.cell;
            0.05 + d * d
        })
        .collect();
    let mut best = vec![f64::INFINITY; n];
    let mut from = vec![usize::MAX; n];
    let mut heap = std::collections::BinaryHeap::new();
    for i in 0..n {
        if !g.inside[i] {
            best[i] = 0.0;
            heap.push((std::cmp::Reverse(0u64), std::cmp::Reverse(i)));
        }
    }
    while let Some((std::cmp::Reverse(bits), std::cmp::Reverse(i))) = heap.pop() {
        let d = f64::from_bits(bits);
        if d > best[i] {
            continue;
        }
        for nb in face_neighbours(g.dims, coords(i)) {
            let j = g.index(nb);
            if !g.inside[j] {
                continue;
            }
            let e = d + cost[j];
            if e < best[j] {
                best[j] = e;
                from[j] = i;
                heap.push((std::cmp::Reverse(e.to_bits()), std::cmp::Reverse(j)));
            }
        }
    }
    let mut carve = vec![false; n];
    for t in targets {
        let mut i = t;
        while g.inside[i] && !carve[i] {
            carve[i] = true;
            i = from[i];
            if i == usize::MAX {
                break;
            }
        }
    }
    (0..n).filter(|&i| carve[i]).collect()
}

/// The opened solid `g` (of the cells `raw`) with the pockets it sealed carved open
/// ([`pockets`]) and repaired again, those cells kept out; `g` itself when it sealed none or
/// the carved solid has not the surface's topology.
fn carved(
    raw: &VoxelGrid,
    g: VoxelGrid,
    m: GridMesh,
    mesh: &TriMesh,
    bvh: &TriangleBvh,
    euler: i64,
) -> Result<(VoxelGrid, GridMesh), HexError> {
    let carve = pockets(&g, &m, mesh, bvh);
    if carve.is_empty() {
        return Ok((g, m));
    }
    let mut c = VoxelGrid { split: true, ..raw.clone() };
    repair(&mut c, bvh, true, &carve)?;
    // The repair may still add a carved cell back where a block needs it.
    c.carved = carve.iter().filter(|&&i| !c.inside[i]).count();
    match GridMesh::from_cells(c.dims, &c.inside, euler, true) {
        Ok(cm) => Ok((c, cm)),
        Err(HexError::NotASolid(_)) => Ok((g, m)),
        Err(e) => Err(e),
    }
}

/// The grid solid of `mesh` at the resolution asked, the grid shifted by `shift` cells along
/// every axis (manifold, of the surface's Euler characteristic), and its hexes.
pub fn voxel_solid(
    mesh: &TriMesh,
    bvh: &TriangleBvh,
    r: Resolution,
    shift: f64,
) -> Result<(VoxelGrid, GridMesh), HexError> {
    let euler = geometry::Topology::new(mesh).map_err(polycube::PolycubeError::from)?.euler_characteristic();
    let bb = mesh.bounding_box();
    let longest = (0..3).map(|a| bb.max[a] - bb.min[a]).fold(0.0, f64::max);
    let mut cell = match r {
        Resolution::Size(h) if h > 0.0 && h.is_finite() => h,
        Resolution::Cells(n) if n >= 1 => longest / n as f64,
        Resolution::Hexes(n) if n >= 1 => (mesh.signed_volume().abs() / n as f64).cbrt(),
        _ => return Err(HexError::InvalidParameter { name: "resolution", message: "must be positive".into() }),
    };
    if !(cell > 0.0 && cell.is_finite()) {
        return Err(HexError::Grid("has no cells: the surface encloses no volume".into()));
    }
    let mut solid = solid_at(mesh, bvh, cell, shift, euler)?;
    if let Resolution::Hexes(n) = r {
        for _ in 0..4 {
            let ratio = solid.0.count() as f64 / n as f64;
            if (0.9..=1.1).contains(&ratio) {
                break;
            }
            cell *= ratio.cbrt();
            solid = solid_at(mesh, bvh, cell, shift, euler)?;
        }
    }
    Ok(solid)
}

/// Hex mesh of a closed surface by the grid-based method (module doc).
pub fn voxel_hex_mesh(mesh: &TriMesh, p: &HexParams) -> Result<HexOutput, HexError> {
    let topo = geometry::Topology::new(mesh).map_err(polycube::PolycubeError::from)?;
    topo.require_closed_manifold(mesh).map_err(polycube::PolycubeError::from)?;
    if topo.num_components != 1 {
        return Err(HexError::Unsupported(format!(
            "the grid mesher takes one closed surface ({} components)",
            topo.num_components
        )));
    }
    let t = std::time::Instant::now();
    let mut seconds = Vec::new();
    let bvh = TriangleBvh::new(mesh);
    let (g, grid) = voxel_solid(mesh, &bvh, p.resolution, p.grid_shift)?;
    seconds.push(("lattice".to_string(), t.elapsed().as_secs_f64()));
    let t = std::time::Instant::now();
    let on = grid.boundary_nodes();
    let lattice_pos: Vec<[f64; 3]> =
        grid.nodes.iter().map(|n| [0, 1, 2].map(|a| g.origin[a] + n[a] as f64 * g.cell)).collect();
    // The nodes of cells meeting only along an edge or at a corner start apart, each a quarter
    // cell toward its own cells, so that each finds the surface on its own side.
    let start: Vec<[f64; 3]> = lattice_pos
        .iter()
        .zip(&grid.split)
        .map(|(&x, &piece)| {
            if piece == 0 {
                return x;
            }
            let k = piece.count_ones() as f64;
            let mean = [0, 1, 2].map(|a| {
                (0..8).filter(|b| piece & (1 << b) != 0).map(|b| ((b >> a) & 1) as f64 - 0.5).sum::<f64>() / k
            });
            [0, 1, 2].map(|a| x[a] + 0.5 * g.cell * mean[a])
        })
        .collect();
    // Each boundary node to the nearest surface point facing its own way (the sum of its
    // quads' outward directions): in a slot one cell wide, where a sulcus runs, the other
    // wall's side of the surface may be nearer.
    let mut outward = vec![[0.0f64; 3]; grid.nodes.len()];
    for (q, &d) in grid.quads.iter().zip(&grid.quad_direction) {
        let (axis, sign) = ((d / 2) as usize, if d % 2 == 0 { 1.0 } else { -1.0 });
        for &v in q {
            outward[v as usize][axis] += sign;
        }
    }
    let fixed: Vec<Option<[f64; 3]>> = start
        .par_iter()
        .zip(&on)
        .zip(&outward)
        .map(|((&x, &b), &out)| {
            b.then(|| {
                bvh.nearest_where(x, |t| geometry::vec3::dot(mesh.face_cross(t), out) > 0.0)
                    .or_else(|| bvh.nearest(x))
                    .map_or(x, |r| r.2)
            })
        })
        .collect();
    let mut nodes: Vec<Option<BoundaryNode>> = on
        .iter()
        .map(|&b| b.then(|| BoundaryNode { polycube: [0.0; 3], charts: Vec::new(), slide: Slide::Surface }))
        .collect();
    let mut hexes = grid.hexes.clone();
    let mut quads = grid.quads.clone();
    // The lattice is right-handed and its quads face out: orient by the grid, before the
    // projection can fold anything.
    orient(&lattice_pos, &mut hexes, &mut quads);
    let mut positions: Vec<[f64; 3]> = fixed.iter().zip(&start).map(|(f, &x)| f.unwrap_or(x)).collect();
    // The closest points crowd onto convex ridges and thin out in the hollows: relax them.
    let surface = smooth_surface(&mut positions, &mut nodes, &quads, mesh, &bvh, None, p.surface_iterations, 0.5);
    let surface_moves = optimise_quads(
        &mut positions,
        &mut nodes,
        &quads,
        &Surface { bvh: &bvh, mesh, inverse: None },
        &p.surface_optimise,
    );
    let fixed: Vec<Option<[f64; 3]>> = nodes.iter().zip(&positions).map(|(b, &x)| b.as_ref().map(|_| x)).collect();
    let (positions, harmonic_iterations) = harmonic_interior(&hexes, &fixed);
    seconds.push(("placement".to_string(), t.elapsed().as_secs_f64()));
    let f = finish(mesh, &bvh, positions, hexes, quads, nodes, None, p, &mut seconds)?;
    let placed = Placed {
        lattice: g.dims,
        cell: g.cell,
        surface,
        surface_moves,
        features: Default::default(),
        harmonic_iterations,
        grid: Some(GridStats {
            cells_inside: g.inside_before,
            added: g.added,
            removed: g.removed,
            split: g.split,
            left_out: g.left_out,
            carved: g.carved,
        }),
    };
    Ok(f.output(placed, seconds))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> VoxelGrid {
        VoxelGrid::empty([0.0; 3], 1.0, [n; 3])
    }

    #[test]
    fn euler_change_of_a_cube_glued_on_a_disk_a_loop_or_apart() {
        let g = grid(8);
        let mut solid = vec![false; g.inside.len()];
        solid[g.index([2, 2, 2])] = true;
        assert_eq!(delta_euler(&g, &solid, &[g.index([3, 2, 2])]), 0);
        // A second sphere.
        assert_eq!(delta_euler(&g, &solid, &[g.index([5, 2, 2])]), 2);
        // A ring of cells around (3, 3, 3) in the plane z = 3, one missing: closing it makes a
        // torus.
        let mut ring = vec![false; g.inside.len()];
        let around = [[2, 2], [3, 2], [4, 2], [4, 3], [4, 4], [3, 4], [2, 4], [2, 3]];
        for &[x, y] in &around[..7] {
            ring[g.index([x, y, 3])] = true;
        }
        assert_eq!(delta_euler(&g, &ring, &[g.index([2, 3, 3])]), -2);
        // Two cells at once: the gap of two in the ring, closed by both.
        ring[g.index([2, 4, 3])] = false;
        assert_eq!(delta_euler(&g, &ring, &[g.index([2, 4, 3]), g.index([2, 3, 3])]), -2);
        assert_eq!(delta_euler(&g, &ring, &[g.index([2, 4, 3])]), 0);
    }

    #[test]
    fn a_slot_narrower_than_a_cell_is_carved_open() {
        // A 10-unit box with a slot 0.25 wide and 7 deep from the top, meshed with unit
        // cells: at most shifts no cell centre falls in the slot and the repaired solid seals
        // it. Carved, every surface vertex is within `POCKET_DEPTH` of the lattice boundary.
        let mut solid = geometry::Grid3::from_vec([40, 40, 40], vec![true; 64000]).unwrap();
        solid.spacing = [0.25; 3];
        for z in 12..40 {
            for y in 0..40 {
                solid.data[20 + 40 * (y + 40 * z)] = false;
            }
        }
        let mesh = geometry::generate::voxel_surface(&solid);
        let bvh = TriangleBvh::new(&mesh);
        let mut sealed = 0;
        for shift in GRID_SHIFTS {
            let raw = inside_cells(&mesh, 1.0, shift).unwrap();
            let mut g = VoxelGrid { split: true, ..raw.clone() };
            repair(&mut g, &bvh, true, &[]).unwrap();
            let m = GridMesh::from_cells(g.dims, &g.inside, 2, true).unwrap();
            if !pockets(&g, &m, &mesh, &bvh).is_empty() {
                sealed += 1;
            }
            let (c, cm) = carved(&raw, g, m, &mesh, &bvh, 2).unwrap();
            assert!(pockets(&c, &cm, &mesh, &bvh).is_empty(), "shift {shift}: a pocket left after carving");
            // Sealed, the slot's bottom was 4.75–5 cells from the lattice boundary.
            let gap = lattice_gap(&c, &cm, &mesh, &bvh);
            assert!(gap <= 1.5, "shift {shift}: the carved solid's lattice is {gap} cells from the surface");
        }
        assert!(sealed >= 4, "only {sealed} shifts sealed the slot");
    }

    #[test]
    fn a_ball_regrown_in_a_ball_leaves_nothing_out() {
        // Noisy spheres and cubes whose grids have no handle: the ball regrown in them must
        // take every cell. One cell at a time it locked out 2–39 cells of each of most of these.
        let mut checked = 0;
        for seed in 0..3u64 {
            let mut sphere = geometry::generate::icosphere(4);
            geometry::generate::transform(&mut sphere, 10.0, [0.0; 3]);
            geometry::generate::add_normal_noise(&mut sphere, 1.5, seed);
            for mesh in [sphere, geometry::generate::noisy_cube(seed)] {
                let bb = mesh.bounding_box();
                let bvh = TriangleBvh::new(&mesh);
                for cells in [12.0, 16.0] {
                    for shift in GRID_SHIFTS {
                        let mut g = inside_cells(&mesh, (bb.max[0] - bb.min[0]) / cells, shift).unwrap();
                        repair(&mut g, &bvh, false, &[]).unwrap();
                        if GridMesh::from_cells(g.dims, &g.inside, 2, g.split).is_err() {
                            continue;
                        }
                        assert_eq!(grow_ball(&g, &bvh), g.inside, "seed {seed}, {cells} cells, shift {shift}");
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked >= 30, "only {checked} grids were balls");
    }
}
