//! Segmentation of a closed surface in normal space into six axis-direction clusters: classic
//! CVT (thesis (4.1)–(4.3)) and HBECVT ((4.4)–(4.9)), the first step of polycube construction.
//!
//! - **Points** are the unit triangle normals (outward: a mesh of negative signed volume has
//!   its normals flipped), L = 6 clusters.
//! - **Initialisation**: PCA of the normals — the eigenvectors e₁, e₂, e₃ of Σ_T w_T n_T n_Tᵀ
//!   and their opposites, cluster 2a = +e_a, 2a+1 = −e_a — or the normals of six distinct
//!   random triangles (seeded) for the stability study.
//! - **The polycube rule** in every assignment (thesis, step 1 of both algorithms): a triangle
//!   may not join the cluster opposite to a cluster held by a vertex-sharing neighbour; one
//!   whose own cluster became such moves to a neighbouring cluster ([`cvt_core::exclusion`]).
//!   Opposite pairs are (2a, 2a+1) from PCA, and the most nearly opposite generators (least
//!   total dot product) from random starts.
//! - **CVT**: hard assignment by |x − c|², mean update (4.3), energy (4.2), until the relative
//!   energy change is below ε.
//! - **HBECVT**: started from the CVT's generators (as the thesis says), assignment by the
//!   boundary-enhanced distance (4.4) |x − c|² + λñ_k with ñ_k the triangles of the
//!   vertex-sharing ω-ring outside cluster k, harmonic update (4.9) over each generator's own
//!   cluster (the thesis' algorithm step 2; `HarmonicSum::All` for (4.9) over all triangles),
//!   energy (4.6). The thesis writes λñ in (4.4)–(4.6) and 2λñ in (4.7); we follow (4.4) — the engine's
//!   edge weight is set to λ/2 — so the thesis' λ values (0.001–1, Table 4.1) mean the same.
//! - **Weights**: by default each triangle weighs its area (normalised to mean 1) in the
//!   feature-space sums and energies — the thesis counts triangles, which lets a finely
//!   meshed patch outvote a coarse one of the same size (scanned meshes mix both); on a mesh of
//!   even triangles the two agree. The ñ counts stay triangle counts, as in (4.4).
//!
//! Finally each cluster gets one of the six directions ±X, ±Y, ±Z of a frame taken from the
//! result: each opposite pair's mean normals give an axis, and the frame is the rotation
//! nearest to the three (so a random start that converged to a rotated arrangement gets a rotated
//! frame, not labels of a frame it does not follow).

use cvt_core::{
    CsrNeighbourhood, CvtParams, Exclusion, HarmonicSum, Init, Model, Neighbourhood, Partners, Points, Silent,
};
use geometry::rings::face_rings;
use geometry::sym3::sym3_eigen;
use geometry::validate::validate_closed_surface;
use geometry::vec3::{dot, normalize};
use geometry::{Topology, TriMesh};
use serde::{Deserialize, Serialize};

use crate::error::{MeshSegError, invalid};

/// Classic CVT or HBECVT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Classic CVT (4.1)–(4.3).
    Cvt,
    /// Harmonic boundary-enhanced CVT (4.4)–(4.9), started from the CVT.
    Hbecvt,
}

/// How the generators start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NormalInit {
    /// The principal axes of the normals and their opposites.
    Pca,
    /// The normals of six distinct random triangles.
    Random {
        /// Seed of the ChaCha8 generator.
        seed: u64,
    },
}

/// Parameters; defaults are the thesis' (ω = 2, ε = 1e-4, λ = 0.1 as for the Bunny).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormalSegParams {
    /// CVT or HBECVT.
    pub method: Method,
    /// Weight λ of the boundary-enhanced term of (4.4) (HBECVT).
    pub lambda: f64,
    /// Ring size ω of ñ (HBECVT).
    pub omega: usize,
    /// Initial generators.
    pub init: NormalInit,
    /// Weigh triangles by area (default) rather than count them.
    pub area_weighted: bool,
    /// HBECVT: each generator's update (4.9) over its own boundary-enhanced Voronoi cluster
    /// (default; the thesis' algorithm step 2) or over all triangles ((4.9) as written). Over
    /// all triangles the generators are soft means, shrunk and tilted toward the other five;
    /// over the cluster the corner count varies less across random starts on five organic
    /// fixtures and ties on two, and two settings without a valid map get one
    /// (docs/polycube.md).
    #[serde(default = "cluster_sum")]
    pub harmonic_sum: HarmonicSum,
    /// Relative energy change to stop at.
    pub epsilon: f64,
    /// Iteration cap of each of the two stages.
    pub max_iterations: usize,
}

impl Default for NormalSegParams {
    fn default() -> Self {
        NormalSegParams {
            method: Method::Hbecvt,
            lambda: 0.1,
            omega: 2,
            init: NormalInit::Pca,
            area_weighted: true,
            harmonic_sum: HarmonicSum::Cluster,
            epsilon: 1e-4,
            max_iterations: 100,
        }
    }
}

fn cluster_sum() -> HarmonicSum {
    HarmonicSum::Cluster
}

/// The six axis directions, in cluster order of the PCA start: +X, −X, +Y, −Y, +Z, −Z.
pub const DIRECTION_NAMES: [&str; 6] = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];

/// A segmentation of the triangles into six direction clusters.
#[derive(Debug, Clone, Serialize)]
pub struct NormalSegmentation {
    /// Direction of every triangle, 0..6 (see [`DIRECTION_NAMES`]; 2a and 2a+1 are opposite).
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// The frame the directions refer to (rows: X, Y, Z; right-handed).
    pub frame: [[f64; 3]; 3],
    /// Generator of each direction (a mean of unit normals, so shorter than 1).
    pub generators: [[f64; 3]; 6],
    /// CVT energy (4.2) per iteration, then (HBECVT) the harmonic energy (4.6) per iteration.
    pub cvt_energy: Vec<f64>,
    /// HBECVT energy (4.6) per iteration (empty for CVT).
    pub hbecvt_energy: Vec<f64>,
    /// CVT iterations and HBECVT iterations.
    pub iterations: [usize; 2],
    /// Whether the last stage met ε before its cap.
    pub converged: bool,
    /// Triangles left next to a triangle of the opposite direction (0 unless some triangle had
    /// no admissible cluster).
    pub opposite_contacts: usize,
}

/// The unit outward normals of a closed surface and its topology (errors name the problem:
/// open, non-manifold, degenerate or inconsistently oriented).
pub fn outward_normals(mesh: &TriMesh) -> Result<(Vec<[f64; 3]>, Topology), MeshSegError> {
    let topo = validate_closed_surface(mesh)?;
    let mut normals = mesh.face_normals()?;
    if mesh.signed_volume() < 0.0 {
        normals.iter_mut().for_each(|n| *n = n.map(|v| -v));
    }
    Ok((normals, topo))
}

/// Segments `mesh` (closed, oriented) into six direction clusters.
pub fn segment_normals(mesh: &TriMesh, p: &NormalSegParams) -> Result<NormalSegmentation, MeshSegError> {
    if !(p.lambda >= 0.0) || !p.lambda.is_finite() {
        return Err(invalid("lambda", format!("{} (must be ≥ 0)", p.lambda)));
    }
    if p.omega == 0 || p.omega > 10 {
        return Err(invalid("omega", format!("{} (must be 1..=10)", p.omega)));
    }
    let (normals, topo) = outward_normals(mesh)?;
    let n = normals.len();
    if n < 6 {
        return Err(invalid("mesh", format!("{n} triangles cannot make six clusters")));
    }
    let flat: Vec<f64> = normals.iter().flatten().copied().collect();
    let weights: Vec<f64> = if p.area_weighted {
        let a = mesh.face_areas();
        let mean = a.iter().sum::<f64>() / n as f64;
        a.iter().map(|x| x / mean).collect()
    } else {
        vec![1.0; n]
    };
    let points = Points::new(&flat, 3)?.with_weights(&weights)?;
    let (init, partners) = match p.init {
        NormalInit::Pca => {
            let frame = principal_frame(&normals, &weights);
            let g: Vec<f64> = (0..6).flat_map(|k| frame[k / 2].map(|v| if k % 2 == 0 { v } else { -v })).collect();
            (Init::Given(g), Partners::Fixed(vec![1, 0, 3, 2, 5, 4]))
        }
        NormalInit::Random { seed } => (Init::Random { seed }, Partners::MostOpposite),
    };
    let contacts = csr(&face_rings(mesh, &topo, 1), n)?;
    let exclusion = Exclusion { contacts, partners: partners.clone() };
    let base = CvtParams {
        clusters: 6,
        model: Model::Classic,
        lambda: 0.0,
        init,
        epsilon: p.epsilon,
        max_iterations: p.max_iterations,
        ..Default::default()
    };
    let cvt = cvt_core::run_excluding(&points, &Neighbourhood::None, &base, &exclusion, &Silent)?;
    let mut out = cvt.clone();
    let mut hbecvt_energy = Vec::new();
    if p.method == Method::Hbecvt {
        let rings = Neighbourhood::Csr(csr(&face_rings(mesh, &topo, p.omega), n)?);
        let hp = CvtParams {
            model: Model::Harmonic,
            // (4.4) adds λñ; the engine adds 2·(its λ)·ñ.
            lambda: 0.5 * p.lambda,
            init: Init::Given(cvt.generators.clone()),
            harmonic_sum: p.harmonic_sum,
            ..base
        };
        out = cvt_core::run_excluding(&points, &rings, &hp, &exclusion, &Silent)?;
        hbecvt_energy = out.energy.clone();
    }
    let pairs = match &partners {
        Partners::Fixed(v) => v.clone(),
        Partners::MostOpposite => cvt_core::opposite_pairs(&out.generators, 3, 6),
    };
    let gens: Vec<[f64; 3]> = (0..6).map(|k| [0, 1, 2].map(|j| out.generators[3 * k + j])).collect();
    // The frame from the clusters' weighted mean normals (hard means): HBECVT's harmonic
    // generators are harmonically weighted (under HarmonicSum::All, over all triangles:
    // shrunk and tilted toward the others).
    let mut means = [[0.0f64; 3]; 6];
    for ((nrm, &w), &l) in normals.iter().zip(&weights).zip(&out.labels) {
        means[l as usize] = geometry::vec3::add(means[l as usize], geometry::vec3::scale(*nrm, w));
    }
    let (frame, direction) = frame_and_directions(&means, &pairs);
    let labels: Vec<u32> = out.labels.iter().map(|&l| direction[l as usize]).collect();
    let mut generators = [[0.0; 3]; 6];
    for (k, g) in gens.iter().enumerate() {
        generators[direction[k] as usize] = *g;
    }
    let opposite_contacts =
        (0..n).filter(|&i| exclusion.contacts.row(i).iter().any(|&j| labels[j as usize] == labels[i] ^ 1)).count();
    Ok(NormalSegmentation {
        labels,
        frame,
        generators,
        cvt_energy: cvt.energy,
        hbecvt_energy,
        iterations: [cvt.iterations, if p.method == Method::Hbecvt { out.iterations } else { 0 }],
        converged: out.converged,
        opposite_contacts,
    })
}

fn csr(c: &geometry::Csr, n: usize) -> Result<CsrNeighbourhood, MeshSegError> {
    Ok(CsrNeighbourhood::new(n, &c.offsets, &c.indices)?)
}

/// The principal axes of the weighted normals (eigenvectors of Σ w n nᵀ, largest first).
pub fn principal_frame(normals: &[[f64; 3]], weights: &[f64]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (n, &w) in normals.iter().zip(weights) {
        for r in 0..3 {
            for c in 0..3 {
                m[r][c] += w * n[r] * n[c];
            }
        }
    }
    sym3_eigen(m).1
}

/// The polycube frame and the direction (0..6) of each cluster. Each opposite pair (k, q) of
/// cluster mean normals gives an axis a = (g_k − g_q)/|g_k − g_q|; the frame is the rotation nearest to the three
/// axes (the polar factor of [a₁ a₂ a₃]), so the directions are where the clusters actually
/// went, not where they started. Pairs take the axes in the order of their first cluster;
/// the first cluster of a pair is the + direction, the third axis is flipped (with its pair's
/// signs) if needed for a right-handed frame.
fn frame_and_directions(gens: &[[f64; 3]], pairs: &[u32]) -> ([[f64; 3]; 3], [u32; 6]) {
    let reps: Vec<usize> = (0..6).filter(|&k| pairs[k] as usize > k).collect();
    let axes: Vec<[f64; 3]> = reps
        .iter()
        .map(|&k| {
            let d = geometry::vec3::sub(gens[k], gens[pairs[k] as usize]);
            if dot(d, d) > 0.0 { normalize(d) } else { d }
        })
        .collect();
    let mut frame = polar_frame([axes[0], axes[1], axes[2]]);
    let mut flip3 = false;
    if dot(geometry::vec3::cross(frame[0], frame[1]), frame[2]) < 0.0 {
        frame[2] = frame[2].map(|v| -v);
        flip3 = true;
    }
    let mut direction = [0u32; 6];
    for (r, &k) in reps.iter().enumerate() {
        let flip = u32::from(r == 2 && flip3);
        direction[k] = 2 * r as u32 + flip;
        direction[pairs[k] as usize] = 2 * r as u32 + 1 - flip;
    }
    (frame, direction)
}

/// The orthonormal frame nearest to three vectors (rows): R = A (AᵀA)^(-1/2) with A's columns
/// the vectors; the vectors of R are returned as rows again.
fn polar_frame(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    // S = AᵀA with A = [a0 a1 a2] as columns: S_ij = a_i · a_j.
    let s = [0, 1, 2].map(|i| [0, 1, 2].map(|j| dot(a[i], a[j])));
    let (vals, vecs) = sym3_eigen(s);
    // S^(-1/2) = Σ_k v_k v_kᵀ / √λ_k.
    let mut inv = [[0.0; 3]; 3];
    for k in 0..3 {
        let w = 1.0 / vals[k].max(1e-12).sqrt();
        for i in 0..3 {
            for j in 0..3 {
                inv[i][j] += w * vecs[k][i] * vecs[k][j];
            }
        }
    }
    // Column j of R = Σ_i a_i inv[i][j].
    [0, 1, 2].map(|j| {
        let mut c = [0.0; 3];
        for i in 0..3 {
            for r in 0..3 {
                c[r] += a[i][r] * inv[i][j];
            }
        }
        c
    })
}
