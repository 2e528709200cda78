//! `cvtmesh eval-seg LABELS --truth TRUTH`

use std::path::PathBuf;

use anyhow::Result;
use image_seg::evaluate;

use super::labels_io::read_labels;
use crate::outcome::input;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Labels (.png or a volume format).
    pub labels: PathBuf,
    /// Truth labels of the same size.
    #[arg(long)]
    pub truth: PathBuf,
    /// Boundary tolerance in pixels (Chebyshev distance).
    #[arg(long, default_value_t = 2)]
    pub tolerance: usize,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.labels)?;
    super::require_file(&a.truth)?;
    let (labels, dims) = read_labels(&a.labels)?;
    let (truth, tdims) = read_labels(&a.truth)?;
    if dims != tdims {
        return Err(input(format!("truth {} is {:?} but the labels are {:?}", a.truth.display(), tdims, dims)));
    }
    let m = evaluate(&labels, &truth, dims, a.tolerance)?;
    ctx.say(format!(
        "{}: SA {:.4}, BR {:.4}, BP {:.4}, BF {:.4}, Dice {:?}",
        a.labels.display(),
        m.sa,
        m.br,
        m.bp,
        m.bf,
        m.dice.iter().map(|d| (d * 1e4).round() / 1e4).collect::<Vec<_>>()
    ));
    super::to_report(&m)
}
