//! The smallest eigenpairs of a surface's LBO or SLO, from a mesh to checked modes: geometry
//! (fitted or as the control mesh), assembly, the dense solver below [`DENSE_BELOW`] unknowns
//! and the certified sparse solver above, residuals, and the modes' values at the input
//! vertices.

use std::time::Instant;

use geometry::{Topology, TriMesh};
use serde::Serialize;

use crate::assemble::{AssemblyParams, SloWeight, assemble_any};
use crate::error::SubdivError;
use crate::sparse::Pattern;
use crate::sparse_eigen::{EigenParams, relative_residual, smallest_eigenpairs};
use crate::subdivide::limit_weight;

/// Below this many unknowns the pencil is solved densely (every eigenvalue, so nothing can be
/// skipped).
pub const DENSE_BELOW: usize = 400;

/// Which operator.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Operator {
    /// The Laplace–Beltrami operator on the Loop limit surface.
    Lbo,
    /// The shape operator's Laplacian with weight Φ on the limit surface.
    Slo(SloWeight),
    /// The cotangent Laplacian with the lumped mass on the mesh itself (the baseline).
    Cotan,
}

/// Which control mesh the limit surface is taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Fit {
    /// Control points solved so that the limit surface interpolates the input vertices.
    Limit,
    /// The input mesh as the control mesh (the thesis; the limit surface shrinks the shape).
    Control,
}

/// Parameters of [`spectrum`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumParams {
    /// The operator.
    pub operator: Operator,
    /// The geometry (ignored by the cotangent baseline).
    pub fit: Fit,
    /// Quadrature and sub-patch levels.
    pub assembly: AssemblyParams,
    /// The eigensolver: modes, block, tolerance, seed.
    pub eigen: EigenParams,
}

impl Default for SpectrumParams {
    fn default() -> Self {
        SpectrumParams {
            operator: Operator::Lbo,
            fit: Fit::Limit,
            assembly: AssemblyParams::default(),
            eigen: EigenParams { modes: 6, ..Default::default() },
        }
    }
}

/// The modes and their diagnostics.
#[derive(Debug, Clone, Serialize)]
pub struct Spectrum {
    /// Eigenvalues, ascending.
    pub eigenvalues: Vec<f64>,
    /// ‖MW − λCW‖ / ‖MW‖ per mode (/ (‖M‖₁‖W‖) for a zero eigenvalue).
    pub residuals: Vec<f64>,
    /// ‖MW − λCW‖ / ((‖M‖₁ + |λ|‖C‖₁)‖W‖) per mode.
    pub backward_errors: Vec<f64>,
    /// The smallest relative residual f64 allows per mode, ε‖(|M| + |λ||C|)|W|‖ / ‖MW‖: rounding
    /// W to f64 alone moves MW − λCW by that much (large where λ is small against the largest
    /// eigenvalue, as on fine meshes and stiff SLOs).
    pub residual_floors: Vec<f64>,
    /// Unknowns (control vertices).
    pub dofs: usize,
    /// "dense" or "sparse".
    pub solver: &'static str,
    /// No eigenvalue below the last one was skipped: the inertia of M − sC (sparse) or a full
    /// decomposition (dense).
    pub certified: bool,
    /// The shift of the inertia check and the eigenvalues it counts below (sparse solver).
    pub certificate_shift: Option<f64>,
    /// Eigenvalues below the certificate shift.
    pub below_shift: Option<usize>,
    /// Area of the surface the operator lives on (limit surface or mesh).
    pub area: f64,
    /// Seconds for fitting and assembly.
    pub assembly_seconds: f64,
    /// Seconds for the eigensolver.
    pub solve_seconds: f64,
    /// C-orthonormal coefficient vectors over the control vertices, one per mode.
    #[serde(skip)]
    pub coefficients: Vec<Vec<f64>>,
    /// Every mode's value at the input vertices (the limit surface's points there).
    #[serde(skip)]
    pub at_vertices: Vec<Vec<f64>>,
}

/// The `p.eigen.modes` smallest eigenpairs of `p.operator` on `mesh` (closed, manifold, no
/// isolated vertices; fewer modes than unknowns).
pub fn spectrum(mesh: &TriMesh, p: &SpectrumParams) -> Result<Spectrum, SubdivError> {
    let t0 = Instant::now();
    let topo = Topology::new(mesh)?;
    topo.require_closed_manifold(mesh)?;
    crate::error::require_no_isolated(&topo)?;
    geometry::validate::check_finite(&mesh.positions)?;
    let n = mesh.num_vertices();
    let k = p.eigen.modes;
    if k == 0 || k >= n {
        return Err(SubdivError::InvalidParameter {
            name: "modes",
            message: format!("{k}: between 1 and {} (the mesh has {n} unknowns)", n.saturating_sub(1)),
        });
    }
    let (pattern, c, m, area, limit) = match p.operator {
        Operator::Cotan => {
            let cot = crate::cotan::cotan_laplacian(mesh)?;
            let c = cot.mass_values();
            let area = cot.mass.iter().sum();
            (cot.pattern, c, cot.stiffness, area, false)
        }
        Operator::Lbo | Operator::Slo(_) => {
            let control = match p.fit {
                Fit::Limit => crate::fit::fit_limit(mesh)?,
                Fit::Control => mesh.clone(),
            };
            let slo = match p.operator {
                Operator::Slo(w) => Some(w),
                _ => None,
            };
            let ops = assemble_any(&control, &AssemblyParams { slo, ..p.assembly })?;
            let m = if slo.is_some() { ops.slo } else { ops.stiffness };
            (ops.pattern, ops.mass, m, ops.area, true)
        }
    };
    let assembly_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut out = if n < DENSE_BELOW { dense(&pattern, &c, &m, k)? } else { sparse(&pattern, &c, &m, &p.eigen)? };
    out.solve_seconds = t1.elapsed().as_secs_f64();
    out.assembly_seconds = assembly_seconds;
    out.area = area;
    for w in &mut out.coefficients {
        orient(w);
    }
    out.residual_floors =
        out.eigenvalues.iter().zip(&out.coefficients).map(|(&l, w)| residual_floor(&pattern, &c, &m, l, w)).collect();
    out.at_vertices = if limit {
        out.coefficients.iter().map(|w| limit_values(&topo, w)).collect()
    } else {
        out.coefficients.clone()
    };
    Ok(out)
}

fn dense(pattern: &Pattern, c: &[f64], m: &[f64], k: usize) -> Result<Spectrum, SubdivError> {
    let n = pattern.n;
    let (values, vectors) = crate::dense_eigen::generalised_eigen(&pattern.dense(c), &pattern.dense(m), n)?;
    let (norm_m, norm_c) = (pattern.norm1(m), pattern.norm1(c));
    let (mut residuals, mut backward) = (Vec::new(), Vec::new());
    for (lambda, w) in values.iter().zip(&vectors).take(k) {
        let (mut mw, mut cw) = (vec![0.0; n], vec![0.0; n]);
        pattern.mul(m, w, &mut mw);
        pattern.mul(c, w, &mut cw);
        let r = mw.iter().zip(&cw).map(|(a, b)| (a - lambda * b).powi(2)).sum::<f64>().sqrt();
        let nw = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        residuals.push(relative_residual(r, &mw, norm_m * nw));
        backward.push(r / ((norm_m + lambda.abs() * norm_c) * nw));
    }
    Ok(Spectrum {
        eigenvalues: values[..k].to_vec(),
        residuals,
        backward_errors: backward,
        residual_floors: Vec::new(),
        dofs: n,
        solver: "dense",
        certified: true,
        certificate_shift: None,
        below_shift: None,
        area: 0.0,
        assembly_seconds: 0.0,
        solve_seconds: 0.0,
        coefficients: vectors.into_iter().take(k).collect(),
        at_vertices: Vec::new(),
    })
}

fn sparse(pattern: &Pattern, c: &[f64], m: &[f64], p: &EigenParams) -> Result<Spectrum, SubdivError> {
    let e = smallest_eigenpairs(pattern, c, m, p)?;
    Ok(Spectrum {
        eigenvalues: e.values,
        residuals: e.residuals,
        backward_errors: e.backward_errors,
        residual_floors: Vec::new(),
        dofs: pattern.n,
        solver: "sparse",
        certified: e.certified,
        certificate_shift: Some(e.certificate_shift).filter(|s| s.is_finite()),
        below_shift: Some(e.below_shift),
        area: 0.0,
        assembly_seconds: 0.0,
        solve_seconds: 0.0,
        coefficients: e.vectors,
        at_vertices: Vec::new(),
    })
}

/// The floor of the relative residual for one pair ([`crate::sparse_eigen`]).
fn residual_floor(pattern: &Pattern, c: &[f64], m: &[f64], lambda: f64, w: &[f64]) -> f64 {
    let mut mw = vec![0.0; pattern.n];
    pattern.mul(m, w, &mut mw);
    crate::sparse_eigen::residual_floor(pattern, c, m, lambda, w, &mw)
}

/// A mode's sign is arbitrary: make its largest-magnitude entry positive, so that outputs
/// compare across runs.
fn orient(w: &mut [f64]) {
    let big = w.iter().copied().fold(0.0f64, |a, x| if x.abs() > a.abs() { x } else { a });
    if big < 0.0 {
        w.iter_mut().for_each(|x| *x = -*x);
    }
}

/// Σ φ_j(vertex) W_j: the limit stencil of every vertex applied to the coefficients.
fn limit_values(topo: &Topology, w: &[f64]) -> Vec<f64> {
    (0..w.len())
        .map(|v| {
            let ring = topo.vertex_vertices.row(v);
            let chi = limit_weight(ring.len());
            w[v] * (1.0 - ring.len() as f64 * chi) + chi * ring.iter().map(|&r| w[r as usize]).sum::<f64>()
        })
        .collect()
}
