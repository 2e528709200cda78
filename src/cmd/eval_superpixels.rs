//! `cvtmesh eval-superpixels LABELS --truth TRUTH... [--tolerance 2]`

use std::path::PathBuf;

use anyhow::Result;
use serde::Serialize;
use superpixel::{SuperpixelMetrics, evaluate_many};

use super::labels_io::read_labels;
use crate::outcome::input;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Superpixel labels (16-bit label .png; any integer label image).
    pub labels: PathBuf,
    /// One or more human segmentations of the same size (e.g. the five BSDS truths).
    #[arg(long, required = true, num_args = 1..)]
    pub truth: Vec<PathBuf>,
    /// Boundary-recall tolerance in pixels (Chebyshev distance: 2 is the 5×5 window).
    #[arg(long, default_value_t = 2)]
    pub tolerance: usize,
}

/// The metrics averaged over the truths, and per truth.
#[derive(Debug, Serialize)]
struct Report {
    #[serde(flatten)]
    mean: SuperpixelMetrics,
    tolerance: usize,
    truths: usize,
    per_truth: Vec<PerTruth>,
}

#[derive(Debug, Serialize)]
struct PerTruth {
    truth: String,
    #[serde(flatten)]
    metrics: SuperpixelMetrics,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.labels)?;
    for t in &a.truth {
        super::require_file(t)?;
    }
    let (labels, dims) = read_labels(&a.labels)?;
    if dims[2] != 1 {
        return Err(input(format!("{}: superpixel labels must be a 2D image, not {:?}", a.labels.display(), dims)));
    }
    let truths = read_truths(&a.truth, dims)?;
    let (mean, per) = evaluate_many(&labels, &truths, [dims[0], dims[1]], a.tolerance)
        .map_err(|e| input(format!("{}: {e}", a.labels.display())))?;
    ctx.say(format!(
        "{}: {} superpixels against {} truth(s): UE {:.4}, UE_NP {:.4}, BR@{} {:.4}, ASA {:.4}, CO {:.4}",
        a.labels.display(),
        mean.superpixels,
        truths.len(),
        mean.ue,
        mean.ue_np,
        a.tolerance,
        mean.br,
        mean.asa,
        mean.co
    ));
    let per_truth =
        a.truth.iter().zip(per).map(|(t, metrics)| PerTruth { truth: t.display().to_string(), metrics }).collect();
    super::to_report(&Report { mean, tolerance: a.tolerance, truths: truths.len(), per_truth })
}

/// Reads truth label images that must all be `dims` (the superpixels' size).
pub fn read_truths(paths: &[PathBuf], dims: [usize; 3]) -> Result<Vec<Vec<u32>>> {
    paths
        .iter()
        .map(|t| {
            super::require_file(t)?;
            let (truth, tdims) = read_labels(t)?;
            if tdims != dims {
                return Err(input(format!("truth {} is {:?} but the labels are {:?}", t.display(), tdims, dims)));
            }
            Ok(truth)
        })
        .collect()
}
