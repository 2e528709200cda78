//! The faces of a tet mesh, found through vertex stars rather than a global sort: every face is
//! examined once, in the star of its smallest vertex, so the work is local, parallel over
//! vertices and needs no table of all faces (a 23M-tet brain mesh has 47M of them).

use geometry::{Csr, TetMesh};
use rayon::prelude::*;

/// Label on the far side of an outer-boundary face.
pub const OUTSIDE: i32 = i32::MIN;

/// Outward faces of a positively oriented tet `(v0, v1, v2, v3)`: face `f` is opposite local
/// vertex `3 − f`.
pub const TET_FACES: [[usize; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];

/// Vertices per chunk of the parallel face scan (fixed, so the output order never depends on the
/// thread count).
const CHUNK: usize = 1 << 14;

/// Vertex → incident tets, as CSR rows in increasing tet order.
pub fn vertex_stars(mesh: &TetMesh) -> Csr {
    let pairs = mesh.cells.iter().enumerate().flat_map(|(t, c)| c.iter().map(move |&v| (v, t as u32)));
    Csr::from_pairs(mesh.positions.len(), pairs)
}

/// A face on the outer boundary or on a material interface, oriented outwards from the tet of
/// label `inner`; `outer` is the label across it ([`OUTSIDE`] on the outer boundary).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SurfaceFace {
    /// Vertices, counter-clockwise seen from outside `inner`.
    pub v: [u32; 3],
    /// Label of the tet it bounds.
    pub inner: i32,
    /// Label of the tet across it, or [`OUTSIDE`].
    pub outer: i32,
    /// The tet it bounds.
    pub tet: u32,
}

/// Counts of every kind of face and the surface faces themselves.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Faces {
    /// Distinct faces.
    pub total: usize,
    /// Faces of two tets of the same label.
    pub interior: usize,
    /// Faces of two tets of different labels.
    pub interface: usize,
    /// Faces of one tet.
    pub boundary: usize,
    /// Faces of more than two tets (never in a conforming mesh).
    pub overshared: usize,
    /// Faces of two tets that traverse them the same way (overlapping or inverted neighbours).
    pub inconsistent: usize,
    /// Boundary and interface faces, in order of their smallest vertex; an interface face
    /// appears once, from the side of its smaller label.
    pub surface: Vec<SurfaceFace>,
}

/// One face as seen from one tet: the other two vertices sorted, the parity of that sort
/// relative to the outward orientation, and where it came from.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Seen {
    rest: [u32; 2],
    odd: bool,
    tet: u32,
    face: u8,
}

/// Classifies every face of `mesh`; `stars` from [`vertex_stars`].
pub fn classify_faces(mesh: &TetMesh, stars: &Csr) -> Faces {
    let n = mesh.positions.len();
    let parts: Vec<Faces> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut out = Faces::default();
            let mut seen: Vec<Seen> = Vec::new();
            for v in c * CHUNK..((c + 1) * CHUNK).min(n) {
                seen.clear();
                let vv = v as u32;
                for &t in stars.row(v) {
                    let cell = mesh.cells[t as usize];
                    for (f, face) in TET_FACES.iter().enumerate() {
                        let o = face.map(|i| cell[i]);
                        if o.iter().all(|&w| w >= vv) && o.contains(&vv) {
                            // rotate v to the front (keeps the orientation), then sort the rest
                            let r = o.iter().position(|&w| w == vv).unwrap_or(0);
                            let (a, b) = (o[(r + 1) % 3], o[(r + 2) % 3]);
                            let (rest, odd) = if a < b { ([a, b], false) } else { ([b, a], true) };
                            seen.push(Seen { rest, odd, tet: t, face: f as u8 });
                        }
                    }
                }
                seen.sort_unstable();
                let mut i = 0;
                while i < seen.len() {
                    let mut j = i + 1;
                    while j < seen.len() && seen[j].rest == seen[i].rest {
                        j += 1;
                    }
                    out.total += 1;
                    let oriented = |s: &Seen| TET_FACES[s.face as usize].map(|k| mesh.cells[s.tet as usize][k]);
                    match j - i {
                        1 => {
                            let s = &seen[i];
                            out.boundary += 1;
                            let inner = mesh.labels[s.tet as usize];
                            out.surface.push(SurfaceFace { v: oriented(s), inner, outer: OUTSIDE, tet: s.tet });
                        }
                        2 => {
                            let (s1, s2) = (&seen[i], &seen[i + 1]);
                            if s1.odd == s2.odd {
                                out.inconsistent += 1;
                            }
                            let (l1, l2) = (mesh.labels[s1.tet as usize], mesh.labels[s2.tet as usize]);
                            if l1 == l2 {
                                out.interior += 1;
                            } else {
                                out.interface += 1;
                                let (s, inner, outer) = if l1 < l2 { (s1, l1, l2) } else { (s2, l2, l1) };
                                out.surface.push(SurfaceFace { v: oriented(s), inner, outer, tet: s.tet });
                            }
                        }
                        _ => out.overshared += 1,
                    }
                    i = j;
                }
            }
            out
        })
        .collect();
    let mut all = Faces::default();
    for p in parts {
        all.total += p.total;
        all.interior += p.interior;
        all.interface += p.interface;
        all.boundary += p.boundary;
        all.overshared += p.overshared;
        all.inconsistent += p.inconsistent;
        all.surface.extend(p.surface);
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two tets sharing the face (1, 2, 3), labels 1 and 2.
    fn pair() -> TetMesh {
        let mut m = TetMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
            vec![[0, 1, 2, 3], [4, 1, 3, 2]],
        );
        m.labels = vec![1, 2];
        m
    }

    #[test]
    fn counts_and_orientation() {
        let m = pair();
        for c in 0..2 {
            assert!(geometry::quality::tet_signed_volume(&m.corners(c)) > 0.0);
        }
        let f = classify_faces(&m, &vertex_stars(&m));
        assert_eq!((f.total, f.interior, f.interface, f.boundary, f.overshared, f.inconsistent), (7, 0, 1, 6, 0, 0));
        let shared = f.surface.iter().find(|s| s.outer != OUTSIDE).expect("the interface face");
        assert_eq!((shared.inner, shared.outer), (1, 2));
        // outward from tet 0 means away from vertex 0: the normal points to +(1,1,1)
        let p = |i: u32| m.positions[i as usize];
        let n = geometry::vec3::cross(
            geometry::vec3::sub(p(shared.v[1]), p(shared.v[0])),
            geometry::vec3::sub(p(shared.v[2]), p(shared.v[0])),
        );
        assert!(n.iter().sum::<f64>() > 0.0);
    }

    #[test]
    fn a_flipped_neighbour_is_inconsistent() {
        let mut m = pair();
        m.cells[1] = [4, 1, 2, 3];
        let f = classify_faces(&m, &vertex_stars(&m));
        assert_eq!(f.inconsistent, 1);
    }
}
