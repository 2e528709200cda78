//! Surface smoothing (the geometric-flow issue's target: one GHO flow step on a 100k-triangle
//! mesh ≤ 1 s on 2 cores). The mesh is the generated torus (R 2, r 0.7, 250 × 200 vertices:
//! exactly 100 000 triangles, every patch regular) with normal noise of 0.2 × the mean edge.
//! - `baseline_taubin_pair_torus100k`: one λ|μ pair — the figure the step is read against;
//! - `baseline_mcf_step_torus100k`: one implicit cotangent MCF step (assembly + sparse LLᵀ);
//! - `gho_setup_torus100k`: the fit of the limit surface and the assembly plan (once per run);
//! - `gho_aniso_step_torus100k`: one accepted anisotropic step at the defaults — assembly of C,
//!   M^L and the rectified □ with the loads, the regularised surface χ reads (three CG solves
//!   and a second assembly), the weak mean curvature, the semi-implicit solve, the tangential
//!   term and the volume restore.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use geoflow::gho::{GhoParams, GhoRun};
use geoflow::mcf::{McfParams, mcf};
use geoflow::umbrella::{UmbrellaParams, taubin};

fn bench(c: &mut Criterion) {
    let mut torus = geometry::generate::torus(2.0, 0.7, 250, 200);
    geometry::generate::add_normal_noise(&mut torus, 0.2, 1);
    assert_eq!(torus.num_faces(), 100_000);
    let mut g = c.benchmark_group("geoflow_step");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    g.bench_function("baseline_taubin_pair_torus100k", |b| {
        let p = UmbrellaParams { steps: 1, ..Default::default() };
        b.iter(|| black_box(taubin(&torus, None, &p).expect("taubin")))
    });
    g.bench_function("baseline_mcf_step_torus100k", |b| {
        let p = McfParams { steps: 1, ..Default::default() };
        b.iter(|| black_box(mcf(&torus, None, &p).expect("mcf")))
    });
    let p = GhoParams { steps: 1_000_000, ..Default::default() };
    g.bench_function("gho_setup_torus100k", |b| {
        b.iter(|| black_box(GhoRun::new(&torus, None, true, &p).expect("setup")))
    });
    let mut run = GhoRun::new(&torus, None, true, &p).expect("setup");
    g.bench_function("gho_aniso_step_torus100k", |b| b.iter(|| run.step().expect("step")));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
