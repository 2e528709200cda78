//! Parameter study: mean SA / SCV over seeds of every method on a grey image (or volume) with a
//! truth. `cargo run --release --example study -p image-seg -- IMAGE TRUTH L RUNS OMEGA LAMBDA...`
//! Environment: `WARM=0` (cold start), `INIT=random`, `HSUM=all|cluster` (HEWCVT's reading,
//! default cluster as in `SegParams`), `METHODS=ew|hew` (EWCVT and HEWCVT, or HEWCVT only; default all four),
//! `VERBOSE=1` (each run's final energy, SA and iterations), `EPS=ε` (stopping rule, default
//! 1e-4), `MAXIT=n` (iteration cap, default 100), `STAGES=k` (λ reached in k stages, default
//! 1 as in `SegParams`).

use geometry::io;
use image_seg::{Method, SegParams, features, segment_runs};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (img, truth) = (std::path::Path::new(&a[0]), std::path::Path::new(&a[1]));
    let l: usize = a[2].parse()?;
    let runs: usize = a[3].parse()?;
    let omega: usize = a[4].parse()?;
    let warm = std::env::var("WARM").map_or(true, |v| v != "0");
    let init = if std::env::var("INIT").is_ok_and(|v| v == "random") {
        image_seg::InitKind::Random
    } else {
        image_seg::InitKind::KMeansPlusPlus
    };
    let epsilon: f64 = std::env::var("EPS").map_or(Ok(1e-4), |v| v.parse())?;
    let max_iterations: usize = std::env::var("MAXIT").map_or(Ok(100), |v| v.parse())?;
    let lambda_stages: usize = std::env::var("STAGES").map_or(Ok(1), |v| v.parse())?;
    let lambdas: Vec<f64> = a[5..].iter().map(|s| s.parse()).collect::<Result<_, _>>()?;
    let (data, dims, tdata) = if io::is_volume_path(img) {
        let v = io::read_volume(img)?;
        let t = io::read_volume(truth)?;
        (v.grid.data, v.grid.dims, t.grid.data)
    } else {
        let r = io::read_image(img)?;
        let t = io::read_image(truth)?;
        let d = r.channels[0].dims;
        (r.channels[0].data.clone(), [d[0], d[1], 1], t.channels[0].data.clone())
    };
    let f = features::scalar_features(&data)?;
    let t: Vec<u32> = tdata.iter().map(|&v| v as u32).collect();
    let methods: Vec<Method> = match std::env::var("METHODS").as_deref() {
        Ok("hew") => vec![Method::Hewcvt],
        Ok("ew") => vec![Method::Ewcvt, Method::Hewcvt],
        _ => vec![Method::KMeans, Method::Cvt, Method::Ewcvt, Method::Hewcvt],
    };
    for &lambda in &lambdas {
        for method in methods.iter().copied() {
            let hs = if std::env::var("HSUM").is_ok_and(|v| v == "all") {
                cvt_core::HarmonicSum::All
            } else {
                cvt_core::HarmonicSum::Cluster
            };
            let p = SegParams {
                clusters: l,
                method,
                lambda,
                omega,
                warm_start: warm,
                init,
                harmonic_sum: hs,
                epsilon,
                max_iterations,
                lambda_stages,
                ..Default::default()
            };
            let t0 = std::time::Instant::now();
            let m = segment_runs(&f, 1, dims, &p, runs, Some((&t, 2)))?;
            let sas: Vec<f64> = m.runs.iter().filter_map(|r| r.metrics.as_ref().map(|m| m.sa)).collect();
            let mean = sas.iter().sum::<f64>() / sas.len() as f64;
            let worst = sas.iter().copied().fold(1.0, f64::min);
            let dice0: Vec<f64> = (0..l)
                .map(|c| {
                    m.runs
                        .iter()
                        .filter_map(|r| r.metrics.as_ref().map(|m| m.dice.get(c).copied().unwrap_or(0.0)))
                        .sum::<f64>()
                        / runs as f64
                })
                .collect();
            if std::env::var("VERBOSE").is_ok() {
                for r in &m.runs {
                    println!(
                        "  E {:.6} SA {:.4} it {} stage it {}",
                        r.energy,
                        r.metrics.as_ref().map_or(0.0, |m| m.sa),
                        r.iterations,
                        r.stage_iterations
                    );
                }
            }
            let iters = m.runs.iter().map(|r| r.iterations).sum::<usize>() as f64 / runs as f64;
            let stage_iters = m.runs.iter().map(|r| r.stage_iterations).sum::<usize>() as f64 / runs as f64;
            println!(
                "λ={lambda:<6} {method:?}: SA mean {mean:.4} worst {worst:.4} SA6 {mean:.6} SCV {:.5}% dice {:?} iters {iters:.1} + stages {stage_iters:.1} ({:.1}s)",
                m.scv,
                dice0.iter().map(|d| (d * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}
