//! The polycube on an integer lattice (thesis 4.3: "quantise the polycube to the grid").
//!
//! Every polycube coordinate is a chart height, so the polycube is fixed by the sorted
//! heights of each axis. Each axis' heights go to integers — their distance from the lowest in
//! cells, rounded, and at least one more than the height below — and the piecewise-linear map
//! between the two is monotone per axis. The product of three monotone maps is a
//! homeomorphism that takes every chart plane to an integer plane, so the quantised polycube
//! has exactly the charts, edges and corners of the original however coarse the grid, and a
//! lattice node on it maps back onto the original polycube (where the inverse map finds its
//! surface point).
//!
//! A cell belongs to the solid when a ray from its centre crosses the polygons an odd number
//! of times; rays run along all three axes, and the crossings of each must alternate
//! entering (a − chart) and leaving (a + chart) and the three answers must agree — which fails
//! for polygons that cross one another, as an ordering-constrained layout can produce far
//! from where its constraints apply.

use polycube::Structure;

use crate::error::HexError;

/// One axis' quantisation: the distinct chart heights and their lattice coordinates.
#[derive(Debug, Clone)]
struct Knots {
    ints: Vec<i64>,
    heights: Vec<f64>,
}

impl Knots {
    fn new(mut heights: Vec<f64>, cell: f64, tol: f64) -> Knots {
        heights.sort_by(f64::total_cmp);
        heights.dedup_by(|b, a| (*b - *a).abs() <= tol);
        let mut ints = Vec::with_capacity(heights.len());
        for (i, &h) in heights.iter().enumerate() {
            let k = ((h - heights[0]) / cell).round() as i64;
            ints.push(if i == 0 { 0 } else { k.max(ints[i - 1] + 1) });
        }
        Knots { ints, heights }
    }

    /// The lattice coordinate of a chart height (the nearest knot).
    fn to_lattice(&self, h: f64) -> i64 {
        let i = self.heights.partition_point(|&x| x < h);
        let nearest = match i {
            0 => 0,
            i if i == self.heights.len() => i - 1,
            i => {
                if h - self.heights[i - 1] <= self.heights[i] - h {
                    i - 1
                } else {
                    i
                }
            }
        };
        self.ints[nearest]
    }

    /// The polycube coordinate of lattice coordinate `k` (exact at the knots).
    fn to_polycube(&self, k: i64) -> f64 {
        let s = self.ints.partition_point(|&x| x < k);
        if s < self.ints.len() && self.ints[s] == k {
            return self.heights[s];
        }
        let s = s.clamp(1, self.ints.len() - 1);
        let (k0, k1) = (self.ints[s - 1] as f64, self.ints[s] as f64);
        let t = (k as f64 - k0) / (k1 - k0);
        self.heights[s - 1] + t * (self.heights[s] - self.heights[s - 1])
    }
}

/// A chart polygon on the lattice.
#[derive(Debug, Clone)]
struct LatticePolygon {
    axis: usize,
    /// + (leaving the solid along the axis) or − (entering).
    plus: bool,
    plane: i64,
    /// Corners in the in-plane axes ((axis+1)%3, (axis+2)%3).
    loop2: Vec<[i64; 2]>,
}

/// The quantised polycube's solid: which lattice cells it holds.
#[derive(Debug, Clone)]
pub struct Lattice {
    /// Cells along each axis.
    pub dims: [usize; 3],
    /// Per cell (x fastest), whether it is inside.
    pub inside: Vec<bool>,
    knots: [Knots; 3],
}

/// Crossing number of (x, y) (half-integers) with a lattice polygon.
fn inside_polygon(loop2: &[[i64; 2]], x: f64, y: f64) -> bool {
    let mut odd = false;
    for i in 0..loop2.len() {
        let (p, q) = (loop2[i], loop2[(i + 1) % loop2.len()]);
        let (py, qy) = (p[1] as f64, q[1] as f64);
        if (py > y) != (qy > y) {
            let xi = p[0] as f64 + (y - py) * (q[0] - p[0]) as f64 / (qy - py);
            if xi > x {
                odd = !odd;
            }
        }
    }
    odd
}

impl Lattice {
    /// Quantises the polycube `st` (chart directions `direction`, 0..6 as +X −X +Y −Y +Z −Z)
    /// with cells of size `cell` (polycube units) and finds its solid.
    pub fn new(st: &Structure, direction: &[u32], cell: f64) -> Result<Lattice, HexError> {
        if !(cell > 0.0) || !cell.is_finite() {
            return Err(HexError::InvalidParameter { name: "cell size", message: format!("{cell} (must be > 0)") });
        }
        let (corners, loops) = st.polygons();
        let mut per_axis: [Vec<f64>; 3] = Default::default();
        for (c, &d) in direction.iter().enumerate() {
            per_axis[(d / 2) as usize].push(st.heights[c]);
        }
        let extent = per_axis
            .iter()
            .map(|h| {
                let (lo, hi) = h.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                hi - lo
            })
            .fold(0.0, f64::max);
        let tol = 1e-9 * extent.max(f64::MIN_POSITIVE);
        if per_axis.iter().any(|h| h.len() < 2) {
            return Err(HexError::NotASolid("an axis has fewer than two chart planes".into()));
        }
        // Before any integer arithmetic: a lattice too fine to hold (or to count in usize).
        let estimate: f64 = per_axis
            .iter()
            .map(|h| {
                let (lo, hi) = h.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                (hi - lo) / cell + h.len() as f64
            })
            .product();
        if !(estimate <= 2e8) {
            return Err(HexError::InvalidParameter {
                name: "cell size",
                message: format!("{cell} gives a lattice of about {estimate:.3e} cells (too fine)"),
            });
        }
        let knots = per_axis.map(|h| Knots::new(h, cell, tol));
        if knots.iter().any(|k| k.ints.len() < 2) {
            return Err(HexError::NotASolid("an axis has all its chart planes at one height".into()));
        }
        let dims = [0, 1, 2].map(|a| *knots[a].ints.last().unwrap_or(&0) as usize);
        let cells = dims[0] * dims[1] * dims[2];
        if cells > 200_000_000 {
            return Err(HexError::InvalidParameter {
                name: "cell size",
                message: format!("{cell} gives a {}×{}×{} lattice (too fine)", dims[0], dims[1], dims[2]),
            });
        }
        let lattice_corner = |p: [f64; 3]| [0, 1, 2].map(|a| knots[a].to_lattice(p[a]));
        let q: Vec<[i64; 3]> = corners.iter().map(|&p| lattice_corner(p)).collect();
        let polygons: Vec<LatticePolygon> = loops
            .iter()
            .enumerate()
            .map(|(c, l)| {
                let axis = (direction[c] / 2) as usize;
                let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                LatticePolygon {
                    axis,
                    plus: direction[c].is_multiple_of(2),
                    plane: knots[axis].to_lattice(st.heights[c]),
                    loop2: l.iter().map(|&v| [q[v as usize][u], q[v as usize][w]]).collect(),
                }
            })
            .collect();
        let mut lattice = Lattice { dims, inside: vec![false; cells], knots };
        let mut votes = vec![0u8; cells];
        for axis in 0..3 {
            lattice.cast_rays(&polygons, axis, &mut votes)?;
        }
        if let Some(i) = votes.iter().position(|&v| v != 0 && v != 3) {
            let c = lattice.cell_coords(i);
            return Err(HexError::NotASolid(format!(
                "rays along different axes disagree about cell {c:?} ({} of 3 say inside)",
                votes[i]
            )));
        }
        for (inside, &v) in lattice.inside.iter_mut().zip(&votes) {
            *inside = v == 3;
        }
        Ok(lattice)
    }

    /// Adds 1 to `votes` of every cell the rays along `axis` find inside.
    fn cast_rays(&self, polygons: &[LatticePolygon], axis: usize, votes: &mut [u8]) -> Result<(), HexError> {
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        let mine: Vec<&LatticePolygon> = polygons.iter().filter(|p| p.axis == axis).collect();
        let mut crossings: Vec<(i64, bool)> = Vec::new();
        for jw in 0..self.dims[w] {
            for ju in 0..self.dims[u] {
                let (x, y) = (ju as f64 + 0.5, jw as f64 + 0.5);
                crossings.clear();
                crossings.extend(mine.iter().filter(|p| inside_polygon(&p.loop2, x, y)).map(|p| (p.plane, p.plus)));
                crossings.sort_unstable();
                for pair in crossings.chunks(2) {
                    let &[(enter, false), (leave, true)] = pair else {
                        return Err(HexError::NotASolid(format!(
                            "a ray along axis {axis} through ({ju}, {jw}) does not alternate entering and leaving"
                        )));
                    };
                    for k in enter..leave {
                        let mut c = [0usize; 3];
                        c[axis] = k as usize;
                        c[u] = ju;
                        c[w] = jw;
                        votes[self.cell_index(c)] += 1;
                    }
                }
            }
        }
        Ok(())
    }

    /// Index of cell `c` (x fastest).
    pub fn cell_index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Coordinates of cell `i`.
    pub fn cell_coords(&self, i: usize) -> [usize; 3] {
        [i % self.dims[0], (i / self.dims[0]) % self.dims[1], i / (self.dims[0] * self.dims[1])]
    }

    /// Whether cell `c` (possibly outside the lattice) is inside the solid.
    pub fn is_inside(&self, c: [i64; 3]) -> bool {
        (0..3).all(|a| c[a] >= 0 && (c[a] as usize) < self.dims[a])
            && self.inside[self.cell_index(c.map(|x| x as usize))]
    }

    /// Cells inside.
    pub fn count(&self) -> usize {
        self.inside.iter().filter(|&&b| b).count()
    }

    /// The polycube point of lattice node `n`.
    pub fn polycube_point(&self, n: [usize; 3]) -> [f64; 3] {
        [0, 1, 2].map(|a| self.knots[a].to_polycube(n[a] as i64))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knots_keep_order_and_map_back_exactly() {
        let k = Knots::new(vec![0.0, 0.05, 1.0, 1.0 + 1e-15, 3.0], 0.5, 1e-9);
        assert_eq!(k.ints, vec![0, 1, 2, 6]);
        assert_eq!(k.to_polycube(2), 1.0);
        assert_eq!(k.to_lattice(0.05), 1);
        assert!((k.to_polycube(4) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn crossing_number_of_an_l() {
        let l = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]];
        assert!(inside_polygon(&l, 0.5, 0.5) && inside_polygon(&l, 1.5, 0.5) && inside_polygon(&l, 0.5, 1.5));
        assert!(!inside_polygon(&l, 1.5, 1.5));
    }
}
