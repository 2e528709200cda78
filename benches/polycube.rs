//! Polycube construction on the Stanford Bunny (`meshes/organic/bunny00.off`, 75 408
//! triangles): the issue's ~60k-triangle target of under 5 s for segmentation and mapping.
//! - `baseline_read_off`: reading the OFF file (what every timing here excludes);
//! - `segment_cvt`, `segment_hbecvt`: the normal-space segmentation alone (λ = 0.1, ω = 2);
//! - `polycube_hbecvt`: segmentation, constraint repair, structure and the map with its
//!   untangling — the whole construction;
//! - `deform_polycube`: the copy deformed toward the axes that `cvtmesh hexmesh` tries first
//!   (three rounds of 100 rotation-averaging passes and a Laplace solve; `polycube::deform`);
//! - `inverse_build`: the inverse map's per-chart grids;
//! - `inverse_locate_100k`: 100 000 polycube points (spread over the mapped triangles) located
//!   back on the surface — what the hex mesher does per boundary node.

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use mesh_seg::{Method, NormalSegParams, segment_normals};
use polycube::{PolycubeParams, polycube_segmentation};

fn fixtures() -> PathBuf {
    std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")))
}

fn bench(c: &mut Criterion) {
    let path = fixtures().join("meshes/organic/bunny00.off");
    let Ok(mesh) = geometry::io::read_mesh(&path) else {
        eprintln!("skipping the polycube benches: {} not found", path.display());
        return;
    };
    let mut g = c.benchmark_group("polycube");
    g.sample_size(10).measurement_time(Duration::from_secs(20)).warm_up_time(Duration::from_secs(2));
    g.bench_function("baseline_read_off", |b| {
        b.iter(|| black_box(geometry::io::read_mesh(&path).map(|m| m.num_faces())))
    });
    for (name, method) in [("segment_cvt", Method::Cvt), ("segment_hbecvt", Method::Hbecvt)] {
        let p = NormalSegParams { method, ..Default::default() };
        g.bench_function(name, |b| b.iter(|| black_box(segment_normals(&mesh, &p).map(|s| s.iterations))));
    }
    let d = polycube::deform::DeformParams::polycube();
    g.bench_function("deform_polycube", |b| b.iter(|| black_box(polycube::deform::deform(&mesh, &d).map(|x| x.len()))));
    let p = PolycubeParams::default();
    g.bench_function("polycube_hbecvt", |b| {
        b.iter(|| black_box(polycube_segmentation(&mesh, &p).map(|o| o.mapping.map(|m| m.flipped))))
    });
    if let Ok(out) = polycube_segmentation(&mesh, &p)
        && let Some(inv) = out.inverse_map(&mesh)
        && let Some(m) = &out.mapping
    {
        g.bench_function("inverse_build", |b| b.iter(|| black_box(out.inverse_map(&mesh).map(|i| i.tolerance()))));
        let pos = &m.positions;
        let queries: Vec<[f64; 3]> = (0..100_000usize)
            .map(|k| {
                let t = mesh.triangles[k * 7919 % mesh.num_faces()];
                let (r1, r2) = ((k as f64 * 0.754_877_666).fract(), (k as f64 * 0.569_840_290).fract());
                let (r1, r2) = if r1 + r2 > 1.0 { (1.0 - r1, 1.0 - r2) } else { (r1, r2) };
                let b = [1.0 - r1 - r2, r1, r2];
                [0, 1, 2].map(|d| (0..3).map(|i| b[i] * pos[t[i] as usize][d]).sum())
            })
            .collect();
        g.bench_function("inverse_locate_100k", |b| {
            b.iter(|| black_box(queries.iter().filter(|&&q| inv.locate(q).is_some()).count()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
