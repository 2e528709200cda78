//! SLIC on the four BSDS500 fixture images against their five human segmentations each: the
//! metrics of PEERS.md (mean over truths and images) at K ≈ 200, 400, 800, 1200, and how close
//! the produced count lands to K.
//!
//! `cargo run --release -p superpixel --example slic_bsds [-- --compactness 10]`
//! (fixtures from `CVTMESH_FIXTURES`, default `../shared/fixtures` of the workspace).

use std::path::PathBuf;
use std::time::Instant;

use superpixel::{LabImage, SlicParams, evaluate_many, slic};

const IMAGES: [&str; 4] = ["14037", "143090", "147091", "3096"];

fn fixtures() -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/fixtures")))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let compactness = args
        .iter()
        .position(|a| a == "--compactness")
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse::<f64>())
        .transpose()?
        .unwrap_or(10.0);
    let dir = fixtures().join("images/bsds");
    let mut data = Vec::new();
    for id in IMAGES {
        let raster = geometry::io::read_image(&dir.join(format!("{id}.jpg")))?;
        let img = LabImage::from_raster(&raster)?;
        let truths = (0..5)
            .map(|k| {
                let r = geometry::io::read_image(&dir.join(format!("{id}-gt{k}.png")))?;
                Ok(r.channels[0].data.iter().map(|&v| v as u32).collect())
            })
            .collect::<Result<Vec<Vec<u32>>, Box<dyn std::error::Error>>>()?;
        data.push((id, img, truths));
    }

    println!("count accuracy (produced / K, per image), m = {compactness}");
    for k in [50, 100, 200, 400, 800, 1200, 2000] {
        let p = SlicParams { count: k, compactness, ..Default::default() };
        let counts: Vec<usize> =
            data.iter().map(|(_, img, _)| slic(img, &p).map(|o| o.superpixels)).collect::<Result<_, _>>()?;
        let worst = counts
            .iter()
            .map(|&c| c as f64 / k as f64 - 1.0)
            .fold(0.0, |a: f64, e| if e.abs() > a.abs() { e } else { a });
        println!("  K = {k:4}: {counts:?}  worst {:+.1}%", 100.0 * worst);
    }

    println!("\n| K | count | ASA | UE | UE_NP | BR@2 | CO | ms/image |");
    println!("|---|---|---|---|---|---|---|---|");
    for k in [200, 400, 800, 1200] {
        let p = SlicParams { count: k, compactness, ..Default::default() };
        let (mut sum, mut count, mut secs) = ([0.0f64; 5], 0usize, 0.0);
        for (_, img, truths) in &data {
            let t = Instant::now();
            let out = slic(img, &p)?;
            secs += t.elapsed().as_secs_f64();
            let (m, _) = evaluate_many(&out.labels, truths, img.dims, 2)?;
            for (s, v) in sum.iter_mut().zip([m.asa, m.ue, m.ue_np, m.br, m.co]) {
                *s += v / data.len() as f64;
            }
            count += out.superpixels;
        }
        println!(
            "| {k} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.2} | {:.0} |",
            count / data.len(),
            sum[0],
            sum[1],
            sum[2],
            sum[3],
            sum[4],
            1e3 * secs / data.len() as f64
        );
    }
    Ok(())
}
