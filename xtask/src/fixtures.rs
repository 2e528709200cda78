//! `cargo xtask fixtures`: deterministic generated inputs in `fixtures/generated/`.

use std::path::Path;

use anyhow::{Context, Result};
use geometry::generate::{box_mesh, icosphere, torus, voxel_surface};
use geometry::io::{self, ScalarType, Volume};
use geometry::{Grid2, Grid3, TriMesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed of every generated fixture: the same bytes on every machine.
const SEED: u64 = 20261212;

pub fn run(root: &Path) -> Result<()> {
    let dir = root.join("fixtures/generated");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut written = Vec::new();
    let mut mesh = |name: &str, m: &TriMesh| -> Result<()> {
        let p = dir.join(name);
        io::write_mesh(&p, m).with_context(|| format!("writing {}", p.display()))?;
        written.push(p);
        Ok(())
    };
    for level in 0..=5 {
        mesh(&format!("icosphere{level}.off"), &icosphere(level))?;
    }
    mesh("torus.off", &torus(2.0, 0.6, 64, 32))?;
    mesh("two_torus.off", &two_torus())?;
    mesh("noisy_cube.off", &noisy_cube())?;
    let (img, truth) = noisy_two_class_image();
    io::image::write_png_gray8(&dir.join("two_class_noisy.png"), &img)?;
    io::image::write_png_gray8(&dir.join("two_class_truth.png"), &truth)?;
    let (labels, intensity) = nested_phantom();
    io::write_volume(&dir.join("phantom64_labels.nii.gz"), &labels)?;
    io::write_volume(&dir.join("phantom64_t1.nii.gz"), &intensity)?;
    for p in &written {
        println!("wrote {}", p.display());
    }
    for f in ["two_class_noisy.png", "two_class_truth.png", "phantom64_labels.nii.gz", "phantom64_t1.nii.gz"] {
        println!("wrote {}", dir.join(f).display());
    }
    Ok(())
}

/// A standard normal sample (Box–Muller), so the fixture depends only on the seed.
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Genus 2: the surface of a 5×3×1 voxel slab with two voxels removed, each voxel 0.4 wide.
fn two_torus() -> TriMesh {
    let mut g = Grid3::filled([5, 3, 1], true);
    g.spacing = [0.4; 3];
    for x in [1, 3] {
        let i = g.index(x, 1, 0);
        g.data[i] = false;
    }
    voxel_surface(&g)
}

/// A 2×2×2 cube, 16×16 squares per face, with seeded Gaussian noise along the vertex normals
/// of σ = 0.2 × the mean edge length: sharp edges for the smoothing and segmentation tests.
fn noisy_cube() -> TriMesh {
    let mut m = box_mesh([2.0, 2.0, 2.0], 16);
    let sigma = 0.2 * m.mean_edge_length();
    let normals = m.vertex_normals();
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    for (p, n) in m.positions.iter_mut().zip(normals) {
        let d = sigma * gauss(&mut rng);
        for k in 0..3 {
            p[k] += d * n[k];
        }
    }
    m
}

/// 256×256, the two-class experiment of thesis Fig. 3.2: a star-shaped region (r ≤ 70 + 25·cos 5θ
/// around the centre) of intensity 120 on a background of 60, additive Gaussian noise σ = 30,
/// rounded and clamped to 8 bits; and its 0/255 truth.
fn noisy_two_class_image() -> (Grid2<u8>, Grid2<u8>) {
    let n = 256;
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 1);
    let mut img = Grid2::filled([n, n], 0u8);
    let mut truth = Grid2::filled([n, n], 0u8);
    for y in 0..n {
        for x in 0..n {
            let (dx, dy) = (x as f64 - 127.5, y as f64 - 127.5);
            let fg = dx.hypot(dy) <= 70.0 + 25.0 * (5.0 * dy.atan2(dx)).cos();
            let mean = if fg { 120.0 } else { 60.0 };
            let v = (mean + 30.0 * gauss(&mut rng)).round().clamp(0.0, 255.0);
            let i = img.index(x, y);
            img.data[i] = v as u8;
            truth.data[i] = if fg { 255 } else { 0 };
        }
    }
    (img, truth)
}

/// 64³ voxels of 1 mm: three nested materials (1 outer ellipsoid shell, 2 a middle shell,
/// 3 an off-centre core) in background 0; and a T1-like intensity version with noise.
fn nested_phantom() -> (Volume, Volume) {
    let n = 64;
    let mut labels = Grid3::filled([n, n, n], 0.0f64);
    let mut t1 = Grid3::filled([n, n, n], 0.0f64);
    let mut rng = ChaCha8Rng::seed_from_u64(SEED + 2);
    let c = 31.5;
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let (dx, dy, dz) = (x as f64 - c, y as f64 - c, z as f64 - c);
                let r =
                    |a: f64, b: f64, cc: f64, ox: f64| ((dx - ox) / a).powi(2) + (dy / b).powi(2) + (dz / cc).powi(2);
                let l = if r(14.0, 11.0, 10.0, 4.0) <= 1.0 {
                    3
                } else if r(22.0, 18.0, 17.0, 1.0) <= 1.0 {
                    2
                } else if r(28.0, 25.0, 24.0, 0.0) <= 1.0 {
                    1
                } else {
                    0
                };
                let i = labels.index(x, y, z);
                labels.data[i] = l as f64;
                let mean = [0.0, 64.0, 140.0, 217.0][l];
                t1.data[i] = (mean + 12.0 * gauss(&mut rng)).round().clamp(0.0, 255.0);
            }
        }
    }
    (Volume { grid: labels, scalar: ScalarType::U8 }, Volume { grid: t1, scalar: ScalarType::U8 })
}
