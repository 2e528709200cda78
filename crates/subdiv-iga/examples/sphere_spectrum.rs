//! The Laplace–Beltrami spectrum of the unit sphere: Loop-subdivision IGA (fitted limit
//! surface) against the cotangent Laplacian at the same unknowns.
//!
//! `cargo run --release -p subdiv-iga --example sphere_spectrum -- [LEVEL]` (icosphere level,
//! default 2; dense solve, so LEVEL ≤ 3).

use subdiv_iga::assemble::{AssemblyParams, assemble};
use subdiv_iga::dense_eigen::generalised_eigen;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let level: u32 = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(2);
    if level > 3 {
        return Err("the dense solver here is for levels 0–3".into());
    }
    let mesh = geometry::generate::icosphere(level);
    let n = mesh.num_vertices();
    let fitted = subdiv_iga::fit::fit_limit(&mesh)?;
    let ops = if level == 0 {
        subdiv_iga::assemble::assemble_any(&fitted, &AssemblyParams::default())?
    } else {
        assemble(&fitted, &AssemblyParams::default())?
    };
    let (c, k) = ops.dense();
    let (iga, _) = generalised_eigen(&c, &k, n)?;
    let cot = subdiv_iga::cotan::cotan_laplacian(&mesh)?;
    let kc = cot.pattern.dense(&cot.stiffness);
    let cc = cot.pattern.dense(&cot.mass_values());
    let (cotan, _) = generalised_eigen(&cc, &kc, n)?;
    println!(
        "icosphere level {level}: {n} unknowns, limit-surface area {:.6} (4π = {:.6})",
        ops.area,
        4.0 * std::f64::consts::PI
    );
    println!("  j   l(l+1)   IGA          rel. error   cotan        rel. error");
    for j in 0..16.min(n) {
        // Eigenvalue j belongs to degree l = ⌊√j⌋ (multiplicity 2l + 1).
        let l = (j as f64).sqrt().floor();
        let want = l * (l + 1.0);
        let rel = |x: f64| if want > 0.0 { format!("{:.2e}", (x - want).abs() / want) } else { format!("{x:.1e}") };
        println!(
            "{j:3}   {want:6.1}   {:11.6}  {:>10}   {:11.6}  {:>10}",
            iga[j],
            rel(iga[j]),
            cotan[j],
            rel(cotan[j])
        );
    }
    Ok(())
}
