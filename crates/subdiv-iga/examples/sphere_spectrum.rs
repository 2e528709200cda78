//! The Laplace–Beltrami spectrum of the unit sphere: Loop-subdivision IGA (fitted limit
//! surface) against the cotangent Laplacian at the same unknowns, over icosphere levels.
//!
//! `cargo run --release -p subdiv-iga --example sphere_spectrum -- [MAX_LEVEL]` (default 4)
//! prints, per level, the largest relative error of eigenvalues 2–16 against l(l+1)
//! (multiplicities 3, 5, 7) for both, and their ratio — the table of `docs/eigen.md`.

use subdiv_iga::sparse_eigen::EigenParams;
use subdiv_iga::spectrum::{Operator, SpectrumParams, spectrum};

/// Largest relative error of eigenvalues 1..16 against the sphere's l(l+1).
fn sphere_error(values: &[f64]) -> f64 {
    (1..16)
        .map(|j| {
            let l = (j as f64).sqrt().floor();
            let want = l * (l + 1.0);
            (values[j] - want).abs() / want
        })
        .fold(0.0, f64::max)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let max: u32 = std::env::args().nth(1).map(|s| s.parse()).transpose()?.unwrap_or(4);
    println!("level  dofs   Loop-IGA    cotan       cotan/IGA  (largest relative error of λ2–λ16)");
    for level in 1..=max {
        let mesh = geometry::generate::icosphere(level);
        let eigen = EigenParams { modes: 16, ..Default::default() };
        let iga = spectrum(&mesh, &SpectrumParams { eigen, ..Default::default() })?;
        let cot = spectrum(&mesh, &SpectrumParams { operator: Operator::Cotan, eigen, ..Default::default() })?;
        let (ei, ec) = (sphere_error(&iga.eigenvalues), sphere_error(&cot.eigenvalues));
        println!("{level:5}  {:5}  {ei:.3e}   {ec:.3e}   {:8.1}", iga.dofs, ec / ei);
    }
    Ok(())
}
