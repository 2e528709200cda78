//! Control nets of Loop patches gathered from the mesh: for a triangle (P0, P1, P2), the ring
//! of P0 from P1 away from P2 round to P2, then the second-ring vertices the box splines need
//! (the order of [`crate::box_spline::LATTICE`] for a regular patch; the N + 6 vertices of
//! Stam's irregular net in general).

use std::collections::HashMap;

use geometry::TriMesh;

/// The vertex opposite every directed edge: for a counter-clockwise face (a, b, c), (a, b) → c,
/// (b, c) → a, (c, a) → b.
#[derive(Debug, Clone)]
pub struct HalfEdges {
    opposite: HashMap<(u32, u32), u32>,
}

impl HalfEdges {
    /// From a closed, consistently oriented mesh.
    pub fn new(mesh: &TriMesh) -> Self {
        let mut opposite = HashMap::with_capacity(3 * mesh.num_faces());
        for &[a, b, c] in &mesh.triangles {
            opposite.insert((a, b), c);
            opposite.insert((b, c), a);
            opposite.insert((c, a), b);
        }
        HalfEdges { opposite }
    }

    fn opp(&self, a: u32, b: u32) -> Option<u32> {
        self.opposite.get(&(a, b)).copied()
    }

    /// Valence of `v`, walking its ring from neighbour `start` (None on an open or non-manifold
    /// fan).
    pub fn valence(&self, v: u32, start: u32) -> Option<usize> {
        let mut x = start;
        for n in 1..=1024 {
            x = self.opp(x, v)?;
            if x == start {
                return Some(n);
            }
        }
        None
    }

    /// The control net of the patch (P0, P1, P2) (counter-clockwise) with P0 of valence N: N + 6
    /// vertices, `[P0, x₁ = P1, …, x_N = P2, then six second-ring vertices]`; None when the
    /// surface around it is open.
    pub fn net(&self, [p0, p1, p2]: [u32; 3]) -> Option<Vec<u32>> {
        let n = self.valence(p0, p1)?;
        let mut x = Vec::with_capacity(n + 6);
        x.push(p0);
        x.push(p1);
        for i in 1..n {
            let next = self.opp(x[i], p0)?;
            x.push(next);
        }
        if x[n] != p2 {
            return None;
        }
        let far = self.opp(p2, p1)?;
        let side1 = self.opp(p1, x[2])?;
        let beyond1 = self.opp(p1, side1)?;
        let side2 = self.opp(x[n - 1], p2)?;
        let beyond2 = self.opp(side2, p2)?;
        x.extend([far, beyond1, side1, beyond2, side2]);
        Some(x)
    }

    /// The twelve control vertices of a regular patch (all three corners of valence 6), in
    /// [`crate::box_spline::LATTICE`] order; None when a corner is extraordinary.
    pub fn regular_net(&self, tri: [u32; 3]) -> Option<[u32; 12]> {
        let [p0, p1, p2] = tri;
        if self.valence(p1, p2)? != 6 || self.valence(p2, p0)? != 6 {
            return None;
        }
        let x = self.net(tri)?;
        <[u32; 12]>::try_from(x.as_slice()).ok()
    }
}

/// Σ φ_j x_j with its two first derivatives, over the net's vertices.
fn combine(positions: &[[f64; 3]], net: &[u32], value: &[f64], du: &[f64], dv: &[f64]) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    for (j, &c) in net.iter().enumerate() {
        let p = positions[c as usize];
        for k in 0..3 {
            out[0][k] += value[j] * p[k];
            out[1][k] += du[j] * p[k];
            out[2][k] += dv[j] * p[k];
        }
    }
    out
}

/// The limit surface point and its first derivatives on a regular patch at (u, v).
pub fn regular_point(positions: &[[f64; 3]], net: &[u32; 12], u: f64, v: f64) -> [[f64; 3]; 3] {
    let b = crate::box_spline::regular_basis(u, v);
    combine(positions, net, &b.value, &b.du, &b.dv)
}

/// The limit surface point and its first derivatives from a patch basis over `net`.
pub fn point(positions: &[[f64; 3]], net: &[u32], b: &crate::irregular::PatchBasis) -> [[f64; 3]; 3] {
    combine(positions, net, &b.value, &b.du, &b.dv)
}
