//! Parameters of a CVT run, with the thesis' defaults.

use serde::{Deserialize, Serialize};

/// Which energy and centroid update.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Classic CVT / k-means (3.2)–(3.3): hard assignment, mean update; λ is ignored.
    Classic,
    /// Edge-weighted CVT (3.5): distance √(|x − c|² + 2λñ), hard assignment, mean update.
    EdgeWeighted,
    /// Harmonic edge-weighted CVT (3.6)–(3.8): edge-weighted assignment, soft harmonic
    /// memberships u_ik in the centroid update, harmonic energy.
    Harmonic,
}

/// Which points the harmonic update (3.8) of a generator sums over (HEWCVT only).
///
/// The thesis writes (3.8) as a sum over all n points — the stationarity condition (3.7) of
/// the energy (3.6) — but its algorithm says "for each cluster V_l, determine the cluster
/// means c_l^* by (3.8)" after the hard edge-weighted Voronoi assignment. The two readings:
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HarmonicSum {
    /// c_k = Σ_i u_ik x_i / Σ_i u_ik over all points (K-harmonic means; a fixed-point step
    /// of ∂E_H/∂c_k = 0, (3.7)).
    #[default]
    All,
    /// c_k = Σ_{i∈V_k} u_ik x_i / Σ_{i∈V_k} u_ik over the points of the edge-weighted Voronoi
    /// cluster V_k only: a hard partition with the harmonic memberships as robust weights.
    /// Not a stationarity condition of (3.6), so the energy need not decrease per iteration.
    /// With L∞, Powell minimises cluster k's members' share of (3.6). The warm start
    /// (`CvtParams::warm_start`) is still harmonic k-means, the update over all points.
    Cluster,
}

/// Distance in feature space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// Weighted Euclidean: d² = Σ_j w_j (x_j − c_j)².
    L2,
    /// Weighted Chebyshev: d = max_j √w_j |x_j − c_j| (thesis (6.14)); centroids by Powell's
    /// derivative-free minimiser.
    LInf,
}

/// How the generators start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Init {
    /// L distinct random points (the thesis' choice), from the seed.
    Random {
        /// Seed of the ChaCha8 generator.
        seed: u64,
    },
    /// k-means++ (D² sampling) from the seed.
    KMeansPlusPlus {
        /// Seed of the ChaCha8 generator.
        seed: u64,
    },
    /// Given generators, `L × dim` flat.
    Given(Vec<f64>),
}

/// A CVT run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvtParams {
    /// Number of clusters L.
    pub clusters: usize,
    /// Energy and update.
    pub model: Model,
    /// Edge weight λ ≥ 0 of the 2λñ term (EdgeWeighted and Harmonic).
    pub lambda: f64,
    /// Feature-space metric.
    pub metric: Metric,
    /// Initial generators.
    pub init: Init,
    /// Stop when |E_{t+1} − E_t| / E_t < ε (thesis: 1e-4).
    pub epsilon: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// With an edge term: run the model at λ = 0 (Lloyd for EWCVT; Lloyd then harmonic
    /// k-means for HEWCVT, with either `harmonic_sum`, harmonic k-means alone under L∞) to
    /// convergence first, with a merge–split check of its basin (L ≥ 3, L2), and start the edge-weighted iterations from that
    /// partition instead of from the Voronoi cells of the initial generators. The edge term
    /// freezes whatever partition it starts from; from random generators that is often one
    /// cluster swallowing the image. How and why: the `warmup` module's docs.
    pub warm_start: bool,
    /// HEWCVT: the points each generator's harmonic update sums over (default: all).
    #[serde(default)]
    pub harmonic_sum: HarmonicSum,
    /// With `warm_start`: reach λ in this many stages, λ/k, 2λ/k, …, λ, each run to the
    /// stopping rule, the last one being the run whose energies are reported (1: straight
    /// to λ). A continuation: each stage starts from the previous one's fixed point rather
    /// than from λ = 0's. On the MRI slices it ended EWCVT at a lower energy every time, but
    /// HEWCVT's (3.6) mostly at a higher one; neither is always the more accurate
    /// (docs/segmentation.md).
    #[serde(default = "one")]
    pub lambda_stages: usize,
}

fn one() -> usize {
    1
}

impl Default for CvtParams {
    fn default() -> Self {
        CvtParams {
            clusters: 2,
            model: Model::Harmonic,
            lambda: 0.1,
            metric: Metric::L2,
            init: Init::Random { seed: 0 },
            epsilon: 1e-4,
            max_iterations: 100,
            warm_start: false,
            harmonic_sum: HarmonicSum::All,
            lambda_stages: 1,
        }
    }
}
