//! `cvtmesh demo [--out DIR]`: the main jobs on generated inputs. Grows with each capability.

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::generate::{icosphere, torus};
use geometry::info::surface_info;
use geometry::io::{self, Colours};
use serde::Serialize;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Write the generated inputs and results here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Serialize)]
struct Step {
    name: &'static str,
    output: Option<String>,
    info: geometry::info::SurfaceInfo,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let shapes = [("sphere", icosphere(3)), ("torus", torus(2.0, 0.6, 48, 24))];
    let mut steps = Vec::new();
    for (name, mesh) in shapes {
        let info = surface_info(&mesh)?;
        ctx.say(format!(
            "{name}: {} vertices, {} faces, χ = {}, genus {}, closed {}, area {:.4}, volume {:.4}",
            info.vertices,
            info.faces,
            info.euler,
            info.genus.map_or("undefined".into(), |g| g.to_string()),
            info.closed,
            info.area,
            info.volume.unwrap_or(f64::NAN)
        ));
        let output = match &a.out {
            Some(dir) => {
                // Colour faces by the sign of z so the viewer shows orientation and shading.
                let colours = (0..mesh.num_faces())
                    .map(|f| {
                        if mesh.corners(f).iter().map(|p| p[2]).sum::<f64>() >= 0.0 {
                            [230, 120, 40]
                        } else {
                            [40, 120, 230]
                        }
                    })
                    .collect();
                let path = dir.join(format!("{name}.ply"));
                io::write_mesh_coloured(&path, &mesh, &Colours::PerFace(colours))?;
                ctx.say(format!("  wrote {}", path.display()));
                Some(path.display().to_string())
            }
            None => None,
        };
        steps.push(Step { name, output, info });
    }
    super::to_report(&serde_json::json!({ "steps": steps }))
}
