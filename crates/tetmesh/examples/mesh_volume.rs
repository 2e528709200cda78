//! Dual contouring + quality improvement of a labelled volume, with the figures before and after.
//!
//! `cargo run --release -p tetmesh --example mesh_volume [LABELS.nii.gz [OUT.vtk]]` — without a
//! path it meshes the generated nested phantom (64³, three nested materials).

use geometry::Grid3;
use tetmesh::{DcParams, ImproveParams, check_conformity, dual_contour, improve, mesh_metrics, voxel_volumes};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let labels: Grid3<u32> = match args.first() {
        Some(path) => {
            let v = geometry::io::read_volume(std::path::Path::new(path))?;
            v.grid.map(|&x| x.round().max(0.0) as u32)
        }
        None => geometry::generate::nested_phantom(7).0.grid.map(|&x| x.round() as u32),
    };
    let out = dual_contour(&labels, &DcParams::default())?;
    let before = mesh_metrics(&out.mesh, &labels);
    let mut mesh = out.mesh;
    let mut targets = voxel_volumes(&labels);
    targets.remove(&0); // the background is not meshed
    let stats = improve(&mut mesh, &targets, &ImproveParams::default());
    let after = mesh_metrics(&mesh, &labels);
    let conf = check_conformity(&mesh);
    println!("{} tets, {} vertices, conforming {}", mesh.len(), mesh.positions.len(), conf.faces_match());
    for (label, (b, a)) in before.materials.iter().zip(&after.materials).map(|(b, a)| (b.label, (b, a))) {
        println!(
            "label {label}: volume {:+.3}% → {:+.4}% of its voxels, dihedral {:.1}–{:.1}° → {:.1}–{:.1}°",
            100.0 * b.relative_difference,
            100.0 * a.relative_difference,
            b.min_dihedral,
            b.max_dihedral,
            a.min_dihedral,
            a.max_dihedral
        );
    }
    println!(
        "improvement: {:.2} s, bad tets {} → {}",
        stats.seconds, stats.optimise.bad_before, stats.optimise_again.bad_after
    );
    if let Some(path) = args.get(1) {
        geometry::io::write_cell_mesh(std::path::Path::new(path), &mesh.into())?;
    }
    Ok(())
}
