//! Polycube segmentation of a closed genus-0 surface with CVT and HBECVT.
//!
//! `cargo run --release -p polycube --example polycube_segmentation -- [MESH] [λ] [NOISE]`
//! (default: a generated sphere, λ = 0.1). Prints charts, corners, repairs and failing
//! constraints, the map's quality and its inverse's round trip; with NOISE (a fraction of the mean edge length) also for a copy with seeded
//! Gaussian noise along the vertex normals.

use std::time::Instant;

use mesh_seg::{Method, NormalSegParams};
use polycube::{PolycubeParams, polycube_segmentation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let mesh = match args.get(1) {
        Some(path) => geometry::io::read_mesh(std::path::Path::new(path))?,
        None => geometry::generate::icosphere(4),
    };
    let lambda: f64 = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(0.1);
    let noise: Option<f64> = args.get(3).map(|s| s.parse()).transpose()?;
    let mut meshes = vec![("clean", mesh.clone())];
    if let Some(f) = noise {
        let mut noisy = mesh;
        geometry::generate::add_normal_noise(&mut noisy, f, 1);
        meshes.push(("noisy", noisy));
    }
    for (what, mesh) in &meshes {
        println!("{what}:");
        for method in [Method::Cvt, Method::Hbecvt] {
            let t = Instant::now();
            let p = PolycubeParams {
                segmentation: NormalSegParams { method, lambda, ..Default::default() },
                ..Default::default()
            };
            let out = polycube_segmentation(mesh, &p)?;
            println!(
                "{method:?}: {} charts, {} corners, {} merges, {} corner repairs, valid {}, {:.3} s",
                out.charts,
                out.corners.len(),
                out.merges,
                out.corner_repairs,
                out.valid,
                t.elapsed().as_secs_f64()
            );
            if let Some(sp) = &out.structure_problem {
                println!("  structure: {sp:?}");
            }
            if let (Some(st), Some(m)) = (&out.structure, &out.mapping) {
                println!(
                    "  min edge {:.4} (δ {:.4}), flipped {}, degenerate {} (Tutte flipped {}, {} charts untangled), angle {:.3}/{:.3}/{:.1}, area {:.3}/{:.3}/{:.2}, CG {}",
                    st.min_edge_length,
                    st.delta,
                    m.flipped,
                    m.degenerate,
                    m.tutte_flipped,
                    m.untangled_charts,
                    m.angle.min,
                    m.angle.mean,
                    m.angle.max,
                    m.area.min,
                    m.area.mean,
                    m.area.max,
                    m.iterations
                );
            }
            if let Some(inv) = out.inverse_map(mesh) {
                // The hex mesher's query: a polycube point back to the surface.
                let (queries, misses, worst) = inv.round_trip(4);
                println!("  inverse map: {queries} round trips, {misses} missed, worst {worst:.2e}");
            }
            for v in out.violations.iter().take(5) {
                println!("  {v:?}");
            }
            if out.violations.len() > 5 {
                println!("  … {} violations in all", out.violations.len());
            }
        }
    }
    Ok(())
}
