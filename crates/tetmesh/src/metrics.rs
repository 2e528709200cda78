//! Metrics of a multi-material tet mesh: per material its tets, volume against the voxel volume
//! of its label, and its extreme dihedral angles and Joe–Liu values; overall quality through
//! [`geometry::quality::tet_mesh_quality`].

use geometry::quality::{TetQuality, TetQualityAcc, tet_dihedral_angles, tet_joe_liu, tet_signed_volume};
use geometry::{Grid3, TetMesh};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// One material's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MaterialMetrics {
    /// The label.
    pub label: i32,
    /// Tets of this label.
    pub tets: usize,
    /// Sum of their (signed) volumes.
    pub volume: f64,
    /// Voxels of this label × the voxel volume (0 when the label is not in the volume).
    pub voxel_volume: f64,
    /// `(volume − voxel_volume) / voxel_volume` (NaN without voxels).
    pub relative_difference: f64,
    /// Smallest dihedral angle, degrees.
    pub min_dihedral: f64,
    /// Largest dihedral angle, degrees.
    pub max_dihedral: f64,
    /// Smallest Joe–Liu parameter.
    pub min_joe_liu: f64,
    /// Mean Joe–Liu parameter.
    pub mean_joe_liu: f64,
}

/// The whole mesh's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshMetrics {
    /// Tets.
    pub tets: usize,
    /// Vertices.
    pub vertices: usize,
    /// Per material, in label order.
    pub materials: Vec<MaterialMetrics>,
    /// Dihedral angles and Joe–Liu over all tets, with the inverted count.
    pub quality: TetQuality,
}

impl MeshMetrics {
    /// The figures of material `label`.
    pub fn material(&self, label: i32) -> Option<&MaterialMetrics> {
        self.materials.iter().find(|m| m.label == label)
    }
    /// Largest |relative volume difference| over the materials.
    pub fn max_relative_volume_difference(&self) -> f64 {
        self.materials.iter().map(|m| m.relative_difference.abs()).fold(0.0, f64::max)
    }
}

/// Voxels of each label × the voxel volume: what each material's volume should be.
pub fn voxel_volumes(labels: &Grid3<u32>) -> BTreeMap<i32, f64> {
    let voxel = labels.spacing.iter().product::<f64>();
    let mut counts: BTreeMap<i32, usize> = BTreeMap::new();
    for &l in &labels.data {
        *counts.entry(l.min(i32::MAX as u32) as i32).or_default() += 1;
    }
    counts.into_iter().map(|(l, c)| (l, c as f64 * voxel)).collect()
}

/// Metrics of `mesh` against the label volume it was made from (voxel volumes per label).
pub fn mesh_metrics(mesh: &TetMesh, labels: &Grid3<u32>) -> MeshMetrics {
    let voxels = voxel_volumes(labels);
    #[derive(Clone, Copy)]
    struct Acc {
        tets: usize,
        volume: f64,
        min_d: f64,
        max_d: f64,
        min_q: f64,
        sum_q: f64,
    }
    impl Acc {
        fn merge(&mut self, o: &Acc) {
            self.tets += o.tets;
            self.volume += o.volume;
            self.min_d = self.min_d.min(o.min_d);
            self.max_d = self.max_d.max(o.max_d);
            self.min_q = self.min_q.min(o.min_q);
            self.sum_q += o.sum_q;
        }
    }
    // Fixed chunks merged in order: the sums do not depend on the thread count.
    const CHUNK: usize = 1 << 16;
    let parts: Vec<(BTreeMap<i32, Acc>, TetQualityAcc)> = mesh
        .labels
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, labels)| {
            let mut acc: BTreeMap<i32, Acc> = BTreeMap::new();
            let mut q_all = TetQualityAcc::new();
            for (i, &l) in labels.iter().enumerate() {
                let x = mesh.corners(c * CHUNK + i);
                let a = acc.entry(l).or_insert(Acc {
                    tets: 0,
                    volume: 0.0,
                    min_d: f64::INFINITY,
                    max_d: f64::NEG_INFINITY,
                    min_q: f64::INFINITY,
                    sum_q: 0.0,
                });
                let (dih, q, vol) = (tet_dihedral_angles(&x), tet_joe_liu(&x), tet_signed_volume(&x));
                a.tets += 1;
                a.volume += vol;
                for &d in &dih {
                    a.min_d = a.min_d.min(d);
                    a.max_d = a.max_d.max(d);
                }
                a.min_q = a.min_q.min(q);
                a.sum_q += q;
                q_all.push_measured(&dih, q, vol);
            }
            (acc, q_all)
        })
        .collect();
    let mut acc: BTreeMap<i32, Acc> = BTreeMap::new();
    let mut quality = TetQualityAcc::new();
    for (pa, pq) in &parts {
        for (l, a) in pa {
            match acc.get_mut(l) {
                Some(e) => e.merge(a),
                None => {
                    acc.insert(*l, *a);
                }
            }
        }
        quality.merge(pq);
    }
    let materials = acc
        .into_iter()
        .map(|(label, a)| {
            let voxel_volume = voxels.get(&label).copied().unwrap_or(0.0);
            MaterialMetrics {
                label,
                tets: a.tets,
                volume: a.volume,
                voxel_volume,
                relative_difference: if voxel_volume > 0.0 {
                    (a.volume - voxel_volume) / voxel_volume
                } else {
                    f64::NAN
                },
                min_dihedral: a.min_d,
                max_dihedral: a.max_d,
                min_joe_liu: a.min_q,
                mean_joe_liu: a.sum_q / a.tets as f64,
            }
        })
        .collect();
    MeshMetrics { tets: mesh.len(), vertices: mesh.positions.len(), materials, quality: quality.finish() }
}
