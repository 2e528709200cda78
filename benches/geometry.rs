//! Geometry hot loops: topology derivation, k-rings, quality metrics, OFF parsing.
//! Each group has a `baseline` member (a plain pass over the same data) so the report can
//! quote ratios measured in the same run.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use geometry::generate::icosphere;
use geometry::quality::hex_mesh_quality;
use geometry::rings::face_rings;
use geometry::{HexMesh, Topology, TriMesh};

/// The canonical inputs: a generated icosphere (always there) and the Stanford bunny when the
/// shared fixtures are present.
fn meshes() -> Vec<(&'static str, TriMesh)> {
    let mut out = vec![("icosphere6", icosphere(6))];
    let dir = std::env::var_os("CVTMESH_FIXTURES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/fixtures")));
    if let Ok(m) = geometry::io::read_mesh(&dir.join("meshes/organic/bunny00.off")) {
        out.push(("bunny00", m));
    }
    out
}

fn topology(c: &mut Criterion) {
    let mut g = c.benchmark_group("topology");
    g.sample_size(20);
    for (name, m) in meshes() {
        g.bench_with_input(BenchmarkId::new("baseline_face_areas", name), &m, |b, m| {
            b.iter(|| black_box(m.face_areas()))
        });
        g.bench_with_input(BenchmarkId::new("derive", name), &m, |b, m| {
            b.iter(|| black_box(Topology::new(m).map(|t| t.num_edges())))
        });
        let t = Topology::new(&m).expect("valid mesh");
        for k in [1, 2] {
            g.bench_with_input(BenchmarkId::new(format!("face_rings_{k}"), name), &m, |b, m| {
                b.iter(|| black_box(face_rings(m, &t, k).indices.len()))
            });
        }
    }
    g.finish();
}

fn quality(c: &mut Criterion) {
    // A 40³ grid of slightly perturbed unit hexes (64k elements).
    let n = 40u32;
    let id = |x: u32, y: u32, z: u32| x + (n + 1) * (y + (n + 1) * z);
    let mut pos = Vec::new();
    for z in 0..=n {
        for y in 0..=n {
            for x in 0..=n {
                let w = 0.1 * (((x * 7 + y * 13 + z * 17) % 11) as f64 / 11.0 - 0.5);
                pos.push([x as f64 + w, y as f64 - w, z as f64 + 0.5 * w]);
            }
        }
    }
    let mut cells = Vec::new();
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                cells.push([
                    id(x, y, z),
                    id(x + 1, y, z),
                    id(x + 1, y + 1, z),
                    id(x, y + 1, z),
                    id(x, y, z + 1),
                    id(x + 1, y, z + 1),
                    id(x + 1, y + 1, z + 1),
                    id(x, y + 1, z + 1),
                ]);
            }
        }
    }
    let hexes = HexMesh::new(pos, cells);
    let mut g = c.benchmark_group("quality");
    g.sample_size(20);
    g.bench_function("baseline_corner_sum", |b| {
        b.iter(|| black_box((0..hexes.len()).map(|e| hexes.corners(e)[6][0]).sum::<f64>()))
    });
    g.bench_function("hex_mesh_quality_64k", |b| b.iter(|| black_box(hex_mesh_quality(&hexes).scaled_jacobian.min)));
    g.finish();
}

fn io(c: &mut Criterion) {
    let m = icosphere(6);
    let mut bytes = Vec::new();
    geometry::io::off::write(&mut bytes, &m, &geometry::io::Colours::None).expect("in-memory write");
    let mut g = c.benchmark_group("io_off");
    g.sample_size(20);
    g.bench_function("baseline_tokenize", |b| {
        b.iter(|| {
            let mut t = geometry::io::text::Tokens::new(&bytes, "OFF", true);
            let mut n = 0usize;
            while t.next_token().is_some() {
                n += 1;
            }
            black_box(n)
        })
    });
    g.bench_function("read_icosphere6", |b| {
        b.iter(|| black_box(geometry::io::off::read(&bytes).map(|m| m.num_faces())))
    });
    g.finish();
    // The bench asserts its result after timing: a parse that lost faces is not a speed-up.
    assert_eq!(geometry::io::off::read(&bytes).map(|r| r.num_faces()).unwrap_or(0), m.num_faces());
}

criterion_group!(benches, topology, quality, io);
criterion_main!(benches);
