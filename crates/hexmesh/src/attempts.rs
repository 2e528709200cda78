//! Which polycubes [`crate::hex_mesh`] meshes, and which of the meshes it keeps.
//!
//! The polycube of the input itself (the thesis, 4.1) folds in parts that stand at an angle to
//! the axes; the polycube of a copy deformed toward the axes ([`polycube::deform`]) gives them
//! charts of their own but can also cut a smooth region into steps. Neither is better on every
//! surface (docs/hexmesh.md, "Deformed polycubes"), so by default several are meshed in turn
//! ([`PolycubeChoice::Auto`]) until one meets the [`Targets`]; when none does, the best of
//! them is kept. Then, unless asked not to ([`Mesher`]), the grid-based mesh
//! ([`crate::voxel`]), which needs no polycube, and the best of all is kept; the grid also
//! takes the surfaces the polycube and the torus primitive refuse (genus 2 and more, a torus
//! whose tube is not star-shaped).

use polycube::PolycubeParams;
use polycube::deform::{DeformFrame, DeformParams};
use serde::{Deserialize, Serialize};

use crate::error::HexError;
use crate::pipeline::HexOutput;

/// Which polycubes to try.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PolycubeChoice {
    /// Only the polycube of the parameters as given.
    Given,
    /// The given segmentation on a copy deformed toward the input's axes
    /// ([`DeformParams::polycube`], then with 120 averaging passes), then on the input itself,
    /// then on the copy with 80 passes, then on a copy deformed toward the axes nearest its
    /// normals ([`DeformFrame::L1`], for a model not posed along its axes), until a mesh meets
    /// the targets (the given `deform` is not used). The passes change which polycube comes
    /// out, and a polycube's mesh can miss or meet the targets by a wide margin (diplodocus:
    /// minimum scaled Jacobian 0.300, 0.007, 0.350 at 80, 100, 120 passes).
    Auto,
}

/// Which meshers [`crate::hex_mesh`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mesher {
    /// The thesis' first (the polycubes of the [`PolycubeChoice`] for a sphere, the torus
    /// primitive for a torus); when no mesh of theirs meets the [`Targets`], or the surface's
    /// genus is one they do not handle, the grid-based mesh too ([`crate::voxel`]), and the
    /// best of all is kept.
    Auto,
    /// The polycubes, or the torus primitive for genus 1, only (the thesis, 4.3).
    Polycube,
    /// The grid-based mesher only.
    Grid,
}

/// How a mesh was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Through a polycube ([`crate::hex_mesh_from_polycube`]).
    Polycube,
    /// The torus primitive ([`crate::torus`]).
    Torus,
    /// The grid-based mesher ([`crate::voxel`]).
    Grid,
}

/// What a mesh must reach for [`PolycubeChoice::Auto`] to stop trying.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Targets {
    /// Minimum scaled Jacobian at least this.
    pub min_scaled_jacobian: f64,
    /// Two-sided Hausdorff distance at most this fraction of the bounding-box diagonal.
    pub hausdorff: f64,
}

impl Default for Targets {
    fn default() -> Self {
        Targets { min_scaled_jacobian: 0.3, hausdorff: 0.01 }
    }
}

/// One mesh tried.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Attempt {
    /// How it was made.
    pub method: Method,
    /// The deformation its polycube was built on (0 iterations: the input itself; None for the
    /// torus and the grid).
    pub deform: Option<DeformParams>,
    /// The grid's shift in cells ([`Method::Grid`]).
    pub grid_shift: Option<f64>,
    /// Its polycube's charts, when one was built.
    pub charts: Option<usize>,
    /// The mesh's hexes, minimum scaled Jacobian, inverted hexes and Hausdorff distance
    /// (relative), when it was meshed.
    pub hexes: Option<usize>,
    /// See above.
    pub min_scaled_jacobian: Option<f64>,
    /// See above.
    pub inverted: Option<usize>,
    /// See above.
    pub hausdorff_rel: Option<f64>,
    /// Whether it met the targets.
    pub meets: bool,
    /// Whether its mesh is the one returned.
    pub kept: bool,
    /// Why it was not meshed.
    pub error: Option<String>,
    /// Seconds it took.
    pub seconds: f64,
}

/// The polycube parameters to try, in order.
pub(crate) fn candidates(given: &PolycubeParams, choice: PolycubeChoice) -> Vec<PolycubeParams> {
    match choice {
        PolycubeChoice::Given => vec![*given],
        PolycubeChoice::Auto => [
            DeformParams::polycube(),
            DeformParams { smoothing: 120, ..DeformParams::polycube() },
            DeformParams::default(),
            DeformParams { smoothing: 80, ..DeformParams::polycube() },
            DeformParams { frame: DeformFrame::L1, ..DeformParams::polycube() },
        ]
        .into_iter()
        .map(|deform| PolycubeParams { deform, ..*given })
        .collect(),
    }
}

/// The figures a mesh is judged by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Figures {
    pub inverted: usize,
    pub min_sj: f64,
    pub hausdorff: f64,
}

impl Figures {
    pub(crate) fn of(out: &HexOutput) -> Self {
        Figures {
            inverted: out.quality.inverted,
            min_sj: out.quality.scaled_jacobian.min,
            hausdorff: out.hausdorff.relative,
        }
    }

    /// Whether they meet the targets.
    pub(crate) fn meets(&self, t: &Targets) -> bool {
        self.inverted == 0 && self.min_sj >= t.min_scaled_jacobian && self.hausdorff <= t.hausdorff
    }

    /// Whether these are better than `b`'s: fewer inverted hexes first, then within the
    /// Hausdorff target before outside it, then the larger minimum scaled Jacobian, then the
    /// smaller distance.
    pub(crate) fn better(&self, b: &Figures, t: &Targets) -> bool {
        (self.inverted, self.hausdorff > t.hausdorff)
            .cmp(&(b.inverted, b.hausdorff > t.hausdorff))
            .then(b.min_sj.total_cmp(&self.min_sj))
            .then(self.hausdorff.total_cmp(&b.hausdorff))
            .is_lt()
    }
}

/// Errors about the input or the parameters, which no other polycube changes: returned at once.
pub(crate) fn is_final(e: &HexError) -> bool {
    use polycube::PolycubeError as P;
    matches!(
        e,
        HexError::InvalidParameter { .. }
            | HexError::Unsupported(_)
            | HexError::Polycube(P::Genus { .. } | P::Geometry(_) | P::InvalidParameter { .. } | P::Segmentation(_))
    )
}

/// The record of a mesh (`polycube`: its deformation and charts, for [`Method::Polycube`]).
pub(crate) fn meshed(
    method: Method,
    polycube: Option<(DeformParams, usize)>,
    out: &HexOutput,
    t: &Targets,
    seconds: f64,
) -> Attempt {
    Attempt {
        method,
        deform: polycube.map(|p| p.0),
        grid_shift: None,
        charts: polycube.map(|p| p.1),
        hexes: Some(out.mesh.len()),
        min_scaled_jacobian: Some(out.quality.scaled_jacobian.min),
        inverted: Some(out.quality.inverted),
        hausdorff_rel: Some(out.hausdorff.relative),
        meets: Figures::of(out).meets(t),
        kept: false,
        error: None,
        seconds,
    }
}

/// The record of an attempt that gave no mesh (`deform`: its polycube's).
pub(crate) fn failed(method: Method, deform: Option<DeformParams>, e: &HexError, seconds: f64) -> Attempt {
    Attempt {
        method,
        deform,
        grid_shift: None,
        charts: None,
        hexes: None,
        min_scaled_jacobian: None,
        inverted: None,
        hausdorff_rel: None,
        meets: false,
        kept: false,
        error: Some(e.to_string()),
        seconds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(inverted: usize, min_sj: f64, hausdorff: f64) -> Figures {
        Figures { inverted, min_sj, hausdorff }
    }

    #[test]
    fn meshes_are_ranked_by_inverted_then_distance_then_quality() {
        let t = Targets::default();
        assert!(f(0, 0.31, 0.009).meets(&t));
        assert!(!f(0, 0.29, 0.009).meets(&t) && !f(0, 0.31, 0.011).meets(&t) && !f(1, 0.31, 0.009).meets(&t));
        // Valid beats inverted whatever the rest.
        assert!(f(0, -0.0, 0.05).better(&f(1, 0.5, 0.001), &t));
        // Within the distance target beats outside it.
        assert!(f(0, 0.12, 0.009).better(&f(0, 0.19, 0.02), &t));
        // Then the larger minimum, then the smaller distance.
        assert!(f(0, 0.2, 0.009).better(&f(0, 0.1, 0.001), &t));
        assert!(f(0, 0.2, 0.004).better(&f(0, 0.2, 0.005), &t));
        assert!(!f(0, 0.2, 0.005).better(&f(0, 0.2, 0.005), &t));
    }

    #[test]
    fn auto_tries_the_deformed_copy_then_the_input() {
        let given = PolycubeParams::default();
        let c = candidates(&given, PolycubeChoice::Auto);
        assert_eq!(c.len(), 5);
        assert_eq!((c[0].deform.iterations, c[2].deform.iterations), (3, 0));
        assert_eq!(candidates(&given, PolycubeChoice::Given), vec![given]);
    }
}
