//! The torus primitive (thesis 4.3, Fig. 4.7): a genus-1 surface meshed over four cube domains
//! glued end to end into a ring.
//!
//! The thesis maps a torus onto four cubes placed end to end, the last glued to the first.
//! Here the ring of cubes is one periodic lattice, n×n cells across and m cells around, with m a
//! multiple of 4 so that the lattice splits into the four cubes. Its map onto the surface is
//! built from the surface's own axis and does not go through a polycube segmentation:
//! - the axis is the principal direction of least spread of the vertices, and R, the ring
//!   radius, is their mean distance from the axis;
//! - a section node at angle θ around the ring and (a, b) in the square [−1, 1]² gets t =
//!   max(|a|, |b|) and a direction φ along the square's boundary, at uniform angle per unit of
//!   perimeter;
//! - the node goes t of the way from the centre circle's point at θ to where the ray from there
//!   in direction φ (in the plane of the axis and the radius) meets the surface.
//!
//! That needs the tube to be star-shaped about its centre circle: every such ray must meet the
//! tube's wall once (no second wall within 2.5 mean tube radii). A genus-1 surface where some ray does not is reported
//! [`HexError::Unsupported`], and so is everything of genus 2 or more. The section square's
//! corners sit on the smooth tube at 180°, which the pillow layer resolves as it does at a
//! polycube edge. Boundary nodes then slide on the surface in the optimisation.

use geometry::TriMesh;
use geometry::closest::TriangleBvh;
use geometry::sym3::sym3_eigen;
use geometry::vec3::{add, cross, dot, norm, scale, sub};
use rayon::prelude::*;

use crate::error::HexError;
use crate::optimise::Surface;
use crate::pipeline::{HexOutput, HexParams, Placed, Resolution, finish, orient};
use crate::placement::{BoundaryNode, Slide};
use crate::surface::{SurfaceStats, optimise_quads};

/// Where the ray o + s·d (s > 0) meets triangle abc (Möller–Trumbore): its s.
fn ray_triangle(o: [f64; 3], d: [f64; 3], t: [[f64; 3]; 3]) -> Option<f64> {
    let (e1, e2) = (sub(t[1], t[0]), sub(t[2], t[0]));
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(o, t[0]);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let dist = dot(e2, q) * inv;
    (dist > 0.0).then_some(dist)
}

/// The direction angle of a point of the square [−1, 1]²'s boundary, uniform per unit of
/// perimeter (eight half-sides to the turn).
fn boundary_angle(a: f64, b: f64) -> f64 {
    use std::f64::consts::FRAC_PI_4;
    if a.abs() >= b.abs() {
        if a > 0.0 { b * FRAC_PI_4 } else { std::f64::consts::PI - b * FRAC_PI_4 }
    } else if b > 0.0 {
        2.0 * FRAC_PI_4 - a * FRAC_PI_4
    } else {
        -2.0 * FRAC_PI_4 + a * FRAC_PI_4
    }
}

/// Hex mesh of a closed genus-1 surface by the torus primitive.
pub fn torus_hex_mesh(mesh: &TriMesh, p: &HexParams) -> Result<HexOutput, HexError> {
    let topo = geometry::Topology::new(mesh).map_err(polycube::PolycubeError::from)?;
    topo.require_closed_manifold(mesh).map_err(polycube::PolycubeError::from)?;
    match (topo.genus(), topo.num_components) {
        (Some(1), 1) => {}
        (g, c) => {
            return Err(HexError::Unsupported(format!(
                "the torus primitive needs one closed genus-1 surface (genus {g:?}, {c} components)"
            )));
        }
    }
    let n_v = mesh.positions.len() as f64;
    let centre = mesh.positions.iter().fold([0.0; 3], |s, &x| add(s, x)).map(|x| x / n_v);
    let mut cov = [[0.0; 3]; 3];
    for &x in &mesh.positions {
        let d = sub(x, centre);
        for i in 0..3 {
            for j in 0..3 {
                cov[i][j] += d[i] * d[j] / n_v;
            }
        }
    }
    let (_, vectors) = sym3_eigen(cov);
    let (e1, axis) = (vectors[0], vectors[2]);
    let e2 = cross(axis, e1);
    let radial = |x: [f64; 3]| {
        let d = sub(x, centre);
        let z = dot(d, axis);
        (norm(sub(d, scale(axis, z))), z)
    };
    let ring = mesh.positions.iter().map(|&x| radial(x).0).sum::<f64>() / n_v;
    let tube = mesh.positions.iter().map(|&x| {
        let (rho, z) = radial(x);
        (rho - ring).hypot(z)
    });
    let tube = tube.sum::<f64>() / n_v;
    if !(ring > tube && tube > 0.0) {
        return Err(HexError::Unsupported(format!(
            "the surface does not wind around an axis (ring radius {ring:.4}, tube radius {tube:.4})"
        )));
    }
    // Cells across the section and around the ring: the section square has the tube's area.
    let side = tube * std::f64::consts::PI.sqrt();
    let across = match p.resolution {
        Resolution::Hexes(h) if h >= 1 => (h as f64 * side / (2.0 * std::f64::consts::PI * ring)).cbrt().round(),
        Resolution::Cells(c) if c >= 1 => c as f64,
        Resolution::Size(h) if h > 0.0 && h.is_finite() => (side / h).round(),
        _ => return Err(HexError::InvalidParameter { name: "resolution", message: "must be positive".into() }),
    };
    let n = (across as usize).clamp(2, 400);
    let cell = side / n as f64;
    let around = (2.0 * std::f64::consts::PI * ring / cell / 4.0).round().max(1.0) as usize * 4;
    if around.saturating_mul((n + 1) * (n + 1)) > 50_000_000 {
        return Err(HexError::InvalidParameter { name: "resolution", message: "too fine".into() });
    }
    let tris: Vec<[[f64; 3]; 3]> = mesh.triangles.iter().map(|t| t.map(|v| mesh.positions[v as usize])).collect();
    let per_section = (n + 1) * (n + 1);
    // Every node: (position, on the boundary).
    let placed: Vec<Result<([f64; 3], bool), ()>> = (0..around * per_section)
        .into_par_iter()
        .map(|id| {
            let (k, r) = (id / per_section, id % per_section);
            let (i, j) = (r % (n + 1), r / (n + 1));
            let theta = 2.0 * std::f64::consts::PI * k as f64 / around as f64;
            let er = add(scale(e1, theta.cos()), scale(e2, theta.sin()));
            let c = add(centre, scale(er, ring));
            let (a, b) = (2.0 * i as f64 / n as f64 - 1.0, 2.0 * j as f64 / n as f64 - 1.0);
            let t = a.abs().max(b.abs());
            if t == 0.0 {
                return Ok((c, false));
            }
            let phi = boundary_angle(a / t, b / t);
            let along = cross(axis, er);
            let cast = |e: f64| {
                let d = add(scale(er, (phi + e).cos()), scale(axis, (phi + e).sin()));
                let d = add(d, scale(along, 0.7 * e));
                let d = scale(d, 1.0 / norm(d));
                (d, tris.iter().filter_map(|&tri| ray_triangle(c, d, tri)).collect::<Vec<f64>>())
            };
            // A ray exactly through a mesh edge or vertex can slip between its triangles: nudge
            // it off the plane of the section and along it, a hair.
            let (d, hits) = [0.0, 1e-9, -1e-9, 1e-7, -1e-7]
                .iter()
                .map(|&e| cast(e))
                .find(|(_, h)| !h.is_empty())
                .unwrap_or_else(|| cast(0.0));
            // The first wall is the tube's. A second one within 2.5 tube radii means the ray left
            // the tube and came back into it (not star-shaped); farther on it is the ring's far
            // side, across the hole. A ray through a shared edge or vertex meets two or more
            // triangles at one point: those are one hit.
            let first = hits.iter().copied().fold(f64::INFINITY, f64::min);
            let again = hits.iter().any(|&s| s > first * (1.0 + 1e-9) + 1e-12 * ring && s < 2.5 * tube);
            if !first.is_finite() || again {
                return Err(());
            }
            Ok((add(c, scale(d, t * first)), t == 1.0))
        })
        .collect();
    if placed.iter().any(Result::is_err) {
        return Err(HexError::Unsupported(
            "the tube is not star-shaped about its centre circle (a ray from it meets the surface more than once or not at all)".into(),
        ));
    }
    let (mut positions, on): (Vec<[f64; 3]>, Vec<bool>) = placed.into_iter().flatten().unzip();
    let node = |k: usize, i: usize, j: usize| ((k % around) * per_section + j * (n + 1) + i) as u32;
    let mut hexes = Vec::with_capacity(around * n * n);
    let mut quads = Vec::new();
    for k in 0..around {
        for j in 0..n {
            for i in 0..n {
                let h = [
                    node(k, i, j),
                    node(k, i + 1, j),
                    node(k, i + 1, j + 1),
                    node(k, i, j + 1),
                    node(k + 1, i, j),
                    node(k + 1, i + 1, j),
                    node(k + 1, i + 1, j + 1),
                    node(k + 1, i, j + 1),
                ];
                // Faces on the section's boundary, outward for a right-handed hex.
                if i == 0 {
                    quads.push([h[0], h[4], h[7], h[3]]);
                }
                if i + 1 == n {
                    quads.push([h[1], h[2], h[6], h[5]]);
                }
                if j == 0 {
                    quads.push([h[0], h[1], h[5], h[4]]);
                }
                if j + 1 == n {
                    quads.push([h[2], h[3], h[7], h[6]]);
                }
                hexes.push(h);
            }
        }
    }
    let mut nodes: Vec<Option<BoundaryNode>> = on
        .iter()
        .map(|&b| b.then(|| BoundaryNode { polycube: [0.0; 3], charts: Vec::new(), slide: Slide::Surface }))
        .collect();
    // The quads' orientation must agree with the surface's before the quad optimisation
    // measures their corners against its normals.
    orient(&positions, &mut hexes, &mut quads);
    let bvh = TriangleBvh::new(mesh);
    let mut seconds = Vec::new();
    let surface_moves = optimise_quads(
        &mut positions,
        &mut nodes,
        &quads,
        &Surface { bvh: &bvh, mesh, inverse: None },
        &p.surface_optimise,
    );
    let f = finish(mesh, &bvh, positions, hexes, quads, nodes, None, p, &mut seconds)?;
    let placed = Placed {
        lattice: [n, n, around],
        cell,
        surface: SurfaceStats::default(),
        surface_moves,
        features: Default::default(),
        harmonic_iterations: 0,
        grid: None,
    };
    Ok(f.output(placed, seconds))
}
