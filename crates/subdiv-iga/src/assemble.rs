//! Isogeometric assembly on the Loop limit surface (thesis (6.7)): the mass matrix C and the
//! Laplace–Beltrami stiffness M^L over the control vertices' basis functions,
//!
//!   C_ij = ∫ φ_i φ_j dA,   M^L_ij = ∫ ∇φ_iᵀ G⁻¹ ∇φ_j dA,   dA = √det G du dv,
//!
//! with G the first fundamental form. Regular patches take one Gauss rule; a patch with an
//! extraordinary vertex is split into its regular sub-patches of levels 1 … ℓ and each takes the
//! rule in its own coordinates (both integrands are invariant under reparametrisation, so no
//! scale factors enter); the innermost triangle of area 4^−ℓ of the patch is left out (ℓ = 10:
//! 1e-6 of one patch).
//!
//! Every patch must have at most one extraordinary vertex: refine the mesh once
//! ([`crate::subdivide::subdivide`]) when it does not (the error names the face).

use std::collections::HashMap;

use geometry::TriMesh;
use geometry::vec3::{cross, dot, norm};
use rayon::prelude::*;
use serde::Serialize;

use crate::box_spline::regular_basis;
use crate::error::SubdivError;
use crate::irregular::IrregularPatch;
use crate::patch::HalfEdges;
use crate::quadrature::rule;
use crate::sparse::Pattern;

/// The weight Φ of the shape operator's Laplacian (SLO, thesis (5.2)/(6.5)):
/// ⟨♦f, ♦h⟩ = Φ² ∇fᵀ B⁻¹ G B⁻¹ ∇h with B the second fundamental form.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "phi", rename_all = "kebab-case")]
pub enum SloWeight {
    /// Φ = K (Gaussian curvature): Φ²B⁻¹GB⁻¹ = adj(B) G adj(B) / (det G)², regular everywhere,
    /// zero where K = 0.
    Curvature,
    /// Φ = 1: B⁻¹GB⁻¹ = (B G⁻¹ B)⁻¹, singular where K = 0 (planes, cylinders), regularised as
    /// (B G⁻¹ B + ε² G)⁻¹ — 1/κ² becomes 1/(κ² + ε²) in the principal frame — with
    /// ε = `epsilon_rel` / ℓ, ℓ = √(area / 4π) of the control mesh.
    One {
        /// ε relative to the mesh's size.
        epsilon_rel: f64,
    },
}

/// Assembly parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct AssemblyParams {
    /// Gauss points per (sub-)patch: 6 (the thesis), 12 or 16.
    pub quadrature_points: usize,
    /// Sub-patch levels ℓ of an irregular patch.
    pub levels: u32,
    /// Also assemble the SLO stiffness with this weight.
    pub slo: Option<SloWeight>,
}

impl Default for AssemblyParams {
    fn default() -> Self {
        AssemblyParams { quadrature_points: 6, levels: 10, slo: None }
    }
}

/// Assembled matrices over the control vertices, sharing one CSR pattern.
#[derive(Debug, Clone)]
pub struct Operators {
    /// Number of control vertices.
    pub n: usize,
    /// The pairs of control vertices of a common patch.
    pub pattern: Pattern,
    /// Mass matrix values.
    pub mass: Vec<f64>,
    /// LBO stiffness values.
    pub stiffness: Vec<f64>,
    /// SLO stiffness values, when asked for (empty otherwise).
    pub slo: Vec<f64>,
    /// Area of the limit surface, Σ C_ij.
    pub area: f64,
}

/// One quadrature point's basis over a net: values and first derivatives in the (sub-)patch's
/// coordinates, and the weight.
struct Sample {
    w: f64,
    value: Vec<f64>,
    du: Vec<f64>,
    dv: Vec<f64>,
    duu: Vec<f64>,
    duv: Vec<f64>,
    dvv: Vec<f64>,
}

/// The quadrature samples of a patch of valence N at P0 (6: regular), cached per valence.
fn samples(n: usize, p: &AssemblyParams, cache: &mut HashMap<usize, Vec<Sample>>) -> Result<(), SubdivError> {
    if cache.contains_key(&n) {
        return Ok(());
    }
    let r = rule(p.quadrature_points).ok_or(SubdivError::InvalidParameter {
        name: "quadrature_points",
        message: format!("{} (6, 12 or 16)", p.quadrature_points),
    })?;
    let mut out = Vec::new();
    if n == 6 {
        for (&[u, v], &w) in r.points.iter().zip(&r.weights) {
            let b = regular_basis(u, v);
            out.push(Sample {
                w,
                value: b.value.to_vec(),
                du: b.du.to_vec(),
                dv: b.dv.to_vec(),
                duu: b.duu.to_vec(),
                duv: b.duv.to_vec(),
                dvv: b.dvv.to_vec(),
            });
        }
    } else {
        let patch = IrregularPatch::new(n);
        let kk = patch.net_size();
        for level in 1..=p.levels {
            for k in 0..3 {
                let wmat = patch.sub_patch(level, k);
                for (&[u, v], &w) in r.points.iter().zip(&r.weights) {
                    let b = regular_basis(u, v);
                    let z = vec![0.0; kk];
                    let mut s = Sample {
                        w,
                        value: z.clone(),
                        du: z.clone(),
                        dv: z.clone(),
                        duu: z.clone(),
                        duv: z.clone(),
                        dvv: z,
                    };
                    for row in 0..12 {
                        for c in 0..kk {
                            let x = wmat[row * kk + c];
                            s.value[c] += b.value[row] * x;
                            s.du[c] += b.du[row] * x;
                            s.dv[c] += b.dv[row] * x;
                            s.duu[c] += b.duu[row] * x;
                            s.duv[c] += b.duv[row] * x;
                            s.dvv[c] += b.dvv[row] * x;
                        }
                    }
                    out.push(s);
                }
            }
        }
    }
    cache.insert(n, out);
    Ok(())
}

/// A·S·A for symmetric 2×2 matrices stored as [x11, x12, x22].
fn sandwich(a: [f64; 3], m: [f64; 3]) -> [f64; 3] {
    let (a11, a12, a22) = (a[0], a[1], a[2]);
    let (t11, t12, t21, t22) =
        (a11 * m[0] + a12 * m[1], a11 * m[1] + a12 * m[2], a12 * m[0] + a22 * m[1], a12 * m[1] + a22 * m[2]);
    [t11 * a11 + t12 * a12, t11 * a12 + t12 * a22, t21 * a12 + t22 * a22]
}

/// One face's element matrices (K × K over its net, row-major) and its area.
struct Element {
    mass: Vec<f64>,
    stiffness: Vec<f64>,
    slo: Vec<f64>,
    area: f64,
}

/// Faces assembled in parallel per chunk, then summed into the pattern in face order: the same
/// sums on any thread count, and the element matrices of one chunk at a time in memory.
const CHUNK: usize = 2048;

fn element(
    positions: &[[f64; 3]],
    f: usize,
    net: &[u32],
    samples: &[Sample],
    slo: Option<SloWeight>,
    epsilon: f64,
) -> Result<Element, SubdivError> {
    let kk = net.len();
    let mut cl = vec![0.0; kk * kk];
    let mut ml = vec![0.0; kk * kk];
    let mut sl = vec![0.0; if slo.is_some() { kk * kk } else { 0 }];
    let mut area = 0.0;
    for s in samples {
        let (mut xu, mut xv, mut xuu, mut xuv, mut xvv) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for (i, &g) in net.iter().enumerate() {
            let x = positions[g as usize];
            for k in 0..3 {
                xu[k] += s.du[i] * x[k];
                xv[k] += s.dv[i] * x[k];
                xuu[k] += s.duu[i] * x[k];
                xuv[k] += s.duv[i] * x[k];
                xvv[k] += s.dvv[i] * x[k];
            }
        }
        let (g11, g12, g22) = (dot(xu, xu), dot(xu, xv), dot(xv, xv));
        let det = g11 * g22 - g12 * g12;
        let sqrt_g = norm(cross(xu, xv));
        if !(det > 0.0) || !sqrt_g.is_finite() {
            return Err(SubdivError::DegenerateLimitSurface { face: f });
        }
        let wq = s.w * sqrt_g;
        area += wq;
        let (i11, i12, i22) = (g22 / det, -g12 / det, g11 / det);
        // The SLO's metric H (symmetric 2×2), when asked for.
        let h = slo.map(|weight| {
            let nrm = cross(xu, xv).map(|x| x / sqrt_g);
            let (b11, b12, b22) = (dot(nrm, xuu), dot(nrm, xuv), dot(nrm, xvv));
            match weight {
                SloWeight::Curvature => {
                    // adj(B) G adj(B) / g², adj(B) = [[b22, −b12], [−b12, b11]].
                    let t = sandwich([b22, -b12, b11], [g11, g12, g22]);
                    t.map(|x| x / (det * det))
                }
                SloWeight::One { .. } => {
                    // (B G⁻¹ B + ε² G)⁻¹.
                    let t = sandwich([b11, b12, b22], [i11, i12, i22]);
                    let e2 = epsilon * epsilon;
                    let (q11, q12, q22) = (t[0] + e2 * g11, t[1] + e2 * g12, t[2] + e2 * g22);
                    let dq = q11 * q22 - q12 * q12;
                    [q22 / dq, -q12 / dq, q11 / dq]
                }
            }
        });
        if let Some(hm) = h
            && !hm.iter().all(|x| x.is_finite())
        {
            return Err(SubdivError::DegenerateLimitSurface { face: f });
        }
        // The upper triangle (j ≥ i) only; mirrored below.
        for i in 0..kk {
            let (ci, ui, vi) = (wq * s.value[i], wq * s.du[i], wq * s.dv[i]);
            // G⁻¹∇φ_i (weighted).
            let (gi1, gi2) = (i11 * ui + i12 * vi, i12 * ui + i22 * vi);
            let r = i * kk + i..(i + 1) * kk;
            let (val, du, dv) = (&s.value[i..], &s.du[i..], &s.dv[i..]);
            for (((c, m), &x), (&a, &b)) in
                cl[r.clone()].iter_mut().zip(&mut ml[r.clone()]).zip(val).zip(du.iter().zip(dv))
            {
                *c += ci * x;
                *m += gi1 * a + gi2 * b;
            }
            if let Some([h11, h12, h22]) = h {
                let (hi1, hi2) = (h11 * ui + h12 * vi, h12 * ui + h22 * vi);
                for (m, (&a, &b)) in sl[r].iter_mut().zip(du.iter().zip(dv)) {
                    *m += hi1 * a + hi2 * b;
                }
            }
        }
    }
    for i in 0..kk {
        for j in 0..i {
            cl[i * kk + j] = cl[j * kk + i];
            ml[i * kk + j] = ml[j * kk + i];
            if !sl.is_empty() {
                sl[i * kk + j] = sl[j * kk + i];
            }
        }
    }
    Ok(Element { mass: cl, stiffness: ml, slo: sl, area })
}

/// Assembles C and M^L (and M^S when asked) of the Loop limit surface of `mesh` (the control
/// mesh), in parallel over faces.
pub fn assemble(mesh: &TriMesh, p: &AssemblyParams) -> Result<Operators, SubdivError> {
    if p.levels == 0 || p.levels > 30 {
        return Err(SubdivError::InvalidParameter { name: "levels", message: format!("{} (1 to 30)", p.levels) });
    }
    let topo = geometry::Topology::new(mesh)?;
    topo.require_closed_manifold(mesh)?;
    crate::error::require_no_isolated(&topo)?;
    geometry::validate::check_finite(&mesh.positions)?;
    let he = HalfEdges::new(mesh);
    let valence = |v: u32| topo.vertex_vertices.row(v as usize).len();
    let epsilon = match p.slo {
        Some(SloWeight::One { epsilon_rel }) => {
            if !(epsilon_rel > 0.0) || !epsilon_rel.is_finite() {
                return Err(SubdivError::InvalidParameter {
                    name: "epsilon_rel",
                    message: format!("{epsilon_rel} (positive: Φ = 1 needs a regularisation where K = 0)"),
                });
            }
            epsilon_rel / (mesh.area() / (4.0 * std::f64::consts::PI)).sqrt()
        }
        _ => 0.0,
    };
    let mut nets = Vec::with_capacity(mesh.num_faces());
    for (f, &[a, b, c]) in mesh.triangles.iter().enumerate() {
        let rots = [[a, b, c], [b, c, a], [c, a, b]];
        let extraordinary: Vec<usize> = (0..3).filter(|&i| valence(rots[i][0]) != 6).collect();
        if extraordinary.len() > 1 {
            return Err(SubdivError::TwoExtraordinary { face: f });
        }
        let tri = rots[extraordinary.first().copied().unwrap_or(0)];
        nets.push(he.net(tri).ok_or(SubdivError::TwoExtraordinary { face: f })?);
    }
    let mut cache = HashMap::new();
    for net in &nets {
        samples(net.len() - 6, p, &mut cache)?;
    }
    let pattern = Pattern::from_cliques(mesh.num_vertices(), &nets);
    let nnz = pattern.nnz();
    let (mut mass, mut stiffness) = (vec![0.0; nnz], vec![0.0; nnz]);
    let mut slo = vec![0.0; if p.slo.is_some() { nnz } else { 0 }];
    let mut area = 0.0;
    for (c, chunk) in nets.chunks(CHUNK).enumerate() {
        let elements: Vec<Element> = chunk
            .par_iter()
            .enumerate()
            .map(|(k, net)| element(&mesh.positions, c * CHUNK + k, net, &cache[&(net.len() - 6)], p.slo, epsilon))
            .collect::<Result<_, _>>()?;
        for (net, e) in chunk.iter().zip(elements) {
            let kk = net.len();
            area += e.area;
            for (i, &a) in net.iter().enumerate() {
                for (j, &b) in net.iter().enumerate() {
                    // Every pair of a net is in the pattern by construction.
                    let Some(slot) = pattern.find(a, b) else { continue };
                    mass[slot] += e.mass[i * kk + j];
                    stiffness[slot] += e.stiffness[i * kk + j];
                    if !slo.is_empty() {
                        slo[slot] += e.slo[i * kk + j];
                    }
                }
            }
        }
    }
    Ok(Operators { n: mesh.num_vertices(), pattern, mass, stiffness, slo, area })
}

/// Assembles C and M^L over the control vertices of `mesh` when patches may have two or three
/// extraordinary vertices: the topology is refined once (every refined patch has at most one),
/// the matrices are assembled there and projected back, C₀ = Sᵀ C₁ S (exact: the coarse basis
/// functions are φ⁰ = Sᵀ φ¹ on the same limit surface). Meshes that need no refinement are
/// assembled directly.
pub fn assemble_any(mesh: &TriMesh, p: &AssemblyParams) -> Result<Operators, SubdivError> {
    match assemble(mesh, p) {
        Err(SubdivError::TwoExtraordinary { .. }) => {}
        other => return other,
    }
    let refined = crate::subdivide::subdivide(mesh)?;
    let fine = assemble(&refined.mesh, p)?;
    let mut values: Vec<&[f64]> = vec![&fine.mass, &fine.stiffness];
    if !fine.slo.is_empty() {
        values.push(&fine.slo);
    }
    let (pattern, mut out) = fine.pattern.project(&values, &refined.matrix);
    let slo = if out.len() == 3 { out.pop().unwrap_or_default() } else { Vec::new() };
    let stiffness = out.pop().unwrap_or_default();
    let mass = out.pop().unwrap_or_default();
    Ok(Operators { n: mesh.num_vertices(), pattern, mass, stiffness, slo, area: fine.area })
}

impl Operators {
    /// The SLO stiffness as a dense n × n row-major matrix (empty when not assembled).
    pub fn dense_slo(&self) -> Vec<f64> {
        if self.slo.is_empty() { Vec::new() } else { self.pattern.dense(&self.slo) }
    }

    /// Dense n × n matrices (C, M^L), row-major, for small problems and tests.
    pub fn dense(&self) -> (Vec<f64>, Vec<f64>) {
        (self.pattern.dense(&self.mass), self.pattern.dense(&self.stiffness))
    }
}
