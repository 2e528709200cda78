//! Eigen-space CVT of a surface (thesis 5.1.1, 6.2.1): every vertex is the point
//! ψ_i = (f_1(x_i), …, f_p(x_i)) of p chosen eigenfunctions (SLO or LBO, from `subdiv-iga`),
//! clustered by harmonic boundary-enhanced CVT with the distance
//!
//!   dist²(ψ_i, c_k) = ‖ψ_i − c_k‖² + η ñ_k(v_i)                      (5.5), L2
//!   dist²(ψ_i, c_k) = ‖ψ_i − c_k‖²_∞ + η ñ_k(v_i)                    (6.14), L∞
//!
//! (ñ_k: vertices of the ω-ring of v_i not in cluster k), the harmonic energy (5.6)/(6.15),
//! the update (5.7) for L2 and Powell's method on (6.15) for L∞ — `cvt-core`'s HEWCVT with
//! λ = η/2 (the engine writes 2λñ).
//!
//! Our choices where the thesis is silent, all switchable: the modes are scaled by one common
//! factor, 1 / (the largest range of a chosen mode), so that η means the same on a mesh in
//! millimetres and one in metres (the raw C-normalised modes scale as 1/√area; `Raw` keeps the
//! thesis literal); vertices are weighted by their area (a third of the incident triangles') so
//! that uneven triangles do not bias the centroids; a face takes the majority label of its
//! vertices (three-way ties: the cluster nearest the face's mean point, then the lowest label).

use cvt_core::{CvtParams, HarmonicSum, Init, Metric, Model, Neighbourhood, Points, Silent};
use geometry::TriMesh;
use serde::{Deserialize, Serialize};

use crate::error::{MeshSegError, invalid};
use crate::features::{FeatureLines, count_regions, edge_bending, feature_lines};

/// How the eigenfunction values are scaled before clustering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeatureScale {
    /// Every mode divided by the largest range of the chosen modes (one factor for all).
    Range,
    /// The values as they are (the thesis).
    Raw,
}

/// How the initial generators are picked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EigenInit {
    /// k-means++ seeding (Arthur–Vassilvitskii 2007): spread-out vertices. Modes are nearly
    /// constant on flat or featureless parts, where L random vertices often pick the same point
    /// twice and leave a cluster empty.
    KMeansPlusPlus,
    /// L distinct random vertices (the thesis).
    Random,
}

/// Parameters of [`segment_eigen`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EigenSegParams {
    /// Clusters L.
    pub clusters: usize,
    /// η of (5.5) (λ of (6.14)).
    pub eta: f64,
    /// Vertex ring ω of ñ (thesis: 2 in ch. 5, 3 in ch. 6).
    pub omega: usize,
    /// L2 (5.5)–(5.7) or L∞ (6.14)–(6.15).
    pub metric: Metric,
    /// Seed of the initial generators (the same for both metrics).
    pub seed: u64,
    /// Initial generators: k-means++ (default) or L random vertices (the thesis).
    pub init: EigenInit,
    /// Scaling of the modes.
    pub scale: FeatureScale,
    /// Weigh vertices by area (else every vertex counts 1, as the thesis' sums).
    pub area_weighted: bool,
    /// Run the η = 0 clustering to convergence before the edge term (cvt-core's warm start:
    /// Lloyd then harmonic k-means under L2, harmonic k-means alone under L∞).
    pub warm_start: bool,
    /// Stop when the relative energy change is below this.
    pub epsilon: f64,
    /// Iteration cap.
    pub max_iterations: usize,
}

impl Default for EigenSegParams {
    fn default() -> Self {
        EigenSegParams {
            clusters: 6,
            eta: 0.1,
            omega: 2,
            metric: Metric::L2,
            seed: 0,
            init: EigenInit::KMeansPlusPlus,
            scale: FeatureScale::Range,
            area_weighted: true,
            warm_start: false,
            epsilon: 1e-4,
            max_iterations: 100,
        }
    }
}

/// The segmentation and its diagnostics.
#[derive(Debug, Clone, Serialize)]
pub struct EigenSegmentation {
    /// Cluster of every vertex.
    #[serde(skip)]
    pub vertex_labels: Vec<u32>,
    /// Cluster of every face.
    #[serde(skip)]
    pub face_labels: Vec<u32>,
    /// The cluster boundaries as mesh-edge chains.
    #[serde(skip)]
    pub features: FeatureLines,
    /// Generators (L × p, in scaled units).
    pub generators: Vec<Vec<f64>>,
    /// The factor applied to the modes.
    pub feature_scale: f64,
    /// Energy (5.6)/(6.15) per iteration.
    pub energy: Vec<f64>,
    /// Iterations with the edge term.
    pub iterations: usize,
    /// Iterations of the warm start.
    pub warmup_iterations: usize,
    /// Whether the energy settled before the cap.
    pub converged: bool,
    /// Vertices per cluster.
    pub cluster_sizes: Vec<usize>,
    /// Edge-connected face regions of equal label.
    pub regions: usize,
    /// Edges between differently labelled faces.
    pub feature_edges: usize,
    /// Chains and loops of feature edges.
    pub feature_lines: usize,
    /// Vertices where three or more feature edges meet.
    pub junctions: usize,
    /// Mean signed bending of the feature edges, degrees (positive: concave; see
    /// [`crate::features::edge_bending`]) — how well the boundaries follow the creases where
    /// parts meet.
    pub boundary_bending_deg: f64,
    /// The same over every edge of the mesh, for reference.
    pub mesh_bending_deg: f64,
}

/// Segments the closed surface `mesh` in the space of `modes` (each: one eigenfunction's values
/// at the vertices).
pub fn segment_eigen(
    mesh: &TriMesh,
    modes: &[Vec<f64>],
    p: &EigenSegParams,
) -> Result<EigenSegmentation, MeshSegError> {
    if !(p.eta >= 0.0 && p.eta.is_finite()) {
        return Err(invalid("eta", format!("{} (finite, ≥ 0)", p.eta)));
    }
    if !(1..=10).contains(&p.omega) {
        return Err(invalid("omega", format!("{} (1 to 10)", p.omega)));
    }
    let n = mesh.num_vertices();
    if modes.is_empty() {
        return Err(invalid("modes", "no eigenfunction chosen"));
    }
    if let Some(bad) = modes.iter().position(|m| m.len() != n) {
        return Err(invalid("modes", format!("mode {} has {} values for {n} vertices", bad + 1, modes[bad].len())));
    }
    if modes.iter().flatten().any(|x| !x.is_finite()) {
        return Err(invalid("modes", "a mode value is not finite"));
    }
    let topo = geometry::validate::validate_closed_surface(mesh)?;
    let dim = modes.len();
    let scale = match p.scale {
        FeatureScale::Raw => 1.0,
        FeatureScale::Range => {
            let range = modes
                .iter()
                .map(|m| {
                    let (lo, hi) = m.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
                    hi - lo
                })
                .fold(0.0, f64::max);
            if !(range > 0.0) {
                return Err(invalid("modes", "every chosen mode is constant"));
            }
            1.0 / range
        }
    };
    let mut flat = vec![0.0; n * dim];
    for (j, m) in modes.iter().enumerate() {
        for (v, &x) in m.iter().enumerate() {
            flat[v * dim + j] = scale * x;
        }
    }
    let weights = vertex_weights(mesh, p.area_weighted);
    let mut points = Points::new(&flat, dim)?;
    if let Some(w) = &weights {
        points = points.with_weights(w)?;
    }
    let rings = geometry::rings::vertex_rings(&topo, p.omega);
    let nbhd = Neighbourhood::Csr(cvt_core::CsrNeighbourhood::new(n, &rings.offsets, &rings.indices)?);
    let cp = CvtParams {
        clusters: p.clusters,
        model: Model::Harmonic,
        lambda: 0.5 * p.eta,
        metric: p.metric,
        init: match p.init {
            EigenInit::KMeansPlusPlus => Init::KMeansPlusPlus { seed: p.seed },
            EigenInit::Random => Init::Random { seed: p.seed },
        },
        epsilon: p.epsilon,
        max_iterations: p.max_iterations,
        warm_start: p.warm_start,
        harmonic_sum: HarmonicSum::All,
        lambda_stages: 1,
    };
    let out = cvt_core::run(&points, &nbhd, &cp, &Silent)?;
    let face_labels: Vec<u32> = mesh
        .triangles
        .iter()
        .map(|t| {
            let l = t.map(|v| out.labels[v as usize]);
            if l[0] == l[1] || l[0] == l[2] {
                l[0]
            } else if l[1] == l[2] {
                l[1]
            } else {
                // Three clusters meet: the one nearest the face's mean point.
                let centre: Vec<f64> =
                    (0..dim).map(|j| t.iter().map(|&v| flat[v as usize * dim + j]).sum::<f64>() / 3.0).collect();
                let d = |k: u32| {
                    let g = out.generator(k as usize);
                    let diff = centre.iter().zip(g).map(|(a, b)| (a - b).abs());
                    match p.metric {
                        Metric::L2 => diff.map(|x| x * x).sum::<f64>(),
                        Metric::LInf => diff.fold(0.0, f64::max),
                    }
                };
                let mut best = l;
                best.sort_unstable();
                best.into_iter().min_by(|&a, &b| d(a).total_cmp(&d(b))).unwrap_or(l[0])
            }
        })
        .collect();
    let features = feature_lines(&topo, &face_labels);
    let bending = edge_bending(mesh, &topo);
    let mean = |it: &mut dyn Iterator<Item = f64>| {
        let (s, c) = it.fold((0.0, 0usize), |(s, c), x| (s + x, c + 1));
        if c > 0 { s / c as f64 } else { 0.0 }
    };
    let boundary_bending_deg = mean(&mut features.edges.iter().map(|&e| bending[e as usize]));
    let mesh_bending_deg = mean(&mut bending.iter().copied());
    let mut cluster_sizes = vec![0usize; p.clusters];
    out.labels.iter().for_each(|&l| cluster_sizes[l as usize] += 1);
    Ok(EigenSegmentation {
        generators: (0..p.clusters).map(|k| out.generator(k).to_vec()).collect(),
        feature_scale: scale,
        energy: out.energy.clone(),
        iterations: out.iterations,
        warmup_iterations: out.warmup_iterations,
        converged: out.converged,
        cluster_sizes,
        regions: count_regions(&topo, &face_labels),
        feature_edges: features.edges.len(),
        feature_lines: features.lines.len(),
        junctions: features.junctions,
        boundary_bending_deg,
        mesh_bending_deg,
        vertex_labels: out.labels,
        face_labels,
        features,
    })
}

/// A third of the incident triangles' area per vertex, normalised to mean 1 (None: count).
fn vertex_weights(mesh: &TriMesh, area_weighted: bool) -> Option<Vec<f64>> {
    if !area_weighted {
        return None;
    }
    let mut w = vec![0.0; mesh.num_vertices()];
    for (t, a) in mesh.triangles.iter().zip(mesh.face_areas()) {
        t.iter().for_each(|&v| w[v as usize] += a / 3.0);
    }
    let mean = w.iter().sum::<f64>() / w.len().max(1) as f64;
    (mean > 0.0).then(|| w.iter().map(|x| x / mean).collect())
}
