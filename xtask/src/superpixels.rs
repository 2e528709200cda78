//! `cargo xtask bench superpixels`: the quality sweep of the superpixel issue — UE, UE_NP,
//! BR@2, ASA and CO against the BSDS500 truths for adaptive, uniform and SLIC at about 200,
//! 400, 800 and 1200 superpixels — written as `target/superpixels-report.md` and plotted (BR
//! and UE versus the count produced) as `target/superpixels-br-ue.png`.
//!
//! Every run is the release `cvtmesh` itself (`superpixels`, then `eval-superpixels`), so the
//! seconds are whole commands, decoding included (wall clock, for orientation: the machine is
//! shared).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde_json::Value;

const IMAGES: [&str; 4] = ["14037", "143090", "147091", "3096"];
const COUNTS: [usize; 4] = [200, 400, 800, 1200];
const METHODS: [&str; 3] = ["adaptive", "uniform", "slic"];

/// Mean over the images of one (method, count).
struct Row {
    method: &'static str,
    requested: usize,
    count: f64,
    ue: f64,
    ue_np: f64,
    br: f64,
    asa: f64,
    co: f64,
    seconds: f64,
}

fn cvtmesh(bin: &Path, args: &[&str]) -> Result<()> {
    let out = Command::new(bin).args(args).arg("-q").output().with_context(|| format!("running {}", bin.display()))?;
    if !out.status.success() {
        bail!("cvtmesh {} failed: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    }
    Ok(())
}

fn read_json(path: &Path) -> Result<Value> {
    serde_json::from_str(&std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?)
        .with_context(|| format!("parsing {}", path.display()))
}

fn num(v: &Value, key: &str) -> Result<f64> {
    v[key].as_f64().with_context(|| format!("report field {key} missing"))
}

pub fn run(root: &Path) -> Result<()> {
    let bsds = crate::shared_fixtures(root).join("images/bsds");
    if !bsds.is_dir() {
        bail!("BSDS fixtures not found at {} (set CVTMESH_FIXTURES)", bsds.display());
    }
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .current_dir(root)
        .args(["build", "--release", "-q", "--bin", "cvtmesh"])
        .status()
        .context("building cvtmesh")?;
    if !status.success() {
        bail!("building cvtmesh failed");
    }
    let bin = root.join("target/release/cvtmesh");
    let tmp = root.join("target/superpixels-sweep");
    std::fs::create_dir_all(&tmp)?;
    let labels = tmp.join("labels.png");
    let (run_json, eval_json) = (tmp.join("run.json"), tmp.join("eval.json"));
    let mut rows = Vec::new();
    for &k in &COUNTS {
        for &method in &METHODS {
            let mut acc = [0.0f64; 7];
            for id in IMAGES {
                let img = bsds.join(format!("{id}.jpg"));
                let ks = k.to_string();
                cvtmesh(
                    &bin,
                    &[
                        "superpixels",
                        &img.to_string_lossy(),
                        "--method",
                        method,
                        "-k",
                        &ks,
                        "-o",
                        &labels.to_string_lossy(),
                        "--report",
                        &run_json.to_string_lossy(),
                    ],
                )?;
                let truths: Vec<PathBuf> = (0..5).map(|t| bsds.join(format!("{id}-gt{t}.png"))).collect();
                let mut args =
                    vec!["eval-superpixels".to_string(), labels.to_string_lossy().into_owned(), "--truth".into()];
                args.extend(truths.iter().map(|t| t.to_string_lossy().into_owned()));
                args.extend(["--report".into(), eval_json.to_string_lossy().into_owned()]);
                cvtmesh(&bin, &args.iter().map(String::as_str).collect::<Vec<_>>())?;
                let (r, e) = (read_json(&run_json)?, read_json(&eval_json)?);
                let vals = [
                    num(&r, "superpixels")?,
                    num(&e, "ue")?,
                    num(&e, "ue_np")?,
                    num(&e, "br")?,
                    num(&e, "asa")?,
                    num(&e, "co")?,
                    num(&r, "seconds")?,
                ];
                for (a, v) in acc.iter_mut().zip(vals) {
                    *a += v / IMAGES.len() as f64;
                }
            }
            println!(
                "K {k:5} {method:9} count {:7.1} UE {:.4} UE_NP {:.4} BR {:.4} ASA {:.4} CO {:.3} {:.3}s",
                acc[0], acc[1], acc[2], acc[3], acc[4], acc[5], acc[6]
            );
            rows.push(Row {
                method,
                requested: k,
                count: acc[0],
                ue: acc[1],
                ue_np: acc[2],
                br: acc[3],
                asa: acc[4],
                co: acc[5],
                seconds: acc[6],
            });
        }
    }
    let mut md = String::from(
        "# Superpixels on BSDS500 (4 images × 5 truths, `fixtures/images/bsds/`)\n\nMeans over the images of the means over each image's truths; metrics as PEERS.md (UE = (3.15), UE_NP Neubert–Protzel, BR@2 in the 5×5 window, CO Schick). `s` = whole `cvtmesh superpixels` command, decoding included (wall clock on a shared 2-core machine).\n\n| K | method | count | UE | UE_NP | BR@2 | ASA | CO | s |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        md.push_str(&format!(
            "| {} | {} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} | {:.3} |\n",
            r.requested, r.method, r.count, r.ue, r.ue_np, r.br, r.asa, r.co, r.seconds
        ));
    }
    let report = root.join("target/superpixels-report.md");
    std::fs::write(&report, &md).with_context(|| format!("writing {}", report.display()))?;
    println!("\n{md}\nwrote {}", report.display());
    let png = root.join("target/superpixels-br-ue.png");
    match plot(&rows, &png) {
        Ok(()) => println!("wrote {}", png.display()),
        Err(e) => println!("no plot: {e:#}"),
    }
    Ok(())
}

/// The fonts the plot may use, first found wins (Debian's DejaVu is on this machine's image).
const FONTS: [&str; 2] = ["/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf"];

fn plot(rows: &[Row], path: &Path) -> Result<()> {
    use plotters::prelude::*;
    let font = FONTS.iter().find_map(|f| std::fs::read(f).ok()).context("no DejaVuSans.ttf for the plot's text")?;
    let font: &'static [u8] = Box::leak(font.into_boxed_slice());
    plotters::style::register_font("sans-serif", FontStyle::Normal, font)
        .map_err(|_| anyhow::anyhow!("unreadable font"))?;
    let (w, h) = (1100u32, 450u32);
    let mut buf = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
        let panels = root.split_evenly((1, 2));
        let colours = [RGBColor(214, 39, 40), RGBColor(31, 119, 180), RGBColor(80, 80, 80)];
        for (panel, (title, get, lo, hi)) in panels.iter().zip([
            ("boundary recall BR@2 (higher is better)", (|r: &Row| r.br) as fn(&Row) -> f64, 0.75, 1.0),
            ("undersegmentation error UE (3.15) (lower is better)", |r: &Row| r.ue, 0.0, 0.7),
        ]) {
            let mut chart = ChartBuilder::on(panel)
                .caption(title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(100f64..1300f64, lo..hi)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            chart
                .configure_mesh()
                .x_desc("superpixels produced")
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            for (m, &method) in METHODS.iter().enumerate() {
                let pts: Vec<(f64, f64)> =
                    rows.iter().filter(|r| r.method == method).map(|r| (r.count, get(r))).collect();
                let c = colours[m];
                chart
                    .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))
                    .map_err(|e| anyhow::anyhow!("{e}"))?
                    .label(method)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                    .map_err(|e| anyhow::anyhow!("{e}"))?;
            }
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE)
                .label_font(("sans-serif", 14))
                .draw()
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    let img = geometry::Grid2 {
        dims: [w as usize, h as usize],
        spacing: [1.0; 2],
        origin: [0.0; 2],
        data: buf.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
    };
    geometry::io::image::write_png_rgb8(path, &img).with_context(|| format!("writing {}", path.display()))
}
