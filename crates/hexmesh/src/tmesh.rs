//! The volumetric T-mesh (thesis 4.3, 5.3): a conforming hex mesh's cells subdivided into
//! eight, recursively, where the hex boundary is farther from the input surface than a
//! tolerance — the control mesh of solid T-splines.
//!
//! - **Base mesh**: the thesis subdivides the uniform mesh; here it is the finished mesh
//!   (uniform, pillowed, optimised). The uniform mesh's hexes with two faces on the boundary
//!   along a smooth polycube edge are nearly flat, and subdividing a flat hex gives flat
//!   children — its T-mesh would keep them (and any inverted one). Every hex of the base mesh
//!   is an octree root; a node is named by its multilinear weights on the corners of the
//!   smallest root vertex, edge, face or cell holding it, which two roots sharing a face agree
//!   on whatever their corner order.
//! - **Criterion** (5.3: "we check the projection distance from the hex mesh boundary to the
//!   input triangular mesh"): a leaf with a face on the boundary is split while the largest
//!   distance from its face's bilinear patch (3×3 samples) to the input exceeds `tolerance` ×
//!   the input's bounding-box diagonal, up to `max_levels` levels.
//! - **Pairing rule**: the eight children of a cell form a block and are split all or none
//!   (4.3), so a split below the root splits the leaf's seven siblings too.
//! - **Strong balance**: leaves that share a point differ by at most one level (2:1 across
//!   faces, edges and corners, [79, 42]); after each round of splits, coarser leaves next to
//!   ones two levels finer are split until none is.
//! - **Placement**: a new node on a cell edge is its midpoint, on a face the Coons patch of the
//!   face's edges at its centre, inside the transfinite (Coons) interpolation of the cell's
//!   faces — so a boundary that moved onto the surface carries the nodes under it along.
//!   New boundary nodes are projected onto the surface; those on a sharp polycube edge are
//!   placed on the edge through the polycube's inverse map instead, so features stay.
//!
//! Nodes inside a coarser leaf's edge or face (T-junctions) are *hanging*: marked per node and
//! counted per hex, as T-spline construction needs them.

use std::collections::{HashMap, HashSet};

use geometry::closest::TriangleBvh;
use geometry::quality::{HexQuality, hex_mesh_quality, hex_min_jacobian};
use geometry::{HexMesh, TriMesh};
use polycube::InverseMap;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::HexError;
use crate::metrics::{Hausdorff, hausdorff};
use crate::optimise::Freedom;
use crate::placement::{BoundaryNode, Slide};

/// Parameters of the T-mesh.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TMeshParams {
    /// Split a boundary leaf while its face is farther than this from the input (fraction of
    /// the input's bounding-box diagonal).
    pub tolerance: f64,
    /// Levels of subdivision at most (the thesis' models use two or three).
    pub max_levels: usize,
    /// Refuse to build more leaves than this (a tolerance too small for the surface).
    pub max_hexes: usize,
}

impl Default for TMeshParams {
    fn default() -> Self {
        TMeshParams { tolerance: 0.002, max_levels: 3, max_hexes: 4_000_000 }
    }
}

impl TMeshParams {
    /// The parameters' ranges.
    pub fn validate(&self) -> Result<(), HexError> {
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return Err(HexError::InvalidParameter {
                name: "tolerance",
                message: format!("{} (must be > 0)", self.tolerance),
            });
        }
        if self.max_hexes == 0 {
            return Err(HexError::InvalidParameter {
                name: "T-mesh hexes", message: "at most 0 (must be ≥ 1)".into()
            });
        }
        if !(1..=6).contains(&self.max_levels) {
            return Err(HexError::InvalidParameter {
                name: "T-mesh levels",
                message: format!("{} (must be 1 to 6)", self.max_levels),
            });
        }
        Ok(())
    }
}

/// What the T-mesh construction did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TMeshStats {
    /// Leaves (hexes).
    pub hexes: usize,
    /// Nodes.
    pub vertices: usize,
    /// Leaves per level (0: hexes of the base mesh).
    pub per_level: Vec<usize>,
    /// Nodes inside a coarser leaf's edge or face.
    pub hanging_nodes: usize,
    /// Cells split because of the distance criterion (with their blocks' siblings).
    pub split_for_distance: usize,
    /// Cells split to keep the octree balanced.
    pub split_for_balance: usize,
    /// Largest sampled distance of a boundary face to the input (relative to the diagonal)
    /// on the base mesh.
    pub max_distance_before: f64,
    /// The same after subdivision.
    pub max_distance_after: f64,
    /// Boundary faces still above the tolerance (at `max_levels`, or where the optimisation
    /// moved them).
    pub above_tolerance: usize,
    /// Boundary nodes off the surface (by more than 1e-6 of the diagonal) in the result:
    /// held short of it where pulling them onto it would have turned a leaf inside out.
    pub off_surface: usize,
    /// Inside hanging nodes not back on their coarse edge or face after the optimisation
    /// (that would have inverted a leaf).
    pub hanging_off: usize,
    /// Rounds of holding back.
    pub backoff_rounds: usize,
    /// Minimum scaled Jacobian and inverted leaves as subdivided, before the optimisation.
    pub subdivided: crate::pipeline::StageQuality,
    /// What the optimisation did (hanging nodes held; None without it).
    pub optimise: Option<crate::optimise::OptimiseStats>,
    /// Quality of the leaves.
    pub quality: HexQuality,
    /// Two-sided distance between the leaves' boundary and the input.
    pub hausdorff: Hausdorff,
}

/// The T-mesh.
#[derive(Debug, Clone)]
pub struct TMesh {
    /// Leaves, VTK order.
    pub mesh: HexMesh,
    /// Level of each leaf.
    pub level: Vec<u8>,
    /// Hanging nodes on each leaf's edges and faces.
    pub hanging_per_hex: Vec<u8>,
    /// Whether each node hangs.
    pub hanging: Vec<bool>,
    /// The leaves' boundary faces, counter-clockwise from outside.
    pub boundary: Vec<[u32; 4]>,
    /// Diagnostics.
    pub stats: TMeshStats,
}

/// A cell: level, root hex, coordinates in that level's units.
type Cell = (u8, u32, [u32; 3]);

/// A node's name: (root node, weight) for the nonzero multilinear weights, ascending, padded.
type Key = [(u32, u32); 8];

/// How a node was made: from the base mesh, or from nodes made before it.
#[derive(Debug, Clone)]
enum Recipe {
    Base,
    /// The midpoint of an edge.
    Edge([u32; 2]),
    /// The Coons patch's centre of a face: its edge midpoints, its corners.
    Face([u32; 4], [u32; 4]),
    /// The transfinite interpolation's centre of a cell: face centres, edge midpoints, corners.
    Centre([u32; 6], [u32; 12], [u32; 8]),
}

/// A boundary node on a sharp polycube edge: its polycube point and charts.
#[derive(Debug, Clone)]
struct Feature {
    polycube: [f64; 3],
    charts: Vec<u32>,
    /// The edge's polycube axis.
    axis: usize,
    /// On a sharp edge's inside (not a corner of one).
    edge: bool,
}

/// VTK hexahedron corners as offsets.
const CORNERS: [[u32; 3]; 8] = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];

struct Octree<'a> {
    hexes: &'a [[u32; 8]],
    /// Per root: whether its face (2·axis + minus) is on the boundary.
    root_face: Vec<[bool; 6]>,
    boundary_nodes: HashSet<u32>,
    boundary_edges: HashSet<[u32; 2]>,
    boundary_quads: HashSet<[u32; 4]>,
    /// Fine units per root edge (2^max_levels).
    fine: u32,
    max_levels: u8,
    refined: HashSet<Cell>,
    /// Per node position: the finest level of a leaf with a corner there.
    finest: HashMap<Key, u8>,
    /// Cells split, not yet given nodes.
    fresh: Vec<Cell>,
    index: HashMap<Key, u32>,
    positions: Vec<[f64; 3]>,
    feature: Vec<Option<Feature>>,
    /// Per node: on the boundary.
    on_surface: Vec<bool>,
    recipe: Vec<Recipe>,
    /// A boundary node's place on a sharp edge (None: the nearest surface point).
    target: Vec<Option<[f64; 3]>>,
    /// How far a boundary node goes from its recipe's point to the surface (1: onto it).
    pull: Vec<f64>,
}

impl Octree<'_> {
    fn span(&self, level: u8) -> u32 {
        self.fine >> level
    }

    /// The name of the point at fine coordinates `x` of root `r`.
    fn key(&self, r: u32, x: [u32; 3]) -> Key {
        let f = self.fine;
        let mut k: Key = [(u32::MAX, 0); 8];
        let mut n = 0;
        for (ci, o) in CORNERS.iter().enumerate() {
            let w: u32 = (0..3).map(|a| if o[a] == 1 { x[a] } else { f - x[a] }).product();
            if w > 0 {
                k[n] = (self.hexes[r as usize][ci], w);
                n += 1;
            }
        }
        k[..n].sort_unstable();
        k
    }

    /// Whether the point named `k` is on the boundary (its smallest root entity is).
    fn on_boundary(&self, k: &Key) -> bool {
        let n = k.iter().take_while(|e| e.0 != u32::MAX).count();
        match n {
            1 => self.boundary_nodes.contains(&k[0].0),
            2 => self.boundary_edges.contains(&[k[0].0, k[1].0]),
            4 => self.boundary_quads.contains(&[k[0].0, k[1].0, k[2].0, k[3].0]),
            _ => false,
        }
    }

    /// Fine coordinates of local point `i` ({0, 1, 2}³) of cell `(m, _, c)`'s split.
    fn local(&self, (m, _, c): Cell, i: [u32; 3]) -> [u32; 3] {
        let s = self.span(m);
        [0, 1, 2].map(|a| c[a] * s + i[a] * (s / 2))
    }

    /// Splits `cell` with its whole block (its siblings) below the root.
    fn split_block(&mut self, cell: Cell) {
        let (m, r, c) = cell;
        if m == 0 {
            self.split(cell);
            return;
        }
        let base = c.map(|x| x & !1);
        for o in CORNERS {
            self.split((m, r, [base[0] + o[0], base[1] + o[1], base[2] + o[2]]));
        }
    }

    fn split(&mut self, cell: Cell) {
        if self.refined.insert(cell) {
            self.fresh.push(cell);
            for i in local_points_all() {
                let k = self.key(cell.1, self.local(cell, i));
                let e = self.finest.entry(k).or_insert(0);
                *e = (*e).max(cell.0 + 1);
            }
        }
    }

    /// Splits leaves until leaves sharing a point differ by one level at most: a leaf at level
    /// l is split while a point of its boundary on the level-(l+1) grid is a corner of a
    /// leaf at l+2 or finer (with blocks kept whole, such a point exists whenever a leaf that
    /// fine touches it).
    fn balance(&mut self) -> usize {
        let mut split = 0;
        loop {
            let before = self.refined.len();
            for leaf in self.leaves() {
                if leaf.0 + 2 > self.max_levels {
                    continue;
                }
                let too_fine = local_points_all().filter(|&i| i != [1, 1, 1]).any(|i| {
                    let k = self.key(leaf.1, self.local(leaf, i));
                    self.finest.get(&k).is_some_and(|&l| l >= leaf.0 + 2)
                });
                if too_fine {
                    self.split_block(leaf);
                }
            }
            if self.refined.len() == before {
                return split;
            }
            split += self.refined.len() - before;
        }
    }

    fn node(&self, k: &Key) -> u32 {
        self.index[k]
    }

    fn add(&mut self, k: Key, x: [f64; 3], feature: Option<Feature>) {
        self.on_surface.push(self.on_boundary(&k));
        self.index.insert(k, self.positions.len() as u32);
        self.positions.push(x);
        self.feature.push(feature);
    }

    /// Nodes of the freshly split cells: edges, then faces, then centres, each from what is
    /// already placed.
    fn place(&mut self, bvh: &TriangleBvh, inverse: Option<&InverseMap>) {
        let mut fresh = std::mem::take(&mut self.fresh);
        fresh.sort_unstable();
        for &cell in &fresh {
            let key = |t: &Self, i: [u32; 3]| t.key(cell.1, t.local(cell, i));
            let node = |t: &Self, i: [u32; 3]| t.node(&key(t, i));
            // Edge midpoints: the local index with one 1.
            for i in local_points(1) {
                let k = key(self, i);
                if self.index.contains_key(&k) {
                    continue;
                }
                let na = node(self, i.map(|x| if x == 1 { 0 } else { x }));
                let nb = node(self, i.map(|x| if x == 1 { 2 } else { x }));
                // On a sharp polycube edge: halfway along the edge on the polycube.
                let on_feature = match (&self.feature[na as usize], &self.feature[nb as usize], inverse) {
                    // Two corners of sharp edges may share two charts across a smooth edge:
                    // one end must be inside a sharp edge.
                    (Some(fa), Some(fb), Some(inv)) if self.on_boundary(&k) && (fa.edge || fb.edge) => {
                        let common: Vec<u32> = fa.charts.iter().copied().filter(|c| fb.charts.contains(c)).collect();
                        let q = [0, 1, 2].map(|a| 0.5 * (fa.polycube[a] + fb.polycube[a]));
                        let d = [0, 1, 2].map(|a| (fa.polycube[a] - fb.polycube[a]).abs());
                        let axis = (0..3).fold(0, |best, a| if d[a] > d[best] { a } else { best });
                        (common.len() >= 2)
                            .then(|| {
                                crate::optimise::on_edge(inv, &common, q)
                                    .map(|x| (x, Feature { polycube: q, charts: common, axis, edge: true }))
                            })
                            .flatten()
                    }
                    _ => None,
                };
                let (target, feature) = on_feature.map_or((None, None), |(x, f)| (Some(x), Some(f)));
                self.create(k, Recipe::Edge([na, nb]), target, feature, bvh);
            }
            // Face centres: the Coons patch of the face's four edges, at its centre.
            for i in local_points(2) {
                let k = key(self, i);
                if self.index.contains_key(&k) {
                    continue;
                }
                let free: Vec<usize> = (0..3).filter(|&a| i[a] == 1).collect();
                let mut edges = [0u32; 4];
                let mut corners = [0u32; 4];
                for (j, (u, w)) in [(free[0], free[1]), (free[1], free[0])].into_iter().enumerate() {
                    for (s, side) in [0, 2].into_iter().enumerate() {
                        let mut e = i;
                        e[u] = side;
                        edges[2 * j + s] = node(self, e);
                        if j == 0 {
                            for (t, end) in [0, 2].into_iter().enumerate() {
                                let mut c = e;
                                c[w] = end;
                                corners[2 * s + t] = node(self, c);
                            }
                        }
                    }
                }
                self.create(k, Recipe::Face(edges, corners), None, None, bvh);
            }
            // The centre: the transfinite interpolation of the six faces.
            let k = key(self, [1, 1, 1]);
            if !self.index.contains_key(&k) {
                let ids =
                    |t: &Self, ones: usize| local_points(ones).into_iter().map(|i| node(t, i)).collect::<Vec<u32>>();
                let (f, e, v) = (ids(self, 2), ids(self, 1), ids(self, 0));
                let recipe = Recipe::Centre(
                    f.try_into().unwrap_or_default(),
                    e.try_into().unwrap_or([0; 12]),
                    v.try_into().unwrap_or_default(),
                );
                self.create(k, recipe, None, None, bvh);
            }
        }
    }

    fn create(
        &mut self,
        k: Key,
        recipe: Recipe,
        target: Option<[f64; 3]>,
        feature: Option<Feature>,
        bvh: &TriangleBvh,
    ) {
        self.add(k, [0.0; 3], feature);
        self.recipe.push(recipe);
        self.target.push(target);
        self.pull.push(1.0);
        let v = self.positions.len() - 1;
        self.positions[v] = self.evaluate(v, bvh);
    }

    /// Node v's position from the nodes it was made from: its recipe's point, pulled onto the
    /// surface (its target, or the nearest surface point) by its pull for a boundary node.
    fn evaluate(&self, v: usize, bvh: &TriangleBvh) -> [f64; 3] {
        let sum = |ids: &[u32], w: f64, acc: &mut [f64; 3]| {
            for &u in ids {
                let x = self.positions[u as usize];
                for q in 0..3 {
                    acc[q] += w * x[q];
                }
            }
        };
        let mut x = [0.0; 3];
        match &self.recipe[v] {
            Recipe::Base => return self.positions[v],
            Recipe::Edge(ab) => sum(ab, 0.5, &mut x),
            Recipe::Face(e, c) => {
                sum(e, 0.5, &mut x);
                sum(c, -0.25, &mut x);
            }
            Recipe::Centre(f, e, c) => {
                sum(f, 0.5, &mut x);
                sum(e, -0.25, &mut x);
                sum(c, 0.125, &mut x);
            }
        }
        if !self.on_surface[v] || self.pull[v] == 0.0 {
            return x;
        }
        let y = self.target[v].or_else(|| bvh.nearest(x).map(|(_, _, y)| y)).unwrap_or(x);
        [0, 1, 2].map(|q| x[q] + self.pull[v] * (y[q] - x[q]))
    }

    /// Every node again from its recipe, in the order they were made.
    fn reevaluate(&mut self, bvh: &TriangleBvh) {
        for v in 0..self.positions.len() {
            self.positions[v] = self.evaluate(v, bvh);
        }
    }

    /// The leaves (unsplit roots, and unsplit children of split cells), sorted.
    fn leaves(&self) -> Vec<Cell> {
        let mut out: Vec<Cell> =
            (0..self.hexes.len() as u32).map(|r| (0, r, [0; 3])).filter(|c| !self.refined.contains(c)).collect();
        for &(m, r, c) in &self.refined {
            for o in CORNERS {
                let child = (m + 1, r, [2 * c[0] + o[0], 2 * c[1] + o[1], 2 * c[2] + o[2]]);
                if !self.refined.contains(&child) {
                    out.push(child);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The boundary faces of a leaf: (axis, plus).
    fn boundary_faces(&self, (m, r, c): Cell) -> Vec<(usize, bool)> {
        let last = (1u32 << m) - 1;
        let mut out = Vec::new();
        for axis in 0..3 {
            for plus in [true, false] {
                let face = 2 * axis + usize::from(!plus);
                if self.root_face[r as usize][face] && c[axis] == if plus { last } else { 0 } {
                    out.push((axis, plus));
                }
            }
        }
        out
    }

    /// The corner names of a leaf face, counter-clockwise from outside.
    fn face_keys(&self, (m, r, c): Cell, axis: usize, plus: bool) -> [Key; 4] {
        let s = self.span(m);
        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
        let corner = |du: u32, dw: u32| {
            let mut k = c.map(|x| x * s);
            k[axis] += if plus { s } else { 0 };
            k[u] += du * s;
            k[w] += dw * s;
            self.key(r, k)
        };
        let mut q = [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)];
        if !plus {
            q.reverse();
        }
        q
    }

    /// Largest sampled distance from a leaf's boundary faces to the surface.
    fn distance(&self, cell: Cell, bvh: &TriangleBvh) -> f64 {
        self.boundary_faces(cell)
            .into_iter()
            .map(|(axis, plus)| {
                face_distance(&self.face_keys(cell, axis, plus).map(|k| self.positions[self.node(&k) as usize]), bvh)
            })
            .fold(0.0, f64::max)
    }
}

/// Largest distance from the bilinear patch of quad `x` to the surface, at 3×3 samples.
fn face_distance(x: &[[f64; 3]; 4], bvh: &TriangleBvh) -> f64 {
    let mut worst: f64 = 0.0;
    for s in [0.25, 0.5, 0.75] {
        for t in [0.25, 0.5, 0.75] {
            let p = [0, 1, 2].map(|q| {
                (1.0 - s) * (1.0 - t) * x[0][q] + s * (1.0 - t) * x[1][q] + s * t * x[2][q] + (1.0 - s) * t * x[3][q]
            });
            if let Some((d, _, _)) = bvh.nearest(p) {
                worst = worst.max(d);
            }
        }
    }
    worst
}

/// Local points of a split cell ({0, 1, 2}³) with exactly `ones` coordinates equal to 1.
fn local_points(ones: usize) -> Vec<[u32; 3]> {
    local_points_all().filter(|p| p.iter().filter(|&&x| x == 1).count() == ones).collect()
}

/// All 27 local points of a split cell.
fn local_points_all() -> impl Iterator<Item = [u32; 3]> {
    (0..27u32).map(|i| [i % 3, (i / 3) % 3, i / 9])
}

/// The T-mesh of the conforming hex mesh (`positions`, `hexes` right-handed in VTK order,
/// `quads` its boundary counter-clockwise from outside, `freedom` each node's as the
/// optimiser left it) on the input `mesh`.
#[allow(clippy::too_many_arguments)]
pub fn tmesh(
    positions: &[[f64; 3]],
    hexes: &[[u32; 8]],
    quads: &[[u32; 4]],
    freedom: &[Freedom],
    mesh: &TriMesh,
    bvh: &TriangleBvh,
    inverse: Option<&InverseMap>,
    p: &TMeshParams,
    optimise: &crate::optimise::OptimiseParams,
) -> Result<TMesh, HexError> {
    p.validate()?;
    let diagonal = mesh.bounding_box().diagonal();
    let tol = p.tolerance * diagonal;
    let sorted = |mut q: [u32; 4]| {
        q.sort_unstable();
        q
    };
    let boundary_quads: HashSet<[u32; 4]> = quads.iter().map(|&q| sorted(q)).collect();
    let mut boundary_edges = HashSet::new();
    let mut boundary_nodes = HashSet::new();
    for q in quads {
        for i in 0..4 {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            boundary_edges.insert([a.min(b), a.max(b)]);
            boundary_nodes.insert(a);
        }
    }
    let root_face: Vec<[bool; 6]> = hexes
        .iter()
        .map(|h| {
            let mut f = [false; 6];
            for axis in 0..3 {
                for plus in [true, false] {
                    let mut q = [0u32; 4];
                    let mut n = 0;
                    for (ci, o) in CORNERS.iter().enumerate() {
                        if (o[axis] == 1) == plus {
                            q[n] = h[ci];
                            n += 1;
                        }
                    }
                    f[2 * axis + usize::from(!plus)] = boundary_quads.contains(&sorted(q));
                }
            }
            f
        })
        .collect();
    let mut t = Octree {
        hexes,
        root_face,
        boundary_nodes,
        boundary_edges,
        boundary_quads,
        fine: 1u32 << p.max_levels,
        max_levels: p.max_levels as u8,
        refined: HashSet::new(),
        finest: HashMap::new(),
        fresh: Vec::new(),
        index: HashMap::new(),
        positions: Vec::new(),
        feature: Vec::new(),
        on_surface: Vec::new(),
        recipe: Vec::new(),
        target: Vec::new(),
        pull: Vec::new(),
    };
    if let Some(h) = hexes.iter().find(|h| h.iter().any(|&v| v as usize >= positions.len())) {
        return Err(HexError::InvalidParameter {
            name: "T-mesh base",
            message: format!("hex {h:?} names a node past the {} there are", positions.len()),
        });
    }
    if freedom.len() != positions.len() {
        return Err(HexError::InvalidParameter {
            name: "T-mesh base",
            message: format!("{} freedoms for {} nodes", freedom.len(), positions.len()),
        });
    }
    // Base nodes keep their numbers.
    let mut corner_of: Vec<Option<(u32, usize)>> = vec![None; positions.len()];
    for (r, h) in hexes.iter().enumerate() {
        for (ci, &v) in h.iter().enumerate() {
            corner_of[v as usize].get_or_insert((r as u32, ci));
        }
    }
    if corner_of.iter().any(Option::is_none) {
        return Err(HexError::InvalidParameter { name: "T-mesh base", message: "a node is in no hex".into() });
    }
    for (v, c) in corner_of.iter().enumerate() {
        let (r, ci) = c.unwrap_or_default();
        let feature = match &freedom[v] {
            Freedom::Surface(BoundaryNode { polycube, charts, slide: Slide::Edge { axis } }) => {
                Some(Feature { polycube: *polycube, charts: charts.clone(), axis: *axis, edge: true })
            }
            Freedom::Surface(BoundaryNode { polycube, charts, slide: Slide::Fixed }) => {
                Some(Feature { polycube: *polycube, charts: charts.clone(), axis: 0, edge: false })
            }
            _ => None,
        };
        let k = t.key(r, CORNERS[ci].map(|x| x * t.fine));
        t.add(k, positions[v], feature);
        t.recipe.push(Recipe::Base);
        t.target.push(None);
        t.pull.push(1.0);
    }
    let (mut split_for_distance, mut split_for_balance) = (0, 0);
    let mut max_before = 0.0;
    // Leaves the balance makes at coarser levels are checked in the next round.
    let mut checked: HashSet<Cell> = HashSet::new();
    for level in 0..t.max_levels {
        let leaves: Vec<Cell> = t.leaves().into_iter().filter(|c| c.0 <= level && !checked.contains(c)).collect();
        checked.extend(leaves.iter().copied());
        let far: Vec<(Cell, f64)> = leaves.par_iter().map(|&c| (c, t.distance(c, bvh))).collect();
        if level == 0 {
            max_before = far.iter().map(|x| x.1).fold(0.0, f64::max);
        }
        let before = t.refined.len();
        for &(c, d) in &far {
            if d > tol {
                t.split_block(c);
            }
        }
        split_for_distance += t.refined.len() - before;
        split_for_balance += t.balance();
        // Check the count before placing nodes.
        if hexes.len() + 7 * t.refined.len() > p.max_hexes {
            return Err(HexError::InvalidParameter {
                name: "tolerance",
                message: format!(
                    "{} gives more than {} T-mesh hexes (raise it, or lower the levels or the resolution)",
                    p.tolerance, p.max_hexes
                ),
            });
        }
        t.place(bvh, inverse);
    }
    let leaves = t.leaves();
    let mut out_hexes: Vec<[u32; 8]> = Vec::with_capacity(leaves.len());
    let mut level = Vec::with_capacity(leaves.len());
    let mut hanging_per_hex = Vec::with_capacity(leaves.len());
    let mut hanging = vec![false; t.positions.len()];
    // An inside hanging node's coarse edge or face: its corners.
    let mut hang_on: Vec<Vec<u32>> = vec![Vec::new(); t.positions.len()];
    let mut boundary: Vec<[u32; 4]> = Vec::new();
    let mut per_level = vec![0usize; t.max_levels as usize + 1];
    for &leaf in &leaves {
        let (m, r, c) = leaf;
        let s = t.span(m);
        out_hexes.push(CORNERS.map(|o| t.node(&t.key(r, [0, 1, 2].map(|a| (c[a] + o[a]) * s)))));
        level.push(m);
        per_level[m as usize] += 1;
        // Edge midpoints and face centres that are nodes: a finer neighbour's corners.
        let mut count = 0u8;
        if m < t.max_levels {
            for ones in [1, 2] {
                for i in local_points(ones) {
                    if let Some(&v) = t.index.get(&t.key(r, t.local(leaf, i))) {
                        hanging[v as usize] = true;
                        count += 1;
                        // A face whose edge is on the boundary has that edge's midpoint pulled
                        // onto the surface: its centre follows it (the Coons patch), not the
                        // coarse face's corners, and is left where it is.
                        let bent = ones == 2
                            && local_points(1).into_iter().any(|j| {
                                (0..3).all(|a| if i[a] == 1 { true } else { j[a] == i[a] })
                                    && t.index
                                        .get(&t.key(r, t.local(leaf, j)))
                                        .is_some_and(|&u| t.on_surface[u as usize])
                            });
                        if !t.on_surface[v as usize] && !bent && hang_on[v as usize].is_empty() {
                            hang_on[v as usize] = local_points(0)
                                .into_iter()
                                .filter(|j| (0..3).all(|a| i[a] == 1 || j[a] == i[a]))
                                .map(|j| t.node(&t.key(r, t.local(leaf, j))))
                                .collect();
                        }
                    }
                }
            }
        }
        hanging_per_hex.push(count);
        for (axis, plus) in t.boundary_faces(leaf) {
            boundary.push(t.face_keys(leaf, axis, plus).map(|k| t.node(&k)));
        }
    }
    // The optimiser as for the base mesh, with base nodes as free as they were, new boundary
    // nodes on the surface (or on their sharp edge), hanging nodes held.
    let mut free: Vec<Freedom> = (0..t.positions.len())
        .map(|v| {
            if v < freedom.len() {
                return freedom[v].clone();
            }
            if hanging[v] {
                return Freedom::Fixed;
            }
            match &t.feature[v] {
                Some(f) => Freedom::Surface(BoundaryNode {
                    polycube: f.polycube,
                    charts: f.charts.clone(),
                    slide: Slide::Edge { axis: f.axis },
                }),
                None if t.on_surface[v] => {
                    Freedom::Surface(BoundaryNode { polycube: [0.0; 3], charts: Vec::new(), slide: Slide::Surface })
                }
                None => Freedom::Interior,
            }
        })
        .collect();
    // The corners of a coarse edge or face with a hanging node inside are held too: the
    // T-junction stays exactly on it.
    for corners in &hang_on {
        for &u in corners {
            free[u as usize] = Freedom::Fixed;
        }
    }
    // Where pulling new boundary nodes onto the surface turned a leaf inside out (the surface
    // cuts through a thin pillow hex), they are pulled half as far, round by round, over the
    // whole root — its nodes' placements all depend on its boundary. A root inverted already in
    // the base mesh is left as it is: its children are inverted whatever the pull.
    let mut by_root: HashMap<u32, Vec<usize>> = HashMap::new();
    for (e, leaf) in leaves.iter().enumerate() {
        by_root.entry(leaf.1).or_default().push(e);
    }
    let root_ok: Vec<bool> = hexes.iter().map(|h| hex_min_jacobian(&h.map(|v| positions[v as usize])) > 0.0).collect();
    let mut backoff_rounds = 0;
    for _ in 0..8 {
        let bad_roots: std::collections::BTreeSet<u32> = (0..leaves.len())
            .into_par_iter()
            .filter(|&e| root_ok[leaves[e].1 as usize])
            .filter(|&e| !(hex_min_jacobian(&out_hexes[e].map(|v| t.positions[v as usize])) > 0.0))
            .map(|e| leaves[e].1)
            .collect::<Vec<u32>>()
            .into_iter()
            .collect();
        if bad_roots.is_empty() {
            break;
        }
        backoff_rounds += 1;
        let mut marked = vec![false; t.positions.len()];
        for r in bad_roots {
            for &e in &by_root[&r] {
                for &v in &out_hexes[e] {
                    let v = v as usize;
                    marked[v] = t.on_surface[v] && !matches!(t.recipe[v], Recipe::Base);
                }
            }
        }
        for (v, &m) in marked.iter().enumerate() {
            if m {
                t.pull[v] = if t.pull[v] < 1.0 / 32.0 { 0.0 } else { 0.5 * t.pull[v] };
            }
        }
        t.reevaluate(bvh);
    }
    // Roots still inverted with no pull left were not inverted by the pull: theirs comes back.
    let still_bad: Vec<u32> = (0..leaves.len())
        .filter(|&e| root_ok[leaves[e].1 as usize])
        .filter(|&e| !(hex_min_jacobian(&out_hexes[e].map(|v| t.positions[v as usize])) > 0.0))
        .map(|e| leaves[e].1)
        .collect();
    if !still_bad.is_empty() {
        for r in still_bad {
            for &e in &by_root[&r] {
                for &v in &out_hexes[e] {
                    if t.pull[v as usize] == 0.0 {
                        t.pull[v as usize] = 1.0;
                    }
                }
            }
        }
        t.reevaluate(bvh);
    }
    let subdivided = crate::pipeline::stage(&t.positions, &out_hexes);
    let mut positions = t.positions;
    // The base mesh is optimised already: only the worst leaves' nodes are swept.
    // No coverage check: a leaf's face against a finer neighbour's is in one hex only, but it
    // is no boundary face.
    let optimise = crate::optimise::OptimiseParams { sweep_all_first: false, coverage: 0.0, ..*optimise };
    let optimise_stats = (optimise.untangle_passes + optimise.passes + optimise.tail_passes > 0).then(|| {
        let surface = crate::optimise::Surface { bvh, mesh, inverse };
        crate::optimise::optimise(&mut positions, &out_hexes, &mut free, &surface, &optimise)
    });
    // The optimiser held the inside hanging nodes and their coarse corners; they are put back
    // exactly on their coarse edge's midpoint or face's centre (a rounding apart from the
    // subdivision's), unless that inverts a leaf.
    let (start, list) = crate::optimise::incidence(positions.len(), &out_hexes);
    let mut hanging_off = 0;
    for v in 0..positions.len() {
        if hang_on[v].is_empty() {
            continue;
        }
        let x = [0, 1, 2]
            .map(|q| hang_on[v].iter().map(|&u| positions[u as usize][q]).sum::<f64>() / hang_on[v].len() as f64);
        let old = std::mem::replace(&mut positions[v], x);
        let valid = list[start[v] as usize..start[v + 1] as usize]
            .iter()
            .all(|&(e, _)| hex_min_jacobian(&out_hexes[e as usize].map(|u| positions[u as usize])) > 0.0);
        if !valid {
            positions[v] = old;
            hanging_off += 1;
        }
    }
    let off_surface = t
        .on_surface
        .iter()
        .enumerate()
        .filter(|&(v, &b)| b && bvh.nearest(positions[v]).is_some_and(|(d, _, _)| d > 1e-6 * diagonal))
        .count();
    let hex = HexMesh::new(positions, out_hexes);
    let after: Vec<f64> =
        boundary.par_iter().map(|q| face_distance(&q.map(|v| hex.positions[v as usize]), bvh)).collect();
    let above_tolerance = after.iter().filter(|&&d| d > tol).count();
    let max_after = after.iter().copied().fold(0.0, f64::max);
    let quality = hex_mesh_quality(&hex);
    let hd = hausdorff(&hex.positions, &boundary, mesh, bvh);
    let stats = TMeshStats {
        hexes: hex.len(),
        vertices: hex.positions.len(),
        per_level,
        hanging_nodes: hanging.iter().filter(|&&h| h).count(),
        split_for_distance,
        split_for_balance,
        max_distance_before: max_before / diagonal,
        max_distance_after: max_after / diagonal,
        above_tolerance,
        off_surface,
        hanging_off,
        backoff_rounds,
        subdivided,
        optimise: optimise_stats,
        quality,
        hausdorff: hd,
    };
    Ok(TMesh { mesh: hex, level, hanging_per_hex, hanging, boundary, stats })
}
