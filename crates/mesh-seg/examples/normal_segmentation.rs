//! Segments a closed surface into six direction clusters with CVT and HBECVT.
//!
//! `cargo run --release -p mesh-seg --example normal_segmentation -- [MESH.off|.obj|.ply] [λ]`
//! (default: a generated sphere). Prints per method the iterations, energies, triangles per
//! direction and the time.

use std::time::Instant;

use mesh_seg::{DIRECTION_NAMES, Method, NormalSegParams, segment_normals};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mesh = match args.get(1) {
        Some(path) => geometry::io::read_mesh(std::path::Path::new(path))?,
        None => geometry::generate::icosphere(4),
    };
    let lambda: f64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(0.1);
    println!("{} triangles", mesh.num_faces());
    for method in [Method::Cvt, Method::Hbecvt] {
        let t = Instant::now();
        let seg = segment_normals(&mesh, &NormalSegParams { method, lambda, ..Default::default() })?;
        let mut count = [0usize; 6];
        seg.labels.iter().for_each(|&l| count[l as usize] += 1);
        println!(
            "{method:?}: iterations {:?}, final energy {:.4}, opposite contacts {}, {:.3} s",
            seg.iterations,
            seg.hbecvt_energy.last().or(seg.cvt_energy.last()).copied().unwrap_or(f64::NAN),
            seg.opposite_contacts,
            t.elapsed().as_secs_f64()
        );
        let per: Vec<String> = DIRECTION_NAMES.iter().zip(count).map(|(d, c)| format!("{d} {c}")).collect();
        println!("  triangles per direction: {}", per.join(", "));
    }
    Ok(())
}
