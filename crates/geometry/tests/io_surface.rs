//! Surface-format I/O: round trips, a chain through every format, the shared bad and hard
//! fixtures, and fuzzing of every reader.
#![allow(clippy::unwrap_used)] // a failing unwrap is a failing test

use std::path::{Path, PathBuf};

use geometry::io::{self, Colours, obj, off, ply, stl};
use geometry::{GeometryError, TriMesh, generate};
use proptest::prelude::*;

fn meshes() -> Vec<(&'static str, TriMesh)> {
    vec![("icosphere(2)", generate::icosphere(2)), ("torus", generate::torus(3.0, 1.0, 24, 12))]
}

/// Max-norm distance of two points relative to the first one's size.
fn rel_err(p: [f64; 3], q: [f64; 3]) -> f64 {
    let d = (0..3).map(|a| (p[a] - q[a]).abs()).fold(0.0, f64::max);
    let s = p.iter().map(|x| x.abs()).fold(0.0, f64::max);
    if s == 0.0 { d } else { d / s }
}

/// Same triangles corner by corner, positions within `tol`, same vertex count; vertex
/// numbering may differ (STL renumbers by first use).
fn assert_same_surface(a: &TriMesh, b: &TriMesh, tol: f64, what: &str) {
    assert_eq!(a.num_vertices(), b.num_vertices(), "{what}: vertex count");
    assert_eq!(a.num_faces(), b.num_faces(), "{what}: face count");
    for f in 0..a.num_faces() {
        for (p, q) in a.corners(f).into_iter().zip(b.corners(f)) {
            let e = rel_err(p, q);
            assert!(e <= tol, "{what}: face {f}: {p:?} vs {q:?} (relative error {e:e})");
        }
    }
}

fn bytes_of(write: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut out = Vec::new();
    write(&mut out).expect("writing to memory");
    out
}

type Reader = fn(&[u8]) -> geometry::Result<TriMesh>;

#[test]
fn round_trip_every_format() {
    for (name, mesh) in meshes() {
        let none = Colours::None;
        // OBJ keeps f32 (obj-rs); the others are exact except binary STL (f32 by format).
        let cases: Vec<(&str, Vec<u8>, Reader, f64, bool)> = vec![
            ("obj", bytes_of(|w| obj::write(w, &mesh, &none, None)), obj::read, 1e-7, true),
            ("off", bytes_of(|w| off::write(w, &mesh, &none)), off::read, 0.0, true),
            ("ply binary", bytes_of(|w| ply::write(w, &mesh, &none)), ply::read, 0.0, true),
            ("ply ascii", bytes_of(|w| ply::write_ascii(w, &mesh, &none)), ply::read, 0.0, true),
            ("stl binary", bytes_of(|w| stl::write(w, &mesh)), stl::read, 1e-7, false),
            ("stl ascii", bytes_of(|w| stl::write_ascii(w, &mesh)), stl::read, 0.0, false),
        ];
        for (format, bytes, read, tol, same_numbering) in cases {
            let back = read(&bytes).unwrap_or_else(|e| panic!("{name} {format}: {e}"));
            assert_same_surface(&mesh, &back, tol, &format!("{name} {format}"));
            if same_numbering {
                assert_eq!(back.triangles, mesh.triangles, "{name} {format}");
            }
        }
    }
}

#[test]
fn ply_colours_round_trip() {
    for (_, mesh) in meshes() {
        let per_vertex =
            Colours::PerVertex((0..mesh.num_vertices()).map(|i| [(i % 256) as u8, (i / 256) as u8, 7]).collect());
        let per_face = Colours::PerFace((0..mesh.num_faces()).map(|f| [3, (f % 256) as u8, (f / 256) as u8]).collect());
        for colours in [per_vertex, per_face] {
            for bytes in
                [bytes_of(|w| ply::write(w, &mesh, &colours)), bytes_of(|w| ply::write_ascii(w, &mesh, &colours))]
            {
                let (back, c) = ply::read_coloured(&bytes).expect("valid PLY");
                assert_eq!(back, mesh);
                assert_eq!(c, colours);
            }
        }
    }
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("cvtmesh-io-surface-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn chain_obj_ply_off_stl_obj_through_files() {
    let dir = TempDir::new("chain");
    for (name, mesh) in meshes() {
        let mut current = mesh.clone();
        for ext in ["obj", "ply", "off", "stl", "obj"] {
            let path = dir.0.join(format!("chain.{ext}"));
            io::write_mesh(&path, &current).expect("write");
            current = io::read_mesh(&path).unwrap_or_else(|e| panic!("{name} .{ext}: {e}"));
            // Each hop is checked against the original, so errors may not accumulate.
            assert_same_surface(&mesh, &current, 1e-6, &format!("{name} after .{ext}"));
        }
    }
}

#[test]
fn obj_per_face_colours_write_a_material_library() {
    let dir = TempDir::new("mtl");
    let mesh = generate::icosphere(1);
    let colours: Vec<[u8; 3]> =
        (0..mesh.num_faces()).map(|f| if f % 2 == 0 { [255, 0, 0] } else { [0, 0, 255] }).collect();
    let path = dir.0.join("seg.obj");
    io::write_mesh_coloured(&path, &mesh, &Colours::PerFace(colours)).expect("write");
    let obj_text = std::fs::read_to_string(&path).expect("obj");
    let mtl_text = std::fs::read_to_string(dir.0.join("seg.mtl")).expect("mtl");
    assert!(obj_text.contains("mtllib seg.mtl\n"));
    assert_eq!(mtl_text.matches("newmtl ").count(), 2);
    assert!(mtl_text.contains("Kd 1 0 0"));
    assert_eq!(io::read_mesh(&path).expect("read back").triangles, mesh.triangles);
    let leftovers: Vec<_> = std::fs::read_dir(&dir.0)
        .expect("dir")
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// The shared fixtures, or `None` (printed as skipped) when absent outside CI.
fn fixtures() -> Option<PathBuf> {
    let dir = std::env::var_os("CVTMESH_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/fixtures"));
    if dir.is_dir() {
        Some(dir)
    } else if std::env::var("CI").as_deref() == Ok("true") {
        panic!("fixtures not found at {} (CI=true)", dir.display());
    } else {
        println!("skipped: fixtures not found");
        None
    }
}

#[test]
fn bad_fixtures_are_errors() {
    let Some(dir) = fixtures() else { return };
    let non_finite_ok = ["inf_coordinate.off", "nan_coordinate.obj"];
    for name in [
        "bad_number.obj",
        "empty.obj",
        "index_out_of_range.obj",
        "inf_coordinate.off",
        "nan_coordinate.obj",
        "ply_bad_header.ply",
        "ply_binary_truncated.ply",
        "random_bytes.obj",
        "stl_ascii_garbage.stl",
        "stl_binary_truncated.stl",
        "truncated.off",
        "wrong_counts.off",
    ] {
        let result = io::read_mesh(&dir.join("bad").join(name));
        match result {
            Err(GeometryError::Parse { .. }) => {}
            Err(GeometryError::NonFinite { .. }) if non_finite_ok.contains(&name) => {}
            // obj-rs resolves indices itself and reports range errors as parse errors; the
            // range check of read_mesh would also be acceptable.
            Err(GeometryError::IndexOutOfRange { .. }) if name == "index_out_of_range.obj" => {}
            other => panic!("{name}: expected a parse error, got {other:?}"),
        }
    }
    let e = io::read_mesh(&dir.join("bad/ply_bad_header.ply")).unwrap_err().to_string();
    assert!(e.contains("'z'"), "{e}");
    let e = io::read_mesh(&dir.join("bad/ply_binary_truncated.ply")).unwrap_err();
    assert!(matches!(e, GeometryError::Parse { location: geometry::Location::Byte(_), .. }), "{e}");
    let e = io::read_mesh(&dir.join("bad/stl_binary_truncated.stl")).unwrap_err();
    assert!(matches!(e, GeometryError::Parse { location: geometry::Location::Byte(584), .. }), "{e}");
    for (name, line) in [
        ("bad_number.obj", 2),
        ("index_out_of_range.obj", 4),
        ("stl_ascii_garbage.stl", 5),
        ("wrong_counts.off", 9),
        ("truncated.off", 6),
    ] {
        let e = io::read_mesh(&dir.join("bad").join(name)).unwrap_err();
        assert!(
            matches!(e, GeometryError::Parse { location: geometry::Location::Line(l), .. } if l == line),
            "{name}: {e}"
        );
    }
}

/// Face count a file declares: OFF and PLY headers, OBJ `f` lines.
fn declared_faces(path: &Path) -> usize {
    let bytes = std::fs::read(path).expect("fixture");
    let text = String::from_utf8_lossy(&bytes);
    match io::extension(path).as_str() {
        "off" => {
            let mut tokens = text.lines().filter(|l| !l.trim_start().starts_with('#')).flat_map(str::split_whitespace);
            assert_eq!(tokens.next(), Some("OFF"));
            tokens.nth(1).and_then(|t| t.parse().ok()).expect("face count")
        }
        "ply" => text
            .lines()
            .find_map(|l| l.strip_prefix("element face "))
            .and_then(|n| n.trim().parse().ok())
            .expect("element face"),
        "obj" => text.lines().filter(|l| l.starts_with("f ")).count(),
        other => panic!("unexpected extension {other}"),
    }
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files_under(&path, out);
        } else {
            out.push(path);
        }
    }
}

#[test]
fn real_meshes_read_with_declared_face_counts() {
    let Some(dir) = fixtures() else { return };
    let mut files = Vec::new();
    files_under(&dir.join("meshes"), &mut files);
    files_under(&dir.join("hard"), &mut files);
    files_under(&dir.join("denoise"), &mut files);
    files.retain(|p| matches!(io::extension(p).as_str(), "off" | "obj" | "ply"));
    files.sort();
    assert!(files.len() >= 20, "found only {} meshes", files.len());
    for path in &files {
        let mesh = io::read_mesh(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(mesh.num_faces(), declared_faces(path), "{}", path.display());
    }
    let cube = io::read_mesh(&dir.join("meshes/cad/cube-meshed.off")).expect("cube");
    assert_eq!((cube.num_vertices(), cube.num_faces()), (866, 1728));
    assert!((cube.area() - 24.0).abs() < 1e-6 && (cube.signed_volume().abs() - 8.0).abs() < 1e-6);
}

/// One small valid file per reader path.
fn valid_files() -> Vec<(&'static str, Vec<u8>)> {
    let mesh = generate::icosphere(0);
    let vc = Colours::PerVertex(vec![[1, 2, 3]; mesh.num_vertices()]);
    let fc = Colours::PerFace(vec![[1, 2, 3]; mesh.num_faces()]);
    vec![
        ("obj", bytes_of(|w| obj::write(w, &mesh, &vc, None))),
        ("off", bytes_of(|w| off::write(w, &mesh, &fc))),
        ("ply", bytes_of(|w| ply::write(w, &mesh, &vc))),
        ("ply", bytes_of(|w| ply::write_ascii(w, &mesh, &fc))),
        ("stl", bytes_of(|w| stl::write(w, &mesh))),
        ("stl", bytes_of(|w| stl::write_ascii(w, &mesh))),
    ]
}

/// Every reader on the bytes; only the absence of a panic is checked.
fn read_all(bytes: &[u8]) {
    let _ = obj::read_coloured(bytes);
    let _ = off::read(bytes);
    let _ = ply::read_coloured(bytes);
    let _ = stl::read(bytes);
    let _ = stl::read_ascii(bytes);
    let _ = stl::read_binary(bytes);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        read_all(&bytes);
    }

    #[test]
    fn random_text_after_a_header_never_panics(
        header in prop::sample::select(vec![
            "ply\nformat ascii 1.0\n",
            "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n",
            "OFF\n", "solid x\nfacet normal 0 0 1\n", "v 0 0 0\nv 1 0 0\nv 0 1 0\n",
        ]),
        body in "[ -~\n]{0,300}",
    ) {
        read_all(format!("{header}{body}").as_bytes());
    }

    #[test]
    fn random_obj_statements_never_panic(lines in prop::collection::vec(prop::sample::select(vec![
        "v 0 0 0", "v 1 0 0 1", "v 0 1 0 0.5 0.5 0.5", "v nan 1 2", "vt 0 0", "vn 0 0 1", "vp 0.5",
        "f 1 2 3", "f -1 -2 -3", "f 1/1 2/1 3/1", "f 1//1 2//1 3//1", "f 1/1/1 2/1/1 3/1/1 1/1/1", "f 1 2", "f 0 1 2",
        "f 99999999999999999999 1 1", "l 1 2", "p 1", "g a", "g b", "g", "o x", "o", "s 1", "s off", "s 0", "s 00",
        "mg 1", "mg off", "usemtl a", "usemtl b", "usemtl", "mtllib a.mtl b.mtl", "bevel on", "curv 0 1 1 2",
        "cstype bspline", "# comment", "v 1 2 3 \\", "", "\r", "xyz 1",
    ]), 0..40)) {
        read_all(lines.join("\n").as_bytes());
    }

    #[test]
    fn mutated_valid_files_never_panic(
        file in prop::sample::Index::arbitrary(),
        edits in prop::collection::vec((prop::sample::Index::arbitrary(), any::<u8>()), 0..8),
        cut in prop::sample::Index::arbitrary(),
        truncate in any::<bool>(),
    ) {
        let files = valid_files();
        let (ext, mut bytes) = files[file.index(files.len())].clone();
        for (at, b) in edits {
            let i = at.index(bytes.len());
            bytes[i] = b;
        }
        if truncate {
            bytes.truncate(cut.index(bytes.len() + 1));
        }
        read_all(&bytes);
        // The dispatching reader too (it adds index and finiteness checks).
        let _ = match ext {
            "obj" => obj::read(&bytes),
            "off" => off::read(&bytes),
            "ply" => ply::read(&bytes),
            _ => stl::read(&bytes),
        }
        .and_then(|m| m.check_indices().map(|()| m));
    }
}
