//! Eigen-space segmentation, L2 against L∞: the SLO modes 1–4 of a closed surface (a file, or a
//! generated torus), six clusters, η 0.01, ω 3 (the thesis' Teddy settings).
//!
//! `cargo run --release -p mesh-seg --example segment_in_modes -- [MESH.off]`

use cvt_core::Metric;
use mesh_seg::{EigenSegParams, segment_eigen};
use subdiv_iga::assemble::SloWeight;
use subdiv_iga::sparse_eigen::EigenParams;
use subdiv_iga::spectrum::{Operator, SpectrumParams, spectrum};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mesh = match std::env::args().nth(1) {
        Some(path) => geometry::io::read_mesh(std::path::Path::new(&path))?,
        None => geometry::generate::torus(2.0, 0.7, 48, 24),
    };
    let s = spectrum(
        &mesh,
        &SpectrumParams {
            operator: Operator::Slo(SloWeight::One { epsilon_rel: 0.1 }),
            eigen: EigenParams { modes: 5, ..Default::default() },
            ..Default::default()
        },
    )?;
    println!("SLO eigenvalues 1–4: {:?} (certified {})", &s.eigenvalues[1..], s.certified);
    let modes = s.at_vertices[1..5].to_vec();
    for metric in [Metric::L2, Metric::LInf] {
        let p = EigenSegParams { clusters: 6, eta: 0.01, omega: 3, metric, ..Default::default() };
        let seg = segment_eigen(&mesh, &modes, &p)?;
        println!(
            "{metric:?}: {} iterations, clusters {:?}, {} regions, {} feature edges in {} lines, boundary bending {:.2}° (mesh {:.2}°)",
            seg.iterations,
            seg.cluster_sizes,
            seg.regions,
            seg.feature_edges,
            seg.feature_lines,
            seg.boundary_bending_deg,
            seg.mesh_bending_deg
        );
    }
    Ok(())
}
