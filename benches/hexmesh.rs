//! The surface → hex pipeline on the Stanford Bunny (`meshes/organic/bunny00.off`, 75 408
//! triangles) at ~30k hexes: the target of under 20 s on 2 cores for the whole of it.
//! - `baseline_read_off`: reading the OFF file (what every timing here excludes);
//! - `hex_no_optimise`: from a built polycube — lattice, boundary through the inverse map,
//!   surface relaxation and optimisation, harmonic interior, pillowing;
//! - `hex_from_polycube`: the same plus untangling and the scaled-Jacobian sweeps;
//! - `hex_from_polycube_no_coverage`: the same without the coverage check and the moves
//!   toward the input (`OptimiseParams::coverage` 0): their cost is the difference;
//! - `hex_from_polycube_tmesh`: `hex_from_polycube` and the volumetric T-mesh of the result
//!   (default tolerance, three levels): the T-mesh's cost is the difference;
//! - `surface_to_hex`: everything, the polycube (HBECVT) included;
//! - `voxel_solid`: the grid-based mesher's cells — winding numbers along the grid's columns
//!   and the repair to a manifold solid;
//! - `grid_to_hex`: the grid-based mesher from the surface to the finished mesh.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use hexmesh::{HexParams, OptimiseParams, TMeshParams, hex_mesh, hex_mesh_from_polycube};
use polycube::{PolycubeParams, polycube_segmentation};

fn fixtures() -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")))
}

fn bench(c: &mut Criterion) {
    let path = fixtures().join("meshes/organic/bunny00.off");
    let Ok(mesh) = geometry::io::read_mesh(&path) else {
        eprintln!("skipping the hexmesh benches: {} not found", path.display());
        return;
    };
    let mut g = c.benchmark_group("hexmesh");
    g.sample_size(10).measurement_time(Duration::from_secs(30)).warm_up_time(Duration::from_secs(1));
    g.bench_function("baseline_read_off", |b| {
        b.iter(|| black_box(geometry::io::read_mesh(&path).map(|m| m.num_faces())))
    });
    let pcp = PolycubeParams::default();
    let p = HexParams::default();
    if let Ok(pc) = polycube_segmentation(&mesh, &pcp) {
        let raw = HexParams {
            optimise: OptimiseParams {
                untangle_passes: 0,
                passes: 0,
                tail_passes: 0,
                coverage_passes: 0,
                ..p.optimise
            },
            ..p
        };
        g.bench_function("hex_no_optimise", |b| {
            b.iter(|| black_box(hex_mesh_from_polycube(&mesh, &pc, &raw).map(|o| o.mesh.len())))
        });
        g.bench_function("hex_from_polycube", |b| {
            b.iter(|| black_box(hex_mesh_from_polycube(&mesh, &pc, &p).map(|o| o.quality.inverted)))
        });
        let uncovered = HexParams { optimise: OptimiseParams { coverage: 0.0, ..p.optimise }, ..p };
        g.bench_function("hex_from_polycube_no_coverage", |b| {
            b.iter(|| black_box(hex_mesh_from_polycube(&mesh, &pc, &uncovered).map(|o| o.quality.inverted)))
        });
        let t = HexParams { tmesh: Some(TMeshParams::default()), ..p };
        g.bench_function("hex_from_polycube_tmesh", |b| {
            b.iter(|| black_box(hex_mesh_from_polycube(&mesh, &pc, &t).map(|o| o.tmesh.map(|t| t.stats.hexes))))
        });
    }
    g.bench_function("surface_to_hex", |b| {
        b.iter(|| black_box(hex_mesh(&mesh, &pcp, &p).map(|o| o.1.quality.inverted)))
    });
    let bvh = geometry::closest::TriangleBvh::new(&mesh);
    g.bench_function("voxel_solid", |b| {
        b.iter(|| black_box(hexmesh::voxel::voxel_solid(&mesh, &bvh, p.resolution, 0.0).map(|s| s.0.count())))
    });
    g.bench_function("grid_to_hex", |b| {
        b.iter(|| black_box(hexmesh::voxel_hex_mesh(&mesh, &p).map(|o| o.quality.inverted)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
