//! One entry point for every smoother: the GHO flows and the baselines, chosen by [`Flow`].

use geometry::TriMesh;
use serde::{Deserialize, Serialize};

use crate::bilateral::{BilateralParams, bilateral};
use crate::error::GeoflowError;
use crate::gho::{GhoParams, GhoStats, gho_flow};
use crate::mcf::{McfParams, mcf};
use crate::umbrella::{UmbrellaParams, laplacian, taubin};

/// Which smoother.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Flow {
    /// The anisotropic GHO flow (7.11).
    GhoAniso,
    /// The isotropic GHO flow (7.5).
    GhoIso,
    /// The uniform Laplacian.
    Laplacian,
    /// Implicit cotangent mean-curvature flow.
    Mcf,
    /// Taubin's λ|μ.
    Taubin,
    /// Bilateral normal filtering.
    Bilateral,
}

impl Flow {
    /// Whether the flow runs on the Loop limit surface (closed 2-manifolds only).
    pub fn needs_closed(self) -> bool {
        matches!(self, Flow::GhoAniso | Flow::GhoIso)
    }
}

/// Every smoother's parameters; [`smooth`] reads the ones of `flow`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SmoothParams {
    /// The smoother.
    pub flow: Flow,
    /// GHO flows.
    pub gho: GhoParams,
    /// Laplacian and Taubin.
    pub umbrella: UmbrellaParams,
    /// Mean-curvature flow.
    pub mcf: McfParams,
    /// Bilateral normal filtering.
    pub bilateral: BilateralParams,
}

impl Default for SmoothParams {
    fn default() -> Self {
        SmoothParams {
            flow: Flow::GhoAniso,
            gho: GhoParams::default(),
            umbrella: UmbrellaParams::default(),
            mcf: McfParams::default(),
            bilateral: BilateralParams::default(),
        }
    }
}

/// A smoothed surface (same triangles as the input).
#[derive(Debug, Clone)]
pub struct Smoothed {
    /// The result.
    pub mesh: TriMesh,
    /// What a GHO flow did (None for the baselines).
    pub gho: Option<GhoStats>,
}

/// Smooths `mesh` with `p.flow`; vertices marked in `fixed` (and, for the baselines, boundary
/// vertices) do not move.
pub fn smooth(mesh: &TriMesh, fixed: Option<&[bool]>, p: &SmoothParams) -> Result<Smoothed, GeoflowError> {
    if let Some(f) = fixed
        && f.len() != mesh.num_vertices()
    {
        return Err(crate::error::invalid("fixed", format!("{} flags for {} vertices", f.len(), mesh.num_vertices())));
    }
    let plain = |m: TriMesh| Smoothed { mesh: m, gho: None };
    Ok(match p.flow {
        Flow::GhoAniso | Flow::GhoIso => {
            let (m, s) = gho_flow(mesh, fixed, p.flow == Flow::GhoAniso, &p.gho)?;
            Smoothed { mesh: m, gho: Some(s) }
        }
        Flow::Laplacian => plain(laplacian(mesh, fixed, &p.umbrella)?),
        Flow::Taubin => plain(taubin(mesh, fixed, &p.umbrella)?),
        Flow::Mcf => plain(mcf(mesh, fixed, &p.mcf)?),
        Flow::Bilateral => plain(bilateral(mesh, fixed, &p.bilateral)?),
    })
}
