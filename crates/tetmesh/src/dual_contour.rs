//! Dual contouring of a labelled voxel grid into a conforming multi-material tet mesh (thesis 7.2).
//!
//! **Grid.** The grid points are the voxel centres with their labels; a *cell* is the cube of 8
//! neighbouring grid points; a *material-change edge* joins two grid points of different labels,
//! an *interior edge* two of the same label.
//!
//! **Dual vertices.** One per cell: the mass centre of the midpoints of the cell's
//! material-change edges for a boundary cell, the cell centre for an interior cell. The mass
//! centre always lies strictly inside its cell: a point on a face of the cube would need every
//! change-edge midpoint on that face, and a cube whose change edges all lie in one face has none.
//!
//! **Elements.** Every grid edge has four cells around it, whose dual vertices form a quad. An
//! interior edge gives the diamond (quad + both endpoints), split along the edge into 4 tets; a
//! material-change edge gives two pyramids (quad + one endpoint), each labelled with the material
//! of its endpoint and split into 2 tets along one quad diagonal — the same diagonal for both
//! pyramids, so the interface triangles are shared. Every triangle of a half-element at a grid
//! point `a` is `(a, d_i, d_j)` for two cells sharing a face, and the element of the other edge of
//! that face at `a` has the same triangle, so the mesh is conforming by construction; grid points
//! and dual vertices are numbered once (grid points first, in voxel order, then dual vertices in
//! cell order), so neighbours share them. Labels are the voxel values as `i32`.
//!
//! **Border.** The volume is padded by one layer of grid points: with label 0 when the background
//! is excluded (so materials touching the volume border get a boundary half a voxel outside
//! their border voxels' centres, exactly like an interface with background), and with an
//! *outside* marker, never meshed, when the background is meshed (so the background's outer
//! boundary is the volume's voxel boundary and the mesh covers the whole volume: edges into the
//! outside are not material changes, and a dual vertex of a cell straddling the outside keeps
//! the box face — its cell's centre plane — along that axis, so the mesh fills the voxel box
//! exactly). Every edge with
//! a real endpoint then has its four cells, so no element is missing at the border.
//!
//! **Orientation and validity.** Tets are emitted in the orientation they have in the undistorted
//! configuration (all dual vertices at cell centres), where every template is positive; a tet is
//! never "fixed" by swapping two vertices, which would fold it over its neighbour. Diamonds stay
//! positive for any dual vertices strictly inside their cells (the two endpoints lie on the edge's
//! line and consecutive dual vertices project into consecutive open quadrants around it). Pyramids
//! can fold where a quad is strongly non-planar (ambiguous configurations such as a
//! checkerboard's corners): the diagonal giving the larger minimum volume is taken, and if neither
//! diagonal makes every meshed tet of the edge positive (volume > 10⁻⁹ of a voxel), the dual
//! vertices of its four cells are pulled towards their cell centres (`centre + t·(mass − centre)`,
//! `t` halved per round, 0 after four halvings), repeated until every edge is valid. With `t = 0`
//! for all four cells the quad is the planar square through the edge's midpoint, so this ends.
//!
//! **Departures from the thesis.** The thesis resolves ambiguous cells by a trilinear test and
//! splits them into tetrahedra before dualising (thesis ref. 153); here ambiguous cells keep the plain
//! cell-by-cell dual and only the validity of the elements is repaired, by pulling dual vertices
//! towards their cell centres as above. The mesh stays conforming and valid, but where two voxels
//! of one material touch only along an edge or at a corner (a checkerboard), that material's
//! boundary surface is non-manifold there; [`crate::check_conformity`] reports it. Adaptivity
//! (octree cells) is not implemented.

use crate::error::TetError;
use geometry::quality::tet_signed_volume;
use geometry::{Grid3, TetMesh};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Label of the padding layer when the background is meshed: never meshed.
const OUTSIDE: u32 = u32::MAX;
/// Marks "no entry" in index maps.
const NONE: u32 = u32::MAX;
/// Smallest accepted tet volume, relative to a voxel's volume.
const MIN_REL_VOLUME: f64 = 1e-9;
/// Relaxation factor below which a dual vertex goes to its cell centre.
const MIN_T: f64 = 1.0 / 16.0;

/// Parameters of [`dual_contour`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DcParams {
    /// Mesh the background (label 0) too; by default it is excluded (thesis 7.2).
    pub background: bool,
    /// Largest accepted label value (a larger one is [`TetError::LabelOutOfRange`]); 255 by
    /// default, the range of an 8-bit label image. Capped at `i32::MAX`, the mesh's label type.
    pub max_label: u32,
}

impl Default for DcParams {
    fn default() -> Self {
        DcParams { background: false, max_label: 255 }
    }
}

/// Counts and timings of a dual-contouring run.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct DcDiagnostics {
    /// Pyramids emitted (one per meshed endpoint of a material-change edge), 2 tets each.
    pub pyramids: usize,
    /// Diamonds emitted (one per meshed interior edge), 4 tets each.
    pub diamonds: usize,
    /// Tetrahedra (2 · pyramids + 4 · diamonds).
    pub tets: usize,
    /// Vertices: meshed grid points plus dual vertices.
    pub vertices: usize,
    /// Cells with at least one material-change edge (dual vertex at a mass centre).
    pub boundary_cells: usize,
    /// Cells with an ambiguous face (labels `a b / b a` on its four corners, `a ≠ b`).
    pub ambiguous_cells: usize,
    /// Cells whose dual vertex was pulled towards the cell centre to keep every tet positive.
    pub relaxed_cells: usize,
    /// Rounds of that relaxation (0 when the mass centres were valid everywhere).
    pub relaxation_rounds: usize,
    /// Pyramid pairs split along the second quad diagonal (larger minimum volume).
    pub second_diagonal: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The mesh and its diagnostics.
#[derive(Debug, Clone)]
pub struct DcOutput {
    /// The tet mesh, positions in physical units, labels = voxel labels.
    pub mesh: TetMesh,
    /// Counts and timings.
    pub diagnostics: DcDiagnostics,
}

/// The padded lattice: grid points `0..dims+2` per axis (real voxel `i` is point `i + 1`), cells
/// `0..dims+1` (cell `c` spans points `c..=c+1`).
struct Lattice {
    np: [usize; 3],
    nc: [usize; 3],
    labels: Vec<u32>,
    spacing: [f64; 3],
    origin: [f64; 3],
    background: bool,
}

impl Lattice {
    #[inline]
    fn pidx(&self, p: [usize; 3]) -> usize {
        p[0] + self.np[0] * (p[1] + self.np[1] * p[2])
    }
    #[inline]
    fn cidx(&self, c: [usize; 3]) -> usize {
        c[0] + self.nc[0] * (c[1] + self.nc[1] * c[2])
    }
    #[inline]
    fn label(&self, p: [usize; 3]) -> u32 {
        self.labels[self.pidx(p)]
    }
    #[inline]
    fn meshed(&self, l: u32) -> bool {
        l != OUTSIDE && (self.background || l != 0)
    }
    #[inline]
    fn point_pos(&self, p: [usize; 3]) -> [f64; 3] {
        std::array::from_fn(|k| self.origin[k] + self.spacing[k] * (p[k] as f64 - 1.0))
    }
    #[inline]
    fn cell_centre(&self, c: [usize; 3]) -> [f64; 3] {
        std::array::from_fn(|k| self.origin[k] + self.spacing[k] * (c[k] as f64 - 0.5))
    }
}

/// Per-cell dual vertex data: boundary cells carry their mass centre and relaxation factor.
struct Duals {
    /// Cell → index into `mass`/`t`, or NONE for an interior cell.
    slot: Vec<u32>,
    mass: Vec<[f64; 3]>,
    t: Vec<f64>,
}

impl Duals {
    fn pos(&self, lat: &Lattice, c: [usize; 3]) -> [f64; 3] {
        let centre = lat.cell_centre(c);
        let s = self.slot[lat.cidx(c)];
        if s == NONE {
            return centre;
        }
        let (m, t) = (self.mass[s as usize], self.t[s as usize]);
        std::array::from_fn(|k| centre[k] + t * (m[k] - centre[k]))
    }
}

/// Tet templates over an edge's local vertices (0 = a, 1 = b, 2..=5 = d0..d3), oriented
/// positively in the undistorted configuration, per edge axis.
struct Templates {
    diamond: [[[usize; 4]; 4]; 3],
    /// `[axis][apex 0|1][diagonal 0|1][tet 0|1]`.
    pyramid: [[[[[usize; 4]; 2]; 2]; 2]; 3],
}

/// The other two axes of `ax`, right-handed: (u, v, ax).
#[inline]
fn others(ax: usize) -> (usize, usize) {
    ((ax + 1) % 3, (ax + 2) % 3)
}

/// Cell offsets (in u, v) of the four cells around an edge starting at a point, counter-clockwise
/// seen from +ax: d0 = (0,0), d1 = (−1,0), d2 = (−1,−1), d3 = (0,−1).
const QUAD: [(usize, usize); 4] = [(0, 0), (1, 0), (1, 1), (0, 1)];

/// An edge along `ax` from point 0 (origin) to point 1, and the four dual vertices 2–5 at the
/// centres of the cells around it: the configuration in which every template tet is positive.
fn reference_configuration(ax: usize) -> [[f64; 3]; 6] {
    let (u, v) = others(ax);
    let mut x = [[0.0; 3]; 6];
    x[1][ax] = 1.0;
    for (i, &(du, dv)) in QUAD.iter().enumerate() {
        x[2 + i][ax] = 0.5;
        x[2 + i][u] = 0.5 - du as f64;
        x[2 + i][v] = 0.5 - dv as f64;
    }
    x
}

impl Templates {
    fn new() -> Self {
        let mut t = Templates { diamond: [[[0; 4]; 4]; 3], pyramid: [[[[[0; 4]; 2]; 2]; 2]; 3] };
        for ax in 0..3 {
            let x = reference_configuration(ax);
            let orient = |tet: [usize; 4]| -> [usize; 4] {
                let vol = tet_signed_volume(&tet.map(|i| x[i]));
                if vol < 0.0 { [tet[0], tet[2], tet[1], tet[3]] } else { tet }
            };
            for i in 0..4 {
                t.diamond[ax][i] = orient([0, 1, 2 + i, 2 + (i + 1) % 4]);
            }
            for apex in 0..2 {
                t.pyramid[ax][apex][0] = [orient([apex, 2, 3, 4]), orient([apex, 2, 4, 5])];
                t.pyramid[ax][apex][1] = [orient([apex, 3, 4, 5]), orient([apex, 3, 5, 2])];
            }
        }
        t
    }
}

/// An edge of the lattice: its axis and start point (the end is `p + e_ax`).
#[derive(Clone, Copy)]
struct Edge {
    ax: usize,
    p: [usize; 3],
}

impl Edge {
    #[inline]
    fn end(&self) -> [usize; 3] {
        let mut q = self.p;
        q[self.ax] += 1;
        q
    }
    /// The four cells around the edge, in quad order.
    #[inline]
    fn cells(&self) -> [[usize; 3]; 4] {
        let (u, v) = others(self.ax);
        QUAD.map(|(du, dv)| {
            let mut c = self.p;
            c[u] -= du;
            c[v] -= dv;
            c
        })
    }
}

/// Geometry of one edge: local positions and which sides are meshed.
struct EdgeGeom {
    x: [[f64; 3]; 6],
    meshed: [bool; 2],
}

fn edge_geom(lat: &Lattice, duals: &Duals, e: Edge) -> EdgeGeom {
    let cells = e.cells();
    let mut x = [[0.0; 3]; 6];
    x[0] = lat.point_pos(e.p);
    x[1] = lat.point_pos(e.end());
    for i in 0..4 {
        x[2 + i] = duals.pos(lat, cells[i]);
    }
    let meshed = [lat.meshed(lat.label(e.p)), lat.meshed(lat.label(e.end()))];
    EdgeGeom { x, meshed }
}

/// For a material-change edge: the diagonal with the larger minimum volume over the meshed
/// pyramids' tets, and whether that minimum exceeds `min_vol`.
fn choose_diagonal(tpl: &Templates, ax: usize, g: &EdgeGeom, min_vol: f64) -> (usize, bool) {
    let mut best = (0, f64::NEG_INFINITY);
    for diag in 0..2 {
        let mut m = f64::INFINITY;
        for apex in 0..2 {
            if g.meshed[apex] {
                for tet in tpl.pyramid[ax][apex][diag] {
                    m = m.min(tet_signed_volume(&tet.map(|i| g.x[i])));
                }
            }
        }
        if m > best.1 {
            best = (diag, m);
        }
    }
    (best.0, best.1 > min_vol)
}

fn check_input(labels: &Grid3<u32>, p: &DcParams) -> Result<(), TetError> {
    let dims = labels.dims;
    if dims.contains(&0) {
        return Err(TetError::EmptyVolume { dims });
    }
    let expected = dims[0].checked_mul(dims[1]).and_then(|v| v.checked_mul(dims[2])).unwrap_or(usize::MAX);
    if labels.data.len() != expected {
        return Err(TetError::SizeMismatch { dims, expected, got: labels.data.len() });
    }
    if !labels.spacing.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err(TetError::BadGeometry { what: "spacing", value: labels.spacing });
    }
    if !labels.origin.iter().all(|o| o.is_finite()) {
        return Err(TetError::BadGeometry { what: "origin", value: labels.origin });
    }
    let padded = (dims[0] + 2).checked_mul(dims[1] + 2).and_then(|v| v.checked_mul(dims[2] + 2));
    if padded.is_none_or(|n| n >= NONE as usize) {
        return Err(TetError::TooLarge { what: "more than 2^32 grid points after padding" });
    }
    let max = p.max_label.min(i32::MAX as u32);
    if let Some(i) = labels.data.iter().position(|&l| l > max) {
        let (x, y, z) = (i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1]));
        return Err(TetError::LabelOutOfRange { label: labels.data[i], max, x, y, z });
    }
    let first = labels.data[0];
    if labels.data.iter().all(|&l| l == first) {
        return Err(if first == 0 { TetError::AllBackground } else { TetError::SingleLabel { label: first } });
    }
    Ok(())
}

/// Dual contouring of a labelled volume (thesis 7.2): see the [module documentation](self).
///
/// Errors on an empty volume, a data length that does not match the dims, non-positive or
/// non-finite spacing, a label above `p.max_label`, or a volume holding one label only.
pub fn dual_contour(labels: &Grid3<u32>, p: &DcParams) -> Result<DcOutput, TetError> {
    let start = Instant::now();
    check_input(labels, p)?;
    let (lat, duals, diag) = prepare(labels, p);
    finish(&lat, duals, diag, start)
}

/// The padded lattice and the dual vertices at their mass centres (input already checked).
fn prepare(labels: &Grid3<u32>, p: &DcParams) -> (Lattice, Duals, DcDiagnostics) {
    let d = labels.dims;
    let np = [d[0] + 2, d[1] + 2, d[2] + 2];
    let nc = [d[0] + 1, d[1] + 1, d[2] + 1];
    let pad = if p.background { OUTSIDE } else { 0 };
    let mut padded = vec![pad; np[0] * np[1] * np[2]];
    for z in 0..d[2] {
        for y in 0..d[1] {
            let src = labels.index(0, y, z);
            let dst = 1 + np[0] * ((y + 1) + np[1] * (z + 1));
            padded[dst..dst + d[0]].copy_from_slice(&labels.data[src..src + d[0]]);
        }
    }
    let lat =
        Lattice { np, nc, labels: padded, spacing: labels.spacing, origin: labels.origin, background: p.background };
    let mut diag = DcDiagnostics::default();

    // Dual vertices: mass centres of the boundary cells, one z-slab of cells per task.
    /// Per z-slab: (cell index, mass centre) of its boundary cells, and its ambiguous cells.
    type CellSlab = (Vec<(usize, [f64; 3])>, usize);
    let slabs: Vec<CellSlab> = (0..nc[2])
        .into_par_iter()
        .map(|z| {
            let mut out = Vec::new();
            let mut ambiguous = 0;
            for y in 0..nc[1] {
                for x in 0..nc[0] {
                    let c = [x, y, z];
                    let corner = |b: usize| -> [usize; 3] { [x + (b & 1), y + ((b >> 1) & 1), z + ((b >> 2) & 1)] };
                    let l: [u32; 8] = std::array::from_fn(|b| lat.label(corner(b)));
                    if l.iter().all(|&v| v == l[0]) {
                        continue;
                    }
                    let mut sum = [0.0; 3];
                    let mut count = 0usize;
                    for b in 0..8 {
                        for k in 0..3 {
                            let bit = 1 << k;
                            // edges into the never-meshed outside are not material changes
                            let real = l[b] != OUTSIDE && l[b | bit] != OUTSIDE;
                            if b & bit == 0 && l[b] != l[b | bit] && real {
                                let (pa, pb) = (lat.point_pos(corner(b)), lat.point_pos(corner(b | bit)));
                                for i in 0..3 {
                                    sum[i] += 0.5 * (pa[i] + pb[i]);
                                }
                                count += 1;
                            }
                        }
                    }
                    // Faces: fix one axis bit; the four corners in cyclic order.
                    let is_amb = (0..3).any(|k| {
                        let bit = 1 << k;
                        let (b1, b2) = (1 << ((k + 1) % 3), 1 << ((k + 2) % 3));
                        [0, bit].iter().any(|&f| {
                            let q = [l[f], l[f | b1], l[f | b1 | b2], l[f | b2]];
                            q[0] == q[2] && q[1] == q[3] && q[0] != q[1]
                        })
                    });
                    ambiguous += usize::from(is_amb);
                    if count == 0 {
                        continue;
                    }
                    let mut m = sum.map(|s| s / count as f64);
                    // A cell straddling the outside keeps the box face (its centre plane) along
                    // that axis, so a meshed background fills exactly the voxel box.
                    if lat.background {
                        let centre = lat.cell_centre(c);
                        for k in 0..3 {
                            if c[k] == 0 || c[k] + 1 == nc[k] {
                                m[k] = centre[k];
                            }
                        }
                    }
                    out.push((lat.cidx(c), m));
                }
            }
            (out, ambiguous)
        })
        .collect();
    let mut duals = Duals { slot: vec![NONE; nc[0] * nc[1] * nc[2]], mass: Vec::new(), t: Vec::new() };
    for (cells, ambiguous) in slabs {
        diag.ambiguous_cells += ambiguous;
        for (ci, m) in cells {
            duals.slot[ci] = duals.mass.len() as u32;
            duals.mass.push(m);
            duals.t.push(1.0);
        }
    }
    diag.boundary_cells = duals.mass.len();
    (lat, duals, diag)
}

/// Relaxation of invalid dual vertices, vertex numbering and element emission.
fn finish(lat: &Lattice, mut duals: Duals, mut diag: DcDiagnostics, start: Instant) -> Result<DcOutput, TetError> {
    let d = [lat.np[0] - 2, lat.np[1] - 2, lat.np[2] - 2];
    let nc = lat.nc;
    let min_vol = MIN_REL_VOLUME * lat.spacing.iter().product::<f64>();
    let tpl = Templates::new();
    // Material-change edges with a meshed side, in a fixed order.
    let edge_ranges = |ax: usize| -> [std::ops::Range<usize>; 3] {
        let (u, v) = others(ax);
        let mut r = [0..0, 0..0, 0..0];
        r[ax] = 0..d[ax] + 1;
        r[u] = 1..d[u] + 1;
        r[v] = 1..d[v] + 1;
        r
    };
    let mut change_edges: Vec<Edge> = Vec::new();
    for ax in 0..3 {
        let r = edge_ranges(ax);
        for z in r[2].clone() {
            for y in r[1].clone() {
                for x in r[0].clone() {
                    let e = Edge { ax, p: [x, y, z] };
                    let (la, lb) = (lat.label(e.p), lat.label(e.end()));
                    if la != lb && (lat.meshed(la) || lat.meshed(lb)) {
                        change_edges.push(e);
                    }
                }
            }
        }
    }

    // Relaxation of dual vertices until every pyramid pair has a valid diagonal.
    loop {
        let bad: Vec<Edge> = change_edges
            .par_iter()
            .filter(|&&e| !choose_diagonal(&tpl, e.ax, &edge_geom(lat, &duals, e), min_vol).1)
            .copied()
            .collect();
        if bad.is_empty() {
            break;
        }
        diag.relaxation_rounds += 1;
        let mut cells: Vec<usize> = bad.iter().flat_map(|e| e.cells().map(|c| lat.cidx(c))).collect();
        cells.sort_unstable();
        cells.dedup();
        let mut changed = false;
        for ci in cells {
            let s = duals.slot[ci];
            if s != NONE {
                let t = &mut duals.t[s as usize];
                if *t > 0.0 {
                    *t = if *t * 0.5 < MIN_T { 0.0 } else { *t * 0.5 };
                    changed = true;
                }
            }
        }
        if !changed {
            // Cannot happen (all four dual vertices at cell centres give a valid square pyramid
            // pair); stop rather than loop, the caller's validation reports the tet.
            break;
        }
    }
    diag.relaxed_cells = duals.t.iter().filter(|&&t| t < 1.0).count();

    // Vertex numbering: meshed grid points in point order, then the cells with a meshed corner.
    let mut point_vertex = vec![NONE; lat.labels.len()];
    let mut positions: Vec<[f64; 3]> = Vec::new();
    for z in 1..=d[2] {
        for y in 1..=d[1] {
            for x in 1..=d[0] {
                let q = [x, y, z];
                if lat.meshed(lat.label(q)) {
                    point_vertex[lat.pidx(q)] = positions.len() as u32;
                    positions.push(lat.point_pos(q));
                }
            }
        }
    }
    let mut cell_vertex = vec![NONE; nc[0] * nc[1] * nc[2]];
    for z in 0..nc[2] {
        for y in 0..nc[1] {
            for x in 0..nc[0] {
                let any = (0..8).any(|b| lat.meshed(lat.label([x + (b & 1), y + ((b >> 1) & 1), z + ((b >> 2) & 1)])));
                if any {
                    if positions.len() >= NONE as usize {
                        return Err(TetError::TooLarge { what: "more than 2^32 - 1 vertices" });
                    }
                    let c = [x, y, z];
                    cell_vertex[lat.cidx(c)] = positions.len() as u32;
                    positions.push(duals.pos(lat, c));
                }
            }
        }
    }

    // Elements, one (axis, z-slab) per task, concatenated in order.
    struct Slab {
        cells: Vec<[u32; 4]>,
        labels: Vec<i32>,
        pyramids: usize,
        diamonds: usize,
        second: usize,
    }
    let mut tasks = Vec::new();
    for ax in 0..3 {
        for z in edge_ranges(ax)[2].clone() {
            tasks.push((ax, z));
        }
    }
    let slabs: Vec<Slab> = tasks
        .par_iter()
        .map(|&(ax, z)| {
            let r = edge_ranges(ax);
            let mut s = Slab { cells: Vec::new(), labels: Vec::new(), pyramids: 0, diamonds: 0, second: 0 };
            for y in r[1].clone() {
                for x in r[0].clone() {
                    let e = Edge { ax, p: [x, y, z] };
                    let (la, lb) = (lat.label(e.p), lat.label(e.end()));
                    let (ma, mb) = (lat.meshed(la), lat.meshed(lb));
                    if !ma && !mb {
                        continue;
                    }
                    let cells = e.cells();
                    let ids: [u32; 6] = std::array::from_fn(|i| match i {
                        0 => point_vertex[lat.pidx(e.p)],
                        1 => point_vertex[lat.pidx(e.end())],
                        _ => cell_vertex[lat.cidx(cells[i - 2])],
                    });
                    if la == lb {
                        for tet in tpl.diamond[ax] {
                            s.cells.push(tet.map(|i| ids[i]));
                            s.labels.push(la as i32);
                        }
                        s.diamonds += 1;
                    } else {
                        let g = edge_geom(lat, &duals, e);
                        let (dg, _) = choose_diagonal(&tpl, ax, &g, min_vol);
                        s.second += dg;
                        for (apex, (m, l)) in [(ma, la), (mb, lb)].into_iter().enumerate() {
                            if m {
                                for tet in tpl.pyramid[ax][apex][dg] {
                                    s.cells.push(tet.map(|i| ids[i]));
                                    s.labels.push(l as i32);
                                }
                                s.pyramids += 1;
                            }
                        }
                    }
                }
            }
            s
        })
        .collect();
    let total: usize = slabs.iter().map(|s| s.cells.len()).sum();
    let mut mesh = TetMesh { positions, cells: Vec::with_capacity(total), labels: Vec::with_capacity(total) };
    for s in slabs {
        mesh.cells.extend_from_slice(&s.cells);
        mesh.labels.extend_from_slice(&s.labels);
        diag.pyramids += s.pyramids;
        diag.diamonds += s.diamonds;
        diag.second_diagonal += s.second;
    }
    diag.tets = mesh.cells.len();
    diag.vertices = mesh.positions.len();
    diag.seconds = start.elapsed().as_secs_f64();
    Ok(DcOutput { mesh, diagnostics: diag })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_are_positive_in_the_reference_configuration() {
        let tpl = Templates::new();
        for ax in 0..3 {
            let x = reference_configuration(ax);
            let all = tpl.diamond[ax].iter().chain(tpl.pyramid[ax].iter().flatten().flatten());
            for tet in all {
                assert!(tet_signed_volume(&tet.map(|i| x[i])) > 0.0);
            }
            // The counter-clockwise quad order needs no swap for the diamond.
            assert_eq!(tpl.diamond[ax][0], [0, 1, 2, 3]);
        }
    }

    /// Dual vertices anywhere strictly inside their cells (here: random, far from mass centres)
    /// fold some pyramids; the relaxation must repair every one of them.
    #[test]
    fn relaxation_repairs_folded_pyramids() {
        let mut rng: u64 = 12345;
        let mut next = move || {
            rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut labels = Grid3::filled([6, 5, 4], 0u32);
        for v in &mut labels.data {
            *v = (next() * 3.0) as u32;
        }
        labels.spacing = [1.0, 0.7, 1.3];
        for background in [false, true] {
            let p = DcParams { background, ..DcParams::default() };
            check_input(&labels, &p).expect("valid input");
            let (lat, mut duals, diag) = prepare(&labels, &p);
            for s in 0..duals.mass.len() {
                duals.mass[s] = std::array::from_fn(|k| {
                    let jitter = 0.98 * (next() - 0.5) * lat.spacing[k];
                    // the cell of this slot: recover its centre from the mass centre's cell
                    let cell = ((duals.mass[s][k] - lat.origin[k]) / lat.spacing[k] + 1.0).floor();
                    lat.origin[k] + lat.spacing[k] * (cell - 0.5) + jitter
                });
            }
            let out = finish(&lat, duals, diag, Instant::now()).expect("mesh");
            assert!(out.diagnostics.relaxed_cells > 0, "the jitter should fold some pyramid");
            assert!(out.diagnostics.relaxation_rounds > 0);
            out.mesh.validate().expect("every tet positive after relaxation");
            let conf = crate::check_conformity(&out.mesh);
            assert!(conf.faces_match());
            assert_eq!(conf.outer.boundary_edges, 0);
        }
    }
}
