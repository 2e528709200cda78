//! `cargo xtask bench [FILTER]`: runs the criterion suites and writes `target/bench-report.md`
//! with each benchmark's mean and its ratio to the group's baseline measured in the same run
//! (the machine is shared; only ratios within one run mean anything).

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde_json::Value;

pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let criterion_dir = root.join("target/criterion");
    // --report-only re-reads the last run's results (e.g. after changing this report).
    if !args.iter().any(|a| a == "--report-only") {
        let _ = std::fs::remove_dir_all(&criterion_dir);
        let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
        cmd.current_dir(root).args(["bench", "--workspace", "--benches", "--"]);
        cmd.args(args);
        let status = cmd.status().context("running cargo bench")?;
        if !status.success() {
            bail!("cargo bench failed");
        }
    }
    let mut rows: Vec<(String, String, f64, f64)> = Vec::new(); // group, id, mean ns, stddev ns
    collect(&criterion_dir, &mut rows)?;
    rows.sort_by(|a, b| (&a.0, &a.1).cmp(&(&b.0, &b.1)));
    let mut md = String::from(
        "# Benchmark report\n\nMeans from criterion; `ratio` is the mean divided by the mean of the group's baseline (the `baseline*` benchmark of the same group and input, else the group's first), measured in the same run.\n\n| group | benchmark | mean | ± sd | ratio |\n|---|---|---|---|---|\n",
    );
    let mut groups: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    groups.dedup();
    for g in groups {
        let members: Vec<&(String, String, f64, f64)> = rows.iter().filter(|r| r.0 == g).collect();
        for r in &members {
            // The baseline measured on the same input (same parameter after the '/'), else the
            // group's first baseline, else the group's first member.
            let param = r.1.split_once('/').map(|(_, p)| p);
            let is_base = |b: &&&(String, String, f64, f64)| b.1.starts_with("baseline");
            let base = members
                .iter()
                .filter(is_base)
                .find(|b| b.1.split_once('/').map(|(_, p)| p) == param)
                .or(members.iter().find(is_base))
                .or(members.first())
                .map_or(1.0, |b| b.2);
            md.push_str(&format!("| {} | {} | {} | {} | {:.3} |\n", r.0, r.1, human(r.2), human(r.3), r.2 / base));
        }
    }
    // The superpixel issue's quality table rides on `cargo xtask bench superpixels`.
    if args.iter().any(|a| a.contains("superpixel")) {
        crate::superpixels::run(root)?;
    }
    let out = root.join("target/bench-report.md");
    std::fs::write(&out, &md).with_context(|| format!("writing {}", out.display()))?;
    println!("{md}\nwrote {}", out.display());
    Ok(())
}

fn collect(dir: &Path, rows: &mut Vec<(String, String, f64, f64)>) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n == "new") {
                let bench: Option<Value> =
                    std::fs::read_to_string(p.join("benchmark.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
                let est: Option<Value> =
                    std::fs::read_to_string(p.join("estimates.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
                if let (Some(b), Some(e)) = (bench, est) {
                    let group = b["group_id"].as_str().unwrap_or("?").to_string();
                    let id = [b["function_id"].as_str(), b["value_str"].as_str()]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>()
                        .join("/");
                    let mean = e["mean"]["point_estimate"].as_f64().unwrap_or(f64::NAN);
                    let sd = e["std_dev"]["point_estimate"].as_f64().unwrap_or(f64::NAN);
                    rows.push((group, id, mean, sd));
                }
            } else {
                collect(&p, rows)?;
            }
        }
    }
    Ok(())
}

fn human(ns: f64) -> String {
    if ns >= 1e9 {
        format!("{:.3} s", ns / 1e9)
    } else if ns >= 1e6 {
        format!("{:.3} ms", ns / 1e6)
    } else if ns >= 1e3 {
        format!("{:.3} µs", ns / 1e3)
    } else {
        format!("{ns:.1} ns")
    }
}
