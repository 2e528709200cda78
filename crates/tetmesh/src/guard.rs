//! The rule every vertex move of the improvement obeys: no tet may invert, and no tet may get
//! worse against the quality targets (a tet that meets them may change freely while it keeps
//! meeting them). Moves are proposed in batches and the offending ones taken back.

use geometry::vec3::{cross, dot, sub};
use geometry::{Csr, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Quality targets of the improvement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Targets {
    /// Smallest acceptable dihedral angle, degrees.
    pub min_dihedral: f64,
    /// Largest acceptable dihedral angle, degrees.
    pub max_dihedral: f64,
    /// Smallest acceptable Joe–Liu parameter.
    pub min_joe_liu: f64,
}

impl Default for Targets {
    /// A margin inside the acceptance (15°, 165°, 0.1), so that the final volume
    /// correction may spend some of it.
    fn default() -> Self {
        Targets { min_dihedral: 16.0, max_dihedral: 164.0, min_joe_liu: 0.15 }
    }
}

/// [`Targets`] in the form the per-tet test uses: cosines instead of angles, so that a tet
/// meeting the targets costs no inverse cosine.
#[derive(Debug, Clone, Copy)]
pub struct Thresholds {
    targets: Targets,
    cos_lo: f64,
    cos_hi: f64,
}

impl Targets {
    /// The per-tet test's form of these targets.
    pub fn thresholds(&self) -> Thresholds {
        Thresholds {
            targets: *self,
            cos_lo: self.min_dihedral.to_radians().cos(),
            cos_hi: self.max_dihedral.to_radians().cos(),
        }
    }
}

/// How far a tet is from meeting the targets (0 when it meets them, +∞ when it is flat or
/// inverted): the dihedral shortfalls in degrees plus the Joe–Liu shortfall ×100, which weighs
/// about the same.
#[inline]
pub fn badness(x: &[[f64; 3]; 4], th: &Thresholds) -> f64 {
    let e = [sub(x[1], x[0]), sub(x[2], x[0]), sub(x[3], x[0]), sub(x[2], x[1]), sub(x[3], x[1]), sub(x[3], x[2])];
    let v6 = dot(e[0], cross(e[1], e[2]));
    let s: f64 = e.iter().map(|d| dot(*d, *d)).sum();
    // Joe–Liu = 8·3^{5/2}·V/(Σe²)^{3/2}, V = v6/6
    let q = if s > 0.0 { 8.0 * 3f64.powf(2.5) * (v6 / 6.0) / (s * s.sqrt()) } else { 0.0 };
    if !(q > 1e-9) {
        return f64::INFINITY;
    }
    // Face normals pointing towards their opposite vertex (inward for a positive tet): face k
    // is opposite vertex k. The dihedral angle θ at the edge shared by faces c and d has
    // cos θ = −n̂_c·n̂_d.
    let n = [cross(e[4], e[3]), cross(e[1], e[2]), cross(e[2], e[0]), cross(e[0], e[1])];
    let inv = n.map(|m| 1.0 / dot(m, m).sqrt());
    let t = &th.targets;
    let mut b = 100.0 * (t.min_joe_liu - q).max(0.0);
    for (c, d) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        let cos = -dot(n[c], n[d]) * inv[c] * inv[d];
        if cos > th.cos_lo {
            b += t.min_dihedral - cos.min(1.0).acos().to_degrees();
        } else if cos < th.cos_hi {
            b += cos.max(-1.0).acos().to_degrees() - t.max_dihedral;
        }
    }
    b
}

/// Applies `moves` (vertex, new position) together, then takes back, in rounds, every move of a
/// vertex of a tet whose [`badness`] grew, until none did. Returns how many moves were kept.
/// Deterministic: which moves are taken back depends on the positions only.
pub fn apply_guarded(mesh: &mut TetMesh, stars: &Csr, moves: &[(u32, [f64; 3])], th: &Thresholds) -> usize {
    if moves.is_empty() {
        return 0;
    }
    const NONE: u32 = u32::MAX;
    let n = mesh.positions.len();
    let mut slot = vec![NONE; n];
    let mut old: Vec<[f64; 3]> = Vec::with_capacity(moves.len());
    for (i, &(v, x)) in moves.iter().enumerate() {
        slot[v as usize] = i as u32;
        old.push(mesh.positions[v as usize]);
        mesh.positions[v as usize] = x;
    }
    let mut active: Vec<u32> = moves.iter().map(|m| m.0).collect();
    let mut kept = moves.len();
    loop {
        // Tets around the vertices to check, each examined once: from its smallest moved vertex.
        let positions = &mesh.positions;
        let cells = &mesh.cells;
        let mut revert: Vec<u32> = active
            .par_iter()
            .flat_map_iter(|&v| {
                let slot = &slot;
                let old = &old;
                stars.row(v as usize).iter().filter_map(move |&tet| {
                    let c = cells[tet as usize];
                    let is_moved = c.map(|w| slot[w as usize] != NONE);
                    let smallest = (0..4).filter(|&k| is_moved[k]).map(|k| c[k]).min();
                    if smallest != Some(v) {
                        return None;
                    }
                    let b1 = badness(&c.map(|w| positions[w as usize]), th);
                    if b1 == 0.0 {
                        return None;
                    }
                    let before = c.map(|w| {
                        let s = slot[w as usize];
                        if s == NONE { positions[w as usize] } else { old[s as usize] }
                    });
                    let b0 = badness(&before, th);
                    (b1 > b0 || (b1.is_infinite() && b0.is_infinite())).then_some((c, is_moved))
                })
            })
            .flat_map_iter(|(c, m)| (0..4).filter(move |&k| m[k]).map(move |k| c[k]))
            .collect();
        if revert.is_empty() {
            break;
        }
        revert.sort_unstable();
        revert.dedup();
        for &v in &revert {
            let s = slot[v as usize];
            mesh.positions[v as usize] = old[s as usize];
            slot[v as usize] = NONE;
            kept -= 1;
        }
        // Only tets around a reverted vertex changed; the ones among them with a vertex still
        // moved need another look (from one of those vertices).
        let mut next: Vec<u32> = revert
            .iter()
            .flat_map(|&v| stars.row(v as usize).iter().flat_map(|&tet| mesh.cells[tet as usize]))
            .filter(|&w| slot[w as usize] != NONE)
            .collect();
        next.sort_unstable();
        next.dedup();
        active = next;
    }
    kept
}
