//! From a closed genus-0 surface to a checked polycube segmentation: the normal-space
//! segmentation of `mesh-seg`, then the charts and the constraints repaired and checked.

use geometry::TriMesh;
use mesh_seg::{NormalSegParams, NormalSegmentation, outward_normals, segment_normals};
use serde::Serialize;

use crate::charts::Corner;
use crate::constraints::{Enforced, RepairParams, Violation, enforce};
use crate::error::PolycubeError;
use crate::mapping::{Mapping, map_to_polycube};
use crate::structure::{Structure, StructureProblem, structure};

/// Parameters of the whole construction.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, serde::Deserialize)]
pub struct PolycubeParams {
    /// The normal-space segmentation.
    pub segmentation: NormalSegParams,
    /// The constraint repair.
    pub repair: RepairParams,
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

/// Segments `mesh` and repairs the segmentation toward a valid polycube structure.
pub fn polycube_segmentation(mesh: &TriMesh, p: &PolycubeParams) -> Result<PolycubeSegmentation, PolycubeError> {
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
    let segmentation = segment_normals(mesh, &p.segmentation)?;
    let mut start = segmentation.labels.clone();
    let mut rounds = 0;
    let (mut total_merges, mut total_corners, mut total_ears, mut given, mut realised) = (0, 0, 0, 0, 0);
    let (labels, charts, _, _, _, violations, st, mapping, structure_problem) = loop {
        let Enforced { labels, charts, merges, corner_repairs, ears, violations } =
            enforce(mesh, &topo, &start, &p.repair);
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
        // could not fix): merge the chart the problem names and build again.
        if mapping.is_none()
            && realised < p.repair.max_realisation_merges
            && let Some(c) = culprit(&charts, &violations, structure_problem.as_ref())
        {
            let mut next = labels.clone();
            if crate::constraints::merge_chart(mesh, &topo, &charts, &mut next, c) {
                realised += 1;
                start = next;
                continue;
            }
        }
        // Triangles inverted with all three vertices on polycube edges cannot be untangled:
        // give them to a neighbouring chart and build again (at most a few rounds).
        let stuck: Vec<u32> = mapping.as_ref().map_or(Vec::new(), |m: &Mapping| {
            m.flipped_faces
                .iter()
                .copied()
                .filter(|&f| {
                    mesh.triangles[f as usize].iter().all(|&v| {
                        let c0 = charts.of_face[topo.vertex_faces.row(v as usize)[0] as usize];
                        topo.vertex_faces.row(v as usize).iter().any(|&g| charts.of_face[g as usize] != c0)
                    })
                })
                .collect()
        });
        rounds += 1;
        if stuck.is_empty() || rounds > 4 {
            break (labels, charts, merges, corner_repairs, ears, violations, st, mapping, structure_problem);
        }
        start = labels;
        let moved = crate::constraints::give_away(mesh, &topo, &mut start, &stuck);
        given += moved;
        if moved == 0 {
            break (start.clone(), charts, merges, corner_repairs, ears, violations, st, mapping, structure_problem);
        }
    };
    Ok(PolycubeSegmentation {
        segmentation,
        labels,
        chart_of_face: charts.of_face.clone(),
        chart_directions: charts.direction.clone(),
        charts: charts.len(),
        corners: charts.corners.clone(),
        merges: total_merges,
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
