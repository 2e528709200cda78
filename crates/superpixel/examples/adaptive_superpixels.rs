//! Adaptive superpixels of an image (or of a generated one), next to SLIC at the same count.
//!
//! ```sh
//! cargo run --release -p superpixel --example adaptive_superpixels -- [IMAGE.jpg] [K]
//! ```
//! Writes `adaptive_overlay.png` and `slic_overlay.png` to the system's temp directory.

use superpixel::adaptive::{AdaptiveParams, superpixels};
use superpixel::{LabImage, SlicParams, render, slic};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let k: usize = args.get(1).map(|a| a.parse()).transpose()?.unwrap_or(300);
    let (img, rgb) = match args.first() {
        Some(path) => {
            let raster = geometry::io::read_image(std::path::Path::new(path))?;
            let img = LabImage::from_raster(&raster)?;
            let rgb = raster.channels[0].map(|_| [0u8; 3]);
            let rgb = geometry::Grid2 {
                data: (0..img.len())
                    .map(|i| {
                        [0, 1, 2].map(|c| {
                            raster.channels[c.min(raster.channels.len() - 1)].data[i].round().clamp(0.0, 255.0) as u8
                        })
                    })
                    .collect(),
                ..rgb
            };
            (img, rgb)
        }
        None => generated(),
    };
    let p = AdaptiveParams { count: Some(k), ..Default::default() };
    let a = superpixels(&img, &p, false)?;
    println!(
        "adaptive: {} superpixels from {} seeds (ε {:.2}), plane CVT {} iterations, local HEWCVT {} iterations, energy {:.1} → {:.1}",
        a.superpixels,
        a.seeds,
        a.epsilon.unwrap_or(f64::NAN),
        a.plane_iterations,
        a.iterations,
        a.energy[0],
        a.energy[a.energy.len() - 1]
    );
    let s = slic(&img, &SlicParams { count: k, ..Default::default() })?;
    println!("SLIC: {} superpixels, {} iterations", s.superpixels, s.iterations);
    let dir = std::env::temp_dir();
    geometry::io::image::write_png_rgb8(&dir.join("adaptive_overlay.png"), &render::boundary_overlay(&rgb, &a.labels))?;
    geometry::io::image::write_png_rgb8(&dir.join("slic_overlay.png"), &render::boundary_overlay(&rgb, &s.labels))?;
    println!("wrote {}/{{adaptive,slic}}_overlay.png", dir.display());
    Ok(())
}

/// A smooth left half and a detailed right half, 240×160.
fn generated() -> (LabImage, geometry::Grid2<[u8; 3]>) {
    let (w, h) = (240, 160);
    let rgb: Vec<[f64; 3]> = (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as f64, (i / w) as f64);
            if x < 120.0 {
                [0.3 + 0.2 * y / 160.0, 0.5, 0.6]
            } else {
                [0.5 + 0.4 * (x / 5.0).sin() * (y / 7.0).cos(), 0.3, 0.2 + 0.1 * (y / 20.0).sin()]
            }
        })
        .collect();
    let img = LabImage::from_srgb([w, h], &rgb).expect("finite");
    let grid = geometry::Grid2 {
        dims: [w, h],
        spacing: [1.0; 2],
        origin: [0.0; 2],
        data: rgb.iter().map(|c| c.map(|v| (v * 255.0).round() as u8)).collect(),
    };
    (img, grid)
}
