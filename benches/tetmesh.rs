//! Dual contouring of labelled volumes: the generated 64³ phantom and the 2 mm brain phantom
//! truth. `baseline_label_scan` (one pass over the labels counting material-change edges) is the
//! ratio baseline. Group `tetmesh_improve`: meshing, pinch resolution and quality improvement
//! (the default pipeline) of the phantom and the 1 mm and 2 mm brain truths, against dual contouring alone (`baseline_dual_contour`), and
//! the guard's per-tet quality test over the raw mesh (`quality_scan`). Group `tetmesh_stages`
//! (the generated phantom): the optional stages — pinch resolution (`make_manifold`), adaptive
//! coarsening (`coarsen`), interface coarsening of the improved mesh (`coarsen_interfaces`, as
//! `--coarsen 3`), swaps on the improved mesh (`swap_tets`) — against dual contouring.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use geometry::Grid3;
use tetmesh::{DcParams, ImproveParams, dual_contour, improve, voxel_volumes};

fn labels_of(v: &geometry::io::Volume) -> Grid3<u32> {
    Grid3 {
        dims: v.grid.dims,
        spacing: v.grid.spacing,
        origin: v.grid.origin,
        data: v.grid.data.iter().map(|&x| x as u32).collect(),
    }
}

fn change_edges(g: &Grid3<u32>) -> usize {
    let [nx, ny, nz] = g.dims;
    let mut n = 0;
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let l = *g.get(x, y, z);
                n += (x + 1 < nx && *g.get(x + 1, y, z) != l) as usize
                    + (y + 1 < ny && *g.get(x, y + 1, z) != l) as usize
                    + (z + 1 < nz && *g.get(x, y, z + 1) != l) as usize;
            }
        }
    }
    n
}

fn bench(c: &mut Criterion) {
    let mut inputs = vec![("phantom64", labels_of(&geometry::generate::nested_phantom(7).0))];
    let dir = std::env::var_os("CVTMESH_FIXTURES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")));
    if let Ok(v) = geometry::io::read_volume(&dir.join("volumes/mni_phantom_truth_half.nii.gz")) {
        inputs.push(("brain_2mm", labels_of(&v)));
    }
    let mut g = c.benchmark_group("tetmesh_dual_contour");
    g.sample_size(10);
    for (name, labels) in &inputs {
        g.bench_function(format!("baseline_label_scan/{name}"), |b| b.iter(|| black_box(change_edges(labels))));
        g.bench_function(format!("dual_contour/{name}"), |b| {
            b.iter(|| black_box(dual_contour(labels, &DcParams::default()).map(|o| o.mesh.len())))
        });
        let out = dual_contour(labels, &DcParams::default()).expect("meshes");
        out.mesh.validate().expect("no inverted tets after timing");
    }
    g.finish();

    if let Ok(v) = geometry::io::read_volume(&dir.join("mri/mni_phantom_truth.nii.gz")) {
        inputs.push(("brain_1mm", labels_of(&v)));
    }
    let mut g = c.benchmark_group("tetmesh_improve");
    g.sample_size(10);
    for (name, labels) in &inputs {
        let mut targets = voxel_volumes(labels);
        targets.remove(&0);
        let mesh_and_improve = || {
            // as `cvtmesh tetmesh --improve` runs it: pinches resolved first
            let mut out = dual_contour(labels, &DcParams::default()).expect("meshes");
            tetmesh::make_manifold(&mut out.mesh, 30);
            let stats = improve(&mut out.mesh, &targets, &ImproveParams::default());
            (out.mesh, stats)
        };
        g.bench_function(format!("baseline_dual_contour/{name}"), |b| {
            b.iter(|| black_box(dual_contour(labels, &DcParams::default()).map(|o| o.mesh.len())))
        });
        let raw = dual_contour(labels, &DcParams::default()).expect("meshes").mesh;
        let th = tetmesh::Targets::default().thresholds();
        g.bench_function(format!("quality_scan/{name}"), |b| {
            b.iter(|| black_box(tetmesh::optimise::bad_tets(&raw, &th).len()))
        });
        g.bench_function(format!("mesh_and_improve/{name}"), |b| b.iter(|| black_box(mesh_and_improve().1.seconds)));
        let (mesh, _) = mesh_and_improve();
        mesh.validate().expect("no inverted tets after improvement");
    }
    g.finish();
}

fn stages(c: &mut Criterion) {
    let labels = labels_of(&geometry::generate::nested_phantom(7).0);
    let raw = dual_contour(&labels, &DcParams::default()).expect("meshes").mesh;
    let mut targets = voxel_volumes(&labels);
    targets.remove(&0);
    let mut improved = raw.clone();
    improve(&mut improved, &targets, &ImproveParams::default());
    let th = tetmesh::Targets::default().thresholds();
    let mut g = c.benchmark_group("tetmesh_stages");
    g.sample_size(10);
    g.bench_function("baseline_dual_contour/phantom64", |b| {
        b.iter(|| black_box(dual_contour(&labels, &DcParams::default()).map(|o| o.mesh.len())))
    });
    g.bench_function("make_manifold/phantom64", |b| {
        b.iter(|| {
            let mut m = raw.clone();
            black_box(tetmesh::make_manifold(&mut m, 30).relabelled.len())
        })
    });
    g.bench_function("coarsen/phantom64", |b| {
        b.iter(|| {
            let mut m = raw.clone();
            black_box(tetmesh::coarsen(&mut m, &tetmesh::CoarsenParams::default(), &th, false).tets_after)
        })
    });
    // interface coarsening as `tetmesh --improve --coarsen 3` runs it, on the improved mesh
    let cp = tetmesh::CoarsenParams::interfaces(3.0, 0.5);
    g.bench_function("coarsen_interfaces/phantom64", |b| {
        b.iter(|| {
            let mut m = improved.clone();
            black_box(tetmesh::coarsen(&mut m, &cp, &th, false).tets_after)
        })
    });
    let sp = tetmesh::swap::SwapParams { below_joe_liu: 0.3, ..Default::default() };
    g.bench_function("swap_tets/phantom64", |b| {
        b.iter(|| {
            let mut m = improved.clone();
            black_box(tetmesh::swap::swap_tets(&mut m, &sp, &th).tets_after)
        })
    });
    g.finish();
}

criterion_group!(benches, bench, stages);
criterion_main!(benches);
