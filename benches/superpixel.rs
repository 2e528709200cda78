//! Superpixels on BSDS500 image 14037 (481×321) and its five human segmentations.
//! - `superpixels_slic`: SLIC at K = 400 (m = 10, 10 iterations) on the decoded Lab image,
//!   against `baseline_decode` (JPEG decode + sRGB→Lab, which every timing here excludes and
//!   the whole command adds).
//! - `superpixels_adaptive`: each stage of the adaptive method at K = 400 and the whole
//!   pipeline (adaptive and uniform), against `baseline_slic_k400` measured in the same run.
//! - `superpixels_metrics`: `evaluate_many` against the five truths, against
//!   `baseline_label_scan` (one pass over the labels counting label changes to the right and
//!   below, the least any boundary metric must do).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use superpixel::adaptive::{AdaptiveParams, Mode, superpixels};
use superpixel::density::{DensityParams, density};
use superpixel::local_hewcvt::{LocalParams, local_hewcvt};
use superpixel::physical_cvt::{LloydParams, plane_cvt};
use superpixel::quadtree::{QuadtreeParams, for_count};
use superpixel::{LabImage, SlicParams, evaluate_many, slic};

fn fixtures() -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")))
}

fn decode(path: &std::path::Path) -> Option<LabImage> {
    LabImage::from_raster(&geometry::io::read_image(path).ok()?).ok()
}

fn change_edges(labels: &[u32], w: usize) -> usize {
    let mut n = 0;
    for (i, &l) in labels.iter().enumerate() {
        n += (i % w + 1 < w && labels[i + 1] != l) as usize + (i + w < labels.len() && labels[i + w] != l) as usize;
    }
    n
}

fn bench(c: &mut Criterion) {
    let dir = fixtures().join("images/bsds");
    let jpg = dir.join("14037.jpg");
    let Some(img) = decode(&jpg) else {
        eprintln!("skipped superpixel benches: {} not found", jpg.display());
        return;
    };
    let truths: Option<Vec<Vec<u32>>> = (0..5)
        .map(|k| {
            let r = geometry::io::read_image(&dir.join(format!("14037-gt{k}.png"))).ok()?;
            Some(r.channels[0].data.iter().map(|&v| v as u32).collect())
        })
        .collect();
    let p = SlicParams { count: 400, ..Default::default() };

    let mut g = c.benchmark_group("superpixels_slic");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    g.bench_function("baseline_decode", |b| b.iter(|| black_box(decode(&jpg).map(|i| i.len()))));
    g.bench_function("slic_k400", |b| b.iter(|| black_box(slic(&img, &p).map(|o| o.superpixels))));
    g.finish();
    // After timing, the result must still be a SLIC partition near K.
    let out = slic(&img, &p).expect("SLIC runs");
    assert!(out.superpixels.abs_diff(400) <= 40, "{} superpixels for K = 400", out.superpixels);
    assert!(out.labels.iter().all(|&l| (l as usize) < out.superpixels));

    adaptive_stages(c, &img, &p);

    let Some(truths) = truths else {
        eprintln!("skipped superpixel_metrics: the 14037 truths were not found");
        return;
    };
    let mut g = c.benchmark_group("superpixels_metrics");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    g.bench_function("baseline_label_scan", |b| b.iter(|| black_box(change_edges(&out.labels, img.dims[0]))));
    g.bench_function("evaluate_many_5truths", |b| {
        b.iter(|| black_box(evaluate_many(&out.labels, &truths, img.dims, 2).map(|m| m.0.asa)))
    });
    g.finish();
    let (m, per) = evaluate_many(&out.labels, &truths, img.dims, 2).expect("same sizes");
    assert_eq!(per.len(), 5);
    assert!(m.asa > 0.9 && m.asa <= 1.0 && m.br > 0.5, "{m:?}");
}

fn adaptive_stages(c: &mut Criterion, img: &LabImage, slic_p: &SlicParams) {
    let qp = QuadtreeParams::default();
    let (cells, _) = for_count(img, &qp, 400).expect("quadtree");
    let seeds: Vec<[f64; 2]> = cells.iter().map(|c| c.centre()).collect();
    let rho = density(img, &DensityParams::default()).expect("density");
    let lloyd = LloydParams::default();
    let plane = plane_cvt(img.dims, &rho, &seeds, &lloyd).expect("plane CVT");
    let local = LocalParams::default();
    let adaptive = AdaptiveParams { count: Some(400), ..Default::default() };
    let uniform = AdaptiveParams { mode: Mode::Uniform, count: Some(400), ..Default::default() };

    let mut g = c.benchmark_group("superpixels_adaptive");
    g.sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(3));
    g.bench_function("baseline_slic_k400", |b| b.iter(|| black_box(slic(img, slic_p).map(|o| o.superpixels))));
    g.bench_function("quadtree_for_count_k400", |b| b.iter(|| black_box(for_count(img, &qp, 400).map(|c| c.0.len()))));
    g.bench_function("density", |b| b.iter(|| black_box(density(img, &DensityParams::default()).map(|r| r.len()))));
    g.bench_function("plane_cvt_k400", |b| {
        b.iter(|| black_box(plane_cvt(img.dims, &rho, &seeds, &lloyd).map(|o| o.iterations)))
    });
    g.bench_function("local_hewcvt_k400", |b| {
        b.iter(|| black_box(local_hewcvt(img, &rho, plane.labels.clone(), seeds.len(), &local).map(|o| o.iterations)))
    });
    g.bench_function("adaptive_k400", |b| {
        b.iter(|| black_box(superpixels(img, &adaptive, false).map(|o| o.superpixels)))
    });
    g.bench_function("uniform_k400", |b| {
        b.iter(|| black_box(superpixels(img, &uniform, false).map(|o| o.superpixels)))
    });
    g.finish();
    let out = superpixels(img, &adaptive, false).expect("adaptive");
    assert!(out.superpixels.abs_diff(400) <= 40, "{} superpixels for K = 400", out.superpixels);
}

criterion_group!(benches, bench);
criterion_main!(benches);
