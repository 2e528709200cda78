//! Reads a surface (or generates an icosphere), prints its topology and the sizes of the
//! vertex-sharing triangle 1-rings the thesis' boundary terms count over.
//!
//! `cargo run --example inspect -p geometry -- [MESH]`

use geometry::info::surface_info;
use geometry::rings::face_rings;
use geometry::{Topology, generate, io};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mesh = match std::env::args().nth(1) {
        Some(path) => io::read_mesh(std::path::Path::new(&path))?,
        None => generate::icosphere(3),
    };
    let info = surface_info(&mesh)?;
    println!(
        "{} vertices, {} faces, χ = {}, genus {:?}, closed {}, manifold {}, oriented {}",
        info.vertices, info.faces, info.euler, info.genus, info.closed, info.manifold, info.oriented
    );
    let topo = Topology::new(&mesh)?;
    let rings = face_rings(&mesh, &topo, 1);
    let sizes: Vec<usize> = (0..rings.rows()).map(|f| rings.row_len(f)).collect();
    let (min, max) = (sizes.iter().min().copied().unwrap_or(0), sizes.iter().max().copied().unwrap_or(0));
    let mean = sizes.iter().sum::<usize>() as f64 / sizes.len().max(1) as f64;
    println!("vertex-sharing 1-ring of a triangle: {min}–{max} triangles, mean {mean:.2}");
    Ok(())
}
