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
use crate::irregular::{IrregularPatch, PatchBasis};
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
    /// The third stiffness — the SLO's, or an [`Integrand`]'s — when asked for (empty otherwise).
    pub slo: Vec<f64>,
    /// An [`Integrand`]'s loads ∫ φ_i f_k dA, n × k row-major (empty without one).
    pub loads: Vec<f64>,
    /// Area of the limit surface, Σ C_ij.
    pub area: f64,
}

/// The limit surface's first and second fundamental forms at a quadrature point, in the
/// (sub-)patch's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointForms {
    /// First form [g11, g12, g22].
    pub g: [f64; 3],
    /// det G.
    pub det: f64,
    /// G⁻¹ as [g^11, g^12, g^22].
    pub ginv: [f64; 3],
    /// Unit normal xu × xv / |xu × xv|.
    pub normal: [f64; 3],
    /// Second form [b11, b12, b22] = n · [xuu, xuv, xvv].
    pub b: [f64; 3],
}

impl PointForms {
    /// Mean curvature, Gaussian curvature and principal curvatures κ₁ ≥ κ₂ of the shape
    /// operator −G⁻¹B (the [`crate::evaluate`] convention: 1/R on an outward sphere).
    pub fn curvatures(&self) -> (f64, f64, [f64; 2]) {
        let [i11, i12, i22] = self.ginv;
        let [b11, b12, b22] = self.b;
        let h = -0.5 * (i11 * b11 + 2.0 * i12 * b12 + i22 * b22);
        let k = (b11 * b22 - b12 * b12) / self.det;
        let d = (h * h - k).max(0.0).sqrt();
        (h, k, [h + d, h - d])
    }
}

/// What a caller integrates over the limit surface besides C and M^L: a third stiffness
/// ∫ ∂φ_iᵀ M ∂φ_j √g du dv with its 2×2 metric M, and loads ∫ φ_i f_k dA. M must transform like
/// G⁻¹ under a change of patch coordinates (sub-patches of an irregular patch have their own).
pub trait Integrand: Sync {
    /// Loads per basis function.
    fn loads(&self) -> usize;
    /// The metric [m11, m12, m22] at a point, writing the load integrands f_k into `loads`.
    fn eval(&self, p: &PointForms, loads: &mut [f64]) -> [f64; 3];
}

/// The SLO as an [`Integrand`].
struct Slo {
    weight: SloWeight,
    epsilon: f64,
}

impl Integrand for Slo {
    fn loads(&self) -> usize {
        0
    }

    fn eval(&self, p: &PointForms, _: &mut [f64]) -> [f64; 3] {
        let [b11, b12, b22] = p.b;
        match self.weight {
            SloWeight::Curvature => {
                // adj(B) G adj(B) / g², adj(B) = [[b22, −b12], [−b12, b11]].
                let t = sandwich([b22, -b12, b11], p.g);
                t.map(|x| x / (p.det * p.det))
            }
            SloWeight::One { .. } => {
                // (B G⁻¹ B + ε² G)⁻¹.
                let t = sandwich(p.b, p.ginv);
                let e2 = self.epsilon * self.epsilon;
                let [g11, g12, g22] = p.g;
                let (q11, q12, q22) = (t[0] + e2 * g11, t[1] + e2 * g12, t[2] + e2 * g22);
                let dq = q11 * q22 - q12 * q12;
                [q22 / dq, -q12 / dq, q11 / dq]
            }
        }
    }
}

/// One quadrature point's basis over a net: values and first derivatives in the (sub-)patch's
/// coordinates, and the weight.
struct Sample {
    w: f64,
    b: PatchBasis,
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
            out.push(Sample { w, b: PatchBasis::from(regular_basis(u, v)) });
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
                        b: PatchBasis {
                            value: z.clone(),
                            du: z.clone(),
                            dv: z.clone(),
                            duu: z.clone(),
                            duv: z.clone(),
                            dvv: z,
                        },
                    };
                    for row in 0..12 {
                        for c in 0..kk {
                            let x = wmat[row * kk + c];
                            s.b.value[c] += b.value[row] * x;
                            s.b.du[c] += b.du[row] * x;
                            s.b.dv[c] += b.dv[row] * x;
                            s.b.duu[c] += b.duu[row] * x;
                            s.b.duv[c] += b.duv[row] * x;
                            s.b.dvv[c] += b.dvv[row] * x;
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
pub fn sandwich(a: [f64; 3], m: [f64; 3]) -> [f64; 3] {
    let (a11, a12, a22) = (a[0], a[1], a[2]);
    let (t11, t12, t21, t22) =
        (a11 * m[0] + a12 * m[1], a11 * m[1] + a12 * m[2], a12 * m[0] + a22 * m[1], a12 * m[1] + a22 * m[2]);
    [t11 * a11 + t12 * a12, t11 * a12 + t12 * a22, t21 * a12 + t22 * a22]
}

/// One face's element matrices (K × K over its net, row-major), loads (K × k) and area.
struct Element {
    mass: Vec<f64>,
    stiffness: Vec<f64>,
    slo: Vec<f64>,
    loads: Vec<f64>,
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
    extra: Option<&dyn Integrand>,
) -> Result<Element, SubdivError> {
    let kk = net.len();
    let nl = extra.map_or(0, |e| e.loads());
    let mut cl = vec![0.0; kk * kk];
    let mut ml = vec![0.0; kk * kk];
    let mut sl = vec![0.0; if extra.is_some() { kk * kk } else { 0 }];
    let mut loads = vec![0.0; kk * nl];
    let mut point_loads = vec![0.0; nl];
    let mut area = 0.0;
    for s in samples {
        let (mut xu, mut xv, mut xuu, mut xuv, mut xvv) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
        for (i, &g) in net.iter().enumerate() {
            let x = positions[g as usize];
            for k in 0..3 {
                xu[k] += s.b.du[i] * x[k];
                xv[k] += s.b.dv[i] * x[k];
                if extra.is_some() {
                    xuu[k] += s.b.duu[i] * x[k];
                    xuv[k] += s.b.duv[i] * x[k];
                    xvv[k] += s.b.dvv[i] * x[k];
                }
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
        // The third stiffness' metric, when asked for.
        let h = match extra {
            Some(e) => {
                let normal = cross(xu, xv).map(|x| x / sqrt_g);
                let forms = PointForms {
                    g: [g11, g12, g22],
                    det,
                    ginv: [i11, i12, i22],
                    normal,
                    b: [dot(normal, xuu), dot(normal, xuv), dot(normal, xvv)],
                };
                let m = e.eval(&forms, &mut point_loads);
                if !m.iter().chain(&point_loads).all(|x| x.is_finite()) {
                    return Err(SubdivError::DegenerateLimitSurface { face: f });
                }
                Some(m)
            }
            None => None,
        };
        // The upper triangle (j ≥ i) only; mirrored below.
        for i in 0..kk {
            let (ci, ui, vi) = (wq * s.b.value[i], wq * s.b.du[i], wq * s.b.dv[i]);
            // G⁻¹∇φ_i (weighted).
            let (gi1, gi2) = (i11 * ui + i12 * vi, i12 * ui + i22 * vi);
            let r = i * kk + i..(i + 1) * kk;
            let (val, du, dv) = (&s.b.value[i..], &s.b.du[i..], &s.b.dv[i..]);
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
                for (l, &f) in loads[i * nl..(i + 1) * nl].iter_mut().zip(&point_loads) {
                    *l += ci * f;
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
    Ok(Element { mass: cl, stiffness: ml, slo: sl, loads, area })
}

/// The topology half of assembly, built once per mesh connectivity: every face's patch net, the
/// quadrature samples per valence and the CSR pattern — or, when some face has two or three
/// extraordinary vertices, the once-refined connectivity with its subdivision matrix S and its
/// own plan. A flow that moves the vertices reassembles from the same plan.
#[derive(Debug)]
pub struct Plan {
    n: usize,
    nets: Vec<Vec<u32>>,
    samples: HashMap<usize, Vec<Sample>>,
    pattern: Pattern,
    /// Per face, the pattern slot of every (i, j) pair of its net, row-major: the scatter of
    /// the element matrices without a search.
    slots: Vec<Vec<u32>>,
    refined: Option<(crate::subdivide::SparseRows, Box<Plan>)>,
}

impl std::fmt::Debug for Sample {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sample").field("w", &self.w).field("basis", &self.b.value.len()).finish()
    }
}

impl Plan {
    /// The plan of `mesh`'s connectivity, refining once when a patch has two or more
    /// extraordinary vertices and `refine` allows it (otherwise that is an error naming the face).
    pub fn new(mesh: &TriMesh, p: &AssemblyParams, refine: bool) -> Result<Plan, SubdivError> {
        if p.levels == 0 || p.levels > 30 {
            return Err(SubdivError::InvalidParameter { name: "levels", message: format!("{} (1 to 30)", p.levels) });
        }
        let topo = geometry::Topology::new(mesh)?;
        topo.require_closed_manifold(mesh)?;
        crate::error::require_no_isolated(&topo)?;
        let he = HalfEdges::new(mesh);
        let valence = |v: u32| topo.vertex_vertices.row(v as usize).len();
        let mut nets = Vec::with_capacity(mesh.num_faces());
        for (f, &[a, b, c]) in mesh.triangles.iter().enumerate() {
            let rots = [[a, b, c], [b, c, a], [c, a, b]];
            let extraordinary: Vec<usize> = (0..3).filter(|&i| valence(rots[i][0]) != 6).collect();
            let net =
                if extraordinary.len() > 1 { None } else { he.net(rots[extraordinary.first().copied().unwrap_or(0)]) };
            match net {
                Some(net) => nets.push(net),
                None if refine => {
                    let r = crate::subdivide::subdivide(mesh)?;
                    let fine = Plan::new(&r.mesh, p, false)?;
                    return Ok(Plan {
                        n: mesh.num_vertices(),
                        nets: Vec::new(),
                        samples: HashMap::new(),
                        pattern: Pattern::diagonal(0),
                        slots: Vec::new(),
                        refined: Some((r.matrix, Box::new(fine))),
                    });
                }
                None => return Err(SubdivError::TwoExtraordinary { face: f }),
            }
        }
        let mut cache = HashMap::new();
        for net in &nets {
            samples(net.len() - 6, p, &mut cache)?;
        }
        let pattern = Pattern::from_cliques(mesh.num_vertices(), &nets);
        // Every pair of a net is in the pattern by construction.
        let slots = nets
            .iter()
            .map(|net| {
                net.iter()
                    .flat_map(|&a| net.iter().map(move |&b| (a, b)))
                    .map(|(a, b)| pattern.find(a, b).map_or(u32::MAX, |k| k as u32))
                    .collect()
            })
            .collect();
        Ok(Plan { n: mesh.num_vertices(), nets, samples: cache, pattern, slots, refined: None })
    }

    /// Whether the plan assembles on the once-refined connectivity.
    pub fn is_refined(&self) -> bool {
        self.refined.is_some()
    }

    /// The subdivision matrix S (fine × coarse) when the plan works on the refined connectivity.
    pub fn refinement(&self) -> Option<&crate::subdivide::SparseRows> {
        self.refined.as_ref().map(|(s, _)| s)
    }

    /// Like [`Plan::assemble`] but without the projection: on a refined plan, the operators of
    /// the refined connectivity at S·`positions` (its loads on the fine vertices too). A solver
    /// that only needs products applies A₀x = Sᵀ(A₁(Sx)), cheaper than forming SᵀA₁S.
    pub fn assemble_fine(
        &self,
        positions: &[[f64; 3]],
        extra: Option<&dyn Integrand>,
    ) -> Result<Operators, SubdivError> {
        match &self.refined {
            Some((s, fine)) => {
                if positions.len() != self.n {
                    return Err(SubdivError::InvalidParameter {
                        name: "positions",
                        message: format!("{} points for a plan of {} vertices", positions.len(), self.n),
                    });
                }
                geometry::validate::check_finite(positions)?;
                fine.assemble(&s.apply(positions), extra)
            }
            None => self.assemble(positions, extra),
        }
    }

    /// Assembles C, M^L and, with an integrand, its stiffness and loads at the control points
    /// `positions` (the connectivity of [`Plan::new`]); through the refined connectivity the
    /// matrices are projected, C₀ = SᵀC₁S, and the loads, b₀ = Sᵀb₁ (exact: φ⁰ = Sᵀφ¹).
    pub fn assemble(&self, positions: &[[f64; 3]], extra: Option<&dyn Integrand>) -> Result<Operators, SubdivError> {
        if positions.len() != self.n {
            return Err(SubdivError::InvalidParameter {
                name: "positions",
                message: format!("{} points for a plan of {} vertices", positions.len(), self.n),
            });
        }
        geometry::validate::check_finite(positions)?;
        if let Some((s, fine)) = &self.refined {
            let fine_ops = fine.assemble(&s.apply(positions), extra)?;
            let mut values: Vec<&[f64]> = vec![&fine_ops.mass, &fine_ops.stiffness];
            if !fine_ops.slo.is_empty() {
                values.push(&fine_ops.slo);
            }
            let (pattern, mut out) = fine_ops.pattern.project(&values, s);
            let slo = if out.len() == 3 { out.pop().unwrap_or_default() } else { Vec::new() };
            let stiffness = out.pop().unwrap_or_default();
            let mass = out.pop().unwrap_or_default();
            let nl = extra.map_or(0, |e| e.loads());
            let mut loads = vec![0.0; self.n * nl];
            for i in 0..s.rows() {
                for (a, w) in s.row(i) {
                    for k in 0..nl {
                        loads[a as usize * nl + k] += w * fine_ops.loads[i * nl + k];
                    }
                }
            }
            return Ok(Operators { n: self.n, pattern, mass, stiffness, slo, loads, area: fine_ops.area });
        }
        let pattern = self.pattern.clone();
        let nnz = pattern.nnz();
        let nl = extra.map_or(0, |e| e.loads());
        let (mut mass, mut stiffness) = (vec![0.0; nnz], vec![0.0; nnz]);
        let mut slo = vec![0.0; if extra.is_some() { nnz } else { 0 }];
        let mut loads = vec![0.0; self.n * nl];
        let mut area = 0.0;
        for (c, chunk) in self.nets.chunks(CHUNK).enumerate() {
            let elements: Vec<Element> = chunk
                .par_iter()
                .enumerate()
                .map(|(k, net)| element(positions, c * CHUNK + k, net, &self.samples[&(net.len() - 6)], extra))
                .collect::<Result<_, _>>()?;
            for (k, (net, e)) in chunk.iter().zip(elements).enumerate() {
                area += e.area;
                for (i, &a) in net.iter().enumerate() {
                    for l in 0..nl {
                        loads[a as usize * nl + l] += e.loads[i * nl + l];
                    }
                }
                let slots = &self.slots[c * CHUNK + k];
                for (ij, &slot) in slots.iter().enumerate() {
                    let slot = slot as usize;
                    mass[slot] += e.mass[ij];
                    stiffness[slot] += e.stiffness[ij];
                }
                if !slo.is_empty() {
                    for (ij, &slot) in slots.iter().enumerate() {
                        slo[slot as usize] += e.slo[ij];
                    }
                }
            }
        }
        Ok(Operators { n: self.n, pattern, mass, stiffness, slo, loads, area })
    }
}

/// The SLO integrand of `p`, if any, with ε scaled to the mesh.
fn slo_integrand(mesh: &TriMesh, p: &AssemblyParams) -> Result<Option<Slo>, SubdivError> {
    Ok(match p.slo {
        Some(weight @ SloWeight::One { epsilon_rel }) => {
            if !(epsilon_rel > 0.0) || !epsilon_rel.is_finite() {
                return Err(SubdivError::InvalidParameter {
                    name: "epsilon_rel",
                    message: format!("{epsilon_rel} (positive: Φ = 1 needs a regularisation where K = 0)"),
                });
            }
            Some(Slo { weight, epsilon: epsilon_rel / (mesh.area() / (4.0 * std::f64::consts::PI)).sqrt() })
        }
        Some(weight) => Some(Slo { weight, epsilon: 0.0 }),
        None => None,
    })
}

/// Assembles C and M^L (and M^S when asked) of the Loop limit surface of `mesh` (the control
/// mesh), in parallel over faces.
pub fn assemble(mesh: &TriMesh, p: &AssemblyParams) -> Result<Operators, SubdivError> {
    let slo = slo_integrand(mesh, p)?;
    Plan::new(mesh, p, false)?.assemble(&mesh.positions, slo.as_ref().map(|s| s as &dyn Integrand))
}

/// Assembles C and M^L over the control vertices of `mesh` when patches may have two or three
/// extraordinary vertices: the topology is refined once (every refined patch has at most one),
/// the matrices are assembled there and projected back, C₀ = Sᵀ C₁ S (exact: the coarse basis
/// functions are φ⁰ = Sᵀ φ¹ on the same limit surface). Meshes that need no refinement are
/// assembled directly.
pub fn assemble_any(mesh: &TriMesh, p: &AssemblyParams) -> Result<Operators, SubdivError> {
    let plan = Plan::new(mesh, p, true)?;
    // Φ = 1's ε is scaled by the area of the mesh assembled on: the refined one when refined
    // (as the eigenvalues of the shared meshes were measured with).
    let slo = match plan.refinement() {
        Some(_) if matches!(p.slo, Some(SloWeight::One { .. })) => {
            slo_integrand(&crate::subdivide::subdivide(mesh)?.mesh, p)?
        }
        _ => slo_integrand(mesh, p)?,
    };
    plan.assemble(&mesh.positions, slo.as_ref().map(|s| s as &dyn Integrand))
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
