//! What a smoothing did, measured the way the denoising literature reports it: the relative
//! change of the enclosed volume, the distance of the result to a reference surface (over the
//! reference's bounding-box diagonal), the mean angle between corresponding face normals (the
//! field's standard error) and the smallest triangle angle.

use geometry::TriMesh;
use geometry::closest::{TriangleBvh, vertex_distances};
use geometry::vec3::{cross, dot, norm, sub};
use serde::Serialize;

/// The measures of one result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// (V_out − V_in) / |V_in| (None when the input is open or has no volume).
    pub volume_change_rel: Option<f64>,
    /// Mean distance from the output's vertices to the reference surface / its bbox diagonal.
    pub mean_dist_rel: Option<f64>,
    /// The largest such distance.
    pub max_dist_rel: Option<f64>,
    /// Mean angle between output and reference face normals, degrees (same face indices).
    pub normal_error_deg: Option<f64>,
    /// Smallest angle of any output triangle, degrees.
    pub min_angle_deg: f64,
}

/// Smallest interior angle of a triangle, degrees (0 for a degenerate one).
pub fn min_angle_deg(t: [[f64; 3]; 3]) -> f64 {
    (0..3)
        .map(|k| {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let (u, v) = (sub(b, a), sub(c, a));
            let l = norm(u) * norm(v);
            if l > 0.0 { (dot(u, v) / l).clamp(-1.0, 1.0).acos().to_degrees() } else { 0.0 }
        })
        .fold(180.0, f64::min)
}

/// How graded a mesh is: the 95th over the 5th percentile of its edge lengths (1 for equal
/// edges; 0 without edges; ∞ when the 5th percentile edge has no length). The GHO flows scale time by the mean edge and carry the shape on the
/// Loop limit surface, and both fail on a strongly graded mesh: the limit surface of the *clean*
/// couplingdown (spread 52) is 18° from it, of rotor_small (37) 11°, of femur (9.9) 11°,
/// against 0.7–4.2° for the other fixtures (spread 1.6–6.9; docs/geoflow.md).
pub fn edge_length_spread(mesh: &TriMesh, topo: &geometry::Topology) -> f64 {
    let mut l: Vec<f64> =
        topo.edges.iter().map(|&[a, b]| norm(sub(mesh.positions[a as usize], mesh.positions[b as usize]))).collect();
    if l.is_empty() {
        return 0.0;
    }
    l.sort_by(f64::total_cmp);
    let at = |q: f64| l[((q * (l.len() - 1) as f64).round() as usize).min(l.len() - 1)];
    let low = at(0.05);
    if low > 0.0 { at(0.95) / low } else { f64::INFINITY }
}

/// Mean angle between the face normals of two meshes with the same triangles, degrees.
pub fn normal_error_deg(a: &TriMesh, b: &TriMesh) -> Option<f64> {
    if a.triangles != b.triangles || a.triangles.is_empty() {
        return None;
    }
    // atan2 of |x × y| and x · y: exact near 0°, where acos loses half the digits.
    let angle = |f: usize| {
        let (x, y) = (a.face_cross(f), b.face_cross(f));
        if norm(x) > 0.0 && norm(y) > 0.0 { norm(cross(x, y)).atan2(dot(x, y)).to_degrees() } else { 90.0 }
    };
    Some((0..a.num_faces()).map(angle).sum::<f64>() / a.num_faces() as f64)
}

impl Metrics {
    /// The measures of `output` (smoothed from `input`), against `reference` when given.
    pub fn of(input: &TriMesh, output: &TriMesh, reference: Option<&TriMesh>) -> Metrics {
        let closed = geometry::Topology::new(input).is_ok_and(|t| t.boundary_loops.is_empty());
        let v0 = input.signed_volume();
        let volume_change_rel = (closed && v0.abs() > 0.0).then(|| (output.signed_volume() - v0) / v0.abs());
        let (mean_dist_rel, max_dist_rel) = match reference {
            Some(r) => {
                let diag = r.bounding_box().diagonal().max(f64::MIN_POSITIVE);
                match vertex_distances(output, &TriangleBvh::new(r)) {
                    Some((mean, max)) => (Some(mean / diag), Some(max / diag)),
                    None => (None, None),
                }
            }
            None => (None, None),
        };
        Metrics {
            volume_change_rel,
            mean_dist_rel,
            max_dist_rel,
            normal_error_deg: reference.and_then(|r| normal_error_deg(output, r)),
            min_angle_deg: (0..output.num_faces()).map(|f| min_angle_deg(output.corners(f))).fold(180.0, f64::min),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::Topology;

    #[test]
    fn the_edge_spread_tells_an_even_mesh_from_a_graded_one() {
        let even = geometry::generate::icosphere(3);
        let spread = edge_length_spread(&even, &Topology::new(&even).unwrap());
        assert!((1.0..1.5).contains(&spread), "icosphere: {spread}");
        // The polar angle cubed: the edges crowd toward one pole, as a mesh graded toward a
        // small feature does.
        let mut graded = even.clone();
        for p in &mut graded.positions {
            let (theta, phi) = (p[2].clamp(-1.0, 1.0).acos(), p[1].atan2(p[0]));
            let t = std::f64::consts::PI * (theta / std::f64::consts::PI).powi(3);
            *p = [t.sin() * phi.cos(), t.sin() * phi.sin(), t.cos()];
        }
        let spread = edge_length_spread(&graded, &Topology::new(&graded).unwrap());
        assert!(spread > crate::gho::GRADED, "graded icosphere: {spread}");
    }
}
