//! Where the anisotropic weight χ may apply: the vertices near the creases of a
//! feature-preserving pre-filter of the input (`--chi-where creases`; not the default).
//!
//! The five cases of (7.11) read χ off the principal curvatures alone, and a curvature
//! threshold cannot tell a crease from a strongly curved smooth part: the Loop limit of a crease
//! is a band two rings wide whose curvatures (0.4–1/h̄ once regularised) are those of
//! SharpSphere's smooth part too, so a third of its smooth vertices are slowed as features and
//! keep their noise. Measured on SharpSphere0.3 (docs/geoflow.md): χ read off the *clean* mesh's
//! limit surface still ends at 11.17°, but χ's cases confined to the clean mesh's crease
//! vertices and their ring (χ = 1 elsewhere) end at 9.43°, below the Laplacian's and Taubin's
//! best (10.15° / 10.18°). Where χ applies matters more than its values.
//!
//! A crease is a line of large dihedral angles, which bilateral normal filtering
//! ([`crate::bilateral`]) keeps sharp while it flattens the noise. Its edges with a dihedral
//! angle above `angle_deg` mark the creases, and the five cases apply within `rings` rings of
//! their vertices. The pre-filter only finds the creases; the flow still moves the input.
//!
//! The limit of this detector is the pre-filter's own: it turns a strongly curved smooth part
//! into facets, and its σ_s trades one pair against another. At σ_s = 0.35, SharpSphere's
//! valleys come out faceted (precision 0.53 against the clean creases). At σ_s = 0.5 the
//! precision is 0.87, but Twelve's creases are flattened away (recall 0.25).

use geometry::vec3::{dot, norm, scale};
use geometry::{Topology, TriMesh};
use serde::{Deserialize, Serialize};

use crate::bilateral::{BilateralParams, bilateral};
use crate::error::{GeoflowError, invalid};

/// Parameters of [`crease_vertices`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CreaseParams {
    /// The dihedral angle (between face normals, degrees) above which an edge of the filtered
    /// mesh is a crease. The CAD pairs' creases are 60–120°, the filtered noise mostly under 30°.
    pub angle_deg: f64,
    /// How many rings around the crease vertices χ's cases apply in: the limit surface rounds a
    /// crease over about one ring on each side.
    pub rings: usize,
    /// The pre-filter.
    pub guide: BilateralParams,
}

impl Default for CreaseParams {
    fn default() -> Self {
        CreaseParams { angle_deg: 30.0, rings: 1, guide: BilateralParams::default() }
    }
}

impl CreaseParams {
    pub(crate) fn validate(&self) -> Result<(), GeoflowError> {
        if !(self.angle_deg > 0.0 && self.angle_deg < 180.0) {
            return Err(invalid("crease angle", format!("{}° (between 0 and 180)", self.angle_deg)));
        }
        Ok(())
    }
}

/// Per vertex of `mesh`: within `p.rings` rings of an edge whose dihedral angle on the
/// pre-filtered mesh is above `p.angle_deg`.
pub fn crease_vertices(mesh: &TriMesh, topo: &Topology, p: &CreaseParams) -> Result<Vec<bool>, GeoflowError> {
    p.validate()?;
    let guide = bilateral(mesh, None, &p.guide)?;
    let normals: Vec<[f64; 3]> = (0..guide.num_faces())
        .map(|f| {
            let c = guide.face_cross(f);
            let l = norm(c);
            if l > 0.0 { scale(c, 1.0 / l) } else { c }
        })
        .collect();
    let cos = p.angle_deg.to_radians().cos();
    let mut near = vec![false; mesh.num_vertices()];
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        if let [f, g] = topo.edge_faces.row(e)
            && dot(normals[*f as usize], normals[*g as usize]) < cos
        {
            near[a as usize] = true;
            near[b as usize] = true;
        }
    }
    for _ in 0..p.rings {
        let before = near.clone();
        for (v, flag) in near.iter_mut().enumerate() {
            *flag = *flag || topo.vertex_vertices.row(v).iter().any(|&w| before[w as usize]);
        }
    }
    Ok(near)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::generate::{box_mesh, noisy_cube};

    #[test]
    fn the_noisy_cube_s_edges_are_found_and_its_faces_are_not() {
        let clean = box_mesh([2.0, 2.0, 2.0], 16);
        let noisy = noisy_cube(1);
        let topo = Topology::new(&noisy).unwrap();
        let p = CreaseParams { rings: 0, ..Default::default() };
        let found = crease_vertices(&noisy, &topo, &p).unwrap();
        // A vertex of the clean cube [0, 2]³ is on an edge when two of its coordinates are 0 or 2.
        let on_edge: Vec<bool> =
            clean.positions.iter().map(|x| x.iter().filter(|&&c| c == 0.0 || c == 2.0).count() >= 2).collect();
        let edges = on_edge.iter().filter(|&&e| e).count();
        let hit = found.iter().zip(&on_edge).filter(|&(&f, &e)| f && e).count();
        let false_alarms = found.iter().zip(&on_edge).filter(|&(&f, &e)| f && !e).count();
        assert!(hit as f64 > 0.9 * edges as f64, "{hit} of {edges} edge vertices found");
        // The pre-filter may move a crease by a vertex, not scatter it over the faces.
        assert!(false_alarms < edges, "{false_alarms} face vertices taken for creases ({edges} on edges)");
        let ringed = crease_vertices(&noisy, &topo, &CreaseParams::default()).unwrap();
        assert!(ringed.iter().zip(&found).all(|(&r, &f)| r || !f), "the rings contain the creases");
        assert!(ringed.iter().filter(|&&r| r).count() < noisy.num_vertices() / 2);
    }

    #[test]
    fn an_angle_out_of_range_is_refused() {
        let m = geometry::generate::icosphere(2);
        let topo = Topology::new(&m).unwrap();
        for angle_deg in [0.0, -5.0, 180.0, f64::NAN] {
            let e = crease_vertices(&m, &topo, &CreaseParams { angle_deg, ..Default::default() }).unwrap_err();
            assert!(e.to_string().contains("crease angle"), "{e}");
        }
    }
}
