//! Where the pinches left by [`tetmesh::make_manifold`] are: on the outer boundary or inside.
//!
//! `cargo run --release -p tetmesh --example pinch_report LABELS.nii.gz`

use tetmesh::{DcParams, check_conformity, dual_contour, make_manifold};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).ok_or("usage: pinch_report LABELS")?;
    let v = geometry::io::read_volume(std::path::Path::new(&path))?;
    let labels = v.grid.map(|&x| x.round().max(0.0) as u32);
    let mut mesh = dual_contour(&labels, &DcParams::default())?.mesh;
    let stats = make_manifold(&mut mesh, 30);
    println!("{stats:?}");
    let stars = tetmesh::faces::vertex_stars(&mesh);
    let faces = tetmesh::faces::classify_faces(&mesh, &stars);
    let mut on_boundary = vec![false; mesh.positions.len()];
    for f in faces.surface.iter().filter(|f| f.outer == tetmesh::faces::OUTSIDE) {
        for &v in &f.v {
            on_boundary[v as usize] = true;
        }
    }
    // non-manifold vertices of each material surface: more than one fan of its faces
    let conf = check_conformity(&mesh);
    for s in &conf.materials {
        println!("label {:?}: nonmanifold edges {} vertices {}", s.label, s.nonmanifold_edges, s.nonmanifold_vertices);
    }
    // per vertex: labels in the star, whether on the outer boundary, for the pinched ones
    let mut per_label: std::collections::BTreeMap<i32, Vec<[u32; 3]>> = Default::default();
    for f in &faces.surface {
        per_label.entry(f.inner).or_default().push(f.v);
        if f.outer != tetmesh::faces::OUTSIDE {
            per_label.entry(f.outer).or_default().push([f.v[0], f.v[2], f.v[1]]);
        }
    }
    let (mut boundary, mut inside) = (0, 0);
    for (l, tris) in &per_label {
        let surf = geometry::TriMesh::new(mesh.positions.clone(), tris.clone());
        let topo = geometry::Topology::new(&surf)?;
        for &v in &topo.nonmanifold_vertices {
            let labs: std::collections::BTreeSet<i32> =
                stars.row(v as usize).iter().map(|&t| mesh.labels[t as usize]).collect();
            if on_boundary[v as usize] {
                boundary += 1;
            } else {
                inside += 1;
            }
            if boundary + inside <= 12 {
                println!(
                    "label {l}: vertex {v} boundary {} star labels {labs:?} star {}",
                    on_boundary[v as usize],
                    stars.row(v as usize).len()
                );
            }
        }
    }
    println!("pinched vertices on the outer boundary {boundary}, inside {inside}");
    Ok(())
}
