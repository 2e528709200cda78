//! Label volumes shared by the tetmesh test files.
#![allow(dead_code)] // each test file uses some of them

use geometry::Grid3;
use tetmesh::ConformityReport;

pub fn set(g: &mut Grid3<u32>, x: usize, y: usize, z: usize, l: u32) {
    let i = g.index(x, y, z);
    g.data[i] = l;
}

/// Labels 1 and 2 alternating like a 3D checkerboard: every voxel pinches both materials.
pub fn checkerboard(dims: [usize; 3]) -> Grid3<u32> {
    let mut g = Grid3::filled(dims, 0u32);
    for z in 0..dims[2] {
        for y in 0..dims[1] {
            for x in 0..dims[0] {
                set(&mut g, x, y, z, 1 + ((x + y + z) % 2) as u32);
            }
        }
    }
    g
}

/// Balls of labels 3, 2, 1 (radii `r`, innermost first) centred in an n³ box of background;
/// with `split`, the outer shell's half at x ≥ n/2 is label 4 (triple lines where 1|4 meets 2
/// and the outside).
pub fn nested_balls(n: usize, r: [f64; 3], split: bool) -> Grid3<u32> {
    let c = (n as f64 - 1.0) / 2.0;
    let mut g = Grid3::filled([n, n, n], 0u32);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let d = ((x as f64 - c).powi(2) + (y as f64 - c).powi(2) + (z as f64 - c).powi(2)).sqrt();
                let l = if d < r[0] {
                    3
                } else if d < r[1] {
                    2
                } else if d < r[2] {
                    if split && x >= n / 2 { 4 } else { 1 }
                } else {
                    0
                };
                set(&mut g, x, y, z, l);
            }
        }
    }
    g
}

/// A small deterministic generator for random label volumes (labels 0..labels).
pub fn random_volume(seed: u64, dims: [usize; 3], labels: u32) -> Grid3<u32> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut g = Grid3::filled(dims, 0u32);
    for v in &mut g.data {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        *v = ((s >> 33) % u64::from(labels)) as u32;
    }
    g
}

/// Every material's boundary and the outer boundary are closed and bound exactly their tets
/// (divergence theorem).
pub fn assert_closed_surfaces(conf: &ConformityReport, name: &str) {
    for s in conf.materials.iter().chain([&conf.outer]) {
        assert_eq!(s.boundary_edges, 0, "{name}: surface {:?} open", s.label);
        let rel = (s.enclosed_volume - s.tet_volume).abs() / s.tet_volume;
        assert!(
            rel < 1e-9,
            "{name}: surface {:?} encloses {} but tets hold {}",
            s.label,
            s.enclosed_volume,
            s.tet_volume
        );
    }
}
