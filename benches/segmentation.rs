//! HEWCVT (both readings of (3.8)) / EWCVT / k-means on a 181×217 MRI slice and on a 197×233×189 phantom volume.
//! `*_iteration` groups time one iteration (assignment, measure, update), measured inside each
//! run; `baseline_kmeans` is the ratio baseline: Lloyd iterations on the same features, so
//! `ratio` reads as "cost per iteration relative to k-means". `*_full` groups time complete
//! runs.

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use cvt_core::{CvtParams, HarmonicSum, Init, Model, Neighbourhood, Observer, Points, Silent, StencilShape, run};

fn fixtures() -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")))
}

fn load(rel: &str) -> Option<(Vec<f64>, [usize; 3])> {
    let p = fixtures().join(rel);
    if geometry::io::is_volume_path(&p) {
        let v = geometry::io::read_volume(&p).ok()?;
        Some((image_seg::features::scalar_features(&v.grid.data).ok()?, v.grid.dims))
    } else {
        let r = geometry::io::read_image(&p).ok()?;
        let d = r.channels[0].dims;
        Some((image_seg::features::scalar_features(&r.channels[0].data).ok()?, [d[0], d[1], 1]))
    }
}

fn params(model: Model, iterations: usize) -> CvtParams {
    CvtParams {
        clusters: 4,
        model,
        lambda: 0.005,
        init: Init::Given(vec![0.05, 0.3, 0.55, 0.8]),
        // fixed iteration count: no early stop, so every variant does the same work
        epsilon: 1e-300,
        max_iterations: iterations,
        ..Default::default()
    }
}

/// Records when each iteration ends (the engine calls it after every update).
#[derive(Default)]
struct Clock(Mutex<Vec<Instant>>);

impl Observer for Clock {
    fn iteration(&self, _t: usize, _energy: f64, _changes: usize) {
        self.0.lock().expect("clock").push(Instant::now());
    }
}

/// Mean time of one iteration of `reps` runs: from the end of the first iteration to the end of
/// the last, divided by the iterations between, so the one-off costs (initial labels, edge
/// counts, colouring) are not in it and no difference of two noisy timings is taken.
fn per_iteration(reps: u64, pts: &Points, nb: &Neighbourhood, p: &CvtParams) -> Duration {
    let mut total = Duration::ZERO;
    for _ in 0..reps {
        let clock = Clock::default();
        black_box(run(pts, nb, p, &clock).expect("runs"));
        let t = clock.0.into_inner().expect("clock");
        assert!(t.len() >= 2, "a run stopped after {} iteration(s): nothing to time", t.len());
        total += (t[t.len() - 1] - t[0]) / (t.len() - 1) as u32;
    }
    total
}

fn bench_case(
    c: &mut Criterion,
    group: &str,
    rel: &str,
    shape: StencilShape,
    omega: usize,
    iterations: usize,
    samples: usize,
) {
    let Some((f, dims)) = load(rel) else {
        eprintln!("skipped {group}: {rel} not found under the shared fixtures");
        return;
    };
    let pts = Points::new(&f, 1).expect("finite features");
    let nb = Neighbourhood::grid(dims, shape, omega).expect("stencil");
    let mut g = c.benchmark_group(group);
    g.sample_size(samples);
    g.bench_function("baseline_kmeans", |b| {
        b.iter_custom(|reps| per_iteration(reps, &pts, &Neighbourhood::None, &params(Model::Classic, iterations)))
    });
    for (name, model, sum) in [
        ("ewcvt", Model::EdgeWeighted, HarmonicSum::All),
        ("hewcvt", Model::Harmonic, HarmonicSum::All),
        ("hewcvt_cluster", Model::Harmonic, HarmonicSum::Cluster),
    ] {
        let p = CvtParams { harmonic_sum: sum, ..params(model, iterations) };
        g.bench_function(name, |b| b.iter_custom(|reps| per_iteration(reps, &pts, &nb, &p)));
    }
    g.finish();
    // After timing, the result must still be a segmentation: every label used.
    let out = run(&pts, &nb, &params(Model::Harmonic, iterations), &Silent).expect("runs");
    let mut used = [false; 4];
    out.labels.iter().for_each(|&l| used[l as usize] = true);
    assert!(used.iter().all(|&u| u), "{group}: a cluster vanished");
}

/// Complete segmentations as a user runs them: k-means++ seeds, warm start, ε = 1e-4.
fn full_runs(c: &mut Criterion, group: &str, rel: &str, shape: StencilShape, omega: usize, samples: usize) {
    let Some((f, dims)) = load(rel) else {
        eprintln!("skipped {group}: {rel} not found under the shared fixtures");
        return;
    };
    let pts = Points::new(&f, 1).expect("finite features");
    let nb = Neighbourhood::grid(dims, shape, omega).expect("stencil");
    let full = |model, harmonic_sum| CvtParams {
        clusters: 4,
        model,
        harmonic_sum,
        lambda: 0.005,
        init: Init::KMeansPlusPlus { seed: 0 },
        warm_start: true,
        ..Default::default()
    };
    let mut g = c.benchmark_group(group);
    g.sample_size(samples);
    g.bench_function("baseline_kmeans_full", |b| {
        b.iter(|| {
            black_box(
                run(&pts, &Neighbourhood::None, &full(Model::Classic, HarmonicSum::All), &Silent).map(|o| o.iterations),
            )
        })
    });
    let variants = [
        ("ewcvt_full", Model::EdgeWeighted, HarmonicSum::All),
        ("hewcvt_full", Model::Harmonic, HarmonicSum::All),
        ("hewcvt_cluster_full", Model::Harmonic, HarmonicSum::Cluster),
    ];
    for (name, model, sum) in variants {
        g.bench_function(name, |b| {
            b.iter(|| black_box(run(&pts, &nb, &full(model, sum), &Silent).map(|o| o.iterations)))
        });
    }
    g.finish();
    for sum in [HarmonicSum::All, HarmonicSum::Cluster] {
        let out = run(&pts, &nb, &full(Model::Harmonic, sum), &Silent).expect("runs");
        assert!(out.converged, "{group}: HEWCVT ({sum:?}) did not converge in {} iterations", out.iterations);
    }
}

fn slice(c: &mut Criterion) {
    bench_case(c, "seg_slice_181x217_iteration", "images/mri/brainweb_t1_slice.png", StencilShape::Disk, 4, 10, 20);
    full_runs(c, "seg_slice_181x217_full", "images/mri/brainweb_t1_slice.png", StencilShape::Disk, 2, 20);
}

fn volume(c: &mut Criterion) {
    bench_case(
        c,
        "seg_volume_197x233x189_iteration",
        "mri/mni_phantom_n5_inu40.nii.gz",
        StencilShape::Sphere,
        2,
        10,
        10,
    );
    full_runs(c, "seg_volume_197x233x189_full", "mri/mni_phantom_n5_inu40.nii.gz", StencilShape::Sphere, 1, 10);
}

criterion_group!(benches, slice, volume);
criterion_main!(benches);
