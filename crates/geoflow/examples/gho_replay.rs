//! Replays one GHO-aniso flow with held vertices, as the tet mesher runs it, and at a failure
//! describes the patch that failed. `cargo run --release -p geoflow --example gho_replay --
//! SURFACE.off HELD.fixed [T] [STEPS] [DT]` (the inputs `TETMESH_GHO_DUMP=DIR cvtmesh tetmesh
//! … --improve --smoother gho` writes; T = 1, 20 steps of 0.1 as the mesher does).

use geoflow::gho::{GhoParams, GhoRun};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let mesh = geometry::io::read_mesh(std::path::Path::new(&a[0]))?;
    let mut fixed = vec![false; mesh.num_vertices()];
    for line in std::fs::read_to_string(&a[1])?.lines() {
        fixed[line.trim().parse::<usize>()?] = true;
    }
    let arg = |i: usize, d: f64| a.get(i).map_or(Ok(d), |s| s.parse::<f64>());
    // The tet mesher's settings (tetmesh::smooth::SmoothParams::default().gho).
    let p = GhoParams {
        threshold: arg(2, 1.0)?,
        steps: arg(3, 20.0)? as usize,
        dt: arg(4, 0.1)?,
        weight: geoflow::weight::Weight::Thesis,
        placement: geoflow::weight::Placement::Outside,
        creases: None,
        chi_scale: 0.0,
        floor: 0.0,
        control_mesh: false,
        ..Default::default()
    };
    println!(
        "{} vertices, {} faces, {} held",
        mesh.num_vertices(),
        mesh.num_faces(),
        fixed.iter().filter(|&&f| f).count()
    );
    println!("held Jacobi spectral radius ≈ {:.4}", held_jacobi_radius(&mesh, &fixed)?);
    if std::env::var_os("RADIUS_ONLY").is_some() {
        return Ok(());
    }
    let t0 = std::time::Instant::now();
    let mut run = GhoRun::new(&mesh, Some(&fixed), true, &p)?;
    println!("setup {:.1}s", t0.elapsed().as_secs_f64());
    while !run.done() {
        if let Err(e) = run.step() {
            println!("error at t = {:.4}: {e}", run.time());
            let out = run.output();
            let topo = geometry::Topology::new(&out)?;
            let face = e.to_string().split("face ").nth(1).and_then(|s| s.split(' ').next()?.parse::<usize>().ok());
            if let Some(f) = face.filter(|&f| f < out.num_faces()) {
                for &v in &out.triangles[f] {
                    let ring = topo.vertex_vertices.row(v as usize);
                    let held = ring.iter().filter(|&&w| fixed[w as usize]).count();
                    println!(
                        "  vertex {v}: held {} valence {} ({held} of the ring held) at {:?}",
                        fixed[v as usize],
                        ring.len(),
                        out.positions[v as usize]
                    );
                }
                let q = geoflow::metrics::min_angle_deg(out.corners(f));
                println!("  face {f}: smallest angle {q:.2}° now (if the face is the coarse mesh's)");
            }
            if let Some(f) = face.filter(|&f| f >= out.num_faces()) {
                println!("  face {f} is on the refined connectivity ({} coarse faces)", out.num_faces());
            }
            break;
        }
    }
    println!("t = {:.4}, {:?} ({:.1}s)", run.time(), run.stats(), t0.elapsed().as_secs_f64());
    Ok(())
}

/// Power iteration on the Jacobi matrix of the limit stencil restricted to the held vertices
/// (the flow's `hold` corrects their control points by Jacobi passes): above 1 it diverges.
fn held_jacobi_radius(mesh: &geometry::TriMesh, fixed: &[bool]) -> Result<f64, Box<dyn std::error::Error>> {
    let topo = geometry::Topology::new(mesh)?;
    let n = mesh.num_vertices();
    let mut e: Vec<f64> = (0..n).map(|v| if fixed[v] { 1.0 + (v % 7) as f64 * 0.1 } else { 0.0 }).collect();
    let mut rho = 0.0;
    for _ in 0..2000 {
        let next: Vec<f64> = (0..n)
            .map(|v| {
                if !fixed[v] {
                    return 0.0;
                }
                let ring = topo.vertex_vertices.row(v);
                let chi = subdiv_iga::subdivide::limit_weight(ring.len());
                let off: f64 = ring.iter().filter(|&&w| fixed[w as usize]).map(|&w| chi * e[w as usize]).sum();
                -off / (1.0 - ring.len() as f64 * chi)
            })
            .collect();
        let (a, b) = (norm2(&next), norm2(&e));
        rho = a / b;
        e = next.iter().map(|x| x / a).collect();
    }
    Ok(rho)
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}
