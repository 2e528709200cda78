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
//!    outside cell of the configuration nearest the surface is added, until none is left.
//!    The boundary must then have the input's Euler characteristic: a grid that bridges two
//!    parts closer than a cell (a handle the surface does not have) is refused.
//! 3. **Nodes.** Every boundary node goes to its closest point on the surface, the interior by
//!    the harmonic extension; then the pipeline's common stages — the boundary quads'
//!    optimisation on the surface, pillowing (which gives the hexes at the boundary one face
//!    on it, where a staircase gives them two or three), the untangling and scaled-Jacobian
//!    optimisation with boundary nodes sliding on the surface, the coverage moves and the
//!    metrics.
//!
//! The grid's axes are the input's; cell size from [`Resolution`] (for `Hexes(n)` from the
//! enclosed volume, corrected until the count is within 10 %).

use std::collections::VecDeque;

use geometry::TriMesh;
use geometry::closest::TriangleBvh;
use rayon::prelude::*;

use crate::error::HexError;
use crate::optimise::Surface;
use crate::pipeline::{HexOutput, HexParams, Resolution, finish, orient};
use crate::placement::{BoundaryNode, Slide, harmonic_interior};
use crate::surface::{optimise_quads, smooth_surface};
use crate::uniform::GridMesh;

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
    /// Cells the repair added.
    pub added: usize,
}

impl VoxelGrid {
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

/// The cells of size `cell` whose centres the surface winds around, over its bounding box with
/// one empty layer on every side.
fn inside_cells(mesh: &TriMesh, cell: f64) -> Result<VoxelGrid, HexError> {
    let bb = mesh.bounding_box();
    let extent: Vec<f64> = (0..3).map(|a| bb.max[a] - bb.min[a]).collect();
    let cells: Vec<f64> = extent.iter().map(|e| (e / cell).ceil() + 2.0).collect();
    if cells.iter().product::<f64>() > 2e8 {
        return Err(HexError::InvalidParameter { name: "resolution", message: "too fine for the grid".into() });
    }
    let dims = [0, 1, 2].map(|a| cells[a] as usize);
    // Centred on the box, shifted by a small irrational fraction of a cell so that no column
    // line runs exactly through a mesh vertex or edge of a mesh built on a regular grid.
    let shift = [0.0, 1e-4 * std::f64::consts::SQRT_2, 1e-4 * std::f64::consts::E];
    let origin = [0, 1, 2].map(|a| 0.5 * (bb.min[a] + bb.max[a]) - 0.5 * dims[a] as f64 * cell + shift[a] * cell);
    let [nx, ny, nz] = dims;
    // Column (j, k) is the line y = y_j, z = z_k; each triangle crossing it gives (column, x,
    // ±1: entering or leaving along +x).
    let mut crossings: Vec<(usize, f64, i32)> = mesh
        .triangles
        .par_iter()
        .flat_map_iter(|t| {
            let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
            let area2 = (b[1] - a[1]) * (c[2] - a[2]) - (c[1] - a[1]) * (b[2] - a[2]);
            let mut out = Vec::new();
            if area2 == 0.0 {
                return out.into_iter();
            }
            let lo = |k: usize| a[k].min(b[k]).min(c[k]);
            let hi = |k: usize| a[k].max(b[k]).max(c[k]);
            let first = |k: usize| (((lo(k) - origin[k]) / cell - 0.5).ceil().max(0.0)) as usize;
            let last = |k: usize, n: usize| (((hi(k) - origin[k]) / cell - 0.5).floor()).min(n as f64 - 1.0);
            let (j1, k1) = (last(1, ny), last(2, nz));
            if j1 < 0.0 || k1 < 0.0 {
                return out.into_iter();
            }
            for k in first(2)..=k1 as usize {
                let z = origin[2] + (k as f64 + 0.5) * cell;
                for j in first(1)..=j1 as usize {
                    let y = origin[1] + (j as f64 + 0.5) * cell;
                    // Barycentric coordinates of (y, z) in the projected triangle.
                    let wa = ((b[1] - y) * (c[2] - z) - (c[1] - y) * (b[2] - z)) / area2;
                    let wb = ((c[1] - y) * (a[2] - z) - (a[1] - y) * (c[2] - z)) / area2;
                    let wc = 1.0 - wa - wb;
                    if wa < 0.0 || wb < 0.0 || wc < 0.0 {
                        continue;
                    }
                    let x = wa * a[0] + wb * b[0] + wc * c[0];
                    // The normal's x component has the sign of area2: leaving when positive.
                    out.push((j + ny * k, x, if area2 > 0.0 { -1 } else { 1 }));
                }
            }
            out.into_iter()
        })
        .collect();
    crossings.sort_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let mut inside = vec![false; nx * ny * nz];
    let mut s = 0;
    while s < crossings.len() {
        let col = crossings[s].0;
        let mut e = s;
        while e < crossings.len() && crossings[e].0 == col {
            e += 1;
        }
        let (j, k) = (col % ny, col / ny);
        let mut winding = 0;
        let mut next = s;
        for i in 0..nx {
            let x = origin[0] + (i as f64 + 0.5) * cell;
            while next < e && crossings[next].1 < x {
                winding += crossings[next].2;
                next += 1;
            }
            inside[i + nx * (j + ny * k)] = winding != 0;
        }
        s = e;
    }
    Ok(VoxelGrid { origin, cell, dims, inside, added: 0 })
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

/// Face-connected components of the cells whose flag is `value`: a label per cell
/// (`usize::MAX` for the others) and each component's size.
fn components(g: &VoxelGrid, value: bool) -> (Vec<usize>, Vec<usize>) {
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
            for nb in face_neighbours(g.dims, c) {
                let j = g.index(nb);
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

/// Whether the cells of a 2×2×2 block (bit 0: +x, bit 1: +y, bit 2: +z) in `mask` and those
/// not in it are each face-connected within the block — the boundary between them is then a
/// disk at the block's centre node.
fn block_is_manifold(mask: u8) -> bool {
    let connected = |set: u8| {
        if set == 0 {
            return true;
        }
        let first = set.trailing_zeros() as u8;
        let mut seen = 1u8 << first;
        let mut stack = vec![first];
        while let Some(c) = stack.pop() {
            for b in 0..3 {
                let d = c ^ (1 << b);
                if set & (1 << d) != 0 && seen & (1 << d) == 0 {
                    seen |= 1 << d;
                    stack.push(d);
                }
            }
        }
        seen == set
    };
    connected(mask) && connected(!mask)
}

/// Makes the solid one face-connected piece without cavities whose boundary is a manifold:
/// the largest component only, cavities filled, and at every node whose eight cells meet only
/// along an edge or at a corner the outside cell nearest the surface added, until none is left.
fn repair(g: &mut VoxelGrid, bvh: &TriangleBvh) -> Result<(), HexError> {
    let (label, sizes) = components(g, true);
    let Some(largest) = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))) else {
        return Err(HexError::NotASolid("no grid cell is inside the surface; make the cells smaller".into()));
    };
    for (i, l) in label.iter().enumerate() {
        g.inside[i] = *l == largest;
    }
    let fill_cavities = |g: &mut VoxelGrid| {
        // The grid's first cell is outside (an empty layer surrounds the box).
        let (label, _) = components(g, false);
        let outer = label[0];
        for (i, l) in label.iter().enumerate() {
            if *l != usize::MAX && *l != outer {
                g.inside[i] = true;
            }
        }
    };
    fill_cavities(g);
    let table: Vec<bool> = (0..=255u8).map(block_is_manifold).collect();
    let [nx, ny, nz] = g.dims;
    let mut dist: Vec<f64> = vec![f64::NAN; g.inside.len()];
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
            for bit in 0..8 {
                let c = [b[0] + (bit & 1), b[1] + ((bit >> 1) & 1), b[2] + ((bit >> 2) & 1)];
                let i = g.index(c);
                if g.inside[i] {
                    continue;
                }
                if dist[i].is_nan() {
                    dist[i] = bvh.nearest(g.centre(c)).map_or(f64::INFINITY, |r| r.0);
                }
                if best.is_none_or(|(d, j)| dist[i] < d || (dist[i] == d && i < j)) {
                    best = Some((dist[i], i));
                }
            }
            if let Some((_, i)) = best {
                add.push(i);
            }
        }
        add.sort_unstable();
        add.dedup();
        for &i in &add {
            if !g.inside[i] {
                g.inside[i] = true;
                g.added += 1;
            }
        }
        fill_cavities(g);
    }
    Err(HexError::NotASolid("the grid's solid could not be made manifold".into()))
}

/// The grid solid of `mesh` at the resolution asked (made manifold).
pub fn voxel_solid(mesh: &TriMesh, bvh: &TriangleBvh, r: Resolution) -> Result<VoxelGrid, HexError> {
    let bb = mesh.bounding_box();
    let longest = (0..3).map(|a| bb.max[a] - bb.min[a]).fold(0.0, f64::max);
    let mut cell = match r {
        Resolution::Size(h) if h > 0.0 && h.is_finite() => h,
        Resolution::Cells(n) if n >= 1 => longest / n as f64,
        Resolution::Hexes(n) if n >= 1 => (mesh.signed_volume().abs() / n as f64).cbrt(),
        _ => return Err(HexError::InvalidParameter { name: "resolution", message: "must be positive".into() }),
    };
    if !(cell > 0.0 && cell.is_finite()) {
        return Err(HexError::NotASolid("the surface encloses no volume".into()));
    }
    let mut g = inside_cells(mesh, cell)?;
    repair(&mut g, bvh)?;
    if let Resolution::Hexes(n) = r {
        for _ in 0..4 {
            let ratio = g.count() as f64 / n as f64;
            if (0.9..=1.1).contains(&ratio) {
                break;
            }
            cell *= ratio.cbrt();
            g = inside_cells(mesh, cell)?;
            repair(&mut g, bvh)?;
        }
    }
    Ok(g)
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
    let euler = topo.euler_characteristic();
    let t = std::time::Instant::now();
    let mut seconds = Vec::new();
    let bvh = TriangleBvh::new(mesh);
    let g = voxel_solid(mesh, &bvh, p.resolution)?;
    let grid = GridMesh::from_cells(g.dims, &g.inside, euler).map_err(|e| match e {
        HexError::NotASolid(m) => HexError::NotASolid(format!(
            "{m}: the grid joins parts of the surface closer than a cell ({:.4}); make the cells smaller",
            g.cell
        )),
        e => e,
    })?;
    seconds.push(("lattice".to_string(), t.elapsed().as_secs_f64()));
    let t = std::time::Instant::now();
    let on = grid.boundary_nodes();
    let lattice_pos: Vec<[f64; 3]> =
        grid.nodes.iter().map(|n| [0, 1, 2].map(|a| g.origin[a] + n[a] as f64 * g.cell)).collect();
    let fixed: Vec<Option<[f64; 3]>> = lattice_pos
        .par_iter()
        .zip(&on)
        .map(|(&x, &b)| if b { Some(bvh.nearest(x).map_or(x, |r| r.2)) } else { None })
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
    let mut positions: Vec<[f64; 3]> = fixed.iter().zip(&lattice_pos).map(|(f, &x)| f.unwrap_or(x)).collect();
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
    Ok(HexOutput {
        mesh: f.mesh,
        boundary: f.boundary,
        lattice: g.dims,
        cell: g.cell,
        stages: f.stages,
        quality: f.quality,
        hausdorff: f.hausdorff,
        optimise: f.optimise,
        surface,
        surface_moves,
        features: Default::default(),
        harmonic_iterations,
        tmesh: f.tmesh,
        seconds,
        attempts: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_block_table_knows_edges_and_corners() {
        assert!(block_is_manifold(0));
        assert!(block_is_manifold(0xff));
        assert!(block_is_manifold(0b0000_0001));
        assert!(block_is_manifold(0b0000_0011));
        // Two cells sharing only an edge, or only a corner.
        assert!(!block_is_manifold(0b0000_1001));
        assert!(!block_is_manifold(0b1000_0001));
        // Their complements too.
        assert!(!block_is_manifold(!0b0000_1001));
        assert!(!block_is_manifold(!0b1000_0001));
    }
}
