//! `cargo xtask fixtures`: deterministic generated inputs in `fixtures/generated/`.

use std::path::Path;

use anyhow::{Context, Result};
use geometry::generate::{icosphere, nested_phantom, noisy_cube, torus, two_class_image, voxel_surface};
use geometry::io;
use geometry::{Grid2, Grid3, TriMesh};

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
    mesh("noisy_cube.off", &noisy_cube(SEED))?;
    // An open surface (a sphere with one triangle missing): polycube construction must refuse it.
    let mut open = icosphere(2);
    open.triangles.pop();
    mesh("open_sphere.off", &open)?;
    // A closed sphere with one vertex no face uses, and one with a fin (an edge of three faces):
    // the eigensolver must refuse both by name.
    let mut isolated = icosphere(1);
    isolated.positions.push([2.0, 2.0, 2.0]);
    mesh("isolated_vertex.off", &isolated)?;
    let mut fin = icosphere(1);
    let [a, b, _] = fin.triangles[0];
    fin.positions.push([1.5, 1.5, 1.5]);
    fin.triangles.push([a, b, fin.positions.len() as u32 - 1]);
    mesh("nonmanifold_fin.off", &fin)?;
    // The thesis' L-shape (Fig. 6.9: 538 vertices; this one 506): eigen-space segmentation, L2
    // against L∞.
    mesh("l_shape.off", &geometry::generate::l_shape(12, 6, 1.0 / 6.0))?;
    let (img, truth) = two_class_image(SEED + 1);
    io::image::write_png_gray8(&dir.join("two_class_noisy.png"), &img)?;
    io::image::write_png_gray8(&dir.join("two_class_truth.png"), &truth)?;
    let (labels, intensity) = nested_phantom(SEED + 2);
    io::write_volume(&dir.join("phantom64_labels.nii.gz"), &labels)?;
    io::write_volume(&dir.join("phantom64_t1.nii.gz"), &intensity)?;
    // A float volume with one NaN voxel: segmentation must refuse it by name.
    let mut nan = Grid3::filled([4, 4, 4], 0.5f64);
    nan.data[21] = f64::NAN;
    io::write_volume(&dir.join("nan_volume.nii.gz"), &io::Volume { grid: nan, scalar: io::ScalarType::F32 })?;
    // Label volumes that the mesher must refuse by name.
    let all_background = Grid3::filled([8, 8, 8], 0.0f64);
    io::write_volume(
        &dir.join("all_background.nii.gz"),
        &io::Volume { grid: all_background, scalar: io::ScalarType::U8 },
    )?;
    let single = Grid3::filled([8, 8, 8], 1.0f64);
    io::write_volume(&dir.join("single_label.nii.gz"), &io::Volume { grid: single, scalar: io::ScalarType::U8 })?;
    let mut big = Grid3::filled([8, 8, 8], 0.0f64);
    big.data[100] = 300.0;
    big.data[101] = 1.0;
    io::write_volume(&dir.join("label_300.nii.gz"), &io::Volume { grid: big, scalar: io::ScalarType::U16 })?;
    // Superpixel inputs of unusual shape: one pixel, and RGBA (alpha must be dropped, not
    // misread as a fourth colour).
    io::image::write_png_rgb8(
        &dir.join("one_pixel.png"),
        &Grid2 { dims: [1, 1], spacing: [1.0; 2], origin: [0.0; 2], data: vec![[200, 40, 40]] },
    )?;
    let rgba = image::RgbaImage::from_fn(64, 48, |x, y| {
        image::Rgba([(x * 4) as u8, (y * 5) as u8, if x > 32 { 200 } else { 30 }, (x + y) as u8])
    });
    rgba.save(dir.join("rgba_gradient.png")).context("writing rgba_gradient.png")?;
    for p in &written {
        println!("wrote {}", p.display());
    }
    for f in [
        "two_class_noisy.png",
        "two_class_truth.png",
        "phantom64_labels.nii.gz",
        "phantom64_t1.nii.gz",
        "nan_volume.nii.gz",
        "one_pixel.png",
        "rgba_gradient.png",
    ] {
        println!("wrote {}", dir.join(f).display());
    }
    Ok(())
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
