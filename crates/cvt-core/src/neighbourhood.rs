//! Spatial neighbourhoods N_ω(i) of the edge term ñ_k(i) (thesis (3.5), (4.4), (7.1)): CSR lists
//! for mesh rings, or grid stencils for pixels and voxels. N(i) never contains i itself.
//!
//! Grid stencils are defined by a radius ω: `Square`/`Cube` hold the points within Chebyshev
//! distance ω (a (2ω+1)² or (2ω+1)³ window), `Disk`/`Sphere` those within Euclidean distance ω.
//! The thesis' "ω×ω square" is read as the square of half-width ω so that the disk of radius
//! ω is inscribed in it; the constants of both are stated in the docs of `image-seg`.

use crate::error::{CvtError, invalid};

/// Shape of a grid stencil.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StencilShape {
    /// 2D square of half-width ω.
    Square,
    /// 2D disk of radius ω.
    Disk,
    /// 3D cube of half-width ω.
    Cube,
    /// 3D ball of radius ω.
    Sphere,
}

impl StencilShape {
    fn is_3d(self) -> bool {
        matches!(self, StencilShape::Cube | StencilShape::Sphere)
    }
    /// True when the stencil is a box (rectangular), so summed-area tables count it.
    pub fn is_box(self) -> bool {
        matches!(self, StencilShape::Square | StencilShape::Cube)
    }
}

/// A stencil on a regular grid of `dims = [nx, ny, nz]` points, x fastest (`nz = 1` in 2D).
#[derive(Debug, Clone)]
pub struct GridStencil {
    dims: [usize; 3],
    shape: StencilShape,
    radius: usize,
    /// Offsets (dx, dy, dz) of the stencil without (0, 0, 0).
    offsets: Vec<[i32; 3]>,
    /// The stencil as x-runs: for each (dy, dz), the half-width of its run in x.
    runs: Vec<(i32, i32, i32)>,
}

impl GridStencil {
    /// A stencil of radius `radius` ≥ 1 on `dims`; 2D shapes need `nz = 1`.
    pub fn new(dims: [usize; 3], shape: StencilShape, radius: usize) -> Result<Self, CvtError> {
        if radius == 0 {
            return Err(invalid("omega", "the neighbourhood radius must be at least 1"));
        }
        if radius > 60 {
            return Err(invalid("omega", format!("radius {radius} is too large (at most 60)")));
        }
        if dims.contains(&0) {
            return Err(CvtError::Empty);
        }
        if !shape.is_3d() && dims[2] != 1 {
            return Err(invalid("shape", "a 2D stencil (square/disk) needs a 2D grid; use cube or sphere for volumes"));
        }
        let r = radius as i32;
        let rz = if shape.is_3d() { r } else { 0 };
        let r2 = (radius * radius) as i32;
        let mut runs = Vec::new();
        for dz in -rz..=rz {
            for dy in -r..=r {
                let half = if shape.is_box() {
                    r
                } else {
                    let rest = r2 - dy * dy - dz * dz;
                    if rest < 0 {
                        continue;
                    }
                    (rest as f64).sqrt().floor() as i32
                };
                runs.push((dy, dz, half));
            }
        }
        let mut offsets = Vec::new();
        for &(dy, dz, half) in &runs {
            for dx in -half..=half {
                if (dx, dy, dz) != (0, 0, 0) {
                    offsets.push([dx, dy, dz]);
                }
            }
        }
        Ok(GridStencil { dims, shape, radius, offsets, runs })
    }

    /// Grid size.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }
    /// Stencil shape.
    pub fn shape(&self) -> StencilShape {
        self.shape
    }
    /// Radius ω.
    pub fn radius(&self) -> usize {
        self.radius
    }
    /// Neighbours of an interior point (stencil size without the centre).
    pub fn size(&self) -> usize {
        self.offsets.len()
    }
    /// The x-runs (dy, dz, half-width).
    pub(crate) fn runs(&self) -> &[(i32, i32, i32)] {
        &self.runs
    }

    #[inline]
    fn coords(&self, i: usize) -> [i32; 3] {
        let [nx, ny, _] = self.dims;
        [(i % nx) as i32, ((i / nx) % ny) as i32, (i / (nx * ny)) as i32]
    }

    #[inline]
    fn for_each(&self, i: usize, mut f: impl FnMut(usize)) {
        let [x, y, z] = self.coords(i);
        let [nx, ny, nz] = self.dims.map(|d| d as i32);
        for &[dx, dy, dz] in &self.offsets {
            let (a, b, c) = (x + dx, y + dy, z + dz);
            if a >= 0 && b >= 0 && c >= 0 && a < nx && b < ny && c < nz {
                f((a + nx * (b + ny * c)) as usize);
            }
        }
    }
}

/// The neighbourhood relation of the edge term.
#[derive(Debug, Clone)]
pub enum Neighbourhood {
    /// No spatial term (classic CVT in feature space only).
    None,
    /// Explicit lists, e.g. vertex-sharing triangle ω-rings of a mesh.
    Csr(CsrNeighbourhood),
    /// A stencil on a pixel/voxel grid.
    Grid(GridStencil),
}

/// Explicit neighbour lists with their transpose (so that a label change at i updates every j
/// whose list holds i, also for non-symmetric lists).
#[derive(Debug, Clone)]
pub struct CsrNeighbourhood {
    offsets: Vec<u32>,
    indices: Vec<u32>,
    rev_offsets: Vec<u32>,
    rev_indices: Vec<u32>,
}

impl CsrNeighbourhood {
    /// Lists for `n` points: row i is `indices[offsets[i]..offsets[i+1]]`. Self-references are
    /// dropped; indices must be < n.
    pub fn new(n: usize, offsets: &[u32], indices: &[u32]) -> Result<Self, CvtError> {
        if offsets.len() != n + 1 {
            return Err(CvtError::SizeMismatch { what: "neighbourhood offsets", expected: n + 1, got: offsets.len() });
        }
        if offsets.windows(2).any(|w| w[0] > w[1]) || offsets.last().is_some_and(|&l| l as usize != indices.len()) {
            return Err(invalid("neighbourhood", "offsets must be non-decreasing and end at the index count"));
        }
        if let Some(&bad) = indices.iter().find(|&&j| j as usize >= n) {
            return Err(invalid("neighbourhood", format!("neighbour index {bad} is out of range for {n} points")));
        }
        let mut off = vec![0u32];
        let mut idx = Vec::with_capacity(indices.len());
        for i in 0..n {
            idx.extend(indices[offsets[i] as usize..offsets[i + 1] as usize].iter().filter(|&&j| j as usize != i));
            off.push(idx.len() as u32);
        }
        let mut count = vec![0u32; n + 1];
        for &j in &idx {
            count[j as usize + 1] += 1;
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let rev_offsets = count.clone();
        let mut rev_indices = vec![0u32; idx.len()];
        for i in 0..n {
            for &j in &idx[off[i] as usize..off[i + 1] as usize] {
                rev_indices[count[j as usize] as usize] = i as u32;
                count[j as usize] += 1;
            }
        }
        Ok(CsrNeighbourhood { offsets: off, indices: idx, rev_offsets, rev_indices })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }
    /// True for no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Neighbours of i.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.indices[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
    /// Points whose lists hold i.
    pub fn rev_row(&self, i: usize) -> &[u32] {
        &self.rev_indices[self.rev_offsets[i] as usize..self.rev_offsets[i + 1] as usize]
    }
}

impl Neighbourhood {
    /// A grid stencil neighbourhood.
    pub fn grid(dims: [usize; 3], shape: StencilShape, radius: usize) -> Result<Self, CvtError> {
        Ok(Neighbourhood::Grid(GridStencil::new(dims, shape, radius)?))
    }

    /// A CSR neighbourhood.
    pub fn csr(n: usize, offsets: &[u32], indices: &[u32]) -> Result<Self, CvtError> {
        Ok(Neighbourhood::Csr(CsrNeighbourhood::new(n, offsets, indices)?))
    }

    /// Number of points it is defined on (`None` for [`Neighbourhood::None`]).
    pub fn num_points(&self) -> Option<usize> {
        match self {
            Neighbourhood::None => None,
            Neighbourhood::Csr(c) => Some(c.len()),
            Neighbourhood::Grid(g) => Some(g.dims.iter().product()),
        }
    }

    /// Calls `f(j)` for every j ∈ N(i).
    #[inline]
    pub fn for_each_neighbour(&self, i: usize, mut f: impl FnMut(usize)) {
        match self {
            Neighbourhood::None => {}
            Neighbourhood::Csr(c) => c.row(i).iter().for_each(|&j| f(j as usize)),
            Neighbourhood::Grid(g) => g.for_each(i, f),
        }
    }

    /// Calls `f(j)` for every j with i ∈ N(j): the points whose edge counts change when i
    /// changes label.
    #[inline]
    pub fn for_each_dependent(&self, i: usize, mut f: impl FnMut(usize)) {
        match self {
            Neighbourhood::None => {}
            Neighbourhood::Csr(c) => c.rev_row(i).iter().for_each(|&j| f(j as usize)),
            // stencils are symmetric
            Neighbourhood::Grid(g) => g.for_each(i, f),
        }
    }

    /// A partition of the points into classes of which no two members are neighbours (in
    /// either direction), in a fixed order. Sweeping class by class, each class in parallel,
    /// gives the same result as a sequential sweep in that order, whatever the thread count.
    pub fn colouring(&self, n: usize) -> Vec<Vec<u32>> {
        match self {
            Neighbourhood::None => vec![(0..n as u32).collect()],
            Neighbourhood::Grid(g) => {
                // Points congruent modulo ω+1 on every axis are at Chebyshev distance ≥ ω+1
                // unless equal, hence outside every stencil of radius ω.
                let p = g.radius + 1;
                let [nx, ny, nz] = g.dims;
                let pz = if g.shape.is_3d() { p } else { 1 };
                let mut classes = Vec::with_capacity(p * p * pz);
                for cz in 0..pz.min(nz) {
                    for cy in 0..p.min(ny) {
                        for cx in 0..p.min(nx) {
                            let mut class = Vec::new();
                            for z in (cz..nz).step_by(pz) {
                                for y in (cy..ny).step_by(p) {
                                    for x in (cx..nx).step_by(p) {
                                        class.push((x + nx * (y + ny * z)) as u32);
                                    }
                                }
                            }
                            classes.push(class);
                        }
                    }
                }
                classes
            }
            Neighbourhood::Csr(c) => {
                // Greedy colouring of the symmetrised graph in index order: deterministic.
                greedy_colouring(n, |i, see| c.row(i).iter().chain(c.rev_row(i)).for_each(|&j| see(j as usize)))
            }
        }
    }
}

/// Greedy colouring in index order (deterministic): each point takes the least colour none of
/// the already coloured points `neighbours(i, see)` reports holds; classes in colour order.
pub(crate) fn greedy_colouring(n: usize, neighbours: impl Fn(usize, &mut dyn FnMut(usize))) -> Vec<Vec<u32>> {
    let mut colour = vec![u32::MAX; n];
    let mut used: Vec<u32> = Vec::new();
    let mut classes: Vec<Vec<u32>> = Vec::new();
    for i in 0..n {
        used.clear();
        neighbours(i, &mut |j: usize| {
            if colour[j] != u32::MAX {
                used.push(colour[j]);
            }
        });
        used.sort_unstable();
        used.dedup();
        let mut k = 0u32;
        for &u in &used {
            if u == k {
                k += 1;
            } else if u > k {
                break;
            }
        }
        colour[i] = k;
        if classes.len() <= k as usize {
            classes.resize_with(k as usize + 1, Vec::new);
        }
        classes[k as usize].push(i as u32);
    }
    classes
}
