//! Evaluation of the limit surface and its differential geometry anywhere on a control mesh:
//! point, tangents, normal, first and second fundamental forms, mean, Gaussian and principal
//! curvatures at barycentric coordinates of any face.
//!
//! Conventions: the normal is xu × xv / |xu × xv| in the face's orientation (outward on a
//! counter-clockwise closed surface); B = [n·xuu, n·xuv, n·xvv]; the shape operator is
//! −G⁻¹B, so a sphere of radius R with outward normals has H = 1/R, K = 1/R², κ₁ = κ₂ = 1/R.

use std::collections::HashMap;

use geometry::TriMesh;
use geometry::vec3::{cross, dot, norm};

use crate::box_spline::regular_basis;
use crate::error::SubdivError;
use crate::irregular::{IrregularPatch, PatchBasis};
use crate::patch::HalfEdges;

/// The limit surface and its derivatives at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Position.
    pub point: [f64; 3],
    /// ∂x/∂u and ∂x/∂v in the patch's coordinates.
    pub tangents: [[f64; 3]; 2],
    /// Unit normal.
    pub normal: [f64; 3],
    /// First fundamental form [g11, g12, g22].
    pub first_form: [f64; 3],
    /// Second fundamental form [b11, b12, b22].
    pub second_form: [f64; 3],
    /// Mean curvature H = (κ₁ + κ₂) / 2.
    pub mean_curvature: f64,
    /// Gaussian curvature K = κ₁κ₂.
    pub gaussian_curvature: f64,
    /// Principal curvatures, κ₁ ≥ κ₂.
    pub principal: [f64; 2],
}

/// Evaluates the limit surface of a control mesh whose every face has at most one
/// extraordinary vertex (refine once otherwise).
#[derive(Debug, Clone)]
pub struct Evaluator<'a> {
    mesh: &'a TriMesh,
    /// Per face: the rotation putting its extraordinary vertex first, and the patch net.
    nets: Vec<(usize, Vec<u32>)>,
    patches: HashMap<usize, IrregularPatch>,
}

impl<'a> Evaluator<'a> {
    /// Gathers every face's control net (closed manifold meshes only).
    pub fn new(mesh: &'a TriMesh) -> Result<Self, SubdivError> {
        let topo = geometry::Topology::new(mesh)?;
        topo.require_closed_manifold(mesh)?;
        let he = HalfEdges::new(mesh);
        let valence = |v: u32| topo.vertex_vertices.row(v as usize).len();
        let mut nets = Vec::with_capacity(mesh.num_faces());
        let mut patches = HashMap::new();
        for (f, &[a, b, c]) in mesh.triangles.iter().enumerate() {
            let rots = [[a, b, c], [b, c, a], [c, a, b]];
            let extraordinary: Vec<usize> = (0..3).filter(|&i| valence(rots[i][0]) != 6).collect();
            if extraordinary.len() > 1 {
                return Err(SubdivError::TwoExtraordinary { face: f });
            }
            let r = extraordinary.first().copied().unwrap_or(0);
            let net = he.net(rots[r]).ok_or(SubdivError::TwoExtraordinary { face: f })?;
            let n = net.len() - 6;
            if n != 6 {
                patches.entry(n).or_insert_with(|| IrregularPatch::new(n));
            }
            nets.push((r, net));
        }
        Ok(Evaluator { mesh, nets, patches })
    }

    /// The basis of face `f`'s patch at barycentric `w` (weights of the face's vertices in
    /// their order), with the control vertices it is over; derivatives are in the patch's
    /// coordinates (u towards its second corner, v towards its third, from its extraordinary
    /// vertex). None at an extraordinary vertex itself, where no parametric derivative exists.
    pub fn basis(&self, f: usize, w: [f64; 3]) -> Option<(&[u32], PatchBasis)> {
        let (r, net) = self.nets.get(f)?;
        let (u, v) = (w[(r + 1) % 3], w[(r + 2) % 3]);
        let n = net.len() - 6;
        let b = if n == 6 { PatchBasis::from(regular_basis(u, v)) } else { self.patches.get(&n)?.basis(u, v)? };
        Some((net, b))
    }

    /// The limit surface at barycentric `w` of face `f`: None at an extraordinary vertex or
    /// where the surface has no tangent plane.
    pub fn point(&self, f: usize, w: [f64; 3]) -> Option<SurfacePoint> {
        let (net, b) = self.basis(f, w)?;
        let mut d = [[0.0; 3]; 6];
        for (j, &c) in net.iter().enumerate() {
            let p = self.mesh.positions[c as usize];
            let weights = [b.value[j], b.du[j], b.dv[j], b.duu[j], b.duv[j], b.dvv[j]];
            for (row, wt) in d.iter_mut().zip(weights) {
                for k in 0..3 {
                    row[k] += wt * p[k];
                }
            }
        }
        let [x, xu, xv, xuu, xuv, xvv] = d;
        let nrm = cross(xu, xv);
        let len = norm(nrm);
        if !(len > 0.0) {
            return None;
        }
        let normal = nrm.map(|c| c / len);
        let g = [dot(xu, xu), dot(xu, xv), dot(xv, xv)];
        let b = [dot(normal, xuu), dot(normal, xuv), dot(normal, xvv)];
        let det = g[0] * g[2] - g[1] * g[1];
        let h = -(b[0] * g[2] - 2.0 * b[1] * g[1] + b[2] * g[0]) / (2.0 * det);
        let k = (b[0] * b[2] - b[1] * b[1]) / det;
        let disc = (h * h - k).max(0.0).sqrt();
        Some(SurfacePoint {
            point: x,
            tangents: [xu, xv],
            normal,
            first_form: g,
            second_form: b,
            mean_curvature: h,
            gaussian_curvature: k,
            principal: [h + disc, h - disc],
        })
    }

    /// ∫ f dA over the limit surface by the assembly's quadrature: a Gauss rule of
    /// `quadrature_points` per regular patch, and per regular sub-patch of levels 1 … `levels`
    /// of an irregular one (the innermost 4^−levels of it left out). `f` gets the face and the
    /// point.
    pub fn integrate(
        &self,
        quadrature_points: usize,
        levels: u32,
        mut f: impl FnMut(usize, &SurfacePoint) -> f64,
    ) -> Result<f64, SubdivError> {
        let rule = crate::quadrature::rule(quadrature_points).ok_or(SubdivError::InvalidParameter {
            name: "quadrature_points",
            message: format!("{quadrature_points} (6, 12 or 16)"),
        })?;
        let mut total = 0.0;
        for (face, (r, net)) in self.nets.iter().enumerate() {
            let bary = |u: f64, v: f64| {
                let mut w = [0.0; 3];
                w[*r] = 1.0 - u - v;
                w[(r + 1) % 3] = u;
                w[(r + 2) % 3] = v;
                w
            };
            // (u, v, weight × Jacobian of the sub-patch).
            let mut points = Vec::new();
            if net.len() == 12 {
                points.extend(rule.points.iter().zip(&rule.weights).map(|(&[u, v], &w)| (u, v, w)));
            } else {
                for m in 1..=levels {
                    let scale = (1.0 - m as f64).exp2();
                    let jac = (-2.0 * m as f64).exp2();
                    for k in 0..3 {
                        for (&[t0, t1], &w) in rule.points.iter().zip(&rule.weights) {
                            let (up, vp) = match k {
                                0 => ((t0 + 1.0) / 2.0, t1 / 2.0),
                                1 => ((1.0 - t0) / 2.0, (1.0 - t1) / 2.0),
                                _ => (t0 / 2.0, (t1 + 1.0) / 2.0),
                            };
                            points.push((scale * up, scale * vp, w * jac));
                        }
                    }
                }
            }
            for (u, v, w) in points {
                let p = self.point(face, bary(u, v)).ok_or(SubdivError::DegenerateLimitSurface { face })?;
                let da = norm(cross(p.tangents[0], p.tangents[1]));
                total += w * da * f(face, &p);
            }
        }
        Ok(total)
    }
}
