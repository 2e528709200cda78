//! `cvtmesh image-info INPUT`

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::info::{raster_info, volume_info};
use geometry::io;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Image (.png .jpg .tif) or volume (.nii .nii.gz .mha .mhd .inr .inr.gz).
    pub input: PathBuf,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    let name = a.input.display().to_string();
    let info = if io::is_volume_path(&a.input) {
        volume_info(&io::read_volume(&a.input).with_context(|| format!("reading {name}"))?)
    } else {
        raster_info(&io::read_image(&a.input).with_context(|| format!("reading {name}"))?)
    };
    ctx.say(format!(
        "{name}: dims {:?}, spacing {:?}, {} channel(s) of {}, min {}, max {}, mean {:.4}",
        info.dims, info.spacing, info.channels, info.scalar, info.min, info.max, info.mean
    ));
    super::to_report(&info)
}
