//! Connectivity derived once from a [`TriMesh`]: edges, adjacency in CSR form, boundary loops,
//! components, Euler characteristic, genus, manifoldness and orientation.
//!
//! Built for hard inputs too: non-manifold edges, bow-tie vertices, inconsistent orientation
//! and open boundaries are counted and reported, not refused — pipelines that need a closed
//! 2-manifold call [`Topology::require_closed_manifold`], which names the first problem.

use crate::TriMesh;
use crate::csr::Csr;
use crate::error::{GeometryError, Result};

/// Derived connectivity of a triangle mesh. All relations are deterministic (sorted or in
/// face order) so algorithms built on them give the same result on every run.
#[derive(Debug, Clone)]
pub struct Topology {
    num_vertices: usize,
    /// Unique undirected edges `(a, b)` with `a < b`, sorted.
    pub edges: Vec<[u32; 2]>,
    /// Edge → incident faces, in face order.
    pub edge_faces: Csr,
    /// Face → its three edges: `(v0 v1), (v1 v2), (v2 v0)`.
    pub face_edges: Vec<[u32; 3]>,
    /// Face → faces sharing an edge with it (sorted, without itself).
    pub face_faces: Csr,
    /// Vertex → incident faces, in face order.
    pub vertex_faces: Csr,
    /// Vertex → neighbouring vertices along edges (sorted).
    pub vertex_vertices: Csr,
    /// Boundary loops as vertex cycles (an open chain, possible only on non-manifold
    /// boundaries, is listed as traced).
    pub boundary_loops: Vec<Vec<u32>>,
    /// Connected component of every face (components connected through shared vertices),
    /// numbered in order of first face.
    pub face_component: Vec<u32>,
    /// Number of connected components.
    pub num_components: usize,
    /// Edges with more than two incident faces.
    pub nonmanifold_edges: Vec<u32>,
    /// Vertices whose incident faces form more than one edge-connected fan.
    pub nonmanifold_vertices: Vec<u32>,
    /// Manifold interior edges whose two faces traverse them in the same direction.
    pub inconsistent_edges: Vec<u32>,
    /// True when a consistent orientation exists (flipping some faces would fix
    /// `inconsistent_edges`); false for Möbius-like surfaces or non-manifold ones.
    pub orientable: bool,
    /// Vertices referenced by at least one face.
    pub referenced_vertices: usize,
}

impl Topology {
    /// Derives the topology. Errors only when the mesh cannot be indexed (empty, out-of-range
    /// index); hard topology is reported in the fields.
    pub fn new(mesh: &TriMesh) -> Result<Topology> {
        if mesh.triangles.is_empty() {
            return Err(GeometryError::Empty("triangle mesh"));
        }
        crate::validate::check_index_range(&mesh.triangles, mesh.num_vertices(), "triangle")?;
        let nv = mesh.num_vertices();
        let nf = mesh.num_faces();

        // Edges by sorting (min, max, face, corner): O(F log F), deterministic.
        let mut half: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(3 * nf);
        for (f, t) in mesh.triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                half.push((a.min(b), a.max(b), f as u32, k as u8));
            }
        }
        half.sort_unstable();
        let mut edges: Vec<[u32; 2]> = Vec::new();
        let mut face_edges = vec![[0u32; 3]; nf];
        let mut ef_pairs: Vec<(u32, u32)> = Vec::with_capacity(3 * nf);
        for (i, &(a, b, f, k)) in half.iter().enumerate() {
            if i == 0 || (half[i - 1].0, half[i - 1].1) != (a, b) {
                edges.push([a, b]);
            }
            let e = (edges.len() - 1) as u32;
            face_edges[f as usize][k as usize] = e;
            ef_pairs.push((e, f));
        }
        let edge_faces = Csr::from_pairs(edges.len(), ef_pairs.iter().copied());

        let face_faces = {
            let pairs = (0..nf).flat_map(|f| {
                let fe = face_edges[f];
                let ef = &edge_faces;
                fe.into_iter().flat_map(move |e| {
                    ef.row(e as usize).iter().filter(move |&&g| g as usize != f).map(move |&g| (f as u32, g))
                })
            });
            let mut c = Csr::from_pairs(nf, pairs);
            c.sort_dedup_rows();
            c
        };
        let vertex_faces = Csr::from_pairs(
            nv,
            mesh.triangles.iter().enumerate().flat_map(|(f, t)| t.iter().map(move |&v| (v, f as u32))),
        );
        let mut vertex_vertices =
            Csr::from_pairs(nv, edges.iter().filter(|[a, b]| a != b).flat_map(|&[a, b]| [(a, b), (b, a)]));
        vertex_vertices.sort_dedup_rows();
        let referenced_vertices = (0..nv).filter(|&v| vertex_faces.row_len(v) > 0).count();

        let nonmanifold_edges: Vec<u32> =
            (0..edges.len()).filter(|&e| edge_faces.row_len(e) > 2).map(|e| e as u32).collect();

        let mut topo = Topology {
            num_vertices: nv,
            edges,
            edge_faces,
            face_edges,
            face_faces,
            vertex_faces,
            vertex_vertices,
            boundary_loops: Vec::new(),
            face_component: Vec::new(),
            num_components: 0,
            nonmanifold_edges,
            nonmanifold_vertices: Vec::new(),
            inconsistent_edges: Vec::new(),
            orientable: true,
            referenced_vertices,
        };
        topo.nonmanifold_vertices = topo.find_nonmanifold_vertices(mesh);
        topo.inconsistent_edges = topo.find_inconsistent_edges(mesh);
        topo.orientable = topo.nonmanifold_edges.is_empty() && topo.check_orientable(mesh);
        let (comp, n) = topo.vertex_connected_components(mesh);
        topo.face_component = comp;
        topo.num_components = n;
        topo.boundary_loops = topo.trace_boundary_loops(mesh);
        Ok(topo)
    }

    /// Number of vertices of the mesh (referenced or not).
    pub fn num_vertices(&self) -> usize {
        self.num_vertices
    }

    /// Number of faces.
    pub fn num_faces(&self) -> usize {
        self.face_edges.len()
    }

    /// Number of unique edges.
    pub fn num_edges(&self) -> usize {
        self.edges.len()
    }

    /// Edges with exactly one incident face.
    pub fn boundary_edges(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.edges.len()).filter(|&e| self.edge_faces.row_len(e) == 1).map(|e| e as u32)
    }

    /// χ = V − E + F over the vertices that faces reference (isolated vertices are not part of
    /// the surface).
    pub fn euler_characteristic(&self) -> i64 {
        self.referenced_vertices as i64 - self.edges.len() as i64 + self.num_faces() as i64
    }

    /// True when every edge has at most two faces and every vertex one fan.
    pub fn is_manifold(&self) -> bool {
        self.nonmanifold_edges.is_empty() && self.nonmanifold_vertices.is_empty()
    }

    /// True when there is no boundary edge.
    pub fn is_closed(&self) -> bool {
        self.boundary_loops.is_empty() && self.boundary_edges().next().is_none()
    }

    /// True when every manifold interior edge is traversed in opposite directions by its two
    /// faces and no edge is non-manifold.
    pub fn is_oriented(&self) -> bool {
        self.inconsistent_edges.is_empty() && self.nonmanifold_edges.is_empty()
    }

    /// Total genus g from χ = Σ_c (2 − 2g_c − b_c): `(2c − χ − b) / 2`. `None` where genus is
    /// not defined by this formula: non-manifold or non-orientable surfaces.
    pub fn genus(&self) -> Option<i64> {
        if !self.is_manifold() || !self.orientable {
            return None;
        }
        let twice = 2 * self.num_components as i64 - self.euler_characteristic() - self.boundary_loops.len() as i64;
        (twice >= 0 && twice % 2 == 0).then_some(twice / 2)
    }

    /// Errors naming the first reason the surface is not a closed, consistently oriented
    /// 2-manifold (checked in the order: non-manifold edge, non-manifold vertex, orientation,
    /// boundary).
    pub fn require_closed_manifold(&self, mesh: &TriMesh) -> Result<()> {
        if let Some(&e) = self.nonmanifold_edges.first() {
            let [a, b] = self.edges[e as usize];
            return Err(GeometryError::NonManifoldEdge { a, b, faces: self.edge_faces.row_len(e as usize) });
        }
        if let Some(&v) = self.nonmanifold_vertices.first() {
            return Err(GeometryError::NonManifoldVertex { vertex: v, fans: self.vertex_fans(mesh, v) });
        }
        if let Some(&e) = self.inconsistent_edges.first() {
            let [a, b] = self.edges[e as usize];
            let f = self.edge_faces.row(e as usize);
            return Err(GeometryError::InconsistentOrientation { first: f[0] as usize, second: f[1] as usize, a, b });
        }
        if let Some(e) = self.boundary_edges().next() {
            let [a, b] = self.edges[e as usize];
            return Err(GeometryError::OpenBoundary { loops: self.boundary_loops.len().max(1), a, b });
        }
        Ok(())
    }

    /// Index of the edge (a, b), if it exists.
    pub fn edge_index(&self, a: u32, b: u32) -> Option<u32> {
        let key = [a.min(b), a.max(b)];
        self.edges.binary_search(&key).ok().map(|i| i as u32)
    }

    /// Number of edge-connected fans of faces around `v` (1 for a manifold vertex).
    fn vertex_fans(&self, mesh: &TriMesh, v: u32) -> usize {
        let faces = self.vertex_faces.row(v as usize);
        if faces.is_empty() {
            return 0;
        }
        let mut parent: Vec<usize> = (0..faces.len()).collect();
        fn find(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for (i, &f) in faces.iter().enumerate() {
            let t = mesh.triangles[f as usize];
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != v && b != v {
                    continue;
                }
                let e = self.face_edges[f as usize][k] as usize;
                for &g in self.edge_faces.row(e) {
                    if let Some(j) = faces.iter().position(|&h| h == g) {
                        let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                        parent[ri.max(rj)] = ri.min(rj);
                    }
                }
            }
        }
        (0..faces.len()).filter(|&i| find(&mut parent, i) == i).count()
    }

    fn find_nonmanifold_vertices(&self, mesh: &TriMesh) -> Vec<u32> {
        (0..self.num_vertices as u32).filter(|&v| self.vertex_fans(mesh, v) > 1).collect()
    }

    /// +1 when face f traverses edge (a < b) as a→b, −1 as b→a.
    fn direction(mesh: &TriMesh, f: u32, a: u32, b: u32) -> i8 {
        let t = mesh.triangles[f as usize];
        for k in 0..3 {
            if t[k] == a && t[(k + 1) % 3] == b {
                return 1;
            }
            if t[k] == b && t[(k + 1) % 3] == a {
                return -1;
            }
        }
        0
    }

    fn find_inconsistent_edges(&self, mesh: &TriMesh) -> Vec<u32> {
        (0..self.edges.len())
            .filter(|&e| {
                let fs = self.edge_faces.row(e);
                let [a, b] = self.edges[e];
                fs.len() == 2 && a != b && Self::direction(mesh, fs[0], a, b) == Self::direction(mesh, fs[1], a, b)
            })
            .map(|e| e as u32)
            .collect()
    }

    /// Breadth-first assignment of flips across manifold edges; a conflict means no consistent
    /// orientation exists.
    fn check_orientable(&self, mesh: &TriMesh) -> bool {
        let nf = self.num_faces();
        let mut flip: Vec<i8> = vec![0; nf]; // 0 unvisited, ±1 orientation relative to the seed
        let mut queue = std::collections::VecDeque::new();
        for seed in 0..nf {
            if flip[seed] != 0 {
                continue;
            }
            flip[seed] = 1;
            queue.push_back(seed as u32);
            while let Some(f) = queue.pop_front() {
                for &e in &self.face_edges[f as usize] {
                    let fs = self.edge_faces.row(e as usize);
                    if fs.len() != 2 {
                        continue;
                    }
                    let g = if fs[0] == f { fs[1] } else { fs[0] };
                    let [a, b] = self.edges[e as usize];
                    if a == b {
                        continue;
                    }
                    let df = Self::direction(mesh, f, a, b) * flip[f as usize];
                    // g must traverse the edge opposite to f once both are flipped as assigned.
                    let want = -df * Self::direction(mesh, g, a, b);
                    if flip[g as usize] == 0 {
                        flip[g as usize] = want;
                        queue.push_back(g);
                    } else if flip[g as usize] != want {
                        return false;
                    }
                }
            }
        }
        true
    }

    fn vertex_connected_components(&self, mesh: &TriMesh) -> (Vec<u32>, usize) {
        let nf = self.num_faces();
        let mut comp = vec![u32::MAX; nf];
        let mut n = 0u32;
        let mut stack = Vec::new();
        for seed in 0..nf {
            if comp[seed] != u32::MAX {
                continue;
            }
            comp[seed] = n;
            stack.push(seed as u32);
            while let Some(f) = stack.pop() {
                for &v in &mesh.triangles[f as usize] {
                    for &g in self.vertex_faces.row(v as usize) {
                        if comp[g as usize] == u32::MAX {
                            comp[g as usize] = n;
                            stack.push(g);
                        }
                    }
                }
            }
            n += 1;
        }
        (comp, n as usize)
    }

    /// Traces boundary edges into loops, following each face's direction where it can, so a
    /// consistently oriented surface gets loops that run with its faces.
    fn trace_boundary_loops(&self, mesh: &TriMesh) -> Vec<Vec<u32>> {
        let boundary: Vec<u32> = self.boundary_edges().collect();
        if boundary.is_empty() {
            return Vec::new();
        }
        // Directed boundary edges (from, to, edge id), sorted by `from` for lookup.
        let mut directed: Vec<(u32, u32, u32)> = boundary
            .iter()
            .map(|&e| {
                let [a, b] = self.edges[e as usize];
                let f = self.edge_faces.row(e as usize)[0];
                if Self::direction(mesh, f, a, b) >= 0 { (a, b, e) } else { (b, a, e) }
            })
            .collect();
        directed.sort_unstable();
        // Undirected incidence so that loops close even across inconsistent orientation.
        let inc = Csr::from_pairs(
            self.num_vertices,
            directed.iter().enumerate().flat_map(|(i, &(a, b, _))| [(a, i as u32), (b, i as u32)]),
        );
        let mut used = vec![false; directed.len()];
        let mut loops = Vec::new();
        for start in 0..directed.len() {
            if used[start] {
                continue;
            }
            used[start] = true;
            let (first, mut cur, _) = directed[start];
            let mut lp = vec![first];
            while cur != first {
                lp.push(cur);
                let next = inc.row(cur as usize).iter().copied().find(|&i| !used[i as usize]);
                match next {
                    Some(i) => {
                        used[i as usize] = true;
                        let (a, b, _) = directed[i as usize];
                        cur = if a == cur { b } else { a };
                    }
                    None => break,
                }
            }
            loops.push(lp);
        }
        loops
    }
}
