//! `cvtmesh mesh-info INPUT`

use std::path::PathBuf;

use anyhow::{Context, Result};
use geometry::info::{cell_mesh_info, surface_info};
use geometry::io;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Surface (.obj .off .ply .stl) or volume mesh (.vtk .mesh).
    pub input: PathBuf,
}

pub fn run(a: &Args, ctx: &super::Ctx) -> Result<serde_json::Value> {
    super::require_file(&a.input)?;
    let name = a.input.display().to_string();
    if io::is_cell_mesh_path(&a.input) {
        let mesh = io::read_cell_mesh(&a.input).with_context(|| format!("reading {name}"))?;
        let info = cell_mesh_info(&mesh);
        ctx.say(format!(
            "{name}: {} vertices, {} triangles, {} quads, {} tets, {} hexes, labels {:?}",
            info.vertices, info.triangles, info.quads, info.tets, info.hexes, info.labels
        ));
        if let Some(q) = &info.tet_quality {
            ctx.say(format!(
                "  tets: dihedral {:.2}°–{:.2}°, Joe-Liu min {:.4} mean {:.4}, inverted {}",
                q.dihedral.min, q.dihedral.max, q.joe_liu.min, q.joe_liu.mean, q.inverted
            ));
        }
        if let Some(q) = &info.hex_quality {
            ctx.say(format!(
                "  hexes: scaled Jacobian min {:.4} mean {:.4}, condition max {:.3}, inverted {}",
                q.scaled_jacobian.min, q.scaled_jacobian.mean, q.condition.max, q.inverted
            ));
        }
        return super::to_report(&info);
    }
    let mesh = io::read_mesh(&a.input).with_context(|| format!("reading {name}"))?;
    let info = surface_info(&mesh).with_context(|| format!("analysing {name}"))?;
    let genus = info.genus.map_or("undefined".to_string(), |g| g.to_string());
    ctx.say(format!(
        "{name}: {} vertices, {} faces, {} edges, {} component(s), {} boundary loop(s), χ = {}, genus {genus}",
        info.vertices, info.faces, info.edges, info.components, info.boundary_loops, info.euler
    ));
    ctx.say(format!(
        "  manifold {}, oriented {}, closed {}; degenerate faces {}, duplicate faces {}, non-manifold edges {}, non-manifold vertices {}",
        info.manifold,
        info.oriented,
        info.closed,
        info.degenerate_faces,
        info.duplicate_faces,
        info.nonmanifold_edges,
        info.nonmanifold_vertices
    ));
    super::to_report(&info)
}
