//! Isogeometric eigenfunctions (the subdivision issue's target: assembly + 6 eigenpairs of a
//! ~15k-vertex mesh under 10 s on 2 cores; the thesis took 93–123 s). Real meshes either side
//! of 15k vertices: the fsaverage5 pial surface (10 242) and the armadillo (26 002, whose faces
//! with two extraordinary vertices take the refine-and-project path).
//! - `baseline_cotan6_pial`: the cotangent Laplacian with lumped mass and its 6 smallest eigenpairs —
//!   the baseline the figures are read against;
//! - `lbo6_pial`, `slo6_pial`: fitted limit surface, assembly of C and M^L (M^S with Φ = 1)
//!   and 6 certified eigenpairs;
//! - `assemble_armadillo`: the fit and the assembly alone;
//! - `lbo6_armadillo`: the whole job on 26k vertices.
//!
//! Group `eigen_cvt`: eigen-space segmentation of the low-resolution bunny (1 839 vertices) in
//! its SLO modes 1–4, six clusters, η 0.1, ω 2 — `baseline_l2` (the closed-form update (5.7))
//! and `linf` (Powell's method on (6.15) per cluster and iteration).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use cvt_core::Metric;
use mesh_seg::{EigenSegParams, segment_eigen};
use subdiv_iga::assemble::{AssemblyParams, SloWeight, assemble_any};
use subdiv_iga::sparse_eigen::EigenParams;
use subdiv_iga::spectrum::{Operator, SpectrumParams, spectrum};

fn fixtures() -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")))
}

fn bench(c: &mut Criterion) {
    let read = |name: &str| geometry::io::read_mesh(&fixtures().join(name));
    let (Ok(pial), Ok(armadillo)) =
        (read("meshes/organic/fsaverage5_pial_left.off"), read("meshes/organic/armadillo.off"))
    else {
        eprintln!("skipping the eigen benches: fixtures not found");
        return;
    };
    let mut g = c.benchmark_group("eigen");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    let run = |mesh: &geometry::TriMesh, operator| {
        spectrum(mesh, &SpectrumParams { operator, ..Default::default() }).map(|s| s.eigenvalues[5])
    };
    g.bench_function("baseline_cotan6_pial", |b| b.iter(|| black_box(run(&pial, Operator::Cotan))));
    g.bench_function("lbo6_pial", |b| b.iter(|| black_box(run(&pial, Operator::Lbo))));
    let slo = Operator::Slo(SloWeight::One { epsilon_rel: 0.1 });
    g.bench_function("slo6_pial", |b| b.iter(|| black_box(run(&pial, slo))));
    g.bench_function("assemble_armadillo", |b| {
        b.iter(|| {
            let fitted = subdiv_iga::fit::fit_limit(&armadillo);
            black_box(fitted.and_then(|f| assemble_any(&f, &AssemblyParams::default())).map(|o| o.area))
        })
    });
    g.bench_function("lbo6_armadillo", |b| b.iter(|| black_box(run(&armadillo, Operator::Lbo))));
    g.finish();
    let Ok(bunny) = read("meshes/organic/bunny_npm_lowres.off") else { return };
    let modes = spectrum(
        &bunny,
        &SpectrumParams { operator: slo, eigen: EigenParams { modes: 5, ..Default::default() }, ..Default::default() },
    )
    .map(|s| s.at_vertices[1..5].to_vec());
    let Ok(modes) = modes else { return };
    let mut g = c.benchmark_group("eigen_cvt");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    for (name, metric) in [("baseline_l2", Metric::L2), ("linf", Metric::LInf)] {
        let p = EigenSegParams { metric, ..Default::default() };
        g.bench_function(name, |b| b.iter(|| black_box(segment_eigen(&bunny, &modes, &p).map(|s| s.iterations))));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
