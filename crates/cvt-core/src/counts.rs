//! Per-label neighbour counts n_k(i) = |{ j ∈ N(i) : label_j = k }|, kept for every point and
//! label so that the edge term ñ_k(i) = |N(i)| − n_k(i) costs O(1) in every assignment.
//!
//! They are computed once from the initial labelling — summed-area tables for square and cube
//! stencils, prefix sums along x-runs for disks and spheres, one walk of the lists for CSR
//! neighbourhoods — and then updated incrementally: a label change at i touches only the
//! points whose neighbourhoods hold i.

use rayon::prelude::*;

use crate::neighbourhood::{GridStencil, Neighbourhood};

/// Counts stored as `u16` (a stencil of radius ≤ 60 in 3D is below 65 536 points), `n × L`.
#[derive(Debug, Clone)]
pub struct LabelCounts {
    labels: usize,
    counts: Vec<u16>,
    total: Vec<u16>,
}

impl LabelCounts {
    /// Counts of `labels` (each < `l`) over `nbhd`.
    pub fn new(nbhd: &Neighbourhood, labels: &[u32], l: usize) -> LabelCounts {
        let n = labels.len();
        let mut counts = vec![0u16; n * l];
        match nbhd {
            Neighbourhood::None => {}
            Neighbourhood::Csr(c) => {
                counts.par_chunks_mut(l).enumerate().for_each(|(i, row)| {
                    for &j in c.row(i) {
                        row[labels[j as usize] as usize] += 1;
                    }
                });
            }
            Neighbourhood::Grid(g) if g.shape().is_box() => box_counts(g, labels, l, &mut counts),
            Neighbourhood::Grid(g) => run_counts(g, labels, l, &mut counts),
        }
        let total = counts.par_chunks(l.max(1)).map(|row| row.iter().map(|&c| c as u32).sum::<u32>() as u16).collect();
        LabelCounts { labels: l, counts, total }
    }

    /// n_k(i) for every k.
    #[inline]
    pub fn row(&self, i: usize) -> &[u16] {
        &self.counts[i * self.labels..(i + 1) * self.labels]
    }

    /// |N(i)| (in-bounds neighbours).
    #[inline]
    pub fn total(&self, i: usize) -> u16 {
        self.total[i]
    }

    /// ñ_k(i) = |N(i)| − n_k(i): neighbours of i outside cluster k.
    #[inline]
    pub fn outside(&self, i: usize, k: usize) -> f64 {
        (self.total[i] - self.counts[i * self.labels + k]) as f64
    }

    /// Point i moved from `old` to `new`: update the points that see it.
    #[inline]
    pub fn relabel(&mut self, nbhd: &Neighbourhood, i: usize, old: u32, new: u32) {
        let l = self.labels;
        let counts = &mut self.counts;
        nbhd.for_each_dependent(i, |j| {
            counts[j * l + old as usize] -= 1;
            counts[j * l + new as usize] += 1;
        });
    }
}

/// Box stencils: a 3D summed-area table per label (inclusive prefix over x, y, z), then an
/// 8-term inclusion–exclusion per point, minus the point itself.
fn box_counts(g: &GridStencil, labels: &[u32], l: usize, counts: &mut [u16]) {
    let [nx, ny, nz] = g.dims();
    let r = g.radius();
    let rz = if g.shape() == crate::StencilShape::Cube { r } else { 0 };
    let (sx, sy) = (nx + 1, ny + 1);
    let at = |x: usize, y: usize, z: usize| x + sx * (y + sy * z);
    for k in 0..l as u32 {
        let mut sat = vec![0u32; sx * sy * (nz + 1)];
        for z in 0..nz {
            for y in 0..ny {
                let mut run = 0u32;
                for x in 0..nx {
                    run += (labels[x + nx * (y + ny * z)] == k) as u32;
                    sat[at(x + 1, y + 1, z + 1)] =
                        run + sat[at(x + 1, y, z + 1)] + sat[at(x + 1, y + 1, z)] - sat[at(x + 1, y, z)];
                }
            }
        }
        let sat = &sat;
        counts.par_chunks_mut(nx * l).enumerate().for_each(|(row, out)| {
            let (y, z) = (row % ny, row / ny);
            let (y0, y1) = (y.saturating_sub(r), (y + r + 1).min(ny));
            let (z0, z1) = (z.saturating_sub(rz), (z + rz + 1).min(nz));
            for x in 0..nx {
                let (x0, x1) = (x.saturating_sub(r), (x + r + 1).min(nx));
                let s = sat[at(x1, y1, z1)] + sat[at(x0, y0, z1)] + sat[at(x0, y1, z0)] + sat[at(x1, y0, z0)]
                    - sat[at(x0, y1, z1)]
                    - sat[at(x1, y0, z1)]
                    - sat[at(x1, y1, z0)]
                    - sat[at(x0, y0, z0)];
                let own = (labels[x + nx * row] == k) as u32;
                out[x * l + k as usize] = (s - own) as u16;
            }
        });
    }
}

/// Disk and sphere stencils: per label, exclusive prefix sums along every x-row; a point's
/// count is the sum over the stencil's runs of two prefix lookups, minus the point itself.
fn run_counts(g: &GridStencil, labels: &[u32], l: usize, counts: &mut [u16]) {
    let [nx, ny, nz] = g.dims();
    let runs = g.runs();
    for k in 0..l as u32 {
        let mut prefix = vec![0u32; (nx + 1) * ny * nz];
        prefix.par_chunks_mut(nx + 1).enumerate().for_each(|(row, p)| {
            for x in 0..nx {
                p[x + 1] = p[x] + (labels[x + nx * row] == k) as u32;
            }
        });
        let prefix = &prefix;
        counts.par_chunks_mut(nx * l).enumerate().for_each(|(row, out)| {
            let (y, z) = ((row % ny) as i32, (row / ny) as i32);
            for x in 0..nx as i32 {
                let mut s = 0u32;
                for &(dy, dz, h) in runs {
                    let (b, c) = (y + dy, z + dz);
                    if b < 0 || c < 0 || b >= ny as i32 || c >= nz as i32 {
                        continue;
                    }
                    let p = &prefix[(b as usize + ny * c as usize) * (nx + 1)..];
                    let (x0, x1) = ((x - h).max(0) as usize, ((x + h + 1) as usize).min(nx));
                    s += p[x1] - p[x0];
                }
                let own = (labels[x as usize + nx * row] == k) as u32;
                out[x as usize * l + k as usize] = (s - own) as u16;
            }
        });
    }
}
