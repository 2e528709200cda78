//! From a closed genus-0 surface to a checked polycube segmentation: the normal-space
//! segmentation of `mesh-seg`, then the charts and the constraints repaired and checked.

use geometry::TriMesh;
use mesh_seg::{NormalSegParams, NormalSegmentation, outward_normals, segment_normals};
use serde::Serialize;

use crate::charts::Corner;
use crate::constraints::{Enforced, RepairParams, Violation, enforce};
use crate::deform::{DeformParams, deform};
use crate::error::PolycubeError;
use crate::mapping::{Mapping, map_to_polycube};
use crate::structure::{Structure, StructureProblem, structure};

/// Folds a chart may have left for them to count as local (given away, or a small chart
/// nearby merged) rather than a polygon unlike its surface.
const MAX_LOCAL_FOLDS: usize = 20;

/// Parameters of the whole construction.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
#[serde(default)]
pub struct PolycubeParams {
    /// The normal-space segmentation.
    pub segmentation: NormalSegParams,
    /// The constraint repair.
    pub repair: RepairParams,
    /// Build the polycube of a copy deformed toward the axes ([`crate::deform`]; 0 rounds:
    /// of the input itself, as the thesis does).
    pub deform: DeformParams,
}

/// A polycube segmentation with its diagnostics.
#[derive(Debug, Clone, Serialize)]
pub struct PolycubeSegmentation {
    /// The segmentation before the repairs.
    pub segmentation: NormalSegmentation,
    /// Direction per triangle after the repairs (0..6: +X −X +Y −Y +Z −Z).
    #[serde(skip)]
    pub labels: Vec<u32>,
    /// Chart of every triangle.
    #[serde(skip)]
    pub chart_of_face: Vec<u32>,
    /// Direction of every chart.
    pub chart_directions: Vec<u32>,
    /// Number of charts.
    pub charts: usize,
    /// The corners (polycube vertices, the thesis' singularities).
    pub corners: Vec<Corner>,
    /// Charts merged into a neighbour and corners repaired.
    pub merges: usize,
    /// Charts with too few neighbours given the side they lacked instead of merged
    /// ([`crate::valence`]).
    pub sides_given: usize,
    /// Corners repaired.
    pub corner_repairs: usize,
    /// Ear triangles given to the neighbouring chart.
    pub ears: usize,
    /// Triangles inverted on the polycube with all vertices on its edges, given to a
    /// neighbouring chart before the structure was rebuilt.
    pub inverted_given_away: usize,
    /// Charts merged because their layout had no polycube.
    pub realisation_merges: usize,
    /// True when every constraint holds and the structure exists.
    pub valid: bool,
    /// The constraints that fail (empty when valid).
    pub violations: Vec<Violation>,
    /// Why no structure could be built from charts that met the constraints.
    pub structure_problem: Option<StructureProblem>,
    /// The polycube (chart heights, edges, corners), when the charts are valid.
    pub structure: Option<Structure>,
    /// The map onto the polycube, when the structure exists.
    pub mapping: Option<Mapping>,
}

impl PolycubeSegmentation {
    /// The inverse of the map (polycube point → surface point), when the structure and the map
    /// exist; `mesh` is the mesh this came from.
    pub fn inverse_map(&self, mesh: &TriMesh) -> Option<crate::inverse::InverseMap> {
        let (st, map) = (self.structure.as_ref()?, self.mapping.as_ref()?);
        Some(crate::inverse::InverseMap::new(mesh, &self.chart_of_face, &self.chart_directions, st, map))
    }
}

/// The closed genus-0 surface `mesh`'s topology, or why it cannot have a polycube.
fn checked_topology(mesh: &TriMesh) -> Result<geometry::Topology, PolycubeError> {
    let (_, topo) = outward_normals(mesh)?;
    match topo.genus() {
        Some(0) => {}
        Some(genus) => return Err(PolycubeError::Genus { genus }),
        None => return Err(PolycubeError::InvalidParameter { name: "mesh", message: "the genus is undefined".into() }),
    }
    if topo.num_components != 1 {
        return Err(PolycubeError::InvalidParameter {
            name: "mesh",
            message: format!("{} connected components (one closed surface is needed)", topo.num_components),
        });
    }
    Ok(topo)
}

/// The normal-space segmentation with the constraints of 4.1/5.2 repaired and checked — the
/// charts and corners the thesis counts (its stability study, 4.2), without the structure and
/// the map. [`polycube_segmentation`] starts from this.
pub fn constrained_segmentation(
    mesh: &TriMesh,
    p: &PolycubeParams,
) -> Result<(NormalSegmentation, Enforced), PolycubeError> {
    let topo = checked_topology(mesh)?;
    let segmentation = segment_normals(mesh, &p.segmentation)?;
    let enforced = enforce(mesh, &topo, &segmentation.labels, &p.repair);
    Ok((segmentation, enforced))
}

/// Segments `mesh` and repairs the segmentation toward a valid polycube structure.
///
/// With [`PolycubeParams::deform`] the segmentation, the structure and the map are those of
/// the deformed copy (same vertices and triangles, so [`PolycubeSegmentation::inverse_map`] of
/// the input gives points on the input).
pub fn polycube_segmentation(mesh: &TriMesh, p: &PolycubeParams) -> Result<PolycubeSegmentation, PolycubeError> {
    let topo = checked_topology(mesh)?;
    let moved;
    let deformed = p.deform.iterations > 0;
    let mesh = if deformed {
        moved = TriMesh::new(deform(mesh, &p.deform)?, mesh.triangles.clone());
        checked_topology(&moved).map_err(|e| PolycubeError::Deformed(e.to_string()))?;
        &moved
    } else {
        mesh
    };
    let segmentation = segment_normals(mesh, &p.segmentation)
        .map_err(|e| if deformed { PolycubeError::Deformed(e.to_string()) } else { e.into() })?;
    let mut start = segmentation.labels.clone();
    // Charts with too few neighbours that a merge would bend far from its axis get the side
    // they lack first (crate::valence); the merges below take the rest.
    let (normals, _) = mesh_seg::normal_space::outward_normals(mesh)
        .map_err(|e| if deformed { PolycubeError::Deformed(e.to_string()) } else { e.into() })?;
    let sides_given =
        crate::valence::give_sides(mesh, &topo, &mut start, &normals, &segmentation.frame, p.repair.min_neighbours);
    let mut rounds = 0;
    // Merges for flips no give-away fixed (each costs a rebuild: a few at most).
    let mut flip_merges = 0;
    let (mut total_merges, mut total_corners, mut total_ears, mut given, mut realised) = (0, 0, 0, 0, 0);
    // The repairs of `start` when already computed (checking a give-away computes them).
    let mut repaired: Option<Enforced> = None;
    let (labels, charts, violations, st, mapping, structure_problem) = loop {
        let Enforced { labels, charts, merges, corner_repairs, ears, violations } =
            repaired.take().unwrap_or_else(|| enforce(mesh, &topo, &start, &p.repair));
        total_merges += merges;
        total_corners += corner_repairs;
        total_ears += ears;
        let (mut st, mut mapping, mut structure_problem) = (None, None, None);
        if violations.is_empty() {
            match structure(mesh, &topo, &charts, &segmentation.frame) {
                Ok(s) => {
                    mapping = Some(map_to_polycube(mesh, &topo, &charts, &s));
                    st = Some(s);
                }
                Err(e) => structure_problem = Some(e),
            }
        }
        // A layout that meets the constraints but has no polycube (or a chart the repairs
        // could not fix): merge the chart the problem names — or, when no neighbour can take
        // it, its smallest neighbour that can be merged — and build again.
        if mapping.is_none()
            && realised < p.repair.max_realisation_merges
            && let Some(c) = culprit(&charts, &violations, structure_problem.as_ref())
        {
            let mut next = labels.clone();
            let around = smallest_first(&charts, charts.neighbours[c].iter().map(|&(n, _)| n as usize));
            if std::iter::once(c)
                .chain(around)
                .any(|c| crate::constraints::merge_chart(mesh, &topo, &charts, &mut next, c))
            {
                realised += 1;
                start = next;
                continue;
            }
        }
        // Triangles left inverted or degenerate — all three vertices on polycube edges, where
        // untangling cannot move them, or a free set with no foldover-free placement (a vertex
        // whose neighbours are all fixed): give them to a neighbouring chart and build again.
        // A chart with many folds left is a polygon far from its surface's shape, which moving a
        // few triangles does not change: those folds are reported as they are.
        let stuck: Vec<u32> = mapping.as_ref().map_or(Vec::new(), |m: &Mapping| {
            let mut per_chart = std::collections::HashMap::new();
            for &f in &m.flipped_faces {
                *per_chart.entry(charts.of_face[f as usize]).or_insert(0usize) += 1;
            }
            let boundary = |v: u32| {
                let row = topo.vertex_faces.row(v as usize);
                row.iter().any(|&g| charts.of_face[g as usize] != charts.of_face[row[0] as usize])
            };
            // Degenerate triangles always: a tongue of a chart whose sides both lie on one
            // polycube edge collapses onto it, and giving the tongue away is the repair.
            m.flipped_faces
                .iter()
                .copied()
                .filter(|&f| {
                    per_chart[&charts.of_face[f as usize]] <= MAX_LOCAL_FOLDS
                        || mesh.triangles[f as usize].iter().all(|&v| boundary(v))
                })
                .chain(m.degenerate_faces.iter().copied())
                .collect()
        });
        rounds += 1;
        if stuck.is_empty() {
            break (labels, charts, violations, st, mapping, structure_problem);
        }
        let mut next = labels.clone();
        let moved = if rounds <= 4 { crate::constraints::give_away(mesh, &topo, &mut next, &stuck) } else { 0 };
        if moved > 0 {
            let after = enforce(mesh, &topo, &next, &p.repair);
            // Unless the repairs undo the move (it made an ear or a small chart: same map again).
            if after.labels != labels {
                given += moved;
                start = next;
                repaired = Some(after);
                continue;
            }
        }
        // Giving triangles away did not help: the mesh is coarser there than a small chart's
        // feature on the polycube (a step narrower than its triangles). Merge the smallest
        // chart at the stuck triangles' vertices, other than theirs, and build again.
        if realised < p.repair.max_realisation_merges && flip_merges < 8 {
            let own: Vec<u32> = stuck.iter().map(|&f| charts.of_face[f as usize]).collect();
            let mut near = smallest_first(
                &charts,
                stuck
                    .iter()
                    .flat_map(|&f| mesh.triangles[f as usize])
                    .flat_map(|v| topo.vertex_faces.row(v as usize).iter().map(|&g| charts.of_face[g as usize]))
                    .filter(|c| !own.contains(c))
                    .map(|c| c as usize),
            );
            // Folds inside a chart, away from others: that chart itself (smallest first).
            near.extend(smallest_first(&charts, own.iter().map(|&c| c as usize)));
            if near.iter().any(|&c| crate::constraints::merge_chart(mesh, &topo, &charts, &mut next, c)) {
                realised += 1;
                flip_merges += 1;
                rounds = 0;
                start = next;
                continue;
            }
        }
        break (labels, charts, violations, st, mapping, structure_problem);
    };
    let count = charts.len();
    Ok(PolycubeSegmentation {
        segmentation,
        labels,
        chart_of_face: charts.of_face,
        chart_directions: charts.direction,
        charts: count,
        corners: charts.corners,
        merges: total_merges,
        sides_given,
        corner_repairs: total_corners,
        ears: total_ears,
        inverted_given_away: given,
        realisation_merges: realised,
        valid: violations.is_empty() && structure_problem.is_none(),
        violations,
        structure_problem,
        structure: st,
        mapping,
    })
}

/// The charts of `cs`, each once, smallest area first (ties by index).
fn smallest_first(ch: &crate::charts::Charts, cs: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut v: Vec<usize> = cs.collect();
    v.sort_by(|&a, &b| ch.area[a].total_cmp(&ch.area[b]).then(a.cmp(&b)));
    v.dedup();
    v
}

/// The chart to merge for a failure: the one it names, or the smallest of those it names.
fn culprit(ch: &crate::charts::Charts, violations: &[Violation], problem: Option<&StructureProblem>) -> Option<usize> {
    let smallest =
        |cs: &[u32]| cs.iter().map(|&c| c as usize).min_by(|&a, &b| ch.area[a].total_cmp(&ch.area[b]).then(a.cmp(&b)));
    if let Some(p) = problem {
        return match p {
            StructureProblem::BadPolygon { chart } | StructureProblem::BadLoop { chart } => Some(*chart as usize),
            StructureProblem::BadEdge { charts } => smallest(charts),
            StructureProblem::ZeroEdge { charts, end_chart } => smallest(&[charts[0], charts[1], *end_chart]),
            StructureProblem::InconsistentOrder { cycle, .. } => smallest(cycle),
        };
    }
    violations.iter().find_map(|v| match v {
        Violation::NotDisk { chart, .. } | Violation::FewNeighbours { chart, .. } => Some(*chart as usize),
        _ => None,
    })
}
