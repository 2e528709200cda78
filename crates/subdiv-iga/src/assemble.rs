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
use serde::Serialize;

use crate::box_spline::regular_basis;
use crate::error::SubdivError;
use crate::irregular::IrregularPatch;
use crate::patch::HalfEdges;
use crate::quadrature::rule;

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

/// Assembled matrices as triplets (i, j, value) over the control vertices, duplicates to be
/// summed; C and M^L share one (i, j) list, in face order.
#[derive(Debug, Clone)]
pub struct Operators {
    /// Number of control vertices.
    pub n: usize,
    /// Row and column of every triplet.
    pub index: Vec<(u32, u32)>,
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

/// Assembles C and M^L of the Loop limit surface of `mesh` (the control mesh).
pub fn assemble(mesh: &TriMesh, p: &AssemblyParams) -> Result<Operators, SubdivError> {
    if p.levels == 0 || p.levels > 30 {
        return Err(SubdivError::InvalidParameter { name: "levels", message: format!("{} (1 to 30)", p.levels) });
    }
    let topo = geometry::Topology::new(mesh)?;
    topo.require_closed_manifold(mesh)?;
    geometry::validate::check_finite(&mesh.positions)?;
    let he = HalfEdges::new(mesh);
    let valence = |v: u32| topo.vertex_vertices.row(v as usize).len();
    let mut cache = HashMap::new();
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
    let (mut index, mut mass, mut stiffness, mut slo) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut area = 0.0;
    for (f, &[a, b, c]) in mesh.triangles.iter().enumerate() {
        let rots = [[a, b, c], [b, c, a], [c, a, b]];
        let extraordinary: Vec<usize> = (0..3).filter(|&i| valence(rots[i][0]) != 6).collect();
        if extraordinary.len() > 1 {
            return Err(SubdivError::TwoExtraordinary { face: f });
        }
        let tri = rots[extraordinary.first().copied().unwrap_or(0)];
        let net = he.net(tri).ok_or(SubdivError::TwoExtraordinary { face: f })?;
        let n = net.len() - 6;
        samples(n, p, &mut cache)?;
        let kk = net.len();
        let mut cl = vec![0.0; kk * kk];
        let mut ml = vec![0.0; kk * kk];
        let mut sl = vec![0.0; if p.slo.is_some() { kk * kk } else { 0 }];
        for s in &cache[&n] {
            let (mut xu, mut xv, mut xuu, mut xuv, mut xvv) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
            for (i, &g) in net.iter().enumerate() {
                let x = mesh.positions[g as usize];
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
            let h = p.slo.map(|weight| {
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
            for i in 0..kk {
                let (ci, ui, vi) = (s.value[i], s.du[i], s.dv[i]);
                // G⁻¹∇φ_i.
                let (gi1, gi2) = (i11 * ui + i12 * vi, i12 * ui + i22 * vi);
                for j in 0..kk {
                    cl[i * kk + j] += wq * ci * s.value[j];
                    ml[i * kk + j] += wq * (gi1 * s.du[j] + gi2 * s.dv[j]);
                }
                if let Some([h11, h12, h22]) = h {
                    let (hi1, hi2) = (h11 * ui + h12 * vi, h12 * ui + h22 * vi);
                    for j in 0..kk {
                        sl[i * kk + j] += wq * (hi1 * s.du[j] + hi2 * s.dv[j]);
                    }
                }
            }
        }
        for i in 0..kk {
            for j in 0..kk {
                index.push((net[i], net[j]));
                mass.push(cl[i * kk + j]);
                stiffness.push(ml[i * kk + j]);
                if !sl.is_empty() {
                    slo.push(sl[i * kk + j]);
                }
            }
        }
    }
    Ok(Operators { n: mesh.num_vertices(), index, mass, stiffness, slo, area })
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
    let s = &refined.matrix;
    let (mut index, mut mass, mut stiffness, mut slo) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (t, &(i, j)) in fine.index.iter().enumerate() {
        for (a, wa) in s.row(i as usize) {
            for (b, wb) in s.row(j as usize) {
                index.push((a, b));
                mass.push(wa * wb * fine.mass[t]);
                stiffness.push(wa * wb * fine.stiffness[t]);
                if !fine.slo.is_empty() {
                    slo.push(wa * wb * fine.slo[t]);
                }
            }
        }
    }
    Ok(Operators { n: mesh.num_vertices(), index, mass, stiffness, slo, area: fine.area })
}

impl Operators {
    /// The SLO stiffness as a dense n × n row-major matrix (empty when not assembled).
    pub fn dense_slo(&self) -> Vec<f64> {
        let n = self.n;
        if self.slo.is_empty() {
            return Vec::new();
        }
        let mut m = vec![0.0; n * n];
        for (t, &(i, j)) in self.index.iter().enumerate() {
            m[i as usize * n + j as usize] += self.slo[t];
        }
        m
    }

    /// Dense n × n matrices (C, M^L), row-major, for small problems and tests.
    pub fn dense(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let (mut c, mut m) = (vec![0.0; n * n], vec![0.0; n * n]);
        for (t, &(i, j)) in self.index.iter().enumerate() {
            c[i as usize * n + j as usize] += self.mass[t];
            m[i as usize * n + j as usize] += self.stiffness[t];
        }
        (c, m)
    }
}
