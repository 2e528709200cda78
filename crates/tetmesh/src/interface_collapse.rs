//! The rules an edge collapse obeys when it touches a material interface, and the error it may
//! make there. Used by [`crate::coarsen`] when interfaces are coarsened too.
//!
//! A collapse of `u` into `w` keeps the labelled complex the same up to the collapsed edge:
//! - **The edge carries everything `u` is on.** The types of surface faces at `u` (each interface
//!   between two labels, and the outer boundary of each label) are exactly those of the faces
//!   on the edge uw: a sheet vertex moves along its sheet, a triple-line vertex along its line.
//! - **No face changes type.** The surface faces at the merged vertex are those at `u` and `w`
//!   before, with `u` renamed `w`, less the faces on uw: nothing becomes or stops being an
//!   interface, so every material keeps its tets' sides and no vertex changes class.
//! - **Link conditions on each material's boundary and on the lines** (as for the tets in
//!   [`crate::coarsen`], after Dey et al.): the common neighbours of `u` and `w` on the boundary
//!   of a material are the opposite vertices of that boundary's faces on uw; `u` and `w` have
//!   no common neighbour along a triple line. Without these a material's boundary would pinch
//!   into a non-manifold edge.
//! - **A sheet never loses its last face at a vertex** (a corner triangle of a sheet).
//!
//! Geometry is held by Garland–Heckbert quadrics: each surface vertex carries the area-weighted
//! sum of the squared distances to the planes of its original surface faces, summed over the
//! vertices merged into it; a collapse is allowed when the area-weighted mean squared distance
//! of the merged vertex from those planes stays within the tolerance.

use crate::faces::{OUTSIDE, TET_FACES};
use geometry::vec3::{cross, dot, norm, scale, sub};
use geometry::{Csr, TetMesh};

/// The type of a surface face: the two labels across it, smaller first ([`OUTSIDE`] is the
/// smallest, so an outer-boundary face is `(OUTSIDE, label)`).
type FaceType = (i32, i32);

/// Surface faces containing `centre` among `cells`: sorted vertex triple and type; interior
/// faces are left out. None when a face has more than two tets.
fn surface_faces_at(cells: &[([u32; 4], i32)], centre: u32) -> Option<Vec<([u32; 3], FaceType)>> {
    let mut seen: Vec<([u32; 3], i32)> = Vec::with_capacity(3 * cells.len());
    for (c, l) in cells {
        for face in TET_FACES {
            let mut f = face.map(|i| c[i]);
            if f.contains(&centre) {
                f.sort_unstable();
                seen.push((f, *l));
            }
        }
    }
    seen.sort_unstable();
    let mut out = Vec::new();
    let mut i = 0;
    while i < seen.len() {
        let mut j = i + 1;
        while j < seen.len() && seen[j].0 == seen[i].0 {
            j += 1;
        }
        match j - i {
            1 => out.push((seen[i].0, (OUTSIDE, seen[i].1))),
            2 => {
                let (a, b) = (seen[i].1, seen[i + 1].1);
                if a != b {
                    out.push((seen[i].0, (a.min(b), a.max(b))));
                }
            }
            _ => return None,
        }
        i = j;
    }
    Some(out)
}

fn star_cells(mesh: &TetMesh, star: &[u32]) -> Vec<([u32; 4], i32)> {
    star.iter().map(|&t| (mesh.cells[t as usize], mesh.labels[t as usize])).collect()
}

/// Vertices joined to `v` by an edge of a surface face whose type passes `keep` in `faces`
/// (faces at `v`).
fn surface_neighbours(faces: &[([u32; 3], FaceType)], v: u32, keep: impl Fn(FaceType) -> bool) -> Vec<u32> {
    let mut out: Vec<u32> = faces.iter().filter(|f| keep(f.1)).flat_map(|f| f.0).filter(|&x| x != v).collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// Neighbours of `v` along triple lines: edges at `v` whose surface faces have three or more
/// types.
fn line_neighbours(faces: &[([u32; 3], FaceType)], v: u32) -> Vec<u32> {
    let mut edges: Vec<(u32, FaceType)> =
        faces.iter().flat_map(|f| f.0.iter().filter(|&&x| x != v).map(move |&x| (x, f.1))).collect();
    edges.sort_unstable();
    edges.dedup();
    let mut out = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j].0 == edges[i].0 {
            j += 1;
        }
        if j - i >= 3 {
            out.push(edges[i].0);
        }
        i = j;
    }
    out
}

/// Whether every material's boundary faces at `v` (`faces`: the surface faces at `v`) form one
/// disk: their edges opposite `v` make a single cycle.
fn manifold_at(faces: &[([u32; 3], FaceType)], v: u32) -> bool {
    let mut materials: Vec<i32> = faces.iter().flat_map(|f| [f.1.0, f.1.1]).collect();
    materials.sort_unstable();
    materials.dedup();
    for m in materials {
        let rims: Vec<[u32; 2]> = faces
            .iter()
            .filter(|f| f.1.0 == m || f.1.1 == m)
            .map(|f| {
                let mut r = [0u32; 2];
                let mut k = 0;
                for &x in &f.0 {
                    if x != v && k < 2 {
                        r[k] = x;
                        k += 1;
                    }
                }
                r
            })
            .collect();
        let mut ends: Vec<u32> = rims.iter().flatten().copied().collect();
        ends.sort_unstable();
        // every rim vertex on exactly two rim edges
        if ends.chunks(2).any(|c| c.len() != 2 || c[0] != c[1]) || ends.windows(3).any(|w| w[0] == w[2]) {
            return false;
        }
        // and the rim one cycle: walk it from the first edge
        let (start, mut prev, mut at) = (rims[0][0], rims[0][0], rims[0][1]);
        let mut steps = 1;
        while at != start {
            let Some(next) = rims.iter().find_map(|r| {
                if r[0] == at && r[1] != prev {
                    Some(r[1])
                } else if r[1] == at && r[0] != prev {
                    Some(r[0])
                } else {
                    None
                }
            }) else {
                return false;
            };
            prev = at;
            at = next;
            steps += 1;
            if steps > rims.len() {
                return false;
            }
        }
        if steps != rims.len() {
            return false;
        }
    }
    true
}

fn types_of(faces: &[([u32; 3], FaceType)]) -> Vec<FaceType> {
    let mut t: Vec<FaceType> = faces.iter().map(|f| f.1).collect();
    t.sort_unstable();
    t.dedup();
    t
}

/// The tets at a vertex and its surface faces (None when a face there has more than two tets):
/// what [`keeps_interfaces`] reads of the vertex removed, the same for every edge from it.
#[derive(Debug, Clone)]
pub struct VertexSurface {
    cells: Vec<([u32; 4], i32)>,
    faces: Option<Vec<([u32; 3], FaceType)>>,
}

impl VertexSurface {
    /// Of vertex `v`.
    pub fn new(mesh: &TetMesh, stars: &Csr, v: u32) -> Self {
        let cells = star_cells(mesh, stars.row(v as usize));
        let faces = surface_faces_at(&cells, v);
        VertexSurface { cells, faces }
    }
}

/// Whether collapsing `u` into `w` keeps the labelled complex (see the module docs); `at_u` is
/// [`VertexSurface::new`] of `u`. The tet link condition, validity and quality are checked by
/// the caller.
pub fn keeps_interfaces(mesh: &TetMesh, stars: &Csr, at_u: &VertexSurface, u: u32, w: u32) -> bool {
    let sw = stars.row(w as usize);
    let (cu, cw) = (&at_u.cells, star_cells(mesh, sw));
    let (Some(fu), Some(fw)) = (at_u.faces.as_ref(), surface_faces_at(&cw, w)) else {
        return false;
    };
    let on_edge: Vec<&([u32; 3], FaceType)> = fu.iter().filter(|f| f.0.contains(&w)).collect();
    let edge_types = {
        let mut t: Vec<FaceType> = on_edge.iter().map(|f| f.1).collect();
        t.sort_unstable();
        t.dedup();
        t
    };
    if types_of(fu) != edge_types {
        return false;
    }
    // the rules above are those of manifolds: a vertex where a material's boundary is pinched
    // (not one disk of faces) neither goes nor takes another in
    if !manifold_at(fu, u) || !manifold_at(&fw, w) {
        return false;
    }
    // Expected surface faces at the merged vertex: those at u (renamed) and at w, off the edge.
    let mut expected: Vec<([u32; 3], FaceType)> = fu
        .iter()
        .filter(|f| !f.0.contains(&w))
        .map(|f| {
            let mut k = f.0.map(|v| if v == u { w } else { v });
            k.sort_unstable();
            (k, f.1)
        })
        .chain(fw.iter().filter(|f| !f.0.contains(&u)).copied())
        .collect();
    expected.sort_unstable();
    let mut merged: Vec<([u32; 4], i32)> = cu
        .iter()
        .chain(cw.iter())
        .filter(|(c, _)| !(c.contains(&u) && c.contains(&w)))
        .map(|(c, l)| (c.map(|v| if v == u { w } else { v }), *l))
        .collect();
    merged.sort_unstable();
    merged.dedup();
    let Some(mut after) = surface_faces_at(&merged, w) else {
        return false;
    };
    after.sort_unstable();
    if after != expected {
        return false;
    }
    // Link condition on each material's boundary surface (the union of the sheets it is on:
    // checking sheet by sheet misses a vertex joined to u along one sheet and to w along
    // another of the same material).
    let mut materials: Vec<i32> = edge_types.iter().flat_map(|&(a, b)| [a, b]).collect();
    materials.sort_unstable();
    materials.dedup();
    for &m in &materials {
        let has = |t: FaceType| t.0 == m || t.1 == m;
        let (nu, nw) = (surface_neighbours(fu, u, has), surface_neighbours(&fw, w, has));
        let mut opposite: Vec<u32> =
            on_edge.iter().filter(|f| has(f.1)).flat_map(|f| f.0).filter(|&x| x != u && x != w).collect();
        opposite.sort_unstable();
        opposite.dedup();
        let common: Vec<u32> = nu.iter().copied().filter(|x| *x != w && nw.binary_search(x).is_ok()).collect();
        if common != opposite {
            return false;
        }
    }
    // each opposite vertex keeps a face of every sheet it loses one of
    let mut opposite: Vec<u32> = on_edge.iter().flat_map(|f| f.0).filter(|&x| x != u && x != w).collect();
    opposite.sort_unstable();
    opposite.dedup();
    for v in opposite {
        let Some(fv) = surface_faces_at(&star_cells(mesh, stars.row(v as usize)), v) else {
            return false;
        };
        let lost = on_edge.iter().filter(|f| f.0.contains(&v)).map(|f| f.1);
        if lost.into_iter().any(|p| fv.iter().filter(|f| f.1 == p).count() < 2) {
            return false;
        }
    }
    let (lu, lw) = (line_neighbours(fu, u), line_neighbours(&fw, w));
    !lu.iter().any(|x| *x != w && *x != u && lw.binary_search(x).is_ok())
}

/// Garland–Heckbert quadrics of the surface vertices (see the module docs).
#[derive(Debug, Clone)]
pub struct SurfaceQuadrics {
    /// Per vertex: the upper triangle of Σ a·[n d][n d]ᵀ (xx xy xz xd yy yz yd zz zd dd).
    q: Vec<[f64; 10]>,
    /// Per vertex: Σ a.
    area: Vec<f64>,
}

impl SurfaceQuadrics {
    /// Quadrics from the surface faces of `mesh` (every interface and boundary face once).
    pub fn new(mesh: &TetMesh, faces: &crate::faces::Faces) -> Self {
        let n = mesh.positions.len();
        let mut q = vec![[0.0; 10]; n];
        let mut area = vec![0.0; n];
        for f in &faces.surface {
            let x = f.v.map(|v| mesh.positions[v as usize]);
            let c = cross(sub(x[1], x[0]), sub(x[2], x[0]));
            let len = norm(c);
            if !(len > 0.0) {
                continue;
            }
            let nn = scale(c, 1.0 / len);
            let d = -dot(nn, x[0]);
            let a = 0.5 * len;
            let k = [nn[0], nn[1], nn[2], d];
            let mut m = [0.0; 10];
            let mut idx = 0;
            for i in 0..4 {
                for j in i..4 {
                    m[idx] = a * k[i] * k[j];
                    idx += 1;
                }
            }
            for &v in &f.v {
                for (s, t) in q[v as usize].iter_mut().zip(&m) {
                    *s += t;
                }
                area[v as usize] += a;
            }
        }
        SurfaceQuadrics { q, area }
    }

    fn eval(m: &[f64; 10], x: [f64; 3]) -> f64 {
        let h = [x[0], x[1], x[2], 1.0];
        let mut s = 0.0;
        let mut idx = 0;
        for i in 0..4 {
            for j in i..4 {
                s += if i == j { m[idx] * h[i] * h[i] } else { 2.0 * m[idx] * h[i] * h[j] };
                idx += 1;
            }
        }
        s
    }

    fn sum(&self, u: u32, w: u32) -> ([f64; 10], f64) {
        let (a, b) = (&self.q[u as usize], &self.q[w as usize]);
        (std::array::from_fn(|i| a[i] + b[i]), self.area[u as usize] + self.area[w as usize])
    }

    /// Area-weighted mean squared distance of `x` from the planes merged into `u` and `w` (0
    /// when neither is on a surface).
    pub fn error(&self, u: u32, w: u32, x: [f64; 3]) -> f64 {
        let (m, a) = self.sum(u, w);
        if a > 0.0 { (Self::eval(&m, x) / a).max(0.0) } else { 0.0 }
    }

    /// Area-weighted mean squared distance of vertex `v` at `x` from the planes merged into it.
    pub fn vertex_error(&self, v: u32, x: [f64; 3]) -> f64 {
        let a = self.area[v as usize];
        if a > 0.0 { (Self::eval(&self.q[v as usize], x) / a).max(0.0) } else { 0.0 }
    }

    /// The point of the segment from `xu` to `xw` of least merged error.
    pub fn best_on_segment(&self, u: u32, w: u32, xu: [f64; 3], xw: [f64; 3]) -> [f64; 3] {
        let (m, _) = self.sum(u, w);
        // e(t) = Q(xu + t (xw − xu)) is quadratic in t: fit it from three values
        let at = |t: f64| std::array::from_fn(|k| xu[k] + t * (xw[k] - xu[k]));
        let (e0, e1, eh) = (Self::eval(&m, xu), Self::eval(&m, xw), Self::eval(&m, at(0.5)));
        // e(t) = a t² + b t + e0
        let a = 2.0 * (e0 + e1 - 2.0 * eh);
        let b = e1 - e0 - a;
        let t = if a > 0.0 {
            (-b / (2.0 * a)).clamp(0.0, 1.0)
        } else if e1 < e0 {
            1.0
        } else {
            0.0
        };
        at(t)
    }

    /// Merges `u` into `w`.
    pub fn merge(&mut self, u: u32, w: u32) {
        let (m, a) = self.sum(u, w);
        self.q[w as usize] = m;
        self.area[w as usize] = a;
    }

    /// Keeps the vertices with `keep[v]`, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        let mut i = 0;
        self.q.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        let mut i = 0;
        self.area.retain(|_| {
            i += 1;
            keep[i - 1]
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadric_is_squared_distance_to_a_plane() {
        // one tet with a face in the plane z = 1
        let mut m =
            TetMesh::new(vec![[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 0.0]], vec![[0, 1, 2, 3]]);
        if geometry::quality::tet_signed_volume(&m.corners(0)) < 0.0 {
            m.cells[0] = [1, 0, 2, 3];
        }
        let stars = crate::faces::vertex_stars(&m);
        let faces = crate::faces::classify_faces(&m, &stars);
        let q = SurfaceQuadrics::new(&m, &faces);
        // vertex 0 is on three faces: z = 1, x = 0 and y = 0; at (0, 0, 1) it is on all of them
        assert!(q.error(0, 0, [0.0, 0.0, 1.0]) < 1e-12);
        let e = q.error(0, 0, [0.5, 0.5, 1.0]);
        assert!(e > 0.0);
        // the best point of a segment leaving the planes is its start
        let b = q.best_on_segment(0, 0, [0.0, 0.0, 1.0], [0.3, 0.3, 1.4]);
        assert!(norm(sub(b, [0.0, 0.0, 1.0])) < 1e-9);
    }
}
