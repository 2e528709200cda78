//! `cvtmesh convert INPUT OUTPUT`

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::io;
use serde::Serialize;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input file; the format is chosen by extension.
    pub input: PathBuf,
    /// Output file; the format is chosen by extension.
    pub output: PathBuf,
}

#[derive(Serialize)]
struct Report {
    input: String,
    output: String,
    kind: &'static str,
    vertices: usize,
    elements: usize,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    let (src, dst) = (a.input.display().to_string(), a.output.display().to_string());
    let in_vol = io::is_volume_path(&a.input);
    if in_vol != io::is_volume_path(&a.output) {
        return Err(crate::outcome::input(format!("cannot convert between a volume image and a mesh ({src} → {dst})")));
    }
    let report = if in_vol {
        let v = io::read_volume(&a.input).with_context(|| format!("reading {src}"))?;
        io::write_volume(&a.output, &v).with_context(|| format!("writing {dst}"))?;
        Report { input: src, output: dst, kind: "volume", vertices: 0, elements: v.grid.len() }
    } else if io::is_cell_mesh_path(&a.input) || io::is_cell_mesh_path(&a.output) {
        let m = io::read_cell_mesh(&a.input).with_context(|| format!("reading {src}"))?;
        io::write_cell_mesh(&a.output, &m).with_context(|| format!("writing {dst}"))?;
        Report { input: src, output: dst, kind: "cell mesh", vertices: m.positions.len(), elements: m.num_cells() }
    } else {
        let m = io::read_mesh(&a.input).with_context(|| format!("reading {src}"))?;
        io::write_mesh(&a.output, &m).with_context(|| format!("writing {dst}"))?;
        Report { input: src, output: dst, kind: "surface", vertices: m.num_vertices(), elements: m.num_faces() }
    };
    ctx.say(format!(
        "{} → {}: {} {} vertices, {} elements",
        report.input, report.output, report.kind, report.vertices, report.elements
    ));
    super::to_report(&report)
}
